//! The board's two serial links, in `tst-link`'s **checked frames** (marker, sequence
//! number, length, payload in `tst-link`'s fixed-width serde encoding, CRC-16: the format
//! of `link/src/checked.rs`, the same as the PIL link's).
//!
//! - **Telemetry, board → ground** ([`FrameTx`]): one [`BoardTelemetry`] frame per tick,
//!   numbered from 1.
//! - **Sensors, tug → board** ([`FrameRx`]): [`SensorMsg`] frames carrying the samples of
//!   the sensors the board does not have (tug attitude, relative pose, tether direction).
//!
//! Both are serviced without waiting: [`FrameTx::pump`] hands the UART as many bytes as it
//! takes right now and [`FrameRx::poll`] takes the bytes it has, so a frame goes out or
//! comes in over many service passes. The receiver is `tst-link`'s [`CheckedReceiver`]:
//! a flipped, dropped or inserted byte costs the frame it hit (counted per reason in
//! [`Rejects`]) and never the good frame behind it; nothing that fails its CRC reaches
//! the controller. A link that delivers nothing good leaves the samples to age, which the
//! supervisor sees as a sensor timeout.

use embedded_hal_nb::nb;
use embedded_hal_nb::serial::{self, Read, Write};
use serde::{Deserialize, Serialize};
use tst_controller::{Outputs, Telecommand};
use tst_hal::{ErrorKind, RelativePoseSample, TetherDirectionSample, TugAttitudeSample};
use tst_link::{CheckedReceiver, DecodeError, EncodeError, Rejects};

use crate::stage::StageState;

/// [B] transmit buffer: the largest [`BoardTelemetry`] frame is 390 B (`tests/link.rs`
/// checks it fits).
pub const TX_BYTES: usize = 512;
/// [B] receive buffer (the checked receiver's): the largest [`SensorMsg`] frame is 62 B.
pub const RX_BYTES: usize = tst_link::RX_BUFFER_BYTES;
/// [-] read bursts whose arrival time the receiver remembers (a frame is stamped at the
/// burst that brought its marker).
pub const ARRIVALS: usize = 16;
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
    /// [-] sensor frames refused since start-up, every reason together (the reasons in
    /// `rx_rejects`, plus UART errors)
    pub rx_rejected: u32,
    /// [-] sensor frames refused since start-up, per reason
    pub rx_rejects: Rejects,
    /// [-] sensor frames missing since start-up, by the gaps in their sequence numbers
    /// (exact, whatever the noise made of them)
    pub rx_missed: u32,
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
    /// An operator's telecommand, relayed by the tug: the next tick carries it (a second
    /// one before that tick replaces it); the tick's telemetry acknowledges it.
    Command(Telecommand),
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
            command @ SensorMsg::Command(_) => command,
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
    /// sequence number of the last frame started
    seq: u16,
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
            seq: 0,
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

    /// [-] sequence number of the last frame started (0: none yet).
    pub fn seq(&self) -> u16 {
        self.seq
    }

    /// Encode `msg` as the next frame and start sending it; refused while the previous one
    /// is still going out (the new frame is dropped: the freshest telemetry is the next
    /// tick's, not a queue of old ones).
    pub fn start<T: Serialize>(&mut self, msg: &T) -> Result<(), TxError> {
        if self.busy() {
            self.dropped = self.dropped.saturating_add(1);
            return Err(TxError::Busy);
        }
        // one number per frame offered, sent or not: the ground sees what it missed
        self.seq = self.seq.wrapping_add(1);
        match tst_link::encode_checked_frame(msg, self.seq, &mut self.buf) {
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

/// Why a sensor frame was refused (the rest of the refusals are counted in [`Rejects`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RxError {
    /// A good, new frame whose payload did not decode as a [`SensorMsg`].
    Decode(DecodeError),
    /// The UART reported an error (overrun, framing, noise, parity).
    Uart(serial::ErrorKind),
}

/// One sensor frame received.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// [-] the message, its sample stamped on the board's time base
    pub msg: SensorMsg,
    /// [µs] board time at which the frame's first byte (its marker) was read
    pub start_us: u64,
}

/// The sensor-frame receiver: takes the bytes the UART has into a [`CheckedReceiver`],
/// and notes when each burst of them came, to stamp a frame at its marker's arrival.
#[derive(Debug)]
pub struct FrameRx<RX> {
    rx: RX,
    receiver: CheckedReceiver,
    /// (stream index of a burst's first byte, board time it was read) [B, µs], a ring
    arrivals: [(u32, u64); ARRIVALS],
    next_arrival: usize,
    frames: u32,
    uart_errors: u32,
    /// frames missing by their sequence numbers
    missed: u32,
}

impl<RX: Read<u8>> FrameRx<RX> {
    /// A receiver on `rx`.
    pub fn new(rx: RX) -> Self {
        Self {
            rx,
            receiver: CheckedReceiver::new(),
            arrivals: [(0, 0); ARRIVALS],
            next_arrival: 0,
            frames: 0,
            uart_errors: 0,
            missed: 0,
        }
    }

    /// [-] frames accepted since start-up.
    pub fn frames_count(&self) -> u32 {
        self.frames
    }

    /// [-] frames refused since start-up, every reason together (UART errors included).
    pub fn rejected_count(&self) -> u32 {
        let total = self.receiver.rejects().total() + u64::from(self.uart_errors);
        u32::try_from(total).unwrap_or(u32::MAX)
    }

    /// [-] frames missing since start-up: the gaps in the sequence numbers of the frames
    /// accepted (the sender numbers its frames from 1).
    pub fn missed_count(&self) -> u32 {
        self.missed
    }

    /// [-] frames refused since start-up, per reason (UART errors not included).
    pub fn rejects(&self) -> Rejects {
        self.receiver.rejects()
    }

    /// Take the bytes the UART has (at most [`RX_BYTES_PER_POLL`]) at board time `now_us`
    /// [µs], a byte at a time, until a good frame is complete; that frame, decoded and
    /// stamped, or why one was refused. Never waits; call it again for the next frame (a
    /// frame already held is handed out before another byte is read). Frames that fail
    /// their checks are counted ([`FrameRx::rejects`]) and skipped: the next good frame is
    /// found behind them.
    pub fn poll(&mut self, now_us: u64) -> Result<Option<Received>, RxError> {
        if let Some(received) = self.take()? {
            return Ok(Some(received));
        }
        let mut burst = false;
        for _ in 0..RX_BYTES_PER_POLL {
            let byte = match self.rx.read() {
                Ok(byte) => byte,
                Err(nb::Error::WouldBlock) => return Ok(None),
                Err(nb::Error::Other(e)) => {
                    self.uart_errors = self.uart_errors.saturating_add(1);
                    return Err(RxError::Uart(serial::Error::kind(&e)));
                }
            };
            let index = self.receiver.stream_end();
            if let Some(slot) = self.receiver.space().first_mut() {
                *slot = byte;
                self.receiver.filled(1);
            }
            if !burst {
                if let Some(slot) = self.arrivals.get_mut(self.next_arrival) {
                    *slot = (index, now_us);
                }
                self.next_arrival = (self.next_arrival + 1) % ARRIVALS;
                burst = true;
            }
            if let Some(received) = self.take()? {
                return Ok(Some(received));
            }
        }
        Ok(None)
    }

    /// The next good frame the receiver holds, decoded and stamped.
    fn take(&mut self) -> Result<Option<Received>, RxError> {
        let before = self.receiver.last_seq();
        let decoded = self
            .receiver
            .next_payload()
            .map(tst_link::decode::<SensorMsg>);
        if decoded.is_some() {
            // a new frame (good CRC, newer number): the numbers it skipped are lost frames
            let gap = self
                .receiver
                .last_seq()
                .wrapping_sub(before)
                .wrapping_sub(1);
            self.missed = self.missed.saturating_add(u32::from(gap));
        }
        match decoded {
            Some(Ok(msg)) => {
                self.frames = self.frames.saturating_add(1);
                let start_us = self.arrival_of(self.receiver.last_frame_start());
                Ok(Some(Received {
                    msg: msg.stamped(start_us),
                    start_us,
                }))
            }
            Some(Err(e)) => {
                self.receiver.malformed();
                Err(RxError::Decode(e))
            }
            None => Ok(None),
        }
    }

    /// [µs] board time the stream byte `index` was read: that of the latest burst that
    /// began at or before it (the oldest remembered, if it is older than all of them).
    fn arrival_of(&self, index: u32) -> u64 {
        let mut best: Option<(u32, u64)> = None;
        let mut oldest: Option<(u32, u64)> = None;
        for &(first, t_us) in &self.arrivals {
            // how far back the burst began, in the wrapping stream index
            let back = index.wrapping_sub(first);
            if back < u32::MAX / 2 && best.is_none_or(|(b, _)| back < b) {
                best = Some((back, t_us));
            }
            if oldest.is_none_or(|(_, t)| t_us < t) {
                oldest = Some((back, t_us));
            }
        }
        best.or(oldest).map_or(0, |(_, t)| t)
    }

    /// The UART, borrowed (a test line's bursts).
    pub fn uart_mut(&mut self) -> &mut RX {
        &mut self.rx
    }

    /// Give the UART back.
    pub fn destroy(self) -> RX {
        self.rx
    }
}
