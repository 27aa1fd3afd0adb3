//! Winch drive: a DC motor through a PWM + direction H-bridge ([`HBridge`]), an AS5047-class
//! absolute encoder on the drum ([`As5047`]) and a PI rate loop ([`RateLoop`]), composed by
//! [`WinchDrive`].
//!
//! The application calls [`WinchDrive::update`] once per control period; nothing happens
//! between calls, and an update never waits (one encoder sample is three SPI frames). The
//! motor is cut at the first update that cannot be trusted: an encoder error, a refused
//! period (late, early or not finite), or a sample too far from the last good one to count
//! the turns. Every cut's own error is reported ([`Error::CutFailed`]).
//!
//! Multi-turn counting: the encoder is absolute within one turn, so the driver unwraps the
//! angle difference the shortest way round. That is right only while the drum cannot have
//! turned half a turn since the last good sample; the driver bounds that motion by
//! `runaway_rate_m_s × (time since the last good sample)`, and when the bound reaches half a
//! turn it refuses to guess ([`Error::TurnsLost`]) until the length is re-referenced.

use core::fmt;

use embedded_hal::{delay::DelayNs, digital::OutputPin, pwm::SetDutyCycle, spi::SpiDevice};

use super::as5047::{self, As5047, COUNTS_PER_TURN};
use super::{set_level, Rejected};
use crate::error::ErrorKind;
use crate::field::FieldError;
use crate::field::{finite, non_negative, positive, require};
use crate::types::{WinchFaults, WinchLimits, WinchReading};

const HALF_TURN_COUNTS: i32 = COUNTS_PER_TURN / 2;
/// [-] accepted update periods, as a fraction of the configured one; outside, the loop's
/// gains and the stall counter no longer mean what was tuned.
const PERIOD_TOLERANCE_LOW: f32 = 0.5;
const PERIOD_TOLERANCE_HIGH: f32 = 2.0;

// ---------------------------------------------------------------------------------------
// Motor

/// Errors of the H-bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotorError<PwmE, PinE> {
    /// PWM peripheral error while setting the duty cycle.
    Pwm(PwmE),
    /// Direction pin error.
    Pin(PinE),
    /// The PWM full scale is zero: no duty can be expressed.
    ZeroFullScale,
}

impl<PwmE: fmt::Debug, PinE: fmt::Debug> fmt::Display for MotorError<PwmE, PinE> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MotorError::Pwm(e) => write!(f, "motor PWM error: {e:?}"),
            MotorError::Pin(e) => write!(f, "motor direction pin error: {e:?}"),
            MotorError::ZeroFullScale => write!(f, "PWM full scale is zero"),
        }
    }
}

impl<PwmE: fmt::Debug, PinE: fmt::Debug> core::error::Error for MotorError<PwmE, PinE> {}

impl<PwmE: fmt::Debug, PinE: fmt::Debug> crate::error::Error for MotorError<PwmE, PinE> {
    fn kind(&self) -> ErrorKind {
        match self {
            MotorError::Pwm(_) | MotorError::Pin(_) => ErrorKind::Comm,
            MotorError::ZeroFullScale => ErrorKind::OutOfRange,
        }
    }
}

/// A DC motor on a PWM (magnitude) + direction-pin H-bridge.
///
/// The direction pin changes only while the duty is zero: a reversal is written as duty 0,
/// then the pin, then the new duty, so the bridge never switches direction under load.
#[derive(Debug)]
pub struct HBridge<PWM, DIR> {
    pwm: PWM,
    dir: DIR,
    dir_high_pays_out: bool,
    /// [duty] PWM full scale, read once: some HALs query hardware for it
    max_duty: u16,
    /// [duty] duty last written
    duty: u16,
    /// [-] direction last written (true: paying out); `None` before the first write
    dir_pays_out: Option<bool>,
    /// [-] signed duty fraction last applied, positive paying out
    duty_fraction: f32,
}

/// The error type of an [`HBridge`] over these peripherals.
pub type HBridgeError<PWM, DIR> = MotorError<
    <PWM as embedded_hal::pwm::ErrorType>::Error,
    <DIR as embedded_hal::digital::ErrorType>::Error,
>;

/// A refused [`HBridge::new`]: the error and the peripherals.
pub type HBridgeRejected<PWM, DIR> = Rejected<(PWM, DIR), HBridgeError<PWM, DIR>>;

impl<PWM: SetDutyCycle, DIR: OutputPin> HBridge<PWM, DIR> {
    /// Build the motor and put it in its safe state (duty 0). `dir_high_pays_out` [-]: the
    /// direction pin high means paying out.
    pub fn new(
        mut pwm: PWM,
        dir: DIR,
        dir_high_pays_out: bool,
    ) -> Result<Self, HBridgeRejected<PWM, DIR>> {
        let max_duty = pwm.max_duty_cycle();
        let safe = if max_duty == 0 {
            Err(MotorError::ZeroFullScale)
        } else {
            pwm.set_duty_cycle(0).map_err(MotorError::Pwm)
        };
        match safe {
            Ok(()) => Ok(Self {
                pwm,
                dir,
                dir_high_pays_out,
                max_duty,
                duty: 0,
                dir_pays_out: None,
                duty_fraction: 0.0,
            }),
            Err(error) => Err(Rejected {
                error,
                parts: (pwm, dir),
            }),
        }
    }

    /// Give the PWM channel and the direction pin back.
    pub fn destroy(self) -> (PWM, DIR) {
        (self.pwm, self.dir)
    }

    /// [-] signed duty fraction last applied, positive paying out.
    pub fn duty_fraction(&self) -> f32 {
        self.duty_fraction
    }

    /// Apply the signed duty fraction `u` [-] (clamped to ±1), positive paying out.
    ///
    /// A reversal goes through duty 0 before the direction pin moves:
    ///
    /// ```
    /// use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as PinTx};
    /// use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as PwmTx};
    /// use tst_hal::drivers::winch::HBridge;
    ///
    /// let mut pwm = PwmMock::new(&[
    ///     PwmTx::max_duty_cycle(1000), // read once by `new`
    ///     PwmTx::set_duty_cycle(0),    // `new`: the safe state
    ///     PwmTx::set_duty_cycle(500),  // set(0.5), after DIR high
    ///     PwmTx::set_duty_cycle(0),    // set(-0.25): off before DIR changes...
    ///     PwmTx::set_duty_cycle(250),  // ...then the new duty
    ///     PwmTx::set_duty_cycle(0),    // cut()
    /// ]);
    /// let mut dir = PinMock::new(&[PinTx::set(State::High), PinTx::set(State::Low)]);
    ///
    /// let mut motor = HBridge::new(pwm.clone(), dir.clone(), true).unwrap();
    /// motor.set(0.5)?;
    /// assert_eq!(motor.duty_fraction(), 0.5);
    /// motor.set(-0.25)?;
    /// motor.cut()?;
    /// assert_eq!(motor.duty_fraction(), 0.0);
    /// pwm.done();
    /// dir.done();
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set(&mut self, u: f32) -> Result<(), HBridgeError<PWM, DIR>> {
        let u = if u.is_finite() {
            u.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let full = f32::from(self.max_duty);
        let duty = libm::roundf(libm::fabsf(u) * full).clamp(0.0, full) as u16;
        if duty > 0 {
            let pays_out = u > 0.0;
            if self.dir_pays_out != Some(pays_out) {
                // Reversal: to zero first, so the pin flips with the bridge off.
                self.write_duty(0)?;
                self.dir_pays_out = None;
                let high = pays_out == self.dir_high_pays_out;
                set_level(&mut self.dir, high).map_err(MotorError::Pin)?;
                self.dir_pays_out = Some(pays_out);
            }
        }
        self.write_duty(duty)?;
        self.duty_fraction = if duty == 0 { 0.0 } else { u };
        Ok(())
    }

    /// Cut the motor (duty 0); the direction pin stays where it is.
    pub fn cut(&mut self) -> Result<(), <PWM as embedded_hal::pwm::ErrorType>::Error> {
        self.pwm.set_duty_cycle(0)?;
        self.duty = 0;
        self.duty_fraction = 0.0;
        Ok(())
    }

    fn write_duty(&mut self, duty: u16) -> Result<(), HBridgeError<PWM, DIR>> {
        if duty == self.duty && duty == 0 {
            return Ok(());
        }
        self.pwm.set_duty_cycle(duty).map_err(MotorError::Pwm)?;
        self.duty = duty;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Rate loop

/// Gains and limit of the [`RateLoop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLoopGains {
    /// [s/m] feed-forward: duty fraction per m/s of set-point
    pub kff_duty_s_m: f32,
    /// [s/m] proportional gain: duty fraction per m/s of rate error
    pub kp_duty_s_m: f32,
    /// [1/m] integral gain: duty fraction per m of integrated rate error
    pub ki_duty_m: f32,
    /// [-] largest duty fraction the loop may apply, in (0, 1]
    pub max_duty_fraction: f32,
}

impl RateLoopGains {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        non_negative("kff_duty_s_m", self.kff_duty_s_m)?;
        non_negative("kp_duty_s_m", self.kp_duty_s_m)?;
        non_negative("ki_duty_m", self.ki_duty_m)?;
        require(
            "kp_duty_s_m",
            self.kp_duty_s_m > 0.0 || self.ki_duty_m > 0.0,
            "kp_duty_s_m and ki_duty_m cannot both be 0",
        )?;
        positive("max_duty_fraction", self.max_duty_fraction)?;
        require(
            "max_duty_fraction",
            self.max_duty_fraction <= 1.0,
            "must be <= 1",
        )
    }
}

/// PI rate loop with feed-forward and anti-windup by conditional integration: a plain
/// library (`update`, `reset`), no I/O.
///
/// ```
/// use tst_hal::drivers::winch::{RateLoop, RateLoopGains};
///
/// let gains = RateLoopGains {
///     kff_duty_s_m: 1.0,
///     kp_duty_s_m: 0.5,
///     ki_duty_m: 0.2,
///     max_duty_fraction: 0.9,
/// };
/// gains.validate()?;
/// let mut rate_loop = RateLoop::new(gains);
/// // tracking: feed-forward plus a small proportional correction
/// let out = rate_loop.update(0.2, 0.2, 0.1);
/// assert!((out.duty_fraction - 0.2).abs() < 1e-6 && !out.saturated);
/// // a stalled drum: the integrator raises the output until it saturates, then stops
/// // (without the anti-windup it would run up to the duty limit, 0.9)
/// let outs: Vec<_> = (0..100).map(|_| rate_loop.update(0.5, 0.0, 0.1)).collect();
/// assert!(!outs[0].saturated && (outs[0].duty_fraction - 0.75).abs() < 1e-6);
/// assert!(outs[99].saturated && outs[99].duty_fraction == 0.9);
/// assert!(rate_loop.integral() < 0.17);
/// rate_loop.reset();
/// assert_eq!(rate_loop.integral(), 0.0);
/// # Ok::<(), tst_hal::FieldError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLoop {
    gains: RateLoopGains,
    /// [-] integrator state, in duty fraction
    integral: f32,
}

/// One output of the [`RateLoop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLoopOutput {
    /// [-] duty fraction to apply, inside ±`max_duty_fraction`
    pub duty_fraction: f32,
    /// [-] the unclamped output was beyond the duty limit
    pub saturated: bool,
}

impl RateLoop {
    /// A loop at rest (integrator zero). `gains` must have passed
    /// [`RateLoopGains::validate`].
    pub fn new(gains: RateLoopGains) -> Self {
        Self {
            gains,
            integral: 0.0,
        }
    }

    /// Forget the integrator.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// [-] integrator state (duty fraction).
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// One step: `setpoint_m_s`, `measured_m_s` [m/s], `dt_s` [s].
    pub fn update(&mut self, setpoint_m_s: f32, measured_m_s: f32, dt_s: f32) -> RateLoopOutput {
        let g = self.gains;
        let limit = g.max_duty_fraction;
        let error_m_s = setpoint_m_s - measured_m_s;
        let unsat = g.kff_duty_s_m * setpoint_m_s + g.kp_duty_s_m * error_m_s + self.integral;
        let saturated_high = unsat > limit;
        let saturated_low = unsat < -limit;
        // Integrate only while the output is free or the error pulls it back out of
        // saturation; the integrator alone never exceeds the duty limit.
        if !(saturated_high && error_m_s > 0.0 || saturated_low && error_m_s < 0.0) {
            self.integral = (self.integral + g.ki_duty_m * error_m_s * dt_s).clamp(-limit, limit);
        }
        RateLoopOutput {
            duty_fraction: unsat.clamp(-limit, limit),
            saturated: saturated_high || saturated_low,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Drive

/// Why the drive cut the motor, carried by [`Error::CutFailed`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CutReason {
    /// The encoder sample failed, with this kind.
    Encoder(ErrorKind),
    /// `update` came with a period far from the configured one.
    RefusedUpdate,
    /// The drum may have turned half a turn since the last good sample.
    TurnsLost,
}

/// Errors of the winch drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<SpiE, PwmE, PinE> {
    /// The encoder sample failed (the motor was cut); its kind is the encoder's.
    Encoder(as5047::Error<SpiE>),
    /// Writing the motor failed.
    Motor(MotorError<PwmE, PinE>),
    /// Cutting the motor failed after `reason`: the drum may still be driven.
    CutFailed {
        /// [-] why the cut was needed
        reason: CutReason,
        /// [-] the PWM error of the cut
        pwm: PwmE,
    },
    /// The time since the last good sample allows half a drum turn or more: the turn count
    /// cannot be trusted until [`WinchDrive::set_length_m`] (the motor was cut).
    TurnsLost,
    /// A rate command beyond the rate limit (or not finite), or a length not finite; it was
    /// not applied.
    OutOfRange,
    /// `update` came with a period far from the configured one, or a time stamp that did
    /// not advance (the motor was cut).
    UpdatePeriod,
    /// No encoder sample has been taken yet, or the turn count was lost.
    NotReady,
}

impl<SpiE, PwmE, PinE> fmt::Display for Error<SpiE, PwmE, PinE>
where
    SpiE: fmt::Debug,
    PwmE: fmt::Debug,
    PinE: fmt::Debug,
{
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Encoder(e) => write!(f, "winch encoder: {e}"),
            Error::Motor(e) => write!(f, "winch motor: {e}"),
            Error::CutFailed { reason, pwm } => {
                write!(f, "winch motor cut after {reason:?} failed: {pwm:?}")
            }
            Error::TurnsLost => write!(f, "winch turn count lost"),
            Error::OutOfRange => write!(f, "winch command out of range"),
            Error::UpdatePeriod => write!(f, "winch update period refused"),
            Error::NotReady => write!(f, "winch length not known yet"),
        }
    }
}

impl<SpiE, PwmE, PinE> core::error::Error for Error<SpiE, PwmE, PinE>
where
    SpiE: fmt::Debug,
    PwmE: fmt::Debug,
    PinE: fmt::Debug,
{
}

impl<SpiE, PwmE, PinE> crate::error::Error for Error<SpiE, PwmE, PinE>
where
    SpiE: fmt::Debug,
    PwmE: fmt::Debug,
    PinE: fmt::Debug,
{
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Encoder(e) => crate::error::Error::kind(e),
            Error::Motor(e) => crate::error::Error::kind(e),
            Error::CutFailed { .. } => ErrorKind::Comm,
            Error::TurnsLost => ErrorKind::InvalidData,
            Error::OutOfRange | Error::UpdatePeriod => ErrorKind::OutOfRange,
            Error::NotReady => ErrorKind::NotReady,
        }
    }
}

/// Configuration of the winch drive, checked by [`WinchDrive::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WinchConfig {
    /// [m] tether paid out per drum turn (effective circumference at the tether layer)
    pub drum_circumference_m: f32,
    /// [m] deployed length when the turn count and the encoder angle are both zero; the turn
    /// count is zero at the first sample after power-up (see [`WinchDrive::set_length_m`])
    pub length_at_zero_m: f32,
    /// [-] encoder counts increase when paying out (false: they decrease)
    pub counts_increase_paying_out: bool,
    /// [m/s] maximum reel-rate magnitude accepted by `command_rate`
    pub max_rate_m_s: f32,
    /// [m/s²] slew limit on the internal rate set-point
    pub max_accel_m_s2: f32,
    /// [m] minimum deployed length (hard stop)
    pub min_length_m: f32,
    /// [m] maximum deployed length (hard stop)
    pub max_length_m: f32,
    /// [s] nominal period at which the application calls `update`
    pub update_period_s: f32,
    /// [-] PI rate loop gains and duty limit
    pub gains: RateLoopGains,
    /// [m/s] command magnitude from which a motionless, saturated drum counts as stalled
    pub stall_min_command_m_s: f32,
    /// [counts] drum movement per update at or below which the drum counts as not moving
    pub stall_max_counts: u16,
    /// [-] consecutive stalled updates before the stall fault latches
    pub stall_updates: u16,
    /// [m/s] measured rate magnitude above which the drum is running away; also the bound on
    /// drum speed used to decide whether the turn count survives a gap in the samples
    pub runaway_rate_m_s: f32,
}

impl WinchConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("drum_circumference_m", self.drum_circumference_m)?;
        finite("length_at_zero_m", self.length_at_zero_m)?;
        positive("max_rate_m_s", self.max_rate_m_s)?;
        positive("max_accel_m_s2", self.max_accel_m_s2)?;
        non_negative("min_length_m", self.min_length_m)?;
        finite("max_length_m", self.max_length_m)?;
        require(
            "max_length_m",
            self.max_length_m > self.min_length_m,
            "must be > min_length_m",
        )?;
        positive("update_period_s", self.update_period_s)?;
        self.gains.validate()?;
        positive("stall_min_command_m_s", self.stall_min_command_m_s)?;
        require(
            "stall_min_command_m_s",
            self.stall_min_command_m_s <= self.max_rate_m_s,
            "must be <= max_rate_m_s",
        )?;
        require("stall_updates", self.stall_updates >= 1, "must be >= 1")?;
        finite("runaway_rate_m_s", self.runaway_rate_m_s)?;
        require(
            "runaway_rate_m_s",
            self.runaway_rate_m_s > self.max_rate_m_s,
            "must be > max_rate_m_s",
        )?;
        // Every accepted period must keep the turn count: below half a turn per sample.
        require(
            "runaway_rate_m_s",
            self.runaway_rate_m_s * self.update_period_s * PERIOD_TOLERANCE_HIGH
                < 0.5 * self.drum_circumference_m,
            "must stay below half a drum turn per accepted update period",
        )
    }

    /// The limits this configuration reports through [`crate::Winch::limits`].
    pub fn limits(&self) -> WinchLimits {
        WinchLimits {
            max_rate_m_s: self.max_rate_m_s,
            max_accel_m_s2: self.max_accel_m_s2,
            min_length_m: self.min_length_m,
            max_length_m: self.max_length_m,
        }
    }

    /// [m] tether per encoder count.
    fn m_per_count(&self) -> f32 {
        self.drum_circumference_m / COUNTS_PER_TURN as f32
    }
}

/// Winch drive: an [`HBridge`], an [`As5047`] on the drum and a [`RateLoop`].
///
/// Wired to `embedded-hal-mock` peripherals: two updates at 10 Hz, the drum turning 100
/// counts between them. The first sample only sets the turn count; the second measures the
/// rate and drives the motor toward the slew-limited set-point (0.05 m/s after 0.1 s at
/// 0.5 m/s²):
///
/// ```
/// use embedded_hal_mock::eh1::delay::NoopDelay;
/// use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as PinTx};
/// use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as PwmTx};
/// use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as SpiTx};
/// use tst_hal::drivers::as5047::{self, As5047, As5047Config};
/// use tst_hal::drivers::winch::{HBridge, RateLoopGains, WinchConfig, WinchDrive};
/// use tst_hal::Winch;
///
/// let config = WinchConfig {
///     drum_circumference_m: 0.5,
///     length_at_zero_m: 50.0,
///     counts_increase_paying_out: true,
///     max_rate_m_s: 0.5,
///     max_accel_m_s2: 0.5,
///     min_length_m: 20.0,
///     max_length_m: 100.0,
///     update_period_s: 0.1,
///     gains: RateLoopGains {
///         kff_duty_s_m: 1.0,
///         kp_duty_s_m: 0.5,
///         ki_duty_m: 0.2,
///         max_duty_fraction: 0.9,
///     },
///     stall_min_command_m_s: 0.05,
///     stall_max_counts: 2,
///     stall_updates: 3,
///     runaway_rate_m_s: 1.0,
/// };
/// // One encoder sample: read DIAAGC, read ANGLECOM (answer: DIAAGC), NOP (answer: angle).
/// let enc = As5047Config::default();
/// let sample = |angle: u16| {
///     let answer = |d: u16| d | as5047::parity_bit(d) << 15;
///     [
///         (as5047::CMD_READ_DIAAGC, 0),
///         (as5047::CMD_READ_ANGLECOM, answer(0x0180)),
///         (as5047::CMD_READ_NOP, answer(angle)),
///     ]
///     .into_iter()
///     .flat_map(|(mosi, miso): (u16, u16)| {
///         [
///             SpiTx::transaction_start(),
///             SpiTx::delay(enc.cs_setup_ns),
///             SpiTx::transfer(mosi.to_be_bytes().to_vec(), miso.to_be_bytes().to_vec()),
///             SpiTx::delay(enc.cs_hold_ns),
///             SpiTx::transaction_end(),
///         ]
///     })
///     .collect::<Vec<_>>()
/// };
/// let mut spi = SpiMock::new(&[sample(1000), sample(1100)].concat());
/// let mut pwm = PwmMock::new(&[
///     PwmTx::max_duty_cycle(1000),
///     PwmTx::set_duty_cycle(0),  // HBridge::new: the safe state
///     PwmTx::set_duty_cycle(60), // second update: 0.05 feed-forward + PI ≈ 0.060
/// ]);
/// let mut dir = PinMock::new(&[PinTx::set(State::High)]); // paying out
///
/// let motor = HBridge::new(pwm.clone(), dir.clone(), true).unwrap();
/// let encoder = As5047::new(spi.clone(), NoopDelay::new(), enc).map_err(|r| r.error)?;
/// let mut winch = WinchDrive::new(motor, encoder, config).map_err(|r| r.error)?;
///
/// winch.update(0.1, 100_000)?; // first sample: the turn count starts here, motor idle
/// winch.command_rate(0.2)?;
/// winch.update(0.1, 200_000)?;
/// let r = winch.read()?;
/// let m_per_count = 0.5 / 16_384.0;
/// assert_eq!(r.t_us, 200_000);
/// assert!((r.length_m - (50.0 + 1100.0 * m_per_count)).abs() < 1e-4);
/// assert!((r.rate_m_s - 100.0 * m_per_count / 0.1).abs() < 1e-4);
/// assert!((winch.setpoint_rate_m_s() - 0.05).abs() < 1e-6);
/// assert!(!r.faults.stalled && !r.faults.driver_fault);
/// spi.done();
/// pwm.done();
/// dir.done();
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct WinchDrive<PWM, DIR, SPI, D> {
    motor: HBridge<PWM, DIR>,
    encoder: As5047<SPI, D>,
    rate_loop: RateLoop,
    config: WinchConfig,
    /// [m/s] last accepted command
    command_m_s: f32,
    /// [m/s] slew-limited set-point the loop tracks
    setpoint_m_s: f32,
    /// [counts] last raw angle, `None` before the first good sample
    last_angle: Option<u16>,
    /// [µs] time of the last good sample
    last_sample_us: u64,
    /// [counts] multi-turn drum position, positive paying out
    position_counts: i64,
    /// [m] length offset so that `length = length_at_zero + position * m_per_count`
    length_at_zero_m: f32,
    /// [counts] movement seen in the last good sample
    last_delta_counts: i32,
    /// [-] the turn count was lost; the length is unknown until re-referenced
    turns_lost: bool,
    length_m: f32,
    rate_m_s: f32,
    t_us: u64,
    stall_count: u16,
    faults: WinchFaults,
}

/// The error type of a [`WinchDrive`] over these peripherals.
pub type DriveError<PWM, DIR, SPI> = Error<
    <SPI as embedded_hal::spi::ErrorType>::Error,
    <PWM as embedded_hal::pwm::ErrorType>::Error,
    <DIR as embedded_hal::digital::ErrorType>::Error,
>;

/// The parts of a winch drive: the motor and the encoder.
pub type WinchParts<PWM, DIR, SPI, D> = (HBridge<PWM, DIR>, As5047<SPI, D>);

impl<PWM, DIR, SPI, D> WinchDrive<PWM, DIR, SPI, D>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
    D: DelayNs,
{
    /// Compose the drive from its motor and encoder. Checks `config`; touches no hardware
    /// (the motor is already at duty 0 from [`HBridge::new`]).
    pub fn new(
        motor: HBridge<PWM, DIR>,
        encoder: As5047<SPI, D>,
        config: WinchConfig,
    ) -> Result<Self, Rejected<WinchParts<PWM, DIR, SPI, D>>> {
        if let Err(error) = config.validate() {
            return Err(Rejected {
                error,
                parts: (motor, encoder),
            });
        }
        Ok(Self {
            motor,
            encoder,
            rate_loop: RateLoop::new(config.gains),
            config,
            command_m_s: 0.0,
            setpoint_m_s: 0.0,
            last_angle: None,
            last_sample_us: 0,
            position_counts: 0,
            length_at_zero_m: config.length_at_zero_m,
            last_delta_counts: 0,
            turns_lost: false,
            length_m: config.length_at_zero_m,
            rate_m_s: 0.0,
            t_us: 0,
            stall_count: 0,
            faults: WinchFaults::default(),
        })
    }

    /// Give the motor and the encoder back (each has its own `destroy()`).
    pub fn destroy(self) -> WinchParts<PWM, DIR, SPI, D> {
        (self.motor, self.encoder)
    }

    /// Run one cycle: sample the encoder, update length and rate, run the rate loop and
    /// write the motor. `dt_s` [s] is the time since the previous call and must lie within
    /// 0.5–2 × `update_period_s`; `t_us` [µs] is the application's clock at this call and
    /// stamps the reading.
    ///
    /// The motor is cut at once on a refused period, an encoder error or a lost turn count;
    /// `driver_fault` is raised while the encoder fails and clears at the next good sample.
    pub fn update(&mut self, dt_s: f32, t_us: u64) -> Result<(), DriveError<PWM, DIR, SPI>> {
        let period_s = self.config.update_period_s;
        let period_ok = dt_s.is_finite()
            && dt_s >= PERIOD_TOLERANCE_LOW * period_s
            && dt_s <= PERIOD_TOLERANCE_HIGH * period_s
            && (self.last_angle.is_none() || t_us > self.last_sample_us);
        if !period_ok {
            return Err(self.cut(CutReason::RefusedUpdate, Error::UpdatePeriod));
        }
        let sample = match self.encoder.read() {
            Ok(sample) => sample,
            Err(e) => {
                self.faults.driver_fault = true;
                let reason = CutReason::Encoder(crate::error::Error::kind(&e));
                return Err(self.cut(reason, Error::Encoder(e)));
            }
        };
        self.faults.driver_fault = false;
        if !self.take_sample(sample.angle_counts, t_us) {
            return Err(self.cut(CutReason::TurnsLost, Error::TurnsLost));
        }

        let u = if self.faults.stalled || self.faults.runaway {
            self.rate_loop.reset();
            self.setpoint_m_s = 0.0;
            0.0
        } else {
            self.slew_setpoint(dt_s);
            let out = self
                .rate_loop
                .update(self.setpoint_m_s, self.rate_m_s, dt_s);
            self.check_stall(out.saturated);
            if self.faults.stalled {
                self.rate_loop.reset();
                0.0
            } else {
                out.duty_fraction
            }
        };
        self.motor.set(u).map_err(Error::Motor)
    }

    /// [m/s] the slew-limited set-point the loop is tracking.
    pub fn setpoint_rate_m_s(&self) -> f32 {
        self.setpoint_m_s
    }

    /// [-] signed duty fraction last applied, positive paying out.
    pub fn duty_fraction(&self) -> f32 {
        self.motor.duty_fraction()
    }

    /// Clear the latched stall and runaway faults (the loop restarts from zero).
    pub fn clear_faults(&mut self) {
        self.faults.stalled = false;
        self.faults.runaway = false;
        self.stall_count = 0;
        self.rate_loop.reset();
    }

    /// Re-reference the length: the current drum position now reads `length_m` [m]. Also
    /// the way back after [`Error::TurnsLost`].
    ///
    /// The encoder is absolute within one turn only, so after a power cycle the turn count
    /// restarts at zero and the application sets the length from a known reference. Before
    /// the first sample there is no position to refer to: [`Error::NotReady`].
    pub fn set_length_m(&mut self, length_m: f32) -> Result<(), DriveError<PWM, DIR, SPI>> {
        if self.last_angle.is_none() {
            return Err(Error::NotReady);
        }
        if !length_m.is_finite() {
            return Err(Error::OutOfRange);
        }
        self.length_at_zero_m = length_m - self.position_m();
        self.length_m = length_m;
        self.turns_lost = false;
        self.update_stops();
        Ok(())
    }

    /// Cut the motor after `reason`; the error to report is `error`, or the cut's own.
    fn cut(
        &mut self,
        reason: CutReason,
        error: DriveError<PWM, DIR, SPI>,
    ) -> DriveError<PWM, DIR, SPI> {
        self.rate_loop.reset();
        self.setpoint_m_s = 0.0;
        match self.motor.cut() {
            Ok(()) => error,
            Err(pwm) => Error::CutFailed { reason, pwm },
        }
    }

    /// [m] drum position relative to the zero reference, positive paying out.
    fn position_m(&self) -> f32 {
        self.position_counts as f32 * self.config.m_per_count()
    }

    /// Take a good sample; false when the turn count cannot be trusted.
    fn take_sample(&mut self, angle: u16, t_us: u64) -> bool {
        let sign: i32 = if self.config.counts_increase_paying_out {
            1
        } else {
            -1
        };
        let Some(last) = self.last_angle else {
            // First sample: the turn count starts at zero at this angle.
            self.position_counts = i64::from(sign * i32::from(angle));
            self.last_angle = Some(angle);
            self.last_sample_us = t_us;
            self.rate_m_s = 0.0;
            self.length_m = self.length_at_zero_m + self.position_m();
            self.t_us = t_us;
            self.update_stops();
            return true;
        };
        let elapsed_s = (t_us - self.last_sample_us) as f32 * 1.0e-6;
        // The fastest the drum can turn, over the gap since the last good sample.
        let bound_counts = self.config.runaway_rate_m_s * elapsed_s / self.config.m_per_count();
        self.last_angle = Some(angle);
        self.last_sample_us = t_us;
        self.t_us = t_us;
        if bound_counts >= HALF_TURN_COUNTS as f32 {
            self.turns_lost = true;
            self.rate_m_s = 0.0;
            self.last_delta_counts = 0;
            return false;
        }
        let raw = i32::from(angle) - i32::from(last);
        let delta =
            sign * ((raw + HALF_TURN_COUNTS).rem_euclid(COUNTS_PER_TURN) - HALF_TURN_COUNTS);
        self.position_counts += i64::from(delta);
        self.last_delta_counts = delta;
        self.rate_m_s = delta as f32 * self.config.m_per_count() / elapsed_s;
        self.length_m = self.length_at_zero_m + self.position_m();
        self.update_stops();
        if libm::fabsf(self.rate_m_s) > self.config.runaway_rate_m_s {
            self.faults.runaway = true;
        }
        !self.turns_lost
    }

    fn update_stops(&mut self) {
        self.faults.at_min_stop = self.length_m <= self.config.min_length_m;
        self.faults.at_max_stop = self.length_m >= self.config.max_length_m;
    }

    fn slew_setpoint(&mut self, dt_s: f32) {
        let mut target = self.command_m_s;
        // The drive enforces its own stops: never drive further into one.
        if self.faults.at_min_stop && target < 0.0 || self.faults.at_max_stop && target > 0.0 {
            target = 0.0;
        }
        let step = self.config.max_accel_m_s2 * dt_s;
        self.setpoint_m_s += (target - self.setpoint_m_s).clamp(-step, step);
        if self.faults.at_min_stop && self.setpoint_m_s < 0.0
            || self.faults.at_max_stop && self.setpoint_m_s > 0.0
        {
            self.setpoint_m_s = 0.0;
        }
    }

    fn check_stall(&mut self, saturated: bool) {
        let commanding = libm::fabsf(self.command_m_s) >= self.config.stall_min_command_m_s;
        let still =
            self.last_delta_counts.unsigned_abs() <= u32::from(self.config.stall_max_counts);
        if saturated && commanding && still {
            self.stall_count = self.stall_count.saturating_add(1);
        } else {
            self.stall_count = 0;
        }
        if self.stall_count >= self.config.stall_updates {
            self.faults.stalled = true;
        }
    }
}

impl<PWM, DIR, SPI, D> crate::error::ErrorType for WinchDrive<PWM, DIR, SPI, D>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
    D: DelayNs,
{
    type Error = DriveError<PWM, DIR, SPI>;
}

impl<PWM, DIR, SPI, D> crate::winch::Winch for WinchDrive<PWM, DIR, SPI, D>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
    D: DelayNs,
{
    fn command_rate(&mut self, rate_m_s: f32) -> Result<(), Self::Error> {
        if !rate_m_s.is_finite() || libm::fabsf(rate_m_s) > self.config.max_rate_m_s {
            return Err(Error::OutOfRange);
        }
        self.command_m_s = rate_m_s;
        Ok(())
    }

    /// The state of the last [`WinchDrive::update`]; no bus traffic.
    fn read(&mut self) -> Result<WinchReading, Self::Error> {
        if self.last_angle.is_none() || self.turns_lost {
            return Err(Error::NotReady);
        }
        Ok(WinchReading {
            t_us: self.t_us,
            length_m: self.length_m,
            rate_m_s: self.rate_m_s,
            faults: self.faults,
        })
    }

    fn limits(&self) -> WinchLimits {
        self.config.limits()
    }
}
