//! Stage 9 of the tick, the reel law: the winch as a tension servo that holds the tension
//! on its reference whatever the anchor does, modulates the reference to drain rotational energy through the
//! fixed-anchor torque, and keeps the tether away from slack, overload and the hard stops.
//!
//! The tether is stiff (`k = EA/l` ≈ 1000 N/m, a few centimetres of stretch at the towing
//! tension) and the anchor sweeps the span at up to ~0.2 m/s: the loop must not rely on a
//! model of what moves the span. Three parts (derivation, stability and the numbers:
//! `docs/controller.md` §3):
//! - **span-rate observer**: `ρ̂̇ = F(l̇) + (T − F(T)) / (τ k)`, `F = 1/(1 + τ s)`: the
//!   winch rate readback and the tension's rate of change, filtered alike, give the span
//!   rate without any model of the anchor or the bodies;
//! - **inner tension loop**: `l̇_cmd = ff + (ρ̂̇ − F(ff)) + k_P (T − T_ref)`, `k_P = ω_c / k`
//!   (a crossover that does not move with the length); `ff` is the predicted span rate of
//!   the anchor (offset stage in full, estimated rotation blended in);
//! - **outer loop** on the relative motion of the two bodies, through the reference:
//!   `T_ref = T_base + ΔT + k_v (ρ̂̇ − F(ff)) + k_l (l − l_ref)`, `k_l = m* ω_o²`,
//!   `k_v = 2 ζ ω_o m*`: without it the reel would follow any drift of the bodies apart.
//!
//! `ΔT = −k_E ω_rel·(p2 × e)` (the anchor's span rate times `k_E`), with
//! `k_E = ζ_E · 2√(T_n |a2| J⊥) / |a2|²` derived from the nominal plant.

use crate::config::Config;
use crate::math::slew;
use crate::math::ClampTo;
use crate::plant::Plant;
use crate::stages::gate::WinchState;
use crate::stages::measures::EstimatedMeasures;
use crate::types::Mode;
use nalgebra::Vector3;

/// [N] largest tension the loop believes (the load cell's range is far below it).
pub const MAX_LOOP_TENSION_N: f32 = 1.0e4;
/// [-] share of the winch acceleration the stop-braking envelope plans with, so the drum
/// stops before the margin.
pub const BRAKING_ACCEL_SHARE: f32 = 0.8;
/// [s] time over which the feed-forward of the anchor rotation is faded in or out.
pub const FEEDFORWARD_BLEND_S: f32 = 10.0;
/// [-] the tension-reference floor scales down to this share of a weak tow's mean tension
/// (the modulation keeps room below the mean).
pub const FLOOR_SHARE_OF_MEAN: f32 = 0.75;
/// [-] the slack threshold scales down to this share of a weak tow's mean tension (the
/// guard does not fire on ordinary swings).
pub const SLACK_SHARE_OF_MEAN: f32 = 0.5;
/// [m/s] the bodies closing faster than the tension explains, by more than this, mean
/// the tow no longer holds the tether: the reel stops reeling in against them
/// (`docs/controller.md` §3, thrust outages).
pub const CLOSING_GUARD_MIN_M_S: f32 = 0.1;
/// [1/s] the closing guard never below this many metres per second per metre of pose
/// position noise (1σ): ≈ 4σ of the tow monitor's noise.
pub const CLOSING_GUARD_PER_SIGMA_PER_S: f32 = 2.0;
/// [-] the guard lets go once the unexplained closing is below this share of its threshold.
pub const CLOSING_GUARD_RELEASE: f32 = 0.5;
/// [-] share of the winch's room (its rate limit less the anchor's speed `|ω × p2|`) the
/// bodies' approach may take before the tension reference is held at the tow's: tension
/// above the tow pulls them together faster still, and once the anchor swings in the reel
/// cannot take up both (`docs/controller.md` §3, "Approach cap"; the share chosen on the
/// `--plants 8` envelopes, `docs/precheck.md` §6).
pub const APPROACH_ROOM_SHARE: f32 = 0.75;
/// [-] position gain of the separation tracker (α of an α–β filter on the pose sensor's
/// separation): with `β` below, ≈ 1.4 pose periods of response and ≈ 0.01 m/s of rate
/// noise for 5 cm of position noise at 5 Hz (`docs/precheck.md` §4e)
const SEPARATION_ALPHA: f32 = 0.2;
/// [-] rate gain of the separation tracker (β of the α–β filter)
const SEPARATION_BETA: f32 = 0.02;
/// [s] a gap between pose samples longer than this starts the separation tracker over
const SEPARATION_MAX_GAP_S: f32 = 2.0;
/// [s] the tow monitor forgets its unexplained rate over this time
const TOW_FORGET_S: f32 = 10.0;
/// [s] the tow monitor's mean tension (what the thrust holds) follows the load cell over
/// this time
const TOW_MEAN_S: f32 = 60.0;

/// The reel law's parameters (and the winch it drives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReelParams {
    /// [s] tick period
    tick_s: f32,
    /// [N] tether axial stiffness EA
    ea_n: f32,
    /// [kg] reduced mass `m*`
    reduced_mass_kg: f32,
    /// [N] steady towing tension `T_n`
    nominal_tension_n: f32,
    /// [rad/s] inner tension-loop crossover `ω_c`
    crossover_rad_s: f32,
    /// [s] span-rate observer time constant `τ`
    observer_s: f32,
    /// [N/m] outer-loop stiffness `k_l = m* ω_o²`
    outer_stiffness_n_m: f32,
    /// [N·s/m] outer-loop damping `k_v = 2 ζ ω_o m*`
    outer_damping_n_s_m: f32,
    /// [N·s/m] tension modulation gain `k_E`
    energy_gain_n_s_m: f32,
    /// [N] tension-reference floor (scaled down for a weak tow)
    ref_min_n: f32,
    /// [N] tension-reference ceiling
    ref_max_n: f32,
    /// [N/s] tension-reference slew limit
    ref_rate_n_s: f32,
    /// [s] base-tension tracker time constant
    base_tc_s: f32,
    /// [N] tension above which the reel pays out to shed load
    overload_n: f32,
    /// [m/(s·N)] pay-out rate per newton above the overload threshold
    overload_gain: f32,
    /// [N] tension below which slack prevention reels in (scaled down for a weak tow)
    slack_n: f32,
    /// [m/s] minimum reel-in rate while slack
    slack_rate_m_s: f32,
    /// [m/s] winch rate limit
    max_rate_m_s: f32,
    /// [m/s²] winch acceleration limit
    max_accel_m_s2: f32,
    /// [m] winch minimum length (hard stop)
    min_length_m: f32,
    /// [m] winch maximum length (hard stop)
    max_length_m: f32,
    /// [m] hard-stop margin
    stop_margin_m: f32,
    /// [s] winch rate-loop lag
    winch_lag_s: f32,
    /// [-] per-tick change of the feed-forward weight (`tick / FEEDFORWARD_BLEND_S`)
    feedforward_step: f32,
    /// [m/s] closing speed the tension does not explain above which the reel stops
    /// reeling in
    closing_guard_m_s: f32,
}

impl ReelParams {
    /// The law's parameters from the configuration and the plant: the outer loop's gains
    /// from the reduced mass, the modulation gain `k_E` from the pendulum's critical
    /// damping, the floors scaled with the towing tension.
    pub(crate) fn of(config: &Config, plant: &Plant) -> ReelParams {
        let t_n = plant.nominal_tension_n();
        let m = plant.reduced_mass_kg();
        let w_o = config.reel_outer_loop_rad_s;
        let a2_sq = plant.anchor().a2_b2_m().norm_squared();
        ReelParams {
            tick_s: config.tick_s,
            ea_n: config.tether_ea_n,
            reduced_mass_kg: m,
            nominal_tension_n: t_n,
            crossover_rad_s: config.reel_crossover_rad_s,
            observer_s: config.reel_observer_time_constant_s,
            outer_stiffness_n_m: m * w_o * w_o,
            outer_damping_n_s_m: 2.0 * config.reel_damping_ratio * w_o * m,
            // the anchor lever is validated non-zero
            energy_gain_n_s_m: config.reel_energy_damping_ratio * plant.critical_damping_n_m_s()
                / a2_sq,
            // A weak tow (low thrust) has a low mean tension: the floors scale down with it
            // so the modulation keeps room below the mean and the slack guard does not
            // fire on ordinary swings.
            ref_min_n: config
                .reel_tension_ref_min_n
                .min(FLOOR_SHARE_OF_MEAN * t_n)
                .max(config.tension_min_n),
            ref_max_n: config.reel_tension_ref_max_n,
            ref_rate_n_s: config.reel_tension_ref_rate_n_s,
            base_tc_s: config.reel_base_tension_time_constant_s,
            overload_n: config.reel_overload_fraction * config.tension_working_limit_n,
            overload_gain: config.reel_overload_gain_m_s_n,
            slack_n: config
                .reel_slack_tension_n
                .min(SLACK_SHARE_OF_MEAN * t_n)
                .max(config.tension_min_n),
            slack_rate_m_s: config.reel_slack_rate_m_s,
            max_rate_m_s: config.winch_max_rate_m_s,
            max_accel_m_s2: config.winch_max_accel_m_s2,
            min_length_m: config.winch_min_length_m,
            max_length_m: config.winch_max_length_m,
            stop_margin_m: config.winch_stop_margin_m,
            winch_lag_s: config.winch_time_constant_s,
            feedforward_step: config.tick_s / FEEDFORWARD_BLEND_S,
            closing_guard_m_s: CLOSING_GUARD_MIN_M_S
                .max(CLOSING_GUARD_PER_SIGMA_PER_S * config.pose_position_sigma_m),
        }
    }

    /// [m/s] closing speed the tension does not explain above which the reel stops
    /// reeling in.
    pub fn closing_guard_m_s(&self) -> f32 {
        self.closing_guard_m_s
    }

    /// [N] steady towing tension `T_n = F m2 / (m1 + m2)`.
    pub fn nominal_tension_n(&self) -> f32 {
        self.nominal_tension_n
    }

    /// [kg] reduced mass `m*`.
    pub fn reduced_mass_kg(&self) -> f32 {
        self.reduced_mass_kg
    }

    /// [N] floor of the tension reference: `reel_tension_ref_min_n`, scaled down to ¾ of a
    /// weak tow's mean tension, never below `tension_min_n`.
    pub fn tension_ref_floor_n(&self) -> f32 {
        self.ref_min_n
    }

    /// [N] ceiling of the tension reference.
    pub fn tension_ref_ceiling_n(&self) -> f32 {
        self.ref_max_n
    }

    /// [N] tension below which slack prevention reels in: `reel_slack_tension_n`, scaled
    /// down to half a weak tow's mean tension, never below `tension_min_n`.
    pub fn slack_guard_n(&self) -> f32 {
        self.slack_n
    }

    /// [N/s] slew limit of the tension reference.
    pub fn tension_ref_rate_n_s(&self) -> f32 {
        self.ref_rate_n_s
    }

    /// [N·s/m] tension modulation gain `k_E`.
    pub fn energy_gain_n_s_m(&self) -> f32 {
        self.energy_gain_n_s_m
    }

    /// [rad/s] inner tension-loop crossover `ω_c`.
    pub fn crossover_rad_s(&self) -> f32 {
        self.crossover_rad_s
    }

    /// [s] span-rate observer time constant `τ`.
    pub fn observer_time_constant_s(&self) -> f32 {
        self.observer_s
    }

    /// [N/m] outer-loop stiffness `k_l = m* ω_o²` (tension per metre of length error).
    pub fn outer_stiffness_n_m(&self) -> f32 {
        self.outer_stiffness_n_m
    }

    /// [N·s/m] outer-loop damping `k_v = 2 ζ ω_o m*` (tension per m/s of relative motion).
    pub fn outer_damping_n_s_m(&self) -> f32 {
        self.outer_damping_n_s_m
    }

    /// [s] base-tension tracker time constant.
    pub fn base_tension_time_constant_s(&self) -> f32 {
        self.base_tc_s
    }

    /// [s] winch rate-loop lag.
    pub fn winch_lag_s(&self) -> f32 {
        self.winch_lag_s
    }

    /// [m/s] winch rate limit.
    pub fn winch_max_rate_m_s(&self) -> f32 {
        self.max_rate_m_s
    }

    /// [m/s²] winch acceleration limit.
    pub fn winch_max_accel_m_s2(&self) -> f32 {
        self.max_accel_m_s2
    }

    /// [m] the deployed length `l`, finite, inside the winch's range.
    pub fn length_in_range_m(&self, length_m: f32) -> f32 {
        if length_m.is_finite() {
            // min/max: the same as `clamp` for the validated `min < max`, without its panic
            length_m.min(self.max_length_m).max(self.min_length_m)
        } else {
            self.min_length_m
        }
    }

    /// [N/m] axial stiffness `k = EA/l` at deployed length `l` (clamped to the winch range).
    pub fn stiffness_n_m(&self, length_m: f32) -> f32 {
        self.ea_n / self.length_in_range_m(length_m)
    }

    /// [m/s / N] proportional gain `k_P = ω_c / k` at deployed length `l`.
    pub fn proportional_gain(&self, length_m: f32) -> f32 {
        self.crossover_rad_s / self.stiffness_n_m(length_m)
    }
}

/// Reel law parameters and state: the tension loop, the feed-forward weight and the
/// command limiter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReelLaw {
    params: ReelParams,
    state: ReelState,
    /// [m/s] last command (the acceleration limit's reference)
    cmd_m_s: f32,
    /// [-] weight of the estimated-rotation part of the feed-forward, in [0, 1]
    feedforward_weight: f32,
    /// [-] the bodies close faster than the guard: no reel-in beyond the anchor's motion
    closing: bool,
    /// what the tow explains of the bodies' relative motion
    tow: TowMonitor,
    /// [-] the approach cap holds the reference at the tow's this tick
    approach_capped: bool,
}

/// The separation of the two bodies from the pose sensor, and its rate: an α–β tracker on
/// the good pose samples, whose prediction may carry a known change of rate (the pre-check
/// reads how fast the bodies approach; the tow monitor what the tension explains).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct SeparationTracker {
    /// [µs] time of the last sample used (None: no sample yet)
    t_us: Option<u64>,
    /// [m] tracked separation
    s_m: f32,
    /// [m/s] tracked separation rate (negative: approaching)
    rate_m_s: f32,
}

impl SeparationTracker {
    /// Take a new pose sample: its time, the separation `|r_B1|` it shows, and the change
    /// of rate `dv_m_s` known to have happened since the last one (taken as uniform over the
    /// interval). Returns the rate correction the sample made and the time since the last
    /// one (None: the tracker started over, on the first sample, a gap or time going
    /// backwards).
    #[inline(never)] // two callers (firmware flash)
    pub(crate) fn update(
        &mut self,
        t_us: u64,
        separation_m: f32,
        dv_m_s: f32,
    ) -> Option<(f32, f32)> {
        if !separation_m.is_finite() {
            return None;
        }
        let dt_s = self
            .t_us
            .filter(|&t0| t_us > t0)
            .map(|t0| (t_us - t0) as f32 * 1.0e-6);
        let correction = match dt_s {
            Some(dt) if dt <= SEPARATION_MAX_GAP_S => {
                let predicted = self.s_m + (self.rate_m_s + 0.5 * dv_m_s) * dt;
                let r = separation_m - predicted;
                let c = SEPARATION_BETA * r / dt;
                self.s_m = predicted + SEPARATION_ALPHA * r;
                self.rate_m_s += dv_m_s + c;
                Some((c, dt))
            }
            _ => {
                self.s_m = separation_m;
                self.rate_m_s = 0.0;
                None
            }
        };
        if !(self.s_m.is_finite() && self.rate_m_s.is_finite()) {
            *self = SeparationTracker::default();
            return None;
        }
        self.t_us = Some(t_us);
        correction
    }

    /// [m/s] the speed at which the bodies approach (0 when they separate or nothing is
    /// known yet).
    pub(crate) fn approach_m_s(&self) -> f32 {
        if self.t_us.is_some() {
            (-self.rate_m_s).max(0.0)
        } else {
            0.0
        }
    }
}

/// The bodies' relative motion against what the tension explains: the separation tracked
/// with the relative acceleration the tension gives, `(T̄ − T)/m*`, in its prediction
/// (`T̄`, what the thrust holds: the slow mean tension, at most the believed towing
/// tension `T_n`). The rate corrections the tracker still has to make, forgotten over
/// [`TOW_FORGET_S`], are the closing the tow does not explain: without thrust the tension
/// alone pulls the bodies together at `T̄/m*`, and they grow at once.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TowMonitor {
    /// the separation, tracked with the tension's acceleration
    tracker: SeparationTracker,
    /// [m/s] relative velocity the tension gave since the last pose sample
    dv_m_s: f32,
    /// [N] slow mean of the tension (None: no tension yet)
    mean_n: Option<f32>,
    /// [m/s] separation rate the tension does not explain (negative: closing)
    unexplained_m_s: f32,
}

impl TowMonitor {
    /// One tick: the tension's acceleration over the tick, and a new pose sample if any.
    fn update(&mut self, p: &ReelParams, tension_n: Option<f32>, pose: Option<(u64, f32)>) {
        let dt = p.tick_s;
        if let Some(t) = tension_n.filter(|t| t.is_finite()) {
            let t = t.clamp_to(0.0, MAX_LOOP_TENSION_N);
            let mean = self.mean_n.unwrap_or(t);
            // the tow holds at most the tension the believed thrust gives: a thrust that
            // just came down from above it leaves a mean too high for a while
            let tow_n = mean.min(p.nominal_tension_n);
            self.dv_m_s += (tow_n - t) / p.reduced_mass_kg * dt;
            self.mean_n = Some(mean + (t - mean) * dt / (TOW_MEAN_S + dt));
        }
        if let Some((t_us, sep_m)) = pose {
            self.unexplained_m_s = match self.tracker.update(t_us, sep_m, self.dv_m_s) {
                Some((c, dt_s)) => self.unexplained_m_s * (1.0 - dt_s / TOW_FORGET_S).max(0.0) + c,
                None => 0.0,
            };
            self.dv_m_s = 0.0;
        }
    }
}

/// Internal state of the tension loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ReelState {
    primed: bool,
    /// [N] base tension: the thrust-set mean, tracked slowly
    base_tension_n: f32,
    /// [N] tension reference of the last tick (the slew limit's reference)
    tension_ref_n: f32,
    /// [m] length the outer loop holds
    length_ref_m: f32,
    /// [m/s] observer: winch rate readback, filtered
    rate_lp_m_s: f32,
    /// [N] observer: tension, filtered alike
    tension_lp_n: f32,
    /// [m/s] observer: feed-forward, filtered alike (what the observer's output carries of it)
    feedforward_lp_m_s: f32,
}

/// Reference and intermediate values of one reel-law evaluation (for telemetry).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReelTerms {
    /// [N] filtered tension
    pub tension_filtered_n: f32,
    /// [N] tension reference
    pub tension_ref_n: f32,
    /// [N] tension modulation after clamping
    pub modulation_n: f32,
    /// [m/s] desired rate before envelope and limits
    pub desired_rate_m_s: f32,
}

/// What the reel stage passes on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReelCommand {
    /// [m/s] reel rate command, positive pays out; finite, within the winch limits
    pub rate_m_s: f32,
    /// [-] the tension loop's terms (zero in Standby and Safe)
    pub terms: ReelTerms,
}

/// [1/s] Safe's take-up rate per metre of slack the pose sensor confirms: a metre of slack
/// goes in at 0.5 m/s (the winch's limit in the scenario of record), the last decimetres
/// slowly, so the tether is not pulled taut by the drum.
pub const TAKE_UP_GAIN_PER_S: f32 = 0.5;

/// What the reel stage reads from the stages before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReelInputs<'a> {
    /// [-] mode of this tick
    pub mode: Mode,
    /// [-] the estimator has converged
    pub converged: bool,
    /// [-] the debris measures
    pub measured: &'a EstimatedMeasures,
    /// [m] anchor position `p2` in `B2`
    pub p2_b2_m: Vector3<f32>,
    /// [N] fresh tension
    pub tension_n: Option<f32>,
    /// [-] fresh winch reading
    pub winch: Option<WinchState>,
    /// [m/s] predicted velocity of the anchor on the offset stage over the next tick, in `B2`
    pub stage_velocity_b2_m_s: Vector3<f32>,
    /// [m] Safe for a slack or broken tether alone: the slack the pose sensor confirms,
    /// to be taken up instead of parking (0: park)
    pub take_up_slack_m: f32,
    /// new pose sample this tick: its time and the separation `|r_B1|` it shows
    pub pose: Option<(u64, f32)>,
}

impl ReelLaw {
    /// The law, at rest, for its parameters.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &ReelParams) -> ReelLaw {
        ReelLaw {
            params: *params,
            state: ReelState::default(),
            cmd_m_s: 0.0,
            feedforward_weight: 0.0,
            closing: false,
            tow: TowMonitor::default(),
            approach_capped: false,
        }
    }

    /// The law's parameters.
    pub fn params(&self) -> &ReelParams {
        &self.params
    }

    /// [-] weight of the estimated-rotation part of the feed-forward, in `[0, 1]`.
    pub fn feedforward_weight(&self) -> f32 {
        self.feedforward_weight
    }

    /// Back to the state of [`ReelLaw::new`] (loop, feed-forward weight, last command).
    pub fn reset(&mut self) {
        *self = ReelLaw::new(&self.params);
    }

    /// Stage 9 of the tick: feed-forward, tension loop and limits; returns the command.
    ///
    /// Standby holds zero, Safe pays out only to shed an overload (both restart the
    /// loop), Check runs the tension loop without modulation, Detumble and Stable with it.
    pub fn update(&mut self, i: &ReelInputs<'_>) -> ReelCommand {
        let m = i.measured;
        self.tow.update(&self.params, i.tension_n, i.pose);
        let active = matches!(i.mode, Mode::Detumble | Mode::Stable);
        let modulation_n = match (active, m.e_b2, i.tension_n) {
            (true, Some(e), Some(_)) => self.modulation_n(&m.omega_rel_b2_rad_s, &i.p2_b2_m, &e),
            _ => 0.0,
        };
        let feedforward_m_s = self.feedforward_m_s(i);
        self.approach_capped = active && self.approaching_too_fast(i);
        let length_m = i.winch.map(|w| w.length_m);
        let (target, terms) = match i.mode {
            Mode::Standby => {
                self.restart_loop();
                (0.0, ReelTerms::default())
            }
            // A slack or broken tether alone, the slack seen by the pose sensor: reel in
            // that slack, at a rate proportional to it (parked, the drum would let the
            // slack grow while the bodies drift, and the tether would snatch taut at their
            // whole separation speed when the thrust returns: 647 N after a 60 s thrust
            // cut, above the working limit; docs/faults.md). The geometry, not the load
            // cell, says how much: a cell that reads low on a taut tether takes nothing in.
            Mode::Safe if i.take_up_slack_m > 0.0 => {
                self.restart_loop();
                let rate = match i.tension_n {
                    Some(t) if t.is_finite() && t > self.params.overload_n => {
                        self.safe_rate(i.tension_n)
                    }
                    _ => -(i.take_up_slack_m * TAKE_UP_GAIN_PER_S).min(self.params.max_rate_m_s),
                };
                (rate, ReelTerms::default())
            }
            Mode::Safe => {
                self.restart_loop();
                (self.safe_rate(i.tension_n), ReelTerms::default())
            }
            Mode::Check | Mode::Taut | Mode::Detumble | Mode::Stable => {
                // (the modulation is 0 outside Detumble and Stable)
                let (rate, terms) =
                    self.desired_rate(i.tension_n, i.winch, modulation_n, feedforward_m_s);
                (self.closing_guard(rate, feedforward_m_s), terms)
            }
        };
        let stop = |f: fn(&WinchState) -> bool| i.winch.as_ref().is_some_and(f);
        let rate_m_s = self.limit(
            self.cmd_m_s,
            target,
            length_m,
            stop(|w| w.at_min_stop),
            stop(|w| w.at_max_stop),
        );
        self.cmd_m_s = rate_m_s;
        ReelCommand { rate_m_s, terms }
    }

    /// [m/s] span rate the anchor motion causes (debris rotation plus the offset stage over
    /// the next tick): the anchor moving toward the tug shortens the span, and the stiff
    /// tether would turn that into a tension swing. The rotation part is blended in and out
    /// over [`FEEDFORWARD_BLEND_S`]: switched on as a step while the anchor already moves it
    /// would itself ring the axial mode.
    fn feedforward_m_s(&mut self, i: &ReelInputs<'_>) -> f32 {
        let on = matches!(i.mode, Mode::Check | Mode::Detumble | Mode::Stable) && i.converged;
        let w_step = self.params.feedforward_step;
        let w = self.feedforward_weight + if on { w_step } else { -w_step };
        self.feedforward_weight = w.clamp_to(0.0, 1.0);
        match i.measured.e_b2 {
            Some(e) if on || self.feedforward_weight > 0.0 => {
                // the stage's own motion is known from the command, so it is fed forward in
                // full; only the estimated rotation part is blended in
                let rotation = i.measured.omega_rel_b2_rad_s.cross(&i.p2_b2_m);
                -e.dot(&(rotation * self.feedforward_weight + i.stage_velocity_b2_m_s))
            }
            _ => 0.0,
        }
    }

    /// [m/s] the loop's rate, with no reel-in beyond the anchor's own motion while the
    /// bodies close faster than the guard: only the tow holds the tether taut, and without
    /// it (a thrust outage) holding the tension by reeling in pulls the bodies together,
    /// faster the longer it lasts (0.38 m/s after 20 s; `docs/faults.md`). The tether is let
    /// go slack instead, and Safe takes up the slack the pose sensor sees. On while the
    /// closing the tension does not explain is above the guard and the bodies close at more
    /// than half of it; off below half of each.
    fn closing_guard(&mut self, rate_m_s: f32, feedforward_m_s: f32) -> f32 {
        let guard = self.params.closing_guard_m_s;
        let unexplained_m_s = -self.tow.unexplained_m_s;
        // the bodies must really close too: a load cell that reads low on a taut tether
        // makes the tension explain a separation that does not happen, never a closing
        let closing_m_s = self.tow.tracker.approach_m_s();
        let on_m_s = if self.closing {
            CLOSING_GUARD_RELEASE * guard
        } else {
            guard
        };
        self.closing = unexplained_m_s > on_m_s && closing_m_s > 0.5 * on_m_s;
        if self.closing && feedforward_m_s.is_finite() {
            rate_m_s.max(feedforward_m_s.min(0.0))
        } else {
            rate_m_s
        }
    }

    /// [-] the closing guard holds the reel-in back this tick.
    pub fn closing_guard_active(&self) -> bool {
        self.closing
    }

    /// [-] the approach cap holds the tension reference at the tow's this tick (Detumble
    /// or Stable, the bodies approaching faster than [`APPROACH_ROOM_SHARE`] of the
    /// winch's room).
    pub fn approach_cap_active(&self) -> bool {
        self.approach_capped
    }

    /// [-] the bodies approach (the pose-tracked separation, `TowMonitor`) faster than
    /// [`APPROACH_ROOM_SHARE`] of the winch's room: its rate limit less the anchor's speed
    /// `|ω_rel × p2|` on this tick's estimate (none without a tether direction).
    fn approaching_too_fast(&self, i: &ReelInputs<'_>) -> bool {
        let approach_m_s = self.tow.tracker.approach_m_s();
        if approach_m_s <= 0.0 {
            return false;
        }
        // approach > share (v_w − |ω × p2|)  ⇔  |ω × p2| > v_w − approach / share: compared
        // squared, without a square root (software on the M4F)
        let limit_m_s = self.params.max_rate_m_s - approach_m_s / APPROACH_ROOM_SHARE;
        if limit_m_s < 0.0 {
            return true;
        }
        let m = i.measured;
        let anchor_sq = match m.e_b2 {
            Some(_) => m.omega_rel_b2_rad_s.cross(&i.p2_b2_m).norm_squared(),
            None => 0.0,
        };
        let anchor_sq = if anchor_sq.is_finite() {
            anchor_sq
        } else {
            0.0
        };
        anchor_sq > limit_m_s * limit_m_s
    }

    /// [m/s] closing speed of the bodies the tension does not explain (negative: they
    /// separate faster than it explains).
    pub fn unexplained_closing_m_s(&self) -> f32 {
        -self.tow.unexplained_m_s
    }

    fn restart_loop(&mut self) {
        self.state = ReelState::default();
    }

    /// [m/s / N] proportional gain `k_P = ω_c / k` at deployed length `l`.
    pub fn proportional_gain(&self, length_m: f32) -> f32 {
        self.params.proportional_gain(length_m)
    }

    /// [N] unclamped tension modulation `ΔT = −k_E ω_rel·(p2 × e)`.
    pub fn modulation_n(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        p2_b2_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
    ) -> f32 {
        let dt = -self.params.energy_gain_n_s_m * omega_rel_b2_rad_s.dot(&p2_b2_m.cross(e_b2));
        if dt.is_finite() {
            dt
        } else {
            0.0
        }
    }

    /// [m/s] desired rate from the tension loop (before the stop envelope and limits).
    /// The reference obeys the approach cap as the last [`ReelLaw::update`] set it (off on a
    /// new law).
    ///
    /// `tension_n` None (unusable) holds zero and freezes the loop. `winch` is the fresh
    /// winch reading (length and rate; None: the length held and the last command taken
    /// as the rate). `modulation_n` is the requested `ΔT` (0 in Check). `feedforward_m_s`
    /// is the predicted span rate of the anchor (the offset stage's own motion, the
    /// estimated rotation blended in): the reel follows it at once instead of waiting for
    /// the observer to see it.
    #[inline(never)] // one copy (firmware flash)
    pub fn desired_rate(
        &mut self,
        tension_n: Option<f32>,
        winch: Option<WinchState>,
        modulation_n: f32,
        feedforward_m_s: f32,
    ) -> (f32, ReelTerms) {
        let Some(t_meas) = tension_n.filter(|t| t.is_finite()) else {
            return (0.0, self.terms(0.0, 0.0, 0.0));
        };
        let t_meas = t_meas.clamp_to(0.0, MAX_LOOP_TENSION_N);
        let length = winch.map(|w| w.length_m).filter(|l| l.is_finite());
        let rate = winch.map(|w| w.rate_m_s).filter(|r| r.is_finite());
        if !self.state.primed {
            self.prime(t_meas, length, rate);
        }
        let ff = if feedforward_m_s.is_finite() {
            let v = self.params.max_rate_m_s;
            feedforward_m_s.clamp_to(-v, v)
        } else {
            0.0
        };
        let l_now = length.unwrap_or(self.state.length_ref_m);
        let relative_m_s = self.observe(t_meas, l_now, rate.unwrap_or(self.cmd_m_s), ff);
        let (t_ref, dtm) = self.reference(t_meas, l_now, modulation_n, relative_m_s);
        let p = &self.params;
        let mut rate = ff + relative_m_s + p.proportional_gain(l_now) * (t_meas - t_ref);
        if t_meas > p.overload_n {
            // Shed load: pay out, harder the closer to the working limit.
            rate = rate.max(0.0) + p.overload_gain * (t_meas - p.overload_n);
        }
        if t_meas < p.slack_n {
            rate = rate.min(-p.slack_rate_m_s);
        }
        let rate = if rate.is_finite() { rate } else { 0.0 };
        (rate, self.terms(t_ref, dtm, rate))
    }

    /// Start the loop: observer at the readings (tension steady, rate the winch's), base
    /// and reference at the mean tension, length hold at the current length (mid-range
    /// when unknown).
    fn prime(&mut self, t_meas_n: f32, length_m: Option<f32>, rate_m_s: Option<f32>) {
        let p = &self.params;
        let base = p.nominal_tension_n.clamp_to(p.ref_min_n, p.ref_max_n);
        let rate = rate_m_s.unwrap_or(self.cmd_m_s);
        self.state = ReelState {
            primed: true,
            base_tension_n: base,
            tension_ref_n: base,
            length_ref_m: length_m.unwrap_or(0.5 * (p.min_length_m + p.max_length_m)),
            rate_lp_m_s: rate,
            tension_lp_n: t_meas_n,
            feedforward_lp_m_s: rate,
        };
    }

    /// [m/s] One step of the span-rate observer; returns the span rate not explained by
    /// the feed-forward, `ρ̂̇ − F(ff)`: the relative motion of the bodies plus whatever the
    /// prediction of the anchor misses.
    fn observe(&mut self, t_meas_n: f32, length_m: f32, rate_m_s: f32, ff_m_s: f32) -> f32 {
        let (p, s) = (&self.params, &mut self.state);
        let a = p.tick_s / (p.observer_s + p.tick_s);
        s.rate_lp_m_s += a * (rate_m_s - s.rate_lp_m_s);
        s.tension_lp_n += a * (t_meas_n - s.tension_lp_n);
        s.feedforward_lp_m_s += a * (ff_m_s - s.feedforward_lp_m_s);
        // (T − F T)/τ is F applied to Ṫ: the tension's rate, filtered as the winch rate is
        let span_rate = s.rate_lp_m_s
            + (t_meas_n - s.tension_lp_n) / (p.observer_s * p.stiffness_n_m(length_m));
        let r = span_rate - s.feedforward_lp_m_s;
        if r.is_finite() {
            r.clamp_to(-p.max_rate_m_s, p.max_rate_m_s)
        } else {
            0.0
        }
    }

    /// [N] One step of the tension reference: base tension, modulation and the outer
    /// loop on the relative motion, clamped and slew-limited; returns the reference and the
    /// modulation `ΔT` requested (finite, before the clamps).
    fn reference(
        &mut self,
        t_meas_n: f32,
        length_m: f32,
        modulation_n: f32,
        relative_m_s: f32,
    ) -> (f32, f32) {
        let capped = self.approach_capped;
        let (p, s) = (&self.params, &mut self.state);
        let dt = p.tick_s;
        // The mean tension is set by the thrust, not by the reel: track it slowly, so the
        // outer loop holds the length without a standing error.
        s.base_tension_n += dt / (p.base_tc_s + dt) * (t_meas_n - s.base_tension_n);
        s.base_tension_n = s.base_tension_n.clamp_to(p.ref_min_n, p.ref_max_n);
        let dtm = if modulation_n.is_finite() {
            modulation_n
        } else {
            0.0
        };
        let outer = p.outer_damping_n_s_m * relative_m_s
            + p.outer_stiffness_n_m * (length_m - s.length_ref_m);
        let outer = if outer.is_finite() { outer } else { 0.0 };
        let t_target = s.base_tension_n + dtm + outer;
        // approaching too fast for the winch's room: nothing above the tow (what it asks
        // below, modulation or outer loop, is kept: less tension slows the approach)
        let t_target = if capped {
            t_target.min(s.base_tension_n)
        } else {
            t_target
        };
        let t_target = t_target.clamp_to(p.ref_min_n, p.ref_max_n);
        let t_ref =
            slew(s.tension_ref_n, t_target, p.ref_rate_n_s * dt).clamp_to(p.ref_min_n, p.ref_max_n);
        s.tension_ref_n = t_ref;
        // reported: the energy modulation alone (the term the convergence gating governs);
        // the outer loop and the clamps show in the reference itself
        (t_ref, dtm)
    }

    fn terms(&self, t_ref: f32, dtm: f32, rate: f32) -> ReelTerms {
        ReelTerms {
            tension_filtered_n: self.state.tension_lp_n,
            tension_ref_n: t_ref,
            modulation_n: dtm,
            desired_rate_m_s: rate,
        }
    }

    /// [m/s] rate in Safe: zero, except paying out to shed an overload.
    pub fn safe_rate(&self, tension_n: Option<f32>) -> f32 {
        match tension_n {
            Some(t) if t.is_finite() && t > self.params.overload_n => {
                let p = &self.params;
                (p.overload_gain * (t - p.overload_n)).min(p.max_rate_m_s)
            }
            _ => 0.0,
        }
    }

    /// [m/s] final command: stop envelope, rate limit, acceleration limit against `prev`.
    ///
    /// Inside the stop margin the command never points toward the stop; that rule
    /// outranks the acceleration limit (the drive ramps a step anyway).
    pub fn limit(
        &self,
        prev_m_s: f32,
        target_m_s: f32,
        length_m: Option<f32>,
        at_min_stop: bool,
        at_max_stop: bool,
    ) -> f32 {
        let p = &self.params;
        let vmax = p.max_rate_m_s;
        let prev = if prev_m_s.is_finite() {
            prev_m_s.clamp_to(-vmax, vmax)
        } else {
            0.0
        };
        let mut t = if target_m_s.is_finite() {
            target_m_s.clamp_to(-vmax, vmax)
        } else {
            0.0
        };
        let length = length_m.filter(|l| l.is_finite());
        // Braking envelope: with a share of the acceleration the drum stops before the margin.
        let a_brake = BRAKING_ACCEL_SHARE * p.max_accel_m_s2;
        let mut near_min = at_min_stop;
        let mut near_max = at_max_stop;
        if let Some(l) = length {
            let d_min = l - (p.min_length_m + p.stop_margin_m);
            let d_max = (p.max_length_m - p.stop_margin_m) - l;
            let v_in = libm::sqrtf(2.0 * a_brake * d_min.max(0.0));
            let v_out = libm::sqrtf(2.0 * a_brake * d_max.max(0.0));
            t = t.clamp_to(-v_in.min(vmax), v_out.min(vmax));
            near_min |= d_min <= 0.0;
            near_max |= d_max <= 0.0;
        }
        if at_min_stop {
            t = t.max(0.0);
        }
        if at_max_stop {
            t = t.min(0.0);
        }
        let mut cmd = slew(prev, t, p.max_accel_m_s2 * p.tick_s);
        if near_min {
            cmd = cmd.max(0.0);
        }
        if near_max {
            cmd = cmd.min(0.0);
        }
        if cmd.is_finite() {
            cmd.clamp_to(-vmax, vmax)
        } else {
            0.0
        }
    }
}
