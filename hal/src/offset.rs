//! Two-axis offset actuator that moves the tether anchor in the debris-side capture plane.

use crate::error::ErrorType;
use crate::types::{OffsetLimits, OffsetReading};

/// The actuated tether anchor: a two-axis stage whose axes `u`, `v` are the columns of
/// `M2` (debris `y`, `z` in the scenario of record).
///
/// # Servicing between ticks
/// [`OffsetActuator::command_position`] only sets the targets and [`OffsetActuator::read`]
/// only returns the positions as of the last motion step: neither waits for the stage to
/// move. The motion runs between control ticks, serviced by the application at the rate
/// the mechanism needs (for `tst_hal::drivers::offset_stage::OffsetStage`, its
/// `poll(now_ns)` from a timer interrupt or a fast loop, at the deadline it returns), with
/// its own rate and acceleration limits.
pub trait OffsetActuator: ErrorType {
    /// Command the anchor position.
    ///
    /// `u_m`, `v_m` [m] along the stage axes. Values beyond the travel limit are an
    /// [`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange) error and are not applied.
    fn command_position(&mut self, u_m: f32, v_m: f32) -> Result<(), Self::Error>;

    /// Read the anchor position and fault flags.
    fn read(&mut self) -> Result<OffsetReading, Self::Error>;

    /// The stage's travel and rate limits (a readback of the hardware, not a setting).
    fn limits(&self) -> OffsetLimits;
}

impl<T: OffsetActuator + ?Sized> OffsetActuator for &mut T {
    fn command_position(&mut self, u_m: f32, v_m: f32) -> Result<(), Self::Error> {
        T::command_position(self, u_m, v_m)
    }
    fn read(&mut self) -> Result<OffsetReading, Self::Error> {
        T::read(self)
    }
    fn limits(&self) -> OffsetLimits {
        T::limits(self)
    }
}
