//! Offset stage: two step/direction stepper axes (`u`, `v`) with a limit switch at each end,
//! moving the tether anchor in the capture plane.
//!
//! The stage is open loop: position is the count of steps issued since homing. Homing is a
//! typestate: an [`OffsetStage<.., Unhomed>`] can only be read (it reports `not_homed`) or
//! homed; [`OffsetStage::home`] drives each axis toward its minimum switch and returns an
//! [`OffsetStage<.., Homed>`], or the unhomed stage together with the error.
//!
//! [`OffsetStage::update`] issues, per axis, at most the rate limit's worth of steps for the
//! given `dt_s` toward the target, blocking for their pulses: call it often (e.g. 1 kHz) so a
//! call issues few steps and the step rate stays smooth. A limit switch seen during motion
//! means the step count no longer matches the mechanism: the axis stops, its `stuck` flag
//! latches and only re-homing clears it.

use core::marker::PhantomData;

use embedded_hal::{
    delay::DelayNs,
    digital::{InputPin, OutputPin},
};

use super::{check, check_finite, check_positive, ConfigError, Rejected};
use crate::{ErrorKind, OffsetFaults, OffsetLimits, OffsetReading};

/// Typestate: the stage has not been homed; positions are unknown.
#[derive(Debug)]
pub struct Unhomed;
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

/// Errors of the offset stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<OutE, InE> {
    /// Step or direction pin error.
    Output(OutE),
    /// Limit-switch pin error.
    Input(InE),
    /// A position command beyond the travel limit (or not finite), or a bad `dt_s`; not applied.
    OutOfRange,
    /// The stage has not been homed.
    NotHomed,
    /// The minimum switch of this axis did not trip within `max_homing_steps`.
    HomingFailed(Axis),
    /// The limit switch ahead of this axis tripped during motion; the axis stopped.
    LimitTripped(Axis),
}

impl<OutE, InE> crate::Error for Error<OutE, InE>
where
    OutE: core::fmt::Debug,
    InE: core::fmt::Debug,
{
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Output(_) | Error::Input(_) => ErrorKind::Comm,
            Error::OutOfRange => ErrorKind::OutOfRange,
            Error::NotHomed => ErrorKind::NotReady,
            Error::HomingFailed(_) | Error::LimitTripped(_) => ErrorKind::DeviceFault,
        }
    }
}

/// The four pins of one axis.
#[derive(Debug)]
pub struct AxisPins<O, I> {
    /// [-] step output: one step per high pulse
    pub step: O,
    /// [-] direction output
    pub dir: O,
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
    /// [m] axis position at which the minimum switch trips (outside the soft travel)
    pub min_switch_position_m: f32,
    /// [-] steps toward the minimum switch before homing gives up
    pub max_homing_steps: u32,
    /// [µs] step pulse high and low time, and direction set-up time
    pub step_pulse_us: u32,
    /// [-] cap on steps per axis in one `update`, bounding its blocking time
    pub max_steps_per_update: u32,
    /// [-] direction pin high moves toward positive positions
    pub dir_high_positive: bool,
    /// [-] a tripped limit switch reads high (false: reads low, e.g. normally-closed to ground)
    pub limit_active_high: bool,
}

impl OffsetStageConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("m_per_step", self.m_per_step)?;
        check_positive("travel_m", self.travel_m)?;
        check_positive("max_rate_m_s", self.max_rate_m_s)?;
        check_finite("min_switch_position_m", self.min_switch_position_m)?;
        check(
            "min_switch_position_m",
            self.min_switch_position_m < -self.travel_m,
            "must lie below -travel_m",
        )?;
        // Positions are i32 steps: keep the whole range representable.
        check(
            "m_per_step",
            libm::fabsf(self.min_switch_position_m) / self.m_per_step < 1.0e9,
            "too small for the travel (step count overflows)",
        )?;
        check("max_homing_steps", self.max_homing_steps > 0, "must be > 0")?;
        check("step_pulse_us", self.step_pulse_us > 0, "must be > 0")?;
        check(
            "max_steps_per_update",
            self.max_steps_per_update > 0,
            "must be > 0",
        )?;
        Ok(())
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
}

/// One axis: its pins and its open-loop state.
#[derive(Debug)]
struct AxisState<O, I> {
    pins: AxisPins<O, I>,
    /// [steps] position since homing
    position_steps: i32,
    /// [steps] commanded position
    target_steps: i32,
    /// [steps] fraction of a step's rate allowance carried to the next update
    carry_steps: f32,
    /// [-] direction last written (true: positive); `None` before the first write
    dir_positive: Option<bool>,
    /// [-] a limit switch tripped during motion; the axis will not move until re-homed
    stuck: bool,
}

impl<O, I> AxisState<O, I> {
    fn new(pins: AxisPins<O, I>) -> Self {
        Self {
            pins,
            position_steps: 0,
            target_steps: 0,
            carry_steps: 0.0,
            dir_positive: None,
            stuck: false,
        }
    }
}

/// Two-axis step/direction offset stage in homing state `S` ([`Unhomed`] or [`Homed`]).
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

/// Result of [`OffsetStage::home`]: the homed stage, or the failure with the stage.
pub type HomingResult<O, I, D> = Result<OffsetStage<O, I, D, Homed>, HomingFailure<O, I, D>>;

/// A failed homing: the error and the stage, handed back unhomed.
#[derive(Debug)]
pub struct HomingFailure<O, I, D>
where
    O: OutputPin,
    I: InputPin,
{
    /// [-] why homing failed
    pub error: StageError<O, I>,
    /// [-] the stage, still unhomed, ready for another attempt or `destroy()`
    pub stage: OffsetStage<O, I, D, Unhomed>,
}

impl<O, I, D, S> OffsetStage<O, I, D, S>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Give the pins and the delay back: `(u axis, v axis, delay)`.
    pub fn destroy(self) -> StageParts<O, I, D> {
        (self.u.pins, self.v.pins, self.delay)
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

    fn set_dir(
        axis: &mut AxisState<O, I>,
        delay: &mut D,
        config: &OffsetStageConfig,
        positive: bool,
    ) -> Result<(), StageError<O, I>> {
        if axis.dir_positive == Some(positive) {
            return Ok(());
        }
        axis.dir_positive = None;
        let high = positive == config.dir_high_positive;
        let written = if high {
            axis.pins.dir.set_high()
        } else {
            axis.pins.dir.set_low()
        };
        written.map_err(Error::Output)?;
        axis.dir_positive = Some(positive);
        // Step drivers need the direction settled before the next step edge.
        delay.delay_us(config.step_pulse_us);
        Ok(())
    }

    fn pulse(
        axis: &mut AxisState<O, I>,
        delay: &mut D,
        config: &OffsetStageConfig,
    ) -> Result<(), StageError<O, I>> {
        axis.pins.step.set_high().map_err(Error::Output)?;
        delay.delay_us(config.step_pulse_us);
        axis.pins.step.set_low().map_err(Error::Output)?;
        delay.delay_us(config.step_pulse_us);
        Ok(())
    }

    fn tripped(config: &OffsetStageConfig, switch: &mut I) -> Result<bool, StageError<O, I>> {
        let high = switch.is_high().map_err(Error::Input)?;
        Ok(high == config.limit_active_high)
    }

    fn home_axis(
        axis: &mut AxisState<O, I>,
        delay: &mut D,
        config: &OffsetStageConfig,
        id: Axis,
    ) -> Result<(), StageError<O, I>> {
        Self::set_dir(axis, delay, config, false)?;
        // Look before every step and once after the last one, which may reach the switch.
        for step in 0..=config.max_homing_steps {
            if Self::tripped(config, &mut axis.pins.min_limit)? {
                let home_steps = config.steps(config.min_switch_position_m);
                axis.position_steps = home_steps;
                axis.target_steps = home_steps;
                axis.carry_steps = 0.0;
                axis.stuck = false;
                return Ok(());
            }
            if step < config.max_homing_steps {
                Self::pulse(axis, delay, config)?;
            }
        }
        Err(Error::HomingFailed(id))
    }

    fn reading(&self, not_homed: bool) -> OffsetReading {
        let m = self.config.m_per_step;
        OffsetReading {
            t_us: self.t_us,
            u_m: if not_homed {
                0.0
            } else {
                self.u.position_steps as f32 * m
            },
            v_m: if not_homed {
                0.0
            } else {
                self.v.position_steps as f32 * m
            },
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
    /// Build the stage, unhomed. Checks `config`; touches no hardware.
    pub fn new(
        u: AxisPins<O, I>,
        v: AxisPins<O, I>,
        delay: D,
        config: OffsetStageConfig,
    ) -> Result<Self, Rejected<StageParts<O, I, D>>> {
        if let Err(error) = config.validate() {
            return Err(Rejected {
                error,
                parts: (u, v, delay),
            });
        }
        Ok(Self {
            u: AxisState::new(u),
            v: AxisState::new(v),
            delay,
            config,
            t_us: 0,
            _state: PhantomData,
        })
    }

    /// Home `u`, then `v`: step toward the minimum switch until it trips (at most
    /// `max_homing_steps`), then take the switch position as the axis position. The target
    /// stays there: the stage does not move until commanded.
    ///
    /// On failure the stage comes back unhomed, with the error.
    pub fn home(mut self) -> HomingResult<O, I, D> {
        let homed = Self::home_axis(&mut self.u, &mut self.delay, &self.config, Axis::U)
            .and_then(|()| Self::home_axis(&mut self.v, &mut self.delay, &self.config, Axis::V));
        match homed {
            Ok(()) => Ok(self.into_state()),
            Err(error) => Err(HomingFailure { error, stage: self }),
        }
    }
}

impl<O, I, D> OffsetStage<O, I, D, Homed>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    /// Move each axis toward its target by at most `max_rate_m_s · dt_s` (and at most
    /// `max_steps_per_update` steps). `dt_s` [s] is the time since the previous call,
    /// `t_us` [µs] the application's clock, which stamps the reading.
    ///
    /// Both axes are served even when the first fails; the first error is returned.
    pub fn update(&mut self, dt_s: f32, t_us: u64) -> Result<(), StageError<O, I>> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::OutOfRange);
        }
        let allowance = self.config.max_rate_m_s * dt_s / self.config.m_per_step;
        let ru = Self::move_axis(
            &mut self.u,
            &mut self.delay,
            &self.config,
            allowance,
            Axis::U,
        );
        let rv = Self::move_axis(
            &mut self.v,
            &mut self.delay,
            &self.config,
            allowance,
            Axis::V,
        );
        self.t_us = t_us;
        ru.and(rv)
    }

    /// Forget the home: the stage is unhomed again and can be re-homed (clears `stuck`).
    pub fn into_unhomed(self) -> OffsetStage<O, I, D, Unhomed> {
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

    fn move_axis(
        axis: &mut AxisState<O, I>,
        delay: &mut D,
        config: &OffsetStageConfig,
        allowance_steps: f32,
        id: Axis,
    ) -> Result<(), StageError<O, I>> {
        let remaining = i64::from(axis.target_steps) - i64::from(axis.position_steps);
        if axis.stuck || remaining == 0 {
            // No banking of rate allowance while idle: that would allow a burst later.
            axis.carry_steps = 0.0;
            return Ok(());
        }
        let budget = axis.carry_steps + allowance_steps;
        let whole = libm::floorf(budget);
        let allowed = (whole as u32).min(config.max_steps_per_update);
        axis.carry_steps = (budget - whole).clamp(0.0, 1.0);
        let n = remaining.unsigned_abs().min(u64::from(allowed));
        if n == 0 {
            return Ok(());
        }
        let positive = remaining > 0;
        Self::set_dir(axis, delay, config, positive)?;
        for _ in 0..n {
            let ahead = if positive {
                &mut axis.pins.max_limit
            } else {
                &mut axis.pins.min_limit
            };
            if Self::tripped(config, ahead)? {
                axis.stuck = true;
                axis.carry_steps = 0.0;
                return Err(Error::LimitTripped(id));
            }
            Self::pulse(axis, delay, config)?;
            axis.position_steps += if positive { 1 } else { -1 };
        }
        Ok(())
    }
}

impl<O, I, D, S> crate::ErrorType for OffsetStage<O, I, D, S>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
    type Error = StageError<O, I>;
}

impl<O, I, D> crate::OffsetActuator for OffsetStage<O, I, D, Homed>
where
    O: OutputPin,
    I: InputPin,
    D: DelayNs,
{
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

    fn read(&mut self) -> Result<OffsetReading, Self::Error> {
        Ok(self.reading(false))
    }

    fn limits(&self) -> OffsetLimits {
        self.config.limits()
    }
}

/// The unhomed stage answers as an actuator too, so a controller sees `not_homed` instead of
/// a missing device; it refuses every command.
impl<O, I, D> crate::OffsetActuator for OffsetStage<O, I, D, Unhomed>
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
