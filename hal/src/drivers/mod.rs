//! Drivers for real devices, written on `embedded-hal` 1.0 traits.
//!
//! Each driver is generic over the bus and pin traits, implements the matching `tst-hal`
//! trait, returns an `Error<CommE>`-style error and gives its peripherals back with
//! `destroy()`.
