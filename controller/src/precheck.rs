//! Capability pre-check (the paper's "estimation formula"): can the tether hold and damp
//! the debris spin, how long will it take, and what axial spin stays.
//!
//! Pure function of the configuration and the state at the start of detumbling.
//! Derivation, assumptions and the numbers it was checked against: `docs/precheck.md`.

use crate::config::Config;
use crate::math::{angle_between, normalize, vec3};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// [s] value reported as the time to stabilise when the spin will not be stabilised.
pub const NEVER_S: f32 = 1.0e6;

/// Result of the pre-check.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PrecheckReport {
    /// [rad/s²] largest angular acceleration the controller's torque channel can impose
    /// about each body axis at the sustained tension (offset channel; reel channel when
    /// the offset is disabled)
    pub alpha_max_rad_s2: [f32; 3],
    /// [rad/s²] `T_max δ_max / J_k` at the working-load limit (SPEC §4 literal; not sustainable)
    pub alpha_max_working_limit_rad_s2: [f32; 3],
    /// [s] predicted time from the start of Detumble until Stable is declared
    pub time_to_stabilize_s: f32,
    /// [-] the pendulum plus the controller's work can hold the initial spin
    pub capturable: bool,
    /// [-] capturable and `time_to_stabilize_s <= budget_s`
    pub stabilizable_within_budget: bool,
    /// [rad/s] axial spin relative to `O` that remains (`L·e / eᵀJe`), not chased
    pub residual_axial_spin_rad_s: f32,
    /// [-] the report was computed from finite inputs
    pub computed: bool,
    /// [N] tension the prediction uses
    pub tension_used_n: f32,
    /// [rad/s] initial rate perpendicular to the tether
    pub omega_perp_rad_s: f32,
    /// [rad] initial angle between `a2` and `e`
    pub anchor_angle_rad: f32,
    /// [J] initial pendulum energy (perpendicular kinetic + potential)
    pub energy_j: f32,
    /// [J] energy the system can absorb in the first swing (well depth + controller work)
    pub capture_energy_j: f32,
    /// [N·m] damping torque the channel delivers when saturated
    pub damping_torque_n_m: f32,
    /// [N·m] average decelerating torque over one turn at the initial rate (0 when capturable)
    pub spin_down_torque_n_m: f32,
    /// [s] predicted spin-down through full turns until the pendulum can capture (0 when capturable)
    pub spin_down_s: f32,
    /// [-] offset stage reversal efficiency at the pendulum frequency (saturated swings)
    pub swing_efficiency: f32,
    /// [s] slack per turn while the winch cannot follow the anchor over the top (0: it can)
    pub slack_per_turn_s: f32,
    /// [m] span error of the reel one winch lag behind the tumbling anchor, `|a2| ω² τ_w²`
    pub tracking_error_m: f32,
    /// [m] stretch between the mean tension and the slack floor, `(T − T_min) l / EA`
    pub stretch_margin_m: f32,
}

fn inertia(config: &Config) -> Matrix3<f32> {
    Matrix3::from_fn(|r, c| {
        config
            .debris_inertia_b2_kg_m2
            .get(r)
            .and_then(|row| row.get(c))
            .copied()
            .unwrap_or(0.0)
    })
}

/// Predict the detumble from the state at its start.
///
/// `omega_rel_b2_rad_s`: debris rate relative to `O` in `B2`; `e_b2`: unit vector from the
/// anchor toward the tug in `B2`; `tension_n`: the sustained (mean) towing tension, normally
/// `T_n = F m2/(m1+m2)` (a non-finite or non-positive value falls back to it);
/// `budget_s`: time allowed.
///
/// ```
/// use tst_controller::{precheck, Config};
/// use nalgebra::Vector3;
/// let c = Config::scenario_of_record();
/// let d = core::f32::consts::PI / 180.0;
/// let r = precheck(&c, Vector3::new(0.3 * d, 4.0 * d, -2.0 * d), Vector3::x(), 13.33, 120.0);
/// assert!(r.capturable && r.stabilizable_within_budget);
/// ```
pub fn precheck(
    config: &Config,
    omega_rel_b2_rad_s: Vector3<f32>,
    e_b2: Vector3<f32>,
    tension_n: f32,
    budget_s: f32,
) -> PrecheckReport {
    let mut rep = PrecheckReport {
        time_to_stabilize_s: NEVER_S,
        ..PrecheckReport::default()
    };
    let (Some(e), true) = (
        normalize(e_b2),
        omega_rel_b2_rad_s.iter().all(|x| x.is_finite()),
    ) else {
        return rep;
    };
    let j = inertia(config);
    let a2 = vec3(config.anchor_a2_b2_m).unwrap_or_else(Vector3::zeros);
    let m_u = vec3(config.offset_axis_u_b2).unwrap_or_else(Vector3::zeros);
    let m_v = vec3(config.offset_axis_v_b2).unwrap_or_else(Vector3::zeros);
    let a2_len = a2.norm();
    let t_n = config.nominal_tension_n();
    let t = if tension_n.is_finite() && tension_n > 0.0 {
        tension_n
    } else {
        t_n
    };
    let t = t.clamp(0.0, config.tension_working_limit_n);
    rep.tension_used_n = t;

    let w = omega_rel_b2_rad_s;
    let w_par = w.dot(&e);
    let w_perp = w - e * w_par;
    rep.omega_perp_rad_s = w_perp.norm();
    let theta0 = angle_between(&a2, &e);
    rep.anchor_angle_rad = theta0;

    // Residual axial spin: the tether force passes through the tug exit, so the debris
    // momentum about the line from C2 to the tug (≈ e) survives the detumble; at the end
    // the tether lies along the anchor (p2 ∥ e, δ = 0), so the spin that stays is
    // L·e / (â2ᵀ J â2) — the axial moment of the *end* state, not of the current swing.
    rep.residual_axial_spin_rad_s = residual_axial_spin_rad_s(config, &w, &e);

    // Per-axis authority. Offset channel: τ = T (M2 δ) × e, |δ_j| ≤ δ_max.
    let dmax = config.offset_travel_m;
    let ref_hi = config.reel_tension_ref_max_n;
    let ref_lo = config.reel_tension_ref_min_n;
    let base = t.clamp(ref_lo, ref_hi);
    let dt_up = (ref_hi - base).max(0.0);
    let dt_dn = (base - ref_lo).max(0.0);
    let cu = m_u.cross(&e);
    let cv = m_v.cross(&e);
    let ae = a2.cross(&e);
    let diag = [j.m11, j.m22, j.m33];
    let mut alpha = [0.0_f32; 3];
    let mut alpha_wl = [0.0_f32; 3];
    for (k, (a_out, (a_wl, jk))) in alpha
        .iter_mut()
        .zip(alpha_wl.iter_mut().zip(diag.iter()))
        .enumerate()
    {
        let lever = dmax
            * (cu.get(k).copied().unwrap_or(0.0).abs() + cv.get(k).copied().unwrap_or(0.0).abs());
        let reel = dt_up.max(dt_dn) * ae.get(k).copied().unwrap_or(0.0).abs();
        if *jk > 0.0 {
            *a_out = if config.offset_enabled {
                t * lever / jk
            } else {
                reel / jk
            };
            *a_wl = config.tension_working_limit_n * dmax / jk;
        }
    }
    rep.alpha_max_rad_s2 = alpha;
    rep.alpha_max_working_limit_rad_s2 = alpha_wl;

    // Perpendicular inertia: about the initial swing axis for the energy, the largest
    // perpendicular moment for the decay (the slower axis sets the time).
    let j_swing = match normalize(w_perp) {
        Some(n) => n.dot(&(j * n)),
        None => match normalize(ae) {
            Some(n) => n.dot(&(j * n)),
            None => diag.iter().copied().fold(0.0, f32::max),
        },
    };
    let j_perp_max = {
        let b1 = normalize(cu)
            .or_else(|| normalize(e.cross(&Vector3::x())))
            .unwrap_or_else(Vector3::y);
        let b1 = normalize(b1 - e * b1.dot(&e)).unwrap_or_else(Vector3::y);
        let b2 = e.cross(&b1);
        // Largest eigenvalue of the 2×2 perpendicular block.
        let (p, q, r) = (b1.dot(&(j * b1)), b1.dot(&(j * b2)), b2.dot(&(j * b2)));
        0.5 * (p + r) + libm::sqrtf(0.25 * (p - r) * (p - r) + q * q)
    };
    if !(j_swing > 0.0 && j_perp_max > 0.0) {
        return rep;
    }

    let k_pend = t * a2_len;
    let energy = 0.5 * w_perp.dot(&(j * w_perp)) + k_pend * (1.0 - crate::math::sin_cos(theta0).1);
    rep.energy_j = energy;
    let omega_a0 = libm::sqrtf(2.0 * energy.max(0.0) / j_swing);

    // Servo ramp: the torque builds up over δ_max / v_off (plus the servo lag).
    let t_ramp = dmax / config.offset_max_rate_m_s + config.offset_time_constant_s;
    let tau_off = if config.offset_enabled {
        (t * dmax).min(config.offset_torque_limit_n_m)
    } else {
        0.0
    };
    rep.damping_torque_n_m = if config.offset_enabled {
        tau_off
    } else {
        dt_up.max(dt_dn) * a2_len
    };

    // Capture: first swing from θ0 toward π. Offset work ∫τ|cos θ|dθ ≤ 2τ, minus the half
    // torque lost while ramping; reel work η·2|a2|ΔT with η = 1/4 (tension tracking
    // about one half at the pendulum frequency, times one half for the k_E-limited rise).
    let ramp_angle = (omega_a0 * t_ramp).min(core::f32::consts::FRAC_PI_2);
    let w_off = tau_off * (2.0 - 0.5 * ramp_angle);
    // The thrust fixes the mean tension, so a swing above it must be paid back below it:
    // the usable modulation is the smaller of the two rooms.
    let w_mod = 0.25 * 2.0 * a2_len * dt_up.min(dt_dn);
    let capture = 2.0 * k_pend + w_off + w_mod;
    rep.capture_energy_j = capture;
    rep.capturable = energy < capture;
    rep.computed = true;

    // The mean tension is the thrust's: at or below the slack threshold of the reel law the
    // slack prevention reels in for good and the tether cannot be held taut.
    let slack_guard_n = config
        .reel_slack_tension_n
        .min(0.5 * config.nominal_tension_n())
        .max(config.tension_min_n);
    if t <= slack_guard_n || t <= config.tension_min_n || k_pend <= 0.0 {
        return rep;
    }

    // Spin-down: not capturable, the debris rotates through full turns; the average
    // decelerating torque over a turn brings the rate down to the capture rate.
    let stage = Stage::of(config);
    let omega_cap = libm::sqrtf(2.0 * capture.max(0.0) / j_swing);
    // Over the top the anchor approaches the tug at |a2| ω |sin ωt|: while that exceeds what
    // the winch can reel in, the tether runs slack, for (π − 2 asin(v_w / |a2|ω)) / ω per
    // turn; a slack longer than `slack_timeout_s` is a fault (Safe ends the detumble).
    let follows = a2_len * omega_a0 <= config.winch_max_rate_m_s
        && a2_len * omega_a0 * omega_a0 <= config.winch_max_accel_m_s2;
    let slack_per_turn_s = if follows {
        0.0
    } else if omega_a0 > 0.0 {
        let v_follow = config
            .winch_max_rate_m_s
            .min(libm::sqrtf(config.winch_max_accel_m_s2 * a2_len));
        let ratio = (v_follow / (a2_len * omega_a0)).clamp(0.0, 1.0);
        // asin through atan2f: libm's asinf works in f64, software on the M4F
        let asin = libm::atan2f(ratio, libm::sqrtf((1.0 - ratio * ratio).max(0.0)));
        (core::f32::consts::PI - 2.0 * asin) / omega_a0
    } else {
        f32::INFINITY
    };
    rep.slack_per_turn_s = slack_per_turn_s;
    let slack_tolerated = slack_per_turn_s < config.slack_timeout_s;
    // Taut tracking: over a turn the anchor's motion along the tether accelerates at up to
    // |a2| ω²; the reel follows it one winch lag τ_w late, a span error of about
    // |a2| ω² τ_w², which must stay within the stretch between the mean tension and the
    // slack floor, (T − T_min) l / EA — a weak tow on a stiff tether has little of it.
    let stretch_margin_m = (t - config.tension_min_n).max(0.0) * config.tether_nominal_length_m
        / config.tether_ea_n.max(1.0);
    let tracking_error_m =
        a2_len * omega_a0 * omega_a0 * config.winch_time_constant_s * config.winch_time_constant_s;
    rep.tracking_error_m = tracking_error_m;
    rep.stretch_margin_m = stretch_margin_m;
    let tracks = rep.capturable || tracking_error_m <= stretch_margin_m;
    let t_spin = if rep.capturable {
        0.0
    } else if !(follows || slack_tolerated) || !tracks {
        NEVER_S
    } else {
        let tumble = Tumble {
            // taut: the tension may dip to the slack threshold; slack tolerated: to zero
            swing_n: if follows { t - config.tension_min_n } else { t },
            tension_n: t,
            a2_m: a2_len,
            delta_m: if config.offset_enabled {
                tau_off / t
            } else {
                0.0
            },
            gain_n_s_m: config.reel_energy_gain_n_s_m,
            follow_m_s: config.winch_max_rate_m_s,
            stage,
        };
        rep.spin_down_torque_n_m = tumble.torque_n_m(omega_a0);
        spin_down_time_s(j_swing, omega_a0, omega_cap, &tumble)
    };
    rep.spin_down_s = t_spin;
    // The capture and damping phases start from the energy the first held swing has.
    let omega_c0 = omega_a0.min(omega_cap);

    let omega_n = libm::sqrtf(k_pend / j_perp_max);
    let omega_thr = config
        .stable_enter_omega_perp_rad_s
        .min(omega_n * config.stable_enter_anchor_angle_rad);
    let time = if config.offset_enabled && tau_off > 0.0 {
        let kd = config.offset_damping_gain_n_m_s;
        let omega_sat = if kd > 0.0 {
            tau_off / kd
        } else {
            f32::INFINITY
        };
        // Saturated (bang-bang) phase: dω_a/dt = −(2/π) η τ/J for a planar swing; the stage
        // must reverse its full travel every half swing, η = sinc(ω_n t_rev).
        let eta = stage.efficiency(omega_n, tau_off / t);
        rep.swing_efficiency = eta;
        let t_sat = if omega_c0 <= omega_sat {
            0.0
        } else if eta > 0.0 {
            core::f32::consts::FRAC_PI_2 * j_perp_max * (omega_c0 - omega_sat) / (eta * tau_off)
        } else {
            NEVER_S
        };
        // Linear phase: slowest root of J s² + K_d s + K.
        let zeta = kd / (2.0 * libm::sqrtf(k_pend * j_perp_max));
        let sigma = if zeta <= 1.0 {
            zeta * omega_n
        } else {
            omega_n * (zeta - libm::sqrtf(zeta * zeta - 1.0))
        };
        let start = omega_c0.min(omega_sat);
        let t_lin = if start > omega_thr && sigma > 0.0 {
            libm::logf(start / omega_thr) / sigma
        } else if start > omega_thr {
            NEVER_S
        } else {
            0.0
        };
        0.5 * t_ramp + t_spin + t_sat + t_lin + config.stable_hold_s
    } else {
        // Reel only: dθ_a/dt = −η k_E |a2|² θ_a³ / (8J), η = 1/2 (tension tracking).
        let k_eff = 0.5 * config.reel_energy_gain_n_s_m;
        let theta_a0 = if omega_n > 0.0 {
            (omega_c0 / omega_n).min(1.0)
        } else {
            0.0
        };
        let theta_thr = if omega_n > 0.0 {
            omega_thr / omega_n
        } else {
            0.0
        };
        if theta_a0 <= theta_thr {
            t_spin + config.stable_hold_s
        } else if k_eff > 0.0 && theta_thr > 0.0 && a2_len > 0.0 {
            (1.0 / (theta_thr * theta_thr) - 1.0 / (theta_a0 * theta_a0)) * 4.0 * j_perp_max
                / (k_eff * a2_len * a2_len)
                + t_spin
                + config.stable_hold_s
        } else {
            NEVER_S
        }
    };
    rep.time_to_stabilize_s = if time.is_finite() {
        time.clamp(0.0, NEVER_S)
    } else {
        NEVER_S
    };
    rep.stabilizable_within_budget = budget_s.is_finite()
        && rep.time_to_stabilize_s < NEVER_S
        && rep.time_to_stabilize_s <= budget_s;
    rep
}

/// The offset stage as a torque source that must reverse: travel, rate and acceleration
/// limits and the servo lag.
#[derive(Debug, Clone, Copy)]
struct Stage {
    /// [m/s] rate limit
    rate_m_s: f32,
    /// [m/s²] acceleration limit of the command
    accel_m_s2: f32,
    /// [s] servo time constant
    lag_s: f32,
}

impl Stage {
    fn of(config: &Config) -> Stage {
        Stage {
            rate_m_s: config.offset_max_rate_m_s,
            accel_m_s2: config.offset_max_accel_m_s2,
            lag_s: config.offset_time_constant_s,
        }
    }

    /// [s] time to move from `−δ` to `+δ` (trapezoidal rate profile) plus the servo lag.
    fn reversal_s(&self, delta_m: f32) -> f32 {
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
    fn efficiency(&self, omega_rad_s: f32, delta_m: f32) -> f32 {
        let phi = omega_rad_s.abs() * self.reversal_s(delta_m);
        if !phi.is_finite() || phi >= core::f32::consts::PI {
            0.0
        } else if phi < 1.0e-4 {
            1.0
        } else {
            (crate::math::sin_cos(phi).0 / phi).clamp(0.0, 1.0)
        }
    }
}

/// A debris rotating through full turns on the tether.
#[derive(Debug, Clone, Copy)]
struct Tumble {
    /// [N] mean (thrust-given) tension
    tension_n: f32,
    /// [N] largest tension swing below the mean (the tether can only pull)
    swing_n: f32,
    /// [m] anchor lever `|a2|`
    a2_m: f32,
    /// [m] usable offset travel (torque-limit clipped), 0 without the offset channel
    delta_m: f32,
    /// [N·s/m] tension modulation gain `k_E`
    gain_n_s_m: f32,
    /// [m/s] fastest anchor motion along the tether the winch follows (`v_w`)
    follow_m_s: f32,
    stage: Stage,
}

impl Tumble {
    /// [N·m] average decelerating torque over one turn at rotation rate `omega` (rad/s).
    ///
    /// Tension channel: the tether can only pull and the thrust fixes the mean tension at
    /// `T`; the modulation swings it by at most `ΔT` below (and as much above) the mean, as
    /// a square wave on the anchor's recession rate `|a2| ω sin θ`:
    /// `(2/π) |a2| min(ΔT, k_E|a2|ω)`.
    /// Offset channel: `(2/π) T δ` times the stage reversal efficiency, the sign changing
    /// twice per turn.
    fn torque_n_m(&self, omega_rad_s: f32) -> f32 {
        let w = omega_rad_s.abs();
        let two_pi = core::f32::consts::FRAC_2_PI;
        let d_t = self.swing_n.min(self.gain_n_s_m * self.a2_m * w).max(0.0);
        // the modulation is made by the reel: it acts on the share of the anchor's motion
        // the winch can follow
        let follow = if self.a2_m * w > self.follow_m_s {
            self.follow_m_s / (self.a2_m * w)
        } else {
            1.0
        };
        let tension = two_pi * self.a2_m * d_t * follow;
        let offset =
            two_pi * self.tension_n * self.delta_m * self.stage.efficiency(w, self.delta_m);
        tension + offset
    }
}

/// [rad/s] the axial spin that survives the detumble, `L·e / (â2ᵀ J â2)`, from the rate
/// relative to `O` in `B2` and the tether direction `e_b2` (unit). The tether force passes
/// through the tug exit, so the debris momentum about the tether line is kept; at the end
/// the tether lies along the anchor, whose axial moment sets the rate.
pub fn residual_axial_spin_rad_s(
    config: &Config,
    omega_rel_b2_rad_s: &Vector3<f32>,
    e_b2: &Vector3<f32>,
) -> f32 {
    let j = inertia(config);
    let a2 = vec3(config.anchor_a2_b2_m).unwrap_or_else(Vector3::zeros);
    let e_end = normalize(a2).unwrap_or(*e_b2);
    let j_par_end = e_end.dot(&(j * e_end));
    let r = if j_par_end > 0.0 {
        e_b2.dot(&(j * omega_rel_b2_rad_s)) / j_par_end
    } else {
        omega_rel_b2_rad_s.dot(e_b2)
    };
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// [s] time to decelerate a rotation from `omega0` to `omega1` (rad/s) about an axis of
/// moment `j` (kg·m²): `∫ J dω / τ(ω)`, midpoint rule on a fixed grid.
fn spin_down_time_s(j_kg_m2: f32, omega0: f32, omega1: f32, tumble: &Tumble) -> f32 {
    const STEPS: u16 = 32;
    // NaN-safe: only a finite, positive span is integrated
    if omega0.is_nan() || omega1.is_nan() || omega0 <= omega1 {
        return 0.0;
    }
    let h = (omega0 - omega1) / f32::from(STEPS);
    let mut t = 0.0_f32;
    for i in 0..STEPS {
        let w = omega1 + (f32::from(i) + 0.5) * h;
        let tau = tumble.torque_n_m(w);
        if tau.is_nan() || tau <= 0.0 {
            return NEVER_S;
        }
        t += j_kg_m2 * h / tau;
    }
    if t.is_finite() {
        t.min(NEVER_S)
    } else {
        NEVER_S
    }
}
