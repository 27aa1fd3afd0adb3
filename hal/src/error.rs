//! Errors common to every device, after `embedded_hal::i2c::Error`.

/// A device error category that a controller can act on without knowing the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The bus or link to the device failed (SPI, serial, PWM peripheral).
    Comm,
    /// The device did not answer within its deadline.
    Timeout,
    /// The device answered with data that failed an integrity check (parity, CRC, flags).
    InvalidData,
    /// A command was outside the device's limits and was not applied.
    OutOfRange,
    /// The device reports an internal fault (stall, over-current, runaway, lost home).
    DeviceFault,
    /// The device has not been initialised or homed yet.
    NotReady,
    /// Any other error.
    Other,
}

/// A device error: any driver-specific type that maps onto an [`ErrorKind`].
pub trait Error: core::fmt::Debug {
    /// The generic category of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

/// The error type of a device.
pub trait ErrorType {
    /// Error returned by every fallible operation of the device.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}
