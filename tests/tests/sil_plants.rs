//! Robustness to plants the controller was not tuned on (issue 13): each plant of
//! `scenarios/plants/` differs from the two shipped scenarios (a heavier debris the
//! controller believes nominal, a longer tether, a weak tow, a noisy late pose sensor, a
//! spin about another axis with the inertia 15 % off, a slender debris, a 20 deg/s spin on
//! a weaker tow and a heavier debris than believed, a 22 deg/s spin on a debris whose
//! moments are 20 % off the belief). The same rules
//! derive every gain from each plant's nominal parameters; nothing is tuned per plant.
//! Each must be stabilised within every constraint, and reel-only must never be faster.

use tst_sim::flight::Policy;
use tst_sim::scenario::Scenario;
use tst_sim::sim::RunOutput;
use tst_testkit::scenario_path;
use tst_testkit::sil::{constraint_violations, run};

fn plant(name: &str) -> Scenario {
    let p = scenario_path("plants").join(name);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Checks the plant under offset-reel and reel-only; returns the offset-reel run.
fn check_plant(name: &str, seed: u64) -> RunOutput {
    let s = plant(name);
    let or = run(&s, Policy::OffsetReel, seed);
    let ro = run(&s, Policy::ReelOnly, seed);
    let (a, b) = (&or.summary, &ro.summary);
    println!(
        "{name}: offset-reel stabilized from {:?} s, tension after 10 s [{:.2}, {:.2}] N; reel-only from {:?} s",
        a.stabilization_time_s, a.min_tension_after_10s_n, a.max_tension_after_10s_n, b.stabilization_time_s
    );
    let t = a
        .stabilization_time_s
        .unwrap_or_else(|| panic!("{name}: offset-reel never stabilised"));
    let v = constraint_violations(&s, &or.rows);
    assert!(v.is_empty(), "{name}: {:?}", &v[..v.len().min(5)]);
    assert_eq!(a.final_mode, "stable", "{name}");
    if let Some(t_ro) = b.stabilization_time_s {
        assert!(t_ro >= t, "{name}: reel-only faster ({t_ro} s < {t} s)");
    }
    or
}

#[test]
fn a_heavier_debris_the_controller_believes_nominal_is_stabilised() {
    check_plant("heavy.toml", 1);
}

#[test]
fn a_longer_tether_is_stabilised() {
    check_plant("long_tether.toml", 2);
}

#[test]
fn a_weak_tow_is_stabilised_without_slack() {
    check_plant("weak_tow.toml", 3);
}

#[test]
fn a_noisy_late_dropping_pose_sensor_is_ridden_through() {
    check_plant("noisy_pose.toml", 4);
}

#[test]
fn a_spin_about_another_axis_with_a_wrong_inertia_is_stabilised() {
    check_plant("spin_z.toml", 5);
}

#[test]
fn a_slender_debris_is_stabilised() {
    check_plant("slender.toml", 6);
}

/// Found on the `--plants 8` envelopes (issue 19): 20 deg/s about the debris `y` axis, the
/// thrust 10 % and the inertia 12 % off the belief. The modulation's tension above the tow
/// set the bodies closing and the tether went slack for 3.1 s once the anchor swung in; the
/// approach cap (`docs/controller.md` §3) keeps it taut. Past the budget (no yes is
/// claimed here), but within every constraint and Stable by the end.
#[test]
fn a_fast_spin_on_a_weaker_tow_than_believed_keeps_the_tether_taut() {
    check_plant("edge_slack_20deg.toml", 1);
}

/// Found on the `--plants 8` envelopes (issue 19): 22 deg/s about the debris `y` axis, the
/// moments 19 % under and 11 % over the belief, noisier sensors. The identified inertia
/// wandered 20–26 % off while the filter trusted it to 2 %: the estimate was lost twice in
/// the detumble (back to Check) and the tether went slack. The estimator's NIS doubt
/// (`docs/controller.md` §1) gives the process noise the prior's inertia uncertainty while
/// the innovations contradict the model: the estimate is kept, and with it the tether taut.
#[test]
fn a_fast_spin_on_a_debris_unlike_the_belief_keeps_its_estimate_and_the_tether_taut() {
    let out = check_plant("edge_estimate_22deg.toml", 1);
    let first_detumble = out
        .rows
        .iter()
        .position(|r| r.mode == "detumble")
        .expect("never reached Detumble");
    let back: Vec<f64> = out.rows[first_detumble..]
        .iter()
        .filter(|r| r.mode == "check")
        .map(|r| r.t)
        .collect();
    assert!(
        back.is_empty(),
        "the estimate was lost after the detumble began: back to Check at {:?} s",
        &back[..back.len().min(3)]
    );
}
