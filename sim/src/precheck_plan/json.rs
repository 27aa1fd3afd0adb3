//! The layout of `tst-sim precheck --json` (and of the Python package's `tst.precheck`):
//! the belief's verdict, and the robust one beside it. One definition for both, so the two
//! cannot drift apart.

use serde::Serialize;

use super::verdict::{Corner, CornerVerdict, PlantSet, RobustVerdict, Verdict};

/// The verdict as `--json` writes it: the belief's verdict (as with `--belief-only`), and
/// the robust one beside it.
#[derive(Debug, Serialize)]
pub struct VerdictJson<'a> {
    /// the scenario's name
    pub scenario: &'a str,
    /// the belief's verdict, its fields at the top level
    #[serde(flatten)]
    pub verdict: &'a Verdict,
    /// the verdict over the declared uncertainty (absent with `--belief-only`)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustJson<'a>>,
}

impl<'a> VerdictJson<'a> {
    /// The belief's verdict alone (`--belief-only`).
    pub fn belief(scenario: &'a str, verdict: &'a Verdict) -> Self {
        VerdictJson {
            scenario,
            verdict,
            robust: None,
        }
    }

    /// The robust verdict `r`, with its belief's at the top level.
    pub fn robust(scenario: &'a str, r: &'a RobustVerdict) -> Self {
        VerdictJson {
            scenario,
            verdict: &r.belief,
            robust: Some(RobustJson::of(r)),
        }
    }
}

/// The robust verdict in `--json`.
#[derive(Debug, Serialize)]
pub struct RobustJson<'a> {
    /// which plants of the box: "corners", or {"sampled": {"plants": N}}
    pub set: PlantSet,
    /// [-] with a sampled set and a yes: the share of the box's plants that may miss, at
    /// 95 % confidence
    #[serde(skip_serializing_if = "Option::is_none")]
    pub miss_bound_95: Option<f64>,
    /// [-] every plant of the declared uncertainty stabilizes within the budget
    pub within_budget: bool,
    /// [-] the scenario declares `[dispersions]`
    pub dispersed: bool,
    /// [-] plants evaluated (the belief and the set's)
    pub plants: usize,
    /// [-] of which within the budget
    pub plants_within_budget: usize,
    /// the worst plant's factors, as text
    pub worst_plant: String,
    /// the worst plant, its factors, and its full verdict
    pub worst: &'a CornerVerdict,
    /// every plant: its factors, verdict and predicted time
    pub corners: Vec<CornerLine>,
}

/// One plant of the robust verdict in `--json`.
#[derive(Debug, Serialize)]
pub struct CornerLine {
    /// the plant's factors
    pub corner: Corner,
    /// [-] predicted within the budget
    pub within_budget: bool,
    /// [-] capturable without spin-down
    pub capturable: bool,
    /// [s] predicted time to stabilize (None: never)
    pub time_to_stabilize_s: Option<f64>,
}

impl<'a> RobustJson<'a> {
    /// The `--json` form of `r`.
    pub fn of(r: &'a RobustVerdict) -> Self {
        RobustJson {
            set: r.set,
            miss_bound_95: r.set.miss_bound_95().filter(|_| r.within_budget),
            within_budget: r.within_budget,
            dispersed: r.dispersed,
            plants: r.corners.len(),
            plants_within_budget: r.plants_within_budget(),
            worst_plant: r.worst().corner.label(),
            worst: r.worst(),
            corners: r
                .corners
                .iter()
                .map(|c| CornerLine {
                    corner: c.corner,
                    within_budget: c.verdict.within_budget(),
                    capturable: c.verdict.report.capturable,
                    time_to_stabilize_s: c.verdict.time_to_stabilize_s(),
                })
                .collect(),
        }
    }
}
