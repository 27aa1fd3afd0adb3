//! Pre-check numbers against hand calculations (docs/precheck.md §4).
use nalgebra::Vector3;
use tst_controller::{precheck, Config, Params, PrecheckLimit, PrecheckParams, ReelLaw, NEVER_S};

const D: f32 = core::f32::consts::PI / 180.0;

/// The pre-check's parameters of a (valid) configuration.
fn pre(c: &Config) -> PrecheckParams {
    *Params::new(c).expect("a valid configuration").precheck()
}

#[test]
fn alpha_max_matches_t_delta_over_j_per_axis_and_is_zero_about_the_tether() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &pre(&c),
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
        &pre(&c),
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
        &pre(&c),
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
        &pre(&c),
        Vector3::new(0.0, 40.0 * D, 0.0),
        Vector3::x(),
        13.333,
        120.0,
    );
    assert!(r.computed && !r.capturable && !r.stabilizable_within_budget);
    // Not capturable at once, and the winch cannot follow the anchor: over the first
    // swing (planar, on the well k = T|a2|, from E0 = ½ J ω0²) the anchor moves along the
    // tether at up to max_θ |a2| sin θ √(2(E0 − k(1 − cos θ))/J) — found here by brute
    // force over θ, independently of the closed form in the pre-check — and the reel law
    // adds k_P (T − T_min) = (8 / (5e4 / 50)) · (13.333 − 2) m/s to pull a sagging tension
    // back: more than the winch's 0.5 m/s.
    let (j, k, w0) = (1300.0_f64, 13.333_f64 * 1.2, 40.0_f64.to_radians());
    let e0 = 0.5 * j * w0 * w0;
    let speed = (0..=18_000)
        .map(|i| f64::from(i) * std::f64::consts::PI / 18_000.0)
        .map(|th| 1.2 * th.sin() * (2.0 * (e0 - k * (1.0 - th.cos())) / j).max(0.0).sqrt())
        .fold(0.0, f64::max);
    let correction = 8.0 / (5.0e4 / 50.0) * (13.333 - 2.0);
    assert!(
        (f64::from(r.anchor_speed_m_s) - speed).abs() < 1e-4,
        "{r:?}"
    );
    assert!((f64::from(r.tension_correction_m_s) - correction).abs() < 1e-4);
    assert_eq!(r.limit, PrecheckLimit::WinchRate);
    assert!((f64::from(r.limit_value_si) - (speed + correction)).abs() < 1e-4);
    assert_eq!(r.limit_bound_si, 0.5);
    assert_eq!(r.time_to_stabilize_s, NEVER_S);
}

#[test]
fn tumbling_case_is_capturable_only_with_the_controller_work() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &pre(&c),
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
    // slower than the record case: three times its spin, nine times its energy
    let record = precheck(
        &pre(&c),
        Vector3::new(0.3 * D, 4.0 * D, -2.0 * D),
        Vector3::x(),
        13.333,
        300.0,
    );
    assert!(
        r.time_to_stabilize_s > 1.5 * record.time_to_stabilize_s,
        "tumbling {} s, record {} s",
        r.time_to_stabilize_s,
        record.time_to_stabilize_s
    );
}

#[test]
fn non_finite_inputs_give_an_uncomputed_report() {
    let c = Config::scenario_of_record();
    let r = precheck(
        &pre(&c),
        Vector3::new(f32::NAN, 0.0, 0.0),
        Vector3::x(),
        13.3,
        120.0,
    );
    assert!(!r.computed && !r.capturable);
    let r = precheck(&pre(&c), Vector3::zeros(), Vector3::zeros(), 13.3, 120.0);
    assert!(!r.computed);
}

/// 1-D axial loop (as in tests/reel_law.rs: m* ρ̈ = T_n − T, T = EA(ρ−l)/l + C(ρ̇−l̇)/l,
/// winch lag 0.2 s, ±0.5 m/s², the real reel law at 10 Hz with zero-order hold) driven by
/// a sinusoidal modulation request `a sin ωt`: the in-phase share of it that reaches the
/// tension, `2⟨(T − T̄) sin ωt⟩ / a`, over whole periods after the transients.
fn measured_in_phase_tracking(c: &Config, omega: f64, a: f64) -> f64 {
    let mut law = ReelLaw::new(Params::new(c).expect("a valid configuration").reel());
    let (ea, damping, mstar, tn) = (
        f64::from(c.tether_ea_n),
        3162.0,
        f64::from(c.reduced_mass_kg()),
        f64::from(c.nominal_tension_n()),
    );
    let (mut rho, mut rhod, mut l, mut ld) = (50.0 * (1.0 + tn / ea), 0.0f64, 50.0f64, 0.0f64);
    let mut cmd = 0.0f32;
    let h = 1.0e-3;
    let period = 2.0 * std::f64::consts::PI / omega;
    let (t0, t1) = (6.0 * period, 14.0 * period);
    let (mut sum_ts, mut sum_t, mut sum_s, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut k = 0u64;
    loop {
        let t = k as f64 * h;
        if t >= t1 {
            break;
        }
        let tension = (ea * (rho - l) / l + damping * (rhod - ld) / l).max(0.0);
        if k.is_multiple_of(100) {
            let request = (a * (omega * t).sin()) as f32;
            let winch = Some(tst_controller::gate::WinchState {
                length_m: l as f32,
                rate_m_s: ld as f32,
                ..Default::default()
            });
            let (r, _) = law.desired_rate(Some(tension as f32), winch, request, 0.0);
            cmd = law.limit(cmd, r, Some(l as f32), false, false);
        }
        if t >= t0 {
            let s = (omega * t).sin();
            sum_ts += tension * s;
            sum_t += tension;
            sum_s += s;
            n += 1.0;
        }
        let rhodd = (tn - tension) / mstar;
        let ldd = ((f64::from(cmd) - ld) / 0.2).clamp(-0.5, 0.5);
        rho += rhod * h;
        rhod += rhodd * h;
        l += ld * h;
        ld += ldd * h;
        k += 1;
    }
    2.0 * (sum_ts / n - (sum_t / n) * (sum_s / n)) / a
}

#[test]
fn reel_tracking_matches_the_reel_law_in_a_one_dimensional_axial_loop() {
    // docs/precheck.md §4d: the thrust fixes the mean tension, so the reel delivers only
    // Re H(j2ω_n) of a modulation at twice the record's pendulum frequency: ≈ 0.84 with the
    // span-rate observer and the outer loop on the relative motion (the outer loop at
    // 0.08 rad/s takes back what would move the bodies apart).
    let c = Config::scenario_of_record();
    let r = precheck(
        &pre(&c),
        Vector3::new(0.3 * D, 4.0 * D, -2.0 * D),
        Vector3::x(),
        c.nominal_tension_n(),
        120.0,
    );
    let omega_2n = 2.0 * (f64::from(c.nominal_tension_n()) * 1.2 / 1300.0).sqrt();
    let measured = measured_in_phase_tracking(&c, omega_2n, 3.0);
    eprintln!(
        "in-phase tracking at {omega_2n:.3} rad/s: predicted {:.3}, 1-D loop {measured:.3}",
        r.reel_tracking
    );
    assert!(r.reel_tracking > 0.7 && r.reel_tracking < 0.95);
    assert!((f64::from(r.reel_tracking) - measured).abs() < 0.05);
    // A weak tow on a heavy debris swings slowly: there the outer loop and the base
    // tracker matter (grid case 4 deg/s, 10 N, inertia × 3).
    let mut c = Config::scenario_of_record();
    c.thrust_n = 10.0;
    for row in c.debris_inertia_b2_kg_m2.iter_mut() {
        for x in row.iter_mut() {
            *x *= 3.0;
        }
    }
    let r = precheck(
        &pre(&c),
        Vector3::new(0.3 * D, 4.0 * D, 0.0),
        Vector3::x(),
        c.nominal_tension_n(),
        240.0,
    );
    let omega_2n = 2.0 * (f64::from(c.nominal_tension_n()) * 1.2 / 3900.0).sqrt();
    let measured = measured_in_phase_tracking(&c, omega_2n, 1.0);
    eprintln!(
        "in-phase tracking at {omega_2n:.3} rad/s: predicted {:.3}, 1-D loop {measured:.3}",
        r.reel_tracking
    );
    assert!((f64::from(r.reel_tracking) - measured).abs() < 0.05);
}

/// Every number of the report is finite for extreme rates and tensions, and for the
/// extremes of the reel-loop parameters a valid configuration allows (an invalid one never
/// reaches the pre-check: `Params::new` refuses it).
#[test]
fn every_output_is_finite_for_extreme_inputs_and_reel_parameters() {
    let finite = |r: &tst_controller::PrecheckReport| {
        let scalars = [
            r.time_to_stabilize_s,
            r.residual_axial_spin_rad_s,
            r.tension_used_n,
            r.omega_perp_rad_s,
            r.anchor_angle_rad,
            r.energy_j,
            r.capture_energy_j,
            r.damping_torque_n_m,
            r.spin_down_torque_n_m,
            r.spin_down_s,
            r.swing_efficiency,
            r.slack_per_turn_s,
            r.tracking_error_m,
            r.stretch_margin_m,
            r.reel_tracking,
            r.saturated_s,
        ];
        scalars.iter().all(|x| x.is_finite())
            && r.alpha_max_rad_s2.iter().all(|x| x.is_finite())
            && r.alpha_max_working_limit_rad_s2
                .iter()
                .all(|x| x.is_finite())
            && (0.0..=1.0).contains(&r.reel_tracking)
    };
    let edits: [fn(&mut Config); 15] = [
        |_| {},
        |c| {
            c.reel_crossover_rad_s = 1.0e-6;
            c.reel_outer_loop_rad_s = 1.0e-9;
        },
        |c| c.reel_observer_time_constant_s = 1.0e-9,
        |c| c.reel_observer_time_constant_s = 1.0e9,
        |c| c.reel_damping_ratio = 1.0e-9,
        |c| c.reel_outer_loop_rad_s = 1.0e-9,
        |c| c.reel_tension_ref_rate_n_s = 1.0e-9,
        |c| c.reel_base_tension_time_constant_s = 1.0e-9,
        |c| c.tether_ea_n = 1.0e12,
        |c| c.tug_mass_kg = 1.0e-6,
        |c| c.thrust_n = 0.0,
        |c| c.reel_energy_damping_ratio = 1.0e30,
        |c| c.reel_damping_ratio = 1.0e30,
        |c| c.offset_enabled = false,
        |c| {
            c.offset_enabled = false;
            c.reel_energy_damping_ratio = 1.0e30;
        },
    ];
    let rates = [0.0, 1.0e-6, 0.05, 0.4, 3.0, 1.0e6];
    let tensions = [13.333, 0.0, -1.0, 1.0e-3, 1.0e30, f32::NAN, f32::INFINITY];
    for edit in edits {
        let mut c = Config::scenario_of_record();
        edit(&mut c);
        let p = pre(&c);
        for &w in &rates {
            for &t in &tensions {
                for e in [Vector3::x(), Vector3::new(0.3, 1.0, -0.2), Vector3::z()] {
                    let r = precheck(&p, Vector3::new(0.01, w, -0.5 * w), e, t, 240.0);
                    assert!(finite(&r), "w {w} T {t} e {e:?}: {r:?}");
                }
            }
        }
    }
}

#[test]
fn the_pre_check_takes_the_reel_floors_from_the_reel_law() {
    // A weak tow: the reel law scales its tension floor (¾ T_n) and slack threshold (½ T_n)
    // down; the pre-check reads both from the reel law's parameters.
    let mut c = Config::scenario_of_record();
    c.thrust_n = 6.0; // T_n = 4 N
    let p = Params::new(&c).expect("a valid configuration");
    let reel = p.reel();
    assert!((reel.tension_ref_floor_n() - 3.0).abs() < 1e-5);
    assert!((reel.slack_guard_n() - 2.0).abs() < 1e-5);
    // at T_n = 4 N, above the slack guard: a report with a spin-down verdict
    let r = precheck(
        p.precheck(),
        Vector3::new(0.0, 2.0 * D, 0.0),
        Vector3::x(),
        4.0,
        240.0,
    );
    assert!(r.computed && (r.tension_used_n - 4.0).abs() < 1e-6);
    // at the slack guard itself the tether cannot be held taut: no time is predicted
    let r = precheck(
        p.precheck(),
        Vector3::new(0.0, 2.0 * D, 0.0),
        Vector3::x(),
        2.0,
        240.0,
    );
    assert!(r.computed && r.time_to_stabilize_s == NEVER_S);
}

/// The robust verdict's corner (`PrecheckParams::for_plant`): the belief flying its own
/// plant is itself; flying a heavier debris on a weaker tow it predicts a slower detumble
/// than the belief does, and not the one of a controller re-tuned for that plant.
#[test]
fn for_plant_keeps_the_beliefs_gains_and_takes_the_plant() {
    let belief = Config::scenario_of_record();
    let b = pre(&belief);
    assert_eq!(b.for_plant(&b), b);
    let mut heavy = belief;
    for i in 0..3 {
        heavy.debris_inertia_b2_kg_m2[i][i] *= 1.2;
    }
    heavy.thrust_n *= 0.9;
    let h = pre(&heavy);
    let flown = b.for_plant(&h);
    assert_ne!(
        flown, h,
        "the gains are the belief's, not the re-tuned plant's"
    );
    let w = Vector3::new(0.3 * D, 12.0 * D, 0.0);
    let t = |p: &PrecheckParams| {
        precheck(p, w, Vector3::x(), p.sustained_tension_n(None), 240.0).time_to_stabilize_s
    };
    assert!(t(&flown) > t(&b), "{} vs {}", t(&flown), t(&b));
    assert!((flown.sustained_tension_n(None) - 18.0 * 1200.0 / 1800.0).abs() < 1e-3);
}
