//! Offset law: place the debris-side anchor so the tether torque damps the spin.
//!
//! The tether torque on the debris is `τ = T p2 × e` with `p2 = a2 + u·m_u + v·m_v`. The
//! fixed part `T a2 × e` is the undamped pendulum; the offset adds `A δ` with
//! `A = T [m_u × e, m_v × e]` (3×2). The law asks for a damping torque
//! `τ_d = −K_d ω_rel⊥` (plus an optional alignment term), solves the regularised least
//! squares `(AᵀA + λI) δ = Aᵀ τ_d`, then clamps to the travel and rate-limits against the
//! previous command. Derivation: `docs/controller.md` §2.

use crate::config::Config;
use crate::math::{normalize, saturate, slew, vec3};
use nalgebra::Vector3;

/// Offset law parameters (taken from [`Config`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetLaw {
    /// [-] first stage axis in `B2`
    pub axis_u_b2: Vector3<f32>,
    /// [-] second stage axis in `B2`
    pub axis_v_b2: Vector3<f32>,
    /// [m] anchor at zero offset in `B2`
    pub a2_b2_m: Vector3<f32>,
    /// [m] travel per axis
    pub travel_m: f32,
    /// [m] largest command change per tick (`v_off · tick`)
    pub step_m: f32,
    /// [m] largest change of the per-tick step per tick (`a_off · tick²`)
    pub step_change_m: f32,
    /// [N·m·s] damping gain
    pub damping_gain_n_m_s: f32,
    /// [N·m] alignment gain
    pub align_gain_n_m: f32,
    /// [N·m] desired-torque saturation
    pub torque_limit_n_m: f32,
    /// [-] regularisation as a fraction of `T`
    pub regularisation: f32,
    /// [-] false: reel-only policy, command is always zero
    pub enabled: bool,
}

impl OffsetLaw {
    /// The law for a (validated) configuration.
    pub fn new(config: &Config) -> OffsetLaw {
        OffsetLaw {
            axis_u_b2: vec3(config.offset_axis_u_b2).unwrap_or_else(Vector3::y),
            axis_v_b2: vec3(config.offset_axis_v_b2).unwrap_or_else(Vector3::z),
            a2_b2_m: vec3(config.anchor_a2_b2_m).unwrap_or_else(Vector3::x),
            travel_m: config.offset_travel_m,
            step_m: config.offset_max_rate_m_s * config.tick_s,
            step_change_m: config.offset_max_accel_m_s2 * config.tick_s * config.tick_s,
            damping_gain_n_m_s: config.offset_damping_gain_n_m_s,
            align_gain_n_m: config.offset_align_gain_n_m,
            torque_limit_n_m: config.offset_torque_limit_n_m,
            regularisation: config.offset_regularisation,
            enabled: config.offset_enabled,
        }
    }

    /// [m] anchor position `p2 = a2 + u m_u + v m_v` in `B2`.
    pub fn anchor_b2_m(&self, u_m: f32, v_m: f32) -> Vector3<f32> {
        self.a2_b2_m + self.axis_u_b2 * u_m + self.axis_v_b2 * v_m
    }

    /// [N·m] torque the offset `(u, v)` adds at tension `T` and direction `e_b2`, in `B2`.
    pub fn offset_torque_b2_n_m(
        &self,
        tension_n: f32,
        e_b2: &Vector3<f32>,
        u_m: f32,
        v_m: f32,
    ) -> Vector3<f32> {
        (self.axis_u_b2 * u_m + self.axis_v_b2 * v_m).cross(e_b2) * tension_n
    }

    /// [N·m] desired torque `τ_d ⟂ e`: damping of the perpendicular rate, optional alignment.
    pub fn desired_torque_b2_n_m(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        e_b2: &Vector3<f32>,
    ) -> Vector3<f32> {
        let Some(e) = normalize(*e_b2) else {
            return Vector3::zeros();
        };
        let w_perp = omega_rel_b2_rad_s - e * omega_rel_b2_rad_s.dot(&e);
        let mut tau = -w_perp * self.damping_gain_n_m_s;
        if self.align_gain_n_m > 0.0 {
            if let Some(a_hat) = normalize(self.a2_b2_m) {
                tau += a_hat.cross(&e) * self.align_gain_n_m;
            }
        }
        // Only the part ⟂ e is realisable by any tether torque.
        let tau = tau - e * tau.dot(&e);
        saturate(tau, self.torque_limit_n_m)
    }

    /// [m] unconstrained regularised least-squares offset realising `tau_d` (before limits).
    pub fn solve(
        &self,
        tau_d_b2_n_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
    ) -> (f32, f32) {
        let t = if tension_n.is_finite() {
            tension_n.max(0.0)
        } else {
            0.0
        };
        let Some(e) = normalize(*e_b2) else {
            return (0.0, 0.0);
        };
        let cu = self.axis_u_b2.cross(&e) * t;
        let cv = self.axis_v_b2.cross(&e) * t;
        // λ keeps δ bounded where a column vanishes (anchor angle near 90°) or T → 0.
        let t_reg = self.regularisation * t.max(1.0);
        let lambda = t_reg * t_reg;
        let a = cu.dot(&cu) + lambda;
        let b = cu.dot(&cv);
        let d = cv.dot(&cv) + lambda;
        let ru = cu.dot(tau_d_b2_n_m);
        let rv = cv.dot(tau_d_b2_n_m);
        let det = a * d - b * b;
        if !(det.is_finite() && det > 0.0) {
            return (0.0, 0.0);
        }
        let u = (d * ru - b * rv) / det;
        let v = (a * rv - b * ru) / det;
        if u.is_finite() && v.is_finite() {
            (u, v)
        } else {
            (0.0, 0.0)
        }
    }

    /// [m] like [`OffsetLaw::solve`] with only the axes in `usable`; an unusable axis stays
    /// at `held` and its (fixed) contribution is taken out of the desired torque first.
    pub fn solve_masked(
        &self,
        tau_d_b2_n_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
        usable: [bool; 2],
        held: (f32, f32),
    ) -> (f32, f32) {
        match usable {
            [true, true] => return self.solve(tau_d_b2_n_m, e_b2, tension_n),
            [false, false] => return held,
            _ => {}
        }
        let t = if tension_n.is_finite() {
            tension_n.max(0.0)
        } else {
            0.0
        };
        let Some(e) = normalize(*e_b2) else {
            return held;
        };
        let cu = self.axis_u_b2.cross(&e) * t;
        let cv = self.axis_v_b2.cross(&e) * t;
        let t_reg = self.regularisation * t.max(1.0);
        let lambda = t_reg * t_reg;
        let one = |c: &Vector3<f32>, fixed: Vector3<f32>| {
            let r = c.dot(&(tau_d_b2_n_m - fixed));
            let x = r / (c.dot(c) + lambda);
            if x.is_finite() {
                x
            } else {
                0.0
            }
        };
        if usable[0] {
            (one(&cu, cv * held.1), held.1)
        } else {
            (held.0, one(&cv, cu * held.0))
        }
    }

    /// [m] clamp `target` to the travel and rate-limit it against `prev` (both axes).
    pub fn limit(&self, prev: (f32, f32), target: (f32, f32)) -> (f32, f32) {
        let lim = |p: f32, t: f32| {
            let p = if p.is_finite() {
                p.clamp(-self.travel_m, self.travel_m)
            } else {
                0.0
            };
            let t = if t.is_finite() {
                t.clamp(-self.travel_m, self.travel_m)
            } else {
                p
            };
            slew(p, t, self.step_m).clamp(-self.travel_m, self.travel_m)
        };
        (lim(prev.0, target.0), lim(prev.1, target.1))
    }

    /// [m] like [`OffsetLaw::limit`], and also acceleration-limited: `prev_step` is the
    /// previous tick's command change. The step toward the target is the largest that can
    /// still brake within the remaining distance.
    pub fn limit_smooth(
        &self,
        prev: (f32, f32),
        prev_step: (f32, f32),
        target: (f32, f32),
    ) -> (f32, f32) {
        let a = self.step_change_m;
        let lim = |p: f32, ps: f32, t: f32| {
            let p = if p.is_finite() {
                p.clamp(-self.travel_m, self.travel_m)
            } else {
                0.0
            };
            let ps = if ps.is_finite() {
                ps.clamp(-self.step_m, self.step_m)
            } else {
                0.0
            };
            let t = if t.is_finite() {
                t.clamp(-self.travel_m, self.travel_m)
            } else {
                p
            };
            let d = t - p;
            // Braking curve in per-tick units: step² ≤ 2·a·|d|.
            let brake = libm::sqrtf(2.0 * a * d.abs());
            let want = d.signum() * brake.min(d.abs()).min(self.step_m);
            let step = want.clamp(ps - a, ps + a).clamp(-self.step_m, self.step_m);
            (p + step).clamp(-self.travel_m, self.travel_m)
        };
        (
            lim(prev.0, prev_step.0, target.0),
            lim(prev.1, prev_step.1, target.1),
        )
    }

    /// [m] the command for this tick: desired torque → least squares → limits.
    ///
    /// With the law disabled (reel-only) the target is zero, still rate-limited.
    pub fn command(
        &self,
        prev: (f32, f32),
        omega_rel_b2_rad_s: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
    ) -> ((f32, f32), Vector3<f32>) {
        let (target, tau_d) = self.target(omega_rel_b2_rad_s, e_b2, tension_n);
        (self.limit(prev, target), tau_d)
    }

    /// [m] the unlimited target offset and the desired torque (zero when disabled).
    pub fn target(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
    ) -> ((f32, f32), Vector3<f32>) {
        if !self.enabled {
            return ((0.0, 0.0), Vector3::zeros());
        }
        let tau_d = self.desired_torque_b2_n_m(omega_rel_b2_rad_s, e_b2);
        (self.solve(&tau_d, e_b2, tension_n), tau_d)
    }
}
