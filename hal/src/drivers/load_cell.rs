//! Tether load cell through an HX711-class 24-bit bridge ADC on a two-wire serial link.
//!
//! # Protocol (Avia HX711 datasheet, "Serial Interface" and Fig. 2)
//!
//! - DOUT high: no conversion ready. DOUT falls when a conversion is ready.
//! - Each rising edge of PD_SCK shifts out one bit on DOUT, MSB first, 24 bits of two's
//!   complement. PD_SCK high time 0.2–50 µs, low time ≥ 0.2 µs.
//! - 1, 2 or 3 further pulses (25, 26, 27 in total) select the input and gain of the
//!   **next** conversion: 25 → channel A, gain 128; 26 → channel B, gain 32;
//!   27 → channel A, gain 64.
//! - Out-of-range inputs clip to `0x7FFFFF` (positive) or `0x800000` (negative).
//! - PD_SCK held high for more than 60 µs powers the chip down; on return low it resets to
//!   channel A, gain 128.
//!
//! Timing is bit-banged with [`DelayNs`]; the caller must keep interrupts from stretching a
//! PD_SCK high phase past 50 µs (the chip would power down mid-frame).
//!
//! Samples are stamped from a [`Clock`] the driver holds, read when DOUT reports the
//! conversion ready, so the timestamp is the conversion's end within one poll interval.

use embedded_hal::{
    delay::DelayNs,
    digital::{InputPin, OutputPin},
};

use super::{check, ConfigError, Rejected};
use crate::{Clock, ErrorKind, TensionSample};

/// [counts] positive clipping code.
pub const CODE_POSITIVE_FULL_SCALE: i32 = 0x7F_FFFF;
/// [counts] negative clipping code (0x800000 sign-extended).
pub const CODE_NEGATIVE_FULL_SCALE: i32 = -0x80_0000;
/// [µs] PD_SCK high time that powers the chip down (datasheet: more than 60 µs).
const POWER_DOWN_US: u32 = 80;
/// [µs] longest PD_SCK high phase the chip tolerates during a read.
const MAX_HALF_PERIOD_US: u32 = 50;

/// Input channel and gain, selected by the pulse count of the *previous* read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gain {
    /// Channel A, gain 128 (25 pulses); the power-on default.
    A128,
    /// Channel B, gain 32 (26 pulses).
    B32,
    /// Channel A, gain 64 (27 pulses).
    A64,
}

impl Gain {
    /// [-] PD_SCK pulses after the 24 data bits that select this gain for the next conversion.
    pub const fn extra_pulses(self) -> u8 {
        match self {
            Gain::A128 => 1,
            Gain::B32 => 2,
            Gain::A64 => 3,
        }
    }
}

/// Errors of the load-cell driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<DoutE, SckE, ClockE> {
    /// DOUT pin error.
    Dout(DoutE),
    /// PD_SCK pin error.
    Sck(SckE),
    /// The clock that stamps samples failed.
    Clock(ClockE),
    /// DOUT did not fall (no conversion ready) within the configured polls.
    Timeout,
    /// A reading used for tare or calibration was clipped at full scale.
    Saturated,
    /// An argument was out of range (sample count, known load, resulting scale).
    OutOfRange,
}

impl<DoutE, SckE, ClockE> crate::Error for Error<DoutE, SckE, ClockE>
where
    DoutE: core::fmt::Debug,
    SckE: core::fmt::Debug,
    ClockE: crate::Error,
{
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Dout(_) | Error::Sck(_) => ErrorKind::Comm,
            Error::Clock(e) => e.kind(),
            Error::Timeout => ErrorKind::Timeout,
            Error::Saturated => ErrorKind::InvalidData,
            Error::OutOfRange => ErrorKind::OutOfRange,
        }
    }
}

/// Configuration of the load cell, checked by [`LoadCell::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadCellConfig {
    /// [-] channel and gain for the conversions the driver uses
    pub gain: Gain,
    /// [counts/N] scale: ADC counts per newton of tension (sign follows the bridge wiring)
    pub counts_per_newton: f32,
    /// [counts] reading at zero tension (tare)
    pub offset_counts: i32,
    /// [µs] wait between two looks at DOUT while waiting for a conversion
    pub ready_poll_interval_us: u32,
    /// [-] looks at DOUT before giving up with `Timeout`
    pub ready_timeout_polls: u32,
    /// [µs] PD_SCK high and low time, 1–50 µs
    pub sck_half_period_us: u32,
}

impl LoadCellConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "counts_per_newton",
            self.counts_per_newton.is_finite() && self.counts_per_newton != 0.0,
            "must be finite and non-zero",
        )?;
        check(
            "offset_counts",
            (CODE_NEGATIVE_FULL_SCALE..=CODE_POSITIVE_FULL_SCALE).contains(&self.offset_counts),
            "must be a 24-bit two's complement code",
        )?;
        check(
            "ready_poll_interval_us",
            self.ready_poll_interval_us > 0,
            "must be > 0",
        )?;
        check(
            "ready_timeout_polls",
            self.ready_timeout_polls > 0,
            "must be > 0",
        )?;
        check(
            "sck_half_period_us",
            (1..=MAX_HALF_PERIOD_US).contains(&self.sck_half_period_us),
            "must be 1..=50 (PD_SCK high > 60 us powers the chip down)",
        )?;
        Ok(())
    }
}

/// [counts] sign-extend a 24-bit two's complement code.
pub const fn sign_extend_24(raw: u32) -> i32 {
    ((raw << 8) as i32) >> 8
}

/// HX711-class load cell over a DOUT input, a PD_SCK output, a delay and a clock.
#[derive(Debug)]
pub struct LoadCell<DOUT, SCK, D, C> {
    dout: DOUT,
    sck: SCK,
    delay: D,
    clock: C,
    config: LoadCellConfig,
    /// [-] gain the chip will use for its next conversion; `None` when unknown (the MCU may
    /// have restarted without the chip, or a frame was cut short)
    next_gain: Option<Gain>,
}

/// The error type of a [`LoadCell`] over these peripherals.
pub type CellError<DOUT, SCK, C> = Error<
    <DOUT as embedded_hal::digital::ErrorType>::Error,
    <SCK as embedded_hal::digital::ErrorType>::Error,
    <C as crate::ErrorType>::Error,
>;

impl<DOUT, SCK, D, C> LoadCell<DOUT, SCK, D, C>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
{
    /// Build the driver. Checks `config`; touches no hardware.
    ///
    /// The chip's gain is taken as unknown until [`LoadCell::reset`] or the first read, which
    /// then spends one conversion to program it.
    pub fn new(
        dout: DOUT,
        sck: SCK,
        delay: D,
        clock: C,
        config: LoadCellConfig,
    ) -> Result<Self, Rejected<(DOUT, SCK, D, C)>> {
        if let Err(error) = config.validate() {
            return Err(Rejected {
                error,
                parts: (dout, sck, delay, clock),
            });
        }
        Ok(Self {
            dout,
            sck,
            delay,
            clock,
            config,
            next_gain: None,
        })
    }

    /// Give the peripherals back.
    pub fn destroy(self) -> (DOUT, SCK, D, C) {
        (self.dout, self.sck, self.delay, self.clock)
    }

    /// Power-cycle the chip through PD_SCK (high for > 60 µs, then low): it restarts on
    /// channel A, gain 128, so the driver knows its state again.
    pub fn reset(&mut self) -> Result<(), CellError<DOUT, SCK, C>> {
        self.next_gain = None;
        self.sck.set_high().map_err(Error::Sck)?;
        self.delay.delay_us(POWER_DOWN_US);
        self.sck.set_low().map_err(Error::Sck)?;
        self.next_gain = Some(Gain::A128);
        Ok(())
    }

    /// Select the channel and gain used from now on (takes effect from the next read).
    pub fn set_gain(&mut self, gain: Gain) {
        self.config.gain = gain;
    }

    /// [-] the configured channel and gain.
    pub fn gain(&self) -> Gain {
        self.config.gain
    }

    /// [counts] the tare offset in use.
    pub fn offset_counts(&self) -> i32 {
        self.config.offset_counts
    }

    /// [counts/N] the scale in use.
    pub fn counts_per_newton(&self) -> f32 {
        self.config.counts_per_newton
    }

    /// One conversion at the configured gain: `(code [counts], t_us [µs])`.
    ///
    /// If the chip is not known to be on that gain, one conversion is read and dropped
    /// first, because the pulse count only programs the conversion after the one read.
    pub fn read_counts(&mut self) -> Result<(i32, u64), CellError<DOUT, SCK, C>> {
        if self.next_gain != Some(self.config.gain) {
            self.read_frame()?;
        }
        self.read_frame()
    }

    /// Set the tare offset to the mean of `samples` (1–1000) readings at no load.
    pub fn tare(&mut self, samples: u16) -> Result<i32, CellError<DOUT, SCK, C>> {
        let mean = self.mean_counts(samples)?;
        self.config.offset_counts = mean;
        Ok(mean)
    }

    /// Set the scale from the mean of `samples` (1–1000) readings under `known_load_n` [N]
    /// (after [`LoadCell::tare`]); returns the new scale [counts/N].
    pub fn calibrate(
        &mut self,
        known_load_n: f32,
        samples: u16,
    ) -> Result<f32, CellError<DOUT, SCK, C>> {
        if !(known_load_n.is_finite() && known_load_n > 0.0) {
            return Err(Error::OutOfRange);
        }
        let mean = self.mean_counts(samples)?;
        let span_counts = i64::from(mean) - i64::from(self.config.offset_counts);
        // No span: the load did not reach the bridge; a zero scale would divide by zero later.
        if span_counts == 0 {
            return Err(Error::OutOfRange);
        }
        let scale = span_counts as f32 / known_load_n;
        self.config.counts_per_newton = scale;
        Ok(scale)
    }

    fn mean_counts(&mut self, samples: u16) -> Result<i32, CellError<DOUT, SCK, C>> {
        if !(1..=1000).contains(&samples) {
            return Err(Error::OutOfRange);
        }
        let mut sum: i64 = 0;
        for _ in 0..samples {
            let (code, _) = self.read_counts()?;
            if is_clipped(code) {
                return Err(Error::Saturated);
            }
            sum += i64::from(code);
        }
        // Round to nearest, half away from zero.
        let n = i64::from(samples);
        let mean = if sum >= 0 {
            (sum + n / 2) / n
        } else {
            (sum - n / 2) / n
        };
        Ok(mean as i32)
    }

    /// Wait for DOUT low, then clock out 24 bits and the gain pulses.
    fn read_frame(&mut self) -> Result<(i32, u64), CellError<DOUT, SCK, C>> {
        self.wait_ready()?;
        let t_us = self.clock.now_us().map_err(Error::Clock)?;
        // A cut frame leaves the chip's next gain unknown until a full frame completes.
        self.next_gain = None;
        match self.shift_frame() {
            Ok(raw) => {
                self.next_gain = Some(self.config.gain);
                Ok((sign_extend_24(raw), t_us))
            }
            Err(e) => {
                // Never leave PD_SCK high: 60 µs of it powers the chip down.
                let _ = self.sck.set_low();
                Err(e)
            }
        }
    }

    fn shift_frame(&mut self) -> Result<u32, CellError<DOUT, SCK, C>> {
        let half_us = self.config.sck_half_period_us;
        let mut raw: u32 = 0;
        for _ in 0..24 {
            self.sck.set_high().map_err(Error::Sck)?;
            self.delay.delay_us(half_us);
            // The bit is valid 0.1 µs after the rising edge: sample while PD_SCK is high.
            let bit = self.dout.is_high().map_err(Error::Dout)?;
            self.sck.set_low().map_err(Error::Sck)?;
            self.delay.delay_us(half_us);
            raw = (raw << 1) | u32::from(bit);
        }
        for _ in 0..self.config.gain.extra_pulses() {
            self.sck.set_high().map_err(Error::Sck)?;
            self.delay.delay_us(half_us);
            self.sck.set_low().map_err(Error::Sck)?;
            self.delay.delay_us(half_us);
        }
        Ok(raw)
    }

    fn wait_ready(&mut self) -> Result<(), CellError<DOUT, SCK, C>> {
        for _ in 0..self.config.ready_timeout_polls {
            if self.dout.is_low().map_err(Error::Dout)? {
                return Ok(());
            }
            self.delay.delay_us(self.config.ready_poll_interval_us);
        }
        Err(Error::Timeout)
    }
}

/// [-] the code is one of the two clipping codes.
fn is_clipped(code: i32) -> bool {
    code == CODE_POSITIVE_FULL_SCALE || code == CODE_NEGATIVE_FULL_SCALE
}

impl<DOUT, SCK, D, C> crate::ErrorType for LoadCell<DOUT, SCK, D, C>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
{
    type Error = CellError<DOUT, SCK, C>;
}

impl<DOUT, SCK, D, C> crate::TensionSensor for LoadCell<DOUT, SCK, D, C>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
{
    /// One conversion, scaled. A clipped code gives `valid = false` (the true tension is
    /// somewhere beyond full scale). The value is reported as measured, small negative
    /// readings included: clamping at zero would hide a tare drift.
    fn read_tension(&mut self) -> Result<TensionSample, Self::Error> {
        let (code, t_us) = self.read_counts()?;
        let span_counts = i64::from(code) - i64::from(self.config.offset_counts);
        Ok(TensionSample {
            t_us,
            tension_n: span_counts as f32 / self.config.counts_per_newton,
            valid: !is_clipped(code),
        })
    }
}
