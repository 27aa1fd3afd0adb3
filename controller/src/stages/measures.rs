//! Stage 4 of the tick, the measures: the debris rate relative to the orbital frame and
//! its geometry relative to the tether, from the estimate and the gated direction.
//!
//! `e_B2 = R_B2N e_N`, `ω_rel = ω̂_B2 − R_B2N ω_ON_N`, `ω∥ = ω_rel·e`,
//! `ω⊥ = |ω_rel − ω∥ e|`, anchor angle `∠(p2, e_B2)`. Stateless.

use crate::math::angle_between;
use crate::stages::estimator::Estimate;
use crate::stages::gate::Sensed;
use nalgebra::Vector3;

/// What the measures stage passes on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EstimatedMeasures {
    /// [rad/s] estimated debris rate relative to `O`, in `B2` (0 before the estimator has
    /// a state)
    pub omega_rel_b2_rad_s: Vector3<f32>,
    /// [-] unit vector from the debris anchor toward the tug, in `B2` (None without an
    /// estimate or a fresh direction)
    pub e_b2: Option<Vector3<f32>>,
    /// [rad/s] rate relative to `O` perpendicular to the tether (0 without `e_b2`)
    pub omega_perp_rad_s: f32,
    /// [rad/s] rate relative to `O` along the tether, toward the tug (0 without `e_b2`)
    pub omega_par_rad_s: f32,
    /// [rad] angle between `p2` and `e` (0 without `e_b2`)
    pub anchor_angle_rad: f32,
}

impl EstimatedMeasures {
    /// The measures of this tick.
    #[inline]
    pub fn of(estimate: &Estimate, sensed: &Sensed) -> EstimatedMeasures {
        let q_nb2 = estimate.q_nb2;
        let omega_on_n = sensed
            .tug
            .map(|t| t.omega_on_n_rad_s)
            .unwrap_or_else(Vector3::zeros);
        let omega_rel = if estimate.initialised {
            estimate.omega_b2_rad_s - q_nb2.inverse_transform_vector(&omega_on_n)
        } else {
            Vector3::zeros()
        };
        let e_b2 = match (estimate.initialised, sensed.e_n) {
            (true, Some(e)) => Some(q_nb2.inverse_transform_vector(&e)),
            _ => None,
        };
        let (omega_perp, omega_par, anchor_angle) = match e_b2 {
            Some(e) => {
                let par = omega_rel.dot(&e);
                (
                    (omega_rel - e * par).norm(),
                    par,
                    angle_between(&sensed.p2_b2_m, &e),
                )
            }
            None => (0.0, 0.0, 0.0),
        };
        EstimatedMeasures {
            omega_rel_b2_rad_s: omega_rel,
            e_b2,
            omega_perp_rad_s: omega_perp,
            omega_par_rad_s: omega_par,
            anchor_angle_rad: anchor_angle,
        }
    }
}
