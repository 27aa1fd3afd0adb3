//! The offset stage as the pre-check models it: a torque source that must reverse within
//! its travel, rate and acceleration limits and its servo lag.

use crate::math::{sin_cos, ClampTo};

/// [rad] below this reversal phase the stage counts as reversing instantly.
pub const INSTANT_REVERSAL_RAD: f32 = 1.0e-4;

/// The offset stage as a torque source that must reverse: travel, rate and acceleration
/// limits and the servo lag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OffsetStage {
    /// [m/s] rate limit
    pub(crate) rate_m_s: f32,
    /// [m/s²] acceleration limit of the command
    pub(crate) accel_m_s2: f32,
    /// [s] servo time constant
    pub(crate) lag_s: f32,
}

impl OffsetStage {
    /// [s] time to move from `−δ` to `+δ` (trapezoidal rate profile) plus the servo lag.
    pub(crate) fn reversal_s(&self, delta_m: f32) -> f32 {
        let (v, a) = (self.rate_m_s, self.accel_m_s2);
        if !(v > 0.0 && a > 0.0 && delta_m > 0.0) {
            return if delta_m > 0.0 { f32::INFINITY } else { 0.0 };
        }
        let span = 2.0 * delta_m;
        let move_s = if span >= v * v / a {
            span / v + v / a
        } else {
            2.0 * libm::sqrtf(span / a)
        };
        move_s + self.lag_s
    }

    /// [-] fraction of the ideal square-wave work `(2/π) T δ` the stage delivers when the
    /// torque must change sign every half period of an oscillation at `omega` (rad/s) and
    /// the stage reverses between `±δ` over the phase `φ = ω t_rev`: `sin φ / φ`, zero for
    /// `φ ≥ π` (a stage that cannot finish its reversal lags a quarter period: no net work).
    pub(crate) fn efficiency(&self, omega_rad_s: f32, delta_m: f32) -> f32 {
        let phi = omega_rad_s.abs() * self.reversal_s(delta_m);
        if !phi.is_finite() || phi >= core::f32::consts::PI {
            0.0
        } else if phi < INSTANT_REVERSAL_RAD {
            1.0
        } else {
            (sin_cos(phi).0 / phi).clamp_to(0.0, 1.0)
        }
    }
}
