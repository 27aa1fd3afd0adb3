//! Truth simulator of the tethered space-tug (SPEC §3, §5, §6).
//!
//! The modules form layers that import one way, from the bottom up (a test,
//! `sim/tests/module_graph.rs`, fails on any import cycle; the map is in
//! `docs/architecture.md`):
//!
//! - [`scenario::schema`]: the scenario file's section types, plain data;
//! - [`integrate`]: RK4 and Dormand–Prince 5(4) with event location;
//! - [`model`]: the precise 3-D model (two rigid bodies, Kelvin–Voigt tether, orbit) and
//!   its frames; [`reduced`]: the simplified models of SPEC §3.1;
//! - [`truth`]: the one [`Truth`](truth::Truth) trait both implement;
//! - [`devices`]: simulated devices implementing the `tst-hal` traits; [`faults`]: fault
//!   injection;
//! - [`scenario`]: loading, validation and building the truth, devices and faults of a
//!   scenario;
//! - [`flight`]: the flight controller in the loop and the policies;
//! - [`sim`]: the closed loop and its results; [`telemetry`], [`plots`]: the SPEC §6
//!   outputs;
//! - [`compare`], [`analysis`], [`montecarlo`], [`pil`], [`animate`], [`precheck_plan`]:
//!   what the commands of the `tst-sim` binary run ([`animate`]: an animated GIF, or one
//!   PNG frame, of a run from its telemetry; [`precheck_plan`]: the pre-check's verdict
//!   for a scenario and its envelope; the command line itself lives with the binary,
//!   `src/bin/tst-sim/`, behind the default feature `cli`).
//!
//! # From Rust
//!
//! What `tst-sim run` does, without files: a scenario from its TOML text (here the
//! scenario of record, cut to its first 30 s), a [`Simulation`](sim::Simulation) flown by
//! the flight controller, its telemetry rows and summary:
//!
//! ```
//! use tst_sim::flight::Policy;
//! use tst_sim::scenario::Scenario;
//! use tst_sim::sim::{RunOptions, Simulation};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/detumble.toml");
//! let text = std::fs::read_to_string(path)?.replace("duration_s = 900.0", "duration_s = 30.0");
//! let scenario = Scenario::from_toml_str(&text)?;
//! assert_eq!((scenario.name(), scenario.tick_s()), ("detumble", 0.1));
//!
//! let options = RunOptions { seed: 42, policy: Policy::OffsetReel };
//! let run = Simulation::new(&scenario, options)?.run(|_tick, _ticks| {})?;
//! assert_eq!(run.rows.len(), 301); // t = 0, 0.1, ..., 30 s
//! assert_eq!(run.rows.last().unwrap().t, 30.0);
//! assert_eq!(run.rows[0].mode, "standby"); // no estimate before the first pose samples
//! assert!(run.rows.iter().any(|r| r.mode == "detumble")); // the laws act within 30 s
//! // the tether stays taut: the steady tension is F·m2/(m1+m2) = 13.3 N
//! assert!((scenario.nominal_tension_n() - 20.0 * 1200.0 / 1800.0).abs() < 1e-9);
//! assert_eq!(run.summary.slack_s, 0.0);
//! assert!(run.summary.peak_tension_n < 500.0); // the working limit
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod analysis;
pub mod animate;
pub mod compare;
pub mod devices;
pub mod faults;
pub mod flight;
pub mod integrate;
pub mod lumped;
pub mod model;
pub mod montecarlo;
pub mod pil;
pub mod plots;
pub mod precheck_plan;
pub mod reduced;
pub mod scenario;
pub mod sim;
pub mod telemetry;
pub mod truth;
