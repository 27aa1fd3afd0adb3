//! Each simplified model is selectable in a scenario (`model = ...`) and runs with the same
//! controller, devices and telemetry as the full model.

use tst_sim::flight::Policy;
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, Simulation};

fn with_model(model: &str) -> Scenario {
    let text = tst_testkit::text("detumble.toml")
        .replace("model = \"full\"", &format!("model = \"{model}\""));
    Scenario::from_toml_str(&text).unwrap()
}

fn run(s: &Scenario, policy: Policy) -> tst_sim::sim::RunOutput {
    Simulation::new(s, RunOptions { seed: 1, policy })
        .unwrap()
        .run(|_, _| {})
        .unwrap()
}

#[test]
fn point_rigid_in_the_loop_tracks_the_full_model_and_is_stabilized_by_the_controller() {
    let full = run(&tst_testkit::load("detumble.toml"), Policy::OffsetReel);
    let pr = run(&with_model("point-rigid"), Policy::OffsetReel);
    assert_eq!(pr.rows.len(), full.rows.len());
    let (tf, tp) = (
        full.summary.stabilization_time_s.unwrap(),
        pr.summary.stabilization_time_s.unwrap(),
    );
    println!("stabilized: full {tf} s, point-rigid {tp} s");
    // the tug lever only moves the tether's tug end by ~1 m on a 50 m tether
    assert!((tf - tp).abs() < 5.0, "full {tf} s vs point-rigid {tp} s");
    // uncontrolled, the libration amplitude agrees too
    let (hf, hp) = (
        run(&tst_testkit::load("detumble.toml"), Policy::Hold),
        run(&with_model("point-rigid"), Policy::Hold),
    );
    let (af, ap) = (
        hf.summary.peak_anchor_angle_deg,
        hp.summary.peak_anchor_angle_deg,
    );
    assert!(
        (af - ap).abs() < 1.0,
        "peak anchor angle full {af}°, point-rigid {ap}°"
    );
}

#[test]
fn planar_and_point_point_models_run_in_the_loop_with_the_same_telemetry() {
    let planar = run(&with_model("planar"), Policy::OffsetReel);
    assert!(
        planar.summary.stabilized,
        "planar: {:?}",
        planar.summary.stabilization_time_s
    );
    let pp = run(&with_model("point-point"), Policy::Hold);
    // the dumbbell has no attitude: the tether just tows at the nominal tension
    let t_n = 20.0 * 1200.0 / 1800.0;
    assert!(
        (pp.summary.max_tension_after_10s_n - t_n).abs() < 0.5,
        "{}",
        pp.summary.max_tension_after_10s_n
    );
    for out in [&planar, &pp] {
        assert_eq!(out.rows.len(), 9001);
        assert!(out
            .rows
            .iter()
            .all(|r| r.r1_x.is_finite() && r.tension.is_finite()));
    }
    // the hold policy never reels: the tether keeps its 50 m
    assert!(pp.rows.iter().all(|r| r.len == 50.0));
}
