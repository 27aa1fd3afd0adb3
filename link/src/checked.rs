//! The checked frame of the host → target direction, and the target's receiver for it,
//! which rejects bad input with a typed reason, counts it and resynchronises.
//!
//! A checked frame wraps one plain frame (the [`HEADER_BYTES`] length and the payload)
//! in a marker, a sequence number and a CRC:
//!
//! | bytes | what |
//! |---|---|
//! | 2 | [`SYNC`], the marker a frame starts with |
//! | 2 | sequence number, `u16` little-endian: 1 for the first frame of a session, then one more per frame (wrapping) |
//! | 2 | payload length `n`, `u16` little-endian (the plain frame's header) |
//! | `n` | payload: one [`HostMsg`](crate::HostMsg) |
//! | 2 | [`crc16`] of the sequence number, the length and the payload, little-endian |
//!
//! # What the receiver rejects
//!
//! [`CheckedReceiver`] takes the byte stream as it comes (in pieces of any size) and
//! looks for frames at every marker. Each candidate (a marker and what follows) ends as
//! exactly one of:
//!
//! - **accepted**: its CRC matches and its sequence number is newer than the last
//!   accepted one (serial-number arithmetic: `0 < seq − last < 2¹⁵`, mod 2¹⁶), and its
//!   payload decodes;
//! - **replayed**: its CRC matches but its sequence number is not newer: a frame already
//!   handled (or older). The rule is on the link's sequence number, not on the inputs'
//!   `t_us`: a clock that stops is a fault the controller must see (`clock_frozen`);
//! - **oversized**: its header announces more than [`MAX_CHECKED_PAYLOAD`] bytes;
//! - **truncated**: not good, and the next frame with a good CRC starts inside the bytes
//!   it announces (the next frame began before this one ended), whether its own bytes
//!   had all arrived or not;
//! - **bad CRC**: all its bytes there, the CRC wrong, and the next good frame starts at
//!   or after its end (a corrupted frame). Told apart from truncated when the next good
//!   frame (or another candidate) is found, so both are counted at the latest when the
//!   good frame behind them is handed out, however the bytes were split into reads;
//! - **malformed**: CRC and sequence number good, but the payload does not decode.
//!
//! Bytes that no candidate accounts for (before the first marker, or after the end of
//! the last candidate) are **garbage**: each run of them counts once. A candidate
//! accounts for the bytes it announces (an oversized one too), up to the start of the next
//! good frame. After a rejection the search goes on at the next marker after the rejected
//! candidate's start, so the next good frame is found whatever came before it; a
//! candidate starting inside the bytes of one already rejected is examined like any other
//! but not counted again. An accepted or replayed frame's bytes are skipped whole.
//!
//! A candidate whose bytes have not all arrived is waited for, unless a good frame
//! already starts inside it (then it is truncated): nothing is dropped for lack of bytes,
//! and a good frame behind a bad one is never lost. Nor does the receiver wait for bytes
//! that are not coming: with a whole good frame held after it, a candidate is never
//! waited for (the good frame is inside what it announces), so a host that sends a good
//! frame and waits for the answer always gets one. A marker inside garbage therefore
//! starts a candidate like any other, and that garbage is counted as the candidate turns
//! out (bad CRC, truncated, oversized), not as garbage.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::decode::decode;
use crate::encode::{encode_frame, EncodeError};
use crate::frame::{HEADER_BYTES, MAX_FRAME_BYTES};

/// The marker that starts a checked frame.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];

/// [B] marker, sequence number and length in front of the payload.
pub const CHECKED_HEADER_BYTES: usize = 6;

/// [B] the CRC after the payload.
pub const CRC_BYTES: usize = 2;

/// [B] what a checked frame adds to its payload.
pub const CHECKED_OVERHEAD: usize = CHECKED_HEADER_BYTES + CRC_BYTES;

/// [B] the receive buffer of [`CheckedReceiver`].
pub const RX_BUFFER_BYTES: usize = MAX_FRAME_BYTES;

/// [B] the largest payload [`CheckedReceiver`] accepts: a whole frame fits its buffer.
pub const MAX_CHECKED_PAYLOAD: usize = RX_BUFFER_BYTES - CHECKED_OVERHEAD;

/// CRC-16/CCITT-FALSE (polynomial `0x1021`, initial value `0xFFFF`, no reflection, no
/// final XOR; `b"123456789"` → `0x29B1`), a byte at a time by shifts and XORs: no table
/// in the target's flash (a bit-by-bit loop is turned into a 512 B table by LLVM).
#[inline(never)]
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc = crc.rotate_left(8) ^ u16::from(b);
        crc ^= (crc & 0xFF) >> 4;
        crc ^= crc << 12;
        crc ^= (crc & 0xFF) << 5;
    }
    crc
}

/// Encode `msg` as a checked frame with sequence number `seq` into `buf`; the frame.
pub fn encode_checked_frame<'b, T: Serialize + ?Sized>(
    msg: &T,
    seq: u16,
    buf: &'b mut [u8],
) -> Result<&'b [u8], EncodeError> {
    let inner = match buf.get_mut(SYNC.len() + 2..) {
        Some(rest) => encode_frame(msg, rest)?.len(),
        None => return Err(EncodeError::BufferFull),
    };
    let body = SYNC.len() + 2 + inner;
    let frame = buf
        .get_mut(..body + CRC_BYTES)
        .ok_or(EncodeError::BufferFull)?;
    let (head, crc) = frame.split_at_mut(body);
    if let Some((marker_seq, _)) = head.split_first_chunk_mut::<4>() {
        let [s0, s1] = seq.to_le_bytes();
        *marker_seq = [SYNC[0], SYNC[1], s0, s1];
    }
    let sum = crc16(head.get(SYNC.len()..).unwrap_or(&[]));
    crc.copy_from_slice(&sum.to_le_bytes());
    Ok(frame)
}

/// [-] frames rejected since start-up, per reason (see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Rejects {
    /// runs of bytes outside any frame
    pub garbage: u32,
    /// complete frames whose CRC does not match
    pub bad_crc: u32,
    /// frames cut short by the start of the next good frame
    pub truncated: u32,
    /// frames announcing a payload larger than [`MAX_CHECKED_PAYLOAD`]
    pub oversized: u32,
    /// good frames whose sequence number is not newer than the last accepted one
    pub replayed: u32,
    /// good, new frames whose payload does not decode
    pub malformed: u32,
}

impl Rejects {
    /// [-] all rejections together.
    pub fn total(&self) -> u64 {
        [
            self.garbage,
            self.bad_crc,
            self.truncated,
            self.oversized,
            self.replayed,
            self.malformed,
        ]
        .iter()
        .map(|&n| u64::from(n))
        .sum()
    }
}

fn bump(n: &mut u32) {
    *n = n.saturating_add(1);
}

/// What starts at a marker.
enum At {
    /// Not all there: the candidate ends at (or, its header incomplete, beyond) this index.
    Short(usize),
    /// The header announces too large a payload; the candidate would end here.
    Oversized(usize),
    /// All there, CRC wrong; the candidate ends here.
    Bad(usize),
    /// All there, CRC right; the frame ends at `end`.
    Good { end: usize, seq: u16 },
}

/// The target's receiver of checked frames: a buffer the link reads into
/// ([`space`](Self::space), [`filled`](Self::filled)) and a parser
/// ([`poll`](Self::poll), [`next_payload`](Self::next_payload)) that hands out each new
/// good message once and counts the rest, per [`Rejects`] reason (the rules: the
/// documentation at the top of `link/src/checked.rs`).
///
/// ```
/// use tst_link::{encode_checked_frame, CheckedReceiver, HostMsg, MAX_FRAME_BYTES};
///
/// let mut buf = [0u8; MAX_FRAME_BYTES];
/// let frame = encode_checked_frame(&HostMsg::Finish, 1, &mut buf)?;
/// let mut rx = CheckedReceiver::new();
/// let mut stream = [&b"noise"[..], frame, frame].concat(); // garbage, frame, replay
/// while !stream.is_empty() {
///     let space = rx.space();
///     let n = space.len().min(stream.len());
///     space[..n].copy_from_slice(&stream[..n]);
///     rx.filled(n);
///     stream.drain(..n);
/// }
/// assert_eq!(rx.poll::<HostMsg>(), Some(HostMsg::Finish));
/// assert_eq!(rx.poll::<HostMsg>(), None);
/// assert_eq!((rx.rejects().garbage, rx.rejects().replayed), (1, 1));
/// # Ok::<(), tst_link::EncodeError>(())
/// ```
#[derive(Debug)]
pub struct CheckedReceiver {
    buf: [u8; RX_BUFFER_BYTES],
    /// bytes held: `buf[..end]`
    end: usize,
    /// where the search for the next marker resumes
    pos: usize,
    /// bytes before this index are accounted for (by a frame or a candidate)
    claimed: usize,
    /// bytes no candidate accounted for were dropped since the last candidate
    skipped: bool,
    /// the end of a rejected candidate not counted yet: truncated or bad CRC?
    pending: Option<usize>,
    last_seq: u16,
    rejects: Rejects,
    /// [B] stream bytes moved out of the buffer (wrapping): `buf[i]` is stream byte
    /// `shifted + i`
    shifted: u32,
    /// [B] stream index of the marker of the last frame handed out (wrapping)
    last_start: u32,
}

impl Default for CheckedReceiver {
    fn default() -> Self {
        Self::new()
    }
}

impl CheckedReceiver {
    /// An empty receiver; the first frame it accepts has a sequence number in `1..2¹⁵`.
    pub const fn new() -> Self {
        CheckedReceiver {
            buf: [0; RX_BUFFER_BYTES],
            end: 0,
            pos: 0,
            claimed: 0,
            skipped: false,
            pending: None,
            last_seq: 0,
            shifted: 0,
            last_start: 0,
            rejects: Rejects {
                garbage: 0,
                bad_crc: 0,
                truncated: 0,
                oversized: 0,
                replayed: 0,
                malformed: 0,
            },
        }
    }

    /// [-] frames rejected so far, per reason.
    pub fn rejects(&self) -> Rejects {
        self.rejects
    }

    /// [B] stream index (bytes handed to [`filled`](Self::filled) before it, counted from
    /// 0 and wrapping at 2³²) of the marker of the last frame handed out: a receiver that
    /// notes when each byte arrived knows when that frame began.
    pub fn last_frame_start(&self) -> u32 {
        self.last_start
    }

    /// [-] sequence number of the last frame handed out (0: none yet).
    pub fn last_seq(&self) -> u16 {
        self.last_seq
    }

    /// [B] stream index the next byte handed to [`filled`](Self::filled) will have
    /// (wrapping at 2³²).
    pub fn stream_end(&self) -> u32 {
        self.shifted.wrapping_add(self.end as u32)
    }

    /// Where the link writes the next bytes it receives (never empty); tell
    /// [`filled`](Self::filled) how many it wrote. Drops the bytes already dealt with.
    #[inline(never)]
    pub fn space(&mut self) -> &mut [u8] {
        let drop = self.pos.min(self.end);
        if drop > self.claimed {
            self.skipped = true;
        }
        shift_down(&mut self.buf, drop, self.end);
        self.shifted = self.shifted.wrapping_add(drop as u32);
        self.end -= drop;
        self.pos = 0;
        self.claimed = self.claimed.saturating_sub(drop);
        self.pending = self.pending.map(|e| e.saturating_sub(drop));
        // A pending candidate fits the buffer whole (MAX_CHECKED_PAYLOAD), so a full
        // buffer holds a complete one and `poll` has moved past it; only a buffer
        // full of a (never accepted) candidate is dropped here.
        if self.end == RX_BUFFER_BYTES {
            self.shifted = self.shifted.wrapping_add(RX_BUFFER_BYTES as u32);
            self.end = 0;
            self.skipped = true;
        }
        self.buf.get_mut(self.end..).unwrap_or(&mut [])
    }

    /// `n` bytes were written at the start of [`space`](Self::space).
    pub fn filled(&mut self, n: usize) {
        self.end = self.end.saturating_add(n).min(RX_BUFFER_BYTES);
    }

    /// The next new good message in the bytes held, decoded, or `None` once they hold no
    /// more (then read more into [`space`](Self::space)). Everything rejected on the way
    /// is counted.
    pub fn poll<T: DeserializeOwned>(&mut self) -> Option<T> {
        loop {
            match decode::<T>(self.next_payload()?) {
                Ok(msg) => return Some(msg),
                Err(_) => self.malformed(),
            }
        }
    }

    /// The payload of the next new good frame in the bytes held, or `None` once they hold
    /// no more; everything rejected on the way is counted. A payload that does not decode
    /// is the caller's to count ([`malformed`](Self::malformed)); [`poll`](Self::poll)
    /// does both.
    pub fn next_payload(&mut self) -> Option<&[u8]> {
        let (start, end) = self.next_frame()?;
        self.buf.get(start..end)
    }

    /// Count a payload of [`next_payload`](Self::next_payload) that did not decode.
    pub fn malformed(&mut self) {
        bump(&mut self.rejects.malformed);
    }

    /// The first marker at or after `from`.
    #[inline(never)]
    fn find_sync(&self, from: usize) -> Option<usize> {
        let held = self.buf.get(from..self.end)?;
        held.windows(SYNC.len())
            .position(|w| w == SYNC)
            .map(|i| i + from)
    }

    /// What the marker at `q` starts.
    #[inline(never)]
    fn frame_at(&self, q: usize) -> At {
        let held = self.buf.get(..self.end).unwrap_or(&[]);
        let header = held
            .get(q..)
            .and_then(|s| s.first_chunk::<CHECKED_HEADER_BYTES>());
        let Some(&[_, _, s0, s1, l0, l1]) = header else {
            return At::Short(usize::MAX);
        };
        let len = usize::from(u16::from_le_bytes([l0, l1]));
        let end = q + CHECKED_OVERHEAD + len;
        if len > MAX_CHECKED_PAYLOAD {
            return At::Oversized(end);
        }
        let Some(frame) = held.get(q + SYNC.len()..end) else {
            return At::Short(end);
        };
        let (body, crc) = frame.split_at(frame.len() - CRC_BYTES);
        if crc16(body).to_le_bytes() == *crc {
            At::Good {
                end,
                seq: u16::from_le_bytes([s0, s1]),
            }
        } else {
            At::Bad(end)
        }
    }

    /// The start of the first good frame held after `q`.
    #[inline(never)]
    fn good_after(&self, q: usize) -> Option<usize> {
        let mut from = q + 1;
        while let Some(r) = self.find_sync(from) {
            if matches!(self.frame_at(r), At::Good { .. }) {
                return Some(r);
            }
            from = r + 1;
        }
        None
    }

    /// The payload range of the next new good frame held, counting what is rejected.
    #[inline(never)]
    fn next_frame(&mut self) -> Option<(usize, usize)> {
        loop {
            let Some(q) = self.find_sync(self.pos) else {
                // no marker in what is held: keep a last byte that may begin one
                let keep = self.end > self.pos && self.buf.get(self.end - 1) == Some(&SYNC[0]);
                self.pos = self.end - usize::from(keep);
                return None;
            };
            let at = self.frame_at(q);
            let mut next = q + 1;
            if let At::Short(_) = at {
                // all that is held is inside it
                match self.good_after(q) {
                    // cut short by a good frame: go on there
                    Some(r) => next = r,
                    // wait for the rest of it
                    None => {
                        self.pos = q;
                        return None;
                    }
                }
            }
            // `q` starts a candidate: bytes before it that nothing accounted for are
            // garbage; a candidate inside the bytes of one already rejected is not
            // counted again
            let fresh = q >= self.claimed;
            if self.skipped || q > self.claimed {
                bump(&mut self.rejects.garbage);
            }
            self.skipped = false;
            match at {
                At::Good { end, seq } => {
                    self.settle(q);
                    self.claimed = end;
                    self.pos = end;
                    if seq.wrapping_sub(self.last_seq) as i16 > 0 {
                        self.last_seq = seq;
                        self.last_start = self.shifted.wrapping_add(q as u32);
                        return Some((q + CHECKED_HEADER_BYTES, end - CRC_BYTES));
                    }
                    bump(&mut self.rejects.replayed);
                    continue;
                }
                At::Oversized(end) if fresh => {
                    self.settle(q);
                    bump(&mut self.rejects.oversized);
                    self.claimed = end;
                }
                At::Bad(end) | At::Short(end) if fresh => {
                    // truncated or bad CRC: told by where the next good frame starts
                    self.settle(q);
                    self.pending = Some(end);
                    self.claimed = end;
                }
                At::Oversized(end) | At::Bad(end) | At::Short(end) => {
                    self.claimed = self.claimed.max(end);
                }
            }
            self.pos = next;
        }
    }

    /// Count the rejected candidate still pending, now that a frame or another candidate
    /// starts at `at`: truncated if that is inside it, else a bad CRC.
    fn settle(&mut self, at: usize) {
        if let Some(end) = self.pending.take() {
            bump(if at < end {
                &mut self.rejects.truncated
            } else {
                &mut self.rejects.bad_crc
            });
        }
    }
}

// The plain frame inside a checked one starts after the marker and the sequence number.
const _: () = assert!(CHECKED_HEADER_BYTES == SYNC.len() + 2 + HEADER_BYTES);

/// Move `buf[from..end]` to the front, in chunks no longer than `from`: source and
/// destination of each chunk are disjoint, so it is a `memcpy` (which the firmware links
/// anyway), not the 1.5 KB `memmove` an overlapping `copy_within` links.
fn shift_down(buf: &mut [u8], from: usize, end: usize) {
    if from == 0 {
        return;
    }
    let end = end.min(buf.len());
    let mut k = 0;
    while k + from < end {
        let n = from.min(end - (k + from));
        let (dst, src) = buf.split_at_mut(k + from);
        if let (Some(d), Some(s)) = (dst.get_mut(k..k + n), src.get(..n)) {
            d.copy_from_slice(s);
        }
        k += n;
    }
}
