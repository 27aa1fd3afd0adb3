//! The closed loop: the truth, the simulated devices, a policy (the flight controller or
//! a baseline), advanced one control tick at a time.

use std::cell::RefCell;
use std::rc::Rc;

use tst_controller::DebrisTruth;

use crate::devices::{Bench, Devices, TruthSample};
use crate::faults::FaultInjector;
use crate::flight::{flight_computer, ControllerBelief, FlightComputer, TickError};
use crate::integrate::{IntegrationError, Stats};
use crate::model::{Commands, Model, State, StateVec};
use crate::scenario::{CommandSpec, Scenario};
use crate::telemetry::{Row, TetherRow};
use crate::truth::Truth;

use super::measures::measure_with;
use super::options::RunOptions;
use super::summary::{LumpedTetherSummary, RunOutput, Summary};

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The integrator failed.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrationError),
    /// The flight computer failed (e.g. the processor-in-the-loop link).
    #[error("flight computer: {0}")]
    FlightComputer(#[source] TickError),
    /// The scenario gives the controller an invalid configuration.
    #[error("controller configuration field `{}`: {}", .0.field, .0.reason)]
    ControllerConfig(tst_controller::ConfigError),
}

/// What the policy decided at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// commands for the next interval
    pub commands: Commands,
    /// mode label
    pub mode: &'static str,
    /// [rad/s] estimated debris rate in `B2` (NaN when none)
    pub est_w2: [f64; 3],
    /// [-] estimated `q_NB2` (NaN when none)
    pub est_q2: [f64; 4],
    /// [kg·m²] identified debris moments `(J_xx, J_yy, J_zz)` and their 1σ (NaN when none)
    pub est_j: [f64; 6],
    /// [-] the supervisor's active faults (none without a controller)
    pub faults: tst_controller::FaultFlags,
    /// [-] the telecommand this tick carried and its result, as names (empty: none)
    pub command: (&'static str, &'static str),
}

/// The true debris attitude and inertial rate of the truth sample `truth` taken at the
/// state `y`, in the controller's types (for the oracle policy).
fn debris_truth(truth: &TruthSample, y: &StateVec) -> DebrisTruth {
    let q = truth.q_nb2.quaternion();
    let w = State::view(y).w2;
    DebrisTruth {
        q_nb2: [q.w, q.i, q.j, q.k].map(|v| v as f32),
        omega_b2_rad_s: [w.x, w.y, w.z].map(|v| v as f32),
    }
}

/// One simulation in progress.
pub struct Simulation {
    scenario: Scenario,
    options: RunOptions,
    /// the truth: the full model or a simplified one, seen as the full model
    truth: Box<dyn Truth>,
    /// [s] time
    t: f64,
    tick: u64,
    n_ticks: u64,
    bench: Rc<RefCell<Bench>>,
    devices: Devices,
    flight: Option<Box<dyn FlightComputer>>,
    last_outputs: Option<tst_controller::Outputs>,
    faults: FaultInjector,
    /// the scenario's telecommands, by time
    commands: Vec<CommandSpec>,
    /// the next of them to send
    next_command: usize,
    /// [m] the tug-side offset command (an actuated tug offset holds a constant one)
    tug_offset_cmd_m: [f64; 2],
    /// what the controller believes (none without a controller)
    belief: Option<ControllerBelief>,
    /// integration counters so far
    pub stats: Stats,
    /// the lumped tether's rows so far (empty for a massless tether)
    tether_rows: Vec<TetherRow>,
}

impl Simulation {
    /// A simulation of `scenario` at its initial state, flown by `options.policy` with
    /// the controller configured from the same scenario.
    pub fn new(scenario: &Scenario, options: RunOptions) -> Result<Self, SimError> {
        Self::with_nominal(scenario, options, scenario)
    }

    /// A simulation of the truth `scenario` flown by `options.policy` with the controller
    /// configured from `nominal` (a Monte Carlo run: the truth dispersed, the controller
    /// loaded with what the mission team believes).
    pub fn with_nominal(
        scenario: &Scenario,
        options: RunOptions,
        nominal: &Scenario,
    ) -> Result<Self, SimError> {
        let mut sim = Self::with_flight_computer(scenario, options, |devices| {
            flight_computer(options.policy, nominal, devices).map_err(SimError::ControllerConfig)
        })?;
        sim.belief = sim
            .belief
            .as_ref()
            .map(|_| ControllerBelief::of(scenario, nominal));
        Ok(sim)
    }

    /// A simulation whose loop is closed by the flight computer `make` builds over the
    /// simulated devices (the SIL runner, or a processor-in-the-loop bridge); `None` holds
    /// length and offset. The summary records the controller's belief as configured from
    /// `scenario` itself ([`ControllerBelief`]) whenever `options.policy` flies one.
    pub fn with_flight_computer(
        scenario: &Scenario,
        options: RunOptions,
        make: impl FnOnce(&Devices) -> Result<Option<Box<dyn FlightComputer>>, SimError>,
    ) -> Result<Self, SimError> {
        let truth = scenario.truth();
        let bench = scenario.bench(options.seed).shared();
        let devices = Devices::new(&bench);
        let n_ticks = (scenario.file.duration_s / scenario.tick_s()).round() as u64;
        let flight = make(&devices)?;
        let belief = flight
            .as_ref()
            .map(|_| ControllerBelief::of(scenario, scenario));
        Ok(Self {
            scenario: scenario.clone(),
            options,
            truth,
            t: 0.0,
            tick: 0,
            n_ticks,
            bench,
            devices,
            flight,
            last_outputs: None,
            faults: scenario.fault_injector(options.seed),
            commands: {
                let mut c = scenario.file.commands.clone();
                c.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
                c
            },
            next_command: 0,
            tug_offset_cmd_m: scenario
                .file
                .tug
                .offset
                .as_ref()
                .map_or([0.0; 2], |o| o.command_m),
            belief,
            stats: Stats::default(),
            tether_rows: Vec::new(),
        })
    }

    /// The controller's outputs of the last tick (`None` without controller).
    pub fn last_outputs(&self) -> Option<&tst_controller::Outputs> {
        self.last_outputs.as_ref()
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The device handles (for a policy that drives them).
    pub fn devices(&self) -> &Devices {
        &self.devices
    }

    /// The full model the loop sees (parameters, discrete state, commands).
    pub fn model(&self) -> &Model {
        self.truth.model()
    }

    /// The full 3-D state at the current time.
    pub fn state(&self) -> &StateVec {
        self.truth.state()
    }

    /// The tether's shape and end loads now (a lumped tether; `None` when massless).
    pub fn tether_shape(&self) -> Option<crate::lumped::TetherShape> {
        self.truth.tether_shape()
    }

    /// [J] the lumped model's total energy now (`None` unless the tether is lumped).
    pub fn lumped_energy_j(&self) -> Option<f64> {
        self.truth.lumped_energy_j()
    }

    /// Replace the state at the current time (a perturbation; a simplified model takes
    /// its projection).
    pub fn set_state(&mut self, y: StateVec) {
        self.truth.set_state(self.t, y);
    }

    /// [s] the current time.
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// Number of control ticks in the run (rows are one more: both ends).
    pub fn n_ticks(&self) -> u64 {
        self.n_ticks
    }

    /// Has the run reached its end?
    pub fn finished(&self) -> bool {
        self.tick > self.n_ticks
    }

    fn decide(&mut self, debris: &DebrisTruth) -> Result<Decision, SimError> {
        let tug_offset_m = self.tug_offset_cmd_m;
        let Some(runner) = self.flight.as_mut() else {
            return Ok(Decision {
                commands: Commands {
                    reel_rate_m_s: 0.0,
                    offset_m: [0.0; 2],
                    tug_offset_m,
                },
                mode: "hold",
                est_w2: [f64::NAN; 3],
                est_q2: [f64::NAN; 4],
                est_j: [f64::NAN; 6],
                faults: Default::default(),
                command: ("", ""),
            });
        };
        // the next telecommand due rides on this tick (one per tick)
        if let Some(c) = self.commands.get(self.next_command) {
            if c.t_s <= self.t + 1e-9 {
                runner.command(c.telecommand());
                self.next_command += 1;
            }
        }
        // every flight computer is handed the truth; only the oracle reads it
        let out = match runner.tick_with_truth(debris) {
            Ok(o) => o,
            Err(e) => return Err(SimError::FlightComputer(e)),
        };
        self.last_outputs = Some(out);
        // the drives act on what they accepted, which is what the telemetry reports
        let applied = self.bench.borrow().commands;
        Ok(Decision {
            commands: Commands {
                reel_rate_m_s: applied.reel_rate_m_s,
                offset_m: applied.offset_m,
                tug_offset_m,
            },
            mode: out.mode.as_str(),
            est_w2: out.telemetry.omega_b2_est_rad_s.map(f64::from),
            est_q2: out.telemetry.q_nb2_est.map(f64::from),
            est_j: {
                let (j, s) = (
                    out.telemetry.inertia_est_kg_m2,
                    out.telemetry.inertia_sigma_kg_m2,
                );
                [j[0], j[1], j[2], s[0], s[1], s[2]].map(f64::from)
            },
            faults: out.telemetry.faults,
            command: out
                .telemetry
                .command
                .map_or(("", ""), |a| (a.command.as_str(), a.result_str())),
        })
    }

    /// Run one control tick: sense, decide, record, integrate to the next tick.
    /// Returns the telemetry row of this tick.
    pub fn step(&mut self) -> Result<Row, SimError> {
        let t = self.t;
        self.faults.apply_model(t, self.truth.model_mut());
        if self.truth.model().discrete.tether_broken {
            let y = *self.truth.state();
            self.truth.model_mut().sync_modes(&y);
        }
        let shape = self.truth.tether_shape();
        let (m, truth, rho) =
            measure_with(self.truth.model(), t, self.truth.state(), shape.as_ref());
        if let Some(sh) = &shape {
            self.tether_rows.push(TetherRow {
                t,
                tension_tug_n: sh.tension_tug_n,
                tension_debris_n: sh.tension_debris_n,
                tension_max_n: sh.max_tension_n,
                tension_min_n: sh.min_tension_n,
                beads_n_m: sh.beads_n_m[..sh.beads]
                    .iter()
                    .map(|b| [b.x, b.y, b.z])
                    .collect(),
            });
        }
        {
            let mut bench = self.bench.borrow_mut();
            self.faults.apply_clock(t, &mut bench);
            self.faults.apply_devices(t, &mut bench);
            bench.sample(&truth);
            self.faults
                .apply_sensors(t, self.scenario.tick_s(), self.truth.model(), &mut bench);
        }
        let debris = debris_truth(&truth, self.truth.state());
        let d = self.decide(&debris)?;
        self.truth.model_mut().set_commands(d.commands);
        let y = *self.truth.state();
        self.truth.model_mut().sample_adcs(&y);
        let s = State::view(self.truth.state());
        let row = Row {
            t,
            r1_x: s.r1.x,
            r1_y: s.r1.y,
            r1_z: s.r1.z,
            v1_x: s.v1.x,
            v1_y: s.v1.y,
            v1_z: s.v1.z,
            q1_w: s.q1.w,
            q1_x: s.q1.i,
            q1_y: s.q1.j,
            q1_z: s.q1.k,
            w1_x: s.w1.x,
            w1_y: s.w1.y,
            w1_z: s.w1.z,
            r2_x: s.r2.x,
            r2_y: s.r2.y,
            r2_z: s.r2.z,
            v2_x: s.v2.x,
            v2_y: s.v2.y,
            v2_z: s.v2.z,
            q2_w: s.q2.w,
            q2_x: s.q2.i,
            q2_y: s.q2.j,
            q2_z: s.q2.k,
            w2_x: s.w2.x,
            w2_y: s.w2.y,
            w2_z: s.w2.z,
            len: s.len,
            len_rate: s.len_rate,
            off_u: s.offset[0],
            off_v: s.offset[1],
            tension: truth.tension_n,
            mode: d.mode,
            est_w2_x: d.est_w2[0],
            est_w2_y: d.est_w2[1],
            est_w2_z: d.est_w2[2],
            est_q2_w: d.est_q2[0],
            est_q2_x: d.est_q2[1],
            est_q2_y: d.est_q2[2],
            est_q2_z: d.est_q2[3],
            cmd_reel_rate: d.commands.reel_rate_m_s,
            cmd_off_u: d.commands.offset_m[0],
            cmd_off_v: d.commands.offset_m[1],
            est_j_xx: d.est_j[0],
            est_j_yy: d.est_j[1],
            est_j_zz: d.est_j[2],
            est_j_xx_sigma: d.est_j[3],
            est_j_yy_sigma: d.est_j[4],
            est_j_zz_sigma: d.est_j[5],
            w_perp: m.w_perp_rad_s,
            w_par: m.w_par_rad_s,
            anchor_angle_deg: m.anchor_angle_rad.to_degrees(),
            rho,
            separation: m.separation_m,
            e2_x: m.e_b2.x,
            e2_y: m.e_b2.y,
            e2_z: m.e_b2.z,
            faults: d.faults,
            command: d.command.0,
            command_result: d.command.1,
        };
        self.tick += 1;
        if self.tick <= self.n_ticks {
            let t1 = self.tick as f64 * self.scenario.tick_s();
            self.stats += self.truth.advance(self.t, t1)?;
            self.t = t1;
        }
        Ok(row)
    }

    /// Run to the end, calling `progress(tick, n_ticks)` after each tick.
    pub fn run(mut self, mut progress: impl FnMut(u64, u64)) -> Result<RunOutput, SimError> {
        let start = std::time::Instant::now();
        let mut rows = Vec::with_capacity(self.n_ticks as usize + 1);
        while !self.finished() {
            rows.push(self.step()?);
            progress(self.tick, self.n_ticks + 1);
        }
        let wall_s = start.elapsed().as_secs_f64();
        let mut summary = Summary::of(&self.scenario, &self.options, &rows, &self.stats, wall_s);
        summary.controller_belief = self.belief.clone();
        let tether = std::mem::take(&mut self.tether_rows);
        if let (Some(sh), Some(rho)) = (
            self.truth.tether_shape(),
            self.scenario.file.tether.linear_density_kg_m,
        ) {
            let nodes = sh.beads;
            let bead_mass_kg = rho * self.scenario.file.tether.length_m / (nodes + 1) as f64;
            summary.lumped_tether = Some(LumpedTetherSummary::of(
                &tether,
                nodes,
                rho,
                bead_mass_kg,
                self.scenario.tick_s(),
            ));
        }
        Ok(RunOutput {
            rows,
            summary,
            tether,
        })
    }
}
