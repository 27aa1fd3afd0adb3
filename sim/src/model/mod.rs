//! The precise 3-D truth model (SPEC §3): two rigid bodies in `N`, central gravity with
//! optional J2, gravity-gradient torques, a unilateral Kelvin–Voigt tether, actuated
//! anchors, winch dynamics with hard stops, tug thrust and the tug's own ADCS.
//!
//! Everything here is `f64` and SI. The state is a flat vector (layout in [`idx`]) so the
//! integrators stay generic; [`State`] is a typed copy of it.

mod frames;
pub mod gravity;
mod params;
mod state;

pub use frames::{nominal_q_ob, system_frame, OrbitalFrame};
pub use params::*;
pub use state::*;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::integrate::OdeSystem;

/// Number of event functions the model exposes to the integrators.
pub const N_EVENTS: usize = 5;

/// Event functions, in the order of [`Model::events`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// `ρ − l` crosses zero: slack ↔ taut.
    TautSlack,
    /// The Kelvin–Voigt force crosses zero while taut (the damper lets go before the spring).
    ForceZero,
    /// `l − l_min` crosses zero: the winch reaches its minimum-length hard stop.
    WinchMinStop,
    /// `l_max − l` crosses zero: the winch reaches its maximum-length hard stop.
    WinchMaxStop,
    /// The tension reaches the break load: the tether snaps.
    Break,
}

impl EventKind {
    /// The event of index `i` in [`Model::events`].
    pub fn from_index(i: usize) -> Option<Self> {
        [
            Self::TautSlack,
            Self::ForceZero,
            Self::WinchMinStop,
            Self::WinchMaxStop,
            Self::Break,
        ]
        .get(i)
        .copied()
    }
}

/// Actuator commands held constant over one control interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Commands {
    /// [m/s] winch reel-rate command, positive pays out
    pub reel_rate_m_s: f64,
    /// [m] debris-side anchor offset command along the `M2` columns
    pub offset_m: [f64; 2],
    /// [m] tug-side anchor offset command along the `M1` columns (actuated tug offset only)
    pub tug_offset_m: [f64; 2],
}

/// Discrete state that the continuous state cannot carry: stops, breakage, device faults.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Discrete {
    /// [-] the drum rests on the minimum-length stop
    pub at_min_stop: bool,
    /// [-] the drum rests on the maximum-length stop
    pub at_max_stop: bool,
    /// [-] the tether transmits force (taut and the Kelvin–Voigt force positive). Kept as
    /// a mode so the right-hand side is smooth within a step; the integrators switch it at
    /// located events and resynchronise it from the state at the start of each call.
    pub tether_taut: bool,
    /// [-] the tether has broken (tension above the break load): no tether force any more
    pub tether_broken: bool,
    /// [-] the drum is jammed: `l̇` is forced to zero whatever the command
    pub winch_stalled: bool,
    /// [-] the winch ignores commands and runs at this rate [m/s] instead (runaway)
    pub winch_runaway_m_s: Option<f64>,
    /// [-] per offset axis: stuck where it is
    pub offset_stuck: [bool; 2],
    /// [N] thrust multiplier schedule override: the thrust is multiplied by this factor
    pub thrust_scale: f64,
}

impl Discrete {
    /// [m/s²] winch acceleration for the commanded reel rate `reel_rate_cmd_m_s` and the
    /// drum rate `len_rate` (rate loop, limits, stops, faults). Shared by the full and the
    /// reduced models.
    pub fn winch_accel(&self, w: &WinchParams, reel_rate_cmd_m_s: f64, len_rate: f64) -> f64 {
        let target = if let Some(run) = self.winch_runaway_m_s {
            run
        } else if self.winch_stalled {
            return if len_rate == 0.0 {
                0.0
            } else {
                -len_rate / w.tau_s
            };
        } else {
            reel_rate_cmd_m_s.clamp(-w.max_rate_m_s, w.max_rate_m_s)
        };
        // A drum resting on a stop stays there until commanded away from it.
        if (self.at_min_stop && target <= 0.0) || (self.at_max_stop && target >= 0.0) {
            return 0.0;
        }
        ((target - len_rate) / w.tau_s).clamp(-w.max_accel_m_s2, w.max_accel_m_s2)
    }

    /// Apply a located event of `kind` (falling unless `rising`): stops put the drum
    /// `len`, `len_rate` on the stop, breakage ends the tether. True when the tether mode
    /// must be resynchronised from the state. Shared by the full and the reduced models.
    pub fn apply_event(
        &mut self,
        kind: EventKind,
        rising: bool,
        w: &WinchParams,
        len: &mut f64,
        len_rate: &mut f64,
    ) -> bool {
        match kind {
            EventKind::TautSlack | EventKind::ForceZero => return true,
            EventKind::WinchMinStop if !rising => {
                self.at_min_stop = true;
                *len = w.min_length_m;
                *len_rate = 0.0;
            }
            EventKind::Break if !rising => {
                self.tether_broken = true;
                self.tether_taut = false;
            }
            EventKind::WinchMaxStop if !rising => {
                self.at_max_stop = true;
                *len = w.max_length_m;
                *len_rate = 0.0;
            }
            _ => {}
        }
        false
    }
}

/// Last located event, kept for tests and telemetry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventRecord {
    /// which event
    pub kind: EventKind,
    /// [s] located time
    pub t_s: f64,
    /// [-] true when the function went from negative to positive
    pub rising: bool,
}

/// Quantities derived from the state at one instant (used by the RHS, devices and telemetry).
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// [-] rotation B1 → N
    pub r_nb1: Matrix3<f64>,
    /// [-] rotation B2 → N
    pub r_nb2: Matrix3<f64>,
    /// [m] tug-side attachment point in `B1`
    pub p1_b1_m: Vector3<f64>,
    /// [m] debris-side attachment point in `B2`
    pub p2_b2_m: Vector3<f64>,
    /// [m] anchor-to-anchor vector `P1 − P2` in `N`
    pub d_n_m: Vector3<f64>,
    /// [m] anchor distance ρ
    pub rho_m: f64,
    /// [-] unit vector from `P2` toward `P1` in `N`
    pub e_n: Vector3<f64>,
    /// [m/s] ρ̇
    pub rho_dot_m_s: f64,
    /// [N] unclipped Kelvin–Voigt force (negative means the damper pushes)
    pub kv_force_n: f64,
    /// [N] tether tension actually transmitted
    pub tension_n: f64,
}

/// The truth model: parameters plus the discrete state and the commands of the current
/// control interval.
#[derive(Debug, Clone)]
pub struct Model {
    /// physical parameters
    pub params: ModelParams,
    /// discrete state
    pub discrete: Discrete,
    /// commands held over the current control interval
    pub commands: Commands,
    /// the last event the integrator located
    pub last_event: Option<EventRecord>,
    /// number of events located so far
    pub event_count: u64,
    /// [N·m] the tug ADCS torque in `B1` held over the current control interval (a digital
    /// ADCS sampled at the tick: [`Model::sample_adcs`]); `None` evaluates the PD law at
    /// every right-hand side instead (a model used outside a simulation, e.g. by tests)
    pub adcs_held_b1: Option<Vector3<f64>>,
}

impl Model {
    /// A model at rest in its discrete state with zero commands.
    pub fn new(params: ModelParams) -> Self {
        Self {
            params,
            discrete: Discrete {
                thrust_scale: 1.0,
                ..Discrete::default()
            },
            commands: Commands::default(),
            last_event: None,
            event_count: 0,
            adcs_held_b1: None,
        }
    }

    /// Set the tether mode from the state: taut when the anchors are farther apart than
    /// the unstretched length and the Kelvin–Voigt force pulls.
    pub fn sync_modes(&mut self, y: &StateVec) {
        self.discrete.tether_taut = true;
        let k = self.kinematics(y);
        let s = State::view(y);
        self.discrete.tether_taut =
            !self.discrete.tether_broken && k.rho_m > s.len && k.kv_force_n > 0.0;
    }

    /// Set the commands for the next control interval; a drum on a stop is released when
    /// commanded away from it.
    pub fn set_commands(&mut self, commands: Commands) {
        if commands.reel_rate_m_s > 0.0 {
            self.discrete.at_min_stop = false;
        }
        if commands.reel_rate_m_s < 0.0 {
            self.discrete.at_max_stop = false;
        }
        self.commands = commands;
    }

    /// Attachment points, tether geometry and tension at state `y`.
    pub fn kinematics(&self, y: &StateVec) -> Kinematics {
        let s = State::view(y);
        let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
        let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
        let rates = self.offset_rates(&s);
        self.kinematics_of(&s, &q_nb1, &q_nb2, rates)
    }

    /// [`Model::kinematics`] from a state view, its normalised attitudes and the offset
    /// rates, so the right-hand side computes each of them once.
    #[inline]
    pub(crate) fn kinematics_of(
        &self,
        s: &State,
        q_nb1: &UnitQuaternion<f64>,
        q_nb2: &UnitQuaternion<f64>,
        (offset_rate, tug_offset_rate): ([f64; 2], [f64; 2]),
    ) -> Kinematics {
        let p = &self.params;
        let r_nb1 = q_nb1.to_rotation_matrix().into_inner();
        let r_nb2 = q_nb2.to_rotation_matrix().into_inner();
        let p1_b1_m = p.tug_anchor_b1_m
            + p.tug_offset_axes_b1[0] * s.tug_offset[0]
            + p.tug_offset_axes_b1[1] * s.tug_offset[1];
        let p2_b2_m =
            p.anchor_b2_m + p.offset_axes_b2[0] * s.offset[0] + p.offset_axes_b2[1] * s.offset[1];
        let p1_dot_b1 = p.tug_offset_axes_b1[0] * tug_offset_rate[0]
            + p.tug_offset_axes_b1[1] * tug_offset_rate[1];
        let p2_dot_b2 = p.offset_axes_b2[0] * offset_rate[0] + p.offset_axes_b2[1] * offset_rate[1];
        let big_p1 = s.r1 + r_nb1 * p1_b1_m;
        let big_p2 = s.r2 + r_nb2 * p2_b2_m;
        let v_p1 = s.v1 + r_nb1 * (s.w1.cross(&p1_b1_m) + p1_dot_b1);
        let v_p2 = s.v2 + r_nb2 * (s.w2.cross(&p2_b2_m) + p2_dot_b2);
        let d_n_m = big_p1 - big_p2;
        let rho_m = d_n_m.norm();
        let e_n = if rho_m > 0.0 {
            d_n_m / rho_m
        } else {
            Vector3::x()
        };
        let rho_dot_m_s = e_n.dot(&(v_p1 - v_p2));
        let (kv_force_n, _) = tether_force(&p.tether, rho_m, rho_dot_m_s, s.len, s.len_rate);
        let tension_n = if self.discrete.tether_taut && !self.discrete.tether_broken {
            kv_force_n.max(0.0)
        } else {
            0.0
        };
        Kinematics {
            r_nb1,
            r_nb2,
            p1_b1_m,
            p2_b2_m,
            d_n_m,
            rho_m,
            e_n,
            rho_dot_m_s,
            kv_force_n,
            tension_n,
        }
    }

    /// [N] thrust magnitude at time `t` (schedule times its fault scale).
    pub fn thrust_n(&self, t: f64) -> f64 {
        self.params.thrust.magnitude_at(t) * self.discrete.thrust_scale
    }

    /// Sample the tug ADCS at state `y` (the start of a control interval): its torque is
    /// held until the next sample, as a digital ADCS at the control tick commands it. The
    /// PD law's target frame turns at orbital rate and its bandwidth (`√(k_p/J)` ≈ 0.37
    /// rad/s in the scenario of record) is far below the 10 Hz tick; evaluated at every
    /// right-hand side instead (before issue 23) it cost a fifth of a campaign
    /// (docs/performance.md).
    pub fn sample_adcs(&mut self, y: &StateVec) {
        self.adcs_held_b1 = Some(self.adcs_torque_b1(y));
    }

    /// Tug ADCS torque [N·m] in `B1` at state `y` (zero when the ADCS is off).
    pub fn adcs_torque_b1(&self, y: &StateVec) -> Vector3<f64> {
        let s = State::view(y);
        self.adcs_torque(&s, &UnitQuaternion::from_quaternion(s.q1))
    }

    /// [`Model::adcs_torque_b1`] from a state view and its normalised tug attitude.
    #[inline]
    fn adcs_torque(&self, s: &State, q_nb1: &UnitQuaternion<f64>) -> Vector3<f64> {
        let Some(adcs) = &self.params.adcs else {
            return Vector3::zeros();
        };
        let Some(frame) = OrbitalFrame::of_state(&self.params, s) else {
            return Vector3::zeros();
        };
        let q_target = frame.q_no * adcs.q_ob1_target;
        // error rotation from target to body, shortest way round
        let mut q_e = q_target.inverse() * q_nb1;
        if q_e.w < 0.0 {
            q_e = UnitQuaternion::new_unchecked(-q_e.into_inner());
        }
        let w_target_b1 = q_nb1.inverse_transform_vector(&frame.omega_on_n);
        let tau = -adcs.kp_n_m * 2.0 * q_e.imag() - adcs.kd_n_m_s * (s.w1 - w_target_b1);
        tau.map(|c| c.clamp(-adcs.max_torque_n_m, adcs.max_torque_n_m))
    }

    /// [m/s] rates of the debris-side and tug-side offsets: rate-limited first-order servos.
    #[inline]
    pub fn offset_rates(&self, s: &State) -> ([f64; 2], [f64; 2]) {
        let p = &self.params;
        let off = &p.offset;
        let mut off_rate = [0.0; 2];
        for (j, r) in off_rate.iter_mut().enumerate() {
            if !self.discrete.offset_stuck[j] {
                let cmd = self.commands.offset_m[j].clamp(-off.travel_m, off.travel_m);
                *r = ((cmd - s.offset[j]) / off.tau_s).clamp(-off.max_rate_m_s, off.max_rate_m_s);
            }
        }
        let mut tug_off_rate = [0.0; 2];
        if let TugOffset::Actuated(servo) = &p.tug_offset {
            for (j, r) in tug_off_rate.iter_mut().enumerate() {
                let cmd = self.commands.tug_offset_m[j].clamp(-servo.travel_m, servo.travel_m);
                *r = ((cmd - s.tug_offset[j]) / servo.tau_s)
                    .clamp(-servo.max_rate_m_s, servo.max_rate_m_s);
            }
        }
        (off_rate, tug_off_rate)
    }

    /// Winch acceleration [m/s²] and the rate the drum actually has (stops, faults).
    fn winch_accel(&self, len_rate: f64) -> f64 {
        self.discrete
            .winch_accel(&self.params.winch, self.commands.reel_rate_m_s, len_rate)
    }
}

/// Kelvin–Voigt tether with exact strain rate: returns (unclipped force, tension).
pub fn tether_force(
    t: &TetherParams,
    rho: f64,
    rho_dot: f64,
    len: f64,
    len_rate: f64,
) -> (f64, f64) {
    // strain ε = (ρ − l)/l, ε̇ = (ρ̇ l − ρ l̇)/l²
    let kv =
        t.ea_n * (rho - len) / len + t.damping_n_s * (rho_dot * len - rho * len_rate) / (len * len);
    let tension = if rho > len { kv.max(0.0) } else { 0.0 };
    (kv, tension)
}

/// Rotation matrix of a (not necessarily unit) quaternion, normalising it first.
pub fn rot(q: &Quaternion<f64>) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(*q)
        .to_rotation_matrix()
        .into_inner()
}

/// The tether's loads on the two bodies at one instant, with the geometry they act through.
pub(crate) struct BodyLoads<'a> {
    /// [-] rotation B1 → N
    pub r_nb1: &'a Matrix3<f64>,
    /// [-] rotation B2 → N
    pub r_nb2: &'a Matrix3<f64>,
    /// [m] tug-side attachment point in `B1`
    pub p1_b1_m: &'a Vector3<f64>,
    /// [m] debris-side attachment point in `B2`
    pub p2_b2_m: &'a Vector3<f64>,
    /// [N] tether force on the tug at `P1`, in `N`
    pub f1_n: Vector3<f64>,
    /// [N] tether force on the debris at `P2`, in `N`
    pub f2_n: Vector3<f64>,
}

impl Model {
    /// Derivative of the 32-component body, winch and offset state under the tether
    /// forces `loads` (gravity, gravity gradient, thrust, ADCS, Euler's equations, winch
    /// and offset servos). Shared by the massless tether and the lumped one.
    #[inline]
    pub(crate) fn bodies_rhs(
        &self,
        t: f64,
        s: &State,
        q_nb1: &UnitQuaternion<f64>,
        loads: &BodyLoads<'_>,
        (off_rate, tug_off_rate): ([f64; 2], [f64; 2]),
    ) -> StateVec {
        let p = &self.params;
        let (f1_n, f2_n) = (loads.f1_n, loads.f2_n);

        // translation
        let thrust_n = loads.r_nb1 * p.thrust.axis_b1 * self.thrust_n(t);
        let a1 = p.gravity.acceleration(&s.r1) + (f1_n + thrust_n) / p.tug.mass_kg;
        let a2 = p.gravity.acceleration(&s.r2) + f2_n / p.debris.mass_kg;

        // rotation: Euler's equations in body axes
        let r_b1n = loads.r_nb1.transpose();
        let r_b2n = loads.r_nb2.transpose();
        let f1_b1 = r_b1n * f1_n;
        let f2_b2 = r_b2n * f2_n;
        let adcs_b1 = match self.adcs_held_b1 {
            Some(tau) => tau,
            None => self.adcs_torque(s, q_nb1),
        };
        let mut tau1 = loads.p1_b1_m.cross(&f1_b1) + adcs_b1;
        let mut tau2 = loads.p2_b2_m.cross(&f2_b2);
        if p.gravity.gravity_gradient {
            tau1 += p
                .gravity
                .gravity_gradient_torque(&(r_b1n * s.r1), &p.tug.inertia_kg_m2);
            tau2 += p
                .gravity
                .gravity_gradient_torque(&(r_b2n * s.r2), &p.debris.inertia_kg_m2);
        }
        let w1dot = p.tug.inertia_inv * (tau1 - s.w1.cross(&(p.tug.inertia_kg_m2 * s.w1)));
        let w2dot = p.debris.inertia_inv * (tau2 - s.w2.cross(&(p.debris.inertia_kg_m2 * s.w2)));
        let q1dot = s.q1 * Quaternion::from_imag(s.w1) * 0.5;
        let q2dot = s.q2 * Quaternion::from_imag(s.w2) * 0.5;

        // actuators
        let len_acc = self.winch_accel(s.len_rate);

        let mut d = StateVec::zeros();
        State::write_derivative(
            &mut d,
            &Derivative {
                v1: s.v1,
                a1,
                q1dot,
                w1dot,
                v2: s.v2,
                a2,
                q2dot,
                w2dot,
                len_rate: s.len_rate,
                len_acc,
                offset_rate: off_rate,
                tug_offset_rate: tug_off_rate,
            },
        );
        d
    }
}

impl OdeSystem<N_STATE, N_EVENTS> for Model {
    fn begin(&mut self, _t: f64, y: &StateVec) {
        self.sync_modes(y);
    }

    fn rhs(&self, t: f64, y: &StateVec) -> StateVec {
        // every quantity below is computed once per evaluation (the view, both
        // normalised attitudes, the offset rates) and shared by the terms that need it
        let s = State::view(y);
        let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
        let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
        let (off_rate, tug_off_rate) = self.offset_rates(&s);
        let k = self.kinematics_of(&s, &q_nb1, &q_nb2, (off_rate, tug_off_rate));
        let f2_n = k.e_n * k.tension_n;
        let f1_n = -f2_n;
        self.bodies_rhs(
            t,
            &s,
            &q_nb1,
            &BodyLoads {
                r_nb1: &k.r_nb1,
                r_nb2: &k.r_nb2,
                p1_b1_m: &k.p1_b1_m,
                p2_b2_m: &k.p2_b2_m,
                f1_n,
                f2_n,
            },
            (off_rate, tug_off_rate),
        )
    }

    fn events(&self, _t: f64, y: &StateVec) -> [f64; N_EVENTS] {
        let s = State::view(y);
        let w = &self.params.winch;
        // A drum already on a stop does not re-fire its stop event.
        let min_stop = if self.discrete.at_min_stop {
            1.0
        } else {
            s.len - w.min_length_m
        };
        let max_stop = if self.discrete.at_max_stop {
            1.0
        } else {
            w.max_length_m - s.len
        };
        if self.discrete.tether_broken {
            return [1.0, 1.0, min_stop, max_stop, 1.0];
        }
        let k = self.kinematics(y);
        let unbroken = self.params.tether.break_n - k.tension_n;
        [k.rho_m - s.len, k.kv_force_n, min_stop, max_stop, unbroken]
    }

    fn on_event(&mut self, index: usize, t: f64, rising: bool, y: &mut StateVec) {
        let Some(kind) = EventKind::from_index(index) else {
            return;
        };
        self.event_count += 1;
        self.last_event = Some(EventRecord {
            kind,
            t_s: t,
            rising,
        });
        let (mut len, mut len_rate) = (y[idx::LEN], y[idx::LEN_RATE]);
        let resync =
            self.discrete
                .apply_event(kind, rising, &self.params.winch, &mut len, &mut len_rate);
        y[idx::LEN] = len;
        y[idx::LEN_RATE] = len_rate;
        if resync {
            self.sync_modes(y);
        }
    }
}
