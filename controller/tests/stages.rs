//! The stages of the tick, each driven alone through the plain data it reads: time base,
//! measures, health and measures for the supervisor, pre-check stage, offset law stage,
//! reel law stage, telemetry record.
use nalgebra::{UnitQuaternion, Vector3};
use tst_controller::gate::{OffsetState, Sensed, TugState, WinchState};
use tst_controller::telemetry::{record, SupervisorReport, TickData};
use tst_controller::{
    Config, Estimate, EstimateStatus, EstimatedMeasures, Estimator, Health, Mode, OffsetCommand,
    OffsetLaw, OffsetLawMode, Params, Precheck, ReelCommand, ReelInputs, ReelLaw, Tick, TimeBase,
    Tracking,
};
use tst_hal::ErrorKind;

const D: f32 = core::f32::consts::PI / 180.0;

fn params() -> Params {
    Params::new(&Config::scenario_of_record()).unwrap()
}

/// An initialised estimate at identity attitude with the rate `w` (rad/s, `B2`).
fn estimate(w: Vector3<f32>) -> Estimate {
    Estimate {
        q_nb2: UnitQuaternion::identity(),
        omega_b2_rad_s: w,
        initialised: true,
        converged: true,
        ..Estimator::new(params().estimator()).estimate()
    }
}

fn measured(w: Vector3<f32>, e: Option<Vector3<f32>>) -> EstimatedMeasures {
    EstimatedMeasures {
        omega_rel_b2_rad_s: w,
        e_b2: e,
        ..EstimatedMeasures::default()
    }
}

// ---- time base ------------------------------------------------------------------------

#[test]
fn the_time_base_measures_dt_never_propagates_a_gap_and_flags_a_backward_clock() {
    let mut t = TimeBase::new(params().time());
    let first = t.update(3_000_000, None);
    assert_eq!((first.dt_s, first.t_s, first.now_us), (0.0, 0.0, 3_000_000));
    assert!((t.update(3_100_000, None).dt_s - 0.1).abs() < 1e-7);
    let gap = t.update(8_000_000, None);
    assert!(
        gap.clock_jump && (gap.dt_s - 0.1).abs() < 1e-7,
        "a 4.9 s gap"
    );
    // a failed clock read: one tick on the internal clock
    let e = t.update(0, Some(ErrorKind::Timeout));
    assert_eq!(e.now_us, 8_100_000);
    assert!((e.dt_s - 0.1).abs() < 1e-7 && !e.clock_backwards);
    let b = t.update(1_000_000, None);
    assert!(b.clock_backwards && b.now_us == 1_000_000);
    assert!(
        (b.t_s - 0.0).abs() < 1e-9,
        "t counts from the first tick, saturating"
    );
    t.reset();
    assert_eq!(t.update(5, None).dt_s, 0.0);
}

// ---- measures -------------------------------------------------------------------------

#[test]
fn the_measures_split_the_relative_rate_along_and_across_the_tether() {
    let mut sensed = Sensed {
        e_n: Some(Vector3::x()),
        p2_b2_m: Vector3::new(1.2, 0.0, 0.0),
        ..Sensed::default()
    };
    let w = Vector3::new(0.3, 0.4, 0.0);
    let m = EstimatedMeasures::of(&estimate(w), &sensed);
    assert_eq!(m.e_b2, Some(Vector3::x()));
    assert!((m.omega_par_rad_s - 0.3).abs() < 1e-7);
    assert!((m.omega_perp_rad_s - 0.4).abs() < 1e-7);
    assert_eq!(m.anchor_angle_rad, 0.0);
    // the orbital-frame rate from the tug's ADCS is taken out
    sensed.tug = Some(TugState {
        t_us: 0,
        q_nb1: UnitQuaternion::identity(),
        omega_b1_rad_s: Vector3::zeros(),
        omega_on_n_rad_s: Vector3::new(0.0, 0.0, 0.001),
    });
    let m = EstimatedMeasures::of(&estimate(w), &sensed);
    assert!((m.omega_rel_b2_rad_s - Vector3::new(0.3, 0.4, -0.001)).norm() < 1e-7);
    // no estimate yet: nothing to measure
    let none = Estimate {
        initialised: false,
        ..estimate(w)
    };
    let m = EstimatedMeasures::of(&none, &sensed);
    assert_eq!(m, EstimatedMeasures::default());
}

#[test]
fn the_supervisor_sees_a_device_fault_only_with_a_fresh_reading_and_needs_a_direction() {
    let sensed = Sensed {
        winch: Some(WinchState {
            fault: true,
            ..WinchState::default()
        }),
        offset: OffsetState {
            fault: false,
            ..OffsetState::default()
        },
        ..Sensed::default()
    };
    let h = Health::of(&Tick::default(), &sensed, &Tracking::default(), false);
    assert!(h.winch_fault && !h.offset_fault);
    assert!(
        !Health::of(
            &Tick::default(),
            &Sensed::default(),
            &Tracking::default(),
            false
        )
        .winch_fault
    );
    let m = EstimateStatus::of(&estimate(Vector3::zeros()), &EstimatedMeasures::default());
    assert!(!m.initialised && !m.converged, "no tether direction");
}

// ---- pre-check stage --------------------------------------------------------------------

#[test]
fn a_pre_check_due_on_a_pose_tick_runs_on_the_next_tick_with_the_same_verdict() {
    let p = params();
    let w = Vector3::new(0.3 * D, 4.0 * D, -2.0 * D);
    let m = measured(w, Some(Vector3::x()));
    let mut now = Precheck::new(p.precheck());
    let at_once = now.update(true, false, Mode::Detumble, &m, Some(13.3), None);
    let mut later = Precheck::new(p.precheck());
    // due on a tick that had a pose update: no report yet
    assert!(
        !later
            .update(true, true, Mode::Detumble, &m, Some(13.3), None)
            .computed
    );
    // the next tick (a pose update again or not) runs it, on that tick's measures
    let deferred = later.update(false, true, Mode::Detumble, &m, Some(13.3), None);
    assert!(deferred.computed);
    assert_eq!(deferred.capturable, at_once.capturable);
    assert_eq!(deferred.time_to_stabilize_s, at_once.time_to_stabilize_s);
    // and only once
    let next = later.update(false, false, Mode::Detumble, &m, Some(13.3), None);
    assert_eq!(next.time_to_stabilize_s, deferred.time_to_stabilize_s);
}

#[test]
fn the_pre_check_stage_runs_when_due_and_then_refines_the_residual_spin() {
    let p = params();
    let mut pre = Precheck::new(p.precheck());
    let w = Vector3::new(0.3 * D, 4.0 * D, -2.0 * D);
    let m = measured(w, Some(Vector3::x()));
    assert!(
        !pre.update(false, false, Mode::Check, &m, Some(13.3), None)
            .computed
    );
    let r = pre.update(true, false, Mode::Detumble, &m, Some(13.3), None);
    assert!(r.computed && r.capturable);
    // the live estimate now says 1 deg/s about the tether: the report follows it slowly
    let live = measured(Vector3::new(1.0 * D, 0.0, 0.0), Some(Vector3::x()));
    let before = r.residual_axial_spin_rad_s;
    let after = pre.update(false, false, Mode::Detumble, &live, Some(13.3), None);
    let target = 900.0 * 1.0 * D / 900.0; // J·ω along e over the end-state axial moment
    let expected = before + (target - before) * (0.1 / 20.0);
    assert!((after.residual_axial_spin_rad_s - expected).abs() < 1e-7);
    assert_eq!(after.time_to_stabilize_s, r.time_to_stabilize_s);
    pre.reset();
    assert!(!pre.report().computed);
}

#[test]
fn the_pre_check_stage_tracks_the_bodies_approach_from_the_pose_sensor_and_charges_it() {
    // pose samples at 5 Hz of a separation shrinking at 0.2 m/s, with ±5 cm of alternating
    // error: the tracker's rate is what the due pre-check charges the winch with
    let p = params();
    let mut pre = Precheck::new(p.precheck());
    let w = Vector3::new(0.3 * D, 16.0 * D, 0.0);
    let m = measured(w, Some(Vector3::x()));
    for k in 0..100_u64 {
        let t_us = k * 200_000;
        let noise = if k % 2 == 0 { 0.05 } else { -0.05 };
        let s = 52.2 - 0.2 * k as f32 * 0.2 + noise;
        pre.update(false, false, Mode::Check, &m, Some(13.3), Some((t_us, s)));
    }
    let r = pre.update(true, false, Mode::Detumble, &m, Some(13.3), None);
    assert!((r.approach_m_s - 0.2).abs() < 0.02, "{}", r.approach_m_s);
    // 16 deg/s alone is followed (anchor + correction < 0.5 m/s); with the approach it is not
    let still =
        Precheck::new(p.precheck()).update(true, false, Mode::Detumble, &m, Some(13.3), None);
    assert!(still.anchor_speed_m_s + still.tension_correction_m_s < 0.5);
    assert!(still.limit != tst_controller::PrecheckLimit::WinchRate);
    if r.anchor_speed_m_s + r.approach_m_s + r.tension_correction_m_s > 0.5 {
        assert_eq!(r.limit, tst_controller::PrecheckLimit::WinchRate);
        assert!(pre.refuses_detumble());
    }
    // separating bodies are no approach; a gap in the samples starts the tracker over
    let mut sep = Precheck::new(p.precheck());
    for k in 0..20_u64 {
        sep.update(
            false,
            false,
            Mode::Check,
            &m,
            Some(13.3),
            Some((k * 200_000, 50.0 + 0.04 * k as f32)),
        );
    }
    assert_eq!(
        sep.update(true, false, Mode::Detumble, &m, Some(13.3), None)
            .approach_m_s,
        0.0
    );
}

// ---- offset law stage -------------------------------------------------------------------

fn stage_at(u: f32, v: f32) -> OffsetState {
    OffsetState {
        fresh: true,
        u_m: u,
        v_m: v,
        ..OffsetState::default()
    }
}

#[test]
fn the_offset_stage_damps_in_detumble_and_keeps_its_own_limiter_state() {
    let p = params();
    let mut law = OffsetLaw::new(p.offset());
    let m = measured(Vector3::new(0.0, 0.05, 0.0), Some(Vector3::x()));
    let mut last = (0.0, 0.0);
    let mut prev_step = 0.0f32;
    for _ in 0..50 {
        let c = law.update(
            OffsetLawMode::Damp,
            false,
            &m,
            Some(13.3),
            &stage_at(last.0, last.1),
        );
        let step = c.v_m - last.1;
        // rate (0.01 m per tick) and acceleration (0.0005 m per tick²) limits
        assert!(step.abs() <= 0.01 + 1e-7);
        assert!((step - prev_step).abs() <= 0.0005 + 1e-7);
        assert!(c.torque_des_b2_n_m.y < 0.0, "damps ω_y");
        assert_eq!(law.command_m(), (c.u_m, c.v_m));
        prev_step = step;
        last = (c.u_m, c.v_m);
    }
    // τ = T (v m_v) × e = T v (z × x) = T v y: a negative v damps ω_y
    assert!(last.1 < -0.1 && last.0.abs() < 1e-6, "{last:?}");
    law.reset();
    assert_eq!(law.command_m(), (0.0, 0.0));
}

#[test]
fn in_safe_the_offset_holds_and_a_stuck_axis_is_never_driven() {
    let p = params();
    let mut law = OffsetLaw::new(p.offset());
    let m = measured(Vector3::new(0.0, 0.05, 0.02), Some(Vector3::x()));
    for _ in 0..30 {
        law.update(
            OffsetLawMode::Damp,
            false,
            &m,
            Some(13.3),
            &stage_at(0.0, 0.0),
        );
    }
    let held = law.command_m();
    let c = law.update(
        OffsetLawMode::Hold,
        false,
        &m,
        Some(13.3),
        &stage_at(held.0, held.1),
    );
    assert_eq!((c.u_m, c.v_m), held);
    assert_eq!(c.torque_des_b2_n_m, Vector3::zeros());
    // u stuck at 0.3 m (fresh readback): its command goes to where it stands, v is free
    let mut stuck = stage_at(0.3, held.1);
    stuck.stuck = [true, false];
    let mut law = OffsetLaw::new(p.offset());
    let mut u = 0.0;
    for _ in 0..200 {
        u = law
            .update(OffsetLawMode::Recentre, false, &m, Some(13.3), &stuck)
            .u_m;
    }
    assert!((u - 0.3).abs() < 1e-6, "{u}");
}

#[test]
fn the_offset_stage_reports_the_stage_velocity_the_reel_feeds_forward() {
    let p = params();
    let law = OffsetLaw::new(p.offset());
    // servo 0.5 s, rate limit 0.1 m/s: 0.02 m behind → 0.04 m/s; 0.5 m behind → 0.1 m/s
    let v = law.stage_velocity_b2_m_s((0.02, 0.5), (0.0, 0.0));
    assert!((v - Vector3::new(0.0, 0.04, 0.1)).norm() < 1e-6, "{v}");
    let mut c = Config::scenario_of_record();
    c.offset_enabled = false;
    let off = OffsetLaw::new(Params::new(&c).unwrap().offset());
    assert_eq!(
        off.stage_velocity_b2_m_s((0.02, 0.5), (0.0, 0.0)),
        Vector3::zeros()
    );
}

// ---- reel law stage ---------------------------------------------------------------------

fn reel_inputs<'a>(mode: Mode, m: &'a EstimatedMeasures, tension: Option<f32>) -> ReelInputs<'a> {
    ReelInputs {
        mode,
        converged: true,
        measured: m,
        p2_b2_m: Vector3::new(1.2, 0.0, 0.0),
        tension_n: tension,
        winch: Some(WinchState {
            length_m: 50.0,
            ..WinchState::default()
        }),
        stage_velocity_b2_m_s: Vector3::zeros(),
        take_up_slack_m: 0.0,
        pose: None,
    }
}

/// Without the tow (a thrust outage) a slackening tether can only be held by pulling the
/// bodies together. The tow monitor predicts the separation from what the tension explains
/// (`(T̄ − T)/m*`); bodies that close beyond that by more than the guard stop the loop's
/// reel-in, and it reels in again once the closing is explained.
#[test]
fn the_reel_stops_reeling_in_while_the_bodies_close_faster_than_the_tension_explains() {
    let c = Config::scenario_of_record();
    let p = params();
    let guard = p.reel().closing_guard_m_s();
    assert!((guard - 0.1).abs() < 1e-6, "{guard}");
    let m = measured(Vector3::zeros(), None);
    let tick_us = (c.tick_s * 1.0e6) as u64;
    let pose_every = 2; // 5 Hz pose at 10 Hz ticks
    for mode in [Mode::Check, Mode::Detumble, Mode::Stable, Mode::Taut] {
        let mut law = ReelLaw::new(p.reel());
        let (mut t_us, mut sep_m, mut rate_m_s) = (0u64, 50.0f32, 0.0f32);
        // `accel`: the bodies' relative acceleration the tension does not explain
        let mut run = |ticks: usize, accel_m_s2: f32, tension_n: f32, stop: bool| {
            if stop {
                rate_m_s = 0.0;
            }
            let mut out = (0.0, false);
            for k in 0..ticks {
                t_us += tick_us;
                rate_m_s += accel_m_s2 * c.tick_s;
                sep_m += rate_m_s * c.tick_s;
                let pose = (k % pose_every == 0).then_some((t_us, sep_m));
                let cmd = law
                    .update(&ReelInputs {
                        pose,
                        ..reel_inputs(mode, &m, Some(tension_n))
                    })
                    .rate_m_s;
                out = (cmd, law.closing_guard_active());
            }
            out
        };
        // towing: the tension (below its reference, so the loop reels in) explains the
        // motion, no guard
        let (cmd, on) = run(300, 0.0, 10.0, false);
        assert!(
            cmd < -0.01 && !on,
            "{mode:?}: towing, the loop reels in ({cmd} m/s)"
        );
        // the thrust gone: the tension's own pull, T/m* (10 N over the reduced mass), is not
        // explained by the tow: within a few seconds the guard holds the reel-in back
        let m_star = p.reel().reduced_mass_kg();
        let (cmd, on) = run(100, -10.0 / m_star, 10.0, false);
        assert!(on, "{mode:?}: 10 s into the outage, the guard is on");
        assert!(cmd.abs() < 1e-6, "{mode:?}: held at {cmd} m/s");
        // the thrust back, the bodies no longer close: released within the forget time
        let (cmd, on) = run(300, 0.0, 10.0, true);
        assert!(!on && cmd < -1.0e-3, "{mode:?}: released ({cmd} m/s)");
    }
}

/// The approach cap: in Detumble, bodies approaching faster than `APPROACH_ROOM_SHARE` of
/// the winch's room (its 0.5 m/s less the anchor's `|ω × p2|`) get no tension above the
/// tow, however much the modulation asks; slower bodies, a slower anchor, or Check (no
/// modulation) leave the reference alone.
#[test]
fn the_reference_stays_at_the_tow_while_the_bodies_approach_faster_than_the_winch_has_room() {
    let c = Config::scenario_of_record();
    let p = params();
    let tick_us = (c.tick_s * 1.0e6) as u64;
    let t_n = p.reel().nominal_tension_n();
    // the tether leaves the anchor at 37° from the lever, so the modulation asks for more
    // tension for a spin about y: ΔT = −k_E ω·(p2 × e) = k_E · 1.2 · 0.6 · ω_y > 0
    let e = Vector3::new(0.8, 0.0, 0.6);
    let run = |mode: Mode, omega_y_rad_s: f32, approach_m_s: f32| {
        let m = measured(Vector3::new(0.0, omega_y_rad_s, 0.0), Some(e));
        let mut law = ReelLaw::new(p.reel());
        let (mut t_us, mut sep_m) = (0u64, 50.0f32);
        let mut last = (0.0, false);
        for k in 0..200 {
            t_us += tick_us;
            sep_m -= approach_m_s * c.tick_s;
            let pose = (k % 2 == 0).then_some((t_us, sep_m));
            let cmd = law.update(&ReelInputs {
                pose,
                ..reel_inputs(mode, &m, Some(t_n))
            });
            last = (cmd.terms.tension_ref_n, law.approach_cap_active());
        }
        last
    };
    // |ω × p2| = 0.4 m/s: 0.1 m/s of room, capped above 0.075 m/s of approach
    let fast = 0.4 / 1.2;
    let (t_ref, on) = run(Mode::Detumble, fast, 0.2);
    assert!(on, "approaching at 0.2 m/s with 0.1 m/s of room");
    assert!(
        t_ref <= t_n + 0.05,
        "reference {t_ref} N above the tow {t_n} N"
    );
    // the same spin, the bodies holding their distance: the modulation raises it
    let (t_ref, on) = run(Mode::Detumble, fast, 0.0);
    assert!(!on && t_ref > t_n + 5.0, "reference {t_ref} N, tow {t_n} N");
    // the same approach with a slow anchor (0.06 m/s, 0.44 m/s of room): not capped
    let (t_ref, on) = run(Mode::Detumble, 0.05, 0.2);
    assert!(!on && t_ref > t_n, "reference {t_ref} N, tow {t_n} N");
    // Check has no modulation and no cap
    let (_, on) = run(Mode::Check, fast, 0.2);
    assert!(!on, "no cap in Check");
}

#[test]
fn safe_takes_up_the_slack_the_pose_confirms_and_otherwise_parks() {
    let c = Config::scenario_of_record();
    let p = params();
    let m = measured(Vector3::zeros(), Some(Vector3::x()));
    let mut law = ReelLaw::new(p.reel());
    let mut take_up = |slack_m: f32, tension_n: f32| {
        let mut cmd = 0.0;
        for _ in 0..100 {
            cmd = law
                .update(&ReelInputs {
                    take_up_slack_m: slack_m,
                    ..reel_inputs(Mode::Safe, &m, Some(tension_n))
                })
                .rate_m_s;
        }
        cmd
    };
    // two metres of slack: in at the winch's limit; 0.1 m: in at 0.05 m/s
    assert_eq!(take_up(2.0, 0.3), -c.winch_max_rate_m_s);
    assert!((take_up(0.1, 0.3) + 0.05).abs() < 1e-6);
    // an overload outranks the geometry: pay out
    assert!(take_up(0.1, 400.0) > 0.0);
    // no slack confirmed (a load cell reading low on a taut tether): parked
    assert_eq!(take_up(0.0, 0.3), 0.0);
}

#[test]
fn only_a_slack_or_broken_tether_alone_lets_safe_take_up_the_slack() {
    use tst_controller::FaultFlags;
    let slack = FaultFlags {
        slack: true,
        ..FaultFlags::default()
    };
    assert!(slack.tether_only());
    assert!(FaultFlags {
        tether_break: true,
        safe_latched: true,
        ..slack
    }
    .tether_only());
    assert!(!FaultFlags::default().tether_only());
    assert!(!FaultFlags {
        tension_stuck: true,
        ..slack
    }
    .tether_only());
    assert!(!FaultFlags {
        winch_fault: true,
        ..slack
    }
    .tether_only());
}

#[test]
fn the_reel_stage_holds_zero_in_standby_and_sheds_an_overload_in_safe() {
    let p = params();
    let mut law = ReelLaw::new(p.reel());
    let m = measured(Vector3::zeros(), Some(Vector3::x()));
    let c = law.update(&reel_inputs(Mode::Standby, &m, Some(13.3)));
    assert_eq!(c, ReelCommand::default());
    let mut rate = 0.0;
    for _ in 0..20 {
        let c = law.update(&reel_inputs(Mode::Safe, &m, Some(450.0)));
        assert_eq!(c.terms, Default::default());
        assert!(c.rate_m_s >= rate, "pays out, acceleration-limited");
        rate = c.rate_m_s;
    }
    assert!(rate > 0.0);
}

#[test]
fn the_reel_stage_fades_the_rotation_feed_forward_in_over_ten_seconds() {
    let p = params();
    let mut law = ReelLaw::new(p.reel());
    // a debris rotating about z with the anchor along x: p2 moves along +y, ω × p2 ⟂ e=x …
    // so tilt e: the anchor's motion then has a part along the tether
    let e = Vector3::new(1.0, 1.0, 0.0).normalize();
    let m = measured(Vector3::new(0.0, 0.0, 0.02), Some(e));
    let mut weights = Vec::new();
    for _ in 0..120 {
        law.update(&reel_inputs(Mode::Check, &m, Some(13.3)));
        weights.push(law.feedforward_weight());
    }
    assert!((weights[0] - 0.01).abs() < 1e-6);
    assert!((weights[49] - 0.5).abs() < 1e-5);
    assert_eq!(weights[119], 1.0);
    // not converged: it fades out again
    let mut i = reel_inputs(Mode::Check, &m, Some(13.3));
    i.converged = false;
    law.update(&i);
    assert!((law.feedforward_weight() - 0.99).abs() < 1e-6);
    law.reset();
    assert_eq!(law.feedforward_weight(), 0.0);
}

// ---- telemetry --------------------------------------------------------------------------

#[test]
fn the_record_carries_the_stages_outputs_with_every_number_finite() {
    let mut sensed = Sensed::default();
    sensed.read_errors.winch = Some(ErrorKind::DeviceFault);
    sensed.direction_from_pose = true;
    let est = estimate(Vector3::new(f32::NAN, 0.1, 0.0));
    let m = EstimatedMeasures {
        omega_perp_rad_s: f32::INFINITY,
        ..measured(Vector3::new(0.0, 0.1, 0.0), None)
    };
    let offset = OffsetCommand {
        u_m: 0.1,
        ..OffsetCommand::default()
    };
    let reel = ReelCommand::default();
    let tick = Tick {
        t_s: 12.5,
        ..Tick::default()
    };
    let precheck = Default::default();
    let t = record(&TickData {
        tick: &tick,
        sensed: &sensed,
        estimate: &est,
        measured: &m,
        tracking: &Tracking::default(),
        supervisor: SupervisorReport::default(),
        precheck: &precheck,
        offset: &offset,
        reel: &reel,
    });
    assert_eq!(t.t_s, 12.5);
    assert_eq!(t.omega_b2_est_rad_s, [0.0, 0.1, 0.0], "NaN zeroed");
    assert_eq!(t.omega_perp_est_rad_s, 0.0, "∞ zeroed");
    assert_eq!(t.e_b2_est, [0.0; 3], "no direction");
    assert_eq!(t.read_errors.winch, Some(ErrorKind::DeviceFault));
    assert!(t.direction_from_pose && t.estimator_converged);
}
