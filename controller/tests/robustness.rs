//! Garbage in, safe commands out: NaN, inf, huge values, timestamps going backwards.
mod common;
use common::*;
use tst_controller::{Config, Controller, Inputs, Mode, Outputs};

/// `stops_possible`: the controller may hold a winch reading at or near a hard stop.
fn check(prev: &Outputs, out: &Outputs, stops_possible: bool) {
    let r = out.reel_rate_cmd_m_s;
    assert!(r.is_finite() && r.abs() <= 0.5, "reel {r}");
    // Acceleration-limited, except the stop rule, which may set it to zero at once (never
    // beyond: a sign flip is a step like any other). The exception only where a stop can
    // be: with no winch reading near one, every step is within the limit.
    let step_ok = (r - prev.reel_rate_cmd_m_s).abs() <= 0.05 + 1e-6;
    assert!(
        step_ok || (stops_possible && r == 0.0),
        "reel {} → {r} (a stop possible: {stops_possible})",
        prev.reel_rate_cmd_m_s
    );
    for (c, p) in [
        (out.offset_cmd_u_m, prev.offset_cmd_u_m),
        (out.offset_cmd_v_m, prev.offset_cmd_v_m),
    ] {
        assert!(c.is_finite() && c.abs() <= 0.5, "offset {c}");
        assert!((c - p).abs() <= 0.01 + 1e-6);
    }
    let t = &out.telemetry;
    assert!(
        t.omega_perp_est_rad_s.is_finite()
            && t.anchor_angle_est_rad.is_finite()
            && t.tension_ref_n.is_finite()
    );
    assert!(t
        .q_nb2_est
        .iter()
        .chain(t.omega_b2_est_rad_s.iter())
        .all(|x| x.is_finite()));
}

fn garbage(r: &mut Rng, base: &Inputs, t_us: &mut u64) -> Inputs {
    let mut i = *base;
    let g = |r: &mut Rng, x: f32| {
        if r.uniform() < 0.3 {
            r.f32_garbage()
        } else {
            x
        }
    };
    *t_us = match r.next_u64() % 10 {
        0 => t_us.saturating_sub(r.next_u64() % 10_000_000),
        1 => r.next_u64(),
        2 => *t_us,
        _ => t_us.saturating_add(100_000),
    };
    i.t_us = *t_us;
    for q in i.tug.q_nb1.iter_mut().chain(i.pose.q_b1b2.iter_mut()) {
        *q = g(r, *q);
    }
    for v in i
        .tug
        .omega_b1_rad_s
        .iter_mut()
        .chain(i.tug.omega_on_n_rad_s.iter_mut())
        .chain(i.pose.r_b1_m.iter_mut())
        .chain(i.direction.u_b1.iter_mut())
    {
        *v = g(r, *v);
    }
    i.tension.tension_n = g(r, i.tension.tension_n);
    i.winch.length_m = g(r, i.winch.length_m);
    i.winch.rate_m_s = g(r, i.winch.rate_m_s);
    i.offset.u_m = g(r, i.offset.u_m);
    i.offset.v_m = g(r, i.offset.v_m);
    let ts = |r: &mut Rng, t: u64| match r.next_u64() % 6 {
        0 => r.next_u64(),
        1 => 0,
        _ => t,
    };
    i.tug.t_us = ts(r, *t_us);
    let back = 100_000 * (r.next_u64() % 3);
    i.pose.t_us = ts(r, t_us.saturating_sub(back));
    i.tension.t_us = ts(r, *t_us);
    i.direction.t_us = ts(r, *t_us);
    i.winch.t_us = ts(r, *t_us);
    i.offset.t_us = ts(r, *t_us);
    let b = |r: &mut Rng| r.uniform() < 0.15;
    i.tug.valid = !b(r);
    i.pose.valid = !b(r);
    i.tension.valid = !b(r);
    i.direction.valid = !b(r);
    i.winch.faults.stalled = r.uniform() < 0.02;
    i.winch.faults.at_min_stop = r.uniform() < 0.05;
    i.winch.faults.at_max_stop = r.uniform() < 0.05;
    i.offset.faults.not_homed = r.uniform() < 0.02;
    // a failed read, of any kind
    let e = |r: &mut Rng| b(r).then(|| tst_hal::ErrorKind::from_code((r.next_u64() % 7) as u8));
    i.read_errors.clock = e(r);
    i.read_errors.tug = e(r);
    i.read_errors.pose = e(r);
    i.read_errors.tension = e(r);
    i.read_errors.direction = e(r);
    i.read_errors.winch = e(r);
    i.read_errors.offset = e(r);
    // the report of the last writes: failures, and what the devices hold (any value)
    i.last_write.errors.winch = e(r);
    i.last_write.errors.offset = e(r);
    i.last_write.held_known = r.uniform() < 0.5;
    i.last_write.reel_rate_m_s = g(r, i.last_write.reel_rate_m_s);
    i.last_write.offset_u_m = g(r, i.last_write.offset_u_m);
    i.last_write.offset_v_m = g(r, i.last_write.offset_v_m);
    i
}

#[test]
fn garbage_inputs_for_thousands_of_ticks_never_panic_and_give_finite_in_limit_commands() {
    // The garbage trips Safe again and again, and with the scenario of record's latch the
    // controller would stay latched in Safe after the third entry; with the latch off the
    // healthy stretches reach the laws again.
    let mut config = Config::scenario_of_record();
    config.safe_latch_entries = 0;
    for seed in 0..5u64 {
        // Garbage stretches of 50 s alternate with 50 s of the healthy closed loop (the
        // record case: the plant follows the commands, the sensors show noise), long enough
        // for Safe to clear and the laws to act on garbage-scarred state.
        let mut cl = ClosedLoop::new(config, [0.3, 4.0, -2.0], seed + 7);
        let mut r = Rng::new(seed + 100);
        let mut prev = Outputs::default();
        // healthy ticks in a row: from the winch timeout on (5 ticks), the only winch
        // reading the controller can hold is the plant's (near 50 m, no stop flag), so the
        // stop rule cannot act
        let (mut healthy_run, mut strict_moving) = (0u32, 0u32);
        let mut law_ticks = 0u32;
        for k in 0..8_000u64 {
            let healthy = (k / 500) % 2 == 1;
            let out = if healthy {
                cl.step()
            } else {
                let mut t_us = cl.k * 100_000;
                let r = &mut r;
                cl.step_with(
                    |_, inp| {
                        let base = *inp;
                        *inp = garbage(r, &base, &mut t_us);
                    },
                    |_| Default::default(),
                    |_, _| {},
                )
            };
            healthy_run = if healthy { healthy_run + 1 } else { 0 };
            check(&prev, &out, healthy_run <= 6);
            if healthy_run > 6 && out.reel_rate_cmd_m_s != prev.reel_rate_cmd_m_s {
                strict_moving += 1;
            }
            if healthy && matches!(out.mode, Mode::Detumble | Mode::Stable) {
                law_ticks += 1;
            }
            prev = out;
        }
        eprintln!(
            "seed {seed}: {law_ticks} healthy ticks in Detumble or Stable, {strict_moving} ticks \
             of a moving reel checked without the stop exception"
        );
        assert!(law_ticks > 1000, "the laws were hardly exercised");
        assert!(
            strict_moving > 1000,
            "the strict check hardly saw the reel move"
        );
    }
}

#[test]
fn all_default_inputs_keep_the_controller_in_standby_with_zero_commands() {
    let mut ctl = Controller::new(Config::scenario_of_record()).unwrap();
    for k in 0..1000 {
        let out = ctl.step(&Inputs {
            t_us: k * 100_000,
            ..Inputs::default()
        });
        assert_eq!(out.reel_rate_cmd_m_s, 0.0);
        assert_eq!(out.offset_cmd_u_m, 0.0);
    }
}

#[test]
fn step_is_deterministic_and_reset_restores_the_initial_behaviour() {
    let mut a = Controller::new(Config::scenario_of_record()).unwrap();
    let mut b = Controller::new(Config::scenario_of_record()).unwrap();
    let mut pl = Plant::new(PlantParams::record(), [0.3, 4.0, -2.0]);
    let mut sn = Sensors::new(5);
    let inputs: Vec<Inputs> = (0..300)
        .map(|k| {
            let i = sn.inputs(&pl, k * 100_000);
            pl.advance(0.1, 0.01);
            i
        })
        .collect();
    let ra: Vec<Outputs> = inputs.iter().map(|i| a.step(i)).collect();
    let rb: Vec<Outputs> = inputs.iter().map(|i| b.step(i)).collect();
    assert_eq!(ra, rb);
    a.reset();
    let rc: Vec<Outputs> = inputs.iter().map(|i| a.step(i)).collect();
    assert_eq!(ra, rc);
}
