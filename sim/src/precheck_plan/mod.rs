//! The capability pre-check as a planning tool (`tst-sim precheck`): its verdict for a
//! scenario's initial state, made as the flight controller makes it, and its envelope:
//! the verdict over a grid of initial rates perpendicular to the tether (magnitude ×
//! direction), set beside the closed loop's outcome on the same cells.
//!
//! - `verdict`: [`verdict`] (and [`verdict_text`]), the pre-check of one initial state for
//!   the belief; [`robust_verdict`] (and [`robust_text`]), over plants of the declared
//!   `[dispersions]` ([`PlantSet`]: sampled, or the corners for the worst case; [`Corner`]); [`Planner`], both made once for a
//!   scenario and its cells;
//! - `grid`: [`Grid`] and the lists it is written as ([`parse_values`]);
//! - `envelope`: [`run_envelope`], in parallel, with a [`Progress`] hook;
//! - `files`: `envelope.csv`, `envelope.json` and `envelope.png` ([`write_envelope`]);
//!   `map`: the PNG; `error`: [`PlanError`].
//!
//! A study: it uses the flight configuration (`flight`), the scenario, the closed loop
//! (`sim`), the initial state's frames (`model`) and the plots' fonts. Usage and the
//! tumbling scenario's envelope: `docs/precheck.md`, "Planning with the pre-check".

mod envelope;
mod error;
mod files;
mod grid;
mod json;
mod map;
mod verdict;

pub use envelope::{
    run_envelope, Cell, Confusion, Envelope, EnvelopeMeta, EnvelopeResult, Plane, Prediction,
    Progress, Reproducer, HOLD_S,
};
pub use error::PlanError;
pub use files::{cells_table, write_envelope, write_reproducers};
pub use grid::{parse_values, Grid, DEFAULT_DIRECTIONS, DEFAULT_RATES, MAX_VALUES};
pub use json::{CornerLine, RobustJson, VerdictJson};
pub use verdict::{
    budget_of, limit_text, plant_line, robust_text, robust_verdict, verdict, verdict_text, Corner,
    CornerVerdict, Planner, PlantSet, RobustVerdict, Verdict, SAMPLE_SEED,
};
