//! Pre-check numbers against hand calculations (docs/precheck.md §4).
use nalgebra::Vector3;
use tst_controller::{precheck, Config, NEVER_S};

const D: f32 = core::f32::consts::PI / 180.0;

#[test]
fn alpha_max_matches_t_delta_over_j_per_axis_and_is_zero_about_the_tether() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &c,
        Vector3::new(0.3 * D, 4.0 * D, -2.0 * D),
        Vector3::x(),
        13.333,
        120.0,
    );
    assert!(r.computed);
    // e = x: τ = T (0,u,v) × x = T (0, v, −u) → y: Tδ/1300, z: Tδ/1100, x: 0.
    assert!(r.alpha_max_rad_s2[0].abs() < 1e-9);
    assert!((r.alpha_max_rad_s2[1] - 13.333 * 0.5 / 1300.0).abs() < 1e-6);
    assert!((r.alpha_max_rad_s2[2] - 13.333 * 0.5 / 1100.0).abs() < 1e-6);
    assert!((r.alpha_max_working_limit_rad_s2[1] - 500.0 * 0.5 / 1300.0).abs() < 1e-5);
    assert!((r.tension_used_n - 13.333).abs() < 1e-4);
}

#[test]
fn record_case_energy_capture_time_and_axial_spin_match_the_hand_calculation() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &c,
        Vector3::new(0.3 * D, 4.0 * D, -2.0 * D),
        Vector3::x(),
        13.333,
        120.0,
    );
    // E = ½(1300·(4°/s)² + 1100·(2°/s)²) = 3.84 J; well 2·13.33·1.2 = 32 J.
    assert!((r.energy_j - 3.84).abs() < 0.02, "{}", r.energy_j);
    assert!(r.capturable && r.stabilizable_within_budget);
    assert!((r.residual_axial_spin_rad_s - 0.3 * D).abs() < 1e-6);
    // Hand: ramp 0.5·5.5 + saturated 13.7 + linear 33 + hold 5 ≈ 54 s.
    assert!(
        r.time_to_stabilize_s > 40.0 && r.time_to_stabilize_s < 70.0,
        "{}",
        r.time_to_stabilize_s
    );
}

#[test]
fn reel_only_cannot_stabilise_within_the_budget() {
    let mut c = Config::scenario_of_record();
    c.offset_enabled = false;
    let r = precheck(
        &c,
        Vector3::new(0.3 * D, 4.0 * D, -2.0 * D),
        Vector3::x(),
        13.333,
        120.0,
    );
    assert!(r.capturable);
    assert!(!r.stabilizable_within_budget);
    assert!(r.time_to_stabilize_s > 1.0e4);
}

#[test]
fn a_spin_far_beyond_the_well_is_not_capturable() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &c,
        Vector3::new(0.0, 40.0 * D, 0.0),
        Vector3::x(),
        13.333,
        120.0,
    );
    assert!(r.computed && !r.capturable && !r.stabilizable_within_budget);
    // Not capturable at once; spinning it down would need the reel to track the anchor
    // within the stretch the mean tension leaves above the slack floor, and at 40 deg/s the
    // reel's lag error (|a2| ω² τ_w² ≈ 23 mm) exceeds that margin ((13.3 − 2) N · 50 m /
    // 5e4 N ≈ 11 mm): the tether would slacken every turn, so the verdict is "never".
    assert!((r.tracking_error_m - 1.2 * (40.0 * D) * (40.0 * D) * 0.04).abs() < 1e-3);
    assert!((r.stretch_margin_m - (13.333 - 2.0) * 50.0 / 5.0e4).abs() < 1e-4);
    assert_eq!(r.time_to_stabilize_s, NEVER_S);
    assert!(
        r.slack_per_turn_s > 0.0,
        "the winch cannot follow a 40 deg/s anchor over the top"
    );
}

#[test]
fn tumbling_case_is_capturable_only_with_the_controller_work() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &c,
        Vector3::new(1.0 * D, 12.0 * D, -6.0 * D),
        Vector3::x(),
        13.333,
        300.0,
    );
    assert!(
        r.energy_j > 32.0,
        "energy {} exceeds the bare well",
        r.energy_j
    );
    assert!(r.capturable && r.capture_energy_j > r.energy_j);
    assert!(r.time_to_stabilize_s > r.energy_j); // slower than the record case
}

#[test]
fn non_finite_inputs_give_an_uncomputed_report() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &c,
        Vector3::new(f32::NAN, 0.0, 0.0),
        Vector3::x(),
        13.3,
        120.0,
    );
    assert!(!r.computed && !r.capturable);
    let r = precheck(&c, Vector3::zeros(), Vector3::zeros(), 13.3, 120.0);
    assert!(!r.computed);
}
