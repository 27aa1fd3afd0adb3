//! Winch drive: a DC motor through a PWM + direction H-bridge, and an AS5047-class 14-bit
//! absolute magnetic encoder on the drum read over SPI.
//!
//! The driver counts drum turns across the 16383 → 0 wrap to get deployed length, measures
//! the reel rate from encoder differences, and closes a PI rate loop with anti-windup. The
//! application calls [`WinchDrive::update`] at a fixed rate; nothing happens between calls.
//!
//! # Encoder frames (AS5047D/P datasheet, SPI mode 1, 16-bit frames, MSB first)
//!
//! | bits | command frame (MOSI) | read data frame (MISO) |
//! |---|---|---|
//! | 15 | PARC: even parity over bits 14:0 | PARD: even parity over bits 14:0 |
//! | 14 | R/W: 1 = read | EF: the previous command frame had an error |
//! | 13:0 | register address | register content |
//!
//! A read is pipelined: the data for a command arrives in the *next* frame, and a command
//! runs at the rising edge of CSn, so each frame is its own SPI transaction. The driver sends
//! "read ANGLECOM (0x3FFF)" = `0xFFFF`, then "read NOP (0x0000)" = `0xC000` and takes the
//! angle from the second answer. EF stays set until ERRFL (0x0001) is read, so on EF the
//! driver reads it (`0x4001`, then `0xC000`) and reports its bits.

use embedded_hal::{digital::OutputPin, pwm::SetDutyCycle, spi::SpiDevice};

use super::{check, check_finite, check_non_negative, check_positive, ConfigError, Rejected};
use crate::{ErrorKind, WinchFaults, WinchLimits, WinchReading};

/// [-] command frame: read ANGLECOM (0x3FFF), R/W = 1, PARC = 1 (15 ones below it).
pub const CMD_READ_ANGLECOM: u16 = 0xFFFF;
/// [-] command frame: read ERRFL (0x0001), R/W = 1, PARC = 0 (two ones below it).
pub const CMD_READ_ERRFL: u16 = 0x4001;
/// [-] command frame: read NOP (0x0000), R/W = 1, PARC = 1; used to fetch a pipelined answer.
pub const CMD_READ_NOP: u16 = 0xC000;
/// [counts] encoder counts per drum turn (14 bit).
pub const COUNTS_PER_TURN: i32 = 16_384;

const DATA_MASK: u16 = 0x3FFF;
const EF_BIT: u16 = 1 << 14;
const HALF_TURN_COUNTS: i32 = COUNTS_PER_TURN / 2;
/// [-] accepted update periods, as a fraction of the configured one; outside, the loop's
/// gains and the stall counter no longer mean what was tuned.
const PERIOD_TOLERANCE_LOW: f32 = 0.5;
const PERIOD_TOLERANCE_HIGH: f32 = 2.0;

/// [-] the even-parity bit (0 or 1) that makes bits 15:0 of a frame even, given bits 14:0.
pub const fn parity_bit(frame: u16) -> u16 {
    ((frame & 0x7FFF).count_ones() & 1) as u16
}

/// [-] a command frame for register `address` (14 bit), read or write, with its parity bit.
pub const fn command_frame(address: u16, read: bool) -> u16 {
    let body = (address & DATA_MASK) | if read { EF_BIT } else { 0 };
    body | (parity_bit(body) << 15)
}

/// Errors of the winch drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<SpiE, PwmE, PinE> {
    /// SPI bus error while talking to the encoder.
    Spi(SpiE),
    /// PWM peripheral error while setting the duty cycle.
    Pwm(PwmE),
    /// Direction pin error.
    Pin(PinE),
    /// An encoder frame failed its even-parity check.
    Parity,
    /// The encoder raised EF (its previous command frame was bad); `errfl` holds the ERRFL
    /// bits read to clear it (bit 0 FRERR, bit 1 INVCOMM, bit 2 PARERR), `None` when that
    /// read failed too.
    EncoderFlag {
        /// [-] ERRFL register content, if it could be read
        errfl: Option<u16>,
    },
    /// A rate command beyond the rate limit (or not finite); it was not applied.
    OutOfRange,
    /// `update` was called with a period far from the configured one; nothing was done.
    UpdatePeriod,
    /// No encoder sample has been taken yet.
    NotReady,
}

impl<SpiE, PwmE, PinE> crate::Error for Error<SpiE, PwmE, PinE>
where
    SpiE: core::fmt::Debug,
    PwmE: core::fmt::Debug,
    PinE: core::fmt::Debug,
{
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Spi(_) | Error::Pwm(_) | Error::Pin(_) => ErrorKind::Comm,
            Error::Parity | Error::EncoderFlag { .. } => ErrorKind::InvalidData,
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
    /// [-] direction pin high means paying out (false: high means reeling in)
    pub dir_high_pays_out: bool,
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
    /// [s/m] feed-forward: duty fraction per m/s of set-point
    pub kff_duty_s_m: f32,
    /// [s/m] proportional gain: duty fraction per m/s of rate error
    pub kp_duty_s_m: f32,
    /// [1/m] integral gain: duty fraction per m of integrated rate error
    pub ki_duty_m: f32,
    /// [-] largest duty fraction the loop may apply, in (0, 1]
    pub max_duty_fraction: f32,
    /// [m/s] command magnitude from which a motionless, saturated drum counts as stalled
    pub stall_min_command_m_s: f32,
    /// [counts] drum movement per update at or below which the drum counts as not moving
    pub stall_max_counts: u16,
    /// [-] consecutive stalled updates before the stall fault latches
    pub stall_updates: u16,
    /// [m/s] measured rate magnitude above which the drum is running away
    pub runaway_rate_m_s: f32,
    /// [-] consecutive failed encoder samples tolerated before the motor is cut
    pub max_missed_samples: u16,
}

impl WinchConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("drum_circumference_m", self.drum_circumference_m)?;
        check_finite("length_at_zero_m", self.length_at_zero_m)?;
        check_positive("max_rate_m_s", self.max_rate_m_s)?;
        check_positive("max_accel_m_s2", self.max_accel_m_s2)?;
        check_non_negative("min_length_m", self.min_length_m)?;
        check_finite("max_length_m", self.max_length_m)?;
        check(
            "max_length_m",
            self.max_length_m > self.min_length_m,
            "must be > min_length_m",
        )?;
        check_positive("update_period_s", self.update_period_s)?;
        check_non_negative("kff_duty_s_m", self.kff_duty_s_m)?;
        check_non_negative("kp_duty_s_m", self.kp_duty_s_m)?;
        check_non_negative("ki_duty_m", self.ki_duty_m)?;
        check(
            "kp_duty_s_m",
            self.kp_duty_s_m > 0.0 || self.ki_duty_m > 0.0,
            "kp_duty_s_m and ki_duty_m cannot both be 0",
        )?;
        check_positive("max_duty_fraction", self.max_duty_fraction)?;
        check(
            "max_duty_fraction",
            self.max_duty_fraction <= 1.0,
            "must be <= 1",
        )?;
        check_positive("stall_min_command_m_s", self.stall_min_command_m_s)?;
        check(
            "stall_min_command_m_s",
            self.stall_min_command_m_s <= self.max_rate_m_s,
            "must be <= max_rate_m_s",
        )?;
        check("stall_updates", self.stall_updates >= 1, "must be >= 1")?;
        check_finite("runaway_rate_m_s", self.runaway_rate_m_s)?;
        check(
            "runaway_rate_m_s",
            self.runaway_rate_m_s > self.max_rate_m_s,
            "must be > max_rate_m_s",
        )?;
        // One sample may move at most half a turn, or the unwrap cannot tell the direction.
        check(
            "runaway_rate_m_s",
            self.runaway_rate_m_s * self.update_period_s * PERIOD_TOLERANCE_HIGH
                < 0.5 * self.drum_circumference_m,
            "must stay below half a drum turn per update",
        )?;
        Ok(())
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
}

/// Winch drive over a PWM channel, a direction pin and an SPI encoder.
#[derive(Debug)]
pub struct WinchDrive<PWM, DIR, SPI> {
    pwm: PWM,
    dir: DIR,
    spi: SPI,
    config: WinchConfig,
    /// [duty] PWM full scale, read once: the mock and some HALs query hardware for it
    max_duty: u16,
    /// [m/s] last accepted command
    command_m_s: f32,
    /// [m/s] slew-limited set-point the loop tracks
    setpoint_m_s: f32,
    /// [-] integrator state, in duty fraction
    integral: f32,
    /// [-] signed duty fraction last applied, positive paying out
    duty_fraction: f32,
    /// [-] direction last written to the pin (true: paying out); `None` before the first write
    dir_pays_out: Option<bool>,
    /// [counts] last raw angle, `None` before the first good sample
    last_angle: Option<u16>,
    /// [counts] multi-turn drum position, positive paying out
    position_counts: i64,
    /// [m] length offset so that `length = length_at_zero + position * m_per_count`
    length_at_zero_m: f32,
    /// [s] time since the last good sample
    since_sample_s: f32,
    /// [counts] movement seen in the last good sample
    last_delta_counts: i32,
    length_m: f32,
    rate_m_s: f32,
    t_us: u64,
    stall_count: u16,
    missed_samples: u16,
    faults: WinchFaults,
}

/// The error type of a [`WinchDrive`] over these peripherals.
pub type DriveError<PWM, DIR, SPI> = Error<
    <SPI as embedded_hal::spi::ErrorType>::Error,
    <PWM as embedded_hal::pwm::ErrorType>::Error,
    <DIR as embedded_hal::digital::ErrorType>::Error,
>;

impl<PWM, DIR, SPI> WinchDrive<PWM, DIR, SPI>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
{
    /// Build the drive. Checks `config` and the PWM full scale; touches no other hardware.
    ///
    /// On a bad field the peripherals come back in [`Rejected`].
    pub fn new(
        pwm: PWM,
        dir: DIR,
        spi: SPI,
        config: WinchConfig,
    ) -> Result<Self, Rejected<(PWM, DIR, SPI)>> {
        let max_duty = pwm.max_duty_cycle();
        let checked = config.validate().and_then(|()| {
            check(
                "pwm.max_duty_cycle",
                max_duty > 0,
                "PWM full scale must be > 0",
            )
        });
        if let Err(error) = checked {
            return Err(Rejected {
                error,
                parts: (pwm, dir, spi),
            });
        }
        Ok(Self {
            pwm,
            dir,
            spi,
            config,
            max_duty,
            command_m_s: 0.0,
            setpoint_m_s: 0.0,
            integral: 0.0,
            duty_fraction: 0.0,
            dir_pays_out: None,
            last_angle: None,
            position_counts: 0,
            length_at_zero_m: config.length_at_zero_m,
            since_sample_s: 0.0,
            last_delta_counts: 0,
            length_m: config.length_at_zero_m,
            rate_m_s: 0.0,
            t_us: 0,
            stall_count: 0,
            missed_samples: 0,
            faults: WinchFaults::default(),
        })
    }

    /// Give the peripherals back.
    pub fn destroy(self) -> (PWM, DIR, SPI) {
        (self.pwm, self.dir, self.spi)
    }

    /// Run one cycle: sample the encoder, update length and rate, run the rate loop and
    /// write the motor. `dt_s` [s] is the time since the previous call and must lie within
    /// 0.5–2 × `update_period_s`; `t_us` [µs] is the application's clock at this call and
    /// stamps the reading.
    ///
    /// On an encoder error the motor keeps its last duty for up to `max_missed_samples`
    /// cycles, then is cut and `driver_fault` is raised until a good sample returns.
    pub fn update(&mut self, dt_s: f32, t_us: u64) -> Result<(), DriveError<PWM, DIR, SPI>> {
        let period_s = self.config.update_period_s;
        if !(dt_s.is_finite()
            && dt_s >= PERIOD_TOLERANCE_LOW * period_s
            && dt_s <= PERIOD_TOLERANCE_HIGH * period_s)
        {
            return Err(Error::UpdatePeriod);
        }
        self.since_sample_s += dt_s;

        let angle = match self.read_angle() {
            Ok(angle) => angle,
            Err(e) => {
                self.missed_samples = self.missed_samples.saturating_add(1);
                if self.missed_samples > self.config.max_missed_samples {
                    self.faults.driver_fault = true;
                    self.integral = 0.0;
                    // The encoder error is the news; a failing motor write would only hide it.
                    let _ = self.apply_duty(0.0);
                }
                return Err(e);
            }
        };
        self.missed_samples = 0;
        self.faults.driver_fault = false;
        self.take_sample(angle, t_us);

        let limit = self.config.max_duty_fraction;
        let u = if self.faults.stalled || self.faults.runaway {
            self.integral = 0.0;
            self.setpoint_m_s = 0.0;
            0.0
        } else {
            self.slew_setpoint(dt_s);
            let error_m_s = self.setpoint_m_s - self.rate_m_s;
            let unsat = self.config.kff_duty_s_m * self.setpoint_m_s
                + self.config.kp_duty_s_m * error_m_s
                + self.integral;
            let u = unsat.clamp(-limit, limit);
            // Anti-windup: integrate only while the output is free or the error pulls it
            // back out of saturation; the integrator alone never exceeds the duty limit.
            let saturated_high = unsat > limit;
            let saturated_low = unsat < -limit;
            if !(saturated_high && error_m_s > 0.0 || saturated_low && error_m_s < 0.0) {
                self.integral =
                    (self.integral + self.config.ki_duty_m * error_m_s * dt_s).clamp(-limit, limit);
            }
            self.check_stall(saturated_high || saturated_low);
            if self.faults.stalled {
                self.integral = 0.0;
                0.0
            } else {
                u
            }
        };
        self.apply_duty(u)
    }

    /// [m/s] the slew-limited set-point the loop is tracking.
    pub fn setpoint_rate_m_s(&self) -> f32 {
        self.setpoint_m_s
    }

    /// [-] signed duty fraction last applied, positive paying out.
    pub fn duty_fraction(&self) -> f32 {
        self.duty_fraction
    }

    /// Clear the latched stall and runaway faults (the loop restarts from zero).
    pub fn clear_faults(&mut self) {
        self.faults.stalled = false;
        self.faults.runaway = false;
        self.stall_count = 0;
        self.integral = 0.0;
    }

    /// Re-reference the length: the current drum position now reads `length_m` [m].
    ///
    /// The encoder is absolute within one turn only, so after a power cycle the turn count
    /// restarts at zero and the application sets the length from a known reference.
    pub fn set_length_m(&mut self, length_m: f32) -> Result<(), DriveError<PWM, DIR, SPI>> {
        if !length_m.is_finite() {
            return Err(Error::OutOfRange);
        }
        self.length_at_zero_m = length_m - self.position_m();
        self.length_m = length_m;
        self.update_stops();
        Ok(())
    }

    /// [m] drum position relative to the zero reference, positive paying out.
    fn position_m(&self) -> f32 {
        self.position_counts as f32 / COUNTS_PER_TURN as f32 * self.config.drum_circumference_m
    }

    fn take_sample(&mut self, angle: u16, t_us: u64) {
        let sign: i32 = if self.config.counts_increase_paying_out {
            1
        } else {
            -1
        };
        let delta = match self.last_angle {
            // Shortest way round: the config check keeps one sample below half a turn.
            Some(last) => {
                let raw = i32::from(angle) - i32::from(last);
                let wrapped =
                    (raw + HALF_TURN_COUNTS).rem_euclid(COUNTS_PER_TURN) - HALF_TURN_COUNTS;
                sign * wrapped
            }
            None => {
                // First sample: the turn count starts at zero at this angle.
                self.position_counts = i64::from(sign * i32::from(angle));
                0
            }
        };
        let first = self.last_angle.is_none();
        self.last_angle = Some(angle);
        self.position_counts += i64::from(delta);
        self.last_delta_counts = delta;
        self.rate_m_s = if first {
            0.0
        } else {
            delta as f32 / COUNTS_PER_TURN as f32 * self.config.drum_circumference_m
                / self.since_sample_s
        };
        self.since_sample_s = 0.0;
        self.length_m = self.length_at_zero_m + self.position_m();
        self.t_us = t_us;
        self.update_stops();
        if libm::fabsf(self.rate_m_s) > self.config.runaway_rate_m_s {
            self.faults.runaway = true;
        }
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

    fn apply_duty(&mut self, u: f32) -> Result<(), DriveError<PWM, DIR, SPI>> {
        // Zero duty keeps the pin where it is: no needless switching of the bridge.
        let pays_out = if u > 0.0 {
            true
        } else if u < 0.0 {
            false
        } else {
            self.dir_pays_out.unwrap_or(false)
        };
        if self.dir_pays_out != Some(pays_out) {
            let high = pays_out == self.config.dir_high_pays_out;
            let written = if high {
                self.dir.set_high()
            } else {
                self.dir.set_low()
            };
            written.map_err(Error::Pin)?;
            self.dir_pays_out = Some(pays_out);
        }
        let full = f32::from(self.max_duty);
        let duty = libm::roundf(libm::fabsf(u) * full).clamp(0.0, full) as u16;
        self.pwm.set_duty_cycle(duty).map_err(Error::Pwm)?;
        self.duty_fraction = u;
        Ok(())
    }

    /// One 16-bit frame as its own SPI transaction (a command runs when CSn rises).
    fn frame(&mut self, command: u16) -> Result<u16, DriveError<PWM, DIR, SPI>> {
        let tx = command.to_be_bytes();
        let mut rx = [0u8; 2];
        self.spi.transfer(&mut rx, &tx).map_err(Error::Spi)?;
        Ok(u16::from_be_bytes(rx))
    }

    /// [counts] the compensated drum angle, checked for parity and the error flag.
    fn read_angle(&mut self) -> Result<u16, DriveError<PWM, DIR, SPI>> {
        // The answer to the first frame belongs to whatever was sent before: ignore it.
        self.frame(CMD_READ_ANGLECOM)?;
        let answer = self.frame(CMD_READ_NOP)?;
        // Parity first: a flipped bit could fake or hide EF.
        if parity_bit(answer) != answer >> 15 {
            return Err(Error::Parity);
        }
        if answer & EF_BIT != 0 {
            return Err(Error::EncoderFlag {
                errfl: self.read_errfl(),
            });
        }
        Ok(answer & DATA_MASK)
    }

    /// ERRFL content (reading it clears EF), or `None` if that read failed as well.
    fn read_errfl(&mut self) -> Option<u16> {
        self.frame(CMD_READ_ERRFL).ok()?;
        let answer = self.frame(CMD_READ_NOP).ok()?;
        (parity_bit(answer) == answer >> 15).then_some(answer & DATA_MASK)
    }
}

impl<PWM, DIR, SPI> crate::ErrorType for WinchDrive<PWM, DIR, SPI>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
{
    type Error = DriveError<PWM, DIR, SPI>;
}

impl<PWM, DIR, SPI> crate::Winch for WinchDrive<PWM, DIR, SPI>
where
    PWM: SetDutyCycle,
    DIR: OutputPin,
    SPI: SpiDevice,
{
    fn command_rate(&mut self, rate_m_s: f32) -> Result<(), Self::Error> {
        if !rate_m_s.is_finite() || libm::fabsf(rate_m_s) > self.config.max_rate_m_s {
            return Err(Error::OutOfRange);
        }
        self.command_m_s = rate_m_s;
        Ok(())
    }

    fn read(&mut self) -> Result<WinchReading, Self::Error> {
        if self.last_angle.is_none() {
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
