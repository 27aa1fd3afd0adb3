//! The frame: a payload-length header, then the payload.

/// [B] bytes of the frame header: the payload length, `u16` little-endian.
pub const HEADER_BYTES: usize = 2;

/// [B] the largest frame either end sends or accepts (header included); today's largest
/// payloads are a `Config` (382 B) and a `Tick` reply (258 B), `link/tests/codec.rs`
/// checks they fit.
pub const MAX_FRAME_BYTES: usize = 1024;

/// [B] the payload length a frame header announces.
pub fn payload_len(header: [u8; HEADER_BYTES]) -> usize {
    usize::from(u16::from_le_bytes(header))
}
