//! Drivers for real devices, written on `embedded-hal` 1.0 traits.
//!
//! Each driver is generic over the bus and pin traits, implements the matching `tst-hal`
//! trait, returns an `Error<CommE>`-style error and gives its peripherals back with
//! `destroy()`. Configuration is checked once, at construction: a bad field is refused
//! with a [`ConfigError`] that names it, and the peripherals come back in [`Rejected`].
//!
//! - [`winch`]: PWM + direction motor drive, AS5047-class SPI absolute encoder on the drum.
//! - [`load_cell`]: HX711-class 24-bit two-wire bridge ADC.
//! - [`offset_stage`]: two step/direction axes with limit switches, homed by typestate.
//!
//! Design notes and the requirement/test table live in `docs/drivers.md`.

pub mod load_cell;
pub mod offset_stage;
pub mod winch;

use crate::ErrorKind;

/// A configuration field a driver refused at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConfigError {
    /// [-] name of the offending field, spelled as in the config struct
    pub field: &'static str,
    /// [-] what is wrong with the value
    pub reason: &'static str,
}

impl crate::Error for ConfigError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::OutOfRange
    }
}

/// Construction was refused: why, and the peripherals handed back untouched.
#[derive(Debug)]
pub struct Rejected<P> {
    /// [-] the field that was refused
    pub error: ConfigError,
    /// [-] the peripherals given to the constructor
    pub parts: P,
}

/// [-] `Ok` when `value` is finite and strictly positive, else a [`ConfigError`] naming `field`.
pub(crate) fn check_positive(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError {
            field,
            reason: "must be finite and > 0",
        })
    }
}

/// [-] `Ok` when `value` is finite and not negative, else a [`ConfigError`] naming `field`.
pub(crate) fn check_non_negative(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError {
            field,
            reason: "must be finite and >= 0",
        })
    }
}

/// [-] `Ok` when `value` is finite, else a [`ConfigError`] naming `field`.
pub(crate) fn check_finite(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError {
            field,
            reason: "must be finite",
        })
    }
}

/// [-] a [`ConfigError`] for `field` with `reason` when `ok` is false.
pub(crate) fn check(
    field: &'static str,
    ok: bool,
    reason: &'static str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError { field, reason })
    }
}
