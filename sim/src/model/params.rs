//! Physical parameters of the truth model, resolved from a scenario.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::gravity::Gravity;

/// A rigid body's mass properties.
#[derive(Debug, Clone, Copy)]
pub struct RigidBody {
    /// [kg] mass
    pub mass_kg: f64,
    /// [kg·m²] inertia about the centre of mass, body axes
    pub inertia_kg_m2: Matrix3<f64>,
    /// [1/(kg·m²)] its inverse
    pub inertia_inv: Matrix3<f64>,
}

impl RigidBody {
    /// A body from mass and inertia; `None` when the inertia is singular.
    pub fn new(mass_kg: f64, inertia_kg_m2: Matrix3<f64>) -> Option<Self> {
        Some(Self {
            mass_kg,
            inertia_kg_m2,
            inertia_inv: inertia_kg_m2.try_inverse()?,
        })
    }
}

/// Kelvin–Voigt tether.
#[derive(Debug, Clone, Copy)]
pub struct TetherParams {
    /// [N] axial stiffness EA
    pub ea_n: f64,
    /// [N·s] strain-rate damping C (force = C·ε̇)
    pub damping_n_s: f64,
    /// [N] break load
    pub break_n: f64,
}

/// Winch drive.
#[derive(Debug, Clone, Copy)]
pub struct WinchParams {
    /// [s] rate-loop time constant τ_w
    pub tau_s: f64,
    /// [m/s] maximum reel rate v_w
    pub max_rate_m_s: f64,
    /// [m/s²] maximum reel acceleration a_w
    pub max_accel_m_s2: f64,
    /// [m] minimum length (hard stop)
    pub min_length_m: f64,
    /// [m] maximum length (hard stop)
    pub max_length_m: f64,
}

/// A rate-limited first-order offset servo.
#[derive(Debug, Clone, Copy)]
pub struct ServoParams {
    /// [s] time constant
    pub tau_s: f64,
    /// [m/s] rate limit per axis
    pub max_rate_m_s: f64,
    /// [m] travel per axis
    pub travel_m: f64,
}

/// How the tug-side anchor behaves.
#[derive(Debug, Clone, Copy)]
pub enum TugOffset {
    /// The tug-side offset stays at its initial value.
    Fixed,
    /// The tug-side offset is a servo following `Commands::tug_offset_m`.
    Actuated(ServoParams),
}

/// One segment of the thrust schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustSegment {
    /// [s] start (inclusive)
    pub start_s: f64,
    /// [s] end (exclusive)
    pub end_s: f64,
    /// [N] thrust magnitude (at `start_s`)
    pub thrust_n: f64,
    /// [N] thrust magnitude at `end_s`: linear in between (equal to `thrust_n`: constant)
    pub end_thrust_n: f64,
}

impl ThrustSegment {
    /// [N] thrust of this segment at `t` inside it.
    fn at(&self, t: f64) -> f64 {
        if self.end_thrust_n == self.thrust_n {
            self.thrust_n
        } else {
            let f = ((t - self.start_s) / (self.end_s - self.start_s)).clamp(0.0, 1.0);
            self.thrust_n + (self.end_thrust_n - self.thrust_n) * f
        }
    }
}

/// Tug thrust along a body axis through `C1`.
#[derive(Debug, Clone)]
pub struct ThrustParams {
    /// [-] unit thrust direction in `B1`
    pub axis_b1: Vector3<f64>,
    /// [N] thrust outside every segment
    pub default_n: f64,
    /// segments overriding the default, in time order, not overlapping
    pub schedule: Vec<ThrustSegment>,
}

impl ThrustParams {
    /// [N] thrust magnitude at `t`.
    pub fn magnitude_at(&self, t: f64) -> f64 {
        self.schedule
            .iter()
            .find(|s| t >= s.start_s && t < s.end_s)
            .map_or(self.default_n, |s| s.at(t))
    }

    /// [s] schedule breakpoints strictly inside `(t0, t1)`, where the integrators must stop.
    pub fn breakpoints_in(&self, t0: f64, t1: f64) -> impl Iterator<Item = f64> + '_ {
        self.schedule
            .iter()
            .flat_map(|s| [s.start_s, s.end_s])
            .filter(move |&b| b > t0 && b < t1)
    }
}

/// Tug ADCS: saturated PD holding a fixed attitude in the orbital frame.
#[derive(Debug, Clone, Copy)]
pub struct AdcsParams {
    /// [N·m] proportional gain on `2 q_e,vec`
    pub kp_n_m: f64,
    /// [N·m·s] derivative gain on the rate error
    pub kd_n_m_s: f64,
    /// [N·m] per-axis torque limit
    pub max_torque_n_m: f64,
    /// [-] target attitude `q_OB1`
    pub q_ob1_target: UnitQuaternion<f64>,
}

/// All parameters of the truth model.
#[derive(Debug, Clone)]
pub struct ModelParams {
    /// gravity field
    pub gravity: Gravity,
    /// tug (body 1)
    pub tug: RigidBody,
    /// debris (body 2)
    pub debris: RigidBody,
    /// [m] tug-side attachment point `a1` in `B1`
    pub tug_anchor_b1_m: Vector3<f64>,
    /// [-] columns of `M1` (tug-side offset plane) in `B1`
    pub tug_offset_axes_b1: [Vector3<f64>; 2],
    /// tug-side offset behaviour
    pub tug_offset: TugOffset,
    /// [m] debris-side anchor `a2` in `B2`
    pub anchor_b2_m: Vector3<f64>,
    /// [-] columns of `M2` (debris-side offset plane) in `B2`
    pub offset_axes_b2: [Vector3<f64>; 2],
    /// debris-side offset servo
    pub offset: ServoParams,
    /// tether
    pub tether: TetherParams,
    /// winch
    pub winch: WinchParams,
    /// thrust
    pub thrust: ThrustParams,
    /// tug ADCS (`None`: switched off)
    pub adcs: Option<AdcsParams>,
}
