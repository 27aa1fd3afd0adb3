//! Monte Carlo campaigns: many runs of one scenario with its parameters dispersed as the
//! scenario's `[dispersions]` section declares, in parallel, sharded for clusters.
//!
//! Every run's seed is derived from the campaign seed and the run index alone, so a run's
//! applied parameters and outcome do not depend on `--jobs` or on the sharding; `merge`
//! of the shards of a campaign writes the same files, byte for byte, as the unsharded
//! campaign. Format, outputs and the SLURM recipe: `docs/montecarlo.md`.
//!
//! The truth (model and simulated devices) runs the dispersed scenario; the flight
//! controller is configured from the *nominal* scenario, as a mission team would load it:
//! it does not know the dispersed inertia, thrust, stiffness or noise levels.

//!
//! - `campaign`: [`Campaign`], [`run_campaign`], [`replay_run`], [`merge`], the
//!   [`Progress`] hook;
//! - `run`: one run, and its [`Replay`]; `disperse`: its draws; `seeds`: its seed; `shard`: [`Shard`];
//! - `records`: the rows of `runs.csv` and `campaign.json`; `files`: reading and writing
//!   them; `stats`: `summary.json`; `plots`: the PNG plots; `error`: [`CampaignError`].
//!
//! A tiny campaign from Rust (three dispersed runs of 20 s, on one thread, without plots),
//! and the same campaign in two shards merged:
//!
//! ```
//! use tst_sim::flight::Policy;
//! use tst_sim::montecarlo::{merge, run_campaign, run_seed, Campaign, Shard};
//! use tst_sim::scenario::Scenario;
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/detumble.toml");
//! let text = std::fs::read_to_string(path)?.replace("duration_s = 900.0", "duration_s = 20.0");
//! let out = std::env::temp_dir().join(format!("tst-doc-campaign-{}", std::process::id()));
//! let campaign = Campaign {
//!     scenario: Scenario::from_toml_str(&text)?,
//!     policy: Policy::OffsetReel,
//!     runs: 3,
//!     seed: 2718,
//!     jobs: Some(1),
//!     shard: None,
//!     out: out.join("whole"),
//!     plots: false,
//! };
//! let records = run_campaign(&campaign, &())?;
//! assert_eq!(records.len(), 3);
//! for (i, r) in records.iter().enumerate() {
//!     assert_eq!((r.run, r.seed), (i as u64, run_seed(2718, i as u64)));
//!     assert_eq!(r.status, "ok");
//!     assert!((0.8..=1.2).contains(&r.inertia_scale)); // principal moments ±20 %
//! }
//! // the draws differ from run to run
//! assert_ne!(records[0].rate_deg_s, records[1].rate_deg_s);
//! let whole = std::fs::read(out.join("whole/runs.csv"))?;
//!
//! // the same campaign cut in two shards, then merged: the same runs.csv, byte for byte
//! let mut dirs = Vec::new();
//! for index in 0..2 {
//!     let dir = out.join(format!("shard{index}"));
//!     let shard = Some(Shard { index, count: 2 });
//!     run_campaign(&Campaign { shard, out: dir.clone(), ..campaign.clone() }, &())?;
//!     dirs.push(dir);
//! }
//! merge(&dirs, &out.join("merged"), false)?;
//! assert_eq!(std::fs::read(out.join("merged/runs.csv"))?, whole);
//! std::fs::remove_dir_all(&out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod campaign;
mod disperse;
mod error;
mod files;
mod plots;
mod records;
mod run;
mod seeds;
mod shard;
mod stats;

pub use campaign::{merge, replay_run, run_campaign, Campaign, Progress};
pub(crate) use disperse::disperse;
pub use error::CampaignError;
pub use files::write_runs_csv;
pub use records::{CampaignMeta, RunRecord};
pub use run::{Replay, ReplayFailure};
pub use seeds::run_seed;
pub use shard::{Shard, ShardError};
pub use stats::{wilson_interval, CampaignSummary, Percentiles};
