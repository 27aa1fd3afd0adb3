//! Online identification of the debris's moments of inertia, inside the estimator.
//!
//! The debris is uncooperative: its inertia is known to ±20 % at best, and the estimator's
//! process model (Euler's equations) needs it. The moments on the diagonal of `J` in `B2`,
//! `θ = (J_xx, J_yy, J_zz)`, are identified by a recursive prediction-error method: the
//! filter's state estimate `x̂ = [δθ, ω]` depends on `θ` through the propagation, and its
//! sensitivity `S = ∂x̂/∂θ` (6×3) is propagated with the filter's own transition matrix,
//! `S ← Φ S + Γ`, `Γ = [0; ∂ω̇/∂θ dt]`, `∂ω̇/∂θ_i = −J⁻¹ (E_i ω̇ + ω × E_i ω)`, and
//! corrected with the filter's gain at each accepted pose, `S ← S − K Ψ`. A pose
//! innovation `r` then informs `θ` through `Ψ = H S`: a Gauss–Newton step
//! `θ ← θ + L r`, `L = P_θ Ψᵀ (Ψ P_θ Ψᵀ + S_r)⁻¹`, `P_θ ← P_θ − L Ψ P_θ`, starting from
//! the nominal inertia with the configuration's relative 1σ as the prior. The known tether
//! torque (measured tension, direction and offset) fixes the scale, not only the ratios.
//!
//! What the motion can tell: the tether torque `T p2 × e` is perpendicular to `e`, so the
//! moment about the towing line is seen only through the gyroscopic coupling and the
//! offset's small torque about it; its 1σ stays near the prior unless the debris tumbles
//! about it. The identification learns only while the tether torque is a sizeable share of
//! the pendulum's (`ID_EXCITATION_SHARE`): once stabilised there is nothing left to learn
//! from, and small unmodelled torques would otherwise bias it. Derivation and numbers:
//! `docs/controller.md` §1.

use crate::plant::DebrisInertia;
use nalgebra::{Matrix3, SMatrix, Vector3};
use tst_hal::field;

type Mat6 = SMatrix<f32, 6, 6>;
type Mat6x3 = SMatrix<f32, 6, 3>;

/// [-] the identification learns while the tether torque on the debris is at least this
/// share of the pendulum's largest, `T_n |a2|` (anchor angle ≳ 6°).
pub const ID_EXCITATION_SHARE: f32 = 0.1;
/// [-] an identified moment is kept within this factor of the nominal one, either way.
pub const ID_MAX_RATIO: f32 = 1.6;
/// [-] the relative inertia uncertainty the process noise keeps once identified (the
/// products of inertia are not identified).
pub const ID_UNCERTAINTY_FLOOR: f32 = 0.02;

/// The identification's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaIdParams {
    /// [-] identify (false: the nominal inertia is used throughout)
    enabled: bool,
    /// [kg·m²] nominal inertia (the prior mean; its products stay as they are)
    nominal_b2: Matrix3<f32>,
    /// [-] prior relative 1σ of each moment
    prior_rel_sigma: f32,
    /// [N·m] smallest tether torque the identification learns from
    min_torque_n_m: f32,
}

impl InertiaIdParams {
    pub(crate) fn of(
        enabled: bool,
        inertia: &DebrisInertia,
        prior_rel_sigma: f32,
        pendulum_torque_n_m: f32,
    ) -> InertiaIdParams {
        InertiaIdParams {
            enabled,
            nominal_b2: *inertia.j_b2(),
            prior_rel_sigma,
            min_torque_n_m: ID_EXCITATION_SHARE * pendulum_torque_n_m,
        }
    }
}

/// The identified moments, their covariance and the filter's sensitivity to them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaId {
    params: InertiaIdParams,
    /// [kg·m²] identified `(J_xx, J_yy, J_zz)`
    theta: Vector3<f32>,
    /// [kg²·m⁴] their covariance
    p: Matrix3<f32>,
    /// sensitivity of the filter's error state to `θ`, `∂x̂/∂θ`
    sens: Mat6x3,
    /// [-] the last propagation had enough torque to learn from
    learning: bool,
}

fn diagonal(j: &Matrix3<f32>) -> Vector3<f32> {
    Vector3::new(j.m11, j.m22, j.m33)
}

impl InertiaId {
    /// At the prior: the nominal moments, the configured relative 1σ.
    pub fn new(params: &InertiaIdParams) -> InertiaId {
        let theta = diagonal(&params.nominal_b2);
        let sigma = theta * params.prior_rel_sigma;
        InertiaId {
            params: *params,
            theta,
            p: Matrix3::from_diagonal(&sigma.component_mul(&sigma)),
            sens: Mat6x3::zeros(),
            learning: false,
        }
    }

    /// [kg·m²] identified moments `(J_xx, J_yy, J_zz)` about the `B2` axes.
    pub fn moments_kg_m2(&self) -> [f32; 3] {
        [self.theta.x, self.theta.y, self.theta.z]
    }

    /// [kg·m²] their 1σ.
    pub fn sigmas_kg_m2(&self) -> [f32; 3] {
        let s = |k: f32| libm::sqrtf(k.max(0.0));
        [s(self.p.m11), s(self.p.m22), s(self.p.m33)]
    }

    /// [-] largest relative 1σ of the three moments.
    pub fn rel_sigma(&self) -> f32 {
        let [a, b, c] = self.sigmas_kg_m2();
        (a / self.theta.x)
            .max(b / self.theta.y)
            .max(c / self.theta.z)
    }

    /// [-] relative inertia uncertainty for the filter's process noise: the largest
    /// relative 1σ, never below [`ID_UNCERTAINTY_FLOOR`] nor above the prior's.
    pub fn process_uncertainty(&self) -> f32 {
        let r = self.rel_sigma();
        if r.is_finite() {
            r.max(ID_UNCERTAINTY_FLOOR).min(self.params.prior_rel_sigma)
        } else {
            self.params.prior_rel_sigma
        }
    }

    /// [kg·m²] the inertia to propagate with: the nominal one with its diagonal replaced
    /// by the identified moments.
    pub fn inertia_b2(&self) -> Matrix3<f32> {
        let mut j = self.params.nominal_b2;
        j.m11 = self.theta.x;
        j.m22 = self.theta.y;
        j.m33 = self.theta.z;
        j
    }

    /// The filter restarted: its state no longer carries the old sensitivity.
    pub(crate) fn restart_sensitivity(&mut self) {
        self.sens = Mat6x3::zeros();
    }

    /// Propagation: `S ← Φ S + Γ` with the filter's transition `phi`, at the rate `w0`,
    /// its derivative `wdot` and `J⁻¹` of the step's start; `torque_n_m` is the magnitude
    /// of the tether torque the step used (the learning gate).
    #[inline(never)]
    pub(crate) fn propagate(
        &mut self,
        phi: &Mat6,
        w0: &Vector3<f32>,
        wdot: &Vector3<f32>,
        j_inv: &Matrix3<f32>,
        torque_n_m: f32,
        dt_s: f32,
    ) {
        if !self.params.enabled {
            return;
        }
        self.learning = torque_n_m >= self.params.min_torque_n_m;
        let mut gamma = Mat6x3::zeros();
        for i in 0..3 {
            let mut e_w = Vector3::zeros();
            let mut e_wdot = Vector3::zeros();
            if let (Some(a), Some(b), Some(x), Some(y)) = (
                e_w.get_mut(i),
                e_wdot.get_mut(i),
                w0.get(i).copied(),
                wdot.get(i).copied(),
            ) {
                *a = x;
                *b = y;
            }
            let d = -(j_inv * (e_wdot + w0.cross(&e_w))) * dt_s;
            gamma.fixed_view_mut::<3, 1>(3, i).copy_from(&d);
        }
        self.sens = phi * self.sens + gamma;
    }

    /// An accepted pose with innovation `r` [rad], innovation covariance `s` [rad²] and
    /// image lag `lag_s` [s]: the Gauss–Newton step on `θ`. Returns true when `θ` moved
    /// (the step is refused if it leaves a physical inertia within [`ID_MAX_RATIO`] of
    /// the nominal one).
    #[inline(never)]
    pub(crate) fn update(&mut self, r: &Vector3<f32>, s: &Matrix3<f32>, lag_s: f32) -> bool {
        if !(self.params.enabled && self.learning) {
            return false;
        }
        let psi = self.psi(lag_s);
        let Some(s_r_inv) = (psi * self.p * psi.transpose() + s).try_inverse() else {
            return false;
        };
        let l = self.p * psi.transpose() * s_r_inv;
        let theta = self.theta + l * r;
        let nominal = diagonal(&self.params.nominal_b2);
        let within = (0..3).all(|i| match (theta.get(i), nominal.get(i)) {
            (Some(t), Some(n)) => *t > *n / ID_MAX_RATIO && *t < *n * ID_MAX_RATIO,
            _ => false,
        });
        let mut j = self.params.nominal_b2;
        j.m11 = theta.x;
        j.m22 = theta.y;
        j.m33 = theta.z;
        let physical = field::inertia("identified inertia", j.transpose().into()).is_ok();
        let p = self.p - l * psi * self.p;
        let p = (p + p.transpose()) * 0.5;
        if !(within && physical && p.iter().all(|x| x.is_finite()))
            || p.m11 <= 0.0
            || p.m22 <= 0.0
            || p.m33 <= 0.0
        {
            return false;
        }
        self.theta = theta;
        self.p = p;
        true
    }

    /// After the filter's own correction with gain `k`: `S ← S − K Ψ`.
    #[inline(never)]
    pub(crate) fn correct(&mut self, k: &Mat6x3, lag_s: f32) {
        if self.params.enabled {
            self.sens -= k * self.psi(lag_s);
        }
    }

    /// `Ψ = H S`, `H = [I, −lag I]`.
    fn psi(&self, lag_s: f32) -> Matrix3<f32> {
        self.sens.fixed_rows::<3>(0) - self.sens.fixed_rows::<3>(3) * lag_s
    }
}
