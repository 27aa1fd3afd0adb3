//! The envelope as the test (issue 19): the coarse envelope of both shipped scenarios,
//! 7 rates (4 to 28 deg/s) × 4 directions perpendicular to the tether, the closed loop
//! beside the pre-check on every cell:
//!
//! - on the scenario's own plant, predicted with the belief's verdict (the controller's
//!   own pre-check);
//! - on 2 dispersed plants per cell drawn from the scenario's `[dispersions]` (the cell's
//!   rate kept), the controller configured from the belief, predicted with the robust
//!   verdict (over 59 plants drawn from the declared box, the default set); a cell's loop says yes only
//!   when both plants make it.
//!
//! Each must have no false yes (a pre-check yes where the loop misses the 120 s budget or
//! violates a constraint: tension in [2, 500] N after 10 s, separation ≥ 10 m), and on the
//! own plant the loop must keep the tension in [2, 500] N after 10 s in every cell up to
//! 24 deg/s, whatever the verdict; the pre-check must say yes in every cell up to 12 deg/s
//! on the own plant and, over the sampled set, on the dispersed plants. The worst case over
//! the 64 corners (`--corners`) is checked for no false yes only: its worst corner is slower
//! than the budget at 12 deg/s (docs/precheck.md §6). 28 cells × 5 runs of 180 s per
//! scenario: a few seconds in the test profile (opt-level 2), with or without `--release`.
//!
//! `cargo test -p tst-tests --test precheck_envelope_ci -- --nocapture` prints the table of
//! every disagreement.

use tst_sim::flight::Policy;
use tst_sim::precheck_plan::{
    cells_table, run_envelope, Envelope, EnvelopeResult, Grid, PlantSet, Prediction,
};
use tst_testkit::load;

/// [deg/s] up to this rate the pre-check must say yes (the "no hiding behind no").
const YES_UP_TO_DEG_S: f64 = 12.0;
/// [deg/s] up to this rate the winch can follow the anchor (`|a2| ω` below its 0.5 m/s
/// from ≈ 24 deg/s on): whatever the verdict, the loop keeps the tension in [2, 500] N
/// after 10 s (issue 19; Taut where the pre-check refuses)
const TAUT_UP_TO_DEG_S: f64 = 24.0;

fn envelope(scenario: &str, plants: Option<usize>, plant_set: PlantSet) -> EnvelopeResult {
    let e = Envelope {
        scenario: load(scenario),
        policy: Policy::OffsetReel,
        grid: Grid::new(
            vec![4.0, 8.0, 12.0, 16.0, 20.0, 24.0, 28.0],
            vec![0.0, 90.0, 180.0, 270.0],
        )
        .unwrap(),
        budget_s: None,
        simulate: true,
        seed: 1,
        jobs: None,
        plants,
        prediction: if plants.is_some() {
            Prediction::Robust
        } else {
            Prediction::Belief
        },
        plant_set,
    };
    run_envelope(&e, &()).unwrap_or_else(|err| panic!("{scenario}: {err}"))
}

fn check(scenario: &str, plants: Option<usize>, plant_set: PlantSet) {
    let r = envelope(scenario, plants, plant_set);
    let what = format!(
        "{scenario}, {}",
        plants.map_or("own plant".to_string(), |n| format!(
            "{n} dispersed plants, robust verdict over {plant_set:?}"
        ))
    );
    let c = r.confusion().expect("simulated");
    println!("{what}: {c:?}, per row {:?}", r.row_confusion());
    print!("{}", cells_table(&r, false));
    let false_yes: Vec<String> = r
        .cells
        .iter()
        .filter(|c| c.predicted_within_budget && c.loop_yes() == Some(false))
        .map(|c| {
            format!(
                "{} deg/s at {}° (plant {:?}): predicted {:?} s, loop {:?} s, constraints met {:?}",
                c.rate_deg_s,
                c.direction_deg,
                c.plant,
                c.predicted_time_s.map(|t| t.round()),
                c.simulated_time_s,
                c.simulated_constraints_met
            )
        })
        .collect();
    assert!(
        false_yes.is_empty(),
        "{what}: {} false yes:\n{}",
        false_yes.len(),
        false_yes.join("\n")
    );
    assert_eq!(c.yes_no, 0, "{what}: {c:?}");
    if plant_set == PlantSet::Corners {
        return;
    }
    let no_at_low: Vec<(f64, f64)> = r
        .cells
        .iter()
        .filter(|c| c.rate_deg_s <= YES_UP_TO_DEG_S && !c.predicted_within_budget)
        .map(|c| (c.rate_deg_s, c.direction_deg))
        .collect();
    assert!(
        no_at_low.is_empty(),
        "{what}: the pre-check says no at or below {YES_UP_TO_DEG_S} deg/s in {no_at_low:?}"
    );
    if plants.is_some() {
        return;
    }
    let slack: Vec<(f64, f64)> = r
        .cells
        .iter()
        .filter(|c| c.rate_deg_s <= TAUT_UP_TO_DEG_S && c.simulated_constraints_met != Some(true))
        .map(|c| (c.rate_deg_s, c.direction_deg))
        .collect();
    assert!(
        slack.is_empty(),
        "{what}: the tension left [2, 500] N after 10 s at or below {TAUT_UP_TO_DEG_S} deg/s in {slack:?}"
    );
}

#[test]
fn the_coarse_envelope_of_detumble_has_no_false_yes_and_says_yes_up_to_12_deg_s() {
    check("detumble.toml", None, PlantSet::default());
}

#[test]
fn the_coarse_envelope_of_tumbling_has_no_false_yes_and_says_yes_up_to_12_deg_s() {
    check("tumbling.toml", None, PlantSet::default());
}

#[test]
fn the_coarse_envelope_of_detumble_on_dispersed_plants_has_no_false_yes_for_the_robust_verdict() {
    check("detumble.toml", Some(2), PlantSet::default());
    check("detumble.toml", Some(2), PlantSet::Corners);
}

#[test]
fn the_coarse_envelope_of_tumbling_on_dispersed_plants_has_no_false_yes_for_the_robust_verdict() {
    check("tumbling.toml", Some(2), PlantSet::default());
    check("tumbling.toml", Some(2), PlantSet::Corners);
}
