//! Simplified models (SPEC §3.1), each derived with Lagrange's equations in the orbital
//! frame `O` of a circular reference orbit (rate `n`); derivations in
//! `docs/reduced_models.md`.
//!
//! - [`PointPoint`]: the dumbbell, both bodies mass points;
//! - [`PointRigid`]: the tug a mass point, the debris rigid (Aslanov–Yudintsev style);
//! - [`Planar`]: both bodies rigid, all motion in the orbital plane.
//!
//! All three use the same generalised coordinates for the translation: the vector
//! `r = r1 − r2` from the debris centre of mass to the tug centre of mass, in `O`, in
//! spherical coordinates `r = ρ (cos φ cos θ, cos φ sin θ, sin φ)` (`θ` in-plane from the
//! zenith `x_O`, `φ` out of plane). Choosing the centre-of-mass separation rather than the
//! anchor-to-anchor span keeps the kinetic energy diagonal (König); the span is a function
//! of the coordinates. The tether is the full model's unilateral Kelvin–Voigt law
//! ([`crate::model::tether_force`]) with the same taut/slack mode and the same events, and
//! the winch and the offset servo are the full model's, so the existing integrators run
//! these models unchanged.
//!
//! Each model embeds into the full state ([`ReducedModel::to_full`]) and projects from it
//! ([`ReducedModel::from_full`]), so the full model's measures, devices and telemetry work
//! for any model: evaluate them on `to_full(y, t)` with [`ReducedModel::limit_params`].

mod planar;
mod point_point;
mod point_rigid;

pub use planar::{pl_idx, Planar, PLANAR_DIM};
pub use point_point::{pp_idx, PointPoint, POINT_POINT_DIM};
pub use point_rigid::{pr_idx, PointRigid, POINT_RIGID_DIM};

use nalgebra::{SVector, UnitQuaternion, Vector3};

use crate::integrate::OdeSystem;
use crate::model::{
    tether_force, Commands, Discrete, EventKind, EventRecord, ModelParams, OrbitalFrame, State,
    StateVec, N_EVENTS,
};
use crate::scenario::{nominal_q_ob, ModelKind};

/// The circular reference orbit of a simplified model: the system centre of mass is
/// assumed to move on it, and `O` turns about the orbit normal at the constant rate `n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceOrbit {
    /// [rad/s] mean motion `n = √(μ/R³)` (0 in free space)
    pub n_rad_s: f64,
    /// [s] epoch at which the centre of mass is at `rc0_n_m`
    pub t0_s: f64,
    /// [m] centre of mass at the epoch, in `N`
    pub rc0_n_m: Vector3<f64>,
    /// [m/s] centre-of-mass velocity at the epoch, in `N` (circular: `n R` along `y_O`)
    pub vc0_n_m_s: Vector3<f64>,
    /// [-] `q_NO` at the epoch
    pub q_no0: UnitQuaternion<f64>,
}

/// The reference frame `O` at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceFrame {
    /// [-] `q_NO`
    pub q_no: UnitQuaternion<f64>,
    /// [rad/s] angular velocity of `O` in `N`
    pub omega_on_n: Vector3<f64>,
    /// [m] centre of mass in `N`
    pub rc_n_m: Vector3<f64>,
    /// [m/s] centre-of-mass velocity in `N`
    pub vc_n_m_s: Vector3<f64>,
}

impl ReferenceOrbit {
    /// The circular orbit through the centre of mass of the full state `y` at time `t`:
    /// radius `|r_c|`, plane and phase from `r_c, v_c`. In free space (μ = 0) `O = N` and
    /// the centre of mass drifts at its velocity.
    pub fn of_full(params: &ModelParams, y: &StateVec, t: f64) -> Self {
        let s = State::view(y);
        let (m1, m2) = (params.tug.mass_kg, params.debris.mass_kg);
        let rc = (s.r1 * m1 + s.r2 * m2) / (m1 + m2);
        let vc = (s.v1 * m1 + s.v2 * m2) / (m1 + m2);
        let mu = params.gravity.mu_m3_s2;
        let frame = OrbitalFrame::from_rv(&rc, &vc, &Vector3::zeros());
        match frame {
            Some(f) if mu > 0.0 => {
                let r = rc.norm();
                let n = (mu / (r * r * r)).sqrt();
                Self {
                    n_rad_s: n,
                    t0_s: t,
                    rc0_n_m: rc,
                    vc0_n_m_s: f.q_no * Vector3::y() * (n * r),
                    q_no0: f.q_no,
                }
            }
            _ => Self {
                n_rad_s: 0.0,
                t0_s: t,
                rc0_n_m: rc,
                vc0_n_m_s: vc,
                q_no0: UnitQuaternion::identity(),
            },
        }
    }

    /// The frame `O` and the centre of mass at time `t`.
    pub fn frame_at(&self, t: f64) -> ReferenceFrame {
        let dt = t - self.t0_s;
        if self.n_rad_s == 0.0 {
            return ReferenceFrame {
                q_no: self.q_no0,
                omega_on_n: Vector3::zeros(),
                rc_n_m: self.rc0_n_m + self.vc0_n_m_s * dt,
                vc_n_m_s: self.vc0_n_m_s,
            };
        }
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.n_rad_s * dt);
        let q_no = self.q_no0 * turn;
        let z_n = q_no * Vector3::z();
        ReferenceFrame {
            q_no,
            omega_on_n: z_n * self.n_rad_s,
            rc_n_m: q_no * self.q_no0.inverse() * self.rc0_n_m,
            vc_n_m_s: q_no * self.q_no0.inverse() * self.vc0_n_m_s,
        }
    }
}

/// What every simplified model shares with the full model: its parameters, the discrete
/// state (tether mode, stops, faults), the commands, the event log; plus the reference
/// orbit. The winch, offset-servo and event logic here mirror [`crate::model::Model`]
/// line for line so that the only differences between the models are the mechanics.
#[derive(Debug, Clone)]
pub struct Core {
    /// physical parameters (the full model's; each model documents what it ignores)
    pub params: ModelParams,
    /// circular reference orbit
    pub orbit: ReferenceOrbit,
    /// discrete state
    pub discrete: Discrete,
    /// commands held over the current control interval
    pub commands: Commands,
    /// the last event the integrator located
    pub last_event: Option<EventRecord>,
    /// number of events located so far
    pub event_count: u64,
}

impl Core {
    /// A core at rest in its discrete state with zero commands.
    pub fn new(params: ModelParams, orbit: ReferenceOrbit) -> Self {
        Self {
            params,
            orbit,
            discrete: Discrete {
                thrust_scale: 1.0,
                ..Discrete::default()
            },
            commands: Commands::default(),
            last_event: None,
            event_count: 0,
        }
    }

    /// [rad/s] reference mean motion `n`.
    pub fn n(&self) -> f64 {
        self.orbit.n_rad_s
    }

    /// [kg] reduced mass `m* = m1 m2 / (m1 + m2)`.
    pub fn m_star_kg(&self) -> f64 {
        let (m1, m2) = (self.params.tug.mass_kg, self.params.debris.mass_kg);
        m1 * m2 / (m1 + m2)
    }

    /// [-] share `m2 / (m1 + m2)` of the thrust that acts on the relative coordinate.
    pub fn thrust_share(&self) -> f64 {
        let (m1, m2) = (self.params.tug.mass_kg, self.params.debris.mass_kg);
        m2 / (m1 + m2)
    }

    /// [N] thrust magnitude at `t` (schedule times its fault scale).
    pub fn thrust_n(&self, t: f64) -> f64 {
        self.params.thrust.magnitude_at(t) * self.discrete.thrust_scale
    }

    /// [-] `q_OB1` the tug's ADCS holds (the nominal towing attitude when it is off).
    pub fn q_ob1_target(&self) -> UnitQuaternion<f64> {
        self.params
            .adcs
            .as_ref()
            .map_or_else(nominal_q_ob, |a| a.q_ob1_target)
    }

    /// Set the commands for the next interval; a drum on a stop is released when commanded
    /// away from it (as [`crate::model::Model::set_commands`]).
    pub fn set_commands(&mut self, commands: Commands) {
        if commands.reel_rate_m_s > 0.0 {
            self.discrete.at_min_stop = false;
        }
        if commands.reel_rate_m_s < 0.0 {
            self.discrete.at_max_stop = false;
        }
        self.commands = commands;
    }

    /// Unclipped Kelvin–Voigt force and the transmitted tension [N] for a span `ρ_t`, its
    /// rate, and the winch state; the tension is gated by the taut mode.
    pub fn tether(
        &self,
        span_m: f64,
        span_rate_m_s: f64,
        len_m: f64,
        len_rate_m_s: f64,
    ) -> (f64, f64) {
        let (kv, _) = tether_force(
            &self.params.tether,
            span_m,
            span_rate_m_s,
            len_m,
            len_rate_m_s,
        );
        let taut = self.discrete.tether_taut && !self.discrete.tether_broken;
        (kv, if taut { kv.max(0.0) } else { 0.0 })
    }

    /// Set the tether mode from the span: taut when longer than `l` and the force pulls.
    pub fn sync_tether(&mut self, span_m: f64, span_rate_m_s: f64, len_m: f64, len_rate_m_s: f64) {
        let (kv, _) = tether_force(
            &self.params.tether,
            span_m,
            span_rate_m_s,
            len_m,
            len_rate_m_s,
        );
        self.discrete.tether_taut = !self.discrete.tether_broken && span_m > len_m && kv > 0.0;
    }

    /// [m/s²] winch acceleration (rate loop, limits, stops, faults), as the full model.
    pub fn winch_accel(&self, len_rate: f64) -> f64 {
        self.discrete
            .winch_accel(&self.params.winch, self.commands.reel_rate_m_s, len_rate)
    }

    /// [m/s] debris-side offset rates: the rate-limited first-order servo.
    pub fn offset_rates(&self, offset_m: [f64; 2]) -> [f64; 2] {
        let off = &self.params.offset;
        let mut rate = [0.0; 2];
        for (j, r) in rate.iter_mut().enumerate() {
            if !self.discrete.offset_stuck[j] {
                let cmd = self.commands.offset_m[j].clamp(-off.travel_m, off.travel_m);
                *r = ((cmd - offset_m[j]) / off.tau_s).clamp(-off.max_rate_m_s, off.max_rate_m_s);
            }
        }
        rate
    }

    /// The five event functions of [`crate::model::EventKind`], in its order, for a span
    /// `ρ_t`, its rate, and the winch state.
    pub fn events(
        &self,
        span_m: f64,
        span_rate_m_s: f64,
        len_m: f64,
        len_rate_m_s: f64,
    ) -> [f64; N_EVENTS] {
        let (kv_n, tension_n) = self.tether(span_m, span_rate_m_s, len_m, len_rate_m_s);
        let w = &self.params.winch;
        let min_stop = if self.discrete.at_min_stop {
            1.0
        } else {
            len_m - w.min_length_m
        };
        let max_stop = if self.discrete.at_max_stop {
            1.0
        } else {
            w.max_length_m - len_m
        };
        if self.discrete.tether_broken {
            return [1.0, 1.0, min_stop, max_stop, 1.0];
        }
        [
            span_m - len_m,
            kv_n,
            min_stop,
            max_stop,
            self.params.tether.break_n - tension_n,
        ]
    }

    /// [`Core::on_event`] on the winch components `len_ix`, `len_rate_ix` of a reduced
    /// state vector; true when the tether mode must be resynchronised.
    pub fn on_event_in<const D: usize>(
        &mut self,
        index: usize,
        t: f64,
        rising: bool,
        y: &mut SVector<f64, D>,
        len_ix: usize,
        len_rate_ix: usize,
    ) -> bool {
        let (mut len, mut len_rate) = (y[len_ix], y[len_rate_ix]);
        let resync = self.on_event(index, t, rising, &mut len, &mut len_rate);
        y[len_ix] = len;
        y[len_rate_ix] = len_rate;
        resync
    }

    /// Handle a located event: records it, applies stops and breakage to the winch
    /// entries `len`, `len_rate`; returns true when the tether mode must be resynchronised.
    pub fn on_event(
        &mut self,
        index: usize,
        t: f64,
        rising: bool,
        len: &mut f64,
        len_rate: &mut f64,
    ) -> bool {
        let Some(kind) = EventKind::from_index(index) else {
            return false;
        };
        self.event_count += 1;
        self.last_event = Some(EventRecord {
            kind,
            t_s: t,
            rising,
        });
        self.discrete
            .apply_event(kind, rising, &self.params.winch, len, len_rate)
    }

    /// Centre-of-mass positions and velocities of both bodies in `N` from the relative
    /// vector `r = r1 − r2` and its rate relative to `O` (both in `O`), at time `t`.
    pub fn bodies_in_n(
        &self,
        frame: &ReferenceFrame,
        r_o_m: &Vector3<f64>,
        r_dot_o_m_s: &Vector3<f64>,
    ) -> [Vector3<f64>; 4] {
        let (m1, m2) = (self.params.tug.mass_kg, self.params.debris.mass_kg);
        let mt = m1 + m2;
        let r_n = frame.q_no * r_o_m;
        let r_dot_n = frame.q_no * r_dot_o_m_s + frame.omega_on_n.cross(&r_n);
        [
            frame.rc_n_m + r_n * (m2 / mt),
            frame.vc_n_m_s + r_dot_n * (m2 / mt),
            frame.rc_n_m - r_n * (m1 / mt),
            frame.vc_n_m_s - r_dot_n * (m1 / mt),
        ]
    }
}

/// The orbital frame a projection onto reduced coordinates uses: the full state's own
/// system frame (its centre of mass is not exactly on the reference orbit), or `N` in free
/// space.
pub fn system_frame(params: &ModelParams, y: &StateVec) -> OrbitalFrame {
    OrbitalFrame::of_system(params, y).unwrap_or(OrbitalFrame {
        q_no: UnitQuaternion::identity(),
        omega_on_n: Vector3::zeros(),
    })
}

/// Relative vector `r = r1 − r2` and its rate relative to `O`, both in `O`, of a full state.
pub fn relative_in_o(params: &ModelParams, y: &StateVec) -> (Vector3<f64>, Vector3<f64>) {
    let s = State::view(y);
    let f = system_frame(params, y);
    let dr = s.r1 - s.r2;
    let dv = s.v1 - s.v2 - f.omega_on_n.cross(&dr);
    (
        f.q_no.inverse_transform_vector(&dr),
        f.q_no.inverse_transform_vector(&dv),
    )
}

/// Spherical coordinates of the relative vector: unit vectors `e_ρ, e_θ, e_φ` in `O`.
pub fn spherical_basis(theta_rad: f64, phi_rad: f64) -> [Vector3<f64>; 3] {
    let (st, ct) = theta_rad.sin_cos();
    let (sp, cp) = phi_rad.sin_cos();
    [
        Vector3::new(cp * ct, cp * st, sp),
        Vector3::new(-st, ct, 0.0),
        Vector3::new(-sp * ct, -sp * st, cp),
    ]
}

/// `(ρ, θ, φ, ρ̇, θ̇, φ̇)` of a relative position and velocity in `O`.
pub fn to_spherical(r_o_m: &Vector3<f64>, v_o_m_s: &Vector3<f64>) -> [f64; 6] {
    let rho = r_o_m.norm();
    let theta = r_o_m.y.atan2(r_o_m.x);
    let phi = (r_o_m.z / rho).clamp(-1.0, 1.0).asin();
    let [e_r, e_t, e_p] = spherical_basis(theta, phi);
    [
        rho,
        theta,
        phi,
        e_r.dot(v_o_m_s),
        e_t.dot(v_o_m_s) / (rho * phi.cos()),
        e_p.dot(v_o_m_s) / rho,
    ]
}

/// Translational accelerations `(ρ̈, θ̈, φ̈)` of the relative coordinates (Lagrange's
/// equations of `docs/reduced_models.md` §2): rotating frame at rate `n`, tidal gravity to
/// second order, and a generalised force from the force `f_o` [N] acting on the relative
/// coordinate (tether plus the thrust share), divided by the reduced mass.
pub fn translational_accel(n: f64, m_star: f64, q: [f64; 6], f_o_n: &Vector3<f64>) -> [f64; 3] {
    let [rho, th, ph, rd, thd, phd] = q;
    let [e_r, e_t, e_p] = spherical_basis(th, ph);
    let (st, ct) = th.sin_cos();
    let (sp, cp) = ph.sin_cos();
    let w = thd + n;
    // generalised forces Q_q = f · ∂r/∂q
    let q_rho = f_o_n.dot(&e_r);
    let q_th = f_o_n.dot(&e_t) * rho * cp;
    let q_ph = f_o_n.dot(&e_p) * rho;
    let rdd = rho * (phd * phd + w * w * cp * cp + n * n * (3.0 * ct * ct * cp * cp - 1.0))
        + q_rho / m_star;
    let thdd = -2.0 * rd / rho * w + 2.0 * (sp / cp) * phd * w - 3.0 * n * n * st * ct
        + q_th / (m_star * rho * rho * cp * cp);
    let phdd = -2.0 * rd / rho * phd - sp * cp * (w * w + 3.0 * n * n * ct * ct)
        + q_ph / (m_star * rho * rho);
    [rdd, thdd, phdd]
}

/// [N·m] gravity-gradient torque in body axes on the reference orbit: `3 n² (x̂ × J x̂)`
/// with `x̂` the zenith in body axes.
pub fn gravity_gradient_b(
    n: f64,
    zenith_b: &Vector3<f64>,
    inertia: &nalgebra::Matrix3<f64>,
) -> Vector3<f64> {
    zenith_b.cross(&(inertia * zenith_b)) * (3.0 * n * n)
}

/// A simplified model: an ODE of its own dimension with the full model's events, plus the
/// embedding into and projection from the full state.
pub trait ReducedModel<const D: usize>: OdeSystem<D, N_EVENTS> {
    /// Which model this is.
    fn kind(&self) -> ModelKind;
    /// The shared parameters, discrete state, commands and reference orbit.
    fn core(&self) -> &Core;
    /// Mutable access to the core (commands, faults).
    fn core_mut(&mut self) -> &mut Core;
    /// An equivalent full 3-D state in `N` at time `t`: both bodies' positions,
    /// velocities, attitudes and rates, the winch and the offsets. Exact (same span, same
    /// tension, same torques) for the full model with [`Self::limit_params`].
    fn to_full(&self, y: &SVector<f64, D>, t: f64) -> StateVec;
    /// The reduced coordinates of a full state (in the full state's own orbital frame).
    // a projection, not a constructor: it needs the model's parameters
    #[allow(clippy::wrong_self_convention)]
    fn from_full(&self, y: &StateVec, t: f64) -> SVector<f64, D>;
    /// [m] anchor-to-anchor span `ρ_t` and [m/s] its rate.
    fn span(&self, y: &SVector<f64, D>) -> (f64, f64);
    /// [N] the transmitted tension at state `y`.
    fn tension_n(&self, y: &SVector<f64, D>) -> f64;
    /// The full-model parameters of this model's limit (levers or planar inertia), with
    /// which [`crate::model::Model`] evaluated on [`Self::to_full`] agrees with this model.
    fn limit_params(&self) -> ModelParams;
    /// Set the commands for the next control interval.
    fn set_commands(&mut self, commands: Commands) {
        self.core_mut().set_commands(commands);
    }
}

/// A reduced model with its own state and integrator, driven by the closed loop one
/// control interval at a time; the loop sees it through the equivalent full state.
pub trait ReducedTruth {
    /// Integrate the reduced state from `t0` to `t1`.
    fn advance(
        &mut self,
        t0: f64,
        t1: f64,
    ) -> Result<crate::integrate::Stats, crate::integrate::IntegrationError>;
    /// The equivalent full 3-D state at `t`.
    fn full_state(&self, t: f64) -> StateVec;
    /// The full-model parameters of the model's limit (for the measures and devices).
    fn view_params(&self) -> ModelParams;
    /// The discrete state (stops, faults, tether mode).
    fn discrete(&self) -> Discrete;
    /// Replace the discrete state (fault injection).
    fn set_discrete(&mut self, d: Discrete);
    /// Commands for the next interval.
    fn set_commands(&mut self, c: Commands);
}

/// A reduced model `M` of state size `D` with its state and integrator.
pub struct Driven<M, const D: usize> {
    model: M,
    y: SVector<f64, D>,
    integrator: crate::integrate::Integrator,
}

impl<M: ReducedModel<D>, const D: usize> Driven<M, D> {
    /// Start `model` from the full state `y_full` at `t`.
    pub fn new(
        model: M,
        y_full: &StateVec,
        t: f64,
        integrator: crate::integrate::Integrator,
    ) -> Self {
        let y = model.from_full(y_full, t);
        Self {
            model,
            y,
            integrator,
        }
    }
}

impl<M: ReducedModel<D>, const D: usize> ReducedTruth for Driven<M, D> {
    fn advance(
        &mut self,
        t0: f64,
        t1: f64,
    ) -> Result<crate::integrate::Stats, crate::integrate::IntegrationError> {
        self.integrator
            .advance(&mut self.model, t0, &mut self.y, t1)
    }
    fn full_state(&self, t: f64) -> StateVec {
        self.model.to_full(&self.y, t)
    }
    fn view_params(&self) -> ModelParams {
        self.model.limit_params()
    }
    fn discrete(&self) -> Discrete {
        self.model.core().discrete
    }
    fn set_discrete(&mut self, d: Discrete) {
        self.model.core_mut().discrete = d;
    }
    fn set_commands(&mut self, c: Commands) {
        self.model.set_commands(c);
    }
}

/// The reduced truth a scenario asks for (`None` for the full model). The initial state is
/// the scenario's, built with the limit's geometry (a point body has no lever: the span at
/// rest is then the centre-of-mass separation, stretched by the nominal tension).
pub fn for_scenario(scenario: &crate::scenario::Scenario) -> Option<Box<dyn ReducedTruth>> {
    fn drive<M: ReducedModel<D> + 'static, const D: usize>(
        scenario: &crate::scenario::Scenario,
        make: impl Fn(ModelParams, ReferenceOrbit) -> M,
    ) -> Box<dyn ReducedTruth> {
        let params = scenario.model_params();
        let probe = make(
            params.clone(),
            ReferenceOrbit::of_full(&params, &scenario.initial_state(), 0.0),
        );
        let limit = probe.limit_params();
        let mut s = scenario.clone();
        s.file.tug.anchor_b1_m = [
            limit.tug_anchor_b1_m.x,
            limit.tug_anchor_b1_m.y,
            limit.tug_anchor_b1_m.z,
        ];
        s.file.debris.anchor_b2_m = [
            limit.anchor_b2_m.x,
            limit.anchor_b2_m.y,
            limit.anchor_b2_m.z,
        ];
        let y0 = s.initial_state();
        let model = make(params.clone(), ReferenceOrbit::of_full(&params, &y0, 0.0));
        Box::new(Driven::new(model, &y0, 0.0, scenario.integrator()))
    }
    match scenario.file.model {
        ModelKind::Full => None,
        ModelKind::PointPoint => Some(drive(scenario, PointPoint::new)),
        ModelKind::PointRigid => Some(drive(scenario, PointRigid::new)),
        ModelKind::Planar => Some(drive(scenario, Planar::new)),
    }
}
