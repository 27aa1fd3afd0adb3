//! AS5047-class 14-bit magnetic rotary position sensor on SPI.
//!
//! # Frames (ams AS5047P datasheet, "SPI Interface"; SPI mode 1, 16-bit frames, MSB first)
//!
//! | bits | command frame (MOSI) | read data frame (MISO) |
//! |---|---|---|
//! | 15 | PARC: even parity over bits 14:0 | PARD: even parity over bits 14:0 |
//! | 14 | R/W: 1 = read | EF: an earlier command frame had an error |
//! | 13:0 | register address | register content |
//!
//! A read is pipelined: the register addressed by a command is latched when CSn rises and
//! comes back in the *next* frame, so every frame is its own SPI transaction. One sample is
//! three frames: "read DIAAGC", "read ANGLECOM" (answer: DIAAGC), "read NOP" (answer: the
//! angle). Reading the diagnostics with every angle costs one frame and gives two checks
//! for free: the magnet is in range (LF, COF, MAGH, MAGL) and MISO is not stuck (a live
//! chip never answers DIAAGC with `0x0000`, and no good answer is `0xFFFF`).
//!
//! EF stays set until ERRFL (0x0001) is read; on EF the driver reads it (`0x4001`, then
//! `0xC000`) and reports its bits.
//!
//! # CS timing
//! Every frame is `[DelayNs(tL), Transfer, DelayNs(tH)]` inside one [`SpiDevice`]
//! transaction (CSn low for all three), followed by a [`DelayNs`] of tCSn with CSn high, so
//! the datasheet's CSn-to-clock, clock-to-CSn and CSn high times hold whatever the SPI
//! peripheral does on its own.

use core::fmt;

use embedded_hal::{
    delay::DelayNs,
    spi::{Operation, SpiDevice},
};

use super::Rejected;
use crate::error::ErrorKind;
use crate::field::require;
use crate::field::FieldError;

/// [-] register NOP (reads 0x0000).
pub const REG_NOP: u16 = 0x0000;
/// [-] register ERRFL: bit 0 FRERR, bit 1 INVCOMM, bit 2 PARERR; cleared by reading it.
pub const REG_ERRFL: u16 = 0x0001;
/// [-] register DIAAGC: diagnostics and automatic gain control.
pub const REG_DIAAGC: u16 = 0x3FFC;
/// [-] register ANGLECOM: angle with dynamic angle error compensation.
pub const REG_ANGLECOM: u16 = 0x3FFF;
/// [counts] counts per turn (14 bit).
pub const COUNTS_PER_TURN: i32 = 16_384;

/// [ns] datasheet minimum CSn falling edge to first CLK rising edge (tL).
pub const MIN_CS_SETUP_NS: u32 = 350;
/// [ns] datasheet minimum CSn high time between two frames (tCSn).
pub const MIN_CS_HIGH_NS: u32 = 350;
/// [ns] datasheet minimum last CLK falling edge to CSn rising edge (tH = tclk/2 at 10 MHz).
pub const MIN_CS_HOLD_NS: u32 = 50;
/// [ns] longest CS delay accepted: keeps every wait in the read path shorter than a frame
/// at a slow clock.
pub const MAX_CS_DELAY_NS: u32 = 10_000;

const DATA_MASK: u16 = 0x3FFF;
const EF_BIT: u16 = 1 << 14;
/// [-] the ERRFL bits the chip defines; any other bit set means the answer is not ERRFL.
const ERRFL_BITS: u16 = 0x0007;

/// [-] the even-parity bit (0 or 1) that makes bits 15:0 of a frame even, given bits 14:0.
pub const fn parity_bit(frame: u16) -> u16 {
    ((frame & 0x7FFF).count_ones() & 1) as u16
}

/// [-] a command frame for register `address` (14 bit), read or write, with its parity bit.
pub const fn command_frame(address: u16, read: bool) -> u16 {
    let body = (address & DATA_MASK) | if read { EF_BIT } else { 0 };
    body | (parity_bit(body) << 15)
}

/// [-] command frame: read NOP.
pub const CMD_READ_NOP: u16 = command_frame(REG_NOP, true);
/// [-] command frame: read ERRFL.
pub const CMD_READ_ERRFL: u16 = command_frame(REG_ERRFL, true);
/// [-] command frame: read DIAAGC.
pub const CMD_READ_DIAAGC: u16 = command_frame(REG_DIAAGC, true);
/// [-] command frame: read ANGLECOM.
pub const CMD_READ_ANGLECOM: u16 = command_frame(REG_ANGLECOM, true);

/// The DIAAGC register, decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Diagnostics {
    /// [-] automatic gain control value, 0 (strong field) to 255 (weak field)
    pub agc: u8,
    /// [-] LF: the internal offset compensation loops have finished (false at start-up)
    pub offset_loop_ready: bool,
    /// [-] COF: CORDIC overflow, the angle is not valid
    pub cordic_overflow: bool,
    /// [-] MAGH: magnetic field too strong (AGC at 0)
    pub field_too_strong: bool,
    /// [-] MAGL: magnetic field too weak (AGC at 255)
    pub field_too_weak: bool,
}

impl Diagnostics {
    /// Decode the 14-bit DIAAGC content: AGC bits 7:0, LF bit 8, COF bit 9, MAGH bit 10,
    /// MAGL bit 11.
    pub const fn from_register(value: u16) -> Self {
        Self {
            agc: (value & 0xFF) as u8,
            offset_loop_ready: value & (1 << 8) != 0,
            cordic_overflow: value & (1 << 9) != 0,
            field_too_strong: value & (1 << 10) != 0,
            field_too_weak: value & (1 << 11) != 0,
        }
    }

    /// [-] the magnet is in range and the angle can be trusted.
    pub const fn healthy(&self) -> bool {
        self.offset_loop_ready
            && !self.cordic_overflow
            && !self.field_too_strong
            && !self.field_too_weak
    }
}

/// Errors of the AS5047 driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error<SpiE> {
    /// The SPI bus failed.
    Spi(SpiE),
    /// An answer frame failed its even-parity check.
    Parity,
    /// MISO answered all ones (`high`) or all zeros where a live chip cannot: the line is
    /// stuck or the chip is absent.
    BusStuck {
        /// [-] the level MISO is stuck at
        high: bool,
    },
    /// The chip raised EF (an earlier command frame was bad); `errfl` holds the ERRFL bits
    /// read to clear it (bit 0 FRERR, bit 1 INVCOMM, bit 2 PARERR).
    ErrorFlag {
        /// [-] ERRFL register content
        errfl: u16,
    },
    /// DIAAGC reports CORDIC overflow or the field out of range: the angle is not valid.
    Magnet(Diagnostics),
    /// DIAAGC reports the offset compensation still running (LF = 0), as after power-up.
    NotReady(Diagnostics),
}

impl<SpiE: fmt::Debug> fmt::Display for Error<SpiE> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Spi(e) => write!(f, "AS5047 SPI bus error: {e:?}"),
            Error::Parity => write!(f, "AS5047 answer failed its parity check"),
            Error::BusStuck { high } => {
                write!(
                    f,
                    "AS5047 MISO stuck {}",
                    if *high { "high" } else { "low" }
                )
            }
            Error::ErrorFlag { errfl } => write!(f, "AS5047 error flag, ERRFL = {errfl:#06x}"),
            Error::Magnet(d) => write!(f, "AS5047 magnet out of range: {d:?}"),
            Error::NotReady(_) => write!(f, "AS5047 offset compensation not finished"),
        }
    }
}

impl<SpiE: fmt::Debug> core::error::Error for Error<SpiE> {}

impl<SpiE: fmt::Debug> crate::error::Error for Error<SpiE> {
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Spi(_) | Error::BusStuck { .. } => ErrorKind::Comm,
            Error::Parity | Error::ErrorFlag { .. } => ErrorKind::InvalidData,
            Error::Magnet(_) => ErrorKind::DeviceFault,
            Error::NotReady(_) => ErrorKind::NotReady,
        }
    }
}

/// CS timing of the sensor, checked by [`As5047::new`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct As5047Config {
    /// [ns] CSn falling edge to the first clock edge (tL); at least 350, default 400
    pub cs_setup_ns: u32,
    /// [ns] last clock edge to CSn rising edge (tH); at least 50, default 100
    pub cs_hold_ns: u32,
    /// [ns] CSn high between two frames (tCSn); at least 350, default 400
    pub cs_high_ns: u32,
}

impl Default for As5047Config {
    /// The datasheet minimums with a margin for the SPI peripheral's own edges.
    fn default() -> Self {
        Self {
            cs_setup_ns: 400,
            cs_hold_ns: 100,
            cs_high_ns: 400,
        }
    }
}

impl As5047Config {
    /// Check every field against the datasheet; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        let within = |x: u32, min: u32| (min..=MAX_CS_DELAY_NS).contains(&x);
        require(
            "cs_setup_ns",
            within(self.cs_setup_ns, MIN_CS_SETUP_NS),
            "must be 350..=10000 (datasheet tL >= 350 ns)",
        )?;
        require(
            "cs_hold_ns",
            within(self.cs_hold_ns, MIN_CS_HOLD_NS),
            "must be 50..=10000 (datasheet tH >= tclk/2)",
        )?;
        require(
            "cs_high_ns",
            within(self.cs_high_ns, MIN_CS_HIGH_NS),
            "must be 350..=10000 (datasheet tCSn >= 350 ns)",
        )
    }
}

/// One good sample: the angle and the diagnostics read with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// [counts] compensated angle, 0..16384 per turn
    pub angle_counts: u16,
    /// [-] DIAAGC read in the same sequence
    pub diagnostics: Diagnostics,
}

/// AS5047-class sensor over an [`SpiDevice`] (which owns CSn) and a [`DelayNs`] for the
/// CSn high time.
#[derive(Debug)]
pub struct As5047<SPI, D> {
    spi: SPI,
    delay: D,
    config: As5047Config,
}

impl<SPI: SpiDevice, D: DelayNs> As5047<SPI, D> {
    /// Build the driver. Checks `config`; touches no hardware.
    ///
    /// ```
    /// # use embedded_hal_mock::eh1::{delay::NoopDelay, spi::Mock};
    /// use tst_hal::drivers::as5047::{As5047, As5047Config};
    /// let mut spi = Mock::<u8>::new(&[]);
    /// let sensor = As5047::new(spi.clone(), NoopDelay::new(), As5047Config::default());
    /// assert!(sensor.is_ok());
    /// spi.done();
    /// ```
    pub fn new(spi: SPI, delay: D, config: As5047Config) -> Result<Self, Rejected<(SPI, D)>> {
        match config.validate() {
            Ok(()) => Ok(Self { spi, delay, config }),
            Err(error) => Err(Rejected {
                error,
                parts: (spi, delay),
            }),
        }
    }

    /// Give the bus and the delay back.
    pub fn destroy(self) -> (SPI, D) {
        (self.spi, self.delay)
    }

    /// [-] the CS timing in use.
    pub fn config(&self) -> As5047Config {
        self.config
    }

    /// One sample: DIAAGC and ANGLECOM in three frames, every answer checked (stuck bus,
    /// parity, EF), then the diagnostics.
    ///
    /// On an `embedded-hal-mock` bus, every frame is its own transaction with the CS
    /// set-up and hold delays inside it and the CS high time after it; the angle comes back
    /// one frame after the command that asked for it:
    ///
    /// ```
    /// use embedded_hal_mock::eh1::delay::{CheckedDelay, Transaction as DelayTx};
    /// use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as SpiTx};
    /// use tst_hal::drivers::as5047::{
    ///     parity_bit, As5047, As5047Config, CMD_READ_ANGLECOM, CMD_READ_DIAAGC, CMD_READ_NOP,
    /// };
    ///
    /// let cfg = As5047Config::default(); // tL 400 ns, tH 100 ns, tCSn 400 ns
    /// // an answer frame: 14 data bits and the even-parity bit on top
    /// let answer = |data: u16| data | parity_bit(data) << 15;
    /// let frame = |mosi: u16, miso: u16| {
    ///     vec![
    ///         SpiTx::transaction_start(),
    ///         SpiTx::delay(cfg.cs_setup_ns),
    ///         SpiTx::transfer(mosi.to_be_bytes().to_vec(), miso.to_be_bytes().to_vec()),
    ///         SpiTx::delay(cfg.cs_hold_ns),
    ///         SpiTx::transaction_end(),
    ///     ]
    /// };
    /// let mut script = frame(CMD_READ_DIAAGC, 0x0000); // answer to an earlier command
    /// script.extend(frame(CMD_READ_ANGLECOM, answer(0x0180))); // DIAAGC: LF, AGC 128
    /// script.extend(frame(CMD_READ_NOP, answer(0x1234))); // ANGLECOM
    /// let mut spi = SpiMock::new(&script);
    /// let mut delay = CheckedDelay::new(&vec![DelayTx::delay_ns(cfg.cs_high_ns); 3]);
    ///
    /// let mut sensor = As5047::new(spi.clone(), delay.clone(), cfg).unwrap();
    /// let sample = sensor.read()?;
    /// assert_eq!(sample.angle_counts, 0x1234);
    /// assert_eq!(sample.diagnostics.agc, 128);
    /// assert!(sample.diagnostics.healthy());
    /// spi.done(); // every scripted frame was sent, in order
    /// delay.done();
    /// # Ok::<(), tst_hal::drivers::as5047::Error<embedded_hal::spi::ErrorKind>>(())
    /// ```
    pub fn read(&mut self) -> Result<Sample, Error<SPI::Error>> {
        // The first answer belongs to whatever was sent before: only its checks matter.
        let stale = self.frame(CMD_READ_DIAAGC)?;
        self.check(stale)?;
        let diag = self.frame(CMD_READ_ANGLECOM)?;
        self.check(diag)?;
        let angle = self.frame(CMD_READ_NOP)?;
        self.check(angle)?;
        // A live chip never answers DIAAGC with all zeros (AGC 0 comes with MAGH).
        if diag == 0 {
            return Err(Error::BusStuck { high: false });
        }
        let diagnostics = Diagnostics::from_register(diag & DATA_MASK);
        if !diagnostics.offset_loop_ready {
            return Err(Error::NotReady(diagnostics));
        }
        if !diagnostics.healthy() {
            return Err(Error::Magnet(diagnostics));
        }
        Ok(Sample {
            angle_counts: angle & DATA_MASK,
            diagnostics,
        })
    }

    /// [-] the 14-bit content of register `address` (two frames, the answer checked).
    pub fn read_register(&mut self, address: u16) -> Result<u16, Error<SPI::Error>> {
        self.frame(command_frame(address, true))?;
        let answer = self.frame(CMD_READ_NOP)?;
        self.check(answer)?;
        Ok(answer & DATA_MASK)
    }

    /// The DIAAGC register, decoded (no verdict: see [`Diagnostics::healthy`]).
    pub fn diagnostics(&mut self) -> Result<Diagnostics, Error<SPI::Error>> {
        self.read_register(REG_DIAAGC)
            .map(Diagnostics::from_register)
    }

    /// Stuck bus, parity, then EF; on EF, ERRFL is read (which clears it) and reported.
    fn check(&mut self, answer: u16) -> Result<(), Error<SPI::Error>> {
        // All ones has even parity and EF set: it would pass as an error flag otherwise.
        if answer == 0xFFFF {
            return Err(Error::BusStuck { high: true });
        }
        // Parity before EF: a flipped bit could fake or hide EF.
        if parity_bit(answer) != answer >> 15 {
            return Err(Error::Parity);
        }
        if answer & EF_BIT != 0 {
            return Err(self.read_errfl());
        }
        Ok(())
    }

    /// The error to report for EF: the ERRFL bits, or why they could not be read.
    fn read_errfl(&mut self) -> Error<SPI::Error> {
        let answer = match self
            .frame(CMD_READ_ERRFL)
            .and_then(|_| self.frame(CMD_READ_NOP))
        {
            Ok(answer) => answer,
            Err(e) => return e,
        };
        if answer == 0xFFFF {
            return Error::BusStuck { high: true };
        }
        if parity_bit(answer) != answer >> 15 {
            return Error::Parity;
        }
        let errfl = answer & DATA_MASK;
        if errfl & !ERRFL_BITS != 0 {
            // Not an ERRFL content: the answer is garbage, not a flag.
            return Error::Parity;
        }
        Error::ErrorFlag { errfl }
    }

    /// One 16-bit frame as its own transaction, with the CS set-up, hold and high times.
    fn frame(&mut self, command: u16) -> Result<u16, Error<SPI::Error>> {
        let tx = command.to_be_bytes();
        let mut rx = [0u8; 2];
        let result = self.spi.transaction(&mut [
            Operation::DelayNs(self.config.cs_setup_ns),
            Operation::Transfer(&mut rx, &tx),
            Operation::DelayNs(self.config.cs_hold_ns),
        ]);
        // CSn must stay high for tCSn before the next frame, whoever sends it.
        self.delay.delay_ns(self.config.cs_high_ns);
        result.map_err(Error::Spi)?;
        Ok(u16::from_be_bytes(rx))
    }
}
