//! Drivers for real devices, written on `embedded-hal` 1.0 traits.
//!
//! Each driver is generic over the bus and pin traits, implements the matching `tst-hal`
//! trait, returns an `Error<..>` enum that implements [`core::error::Error`] and maps onto
//! [`crate::ErrorKind`], and gives its peripherals back with `destroy()`. Configuration is
//! checked once, at construction: a bad field is refused with a [`crate::FieldError`] that
//! names it, and the peripherals come back in [`Rejected`].
//!
//! No read or update path waits longer than one step pulse or one SPI frame: the
//! converters and the step timing are serviced by calls the application makes between
//! control ticks (see each driver and `docs/drivers.md`).
//!
//! - [`as5047`]: AS5047-class 14-bit magnetic angle sensor on SPI (frames, CS timing,
//!   diagnostics, stuck-bus detection).
//! - [`winch`]: H-bridge motor ([`winch::HBridge`]), drum encoder ([`as5047::As5047`]) and PI
//!   rate loop ([`winch::RateLoop`]), composed by [`winch::WinchDrive`].
//! - [`load_cell`]: HX711-class 24-bit bridge ADC, read without waiting for the converter.
//! - [`stepper`]: the non-blocking step scheduler with a trapezoidal ramp, and the timing
//!   presets of common step/direction drivers.
//! - [`offset_stage`]: two step/direction axes with limit switches, homed by typestate.
//!
//! Design notes and the requirement/test table live in `docs/drivers.md`.

pub mod as5047;
pub mod load_cell;
pub mod offset_stage;
pub mod stepper;
pub mod winch;

use crate::field::FieldError;

/// Construction was refused: why, and the peripherals handed back untouched (or, when a pin
/// failed while being put in its safe state, as far as they got).
#[derive(Debug)]
pub struct Rejected<P, E = FieldError> {
    /// [-] why the driver was not built
    pub error: E,
    /// [-] the peripherals given to the constructor
    pub parts: P,
}

/// Runs a short piece of code with interrupts masked.
///
/// The load cell runs each PD_SCK high phase inside one, so that no interrupt can stretch
/// the phase toward the HX711's 60 µs power-down. Boards use [`CriticalSection`] (feature
/// `critical-section`); tests use a fake that records when it was entered and left.
pub trait InterruptFree {
    /// Run `f` with interrupts masked and return its result.
    fn run<R>(&mut self, f: impl FnOnce() -> R) -> R;
}

impl<T: InterruptFree + ?Sized> InterruptFree for &mut T {
    fn run<R>(&mut self, f: impl FnOnce() -> R) -> R {
        T::run(self, f)
    }
}

/// [`InterruptFree`] through the `critical-section` crate; the board provides the
/// implementation (on a single-core Cortex-M: `cortex-m`'s `critical-section-single-core`).
#[cfg(feature = "critical-section")]
#[derive(Debug, Clone, Copy, Default)]
pub struct CriticalSection;

#[cfg(feature = "critical-section")]
impl InterruptFree for CriticalSection {
    fn run<R>(&mut self, f: impl FnOnce() -> R) -> R {
        critical_section::with(|_| f())
    }
}

/// Writes a pin level from a bool (the pin traits only have `set_high` / `set_low`).
pub(crate) fn set_level<P: embedded_hal::digital::OutputPin>(
    pin: &mut P,
    high: bool,
) -> Result<(), P::Error> {
    if high {
        pin.set_high()
    } else {
        pin.set_low()
    }
}
