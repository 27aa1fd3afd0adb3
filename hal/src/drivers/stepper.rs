//! Step/direction timing of common driver ICs, and a non-blocking step scheduler with a
//! trapezoidal ramp.
//!
//! # The ramp
//! Speeds are *interval speeds*: `u = 1 / (time between two steps)` [steps/s], with the
//! motor at rest (`u = 0`) before the first step and after the last. Constant acceleration
//! `a` over one step changes `u²` by at most `2a`, so the scheduler keeps, between any two
//! consecutive intervals, `|u_next² − u²| ≤ 2a`, and `u ≤ u_max`. It plans greedily: each
//! interval is the shortest these bounds allow while the remaining `n` steps can still come
//! to rest (`u_next² ≤ 2a·n`). A move therefore ends with `u² ≤ 2a` and starts with
//! `u² ≤ 2a`; a reversal passes through rest.
//!
//! Intervals are whole nanoseconds, rounded so that both bounds hold for the rounded value,
//! with 1 ns plus 1 ppm of margin for the `f32` arithmetic. The stopping distance is
//! planned with 1/32 less than the allowed deceleration, so that the planned stop stays
//! inside the bounds after that rounding (a stop planned at exactly the limit would overrun
//! by a step, one rounding at a time). A step taken late (the scheduler is
//! polled after its deadline) is only slower: the next interval is planned from the speed
//! actually achieved, never from the planned one, so the rate limit and the acceleration
//! bound hold for the steps as issued.

use crate::field::require;
use crate::field::FieldError;

/// [ns] longest step pulse or direction set-up accepted: bounds the only blocking wait (the
/// STEP high phase) and keeps the non-blocking waits short.
pub const MAX_TIMING_NS: u32 = 100_000;

/// Minimum widths and set-up/hold times of a step/direction driver's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepTiming {
    /// [ns] STEP high time (the driver steps on the rising edge)
    pub step_high_ns: u32,
    /// [ns] STEP low time between two pulses
    pub step_low_ns: u32,
    /// [ns] DIR stable before the STEP rising edge
    pub dir_setup_ns: u32,
    /// [ns] DIR held after the STEP rising edge
    pub dir_hold_ns: u32,
}

impl StepTiming {
    /// Allegro A4988 minimums (datasheet, Figure 1 "Logic Interface Timing Diagram"):
    /// STEP high 1 µs, low 1 µs, set-up 200 ns, hold 200 ns.
    pub const A4988: StepTiming = StepTiming {
        step_high_ns: 1_000,
        step_low_ns: 1_000,
        dir_setup_ns: 200,
        dir_hold_ns: 200,
    };
    /// TI DRV8825 minimums (datasheet SLVSA73, "Timing Requirements"): tWH(STEP) 1.9 µs,
    /// tWL(STEP) 1.9 µs, tSU(STEP) 650 ns, tH(STEP) 650 ns.
    pub const DRV8825: StepTiming = StepTiming {
        step_high_ns: 1_900,
        step_low_ns: 1_900,
        dir_setup_ns: 650,
        dir_hold_ns: 650,
    };
    /// Trinamic TMC2209 minimums (datasheet, "STEP/DIR interface timing"): tSH, tSL
    /// about 100 ns with the internal clock, tDSU 20 ns, tDSH 20 ns.
    pub const TMC2209: StepTiming = StepTiming {
        step_high_ns: 100,
        step_low_ns: 100,
        dir_setup_ns: 20,
        dir_hold_ns: 20,
    };

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        let ok = |x: u32| (1..=MAX_TIMING_NS).contains(&x);
        require("step_high_ns", ok(self.step_high_ns), "must be 1..=100000")?;
        require("step_low_ns", ok(self.step_low_ns), "must be 1..=100000")?;
        require("dir_setup_ns", ok(self.dir_setup_ns), "must be 1..=100000")?;
        require("dir_hold_ns", ok(self.dir_hold_ns), "must be 1..=100000")
    }

    /// [steps/s] the fastest step rate the pulse widths allow.
    pub fn max_step_rate_hz(&self) -> f32 {
        1.0e9 / (self.step_high_ns as f32 + self.step_low_ns as f32)
    }
}

impl Default for StepTiming {
    /// Safe for all three presets with at least 50 % margin: STEP 3 µs high and low, DIR
    /// 1 µs before and after the rising edge.
    fn default() -> Self {
        StepTiming {
            step_high_ns: 3_000,
            step_low_ns: 3_000,
            dir_setup_ns: 1_000,
            dir_hold_ns: 1_000,
        }
    }
}

/// The speed and acceleration limits of one move, in steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// [steps/s] largest interval speed
    pub max_speed_steps_s: f32,
    /// [steps/s²] largest acceleration and deceleration
    pub accel_steps_s2: f32,
}

/// The next step the scheduler wants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannedStep {
    /// [-] the step goes toward positive positions
    pub positive: bool,
    /// [ns] earliest time for its rising edge
    pub due_ns: u64,
}

/// Position and speed bookkeeping of one axis, and the ramp planner. Pure logic: the axis
/// driver reads the plan, issues the step, and reports it with [`StepScheduler::stepped`].
///
/// A 200-step move at up to 1000 steps/s and 10 000 steps/s², each step issued when due:
///
/// ```
/// use tst_hal::drivers::stepper::{Ramp, StepScheduler, StepTiming};
///
/// let ramp = Ramp { max_speed_steps_s: 1000.0, accel_steps_s2: 10_000.0 };
/// assert!(ramp.max_speed_steps_s <= StepTiming::A4988.max_step_rate_hz());
/// let mut axis = StepScheduler::new(0);
/// let mut times_ns = Vec::new();
/// while let Some(step) = axis.plan(200, &ramp) {
///     assert!(step.positive);
///     axis.stepped(step.positive, step.due_ns);
///     times_ns.push(step.due_ns);
/// }
/// assert_eq!(axis.position_steps(), 200);
/// assert!(axis.can_stop(&ramp)); // at rest on the target
/// // interval speeds u = 1/Δt: never above the limit, u² changing by at most 2a per step
/// let u: Vec<f64> = times_ns.windows(2).map(|w| 1e9 / (w[1] - w[0]) as f64).collect();
/// assert!(u.iter().all(|&u| u <= 1000.0));
/// assert!(u.windows(2).all(|w| (w[1] * w[1] - w[0] * w[0]).abs() <= 2.0 * 10_000.0));
/// // a trapezoid: 0.1 s up, 0.1 s at full speed, 0.1 s down
/// let total_s = *times_ns.last().unwrap() as f64 * 1e-9;
/// assert!((0.28..0.32).contains(&total_s), "{total_s}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepScheduler {
    /// [steps] position
    position_steps: i32,
    /// [ns] time of the last step's rising edge
    last_step_ns: Option<u64>,
    /// [-] direction of the last step (true: positive)
    last_positive: bool,
    /// [(steps/s)²] square of the interval speed that led to the last step (0 at rest)
    speed_sq: f32,
}

impl Default for StepScheduler {
    fn default() -> Self {
        Self::new(0)
    }
}

impl StepScheduler {
    /// At rest at `position_steps`.
    pub const fn new(position_steps: i32) -> Self {
        Self {
            position_steps,
            last_step_ns: None,
            last_positive: true,
            speed_sq: 0.0,
        }
    }

    /// [steps] the position.
    pub const fn position_steps(&self) -> i32 {
        self.position_steps
    }

    /// Redefine the position (homing), keeping the timing of the last step.
    pub fn set_position_steps(&mut self, position_steps: i32) {
        self.position_steps = position_steps;
    }

    /// [ns] time of the last step, if any.
    pub const fn last_step_ns(&self) -> Option<u64> {
        self.last_step_ns
    }

    /// [-] direction of the last step (true: positive); true before any step.
    pub const fn last_positive(&self) -> bool {
        self.last_positive
    }

    /// Forget the speed: the motor is taken as at rest (after a stop that was not planned,
    /// e.g. at a tripped switch, or a de-energised axis). The time of the last step is kept:
    /// the next one still keeps its distance from it.
    pub fn halt(&mut self) {
        self.speed_sq = 0.0;
    }

    /// [-] the motor can stop at once without exceeding the deceleration (`u² ≤ 2a`).
    pub fn can_stop(&self, ramp: &Ramp) -> bool {
        self.speed_sq <= 2.0 * ramp.accel_steps_s2
    }

    /// The next step toward `target_steps`, or `None` when at rest on the target.
    ///
    /// When the target lies behind, or too close ahead to stop in time, the plan keeps
    /// stepping in the current direction at the largest deceleration (an overshoot) and
    /// reverses from rest.
    pub fn plan(&self, target_steps: i32, ramp: &Ramp) -> Option<PlannedStep> {
        let two_a = 2.0 * ramp.accel_steps_s2;
        let max_sq = ramp.max_speed_steps_s * ramp.max_speed_steps_s;
        let remaining = i64::from(target_steps) - i64::from(self.position_steps);
        let moving = self.speed_sq > two_a;
        // `speed² ± 2a` loses the precision of speed² (f32): keep that much inside.
        let guard = self.speed_sq * SPEED_SQ_GUARD;
        let (positive, interval_ns) = if moving {
            let d = self.last_positive;
            let ahead = if d { remaining } else { -remaining };
            let lo = self.speed_sq - two_a + guard;
            let slowest = max_interval_ns(lo);
            if ahead >= 1 {
                let hi = (self.speed_sq + two_a - guard)
                    .min(max_sq)
                    .min(STOP_PLAN * two_a * ahead as f32);
                let fastest = min_interval_ns(hi);
                // Too fast to stop in time: decelerate as hard as allowed and overshoot.
                (d, if fastest <= slowest { fastest } else { slowest })
            } else {
                (d, slowest)
            }
        } else {
            if remaining == 0 {
                return None;
            }
            let d = remaining > 0;
            // A reversal passes through rest.
            let base = if d == self.last_positive {
                self.speed_sq
            } else {
                0.0
            };
            let hi = (base + two_a - base * SPEED_SQ_GUARD)
                .min(max_sq)
                .min(STOP_PLAN * two_a * remaining.unsigned_abs() as f32);
            (d, min_interval_ns(hi))
        };
        let due_ns = match self.last_step_ns {
            Some(last) => last.saturating_add(interval_ns),
            None => 0,
        };
        Some(PlannedStep { positive, due_ns })
    }

    /// Record a step's rising edge at `at_ns` [ns] toward `positive`.
    pub fn stepped(&mut self, positive: bool, at_ns: u64) {
        self.speed_sq = match self.last_step_ns {
            Some(last) if at_ns > last => {
                let u = 1.0e9 / (at_ns - last) as f32;
                u * u
            }
            _ => 0.0,
        };
        self.last_step_ns = Some(at_ns);
        self.last_positive = positive;
        self.position_steps = if positive {
            self.position_steps.saturating_add(1)
        } else {
            self.position_steps.saturating_sub(1)
        };
    }
}

/// [-] relative precision kept in reserve on speed² (2^-18, about 4 ppm: a few f32 roundings).
const SPEED_SQ_GUARD: f32 = 1.0 / 262_144.0;

/// [-] fraction of the allowed deceleration the stopping distance is planned with.
const STOP_PLAN: f32 = 31.0 / 32.0;

/// [ns] margin inside a bound on an interval of `ns`: 1 ns plus 2^-20 (about 1 ppm), above
/// the few f32 roundings (6e-8 each) between the bound and the interval.
fn margin_ns(ns: f32) -> u64 {
    1 + (ns * (1.0 / 1_048_576.0)) as u64
}

/// [ns] the shortest whole interval whose speed² stays at or below `speed_sq`.
fn min_interval_ns(speed_sq: f32) -> u64 {
    if speed_sq <= 0.0 {
        return u64::MAX;
    }
    let exact = 1.0e9 / libm::sqrtf(speed_sq);
    libm::ceilf(exact) as u64 + margin_ns(exact)
}

/// [ns] the longest whole interval whose speed² stays at or above `speed_sq`.
fn max_interval_ns(speed_sq: f32) -> u64 {
    if speed_sq <= 0.0 {
        return u64::MAX;
    }
    let exact = 1.0e9 / libm::sqrtf(speed_sq);
    (libm::floorf(exact) as u64).saturating_sub(margin_ns(exact))
}
