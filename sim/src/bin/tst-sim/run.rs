//! `tst-sim run`: one scenario, its telemetry, summary, scene and plots (and, with
//! `--animate`, its animation).

use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use tst_sim::animate::Scene;
use tst_sim::flight::Policy;
use tst_sim::pil::PilOptions;
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, RunOutput, Simulation, Summary};
use tst_sim::{plots, telemetry};

use crate::animate::animate;
use crate::args::{AnimateArgs, RunArgs};
use crate::output::{bar, outln, Outcome};

/// Run `tst-sim run`.
pub fn run(args: RunArgs) -> Outcome {
    let mut scenario = Scenario::load(&args.scenario)?;
    if let Some(i) = args.integrator {
        scenario.file.integrator.kind = i.into();
    }
    let policy = Policy::from(args.policy);
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(scenario.name()));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let options = RunOptions {
        seed: args.seed,
        policy,
    };
    let (sim, pil_stats) = match &args.pil {
        None => (Simulation::new(&scenario, options)?, None),
        Some(elf) => {
            let (sim, stats) =
                tst_sim::pil::simulation(&scenario, options, elf, &PilOptions::default())?;
            (sim, Some(stats))
        }
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        bar(
            sim.n_ticks() + 1,
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} ticks ({eta})",
        )?
    };
    let result = sim.run(|k, _| {
        if k % 50 == 0 {
            bar.set_position(k);
        }
    })?;
    bar.finish_and_clear();
    let title = format!("{} ({})", scenario.name(), policy.as_str());
    write_outputs(&out, &title, &result, !args.no_plots)?;
    Scene::from_scenario(&scenario).write(&out)?;
    print_summary(&result.summary);
    if let Some(p) = pil_stats {
        outln!("{}", p.borrow().summary());
    }
    outln!("  wrote {}", out.display());
    if args.animate {
        animate(&AnimateArgs {
            dir: out,
            fps: 10.0,
            speed: 30.0,
            out: None,
            frame: None,
            scenario: None,
            quiet: args.quiet,
        })?;
    }
    Ok(())
}

/// Write the single-run outputs into `out`: `telemetry.csv`, `summary.json` and, with
/// `plots`, the PNG plots titled `title`.
pub fn write_outputs(out: &Path, title: &str, result: &RunOutput, plots: bool) -> Outcome {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let csv_path = out.join("telemetry.csv");
    telemetry::write_csv(&csv_path, &result.rows)
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    if !result.tether.is_empty() {
        let tether_path = out.join("tether.csv");
        telemetry::write_tether_csv(&tether_path, &result.tether)
            .map_err(|e| format!("cannot write {}: {e}", tether_path.display()))?;
    }
    let json_path = out.join("summary.json");
    let json = serde_json::to_string_pretty(&result.summary)?;
    std::fs::write(&json_path, json + "\n")
        .map_err(|e| format!("cannot write {}: {e}", json_path.display()))?;
    if plots {
        plots::write_run_plots(out, title, &result.rows)
            .map_err(|e| format!("plotting failed: {e}"))?;
    }
    Ok(())
}

/// Print the summary of a run (its outcome, constraints and time scale).
pub fn print_summary(s: &Summary) {
    outln!(
        "{}: policy {}, {} s simulated in {:.2} s wall (×{:.0} real time)",
        s.scenario,
        s.policy.as_str(),
        s.duration_s,
        s.wall_time_s,
        s.real_time_factor
    );
    let over = s
        .stabilization_over_t_star
        .map_or(String::new(), |r| format!(" = {r:.2} t*"));
    outln!(
        "  stabilized: {} (from {}{over}); final ω⊥ {:.3} deg/s, ω∥ {:.3} deg/s, anchor angle {:.2}°",
        s.stabilized,
        s.stabilization_time_s
            .map_or("never".into(), |t| format!("{t:.1} s")),
        s.final_w_perp_deg_s,
        s.final_w_par_deg_s,
        s.final_anchor_angle_deg
    );
    outln!(
        "  t* {}; peak anchor angle {:.1}°, tension after 10 s in [{:.2}, {:.2}] N{}, slack {:.1} s, min separation {:.2} m",
        s.t_star_s.map_or("undefined".into(), |t| format!("{t:.2} s")),
        s.peak_anchor_angle_deg,
        s.min_tension_after_10s_n,
        s.max_tension_after_10s_n,
        s.first_low_tension_s
            .map_or(String::new(), |t| format!(" (below 2 N first at {t:.1} s)")),
        s.slack_s,
        s.min_separation_m
    );
    if let Some(l) = &s.lumped_tether {
        outln!(
            "  lumped tether: {} beads of {:.3e} kg; peak segment tension {:.2} N, debris end in [{:.2}, {:.2}] N after 10 s, some segment slack {:.1} s",
            l.nodes,
            l.bead_mass_kg,
            l.peak_segment_tension_n,
            l.min_debris_end_tension_after_10s_n,
            l.peak_debris_end_tension_n,
            l.any_segment_slack_s
        );
    }
    if let Some(b) = &s.controller_belief {
        outln!("  {}", b.line());
    }
}
