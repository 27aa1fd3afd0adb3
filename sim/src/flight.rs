//! The flight controller in the loop: `tst-controller` configured from a scenario and run
//! through its own HAL runner against the simulated devices (software in the loop); the
//! policies a run can fly; and [`flight_computer`], the one place that builds the flight
//! computer of a policy (for the oracle policy [`Policy::OffsetReelTruth`], an
//! [`OracleRunner`] that hands the laws the true debris state).

use serde::Serialize;
use tst_controller::{
    Config, ConfigError, Controller, DebrisTruth, Outputs, Runner, RunnerDevices as CtlDevices,
    Telecommand,
};

use crate::devices::{
    Devices, SimClock, SimDirectionSensor, SimOffsetActuator, SimPoseSensor, SimTensionSensor,
    SimTugAttitude, SimWinch,
};
use crate::scenario::{ControllerSection, Scenario, ScenarioFile};

/// Who commands the winch and the offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// length and offset held: the uncontrolled case
    Hold,
    /// the flight controller with the offset held at zero (tether length only)
    ReelOnly,
    /// the flight controller: offset and reel laws together
    OffsetReel,
    /// the oracle: the offset and reel laws of [`Policy::OffsetReel`] fed by the true
    /// debris attitude and rate instead of the estimator's (what estimation costs)
    OffsetReelTruth,
}

impl Policy {
    /// Name as on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::ReelOnly => "reel-only",
            Self::OffsetReel => "offset-reel",
            Self::OffsetReelTruth => "offset-reel-truth",
        }
    }

    /// Whether the flight controller flies this policy, and with the offset law on:
    /// `None` for [`Policy::Hold`].
    pub fn offset_enabled(self) -> Option<bool> {
        match self {
            Self::Hold => None,
            Self::ReelOnly => Some(false),
            Self::OffsetReel | Self::OffsetReelTruth => Some(true),
        }
    }

    /// Whether the laws see the true debris state instead of the estimate.
    pub fn oracle(self) -> bool {
        matches!(self, Self::OffsetReelTruth)
    }
}

/// The controller's runner over the simulated devices.
pub type SimRunner = Runner<
    SimClock,
    SimTugAttitude,
    SimPoseSensor,
    SimTensionSensor,
    SimDirectionSensor,
    SimWinch,
    SimOffsetActuator,
>;

fn f32_3(a: &[f64; 3]) -> [f32; 3] {
    a.map(|v| v as f32)
}

/// The plant quantities the flight controller is configured with, or the truth's values
/// of the same quantities, in the scenario's units. Each is a `[controller]` belief
/// ([`ControllerSection`]); the hardware limits of the tug are not (they come from the
/// scenario, see [`controller_config`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plant {
    /// [kg] debris mass
    pub debris_mass_kg: f64,
    /// [kg·m²] debris inertia in `B2`
    pub debris_inertia_kg_m2: [[f64; 3]; 3],
    /// [kg] tug mass
    pub tug_mass_kg: f64,
    /// [N] tug thrust
    pub thrust_n: f64,
    /// [m] tether anchor `a2` in `B2`
    pub debris_anchor_b2_m: [f64; 3],
    /// [N] tether axial stiffness EA
    pub tether_ea_n: f64,
    /// [m] nominal (unstretched, deployed) tether length
    pub tether_length_m: f64,
    /// [m] offset travel per axis
    pub offset_travel_m: f64,
    /// [deg] pose attitude noise per axis, 1σ
    pub pose_attitude_noise_deg: f64,
    /// [m] pose position noise per axis, 1σ
    pub pose_position_noise_m: f64,
    /// [N] load-cell noise, 1σ
    pub tension_noise_n: f64,
    /// [deg] exit-direction noise per axis, 1σ
    pub direction_noise_deg: f64,
    /// [deg] tug attitude noise per axis, 1σ
    pub tug_attitude_noise_deg: f64,
}

impl Plant {
    /// The scenario's own values: the truth as written.
    pub fn truth(f: &ScenarioFile) -> Plant {
        let s = &f.sensors;
        Plant {
            debris_mass_kg: f.debris.mass_kg,
            debris_inertia_kg_m2: f.debris.inertia_kg_m2,
            tug_mass_kg: f.tug.mass_kg,
            thrust_n: f.tug.thrust.thrust_n,
            debris_anchor_b2_m: f.debris.anchor_b2_m,
            tether_ea_n: f.tether.ea_n,
            tether_length_m: f.tether.length_m,
            offset_travel_m: f.offset.travel_m,
            pose_attitude_noise_deg: s.pose.attitude_noise_deg,
            pose_position_noise_m: s.pose.position_noise_m,
            tension_noise_n: s.tension.noise_n,
            direction_noise_deg: s.direction.noise_deg,
            tug_attitude_noise_deg: s.tug_attitude.attitude_noise_deg,
        }
    }

    /// What the controller of the scenario believes: each `[controller]` belief the
    /// scenario sets, the truth's value ([`Plant::truth`]) for every other.
    pub fn believed(f: &ScenarioFile) -> Plant {
        let t = Plant::truth(f);
        let Some(c) = &f.controller else {
            return t;
        };
        Plant {
            debris_mass_kg: c.debris_mass_kg.unwrap_or(t.debris_mass_kg),
            debris_inertia_kg_m2: c
                .nominal_debris_inertia_kg_m2
                .unwrap_or(t.debris_inertia_kg_m2),
            tug_mass_kg: c.tug_mass_kg.unwrap_or(t.tug_mass_kg),
            thrust_n: c.thrust_n.unwrap_or(t.thrust_n),
            debris_anchor_b2_m: c.debris_anchor_b2_m.unwrap_or(t.debris_anchor_b2_m),
            tether_ea_n: c.tether_ea_n.unwrap_or(t.tether_ea_n),
            tether_length_m: c.tether_length_m.unwrap_or(t.tether_length_m),
            offset_travel_m: c.offset_travel_m.unwrap_or(t.offset_travel_m),
            pose_attitude_noise_deg: c
                .pose_attitude_noise_deg
                .unwrap_or(t.pose_attitude_noise_deg),
            pose_position_noise_m: c.pose_position_noise_m.unwrap_or(t.pose_position_noise_m),
            tension_noise_n: c.tension_noise_n.unwrap_or(t.tension_noise_n),
            direction_noise_deg: c.direction_noise_deg.unwrap_or(t.direction_noise_deg),
            tug_attitude_noise_deg: c.tug_attitude_noise_deg.unwrap_or(t.tug_attitude_noise_deg),
        }
    }

    /// `base` with every belief set to this plant's values (its other keys kept): the
    /// inverse of [`Plant::believed`], which gives `self` back from any scenario carrying
    /// the section.
    pub fn as_controller_section(&self, base: ControllerSection) -> ControllerSection {
        ControllerSection {
            nominal_debris_inertia_kg_m2: Some(self.debris_inertia_kg_m2),
            debris_mass_kg: Some(self.debris_mass_kg),
            tug_mass_kg: Some(self.tug_mass_kg),
            thrust_n: Some(self.thrust_n),
            debris_anchor_b2_m: Some(self.debris_anchor_b2_m),
            tether_ea_n: Some(self.tether_ea_n),
            tether_length_m: Some(self.tether_length_m),
            offset_travel_m: Some(self.offset_travel_m),
            pose_attitude_noise_deg: Some(self.pose_attitude_noise_deg),
            pose_position_noise_m: Some(self.pose_position_noise_m),
            tension_noise_n: Some(self.tension_noise_n),
            direction_noise_deg: Some(self.direction_noise_deg),
            tug_attitude_noise_deg: Some(self.tug_attitude_noise_deg),
            ..base
        }
    }

    /// The names of the quantities whose values differ between `self` and `other`.
    pub fn differences(&self, other: &Plant) -> Vec<&'static str> {
        let mut d = Vec::new();
        let mut check = |name: &'static str, same: bool| {
            if !same {
                d.push(name);
            }
        };
        check(
            "debris_mass_kg",
            self.debris_mass_kg == other.debris_mass_kg,
        );
        check(
            "debris_inertia_kg_m2",
            self.debris_inertia_kg_m2 == other.debris_inertia_kg_m2,
        );
        check("tug_mass_kg", self.tug_mass_kg == other.tug_mass_kg);
        check("thrust_n", self.thrust_n == other.thrust_n);
        check(
            "debris_anchor_b2_m",
            self.debris_anchor_b2_m == other.debris_anchor_b2_m,
        );
        check("tether_ea_n", self.tether_ea_n == other.tether_ea_n);
        check(
            "tether_length_m",
            self.tether_length_m == other.tether_length_m,
        );
        check(
            "offset_travel_m",
            self.offset_travel_m == other.offset_travel_m,
        );
        check(
            "pose_attitude_noise_deg",
            self.pose_attitude_noise_deg == other.pose_attitude_noise_deg,
        );
        check(
            "pose_position_noise_m",
            self.pose_position_noise_m == other.pose_position_noise_m,
        );
        check(
            "tension_noise_n",
            self.tension_noise_n == other.tension_noise_n,
        );
        check(
            "direction_noise_deg",
            self.direction_noise_deg == other.direction_noise_deg,
        );
        check(
            "tug_attitude_noise_deg",
            self.tug_attitude_noise_deg == other.tug_attitude_noise_deg,
        );
        d
    }
}

/// What the flight controller of a run believed about the plant (`summary.json`,
/// `controller_belief`), set beside the truth the run simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerBelief {
    /// the believed plant
    #[serde(flatten)]
    pub plant: Plant,
    /// [-] every believed quantity equals the truth the run simulated ("plant known")
    pub plant_known: bool,
    /// the believed quantities that differ from the truth (empty when the plant is known)
    pub differs_from_truth: Vec<&'static str>,
}

impl ControllerBelief {
    /// The belief of a controller configured from `nominal` ([`controller_config`]) flying
    /// the truth `truth` (the same scenario for a single run; a dispersed one for a Monte
    /// Carlo run).
    pub fn of(truth: &Scenario, nominal: &Scenario) -> ControllerBelief {
        let plant = Plant::believed(&nominal.file);
        let differs_from_truth = plant.differences(&Plant::truth(&truth.file));
        ControllerBelief {
            plant_known: differs_from_truth.is_empty(),
            differs_from_truth,
            plant,
        }
    }

    /// One line for a terminal: "plant known", or "plant believed: …" with the believed
    /// values that differ from the truth.
    pub fn line(&self) -> String {
        if self.plant_known {
            return "plant known (the controller is configured with the simulated plant)".into();
        }
        let p = &self.plant;
        let j = &p.debris_inertia_kg_m2;
        let parts: Vec<String> = self
            .differs_from_truth
            .iter()
            .map(|&name| match name {
                "debris_mass_kg" => format!("debris mass {} kg", p.debris_mass_kg),
                "debris_inertia_kg_m2" => format!(
                    "debris inertia diag ({}, {}, {}) kg·m²",
                    j[0][0], j[1][1], j[2][2]
                ),
                "tug_mass_kg" => format!("tug mass {} kg", p.tug_mass_kg),
                "thrust_n" => format!("thrust {} N", p.thrust_n),
                "debris_anchor_b2_m" => format!("anchor {:?} m", p.debris_anchor_b2_m),
                "tether_ea_n" => format!("EA {} N", p.tether_ea_n),
                "tether_length_m" => format!("tether length {} m", p.tether_length_m),
                "offset_travel_m" => format!("offset travel {} m", p.offset_travel_m),
                "pose_attitude_noise_deg" => {
                    format!("pose attitude noise {}°", p.pose_attitude_noise_deg)
                }
                "pose_position_noise_m" => {
                    format!("pose position noise {} m", p.pose_position_noise_m)
                }
                "tension_noise_n" => format!("tension noise {} N", p.tension_noise_n),
                "direction_noise_deg" => format!("direction noise {}°", p.direction_noise_deg),
                "tug_attitude_noise_deg" => {
                    format!("tug attitude noise {}°", p.tug_attitude_noise_deg)
                }
                other => other.to_string(),
            })
            .collect();
        format!(
            "plant believed: {} (apart from the simulated truth)",
            parts.join(", ")
        )
    }
}

/// The controller configuration for a scenario: the flight defaults, with the physical
/// parameters, limits and sensor characteristics a mission team would load for this
/// tug and this debris. The plant quantities are the controller's *beliefs*
/// ([`Plant::believed`]: the scenario's `[controller]` section where it sets them, the
/// scenario's own values elsewhere). The tug's hardware (winch rate, acceleration, stops
/// and time constant, offset rate and time constant, offset axes, tether exit, the
/// tether's working limit and the pose sample period) is its own and known: those come
/// from the scenario as written.
pub fn controller_config(scenario: &Scenario, offset_enabled: bool) -> Config {
    let f = &scenario.file;
    let b = Plant::believed(f);
    let mut c = Config::scenario_of_record();
    c.tick_s = f.integrator.tick_s as f32;
    c.debris_inertia_b2_kg_m2 = b.debris_inertia_kg_m2.map(|r| f32_3(&r));
    if let Some(on) = f.controller.as_ref().and_then(|c| c.safe_take_up_slack) {
        c.safe_take_up_slack = on;
    }
    if let Some(floor_m) = f
        .controller
        .as_ref()
        .and_then(|c| c.burn_end_take_up_floor_m)
    {
        c.burn_end_take_up_floor_m = floor_m as f32;
    }
    c.debris_mass_kg = b.debris_mass_kg as f32;
    c.tug_mass_kg = b.tug_mass_kg as f32;
    c.thrust_n = b.thrust_n as f32;
    c.anchor_a2_b2_m = f32_3(&b.debris_anchor_b2_m);
    c.offset_axis_u_b2 = f32_3(&f.offset.axes_b2[0]);
    c.offset_axis_v_b2 = f32_3(&f.offset.axes_b2[1]);
    c.tug_exit_a1_b1_m = f32_3(&f.tug.anchor_b1_m);
    c.tether_ea_n = b.tether_ea_n as f32;
    c.tether_nominal_length_m = b.tether_length_m as f32;
    c.winch_max_rate_m_s = f.winch.max_rate_m_s as f32;
    c.winch_max_accel_m_s2 = f.winch.max_accel_m_s2 as f32;
    c.winch_min_length_m = f.winch.min_length_m as f32;
    c.winch_max_length_m = f.winch.max_length_m as f32;
    c.winch_time_constant_s = f.winch.tau_s as f32;
    c.offset_travel_m = b.offset_travel_m as f32;
    c.offset_max_rate_m_s = f.offset.max_rate_m_s as f32;
    c.offset_time_constant_s = f.offset.tau_s as f32;
    c.tension_working_limit_n = f.tether.working_limit_n as f32;
    let s = &f.sensors;
    c.pose_attitude_sigma_rad = (b.pose_attitude_noise_deg.to_radians() as f32).max(1e-4);
    c.pose_period_s = (1.0 / s.pose.sampling.rate_hz) as f32;
    c.pose_position_sigma_m = (b.pose_position_noise_m as f32).max(1e-3);
    c.tension_sigma_n = (b.tension_noise_n as f32).max(0.01);
    c.direction_sigma_rad = (b.direction_noise_deg.to_radians() as f32).max(1e-4);
    c.tug_attitude_sigma_rad = (b.tug_attitude_noise_deg.to_radians() as f32).max(1e-5);
    c.offset_enabled = offset_enabled;
    c
}

/// The controller's view of the simulated devices (the struct its runner reads).
pub type SimCtlDevices = CtlDevices<
    SimClock,
    SimTugAttitude,
    SimPoseSensor,
    SimTensionSensor,
    SimDirectionSensor,
    SimWinch,
    SimOffsetActuator,
>;

/// The simulated device handles arranged as the controller's runner reads them.
pub fn ctl_devices(devices: &Devices) -> SimCtlDevices {
    let d = devices.clone();
    CtlDevices {
        clock: d.clock,
        tug: d.tug,
        pose: d.pose,
        tension: d.tension,
        direction: d.direction,
        winch: d.winch,
        offset: d.offset,
    }
}

/// Build the runner for a scenario over the given device handles.
pub fn runner(
    scenario: &Scenario,
    devices: &Devices,
    offset_enabled: bool,
) -> Result<SimRunner, ConfigError> {
    let controller = Controller::new(controller_config(scenario, offset_enabled))?;
    Ok(Runner::new(ctl_devices(devices), controller))
}

/// The flight computer of `policy` over `devices`, configured from the scenario
/// `nominal` (what the mission team loads, which may differ from the truth a run
/// simulates); `None` for [`Policy::Hold`], which commands nothing.
pub fn flight_computer(
    policy: Policy,
    nominal: &Scenario,
    devices: &Devices,
) -> Result<Option<Box<dyn FlightComputer>>, ConfigError> {
    Ok(match policy.offset_enabled() {
        None => None,
        Some(offset) if policy.oracle() => Some(Box::new(OracleRunner::new(runner(
            nominal, devices, offset,
        )?))),
        Some(offset) => Some(Box::new(runner(nominal, devices, offset)?)),
    })
}

/// Why a flight computer could not complete a tick (a lost link, a dead target): any
/// error type, boxed, since each kind of flight computer fails in its own way.
pub type TickError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What closes the loop at each control tick: reads the simulated devices through the HAL
/// traits, decides, and writes the commands back. The SIL runner is one; a
/// processor-in-the-loop bridge that ships the inputs to an emulated target is another.
pub trait FlightComputer {
    /// One control tick; an error stops the run.
    fn tick(&mut self) -> Result<Outputs, TickError>;

    /// One control tick, told the true debris state of this tick (sampled from the model
    /// at the instant the sensors sample). Only the oracle uses it; every other flight
    /// computer ignores it and runs [`FlightComputer::tick`], which is the default.
    fn tick_with_truth(&mut self, truth: &DebrisTruth) -> Result<Outputs, TickError> {
        let _ = truth;
        self.tick()
    }

    /// Queue an operator's telecommand: the next tick's inputs carry it.
    fn command(&mut self, command: Telecommand);
}

impl FlightComputer for SimRunner {
    fn tick(&mut self) -> Result<Outputs, TickError> {
        Ok(Runner::tick(self))
    }

    fn command(&mut self, command: Telecommand) {
        Runner::command(self, command);
    }
}

/// The flight computer of [`Policy::OffsetReelTruth`]: the SIL runner whose laws read
/// the true debris attitude and rate handed to [`FlightComputer::tick_with_truth`]
/// ([`Runner::tick_with_truth`]); the estimator still runs on the sensors. Simulation
/// only: no flight build has the truth.
pub struct OracleRunner {
    runner: SimRunner,
}

impl OracleRunner {
    /// The oracle over `runner`.
    pub fn new(runner: SimRunner) -> Self {
        Self { runner }
    }

    /// The runner inside (its controller, its last inputs).
    pub fn runner(&self) -> &SimRunner {
        &self.runner
    }
}

impl FlightComputer for OracleRunner {
    /// Without the truth the oracle is the plain runner.
    fn tick(&mut self) -> Result<Outputs, TickError> {
        Ok(Runner::tick(&mut self.runner))
    }

    fn tick_with_truth(&mut self, truth: &DebrisTruth) -> Result<Outputs, TickError> {
        Ok(Runner::tick_with_truth(&mut self.runner, Some(truth)))
    }

    fn command(&mut self, command: Telecommand) {
        Runner::command(&mut self.runner, command);
    }
}
