//! The command line's arguments (clap), and the command-line spellings of the library's
//! choices.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use tst_sim::flight::Policy;
use tst_sim::montecarlo::Shard;
use tst_sim::scenario::IntegratorKind;

/// Truth simulator of the tethered space-tug.
#[derive(Debug, Parser)]
#[command(name = "tst-sim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario and write telemetry.csv, summary.json and plots.
    Run(RunArgs),
    /// Find the towing equilibrium, linearise about it, print and write its modes.
    Analyze(AnalyzeArgs),
    /// Run scenarios under hold, reel-only, offset-reel and offset-reel-truth; write a
    /// table and overlay plots (with --runs, a Monte Carlo campaign per policy too).
    Compare(CompareArgs),
    /// Run a Monte Carlo campaign of a scenario with its [dispersions], in parallel.
    Montecarlo(MontecarloArgs),
    /// Merge the outputs of the shards of a Monte Carlo campaign into one.
    Merge(MergeArgs),
    /// Animate a run: an animated GIF (or, with --frame, one PNG) from its telemetry.csv.
    Animate(AnimateArgs),
    /// The capability pre-check of a scenario's initial state; with --envelope, over a grid
    /// of initial rates, beside the closed loop (--simulate).
    Precheck(PrecheckArgs),
    /// Load and validate a scenario file without running it.
    Check {
        /// scenario file (TOML)
        scenario: PathBuf,
    },
}

/// Who commands the winch and the offset (the command-line spelling of [`Policy`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolicyArg {
    /// length and offset held: the uncontrolled case
    Hold,
    /// the flight controller with the offset held at zero (tether length only)
    ReelOnly,
    /// the flight controller: offset and reel laws together
    OffsetReel,
    /// the oracle: the offset and reel laws fed by the true debris attitude and rate
    OffsetReelTruth,
}

impl From<PolicyArg> for Policy {
    fn from(p: PolicyArg) -> Policy {
        match p {
            PolicyArg::Hold => Policy::Hold,
            PolicyArg::ReelOnly => Policy::ReelOnly,
            PolicyArg::OffsetReel => Policy::OffsetReel,
            PolicyArg::OffsetReelTruth => Policy::OffsetReelTruth,
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum IntegratorArg {
    /// fixed-step RK4
    Rk4,
    /// adaptive Dormand–Prince 5(4)
    Adaptive,
}

impl From<IntegratorArg> for IntegratorKind {
    fn from(i: IntegratorArg) -> IntegratorKind {
        match i {
            IntegratorArg::Rk4 => IntegratorKind::Rk4,
            IntegratorArg::Adaptive => IntegratorKind::Adaptive,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// scenario file (TOML)
    pub scenario: PathBuf,
    /// output folder [default: out/<scenario name>/]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// seed of every random stream (sensor noise, dropouts)
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// who commands the winch and the offset
    #[arg(long, value_enum, default_value_t = PolicyArg::OffsetReel)]
    pub policy: PolicyArg,
    /// override the scenario's integrator
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// skip the PNG plots
    #[arg(long)]
    pub no_plots: bool,
    /// no progress bar
    #[arg(long, short)]
    pub quiet: bool,
    /// close the loop through this firmware ELF on QEMU (processor in the loop)
    #[arg(long, value_name = "FIRMWARE_ELF")]
    pub pil: Option<PathBuf>,
    /// also write animation.gif (as `tst-sim animate DIR` at its defaults)
    #[arg(long)]
    pub animate: bool,
}

/// `tst-sim animate`: arguments.
#[derive(Debug, clap::Args)]
pub struct AnimateArgs {
    /// run folder written by `tst-sim run` (telemetry.csv, scene.json)
    pub dir: PathBuf,
    /// frames per second of the animation
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// simulated seconds per second of animation
    #[arg(long, default_value_t = 30.0)]
    pub speed: f64,
    /// output file [default: DIR/animation.gif, or DIR/frame_<T>s.png with --frame]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// write one PNG of the run at this time [s] instead of the GIF
    #[arg(long, value_name = "T")]
    pub frame: Option<f64>,
    /// scenario file of the run, for a folder without scene.json
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// no progress bar
    #[arg(long, short)]
    pub quiet: bool,
}

/// Arguments of `tst-sim analyze`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// scenario file (TOML)
    pub scenario: PathBuf,
    /// output folder for analysis.json [default: out/<scenario name>/]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// print the JSON instead of the table
    #[arg(long)]
    pub json: bool,
}

/// `tst-sim compare`: arguments.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// scenario files (TOML)
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// output folder
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// seed of every random stream of the nominal runs
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// also run, per scenario and policy, a Monte Carlo campaign of this many runs (into
    /// OUT/<scenario>-<policy>-mc/) and write the results tables (OUT/results.md)
    #[arg(long)]
    pub runs: Option<u64>,
    /// campaign seed of those campaigns (with --runs) [default: 1]
    #[arg(long)]
    pub mc_seed: Option<u64>,
    /// worker threads of the campaigns (with --runs) [default: one per core]
    #[arg(long)]
    pub jobs: Option<usize>,
    /// no progress bar
    #[arg(long, short)]
    pub quiet: bool,
}

/// `tst-sim montecarlo`: arguments.
#[derive(Debug, clap::Args)]
pub struct MontecarloArgs {
    /// scenario file (TOML) with a [dispersions] section
    pub scenario: PathBuf,
    /// runs in the whole campaign
    #[arg(long)]
    pub runs: u64,
    /// campaign seed (each run's seed derives from it and the run index)
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// worker threads [default: one per core]
    #[arg(long)]
    pub jobs: Option<usize>,
    /// run only the slice K/N of the campaign (0 ≤ K < N); combine with `tst-sim merge`
    #[arg(long)]
    pub shard: Option<Shard>,
    /// run only run I of the campaign (0 ≤ I < runs) and write its single-run outputs
    /// (telemetry.csv, summary.json, run.csv, plots) [default folder:
    /// out/<scenario name>-mc-run-I/]
    #[arg(long, value_name = "I")]
    pub replay: Option<u64>,
    /// output folder [default: out/<scenario name>-mc/]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// who commands the winch and the offset
    #[arg(long, value_enum, default_value_t = PolicyArg::OffsetReel)]
    pub policy: PolicyArg,
    /// skip the PNG plots
    #[arg(long)]
    pub no_plots: bool,
    /// no progress bar
    #[arg(long, short)]
    pub quiet: bool,
}

/// `tst-sim merge`: arguments.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// output folders of the shards (`tst-sim montecarlo --shard K/N --out DIR`)
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// output folder of the merged campaign
    #[arg(long, default_value = "out/merged")]
    pub out: PathBuf,
    /// skip the PNG plots
    #[arg(long)]
    pub no_plots: bool,
}

/// `tst-sim precheck`: arguments.
#[derive(Debug, clap::Args)]
pub struct PrecheckArgs {
    /// scenario file (TOML)
    pub scenario: PathBuf,
    /// print JSON instead of the report (with --envelope: the grid, the cells, the agreement)
    #[arg(long)]
    pub json: bool,
    /// sweep the initial rate perpendicular to the tether (magnitude × direction); write
    /// envelope.csv, envelope.json and envelope.png
    #[arg(long)]
    pub envelope: bool,
    /// with --envelope: also run the closed loop on every cell, in parallel
    #[arg(long, requires = "envelope")]
    pub simulate: bool,
    /// with --envelope: rates perpendicular to the tether [deg/s], comma-separated values
    /// and start:stop:step ranges [default: 2:40:2]
    #[arg(
        long,
        value_name = "LIST",
        requires = "envelope",
        allow_hyphen_values = true
    )]
    pub rates: Option<String>,
    /// with --envelope: directions of that rate in the plane perpendicular to the tether
    /// [deg] (0° = debris y, 90° = z), values and ranges [default: 0:330:30]
    #[arg(
        long,
        value_name = "LIST",
        requires = "envelope",
        allow_hyphen_values = true
    )]
    pub directions: Option<String>,
    /// with --envelope: output folder [default: out/<scenario name>-precheck/]
    #[arg(long, requires = "envelope")]
    pub out: Option<PathBuf>,
    /// time budget [s] [default: the flight controller's, precheck_budget_s = 120 s]
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub budget: Option<f64>,
    /// who flies the detumble (the pre-check predicts the controller with or without offset)
    #[arg(long, value_enum, default_value_t = PolicyArg::OffsetReel)]
    pub policy: PolicyArg,
    /// with --simulate: seed of every random stream of the runs
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// with --simulate: worker threads [default: one per core]
    #[arg(long)]
    pub jobs: Option<usize>,
    /// with --envelope --simulate: fly N dispersed plants per cell, drawn from the
    /// scenario's [dispersions] (inertia, products, sensor noise, thrust, travel, EA; the
    /// cell's initial rate is kept exactly as the cell defines it: the rate magnitude and
    /// direction dispersions are not applied), the controller configured from the belief;
    /// one row per cell and plant, a cell's loop "yes" only when every plant makes it;
    /// the cells are predicted with the robust verdict (unless --belief-only). Every run
    /// that breaks a SPEC §5 constraint, or misses a predicted yes, is written to
    /// OUT/reproducers/ as a scenario file (the drawn plant, the belief in [controller])
    /// with the `tst-sim run` command that flies it again
    #[arg(long, value_name = "N", requires = "simulate")]
    pub plants: Option<usize>,
    /// with --envelope: predict the cells with the robust verdict (over plants of the
    /// declared [dispersions]) also without --plants
    #[arg(long, requires = "envelope", conflicts_with = "belief_only")]
    pub robust: bool,
    /// the robust verdict over the 64 corners of [dispersions] (the worst case: a yes
    /// holds for every plant of the box) instead of plants drawn from it
    #[arg(long, conflicts_with_all = ["belief_only", "samples"])]
    pub corners: bool,
    /// the robust verdict over N plants drawn uniformly from [dispersions] (a yes: at
    /// most 1 − 0.05^(1/N) of the box's plants miss, at 95 % confidence)
    #[arg(
        long,
        value_name = "N",
        default_value_t = 59,
        conflicts_with = "belief_only"
    )]
    pub samples: u32,
    /// the verdict of the belief alone (the controller's own pre-check), without the
    /// worst case over the declared [dispersions]
    #[arg(long)]
    pub belief_only: bool,
    /// no progress bar
    #[arg(long, short)]
    pub quiet: bool,
}
