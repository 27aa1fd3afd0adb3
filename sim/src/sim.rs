//! The closed loop: truth model, simulated devices, a policy (the flight controller or a
//! baseline), and the integrator, advanced one control tick at a time.

use std::cell::RefCell;
use std::rc::Rc;

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::devices::{Bench, Devices, Truth};
use crate::integrate::{IntegrationError, Integrator, Stats};
use crate::model::{normalize_quaternions, Commands, Model, OrbitalFrame, State, StateVec};
use crate::scenario::Scenario;
use crate::telemetry::Row;

/// Who commands the winch and the offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// length and offset held: the uncontrolled case
    Hold,
    /// the flight controller with the offset held at zero (tether length only)
    ReelOnly,
    /// the flight controller: offset and reel laws together
    OffsetReel,
}

impl Policy {
    /// Name as on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::ReelOnly => "reel-only",
            Self::OffsetReel => "offset-reel",
        }
    }
}

/// Options of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// seed of every random stream
    pub seed: u64,
    /// who commands the actuators
    pub policy: Policy,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The integrator failed.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrationError),
    /// The flight computer failed (e.g. the processor-in-the-loop link).
    #[error("flight computer: {0}")]
    FlightComputer(String),
    /// The scenario gives the controller an invalid configuration.
    #[error("controller configuration field `{}`: {}", .0.field, .0.reason)]
    ControllerConfig(tst_controller::ConfigError),
}

/// Derived measures of the truth at one instant (SPEC §5, all relative to `O`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// [rad/s] debris rate relative to `O` perpendicular to the tether
    pub w_perp_rad_s: f64,
    /// [rad/s] debris rate relative to `O` along the tether
    pub w_par_rad_s: f64,
    /// [rad] angle between `p2` and `e`
    pub anchor_angle_rad: f64,
    /// [-] `e` in `B2`
    pub e_b2: Vector3<f64>,
    /// [m] centre-of-mass separation
    pub separation_m: f64,
}

/// Compute the SPEC §5 measures and the device truth at state `y`.
pub fn measure(model: &Model, t: f64, y: &StateVec) -> (Measures, Truth, f64) {
    let s = State::view(y);
    let k = model.kinematics(y);
    let frame = OrbitalFrame::of_system(&model.params, y).unwrap_or(OrbitalFrame {
        q_no: UnitQuaternion::identity(),
        omega_on_n: Vector3::zeros(),
    });
    let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
    let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
    let e_b2 = q_nb2.inverse_transform_vector(&k.e_n);
    let w_rel = s.w2 - q_nb2.inverse_transform_vector(&frame.omega_on_n);
    let w_par = w_rel.dot(&e_b2);
    let w_perp = (w_rel - e_b2 * w_par).norm();
    let cosang = (k.p2_b2_m.normalize().dot(&e_b2)).clamp(-1.0, 1.0);
    let m = Measures {
        w_perp_rad_s: w_perp,
        w_par_rad_s: w_par,
        anchor_angle_rad: cosang.acos(),
        e_b2,
        separation_m: (s.r1 - s.r2).norm(),
    };
    let truth = Truth {
        t_s: t,
        q_nb1,
        omega_b1_rad_s: s.w1,
        omega_on_n_rad_s: frame.omega_on_n,
        q_nb2,
        r21_n_m: s.r2 - s.r1,
        e_n: k.e_n,
        tension_n: k.tension_n,
        len_m: s.len,
        len_rate_m_s: s.len_rate,
        offset_m: s.offset,
        at_min_stop: model.discrete.at_min_stop,
        at_max_stop: model.discrete.at_max_stop,
    };
    (m, truth, k.rho_m)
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
}

/// One simulation in progress.
pub struct Simulation {
    scenario: Scenario,
    options: RunOptions,
    /// the truth model
    pub model: Model,
    /// the state
    pub y: StateVec,
    /// [s] time
    pub t: f64,
    tick: u64,
    n_ticks: u64,
    integrator: Integrator,
    bench: Rc<RefCell<Bench>>,
    devices: Devices,
    flight: Option<Box<dyn crate::flight::FlightComputer>>,
    last_outputs: Option<tst_controller::Outputs>,
    faults: crate::faults::FaultInjector,
    /// a simplified model integrated instead of the full one (`model` and `y` then hold its
    /// full-model view: the limit parameters and the equivalent full state)
    reduced: Option<Box<dyn crate::reduced::ReducedTruth>>,
    /// integration counters so far
    pub stats: Stats,
}

impl Simulation {
    /// A simulation of `scenario` at its initial state.
    pub fn new(scenario: &Scenario, options: RunOptions) -> Result<Self, SimError> {
        Self::with_flight_computer(scenario, options, |devices| {
            Ok(match options.policy {
                Policy::Hold => None,
                Policy::ReelOnly | Policy::OffsetReel => Some(Box::new(
                    crate::flight::runner(scenario, devices, options.policy == Policy::OffsetReel)
                        .map_err(SimError::ControllerConfig)?,
                )
                    as Box<dyn crate::flight::FlightComputer>),
            })
        })
    }

    /// A simulation whose loop is closed by the flight computer `make` builds over the
    /// simulated devices (the SIL runner, or a processor-in-the-loop bridge); `None` holds
    /// length and offset.
    pub fn with_flight_computer(
        scenario: &Scenario,
        options: RunOptions,
        make: impl FnOnce(&Devices) -> Result<Option<Box<dyn crate::flight::FlightComputer>>, SimError>,
    ) -> Result<Self, SimError> {
        let reduced = crate::reduced::for_scenario(scenario);
        let mut model = Model::new(
            reduced
                .as_ref()
                .map_or_else(|| scenario.model_params(), |r| r.view_params()),
        );
        let y = reduced
            .as_ref()
            .map_or_else(|| scenario.initial_state(), |r| r.full_state(0.0));
        let bench = Bench::new(scenario, options.seed).shared();
        let devices = Devices::new(&bench);
        let n_ticks = (scenario.file.duration_s / scenario.tick_s()).round() as u64;
        model.sync_modes(&y);
        let flight = make(&devices)?;
        Ok(Self {
            scenario: scenario.clone(),
            options,
            model,
            y,
            t: 0.0,
            tick: 0,
            n_ticks,
            integrator: scenario.integrator(),
            bench,
            devices,
            flight,
            last_outputs: None,
            faults: crate::faults::FaultInjector::new(&scenario.file.faults, options.seed),
            reduced,
            stats: Stats::default(),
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

    /// Number of control ticks in the run (rows are one more: both ends).
    pub fn n_ticks(&self) -> u64 {
        self.n_ticks
    }

    /// Has the run reached its end?
    pub fn finished(&self) -> bool {
        self.tick > self.n_ticks
    }

    fn decide(&mut self) -> Result<Decision, SimError> {
        let tug_offset_m = self
            .scenario
            .file
            .tug
            .offset
            .as_ref()
            .map_or([0.0; 2], |o| o.command_m);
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
            });
        };
        let out = match runner.tick() {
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
        })
    }

    /// Run one control tick: sense, decide, record, integrate to the next tick.
    /// Returns the telemetry row of this tick.
    pub fn step(&mut self) -> Result<Row, SimError> {
        let t = self.t;
        self.faults.apply_model(t, &mut self.model);
        if let Some(r) = self.reduced.as_mut() {
            r.set_discrete(self.model.discrete);
        }
        if self.model.discrete.tether_broken {
            self.model.sync_modes(&self.y);
        }
        let (m, truth, rho) = measure(&self.model, t, &self.y);
        {
            let mut bench = self.bench.borrow_mut();
            self.faults.apply_clock(t, &mut bench);
            bench.sample(&truth);
            self.faults
                .apply_sensors(t, self.scenario.tick_s(), &self.model, &mut bench);
        }
        let d = self.decide()?;
        self.model.set_commands(d.commands);
        let s = State::view(&self.y);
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
            w_perp: m.w_perp_rad_s,
            w_par: m.w_par_rad_s,
            anchor_angle_deg: m.anchor_angle_rad.to_degrees(),
            rho,
            separation: m.separation_m,
            e2_x: m.e_b2.x,
            e2_y: m.e_b2.y,
            e2_z: m.e_b2.z,
        };
        self.tick += 1;
        if self.tick <= self.n_ticks {
            let t1 = self.tick as f64 * self.scenario.tick_s();
            self.advance_to(t1)?;
        }
        Ok(row)
    }

    /// Integrate from the current time to `t1`, stopping at thrust-schedule breakpoints.
    fn advance_to(&mut self, t1: f64) -> Result<(), SimError> {
        if let Some(r) = self.reduced.as_mut() {
            r.set_commands(self.model.commands);
            let mut t0 = self.t;
            loop {
                let b = self
                    .model
                    .params
                    .thrust
                    .breakpoints_in(t0, t1)
                    .fold(t1, f64::min);
                self.stats += r.advance(t0, b)?;
                t0 = b;
                if b >= t1 {
                    break;
                }
            }
            self.y = r.full_state(t1);
            self.model.discrete = r.discrete();
            self.t = t1;
            return Ok(());
        }
        let mut t0 = self.t;
        // the next breakpoint is looked up afresh after each piece (no list is collected:
        // the loop must not allocate); equal breakpoints would only add empty pieces
        loop {
            let b = self
                .model
                .params
                .thrust
                .breakpoints_in(t0, t1)
                .fold(t1, f64::min);
            let st = self
                .integrator
                .advance(&mut self.model, t0, &mut self.y, b)?;
            self.stats += st;
            t0 = b;
            if b >= t1 {
                break;
            }
        }
        normalize_quaternions(&mut self.y);
        self.t = t1;
        Ok(())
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
        let summary = Summary::of(&self.scenario, &self.options, &rows, &self.stats, wall_s);
        Ok(RunOutput { rows, summary })
    }
}

/// The rows and summary of a finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// one row per tick
    pub rows: Vec<Row>,
    /// the summary
    pub summary: Summary,
}

/// `summary.json` (SPEC §6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// scenario name
    pub scenario: String,
    /// policy
    pub policy: Policy,
    /// seed
    pub seed: u64,
    /// integrator kind
    pub integrator: String,
    /// [s] simulated duration
    pub duration_s: f64,
    /// [-] stabilized (SPEC §5: ω⊥ < 0.2 deg/s and anchor angle < 5°, held to the end)
    pub stabilized: bool,
    /// [s] detumble time: the earliest time from which the criterion holds to the end
    pub stabilization_time_s: Option<f64>,
    /// [deg/s] ω⊥ at the end
    pub final_w_perp_deg_s: f64,
    /// [deg/s] ω∥ at the end (the spin along the tether that stays)
    pub final_w_par_deg_s: f64,
    /// [deg] anchor angle at the end
    pub final_anchor_angle_deg: f64,
    /// [deg] largest anchor angle
    pub peak_anchor_angle_deg: f64,
    /// [s] period of the tether direction's `y_B2` component (rotation about `z_B2`)
    pub pendulum_period_about_z_s: Option<f64>,
    /// [s] period of the tether direction's `z_B2` component (rotation about `y_B2`)
    pub pendulum_period_about_y_s: Option<f64>,
    /// [N] peak tension
    pub peak_tension_n: f64,
    /// [N] lowest tension after the first 10 s
    pub min_tension_after_10s_n: f64,
    /// [N] highest tension after the first 10 s
    pub max_tension_after_10s_n: f64,
    /// [s] time slack (zero tension), whole run, at tick resolution
    pub slack_s: f64,
    /// [s] time slack after the first 10 s
    pub slack_after_10s_s: f64,
    /// [m] smallest centre-of-mass separation
    pub min_separation_m: f64,
    /// [m] shortest and longest deployed length
    pub length_range_m: [f64; 2],
    /// [m] largest |offset| on either axis
    pub max_offset_m: f64,
    /// [m/s] largest |reel rate|
    pub max_reel_rate_m_s: f64,
    /// [s] wall time of the run
    pub wall_time_s: f64,
    /// [-] simulated seconds per wall second
    pub real_time_factor: f64,
    /// right-hand-side evaluations
    pub rhs_evals: u64,
    /// accepted integration steps
    pub steps: u64,
    /// located events (slack/taut, stops, break)
    pub events: u64,
    /// final controller mode (`hold` without controller)
    pub final_mode: String,
}

/// Mean period of a signal from its mean-crossings (`None` with fewer than 3).
pub fn crossing_period(t: &[f64], x: &[f64]) -> Option<f64> {
    let n = x.len().min(t.len());
    if n < 3 {
        return None;
    }
    let mean = x.iter().take(n).sum::<f64>() / n as f64;
    let mut crossings = Vec::new();
    for i in 1..n {
        let (a, b) = (x[i - 1] - mean, x[i] - mean);
        if (a < 0.0) != (b < 0.0) && a != b {
            crossings.push(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
        }
    }
    if crossings.len() < 3 {
        return None;
    }
    let span = crossings[crossings.len() - 1] - crossings[0];
    Some(2.0 * span / (crossings.len() - 1) as f64)
}

impl Summary {
    /// Summarise a run.
    pub fn of(
        scenario: &Scenario,
        opts: &RunOptions,
        rows: &[Row],
        stats: &Stats,
        wall_s: f64,
    ) -> Self {
        let w_lim = 0.2f64.to_radians();
        let a_lim = 5.0;
        let mut stab_from: Option<usize> = None;
        for (i, r) in rows.iter().enumerate().rev() {
            if r.w_perp < w_lim && r.anchor_angle_deg < a_lim {
                stab_from = Some(i);
            } else {
                break;
            }
        }
        let tick = scenario.tick_s();
        let after10: Vec<&Row> = rows.iter().filter(|r| r.t >= 10.0).collect();
        let fold =
            |it: &mut dyn Iterator<Item = f64>, init: f64, f: fn(f64, f64) -> f64| it.fold(init, f);
        let last = rows.last().copied().unwrap_or_default();
        let ts: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let ey: Vec<f64> = rows.iter().map(|r| r.e2_y).collect();
        let ez: Vec<f64> = rows.iter().map(|r| r.e2_z).collect();
        let duration = scenario.file.duration_s;
        Self {
            scenario: scenario.name().to_string(),
            policy: opts.policy,
            seed: opts.seed,
            integrator: format!("{:?}", scenario.file.integrator.kind).to_lowercase(),
            duration_s: duration,
            stabilized: stab_from.is_some(),
            stabilization_time_s: stab_from.map(|i| rows[i].t),
            final_w_perp_deg_s: last.w_perp.to_degrees(),
            final_w_par_deg_s: last.w_par.to_degrees(),
            final_anchor_angle_deg: last.anchor_angle_deg,
            peak_anchor_angle_deg: fold(
                &mut rows.iter().map(|r| r.anchor_angle_deg),
                0.0,
                f64::max,
            ),
            pendulum_period_about_z_s: crossing_period(&ts, &ey),
            pendulum_period_about_y_s: crossing_period(&ts, &ez),
            peak_tension_n: fold(&mut rows.iter().map(|r| r.tension), 0.0, f64::max),
            min_tension_after_10s_n: fold(
                &mut after10.iter().map(|r| r.tension),
                f64::INFINITY,
                f64::min,
            ),
            max_tension_after_10s_n: fold(&mut after10.iter().map(|r| r.tension), 0.0, f64::max),
            slack_s: rows.iter().filter(|r| r.tension <= 0.0).count() as f64 * tick,
            slack_after_10s_s: after10.iter().filter(|r| r.tension <= 0.0).count() as f64 * tick,
            min_separation_m: fold(
                &mut rows.iter().map(|r| r.separation),
                f64::INFINITY,
                f64::min,
            ),
            length_range_m: [
                fold(&mut rows.iter().map(|r| r.len), f64::INFINITY, f64::min),
                fold(&mut rows.iter().map(|r| r.len), f64::NEG_INFINITY, f64::max),
            ],
            max_offset_m: fold(
                &mut rows.iter().map(|r| r.off_u.abs().max(r.off_v.abs())),
                0.0,
                f64::max,
            ),
            max_reel_rate_m_s: fold(&mut rows.iter().map(|r| r.len_rate.abs()), 0.0, f64::max),
            wall_time_s: wall_s,
            real_time_factor: if wall_s > 0.0 {
                duration / wall_s
            } else {
                f64::INFINITY
            },
            rhs_evals: stats.rhs_evals,
            steps: stats.steps,
            events: stats.events,
            final_mode: last.mode.to_string(),
        }
    }
}
