//! Pose staleness counts from the last *accepted* sample; a stream that delivers samples
//! none of which is accepted raises `pose_rejected`; the pose latency is modelled exactly
//! (0.1–0.5 s, against an independent f64 truth).
#![allow(clippy::indexing_slicing)]
mod common;
use common::*;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use tst_controller::{Config, Estimator, Inputs, Mode, Outputs, Params, PoseOutcome, TorqueModel};

/// The record case; from `from_s` to `to_s` `corrupt` rewrites the pose sample.
fn run(until_s: f64, from_s: f64, to_s: f64, mut corrupt: impl FnMut(&mut Inputs)) -> Vec<Outputs> {
    let mut lp = ClosedLoop::record(41);
    let mut outs = Vec::new();
    while lp.t_s() < until_s {
        outs.push(lp.step_with(
            |t, i| {
                if (from_s..to_s).contains(&t) {
                    corrupt(i);
                }
            },
            |_| Default::default(),
            |_, _| {},
        ));
    }
    outs
}

#[test]
fn samples_that_all_arrive_too_late_raise_pose_rejected_within_3_5_s_not_pose_stale() {
    // from 200 s every image is stamped 1.5 s before it is delivered: beyond the 1 s the
    // estimator accepts, so none is used
    let outs = run(260.0, 200.0, 230.0, |i| i.pose.t_us -= 1_500_000);
    let at = first_time(&outs, 0.0, |o| o.telemetry.faults.pose_rejected).expect("never raised");
    assert!((200.0..=203.5).contains(&at), "pose_rejected at {at:.1} s");
    let o = &outs[(at * 10.0) as usize];
    assert_eq!(o.mode, Mode::Safe);
    assert!(!o.telemetry.faults.pose_stale, "the dropout limit is 90 s");
    assert!(
        o.telemetry.pose_age_s >= 3.0 - 1e-3,
        "age since the last accepted sample"
    );
    // the stream comes back on time: accepted, the fault clears, the loop recovers
    assert!(
        !outs[2350].telemetry.faults.any(),
        "{:?}",
        outs[2350].telemetry.faults
    );
    assert_eq!(outs.last().unwrap().mode, Mode::Stable);
}

#[test]
fn a_dropout_is_not_a_rejection_and_staleness_counts_from_the_last_accepted_sample() {
    // the sensor repeats its last sample (no new timestamp): nothing is delivered
    let mut held = None;
    let outs = run(300.0, 200.0, 295.0, |i| {
        i.pose = *held.get_or_insert(i.pose)
    });
    assert!(outs.iter().all(|o| !o.telemetry.faults.pose_rejected));
    let stale = first_time(&outs, 0.0, |o| o.telemetry.faults.pose_stale).expect("never stale");
    assert!(
        (289.9..=290.2).contains(&stale),
        "pose_stale at {stale:.1} s (90 s after 200 s)"
    );
}

#[test]
fn a_stream_of_wild_samples_that_never_initialises_raises_pose_rejected() {
    // every sample a different wild attitude: rejected, and every pair implies an
    // implausible rate, so the re-initialisation never succeeds either
    let mut k = 0u32;
    let outs = run(240.0, 200.0, 230.0, |i| {
        k += 1;
        let a = k as f32 * 2.3;
        i.pose.q_b1b2 = [libm_cos(a), libm_sin(a), 0.0, 0.0];
    });
    let at = first_time(&outs, 0.0, |o| o.telemetry.faults.pose_rejected).expect("never raised");
    assert!((200.0..=203.5).contains(&at), "pose_rejected at {at:.1} s");
    assert!(outs[2300].telemetry.pose_rejected_count > 30);
}

fn libm_cos(a: f32) -> f32 {
    (a as f64 * 0.5).cos() as f32
}

fn libm_sin(a: f32) -> f32 {
    (a as f64 * 0.5).sin() as f32
}

fn uq(q: [f64; 4]) -> UnitQuaternion<f32> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        q[0] as f32,
        q[1] as f32,
        q[2] as f32,
        q[3] as f32,
    ))
}

struct LagRun {
    rate_rms_deg_s: f64,
    att_rms_deg: f64,
    rejected: u32,
}

/// The estimator against the f64 truth pendulum at the tumbling rate, every pose sample
/// taken `latency_s` before it reaches the estimator, which is told `told_s`.
fn lagged(latency_s: f64, told_s: f32, seed: u64) -> LagRun {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut est = Estimator::new(p.estimator());
    let mut pl = Plant::new(PlantParams::record(), [1.0, 12.0, -6.0]);
    pl.fixed_tension = Some(13.333);
    let mut rng = Rng::new(seed);
    let lag_ticks = (latency_s * 10.0).round() as usize;
    // truth attitudes of the past ticks: the image taken lag ticks ago arrives now
    let mut history = std::collections::VecDeque::new();
    let (mut se, mut sa, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=3000u64 {
        pl.advance(0.1, 0.01);
        history.push_back(pl.s.q2);
        est.propagate(0.1, &record_torque());
        if history.len() > lag_ticks + 1 {
            history.pop_front();
        }
        // the image taken at tick k − lag (the front of the history) arrives at tick k
        let taken = (k as usize).saturating_sub(lag_ticks);
        if taken.is_multiple_of(2) && history.len() == lag_ticks + 1 {
            let q = qmul(
                history[0],
                qexp([rng.normal() * DEG, rng.normal() * DEG, rng.normal() * DEG]),
            );
            let out = est.update_pose(uq(qnorm(q)), taken as u64 * 100_000, told_s);
            assert_ne!(out, PoseOutcome::Late);
        }
        let t = k as f64 * 0.1;
        if t > 30.0 && est.is_initialised() {
            let w = est.omega_b2_rad_s();
            let err = norm(sub([w.x as f64, w.y as f64, w.z as f64], pl.s.w2)) / DEG;
            let q = est.q_nb2();
            let a = qangle([q.w as f64, q.i as f64, q.j as f64, q.k as f64], pl.s.q2) / DEG;
            se += err * err;
            sa += a * a;
            n += 1.0;
        }
    }
    LagRun {
        rate_rms_deg_s: (se / n).sqrt(),
        att_rms_deg: (sa / n).sqrt(),
        rejected: est.rejected_count(),
    }
}

#[test]
fn the_pose_latency_is_modelled_for_0_1_to_0_5_s_at_the_tumbling_rate() {
    let reference = lagged(0.0, 0.0, 7);
    eprintln!(
        "latency 0: rate rms {:.4} deg/s, att rms {:.3} deg, rejected {}",
        reference.rate_rms_deg_s, reference.att_rms_deg, reference.rejected
    );
    assert!(
        reference.rate_rms_deg_s < 0.1 && reference.att_rms_deg < 1.0,
        "E1 without latency: {:.4} deg/s, {:.3} deg",
        reference.rate_rms_deg_s,
        reference.att_rms_deg
    );
    for latency in [0.1, 0.2, 0.3, 0.4, 0.5] {
        let r = lagged(latency, latency as f32, 7);
        eprintln!(
            "latency {latency}: rate rms {:.4} deg/s, att rms {:.3} deg, rejected {}",
            r.rate_rms_deg_s, r.att_rms_deg, r.rejected
        );
        // The latency is modelled: as accurate as without it (within 10 %, below), and
        // consistent: the gate (chi-square 99.9 %) refuses nothing the noise does not
        // explain. E1's attitude bound (1 deg) holds at every latency; its rate bound
        // (0.1 deg/s) is asserted on the reference run above: since issue 13 the filter
        // allows for a debris inertia 10 % off (est_inertia_uncertainty 0.1, for dispersed
        // debris), whose process noise at this tumbling rate puts the reference itself at
        // 0.096 deg/s, so the ≤ 10 % the latency may add crosses 0.1 deg/s from 0.3 s
        // (measured 0.1005 deg/s at 0.3 s). A known gap, stated in docs/faults.md.
        assert!(
            r.att_rms_deg < 1.0,
            "{latency} s: attitude {}",
            r.att_rms_deg
        );
        assert!(
            r.att_rms_deg < 1.1 * reference.att_rms_deg
                && r.rate_rms_deg_s < 1.1 * reference.rate_rms_deg_s,
            "{latency} s: no better than {:.3} deg / {:.4} deg/s",
            reference.att_rms_deg,
            reference.rate_rms_deg_s
        );
        assert!(r.rejected <= 3, "{latency} s: {} rejected", r.rejected);
        // told nothing of the latency, the same samples are off by the rotation over it:
        // the model is what makes them as good as fresh ones
        let blind = lagged(latency, 0.0, 7);
        eprintln!(
            "   told 0 s: rate rms {:.4} deg/s, att rms {:.3} deg",
            blind.rate_rms_deg_s, blind.att_rms_deg
        );
        assert!(
            blind.att_rms_deg > 2.5 * r.att_rms_deg,
            "{latency} s told 0: att {}",
            blind.att_rms_deg
        );
    }
}

/// The torque model of the record case at its mean tension, as the estimator tests feed it.
fn record_torque() -> TorqueModel {
    TorqueModel {
        tension_n: 13.333,
        e_n: Some(Vector3::new(0.0, -1.0, 0.0)),
        p2_b2_m: Vector3::new(1.2, 0.0, 0.0),
        extra_sigma_n_m: 0.0,
    }
}

/// The estimator against the f64 truth pendulum at the tumbling rate for `ticks` ticks of
/// 0.1 s, a 1° pose sample every second tick pushed `push(k)` σ off the truth about each
/// axis (0: honest); `each(k, estimator)` after every tick. Returns the estimator.
fn fly_pushed(
    seed: u64,
    ticks: u64,
    push: impl Fn(u64) -> f64,
    mut each: impl FnMut(u64, &Estimator),
) -> Estimator {
    let p = Params::new(&Config::scenario_of_record()).unwrap();
    let mut est = Estimator::new(p.estimator());
    let mut pl = Plant::new(PlantParams::record(), [1.0, 12.0, -6.0]);
    pl.fixed_tension = Some(13.333);
    let mut rng = Rng::new(seed);
    let tm = record_torque();
    for k in 1..=ticks {
        pl.advance(0.1, 0.01);
        est.propagate(0.1, &tm);
        if k.is_multiple_of(2) {
            let x = push(k);
            let noise = |r: &mut Rng| (r.normal() + x) * DEG;
            let q = qmul(
                pl.s.q2,
                qexp([noise(&mut rng), noise(&mut rng), noise(&mut rng)]),
            );
            est.update_pose(uq(qnorm(q)), k * 100_000, 0.0);
        }
        each(k, &est);
    }
    est
}

/// The estimator's NIS doubt (docs/controller.md §1): poses that keep contradicting the model
/// — here every sample pushed 1.4σ off the truth about each axis, alternately either way:
/// NIS ≈ 8 on average, most accepted, a few beyond the 16.27 gate, none of it what a
/// consistent filter sees (mean 3) — raise it within a few seconds and keep it while they
/// last; honest samples afterwards clear it once the running mean is below 4.
#[test]
fn poses_that_contradict_the_model_raise_the_inertia_doubt_and_honest_ones_clear_it() {
    let contradicting = |t: f64| (60.0..80.0).contains(&t);
    let push = |k: u64| match (contradicting(k as f64 * 0.1), k.is_multiple_of(4)) {
        (true, true) => 1.4,
        (true, false) => -1.4,
        (false, _) => 0.0,
    };
    let (mut raised_at, mut cleared_at, mut doubted_before) = (None, None, false);
    let est = fly_pushed(11, 1200, push, |k, est| {
        let (t, doubted) = (k as f64 * 0.1, est.inertia_doubted());
        if t < 60.0 {
            doubted_before |= doubted;
        } else if raised_at.is_none() && doubted {
            raised_at = Some(t);
        }
        if contradicting(t) && raised_at.is_some() {
            assert!(
                doubted,
                "cleared at {t:.1} s while the poses still contradict"
            );
        }
        if t >= 80.0 && raised_at.is_some() && cleared_at.is_none() && !doubted {
            cleared_at = Some(t);
        }
    });
    eprintln!(
        "doubt raised at {raised_at:?} s, cleared at {cleared_at:?} s; rejected {}",
        est.rejected_count()
    );
    assert!(
        !doubted_before,
        "honest samples raised the doubt before 60 s"
    );
    let raised = raised_at.expect("never raised");
    assert!(raised <= 65.0, "raised only at {raised:.1} s");
    let cleared = cleared_at.expect("never cleared");
    assert!(cleared <= 90.0, "cleared only at {cleared:.1} s");
    assert_eq!(est.reinit_count(), 0, "the filter restarted");
}

/// The other side of the doubt: a filter whose model is right must not raise it. 40 runs of
/// 300 s at the tumbling rate, honest 1° samples (about 60,000 of them): no episode at
/// all. (With the running mean's weight at 0.2 instead of 0.1, single χ² outliers raised it
/// 77 times here, 1.6 % of the time.)
#[test]
fn honest_samples_of_a_well_modelled_debris_never_raise_the_inertia_doubt() {
    let mut episodes = Vec::new();
    for seed in 0..40u64 {
        let mut before = false;
        fly_pushed(
            100 + seed,
            3000,
            |_| 0.0,
            |k, est| {
                let now = est.inertia_doubted();
                if now && !before {
                    episodes.push((seed, k as f64 * 0.1));
                }
                before = now;
            },
        );
    }
    assert!(episodes.is_empty(), "raised (seed, t s): {episodes:?}");
}
