//! Offset-stage driver against scripted pin and delay mocks.

use embedded_hal_mock::eh1::{
    delay::{CheckedDelay, NoopDelay, Transaction as DelayTx},
    digital::{Mock as PinMock, State, Transaction as PinTx},
    MockError,
};
use tst_hal::drivers::offset_stage::{
    Axis, AxisPins, Error, Homed, OffsetStage, OffsetStageConfig, Unhomed,
};
use tst_hal::{Error as _, ErrorKind, OffsetActuator, OffsetLimits};

/// 1 cm steps so the scripts stay short: travel ±5 steps, min switch at −6 steps.
fn config() -> OffsetStageConfig {
    OffsetStageConfig {
        m_per_step: 0.01,
        travel_m: 0.05,
        max_rate_m_s: 0.02,
        min_switch_position_m: -0.06,
        max_homing_steps: 10,
        step_pulse_us: 5,
        max_steps_per_update: 3,
        dir_high_positive: true,
        limit_active_high: true,
    }
}

/// The expected traffic on one axis's four pins.
#[derive(Default, Clone)]
struct AxisScript {
    step: Vec<PinTx>,
    dir: Vec<PinTx>,
    min: Vec<PinTx>,
    max: Vec<PinTx>,
}

impl AxisScript {
    /// Homing: direction negative, `steps` steps with the switch open, then it reads tripped.
    fn home(&mut self, steps: usize) -> &mut Self {
        self.dir.push(PinTx::set(State::Low));
        self.min.extend(vec![PinTx::get(State::Low); steps]);
        self.min.push(PinTx::get(State::High));
        self.pulses(steps);
        self
    }

    /// `n` steps with the switch ahead open; `set_dir` when the direction pin changes.
    fn travel(&mut self, n: usize, positive: bool, set_dir: bool) -> &mut Self {
        if set_dir {
            self.dir
                .push(PinTx::set(if positive { State::High } else { State::Low }));
        }
        let ahead = if positive {
            &mut self.max
        } else {
            &mut self.min
        };
        ahead.extend(vec![PinTx::get(State::Low); n]);
        self.pulses(n);
        self
    }

    fn pulses(&mut self, n: usize) {
        for _ in 0..n {
            self.step.push(PinTx::set(State::High));
            self.step.push(PinTx::set(State::Low));
        }
    }

    fn pins(&self) -> AxisPins<PinMock, PinMock> {
        AxisPins {
            step: PinMock::new(&self.step),
            dir: PinMock::new(&self.dir),
            min_limit: PinMock::new(&self.min),
            max_limit: PinMock::new(&self.max),
        }
    }
}

fn done(mut pins: AxisPins<PinMock, PinMock>) {
    pins.step.done();
    pins.dir.done();
    pins.min_limit.done();
    pins.max_limit.done();
}

type Stage<S> = OffsetStage<PinMock, PinMock, NoopDelay, S>;

fn unhomed(u: &AxisScript, v: &AxisScript, cfg: OffsetStageConfig) -> Stage<Unhomed> {
    match OffsetStage::new(u.pins(), v.pins(), NoopDelay::new(), cfg) {
        Ok(s) => s,
        Err(r) => panic!("config refused: {:?}", r.error),
    }
}

fn homed(u: &AxisScript, v: &AxisScript, cfg: OffsetStageConfig) -> Stage<Homed> {
    match unhomed(u, v, cfg).home() {
        Ok(s) => s,
        Err(f) => panic!("homing failed: {:?}", f.error),
    }
}

fn finish<S>(stage: Stage<S>) {
    let (u, v, _) = stage.destroy();
    done(u);
    done(v);
}

fn assert_close(actual: f32, expected: f32) {
    assert!(
        (actual - expected).abs() < 1e-6,
        "expected {expected}, got {actual}"
    );
}

#[test]
fn homing_steps_each_axis_to_its_min_switch_and_takes_the_switch_position() {
    let mut u = AxisScript::default();
    u.home(3);
    let mut v = AxisScript::default();
    v.home(0);
    let mut stage = homed(&u, &v, config());
    let r = stage.read().unwrap();
    assert_close(r.u_m, -0.06);
    assert_close(r.v_m, -0.06);
    assert!(!r.faults.any_fault());
    finish(stage);
}

#[test]
fn homing_that_never_trips_fails_and_hands_the_stage_back_unhomed() {
    // 10 steps allowed: looks before each and once after the last → 11 looks.
    let mut u = AxisScript::default();
    u.dir.push(PinTx::set(State::Low));
    u.min.extend(vec![PinTx::get(State::Low); 11]);
    u.pulses(10);
    let v = AxisScript::default();
    let failure = match unhomed(&u, &v, config()).home() {
        Ok(_) => panic!("homed without a switch"),
        Err(f) => f,
    };
    assert_eq!(failure.error, Error::HomingFailed(Axis::U));
    assert_eq!(failure.error.kind(), ErrorKind::DeviceFault);
    let mut stage = failure.stage;
    assert!(stage.read().unwrap().faults.not_homed);
    finish(stage);
}

#[test]
fn unhomed_stage_refuses_commands_and_reports_not_homed() {
    let mut stage = unhomed(&AxisScript::default(), &AxisScript::default(), config());
    let e = stage.command_position(0.0, 0.0).unwrap_err();
    assert_eq!(e, Error::NotHomed);
    assert_eq!(e.kind(), ErrorKind::NotReady);
    let r = stage.read().unwrap();
    assert!(r.faults.not_homed);
    assert!(r.faults.any_fault());
    finish(stage);
}

#[test]
fn command_outside_travel_is_rejected_and_not_applied() {
    let mut u = AxisScript::default();
    u.home(0);
    let mut v = AxisScript::default();
    v.home(0);
    let mut stage = homed(&u, &v, config());
    for (cu, cv) in [
        (0.051, 0.0),
        (0.0, -0.06),
        (f32::NAN, 0.0),
        (0.0, f32::INFINITY),
    ] {
        let e = stage.command_position(cu, cv).unwrap_err();
        assert_eq!(e, Error::OutOfRange, "({cu}, {cv})");
        assert_eq!(e.kind(), ErrorKind::OutOfRange);
    }
    let (tu, tv) = stage.target_m();
    assert_close(tu, -0.06);
    assert_close(tv, -0.06);
    // nothing to do: no pin traffic
    stage.update(1.0, 1).unwrap();
    finish(stage);
}

#[test]
fn update_issues_at_most_the_rate_limits_worth_of_steps_toward_the_target() {
    // 0.02 m/s × 1 s / 0.01 m = 2 steps per call per axis.
    // u: −6 → 0 (6 steps: 2 + 2 + 2); v: −6 → −4 (2 steps in the first call).
    let mut u = AxisScript::default();
    u.home(0)
        .travel(2, true, true)
        .travel(2, true, false)
        .travel(2, true, false);
    let mut v = AxisScript::default();
    v.home(0).travel(2, true, true);
    let mut stage = homed(&u, &v, config());
    stage.command_position(0.0, -0.04).unwrap();
    stage.update(1.0, 1_000_000).unwrap();
    let r = stage.read().unwrap();
    assert_eq!(r.t_us, 1_000_000);
    assert_close(r.u_m, -0.04);
    assert_close(r.v_m, -0.04);
    stage.update(1.0, 2_000_000).unwrap();
    assert_close(stage.read().unwrap().u_m, -0.02);
    stage.update(1.0, 3_000_000).unwrap();
    assert_close(stage.read().unwrap().u_m, 0.0);
    stage.update(1.0, 4_000_000).unwrap();
    assert_close(stage.read().unwrap().u_m, 0.0);
    finish(stage);
}

#[test]
fn fractions_of_a_step_carry_over_between_updates() {
    // 0.25 s → half a step per call: one step every second call.
    let mut u = AxisScript::default();
    u.home(0).travel(1, true, true).travel(1, true, false);
    let mut v = AxisScript::default();
    v.home(0).travel(1, true, true);
    let mut stage = homed(&u, &v, config());
    stage.command_position(-0.04, -0.05).unwrap();
    let mut positions = Vec::new();
    for k in 0..4 {
        stage.update(0.25, k).unwrap();
        positions.push(stage.read().unwrap().u_m);
    }
    let expected = [-0.06, -0.05, -0.05, -0.04];
    for (p, e) in positions.iter().zip(expected) {
        assert_close(*p, e);
    }
    finish(stage);
}

#[test]
fn steps_per_update_are_capped_to_bound_the_blocking_time() {
    // 10 s would allow 20 steps; max_steps_per_update = 3.
    let mut u = AxisScript::default();
    u.home(0).travel(3, true, true);
    let mut v = AxisScript::default();
    v.home(0).travel(1, true, true);
    let mut stage = homed(&u, &v, config());
    stage.command_position(0.05, -0.05).unwrap();
    stage.update(10.0, 0).unwrap();
    assert_close(stage.read().unwrap().u_m, -0.03);
    finish(stage);
}

#[test]
fn moving_negative_watches_the_min_switch() {
    let mut u = AxisScript::default();
    u.home(0).travel(3, true, true).travel(2, false, true);
    let mut v = AxisScript::default();
    v.home(0).travel(1, true, true);
    let cfg = OffsetStageConfig {
        max_rate_m_s: 0.03,
        ..config()
    };
    let mut stage = homed(&u, &v, cfg);
    stage.command_position(-0.03, -0.05).unwrap();
    stage.update(1.0, 0).unwrap();
    assert_close(stage.read().unwrap().u_m, -0.03);
    stage.command_position(-0.05, -0.05).unwrap();
    stage.update(1.0, 1).unwrap();
    assert_close(stage.read().unwrap().u_m, -0.05);
    finish(stage);
}

#[test]
fn limit_switch_trip_during_motion_stops_the_axis_and_latches_the_fault() {
    let mut u = AxisScript::default();
    u.home(0).travel(1, true, true);
    // the max switch reads tripped before the second step
    u.max.push(PinTx::get(State::High));
    let mut v = AxisScript::default();
    // v is served in the same update although u failed
    v.home(0).travel(1, true, true);
    let mut stage = homed(&u, &v, config());
    stage.command_position(0.05, -0.05).unwrap();
    let e = stage.update(1.0, 0).unwrap_err();
    assert_eq!(e, Error::LimitTripped(Axis::U));
    assert_eq!(e.kind(), ErrorKind::DeviceFault);
    let r = stage.read().unwrap();
    assert!(r.faults.u_stuck);
    assert!(!r.faults.v_stuck);
    assert_close(r.v_m, -0.05);
    assert_close(r.u_m, -0.05);
    // the stuck axis does not move again: no pin traffic
    stage.update(1.0, 1).unwrap();
    assert!(stage.read().unwrap().faults.u_stuck);
    finish(stage);
}

#[test]
fn re_homing_after_a_trip_clears_the_stuck_fault() {
    let mut u = AxisScript::default();
    u.home(0).travel(0, true, true);
    u.max.push(PinTx::get(State::High));
    // re-homing: direction back to negative, switch found after one step
    u.home(1);
    let mut v = AxisScript::default();
    v.home(0).travel(1, true, true).home(1);
    let mut stage = homed(&u, &v, config());
    stage.command_position(0.05, -0.05).unwrap();
    assert_eq!(stage.update(1.0, 0), Err(Error::LimitTripped(Axis::U)));
    let mut stage = match stage.into_unhomed().home() {
        Ok(s) => s,
        Err(f) => panic!("{:?}", f.error),
    };
    let r = stage.read().unwrap();
    assert!(!r.faults.any_fault());
    assert_close(r.u_m, -0.06);
    finish(stage);
}

#[test]
fn active_low_limit_switches_are_honoured() {
    let cfg = OffsetStageConfig {
        limit_active_high: false,
        ..config()
    };
    let mut u = AxisScript::default();
    u.dir.push(PinTx::set(State::Low));
    u.min
        .extend([PinTx::get(State::High), PinTx::get(State::Low)]);
    u.pulses(1);
    let mut v = AxisScript::default();
    v.dir.push(PinTx::set(State::Low));
    v.min.push(PinTx::get(State::Low));
    let mut stage = homed(&u, &v, cfg);
    assert_close(stage.read().unwrap().u_m, -0.06);
    finish(stage);
}

#[test]
fn step_pulse_and_direction_setup_use_the_configured_width() {
    let mut u = AxisScript::default();
    u.home(1);
    let mut v = AxisScript::default();
    v.home(0);
    // u: dir set-up, one pulse high + low; v: dir set-up
    let delay = CheckedDelay::new(&vec![DelayTx::delay_us(5); 4]);
    let stage = match OffsetStage::new(u.pins(), v.pins(), delay, config()) {
        Ok(s) => s,
        Err(r) => panic!("{:?}", r.error),
    };
    let stage = match stage.home() {
        Ok(s) => s,
        Err(f) => panic!("{:?}", f.error),
    };
    let (pu, pv, mut delay) = stage.destroy();
    done(pu);
    done(pv);
    delay.done();
}

#[test]
fn step_pin_error_is_reported_as_a_comm_error() {
    let io = MockError::Io(std::io::ErrorKind::BrokenPipe);
    let mut u = AxisScript::default();
    u.dir.push(PinTx::set(State::Low));
    u.min.push(PinTx::get(State::Low));
    u.step.push(PinTx::set(State::High).with_error(io));
    let v = AxisScript::default();
    let failure = match unhomed(&u, &v, config()).home() {
        Ok(_) => panic!("homed"),
        Err(f) => f,
    };
    assert!(
        matches!(failure.error, Error::Output(_)),
        "{:?}",
        failure.error
    );
    assert_eq!(failure.error.kind(), ErrorKind::Comm);
    finish(failure.stage);
}

#[test]
fn limit_switch_read_error_is_reported_as_a_comm_error() {
    let io = MockError::Io(std::io::ErrorKind::BrokenPipe);
    let mut u = AxisScript::default();
    u.dir.push(PinTx::set(State::Low));
    u.min.push(PinTx::get(State::Low).with_error(io));
    let v = AxisScript::default();
    let failure = match unhomed(&u, &v, config()).home() {
        Ok(_) => panic!("homed"),
        Err(f) => f,
    };
    assert!(
        matches!(failure.error, Error::Input(_)),
        "{:?}",
        failure.error
    );
    assert_eq!(failure.error.kind(), ErrorKind::Comm);
    finish(failure.stage);
}

#[test]
fn update_with_a_bad_period_is_rejected() {
    let mut u = AxisScript::default();
    u.home(0);
    let mut v = AxisScript::default();
    v.home(0);
    let mut stage = homed(&u, &v, config());
    stage.command_position(0.0, 0.0).unwrap();
    for dt in [0.0, -1.0, f32::NAN] {
        assert_eq!(stage.update(dt, 0), Err(Error::OutOfRange), "dt = {dt}");
    }
    finish(stage);
}

#[test]
fn limits_are_the_configured_ones() {
    let stage = unhomed(&AxisScript::default(), &AxisScript::default(), config());
    assert_eq!(
        stage.limits(),
        OffsetLimits {
            travel_m: 0.05,
            max_rate_m_s: 0.02,
        }
    );
    finish(stage);
}

#[test]
fn config_with_a_bad_field_is_rejected_by_name_and_the_pins_come_back() {
    let cases = [
        (
            OffsetStageConfig {
                m_per_step: 0.0,
                ..config()
            },
            "m_per_step",
        ),
        (
            OffsetStageConfig {
                min_switch_position_m: -0.04,
                ..config()
            },
            "min_switch_position_m",
        ),
        (
            OffsetStageConfig {
                max_rate_m_s: f32::NAN,
                ..config()
            },
            "max_rate_m_s",
        ),
        (
            OffsetStageConfig {
                max_homing_steps: 0,
                ..config()
            },
            "max_homing_steps",
        ),
    ];
    for (cfg, field) in cases {
        let s = AxisScript::default();
        match OffsetStage::new(s.pins(), s.pins(), NoopDelay::new(), cfg) {
            Ok(_) => panic!("{field} accepted"),
            Err(r) => {
                assert_eq!(r.error.field, field);
                let (u, v, _) = r.parts;
                done(u);
                done(v);
            }
        }
    }
}
