//! Offset stage: two step/direction stepper axes (`u`, `v`) with a limit switch at each end
//! and an active-low enable per driver, moving the tether anchor in the capture plane.
//!
//! The stage is open loop: position is the count of steps issued since homing. Homing is a
//! typestate: [`OffsetStage<.., Unhomed>`] (de-energised; reads `not_homed`) →
//! [`OffsetStage::start_homing`] → [`OffsetStage<.., Homing>`] (serviced by `poll`) →
//! [`OffsetStage::finish`] → [`OffsetStage<.., Homed>`], or the unhomed stage with the error.
//!
//! # Servicing
//! Nothing here waits for a step: [`OffsetStage::poll`] issues at most one step per axis
//! (both pulses share one STEP high phase, the only blocking wait) and returns the time of
//! the next step it wants. The application calls it at that time, from a timer interrupt
//! or a fast loop, with a monotonic nanosecond clock; the control tick only commands
//! positions and reads them back. Step timing follows the trapezoidal ramp of
//! [`StepScheduler`] with the configured rate and acceleration limits; a late call only
//! delays a step.
//!
//! # Homing, per axis (both axes at once)
//! 1. A switch already tripped at the start is backed off first (step 3).
//! 2. Seek: toward the minimum switch at `homing_seek_rate_m_s` (with the ramp); at the trip
//!    the axis decelerates, overrunning the switch by less than `switch_overtravel_m`.
//! 3. Back-off: away from the switch at `homing_locate_rate_m_s` until it releases, then
//!    `homing_backoff_m` further.
//! 4. Locate: toward the switch at `homing_locate_rate_m_s`, slow enough to stop within one
//!    step; the trip point is `min_switch_position_m`.
//!
//! A limit switch seen during normal motion means the step count no longer matches the
//! mechanism: the axis stops, is de-energised, its `stuck` flag latches and only re-homing
//! clears it.

use core::fmt;
use core::marker::PhantomData;

use embedded_hal::{
    delay::DelayNs,
    digital::{InputPin, OutputPin},
};

use super::stepper::{Ramp, StepScheduler, StepTiming};
use super::{set_level, Rejected};
use crate::error::ErrorKind;
use crate::field::FieldError;
use crate::field::{finite, positive, require};
use crate::types::{OffsetFaults, OffsetLimits, OffsetReading};

/// Typestate: the stage has not been homed; it is de-energised and positions are unknown.
#[derive(Debug)]
pub struct Unhomed;
/// Typestate: the stage is homing; [`OffsetStage::poll`] runs the sequence.
#[derive(Debug)]
pub struct Homing;
/// Typestate: the stage has been homed; positions are step counts from the home switch.
#[derive(Debug)]
pub struct Homed;

/// Which stage axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// First axis (`M2` column 1, debris `y`).
    U,
    /// Second axis (`M2` column 2, debris `z`).
    V,
}

/// The homing step that failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HomingStep {
    /// The minimum switch did not trip within `max_homing_travel_m`.
    Seek,
    /// The minimum switch did not release within `homing_backoff_m + switch_overtravel_m`
    /// (stuck switch), or the maximum switch tripped while backing off.
    BackOff,
    /// The minimum switch did not trip again within twice `homing_backoff_m`.
    Locate,
    /// A pin failed during homing.
    Pins,
}

/// Errors of the offset stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<OutE, InE> {
    /// Step, direction or enable pin error (the axis was de-energised where possible).
    Output(OutE),
    /// Limit-switch pin error.
    Input(InE),
    /// A configuration field was refused.
    Config(FieldError),
    /// A position command beyond the travel limit (or not finite); not applied.
    OutOfRange,
    /// The stage has not been homed (or homing has not finished).
    NotHomed,
    /// Homing of this axis failed in this step.
    HomingFailed(Axis, HomingStep),
    /// The limit switch ahead of this axis tripped during motion; the axis stopped and was
    /// de-energised.
    LimitTripped(Axis),
}

impl<OutE: fmt::Debug, InE: fmt::Debug> fmt::Display for Error<OutE, InE> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Output(e) => write!(f, "offset stage output pin error: {e:?}"),
            Error::Input(e) => write!(f, "offset stage limit switch read error: {e:?}"),
            Error::Config(e) => write!(f, "offset stage configuration: {e}"),
            Error::OutOfRange => write!(f, "offset command outside the travel"),
            Error::NotHomed => write!(f, "offset stage not homed"),
            Error::HomingFailed(a, s) => write!(f, "homing of axis {a:?} failed at {s:?}"),
            Error::LimitTripped(a) => write!(f, "limit switch of axis {a:?} tripped"),
        }
    }
}

impl<OutE: fmt::Debug, InE: fmt::Debug> core::error::Error for Error<OutE, InE> {}

impl<OutE: fmt::Debug, InE: fmt::Debug> crate::error::Error for Error<OutE, InE> {
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Output(_) | Error::Input(_) => ErrorKind::Comm,
            Error::Config(_) | Error::OutOfRange => ErrorKind::OutOfRange,
            Error::NotHomed => ErrorKind::NotReady,
            Error::HomingFailed(..) | Error::LimitTripped(_) => ErrorKind::DeviceFault,
        }
    }
}

/// The five pins of one axis.
#[derive(Debug)]
pub struct AxisPins<O, I> {
    /// [-] step output: the driver steps on each rising edge
    pub step: O,
    /// [-] direction output
    pub dir: O,
    /// [-] enable output, active low (A4988 ENABLE, DRV8825 nENBL, TMC2209 ENN): high
    /// de-energises the motor
    pub enable: O,
    /// [-] switch at the minimum (negative) end of travel
    pub min_limit: I,
    /// [-] switch at the maximum (positive) end of travel
    pub max_limit: I,
}

/// Configuration of the stage (both axes are built alike), checked by [`OffsetStage::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetStageConfig {
    /// [m] anchor travel per step
    pub m_per_step: f32,
    /// [m] soft travel limit per axis: commands must satisfy `|u|, |v| <= travel_m`
    pub travel_m: f32,
    /// [m/s] rate limit per axis
    pub max_rate_m_s: f32,
    /// [m/s²] acceleration limit per axis (the trapezoidal ramp)
    pub max_accel_m_s2: f32,
    /// [m] axis position at which the minimum switch trips; must lie below `-travel_m` by
    /// more than the stopping distance at `max_rate_m_s` (the maximum switch likewise above
    /// `+travel_m`)
    pub min_switch_position_m: f32,
    /// [m] travel the mechanism allows past a switch's trip point before its hard stop
    pub switch_overtravel_m: f32,
    /// [m/s] homing seek rate toward the minimum switch
    pub homing_seek_rate_m_s: f32,
    /// [m/s] homing back-off and locate rate: slow enough to stop within one step
    pub homing_locate_rate_m_s: f32,
    /// [m] homing back-off past the point where the switch releases
    pub homing_backoff_m: f32,
    /// [m] seek travel after which homing gives up
    pub max_homing_travel_m: f32,
    /// [-] STEP/DIR timing of the driver IC ([`StepTiming::A4988`], ...)
    pub timing: StepTiming,
    /// [µs] wait after energising a driver before its first step
    pub enable_setup_us: u32,
    /// [-] direction pin high moves toward positive positions
    pub dir_high_positive: bool,
    /// [-] true: a tripped switch reads high (e.g. normally-closed to ground with a pull-up,
    /// which opens when tripped); false: a tripped switch reads low (normally-open to ground
    /// with a pull-up)
    pub limit_active_high: bool,
}

impl OffsetStageConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("m_per_step", self.m_per_step)?;
        positive("travel_m", self.travel_m)?;
        positive("max_rate_m_s", self.max_rate_m_s)?;
        positive("max_accel_m_s2", self.max_accel_m_s2)?;
        finite("min_switch_position_m", self.min_switch_position_m)?;
        positive("switch_overtravel_m", self.switch_overtravel_m)?;
        positive("homing_seek_rate_m_s", self.homing_seek_rate_m_s)?;
        positive("homing_locate_rate_m_s", self.homing_locate_rate_m_s)?;
        positive("homing_backoff_m", self.homing_backoff_m)?;
        positive("max_homing_travel_m", self.max_homing_travel_m)?;
        self.timing.validate()?;
        require(
            "enable_setup_us",
            self.enable_setup_us <= 100_000,
            "must be <= 100000",
        )?;
        // Positions are i32 steps: keep the whole range representable.
        require(
            "m_per_step",
            (libm::fabsf(self.min_switch_position_m) + self.max_homing_travel_m) / self.m_per_step
                < 1.0e9,
            "too small for the travel (step count overflows)",
        )?;
        require(
            "max_rate_m_s",
            self.max_rate_m_s / self.m_per_step <= self.timing.max_step_rate_hz(),
            "step rate above what the STEP pulse widths allow",
        )?;
        let stop_m = self.max_rate_m_s * self.max_rate_m_s / (2.0 * self.max_accel_m_s2);
        require(
            "min_switch_position_m",
            self.min_switch_position_m < -(self.travel_m + stop_m),
            "must lie below -travel_m by more than the stopping distance at max_rate_m_s",
        )?;
        require(
            "homing_seek_rate_m_s",
            self.homing_seek_rate_m_s <= self.max_rate_m_s,
            "must be <= max_rate_m_s",
        )?;
        let seek_stop_m =
            self.homing_seek_rate_m_s * self.homing_seek_rate_m_s / (2.0 * self.max_accel_m_s2);
        require(
            "homing_seek_rate_m_s",
            seek_stop_m + self.m_per_step <= self.switch_overtravel_m,
            "stopping distance after the trip exceeds switch_overtravel_m",
        )?;
        require(
            "homing_locate_rate_m_s",
            self.homing_locate_rate_m_s <= self.homing_seek_rate_m_s,
            "must be <= homing_seek_rate_m_s",
        )?;
        // A stop within one step from the locate rate: u² ≤ 2a, in steps.
        require(
            "homing_locate_rate_m_s",
            self.homing_locate_rate_m_s * self.homing_locate_rate_m_s
                <= 2.0 * self.max_accel_m_s2 * self.m_per_step,
            "too fast to stop within one step (must be <= sqrt(2 max_accel m_per_step))",
        )?;
        require(
            "homing_backoff_m",
            self.homing_backoff_m >= self.m_per_step,
            "must be at least one step",
        )
    }

    /// The limits this configuration reports through [`crate::OffsetActuator::limits`].
    pub fn limits(&self) -> OffsetLimits {
        OffsetLimits {
            travel_m: self.travel_m,
            max_rate_m_s: self.max_rate_m_s,
        }
    }

    /// [steps] nearest step count to `position_m` [m].
    fn steps(&self, position_m: f32) -> i32 {
        libm::roundf(position_m / self.m_per_step) as i32
    }

    fn ramp(&self, rate_m_s: f32) -> Ramp {
        Ramp {
            max_speed_steps_s: rate_m_s / self.m_per_step,
            accel_steps_s2: self.max_accel_m_s2 / self.m_per_step,
        }
    }
}

/// Where an axis is in its homing sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Not homing.
    Idle,
    /// Energise, then look at the switch.
    Start,
    /// Toward the minimum switch, at most to `limit`.
    Seek { limit: i32 },
    /// Decelerating past the trip point.
    SeekStop,
    /// Away from the switch: until it releases (at most to `limit`), then to `target`.
    BackOff { limit: i32, target: Option<i32> },
    /// Toward the switch at the locate rate, at most to `limit`.
    Locate { limit: i32 },
    /// Homed.
    Done,
    /// Gave up in this step.
    Failed(HomingStep),
}

/// What an axis wants from this poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// Nothing until commanded.
    Idle,
    /// Call again at this time [ns].
    At(u64),
    /// Step now, toward positive (true) or negative.
    Step(bool),
}

/// One axis: its pins and its state.
#[derive(Debug)]
struct AxisState<O, I> {
    pins: AxisPins<O, I>,
    id: Axis,
    sched: StepScheduler,
    /// [steps] commanded position
    target_steps: i32,
    /// [-] direction pin level last written (true: positive); `None` before the first write
    dir_positive: Option<bool>,
    /// [ns] earliest rising edge after the last DIR write
    dir_ready_ns: u64,
    /// [-] enable asserted (EN low)
    energised: bool,
    /// [ns] earliest rising edge after energising
    enable_ready_ns: u64,
    /// [-] a limit switch tripped during motion; the axis will not move until re-homed
    stuck: bool,
    phase: Phase,
}

impl<O: OutputPin, I: InputPin> AxisState<O, I> {
    fn new(pins: AxisPins<O, I>, id: Axis) -> Self {
        Self {
            pins,
            id,
            sched: StepScheduler::new(0),
            target_steps: 0,
            dir_positive: None,
            dir_ready_ns: 0,
            energised: false,
            enable_ready_ns: 0,
            stuck: false,
            phase: Phase::Idle,
        }
    }

    /// The safe state: STEP low, driver de-energised.
    fn safe(&mut self) -> Result<(), StageError<O, I>> {
        let step = self.pins.step.set_low().map_err(Error::Output);
        let off = self.de_energise();
        step.and(off)
    }

    fn de_energise(&mut self) -> Result<(), StageError<O, I>> {
        self.energised = false;
        self.sched.halt();
        self.pins.enable.set_high().map_err(Error::Output)
    }

    fn tripped(&mut self, max_end: bool, active_high: bool) -> Result<bool, StageError<O, I>> {
        let switch = if max_end {
            &mut self.pins.max_limit
        } else {
            &mut self.pins.min_limit
        };
        let high = switch.is_high().map_err(Error::Input)?;
        Ok(high == active_high)
    }

    /// Energise, plan toward `target` with `ramp`, write DIR when it must change (honouring
    /// the hold after the last rising edge and the set-up before the next), and say whether
    /// a step is due now. Never waits.
    fn prepare(
        &mut self,
        target: i32,
        ramp: &Ramp,
        config: &OffsetStageConfig,
        now_ns: u64,
    ) -> Result<Want, StageError<O, I>> {
        if !self.energised {
            self.pins.enable.set_low().map_err(Error::Output)?;
            self.energised = true;
            self.enable_ready_ns = now_ns + u64::from(config.enable_setup_us) * 1_000;
        }
        let Some(plan) = self.sched.plan(target, ramp) else {
            return Ok(Want::Idle);
        };
        if self.dir_positive != Some(plan.positive) {
            if let Some(last) = self.sched.last_step_ns() {
                let hold_until = last + u64::from(config.timing.dir_hold_ns);
                if now_ns < hold_until {
                    return Ok(Want::At(hold_until));
                }
            }
            self.dir_positive = None;
            let high = plan.positive == config.dir_high_positive;
            set_level(&mut self.pins.dir, high).map_err(Error::Output)?;
            self.dir_positive = Some(plan.positive);
            self.dir_ready_ns = now_ns + u64::from(config.timing.dir_setup_ns);
        }
        let due = plan.due_ns.max(self.dir_ready_ns).max(self.enable_ready_ns);
        if now_ns < due {
            return Ok(Want::At(due));
        }
        Ok(Want::Step(plan.positive))
    }

    /// One homing poll: what this axis wants, after advancing its phase.
    fn home(&mut self, config: &OffsetStageConfig, now_ns: u64) -> Result<Want, StageError<O, I>> {
        let seek = config.ramp(config.homing_seek_rate_m_s);
        let locate = config.ramp(config.homing_locate_rate_m_s);
        let backoff_steps = config.steps(config.homing_backoff_m).max(1);
        let overtravel_steps = config.steps(config.switch_overtravel_m).max(1);
        let high = config.limit_active_high;
        // A phase change can make a step due at once: look again, a bounded number of times.
        for _ in 0..4 {
            let pos = self.sched.position_steps();
            match self.phase {
                Phase::Idle | Phase::Done | Phase::Failed(_) => return Ok(Want::Idle),
                Phase::Start => {
                    if !self.energised {
                        self.pins.enable.set_low().map_err(Error::Output)?;
                        self.energised = true;
                        self.enable_ready_ns = now_ns + u64::from(config.enable_setup_us) * 1_000;
                    }
                    self.phase = if self.tripped(false, high)? {
                        Phase::BackOff {
                            limit: pos.saturating_add(backoff_steps + overtravel_steps),
                            target: None,
                        }
                    } else {
                        Phase::Seek {
                            limit: pos.saturating_sub(config.steps(config.max_homing_travel_m)),
                        }
                    };
                }
                Phase::Seek { limit } => match self.prepare(limit, &seek, config, now_ns)? {
                    Want::Step(positive) => {
                        if self.tripped(false, high)? {
                            self.phase = Phase::SeekStop;
                        } else {
                            return Ok(Want::Step(positive));
                        }
                    }
                    Want::Idle => {
                        self.phase = Phase::Failed(HomingStep::Seek);
                        return Err(Error::HomingFailed(self.id, HomingStep::Seek));
                    }
                    other => return Ok(other),
                },
                Phase::SeekStop => {
                    if self.sched.can_stop(&seek) {
                        self.phase = Phase::BackOff {
                            limit: pos.saturating_add(backoff_steps + 2 * overtravel_steps),
                            target: None,
                        };
                    } else {
                        // Keep decelerating in the seek direction: plan toward where we are.
                        return self.prepare(pos, &seek, config, now_ns);
                    }
                }
                Phase::BackOff { limit, target } => {
                    let goal = target.unwrap_or(limit);
                    match self.prepare(goal, &locate, config, now_ns)? {
                        Want::Step(positive) => {
                            if self.tripped(true, high)? {
                                self.phase = Phase::Failed(HomingStep::BackOff);
                                return Err(Error::HomingFailed(self.id, HomingStep::BackOff));
                            }
                            if target.is_none() && !self.tripped(false, high)? {
                                self.phase = Phase::BackOff {
                                    limit,
                                    target: Some(pos.saturating_add(backoff_steps)),
                                };
                            }
                            return Ok(Want::Step(positive));
                        }
                        Want::Idle if target.is_some() => {
                            self.phase = Phase::Locate {
                                limit: pos.saturating_sub(2 * backoff_steps + 1),
                            };
                        }
                        Want::Idle => {
                            self.phase = Phase::Failed(HomingStep::BackOff);
                            return Err(Error::HomingFailed(self.id, HomingStep::BackOff));
                        }
                        other => return Ok(other),
                    }
                }
                Phase::Locate { limit } => match self.prepare(limit, &locate, config, now_ns)? {
                    Want::Step(positive) => {
                        if self.tripped(false, high)? {
                            // The locate rate stops within one step: stop here.
                            let home = config.steps(config.min_switch_position_m);
                            self.sched.set_position_steps(home);
                            self.target_steps = home;
                            self.stuck = false;
                            self.phase = Phase::Done;
                            return Ok(Want::Idle);
                        }
                        return Ok(Want::Step(positive));
                    }
                    Want::Idle => {
                        self.phase = Phase::Failed(HomingStep::Locate);
                        return Err(Error::HomingFailed(self.id, HomingStep::Locate));
                    }
                    other => return Ok(other),
                },
            }
        }
        Ok(Want::At(now_ns))
    }

    /// One motion poll: what this axis wants; a trip of the switch ahead stops and
    /// de-energises the axis.
    fn track(&mut self, config: &OffsetStageConfig, now_ns: u64) -> Result<Want, StageError<O, I>> {
        if self.stuck {
            return Ok(Want::Idle);
        }
        let ramp = config.ramp(config.max_rate_m_s);
        match self.prepare(self.target_steps, &ramp, config, now_ns)? {
            Want::Step(positive) => {
                if self.tripped(positive, config.limit_active_high)? {
                    self.stuck = true;
                    // The error is the trip; a failing enable pin would only hide it.
                    let _ = self.de_energise();
                    return Err(Error::LimitTripped(self.id));
                }
                Ok(Want::Step(positive))
            }
            other => Ok(other),
        }
    }
}

/// Two-axis step/direction offset stage in homing state `S` ([`Unhomed`], [`Homing`] or
/// [`Homed`]).
///
/// Wired to `embedded-hal-mock` pins: built unhomed (STEP low, EN high), refusing commands
/// and reading `not_homed`; the first homing poll energises both drivers, finds the minimum
/// switches released and sets DIR toward them, then waits out the enable set-up time; the
/// second issues one step on each axis (both STEP pulses in one high phase); homing
/// stopped there hands the stage back unhomed and de-energised:
///
/// ```
/// use embedded_hal_mock::eh1::delay::NoopDelay;
/// use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as Tx};
/// use tst_hal::drivers::offset_stage::{AxisPins, Error, OffsetStage, OffsetStageConfig};
/// use tst_hal::drivers::stepper::StepTiming;
/// use tst_hal::OffsetActuator;
///
/// let config = OffsetStageConfig {
///     m_per_step: 1.0e-4,
///     travel_m: 0.01,
///     max_rate_m_s: 0.02,
///     max_accel_m_s2: 0.2,
///     min_switch_position_m: -0.015,
///     switch_overtravel_m: 0.003,
///     homing_seek_rate_m_s: 0.02,
///     homing_locate_rate_m_s: 0.005,
///     homing_backoff_m: 0.001,
///     max_homing_travel_m: 0.05,
///     timing: StepTiming::A4988,
///     enable_setup_us: 1_000,
///     dir_high_positive: true,
///     limit_active_high: true,
/// };
/// let (high, low) = (State::High, State::Low);
/// // the same script for both axes
/// let axis = || AxisPins {
///     step: Pin::new(&[Tx::set(low), Tx::set(high), Tx::set(low)]),
///     dir: Pin::new(&[Tx::set(low)]),                          // toward the minimum switch
///     enable: Pin::new(&[Tx::set(high), Tx::set(low), Tx::set(high)]), // off, on, off
///     min_limit: Pin::new(&[Tx::get(low), Tx::get(low)]),     // released (active high)
///     max_limit: Pin::new(&[]),
/// };
///
/// let mut stage = OffsetStage::new(axis(), axis(), NoopDelay::new(), config).map_err(|r| r.error)?;
/// assert!(stage.read()?.faults.not_homed);
/// assert!(matches!(stage.command_position(0.0, 0.0), Err(Error::NotHomed)));
///
/// let mut homing = stage.start_homing();
/// assert_eq!(homing.poll(0)?, Some(1_000_000)); // EN set-up: 1 ms before the first step
/// assert!(homing.poll(1_000_000)?.is_some()); // one step on each axis
///
/// let Err(failure) = homing.finish() else { panic!("homing cannot be over yet") };
/// assert!(matches!(failure.error, Error::NotHomed));
/// let (u, v, _delay) = failure.stage.destroy();
/// for mut pins in [u, v] {
///     pins.step.done();
///     pins.dir.done();
///     pins.enable.done();
///     pins.min_limit.done();
///     pins.max_limit.done();
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct OffsetStage<O, I, D, S> {
    u: AxisState<O, I>,
    v: AxisState<O, I>,
    delay: D,
    config: OffsetStageConfig,
    t_us: u64,
    _state: PhantomData<S>,
}

/// The error type of an [`OffsetStage`] over these pins.
pub type StageError<O, I> = Error<
    <O as embedded_hal::digital::ErrorType>::Error,
    <I as embedded_hal::digital::ErrorType>::Error,
>;

/// The peripherals of a stage: `(u axis, v axis, delay)`.
pub type StageParts<O, I, D> = (AxisPins<O, I>, AxisPins<O, I>, D);

/// A refused [`OffsetStage::new`]: the error and the peripherals.
pub type StageRejected<O, I, D> = Rejected<StageParts<O, I, D>, StageError<O, I>>;

/// Result of [`OffsetStage::finish`]: the homed stage, or the failure with the stage.
pub type HomingResult<O, I, D> = Result<OffsetStage<O, I, D, Homed>, HomingFailure<O, I, D>>;

/// A failed (or unfinished) homing: the error and the stage, handed back unhomed and
/// de-energised.
#[derive(Debug)]
pub struct HomingFailure<O, I, D>
where
    O: OutputPin,
    I: InputPin,
{
    /// [-] why homing failed ([`Error::NotHomed`] when it had not finished)
    pub error: StageError<O, I>,
    /// [-] the stage, unhomed, ready for another attempt or `destroy()`
    pub stage: OffsetStage<O, I, D, Unhomed>,
}

/// Combine two axes' wants into the next deadline [ns] (`None`: both idle).
fn earliest(a: Want, b: Want, now_ns: u64) -> Option<u64> {
    let at = |w: Want| match w {
        Want::Idle => None,
        Want::At(t) => Some(t),
        Want::Step(_) => Some(now_ns),
    };
    match (at(a), at(b)) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

impl<O, I, D, S> OffsetStage<O, I, D, S>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Give the pins and the delay back: `(u axis, v axis, delay)`. The pins stay as they
    /// are; call [`OffsetStage::de_energise`] first to leave the motors off.
    pub fn destroy(self) -> StageParts<O, I, D> {
        (self.u.pins, self.v.pins, self.delay)
    }

    /// De-energise both drivers (EN high). An axis left unpowered can be back-driven, so a
    /// homed stage marks both axes stuck: only re-homing moves them again. Both axes are
    /// served even when the first fails; the first error is returned.
    pub fn de_energise(&mut self) -> Result<(), StageError<O, I>> {
        let ru = self.u.de_energise();
        let rv = self.v.de_energise();
        self.u.stuck = true;
        self.v.stuck = true;
        ru.and(rv)
    }

    fn into_state<T>(self) -> OffsetStage<O, I, D, T> {
        OffsetStage {
            u: self.u,
            v: self.v,
            delay: self.delay,
            config: self.config,
            t_us: self.t_us,
            _state: PhantomData,
        }
    }

    /// Issue the wanted steps: both rising edges, one STEP high phase, both falling edges.
    fn pulse(&mut self, wu: Want, wv: Want, now_ns: u64) -> Result<(), StageError<O, I>> {
        let mut first: Result<(), StageError<O, I>> = Ok(());
        let mut raised = [None, None];
        for (slot, (axis, want)) in raised
            .iter_mut()
            .zip([(&mut self.u, wu), (&mut self.v, wv)])
        {
            if let Want::Step(positive) = want {
                match axis.pins.step.set_high() {
                    Ok(()) => *slot = Some(positive),
                    Err(e) => {
                        axis.stuck = true;
                        let _ = axis.de_energise();
                        first = first.and(Err(Error::Output(e)));
                    }
                }
            }
        }
        if raised.iter().all(Option::is_none) {
            return first;
        }
        self.delay.delay_ns(self.config.timing.step_high_ns);
        for (slot, axis) in raised.iter().zip([&mut self.u, &mut self.v]) {
            if let Some(positive) = *slot {
                // The driver stepped on the rising edge, whatever the falling edge does.
                axis.sched.stepped(positive, now_ns);
                if let Err(e) = axis.pins.step.set_low() {
                    axis.stuck = true;
                    let _ = axis.de_energise();
                    first = first.and(Err(Error::Output(e)));
                }
            }
        }
        first
    }

    fn reading(&self, not_homed: bool) -> OffsetReading {
        let m = self.config.m_per_step;
        let pos = |a: &AxisState<O, I>| {
            if not_homed {
                0.0
            } else {
                a.sched.position_steps() as f32 * m
            }
        };
        OffsetReading {
            t_us: self.t_us,
            u_m: pos(&self.u),
            v_m: pos(&self.v),
            faults: OffsetFaults {
                u_stuck: self.u.stuck,
                v_stuck: self.v.stuck,
                not_homed,
            },
        }
    }
}

impl<O, I, D> OffsetStage<O, I, D, Unhomed>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Build the stage, unhomed: checks `config`, then drives STEP low and EN high
    /// (de-energised) on both axes.
    ///
    /// On a bad field, or a pin that fails while being put in its safe state, the
    /// peripherals come back in [`Rejected`].
    pub fn new(
        u: AxisPins<O, I>,
        v: AxisPins<O, I>,
        delay: D,
        config: OffsetStageConfig,
    ) -> Result<Self, StageRejected<O, I, D>> {
        if let Err(error) = config.validate() {
            return Err(Rejected {
                error: Error::Config(error),
                parts: (u, v, delay),
            });
        }
        let mut stage = Self {
            u: AxisState::new(u, Axis::U),
            v: AxisState::new(v, Axis::V),
            delay,
            config,
            t_us: 0,
            _state: PhantomData,
        };
        let ru = stage.u.safe();
        let rv = stage.v.safe();
        match ru.and(rv) {
            Ok(()) => Ok(stage),
            Err(error) => Err(Rejected {
                error,
                parts: stage.destroy(),
            }),
        }
    }

    /// Begin homing both axes; [`OffsetStage::poll`] runs it. Touches no pin.
    pub fn start_homing(mut self) -> OffsetStage<O, I, D, Homing> {
        for axis in [&mut self.u, &mut self.v] {
            axis.phase = Phase::Start;
            axis.stuck = false;
            axis.sched.halt();
        }
        self.into_state()
    }
}

impl<O, I, D> OffsetStage<O, I, D, Homing>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Run the homing sequence: at most one step per axis, no wait beyond one STEP pulse.
    /// `now_ns` [ns] is a monotonic clock. Returns the time [ns] of the next call wanted, or
    /// `None` when both axes have finished (homed or failed; see [`OffsetStage::finish`]).
    ///
    /// An axis that fails is de-energised; the other carries on.
    pub fn poll(&mut self, now_ns: u64) -> Result<Option<u64>, StageError<O, I>> {
        self.t_us = now_ns / 1_000;
        let config = self.config;
        let mut first = Ok(());
        let mut wants = [Want::Idle, Want::Idle];
        for (want, axis) in wants.iter_mut().zip([&mut self.u, &mut self.v]) {
            match axis.home(&config, now_ns) {
                Ok(w) => *want = w,
                Err(e) => {
                    if !matches!(axis.phase, Phase::Failed(_)) {
                        axis.phase = Phase::Failed(HomingStep::Pins);
                    }
                    let _ = axis.de_energise();
                    first = first.and(Err(e));
                }
            }
        }
        let [wu, wv] = wants;
        let pulsed = self.pulse(wu, wv, now_ns);
        first.and(pulsed)?;
        Ok(earliest(wu, wv, now_ns))
    }

    /// End homing: the homed stage when both axes found home, else the unhomed stage
    /// (de-energised) with the first axis's failure, or [`Error::NotHomed`] if homing had
    /// not finished.
    // The failure hands the whole stage back (typestate) and there is no heap to box it.
    #[allow(clippy::result_large_err)]
    pub fn finish(mut self) -> HomingResult<O, I, D> {
        let (pu, pv) = (self.u.phase, self.v.phase);
        if pu == Phase::Done && pv == Phase::Done {
            self.u.phase = Phase::Idle;
            self.v.phase = Phase::Idle;
            return Ok(self.into_state());
        }
        let error = match (pu, pv) {
            (Phase::Failed(s), _) => Error::HomingFailed(Axis::U, s),
            (_, Phase::Failed(s)) => Error::HomingFailed(Axis::V, s),
            _ => Error::NotHomed,
        };
        let _ = self.u.de_energise();
        let _ = self.v.de_energise();
        self.u.phase = Phase::Idle;
        self.v.phase = Phase::Idle;
        Err(HomingFailure {
            error,
            stage: self.into_state(),
        })
    }
}

impl<O, I, D> OffsetStage<O, I, D, Homed>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Move each axis toward its target: at most one step per axis, no wait beyond one STEP
    /// pulse. `now_ns` [ns] is a monotonic clock (its µs stamp the reading). Returns the
    /// time [ns] at which the next step is due, or `None` when both axes rest on target.
    ///
    /// Both axes are served even when the first fails; the first error is returned.
    pub fn poll(&mut self, now_ns: u64) -> Result<Option<u64>, StageError<O, I>> {
        self.t_us = now_ns / 1_000;
        let config = self.config;
        let mut first = Ok(());
        let mut wants = [Want::Idle, Want::Idle];
        for (want, axis) in wants.iter_mut().zip([&mut self.u, &mut self.v]) {
            match axis.track(&config, now_ns) {
                Ok(w) => *want = w,
                Err(e) => {
                    if !axis.stuck {
                        axis.stuck = true;
                        let _ = axis.de_energise();
                    }
                    first = first.and(Err(e));
                }
            }
        }
        let [wu, wv] = wants;
        let pulsed = self.pulse(wu, wv, now_ns);
        first.and(pulsed)?;
        Ok(earliest(wu, wv, now_ns))
    }

    /// Forget the home: the stage is unhomed again, de-energised, and can be re-homed.
    pub fn into_unhomed(mut self) -> OffsetStage<O, I, D, Unhomed> {
        let _ = self.u.de_energise();
        let _ = self.v.de_energise();
        self.into_state()
    }

    /// [m] the commanded position `(u, v)` (after rounding to whole steps).
    pub fn target_m(&self) -> (f32, f32) {
        let m = self.config.m_per_step;
        (
            self.u.target_steps as f32 * m,
            self.v.target_steps as f32 * m,
        )
    }
}

impl<O, I, D, S> crate::error::ErrorType for OffsetStage<O, I, D, S>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    type Error = StageError<O, I>;
}

impl<O, I, D> crate::offset::OffsetActuator for OffsetStage<O, I, D, Homed>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Set the targets; the motion happens in [`OffsetStage::poll`].
    fn command_position(&mut self, u_m: f32, v_m: f32) -> Result<(), Self::Error> {
        let travel = self.config.travel_m;
        let inside = |x: f32| x.is_finite() && libm::fabsf(x) <= travel;
        if !(inside(u_m) && inside(v_m)) {
            return Err(Error::OutOfRange);
        }
        self.u.target_steps = self.config.steps(u_m);
        self.v.target_steps = self.config.steps(v_m);
        Ok(())
    }

    /// The step counts as of the last poll; no pin traffic.
    fn read(&mut self) -> Result<OffsetReading, Self::Error> {
        Ok(self.reading(false))
    }

    fn limits(&self) -> OffsetLimits {
        self.config.limits()
    }
}

/// The unhomed and the homing stage answer as actuators too, so a controller sees
/// `not_homed` instead of a missing device; they refuse every command.
macro_rules! not_homed_actuator {
    ($state:ty) => {
        impl<O, I, D> crate::offset::OffsetActuator for OffsetStage<O, I, D, $state>
        where
            O: OutputPin,
            I: InputPin,
            D: DelayNs,
        {
            fn command_position(&mut self, _u_m: f32, _v_m: f32) -> Result<(), Self::Error> {
                Err(Error::NotHomed)
            }

            fn read(&mut self) -> Result<OffsetReading, Self::Error> {
                Ok(self.reading(true))
            }

            fn limits(&self) -> OffsetLimits {
                self.config.limits()
            }
        }
    };
}
not_homed_actuator!(Unhomed);
not_homed_actuator!(Homing);
