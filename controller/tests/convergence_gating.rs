//! The laws act only on a converged estimate: Check waits for convergence (and says so
//! when it waits long), the offset law and the tension modulation idle in Detumble and
//! Stable while the estimate is unconverged, and a re-initialisation or a lost estimate
//! sends the supervisor back to Check.
#![allow(clippy::indexing_slicing)]
mod common;
use common::*;
use tst_controller::law_modes;
use tst_controller::{
    Config, EstimateStatus, Health, Mode, OffsetLawMode, Outputs, Params, Supervisor,
};

#[test]
fn the_laws_are_told_check_while_unconverged_and_standby_holds_the_offset() {
    use OffsetLawMode::{Damp, Hold, Recentre};
    assert_eq!(law_modes(Mode::Detumble, false), (Recentre, Mode::Check));
    assert_eq!(law_modes(Mode::Stable, false), (Recentre, Mode::Check));
    assert_eq!(law_modes(Mode::Detumble, true), (Damp, Mode::Detumble));
    assert_eq!(law_modes(Mode::Stable, true), (Damp, Mode::Stable));
    // Standby holds the offset where it is, as Safe does
    assert_eq!(law_modes(Mode::Standby, true), (Hold, Mode::Standby));
    assert_eq!(law_modes(Mode::Check, false), (Recentre, Mode::Check));
    assert_eq!(law_modes(Mode::Check, true), (Recentre, Mode::Check));
    assert_eq!(law_modes(Mode::Safe, true), (Hold, Mode::Safe));
}

#[test]
fn check_waits_for_a_converged_estimate_and_reports_when_it_has_waited_check_max_s() {
    let mut c = Config::scenario_of_record();
    c.est_converged_attitude_sigma_rad = 1.0e-6; // never reached
    let mut lp = ClosedLoop::new(c, [0.3, 4.0, -2.0], 51);
    let outs = lp.run_to(40.0);
    assert!(outs
        .iter()
        .all(|o| o.mode != Mode::Detumble && o.mode != Mode::Stable));
    let entered = first_time(&outs, 0.0, |o| o.mode == Mode::Check).unwrap();
    let overdue = first_time(&outs, 0.0, |o| o.telemetry.check_overdue).unwrap();
    assert!(
        (overdue - entered - c.check_max_s as f64).abs() < 0.15,
        "Check from {entered:.1} s, overdue at {overdue:.1} s"
    );
    for o in &outs[(entered * 10.0) as usize..] {
        assert_eq!(o.mode, Mode::Check);
        assert_eq!(o.telemetry.tension_modulation_n, 0.0);
        assert_eq!(o.telemetry.torque_des_b2_n_m, [0.0; 3]);
        assert!(o.offset_cmd_u_m.abs() < 1e-6 && o.offset_cmd_v_m.abs() < 1e-6);
    }
}

fn idle_laws(o: &Outputs) -> bool {
    o.telemetry.tension_modulation_n == 0.0 && o.telemetry.torque_des_b2_n_m == [0.0; 3]
}

#[test]
fn in_detumble_the_laws_idle_while_the_estimate_is_unconverged_and_resume_after() {
    // a 60 s pose dropout from 20 s, in Detumble: the attitude uncertainty grows past
    // 1.5 × its threshold and the estimate counts as unconverged
    let mut lp = ClosedLoop::record(52);
    let mut held = None;
    let mut outs = Vec::new();
    while lp.t_s() < 200.0 {
        outs.push(lp.step_with(
            |t, i| {
                if (20.0..80.0).contains(&t) {
                    i.pose = *held.get_or_insert(i.pose);
                }
            },
            |_| Default::default(),
            |_, _| {},
        ));
    }
    let active = |o: &Outputs| matches!(o.mode, Mode::Detumble | Mode::Stable);
    let unconverged: Vec<usize> = (0..outs.len())
        .filter(|&k| active(&outs[k]) && !outs[k].telemetry.estimator_converged)
        .collect();
    assert!(
        unconverged.len() > 50,
        "the dropout never unconverged the estimate"
    );
    for &k in &unconverged {
        assert!(
            idle_laws(&outs[k]),
            "t = {:.1}: a law acted",
            k as f64 * 0.1
        );
    }
    // before the dropout and after the recovery the laws act
    assert!(outs[150..200].iter().any(|o| !idle_laws(o)));
    assert!(outs.iter().all(|o| o.mode != Mode::Safe));
    // the anchor goes back to the centre while the laws idle
    let (first, last) = (unconverged[0], *unconverged.last().unwrap());
    let off = |o: &Outputs| o.offset_cmd_u_m.abs().max(o.offset_cmd_v_m.abs());
    assert!(off(&outs[last]) < 0.01 || off(&outs[last]) < off(&outs[first]));
}

#[test]
fn a_reinitialisation_in_detumble_sends_the_supervisor_back_to_check() {
    // from 20 s the pose reads 30° off (a true jump: the filter refuses it, then starts
    // over from two fresh samples)
    let mut lp = ClosedLoop::record(53);
    let mut outs = Vec::new();
    while lp.t_s() < 120.0 {
        outs.push(lp.step_with(
            |t, i| {
                if t >= 20.0 {
                    let q = [
                        i.pose.q_b1b2[0] as f64,
                        i.pose.q_b1b2[1] as f64,
                        i.pose.q_b1b2[2] as f64,
                        i.pose.q_b1b2[3] as f64,
                    ];
                    i.pose.q_b1b2 = f32q(qmul(q, qexp([0.0, 0.0, 30.0 * DEG])));
                }
            },
            |_| Default::default(),
            |_, _| {},
        ));
    }
    assert_eq!(outs[199].mode, Mode::Detumble);
    let reinit = first_time(&outs, 0.0, |o| o.telemetry.estimator_reinit_count > 0).unwrap();
    assert!(
        reinit > 20.0 && reinit < 23.0,
        "re-initialised at {reinit:.1} s"
    );
    let k = (reinit * 10.0).round() as usize;
    assert_eq!(
        outs[k].mode,
        Mode::Check,
        "back to Check on the re-initialisation"
    );
    assert!(outs.iter().all(|o| o.mode != Mode::Safe));
    let again = first_time(&outs[k..], reinit, |o| o.mode == Mode::Detumble).unwrap();
    assert!(
        again - reinit < 10.0,
        "Detumble again at {again:.1} s, once converged"
    );
}

/// Health with every device fresh and nothing wrong.
fn healthy() -> Health {
    Health {
        tug_age_s: Some(0.0),
        pose_age_s: Some(0.0),
        tension_age_s: Some(0.0),
        direction_age_s: Some(0.0),
        winch_age_s: Some(0.0),
        offset_age_s: Some(0.0),
        tension_n: Some(13.0),
        ..Health::default()
    }
}

fn estimate(converged: bool) -> EstimateStatus {
    EstimateStatus {
        initialised: true,
        converged,
        pose_accept_age_s: Some(0.0),
        pose_used: true,
        omega_perp_rad_s: 0.0,
        anchor_angle_rad: 0.0,
        ..EstimateStatus::default()
    }
}

#[test]
fn detumble_and_stable_leave_for_check_when_the_estimate_is_lost_or_starts_over() {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut s = Supervisor::new(p.supervisor());
    assert_eq!(s.update(&healthy(), &estimate(false)), Mode::Check);
    assert_eq!(s.update(&healthy(), &estimate(true)), Mode::Detumble);
    // a lost estimate: Check, then (still lost) Standby
    let lost = EstimateStatus {
        initialised: false,
        converged: false,
        ..estimate(false)
    };
    assert_eq!(s.update(&healthy(), &lost), Mode::Check);
    assert_eq!(s.update(&healthy(), &lost), Mode::Standby);
    // up again, to Stable, then a re-initialisation
    assert_eq!(s.update(&healthy(), &estimate(false)), Mode::Check);
    assert_eq!(s.update(&healthy(), &estimate(true)), Mode::Detumble);
    for _ in 0..60 {
        s.update(&healthy(), &estimate(true));
    }
    assert_eq!(s.mode(), Mode::Stable);
    let restarted = EstimateStatus {
        restarted: true,
        converged: false,
        ..estimate(false)
    };
    assert_eq!(s.update(&healthy(), &restarted), Mode::Check);
    assert!(
        !s.faults().any(),
        "not a fault: the controller starts over in Check"
    );
}

/// Issue 19: a pre-check that says the tether cannot be held taut through the detumble
/// sends Detumble to Taut; Taut asks for the pre-check again every `TAUT_RECHECK_S` and goes
/// back to Detumble once the verdict no longer refuses; a lost estimate still means Check.
#[test]
fn a_refused_detumble_keeps_the_tether_taut_and_asks_the_pre_check_again() {
    use tst_controller::supervisor::TAUT_RECHECK_S;
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut s = Supervisor::new(p.supervisor());
    // swinging: Stable is not reached while the refusal is tested
    let swinging = EstimateStatus {
        omega_perp_rad_s: 0.2,
        anchor_angle_rad: 1.0,
        ..estimate(true)
    };
    assert_eq!(s.update(&healthy(), &estimate(false)), Mode::Check);
    assert_eq!(s.update(&healthy(), &swinging), Mode::Detumble);
    assert!(s.precheck_due());
    s.set_tether_refused(true);
    assert_eq!(s.update(&healthy(), &swinging), Mode::Taut);
    let ticks = (TAUT_RECHECK_S / 0.1).round() as usize;
    let mut asked = 0;
    for _ in 0..(2 * ticks) {
        assert_eq!(s.update(&healthy(), &swinging), Mode::Taut);
        asked += usize::from(s.precheck_due());
    }
    assert_eq!(
        asked, 2,
        "the pre-check asked once every {TAUT_RECHECK_S} s"
    );
    s.set_tether_refused(false);
    assert_eq!(s.update(&healthy(), &swinging), Mode::Detumble);
    s.set_tether_refused(true);
    assert_eq!(s.update(&healthy(), &swinging), Mode::Taut);
    let lost = EstimateStatus {
        initialised: false,
        ..estimate(false)
    };
    assert_eq!(s.update(&healthy(), &lost), Mode::Check);
    // Taut's laws: the offset re-centred, the reel's Check work
    let (offset, reel) = tst_controller::law_modes(Mode::Taut, true);
    assert_eq!(reel, Mode::Check);
    assert_eq!(offset, tst_controller::OffsetLawMode::Recentre);
}

/// A tether that reads no tension is slack, not broken, while the pose sees the span
/// short of the deployed length, however long that lasts; without that sight, 30 s of no
/// tension is a break (`break_timeout_s`).
#[test]
fn no_tension_is_a_break_only_when_the_pose_does_not_see_the_tether_slack() {
    let c = Config::scenario_of_record();
    let p = Params::new(&c).unwrap();
    let dt_s = c.tick_s;
    let run = |slack_seen_by_pose: bool| {
        let mut s = Supervisor::new(p.supervisor());
        let h = Health {
            tension_n: Some(0.0),
            slack_seen_by_pose,
            ..healthy()
        };
        let mut first_break_s = None;
        let mut slack = false;
        for i in 0..(300.0 / dt_s) as usize {
            s.update(&h, &estimate(true));
            slack |= s.faults().slack;
            if s.faults().tether_break && first_break_s.is_none() {
                first_break_s = Some(i as f32 * dt_s);
            }
        }
        (slack, first_break_s)
    };
    let (slack, broken) = run(true);
    assert!(slack, "a slack tether is reported slack");
    assert_eq!(
        broken, None,
        "300 s of a slack tether seen by the pose is no break"
    );
    let (_, broken) = run(false);
    let t = broken.expect("no tension and no slack seen: a break");
    assert!((29.0..=31.0).contains(&t), "break raised at {t} s");
}
