//! The scenario file as written: every section type, with serde's field names and
//! defaults. Plain data, and the bottom layer of the simulator: it imports nothing of the
//! crate, so any module may take the section it needs from here (`devices` takes
//! [`SensorsSection`], `faults` the [`FaultSpec`]s, `montecarlo` the [`Dispersions`]).

use serde::{Deserialize, Serialize};

/// The scenario file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// short name, used for the default output folder
    pub name: String,
    /// one-line description
    #[serde(default)]
    pub description: String,
    /// [s] simulated duration
    pub duration_s: f64,
    /// which dynamics model integrates the scenario
    #[serde(default)]
    pub model: ModelKind,
    /// integration and control timing
    pub integrator: IntegratorSection,
    /// orbit and gravity
    pub orbit: OrbitSection,
    /// the tug (body 1)
    pub tug: TugSection,
    /// the debris (body 2)
    pub debris: DebrisSection,
    /// the debris-side offset actuator
    pub offset: OffsetSection,
    /// the tether
    pub tether: TetherSection,
    /// the winch
    pub winch: WinchSection,
    /// the simulated sensors
    pub sensors: SensorsSection,
    /// optional rotation of the whole configuration about its centre of mass
    #[serde(default)]
    pub initial: InitialSection,
    /// optional settings of the flight controller that differ from the truth
    #[serde(default)]
    pub controller: Option<ControllerSection>,
    /// injected faults (`[[faults]]`), applied by `crate::faults`
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// operator telecommands (`[[commands]]`), each handed to the flight computer on the
    /// first tick at or after its time
    #[serde(default)]
    pub commands: Vec<CommandSpec>,
    /// Monte Carlo dispersions (`[dispersions]`), drawn by `crate::montecarlo`
    #[serde(default)]
    pub dispersions: Option<Dispersions>,
}

/// `[controller]`: what the flight controller believes about the plant, where it differs
/// from the truth. Every belief field is optional; an absent one is the scenario's own
/// (true, as written) value, and a scenario without any is a run whose controller knows
/// its plant ("plant known" in `summary.json`). The tug's own hardware limits (winch rate,
/// acceleration and stops, offset rate and time constant, the tether's working limit) and
/// the geometry of its offset axes and tether exit are not beliefs: the controller is
/// configured with the scenario's values of those.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// [kg·m²] the controller's nominal debris inertia in `B2` (default: `debris.inertia_kg_m2`)
    #[serde(default)]
    pub nominal_debris_inertia_kg_m2: Option<[[f64; 3]; 3]>,
    /// [kg] believed debris mass (default: `debris.mass_kg`)
    #[serde(default)]
    pub debris_mass_kg: Option<f64>,
    /// [kg] believed tug mass (default: `tug.mass_kg`)
    #[serde(default)]
    pub tug_mass_kg: Option<f64>,
    /// [N] believed tug thrust (default: `tug.thrust.thrust_n`)
    #[serde(default)]
    pub thrust_n: Option<f64>,
    /// [m] believed tether anchor `a2` in `B2` (default: `debris.anchor_b2_m`)
    #[serde(default)]
    pub debris_anchor_b2_m: Option<[f64; 3]>,
    /// [N] believed tether axial stiffness EA (default: `tether.ea_n`)
    #[serde(default)]
    pub tether_ea_n: Option<f64>,
    /// [m] believed nominal (unstretched, deployed) tether length (default: `tether.length_m`)
    #[serde(default)]
    pub tether_length_m: Option<f64>,
    /// [m] believed offset travel per axis `δ_max` (default: `offset.travel_m`)
    #[serde(default)]
    pub offset_travel_m: Option<f64>,
    /// [deg] believed pose attitude noise per axis, 1σ (default:
    /// `sensors.pose.attitude_noise_deg`)
    #[serde(default)]
    pub pose_attitude_noise_deg: Option<f64>,
    /// [m] believed pose position noise per axis, 1σ (default: `sensors.pose.position_noise_m`)
    #[serde(default)]
    pub pose_position_noise_m: Option<f64>,
    /// [N] believed load-cell noise, 1σ (default: `sensors.tension.noise_n`)
    #[serde(default)]
    pub tension_noise_n: Option<f64>,
    /// [deg] believed exit-direction noise per axis, 1σ (default: `sensors.direction.noise_deg`)
    #[serde(default)]
    pub direction_noise_deg: Option<f64>,
    /// [deg] believed tug attitude noise per axis, 1σ (default:
    /// `sensors.tug_attitude.attitude_noise_deg`)
    #[serde(default)]
    pub tug_attitude_noise_deg: Option<f64>,
    /// [-] Safe takes in the slack of a slack or broken tether alone (default true;
    /// `Config::safe_take_up_slack`; false parks the drum in Safe, as before issue 20)
    #[serde(default)]
    pub safe_take_up_slack: Option<bool>,
    /// [m] after an `end-of-burn` telecommand, the deployed length Safe's take-up stops at
    /// (default 30 m; `Config::burn_end_take_up_floor_m`)
    #[serde(default)]
    pub burn_end_take_up_floor_m: Option<f64>,
}

/// The dynamics model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// the precise 3-D two-rigid-body model (SPEC §3)
    #[default]
    Full,
    /// simplified: tug a mass point, debris rigid (SPEC §3.1)
    PointRigid,
    /// simplified: both mass points, the dumbbell (SPEC §3.1)
    PointPoint,
    /// simplified: both rigid, all motion in the orbital plane (SPEC §3.1)
    Planar,
}

/// Integrator choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// fixed-step RK4, `substeps` per control tick
    Rk4,
    /// Dormand–Prince 5(4) with error control
    Adaptive,
}

/// `[integrator]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// `rk4` or `adaptive`
    pub kind: IntegratorKind,
    /// [s] control tick (the controller's period; the simulation pauses there)
    pub tick_s: f64,
    /// [-] RK4 sub-steps per tick
    pub substeps: u32,
    /// [-] adaptive relative tolerance
    pub rtol: f64,
    /// [-] adaptive absolute tolerance
    pub atol: f64,
}

/// `[orbit]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSection {
    /// [m³/s²] gravitational parameter (0: free space, the centre of mass starts at the origin)
    pub mu_m3_s2: f64,
    /// [km] circular-orbit altitude above the equatorial radius
    pub altitude_km: f64,
    /// [deg] inclination
    pub inclination_deg: f64,
    /// [deg] right ascension of the ascending node
    pub raan_deg: f64,
    /// [deg] argument of latitude of the centre of mass at t = 0
    pub arg_latitude_deg: f64,
    /// [-] include Earth's J2
    pub j2: bool,
    /// [-] include the gravity-gradient torques
    pub gravity_gradient: bool,
}

/// `[tug]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TugSection {
    /// [kg] mass
    pub mass_kg: f64,
    /// [kg·m²] inertia about the centre of mass in `B1`
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// [m] tether exit `a1` in `B1`
    pub anchor_b1_m: [f64; 3],
    /// [deg] initial attitude relative to nominal: z-y-x (yaw, pitch, roll) about body axes
    #[serde(default)]
    pub initial_tilt_deg: [f64; 3],
    /// [deg/s] initial rate relative to `O`, in `B1`
    #[serde(default)]
    pub initial_rate_deg_s: [f64; 3],
    /// thrust
    pub thrust: ThrustSection,
    /// the tug's own attitude control
    pub adcs: AdcsSection,
    /// optional tug-side offset of the tether exit
    #[serde(default)]
    pub offset: Option<TugOffsetSection>,
}

/// `[tug.thrust]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrustSection {
    /// [N] thrust outside the schedule's segments
    pub thrust_n: f64,
    /// [-] thrust direction in `B1` (through the centre of mass)
    pub axis_b1: [f64; 3],
    /// segments overriding `thrust_n`
    #[serde(default)]
    pub schedule: Vec<ThrustSegmentSection>,
}

/// One `[[tug.thrust.schedule]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrustSegmentSection {
    /// [s] start
    pub start_s: f64,
    /// [s] end
    pub end_s: f64,
    /// [N] thrust (at `start_s`, when the segment ramps)
    pub thrust_n: f64,
    /// [N] thrust at `end_s`: the segment ramps linearly from `thrust_n` to it (absent:
    /// constant `thrust_n`). A shaped end of the burn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_thrust_n: Option<f64>,
}

/// `[tug.adcs]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdcsSection {
    /// [-] ADCS on
    pub enabled: bool,
    /// [N·m] proportional gain on `2 q_e,vec`
    pub kp_n_m: f64,
    /// [N·m·s] rate gain
    pub kd_n_m_s: f64,
    /// [N·m] per-axis torque limit
    pub max_torque_n_m: f64,
}

/// `[tug.offset]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TugOffsetSection {
    /// [-] `fixed` or `actuated`
    pub actuated: bool,
    /// [-] the two columns of `M1` in `B1`
    pub axes_b1: [[f64; 3]; 2],
    /// [m] initial (fixed: permanent) offset
    pub initial_m: [f64; 2],
    /// [m] constant command (actuated only)
    #[serde(default)]
    pub command_m: [f64; 2],
    /// [m] travel per axis
    pub travel_m: f64,
    /// [m/s] rate limit per axis
    pub max_rate_m_s: f64,
    /// [s] servo time constant
    pub tau_s: f64,
}

/// `[debris]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DebrisSection {
    /// [kg] mass
    pub mass_kg: f64,
    /// [kg·m²] inertia about the centre of mass in `B2`
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// [m] tether anchor `a2` in `B2` (offset zero)
    pub anchor_b2_m: [f64; 3],
    /// [deg] initial attitude relative to nominal: z-y-x (yaw, pitch, roll) about body axes
    #[serde(default)]
    pub initial_tilt_deg: [f64; 3],
    /// [deg/s] initial rate relative to `O`, in `B2`
    pub initial_rate_deg_s: [f64; 3],
}

/// `[offset]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetSection {
    /// [-] the two columns of `M2` in `B2`
    pub axes_b2: [[f64; 3]; 2],
    /// [m] travel per axis `δ_max`
    pub travel_m: f64,
    /// [m/s] rate limit per axis `v_off`
    pub max_rate_m_s: f64,
    /// [s] servo time constant `τ_off`
    pub tau_s: f64,
}

/// `[tether]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherSection {
    /// [m] unstretched deployed length at t = 0
    pub length_m: f64,
    /// [N] axial stiffness EA
    pub ea_n: f64,
    /// [N·s] strain-rate damping C
    pub damping_n_s: f64,
    /// [N] break load
    pub break_n: f64,
    /// [N] working limit (the controller keeps tension below it)
    pub working_limit_n: f64,
    /// [-] start slack instead of at the static stretch (the anchors this far inside `l`)
    #[serde(default)]
    pub initial_slack_m: f64,
    /// `massless` (default: SPEC §3) or `lumped` (point masses and axial segments,
    /// full model only; docs/model.md)
    #[serde(default, skip_serializing_if = "TetherModel::is_massless")]
    pub model: TetherModel,
    /// [-] lumped tether: number of point masses (beads) between the two bodies
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<u32>,
    /// [kg/m] lumped tether: mass per unit unstretched length
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_density_kg_m: Option<f64>,
}

/// How the tether is modelled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TetherModel {
    /// massless, quasi-static Kelvin–Voigt tether (SPEC §3)
    #[default]
    Massless,
    /// lumped masses joined by axial Kelvin–Voigt segments (issue 21)
    Lumped,
}

impl TetherModel {
    /// Is it the massless tether (the default, not written out)?
    pub fn is_massless(&self) -> bool {
        *self == Self::Massless
    }
}

/// `[winch]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WinchSection {
    /// [m/s] reel-rate limit
    pub max_rate_m_s: f64,
    /// [m/s²] reel-acceleration limit
    pub max_accel_m_s2: f64,
    /// [m] minimum length (hard stop)
    pub min_length_m: f64,
    /// [m] maximum length (hard stop)
    pub max_length_m: f64,
    /// [s] rate-loop time constant
    pub tau_s: f64,
}

/// `[initial]`: a rigid rotation of the whole configuration about its centre of mass.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// [deg/s] rate of the whole configuration relative to `O`, in `O`
    #[serde(default)]
    pub system_rate_deg_s: [f64; 3],
}

/// `[sensors]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSection {
    /// relative-pose sensor
    pub pose: PoseSensorSection,
    /// load cell
    pub tension: TensionSensorSection,
    /// tether exit direction
    pub direction: DirectionSensorSection,
    /// tug ADCS attitude solution
    pub tug_attitude: TugAttitudeSensorSection,
    /// winch encoder
    pub winch: WinchSensorSection,
    /// offset stage readback
    pub offset: OffsetSensorSection,
}

/// Sampling common to every sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// [Hz] sample rate (at most the control rate; samples fall on control ticks)
    pub rate_hz: f64,
    /// [s] delay from sampling to availability
    pub latency_s: f64,
    /// [-] probability that a sample is lost
    pub dropout_probability: f64,
}

/// `[sensors.pose]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSensorSection {
    /// sampling
    #[serde(flatten)]
    pub sampling: Sampling,
    /// [deg] attitude noise per axis, 1σ
    pub attitude_noise_deg: f64,
    /// [deg] attitude bias per axis
    #[serde(default)]
    pub attitude_bias_deg: [f64; 3],
    /// [m] position noise per axis, 1σ
    pub position_noise_m: f64,
}

/// `[sensors.tension]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensionSensorSection {
    /// sampling
    #[serde(flatten)]
    pub sampling: Sampling,
    /// [N] noise, 1σ
    pub noise_n: f64,
    /// [N] bias
    #[serde(default)]
    pub bias_n: f64,
    /// [N] quantisation step (0: none)
    pub quantum_n: f64,
}

/// `[sensors.direction]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionSensorSection {
    /// sampling
    #[serde(flatten)]
    pub sampling: Sampling,
    /// [deg] angle noise per axis, 1σ
    pub noise_deg: f64,
    /// [N] below this tension the sensor flags its reading invalid (slack tether)
    pub min_tension_n: f64,
}

/// `[sensors.tug_attitude]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TugAttitudeSensorSection {
    /// sampling
    #[serde(flatten)]
    pub sampling: Sampling,
    /// [deg] attitude noise per axis, 1σ
    pub attitude_noise_deg: f64,
    /// [deg/s] rate noise per axis, 1σ
    pub rate_noise_deg_s: f64,
}

/// `[sensors.winch]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WinchSensorSection {
    /// [m] length quantisation (encoder resolution)
    pub length_quantum_m: f64,
    /// [m/s] rate noise, 1σ
    pub rate_noise_m_s: f64,
}

/// `[sensors.offset]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetSensorSection {
    /// [m] position quantisation (step size)
    pub quantum_m: f64,
}

// ---------------------------------------------------------------------------------------
// Fault injection (`[[faults]]`)
// ---------------------------------------------------------------------------------------

/// Which fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// the relative-pose sensor produces no new sample
    PoseDropout,
    /// a `fraction` of pose samples are wild (random attitude, position metres off)
    PoseOutliers,
    /// the tug attitude solution stops updating (stale: old timestamp, old values)
    TugAttitudeFrozen,
    /// every float field of `sensor` becomes `value` (NaN, inf, -inf)
    NonFinite,
    /// the load cell reads `factor` times the true tension
    TensionBias,
    /// the load cell keeps reporting the value it had at the start (fresh timestamps)
    TensionStuck,
    /// the winch drum jams: the reel rate goes to zero whatever the command
    WinchStall,
    /// the winch ignores commands and runs at `rate_m_s`
    WinchRunaway,
    /// both offset axes stick where they are
    OffsetStuck,
    /// offset axis `axis` (0 = u, 1 = v) sticks where it is
    OffsetAxisDead,
    /// the tug thrust is multiplied by `factor` (0: a thrust cut, the slack event; 5: a snatch load)
    ThrustScale,
    /// the tether breaks at `start_s` (permanent)
    TetherBreak,
    /// the on-board time base jumps by `jump_s` (negative: backwards) at `start_s` (permanent)
    ClockJump,
    /// the on-board time base (clock and every timestamp) stops for `duration_s`, then runs
    /// on from the frozen value
    ClockFreeze,
    /// every pose sample taken while active reaches the controller `latency_s` later than
    /// the sensor's own latency (its timestamp still the image time)
    PoseLag,
    /// the offset stage reports it has lost its home
    OffsetNotHomed,
    /// the winch drive accepts commands and ignores them: the drum keeps the command it
    /// held, and no flag is raised
    WinchIgnoresCommands,
    /// command writes to `device` fail with an error (the device keeps its command)
    WriteError,
}

/// A drive a `write-error` fault makes refuse its commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeviceName {
    /// the winch drive
    Winch,
    /// the offset stage
    Offset,
}

/// A sensor that a non-finite fault corrupts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorName {
    /// relative pose
    Pose,
    /// load cell
    Tension,
    /// tether exit direction
    Direction,
    /// tug ADCS solution
    TugAttitude,
    /// winch readback
    Winch,
    /// offset readback
    Offset,
}

/// A non-finite value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BadValue {
    /// NaN
    Nan,
    /// +∞
    Inf,
    /// −∞
    NegInf,
}

impl BadValue {
    /// The value in single precision, as a device reports it.
    pub fn f32(self) -> f32 {
        match self {
            Self::Nan => f32::NAN,
            Self::Inf => f32::INFINITY,
            Self::NegInf => f32::NEG_INFINITY,
        }
    }
}

/// One `[[commands]]` entry: an operator's telecommand (`tst_controller::Telecommand`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// [s] when it is sent (it rides on the first tick at or after this time)
    pub t_s: f64,
    /// which command
    pub kind: CommandKind,
    /// [s] the budget (`set-precheck-budget` only)
    #[serde(default)]
    pub budget_s: Option<f64>,
}

/// The telecommands a scenario can send.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CommandKind {
    /// clear a latched Safe
    ClearSafeLatch,
    /// go to Safe, latched
    AbortToSafe,
    /// hold in Standby
    HoldStandby,
    /// end the hold
    ArmDetumble,
    /// set the pre-check's budget (`budget_s`)
    SetPrecheckBudget,
    /// the burn has ended for good: Safe, latched, slack taken up to the floor
    EndOfBurn,
}

impl CommandSpec {
    /// The controller's telecommand.
    pub fn telecommand(&self) -> tst_controller::Telecommand {
        use tst_controller::Telecommand as T;
        match self.kind {
            CommandKind::ClearSafeLatch => T::ClearSafeLatch,
            CommandKind::AbortToSafe => T::AbortToSafe,
            CommandKind::HoldStandby => T::HoldStandby,
            CommandKind::ArmDetumble => T::ArmDetumble,
            CommandKind::EndOfBurn => T::EndOfBurn,
            CommandKind::SetPrecheckBudget => T::SetPrecheckBudget {
                budget_s: self.budget_s.unwrap_or(f64::NAN) as f32,
            },
        }
    }
}

/// One `[[faults]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// which fault
    pub kind: FaultKind,
    /// [s] start time
    pub start_s: f64,
    /// [s] duration (absent: to the end of the run)
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// [-] fraction of samples affected (`pose-outliers`)
    #[serde(default)]
    pub fraction: Option<f64>,
    /// [-] multiplier (`tension-bias`, `thrust-scale`)
    #[serde(default)]
    pub factor: Option<f64>,
    /// [m/s] runaway reel rate (`winch-runaway`)
    #[serde(default)]
    pub rate_m_s: Option<f64>,
    /// [-] axis index (`offset-axis-dead`)
    #[serde(default)]
    pub axis: Option<u8>,
    /// which sensor (`non-finite`)
    #[serde(default)]
    pub sensor: Option<SensorName>,
    /// which value (`non-finite`)
    #[serde(default)]
    pub value: Option<BadValue>,
    /// [s] time-base jump (`clock-jump`)
    #[serde(default)]
    pub jump_s: Option<f64>,
    /// [s] extra latency of every pose sample (`pose-lag`)
    #[serde(default)]
    pub latency_s: Option<f64>,
    /// which drive (`write-error`)
    #[serde(default)]
    pub device: Option<DeviceName>,
}

impl FaultSpec {
    /// Is the fault active at `t`?
    pub fn active(&self, t: f64) -> bool {
        t + 1e-9 >= self.start_s && self.duration_s.is_none_or(|d| t + 1e-9 < self.start_s + d)
    }
}

// ---------------------------------------------------------------------------------------
// Monte Carlo dispersions (`[dispersions]`)
// ---------------------------------------------------------------------------------------

/// `[dispersions]`: how each run departs from the scenario as written. Every entry is
/// optional and zero by default; all draws are uniform in the stated interval.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersions {
    /// [-] each principal (diagonal) debris moment is scaled by `1 + u·f`, `u ∈ [−1, 1]`
    #[serde(default)]
    pub inertia_fraction: f64,
    /// [kg·m²] each debris product of inertia moves by `u·this` (kept symmetric)
    #[serde(default)]
    pub products_of_inertia_kg_m2: f64,
    /// [-] the initial debris rate magnitude is scaled by `1 + u·f`
    #[serde(default)]
    pub rate_magnitude_fraction: f64,
    /// [deg] the initial debris rate is turned by an angle in `[0, this]` about a random
    /// axis perpendicular to it
    #[serde(default)]
    pub rate_direction_deg: f64,
    /// [-] every sensor noise level (1σ) is scaled by one common factor `1 + u·f`
    #[serde(default)]
    pub sensor_noise_fraction: f64,
    /// [-] the tug thrust is scaled by `1 + u·f`
    #[serde(default)]
    pub thrust_fraction: f64,
    /// [-] the offset travel `δ_max` is scaled by `1 + u·f`
    #[serde(default)]
    pub offset_travel_fraction: f64,
    /// [-] the tether stiffness EA is scaled by `1 + u·f`
    #[serde(default)]
    pub tether_stiffness_fraction: f64,
}
