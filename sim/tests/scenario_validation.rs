//! Malformed scenario files are rejected with an error naming the field; the shipped
//! scenarios load.

use tst_sim::scenario::Scenario;

fn err_field(text: &str) -> (String, String) {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("a malformed scenario was accepted"),
        Err(e) => (e.field, e.reason),
    }
}

fn record() -> String {
    tst_testkit::text("detumble.toml")
}

/// Replace exactly one occurrence of `from` in the scenario of record.
fn mutate(from: &str, to: &str) -> String {
    let t = record();
    assert_eq!(
        t.matches(from).count(),
        1,
        "`{from}` must occur once in detumble.toml"
    );
    t.replacen(from, to, 1)
}

#[test]
fn shipped_scenarios_load() {
    for name in ["detumble.toml", "tumbling.toml", "free_space.toml"] {
        let s = tst_testkit::load(name);
        assert!(!s.name().is_empty());
    }
    let t = tst_testkit::load("tumbling.toml");
    assert_eq!(t.file.debris.initial_rate_deg_s, [1.0, 12.0, -6.0]);
}

#[test]
fn scenario_of_record_has_the_spec_values() {
    let s = tst_testkit::load("detumble.toml");
    let f = &s.file;
    assert_eq!(f.duration_s, 900.0);
    assert_eq!(f.integrator.tick_s, 0.1);
    assert_eq!(f.orbit.altitude_km, 800.0);
    assert_eq!(f.orbit.inclination_deg, 98.0);
    assert_eq!((f.tug.mass_kg, f.debris.mass_kg), (600.0, 1200.0));
    assert_eq!(f.debris.initial_rate_deg_s, [0.3, 4.0, -2.0]);
    assert_eq!(f.debris.anchor_b2_m, [1.2, 0.0, 0.0]);
    assert_eq!((f.offset.travel_m, f.offset.max_rate_m_s), (0.5, 0.1));
    assert_eq!((f.tether.length_m, f.tether.ea_n), (50.0, 5.0e4));
    assert_eq!(
        (f.tether.break_n, f.tether.working_limit_n),
        (2000.0, 500.0)
    );
    // C = 2ζ√(EA/l0 · m*)·l0 with ζ = 0.05, m* = 400 kg
    let c = 2.0 * 0.05 * (5.0e4 / 50.0 * 400.0f64).sqrt() * 50.0;
    assert!((f.tether.damping_n_s - c).abs() < 1.0, "C = {c}");
    assert!((s.nominal_tension_n() - 40.0 / 3.0).abs() < 1e-12);
}

#[test]
fn a_wrong_type_names_the_field() {
    let (field, reason) = err_field(&mutate("mass_kg = 600.0", "mass_kg = \"heavy\""));
    assert_eq!(field, "tug.mass_kg", "{reason}");
    assert!(reason.contains("invalid type"), "{reason}");
}

#[test]
fn a_missing_field_names_the_field() {
    let (field, reason) = err_field(&mutate("mass_kg = 1200.0\n", ""));
    assert_eq!(field, "debris.mass_kg", "{reason}");
    let (field, _) = err_field(&mutate("duration_s = 900.0\n", ""));
    assert_eq!(field, "duration_s");
}

#[test]
fn an_unknown_field_names_the_field() {
    let (field, reason) = err_field(&mutate(
        "break_n = 2000.0",
        "break_n = 2000.0\ncolour = \"red\"",
    ));
    assert_eq!(field, "tether.colour", "{reason}");
    assert!(reason.contains("unknown field"), "{reason}");
}

#[test]
fn non_finite_values_name_the_field() {
    assert_eq!(
        err_field(&mutate("ea_n = 5.0e4", "ea_n = nan")).0,
        "tether.ea_n"
    );
    assert_eq!(
        err_field(&mutate("thrust_n = 20.0", "thrust_n = inf")).0,
        "tug.thrust.thrust_n"
    );
    assert_eq!(
        err_field(&mutate(
            "anchor_b2_m = [1.2, 0.0, 0.0]",
            "anchor_b2_m = [1.2, -inf, 0.0]"
        ))
        .0,
        "debris.anchor_b2_m[1]"
    );
}

#[test]
fn physically_impossible_values_name_the_field() {
    let cases = [
        (
            "mass_kg = 600.0",
            "mass_kg = -600.0",
            "tug.mass_kg",
            "must be positive, got -600",
        ),
        (
            "inertia_kg_m2 = [[300.0, 0.0, 0.0], [0.0, 350.0, 0.0], [0.0, 0.0, 280.0]]",
            "inertia_kg_m2 = [[300.0, 0.0, 0.0], [0.0, -350.0, 0.0], [0.0, 0.0, 280.0]]",
            "tug.inertia_kg_m2",
            "must be positive definite, principal moments",
        ),
        (
            "inertia_kg_m2 = [[300.0, 0.0, 0.0], [0.0, 350.0, 0.0], [0.0, 0.0, 280.0]]",
            "inertia_kg_m2 = [[100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 280.0]]",
            "tug.inertia_kg_m2",
            "triangle",
        ),
        (
            "inertia_kg_m2 = [[900.0, 12.0, -8.0], [12.0, 1300.0, 5.0], [-8.0, 5.0, 1100.0]]",
            "inertia_kg_m2 = [[900.0, 12.0, -8.0], [40.0, 1300.0, 5.0], [-8.0, 5.0, 1100.0]]",
            "debris.inertia_kg_m2",
            "symmetric",
        ),
        (
            "length_m = 50.0",
            "length_m = 10.0",
            "tether.length_m",
            "shorter than the winch minimum",
        ),
        (
            "working_limit_n = 500.0",
            "working_limit_n = 2500.0",
            "tether.working_limit_n",
            "below",
        ),
        (
            "max_length_m = 100.0",
            "max_length_m = 10.0",
            "winch.max_length_m",
            "exceed",
        ),
        (
            "axis_b1 = [1.0, 0.0, 0.0]",
            "axis_b1 = [0.0, 0.0, 0.0]",
            "tug.thrust.axis_b1",
            "non-zero",
        ),
        (
            "axes_b2 = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "axes_b2 = [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]",
            "offset.axes_b2[1]",
            "orthogonal to the first axis",
        ),
        (
            "inclination_deg = 98.0",
            "inclination_deg = 270.0",
            "orbit.inclination_deg",
            "out of range [0, 180], got 270",
        ),
        (
            "tick_s = 0.1 ",
            "tick_s = 0.0 ",
            "integrator.tick_s",
            "must be positive",
        ),
        (
            "substeps = 2 ",
            "substeps = 0 ",
            "integrator.substeps",
            "≥ 1",
        ),
        (
            "rate_hz = 5.0",
            "rate_hz = 50.0",
            "sensors.pose.rate_hz",
            "control rate",
        ),
        (
            "noise_n = 0.5",
            "noise_n = -0.5",
            "sensors.tension.noise_n",
            "must not be negative",
        ),
        (
            "name = \"detumble\"",
            "name = \"../etc\"",
            "name",
            "path separators",
        ),
    ];
    for (from, to, field, why) in cases {
        let (f, reason) = err_field(&mutate(from, to));
        assert_eq!(f, field, "{from} → {to}: {reason}");
        assert!(
            reason.contains(why),
            "{field}: reason `{reason}` should say `{why}`"
        );
    }
    // a dropout probability is a probability
    let (f, _) = err_field(&mutate(
        "dropout_probability = 0.0\nattitude_noise_deg = 1.0",
        "dropout_probability = 1.5\nattitude_noise_deg = 1.0",
    ));
    assert_eq!(f, "sensors.pose.dropout_probability");
}

#[test]
fn syntax_errors_and_unknown_enum_values_are_reported_not_panicked() {
    let (f, r) = err_field("name = \"x\"\n[integrator\nkind = 1");
    assert_eq!(f, "<file>");
    assert!(r.contains("TOML syntax"), "{r}");
    let (f, r) = err_field(&mutate("kind = \"rk4\"", "kind = \"euler\""));
    assert_eq!(f, "integrator.kind", "{r}");
    let (f, _) = err_field("");
    assert_eq!(f, "name");
}

#[test]
fn errors_are_one_line() {
    let e = Scenario::from_toml_str(&mutate("mass_kg = 600.0", "mass_kg = \"heavy\"")).unwrap_err();
    assert!(!e.to_string().contains('\n'), "{e}");
}

#[test]
fn faults_and_the_controller_section_name_their_entry() {
    let with = |extra: &str| format!("{}\n{extra}\n", record());
    let (f, r) = err_field(&with(
        "[[faults]]\nkind = \"pose-dropout\"\nstart_s = 5.0\n[[faults]]\nkind = \"pose-outliers\"\nstart_s = 10.0",
    ));
    assert_eq!(f, "faults[1].fraction", "{r}");
    assert_eq!(r, "required for kind PoseOutliers");
    let (f, r) = err_field(&with(
        "[[faults]]\nkind = \"pose-dropout\"\nstart_s = 1000.0",
    ));
    assert_eq!(f, "faults[0].start_s", "{r}");
    assert_eq!(r, "out of range [0, duration_s], got 1000");
    let (f, r) = err_field(&with(
        "[controller]\nnominal_debris_inertia_kg_m2 = [[100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 250.0]]",
    ));
    assert_eq!(f, "controller.nominal_debris_inertia_kg_m2", "{r}");
    assert!(
        r.starts_with("violates the triangle inequality, principal moments"),
        "{r}"
    );
}

#[test]
fn the_inertia_check_is_on_the_principal_moments_not_the_diagonal() {
    // principal moments (100, 100, 180) turned 45° about x: diagonal (100, 140, 140),
    // physical
    let c = std::f64::consts::FRAC_1_SQRT_2;
    let (a, b) = (100.0 * c * c + 180.0 * c * c, (180.0 - 100.0) * c * c);
    let j = format!("[[100.0, 0.0, 0.0], [0.0, {a}, {b}], [0.0, {b}, {a}]]");
    let t = mutate(
        "inertia_kg_m2 = [[300.0, 0.0, 0.0], [0.0, 350.0, 0.0], [0.0, 0.0, 280.0]]",
        &format!("inertia_kg_m2 = {j}"),
    );
    assert!(Scenario::from_toml_str(&t).is_ok());
    // principal moments (100, 100, 250) turned the same way: the diagonal (100, 175, 175)
    // obeys the triangle inequality, the principal moments do not
    let (a, b) = (100.0 * c * c + 250.0 * c * c, (250.0 - 100.0) * c * c);
    let j = format!("[[100.0, 0.0, 0.0], [0.0, {a}, {b}], [0.0, {b}, {a}]]");
    let (f, r) = err_field(&mutate(
        "inertia_kg_m2 = [[300.0, 0.0, 0.0], [0.0, 350.0, 0.0], [0.0, 0.0, 280.0]]",
        &format!("inertia_kg_m2 = {j}"),
    ));
    assert_eq!(f, "tug.inertia_kg_m2");
    assert!(r.contains("triangle"), "{r}");
}

/// Every `[controller]` belief is checked as its truth counterpart is, and a refusal names
/// the belief (`controller.debris_mass_kg`); a valid belief loads and configures the
/// controller.
#[test]
fn each_controller_belief_is_checked_and_named() {
    let with = |line: &str| format!("{}\n[controller]\n{line}\n", record());
    for (line, field, reason) in [
        (
            "debris_mass_kg = 0.0",
            "controller.debris_mass_kg",
            "positive",
        ),
        (
            "debris_mass_kg = -5.0",
            "controller.debris_mass_kg",
            "positive",
        ),
        ("tug_mass_kg = 0.0", "controller.tug_mass_kg", "positive"),
        ("thrust_n = -1.0", "controller.thrust_n", "negative"),
        ("thrust_n = nan", "controller.thrust_n", "finite"),
        (
            "debris_anchor_b2_m = [1.2, inf, 0.0]",
            "controller.debris_anchor_b2_m[1]",
            "finite",
        ),
        ("tether_ea_n = 0.0", "controller.tether_ea_n", "positive"),
        (
            "tether_length_m = -1.0",
            "controller.tether_length_m",
            "positive",
        ),
        (
            "tether_length_m = 10.0",
            "controller.tether_length_m",
            "shorter than the winch minimum",
        ),
        (
            "tether_length_m = 150.0",
            "controller.tether_length_m",
            "longer than the winch maximum",
        ),
        (
            "offset_travel_m = -0.1",
            "controller.offset_travel_m",
            "negative",
        ),
        (
            "pose_attitude_noise_deg = -1.0",
            "controller.pose_attitude_noise_deg",
            "negative",
        ),
        (
            "pose_position_noise_m = -0.1",
            "controller.pose_position_noise_m",
            "negative",
        ),
        (
            "tension_noise_n = -0.5",
            "controller.tension_noise_n",
            "negative",
        ),
        (
            "direction_noise_deg = inf",
            "controller.direction_noise_deg",
            "finite",
        ),
        (
            "tug_attitude_noise_deg = -0.01",
            "controller.tug_attitude_noise_deg",
            "negative",
        ),
        (
            "debris_mass = 1200.0",
            "controller.debris_mass",
            "unknown field",
        ),
    ] {
        let (f, r) = err_field(&with(line));
        assert_eq!(f, field, "{line}: {r}");
        assert!(r.contains(reason), "{line}: '{r}' does not say '{reason}'");
    }
    let s = Scenario::from_toml_str(&with(
        "debris_mass_kg = 1500.0\nthrust_n = 18.0\ntether_length_m = 60.0\ntension_noise_n = 1.0",
    ))
    .unwrap();
    let c = tst_sim::flight::controller_config(&s, true);
    assert_eq!(
        (
            c.debris_mass_kg,
            c.thrust_n,
            c.tether_nominal_length_m,
            c.tension_sigma_n
        ),
        (1500.0, 18.0, 60.0, 1.0)
    );
    // the truth is what the scenario says
    assert_eq!(s.file.debris.mass_kg, 1200.0);
}

/// The scenario of record with a lumped tether of `nodes` beads at `rho` kg/m and RK4
/// `substeps`.
fn lumped(nodes: &str, rho: &str, substeps: &str) -> String {
    let mut extra = String::from("working_limit_n = 500.0\nmodel = \"lumped\"\n");
    if !nodes.is_empty() {
        extra += &format!("nodes = {nodes}\n");
    }
    if !rho.is_empty() {
        extra += &format!("linear_density_kg_m = {rho}\n");
    }
    mutate("working_limit_n = 500.0\n", &extra).replacen(
        "substeps = 2 ",
        &format!("substeps = {substeps} "),
        1,
    )
}

#[test]
fn a_lumped_tether_needs_its_nodes_and_density_and_a_stable_step() {
    // the shipped lumped scenarios load, and the options are optional for the massless one
    for name in [
        "detumble_lumped.toml",
        "tumbling_lumped.toml",
        "burn_end.toml",
        "burn_end_ramp.toml",
        "burn_end_lumped.toml",
        "burn_end_ramp_lumped.toml",
    ] {
        tst_testkit::load(name);
    }
    assert!(Scenario::from_toml_str(&lumped("10", "6.0e-4", "40000")).is_ok());
    for (text, field, says) in [
        (lumped("", "6.0e-4", "40000"), "tether.nodes", "required"),
        (lumped("13", "6.0e-4", "40000"), "tether.nodes", "one of"),
        (lumped("0", "6.0e-4", "40000"), "tether.nodes", "one of"),
        (
            lumped("10", "", "40000"),
            "tether.linear_density_kg_m",
            "required",
        ),
        (
            lumped("10", "-1.0", "40000"),
            "tether.linear_density_kg_m",
            "",
        ),
        (
            lumped("10", "0.0", "40000"),
            "tether.linear_density_kg_m",
            "",
        ),
        // C = 3162 N·s on 0.6 g/m: the chain's fastest rate is ≈ 1.0e6 1/s
        (
            lumped("10", "6.0e-4", "4"),
            "integrator.substeps",
            "39984 substeps", // 0.1 s · |λ| / 2.5, |λ| = 9.996e5 1/s (c μ/m, μ = 4 sin²(10π/22))
        ),
        (
            mutate(
                "working_limit_n = 500.0\n",
                "working_limit_n = 500.0\nnodes = 10\n",
            ),
            "tether.nodes",
            "lumped",
        ),
        (
            mutate(
                "working_limit_n = 500.0\n",
                "working_limit_n = 500.0\nlinear_density_kg_m = 1e-3\n",
            ),
            "tether.linear_density_kg_m",
            "lumped",
        ),
        (
            lumped("10", "6.0e-4", "40000").replacen(
                "model = \"full\"",
                "model = \"point-point\"",
                1,
            ),
            "tether.model",
            "full",
        ),
    ] {
        let (f, reason) = err_field(&text);
        assert_eq!(f, field, "{reason}");
        assert!(reason.contains(says), "{field}: {reason}");
    }
}

#[test]
fn a_thrust_ramp_needs_a_non_negative_end_thrust() {
    let text = mutate(
        "axis_b1 = [1.0, 0.0, 0.0]\n",
        "axis_b1 = [1.0, 0.0, 0.0]\n\n[[tug.thrust.schedule]]\nstart_s = 1.0\nend_s = 2.0\nthrust_n = 20.0\nend_thrust_n = -1.0\n",
    );
    let (f, _) = err_field(&text);
    assert_eq!(f, "tug.thrust.schedule[0].end_thrust_n");
}

#[test]
fn the_burn_end_ramp_falls_linearly_from_20_to_0_n_over_300_to_330_s() {
    let s = tst_testkit::load("burn_end_ramp.toml");
    let thrust = s.model_params().thrust;
    for (t, f) in [
        (299.9, 20.0),
        (300.0, 20.0),
        (315.0, 10.0),
        (322.5, 5.0),
        (330.0, 0.0),
        (600.0, 0.0),
    ] {
        assert!(
            (thrust.magnitude_at(t) - f).abs() < 1e-12,
            "{t} s: {}",
            thrust.magnitude_at(t)
        );
    }
    let cut = tst_testkit::load("burn_end.toml").model_params().thrust;
    assert_eq!(
        (cut.magnitude_at(299.99), cut.magnitude_at(300.0)),
        (20.0, 0.0)
    );
}
