//! One whole tick of the board over mocked buses: every transaction of every device, in
//! order, from construction through homing and the load cell's settling to a tick that
//! reads a conversion, steps the stage, drives the winch motor and sends its frame.

mod common;

use common::*;
use embedded_hal_mock::eh1::digital::{State, Transaction as Pin};
use tst_board::{Inbox, SensorMsg, StageState};
use tst_controller::{CommandAck, CommandRefusal, Mode, Telecommand};

/// [µs] first tick.
const T0: u64 = 100_000;
/// [µs] tick period.
const TICK: u64 = 100_000;

#[test]
fn construction_puts_the_motor_and_the_stage_in_their_safe_state_first() {
    let mut rig = Rig::new(Inbox::new(), Inbox::new(), Inbox::new(), board_config(), 0);
    assert_eq!(rig.take_log(), construction_log());
    assert_eq!(rig.board.stage_state(), StageState::Homing);
    rig.done();
}

#[test]
fn a_whole_tick_reads_steps_writes_and_sends_every_transaction_in_order() {
    let mut rig = Rig::new(Inbox::new(), Inbox::new(), Inbox::new(), board_config(), 0);
    rig.take_log();

    // Homing (both minimum switches tripped at power-up): EN low, back off one step,
    // reverse, find the trip on the way back.
    let homed_at = rig.home(1_000);
    assert_eq!(rig.board.stage_state(), StageState::Homed);
    assert!(homed_at < 50_000, "homing took {homed_at} µs");
    rig.expect_quiet();
    rig.take_log();

    // The link sensors' first samples, each stamped at its frame's arrival less its age.
    let msgs = [
        SensorMsg::TugAttitude {
            age_us: 2_000,
            sample: tug_sample(),
        },
        SensorMsg::Pose {
            age_us: 30_000,
            sample: pose_sample(),
        },
        SensorMsg::Direction {
            age_us: 1_000,
            sample: direction_sample(),
        },
    ];
    assert_eq!(rig.deliver(&msgs, 60_000), 3);
    // a telecommand relayed over the same link: not allowed now (nothing is held), so
    // tick A refuses it and says so, and changes nothing
    assert_eq!(
        rig.deliver(&[SensorMsg::Command(Telecommand::ArmDetumble)], 60_000),
        1
    );

    // Tick A: the HX711 reset starts (PD_SCK high); the winch's first encoder sample.
    rig.expect_pin("sck", &[Pin::set(State::High)]);
    rig.expect_encoder(1_000);
    let a = rig.tick(T0);
    assert_eq!(a.tick, 1);
    assert_eq!(a.outputs.mode, Mode::Standby);
    assert_eq!(
        a.outputs.telemetry.command,
        Some(CommandAck {
            command: Telecommand::ArmDetumble,
            refused: Some(CommandRefusal::NotHeld),
        })
    );
    assert_eq!(a.stage, StageState::Homed);
    assert_eq!(
        a.offset_write_error, None,
        "the homed stage takes the command"
    );
    let inputs = *rig.board.runner().last_inputs();
    assert_eq!(inputs.tug.t_us, 60_000 - 2_000);
    assert_eq!(inputs.pose.t_us, 60_000 - 30_000);
    assert_eq!(inputs.direction.t_us, 60_000 - 1_000);
    assert_eq!(
        inputs.read_errors.tension,
        Some(tst_hal::ErrorKind::NotReady)
    );
    assert_eq!(inputs.read_errors.winch, Some(tst_hal::ErrorKind::NotReady));
    assert_eq!(inputs.read_errors.tug, None);

    // Between ticks: the reset ends (PD_SCK low after ≥ 100 µs high).
    rig.expect_quiet();
    rig.expect_pin("sck", &[Pin::set(State::Low)]);
    rig.at(T0 + 1_000);
    rig.board.service_load_cell(T0 + 1_000);

    // Ticks B..E: conversions inside the 400 ms settling time are read and dropped; the
    // stage sets DIR toward its new target (B), then takes one step per tick (C..E).
    for (i, t) in (1..=4).map(|i| (i, T0 + i * TICK)) {
        rig.expect_quiet();
        rig.expect_hx711_frame(0x00_1234);
        rig.expect_encoder(1_000);
        for a in ["u", "v"] {
            if i == 1 {
                rig.expect_pin(&format!("{a}.dir"), &[Pin::set(State::High)]);
            } else {
                rig.expect_pin(&format!("{a}.max"), &[Pin::get(State::Low)]);
                rig.expect_pin(
                    &format!("{a}.step"),
                    &[Pin::set(State::High), Pin::set(State::Low)],
                );
            }
        }
        let f = rig.tick(t);
        assert_eq!(f.outputs.mode, Mode::Standby);
        assert_eq!(
            f.outputs.telemetry.read_errors.tension,
            Some(tst_hal::ErrorKind::NotReady),
            "settling conversions are not passed on"
        );
    }
    // A look that finds no conversion ready, after the settling time.
    rig.expect_quiet();
    rig.expect_pin("dout", &[Pin::get(State::High)]);
    rig.at(T0 + 4 * TICK + 50_000);
    rig.board.service_load_cell(T0 + 4 * TICK + 50_000);
    rig.expect_quiet();
    rig.take_log();

    // Tick F, the tick under test: the stage's due step, the settled conversion
    // (15 000 counts = 15 N), the controller, the winch cycle on a drum that turned 130
    // counts paying out (the loop holds it: DIR to reel in, then the duty), the frame.
    let code = 15_000;
    rig.expect_hx711_frame(code);
    rig.expect_encoder(1_130);
    rig.expect_pin("mdir", &[Pin::set(State::Low)]);
    let rate_m_s = 130.0 * DRUM_M / COUNTS_PER_TURN / 0.1;
    let duty = (KP * rate_m_s * f32::from(MAX_DUTY)).round() as u16;
    rig.pwm
        .update_expectations(&[embedded_hal_mock::eh1::pwm::Transaction::set_duty_cycle(
            duty,
        )]);
    for a in ["u", "v"] {
        rig.expect_pin(&format!("{a}.max"), &[Pin::get(State::Low)]);
        rig.expect_pin(
            &format!("{a}.step"),
            &[Pin::set(State::High), Pin::set(State::Low)],
        );
    }
    let t_f = T0 + 5 * TICK;
    let f = rig.tick(t_f);
    let log = rig.take_log();

    let mut expected: Vec<String> = Vec::new();
    // 1. the stage: both MAX switches checked ahead of the step, one shared 3 µs STEP pulse
    expected.extend(
        [
            "u.max?L",
            "v.max?L",
            "u.step=H",
            "v.step=H",
            "delay 3000",
            "u.step=L",
            "v.step=L",
        ]
        .map(String::from),
    );
    // 2. read: the load cell's frame (the link sensors, winch and stage readbacks are
    //    not bus traffic); step and write: no bus traffic
    expected.extend(hx711_log(code));
    // 3. the winch cycle: the encoder's three frames, then DIR (at zero duty) and the duty
    expected.extend(encoder_log());
    expected.push("mdir=L".into());
    expected.push(format!("pwm={duty}"));
    // 4. the frame: the first byte meets a busy UART, the service pass sends all of it
    expected.push("tx~".into());
    let frame_bytes = log.iter().filter(|e| *e == "tx").count();
    expected.extend(std::iter::repeat_n("tx".to_string(), frame_bytes));
    assert_eq!(runs(&log), runs(&expected));
    assert!(
        frame_bytes > 250,
        "a whole telemetry frame went out ({frame_bytes} B)"
    );

    // What the tick saw and decided, as the frame on the wire tells it.
    assert_eq!(f.tick, 6);
    assert_eq!(f.t_us, t_f);
    assert_eq!(f.winch_cycle_error, None);
    assert_eq!(f.stage, StageState::Homed);
    let inputs = *rig.board.runner().last_inputs();
    assert_eq!(inputs.read_errors.tension, None);
    assert_eq!(inputs.tension.tension_n, code as f32 / COUNTS_PER_NEWTON);
    assert_eq!(inputs.tension.t_us, t_f);
    assert!(inputs.tension.valid);
    // the winch reading is the previous cycle's (drum still), stamped then
    assert_eq!(inputs.winch.t_us, T0 + 4 * TICK);
    assert_eq!(inputs.winch.rate_m_s, 0.0);
    // the stage four steps out of home toward the commanded zero (C, D, E and this tick's)
    let home = (HOME_M / M_PER_STEP).round();
    assert_eq!(inputs.offset.u_m, (home + 4.0) * M_PER_STEP);
    assert_eq!(inputs.offset.t_us, t_f);
    assert!(!f.outputs.telemetry.read_errors.any());
    assert_eq!(f.outputs.mode, Mode::Standby);
    assert!(!f.outputs.telemetry.faults.any());
    rig.done();
}
