//! Monotonic clock.

use crate::error::ErrorType;

/// A monotonic time source with microsecond resolution.
///
/// Monotonic means the value never decreases; a controller must still check, because a
/// faulty clock is one of the faults it has to survive.
///
/// Reading it never waits. The runner reads it once per control tick and passes the value
/// to the devices it services in that tick, so every sample of the tick is stamped on one
/// time base; drivers that stamp samples themselves (the load cell, whose conversions end
/// between ticks) hold a clock of their own on the same time base.
pub trait Clock: ErrorType {
    /// [µs] time since an arbitrary fixed epoch (boot).
    fn now_us(&mut self) -> Result<u64, Self::Error>;
}

impl<T: Clock + ?Sized> Clock for &mut T {
    fn now_us(&mut self) -> Result<u64, Self::Error> {
        T::now_us(self)
    }
}
