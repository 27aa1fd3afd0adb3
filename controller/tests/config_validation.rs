//! Configuration validation names the offending field.
use tst_controller::{Config, Controller};

fn field_of(mut f: impl FnMut(&mut Config)) -> &'static str {
    let mut c = Config::scenario_of_record();
    f(&mut c);
    c.validate().map(|_| "ok").unwrap_or_else(|e| e.field)
}

#[test]
fn scenario_of_record_is_valid_and_matches_the_spec() {
    let c = Config::scenario_of_record();
    assert!(c.validate().is_ok());
    assert_eq!(c.tick_s, 0.1);
    assert!((c.nominal_tension_n() - 13.333).abs() < 1e-2);
    assert!((c.reduced_mass_kg() - 400.0).abs() < 1e-3);
    assert_eq!(c.debris_inertia_b2_kg_m2[1][1], 1300.0);
    assert_eq!(c.winch_max_rate_m_s, 0.5);
    assert_eq!(c.offset_travel_m, 0.5);
    assert!(c.offset_enabled);
}

#[test]
fn non_finite_or_negative_scalars_are_rejected_by_name() {
    assert_eq!(field_of(|c| c.tick_s = f32::NAN), "tick_s");
    assert_eq!(field_of(|c| c.tick_s = 0.0), "tick_s");
    assert_eq!(field_of(|c| c.debris_mass_kg = -1.0), "debris_mass_kg");
    assert_eq!(field_of(|c| c.tether_ea_n = f32::INFINITY), "tether_ea_n");
    assert_eq!(field_of(|c| c.offset_travel_m = 0.0), "offset_travel_m");
    assert_eq!(
        field_of(|c| c.pose_attitude_sigma_rad = -0.1),
        "pose_attitude_sigma_rad"
    );
    assert_eq!(
        field_of(|c| c.est_reinit_after_rejections = 0),
        "est_reinit_after_rejections"
    );
}

#[test]
fn inertia_must_be_positive_definite_and_obey_the_triangle_inequality() {
    assert_eq!(
        field_of(|c| c.debris_inertia_b2_kg_m2[0][0] = -900.0),
        "debris_inertia_b2_kg_m2"
    );
    assert_eq!(
        field_of(|c| c.debris_inertia_b2_kg_m2[0][0] = 3000.0),
        "debris_inertia_b2_kg_m2"
    );
    assert_eq!(
        field_of(|c| c.debris_inertia_b2_kg_m2[0][1] = 50.0),
        "debris_inertia_b2_kg_m2"
    );
    assert_eq!(
        field_of(|c| c.debris_inertia_b2_kg_m2[2][2] = f32::NAN),
        "debris_inertia_b2_kg_m2"
    );
}

#[test]
fn limits_must_be_ordered() {
    assert_eq!(
        field_of(|c| c.winch_max_length_m = 10.0),
        "winch_max_length_m"
    );
    assert_eq!(field_of(|c| c.tension_min_n = 600.0), "tension_min_n");
    assert_eq!(
        field_of(|c| c.reel_tension_ref_max_n = 4.0),
        "reel_tension_ref_max_n"
    );
    assert_eq!(
        field_of(|c| c.stable_exit_omega_perp_rad_s = 0.0),
        "stable_exit_omega_perp_rad_s"
    );
    assert_eq!(
        field_of(|c| c.offset_axis_v_b2 = [0.0, 1.0, 0.0]),
        "offset_axis_v_b2"
    );
    assert_eq!(
        field_of(|c| c.offset_axis_u_b2 = [0.0, 2.0, 0.0]),
        "offset_axis_u_b2"
    );
}

#[test]
fn controller_new_refuses_an_invalid_config_and_the_error_displays_the_field() {
    let mut c = Config::scenario_of_record();
    c.thrust_n = -5.0;
    let e = Controller::new(c).unwrap_err();
    assert_eq!(e.field, "thrust_n");
    assert!(format!("{e}").contains("thrust_n"));
}
