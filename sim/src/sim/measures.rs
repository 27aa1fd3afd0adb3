//! The SPEC §5 measures of the truth at one instant, and the truth the devices sample.

use nalgebra::{UnitQuaternion, Vector3};

use crate::devices::TruthSample;
use crate::lumped::TetherShape;
use crate::model::{system_frame, Model, State, StateVec};

/// Derived measures of the truth at one instant (SPEC §5, all relative to `O`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// [rad/s] debris rate relative to `O` perpendicular to the tether
    pub w_perp_rad_s: f64,
    /// [rad/s] debris rate relative to `O` along the tether
    pub w_par_rad_s: f64,
    /// [rad] angle between `p2` and `e`
    pub anchor_angle_rad: f64,
    /// [-] `e` in `B2`
    pub e_b2: Vector3<f64>,
    /// [m] centre-of-mass separation
    pub separation_m: f64,
}

/// Compute the SPEC §5 measures, the truth the devices sample, and [m] the
/// anchor-to-anchor distance ρ at state `y` of `model`.
pub fn measure(model: &Model, t: f64, y: &StateVec) -> (Measures, TruthSample, f64) {
    measure_with(model, t, y, None)
}

/// [`measure`] with the tether's shape when it has mass (a lumped tether): the measures
/// about the debris take the direction of the segment at the debris, the load cell and the
/// exit-angle sensor the tension and direction of the segment at the tug. Without a shape,
/// both ends see the anchor-to-anchor line, as in [`measure`].
pub fn measure_with(
    model: &Model,
    t: f64,
    y: &StateVec,
    shape: Option<&TetherShape>,
) -> (Measures, TruthSample, f64) {
    let s = State::view(y);
    let mut k = model.kinematics(y);
    let (e_tug_n, tension_n) = match shape {
        Some(sh) => {
            k.e_n = sh.e_debris_n;
            (sh.e_tug_n, sh.tension_tug_n)
        }
        None => (k.e_n, k.tension_n),
    };
    let frame = system_frame(&model.params, y);
    let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
    let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
    let e_b2 = q_nb2.inverse_transform_vector(&k.e_n);
    let w_rel = s.w2 - q_nb2.inverse_transform_vector(&frame.omega_on_n);
    let w_par = w_rel.dot(&e_b2);
    let w_perp = (w_rel - e_b2 * w_par).norm();
    let cosang = (k.p2_b2_m.normalize().dot(&e_b2)).clamp(-1.0, 1.0);
    let m = Measures {
        w_perp_rad_s: w_perp,
        w_par_rad_s: w_par,
        anchor_angle_rad: cosang.acos(),
        e_b2,
        separation_m: (s.r1 - s.r2).norm(),
    };
    let truth = TruthSample {
        t_s: t,
        q_nb1,
        omega_b1_rad_s: s.w1,
        omega_on_n_rad_s: frame.omega_on_n,
        q_nb2,
        r21_n_m: s.r2 - s.r1,
        e_n: e_tug_n,
        tension_n,
        len_m: s.len,
        len_rate_m_s: s.len_rate,
        offset_m: s.offset,
        at_min_stop: model.discrete.at_min_stop,
        at_max_stop: model.discrete.at_max_stop,
    };
    (m, truth, k.rho_m)
}
