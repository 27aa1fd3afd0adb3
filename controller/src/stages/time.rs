//! Stage 1 of the tick, the time base: the controller's clock, the tick count that sample
//! ages are measured in, and the step `dt` the estimator propagates over.
//!
//! The tick itself is the time the controller trusts: it is paced by its own timer, so
//! sample ages and every supervisor timer count ticks, and a clock that lies cannot make a
//! sample look fresh. The clock is read for the timestamps it shares with the sensors and
//! for the step `dt`:
//!
//! - a normal step (between half a tick and two ticks) is propagated as measured;
//! - a read error advances the clock by one tick on the controller's own count;
//! - a step of less than half a tick (a clock that stopped, or nearly) is reported as
//!   stalled: the supervisor raises `clock_frozen` when it lasts, and `dt` is one tick (the
//!   debris keeps moving);
//! - a forward jump of more than two ticks is re-synchronised on and reported
//!   (`clock_jump`): `dt` is one tick, never the jump;
//! - a backward step is re-synchronised on and reported (`clock_backwards`): the sensor
//!   gate forgets every sample timestamp (they mean nothing on the new clock).

use crate::config::Config;
use tst_hal::ErrorKind;

/// [s/µs] seconds per microsecond.
pub const S_PER_US: f32 = 1.0e-6;
/// [µs/s] microseconds per second.
pub const US_PER_S: f32 = 1.0e6;
/// [-] a clock step shorter than this share of a tick counts as a stalled clock.
pub const STALL_SHARE_OF_TICK: f32 = 0.5;
/// [-] a forward clock step longer than this many ticks is a jump, not a late tick.
pub const JUMP_TICKS: u64 = 2;

/// [s] `now − t` of a timestamp `t` on the controller clock (0 for a future one; at most
/// `u32::MAX` µs, 71.6 min, far beyond every timeout).
///
/// Through `u32`: the M4F converts a `u32` to `f32` in one instruction and a `u64` in a
/// software routine, and below 2³² the two conversions round alike.
#[inline]
pub fn age_s(now_us: u64, t_us: u64) -> f32 {
    micros_s(now_us.saturating_sub(t_us))
}

/// [s] a duration of `d_us` microseconds (at most `u32::MAX` µs).
#[inline]
fn micros_s(d_us: u64) -> f32 {
    u32::try_from(d_us).unwrap_or(u32::MAX) as f32 * S_PER_US
}

/// The time base's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeParams {
    /// [s] tick period
    tick_s: f32,
    /// [µs] tick period
    tick_us: u64,
    /// [µs] shortest clock step that is not a stall (`STALL_SHARE_OF_TICK` of a tick)
    stall_us: u64,
    /// [µs] longest clock step that is not a jump (`JUMP_TICKS` ticks)
    jump_us: u64,
}

impl TimeParams {
    pub(crate) fn of(config: &Config) -> TimeParams {
        let tick_us = (config.tick_s * US_PER_S) as u64;
        TimeParams {
            tick_s: config.tick_s,
            tick_us,
            stall_us: (config.tick_s * STALL_SHARE_OF_TICK * US_PER_S) as u64,
            jump_us: tick_us.saturating_mul(JUMP_TICKS),
        }
    }

    /// [s] tick period.
    pub fn tick_s(&self) -> f32 {
        self.tick_s
    }
}

/// The time of this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tick {
    /// [µs] controller clock (the clock reading, or the last one advanced by a tick when
    /// the read failed): the time base of the sample timestamps
    pub now_us: u64,
    /// [-] ticks since the first (saturating): the time base of sample ages and timers
    pub index: u32,
    /// [s] step since the last tick (0 on the first; one tick when the clock cannot be
    /// believed)
    pub dt_s: f32,
    /// [s] controller time since the first tick, on the clock
    pub t_s: f32,
    /// [-] the clock went backwards this tick (timestamps of the old clock are void)
    pub clock_backwards: bool,
    /// [-] the clock jumped forward by more than two ticks this tick (re-synchronised)
    pub clock_jump: bool,
    /// [-] the clock advanced less than half a tick since the last tick
    pub clock_stalled: bool,
}

/// The controller clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeBase {
    params: TimeParams,
    /// [µs] clock of the last tick (None before the first)
    now_us: Option<u64>,
    /// [µs] clock of the first tick
    first_us: u64,
    /// [-] ticks since the first
    index: u32,
}

impl TimeBase {
    /// A time base before its first tick.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &TimeParams) -> TimeBase {
        TimeBase {
            params: *params,
            now_us: None,
            first_us: 0,
            index: 0,
        }
    }

    /// Back to the state of [`TimeBase::new`].
    pub fn reset(&mut self) {
        *self = TimeBase::new(&self.params);
    }

    /// Advance to the clock reading `t_us` (`clock_error`: the read failed, `t_us` is stale).
    ///
    /// ```
    /// use tst_controller::{Config, Params, TimeBase};
    /// let p = Params::new(&Config::scenario_of_record())?;
    /// let mut time = TimeBase::new(p.time());
    /// assert_eq!(time.update(5_000_000, None).dt_s, 0.0);
    /// let t = time.update(5_100_000, None);
    /// assert!((t.dt_s - 0.1).abs() < 1e-6 && (t.t_s - 0.1).abs() < 1e-6);
    /// let frozen = time.update(5_100_000, None);
    /// assert!(frozen.clock_stalled && (frozen.dt_s - 0.1).abs() < 1e-6);
    /// let jump = time.update(9_000_000, None);
    /// assert!(jump.clock_jump && (jump.dt_s - 0.1).abs() < 1e-6 && jump.index == 3);
    /// assert!(time.update(1_000, None).clock_backwards);
    /// # Ok::<(), tst_hal::FieldError>(())
    /// ```
    pub fn update(&mut self, t_us: u64, clock_error: Option<ErrorKind>) -> Tick {
        let p = &self.params;
        let (mut backwards, mut jump, mut stalled) = (false, false, false);
        let (now, dt_s) = match self.now_us {
            None => {
                self.first_us = t_us;
                (t_us, 0.0)
            }
            Some(prev) if clock_error.is_some() => (prev.saturating_add(p.tick_us), p.tick_s),
            Some(prev) if t_us < prev => {
                backwards = true;
                (t_us, p.tick_s)
            }
            Some(prev) => {
                let step_us = t_us - prev;
                stalled = step_us < p.stall_us;
                jump = step_us > p.jump_us;
                let dt = if stalled || jump {
                    p.tick_s
                } else {
                    micros_s(step_us)
                };
                (t_us, dt)
            }
        };
        if self.now_us.is_some() {
            self.index = self.index.saturating_add(1);
        }
        self.now_us = Some(now);
        Tick {
            now_us: now,
            index: self.index,
            dt_s,
            t_s: now.saturating_sub(self.first_us) as f32 * S_PER_US,
            clock_backwards: backwards,
            clock_jump: jump,
            clock_stalled: stalled,
        }
    }
}
