//! The processor-in-the-loop wire protocol, target side.
//!
//! Every message is one `postcard` encoding, COBS-framed and terminated by a `0x00` byte
//! (`postcard::to_slice_cobs`). The host mirror of these enums is `tst_sim::pil`; the two
//! must list the same variants in the same order, since postcard encodes an enum variant
//! as its index. A session is: `Config` → `Ready` (or `Rejected`), then one `Tick` →
//! `Tick` exchange per control period, then `Finish` → `Report` and the target exits.

use serde::{Deserialize, Serialize};
use tst_controller::{Config, Inputs, Outputs};

/// Host → target.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub enum HostMsg {
    /// The controller configuration; first message of a session, exactly once.
    Config(Config),
    /// The inputs of one control tick.
    Tick(Inputs),
    /// End of the run: report the measurements and exit.
    Finish,
}

/// Facts about the target, sent once the controller is built.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ready {
    /// [B] `size_of::<Controller>()` (the controller state lives in `.bss`)
    pub controller_bytes: u32,
    /// [-] instructions of the calibration loop (known by construction)
    pub calib_instructions: u32,
    /// [-] SysTick counts the calibration loop took
    pub calib_systicks: u32,
    /// [-] SysTick counts per control period (the fixed-rate loop's reload + 1)
    pub period_systicks: u32,
    /// [-] `SCB.CPACR` at boot (CP10/CP11 full access = `0x00F0_0000`: FPU enabled)
    pub cpacr: u32,
}

/// One control tick's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickReply {
    /// [-] the controller's commands and telemetry
    pub outputs: Outputs,
    /// [-] SysTick counts spent in `Controller::step`
    pub step_systicks: u32,
}

/// Measurements of the whole run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Report {
    /// [-] control ticks run
    pub ticks: u32,
    /// [-] SysTick counts in `Controller::step`, summed over the run
    pub step_systicks_total: u64,
    /// [-] SysTick counts of the longest `Controller::step`
    pub step_systicks_max: u32,
    /// [-] periods the loop found already elapsed when it came to wait (missed deadlines)
    pub overruns: u32,
    /// [B] deepest stack use seen (stack top minus the lowest overwritten painted word)
    pub stack_used_bytes: u32,
    /// [B] size of the painted region (the measurement's ceiling)
    pub stack_painted_bytes: u32,
}

/// Target → host.
// A `Tick` reply is the large variant; messages are built on the stack one at a time and
// never stored, so boxing (there is no heap) would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TargetMsg {
    /// The configuration was accepted and the controller built.
    Ready(Ready),
    /// `Controller::new` rejected the configuration (field, reason).
    Rejected(&'static str, &'static str),
    /// Reply to a `Tick`.
    Tick(TickReply),
    /// Reply to `Finish`.
    Report(Report),
    /// The host broke the protocol (what was wrong); the target exits after sending it.
    Error(&'static str),
}
