//! Runner: reads every device, keeps the previous sample on a failed read, writes commands.
use std::cell::RefCell;
use tst_controller::{Config, Controller, Mode, Runner, RunnerDevices};
use tst_hal::*;

#[derive(Default)]
struct Log {
    rates: Vec<f32>,
    positions: Vec<(f32, f32)>,
}

struct Dev<'a, S: Copy> {
    sample: S,
    fail: bool,
    log: Option<&'a RefCell<Log>>,
}
impl<S: Copy> ErrorType for Dev<'_, S> {
    type Error = ErrorKind;
}
impl Clock for Dev<'_, u64> {
    fn now_us(&mut self) -> Result<u64, ErrorKind> {
        self.sample += 100_000;
        if self.fail {
            Err(ErrorKind::Timeout)
        } else {
            Ok(self.sample)
        }
    }
}
macro_rules! sensor {
    ($tr:ident, $f:ident, $s:ty) => {
        impl $tr for Dev<'_, $s> {
            fn $f(&mut self) -> Result<$s, ErrorKind> {
                if self.fail {
                    Err(ErrorKind::Comm)
                } else {
                    Ok(self.sample)
                }
            }
        }
    };
}
sensor!(TugAttitudeSensor, read_attitude, TugAttitudeSample);
sensor!(RelativePoseSensor, read_pose, RelativePoseSample);
sensor!(TensionSensor, read_tension, TensionSample);
sensor!(TetherDirectionSensor, read_direction, TetherDirectionSample);
impl Winch for Dev<'_, WinchReading> {
    fn command_rate(&mut self, rate_m_s: f32) -> Result<(), ErrorKind> {
        if let Some(l) = self.log {
            l.borrow_mut().rates.push(rate_m_s);
        }
        Ok(())
    }
    fn read(&mut self) -> Result<WinchReading, ErrorKind> {
        if self.fail {
            Err(ErrorKind::Comm)
        } else {
            Ok(self.sample)
        }
    }
    fn limits(&self) -> WinchLimits {
        WinchLimits {
            max_rate_m_s: 0.5,
            max_accel_m_s2: 0.5,
            min_length_m: 20.0,
            max_length_m: 100.0,
        }
    }
}
impl OffsetActuator for Dev<'_, OffsetReading> {
    fn command_position(&mut self, u_m: f32, v_m: f32) -> Result<(), ErrorKind> {
        if let Some(l) = self.log {
            l.borrow_mut().positions.push((u_m, v_m));
        }
        Err(ErrorKind::OutOfRange)
    }
    fn read(&mut self) -> Result<OffsetReading, ErrorKind> {
        if self.fail {
            Err(ErrorKind::Comm)
        } else {
            Ok(self.sample)
        }
    }
    fn limits(&self) -> OffsetLimits {
        OffsetLimits {
            travel_m: 0.5,
            max_rate_m_s: 0.1,
        }
    }
}

fn dev<S: Copy>(sample: S) -> Dev<'static, S> {
    Dev {
        sample,
        fail: false,
        log: None,
    }
}

#[test]
fn runner_reads_every_device_writes_both_commands_and_gives_the_parts_back() {
    let log = RefCell::new(Log::default());
    let devices = RunnerDevices {
        clock: dev(0u64),
        tug: dev(TugAttitudeSample {
            t_us: 7,
            valid: true,
            q_nb1: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        }),
        pose: dev(RelativePoseSample::default()),
        tension: Dev {
            sample: TensionSample {
                t_us: 9,
                tension_n: 13.0,
                valid: true,
            },
            fail: true,
            log: None,
        },
        direction: dev(TetherDirectionSample::default()),
        winch: Dev {
            sample: WinchReading {
                length_m: 50.0,
                ..Default::default()
            },
            fail: false,
            log: Some(&log),
        },
        offset: Dev {
            sample: OffsetReading::default(),
            fail: false,
            log: Some(&log),
        },
    };
    let mut runner = Runner::new(
        devices,
        Controller::new(Config::scenario_of_record()).unwrap(),
    );
    let out = runner.tick();
    assert_eq!(out.mode, Mode::Standby);
    let inp = *runner.last_inputs();
    assert_eq!(inp.t_us, 100_000);
    assert_eq!(inp.tug.t_us, 7);
    assert_eq!(inp.read_errors.tension, Some(ErrorKind::Comm));
    assert!(inp.read_errors.tug.is_none() && inp.read_errors.clock.is_none());
    assert_eq!(
        out.telemetry.read_errors, inp.read_errors,
        "the record says which read failed and how"
    );
    assert_eq!(
        inp.tension,
        TensionSample::default(),
        "failed read keeps the previous (initial) sample"
    );
    assert_eq!(inp.winch.length_m, 50.0);
    assert_eq!(runner.write_errors().offset, Some(ErrorKind::OutOfRange));
    assert_eq!(runner.write_errors().winch, None);
    let out2 = runner.tick();
    // the next tick's inputs carry what became of the writes: the offset write failed (the
    // stage keeps the command it held, zero at start), the winch holds the rate written
    let w = runner.last_inputs().last_write;
    assert!(w.held_known);
    assert_eq!(w.errors.offset, Some(ErrorKind::OutOfRange));
    assert_eq!(
        (w.offset_u_m, w.offset_v_m, w.reel_rate_m_s),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(
        out2.telemetry.write_errors, w.errors,
        "the record says so too"
    );
    assert_eq!(runner.write_error_count(), 2);
    assert_eq!(log.borrow().rates, vec![0.0, 0.0]);
    assert_eq!(log.borrow().positions.len(), 2);
    let (devices, _controller) = runner.destroy();
    assert_eq!(devices.clock.sample, 200_000);
}

#[test]
fn runner_flags_a_clock_read_error_and_keeps_the_previous_time() {
    let devices = RunnerDevices {
        clock: Dev {
            sample: 0u64,
            fail: false,
            log: None,
        },
        tug: dev(TugAttitudeSample::default()),
        pose: dev(RelativePoseSample::default()),
        tension: dev(TensionSample::default()),
        direction: dev(TetherDirectionSample::default()),
        winch: dev(WinchReading::default()),
        offset: dev(OffsetReading::default()),
    };
    let mut runner = Runner::new(
        devices,
        Controller::new(Config::scenario_of_record()).unwrap(),
    );
    runner.tick();
    runner.devices_mut().clock.fail = true;
    runner.tick();
    assert_eq!(
        runner.last_inputs().read_errors.clock,
        Some(ErrorKind::Timeout)
    );
    assert_eq!(runner.last_inputs().t_us, 100_000);
    let (d, _) = runner.into_parts();
    assert!(d.clock.fail);
}
