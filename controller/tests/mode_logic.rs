//! Mode logic: Standby after Safe holds the offset (Check re-centres it, with the reel law
//! running); repeated Safe entries latch Safe; a slack tether's zero reading is slack, not
//! a stuck load cell; unit vectors and quaternions are believed only within 5 % of norm 1;
//! no public constructor panics on any configuration.
#![allow(clippy::indexing_slicing)]
mod common;
use common::*;
use tst_controller::gate::SensorGate;
use tst_controller::{
    ActuatorMonitor, Config, Controller, Estimator, Inputs, Mode, OffsetLaw, Outputs, Params,
    Precheck, ReelLaw, Supervisor, TimeBase,
};

fn run(until_s: f64, mut inputs: impl FnMut(f64, &mut Inputs)) -> Vec<Outputs> {
    let mut lp = ClosedLoop::record(71);
    let mut outs = Vec::new();
    while lp.t_s() < until_s {
        outs.push(lp.step_with(&mut inputs, |_| Default::default(), |_, _| {}));
    }
    outs
}

#[test]
fn standby_after_safe_holds_the_offset_and_check_recentres_it_with_the_reel_running() {
    // a winch driver fault at 30 s for 2 s, in Detumble with the anchor off centre
    let outs = run(60.0, |t, i| {
        i.winch.faults.driver_fault = (30.0..32.0).contains(&t)
    });
    let safe = first_time(&outs, 0.0, |o| o.mode == Mode::Safe).unwrap();
    let standby = first_time(&outs[(safe * 10.0) as usize..], safe, |o| {
        o.mode == Mode::Standby
    })
    .expect("never back to Standby");
    let check = first_time(&outs[(standby * 10.0) as usize..], standby, |o| {
        o.mode == Mode::Check
    })
    .expect("never to Check");
    let (ks, kc) = ((standby * 10.0) as usize, (check * 10.0) as usize);
    let held = (outs[ks].offset_cmd_u_m, outs[ks].offset_cmd_v_m);
    assert!(
        held.0.abs() + held.1.abs() > 0.01,
        "off centre when Safe began: {held:?}"
    );
    for o in &outs[ks..kc] {
        assert_eq!(
            (o.offset_cmd_u_m, o.offset_cmd_v_m),
            held,
            "Standby moved the anchor"
        );
        assert!(
            o.reel_rate_cmd_m_s.abs() < 1e-3,
            "the reel is parked in Standby"
        );
    }
    // in Check the anchor goes back toward the centre while the tension loop works
    let later = &outs[kc + 20];
    let off = |o: &Outputs| o.offset_cmd_u_m.abs() + o.offset_cmd_v_m.abs();
    assert!(off(later) < off(&outs[kc]), "Check did not re-centre");
}

#[test]
fn repeated_safe_entries_within_the_window_latch_safe_and_say_so() {
    // an intermittent winch driver fault: 1 s on, every 20 s from 30 s, five times
    let outs = run(250.0, |t, i| {
        i.winch.faults.driver_fault = t >= 30.0 && (t - 30.0) % 20.0 < 1.0 && t < 120.0
    });
    let entries = outs
        .windows(2)
        .filter(|w| w[0].mode != Mode::Safe && w[1].mode == Mode::Safe)
        .count();
    let n = Config::scenario_of_record().safe_latch_entries as usize;
    assert_eq!(entries, n, "the {n}th entry latches: no more");
    let latched = first_time(&outs, 0.0, |o| o.telemetry.faults.safe_latched).unwrap();
    let expected = 30.0 + 20.0 * (n - 1) as f64;
    assert!(
        (expected..expected + 1.0).contains(&latched),
        "latched at {latched:.1} s"
    );
    // the fault is gone from 91 s: Safe stays, reported
    for o in &outs[(latched * 10.0) as usize..] {
        assert_eq!(o.mode, Mode::Safe);
        assert!(o.telemetry.faults.safe_latched);
    }
    assert!(!outs.last().unwrap().telemetry.faults.winch_fault);
    // only a reset unlatches
    let mut c = Controller::new(Config::scenario_of_record()).unwrap();
    c.reset();
    assert_eq!(c.step(&Inputs::default()).mode, Mode::Standby);
}

#[test]
fn safe_entries_for_the_tether_state_alone_do_not_latch() {
    // the load cell reads near zero for 7 s every 30 s, four times: slack faults, at least
    // as many Safe entries as would latch an equipment fault (one or more per dip: the
    // reel's answer to the false reading, then the closing guard's, can slacken the tether
    // for real after it)
    let outs = run(200.0, |t, i| {
        if t >= 30.0 && (t - 30.0) % 30.0 < 7.0 && t < 150.0 {
            i.tension.tension_n = 0.3 + 0.01 * ((t * 10.0).round() % 7.0) as f32;
        }
    });
    let entries = outs
        .windows(2)
        .filter(|w| w[0].mode != Mode::Safe && w[1].mode == Mode::Safe)
        .count();
    let latching = Config::scenario_of_record().safe_latch_entries as usize;
    assert!(entries >= latching, "{entries} Safe entries");
    assert!(outs.iter().all(|o| !o.telemetry.faults.safe_latched));
    assert_ne!(outs.last().unwrap().mode, Mode::Safe);
}

#[test]
fn a_slack_tether_reading_zero_is_slack_never_a_stuck_load_cell() {
    // from 30 s the load cell reads exactly zero (slack, or broken: its floor)
    let outs = run(60.0, |t, i| {
        if t >= 30.0 {
            i.tension.tension_n = 0.0;
            i.direction.valid = false;
        }
    });
    assert!(outs.iter().all(|o| !o.telemetry.faults.tension_stuck));
    let slack = first_time(&outs, 0.0, |o| o.telemetry.faults.slack).unwrap();
    assert!((34.9..=35.2).contains(&slack), "slack at {slack:.1} s");
    // a cell frozen on a positive value is still stuck after 20 samples
    let outs = run(40.0, |t, i| {
        if t >= 30.0 {
            i.tension.tension_n = 13.25;
        }
    });
    let stuck = first_time(&outs, 0.0, |o| o.telemetry.faults.tension_stuck).unwrap();
    assert!((31.9..=32.1).contains(&stuck), "stuck at {stuck:.1} s");
}

#[test]
fn unit_vectors_and_quaternions_are_believed_only_within_five_percent_of_norm_one() {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let tick = tst_controller::Tick::default();
    let base = healthy_inputs(0, 0);
    for (scale, believed) in [(1.04f32, true), (0.96, true), (1.06, false), (0.94, false)] {
        let mut g = SensorGate::new(p.gate());
        let mut i = base;
        i.tug.q_nb1 = i.tug.q_nb1.map(|x| x * scale);
        assert_eq!(
            g.update(&i, &tick, (0.0, 0.0)).tug.is_some(),
            believed,
            "tug {scale}"
        );
        let mut g = SensorGate::new(p.gate());
        let mut i = base;
        i.pose.q_b1b2 = i.pose.q_b1b2.map(|x| x * scale);
        assert_eq!(
            g.update(&i, &tick, (0.0, 0.0)).pose.is_some(),
            believed,
            "pose {scale}"
        );
        let mut g = SensorGate::new(p.gate());
        let mut i = base;
        i.direction.u_b1 = i.direction.u_b1.map(|x| x * scale);
        // refused, the direction falls back on the pose geometry
        let s = g.update(&i, &tick, (0.0, 0.0));
        assert_eq!(!s.direction_from_pose, believed, "direction {scale}");
    }
}

/// A deterministic stream of hostile field values.
fn hostile(r: &mut Rng) -> f32 {
    match r.next_u64() % 10 {
        0 => f32::NAN,
        1 => f32::INFINITY,
        2 => f32::NEG_INFINITY,
        3 => 0.0,
        4 => -1.0,
        5 => f32::MAX,
        6 => f32::MIN_POSITIVE,
        7 => 1.0e-30,
        _ => (r.normal() * 1.0e3) as f32,
    }
}

#[test]
fn no_public_constructor_panics_on_any_configuration() {
    let mut r = Rng::new(2024);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..3000 {
        let mut c = Config::scenario_of_record();
        // one to four fields hostile; the others as of record (so that many configurations
        // pass validation and reach the stages)
        for _ in 0..=(r.next_u64() % 4) {
            let (v, scale, special) = (hostile(&mut r), r.uniform() * 4.0, r.uniform() < 0.3);
            let fields = config_fields(&mut c);
            let k = (r.next_u64() % fields.len() as u64) as usize;
            let x = fields.into_iter().nth(k).unwrap();
            // a special value, or the value of record scaled (which stays valid often enough
            // for the stages to be built from odd but accepted parameters)
            *x = if special { v } else { *x * scale as f32 };
        }
        c.est_substeps = (r.next_u64() % 25) as u32;
        c.safe_latch_entries = (r.next_u64() % 10) as u32;
        match Params::new(&c) {
            Err(_) => {
                refused += 1;
                assert!(Controller::new(c).is_err() && c.validate().is_err());
            }
            Ok(p) => {
                accepted += 1;
                // every stage from its parameters, then the whole tick on healthy and on
                // hostile inputs
                let _ = (
                    TimeBase::new(p.time()),
                    SensorGate::new(p.gate()),
                    Estimator::new(p.estimator()),
                    Supervisor::new(p.supervisor()),
                    Precheck::new(p.precheck()),
                    OffsetLaw::new(p.offset()),
                    ReelLaw::new(p.reel()),
                    ActuatorMonitor::new(p.tracking()),
                );
                let mut ctl = Controller::new(c).unwrap();
                for k in 0..60u64 {
                    let mut i = healthy_inputs(k * 100_000, k * 100_000);
                    if case % 2 == 1 {
                        i.tension.tension_n = hostile(&mut r);
                        i.winch.rate_m_s = hostile(&mut r);
                        i.last_write.reel_rate_m_s = hostile(&mut r);
                        i.last_write.held_known = r.uniform() < 0.5;
                    }
                    let out = ctl.step(&i);
                    assert!(out.reel_rate_cmd_m_s.is_finite() && out.offset_cmd_u_m.is_finite());
                }
            }
        }
    }
    eprintln!("{accepted} configurations accepted, {refused} refused");
    assert!(accepted > 300 && refused > 300);
}

/// Every `f32` field of the configuration (arrays by element), to corrupt.
fn config_fields(c: &mut Config) -> Vec<&mut f32> {
    let mut v: Vec<&mut f32> = vec![
        &mut c.tick_s,
        &mut c.debris_mass_kg,
        &mut c.tug_mass_kg,
        &mut c.thrust_n,
        &mut c.tether_ea_n,
        &mut c.winch_max_rate_m_s,
        &mut c.winch_max_accel_m_s2,
        &mut c.winch_min_length_m,
        &mut c.winch_max_length_m,
        &mut c.winch_time_constant_s,
        &mut c.winch_stop_margin_m,
        &mut c.offset_travel_m,
        &mut c.offset_max_rate_m_s,
        &mut c.offset_max_accel_m_s2,
        &mut c.offset_time_constant_s,
        &mut c.tension_working_limit_n,
        &mut c.tension_min_n,
        &mut c.pose_attitude_sigma_rad,
        &mut c.pose_period_s,
        &mut c.pose_position_sigma_m,
        &mut c.tension_sigma_n,
        &mut c.direction_sigma_rad,
        &mut c.tug_attitude_sigma_rad,
        &mut c.tug_timeout_s,
        &mut c.pose_timeout_s,
        &mut c.tension_timeout_s,
        &mut c.direction_timeout_s,
        &mut c.winch_timeout_s,
        &mut c.offset_timeout_s,
        &mut c.clock_timeout_s,
        &mut c.startup_grace_s,
        &mut c.est_torque_noise_n_m,
        &mut c.est_inertia_uncertainty,
        &mut c.est_attitude_noise_rad,
        &mut c.est_gate_chi2,
        &mut c.est_max_rate_rad_s,
        &mut c.est_converged_rate_sigma_rad_s,
        &mut c.est_converged_attitude_sigma_rad,
        &mut c.offset_damping_ratio,
        &mut c.offset_align_gain_n_m,
        &mut c.offset_torque_limit_n_m,
        &mut c.offset_regularisation,
        &mut c.reel_damping_ratio,
        &mut c.reel_crossover_rad_s,
        &mut c.reel_observer_time_constant_s,
        &mut c.reel_outer_loop_rad_s,
        &mut c.reel_energy_damping_ratio,
        &mut c.reel_tension_ref_min_n,
        &mut c.reel_tension_ref_max_n,
        &mut c.reel_tension_ref_rate_n_s,
        &mut c.reel_base_tension_time_constant_s,
        &mut c.reel_overload_fraction,
        &mut c.reel_overload_gain_m_s_n,
        &mut c.reel_slack_tension_n,
        &mut c.reel_slack_rate_m_s,
        &mut c.check_max_s,
        &mut c.stable_enter_omega_perp_rad_s,
        &mut c.stable_enter_anchor_angle_rad,
        &mut c.stable_hold_s,
        &mut c.stable_exit_omega_perp_rad_s,
        &mut c.stable_exit_anchor_angle_rad,
        &mut c.stable_exit_hold_s,
        &mut c.slack_timeout_s,
        &mut c.tether_nominal_length_m,
        &mut c.break_tension_n,
        &mut c.break_timeout_s,
        &mut c.overload_timeout_s,
        &mut c.safe_clear_s,
        &mut c.precheck_budget_s,
        &mut c.clock_frozen_timeout_s,
        &mut c.pose_rejected_timeout_s,
        &mut c.winch_tracking_error_m_s,
        &mut c.offset_tracking_error_m,
        &mut c.actuator_tracking_timeout_s,
        &mut c.safe_latch_window_s,
    ];
    for row in c.debris_inertia_b2_kg_m2.iter_mut() {
        v.extend(row.iter_mut());
    }
    for a in [
        &mut c.anchor_a2_b2_m,
        &mut c.offset_axis_u_b2,
        &mut c.offset_axis_v_b2,
        &mut c.tug_exit_a1_b1_m,
    ] {
        v.extend(a.iter_mut());
    }
    v
}
