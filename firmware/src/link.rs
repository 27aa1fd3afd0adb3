//! The processor-in-the-loop link: two host FIFOs opened through semihosting.
//!
//! QEMU (`-semihosting-config enable=on,target=native`) serves `SYS_OPEN`, `SYS_READ` and
//! `SYS_WRITE` with plain host `open`/`read`/`write` relative to its working directory,
//! where the host bridge has made two named pipes. A read blocks the emulated CPU until
//! the host writes, which is what keeps target and simulator in lock-step. A semihosting
//! call is one trapped `bkpt 0xAB`, so the link costs no emulated instructions to speak of.

use cortex_m_semihosting::{nr, syscall};
use serde::{de::DeserializeOwned, Serialize};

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
    /// A frame did not fit the receive buffer.
    Overflow,
    /// A frame failed to decode.
    Decode,
    /// A message did not fit the transmit buffer.
    Encode,
}

/// Open host file descriptors of the two pipes, plus the receive buffer state.
pub struct Link {
    rx_fd: usize,
    tx_fd: usize,
    /// [B] bytes of the receive buffer holding data not yet consumed
    filled: usize,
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
            filled: 0,
        })
    }

    /// Receive one message, blocking until a whole frame has arrived.
    pub fn recv<T: DeserializeOwned>(&mut self, buf: &mut [u8]) -> Result<T, LinkError> {
        loop {
            let data = buf.get(..self.filled).ok_or(LinkError::Overflow)?;
            if let Some(end) = data.iter().position(|&b| b == 0) {
                let frame = buf.get_mut(..end).ok_or(LinkError::Overflow)?;
                let msg = postcard::from_bytes_cobs::<T>(frame).map_err(|_| LinkError::Decode);
                // Keep whatever followed the delimiter for the next call.
                buf.copy_within(end + 1..self.filled, 0);
                self.filled -= end + 1;
                return msg;
            }
            let free = buf.get_mut(self.filled..).ok_or(LinkError::Overflow)?;
            if free.is_empty() {
                return Err(LinkError::Overflow);
            }
            // SAFETY: the host writes at most `free.len()` bytes into `free`, which is
            // exclusively borrowed for the call.
            let not_read = unsafe { syscall!(READ, self.rx_fd, free.as_mut_ptr(), free.len()) };
            if not_read > free.len() {
                return Err(LinkError::Io);
            }
            let got = free.len() - not_read;
            if got == 0 {
                return Err(LinkError::Closed);
            }
            self.filled += got;
        }
    }

    /// Encode `msg` into `buf` and send it as one frame.
    pub fn send<T: Serialize>(&mut self, msg: &T, buf: &mut [u8]) -> Result<(), LinkError> {
        let frame = postcard::to_slice_cobs(msg, buf).map_err(|_| LinkError::Encode)?;
        let mut rest: &[u8] = frame;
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
