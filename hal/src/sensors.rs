//! Sensors: tether tension, tether exit direction, tug attitude, relative pose of the debris.
//!
//! Every sample carries the time it was taken and a validity flag. A sensor that has no
//! new sample returns its last one with the old timestamp: staleness is judged by the
//! reader from the timestamp, never hidden by the driver.
//!
//! # Servicing between ticks
//! A read never busy-waits for a converter or a bus: it returns what the driver already
//! has, after at most one short transfer (one frame of the device's protocol). Sensors
//! that convert on their own schedule (the HX711 load cell at 10 or 80 SPS) are serviced
//! by the read itself, or by the driver's `poll()` called more often than the tick when a
//! fresher timestamp is wanted; a conversion that is not ready yet is simply not read.
//! Before the first sample a driver answers with an error of kind
//! [`ErrorKind::NotReady`](crate::ErrorKind::NotReady).

use crate::error::ErrorType;
use crate::types::{RelativePoseSample, TensionSample, TetherDirectionSample, TugAttitudeSample};

/// Load cell on the tether at the tug exit.
pub trait TensionSensor: ErrorType {
    /// Latest tension sample: the last conversion the driver accepted, with its own
    /// timestamp; never waits for the next one.
    fn read_tension(&mut self) -> Result<TensionSample, Self::Error>;
}

/// Two-axis angle sensor giving the tether direction where it leaves the tug.
pub trait TetherDirectionSensor: ErrorType {
    /// Latest direction sample.
    fn read_direction(&mut self) -> Result<TetherDirectionSample, Self::Error>;
}

/// The tug's own attitude determination (its ADCS), read by the controller.
pub trait TugAttitudeSensor: ErrorType {
    /// Latest tug attitude and rate.
    fn read_attitude(&mut self) -> Result<TugAttitudeSample, Self::Error>;
}

/// Relative-pose sensor (camera or lidar) observing the debris from the tug.
pub trait RelativePoseSensor: ErrorType {
    /// Latest pose sample; low rate, noisy, may drop out (then `valid` is false or the
    /// timestamp stops advancing).
    fn read_pose(&mut self) -> Result<RelativePoseSample, Self::Error>;
}

macro_rules! forward_sensor {
    ($tr:ident, $f:ident, $s:ty) => {
        impl<T: $tr + ?Sized> $tr for &mut T {
            fn $f(&mut self) -> Result<$s, Self::Error> {
                T::$f(self)
            }
        }
    };
}
forward_sensor!(TensionSensor, read_tension, TensionSample);
forward_sensor!(TetherDirectionSensor, read_direction, TetherDirectionSample);
forward_sensor!(TugAttitudeSensor, read_attitude, TugAttitudeSample);
forward_sensor!(RelativePoseSensor, read_pose, RelativePoseSample);
