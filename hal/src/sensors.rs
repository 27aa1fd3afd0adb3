//! Sensors: tether tension, tether exit direction, tug attitude, relative pose of the debris.
//!
//! Every sample carries the time it was taken and a validity flag. A sensor that has no
//! new sample returns its last one with the old timestamp: staleness is judged by the
//! reader from the timestamp, never hidden by the driver.

use crate::{
    ErrorType, RelativePoseSample, TensionSample, TetherDirectionSample, TugAttitudeSample,
};

/// Load cell on the tether at the tug exit.
pub trait TensionSensor: ErrorType {
    /// Latest tension sample.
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
