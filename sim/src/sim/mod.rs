//! The closed loop (SPEC §5, §6): [`Simulation`] advances the truth, the simulated
//! devices and a policy one control tick at a time, and gives the telemetry rows and the
//! summary of the run.
//!
//! - `run`: [`Simulation`] and its errors; `options`: [`RunOptions`];
//! - `measures`: the SPEC §5 measures of the truth at one instant;
//! - `summary`: `summary.json`;
//! - `timescale`: the run's time scale `t*` (SPEC §5).
//!
//! Tick by tick, the loop is open to the caller: here the uncontrolled case
//! ([`Policy::Hold`](crate::flight::Policy::Hold): length and offset held) for two
//! seconds, the truth read after every tick:
//!
//! ```
//! use tst_sim::flight::Policy;
//! use tst_sim::scenario::Scenario;
//! use tst_sim::sim::{RunOptions, Simulation};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/detumble.toml");
//! let scenario = Scenario::load(std::path::Path::new(path))?;
//! let options = RunOptions { seed: 1, policy: Policy::Hold };
//! let mut sim = Simulation::new(&scenario, options)?;
//! assert!(sim.last_outputs().is_none()); // no controller flies `hold`
//! let mut rows = Vec::new();
//! while sim.time_s() < 2.0 {
//!     rows.push(sim.step()?);
//! }
//! assert_eq!(sim.n_ticks(), 9000); // 900 s at 10 Hz
//! assert_eq!(rows.len(), 20);
//! assert!(rows.iter().all(|r| r.cmd_reel_rate == 0.0 && r.len == 50.0));
//! // the debris still spins at its initial (0.3, 4, -2) deg/s: |ω| ≈ 4.48 deg/s
//! let w = |r: &tst_sim::telemetry::Row| (r.w2_x.powi(2) + r.w2_y.powi(2) + r.w2_z.powi(2)).sqrt();
//! assert!((w(&rows[0]).to_degrees() - 4.48).abs() < 0.1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod measures;
mod options;
mod run;
mod summary;
mod timescale;

pub use measures::{measure, measure_with, Measures};
pub use options::RunOptions;
pub use run::{Decision, SimError, Simulation};
pub use summary::{crossing_period, LumpedTetherSummary, RunOutput, Summary, LOW_TENSION_N};
pub use timescale::TimeScale;
