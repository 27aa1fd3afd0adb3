//! Supervisor: mode sequence and Safe on each fault, in closed loop with the truth plant.
#![allow(clippy::indexing_slicing)]
mod common;
use common::*;
use tst_controller::{Config, Controller, FaultFlags, Inputs, Mode, Outputs};

/// Run the record case; `inject(t_s, &mut inputs)` may corrupt the inputs.
fn run(seconds: f64, mut inject: impl FnMut(f64, &mut Inputs)) -> Vec<Outputs> {
    let mut ctl = Controller::new(Config::scenario_of_record()).unwrap();
    let mut pl = Plant::new(PlantParams::record(), [0.3, 4.0, -2.0]);
    let mut sn = Sensors::new(21);
    let mut outs = Vec::new();
    for k in 0..(seconds * 10.0) as u64 {
        let t_us = k * 100_000;
        let mut inp = sn.inputs(&pl, t_us);
        inject(t_us as f64 * 1e-6, &mut inp);
        let out = ctl.step(&inp);
        pl.apply(&out);
        pl.advance(0.1, 0.01);
        outs.push(out);
    }
    outs
}

fn first(outs: &[Outputs], m: Mode) -> Option<f64> {
    outs.iter()
        .position(|o| o.mode == m)
        .map(|i| i as f64 * 0.1)
}

fn safe_with(outs: &[Outputs], after_s: f64, flag: impl Fn(&FaultFlags) -> bool) -> bool {
    outs.iter().enumerate().any(|(i, o)| {
        i as f64 * 0.1 >= after_s && o.mode == Mode::Safe && flag(&o.telemetry.faults)
    })
}

#[test]
fn supervisor_goes_standby_check_detumble_stable_and_reports_the_precheck() {
    let outs = run(150.0, |_, _| {});
    let check = first(&outs, Mode::Check).unwrap();
    let det = first(&outs, Mode::Detumble).unwrap();
    let stable = first(&outs, Mode::Stable).unwrap();
    assert!(check < 2.0, "Standby took {check} s");
    assert!(check < det && det < 20.0 && det < stable && stable < 120.0);
    assert!(first(&outs, Mode::Safe).is_none());
    let pc = outs.last().unwrap().telemetry.precheck;
    assert!(pc.computed && pc.capturable && pc.stabilizable_within_budget);
    // In Standby the commands are held at zero.
    assert_eq!(outs[0].reel_rate_cmd_m_s, 0.0);
    assert_eq!((outs[0].offset_cmd_u_m, outs[0].offset_cmd_v_m), (0.0, 0.0));
}

#[test]
fn tension_overload_sends_the_controller_to_safe() {
    let outs = run(40.0, |t, i| {
        if t > 30.0 {
            i.tension.tension_n = 650.0;
        }
    });
    assert!(safe_with(&outs, 30.0, |f| f.tension_overload));
    // In Safe with an overload the reel pays out.
    assert!(outs.last().unwrap().reel_rate_cmd_m_s > 0.0);
}

#[test]
fn stale_or_failing_tension_reads_send_the_controller_to_safe() {
    let outs = run(40.0, |t, i| {
        if t > 30.0 {
            i.read_errors.tension = Some(tst_hal::ErrorKind::Timeout);
            i.tension.t_us = 30_000_000;
        }
    });
    assert!(safe_with(&outs, 30.0, |f| f.tension_stale));
}

#[test]
fn winch_and_offset_fault_flags_send_the_controller_to_safe() {
    let outs = run(40.0, |t, i| i.winch.faults.stalled = t > 30.0);
    assert!(safe_with(&outs, 30.0, |f| f.winch_fault));
    let outs = run(40.0, |t, i| i.offset.faults.u_stuck = t > 30.0);
    assert!(safe_with(&outs, 30.0, |f| f.offset_fault));
}

#[test]
fn sustained_slack_and_tether_break_send_the_controller_to_safe() {
    // the tether breaks at 30 s: no tension any more (the load cell reads it, the direction
    // sensor loses it), and the tow carries the tug away, so the pose never sees the span
    // short of the deployed length (a tether seen slack is slack, never a break: issue 20)
    let mut ctl = Controller::new(Config::scenario_of_record()).unwrap();
    let mut pl = Plant::new(PlantParams::record(), [0.3, 4.0, -2.0]);
    let mut sn = Sensors::new(21);
    let mut outs = Vec::new();
    for k in 0..800u64 {
        let t_us = k * 100_000;
        let t = t_us as f64 * 1e-6;
        if t > 30.0 {
            pl.fixed_tension = Some(0.0);
        }
        let mut inp = sn.inputs(&pl, t_us);
        if t > 30.0 {
            inp.tension.tension_n = 0.0;
            inp.direction.valid = false;
        }
        let out = ctl.step(&inp);
        pl.apply(&out);
        pl.advance(0.1, 0.01);
        outs.push(out);
    }
    // loss of tension is a fault after slack_timeout_s (5 s), and is classified as a
    // break after break_timeout_s (30 s) of the averaged tension near zero
    let safe_at = first(&outs, Mode::Safe).unwrap();
    assert!(safe_at <= 35.7, "Safe at {safe_at} s");
    assert!(safe_with(&outs, 34.9, |f| f.slack));
    assert!(
        !outs[..349].iter().any(|o| o.telemetry.faults.slack),
        "slack flagged before 5 s"
    );
    assert!(safe_with(&outs, 60.0, |f| f.tether_break));
}

#[test]
fn clock_going_backwards_sends_the_controller_to_safe() {
    let outs = run(40.0, |t, i| {
        if t > 30.0 && t < 30.15 {
            i.t_us -= 5_000_000;
        }
    });
    assert!(safe_with(&outs, 30.0, |f| f.clock_backwards));
}

#[test]
fn invalid_tug_attitude_beyond_its_timeout_sends_the_controller_to_safe() {
    let outs = run(40.0, |t, i| i.tug.valid = t < 30.0);
    assert!(safe_with(&outs, 31.0, |f| f.tug_stale));
    assert!(!safe_with(&outs, 0.0, |_| true) || first(&outs, Mode::Safe).unwrap() >= 30.9);
}

#[test]
fn a_60_s_pose_dropout_is_ridden_through_but_90_s_is_a_fault() {
    let freeze = |from: f64, to: f64| {
        let mut held = None;
        move |t: f64, i: &mut Inputs| {
            if t >= from && t < to {
                let h = *held.get_or_insert(i.pose);
                i.pose = h;
            }
        }
    };
    let outs = run(160.0, freeze(60.0, 120.0));
    assert!(first(&outs, Mode::Safe).is_none());
    assert!(outs.iter().any(|o| o.telemetry.pose_age_s > 55.0));
    let outs = run(160.0, freeze(60.0, 155.0));
    assert!(safe_with(&outs, 150.0, |f| f.pose_stale));
}

#[test]
fn safe_holds_the_offset_stops_the_reel_and_recovers_to_standby() {
    let outs = run(70.0, |t, i| {
        i.winch.faults.driver_fault = (20.0..30.0).contains(&t)
    });
    let safe_at = first(&outs, Mode::Safe).unwrap();
    let k = (safe_at * 10.0) as usize;
    // Safe holds the anchor where it was (a moving anchor changes the span the stopped reel
    // would not follow) and brings the reel to rest within its acceleration limit.
    let held = outs[k].offset_cmd_u_m;
    for w in outs[k..300].windows(2) {
        assert_eq!(w[1].offset_cmd_u_m, held);
        assert!((w[1].reel_rate_cmd_m_s - w[0].reel_rate_cmd_m_s).abs() <= 0.05 + 1e-6);
    }
    assert_eq!(outs[299].reel_rate_cmd_m_s, 0.0);
    // Fault gone at 30 s; 5 s clear → Standby, then Check again.
    assert!(outs[340..]
        .iter()
        .any(|o| o.mode == Mode::Standby || o.mode == Mode::Check));
    assert!(outs[360..]
        .iter()
        .any(|o| matches!(o.mode, Mode::Check | Mode::Detumble | Mode::Stable)));
}
