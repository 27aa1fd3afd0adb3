//! Flight controller for the tethered space-tug (filled in by the controller issue).
#![no_std]
#![deny(missing_docs, unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]
