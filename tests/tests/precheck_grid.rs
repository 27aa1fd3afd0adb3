//! The capability pre-check against simulated outcomes on a grid of cases: initial rate
//! magnitude and direction, thrust (hence tension), offset travel and debris inertia.
//! The verdict "stabilizable within the budget" must agree with the closed-loop outcome in
//! at least 90% of the cases (issue: capability pre-check validated), and never promise what
//! the loop does not deliver (issue 19). The controller believes the nominal debris
//! (`[controller] nominal_debris_inertia_kg_m2` = the scenario of record's inertia) whatever
//! the case's inertia; thrust and offset travel are the tug's and the stage's own hardware,
//! known to it. The closed loop counts as a "yes" when it stabilizes within the budget
//! *and* keeps the SPEC §5 constraints (tension in [2, 500] N after 10 s, separation
//! ≥ 10 m): a detumble that goes through slack and snatch loads is not one to promise.

use std::sync::OnceLock;

use nalgebra::Vector3;
use tst_sim::flight::Policy;
use tst_sim::scenario::Scenario;
use tst_testkit::load;
use tst_testkit::sil::run;

const BUDGET_S: f64 = 240.0;

struct Case {
    rate_deg_s: f64,
    dir_deg: f64,
    thrust_n: f64,
    travel_m: f64,
    inertia_scale: f64,
}

fn case(rate_deg_s: f64, dir_deg: f64, thrust_n: f64, travel_m: f64, inertia_scale: f64) -> Case {
    Case {
        rate_deg_s,
        dir_deg,
        thrust_n,
        travel_m,
        inertia_scale,
    }
}

/// The grid is laid out by dimension (not by outcome): it spans from easy cases well inside
/// the pendulum's well to tumbles the reel cannot follow over the top, weak thrust, short
/// travel, heavy debris and combinations, so that both verdicts are well represented.
fn grid() -> Vec<Case> {
    let mut v = Vec::new();
    // rate magnitude × direction at the nominal hardware
    for &rate in &[2.0, 8.0, 14.0, 18.0, 22.0, 26.0, 32.0, 40.0] {
        for &dir in &[0.0, 135.0, 250.0] {
            v.push(case(rate, dir, 20.0, 0.5, 1.0));
        }
    }
    // thrust (tension), offset travel and inertia, each at a gentle and a fast rate
    for &rate in &[6.0, 16.0] {
        for &thrust in &[8.0, 12.0, 30.0, 40.0] {
            v.push(case(rate, 30.0, thrust, 0.5, 1.0));
        }
        for &travel in &[0.1, 0.2, 0.35] {
            v.push(case(rate, 30.0, 20.0, travel, 1.0));
        }
    }
    for &rate in &[4.0, 12.0] {
        for &js in &[0.6, 1.6, 2.5, 3.5] {
            v.push(case(rate, 30.0, 20.0, 0.5, js));
        }
    }
    // combinations
    for &(rate, thrust, travel, js) in &[
        (8.0, 10.0, 0.25, 1.3),
        (20.0, 10.0, 0.25, 1.3),
        (8.0, 30.0, 0.5, 0.8),
        (20.0, 30.0, 0.5, 0.8),
        (12.0, 15.0, 0.4, 2.0),
        (6.0, 6.0, 0.5, 1.0),
        (10.0, 25.0, 0.15, 2.5),
        (30.0, 40.0, 0.5, 0.7),
        (16.0, 40.0, 0.2, 1.5),
        (4.0, 10.0, 0.1, 3.0),
    ] {
        v.push(case(rate, 100.0, thrust, travel, js));
    }
    v
}

/// What the controller is told about the debris in a grid run.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Belief {
    /// the case's own inertia (the plant known)
    Known,
    /// the scenario of record's inertia, whatever the case's (the plant unknown)
    Nominal,
}

fn scenario_for(base: &Scenario, c: &Case, belief: Belief) -> Scenario {
    let mut f = base.file.clone();
    f.duration_s = BUDGET_S + 60.0;
    // the rate lies perpendicular to the tether (debris x) at angle `dir` in the y–z plane,
    // plus the record's small axial component
    let d = c.dir_deg.to_radians();
    f.debris.initial_rate_deg_s = [0.3, c.rate_deg_s * d.cos(), c.rate_deg_s * d.sin()];
    f.tug.thrust.thrust_n = c.thrust_n;
    f.offset.travel_m = c.travel_m;
    if belief == Belief::Nominal {
        // what the controller believes: the nominal debris, not this one
        let nominal = f.debris.inertia_kg_m2;
        let mut section = f.controller.take().unwrap_or_default();
        section.nominal_debris_inertia_kg_m2 = Some(nominal);
        f.controller = Some(section);
    }
    for row in f.debris.inertia_kg_m2.iter_mut() {
        for x in row.iter_mut() {
            *x *= c.inertia_scale;
        }
    }
    Scenario::from_file(f).unwrap_or_else(|e| panic!("{e}"))
}

/// The confusion counts of the grid with the plant known: (true yes, true no, false yes,
/// false no), simulated once and shared by the tests below.
fn confusion() -> (usize, usize, usize, usize) {
    static COUNTS: OnceLock<(usize, usize, usize, usize)> = OnceLock::new();
    *COUNTS.get_or_init(|| simulate_grid(Belief::Known, |_| true))
}

/// The same with the controller believing the nominal debris, counting only the cases whose
/// inertia lies inside the scenario of record's declared dispersion (each moment ±20 %:
/// the grid's ×0.8–1.3 cases); the others are printed, not counted (docs/precheck.md §6).
fn confusion_unknown_within_declared() -> (usize, usize, usize, usize) {
    static COUNTS: OnceLock<(usize, usize, usize, usize)> = OnceLock::new();
    *COUNTS.get_or_init(|| {
        simulate_grid(Belief::Nominal, |c| {
            (c.inertia_scale - 1.0).abs() <= 0.2 + 1e-9
        })
    })
}

fn simulate_grid(belief: Belief, counted: fn(&Case) -> bool) -> (usize, usize, usize, usize) {
    let base = load("detumble.toml");
    let cases = grid();
    assert!(cases.len() >= 50, "{} cases", cases.len());
    let (mut tp, mut tn, mut fp, mut fn_) = (0, 0, 0, 0);
    let mut lines = Vec::new();
    for c in &cases {
        let s = scenario_for(&base, c, belief);
        let cfg = tst_sim::flight::controller_config(&s, true);
        let w = Vector3::from(s.file.debris.initial_rate_deg_s).map(|x| x.to_radians() as f32);
        // the towing equilibrium direction: the tether along the anchor
        let e = Vector3::new(1.0f32, 0.0, 0.0);
        let params = tst_controller::Params::new(&cfg).expect("a valid controller configuration");
        let report = tst_controller::precheck(
            params.precheck(),
            w,
            e,
            cfg.nominal_tension_n(),
            BUDGET_S as f32,
        );
        let out = run(&s, Policy::OffsetReel, 1);
        let sm = &out.summary;
        let constraints_met = sm.min_tension_after_10s_n >= 2.0
            && sm.max_tension_after_10s_n <= 500.0
            && sm.min_separation_m >= 10.0;
        let sim_ok = sm.stabilization_time_s.is_some_and(|t| t <= BUDGET_S) && constraints_met;
        let pred_ok = report.stabilizable_within_budget;
        let count = counted(c);
        match (pred_ok, sim_ok) {
            _ if !count => {}
            (true, true) => tp += 1,
            (false, false) => tn += 1,
            (true, false) => fp += 1,
            (false, true) => fn_ += 1,
        }
        lines.push(format!(
            "| {:.0} | {:.0} | {:.0} | {:.2} | {:.1}{} | {} ({:.0} s{}) | {} ({}{}) |",
            c.rate_deg_s,
            c.dir_deg,
            c.thrust_n,
            c.travel_m,
            c.inertia_scale,
            if count { "" } else { " (not counted)" },
            if pred_ok { "yes" } else { "no" },
            report.time_to_stabilize_s.min(99999.0),
            if pred_ok {
                String::new()
            } else {
                format!("; {:?}", report.limit)
            },
            if sim_ok { "yes" } else { "no" },
            sm.stabilization_time_s
                .map_or("never".to_string(), |t| format!("{t:.0} s")),
            if constraints_met {
                String::new()
            } else {
                format!(
                    "; tension {:.1}–{:.0} N after 10 s",
                    sm.min_tension_after_10s_n, sm.max_tension_after_10s_n
                )
            },
        ));
    }
    let n = tp + tn + fp + fn_;
    let agree = (tp + tn) as f64 / n as f64;
    println!(
        "\nthe controller believes {}",
        match belief {
            Belief::Known => "each case's inertia (plant known)",
            Belief::Nominal => "the nominal inertia (plant unknown)",
        }
    );
    println!("| ω⊥0 [deg/s] | direction [deg] | thrust [N] | travel [m] | inertia × | pre-check: within {BUDGET_S} s | simulated |");
    println!("|---|---|---|---|---|---|---|");
    for l in &lines {
        println!("{l}");
    }
    println!("\nconfusion (rows: pre-check, columns: simulation), {n} cases");
    println!("| | sim yes | sim no |\n|---|---|---|\n| pre-check yes | {tp} | {fp} |\n| pre-check no | {fn_} | {tn} |");
    println!("agreement {:.1}%", 100.0 * agree);
    assert!(
        tp > 0 && tn > 0,
        "the grid must contain both outcomes (tp {tp}, tn {tn})"
    );
    (tp, tn, fp, fn_)
}

/// The target: 52 of 56 (92.9%, docs/precheck.md §6). Every disagreement is a
/// tumble of 32–40 deg/s the pre-check calls "no" and the closed loop brings in through
/// slack faults and snatch loads. Print the table with
/// `cargo test --release -p tst-tests --test precheck_grid -- --nocapture`.
#[test]
fn precheck_verdict_agrees_with_the_simulated_outcome_in_at_least_90_percent_of_cases() {
    let (tp, tn, fp, fn_) = confusion();
    let agree = (tp + tn) as f64 / (tp + tn + fp + fn_) as f64;
    assert!(agree >= 0.9, "agreement {:.1}% < 90%", 100.0 * agree);
}

/// As a gate before the detumble the pre-check must not promise what the loop cannot do:
/// on the grid it never says "within the budget" for a case the simulation fails.
#[test]
fn precheck_never_promises_a_stabilization_the_closed_loop_does_not_deliver() {
    let (tp, tn, fp, fn_) = confusion();
    println!("confusion: yes/yes {tp}, no/no {tn}, yes/no {fp}, no/yes {fn_}");
    assert_eq!(
        fp, 0,
        "the pre-check promised {fp} stabilizations the simulation did not deliver"
    );
}

/// Issue 19: the controller told the nominal debris, the truth another one inside the
/// declared ±20 % — still no promise the loop does not keep.
#[test]
fn with_the_plant_unknown_within_its_declared_dispersion_the_precheck_promises_nothing_false() {
    let (tp, tn, fp, fn_) = confusion_unknown_within_declared();
    println!("unknown plant: yes/yes {tp}, no/no {tn}, yes/no {fp}, no/yes {fn_}");
    assert_eq!(fp, 0, "{fp} false promises with the plant unknown");
}
