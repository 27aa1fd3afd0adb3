//! What the flight controller believes (issue 19): `summary.json` records the believed
//! plant and whether it is the simulated truth (`plant_known`), for a run of a scenario
//! whose controller is told its plant (`detumble.toml`), one whose controller believes a
//! nominal debris apart from the truth (`plants/heavy.toml`), a run without controller,
//! and a run whose truth is dispersed while the controller is configured from the nominal.

use std::path::PathBuf;
use std::process::Command;

use tst_sim::flight::{controller_config, ControllerBelief, Policy};
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, Simulation};
use tst_testkit::{load, scenario_path};

fn run_cli(scenario: PathBuf, name: &str, policy: &str) -> (serde_json::Value, String) {
    let dir = std::env::temp_dir().join(format!("tst-sim-belief-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_tst-sim"))
        .arg("run")
        .arg(scenario)
        .args(["--quiet", "--no-plots", "--policy", policy, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (
        serde_json::from_str(&summary).unwrap(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn the_scenario_of_record_runs_with_the_plant_known() {
    let (s, stdout) = run_cli(scenario_path("detumble.toml"), "detumble", "offset-reel");
    let b = &s["controller_belief"];
    assert_eq!(b["plant_known"], true, "{b}");
    assert_eq!(b["differs_from_truth"].as_array().unwrap().len(), 0);
    assert_eq!(b["debris_mass_kg"], 1200.0);
    assert_eq!(b["tug_mass_kg"], 600.0);
    assert_eq!(b["thrust_n"], 20.0);
    assert_eq!(b["tether_ea_n"], 5.0e4);
    assert_eq!(b["tether_length_m"], 50.0);
    assert_eq!(b["offset_travel_m"], 0.5);
    assert_eq!(b["pose_attitude_noise_deg"], 1.0);
    assert_eq!(b["debris_anchor_b2_m"][0], 1.2);
    assert_eq!(b["debris_inertia_kg_m2"][1][1], 1300.0);
    assert!(stdout.contains("plant known"), "{stdout}");
}

#[test]
fn the_heavy_plant_runs_with_the_nominal_debris_believed() {
    let (s, stdout) = run_cli(
        scenario_path("plants").join("heavy.toml"),
        "heavy",
        "offset-reel",
    );
    let b = &s["controller_belief"];
    assert_eq!(b["plant_known"], false, "{b}");
    assert_eq!(
        b["debris_mass_kg"], 1200.0,
        "believed, the truth is 1800 kg"
    );
    assert_eq!(b["debris_inertia_kg_m2"][0][0], 900.0);
    let differs: Vec<&str> = b["differs_from_truth"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(differs, ["debris_mass_kg", "debris_inertia_kg_m2"]);
    assert!(
        stdout.contains("plant believed: debris mass 1200 kg"),
        "{stdout}"
    );
    // and the controller is configured with it
    let h = Scenario::load(&scenario_path("plants").join("heavy.toml")).unwrap();
    assert_eq!(h.file.debris.mass_kg, 1800.0);
    assert_eq!(controller_config(&h, true).debris_mass_kg, 1200.0);
}

#[test]
fn a_run_without_controller_records_no_belief() {
    let (s, stdout) = run_cli(scenario_path("detumble.toml"), "hold", "hold");
    assert!(
        s["controller_belief"].is_null(),
        "{}",
        s["controller_belief"]
    );
    assert!(!stdout.contains("plant"), "{stdout}");
}

/// A Monte Carlo run: the truth dispersed, the controller configured from the nominal; the
/// summary says what it believed and that it is not the truth.
#[test]
fn a_dispersed_truth_flown_by_the_nominal_controller_is_not_plant_known() {
    let nominal = load("detumble.toml");
    let mut f = nominal.file.clone();
    f.duration_s = 2.0;
    f.tug.thrust.thrust_n = 22.0;
    f.tether.ea_n = 4.0e4;
    let truth = Scenario::from_file(f).unwrap();
    let options = RunOptions {
        seed: 1,
        policy: Policy::OffsetReel,
    };
    let run = Simulation::with_nominal(&truth, options, &nominal)
        .unwrap()
        .run(|_, _| {})
        .unwrap();
    let b = run.summary.controller_belief.unwrap();
    assert!(!b.plant_known);
    assert_eq!(b.differs_from_truth, ["thrust_n", "tether_ea_n"]);
    assert_eq!((b.plant.thrust_n, b.plant.tether_ea_n), (20.0, 5.0e4));
    assert_eq!(b, ControllerBelief::of(&truth, &nominal));
}
