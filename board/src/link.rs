//! The board's two serial links, in `tst-link` frames (a two-byte little-endian payload
//! length, then the payload in `tst-link`'s fixed-width serde encoding).
//!
//! - **Telemetry, board → ground** ([`FrameTx`]): one [`BoardTelemetry`] frame per tick.
//! - **Sensors, tug → board** ([`FrameRx`]): [`SensorMsg`] frames carrying the samples of
//!   the sensors the board does not have (tug attitude, relative pose, tether direction).
//!
//! Both are serviced without waiting: [`FrameTx::pump`] hands the UART as many bytes as it
//! takes right now and [`FrameRx::poll`] takes the bytes it has, so a frame goes out or
//! comes in over many service passes. Neither link has a resynchronisation marker (the
//! frames are `tst-link`'s, made for a lossless pipe); the receiver recovers from a lost
//! or corrupted byte at the next pause in the byte stream: a partial frame whose last
//! byte is older than `gap_us` is dropped, and the next byte starts a frame. The sender
//! therefore pauses at least `gap_us` between frames (a frame's own bytes are sent back to
//! back).

use embedded_hal_nb::nb;
use embedded_hal_nb::serial::{self, Read, Write};
use serde::{Deserialize, Serialize};
use tst_controller::Outputs;
use tst_hal::{ErrorKind, RelativePoseSample, TetherDirectionSample, TugAttitudeSample};
use tst_link::{DecodeError, EncodeError, HEADER_BYTES};

use crate::stage::StageState;

/// [B] transmit buffer: the largest [`BoardTelemetry`] frame is 348 B (`tests/link.rs` checks it fits).
pub const TX_BYTES: usize = 512;
/// [B] receive buffer: the largest [`SensorMsg`] frame is 56 B.
pub const RX_BYTES: usize = 128;
/// [-] bytes [`FrameRx::poll`] takes in one call at most, so that a flood cannot hold the
/// service loop.
pub const RX_BYTES_PER_POLL: usize = 64;

/// Board → ground, once per tick: the controller's outputs and the board's own health.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BoardTelemetry {
    /// [-] ticks since start-up, this one included
    pub tick: u32,
    /// [µs] board clock at the start of the tick
    pub t_us: u64,
    /// [-] the controller's commands, mode and telemetry (read errors, faults, estimate)
    pub outputs: Outputs,
    /// [-] `Winch::command_rate` failed this tick, and how
    pub winch_write_error: Option<ErrorKind>,
    /// [-] `OffsetActuator::command_position` failed this tick, and how (`NotReady` while
    /// the stage is not homed)
    pub offset_write_error: Option<ErrorKind>,
    /// [-] the winch drive's cycle of this tick (encoder sample, rate loop, motor) failed,
    /// and how; the drive cut its motor
    pub winch_cycle_error: Option<ErrorKind>,
    /// [-] where the offset stage is in its homing typestate
    pub stage: StageState,
    /// [-] the last error of the offset stage's step service since the previous frame
    pub stage_error: Option<ErrorKind>,
    /// [-] the last error of the load cell's polls between ticks since the previous frame
    pub load_cell_error: Option<ErrorKind>,
    /// [-] sensor frames accepted since start-up
    pub rx_frames: u32,
    /// [-] sensor frames refused since start-up (bad length or payload, UART error, cut
    /// by a pause)
    pub rx_rejected: u32,
    /// [-] telemetry frames not sent since start-up (the previous one was still going out,
    /// or the UART failed)
    pub tx_dropped: u32,
    /// [µs] duration of the previous tick (read, step, write, winch cycle, frame encoding)
    pub last_tick_us: u32,
}

/// Tug → board: one sample of a sensor the board does not have.
///
/// `age_us` [µs] is the sample's age when the frame's first byte left the sender; the board
/// stamps the sample at (arrival of that byte − `age_us`) on its own time base and ignores
/// the sample's `t_us` (the sender's clock is not the board's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SensorMsg {
    /// The tug's attitude, rate and orbital-frame rate, from its ADCS.
    TugAttitude {
        /// [µs] age of the sample at the frame's first byte
        age_us: u32,
        /// [-] the sample
        sample: TugAttitudeSample,
    },
    /// The debris pose relative to the tug, from the relative-pose sensor.
    Pose {
        /// [µs] age of the sample (the image or scan) at the frame's first byte
        age_us: u32,
        /// [-] the sample
        sample: RelativePoseSample,
    },
    /// The tether direction at the tug exit, from the two-axis angle sensor.
    Direction {
        /// [µs] age of the sample at the frame's first byte
        age_us: u32,
        /// [-] the sample
        sample: TetherDirectionSample,
    },
}

impl SensorMsg {
    /// The message with its sample stamped at `t_us` [µs], the board-time of its capture.
    pub fn stamped(self, frame_start_us: u64) -> SensorMsg {
        match self {
            SensorMsg::TugAttitude { age_us, mut sample } => {
                sample.t_us = frame_start_us.saturating_sub(u64::from(age_us));
                SensorMsg::TugAttitude { age_us, sample }
            }
            SensorMsg::Pose { age_us, mut sample } => {
                sample.t_us = frame_start_us.saturating_sub(u64::from(age_us));
                SensorMsg::Pose { age_us, sample }
            }
            SensorMsg::Direction { age_us, mut sample } => {
                sample.t_us = frame_start_us.saturating_sub(u64::from(age_us));
                SensorMsg::Direction { age_us, sample }
            }
        }
    }
}

/// Why a telemetry frame was not sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TxError {
    /// The previous frame is still going out; the new one was dropped.
    Busy,
    /// The frame did not encode (it does not fit [`TX_BYTES`]).
    Encode(EncodeError),
    /// The UART reported an error; the frame being sent was abandoned.
    Uart(serial::ErrorKind),
}

/// The telemetry transmitter: one frame at a time, handed to the UART byte by byte without
/// waiting.
#[derive(Debug)]
pub struct FrameTx<TX> {
    tx: TX,
    buf: [u8; TX_BYTES],
    len: usize,
    sent: usize,
    dropped: u32,
}

impl<TX: Write<u8>> FrameTx<TX> {
    /// An idle transmitter on `tx`.
    pub fn new(tx: TX) -> Self {
        Self {
            tx,
            buf: [0; TX_BYTES],
            len: 0,
            sent: 0,
            dropped: 0,
        }
    }

    /// [-] a frame is still going out.
    pub fn busy(&self) -> bool {
        self.sent < self.len
    }

    /// [-] frames dropped since start-up (busy, not encodable, or cut by a UART error).
    pub fn dropped_count(&self) -> u32 {
        self.dropped
    }

    /// Encode `msg` as the next frame and start sending it; refused while the previous one
    /// is still going out (the new frame is dropped: the freshest telemetry is the next
    /// tick's, not a queue of old ones).
    pub fn start<T: Serialize>(&mut self, msg: &T) -> Result<(), TxError> {
        if self.busy() {
            self.dropped = self.dropped.saturating_add(1);
            return Err(TxError::Busy);
        }
        match tst_link::encode_frame(msg, &mut self.buf) {
            Ok(frame) => {
                self.len = frame.len();
                self.sent = 0;
                self.pump()
            }
            Err(e) => {
                self.dropped = self.dropped.saturating_add(1);
                Err(TxError::Encode(e))
            }
        }
    }

    /// Hand the UART the bytes it takes now (until it would block); never waits.
    pub fn pump(&mut self) -> Result<(), TxError> {
        while let Some(&byte) = self.buf.get(self.sent).filter(|_| self.sent < self.len) {
            match self.tx.write(byte) {
                Ok(()) => self.sent += 1,
                Err(nb::Error::WouldBlock) => return Ok(()),
                Err(nb::Error::Other(e)) => {
                    self.sent = self.len;
                    self.dropped = self.dropped.saturating_add(1);
                    return Err(TxError::Uart(serial::Error::kind(&e)));
                }
            }
        }
        Ok(())
    }

    /// Give the UART back.
    pub fn destroy(self) -> TX {
        self.tx
    }
}

/// Why a sensor frame was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RxError {
    /// The header announced a payload of zero bytes or more than the buffer holds.
    Length(usize),
    /// The payload did not decode as a [`SensorMsg`].
    Decode(DecodeError),
    /// The UART reported an error (overrun, framing, noise, parity).
    Uart(serial::ErrorKind),
    /// The sender paused inside a frame for longer than `gap_us`.
    Cut,
}

/// One sensor frame received.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// [-] the message, its sample stamped on the board's time base
    pub msg: SensorMsg,
    /// [µs] board time at which the frame's first byte was seen
    pub start_us: u64,
}

/// The sensor-frame receiver: takes the bytes the UART has, one frame at a time.
#[derive(Debug)]
pub struct FrameRx<RX> {
    rx: RX,
    buf: [u8; RX_BYTES],
    have: usize,
    start_us: u64,
    last_byte_us: u64,
    gap_us: u64,
    /// [-] the frame boundary was lost: bytes are dropped until the next pause
    discarding: bool,
    frames: u32,
    rejected: u32,
}

impl<RX: Read<u8>> FrameRx<RX> {
    /// A receiver on `rx`; a partial frame whose last byte is older than `gap_us` [µs] is
    /// dropped.
    pub fn new(rx: RX, gap_us: u32) -> Self {
        Self {
            rx,
            buf: [0; RX_BYTES],
            have: 0,
            start_us: 0,
            last_byte_us: 0,
            gap_us: u64::from(gap_us),
            discarding: false,
            frames: 0,
            rejected: 0,
        }
    }

    /// [-] frames accepted since start-up.
    pub fn frames_count(&self) -> u32 {
        self.frames
    }

    /// [-] frames refused since start-up.
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// Take the bytes the UART has (at most [`RX_BYTES_PER_POLL`]) at board time `now_us`
    /// [µs]; a complete frame, decoded and stamped, or why one was refused. Never waits;
    /// call it again for the next frame.
    ///
    /// After a refusal that loses the frame boundary (a bad length, a UART error) the bytes
    /// are discarded until the next pause of `gap_us`; a payload that does not decode had
    /// its boundary right and the next byte starts a frame.
    pub fn poll(&mut self, now_us: u64) -> Result<Option<Received>, RxError> {
        let paused = now_us.saturating_sub(self.last_byte_us) > self.gap_us;
        if paused {
            self.discarding = false;
            if self.have > 0 {
                return Err(self.reject(RxError::Cut, false));
            }
        }
        for _ in 0..RX_BYTES_PER_POLL {
            let byte = match self.rx.read() {
                Ok(byte) => byte,
                Err(nb::Error::WouldBlock) => return Ok(None),
                Err(nb::Error::Other(e)) => {
                    self.last_byte_us = now_us;
                    return Err(self.reject(RxError::Uart(serial::Error::kind(&e)), true));
                }
            };
            self.last_byte_us = now_us;
            if self.discarding {
                continue;
            }
            if self.have == 0 {
                self.start_us = now_us;
            }
            let Some(slot) = self.buf.get_mut(self.have) else {
                return Err(self.reject(RxError::Length(self.have), true));
            };
            *slot = byte;
            self.have += 1;
            let [h0, h1, ..] = self.buf;
            if self.have < HEADER_BYTES {
                continue;
            }
            let len = tst_link::payload_len([h0, h1]);
            if len == 0 || HEADER_BYTES + len > RX_BYTES {
                return Err(self.reject(RxError::Length(len), true));
            }
            if self.have < HEADER_BYTES + len {
                continue;
            }
            self.have = 0;
            let start_us = self.start_us;
            let decoded = match self.buf.get(HEADER_BYTES..HEADER_BYTES + len) {
                Some(payload) => tst_link::decode::<SensorMsg>(payload),
                None => return Err(self.reject(RxError::Length(len), true)),
            };
            return match decoded {
                Ok(msg) => {
                    self.frames = self.frames.saturating_add(1);
                    Ok(Some(Received {
                        msg: msg.stamped(start_us),
                        start_us,
                    }))
                }
                Err(e) => Err(self.reject(RxError::Decode(e), false)),
            };
        }
        Ok(None)
    }

    /// Give the UART back.
    pub fn destroy(self) -> RX {
        self.rx
    }

    /// Count a refused frame; `lost_boundary`: discard bytes until the next pause.
    fn reject(&mut self, error: RxError, lost_boundary: bool) -> RxError {
        self.have = 0;
        self.discarding = lost_boundary;
        self.rejected = self.rejected.saturating_add(1);
        error
    }
}
