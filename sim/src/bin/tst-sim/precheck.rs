//! `tst-sim precheck`: the pre-check's verdict for a scenario's initial state, or its
//! envelope over a grid of initial rates (with the closed loop beside it).

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use indicatif::ProgressBar;
use serde::Serialize;
use tst_sim::flight::Policy;
use tst_sim::precheck_plan::{
    cells_table, run_envelope, verdict, verdict_text, write_envelope, write_reproducers, Cell,
    Confusion, Envelope, EnvelopeResult, Grid, Planner, PlantSet, Prediction, Progress,
    VerdictJson, DEFAULT_DIRECTIONS, DEFAULT_RATES,
};
use tst_sim::scenario::Scenario;

use crate::args::PrecheckArgs;
use crate::output::{bar, out, outln, Outcome};

/// The envelope's progress bar (none with `--quiet` or without `--simulate`).
struct Bar {
    show: bool,
    bar: OnceLock<ProgressBar>,
    disagree: AtomicU64,
}

impl Progress for Bar {
    fn start(&self, cells: u64) {
        if !self.show {
            return;
        }
        let template = "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} cells ({eta}) {msg}";
        if let Ok(b) = bar(cells, template) {
            let _ = self.bar.set(b);
        }
    }
    fn cell_done(&self, c: &Cell) {
        let Some(bar) = self.bar.get() else {
            return;
        };
        if c.agree == Some(false) {
            let k = self.disagree.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{k} disagree"));
        }
        bar.inc(1);
    }
    fn finish(&self) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
    }
}

/// `--json` of the envelope.
#[derive(Serialize)]
struct EnvelopeJson<'a> {
    #[serde(flatten)]
    result: &'a EnvelopeResult,
    confusion: Option<Confusion>,
    files: &'a [PathBuf],
}

/// The plant set of the robust verdict `a` asks for.
fn plant_set(a: &PrecheckArgs) -> PlantSet {
    if a.corners {
        PlantSet::Corners
    } else {
        PlantSet::Sampled { plants: a.samples }
    }
}

/// Run `tst-sim precheck`.
pub fn precheck(a: &PrecheckArgs) -> Outcome {
    let scenario = Scenario::load(&a.scenario)?;
    let policy = Policy::from(a.policy);
    if a.envelope {
        return envelope(a, scenario, policy);
    }
    if a.belief_only {
        let v = verdict(&scenario, policy, a.budget)?;
        if a.json {
            let j = VerdictJson::belief(scenario.name(), &v);
            outln!("{}", serde_json::to_string_pretty(&j)?);
        } else {
            out!("{}", verdict_text(scenario.name(), &v));
        }
        return Ok(());
    }
    let r = Planner::with_set(&scenario, policy, a.budget, plant_set(a))?.robust_verdict(&scenario);
    if a.json {
        let j = VerdictJson::robust(scenario.name(), &r);
        outln!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        out!(
            "{}",
            tst_sim::precheck_plan::robust_text(scenario.name(), &r)
        );
    }
    Ok(())
}

fn envelope(a: &PrecheckArgs, scenario: Scenario, policy: Policy) -> Outcome {
    let grid = Grid::parse(
        a.rates.as_deref().unwrap_or(DEFAULT_RATES),
        "--rates",
        a.directions.as_deref().unwrap_or(DEFAULT_DIRECTIONS),
        "--directions",
    )?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-precheck", scenario.name())));
    let (nr, nd) = (grid.rates_deg_s().len(), grid.directions_deg().len());
    let e = Envelope {
        scenario,
        policy,
        grid,
        budget_s: a.budget,
        simulate: a.simulate,
        seed: a.seed,
        jobs: a.jobs,
        plants: a.plants,
        prediction: if !a.belief_only && (a.robust || a.plants.is_some()) {
            Prediction::Robust
        } else {
            Prediction::Belief
        },
        plant_set: plant_set(a),
    };
    let progress = Bar {
        show: a.simulate && !a.quiet,
        bar: OnceLock::new(),
        disagree: AtomicU64::new(0),
    };
    let start = std::time::Instant::now();
    let r = run_envelope(&e, &progress)?;
    let wall_s = start.elapsed().as_secs_f64();
    let mut files = write_envelope(&out, &r)?;
    let reproducers = write_reproducers(&out, &r)?;
    let n_reproducers = reproducers.len();
    files.extend(reproducers);
    let confusion = r.confusion();
    if a.json {
        let j = EnvelopeJson {
            result: &r,
            confusion,
            files: &files,
        };
        outln!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    let m = &r.meta;
    let n = r.cells.len();
    let runs = m.run_duration_s.map_or("pre-check only".to_string(), |d| {
        format!("closed loop simulated (runs of {d:.0} s, seed {})", m.seed)
    });
    let plants = m.plants.map_or(String::new(), |p| {
        format!(" × {p} dispersed plants = {n} runs")
    });
    outln!(
        "{}: envelope of {} cells ({nr} rates × {nd} directions){plants}, policy {}, budget {:.0} s; {runs}; {wall_s:.1} s wall",
        m.scenario,
        nr * nd,
        m.policy.as_str(),
        m.budget_s
    );
    let count = |f: &dyn Fn(&Cell) -> bool| r.cells.iter().filter(|c| f(c)).count();
    // one row per cell and plant: a cell counted once, at its first plant
    let first = |c: &Cell| c.plant.is_none_or(|p| p == 1);
    let cells = count(&first);
    let predicted = match (m.prediction, m.plant_set) {
        (Prediction::Robust, Some(set)) => format!("robust pre-check (over {})", set.label()),
        _ => "pre-check".to_string(),
    };
    outln!(
        "  {predicted}: within the budget in {} of {cells} cells",
        count(&|c| first(c) && c.predicted_within_budget)
    );
    if let Some(c) = confusion {
        let plants = m
            .plants
            .map_or(String::new(), |p| format!(" (every one of its {p} plants)"));
        outln!(
            "  closed loop: within the budget with every constraint met in {} of {cells} cells{plants}",
            c.yes_yes + c.no_yes
        );
        print_confusion("cells", &c);
        if let (Some(_), Some(rc)) = (m.plants, r.row_confusion()) {
            outln!(
                "  closed loop, per plant: within the budget in {} of {n} runs, with every constraint met in {}",
                count(&|c| c.simulated_within_budget == Some(true)),
                rc.yes_yes + rc.no_yes
            );
            print_confusion("runs (cell × plant)", &rc);
        }
        if c.agreeing() < c.cells() || r.disagreements().next().is_some() {
            outln!("  where they disagree:");
            out!("{}", cells_table(&r, false));
        }
    }
    if n_reproducers > 0 {
        outln!(
            "  {n_reproducers} dispersed-plant runs broke a constraint or missed a predicted yes: their scenario files in {} (each one's header says how to fly it again)",
            out.join("reproducers").display()
        );
    }
    outln!("  wrote {}", out.display());
    Ok(())
}

/// The agreement line of `c`, over `what`.
fn print_confusion(what: &str, c: &Confusion) {
    outln!(
        "  agreement {}/{} {what} ({:.1} %): both yes {}, both no {}, false yes (pre-check yes, loop misses the budget or a constraint) {}, pre-check no but loop yes {}",
        c.agreeing(),
        c.cells(),
        100.0 * c.agreement(),
        c.yes_yes,
        c.no_no,
        c.yes_no,
        c.no_yes
    );
}
