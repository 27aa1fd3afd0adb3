//! Free space, no damping, locked winch and offset (SPEC §3.2): total energy, linear
//! momentum and angular momentum about the system centre of mass are conserved.

use tst_sim::integrate::{AdaptiveConfig, DormandPrince, Integrator, Rk4};
use tst_sim::model::{normalize_quaternions, Commands, Model};
use tst_sim::scenario::Scenario;
use tst_testkit::invariants::Invariants;

struct Drift {
    energy_rel: f64,
    linear_rel: f64,
    angular_rel: f64,
    min_tension_n: f64,
    anchor_angle_range_deg: (f64, f64),
}

fn run(scenario: &Scenario, mut integrator: Integrator, duration_s: f64) -> Drift {
    let mut model = Model::new(scenario.model_params());
    model.set_commands(Commands::default());
    let mut y = scenario.initial_state();
    let i0 = Invariants::of(&model, &y);
    let e0 = i0.energy_j();
    // momentum scale: the bodies' momenta relative to the centre of mass
    let p = &model.params;
    let s = tst_sim::model::State::view(&y);
    let p_scale = p.tug.mass_kg * s.v1.norm() + p.debris.mass_kg * s.v2.norm();
    let h0 = i0.angular_cm_n_m_s.norm();
    let tick = scenario.tick_s();
    let n = (duration_s / tick).round() as u64;
    let mut d = Drift {
        energy_rel: 0.0,
        linear_rel: 0.0,
        angular_rel: 0.0,
        min_tension_n: f64::INFINITY,
        anchor_angle_range_deg: (f64::INFINITY, 0.0),
    };
    for k in 0..n {
        let (t0, t1) = (k as f64 * tick, (k + 1) as f64 * tick);
        integrator
            .advance(&mut model, t0, &mut y, t1)
            .expect("integration");
        normalize_quaternions(&mut y);
        let inv = Invariants::of(&model, &y);
        d.energy_rel = d.energy_rel.max(((inv.energy_j() - e0) / e0).abs());
        d.linear_rel = d
            .linear_rel
            .max((inv.linear_n_s - i0.linear_n_s).norm() / p_scale);
        d.angular_rel = d
            .angular_rel
            .max((inv.angular_cm_n_m_s - i0.angular_cm_n_m_s).norm() / h0);
        let (m, _, _) = tst_sim::sim::measure(&model, t1, &y);
        let kin = model.kinematics(&y);
        d.min_tension_n = d.min_tension_n.min(kin.tension_n);
        let a = m.anchor_angle_rad.to_degrees();
        d.anchor_angle_range_deg = (
            d.anchor_angle_range_deg.0.min(a),
            d.anchor_angle_range_deg.1.max(a),
        );
    }
    d
}

#[test]
fn free_space_scenario_is_conservative_taut_and_libration_rich() {
    let s = tst_testkit::load("free_space.toml");
    let f = &s.file;
    assert_eq!(f.orbit.mu_m3_s2, 0.0);
    assert_eq!(f.tether.damping_n_s, 0.0);
    assert_eq!(f.tug.thrust.thrust_n, 0.0);
    assert!(!f.tug.adcs.enabled);
    let d = run(&s, s.integrator(), 200.0);
    assert!(
        d.min_tension_n > 5.0,
        "tether must stay taut, min tension {}",
        d.min_tension_n
    );
    let (lo, hi) = d.anchor_angle_range_deg;
    assert!(
        hi - lo > 10.0,
        "libration must be rich: anchor angle range {lo}..{hi} deg"
    );
}

#[test]
fn rk4_at_the_default_step_conserves_energy_to_1e_6_and_momenta_to_1e_9_over_2000_s() {
    let s = tst_testkit::load("free_space.toml");
    let Integrator::Rk4(Rk4 { max_step_s }) = s.integrator() else {
        panic!("free_space.toml must use the default RK4 integrator");
    };
    assert!((max_step_s - 0.05).abs() < 1e-12, "default step is 0.05 s");
    let d = run(&s, s.integrator(), 2000.0);
    println!(
        "RK4: energy {:.3e}, linear {:.3e}, angular {:.3e}, min tension {:.1} N",
        d.energy_rel, d.linear_rel, d.angular_rel, d.min_tension_n
    );
    assert!(d.min_tension_n > 0.0, "must stay taut");
    assert!(d.energy_rel < 1e-6, "energy drift {:e}", d.energy_rel);
    assert!(
        d.linear_rel < 1e-9,
        "linear momentum drift {:e}",
        d.linear_rel
    );
    assert!(
        d.angular_rel < 1e-9,
        "angular momentum drift {:e}",
        d.angular_rel
    );
}

#[test]
fn adaptive_at_tight_tolerance_conserves_energy_to_1e_9_and_momenta_to_1e_9_over_2000_s() {
    let s = tst_testkit::load("free_space.toml");
    let integ = Integrator::Adaptive(DormandPrince::new(AdaptiveConfig {
        rtol: 1e-12,
        atol: 1e-12,
        max_step_s: s.tick_s(),
        ..AdaptiveConfig::default()
    }));
    let d = run(&s, integ, 2000.0);
    println!(
        "adaptive: energy {:.3e}, linear {:.3e}, angular {:.3e}, min tension {:.1} N",
        d.energy_rel, d.linear_rel, d.angular_rel, d.min_tension_n
    );
    assert!(d.min_tension_n > 0.0, "must stay taut");
    assert!(d.energy_rel < 1e-9, "energy drift {:e}", d.energy_rel);
    assert!(
        d.linear_rel < 1e-9,
        "linear momentum drift {:e}",
        d.linear_rel
    );
    assert!(
        d.angular_rel < 1e-9,
        "angular momentum drift {:e}",
        d.angular_rel
    );
}
