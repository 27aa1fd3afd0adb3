//! The reel law's tension loop as the pre-check models it (`docs/precheck.md` §4d): the
//! in-phase share of a tension-reference modulation that reaches the tension, `Re H(jω)`,
//! and the reference's rooms around the mean. Its gains are copies of the reel law's,
//! made when the configuration is parsed (`Params::new`): the pre-check reads no other
//! stage's parameters.

use crate::math::ClampTo;

/// The reel law's tension loop (`reel_law.rs`, `docs/controller.md` §3) seen from its
/// reference: how much of a modulation request reaches the tension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ReelLoop {
    /// [N/m] axial stiffness `EA/l` at the planned length
    pub(crate) stiffness_n_m: f32,
    /// [kg] reduced mass `m*`
    pub(crate) reduced_mass_kg: f32,
    /// [m/(s·N)] proportional gain `k_P = ω_c / k`
    pub(crate) kp_m_s_n: f32,
    /// [s] span-rate observer time constant
    pub(crate) observer_s: f32,
    /// [N/m] outer-loop stiffness `k_l`
    pub(crate) outer_stiffness_n_m: f32,
    /// [N·s/m] outer-loop damping `k_v`
    pub(crate) outer_damping_n_s_m: f32,
    /// [s] winch rate-loop lag
    pub(crate) winch_lag_s: f32,
    /// [s] time constant of the base-tension tracker
    pub(crate) base_s: f32,
    /// [N/s] slew limit of the tension reference
    pub(crate) slew_n_s: f32,
    /// [N·s/m] modulation gain `k_E`
    pub(crate) gain_n_s_m: f32,
    /// [N] floor of the reference (the reel law's, scaled for a weak tow)
    pub(crate) floor_n: f32,
    /// [N] ceiling of the reference
    pub(crate) ceiling_n: f32,
    /// [N] room of the reference below the mean (the reel law's scaled floor)
    pub(crate) room_dn_n: f32,
    /// [N] room of the reference above the mean
    pub(crate) room_up_n: f32,
}

/// Complex product `a·b` of `(re, im)` pairs.
fn c_mul(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// Complex quotient `a/b` of `(re, im)` pairs (non-finite when `b = 0`).
fn c_div(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

/// [N] `⟨|sin ψ| min(A |sin ψ|, c)⟩` over a period: the component in phase with a
/// sinusoid of a request of amplitude `amp_n` (N) clipped at `clip_n` (N), per unit
/// amplitude of the sinusoid; `A/2` unclipped, `(2/π) c` for a square wave.
fn clipped_in_phase_n(amp_n: f32, clip_n: f32) -> f32 {
    let c = clip_n.max(0.0);
    // NaN-safe: only a positive amplitude contributes
    if amp_n.is_nan() || amp_n <= 0.0 || c.is_nan() {
        return 0.0;
    }
    if amp_n <= c {
        return 0.5 * amp_n;
    }
    if amp_n.is_infinite() {
        // the square-wave limit
        return core::f32::consts::FRAC_2_PI * c;
    }
    let r = c / amp_n;
    let cos_psi = libm::sqrtf((1.0 - r * r).max(0.0));
    // asin through atan2f (libm's asinf works in f64, software on the M4F)
    let psi0 = libm::atan2f(r, cos_psi);
    (amp_n * (psi0 - r * cos_psi) + 2.0 * c * cos_psi) / core::f32::consts::PI
}

impl ReelLoop {
    /// The loop with the reference's rooms around the sustained tension `tension_n` (N):
    /// the mean sits at `tension_n` clamped to the reference's floor and ceiling.
    pub(crate) fn around(&self, tension_n: f32) -> ReelLoop {
        let base_n = tension_n.min(self.ceiling_n).max(self.floor_n);
        ReelLoop {
            room_dn_n: (base_n - self.floor_n).max(0.0),
            room_up_n: (self.ceiling_n - base_n).max(0.0),
            ..*self
        }
    }

    /// [-] `Re H(jω)`, the in-phase share of a reference modulation at `omega_rad_s`
    /// (rad/s) that appears in the tension, in `[0, 1]` (0 for a non-positive frequency).
    ///
    /// Relative motion `m* ẍ = −T`, tether `T = k(x − l)`, winch `l̇ = W u`,
    /// `W = 1/(1 + τ_w s)`; the observer sees `F s x` (`F = 1/(1 + τ s)`), the reference
    /// is `B T + ΔT + k_v F s x + k_l l` (`B = 1/(1 + τ_b s)` the base tracker) and
    /// `u = F s x + k_P (T − T_ref)`. With `A = 1/(m* s²) + 1/k`:
    /// `H = W k_P / (s A − W F/(m* s) + W k_P (1 − B) + W k_P k_v F/(m* s) + W k_P k_l A)`.
    /// `H(0) = 0`: the thrust fixes the mean tension (`docs/controller.md` §3).
    pub(crate) fn tracking(&self, omega_rad_s: f32) -> f32 {
        let w = omega_rad_s;
        let m = self.reduced_mass_kg;
        if !(w > 0.0 && m > 0.0 && self.stiffness_n_m > 0.0) {
            return 0.0;
        }
        let one = (1.0, 0.0);
        let s = (0.0, w);
        let scale = |a: (f32, f32), k: f32| (a.0 * k, a.1 * k);
        let add = |a: (f32, f32), b: (f32, f32)| (a.0 + b.0, a.1 + b.1);
        let winch = c_div(one, (1.0, self.winch_lag_s * w));
        let obs = c_div(one, (1.0, self.observer_s * w));
        let base = c_div(one, (1.0, self.base_s * w));
        // A = 1/(m* s²) + 1/k = −1/(m* ω²) + 1/k
        let a = (1.0 / self.stiffness_n_m - 1.0 / (m * w * w), 0.0);
        let wkp = scale(winch, self.kp_m_s_n);
        // F/(m* s)
        let f_ms = c_div(obs, (0.0, m * w));
        let mut den = c_mul(s, a);
        den = add(den, scale(c_mul(winch, f_ms), -1.0));
        den = add(den, c_mul(wkp, (1.0 - base.0, -base.1)));
        den = add(den, scale(c_mul(wkp, f_ms), self.outer_damping_n_s_m));
        den = add(den, scale(c_mul(wkp, a), self.outer_stiffness_n_m));
        let h = c_div(wkp, den);
        if h.0.is_finite() {
            h.0.clamp_to(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// [N] `ρ m̄` of §4d: the tension change in phase with a sinusoid, per unit of its
    /// amplitude, that the loop delivers for a request of amplitude `request_n` (N) at
    /// `omega_rad_s` (rad/s) — slew-limited to `Ṫ_ref,max/ω`, clipped at the room below
    /// the mean in the half period that asks for less and at the room above in the other,
    /// times [`Self::tracking`].
    pub(crate) fn in_phase_n(&self, request_n: f32, omega_rad_s: f32) -> f32 {
        self.tracking(omega_rad_s.abs()) * self.clipped_n(request_n, omega_rad_s)
    }

    /// [N] `m̄` of §4d: [`Self::in_phase_n`] before the loop's filtering, per unit amplitude
    /// of the sinusoid.
    pub(crate) fn clipped_n(&self, request_n: f32, omega_rad_s: f32) -> f32 {
        let w = omega_rad_s.abs();
        let amp = if w > 0.0 && request_n > 0.0 {
            request_n.min(self.slew_n_s / w)
        } else {
            0.0
        };
        0.5 * (clipped_in_phase_n(amp, self.room_dn_n) + clipped_in_phase_n(amp, self.room_up_n))
    }
}
