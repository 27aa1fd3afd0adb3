//! Tether winch: reel-rate command, length and rate readback, fault status.

use crate::error::ErrorType;
use crate::types::{WinchLimits, WinchReading};

/// A tether winch driven by a reel-rate command.
///
/// Positive rate pays tether out (length grows). The drive is expected to enforce its own
/// hard stops; the controller keeps its commands inside [`Winch::limits`] regardless.
///
/// # Servicing between ticks
/// [`Winch::command_rate`] only stores the command and [`Winch::read`] only returns the
/// state of the drive's last cycle: neither waits nor talks to the hardware. The drive's
/// own rate loop (encoder sample, loop, motor write) runs once per control period in a call
/// the runner makes before reading (for `tst_hal::drivers::winch::WinchDrive`, its
/// `update(dt_s, t_us)`); a drive that misses a cycle cuts its motor rather than run on.
pub trait Winch: ErrorType {
    /// Command the reel rate.
    ///
    /// `rate_m_s` [m/s] positive pays out. Values beyond the rate limit are an
    /// [`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange) error and are not applied.
    fn command_rate(&mut self, rate_m_s: f32) -> Result<(), Self::Error>;

    /// Read deployed length, rate and fault flags.
    fn read(&mut self) -> Result<WinchReading, Self::Error>;

    /// The drive's limits (a readback of the hardware, not a setting).
    fn limits(&self) -> WinchLimits;
}

impl<T: Winch + ?Sized> Winch for &mut T {
    fn command_rate(&mut self, rate_m_s: f32) -> Result<(), Self::Error> {
        T::command_rate(self, rate_m_s)
    }
    fn read(&mut self) -> Result<WinchReading, Self::Error> {
        T::read(self)
    }
    fn limits(&self) -> WinchLimits {
        T::limits(self)
    }
}
