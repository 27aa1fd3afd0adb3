//! `tst-sim precheck` (issue 15 item 5): the pre-check's verdict for a scenario's initial
//! state, and its envelope beside the closed loop. Every number the command writes is
//! checked against what the test computes on its own: the cell's scenario built here from
//! its definition (`(axial, r cos ψ, r sin ψ)` deg/s in `B2` for a tether along `x`), a
//! direct `Simulation` run of it, and a direct call of `tst_controller::precheck` with the
//! controller's parameters, the rate, `e = x` and the towing tension `T_n`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::Vector3;
use tst_controller::{precheck, Params, PrecheckReport, NEVER_S};
use tst_sim::flight::{controller_config, Policy};
use tst_sim::precheck_plan::{
    parse_values, robust_verdict, run_envelope, Corner, Envelope, Grid, Plane, Planner, PlantSet,
    Prediction, DEFAULT_DIRECTIONS, DEFAULT_RATES, HOLD_S,
};
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, Simulation};
use tst_testkit::{load, scenario_path};

fn tst_sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tst-sim"))
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tst-sim-precheck-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The tumbling scenario with the initial rate `(1, r cos ψ, r sin ψ)` deg/s (its own axial
/// 1 deg/s; its tether lies along the debris `x` axis) and runs of `duration_s`.
fn tumbling_cell(rate_deg_s: f64, direction_deg: f64, duration_s: f64) -> Scenario {
    let mut f = load("tumbling.toml").file;
    let d = direction_deg.to_radians();
    f.debris.initial_rate_deg_s = [1.0, rate_deg_s * d.cos(), rate_deg_s * d.sin()];
    f.duration_s = duration_s;
    Scenario::from_file(f).expect("a valid cell")
}

/// The controller's pre-check of a scenario's initial state, called directly: the
/// parameters of the flight configuration, the scenario's initial rate, `e = x`, `T_n`.
fn direct_precheck(s: &Scenario, budget_s: f32) -> PrecheckReport {
    let cfg = controller_config(s, true);
    let params = Params::new(&cfg).expect("a valid controller configuration");
    let w = Vector3::from(s.file.debris.initial_rate_deg_s).map(|x| x.to_radians() as f32);
    precheck(
        params.precheck(),
        w,
        Vector3::x(),
        cfg.nominal_tension_n(),
        budget_s,
    )
}

fn assert_time_close(from_tool: Option<f64>, direct: &PrecheckReport, what: &str) {
    match from_tool {
        None => assert!(
            direct.time_to_stabilize_s >= NEVER_S,
            "{what}: tool says never, direct {}",
            direct.time_to_stabilize_s
        ),
        Some(t) => {
            let d = f64::from(direct.time_to_stabilize_s);
            assert!(
                (t - d).abs() <= 1e-4 * d.max(1.0),
                "{what}: tool {t} s, direct {d} s"
            );
        }
    }
}

/// The width and height of a PNG from its IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).expect("the PNG");
    assert!(
        b.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is no PNG",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn field<'a>(row: &'a csv::StringRecord, header: &csv::StringRecord, name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

fn opt_f64(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse().expect("a number"))
}

#[test]
fn envelope_writes_the_map_and_the_csv_and_each_cell_equals_a_single_run() {
    let dir = tmp_dir("envelope");
    let budget_s = 150.0;
    let out = tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .args(["--envelope", "--simulate", "--quiet", "--jobs", "2"])
        .args(["--rates", "6,24,34", "--directions", "0,120:250:130"])
        .args(["--budget", "150", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = ok(&out);
    assert!(stdout.contains("envelope of 9 cells"), "{stdout}");
    assert!(stdout.contains("agreement"), "{stdout}");

    assert_eq!(png_size(&dir.join("envelope.png")), (1560, 820));
    assert!(std::fs::metadata(dir.join("envelope.png")).unwrap().len() > 20_000);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("envelope.json")).unwrap()).unwrap();
    assert_eq!(summary["budget_s"], 150.0);
    assert_eq!(summary["run_duration_s"], budget_s + HOLD_S);
    assert_eq!(summary["cells"], 9);

    let mut rd = csv::Reader::from_path(dir.join("envelope.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 9, "one row per cell");
    let cells: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            (
                field(r, &header, "rate_deg_s").parse().unwrap(),
                field(r, &header, "direction_deg").parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        cells,
        [6.0, 24.0, 34.0]
            .iter()
            .flat_map(|&r| [0.0, 120.0, 250.0].map(|d| (r, d)))
            .collect::<Vec<_>>(),
        "the grid, rate by rate"
    );
    let (mut yes, mut no, mut agree) = (0, 0, 0);
    for (row, &(r, d)) in rows.iter().zip(&cells) {
        let what = format!("{r} deg/s at {d}°");
        let s = tumbling_cell(r, d, budget_s + HOLD_S);
        // the closed loop, run here
        let run = Simulation::new(
            &s,
            RunOptions {
                seed: 1,
                policy: Policy::OffsetReel,
            },
        )
        .unwrap()
        .run(|_, _| {})
        .unwrap();
        let t_sim = run.summary.stabilization_time_s;
        let sim_ok = t_sim.is_some_and(|t| t <= budget_s);
        assert_eq!(
            opt_f64(field(row, &header, "simulated_time_s")),
            t_sim,
            "{what}"
        );
        assert_eq!(
            field(row, &header, "simulated_within_budget"),
            sim_ok.to_string(),
            "{what}"
        );
        assert_eq!(
            opt_f64(field(row, &header, "simulated_peak_tension_n")),
            Some(run.summary.peak_tension_n),
            "{what}"
        );
        // the pre-check, called here
        let rep = direct_precheck(&s, budget_s as f32);
        assert_eq!(
            field(row, &header, "predicted_within_budget"),
            rep.stabilizable_within_budget.to_string(),
            "{what}"
        );
        assert_eq!(
            field(row, &header, "predicted_capturable"),
            rep.capturable.to_string(),
            "{what}"
        );
        assert_time_close(
            opt_f64(field(row, &header, "predicted_time_s")),
            &rep,
            &what,
        );
        let pred_ok = rep.stabilizable_within_budget;
        // the loop's "yes": within the budget and every constraint met
        let s5 = &run.summary;
        let met = s5.min_tension_after_10s_n >= 2.0
            && s5.max_tension_after_10s_n <= 500.0
            && s5.min_separation_m >= 10.0;
        assert_eq!(
            field(row, &header, "simulated_constraints_met"),
            met.to_string(),
            "{what}"
        );
        let loop_ok = sim_ok && met;
        assert_eq!(
            field(row, &header, "agree"),
            (pred_ok == loop_ok).to_string(),
            "{what}"
        );
        if sim_ok {
            yes += 1;
        } else {
            no += 1;
        }
        if pred_ok == loop_ok {
            agree += 1;
        }
    }
    assert!(yes > 0 && no > 0, "the cells hold both outcomes");
    let c = &summary["confusion"];
    let agreeing = c["yes_yes"].as_u64().unwrap() + c["no_no"].as_u64().unwrap();
    assert_eq!(agreeing, agree, "{c}");
}

#[test]
fn the_verdict_is_the_controllers_precheck_of_the_initial_state() {
    let out = tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(&out)).unwrap();
    let s = load("tumbling.toml");
    // the budget the flight controller is configured with
    let params = Params::new(&controller_config(&s, true)).unwrap();
    let budget_s = params.precheck().budget_s();
    assert_eq!(v["budget_s"].as_f64(), Some(f64::from(budget_s)));
    let rep = direct_precheck(&s, budget_s);
    let r = &v["report"];
    assert_eq!(r["capturable"], rep.capturable);
    assert_eq!(
        r["stabilizable_within_budget"],
        rep.stabilizable_within_budget
    );
    let close = |key: &str, direct: f32| {
        let got = r[key].as_f64().unwrap();
        let d = f64::from(direct);
        assert!(
            (got - d).abs() <= 1e-4 * d.abs().max(1e-3),
            "{key}: {got} against {d}"
        );
    };
    close("time_to_stabilize_s", rep.time_to_stabilize_s);
    close("residual_axial_spin_rad_s", rep.residual_axial_spin_rad_s);
    close("energy_j", rep.energy_j);
    close("capture_energy_j", rep.capture_energy_j);
    close("omega_perp_rad_s", rep.omega_perp_rad_s);
    close("tension_used_n", rep.tension_used_n);
    // what it was given: the scenario's rate relative to O, the tether along x, T_n
    let w: Vec<f64> = v["omega_rel_b2_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_degrees())
        .collect();
    for (got, want) in w.iter().zip([1.0, 12.0, -6.0]) {
        assert!((got - want).abs() < 1e-9, "{w:?}");
    }
    assert!((v["e_b2"][0].as_f64().unwrap() - 1.0).abs() < 1e-12);

    // the report for a terminal
    let text = ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .output()
        .unwrap());
    for needle in [
        "VERDICT",
        "stabilizes within the budget",
        "time to stabilize",
        "residual axial spin",
        "deg/s",
        "capture in the first swing",
        "margin",
        "authority",
    ] {
        assert!(text.contains(needle), "no '{needle}' in\n{text}");
    }
}

/// Bad input: status 2, one line on stderr that says what is wrong, and no file written.
#[test]
fn bad_input_exits_2_with_one_line_naming_it() {
    let dir = tmp_dir("bad");
    let tumbling = scenario_path("tumbling.toml");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (vec!["/nonexistent/x.toml"], &["cannot read"]),
        (
            vec!["/nonexistent/x.toml", "--envelope", "--simulate"],
            &["cannot read"],
        ),
        (
            vec!["@", "--envelope", "--rates", "2,-1"],
            &["--rates", "-1", "negative"],
        ),
        (
            vec!["@", "--envelope", "--rates", "-3:5:1"],
            &["--rates", "negative"],
        ),
        (
            vec!["@", "--envelope", "--rates", "2,inf"],
            &["--rates", "finite"],
        ),
        (
            vec!["@", "--envelope", "--rates", "NaN"],
            &["--rates", "finite"],
        ),
        (
            vec!["@", "--envelope", "--rates", "2,x"],
            &["--rates", "'x'"],
        ),
        (
            vec!["@", "--envelope", "--rates", ""],
            &["--rates", "empty"],
        ),
        (
            vec!["@", "--envelope", "--directions", " "],
            &["--directions", "empty"],
        ),
        (
            vec!["@", "--envelope", "--directions", "0:330:0"],
            &["--directions", "step"],
        ),
        (
            vec!["@", "--envelope", "--rates", "4,4"],
            &["--rates", "twice"],
        ),
        (vec!["@", "--budget", "-5"], &["budget", "-5"]),
        (vec!["@", "--envelope", "--budget", "inf"], &["budget"]),
        (
            vec!["@", "--policy", "hold"],
            &["hold", "no flight controller"],
        ),
    ];
    for (args, needles) in cases {
        let mut cmd = tst_sim();
        cmd.arg("precheck");
        for a in &args {
            if *a == "@" {
                cmd.arg(&tumbling);
            } else {
                cmd.arg(a);
            }
        }
        if args.contains(&"--envelope") {
            cmd.arg("--out").arg(&dir);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: no '{n}' in {err}");
        }
        assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    }
}

#[test]
fn grid_lists_are_values_and_inclusive_ranges() {
    assert_eq!(
        parse_values("2:10:4, 12 ,0.5", "r").unwrap(),
        vec![2.0, 6.0, 10.0, 12.0, 0.5]
    );
    assert_eq!(
        parse_values("0:1:0.1", "r").unwrap().last().copied(),
        Some(1.0)
    );
    assert_eq!(parse_values("0:1:0.1", "r").unwrap()[3], 0.3);
    let g = Grid::parse(DEFAULT_RATES, "r", DEFAULT_DIRECTIONS, "d").unwrap();
    assert_eq!(g, Grid::default());
    assert_eq!(g.len(), 240);
    assert_eq!(g.rates_deg_s().first(), Some(&2.0));
    assert_eq!(g.rates_deg_s().last(), Some(&40.0));
    assert_eq!(g.directions_deg().last(), Some(&330.0));
    // sorted, whatever the order given
    let g = Grid::new(vec![30.0, 2.0], vec![90.0, 0.0]).unwrap();
    assert_eq!(
        g.cells(),
        vec![(2.0, 0.0), (2.0, 90.0), (30.0, 0.0), (30.0, 90.0)]
    );
    assert!(parse_values("0:1e6:0.001", "r").is_err(), "a runaway range");
    assert!(parse_values("1:2:3:4", "r").is_err());
    assert!(parse_values("5:1:1", "r").is_err());
}

#[test]
fn the_plane_turns_the_rate_about_any_tether_direction() {
    // along x: the rate is exactly (axial, r cos ψ, r sin ψ)
    let p = Plane::new([1.0, 1e-16, -1e-16], [1.0, 12.0, -6.0]);
    assert_eq!(p.u_b2, [0.0, 1.0, 0.0]);
    assert_eq!(p.v_b2, [0.0, 0.0, 1.0]);
    assert_eq!(p.axial_deg_s, 1.0);
    let d = 250f64.to_radians();
    assert_eq!(
        p.rate_b2_deg_s(7.0, 250.0),
        [1.0, 7.0 * d.cos(), 7.0 * d.sin()]
    );
    let (r, dir) = p.cell_of([1.0, 12.0, -6.0]);
    assert!((r - 180f64.sqrt()).abs() < 1e-12 && (dir - 333.434_948_822_922).abs() < 1e-9);
    // a tilted tether: u, v, e orthonormal, the axial part kept, the cell read back
    let e = Vector3::new(1.0, 1.0, 0.5).normalize();
    let p = Plane::new(e.into(), [2.0, 0.0, 0.0]);
    let (u, v) = (Vector3::from(p.u_b2), Vector3::from(p.v_b2));
    assert!(u.dot(&e).abs() < 1e-9 && v.dot(&e).abs() < 1e-9 && u.dot(&v).abs() < 1e-9);
    assert!((u.norm() - 1.0).abs() < 1e-9 && (v.norm() - 1.0).abs() < 1e-9);
    let w = Vector3::from(p.rate_b2_deg_s(5.0, 100.0));
    assert!((w.dot(&e) - 2.0 * e.x).abs() < 1e-9);
    let (r, dir) = p.cell_of(w.into());
    assert!((r - 5.0).abs() < 1e-9 && (dir - 100.0).abs() < 1e-9);
}

#[test]
fn envelope_without_simulation_predicts_every_cell_and_draws_the_map() {
    let e = Envelope {
        scenario: load("tumbling.toml"),
        policy: Policy::OffsetReel,
        grid: Grid::new(vec![4.0, 40.0], vec![0.0, 180.0]).unwrap(),
        budget_s: None,
        simulate: false,
        seed: 1,
        jobs: Some(1),
        plants: None,
        prediction: Prediction::Belief,
        plant_set: PlantSet::default(),
    };
    let r = run_envelope(&e, &()).unwrap();
    assert_eq!(r.meta.budget_s, 120.0, "the flight controller's budget");
    assert_eq!(r.meta.run_duration_s, None);
    assert!(r.confusion().is_none());
    assert_eq!(r.cells.len(), 4);
    for c in &r.cells {
        assert!(c.simulated_within_budget.is_none() && c.agree.is_none());
        let s = tumbling_cell(c.rate_deg_s, c.direction_deg, 120.0 + HOLD_S);
        let rep = direct_precheck(&s, 120.0);
        assert_eq!(c.predicted_within_budget, rep.stabilizable_within_budget);
        assert_time_close(c.predicted_time_s, &rep, "cell");
    }
    // 4 deg/s is well inside, 40 deg/s far beyond what the tether holds
    assert!(r.cells[0].predicted_within_budget && !r.cells[3].predicted_within_budget);
    assert!((r.meta.scenario_cell.0 - 180f64.sqrt()).abs() < 1e-12);
    let dir = tmp_dir("predict-only");
    let files = tst_sim::precheck_plan::write_envelope(&dir, &r).unwrap();
    assert_eq!(files.len(), 3);
    assert_eq!(png_size(&dir.join("envelope.png")), (1560, 820));
}

#[test]
fn the_envelope_does_not_depend_on_the_number_of_threads() {
    let mk = |jobs| Envelope {
        scenario: load("detumble.toml"),
        policy: Policy::ReelOnly,
        grid: Grid::new(vec![3.0, 9.0], vec![45.0]).unwrap(),
        budget_s: Some(60.0),
        simulate: true,
        seed: 3,
        jobs: Some(jobs),
        plants: None,
        prediction: Prediction::Belief,
        plant_set: PlantSet::default(),
    };
    let one = run_envelope(&mk(1), &()).unwrap();
    let two = run_envelope(&mk(2), &()).unwrap();
    assert_eq!(one, two);
    assert!(one
        .cells
        .iter()
        .all(|c| c.simulated_within_budget.is_some()));
}

// ---- issue 19: dispersed plants and the robust verdict ----------------------------------

fn plants_envelope(jobs: usize, plants: usize) -> Envelope {
    Envelope {
        scenario: load("detumble.toml"),
        policy: Policy::OffsetReel,
        grid: Grid::new(vec![6.0, 24.0], vec![0.0, 180.0]).unwrap(),
        budget_s: None,
        simulate: true,
        seed: 7,
        jobs: Some(jobs),
        plants: Some(plants),
        prediction: Prediction::Robust,
        plant_set: PlantSet::default(),
    }
}

/// `--plants N`: one row per cell and plant, each plant drawn from `[dispersions]` with
/// the cell's rate kept exactly, the cell predicted once (the robust verdict), and the
/// result the same whatever the number of threads.
#[test]
fn dispersed_plants_give_cells_times_n_rows_independent_of_the_threads() {
    let one = run_envelope(&plants_envelope(1, 3), &()).unwrap();
    let two = run_envelope(&plants_envelope(2, 3), &()).unwrap();
    assert_eq!(one, two, "the envelope depends on the number of threads");
    assert_eq!(one.cells.len(), 4 * 3, "cells × plants rows");
    let d = load("detumble.toml").file.dispersions.unwrap();
    for (k, row) in one.cells.iter().enumerate() {
        assert_eq!(row.plant, Some((k % 3) as u32 + 1));
        let cell = &one.cells[k - k % 3];
        assert_eq!(
            (row.rate_deg_s, row.direction_deg),
            (cell.rate_deg_s, cell.direction_deg)
        );
        // the cell's initial rate, not a dispersed one
        let plane = one.meta.plane;
        let w = plane.rate_b2_deg_s(row.rate_deg_s, row.direction_deg);
        assert_eq!(
            [
                row.omega_b2_x_deg_s,
                row.omega_b2_y_deg_s,
                row.omega_b2_z_deg_s
            ],
            w
        );
        // one prediction per cell
        assert_eq!(row.predicted_within_budget, cell.predicted_within_budget);
        assert_eq!(row.predicted_time_s, cell.predicted_time_s);
        assert!(row.predicted_worst_plant.is_some());
        // the plant inside the declared box
        let thrust = row.plant_thrust_n.unwrap();
        assert!(
            (thrust / 20.0 - 1.0).abs() <= d.thrust_fraction + 1e-12,
            "{thrust}"
        );
        let travel = row.plant_offset_travel_m.unwrap();
        assert!((travel / 0.5 - 1.0).abs() <= d.offset_travel_fraction + 1e-12);
        let ea = row.plant_tether_ea_n.unwrap();
        assert!((ea / 5.0e4 - 1.0).abs() <= d.tether_stiffness_fraction + 1e-12);
        let agree = row.predicted_within_budget
            == (row.simulated_within_budget.unwrap() && row.simulated_constraints_met.unwrap());
        assert_eq!(row.agree, Some(agree));
    }
    // distinct draws for distinct plants
    assert_ne!(one.cells[0].plant_thrust_n, one.cells[1].plant_thrust_n);
    // the same cell and plant give the same plant whatever else the envelope holds
    let more = run_envelope(&plants_envelope(2, 4), &()).unwrap();
    assert_eq!(more.cells.len(), 16);
    for k in 0..3 {
        assert_eq!(
            more.cells[k],
            one.cells[k],
            "plant {} of the first cell",
            k + 1
        );
    }
    // a cell's loop says yes only when every plant of it does
    let c = one.confusion().unwrap();
    assert_eq!(c.cells(), 4);
    let rc = one.row_confusion().unwrap();
    assert_eq!(rc.cells(), 12);
    let all_yes = |k: usize| {
        one.cells[3 * k..3 * k + 3]
            .iter()
            .all(|r| r.loop_yes() == Some(true))
    };
    assert_eq!(c.yes_yes + c.no_yes, (0..4).filter(|&k| all_yes(k)).count());
}

#[test]
fn plants_without_dispersions_are_refused() {
    let mut e = plants_envelope(1, 2);
    e.scenario.file.dispersions = None;
    let err = run_envelope(&e, &()).unwrap_err();
    assert!(err.to_string().contains("[dispersions]"), "{err}");
}

/// The robust verdict: the belief and the 64 corners of the box, each the controller's own
/// pre-check with the corner's plant; "yes" only when all say yes; the worst the slowest.
#[test]
fn the_robust_verdict_is_the_worst_of_the_belief_and_the_64_corners() {
    let s = load("tumbling.toml");
    let r = Planner::with_set(&s, Policy::OffsetReel, None, PlantSet::Corners)
        .unwrap()
        .robust_verdict(&s);
    assert_eq!(r.set, PlantSet::Corners);
    assert!(r.dispersed);
    assert_eq!(r.corners.len(), 65);
    assert_eq!(r.corners[0].corner, Corner::BELIEF);
    assert_eq!(
        r.belief,
        tst_sim::precheck_plan::verdict(&s, Policy::OffsetReel, None).unwrap()
    );
    let d = s.file.dispersions.clone().unwrap();
    assert_eq!(
        &r.corners[1..].iter().map(|c| c.corner).collect::<Vec<_>>(),
        &Corner::corners(&d)
    );
    assert_eq!(
        r.within_budget,
        r.corners.iter().all(|c| c.verdict.within_budget())
    );
    let t = |k: usize| {
        r.corners[k]
            .verdict
            .time_to_stabilize_s()
            .unwrap_or(f64::INFINITY)
    };
    for k in 0..65 {
        assert!(t(k) <= t(r.worst), "corner {k} slower than the worst");
    }
    // one corner, checked by hand: every moment +20 %, thrust −10 %, travel −10 %, EA +20 %,
    // flown by the belief's controller
    let corner = Corner {
        inertia: [1.0 + d.inertia_fraction; 3],
        thrust: 1.0 - d.thrust_fraction,
        travel: 1.0 - d.offset_travel_fraction,
        ea: 1.0 + d.tether_stiffness_fraction,
    };
    let k = r.corners.iter().position(|c| c.corner == corner).unwrap();
    let mut cfg = controller_config(&s, true);
    for i in 0..3 {
        cfg.debris_inertia_b2_kg_m2[i][i] *= corner.inertia[i] as f32;
    }
    cfg.thrust_n *= corner.thrust as f32;
    cfg.offset_travel_m *= corner.travel as f32;
    cfg.tether_ea_n *= corner.ea as f32;
    // the controller's gains stay the belief's; the plant is the corner's
    let plant = Params::new(&cfg).unwrap();
    let belief = Params::new(&controller_config(&s, true)).unwrap();
    let p = belief.precheck().for_plant(plant.precheck());
    let w = Vector3::from(s.file.debris.initial_rate_deg_s).map(|x| x.to_radians() as f32);
    let tension = p.sustained_tension_n(Some(r.belief.tension_initial_n as f32));
    let rep = precheck(&p, w, Vector3::x(), tension, 120.0);
    let got = &r.corners[k].verdict.report;
    assert_eq!(
        got.stabilizable_within_budget,
        rep.stabilizable_within_budget
    );
    assert_eq!(got.capturable, rep.capturable);
    assert!(
        (got.time_to_stabilize_s - rep.time_to_stabilize_s).abs()
            <= 1e-3 * rep.time_to_stabilize_s.abs().max(1.0)
    );
    assert!(
        (got.tension_used_n - 20.0 * 0.9 * 1200.0 / 1800.0).abs() < 1e-3,
        "{}",
        got.tension_used_n
    );
    // without [dispersions] the robust verdict is the belief's
    let mut f = s.file.clone();
    f.dispersions = None;
    let plain = robust_verdict(&Scenario::from_file(f).unwrap(), Policy::OffsetReel, None).unwrap();
    assert!(!plain.dispersed && plain.corners.len() == 1);
    assert_eq!(plain.within_budget, plain.belief.within_budget());
}

/// The default robust verdict: the belief and 59 plants drawn uniformly from the box (each
/// factor inside `1 ± fraction`, spread over it, the same plants every time), "yes" only
/// when all say yes; its yes bounds the share of missing plants by 1 − 0.05^(1/59) at 95 %
/// confidence (the exact binomial bound: 0.95^59 < 0.05 < 0.951^59).
#[test]
fn the_default_robust_verdict_is_over_59_plants_drawn_from_the_box() {
    let s = load("tumbling.toml");
    let r = robust_verdict(&s, Policy::OffsetReel, None).unwrap();
    assert_eq!(r.set, PlantSet::Sampled { plants: 59 });
    assert_eq!(r.corners.len(), 60);
    assert_eq!(r.corners[0].corner, Corner::BELIEF);
    assert_eq!(
        r.within_budget,
        r.corners.iter().all(|c| c.verdict.within_budget())
    );
    let d = s.file.dispersions.clone().unwrap();
    let drawn: Vec<Corner> = r.corners[1..].iter().map(|c| c.corner).collect();
    assert_eq!(drawn, Corner::sampled(&d, 59), "reproducible");
    assert_ne!(drawn[0], drawn[1]);
    let factors = |f: &dyn Fn(&Corner) -> f64| drawn.iter().map(f).collect::<Vec<f64>>();
    for (name, frac, xs) in [
        ("J_xx", d.inertia_fraction, factors(&|c| c.inertia[0])),
        ("J_zz", d.inertia_fraction, factors(&|c| c.inertia[2])),
        ("thrust", d.thrust_fraction, factors(&|c| c.thrust)),
        ("travel", d.offset_travel_fraction, factors(&|c| c.travel)),
        ("EA", d.tether_stiffness_fraction, factors(&|c| c.ea)),
    ] {
        let (lo, hi) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        assert!(lo >= 1.0 - frac && hi <= 1.0 + frac, "{name}: {lo}..{hi}");
        // 59 uniform draws leave less than 10 % of the interval uncovered at either end
        // (probability 2 × 0.9^59 ≈ 0.4 % for one factor, and the seed is fixed)
        assert!(
            lo < 1.0 - 0.8 * frac && hi > 1.0 + 0.8 * frac,
            "{name}: {lo}..{hi}"
        );
    }
    let p = PlantSet::default().miss_bound_95().unwrap();
    assert!(0.95f64.powi(59) < 0.05 && 0.951f64.powi(59) > 0.05);
    assert!(p > 0.049 && p < 0.05, "{p}");
    assert_eq!(PlantSet::Corners.miss_bound_95(), None);
    assert!(matches!(
        Planner::with_set(
            &s,
            Policy::OffsetReel,
            None,
            PlantSet::Sampled { plants: 0 }
        ),
        Err(tst_sim::precheck_plan::PlanError::Samples)
    ));
}

/// A slender debris (J_xx 400 against 1500 and 1500 kg·m²): the corners whose inertia is not
/// physical (a moment above the sum of the others) are left out and the draws that are not
/// are drawn again, so the robust verdict exists for either set.
#[test]
fn the_robust_verdict_leaves_out_plants_whose_inertia_is_not_physical() {
    let s = load("plants/slender.toml");
    let j = controller_config(&s, true).debris_inertia_b2_kg_m2;
    let physical = |c: &Corner| {
        let m = |k: usize| f64::from(j[k][k]) * c.inertia[k];
        let (a, b, c) = (m(0), m(1), m(2));
        a <= b + c && b <= a + c && c <= a + b
    };
    let corners = Planner::with_set(&s, Policy::OffsetReel, None, PlantSet::Corners)
        .unwrap()
        .robust_verdict(&s);
    let d = s.file.dispersions.clone().unwrap();
    let expected: Vec<Corner> = Corner::corners(&d).into_iter().filter(physical).collect();
    assert!(expected.len() < 64, "slender has non-physical corners");
    assert_eq!(
        corners.corners[1..]
            .iter()
            .map(|c| c.corner)
            .collect::<Vec<_>>(),
        expected
    );
    let sampled = robust_verdict(&s, Policy::OffsetReel, None).unwrap();
    assert_eq!(sampled.corners.len(), 60);
    assert!(sampled.corners.iter().all(|c| physical(&c.corner)));
    let text = tst_sim::precheck_plan::robust_text("slender", &corners);
    assert!(text.contains("non-physical inertia left out"), "{text}");
}

/// `tst-sim precheck`: the robust verdict, the worst plant and the belief's verdict beside
/// it (text and JSON); `--belief-only` the belief's alone, as before.
#[test]
fn precheck_prints_the_robust_verdict_and_the_worst_plant() {
    let text = ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .output()
        .unwrap());
    for needle in [
        "ROBUST VERDICT",
        "worst plant",
        "inertia ×(",
        "belief-only verdict",
        "VERDICT",
    ] {
        assert!(text.contains(needle), "no '{needle}' in\n{text}");
    }
    let v: serde_json::Value = serde_json::from_str(&ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .arg("--json")
        .output()
        .unwrap()))
    .unwrap();
    let r = &v["robust"];
    assert_eq!(r["plants"], 60, "the belief and 59 sampled plants");
    assert!(
        r["within_budget"].is_boolean() && r["worst_plant"].is_string(),
        "{r}"
    );
    assert_eq!(r["corners"].as_array().unwrap().len(), 60);
    let c: serde_json::Value = serde_json::from_str(&ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .args(["--json", "--corners"])
        .output()
        .unwrap()))
    .unwrap();
    assert_eq!(c["robust"]["plants"], 65, "the belief and the 64 corners");
    assert_eq!(c["robust"]["set"], "corners");
    let b: serde_json::Value = serde_json::from_str(&ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .args(["--json", "--belief-only"])
        .output()
        .unwrap()))
    .unwrap();
    assert!(b.get("robust").is_none());
    assert_eq!(
        b["report"], v["report"],
        "the belief's report beside the robust verdict"
    );
    let text = ok(&tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .arg("--belief-only")
        .output()
        .unwrap());
    assert!(!text.contains("ROBUST"), "{text}");
}

/// `--plants 2` on the command line: the `plant` column, cells × 2 rows, a per-cell and a
/// per-run agreement line.
#[test]
fn the_plants_option_writes_one_row_per_cell_and_plant() {
    let dir = tmp_dir("plants");
    let out = tst_sim()
        .args(["precheck"])
        .arg(scenario_path("detumble.toml"))
        .args(["--envelope", "--simulate", "--quiet", "--plants", "2"])
        .args(["--rates", "6,30", "--directions", "0,90", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = ok(&out);
    assert!(stdout.contains("envelope of 4 cells"), "{stdout}");
    assert!(stdout.contains("× 2 dispersed plants = 8 runs"), "{stdout}");
    assert!(stdout.contains("robust pre-check"), "{stdout}");
    assert!(stdout.contains("/4 cells"), "{stdout}");
    assert!(stdout.contains("/8 runs"), "{stdout}");
    let mut rd = csv::Reader::from_path(dir.join("envelope.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    assert_eq!(&header[0], "plant");
    for col in [
        "rate_deg_s",
        "direction_deg",
        "predicted_within_budget",
        "simulated_within_budget",
        "simulated_constraints_met",
        "agree",
    ] {
        assert!(header.iter().any(|h| h == col), "no {col} in {header:?}");
    }
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 8);
    let plants: Vec<&str> = rows.iter().map(|r| field(r, &header, "plant")).collect();
    assert_eq!(plants, ["1", "2", "1", "2", "1", "2", "1", "2"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("envelope.json")).unwrap()).unwrap();
    assert_eq!(json["plants"], 2);
    assert_eq!(json["prediction"], "robust");
    // --plants needs --simulate
    let out = tst_sim()
        .args(["precheck"])
        .arg(scenario_path("detumble.toml"))
        .args(["--envelope", "--plants", "2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// The reproducers of a `--plants` envelope: one file for each run that broke a constraint
/// or missed a predicted yes and for no other, each flown again by `tst-sim run` (through
/// the TOML writer, the loader and `Simulation::new`, not the envelope's
/// `Simulation::with_nominal`) to the same slack and the same stabilization time.
#[test]
fn every_failed_dispersed_run_is_written_as_a_scenario_that_flies_it_again() {
    let dir = tmp_dir("reproducers");
    let out = tst_sim()
        .args(["precheck"])
        .arg(scenario_path("tumbling.toml"))
        .args(["--envelope", "--simulate", "--quiet", "--plants", "2"])
        .args([
            "--rates",
            "4,40",
            "--directions",
            "0",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = ok(&out);
    let mut rd = csv::Reader::from_path(dir.join("envelope.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4, "2 cells × 2 plants");
    let mut failed = 0;
    for row in &rows {
        let f = |name| field(row, &header, name);
        let file = dir.join("reproducers").join(format!(
            "rate{}_dir{}_plant{}.toml",
            f("rate_deg_s").parse::<f64>().unwrap(),
            f("direction_deg").parse::<f64>().unwrap(),
            f("plant")
        ));
        let met = f("simulated_constraints_met") == "true";
        let missed_yes =
            f("predicted_within_budget") == "true" && f("simulated_within_budget") != "true";
        if met && !missed_yes {
            assert!(
                !file.exists(),
                "{} written for a run that made it",
                file.display()
            );
            continue;
        }
        failed += 1;
        let text = std::fs::read_to_string(&file).unwrap();
        // every belief written out: the file's believed plant is the scenario's
        let rep = Scenario::load(&file).unwrap();
        assert_eq!(
            tst_sim::flight::Plant::believed(&rep.file),
            tst_sim::flight::Plant::believed(&load("tumbling.toml").file),
            "{}",
            file.display()
        );
        // the header's own command line, run as written
        let cmd = text
            .lines()
            .find_map(|l| l.strip_prefix("# Fly it again: tst-sim run "))
            .expect("the header says how to fly it again");
        let args: Vec<&str> = cmd.split_whitespace().collect();
        assert_eq!(args[0], file.to_str().unwrap());
        let run_dir = tmp_dir(&format!("reproducer-{failed}"));
        let run = tst_sim()
            .arg("run")
            .args(&args)
            .args(["--quiet", "--no-plots", "--out"])
            .arg(&run_dir)
            .output()
            .unwrap();
        ok(&run);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
                .unwrap();
        let slack = summary["slack_s"].as_f64().unwrap();
        assert!(
            (slack - f("simulated_slack_s").parse::<f64>().unwrap()).abs() < 1e-9,
            "{}: slack {slack} s, the envelope's row {}",
            file.display(),
            f("simulated_slack_s")
        );
        let (t_run, t_row) = (
            summary["stabilization_time_s"].as_f64(),
            opt_f64(f("simulated_time_s")),
        );
        assert!(
            match (t_run, t_row) {
                (Some(a), Some(b)) => (a - b).abs() < 1e-9,
                (a, b) => a == b,
            },
            "{}: stabilized {t_run:?}, the envelope's row {t_row:?}",
            file.display()
        );
        // the controller believed the scenario of record's plant, not the drawn one
        assert_eq!(
            summary["controller_belief"]["plant_known"],
            false,
            "{}",
            file.display()
        );
    }
    // 40 deg/s is past what the tether holds on every plant
    assert!(failed >= 2, "{failed} failed runs");
    assert!(
        stdout.contains(&format!("{failed} dispersed-plant runs broke")),
        "{stdout}"
    );
}
