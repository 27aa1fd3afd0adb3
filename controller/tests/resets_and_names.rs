//! Resets return each part to its initial state; telemetry mode codes are distinct.
use nalgebra::{UnitQuaternion, Vector3};
use tst_controller::{
    Config, EstimateStatus, Estimator, Health, Mode, Params, Supervisor, TorqueModel,
};

#[test]
fn estimator_reset_forgets_the_state_and_the_counters() {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut e = Estimator::new(p.estimator());
    let q0 = UnitQuaternion::identity();
    let q1 = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.01, 0.0));
    e.update_pose(q0, 0, 0.0);
    e.update_pose(q1, 200_000, 0.0);
    assert!(e.is_initialised());
    // 0.01 rad in 0.2 s about y
    assert!((e.omega_b2_rad_s().y - 0.05).abs() < 1e-4);
    let tm = TorqueModel {
        tension_n: f32::NAN,
        e_n: None,
        p2_b2_m: Vector3::new(1.2, 0.0, 0.0),
        extra_sigma_n_m: f32::INFINITY,
    };
    e.propagate(0.1, &tm);
    let p = e.covariance();
    assert!(p.iter().all(|x| x.is_finite()));
    assert!((p - p.transpose()).abs().max() < 1e-6);
    e.reset();
    assert!(!e.is_initialised());
    assert_eq!(e.accepted_count(), 0);
    assert_eq!(e.rejected_count(), 0);
    assert_eq!(e.omega_b2_rad_s(), Vector3::zeros());
    assert_eq!(e.covariance(), nalgebra::SMatrix::<f32, 6, 6>::identity());
}

#[test]
fn supervisor_reset_returns_to_standby_with_no_fault() {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut s = Supervisor::new(p.supervisor());
    let h = Health {
        clock_backwards: true,
        ..Health::default()
    };
    assert_eq!(s.update(&h, &EstimateStatus::default()), Mode::Safe);
    assert!(s.faults().clock_backwards);
    s.reset();
    assert_eq!(s.mode(), Mode::Standby);
    assert!(!s.faults().any());
    assert_eq!(s.mode_time_s(), 0.0);
}

#[test]
fn every_mode_has_its_own_telemetry_name_and_code_in_order() {
    let modes = [
        Mode::Standby,
        Mode::Check,
        Mode::Detumble,
        Mode::Stable,
        Mode::Safe,
    ];
    let names = ["standby", "check", "detumble", "stable", "safe"];
    for (k, (m, n)) in modes.iter().zip(names).enumerate() {
        assert_eq!(m.as_str(), n);
        assert_eq!(usize::from(m.index()), k);
    }
}
