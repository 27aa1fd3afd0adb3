//! The envelope's files: `envelope.csv` (one row per cell), `envelope.json` (what the
//! envelope was and its agreement counts) and `envelope.png` (the map).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::envelope::{Cell, Confusion, EnvelopeMeta, EnvelopeResult};
use super::error::PlanError;
use super::map::write_map;

/// `envelope.json`: the envelope's description and its agreement.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    meta: &'a EnvelopeMeta,
    /// [-] cells
    cells: usize,
    /// agreement counts over the simulated cells (none when not simulated): a false yes
    /// is a pre-check yes where the loop misses the budget or violates a constraint; with
    /// dispersed plants a cell's loop says yes only when every plant does
    confusion: Option<Confusion>,
    /// [-] share of the simulated cells where the verdicts agree
    agreement: Option<f64>,
    /// with dispersed plants: the agreement counts per row (cell × plant)
    #[serde(skip_serializing_if = "Option::is_none")]
    row_confusion: Option<Confusion>,
}

/// Write `envelope.csv`, `envelope.json` and `envelope.png` of `r` into `dir` (created
/// if missing); returns the files written.
pub fn write_envelope(dir: &Path, r: &EnvelopeResult) -> Result<Vec<PathBuf>, PlanError> {
    std::fs::create_dir_all(dir).map_err(|source| PlanError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    let csv_path = dir.join("envelope.csv");
    let csv_err = |source| PlanError::WriteCsv {
        path: csv_path.clone(),
        source,
    };
    let mut w = csv::Writer::from_path(&csv_path).map_err(csv_err)?;
    for c in &r.cells {
        w.serialize(c).map_err(csv_err)?;
    }
    w.flush().map_err(|source| PlanError::Write {
        path: csv_path.clone(),
        source,
    })?;
    let json_path = dir.join("envelope.json");
    let confusion = r.confusion();
    let summary = Summary {
        meta: &r.meta,
        cells: r.cells.len(),
        confusion,
        agreement: confusion.map(|c| c.agreement()),
        row_confusion: r.meta.plants.and(r.row_confusion()),
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|source| PlanError::Json {
        path: json_path.clone(),
        source,
    })?;
    std::fs::write(&json_path, json + "\n").map_err(|source| PlanError::Write {
        path: json_path.clone(),
        source,
    })?;
    let png_path = dir.join("envelope.png");
    write_map(&png_path, r)?;
    Ok(vec![csv_path, json_path, png_path])
}

/// [-] file names of the reproducers: `rate<R>_dir<D>_plant<K>.toml`
fn reproducer_name(c: &Cell) -> String {
    format!(
        "rate{}_dir{}_plant{}.toml",
        c.rate_deg_s,
        c.direction_deg,
        c.plant.unwrap_or(0)
    )
}

/// Write the scenario file of every row that carries a [`Reproducer`](super::envelope::Reproducer)
/// (a dispersed-plant run that broke a SPEC §5 constraint, or missed a predicted yes) into
/// `dir/reproducers/`, after removing the reproducers an earlier envelope left there; each
/// file says in its header how `tst-sim run` flies it again. Returns the files written
/// (none, and no directory, when no row has one).
pub fn write_reproducers(dir: &Path, r: &EnvelopeResult) -> Result<Vec<PathBuf>, PlanError> {
    let sub = dir.join("reproducers");
    if let Ok(old) = std::fs::read_dir(&sub) {
        for f in old.flatten() {
            let name = f.file_name().to_string_lossy().into_owned();
            if name.starts_with("rate") && name.ends_with(".toml") {
                std::fs::remove_file(f.path()).map_err(|source| PlanError::Write {
                    path: f.path(),
                    source,
                })?;
            }
        }
    }
    let mut written = Vec::new();
    for c in &r.cells {
        let Some(rep) = &c.reproducer else {
            continue;
        };
        std::fs::create_dir_all(&sub).map_err(|source| PlanError::CreateDir {
            path: sub.clone(),
            source,
        })?;
        let path = sub.join(reproducer_name(c));
        let body = toml::to_string(&rep.file).map_err(|source| PlanError::ScenarioToml {
            path: path.clone(),
            source,
        })?;
        let opt = |v: Option<f64>| v.map_or("never".to_string(), |x| format!("{x:.1} s"));
        let header = format!(
            "# Reproducer: envelope of {} (seed {}), cell {} deg/s at {} deg, plant {}.\n\
             # The drawn plant is the truth below; [controller] holds what the controller believed.\n\
             # Closed loop: stabilized {}, slack {}, constraints met {}; pre-check: within the budget {}.\n\
             # Fly it again: tst-sim run {} --seed {} --policy {}\n\n",
            r.meta.scenario,
            r.meta.seed,
            c.rate_deg_s,
            c.direction_deg,
            c.plant.unwrap_or(0),
            opt(c.simulated_time_s),
            opt(c.simulated_slack_s),
            c.simulated_constraints_met.unwrap_or(false),
            c.predicted_within_budget,
            path.display(),
            rep.seed,
            rep.policy.as_str(),
        );
        std::fs::write(&path, header + &body).map_err(|source| PlanError::Write {
            path: path.clone(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}

/// The envelope as a Markdown table: one row per disagreeing cell (all cells with
/// `all`), with both verdicts and times.
pub fn cells_table(r: &EnvelopeResult, all: bool) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let plants = r.meta.plants.is_some();
    let _ = writeln!(
        s,
        "| {}ω⊥0 [deg/s] | direction [deg] | pre-check: within {:.0} s | closed loop | slack [s] | Safe [s] | peak tension [N] | constraints |",
        if plants { "plant | " } else { "" },
        r.meta.budget_s
    );
    let _ = writeln!(
        s,
        "|{}---|---|---|---|---|---|---|---|",
        if plants { "---|" } else { "" }
    );
    let yes = |b: bool| if b { "yes" } else { "no" };
    let time = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.0} s"));
    let opt = |x: Option<f64>, p: usize| x.map_or("–".to_string(), |x| format!("{x:.p$}"));
    for c in r.cells.iter().filter(|c| all || c.agree == Some(false)) {
        let _ = writeln!(
            s,
            "| {}{} | {} | {} ({}) | {} | {} | {} | {} | {} |",
            c.plant.map_or(String::new(), |p| format!("{p} | ")),
            c.rate_deg_s,
            c.direction_deg,
            yes(c.predicted_within_budget),
            time(c.predicted_time_s),
            c.simulated_within_budget
                .map_or("not simulated".to_string(), |w| format!(
                    "{} ({})",
                    yes(w),
                    time(c.simulated_time_s)
                )),
            opt(c.simulated_slack_s, 1),
            opt(c.simulated_safe_s, 1),
            opt(c.simulated_peak_tension_n, 0),
            c.simulated_constraints_met
                .map_or("–", |m| if m { "met" } else { "violated" }),
        );
    }
    s
}
