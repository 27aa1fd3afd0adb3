//! Why a pre-check verdict or an envelope could not be made.

use std::path::PathBuf;

use crate::plots::PlotError;
use crate::scenario::ScenarioError;
use crate::sim::SimError;

/// Why a pre-check verdict or an envelope could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The policy flies no flight controller, so there is no pre-check.
    #[error("policy {0}: it flies no flight controller, so it has no pre-check (use reel-only or offset-reel)")]
    NoController(&'static str),
    /// The scenario gives the controller an invalid configuration.
    #[error("controller configuration field `{}`: {}", .0.field, .0.reason)]
    ControllerConfig(tst_controller::ConfigError),
    /// Dispersed plants were asked of a scenario that declares no `[dispersions]`.
    #[error("--plants draws the plants from the scenario's [dispersions], and it declares none")]
    NoDispersions,
    /// Zero dispersed plants per cell were asked for.
    #[error("--plants must be at least 1")]
    Plants,
    /// A sampled plant set of zero plants was asked for.
    #[error("--samples must be at least 1")]
    Samples,
    /// The time budget is not a positive, finite number of seconds.
    #[error("the time budget must be a positive, finite number of seconds, got {0}")]
    Budget(f64),
    /// A list of grid values could not be read, or holds a value the grid refuses.
    #[error("{name}: {reason}")]
    Values {
        /// what the list is (`--rates`, `rates_deg_s`)
        name: String,
        /// why it was refused
        reason: String,
    },
    /// A cell's scenario did not validate.
    #[error("cell {rate_deg_s} deg/s at {direction_deg}°: {source}")]
    CellScenario {
        /// [deg/s] the cell's rate perpendicular to the tether
        rate_deg_s: f64,
        /// [deg] the cell's direction
        direction_deg: f64,
        /// why
        source: ScenarioError,
    },
    /// A cell's closed-loop run failed.
    #[error("cell {rate_deg_s} deg/s at {direction_deg}°: {source}")]
    CellRun {
        /// [deg/s] the cell's rate perpendicular to the tether
        rate_deg_s: f64,
        /// [deg] the cell's direction
        direction_deg: f64,
        /// why
        source: SimError,
    },
    /// The worker threads could not be started.
    #[error("cannot start the worker threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// A folder could not be created.
    #[error("cannot create {}: {source}", path.display())]
    CreateDir {
        /// the folder
        path: PathBuf,
        /// why
        source: std::io::Error,
    },
    /// A reproducer's scenario could not be written as TOML.
    #[error("cannot write {} as TOML: {source}", path.display())]
    ScenarioToml {
        /// the file
        path: PathBuf,
        /// why
        source: toml::ser::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// the file
        path: PathBuf,
        /// why
        source: std::io::Error,
    },
    /// `envelope.csv` could not be written.
    #[error("cannot write {}: {source}", path.display())]
    WriteCsv {
        /// the file
        path: PathBuf,
        /// why
        source: csv::Error,
    },
    /// A JSON document could not be made.
    #[error("{}: {source}", path.display())]
    Json {
        /// the file
        path: PathBuf,
        /// why
        source: serde_json::Error,
    },
    /// The map could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl PlanError {
    /// The refusal of the list `name` for `reason`.
    pub(crate) fn values(name: &str, reason: impl Into<String>) -> PlanError {
        PlanError::Values {
            name: name.to_string(),
            reason: reason.into(),
        }
    }
}
