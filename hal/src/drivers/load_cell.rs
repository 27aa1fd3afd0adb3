//! Tether load cell through an HX711-class 24-bit bridge ADC on a two-wire serial link.
//!
//! # Protocol (Avia HX711 datasheet, "Serial Interface", Fig. 2 and its timing table)
//!
//! - DOUT high: no conversion ready; DOUT falls when one is. PD_SCK idles low.
//! - Each rising edge of PD_SCK shifts out one bit on DOUT, MSB first, 24 bits of two's
//!   complement; the bit is valid 0.1 µs (T2) after the edge. DOUT falling edge to the first
//!   rising edge: at least 0.1 µs (T1). PD_SCK high time 0.2–50 µs (T3), low time at least
//!   0.2 µs (T4).
//! - 1, 2 or 3 further pulses (25, 26, 27 in total) select the input and gain of the
//!   **next** conversion: 25 → channel A, gain 128; 26 → channel B, gain 32;
//!   27 → channel A, gain 64. The 25th pulse pulls DOUT back high.
//! - Out-of-range inputs clip to `0x7FFFFF` (positive) or `0x800000` (negative).
//! - PD_SCK high for more than 60 µs powers the chip down; back low, it resets to channel A,
//!   gain 128 (Fig. 3).
//! - Output settling after power-up, reset, channel or gain change: 400 ms at 10 SPS,
//!   50 ms at 80 SPS (electrical characteristics table); the RATE pin sets the data rate.
//!
//! # Servicing: no wait for the converter
//! [`LoadCell::poll`] (and [`crate::TensionSensor::read_tension`], which calls it) looks at
//! DOUT once; only when a conversion is ready does it clock the frame out (about 60 µs at
//! the default 1 µs phases). Otherwise it returns at once and `read_tension` gives the last
//! sample with its own (old) timestamp, as the sensor traits require. A reset is a
//! power-down spread over two calls (PD_SCK high at one, low at a later one at least
//! 100 µs on), so it never waits either. Call `poll` at least at the data rate (10 or
//! 80 Hz); the sample's timestamp is the time `poll` saw DOUT low, at most one call after
//! the conversion ended.
//!
//! Each PD_SCK high phase runs inside an [`InterruptFree`] section, so no interrupt can
//! stretch it toward the 60 µs power-down; the low phases are not masked.

use core::fmt;

use embedded_hal::{
    delay::DelayNs,
    digital::{InputPin, OutputPin},
};

use super::{InterruptFree, Rejected};
use crate::clock::Clock;
use crate::error::ErrorKind;
use crate::field::require;
use crate::field::FieldError;
use crate::types::TensionSample;

/// [counts] positive clipping code.
pub const CODE_POSITIVE_FULL_SCALE: i32 = 0x7F_FFFF;
/// [counts] negative clipping code (0x800000 sign-extended).
pub const CODE_NEGATIVE_FULL_SCALE: i32 = -0x80_0000;
/// [µs] PD_SCK high time of a reset: the datasheet's power-down needs more than 60 µs.
pub const POWER_DOWN_US: u64 = 100;
/// [ns] DOUT falling edge to the first PD_SCK rising edge: datasheet T1 ≥ 0.1 µs, doubled.
pub const READY_TO_SCK_NS: u32 = 200;
/// [ns] shortest PD_SCK high or low phase accepted (datasheet T3, T4 ≥ 0.2 µs).
pub const MIN_PHASE_NS: u32 = 200;
/// [ns] longest PD_SCK high or low phase accepted: well below the datasheet's 50 µs
/// maximum high time, leaving room for the pin operations inside the phase.
pub const MAX_PHASE_NS: u32 = 20_000;
/// [-] conversion periods without a conversion before the driver reports `Timeout` (the
/// on-chip oscillator's rate is only nominal).
pub const TIMEOUT_PERIODS: u64 = 3;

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

/// The output data rate, set by the RATE pin (hard-wired on the board).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataRate {
    /// RATE low: 10 samples per second.
    Sps10,
    /// RATE high: 80 samples per second.
    Sps80,
}

impl DataRate {
    /// [µs] nominal conversion period.
    pub const fn period_us(self) -> u64 {
        match self {
            DataRate::Sps10 => 100_000,
            DataRate::Sps80 => 12_500,
        }
    }

    /// [µs] output settling time after power-up, reset, channel or gain change.
    pub const fn settling_us(self) -> u64 {
        match self {
            DataRate::Sps10 => 400_000,
            DataRate::Sps80 => 50_000,
        }
    }

    /// [µs] time without a conversion after which the driver reports `Timeout`.
    pub const fn timeout_us(self) -> u64 {
        TIMEOUT_PERIODS * self.period_us()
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
    /// A configuration field was refused.
    Config(FieldError),
    /// No conversion for `TIMEOUT_PERIODS` conversion periods (a reset was started).
    Timeout,
    /// DOUT was still low after the frame's last pulse: the chip and the driver disagree
    /// about the frame (a reset was started).
    BadFrame,
    /// No sample has been accepted yet (start-up, reset, settling).
    NotReady,
    /// A reading used for tare or calibration was clipped at full scale.
    Saturated,
    /// An argument was out of range (sample count, known load, resulting scale).
    OutOfRange,
}

impl<DoutE, SckE, ClockE> fmt::Display for Error<DoutE, SckE, ClockE>
where
    DoutE: fmt::Debug,
    SckE: fmt::Debug,
    ClockE: fmt::Debug,
{
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Dout(e) => write!(f, "HX711 DOUT pin error: {e:?}"),
            Error::Sck(e) => write!(f, "HX711 PD_SCK pin error: {e:?}"),
            Error::Clock(e) => write!(f, "load cell clock error: {e:?}"),
            Error::Config(e) => write!(f, "load cell configuration: {e}"),
            Error::Timeout => write!(f, "HX711 conversion overdue"),
            Error::BadFrame => write!(f, "HX711 DOUT low after the last pulse"),
            Error::NotReady => write!(f, "no load cell sample yet"),
            Error::Saturated => write!(f, "load cell reading clipped"),
            Error::OutOfRange => write!(f, "load cell argument out of range"),
        }
    }
}

impl<DoutE, SckE, ClockE> core::error::Error for Error<DoutE, SckE, ClockE>
where
    DoutE: fmt::Debug,
    SckE: fmt::Debug,
    ClockE: fmt::Debug,
{
}

impl<DoutE, SckE, ClockE> crate::error::Error for Error<DoutE, SckE, ClockE>
where
    DoutE: fmt::Debug,
    SckE: fmt::Debug,
    ClockE: crate::error::Error,
{
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Dout(_) | Error::Sck(_) => ErrorKind::Comm,
            Error::Clock(e) => e.kind(),
            Error::Config(_) | Error::OutOfRange => ErrorKind::OutOfRange,
            Error::Timeout => ErrorKind::Timeout,
            Error::BadFrame | Error::Saturated => ErrorKind::InvalidData,
            Error::NotReady => ErrorKind::NotReady,
        }
    }
}

/// Configuration of the load cell, checked by [`LoadCell::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadCellConfig {
    /// [-] channel and gain for the conversions the driver uses
    pub gain: Gain,
    /// [-] the data rate the RATE pin selects
    pub data_rate: DataRate,
    /// [counts/N] scale: ADC counts per newton of tension (sign follows the bridge wiring)
    pub counts_per_newton: f32,
    /// [counts] reading at zero tension (tare)
    pub offset_counts: i32,
    /// [ns] PD_SCK high time, 200–20000 (datasheet 0.2–50 µs, typical 1 µs)
    pub sck_high_ns: u32,
    /// [ns] PD_SCK low time, 200–20000 (datasheet at least 0.2 µs, typical 1 µs)
    pub sck_low_ns: u32,
}

impl Default for LoadCellConfig {
    /// Uncalibrated (1 count per newton, no tare), channel A gain 128, 10 SPS, the
    /// datasheet's typical 1 µs phases.
    fn default() -> Self {
        Self {
            gain: Gain::A128,
            data_rate: DataRate::Sps10,
            counts_per_newton: 1.0,
            offset_counts: 0,
            sck_high_ns: 1_000,
            sck_low_ns: 1_000,
        }
    }
}

impl LoadCellConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        require(
            "counts_per_newton",
            self.counts_per_newton.is_finite() && self.counts_per_newton != 0.0,
            "must be finite and non-zero",
        )?;
        require(
            "offset_counts",
            (CODE_NEGATIVE_FULL_SCALE..=CODE_POSITIVE_FULL_SCALE).contains(&self.offset_counts),
            "must be a 24-bit two's complement code",
        )?;
        let phase = |x: u32| (MIN_PHASE_NS..=MAX_PHASE_NS).contains(&x);
        require(
            "sck_high_ns",
            phase(self.sck_high_ns),
            "must be 200..=20000 (datasheet T3 0.2-50 us; 60 us powers the chip down)",
        )?;
        require(
            "sck_low_ns",
            phase(self.sck_low_ns),
            "must be 200..=20000 (datasheet T4 >= 0.2 us)",
        )
    }
}

/// [counts] sign-extend a 24-bit two's complement code.
pub const fn sign_extend_24(raw: u32) -> i32 {
    ((raw << 8) as i32) >> 8
}

/// [-] the code is one of the two clipping codes.
pub const fn is_clipped(code: i32) -> bool {
    code == CODE_POSITIVE_FULL_SCALE || code == CODE_NEGATIVE_FULL_SCALE
}

/// Where the chip is, as far as the driver knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Its state is unknown (start-up, a cut or bad frame): a reset comes next.
    ResetPending,
    /// PD_SCK went high at this time [µs]: the chip is powering down.
    PoweringDown { since_us: u64 },
    /// Converting.
    Running,
}

/// One conversion the driver accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Conversion {
    /// [counts] sign-extended code
    pub code: i32,
    /// [µs] the time `poll` saw the conversion ready
    pub t_us: u64,
}

/// HX711-class load cell over a DOUT input, a PD_SCK output, a delay, a clock and an
/// interrupt mask for the PD_SCK high phases.
///
/// Wired to `embedded-hal-mock` pins at 80 SPS: the reset (PD_SCK high, then low 100 µs
/// later), a conversion inside the 50 ms settling time (read, and dropped), a look at DOUT
/// high after it, then the first conversion that counts, scaled by the tare and the scale:
///
/// ```
/// use std::{cell::Cell, convert::Infallible, rc::Rc};
/// use embedded_hal_mock::eh1::delay::NoopDelay;
/// use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as PinTx};
/// use tst_hal::drivers::load_cell::{DataRate, LoadCell, LoadCellConfig};
/// use tst_hal::drivers::InterruptFree;
/// use tst_hal::TensionSensor;
///
/// /// the board's microsecond clock, set by the test
/// #[derive(Clone)]
/// struct Clock(Rc<Cell<u64>>);
/// impl tst_hal::ErrorType for Clock {
///     type Error = Infallible;
/// }
/// impl tst_hal::Clock for Clock {
///     fn now_us(&mut self) -> Result<u64, Infallible> {
///         Ok(self.0.get())
///     }
/// }
/// /// no interrupts on the host
/// struct NoMask;
/// impl InterruptFree for NoMask {
///     fn run<R>(&mut self, f: impl FnOnce() -> R) -> R {
///         f()
///     }
/// }
///
/// let level = |high: bool| if high { State::High } else { State::Low };
/// // DOUT during one frame: ready (low), 24 data bits MSB first, high again after pulse 25
/// let dout_frame = |code: u32| {
///     let mut t = vec![PinTx::get(State::Low)];
///     t.extend((0..24).rev().map(|i| PinTx::get(level(code >> i & 1 == 1))));
///     t.push(PinTx::get(State::High));
///     t
/// };
/// // PD_SCK during one frame: 25 pulses (channel A, gain 128 next)
/// let sck_frame = || {
///     (0..25).flat_map(|_| [PinTx::set(State::High), PinTx::set(State::Low)]).collect::<Vec<_>>()
/// };
/// let mut sck = PinMock::new(
///     &[
///         vec![PinTx::set(State::Low)],  // new: PD_SCK low
///         vec![PinTx::set(State::High)], // reset: power down...
///         vec![PinTx::set(State::Low)],  // ...and back, 100 µs later
///         sck_frame(),                   // a conversion inside the settling time
///         sck_frame(),                   // the first one that counts
///     ]
///     .concat(),
/// );
/// let mut dout = PinMock::new(
///     &[dout_frame(0x00_2000), vec![PinTx::get(State::High)], dout_frame(0x00_1000)].concat(),
/// );
///
/// let now = Rc::new(Cell::new(0));
/// let config = LoadCellConfig {
///     data_rate: DataRate::Sps80,
///     counts_per_newton: 100.0,
///     offset_counts: 96,
///     ..LoadCellConfig::default()
/// };
/// let mut cell =
///     LoadCell::new(dout.clone(), sck.clone(), NoopDelay::new(), Clock(now.clone()), NoMask, config)
///         .map_err(|r| r.error)?;
/// for t_us in [0, 100, 30_000, 55_000] {
///     now.set(t_us);
///     assert_eq!(cell.poll()?, None); // reset, settling: nothing to pass on yet
/// }
/// now.set(60_000);
/// let sample = cell.read_tension()?;
/// assert_eq!((sample.t_us, sample.valid), (60_000, true));
/// assert_eq!(sample.tension_n, (4096.0 - 96.0) / 100.0);
/// sck.done();
/// dout.done();
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct LoadCell<DOUT, SCK, D, C, M> {
    dout: DOUT,
    sck: SCK,
    delay: D,
    clock: C,
    mask: M,
    config: LoadCellConfig,
    phase: Phase,
    /// [-] gain the chip applies to the conversion it is making now
    chip_gain: Gain,
    /// [µs] conversions that may have ended before this time are dropped (settling)
    valid_after_us: u64,
    /// [µs] the next conversion cannot have ended before this time (the last frame, or
    /// the last look that found DOUT high)
    earliest_end_us: u64,
    /// [µs] a conversion must be seen by this time, or `Timeout`
    deadline_us: u64,
    last: Option<Conversion>,
}

/// The error type of a [`LoadCell`] over these peripherals.
pub type CellError<DOUT, SCK, C> = Error<
    <DOUT as embedded_hal::digital::ErrorType>::Error,
    <SCK as embedded_hal::digital::ErrorType>::Error,
    <C as crate::error::ErrorType>::Error,
>;

/// The peripherals of a load cell: `(dout, sck, delay, clock, mask)`.
pub type CellParts<DOUT, SCK, D, C, M> = (DOUT, SCK, D, C, M);

/// A refused [`LoadCell::new`]: the error and the peripherals.
pub type CellRejected<DOUT, SCK, D, C, M> =
    Rejected<CellParts<DOUT, SCK, D, C, M>, CellError<DOUT, SCK, C>>;

impl<DOUT, SCK, D, C, M> LoadCell<DOUT, SCK, D, C, M>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
    M: InterruptFree,
{
    /// Build the driver: checks `config` and drives PD_SCK low (the chip's normal state).
    /// The chip's state is unknown (the MCU may have restarted mid-frame), so the first
    /// [`LoadCell::poll`] starts a reset; samples come after it and the settling time.
    ///
    /// On a bad field or a failing PD_SCK the peripherals come back in [`Rejected`].
    pub fn new(
        dout: DOUT,
        mut sck: SCK,
        delay: D,
        clock: C,
        mask: M,
        config: LoadCellConfig,
    ) -> Result<Self, CellRejected<DOUT, SCK, D, C, M>> {
        let checked = config
            .validate()
            .map_err(Error::Config)
            .and_then(|()| sck.set_low().map_err(Error::Sck));
        if let Err(error) = checked {
            return Err(Rejected {
                error,
                parts: (dout, sck, delay, clock, mask),
            });
        }
        Ok(Self {
            dout,
            sck,
            delay,
            clock,
            mask,
            config,
            phase: Phase::ResetPending,
            chip_gain: Gain::A128,
            valid_after_us: 0,
            earliest_end_us: 0,
            deadline_us: 0,
            last: None,
        })
    }

    /// Give the peripherals back.
    pub fn destroy(self) -> CellParts<DOUT, SCK, D, C, M> {
        (self.dout, self.sck, self.delay, self.clock, self.mask)
    }

    /// Reset the chip through PD_SCK (power down, then back): it restarts on channel A,
    /// gain 128. Non-blocking: PD_SCK goes high at the next [`LoadCell::poll`] and low at a
    /// later one, at least [`POWER_DOWN_US`] on.
    pub fn reset(&mut self) {
        self.phase = Phase::ResetPending;
    }

    /// Select the channel and gain used from now on: the next frame programs it, and the
    /// conversions of the settling time after that frame are dropped.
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

    /// The last accepted conversion, if any.
    pub fn last_conversion(&self) -> Option<Conversion> {
        self.last
    }

    /// Service the chip once, without waiting: advance a reset, or read the conversion if
    /// one is ready. Returns the conversion accepted by this call, if any (conversions at
    /// a gain other than the configured one, or inside the settling time, are dropped).
    ///
    /// A cut or bad frame and an overdue conversion start a reset.
    pub fn poll(&mut self) -> Result<Option<Conversion>, CellError<DOUT, SCK, C>> {
        let now_us = self.clock.now_us().map_err(Error::Clock)?;
        match self.phase {
            Phase::ResetPending => {
                self.sck.set_high().map_err(Error::Sck)?;
                self.phase = Phase::PoweringDown { since_us: now_us };
                return Ok(None);
            }
            Phase::PoweringDown { since_us } => {
                if now_us < since_us + POWER_DOWN_US {
                    return Ok(None);
                }
                self.sck.set_low().map_err(Error::Sck)?;
                self.phase = Phase::Running;
                self.chip_gain = Gain::A128;
                let rate = self.config.data_rate;
                self.valid_after_us = now_us + rate.settling_us();
                self.earliest_end_us = now_us;
                self.deadline_us = now_us + rate.period_us() + rate.timeout_us();
                return Ok(None);
            }
            Phase::Running => {}
        }
        if self.dout.is_high().map_err(Error::Dout)? {
            self.earliest_end_us = now_us;
            if now_us > self.deadline_us {
                self.phase = Phase::ResetPending;
                return Err(Error::Timeout);
            }
            return Ok(None);
        }
        let raw = match self.shift_frame() {
            Ok(raw) => raw,
            Err(e) => {
                // A cut frame: never leave PD_SCK high, and the pulse count is unknown.
                let _ = self.sck.set_low();
                self.phase = Phase::ResetPending;
                return Err(e);
            }
        };
        let end_us = self.clock.now_us().map_err(Error::Clock)?;
        // This conversion ended somewhere after `ended_after` and before `now_us`.
        let ended_after = self.earliest_end_us;
        self.earliest_end_us = end_us;
        let made_at = self.chip_gain;
        let wanted = self.config.gain;
        self.chip_gain = wanted;
        let rate = self.config.data_rate;
        self.deadline_us = now_us + rate.timeout_us();
        if made_at != wanted {
            // This frame programmed a new gain: its output settles from the frame's end.
            self.valid_after_us = self.valid_after_us.max(end_us + rate.settling_us());
            return Ok(None);
        }
        // Only a conversion known to have ended after the settling time is kept.
        if ended_after < self.valid_after_us {
            return Ok(None);
        }
        let conversion = Conversion {
            code: sign_extend_24(raw),
            t_us: now_us,
        };
        self.last = Some(conversion);
        Ok(Some(conversion))
    }

    /// [N] tension of a code with the current tare and scale.
    pub fn tension_n(&self, code: i32) -> f32 {
        let span_counts = i64::from(code) - i64::from(self.config.offset_counts);
        span_counts as f32 / self.config.counts_per_newton
    }

    /// Set the tare offset to `mean_counts` [counts], e.g. the [`Averager`] of conversions
    /// at no load.
    pub fn tare(&mut self, mean_counts: i32) -> Result<(), CellError<DOUT, SCK, C>> {
        if is_clipped(mean_counts) {
            return Err(Error::Saturated);
        }
        if !(CODE_NEGATIVE_FULL_SCALE..=CODE_POSITIVE_FULL_SCALE).contains(&mean_counts) {
            return Err(Error::OutOfRange);
        }
        self.config.offset_counts = mean_counts;
        Ok(())
    }

    /// Set the scale from `mean_counts` [counts] measured under `known_load_n` [N] (after
    /// [`LoadCell::tare`]); returns the new scale [counts/N].
    pub fn calibrate(
        &mut self,
        mean_counts: i32,
        known_load_n: f32,
    ) -> Result<f32, CellError<DOUT, SCK, C>> {
        if !(known_load_n.is_finite() && known_load_n > 0.0) {
            return Err(Error::OutOfRange);
        }
        if is_clipped(mean_counts) {
            return Err(Error::Saturated);
        }
        let span_counts = i64::from(mean_counts) - i64::from(self.config.offset_counts);
        // No span: the load did not reach the bridge; a zero scale would divide by zero later.
        if span_counts == 0 {
            return Err(Error::OutOfRange);
        }
        let scale = span_counts as f32 / known_load_n;
        self.config.counts_per_newton = scale;
        Ok(scale)
    }

    /// Clock out 24 bits and the gain pulses, then check that DOUT went back high.
    fn shift_frame(&mut self) -> Result<u32, CellError<DOUT, SCK, C>> {
        self.delay.delay_ns(READY_TO_SCK_NS);
        let mut raw: u32 = 0;
        for _ in 0..24 {
            let bit = self.pulse(true)?;
            raw = (raw << 1) | u32::from(bit);
        }
        for _ in 0..self.config.gain.extra_pulses() {
            self.pulse(false)?;
        }
        // The 25th pulse pulls DOUT high; low now means the chip saw another frame.
        if self.dout.is_low().map_err(Error::Dout)? {
            return Err(Error::BadFrame);
        }
        Ok(raw)
    }

    /// One PD_SCK pulse; the high phase (with the DOUT sample, valid 0.1 µs after the
    /// rising edge) inside the interrupt mask.
    fn pulse(&mut self, sample: bool) -> Result<bool, CellError<DOUT, SCK, C>> {
        let high_ns = self.config.sck_high_ns;
        let (sck, dout, delay) = (&mut self.sck, &mut self.dout, &mut self.delay);
        let result = self.mask.run(|| {
            sck.set_high().map_err(Error::Sck)?;
            delay.delay_ns(high_ns);
            let bit = if sample {
                dout.is_high().map_err(Error::Dout)
            } else {
                Ok(false)
            };
            // End the high phase even after a DOUT error.
            let low = sck.set_low().map_err(Error::Sck);
            let bit = bit?;
            low?;
            Ok(bit)
        });
        self.delay.delay_ns(self.config.sck_low_ns);
        result
    }
}

/// Rounded mean of a fixed number of conversions, for tare and calibration: feed it the
/// conversions [`LoadCell::poll`] returns, tick by tick; clipped codes are refused.
///
/// ```
/// use tst_hal::drivers::load_cell::{sign_extend_24, Averager, CODE_POSITIVE_FULL_SCALE};
///
/// assert_eq!(sign_extend_24(0xFF_FFFE), -2); // 24-bit two's complement
/// let mut tare = Averager::new(3).unwrap();
/// assert_eq!(tare.push(100), Ok(None));
/// assert_eq!(tare.push(-3), Ok(None));
/// assert_eq!(tare.push(sign_extend_24(0xFF_FFFE)), Ok(Some(32))); // (100 - 3 - 2) / 3
/// assert_eq!(tare.push(CODE_POSITIVE_FULL_SCALE), Err(())); // clipped: refused
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Averager {
    wanted: u16,
    count: u16,
    sum: i64,
}

impl Averager {
    /// An averager of `samples` (1–1000) conversions, or `None` outside that range.
    pub fn new(samples: u16) -> Option<Self> {
        (1..=1000).contains(&samples).then_some(Self {
            wanted: samples,
            count: 0,
            sum: 0,
        })
    }

    /// Add `code` [counts]; the mean once `samples` have been added. `Err(())` for a clipped
    /// code (the true load is beyond full scale).
    #[allow(clippy::result_unit_err)]
    pub fn push(&mut self, code: i32) -> Result<Option<i32>, ()> {
        if is_clipped(code) {
            return Err(());
        }
        if self.count >= self.wanted {
            return Ok(Some(self.mean()));
        }
        self.sum += i64::from(code);
        self.count += 1;
        Ok((self.count == self.wanted).then(|| self.mean()))
    }

    /// Round to nearest, half away from zero.
    fn mean(&self) -> i32 {
        let n = i64::from(self.count.max(1));
        let m = if self.sum >= 0 {
            (self.sum + n / 2) / n
        } else {
            (self.sum - n / 2) / n
        };
        m as i32
    }
}

impl<DOUT, SCK, D, C, M> crate::error::ErrorType for LoadCell<DOUT, SCK, D, C, M>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
    M: InterruptFree,
{
    type Error = CellError<DOUT, SCK, C>;
}

impl<DOUT, SCK, D, C, M> crate::sensors::TensionSensor for LoadCell<DOUT, SCK, D, C, M>
where
    DOUT: InputPin,
    SCK: OutputPin,
    D: DelayNs,
    C: Clock,
    M: InterruptFree,
{
    /// [`LoadCell::poll`], then the last accepted conversion, scaled, with its own
    /// timestamp (old when no new conversion was ready: the reader judges staleness).
    /// A clipped code gives `valid = false`. The value is reported as measured, small
    /// negative readings included: clamping at zero would hide a tare drift.
    fn read_tension(&mut self) -> Result<TensionSample, Self::Error> {
        self.poll()?;
        let last = self.last.ok_or(Error::NotReady)?;
        Ok(TensionSample {
            t_us: last.t_us,
            tension_n: self.tension_n(last.code),
            valid: !is_clipped(last.code),
        })
    }
}
