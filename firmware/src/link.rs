//! The processor-in-the-loop link: two host FIFOs opened through semihosting, carrying the
//! frames of `tst-link` (the one definition of the protocol, shared with the host bridge).
//!
//! QEMU (`-semihosting-config enable=on,target=native`) serves `SYS_OPEN`, `SYS_READ` and
//! `SYS_WRITE` with plain host `open`/`read`/`write` relative to its working directory,
//! where the host bridge has made two named pipes. A read blocks the emulated CPU until
//! the host writes, which is what keeps target and simulator in lock-step. A semihosting
//! call is one trapped `bkpt 0xAB`, so the link costs no emulated instructions to speak of.
//!
//! Host → target frames are `tst-link`'s checked frames (marker, sequence number, CRC):
//! [`CheckedReceiver`] finds them in whatever the host sent, rejects and counts bad input,
//! and resynchronises on the next good frame. Target → host frames are checked frames
//! too, numbered from 1: the host bridge reads them with the same receiver.

use cortex_m_semihosting::{nr, syscall};
use tst_link::{CheckedReceiver, HostMsg, TargetMsg};

/// Host → target pipe (NUL-terminated for `SYS_OPEN`).
const IN_PATH: &[u8] = b"tst_pil.in\0";
/// Target → host pipe.
const OUT_PATH: &[u8] = b"tst_pil.out\0";

/// Why the link failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkError {
    /// The host closed its end (end of file).
    Closed,
    /// A semihosting read or write failed.
    Io,
    /// A message did not fit the transmit buffer.
    Encode,
}

/// Open host file descriptors of the two pipes.
pub struct Link {
    rx_fd: usize,
    tx_fd: usize,
    /// sequence number of the last frame sent
    seq: u16,
}

fn open(path: &[u8], mode: usize) -> Option<usize> {
    // SAFETY: `path` is NUL-terminated and outlives the call; the length excludes the NUL
    // as SYS_OPEN requires. The call only reads the path.
    let fd = unsafe { syscall!(OPEN, path.as_ptr(), mode, path.len() - 1) } as isize;
    if fd < 0 {
        None
    } else {
        Some(fd as usize)
    }
}

impl Link {
    /// Open both pipes, host → target first (the host opens them in the same order, so
    /// neither side can wait on the other's second pipe). `None` when they do not exist:
    /// no host bridge is running.
    pub fn open() -> Option<Link> {
        let rx_fd = open(IN_PATH, nr::open::R_BINARY)?;
        let tx_fd = open(OUT_PATH, nr::open::W_TRUNC_BINARY)?;
        Some(Link {
            rx_fd,
            tx_fd,
            seq: 0,
        })
    }

    /// Receive the next new good message, blocking until it has arrived; what `rx`
    /// rejects on the way is counted there. Each read takes what the host has written
    /// (at least one byte), never more than the receiver has room for.
    pub fn recv(&mut self, rx: &mut CheckedReceiver) -> Result<HostMsg, LinkError> {
        loop {
            if let Some(payload) = rx.next_payload() {
                match decode(payload) {
                    Some(msg) => return Ok(msg),
                    None => rx.malformed(),
                }
                continue;
            }
            let space = rx.space();
            // SAFETY: the host writes at most `space.len()` bytes into `space`, which is
            // exclusively borrowed for the call.
            let not_read = unsafe { syscall!(READ, self.rx_fd, space.as_mut_ptr(), space.len()) };
            let got = space.len().checked_sub(not_read).ok_or(LinkError::Io)?;
            if got == 0 {
                return Err(LinkError::Closed);
            }
            rx.filled(got);
        }
    }

    /// Encode `msg` into `buf` and send it as the next checked frame.
    pub fn send(&mut self, msg: &TargetMsg<'_>, buf: &mut [u8]) -> Result<(), LinkError> {
        self.seq = self.seq.wrapping_add(1);
        let mut rest =
            tst_link::encode_checked_frame(msg, self.seq, buf).map_err(|_| LinkError::Encode)?;
        while !rest.is_empty() {
            // SAFETY: the host only reads `rest.len()` bytes from `rest`.
            let not_written = unsafe { syscall!(WRITE, self.tx_fd, rest.as_ptr(), rest.len()) };
            if not_written >= rest.len() {
                return Err(LinkError::Io);
            }
            rest = rest.get(rest.len() - not_written..).ok_or(LinkError::Io)?;
        }
        Ok(())
    }
}

/// The host message in `payload`, if it decodes. Out of line: in the receive loop, the
/// inlined decoder of a `Config` would be laid out twice.
#[inline(never)]
fn decode(payload: &[u8]) -> Option<HostMsg> {
    tst_link::decode(payload).ok()
}
