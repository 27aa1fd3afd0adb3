//! Stage 6 of the tick, the mode and fault supervisor:
//! `Standby → Check → Detumble ⇄ Stable`, `Safe` on faults.
//!
//! Timers count controller ticks (`tick_s` each), not clock differences, so a faulty
//! clock cannot stretch or freeze them. Mode table: `docs/controller.md` §5.

use crate::config::Config;
use crate::stages::estimator::Estimate;
use crate::stages::gate::Sensed;
use crate::stages::measures::EstimatedMeasures;
use crate::stages::time::Tick;
use crate::stages::tracking::Tracking;
use crate::types::{
    CommandRefusal, FaultFlags, Mode, ReadErrors, Telecommand, WriteErrors, PRECHECK_BUDGET_RANGE_S,
};

/// [s] ceiling of the boot and mode clocks (keeps them finite).
pub const MAX_MODE_TIME_S: f32 = 1.0e9;
/// [s] time constant of the tension average the tether-break timer watches (a broken
/// tether reads zero plus sensor noise, which the raw samples cross too often).
pub const BREAK_AVERAGE_S: f32 = 2.0;
/// [-] consecutive ticks a device fault flag must show before it counts (against a
/// single corrupted status word).
pub const FAULT_DEBOUNCE_TICKS: u32 = 2;
/// [-] Safe entries the latch can remember (`Config::safe_latch_entries` is at most this).
pub const SAFE_LATCH_MEMORY: usize = crate::config::MAX_SAFE_LATCH_ENTRIES as usize;
/// [s] how often Taut asks for the pre-check again: the estimate and the pendulum change,
/// and a later verdict may find the tether can be held through a detumble
pub const TAUT_RECHECK_S: f32 = 30.0;

/// The supervisor's parameters: timeouts, limits and mode-transition thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorParams {
    /// [s] tick period (the timers count ticks)
    tick_s: f32,
    /// [-] the offset stage is in use
    offset_enabled: bool,
    /// [s] grace after boot before a device that never answered counts as stale
    startup_grace_s: f32,
    /// [s] clock read errors for longer than this are a fault
    clock_timeout_s: f32,
    /// [s] tug attitude older than this is a fault
    tug_timeout_s: f32,
    /// [s] no pose sample accepted for this long is a fault
    pose_timeout_s: f32,
    /// [s] tension older than this is a fault
    tension_timeout_s: f32,
    /// [s] tether direction older than this is a fault
    direction_timeout_s: f32,
    /// [s] winch reading older than this is a fault
    winch_timeout_s: f32,
    /// [s] offset readback older than this is a fault
    offset_timeout_s: f32,
    /// [N] tether working-load limit
    tension_working_limit_n: f32,
    /// [N] minimum tension the mission accepts
    tension_min_n: f32,
    /// [N] averaged tension below this counts toward a tether break
    break_tension_n: f32,
    /// [s] overload held this long is a fault
    overload_timeout_s: f32,
    /// [s] slack held this long is a fault
    slack_timeout_s: f32,
    /// [s] break condition held this long is a fault
    break_timeout_s: f32,
    /// [s] faults clear for this long before Safe → Standby
    safe_clear_s: f32,
    /// [s] Check waiting this long for convergence is reported (it waits on)
    check_max_s: f32,
    /// [rad/s] Detumble → Stable: perpendicular rate below this
    stable_enter_omega_perp_rad_s: f32,
    /// [rad] Detumble → Stable: anchor angle below this
    stable_enter_anchor_angle_rad: f32,
    /// [s] Detumble → Stable: both held this long
    stable_hold_s: f32,
    /// [rad/s] Stable → Detumble: perpendicular rate above this
    stable_exit_omega_perp_rad_s: f32,
    /// [rad] Stable → Detumble: anchor angle above this
    stable_exit_anchor_angle_rad: f32,
    /// [s] Stable → Detumble: exit condition held this long
    stable_exit_hold_s: f32,
    /// [-] per-tick weight of the tension average, `min(tick / BREAK_AVERAGE_S, 1)`
    tension_avg_weight: f32,
    /// [s] a stalled clock for longer than this is a fault
    clock_frozen_timeout_s: f32,
    /// [s] pose samples arriving with none accepted for this long is a fault
    pose_rejected_timeout_s: f32,
    /// [s] a winch or offset tracking error held this long is a fault
    tracking_timeout_s: f32,
    /// [-] Safe entries within the window that latch Safe (0: never)
    safe_latch_entries: u32,
    /// [-] the latch window in ticks
    safe_latch_window_ticks: u32,
}

impl SupervisorParams {
    pub(crate) fn of(c: &Config) -> SupervisorParams {
        SupervisorParams {
            tick_s: c.tick_s,
            offset_enabled: c.offset_enabled,
            startup_grace_s: c.startup_grace_s,
            clock_timeout_s: c.clock_timeout_s,
            tug_timeout_s: c.tug_timeout_s,
            pose_timeout_s: c.pose_timeout_s,
            tension_timeout_s: c.tension_timeout_s,
            direction_timeout_s: c.direction_timeout_s,
            winch_timeout_s: c.winch_timeout_s,
            offset_timeout_s: c.offset_timeout_s,
            tension_working_limit_n: c.tension_working_limit_n,
            tension_min_n: c.tension_min_n,
            break_tension_n: c.break_tension_n,
            overload_timeout_s: c.overload_timeout_s,
            slack_timeout_s: c.slack_timeout_s,
            break_timeout_s: c.break_timeout_s,
            safe_clear_s: c.safe_clear_s,
            check_max_s: c.check_max_s,
            stable_enter_omega_perp_rad_s: c.stable_enter_omega_perp_rad_s,
            stable_enter_anchor_angle_rad: c.stable_enter_anchor_angle_rad,
            stable_hold_s: c.stable_hold_s,
            stable_exit_omega_perp_rad_s: c.stable_exit_omega_perp_rad_s,
            stable_exit_anchor_angle_rad: c.stable_exit_anchor_angle_rad,
            stable_exit_hold_s: c.stable_exit_hold_s,
            tension_avg_weight: (c.tick_s / BREAK_AVERAGE_S).min(1.0),
            clock_frozen_timeout_s: c.clock_frozen_timeout_s,
            pose_rejected_timeout_s: c.pose_rejected_timeout_s,
            tracking_timeout_s: c.actuator_tracking_timeout_s,
            safe_latch_entries: c.safe_latch_entries,
            // the window in whole ticks (saturating: a window longer than 13 years at 10 Hz
            // is forever)
            safe_latch_window_ticks: (c.safe_latch_window_s / c.tick_s) as u32,
        }
    }

    /// [-] the offset stage is in use (false: reel-only policy).
    pub fn offset_enabled(&self) -> bool {
        self.offset_enabled
    }

    /// [s] tension below the slack threshold this long is a fault.
    pub fn slack_timeout_s(&self) -> f32 {
        self.slack_timeout_s
    }

    /// [rad/s] Detumble → Stable: perpendicular rate below this.
    pub fn stable_enter_omega_perp_rad_s(&self) -> f32 {
        self.stable_enter_omega_perp_rad_s
    }

    /// [rad] Detumble → Stable: anchor angle below this.
    pub fn stable_enter_anchor_angle_rad(&self) -> f32 {
        self.stable_enter_anchor_angle_rad
    }

    /// [s] Detumble → Stable: both conditions held this long.
    pub fn stable_hold_s(&self) -> f32 {
        self.stable_hold_s
    }

    /// [N] tether working-load limit.
    pub fn tension_working_limit_n(&self) -> f32 {
        self.tension_working_limit_n
    }

    /// [N] minimum tension the mission accepts.
    pub fn tension_min_n(&self) -> f32 {
        self.tension_min_n
    }
}

/// Sensor and actuator health seen by the controller this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Health {
    /// [-] the clock went backwards this tick
    pub clock_backwards: bool,
    /// [-] the clock jumped forward this tick
    pub clock_jump: bool,
    /// [-] the clock advanced less than half a tick since the last tick
    pub clock_stalled: bool,
    /// [-] device reads that failed this tick, and how
    pub read_errors: ReadErrors,
    /// [-] command writes of the previous tick that failed, and how
    pub write_errors: WriteErrors,
    /// [s] age of the last good tug sample (None: never had one)
    pub tug_age_s: Option<f32>,
    /// [s] age of the last pose sample delivered (believable or not)
    pub pose_age_s: Option<f32>,
    /// [-] a pose sample was delivered this tick
    pub pose_delivered: bool,
    /// [s] age of the last good tension sample
    pub tension_age_s: Option<f32>,
    /// [s] age of the last usable tether direction (sensor or pose-derived)
    pub direction_age_s: Option<f32>,
    /// [s] age of the last good winch reading
    pub winch_age_s: Option<f32>,
    /// [s] age of the last good offset reading
    pub offset_age_s: Option<f32>,
    /// [N] latest good tension (None when the sensor is unusable)
    pub tension_n: Option<f32>,
    /// [-] the load cell has repeated one value for `tension_stuck_samples` samples
    pub tension_stuck: bool,
    /// [-] the winch reports a fault
    pub winch_fault: bool,
    /// [-] the offset stage reports a stuck axis
    pub offset_fault: bool,
    /// [-] the offset stage reports it has lost its home
    pub offset_not_homed: bool,
    /// [-] the winch rate departs from its model beyond the threshold this tick
    pub winch_off_track: bool,
    /// [-] the offset position departs from its model beyond the threshold this tick
    pub offset_off_track: bool,
    /// [-] the pose sensor sees the span from the tug's exit to the debris anchor shorter
    /// than the deployed length (beyond its noise): a tether that reads no tension is
    /// slack, not broken
    pub slack_seen_by_pose: bool,
}

impl Health {
    /// The health the time base, the sensor gate and the tracking monitor report.
    #[inline]
    pub fn of(
        tick: &Tick,
        sensed: &Sensed,
        tracking: &Tracking,
        slack_seen_by_pose: bool,
    ) -> Health {
        let a = &sensed.ages;
        Health {
            clock_backwards: tick.clock_backwards,
            clock_jump: tick.clock_jump,
            clock_stalled: tick.clock_stalled,
            read_errors: sensed.read_errors,
            write_errors: sensed.write_errors,
            tug_age_s: a.tug_s,
            pose_age_s: a.pose_s,
            pose_delivered: sensed.pose_delivered,
            tension_age_s: a.tension_s,
            direction_age_s: a.direction_s,
            winch_age_s: a.winch_s,
            offset_age_s: a.offset_s,
            tension_n: sensed.tension_n,
            tension_stuck: sensed.tension_stuck,
            winch_fault: sensed.winch.is_some_and(|w| w.fault),
            offset_fault: sensed.offset.fault,
            offset_not_homed: sensed.offset.not_homed,
            winch_off_track: tracking.winch_off,
            offset_off_track: tracking.offset_off,
            slack_seen_by_pose,
        }
    }
}

/// What the estimator says about the debris this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EstimateStatus {
    /// [-] the estimator has a state
    pub initialised: bool,
    /// [-] the estimator has converged
    pub converged: bool,
    /// [-] the estimator started over this tick (re-initialised or lost its integrity)
    pub restarted: bool,
    /// [-] the estimator used a pose sample this tick
    pub pose_used: bool,
    /// [s] time since the estimator last used a pose sample (None: never)
    pub pose_accept_age_s: Option<f32>,
    /// [rad/s] estimated perpendicular rate relative to `O`
    pub omega_perp_rad_s: f32,
    /// [rad] estimated anchor angle
    pub anchor_angle_rad: f32,
}

impl EstimateStatus {
    /// The supervisor's view of the estimate: usable only together with a tether direction.
    #[inline]
    pub fn of(estimate: &Estimate, measured: &EstimatedMeasures) -> EstimateStatus {
        let has_e = measured.e_b2.is_some();
        EstimateStatus {
            initialised: estimate.initialised && has_e,
            converged: estimate.converged && has_e,
            restarted: estimate.restarted,
            pose_used: estimate.pose_used,
            pose_accept_age_s: estimate.pose_age_s,
            omega_perp_rad_s: measured.omega_perp_rad_s,
            anchor_angle_rad: measured.anchor_angle_rad,
        }
    }
}

/// The supervisor's fault timers and debounce counters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Timers {
    clock_err_s: f32,
    clock_stall_s: f32,
    clock_back_hold_s: f32,
    clock_jump_hold_s: f32,
    overload_s: f32,
    slack_s: f32,
    break_s: f32,
    winch_track_s: f32,
    offset_track_s: f32,
    write_err_ticks: u32,
    /// [s] time since the estimator last used a pose sample while the stream delivers
    pose_refused_s: f32,
    /// [-] a sample was delivered and not used since the estimator last used one
    pose_refusal_seen: bool,
    winch_fault_ticks: u32,
    offset_fault_ticks: u32,
    not_homed_ticks: u32,
}

/// The supervisor state machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    params: SupervisorParams,
    mode: Mode,
    mode_time_s: f32,
    boot_s: f32,
    /// [-] ticks since boot (the Safe latch's clock)
    ticks: u32,
    timers: Timers,
    /// [N] tension averaged over ~2 s: a broken tether reads zero plus sensor noise, which
    /// the raw samples cross too often for a clean timer
    tension_avg_n: Option<f32>,
    /// [-] an offset-stage fault (stuck axis, lost home) has been acknowledged: the
    /// controller works on with the axes that still move (degraded), until the stage
    /// reports healthy again
    offset_ack: bool,
    /// [s] time in Safe with offset-stage faults as the only faults
    offset_only_s: f32,
    enter_s: f32,
    exit_s: f32,
    clear_s: f32,
    faults: FaultFlags,
    precheck_due: bool,
    /// [-] ticks of the most recent Safe entries, a ring: the next entry goes to
    /// `safe_next` (a ring, not a shifted array: a shift costs the firmware a `memmove`)
    safe_entries: [Option<u32>; SAFE_LATCH_MEMORY],
    /// [-] where the next Safe entry goes in `safe_entries`
    safe_next: usize,
    /// [-] Safe is latched (until reset)
    latched: bool,
    /// [-] Check has waited `check_max_s` for convergence
    check_overdue: bool,
    /// [-] the pre-check made for this detumble found the tether cannot be held taut
    tether_refused: bool,
    /// [s] time in Taut since the pre-check was last asked for
    recheck_s: f32,
    /// [-] the operator holds the supervisor in Standby (`HoldStandby`, until
    /// `ArmDetumble`)
    held: bool,
    /// [-] the operator's `EndOfBurn`: the tow is over (until the latch is cleared)
    burn_ended: bool,
}

impl Supervisor {
    /// A supervisor in Standby.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &SupervisorParams) -> Supervisor {
        Supervisor {
            params: *params,
            mode: Mode::Standby,
            mode_time_s: 0.0,
            boot_s: 0.0,
            ticks: 0,
            timers: Timers::default(),
            tension_avg_n: None,
            offset_ack: false,
            offset_only_s: 0.0,
            enter_s: 0.0,
            exit_s: 0.0,
            clear_s: 0.0,
            faults: FaultFlags::default(),
            precheck_due: false,
            safe_entries: [None; SAFE_LATCH_MEMORY],
            safe_next: 0,
            latched: false,
            check_overdue: false,
            tether_refused: false,
            recheck_s: 0.0,
            held: false,
            burn_ended: false,
        }
    }

    /// Back to Standby with all timers cleared (the only way out of a latched Safe).
    pub fn reset(&mut self) {
        *self = Supervisor::new(&self.params);
    }

    /// [-] current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// [s] time in the current mode.
    pub fn mode_time_s(&self) -> f32 {
        self.mode_time_s
    }

    /// [-] an offset-stage fault was acknowledged: work on with the axes that still move.
    pub fn offset_degraded(&self) -> bool {
        self.offset_ack
    }

    /// [-] active faults.
    pub fn faults(&self) -> FaultFlags {
        self.faults
    }

    /// [-] true on the tick Check hands over to Detumble: run the pre-check now.
    pub fn precheck_due(&self) -> bool {
        self.precheck_due
    }

    /// [-] Check has waited `check_max_s` for the estimator to converge (and waits on).
    pub fn check_overdue(&self) -> bool {
        self.check_overdue
    }

    #[inline(never)]
    fn stale(&self, age: Option<f32>, timeout_s: f32) -> bool {
        match age {
            Some(a) => a.is_nan() || a > timeout_s,
            None => self.boot_s > self.params.startup_grace_s,
        }
    }

    #[inline(never)]
    fn fresh(age: Option<f32>, timeout_s: f32) -> bool {
        matches!(age, Some(a) if a <= timeout_s)
    }

    /// Advance the clock timers; returns (clock_backwards, clock_read, clock_frozen,
    /// clock_jump).
    fn clock_faults(&mut self, h: &Health) -> (bool, bool, bool, bool) {
        let (c, t) = (&self.params, &mut self.timers);
        let dt = c.tick_s;
        t.clock_err_s = timer(t.clock_err_s, h.read_errors.clock.is_some(), dt);
        t.clock_stall_s = timer(t.clock_stall_s, h.clock_stalled, dt);
        // a one-tick event is held, so that Safe lasts `safe_clear_s` beyond it
        let hold = |held: f32, event: bool| {
            if event {
                c.safe_clear_s.max(dt)
            } else {
                (held - dt).max(0.0)
            }
        };
        t.clock_back_hold_s = hold(t.clock_back_hold_s, h.clock_backwards);
        t.clock_jump_hold_s = hold(t.clock_jump_hold_s, h.clock_jump);
        (
            t.clock_back_hold_s > 0.0,
            t.clock_err_s > c.clock_timeout_s,
            t.clock_stall_s > c.clock_frozen_timeout_s,
            t.clock_jump_hold_s > 0.0,
        )
    }

    /// Advance the tension timers; returns (overload, slack, break).
    fn tension_faults(&mut self, h: &Health) -> (bool, bool, bool) {
        let c = &self.params;
        let dt = c.tick_s;
        let tension_ok = h.tension_n.filter(|t| t.is_finite());
        let t = &mut self.timers;
        t.overload_s = timer(
            t.overload_s,
            matches!(tension_ok, Some(x) if x > c.tension_working_limit_n),
            dt,
        );
        t.slack_s = timer(
            t.slack_s,
            matches!(tension_ok, Some(x) if x < c.tension_min_n),
            dt,
        );
        self.tension_avg_n = match (tension_ok, self.tension_avg_n) {
            (Some(x), Some(avg)) => Some(avg + (x - avg) * c.tension_avg_weight),
            (Some(x), None) => Some(x),
            (None, avg) => avg,
        };
        // no tension on a tether the pose sees slack is slack, however long it lasts: a
        // break is no tension with the span not seen short of the deployed length. After
        // the burn nothing pulls the bodies apart, so a line at its full span may carry
        // nothing: no tension proves no break there
        let low = matches!(self.tension_avg_n, Some(x) if x < c.break_tension_n);
        t.break_s = timer(
            t.break_s,
            tension_ok.is_some() && low && !h.slack_seen_by_pose && !self.burn_ended,
            dt,
        );
        (
            t.overload_s >= c.overload_timeout_s,
            t.slack_s >= c.slack_timeout_s,
            t.break_s >= c.break_timeout_s,
        )
    }

    /// Advance the pose-acceptance timer: it runs from the last sample the estimator used
    /// while the stream delivers (a dropout, or no tug attitude to apply a sample with,
    /// restarts it); returns `pose_rejected`.
    fn pose_rejected(&mut self, h: &Health, m: &EstimateStatus) -> bool {
        let c = &self.params;
        let t = &mut self.timers;
        let quiet = !Self::fresh(h.pose_age_s, c.pose_rejected_timeout_s);
        if m.pose_used || quiet || !Self::fresh(h.tug_age_s, c.tug_timeout_s) {
            t.pose_refused_s = 0.0;
            t.pose_refusal_seen = false;
        } else {
            t.pose_refused_s = timer(t.pose_refused_s, true, c.tick_s);
            t.pose_refusal_seen |= h.pose_delivered;
        }
        t.pose_refusal_seen && t.pose_refused_s >= c.pose_rejected_timeout_s
    }

    /// Advance the actuator timers and debounce counters; returns (winch_fault,
    /// offset_fault, offset_not_homed, winch_tracking, offset_tracking, write_error), the
    /// offset ones before acknowledgement.
    fn actuator_faults(&mut self, h: &Health) -> [bool; 6] {
        let c = &self.params;
        let dt = c.tick_s;
        let t = &mut self.timers;
        let count = |n: u32, on: bool| if on { n.saturating_add(1) } else { 0 };
        t.winch_fault_ticks = count(t.winch_fault_ticks, h.winch_fault);
        t.offset_fault_ticks = count(t.offset_fault_ticks, h.offset_fault);
        t.not_homed_ticks = count(t.not_homed_ticks, h.offset_not_homed);
        if !h.offset_fault && !h.offset_not_homed {
            // the stage reports healthy: full use again
            self.offset_ack = false;
        }
        let offset_write = c.offset_enabled && h.write_errors.offset.is_some();
        let write = h.write_errors.winch.is_some() || offset_write;
        t.winch_track_s = timer(t.winch_track_s, h.winch_off_track, dt);
        t.offset_track_s = timer(t.offset_track_s, h.offset_off_track, dt);
        t.write_err_ticks = count(t.write_err_ticks, write);
        [
            t.winch_fault_ticks >= FAULT_DEBOUNCE_TICKS,
            c.offset_enabled && t.offset_fault_ticks >= FAULT_DEBOUNCE_TICKS,
            c.offset_enabled && t.not_homed_ticks >= FAULT_DEBOUNCE_TICKS,
            t.winch_track_s >= c.tracking_timeout_s,
            c.offset_enabled && t.offset_track_s >= c.tracking_timeout_s,
            t.write_err_ticks >= FAULT_DEBOUNCE_TICKS,
        ]
    }

    fn evaluate_faults(&mut self, h: &Health, m: &EstimateStatus) -> FaultFlags {
        let (clock_backwards, clock_read, clock_frozen, clock_jump) = self.clock_faults(h);
        let (tension_overload, slack, tether_break) = self.tension_faults(h);
        let pose_rejected = self.pose_rejected(h, m);
        let [winch_fault, offset_fault, offset_not_homed, winch_tracking, offset_tracking, write_error] =
            self.actuator_faults(h);
        let c = &self.params;
        FaultFlags {
            clock_backwards,
            clock_read,
            tug_stale: self.stale(h.tug_age_s, c.tug_timeout_s),
            pose_stale: self.stale(m.pose_accept_age_s, c.pose_timeout_s),
            tension_stale: self.stale(h.tension_age_s, c.tension_timeout_s),
            tension_stuck: h.tension_stuck,
            direction_stale: self.stale(h.direction_age_s, c.direction_timeout_s),
            winch_stale: self.stale(h.winch_age_s, c.winch_timeout_s),
            offset_stale: c.offset_enabled && self.stale(h.offset_age_s, c.offset_timeout_s),
            tension_overload,
            slack,
            tether_break,
            winch_fault,
            offset_fault: offset_fault && !self.offset_ack,
            clock_frozen,
            clock_jump,
            pose_rejected,
            winch_tracking,
            offset_tracking,
            write_error,
            offset_not_homed: offset_not_homed && !self.offset_ack,
            safe_latched: self.latched,
        }
    }

    fn enter(&mut self, mode: Mode) {
        if mode != self.mode {
            if mode == Mode::Safe && latch_counts(&self.faults) {
                self.count_safe_entry();
            }
            self.mode = mode;
            self.mode_time_s = 0.0;
            self.enter_s = 0.0;
            self.exit_s = 0.0;
            self.clear_s = 0.0;
            self.check_overdue = false;
        }
    }

    /// Remember a Safe entry; the `safe_latch_entries`-th within the window latches Safe.
    fn count_safe_entry(&mut self) {
        let newest = self.safe_next % SAFE_LATCH_MEMORY;
        if let Some(slot) = self.safe_entries.get_mut(newest) {
            *slot = Some(self.ticks);
        }
        self.safe_next = (newest + 1) % SAFE_LATCH_MEMORY;
        let c = &self.params;
        let n = c.safe_latch_entries as usize;
        // the n-th most recent entry: n − 1 slots before the newest, round the ring
        let oldest = n
            .checked_sub(1)
            .filter(|&back| back < SAFE_LATCH_MEMORY)
            .map(|back| (newest + SAFE_LATCH_MEMORY - back) % SAFE_LATCH_MEMORY)
            .and_then(|i| self.safe_entries.get(i).copied().flatten());
        if let Some(t) = oldest {
            if self.ticks.saturating_sub(t) <= c.safe_latch_window_ticks {
                self.latched = true;
            }
        }
    }

    /// Advance one tick and return the mode to apply this tick.
    pub fn update(&mut self, h: &Health, m: &EstimateStatus) -> Mode {
        let dt = self.params.tick_s;
        self.boot_s = (self.boot_s + dt).min(MAX_MODE_TIME_S);
        self.ticks = self.ticks.saturating_add(1);
        self.mode_time_s = (self.mode_time_s + dt).min(MAX_MODE_TIME_S);
        self.precheck_due = false;
        self.faults = self.evaluate_faults(h, m);
        if self.faults.any() {
            self.safe(dt);
            return self.mode;
        }
        self.offset_only_s = 0.0;
        self.step_mode(h, m, dt);
        self.mode
    }

    /// Tell the supervisor the verdict of the pre-check made for the detumble under way
    /// (before [`Supervisor::update`]; the controller reads it off the pre-check stage):
    /// `true` when the tether cannot be held taut through it. Detumble then gives way to
    /// Taut, and Taut to Detumble once a later pre-check no longer says so.
    pub fn set_tether_refused(&mut self, refused: bool) {
        self.tether_refused = refused;
    }

    /// Validate and act on an operator's telecommand (before [`Supervisor::update`] of the
    /// same tick); the refusal, if it is not allowed now (then nothing changes). Accepted,
    /// `SetPrecheckBudget` changes nothing here: the controller hands the budget to the
    /// pre-check.
    pub fn command(&mut self, command: Telecommand) -> Option<CommandRefusal> {
        match command {
            Telecommand::ClearSafeLatch if !self.latched => Some(CommandRefusal::NotLatched),
            Telecommand::ClearSafeLatch => {
                // the entries that latched it are forgotten with it: the next one starts
                // a new count
                self.latched = false;
                self.safe_entries = [None; SAFE_LATCH_MEMORY];
                // an operator who clears the latch after the burn resumes the tow
                self.burn_ended = false;
                None
            }
            Telecommand::AbortToSafe if self.latched => Some(CommandRefusal::AlreadyLatched),
            Telecommand::AbortToSafe => {
                // Safe this tick (`safe_latched` is a fault), until the latch is cleared
                self.latched = true;
                None
            }
            Telecommand::HoldStandby if self.mode == Mode::Safe => Some(CommandRefusal::InSafe),
            Telecommand::HoldStandby if self.held => Some(CommandRefusal::AlreadyHeld),
            Telecommand::HoldStandby => {
                self.held = true;
                self.enter(Mode::Standby);
                None
            }
            Telecommand::ArmDetumble if !self.held => Some(CommandRefusal::NotHeld),
            Telecommand::ArmDetumble => {
                self.held = false;
                None
            }
            Telecommand::EndOfBurn if self.burn_ended => Some(CommandRefusal::AlreadyEnded),
            Telecommand::EndOfBurn => {
                // Safe this tick, latched as by `AbortToSafe`; the controller's take-up
                // keeps to the floor while `burn_ended`
                self.burn_ended = true;
                self.latched = true;
                None
            }
            Telecommand::SetPrecheckBudget { budget_s } => {
                let (lo, hi) = PRECHECK_BUDGET_RANGE_S;
                if !matches!(self.mode, Mode::Standby | Mode::Check) {
                    Some(CommandRefusal::NotBeforeDetumble)
                } else if !(budget_s >= lo && budget_s <= hi) {
                    Some(CommandRefusal::OutOfRange)
                } else {
                    None
                }
            }
        }
    }

    /// [-] the operator holds the supervisor in Standby.
    pub fn held(&self) -> bool {
        self.held
    }

    /// [-] the operator has ended the burn (`EndOfBurn`; until the latch is cleared).
    pub fn burn_ended(&self) -> bool {
        self.burn_ended
    }

    /// A fault is active: Safe. Offset-stage faults alone are held in Safe for
    /// `safe_clear_s`, then acknowledged: the laws go on with the axes that still move
    /// (see `offset_degraded`; a stage that lost its home moves no axis).
    fn safe(&mut self, dt: f32) {
        let offset_only = FaultFlags {
            offset_fault: self.faults.offset_fault,
            offset_not_homed: self.faults.offset_not_homed,
            ..FaultFlags::default()
        };
        let only_offset = self.faults == offset_only;
        self.offset_only_s = if only_offset {
            self.offset_only_s + dt
        } else {
            0.0
        };
        if only_offset && self.offset_only_s >= self.params.safe_clear_s {
            self.offset_ack = true;
            self.offset_only_s = 0.0;
        }
        self.enter(Mode::Safe);
        self.clear_s = 0.0;
        if self.latched {
            self.faults.safe_latched = true;
        }
    }

    /// No fault: the mode sequence.
    fn step_mode(&mut self, h: &Health, m: &EstimateStatus, dt: f32) {
        let c = self.params;
        // an estimate that is lost or started over ends the laws' work: back to Check
        let estimate_lost = !m.initialised || m.restarted;
        match self.mode {
            Mode::Safe => {
                self.clear_s += dt;
                if self.clear_s >= c.safe_clear_s {
                    self.enter(Mode::Standby);
                }
            }
            // the operator's hold: nothing goes on until `ArmDetumble`
            Mode::Standby if self.held => {}
            Mode::Standby => {
                let ready = Self::fresh(h.tug_age_s, c.tug_timeout_s)
                    && Self::fresh(h.tension_age_s, c.tension_timeout_s)
                    && Self::fresh(h.direction_age_s, c.direction_timeout_s)
                    && Self::fresh(h.winch_age_s, c.winch_timeout_s)
                    && (!c.offset_enabled || Self::fresh(h.offset_age_s, c.offset_timeout_s))
                    && m.initialised;
                if ready {
                    self.enter(Mode::Check);
                }
            }
            Mode::Check => {
                if !m.initialised {
                    self.enter(Mode::Standby);
                } else if m.converged {
                    self.precheck_due = true;
                    self.enter(Mode::Detumble);
                } else {
                    // the laws never act on an unconverged estimate: Check waits, and says
                    // so once it has waited long
                    self.check_overdue = self.mode_time_s >= c.check_max_s;
                }
            }
            Mode::Detumble | Mode::Taut if estimate_lost => self.enter(Mode::Check),
            Mode::Detumble if self.tether_refused => {
                self.recheck_s = 0.0;
                self.enter(Mode::Taut);
            }
            Mode::Taut => {
                // the pendulum and the estimate change: ask again, now and then
                self.recheck_s += dt;
                if !self.tether_refused {
                    self.enter(Mode::Detumble);
                } else if self.recheck_s >= TAUT_RECHECK_S {
                    self.recheck_s = 0.0;
                    self.precheck_due = true;
                }
            }
            Mode::Detumble => {
                let calm = m.converged
                    && m.omega_perp_rad_s < c.stable_enter_omega_perp_rad_s
                    && m.anchor_angle_rad < c.stable_enter_anchor_angle_rad;
                self.enter_s = if calm { self.enter_s + dt } else { 0.0 };
                if self.enter_s >= c.stable_hold_s {
                    self.enter(Mode::Stable);
                }
            }
            Mode::Stable if estimate_lost => self.enter(Mode::Check),
            Mode::Stable => {
                let rough = m.omega_perp_rad_s.is_nan()
                    || m.anchor_angle_rad.is_nan()
                    || m.omega_perp_rad_s > c.stable_exit_omega_perp_rad_s
                    || m.anchor_angle_rad > c.stable_exit_anchor_angle_rad;
                self.exit_s = if rough { self.exit_s + dt } else { 0.0 };
                if self.exit_s >= c.stable_exit_hold_s {
                    self.enter(Mode::Detumble);
                }
            }
        }
    }
}

/// [-] a Safe entry for `faults` counts toward the latch: some equipment or data fault is
/// among them. The tether's own state alone does not count: a fast tumble is brought in
/// through slack episodes (each a Safe entry) and the pendulum's snatch loads, and a thrust
/// cut slackens the tether several times while it re-tightens; that is the tether working,
/// not a device failing over and over.
fn latch_counts(faults: &FaultFlags) -> bool {
    let tether = FaultFlags {
        slack: faults.slack,
        tension_overload: faults.tension_overload,
        tether_break: faults.tether_break,
        ..FaultFlags::default()
    };
    *faults != tether
}

/// [s] a fault timer after one more tick: counting while `on`, else reset. It stays
/// finite without a ceiling: in `f32`, adding a tick stops changing the sum once its unit
/// in the last place exceeds two ticks (after 2²¹ s at 10 Hz, 24 days).
fn timer(t: f32, on: bool, dt: f32) -> f32 {
    if on {
        t + dt
    } else {
        0.0
    }
}
