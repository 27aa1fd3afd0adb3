//! Stage 3 of the tick, the estimator: a multiplicative EKF for the debris attitude `q_NB2`
//! and inertial body rate `ω_B2`.
//!
//! Error state `x = [δθ, δω]` with `q = q̂ ⊗ exp(δθ)` (body-frame attitude error).
//! Between ticks the nominal state follows Euler's equations with the nominal inertia and
//! the tether torque `T p2 × e_B2` computed from measured tension, tether direction and
//! offset readback (RK4 sub-steps); a new pose sample updates it through its attitude
//! residual after a chi-square gate, its latency modelled by the propagation over the lag.
//! Equations and tuning: `docs/controller.md` §1.
//!
//! Integrity: the covariance is kept symmetric positive definite (Joseph-form update,
//! a bound that scales a row and column instead of clipping a diagonal entry, a floor that
//! only adds), and checked after every propagation and update (every pivot of its LDLᵀ
//! factorisation positive, every number finite). A state that fails the check, a rate that
//! runs away, or an innovation covariance that is not positive definite is never repaired
//! in place: the filter re-initialises from the next two samples and says why
//! ([`IntegrityLoss`], [`Estimate::integrity_resets`]).
//!
//! Files: this one (the filter), `covariance.rs` (the 6×6 kernels, the bound and the
//! definiteness tests), [`inertia_id`] (the identification of the moments of inertia).

mod covariance;
pub mod inertia_id;

use crate::config::Config;
use crate::math::ClampTo;
use crate::math::{exp_map, rotation_vector, skew};
use crate::plant::{DebrisInertia, Plant};
use crate::stages::estimator::covariance::{
    axpy_in_place, inverse_if_positive_definite, mul6, positive_definite6, sandwich6,
    scale_in_place, symmetric_bounded, Mat6,
};
pub use crate::stages::estimator::covariance::{
    MAX_ATTITUDE_VARIANCE_RAD2, MAX_RATE_VARIANCE_RAD2_S2, MIN_VARIANCE,
};
use crate::stages::estimator::inertia_id::{InertiaId, InertiaIdParams};
use crate::stages::gate::Sensed;
use crate::stages::time::S_PER_US;
use nalgebra::{Matrix3, Quaternion, SMatrix, UnitQuaternion, Vector3};

type Mat3x6 = SMatrix<f32, 3, 6>;
type Mat6x3 = SMatrix<f32, 6, 3>;
type Vec6 = SMatrix<f32, 6, 1>;

/// [s] oldest pose sample the estimator still applies (older ones are only counted).
pub const MAX_POSE_LAG_S: f32 = 1.0;
/// [s] longest time the tug attitude is moved with its rate to a pose image's time.
pub const MAX_TUG_EXTRAPOLATION_S: f32 = 1.0;
/// [s] longest propagation step (a longer `dt` is cut to it).
pub const MAX_PROPAGATION_S: f32 = 10.0;
/// [s] ceiling of the time-since-last-accept counter (keeps it finite).
pub const MAX_SINCE_ACCEPT_S: f32 = 1.0e7;
/// [N] largest tension the propagation believes (the load cell's range is far below it).
pub const MAX_MODEL_TENSION_N: f32 = 1.0e4;
/// [N·m] largest extra torque uncertainty (1σ) the propagation accepts; also the value
/// used for a non-finite one.
pub const MAX_EXTRA_TORQUE_SIGMA_N_M: f32 = 1.0e3;
/// [-] the state rate is held within this multiple of `est_max_rate_rad_s`.
pub const RATE_CLAMP_FACTOR: f32 = 2.0;
/// [-] accepted samples after an initialisation before the filter may count as converged.
pub const MIN_ACCEPTED_TO_CONVERGE: u32 = 10;
/// [s] shortest and longest spacing of the two samples an initialisation differences.
pub const INIT_SPACING_S: (f32, f32) = (0.02, 2.0);
/// [-] once converged, the estimate counts as unconverged only when a variance exceeds its
/// threshold by this factor (3 in σ): in a fast tumble the rate σ breathes with the
/// gyroscopic process noise (0.08–0.17 °/s at 30 °/s, the estimate within 0.1 °/s of the
/// truth), while a re-initialisation (σ ≈ 7 °/s) or a long dropout goes far beyond.
pub const CONVERGED_EXIT_VARIANCE_FACTOR: f32 = 9.0;
/// [-] weight of a new pose sample in the running mean of the normalised innovation squared
/// (NIS; about the last ten samples, two seconds at 5 Hz: at 0.2 one χ² outlier of a
/// consistent filter raised the doubt every few minutes, docs/controller.md §1).
pub const NIS_MEAN_WEIGHT: f32 = 0.1;
/// [-] the NIS mean of a consistent filter (the innovation's 3 degrees of freedom); the
/// running mean starts, and restarts with the filter, there.
pub const NIS_CONSISTENT: f32 = 3.0;
/// [-] running NIS mean above which the filter doubts its identified inertia (twice
/// [`NIS_CONSISTENT`]): the process noise takes the prior's inertia uncertainty again.
pub const NIS_DOUBT: f32 = 6.0;
/// [-] running NIS mean below which the doubt ends: above [`NIS_CONSISTENT`] by about two
/// standard deviations of the mean of a consistent filter (√(6·0.1/1.9) ≈ 0.56), so that
/// it ends within seconds of honest samples, not by a chance dip below 3.
pub const NIS_CLEAR: f32 = 4.0;

/// Why the estimator last lost its integrity and re-initialised.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum IntegrityLoss {
    /// It never did.
    #[default]
    None,
    /// A non-finite number in the state or the covariance.
    NonFinite,
    /// The covariance is no longer positive definite.
    NotPositiveDefinite,
    /// The innovation covariance of a pose sample is not positive definite.
    InnovationNotPositive,
    /// The rate estimate ran beyond `RATE_CLAMP_FACTOR × est_max_rate_rad_s`.
    RateDiverged,
}

/// The estimator's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorParams {
    /// [kg·m²] nominal debris inertia
    inertia: DebrisInertia,
    /// [rad²] attitude measurement variance (pose plus tug attitude noise)
    meas_var_rad2: f32,
    /// [N²·m²/Hz] unmodelled torque spectral density
    torque_psd: f32,
    /// [-] relative inertia uncertainty
    inertia_uncertainty: f32,
    /// [rad²/s] attitude process noise
    attitude_psd: f32,
    /// [-] chi-square gate
    gate_chi2: f32,
    /// [-] consecutive rejections before a re-initialisation
    reinit_after: u32,
    /// [-] RK4 sub-steps per tick (1..=20)
    substeps: u32,
    /// [rad/s] largest plausible debris rate
    max_rate_rad_s: f32,
    /// [rad²/s²] convergence threshold on the largest rate variance
    conv_rate_var: f32,
    /// [rad²] convergence threshold on the largest attitude variance
    conv_att_var: f32,
    /// [N·m] torque uncertainty (1σ) while tension or direction are unknown: the
    /// pendulum torque at the sustained tension, `max(T_n, T_min) |a2|`
    unknown_torque_sigma_n_m: f32,
    /// the inertia identification's parameters
    id: InertiaIdParams,
}

impl EstimatorParams {
    pub(crate) fn of(config: &Config, plant: &Plant) -> EstimatorParams {
        let inertia = *plant.inertia();
        EstimatorParams {
            inertia,
            meas_var_rad2: config.pose_attitude_sigma_rad * config.pose_attitude_sigma_rad
                + config.tug_attitude_sigma_rad * config.tug_attitude_sigma_rad,
            torque_psd: config.est_torque_noise_n_m * config.est_torque_noise_n_m,
            inertia_uncertainty: config.est_inertia_uncertainty,
            attitude_psd: config.est_attitude_noise_rad * config.est_attitude_noise_rad,
            gate_chi2: config.est_gate_chi2,
            reinit_after: config.est_reinit_after_rejections,
            substeps: config.est_substeps,
            max_rate_rad_s: config.est_max_rate_rad_s,
            conv_rate_var: config.est_converged_rate_sigma_rad_s
                * config.est_converged_rate_sigma_rad_s,
            conv_att_var: config.est_converged_attitude_sigma_rad
                * config.est_converged_attitude_sigma_rad,
            unknown_torque_sigma_n_m: plant.nominal_tension_n().max(config.tension_min_n)
                * plant.lever_m(),
            id: InertiaIdParams::of(
                config.est_identify_inertia,
                &inertia,
                config.est_inertia_uncertainty,
                plant.pendulum_stiffness_n_m(),
            ),
        }
    }
}

/// What the estimator stage passes on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// [-] estimated `q_NB2`
    pub q_nb2: UnitQuaternion<f32>,
    /// [rad/s] estimated inertial body rate in `B2`
    pub omega_b2_rad_s: Vector3<f32>,
    /// [-] the estimator has a state
    pub initialised: bool,
    /// [-] the estimator has converged (with hysteresis: the laws act on it)
    pub converged: bool,
    /// [-] initialised, enough samples accepted, and every σ within its convergence
    /// threshold this tick (no hysteresis)
    pub within_thresholds: bool,
    /// [rad] largest 1σ attitude uncertainty
    pub attitude_sigma_rad: f32,
    /// [rad/s] largest 1σ rate uncertainty
    pub rate_sigma_rad_s: f32,
    /// [kg·m²] identified moments `(J_xx, J_yy, J_zz)` about the `B2` axes
    pub inertia_kg_m2: [f32; 3],
    /// [kg·m²] their 1σ
    pub inertia_sigma_kg_m2: [f32; 3],
    /// [-] pose samples accepted
    pub accepted_count: u32,
    /// [-] pose samples rejected
    pub rejected_count: u32,
    /// [-] re-initialisations
    pub reinit_count: u32,
    /// [s] time since the last accepted pose sample
    pub since_accept_s: f32,
    /// [s] time since the last pose sample the estimator used (accepted, or initialised
    /// from); None before the first
    pub pose_age_s: Option<f32>,
    /// [-] the estimator started over this tick: re-initialised after consecutive
    /// rejections, or lost its integrity
    pub restarted: bool,
    /// [-] a pose sample was used this tick (accepted, or initialised from)
    pub pose_used: bool,
    /// [-] re-initialisations after a loss of integrity
    pub integrity_resets: u32,
    /// [-] why it last lost its integrity
    pub last_loss: IntegrityLoss,
}

/// What the propagation knows about the tether torque this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueModel {
    /// [N] measured tension (0 when unknown)
    pub tension_n: f32,
    /// [-] unit vector from the debris anchor toward the tug, in `N` (None when unknown)
    pub e_n: Option<Vector3<f32>>,
    /// [m] anchor position from `C2` in `B2` (`a2 + M2 δ`)
    pub p2_b2_m: Vector3<f32>,
    /// [N·m] extra torque uncertainty (1σ) when tension or direction are unknown
    pub extra_sigma_n_m: f32,
}

/// What a pose sample did to the estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseOutcome {
    /// The first sample of an initialisation pair was stored.
    Initialising,
    /// The estimator was (re)initialised from two samples.
    Initialised,
    /// The sample passed the gate and updated the state.
    Accepted,
    /// The sample failed the gate.
    Rejected,
    /// The sample is older than [`MAX_POSE_LAG_S`]: counted, not used.
    Late,
}

/// Multiplicative EKF for the debris attitude and rate.
#[derive(Debug, Clone)]
pub struct Estimator {
    params: EstimatorParams,
    initialised: bool,
    pending: Option<(UnitQuaternion<f32>, u64)>,
    q_nb2: UnitQuaternion<f32>,
    omega_b2_rad_s: Vector3<f32>,
    p: Mat6,
    consecutive_rejections: u32,
    accepted: u32,
    rejected: u32,
    reinits: u32,
    accepted_since_init: u32,
    since_accept_s: f32,
    /// [-] converged, with hysteresis (see [`CONVERGED_EXIT_VARIANCE_FACTOR`])
    converged: bool,
    /// [-] every σ within its threshold now (no hysteresis)
    within_thresholds: bool,
    /// [-] a pose sample has been used since the last reset
    used_any: bool,
    /// [-] the estimator started over during the current tick
    restarted: bool,
    /// [-] a pose sample was used during the current tick
    pose_used: bool,
    /// [-] re-initialisations after a loss of integrity
    integrity_resets: u32,
    /// [-] why it last lost its integrity
    last_loss: IntegrityLoss,
    /// [-] the torque model of the last propagation (the pose latency model uses it)
    torque: Option<TorqueModel>,
    /// the identified moments and the filter's sensitivity to them
    id: InertiaId,
    /// [kg·m²] the inertia propagated with (nominal, then identified)
    j_b2: Matrix3<f32>,
    /// [1/(kg·m²)] its inverse
    j_inv_b2: Matrix3<f32>,
    /// [1/(kg·m²)²] `J⁻¹ J⁻ᵀ` of it (the process noise's rate block)
    j_inv_j_inv_t_b2: Matrix3<f32>,
    /// [-] relative inertia uncertainty of the process noise (the prior's, then the
    /// identification's)
    inertia_uncertainty: f32,
    /// [-] running mean of the pose innovations' NIS (a rejected one counts at the gate)
    nis_mean: f32,
    /// [-] the NIS mean went above [`NIS_DOUBT`] and is not back below [`NIS_CLEAR`]:
    /// the process noise uses the prior's inertia uncertainty
    inertia_doubted: bool,
}

impl Estimator {
    /// New, uninitialised estimator for the configured debris and sensors.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &EstimatorParams) -> Estimator {
        Estimator {
            params: *params,
            initialised: false,
            pending: None,
            q_nb2: UnitQuaternion::identity(),
            omega_b2_rad_s: Vector3::zeros(),
            p: Mat6::identity(),
            consecutive_rejections: 0,
            accepted: 0,
            rejected: 0,
            reinits: 0,
            accepted_since_init: 0,
            since_accept_s: 0.0,
            converged: false,
            within_thresholds: false,
            used_any: false,
            restarted: false,
            pose_used: false,
            integrity_resets: 0,
            last_loss: IntegrityLoss::None,
            torque: None,
            id: InertiaId::new(&params.id),
            j_b2: *params.inertia.j_b2(),
            j_inv_b2: *params.inertia.j_inv_b2(),
            j_inv_j_inv_t_b2: *params.inertia.j_inv_j_inv_t_b2(),
            inertia_uncertainty: params.inertia_uncertainty,
            nis_mean: NIS_CONSISTENT,
            inertia_doubted: false,
        }
    }

    /// The inertia identification (read-only, for telemetry and tests).
    pub fn inertia_id(&self) -> &InertiaId {
        &self.id
    }

    /// [-] the pose innovations contradict the model (their running NIS mean went above
    /// [`NIS_DOUBT`] and is not back below [`NIS_CLEAR`]): the process noise uses the
    /// prior's inertia uncertainty, not the identification's.
    pub fn inertia_doubted(&self) -> bool {
        self.inertia_doubted
    }

    /// Take the identified moments into the process model and its noise (kept as they
    /// were if the identified inertia is not invertible in single precision).
    #[inline(never)]
    fn apply_identified(&mut self) {
        let j = self.id.inertia_b2();
        if let Some(j_inv) = j.try_inverse() {
            self.j_b2 = j;
            self.j_inv_b2 = j_inv;
            self.j_inv_j_inv_t_b2 = j_inv * j_inv.transpose();
            self.inertia_uncertainty = self.id.process_uncertainty();
        }
    }

    /// Stage 3 of the tick: propagate over `dt_s` with the tether torque the gate's
    /// measurements give, then apply this tick's pose sample if it is new and recent.
    pub fn tick(&mut self, dt_s: f32, sensed: &Sensed) -> Estimate {
        self.restarted = false;
        self.pose_used = false;
        let known = sensed.tension_n.is_some() && sensed.e_n.is_some();
        let torque_model = TorqueModel {
            tension_n: sensed.tension_n.unwrap_or(0.0),
            e_n: sensed.e_n,
            p2_b2_m: sensed.p2_b2_m,
            extra_sigma_n_m: if known {
                0.0
            } else {
                self.params.unknown_torque_sigma_n_m
            },
        };
        self.propagate_unchecked(dt_s, &torque_model);
        if let (Some(pose), Some(tug)) = (sensed.pose, sensed.tug) {
            if pose.is_new {
                // Tug attitude at the image time, from its rate.
                let dt_tp = if pose.t_us >= tug.t_us {
                    (pose.t_us - tug.t_us) as f32 * S_PER_US
                } else {
                    -((tug.t_us - pose.t_us) as f32 * S_PER_US)
                };
                let dt_tp = dt_tp.clamp_to(-MAX_TUG_EXTRAPOLATION_S, MAX_TUG_EXTRAPOLATION_S);
                let q_nb1 = tug.q_nb1 * exp_map(tug.omega_b1_rad_s * dt_tp);
                let outcome = self.apply_pose(q_nb1 * pose.q_b1b2, pose.t_us, pose.lag_s);
                self.pose_used =
                    matches!(outcome, PoseOutcome::Accepted | PoseOutcome::Initialised);
            }
        }
        // one integrity check per tick, after the propagation and the update
        self.settle();
        self.estimate()
    }

    /// The state and its quality, as passed on to the next stages.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            q_nb2: self.q_nb2,
            omega_b2_rad_s: self.omega_b2_rad_s,
            initialised: self.initialised,
            converged: self.is_converged(),
            within_thresholds: self.within_thresholds,
            attitude_sigma_rad: self.attitude_sigma_rad(),
            rate_sigma_rad_s: self.rate_sigma_rad_s(),
            inertia_kg_m2: self.id.moments_kg_m2(),
            inertia_sigma_kg_m2: self.id.sigmas_kg_m2(),
            accepted_count: self.accepted,
            rejected_count: self.rejected,
            reinit_count: self.reinits,
            since_accept_s: self.since_accept_s,
            pose_age_s: self.used_any.then_some(self.since_accept_s),
            restarted: self.restarted,
            pose_used: self.pose_used,
            integrity_resets: self.integrity_resets,
            last_loss: self.last_loss,
        }
    }

    /// Forget the state (counters included); the next two pose samples initialise it.
    pub fn reset(&mut self) {
        self.initialised = false;
        self.pending = None;
        self.q_nb2 = UnitQuaternion::identity();
        self.omega_b2_rad_s = Vector3::zeros();
        self.p = Mat6::identity();
        self.consecutive_rejections = 0;
        self.accepted = 0;
        self.rejected = 0;
        self.reinits = 0;
        self.accepted_since_init = 0;
        self.since_accept_s = 0.0;
        self.id = InertiaId::new(&self.params.id);
        self.j_b2 = *self.params.inertia.j_b2();
        self.j_inv_b2 = *self.params.inertia.j_inv_b2();
        self.j_inv_j_inv_t_b2 = *self.params.inertia.j_inv_j_inv_t_b2();
        self.inertia_uncertainty = self.params.inertia_uncertainty;
        self.nis_mean = NIS_CONSISTENT;
        self.inertia_doubted = false;
        self.converged = false;
        self.within_thresholds = false;
        self.used_any = false;
        self.restarted = false;
        self.pose_used = false;
        self.integrity_resets = 0;
        self.last_loss = IntegrityLoss::None;
        self.torque = None;
    }

    #[inline(never)]
    fn lose_state(&mut self, why: IntegrityLoss) {
        // Integrity lost: start over from the measurements, keep the counters, say why.
        self.initialised = false;
        self.pending = None;
        self.q_nb2 = UnitQuaternion::identity();
        self.omega_b2_rad_s = Vector3::zeros();
        self.p = Mat6::identity();
        self.accepted_since_init = 0;
        self.converged = false;
        self.within_thresholds = false;
        self.restarted = true;
        self.integrity_resets = self.integrity_resets.saturating_add(1);
        self.last_loss = why;
    }

    /// [-] true once two pose samples have given a state.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// [-] true when initialised, enough samples accepted and the covariance is below the
    /// convergence thresholds (once converged: until it exceeds them by
    /// [`CONVERGED_EXIT_VARIANCE_FACTOR`]).
    pub fn is_converged(&self) -> bool {
        self.converged
    }

    /// Re-evaluate convergence after a propagation or an update.
    fn refresh_converged(&mut self) {
        // variances against σ²: no square root (software on the M4F)
        let (rate, att) = (self.max_variance(3), self.max_variance(0));
        let (conv_rate, conv_att) = (self.params.conv_rate_var, self.params.conv_att_var);
        let ready = self.initialised && self.accepted_since_init >= MIN_ACCEPTED_TO_CONVERGE;
        let within = |f: f32| rate <= conv_rate * f && att <= conv_att * f;
        self.within_thresholds = ready && within(1.0);
        self.converged = ready
            && if self.converged {
                within(CONVERGED_EXIT_VARIANCE_FACTOR)
            } else {
                within(1.0)
            };
    }

    /// [-] re-initialisations after a loss of integrity.
    pub fn integrity_resets(&self) -> u32 {
        self.integrity_resets
    }

    /// [-] why the estimator last lost its integrity.
    pub fn last_loss(&self) -> IntegrityLoss {
        self.last_loss
    }

    /// [-] estimated `q_NB2`.
    pub fn q_nb2(&self) -> UnitQuaternion<f32> {
        self.q_nb2
    }

    /// [rad/s] estimated inertial body rate in `B2`.
    pub fn omega_b2_rad_s(&self) -> Vector3<f32> {
        self.omega_b2_rad_s
    }

    /// [rad², rad²/s², rad²/s] error-state covariance `[δθ, δω]`.
    pub fn covariance(&self) -> Mat6 {
        self.p
    }

    /// [rad] largest 1σ attitude uncertainty.
    pub fn attitude_sigma_rad(&self) -> f32 {
        libm::sqrtf(self.max_variance(0))
    }

    /// [rad/s] largest 1σ rate uncertainty.
    pub fn rate_sigma_rad_s(&self) -> f32 {
        libm::sqrtf(self.max_variance(3))
    }

    /// Largest of the three diagonal covariance entries from `first` (0 attitude, 3 rate),
    /// at least 0.
    fn max_variance(&self, first: usize) -> f32 {
        let mut max = 0.0;
        for i in first..first + 3 {
            match self.p.get((i, i)) {
                Some(&v) if v > max => max = v,
                _ => {}
            }
        }
        max
    }

    /// [-] pose samples accepted.
    pub fn accepted_count(&self) -> u32 {
        self.accepted
    }

    /// [-] pose samples rejected by the gate.
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// [-] re-initialisations after consecutive rejections.
    pub fn reinit_count(&self) -> u32 {
        self.reinits
    }

    /// [s] time since the last accepted (or initialising) pose sample.
    pub fn time_since_accept_s(&self) -> f32 {
        self.since_accept_s
    }

    #[inline(never)]
    fn torque_b2(&self, q: &UnitQuaternion<f32>, tm: &TorqueModel) -> Vector3<f32> {
        match tm.e_n {
            Some(e_n) if tm.tension_n > 0.0 => {
                let e_b2 = q.inverse_transform_vector(&e_n);
                tm.p2_b2_m.cross(&e_b2) * tm.tension_n
            }
            _ => Vector3::zeros(),
        }
    }

    #[inline(never)]
    fn omega_dot(&self, omega: &Vector3<f32>, torque: &Vector3<f32>) -> Vector3<f32> {
        self.j_inv_b2 * (torque - omega.cross(&(self.j_b2 * omega)))
    }

    /// Propagate state and covariance over `dt_s` (no-op when not initialised), then check
    /// the filter's integrity.
    pub fn propagate(&mut self, dt_s: f32, tm: &TorqueModel) {
        self.propagate_unchecked(dt_s, tm);
        self.settle();
    }

    /// Check the filter's integrity (re-initialising it when lost) and re-evaluate
    /// convergence.
    #[inline(never)]
    fn settle(&mut self) {
        self.check_integrity();
        self.refresh_converged();
    }

    #[inline(never)]
    fn propagate_unchecked(&mut self, dt_s: f32, tm: &TorqueModel) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let dt = dt_s.min(MAX_PROPAGATION_S);
        self.since_accept_s = (self.since_accept_s + dt).min(MAX_SINCE_ACCEPT_S);
        if !self.initialised {
            return;
        }
        // A tension that cannot be believed is no tension, and its torque is unknown.
        let believed = tm.tension_n.is_finite();
        let tm = TorqueModel {
            tension_n: if believed {
                tm.tension_n.clamp_to(0.0, MAX_MODEL_TENSION_N)
            } else {
                0.0
            },
            extra_sigma_n_m: if believed {
                tm.extra_sigma_n_m
            } else {
                tm.extra_sigma_n_m.max(self.params.unknown_torque_sigma_n_m)
            },
            ..*tm
        };
        self.torque = Some(tm);
        // Nominal state: RK4 on (q, ω), torque re-evaluated with the propagating attitude so
        // the pendulum restoring torque is integrated, not frozen.
        let n = self.params.substeps;
        let h = dt / n as f32;
        let mut q = *self.q_nb2.quaternion();
        let mut w = self.omega_b2_rad_s;
        for _ in 0..n {
            let f = |q: &Quaternion<f32>, w: &Vector3<f32>| {
                let qu = UnitQuaternion::from_quaternion(*q);
                let tau = self.torque_b2(&qu, &tm);
                let qd = q * Quaternion::from_imag(*w) * 0.5;
                (qd, self.omega_dot(w, &tau))
            };
            let (k1q, k1w) = f(&q, &w);
            let (k2q, k2w) = f(&(q + k1q * (0.5 * h)), &(w + k1w * (0.5 * h)));
            let (k3q, k3w) = f(&(q + k2q * (0.5 * h)), &(w + k2w * (0.5 * h)));
            let (k4q, k4w) = f(&(q + k3q * h), &(w + k3w * h));
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (h / 6.0);
        }
        let q_new = UnitQuaternion::from_quaternion(q);
        let w_new = w;

        // Covariance with the Jacobian at the start of the step.
        let (j, j_inv) = (self.j_b2, self.j_inv_b2);
        let w0 = self.omega_b2_rad_s;
        let jw = j * w0;
        let mut f = Mat6::zeros();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&w0)));
        f.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        let tau0 = self.torque_b2(&self.q_nb2, &tm);
        if let Some(e_n) = tm.e_n {
            let e_b2 = self.q_nb2.inverse_transform_vector(&e_n);
            let f_wt = j_inv * skew(&tm.p2_b2_m) * skew(&e_b2) * tm.tension_n;
            f.fixed_view_mut::<3, 3>(3, 0).copy_from(&f_wt);
        }
        let f_ww = j_inv * (skew(&jw) - skew(&w0) * j);
        f.fixed_view_mut::<3, 3>(3, 3).copy_from(&f_ww);
        // Φ = I + F dt + ½ (F dt)², built in place (see `scale_in_place`)
        let mut fdt = f;
        scale_in_place(fdt.as_mut_slice(), dt);
        let mut phi = fdt;
        for i in 0..6 {
            if let Some(x) = phi.get_mut((i, i)) {
                *x += 1.0;
            }
        }
        axpy_in_place(phi.as_mut_slice(), 0.5, mul6(&fdt, &fdt).as_slice());
        let wdot0 = self.omega_dot(&w0, &tau0);
        self.id
            .propagate(&phi, &w0, &wdot0, &j_inv, tau0.norm(), dt);

        let model_torque = w0.cross(&jw).norm() + tau0.norm();
        let eps = self.process_inertia_uncertainty() * model_torque;
        let extra = if tm.extra_sigma_n_m.is_finite() {
            tm.extra_sigma_n_m.clamp_to(0.0, MAX_EXTRA_TORQUE_SIGMA_N_M)
        } else {
            MAX_EXTRA_TORQUE_SIGMA_N_M
        };
        let torque_var = self.params.torque_psd + eps * eps + extra * extra;
        // Q is block diagonal: added where it is not zero
        let mut p = sandwich6(&phi, &self.p);
        let att_var = self.params.attitude_psd * dt;
        for i in 0..3 {
            if let Some(x) = p.get_mut((i, i)) {
                *x += att_var;
            }
        }
        let mut p_ww = p.fixed_view_mut::<3, 3>(3, 3);
        p_ww += self.j_inv_j_inv_t_b2 * (torque_var * dt);
        self.p = p;
        self.q_nb2 = q_new;
        self.omega_b2_rad_s = w_new;
    }

    /// Process a new pose sample: `q_nb2_meas` taken `lag_s` before the current state time.
    ///
    /// `t_pose_us` is the sample time (used for the initialisation finite difference). A
    /// sample older than [`MAX_POSE_LAG_S`] (or with a lag that is not a number) is counted
    /// and refused ([`PoseOutcome::Late`]).
    ///
    /// The latency is modelled by the propagation over the lag: with `a = ω̂Δ − ½ω̇Δ²` the
    /// body rotation over the lag (`ω̇` from Euler's equations and the last torque model),
    /// the prediction is `q̂ ⊗ exp(−a)` and the attitude error at the image time is
    /// `R(a) δθ − Δ J_l(a) δω`. The residual is rotated back by `R(a)ᵀ` into the current
    /// body frame, where the error is `δθ − Δ J_r(a) δω` (`R(a)ᵀ J_l(a) = J_r(a)`; the
    /// measurement noise is isotropic, so the rotation changes neither the gate nor the
    /// gain). The update takes `J_r(a) = I`: the term left out, `½ Δ [a]× δω`, is at most
    /// `½ · 0.1 rad · 0.5 s · 1e-3 rad/s ≈ 3e-5 rad` for a 12 °/s tumble seen 0.5 s late,
    /// 1/700 of the pose noise (`docs/controller.md` §1).
    pub fn update_pose(
        &mut self,
        q_nb2_meas: UnitQuaternion<f32>,
        t_pose_us: u64,
        lag_s: f32,
    ) -> PoseOutcome {
        let outcome = self.apply_pose(q_nb2_meas, t_pose_us, lag_s);
        self.settle();
        outcome
    }

    #[inline(never)]
    fn apply_pose(
        &mut self,
        q_nb2_meas: UnitQuaternion<f32>,
        t_pose_us: u64,
        lag_s: f32,
    ) -> PoseOutcome {
        if lag_s.is_nan() || lag_s.abs() > MAX_POSE_LAG_S {
            self.rejected = self.rejected.saturating_add(1);
            return PoseOutcome::Late;
        }
        let lag = lag_s.max(0.0);
        if !self.initialised {
            return self.try_initialise(q_nb2_meas, t_pose_us, lag);
        }
        let q_lag = self.lag_rotation(lag);
        let q_pred = self.q_nb2 * q_lag.inverse();
        // residual in the body frame of the image time, rotated to the current one
        let r = q_lag.transform_vector(&rotation_vector(&(q_pred.inverse() * q_nb2_meas)));
        // H = [I, −lag·I]: H·P is the attitude rows minus lag times the rate rows, and
        // P·Hᵀ = (H·P)ᵀ as P is symmetric, so no product with H is ever formed.
        let hp: Mat3x6 = self.p.fixed_rows::<3>(0) - self.p.fixed_rows::<3>(3) * lag;
        let r_mat = Matrix3::identity() * self.params.meas_var_rad2;
        let s = hp.fixed_columns::<3>(0) - hp.fixed_columns::<3>(3) * lag + r_mat;
        let Some(s_inv) = inverse_if_positive_definite(&s) else {
            // S = HPHᵀ + R with R positive definite: P itself is broken
            self.lose_state(IntegrityLoss::InnovationNotPositive);
            return self.try_initialise(q_nb2_meas, t_pose_us, lag);
        };
        let nis = (r.transpose() * s_inv * r).x;
        self.track_nis(nis);
        // a negative NIS (rounding in an S near singular) or NaN is no evidence either way
        if !(nis >= 0.0 && nis <= self.params.gate_chi2) {
            return self.reject(q_nb2_meas, t_pose_us, lag);
        }
        let k: Mat6x3 = hp.transpose() * s_inv;
        // the moments learn from the prediction error before the state takes it in
        if self.id.update(&r, &s, lag) {
            self.apply_identified();
        }
        let dx: Vec6 = k * r;
        let dtheta = Vector3::new(dx.x, dx.y, dx.z);
        let domega = Vector3::new(dx.w, dx.a, dx.b);
        self.q_nb2 *= exp_map(dtheta);
        self.omega_b2_rad_s += domega;
        // I − K H with H = [I, −lag·I]: the columns of K subtracted, lag times them added
        let mut ikh = Mat6::identity();
        let mut left = ikh.fixed_columns_mut::<3>(0);
        left -= k;
        let mut right = ikh.fixed_columns_mut::<3>(3);
        right += k * lag;
        // Joseph form: symmetric positive definite for any gain, also in f32.
        let mut p = sandwich6(&ikh, &self.p);
        axpy_in_place(
            p.as_mut_slice(),
            self.params.meas_var_rad2,
            (k * k.transpose()).as_slice(),
        );
        self.p = p;
        self.id.correct(&k, lag);
        self.accepted = self.accepted.saturating_add(1);
        self.accepted_since_init = self.accepted_since_init.saturating_add(1);
        self.consecutive_rejections = 0;
        self.pending = None;
        self.since_accept_s = 0.0;
        PoseOutcome::Accepted
    }

    /// The body rotation over the lag, `exp(a)` with `a = ω̂Δ − ½ω̇Δ²` in `B2` (`ω̇` from
    /// Euler's equations and the last torque model).
    fn lag_rotation(&self, lag: f32) -> UnitQuaternion<f32> {
        if lag <= 0.0 {
            return UnitQuaternion::identity();
        }
        let w = self.omega_b2_rad_s;
        let tau = match &self.torque {
            Some(tm) => self.torque_b2(&self.q_nb2, tm),
            None => Vector3::zeros(),
        };
        exp_map(w * lag - self.omega_dot(&w, &tau) * (0.5 * lag * lag))
    }

    /// [-] the relative inertia uncertainty the process noise uses: the identification's,
    /// or the prior's while the innovations contradict the identified inertia.
    fn process_inertia_uncertainty(&self) -> f32 {
        if self.inertia_doubted {
            self.params.inertia_uncertainty
        } else {
            self.inertia_uncertainty
        }
    }

    /// The running NIS mean and the doubt it decides (with hysteresis between
    /// [`NIS_CLEAR`] and [`NIS_DOUBT`]); a NIS beyond the gate counts at the gate, a
    /// negative or NaN one not at all.
    fn track_nis(&mut self, nis: f32) {
        if nis.is_nan() || nis < 0.0 {
            return;
        }
        let x = nis.min(self.params.gate_chi2);
        self.nis_mean += NIS_MEAN_WEIGHT * (x - self.nis_mean);
        if self.nis_mean > NIS_DOUBT {
            self.inertia_doubted = true;
        } else if self.nis_mean < NIS_CLEAR {
            self.inertia_doubted = false;
        }
    }

    /// Count a refused sample; after `est_reinit_after_rejections` in a row, restart from
    /// two fresh samples so that a true jump (or a diverged state) is not locked out.
    fn reject(&mut self, q_meas: UnitQuaternion<f32>, t_us: u64, lag: f32) -> PoseOutcome {
        self.rejected = self.rejected.saturating_add(1);
        self.consecutive_rejections = self.consecutive_rejections.saturating_add(1);
        if self.pending.is_some() {
            let before = self.reinits;
            let out = self.try_initialise(q_meas, t_us, lag);
            if out == PoseOutcome::Initialised {
                self.reinits = before.saturating_add(1);
                self.restarted = true;
                return out;
            }
        } else if self.consecutive_rejections >= self.params.reinit_after {
            self.pending = Some((q_meas, t_us));
        }
        PoseOutcome::Rejected
    }

    fn try_initialise(&mut self, q_meas: UnitQuaternion<f32>, t_us: u64, lag: f32) -> PoseOutcome {
        let Some((q1, t1)) = self.pending else {
            self.pending = Some((q_meas, t_us));
            return PoseOutcome::Initialising;
        };
        let dt = if t_us > t1 {
            (t_us - t1) as f32 * S_PER_US
        } else {
            0.0
        };
        if !(INIT_SPACING_S.0..=INIT_SPACING_S.1).contains(&dt) {
            self.pending = Some((q_meas, t_us));
            return PoseOutcome::Initialising;
        }
        let omega = rotation_vector(&(q1.inverse() * q_meas)) / dt;
        if omega.norm().is_nan() || omega.norm() > self.params.max_rate_rad_s {
            // Implausible pair (an outlier in it): keep the newer sample as the first.
            self.pending = Some((q_meas, t_us));
            return PoseOutcome::Initialising;
        }
        let var = self.params.meas_var_rad2;
        // ω = (θ2 − θ1)/dt: var(ω) = 2σ²/dt², cov(θ2, ω) = σ²/dt; then move to `now`.
        let mut p = Mat6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * var));
        p.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(Matrix3::identity() * (var / dt)));
        p.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(Matrix3::identity() * (var / dt)));
        p.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * (2.0 * var / (dt * dt))));
        let mut phi = Mat6::identity();
        phi.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(Matrix3::identity() * lag));
        self.p = sandwich6(&phi, &p);
        self.q_nb2 = q_meas * exp_map(omega * lag);
        self.omega_b2_rad_s = omega;
        self.initialised = true;
        self.id.restart_sensitivity();
        self.nis_mean = NIS_CONSISTENT;
        self.inertia_doubted = false;
        self.pending = None;
        self.consecutive_rejections = 0;
        self.accepted_since_init = 0;
        self.since_accept_s = 0.0;
        self.used_any = true;
        PoseOutcome::Initialised
    }

    /// Symmetrise and bound the covariance, then check the state: finite, rate within its
    /// limit, covariance positive definite. A failure re-initialises the filter and is
    /// reported; nothing is repaired in place.
    fn check_integrity(&mut self) {
        if !self.initialised {
            return;
        }
        // One sum instead of seven tests: a NaN or ±∞ makes it non-finite (so would an
        // overflow, and a state that large is lost anyway). A non-finite covariance entry
        // fails the LDLᵀ test below.
        let q = self.q_nb2.quaternion();
        let sum = q.coords.sum() + self.omega_b2_rad_s.sum();
        let max_rate = RATE_CLAMP_FACTOR * self.params.max_rate_rad_s;
        let loss = if !sum.is_finite() {
            IntegrityLoss::NonFinite
        } else if self.omega_b2_rad_s.norm_squared() > max_rate * max_rate {
            IntegrityLoss::RateDiverged
        } else {
            self.p = symmetric_bounded(&self.p);
            if positive_definite6(&self.p) {
                return;
            }
            IntegrityLoss::NotPositiveDefinite
        };
        self.lose_state(loss);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{Estimator, IntegrityLoss, Mat6, PoseOutcome};
    use crate::config::Config;
    use crate::params::Params;
    use nalgebra::UnitQuaternion;

    #[test]
    fn an_innovation_covariance_that_is_not_positive_definite_restarts_the_filter_and_says_so() {
        let p = Params::new(&Config::scenario_of_record()).unwrap();
        let mut est = Estimator::new(p.estimator());
        est.update_pose(UnitQuaternion::identity(), 0, 0.0);
        est.update_pose(UnitQuaternion::identity(), 200_000, 0.0);
        assert!(est.is_initialised());
        // a covariance that has lost its definiteness (here by hand)
        est.p = -Mat6::identity();
        let out = est.update_pose(UnitQuaternion::identity(), 400_000, 0.0);
        assert_eq!(
            out,
            PoseOutcome::Initialising,
            "the sample starts a new pair"
        );
        assert_eq!(est.last_loss(), IntegrityLoss::InnovationNotPositive);
        assert_eq!(est.integrity_resets(), 1);
        assert!(!est.is_initialised());
    }
}
