//! Scenario files: TOML, deserialised with serde, every field validated at load.
//!
//! A scenario is rejected — never half-loaded, never a panic — when a field has the wrong
//! type, is missing, is unknown, is non-finite or is physically impossible. The error
//! names the field with its full dotted path (`debris.inertia_kg_m2`) and says why.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::integrate::{AdaptiveConfig, DormandPrince, Integrator, Rk4};
use crate::model::gravity::{Gravity, J2_EARTH, R_EARTH_M};
use crate::model::{
    AdcsParams, ModelParams, RigidBody, ServoParams, State, StateVec, TetherParams, ThrustParams,
    ThrustSegment, TugOffset, WinchParams,
};

/// A scenario that failed to load: which field, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("scenario field `{field}`: {reason}")]
pub struct ScenarioError {
    /// dotted path of the offending field (`tether.length_m`; `<file>` for I/O or syntax)
    pub field: String,
    /// why it was rejected
    pub reason: String,
}

impl ScenarioError {
    fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

type R<T> = Result<T, ScenarioError>;

// ---------------------------------------------------------------------------------------
// The file format
// ---------------------------------------------------------------------------------------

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
    /// injected faults (`[[faults]]`), see [`crate::faults`]
    #[serde(default)]
    pub faults: Vec<crate::faults::FaultSpec>,
    /// Monte Carlo dispersions (`[dispersions]`), see [`crate::montecarlo`]
    #[serde(default)]
    pub dispersions: Option<crate::montecarlo::Dispersions>,
}

/// `[controller]`: what the flight controller believes, where it differs from the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// [kg·m²] the controller's nominal debris inertia (default: the true one)
    #[serde(default)]
    pub nominal_debris_inertia_kg_m2: Option<[[f64; 3]; 3]>,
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
    /// [N] thrust
    pub thrust_n: f64,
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
// Loading and validation
// ---------------------------------------------------------------------------------------

/// A validated scenario: the file as written plus everything derived from it.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// the file, as written and validated
    pub file: ScenarioFile,
}

impl Scenario {
    /// Load and validate a scenario file.
    pub fn load(path: &Path) -> R<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ScenarioError::new("<file>", format!("cannot read {}: {e}", path.display()))
        })?;
        Self::from_toml_str(&text)
    }

    /// Parse and validate scenario text.
    pub fn from_toml_str(text: &str) -> R<Self> {
        let de = toml::Deserializer::parse(text).map_err(|e| {
            ScenarioError::new("<file>", format!("TOML syntax: {}", one_line(e.message())))
        })?;
        let file: ScenarioFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let msg = one_line(e.inner().message());
            // serde reports a missing field at its parent; name the field itself
            let field = match missing_field(&msg) {
                Some(name) if path == "." => name.to_string(),
                Some(name) => format!("{path}.{name}"),
                // an unknown empty key (`"" = 1`) has an empty path: name it as TOML writes it
                None if path.is_empty() => "\"\"".to_string(),
                None if path == "." => "<file>".to_string(),
                None => path,
            };
            ScenarioError::new(field, msg)
        })?;
        Self::from_file(file)
    }

    /// Validate an already-deserialised file.
    pub fn from_file(file: ScenarioFile) -> R<Self> {
        validate(&file)?;
        Ok(Self { file })
    }

    /// Short name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// [s] control tick.
    pub fn tick_s(&self) -> f64 {
        self.file.integrator.tick_s
    }

    /// [N] steady towing tension `F m2/(m1+m2)` of the scenario's nominal thrust.
    pub fn nominal_tension_n(&self) -> f64 {
        let f = &self.file;
        f.tug.thrust.thrust_n * f.debris.mass_kg / (f.tug.mass_kg + f.debris.mass_kg)
    }

    /// The integrator the scenario asks for.
    pub fn integrator(&self) -> Integrator {
        let i = &self.file.integrator;
        match i.kind {
            IntegratorKind::Rk4 => Integrator::Rk4(Rk4 {
                max_step_s: i.tick_s / f64::from(i.substeps),
            }),
            IntegratorKind::Adaptive => Integrator::Adaptive(DormandPrince::new(AdaptiveConfig {
                rtol: i.rtol,
                atol: i.atol,
                max_step_s: i.tick_s,
                ..AdaptiveConfig::default()
            })),
        }
    }

    /// The gravity field.
    pub fn gravity(&self) -> Gravity {
        let o = &self.file.orbit;
        Gravity {
            mu_m3_s2: o.mu_m3_s2,
            j2: if o.j2 { J2_EARTH } else { 0.0 },
            r_eq_m: R_EARTH_M,
            gravity_gradient: o.gravity_gradient,
        }
    }

    /// The physical parameters of the truth model.
    pub fn model_params(&self) -> ModelParams {
        let f = &self.file;
        let body = |m: f64, j: &[[f64; 3]; 3]| {
            // validated: symmetric positive definite, hence invertible
            RigidBody::new(m, mat3(j)).unwrap_or(RigidBody {
                mass_kg: m,
                inertia_kg_m2: Matrix3::identity(),
                inertia_inv: Matrix3::identity(),
            })
        };
        let (tug_offset_axes_b1, tug_offset) = match &f.tug.offset {
            None => ([Vector3::y(), Vector3::z()], TugOffset::Fixed),
            Some(o) => (
                [v3(&o.axes_b1[0]), v3(&o.axes_b1[1])],
                if o.actuated {
                    TugOffset::Actuated(ServoParams {
                        tau_s: o.tau_s,
                        max_rate_m_s: o.max_rate_m_s,
                        travel_m: o.travel_m,
                    })
                } else {
                    TugOffset::Fixed
                },
            ),
        };
        let adcs = f.tug.adcs.enabled.then(|| AdcsParams {
            kp_n_m: f.tug.adcs.kp_n_m,
            kd_n_m_s: f.tug.adcs.kd_n_m_s,
            max_torque_n_m: f.tug.adcs.max_torque_n_m,
            q_ob1_target: nominal_q_ob(),
        });
        ModelParams {
            gravity: self.gravity(),
            tug: body(f.tug.mass_kg, &f.tug.inertia_kg_m2),
            debris: body(f.debris.mass_kg, &f.debris.inertia_kg_m2),
            tug_anchor_b1_m: v3(&f.tug.anchor_b1_m),
            tug_offset_axes_b1,
            tug_offset,
            anchor_b2_m: v3(&f.debris.anchor_b2_m),
            offset_axes_b2: [v3(&f.offset.axes_b2[0]), v3(&f.offset.axes_b2[1])],
            offset: ServoParams {
                tau_s: f.offset.tau_s,
                max_rate_m_s: f.offset.max_rate_m_s,
                travel_m: f.offset.travel_m,
            },
            tether: TetherParams {
                ea_n: f.tether.ea_n,
                damping_n_s: f.tether.damping_n_s,
                break_n: f.tether.break_n,
            },
            winch: WinchParams {
                tau_s: f.winch.tau_s,
                max_rate_m_s: f.winch.max_rate_m_s,
                max_accel_m_s2: f.winch.max_accel_m_s2,
                min_length_m: f.winch.min_length_m,
                max_length_m: f.winch.max_length_m,
            },
            thrust: ThrustParams {
                axis_b1: v3(&f.tug.thrust.axis_b1).normalize(),
                default_n: f.tug.thrust.thrust_n,
                schedule: f
                    .tug
                    .thrust
                    .schedule
                    .iter()
                    .map(|s| ThrustSegment {
                        start_s: s.start_s,
                        end_s: s.end_s,
                        thrust_n: s.thrust_n,
                    })
                    .collect(),
            },
            adcs,
        }
    }

    /// The initial state (SPEC §5): centre of mass on the circular orbit, both bodies at
    /// the nominal attitude (`x_B = −y_O`, `z_B = z_O`) times their tilt, the tug ahead
    /// along `−y_O`, the anchor-to-anchor vector along `−y_O` with the static stretch of
    /// the nominal tension (thrust share plus the centripetal load of any system rotation),
    /// both bodies moving with the orbital frame plus their own rates.
    pub fn initial_state(&self) -> StateVec {
        let f = &self.file;
        let o = &f.orbit;
        let (m1, m2) = (f.tug.mass_kg, f.debris.mass_kg);
        let mt = m1 + m2;
        let (rc, vc) = if o.mu_m3_s2 == 0.0 {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            let r = R_EARTH_M + o.altitude_km * 1e3;
            let v = (o.mu_m3_s2 / r).sqrt();
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), o.raan_deg.to_radians())
                * Rotation3::from_axis_angle(&Vector3::x_axis(), o.inclination_deg.to_radians())
                * Rotation3::from_axis_angle(&Vector3::z_axis(), o.arg_latitude_deg.to_radians());
            (
                rot * Vector3::new(r, 0.0, 0.0),
                rot * Vector3::new(0.0, v, 0.0),
            )
        };
        let (q_no, omega_on_n) = match crate::model::OrbitalFrame::from_rv(
            &rc,
            &vc,
            &self.gravity().acceleration(&rc),
        ) {
            Some(fr) => (fr.q_no, fr.omega_on_n),
            None => (UnitQuaternion::identity(), Vector3::zeros()),
        };
        let y_o = q_no * Vector3::y();
        let q_nb1 = q_no * nominal_q_ob() * tilt(&f.tug.initial_tilt_deg);
        let q_nb2 = q_no * nominal_q_ob() * tilt(&f.debris.initial_tilt_deg);
        let omega_sys_n = q_no * v3(&f.initial.system_rate_deg_s).map(f64::to_radians);

        let p1_n = q_nb1 * v3(&f.tug.anchor_b1_m);
        let p2_n = q_nb2 * v3(&f.debris.anchor_b2_m);
        let l0 = f.tether.length_m;
        let span = if f.tether.initial_slack_m > 0.0 {
            l0 - f.tether.initial_slack_m
        } else {
            // nominal tension: thrust share plus the centripetal load of the system rotation
            let m_star = m1 * m2 / mt;
            let w_perp = omega_sys_n - y_o * y_o.dot(&omega_sys_n);
            let t_n = self.nominal_tension_n() + m_star * w_perp.norm_squared() * l0;
            l0 * (1.0 + t_n / f.tether.ea_n)
        };
        // P1 − P2 = −span·y_O ⇒ r1 − r2 = −span·y_O − p1 + p2
        let d = -y_o * span - p1_n + p2_n;
        let r1 = rc + d * (m2 / mt);
        let r2 = rc - d * (m1 / mt);
        let w_frame = omega_on_n + omega_sys_n;
        let v1 = vc + w_frame.cross(&(r1 - rc));
        let v2 = vc + w_frame.cross(&(r2 - rc));
        let w1 = q_nb1.inverse_transform_vector(&w_frame)
            + v3(&f.tug.initial_rate_deg_s).map(f64::to_radians);
        let w2 = q_nb2.inverse_transform_vector(&w_frame)
            + v3(&f.debris.initial_rate_deg_s).map(f64::to_radians);
        let (tug_offset, _) = match &f.tug.offset {
            Some(t) => (t.initial_m, ()),
            None => ([0.0; 2], ()),
        };
        State {
            r1,
            v1,
            q1: *q_nb1.quaternion(),
            w1,
            r2,
            v2,
            q2: *q_nb2.quaternion(),
            w2,
            len: l0,
            len_rate: 0.0,
            offset: [0.0; 2],
            offset_rate: [0.0; 2],
            tug_offset,
            tug_offset_rate: [0.0; 2],
        }
        .to_vec()
    }
}

/// `q_OB` of the nominal towing attitude: `x_B = −y_O`, `y_B = x_O`, `z_B = z_O`.
pub fn nominal_q_ob() -> UnitQuaternion<f64> {
    let m = Matrix3::from_columns(&[-Vector3::y(), Vector3::x(), Vector3::z()]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Rotation of z-y-x (yaw, pitch, roll) body angles in degrees.
fn tilt(deg: &[f64; 3]) -> UnitQuaternion<f64> {
    let [yaw, pitch, roll] = deg.map(f64::to_radians);
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn mat3(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn missing_field(msg: &str) -> Option<&str> {
    let rest = msg.strip_prefix("missing field `")?;
    rest.split('`').next()
}

// ---------------------------------------------------------------------------------------
// Field checks
// ---------------------------------------------------------------------------------------

fn finite(field: &str, v: f64) -> R<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ScenarioError::new(
            field,
            format!("must be finite, got {v}"),
        ))
    }
}

fn positive(field: &str, v: f64) -> R<f64> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::new(field, format!("must be > 0, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> R<f64> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::new(field, format!("must be ≥ 0, got {v}")))
    }
}

fn finite3(field: &str, v: &[f64; 3]) -> R<()> {
    for (i, c) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *c)?;
    }
    Ok(())
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> R<f64> {
    finite(field, v)?;
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(ScenarioError::new(
            field,
            format!("must be in [{lo}, {hi}], got {v}"),
        ))
    }
}

/// A physically possible inertia: finite, symmetric, positive definite, and principal
/// moments obeying the triangle inequality (`J_a + J_b ≥ J_c`).
pub fn check_inertia(field: &str, j: &[[f64; 3]; 3]) -> R<()> {
    for (i, row) in j.iter().enumerate() {
        finite3(&format!("{field}[{i}]"), row)?;
    }
    let m = mat3(j);
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    if (m - m.transpose()).abs().max() > 1e-9 * scale {
        return Err(ScenarioError::new(field, "must be symmetric"));
    }
    let eig = SymmetricEigen::new(m).eigenvalues;
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    if p[0] <= 0.0 {
        return Err(ScenarioError::new(
            field,
            format!("must be positive definite, principal moments {:.6?}", p),
        ));
    }
    if p[0] + p[1] < p[2] * (1.0 - 1e-12) {
        return Err(ScenarioError::new(
            field,
            format!(
                "principal moments {:.6?} violate the triangle inequality ({} + {} < {})",
                p, p[0], p[1], p[2]
            ),
        ));
    }
    Ok(())
}

fn orthonormal_pair(field: &str, a: &[[f64; 3]; 2]) -> R<()> {
    finite3(&format!("{field}[0]"), &a[0])?;
    finite3(&format!("{field}[1]"), &a[1])?;
    let (u, v) = (v3(&a[0]), v3(&a[1]));
    if (u.norm() - 1.0).abs() > 1e-6 || (v.norm() - 1.0).abs() > 1e-6 || u.dot(&v).abs() > 1e-6 {
        return Err(ScenarioError::new(
            field,
            "the two axes must be orthonormal",
        ));
    }
    Ok(())
}

fn sampling(field: &str, s: &Sampling, tick_s: f64) -> R<()> {
    let rate = positive(&format!("{field}.rate_hz"), s.rate_hz)?;
    if rate * tick_s > 1.0 + 1e-9 {
        return Err(ScenarioError::new(
            format!("{field}.rate_hz"),
            format!(
                "must not exceed the control rate {} Hz, got {rate}",
                1.0 / tick_s
            ),
        ));
    }
    non_negative(&format!("{field}.latency_s"), s.latency_s)?;
    in_range(
        &format!("{field}.dropout_probability"),
        s.dropout_probability,
        0.0,
        1.0,
    )?;
    Ok(())
}

fn validate(f: &ScenarioFile) -> R<()> {
    if f.name.trim().is_empty() || f.name.contains(['/', '\\']) {
        return Err(ScenarioError::new(
            "name",
            "must be a non-empty name without path separators",
        ));
    }
    positive("duration_s", f.duration_s)?;

    let i = &f.integrator;
    let tick = positive("integrator.tick_s", i.tick_s)?;
    if f.duration_s < tick {
        return Err(ScenarioError::new(
            "duration_s",
            "must be at least one control tick",
        ));
    }
    if i.substeps == 0 {
        return Err(ScenarioError::new("integrator.substeps", "must be ≥ 1"));
    }
    positive("integrator.rtol", i.rtol)?;
    positive("integrator.atol", i.atol)?;

    let o = &f.orbit;
    non_negative("orbit.mu_m3_s2", o.mu_m3_s2)?;
    if o.mu_m3_s2 > 0.0 {
        positive("orbit.altitude_km", o.altitude_km)?;
    } else {
        finite("orbit.altitude_km", o.altitude_km)?;
    }
    in_range("orbit.inclination_deg", o.inclination_deg, 0.0, 180.0)?;
    finite("orbit.raan_deg", o.raan_deg)?;
    finite("orbit.arg_latitude_deg", o.arg_latitude_deg)?;

    let t = &f.tug;
    positive("tug.mass_kg", t.mass_kg)?;
    check_inertia("tug.inertia_kg_m2", &t.inertia_kg_m2)?;
    finite3("tug.anchor_b1_m", &t.anchor_b1_m)?;
    finite3("tug.initial_tilt_deg", &t.initial_tilt_deg)?;
    finite3("tug.initial_rate_deg_s", &t.initial_rate_deg_s)?;
    non_negative("tug.thrust.thrust_n", t.thrust.thrust_n)?;
    finite3("tug.thrust.axis_b1", &t.thrust.axis_b1)?;
    if v3(&t.thrust.axis_b1).norm() < 1e-9 {
        return Err(ScenarioError::new(
            "tug.thrust.axis_b1",
            "must be a non-zero direction",
        ));
    }
    let mut prev_end = f64::NEG_INFINITY;
    for (k, s) in t.thrust.schedule.iter().enumerate() {
        let p = format!("tug.thrust.schedule[{k}]");
        non_negative(&format!("{p}.start_s"), s.start_s)?;
        finite(&format!("{p}.end_s"), s.end_s)?;
        non_negative(&format!("{p}.thrust_n"), s.thrust_n)?;
        if s.end_s <= s.start_s {
            return Err(ScenarioError::new(
                format!("{p}.end_s"),
                "must be after start_s",
            ));
        }
        if s.start_s < prev_end {
            return Err(ScenarioError::new(
                format!("{p}.start_s"),
                "segments must be in time order and not overlap",
            ));
        }
        prev_end = s.end_s;
    }
    non_negative("tug.adcs.kp_n_m", t.adcs.kp_n_m)?;
    non_negative("tug.adcs.kd_n_m_s", t.adcs.kd_n_m_s)?;
    positive("tug.adcs.max_torque_n_m", t.adcs.max_torque_n_m)?;
    if let Some(to) = &t.offset {
        orthonormal_pair("tug.offset.axes_b1", &to.axes_b1)?;
        let travel = positive("tug.offset.travel_m", to.travel_m)?;
        positive("tug.offset.max_rate_m_s", to.max_rate_m_s)?;
        positive("tug.offset.tau_s", to.tau_s)?;
        for (name, v) in [("initial_m", &to.initial_m), ("command_m", &to.command_m)] {
            for (k, c) in v.iter().enumerate() {
                in_range(&format!("tug.offset.{name}[{k}]"), *c, -travel, travel)?;
            }
        }
    }

    let d = &f.debris;
    positive("debris.mass_kg", d.mass_kg)?;
    check_inertia("debris.inertia_kg_m2", &d.inertia_kg_m2)?;
    finite3("debris.anchor_b2_m", &d.anchor_b2_m)?;
    finite3("debris.initial_tilt_deg", &d.initial_tilt_deg)?;
    finite3("debris.initial_rate_deg_s", &d.initial_rate_deg_s)?;

    let off = &f.offset;
    orthonormal_pair("offset.axes_b2", &off.axes_b2)?;
    non_negative("offset.travel_m", off.travel_m)?;
    positive("offset.max_rate_m_s", off.max_rate_m_s)?;
    positive("offset.tau_s", off.tau_s)?;

    let w = &f.winch;
    positive("winch.max_rate_m_s", w.max_rate_m_s)?;
    positive("winch.max_accel_m_s2", w.max_accel_m_s2)?;
    positive("winch.min_length_m", w.min_length_m)?;
    positive("winch.max_length_m", w.max_length_m)?;
    positive("winch.tau_s", w.tau_s)?;
    if w.max_length_m <= w.min_length_m {
        return Err(ScenarioError::new(
            "winch.max_length_m",
            "must exceed winch.min_length_m",
        ));
    }

    let te = &f.tether;
    let l = positive("tether.length_m", te.length_m)?;
    if l < w.min_length_m {
        return Err(ScenarioError::new(
            "tether.length_m",
            format!(
                "{l} m is shorter than the winch minimum winch.min_length_m = {} m",
                w.min_length_m
            ),
        ));
    }
    if l > w.max_length_m {
        return Err(ScenarioError::new(
            "tether.length_m",
            format!(
                "{l} m is longer than the winch maximum winch.max_length_m = {} m",
                w.max_length_m
            ),
        ));
    }
    positive("tether.ea_n", te.ea_n)?;
    non_negative("tether.damping_n_s", te.damping_n_s)?;
    let wl = positive("tether.working_limit_n", te.working_limit_n)?;
    let brk = positive("tether.break_n", te.break_n)?;
    if wl >= brk {
        return Err(ScenarioError::new(
            "tether.working_limit_n",
            "must be below tether.break_n",
        ));
    }
    let slack = non_negative("tether.initial_slack_m", te.initial_slack_m)?;
    if slack >= l {
        return Err(ScenarioError::new(
            "tether.initial_slack_m",
            "must be shorter than the tether",
        ));
    }
    let reach = v3(&t.anchor_b1_m).norm() + v3(&d.anchor_b2_m).norm() + off.travel_m * 2.0;
    if l <= reach {
        return Err(ScenarioError::new(
            "tether.length_m",
            "must exceed the anchor lever arms (bodies would overlap)",
        ));
    }

    let s = &f.sensors;
    sampling("sensors.pose", &s.pose.sampling, tick)?;
    non_negative("sensors.pose.attitude_noise_deg", s.pose.attitude_noise_deg)?;
    finite3("sensors.pose.attitude_bias_deg", &s.pose.attitude_bias_deg)?;
    non_negative("sensors.pose.position_noise_m", s.pose.position_noise_m)?;
    sampling("sensors.tension", &s.tension.sampling, tick)?;
    non_negative("sensors.tension.noise_n", s.tension.noise_n)?;
    finite("sensors.tension.bias_n", s.tension.bias_n)?;
    non_negative("sensors.tension.quantum_n", s.tension.quantum_n)?;
    sampling("sensors.direction", &s.direction.sampling, tick)?;
    non_negative("sensors.direction.noise_deg", s.direction.noise_deg)?;
    non_negative("sensors.direction.min_tension_n", s.direction.min_tension_n)?;
    sampling("sensors.tug_attitude", &s.tug_attitude.sampling, tick)?;
    non_negative(
        "sensors.tug_attitude.attitude_noise_deg",
        s.tug_attitude.attitude_noise_deg,
    )?;
    non_negative(
        "sensors.tug_attitude.rate_noise_deg_s",
        s.tug_attitude.rate_noise_deg_s,
    )?;
    non_negative("sensors.winch.length_quantum_m", s.winch.length_quantum_m)?;
    non_negative("sensors.winch.rate_noise_m_s", s.winch.rate_noise_m_s)?;
    non_negative("sensors.offset.quantum_m", s.offset.quantum_m)?;

    if let Some(j) = f
        .controller
        .as_ref()
        .and_then(|c| c.nominal_debris_inertia_kg_m2.as_ref())
    {
        check_inertia("controller.nominal_debris_inertia_kg_m2", j)?;
    }
    crate::faults::validate(&f.faults, f.duration_s)?;
    if let Some(d) = &f.dispersions {
        crate::montecarlo::validate_dispersions(d)?;
    }
    let init = &f.initial;
    finite3("initial.system_rate_deg_s", &init.system_rate_deg_s)?;
    Ok(())
}
