//! The pre-check's formula (the paper's "estimation formula"): from the parameters and the
//! state at the start of the detumble, whether the pendulum and the controller's work can
//! hold the spin, how long the detumble takes and what axial spin stays. A pure function;
//! derivation, assumptions and the numbers it was checked against: `docs/precheck.md`.

use crate::math::ClampTo;
use crate::math::{angle_between, normalize, sin_cos};
use crate::precheck::offset_stage::OffsetStage;
use crate::precheck::params::PrecheckParams;
use crate::precheck::reel_loop::ReelLoop;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// [s] value reported as the time to stabilise when the spin will not be stabilised.
pub const NEVER_S: f32 = 1.0e6;

/// [-] load-cell σ the true tension may dip below a reference held at its floor
const TENSION_DIP_SIGMAS: f32 = 3.0;
/// [N] floor of `EA` in the stretch margin `(T − T_min) l / EA`.
pub const MIN_STRETCH_STIFFNESS_N: f32 = 1.0;
/// [-] largest `sin(θ_a/2)` a captured swing is evaluated at (θ_a ≈ 175°: the top of the
/// well, where the swing's period and so its damping time diverge logarithmically)
const MAX_SWING_MODULUS: f32 = 0.999;
/// [-] below this `sin(θ_a/2)` (θ_a < 1.1°) a swing counts as small
const SMALL_SWING_MODULUS: f32 = 0.01;

/// The physical limit that decides a "no" (or the budget), named in the verdict with the
/// value that broke it and the bound it broke (`limit_value_si`, `limit_bound_si`, in the
/// unit each variant names).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PrecheckLimit {
    /// nothing stands in the way (the verdict is yes), or not computed
    #[default]
    None,
    /// [N] the mean (thrust-given) tension is at or below the reel law's slack guard or the
    /// mission's tension floor: the tether cannot be held taut at all
    TensionFloor,
    /// [N] the reel law's reference floor less three load-cell σ (how far the true tension
    /// dips below a reference held at that floor) is below the mission's floor: the tether
    /// cannot be held above `T_min` through a detumble's modulation
    TensionDip,
    /// [m/s] the anchor's fastest motion along the tether over the first swing, plus the
    /// bodies' approach and the reel law's correction from the mean tension to the floor,
    /// exceeds the winch's rate
    WinchRate,
    /// [m/s²] the anchor's largest acceleration along the tether exceeds the winch's
    WinchAccel,
    /// [s] over the top, the tether runs slack each turn for longer than the slack timeout
    SlackPerTurn,
    /// [m] the reel's lag behind a tumbling anchor exceeds the stretch between the mean
    /// tension and the floor
    TautTracking,
    /// [rad] the offset stage cannot reverse within half a swing (reversal phase ≥ π): the
    /// saturated offset does no net work
    OffsetReversal,
    /// [s] the predicted time, with the declared margin of the time model
    /// (`precheck_time_margin`), exceeds the budget
    Budget,
}

impl PrecheckLimit {
    /// [-] the limit says the tether cannot be held taut through a detumble (the tow too
    /// weak, the winch unable to follow the anchor, slack every turn, the reel's lag beyond
    /// the tether's stretch), as opposed to a detumble that is only slow ([`Self::Budget`])
    /// or an offset that cannot help ([`Self::OffsetReversal`]): the controller then does
    /// not try.
    pub fn tether_cannot_be_held(self) -> bool {
        matches!(
            self,
            Self::TensionFloor
                | Self::TensionDip
                | Self::WinchRate
                | Self::WinchAccel
                | Self::SlackPerTurn
                | Self::TautTracking
        )
    }
}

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
    /// [-] `time_to_stabilize_s <= budget_s` (finite): through the pendulum's capture, or
    /// through a spin-down over the top that the offset can finish within the budget (so it
    /// does not require `capturable`)
    pub stabilizable_within_budget: bool,
    /// [rad/s] axial spin relative to `O` that remains (`L·e / (â2ᵀ J â2)`, the axial
    /// moment of the end state, the tether along the anchor), not chased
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
    /// [-] in-phase share of a tension-reference modulation at twice the pendulum frequency
    /// that the reel's tension loop delivers, `Re H(j 2ω_n)` (thrust-fixed mean tension)
    pub reel_tracking: f32,
    /// [s] predicted saturated-damping phase (offset bang-bang plus tension modulation)
    pub saturated_s: f32,
    /// [m/s] fastest anchor motion along the tether over the first swing (planar swing on
    /// the pendulum's well, from the initial energy)
    pub anchor_speed_m_s: f32,
    /// [m/s] speed at which the two bodies approach each other (measured: the pose
    /// sensor's separation rate; 0 when they separate): the reel must take it in too
    pub approach_m_s: f32,
    /// [m/s] reel rate the reel law adds to pull the tension from the floor back to the
    /// mean, `k_P (T − T_min)`: the winch must have it on top of the anchor's motion
    pub tension_correction_m_s: f32,
    /// [-] what decides the verdict when it is "no" ([`PrecheckLimit::None`] for a yes)
    pub limit: PrecheckLimit,
    /// [SI, the unit of `limit`] the value that broke the limit
    pub limit_value_si: f32,
    /// [SI, the unit of `limit`] the bound it broke
    pub limit_bound_si: f32,
}

/// The state at the start of the detumble, and what follows from it directly.
#[derive(Debug, Clone, Copy)]
struct Start {
    /// [N] tension used
    t: f32,
    /// [m] `|a2|`
    a2_len: f32,
    /// [N·m/rad] pendulum stiffness `T |a2|`
    k_pend: f32,
    /// [kg·m²] moment about the initial swing axis (energy)
    j_swing: f32,
    /// [kg·m²] largest moment perpendicular to the tether (decay)
    j_perp_max: f32,
    /// [rad/s] small-angle pendulum frequency about the slowest axis
    omega_n: f32,
    /// [-] `Re H(j2ω_n)` of the reel loop
    rho_swing: f32,
    /// [rad/s] rate amplitude of the initial energy about the swing axis
    omega_a0: f32,
    /// [s] servo ramp of the offset torque
    t_ramp: f32,
    /// [N·m] saturated offset torque (0 without the offset channel)
    tau_off: f32,
    /// [J] capture energy
    capture: f32,
    /// [-] the reel loop around the tension used
    reel: ReelLoop,
}

/// Predict the detumble from the state at its start.
///
/// `omega_rel_b2_rad_s`: debris rate relative to `O` in `B2`; `e_b2`: unit vector from the
/// anchor toward the tug in `B2`; `tension_n`: the sustained (mean) towing tension, normally
/// `T_n = F m2/(m1+m2)` (a non-finite or non-positive value falls back to it);
/// `budget_s`: time allowed.
///
/// ```
/// use tst_controller::{precheck, Config, Params};
/// use nalgebra::Vector3;
/// let p = Params::new(&Config::scenario_of_record())?;
/// let d = core::f32::consts::PI / 180.0;
/// let w = Vector3::new(0.3 * d, 4.0 * d, -2.0 * d);
/// let r = precheck(p.precheck(), w, Vector3::x(), 13.33, 120.0);
/// assert!(r.capturable && r.stabilizable_within_budget);
/// # Ok::<(), tst_hal::FieldError>(())
/// ```
pub fn precheck(
    p: &PrecheckParams,
    omega_rel_b2_rad_s: Vector3<f32>,
    e_b2: Vector3<f32>,
    tension_n: f32,
    budget_s: f32,
) -> PrecheckReport {
    precheck_approaching(p, omega_rel_b2_rad_s, e_b2, tension_n, budget_s, 0.0)
}

/// [`precheck()`] for two bodies that approach each other at `approach_m_s` (m/s, along
/// the tether; 0 or negative: they do not): the winch must take that in on top of the
/// anchor's motion (`docs/precheck.md` §4e). The flight controller passes the pose
/// sensor's separation rate; the planner the initial state's.
// Out of line: it runs once per detumble, and the tick's budget is set by the other ticks.
#[inline(never)]
pub fn precheck_approaching(
    p: &PrecheckParams,
    omega_rel_b2_rad_s: Vector3<f32>,
    e_b2: Vector3<f32>,
    tension_n: f32,
    budget_s: f32,
    approach_m_s: f32,
) -> PrecheckReport {
    let mut rep = PrecheckReport {
        time_to_stabilize_s: NEVER_S,
        // NaN-safe: an unknown approach counts as none (the pose sensor's own faults are
        // the supervisor's)
        approach_m_s: if approach_m_s > 0.0 {
            approach_m_s
        } else {
            0.0
        },
        ..PrecheckReport::default()
    };
    let (Some(e), true) = (
        normalize(e_b2),
        omega_rel_b2_rad_s.iter().all(|x| x.is_finite()),
    ) else {
        return rep;
    };
    let Some(st) = start(p, &omega_rel_b2_rad_s, e, tension_n, &mut rep) else {
        return rep;
    };
    // The mean tension is the thrust's: at or below the slack threshold of the reel law the
    // slack prevention reels in for good and the tether cannot be held taut.
    if st.t <= p.slack_guard_n || st.t <= p.tension_min_n || st.k_pend <= 0.0 {
        rep.set_limit(
            PrecheckLimit::TensionFloor,
            st.t,
            p.slack_guard_n.max(p.tension_min_n),
        );
        return rep;
    }
    // The modulation may take the reference down to its floor, and the loop holds the
    // load cell's reading there: the true tension then dips three σ of its noise below.
    let dip_n = st.reel.floor_n - TENSION_DIP_SIGMAS * p.tension_sigma_n;
    let above_floor = dip_n >= p.tension_min_n; // NaN-safe: NaN is not above
    if !above_floor {
        rep.set_limit(PrecheckLimit::TensionDip, dip_n, p.tension_min_n);
        return rep;
    }
    if !winch_follows(p, &st, &mut rep) {
        return rep;
    }
    let t_spin = spin_down_s(p, &st, &mut rep);
    rep.spin_down_s = t_spin;
    // The capture and damping phases start from the energy the first held swing has.
    let omega_cap = libm::sqrtf(2.0 * st.capture.max(0.0) / st.j_swing);
    let omega_c0 = st.omega_a0.min(omega_cap);
    let omega_thr = p
        .stable_omega_perp_rad_s
        .min(st.omega_n * p.stable_anchor_angle_rad);
    let time = if p.offset_enabled && st.tau_off > 0.0 {
        offset_damping_s(p, &st, omega_c0, omega_thr, t_spin, &mut rep)
    } else {
        reel_damping_s(p, &st, omega_c0, omega_thr, t_spin)
    };
    rep.time_to_stabilize_s = if time.is_finite() {
        time.clamp_to(0.0, NEVER_S)
    } else {
        NEVER_S
    };
    // the time model's declared uncertainty: a yes needs the budget with that to spare
    let charged_s = rep.time_to_stabilize_s * (1.0 + p.time_margin);
    rep.stabilizable_within_budget =
        budget_s.is_finite() && rep.time_to_stabilize_s < NEVER_S && charged_s <= budget_s;
    if !rep.stabilizable_within_budget && rep.limit == PrecheckLimit::None {
        rep.set_limit(PrecheckLimit::Budget, charged_s, budget_s);
    }
    rep
}

impl PrecheckReport {
    /// Name the limit that decides the verdict (the first one found is kept).
    fn set_limit(&mut self, limit: PrecheckLimit, value_si: f32, bound_si: f32) {
        if self.limit == PrecheckLimit::None {
            self.limit = limit;
            self.limit_value_si = value_si;
            self.limit_bound_si = bound_si;
        }
    }
}

/// Can the winch follow the anchor over the first swing (fills the anchor-speed fields of
/// `rep`, and its limit when not)? Planar swing on the pendulum's well `k = T|a2|` from the
/// initial energy `E0`: `ω(θ)² = 2(E0 − k(1 − cos θ))/J`, the anchor moves along the tether
/// at `|a2| sin θ ω(θ)`, fastest at `cos θ* = (√((E0 − k)² + 3k²) − (E0 − k)) / (3k)`
/// (`docs/precheck.md` §4e). On top of it come the bodies' own approach (`approach_m_s`
/// of the report) and the reel law's `k_P (T − T_min)` that pulls a tension sagging to the
/// floor back to the mean: the winch's rate must cover all three, or the tether runs slack
/// whenever the anchor comes back toward the tug. The anchor's
/// acceleration along the tether is at most `|a2| (ω_max² + k/J)`.
fn winch_follows(p: &PrecheckParams, st: &Start, rep: &mut PrecheckReport) -> bool {
    let (k, j, e0) = (st.k_pend, st.j_swing, rep.energy_j.max(0.0));
    let d = e0 - k;
    let c = ((libm::sqrtf(d * d + 3.0 * k * k) - d) / (3.0 * k)).clamp_to(-1.0, 1.0);
    let w2 = (2.0 * (e0 - k * (1.0 - c)) / j).max(0.0);
    let speed = st.a2_len * libm::sqrtf(((1.0 - c * c) * w2).max(0.0));
    let correction = p.reel.kp_m_s_n * (st.t - p.tension_min_n).max(0.0);
    rep.anchor_speed_m_s = speed;
    rep.tension_correction_m_s = correction;
    let accel = st.a2_len * (2.0 * e0 / j + k / j);
    // NaN-safe: a speed that does not compare as within the limit is refused
    let need = speed + rep.approach_m_s + correction;
    let rate_ok = need <= p.winch_max_rate_m_s;
    let accel_ok = accel <= p.winch_max_accel_m_s2;
    if !rate_ok {
        rep.set_limit(PrecheckLimit::WinchRate, need, p.winch_max_rate_m_s);
        false
    } else if !accel_ok {
        rep.set_limit(PrecheckLimit::WinchAccel, accel, p.winch_max_accel_m_s2);
        false
    } else {
        true
    }
}

/// The initial state's numbers, the per-axis authority and the capture verdict (filled
/// into `rep`); None when the inertia perpendicular to the tether is unusable.
fn start(
    p: &PrecheckParams,
    w: &Vector3<f32>,
    e: Vector3<f32>,
    tension_n: f32,
    rep: &mut PrecheckReport,
) -> Option<Start> {
    let j = p.j_b2;
    let a2 = p.anchor.a2_b2_m();
    let a2_len = a2.norm();
    let t = if tension_n.is_finite() && tension_n > 0.0 {
        tension_n
    } else {
        p.nominal_tension_n
    };
    let t = t.min(p.working_limit_n).max(0.0);
    rep.tension_used_n = t;

    let w_par = w.dot(&e);
    let w_perp = w - e * w_par;
    rep.omega_perp_rad_s = w_perp.norm();
    let theta0 = angle_between(&a2, &e);
    rep.anchor_angle_rad = theta0;

    // Residual axial spin: the tether force passes through the tug exit, so the debris
    // momentum about the line from C2 to the tug (≈ e) survives the detumble; at the end
    // the tether lies along the anchor (p2 ∥ e, δ = 0), so the spin that stays is
    // L·e / (â2ᵀ J â2) — the axial moment of the *end* state, not of the current swing.
    rep.residual_axial_spin_rad_s = residual_axial_spin_rad_s(p, w, &e);

    // The reel's tension loop and the rooms its reference has around the mean (§4d).
    let reel = p.reel.around(t);
    let cu = p.anchor.axis_u_b2().cross(&e);
    let ae = a2.cross(&e);
    authority(p, &e, t, &reel, rep);
    let (j_swing, j_perp_max) = perpendicular_moments(&j, &e, &w_perp, &cu, &ae);
    if !(j_swing > 0.0 && j_perp_max > 0.0) {
        return None;
    }

    let k_pend = t * a2_len;
    // Small-angle pendulum frequency about the slowest axis, and the share of a tension
    // modulation at twice it (the frequency of `(p2×e)·ω` in a swing) the reel delivers.
    let omega_n = libm::sqrtf(k_pend / j_perp_max);
    let rho_swing = reel.tracking(2.0 * omega_n);
    rep.reel_tracking = rho_swing;
    let energy = 0.5 * w_perp.dot(&(j * w_perp)) + k_pend * (1.0 - sin_cos(theta0).1);
    rep.energy_j = energy;
    let omega_a0 = libm::sqrtf(2.0 * energy.max(0.0) / j_swing);

    // Servo ramp: the torque builds up over δ_max / v_off (plus the servo lag).
    let dmax = p.travel_m;
    let t_ramp = dmax / p.stage.rate_m_s + p.stage.lag_s;
    let tau_off = if p.offset_enabled {
        (t * dmax).min(p.torque_limit_n_m)
    } else {
        0.0
    };
    rep.damping_torque_n_m = if p.offset_enabled {
        tau_off
    } else {
        reel.room_up_n.max(reel.room_dn_n) * a2_len
    };

    // Capture: first swing from θ0 toward π. Offset work ∫τ|cos θ|dθ ≤ 2τ, minus the half
    // torque lost while ramping; reel work η·2|a2|ΔT with η = ρ/2: the reel's tension
    // loop delivers ρ = Re H(j2ω_n) of the request (§4d), times one half for the
    // k_E-limited rise.
    let ramp_angle = (omega_a0 * t_ramp).min(core::f32::consts::FRAC_PI_2);
    let w_off = tau_off * (2.0 - 0.5 * ramp_angle);
    // The up-swing asks for more tension and the down-swing that follows for less: the
    // smaller of the two rooms is credited.
    let w_mod = 0.5 * rho_swing * 2.0 * a2_len * reel.room_up_n.min(reel.room_dn_n);
    let capture = 2.0 * k_pend + w_off + w_mod;
    rep.capture_energy_j = capture;
    rep.capturable = energy < capture;
    rep.computed = true;
    Some(Start {
        t,
        a2_len,
        k_pend,
        j_swing,
        j_perp_max,
        omega_n,
        rho_swing,
        omega_a0,
        t_ramp,
        tau_off,
        capture,
        reel,
    })
}

/// [rad/s²] Per-axis authority of the torque channel (into `rep`). Offset channel:
/// `τ = T (M2 δ) × e`, `|δ_j| ≤ δ_max`; reel channel: the larger room times `|a2 × e|`.
fn authority(
    p: &PrecheckParams,
    e: &Vector3<f32>,
    t: f32,
    reel: &ReelLoop,
    rep: &mut PrecheckReport,
) {
    let j = &p.j_b2;
    let dmax = p.travel_m;
    let cu = p.anchor.axis_u_b2().cross(e);
    let cv = p.anchor.axis_v_b2().cross(e);
    let ae = p.anchor.a2_b2_m().cross(e);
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
        let reel_n_m = reel.room_up_n.max(reel.room_dn_n) * ae.get(k).copied().unwrap_or(0.0).abs();
        if *jk > 0.0 {
            *a_out = if p.offset_enabled {
                t * lever / jk
            } else {
                reel_n_m / jk
            };
            *a_wl = p.working_limit_n * dmax / jk;
        }
    }
    rep.alpha_max_rad_s2 = alpha;
    rep.alpha_max_working_limit_rad_s2 = alpha_wl;
}

/// [kg·m²] Perpendicular inertia: about the initial swing axis for the energy, and the
/// largest perpendicular moment for the decay (the slower axis sets the time).
fn perpendicular_moments(
    j: &Matrix3<f32>,
    e: &Vector3<f32>,
    w_perp: &Vector3<f32>,
    cu: &Vector3<f32>,
    ae: &Vector3<f32>,
) -> (f32, f32) {
    let diag = [j.m11, j.m22, j.m33];
    let j_swing = match normalize(*w_perp) {
        Some(n) => n.dot(&(j * n)),
        None => match normalize(*ae) {
            Some(n) => n.dot(&(j * n)),
            None => diag.iter().copied().fold(0.0, f32::max),
        },
    };
    let j_perp_max = {
        let b1 = normalize(*cu)
            .or_else(|| normalize(e.cross(&Vector3::x())))
            .unwrap_or_else(Vector3::y);
        let b1 = normalize(b1 - e * b1.dot(e)).unwrap_or_else(Vector3::y);
        let b2 = e.cross(&b1);
        // Largest eigenvalue of the 2×2 perpendicular block.
        let (p, q, r) = (b1.dot(&(j * b1)), b1.dot(&(j * b2)), b2.dot(&(j * b2)));
        0.5 * (p + r) + libm::sqrtf(0.25 * (p - r) * (p - r) + q * q)
    };
    (j_swing, j_perp_max)
}

/// [s] Spin-down through full turns until the pendulum can capture (0 when capturable,
/// [`NEVER_S`] when the winch cannot keep the tether taut over the turns); fills the
/// slack, tracking and torque fields of `rep`.
fn spin_down_s(p: &PrecheckParams, st: &Start, rep: &mut PrecheckReport) -> f32 {
    let (a2_len, omega_a0) = (st.a2_len, st.omega_a0);
    // Spin-down: not capturable, the debris rotates through full turns; the average
    // decelerating torque over a turn brings the rate down to the capture rate.
    let omega_cap = libm::sqrtf(2.0 * st.capture.max(0.0) / st.j_swing);
    // Over the top the anchor approaches the tug at |a2| ω |sin ωt|: while that exceeds what
    // the winch can reel in, the tether runs slack, for (π − 2 asin(v_w / |a2|ω)) / ω per
    // turn; a slack longer than `slack_timeout_s` is a fault (Safe ends the detumble).
    let follows = a2_len * omega_a0 <= p.winch_max_rate_m_s
        && a2_len * omega_a0 * omega_a0 <= p.winch_max_accel_m_s2;
    let slack_per_turn_s = if follows {
        0.0
    } else if omega_a0 > 0.0 {
        let v_follow = p
            .winch_max_rate_m_s
            .min(libm::sqrtf(p.winch_max_accel_m_s2 * a2_len));
        let ratio = (v_follow / (a2_len * omega_a0)).clamp_to(0.0, 1.0);
        // asin through atan2f: libm's asinf works in f64, software on the M4F
        let asin = libm::atan2f(ratio, libm::sqrtf((1.0 - ratio * ratio).max(0.0)));
        (core::f32::consts::PI - 2.0 * asin) / omega_a0
    } else {
        f32::INFINITY
    };
    rep.slack_per_turn_s = slack_per_turn_s;
    let slack_tolerated = slack_per_turn_s < p.slack_timeout_s;
    // Taut tracking: over a turn the anchor's motion along the tether accelerates at up to
    // |a2| ω²; the reel follows it one winch lag τ_w late, a span error of about
    // |a2| ω² τ_w², which must stay within the stretch between the mean tension and the
    // slack floor, (T − T_min) l / EA — a weak tow on a stiff tether has little of it.
    let stretch_margin_m = (st.t - p.tension_min_n).max(0.0) * p.planned_length_m
        / p.ea_n.max(MIN_STRETCH_STIFFNESS_N);
    let lag = p.reel.winch_lag_s;
    let tracking_error_m = a2_len * omega_a0 * omega_a0 * lag * lag;
    rep.tracking_error_m = tracking_error_m;
    rep.stretch_margin_m = stretch_margin_m;
    let tracks = rep.capturable || tracking_error_m <= stretch_margin_m;
    if rep.capturable {
        0.0
    } else if !(follows || slack_tolerated) {
        rep.set_limit(
            PrecheckLimit::SlackPerTurn,
            slack_per_turn_s,
            p.slack_timeout_s,
        );
        NEVER_S
    } else if !tracks {
        rep.set_limit(
            PrecheckLimit::TautTracking,
            tracking_error_m,
            stretch_margin_m,
        );
        NEVER_S
    } else {
        let tumble = Tumble {
            tension_n: st.t,
            a2_m: a2_len,
            delta_m: if p.offset_enabled {
                st.tau_off / st.t
            } else {
                0.0
            },
            follow_m_s: p.winch_max_rate_m_s,
            stage: p.stage,
            reel: st.reel,
        };
        let tau = tumble.torque_n_m(omega_a0);
        rep.spin_down_torque_n_m = if tau.is_finite() { tau } else { 0.0 };
        // The capture ends a turn: where in its turn the debris is when the rate reaches
        // the capture rate is not known, so one more turn at that rate is charged
        // (`docs/precheck.md` §4e).
        let last_turn_s = if omega_cap > 0.0 {
            2.0 * core::f32::consts::PI / omega_cap
        } else {
            NEVER_S
        };
        slow_down_time_s(st.j_swing, omega_a0, omega_cap, &|w| tumble.torque_n_m(w)) + last_turn_s
    }
}

/// [s] Time to Stable with the offset channel: the servo ramp, the spin-down, the
/// saturated (bang-bang) phase, the linear phase and the hold; fills the swing fields of
/// `rep`.
fn offset_damping_s(
    p: &PrecheckParams,
    st: &Start,
    omega_c0: f32,
    omega_thr: f32,
    t_spin: f32,
    rep: &mut PrecheckReport,
) -> f32 {
    let (tau_off, omega_n, j_perp_max) = (st.tau_off, st.omega_n, st.j_perp_max);
    let kd = p.damping_gain_n_m_s;
    let omega_sat = if kd > 0.0 {
        tau_off / kd
    } else {
        f32::INFINITY
    };
    // Saturated (bang-bang) phase: the offset removes (2/π) η τ ω_a per unit time for a
    // planar swing, the stage reversing its full travel every half swing,
    // η = sinc(ω_n t_rev); the tension modulation removes what the reel's loop delivers
    // of `−k_E (p2×e)·ω` at twice the pendulum frequency (§4d).
    let eta = p.stage.efficiency(omega_n, tau_off / st.t);
    rep.swing_efficiency = eta;
    let swing = Swing {
        offset_n_m: eta * tau_off,
        a2_m: st.a2_len,
        omega_n_rad_s: omega_n,
        rho: st.rho_swing,
        reel: st.reel,
    };
    let t_sat = if omega_c0 <= omega_sat {
        0.0
    } else if eta > 0.0 {
        slow_down_time_s(j_perp_max, omega_c0, omega_sat, &|w| swing.torque_n_m(w))
    } else {
        let phase = omega_n * p.stage.reversal_s(tau_off / st.t);
        rep.set_limit(PrecheckLimit::OffsetReversal, phase, core::f32::consts::PI);
        NEVER_S
    };
    rep.saturated_s = t_sat;
    // Linear phase: slowest root of J s² + K_d s + K.
    let zeta = kd / (2.0 * libm::sqrtf(st.k_pend * j_perp_max));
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
    0.5 * st.t_ramp + t_spin + t_sat + t_lin + p.stable_hold_s
}

/// [s] Time to Stable with the reel alone: `dθ_a/dt = −ρ k_E |a2|² θ_a³ / (8J)`,
/// `ρ = Re H(j2ω_n)` (§4d; small swings: the request stays inside the rooms and the slew
/// limit).
fn reel_damping_s(
    p: &PrecheckParams,
    st: &Start,
    omega_c0: f32,
    omega_thr: f32,
    t_spin: f32,
) -> f32 {
    let (omega_n, a2_len) = (st.omega_n, st.a2_len);
    let k_eff = st.rho_swing * p.reel.gain_n_s_m;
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
        t_spin + p.stable_hold_s
    } else if k_eff > 0.0 && theta_thr > 0.0 && a2_len > 0.0 {
        (1.0 / (theta_thr * theta_thr) - 1.0 / (theta_a0 * theta_a0)) * 4.0 * st.j_perp_max
            / (k_eff * a2_len * a2_len)
            + t_spin
            + p.stable_hold_s
    } else {
        NEVER_S
    }
}

/// A debris rotating through full turns on the tether.
#[derive(Debug, Clone, Copy)]
struct Tumble {
    /// [N] mean (thrust-given) tension
    tension_n: f32,
    /// [m] anchor lever `|a2|`
    a2_m: f32,
    /// [m] usable offset travel (torque-limit clipped), 0 without the offset channel
    delta_m: f32,
    /// [m/s] fastest anchor motion along the tether the winch follows (`v_w`)
    follow_m_s: f32,
    stage: OffsetStage,
    reel: ReelLoop,
}

impl Tumble {
    /// [N·m] average decelerating torque over one turn at rotation rate `omega` (rad/s).
    ///
    /// Tension channel: the request `ΔT = −k_E |a2| ω sin θ` (one period per turn) is
    /// clipped to the reference's rooms around the mean and slew-limited, and the reel's
    /// tension loop delivers `Re H(jω)` of its fundamental (§4d): `|a2| ρ m̄`.
    /// Offset channel: `(2/π) T δ` times the stage reversal efficiency, the sign changing
    /// twice per turn.
    fn torque_n_m(&self, omega_rad_s: f32) -> f32 {
        let w = omega_rad_s.abs();
        let two_pi = core::f32::consts::FRAC_2_PI;
        // the modulation is made by the reel: it acts on the share of the anchor's motion
        // the winch can follow
        let follow = if self.a2_m * w > self.follow_m_s {
            self.follow_m_s / (self.a2_m * w)
        } else {
            1.0
        };
        let request_n = self.reel.gain_n_s_m * self.a2_m * w;
        let tension = self.a2_m * self.reel.in_phase_n(request_n, w) * follow;
        let offset =
            two_pi * self.tension_n * self.delta_m * self.stage.efficiency(w, self.delta_m);
        tension + offset
    }
}

/// A captured swing, damped by the saturated offset and the tension modulation.
#[derive(Debug, Clone, Copy)]
struct Swing {
    /// [N·m] saturated offset torque times the stage reversal efficiency, `η τ_max`
    offset_n_m: f32,
    /// [m] anchor lever `|a2|`
    a2_m: f32,
    /// [rad/s] small-angle pendulum frequency about the slowest axis
    omega_n_rad_s: f32,
    /// [-] `Re H(j2ω_n)`, computed once: it does not depend on the amplitude
    rho: f32,
    reel: ReelLoop,
}

impl Swing {
    /// [N·m] mean decelerating torque on the rate amplitude `omega_a` (rad/s): the power
    /// removed from the swing over `ω_a` (`E = ½ J ω_a²`, `dE/dt = J ω_a dω_a/dt`).
    ///
    /// Offset: `(2/π) η τ`. Tension: with `θ = θ_a sin ω_n t`, `(p2×e)·ω ≈ |a2| θ θ̇ =
    /// s_a sin 2ω_n t`, `s_a = |a2| ω_a² / (2ω_n)`; the request `k_E s_a sin 2ω_n t`,
    /// clipped and slew-limited, is delivered at `Re H(j2ω_n)`: power `s_a ρ m̄`.
    fn torque_n_m(&self, omega_a_rad_s: f32) -> f32 {
        let w = omega_a_rad_s.abs();
        let large = large_swing_factor(w, self.omega_n_rad_s);
        let offset = core::f32::consts::FRAC_2_PI * self.offset_n_m * large;
        let tension = if self.omega_n_rad_s > 0.0 && w > 0.0 {
            let s_a = 0.5 * self.a2_m * w * w / self.omega_n_rad_s;
            s_a * self.rho
                * self
                    .reel
                    .clipped_n(self.reel.gain_n_s_m * s_a, 2.0 * self.omega_n_rad_s)
                / w
        } else {
            0.0
        };
        offset + tension
    }
}

/// [-] Share of the small-angle swing's damping power that a swing of rate amplitude
/// `omega_a` (rad/s, at the bottom) on the pendulum of small-angle frequency `omega_n`
/// (rad/s) keeps (`docs/precheck.md` §4e): the one stage axis that makes the swing torque
/// has the lever `|cos θ|`, and a large swing lingers near its turning points, so the mean
/// `⟨|θ̇ cos θ|⟩ = ω_n S(θ_a) / K(k)` against `(2/π) ω_a` for a small swing:
/// `π S / (4 K k)`, `k = sin(θ_a/2) = ω_a / (2ω_n)`, `S = ∫₀^θa |cos θ| dθ`, `K` the
/// complete elliptic integral of the first kind. 1 for a small swing, → 0 as the swing
/// reaches the top. The tension channel is charged the same share (its lever
/// `|a2| sin θ θ̇` is below the small-angle `|a2| θ θ̇` as well).
fn large_swing_factor(omega_a_rad_s: f32, omega_n_rad_s: f32) -> f32 {
    if !(omega_n_rad_s > 0.0 && omega_a_rad_s > 0.0) {
        return 1.0;
    }
    // k < 1: a swing; the capture phase starts below the top of the well
    let k = (0.5 * omega_a_rad_s / omega_n_rad_s).min(MAX_SWING_MODULUS);
    if k < SMALL_SWING_MODULUS {
        return 1.0;
    }
    // K(k) = π / (2 AGM(1, √(1 − k²))): four AGM steps reach f32 precision for k ≤ 0.999
    let (mut a, mut b) = (1.0_f32, libm::sqrtf((1.0 - k * k).max(0.0)));
    for _ in 0..5 {
        let m = 0.5 * (a + b);
        b = libm::sqrtf(a * b);
        a = m;
    }
    let k_ell = core::f32::consts::FRAC_PI_2 / a;
    // sin θ_a = 2k√(1 − k²); S = sin θ_a below 90°, 2 − sin θ_a beyond (k² > ½)
    let sin_theta_a = 2.0 * k * libm::sqrtf((1.0 - k * k).max(0.0));
    let s = if k * k <= 0.5 {
        sin_theta_a
    } else {
        2.0 - sin_theta_a
    };
    (core::f32::consts::PI * s / (4.0 * k_ell * k)).clamp_to(0.0, 1.0)
}

/// [rad/s] the axial spin that survives the detumble, `L·e / (â2ᵀ J â2)`, from the rate
/// relative to `O` in `B2` and the tether direction `e_b2` (unit). The tether force passes
/// through the tug exit, so the debris momentum about the tether line is kept; at the end
/// the tether lies along the anchor, whose axial moment sets the rate.
pub fn residual_axial_spin_rad_s(
    p: &PrecheckParams,
    omega_rel_b2_rad_s: &Vector3<f32>,
    e_b2: &Vector3<f32>,
) -> f32 {
    let j = &p.j_b2;
    let j_par_end = p.axial_moment_end_kg_m2;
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

/// [s] time to decelerate a rotation, or a swing's rate amplitude, from `omega0` to
/// `omega1` (rad/s) about an axis of moment `j` (kg·m²) under the mean decelerating
/// torque `torque_n_m(ω)`: `∫ J dω / τ(ω)` by 8-point Gauss–Legendre quadrature (exact
/// for a constant torque; eight evaluations keep the pre-check's tick inside the
/// instruction budget, where the former 32-point midpoint rule did not).
fn slow_down_time_s(
    j_kg_m2: f32,
    omega0: f32,
    omega1: f32,
    torque_n_m: &dyn Fn(f32) -> f32,
) -> f32 {
    // (node, weight) on [−1, 1], positive half; the rule is symmetric
    const GAUSS_8: [(f32, f32); 4] = [
        (0.183_434_64, 0.362_683_78),
        (0.525_532_4, 0.313_706_65),
        (0.796_666_5, 0.222_381_03),
        (0.960_289_86, 0.101_228_54),
    ];
    // NaN-safe: only a finite, positive span is integrated
    if omega0.is_nan() || omega1.is_nan() || omega0 <= omega1 {
        return 0.0;
    }
    let mid = 0.5 * (omega0 + omega1);
    let half = 0.5 * (omega0 - omega1);
    let mut t = 0.0_f32;
    for (x, wt) in GAUSS_8 {
        for w in [mid - half * x, mid + half * x] {
            let tau = torque_n_m(w);
            if tau.is_nan() || tau <= 0.0 {
                return NEVER_S;
            }
            t += j_kg_m2 * half * wt / tau;
        }
    }
    if t.is_finite() {
        t.min(NEVER_S)
    } else {
        NEVER_S
    }
}

#[cfg(test)]
mod tests {
    use super::large_swing_factor;

    /// The large-swing share against the pendulum itself: `⟨|θ̇ cos θ|⟩` over a quarter
    /// period (= the whole period, by symmetry) of `θ̈ = −ω_n² sin θ` from the bottom at
    /// `ω_a`, integrated in time by RK4 (not through the elliptic integral the formula
    /// uses), over the small-angle `(2/π) ω_a`.
    #[test]
    fn the_large_swing_share_matches_a_pendulum_integrated_in_time() {
        let wn = 0.111_f64;
        for amp_deg in [5.0_f64, 30.0, 60.0, 90.0, 120.0, 150.0, 170.0] {
            let wa = 2.0 * wn * (amp_deg.to_radians() / 2.0).sin();
            let f = |th: f64| -wn * wn * th.sin();
            let (mut th, mut w, mut t, mut acc) = (0.0_f64, wa, 0.0_f64, 0.0_f64);
            let dt = 1.0e-3;
            while w > 0.0 {
                let g = |th: f64, w: f64| (w * th.cos()).abs();
                let (k1t, k1w) = (w, f(th));
                let (k2t, k2w) = (w + 0.5 * dt * k1w, f(th + 0.5 * dt * k1t));
                let (k3t, k3w) = (w + 0.5 * dt * k2w, f(th + 0.5 * dt * k2t));
                let (k4t, k4w) = (w + dt * k3w, f(th + dt * k3t));
                let (th1, w1) = (
                    th + dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t),
                    w + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w),
                );
                acc += 0.5 * dt * (g(th, w) + g(th1, w1.max(0.0)));
                th = th1;
                w = w1;
                t += dt;
            }
            let share = (acc / t) / (core::f64::consts::FRAC_2_PI * wa);
            let formula = f64::from(large_swing_factor(wa as f32, wn as f32));
            assert!(
                (formula - share).abs() < 2.0e-3,
                "{amp_deg}°: formula {formula:.4}, pendulum {share:.4}"
            );
        }
    }
}
