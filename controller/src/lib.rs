//! Flight controller for the tethered space-tug (`SPEC.md` §4).
//!
//! `no_std`, heap-free, `f32`. The core is [`Controller::step`]: plain [`Inputs`] in,
//! [`Outputs`] out, deterministic, never panics, every command finite and inside the
//! actuator limits. [`Runner`] does the HAL I/O around it.
//!
//! Modules, one per function: [`estimator`] (MEKF for debris attitude and rate),
//! [`offset_law`], [`reel_law`], [`precheck`] (capability estimate), [`supervisor`]
//! (modes and faults), [`runner`]. Design and derivations: `docs/controller.md`,
//! `docs/precheck.md`.
#![no_std]
#![deny(missing_docs, unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod config;
mod controller;
pub mod estimator;
mod math;
pub mod offset_law;
pub mod precheck;
pub mod reel_law;
pub mod runner;
pub mod supervisor;
pub mod types;

pub use config::{Config, ConfigError};
pub use controller::Controller;
pub use estimator::{Estimator, PoseOutcome, TorqueModel};
pub use offset_law::OffsetLaw;
pub use precheck::{precheck, PrecheckReport, NEVER_S};
pub use reel_law::{ReelLaw, ReelTerms};
pub use runner::{Devices, Parts, Runner, WriteErrors};
pub use supervisor::{Health, Measures, Supervisor};
pub use types::{FaultFlags, Inputs, Mode, Outputs, ReadErrors, Telemetry};
