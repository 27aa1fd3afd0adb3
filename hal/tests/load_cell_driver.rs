//! HX711 load-cell driver against scripted pin and delay mocks.
//!
//! Pulse counts (25/26/27), clipping codes and the power-down time are re-typed here from
//! the HX711 datasheet, not imported from the driver.

use embedded_hal_mock::eh1::{
    delay::{CheckedDelay, NoopDelay, Transaction as DelayTx},
    digital::{Mock as PinMock, State, Transaction as PinTx},
    MockError,
};
use tst_hal::drivers::load_cell::{Error, Gain, LoadCell, LoadCellConfig};
use tst_hal::{Clock, Error as _, ErrorKind, ErrorType, TensionSensor};

/// A clock that returns `start`, `start + step`, ... (or fails when `fail` is set).
struct FakeClock {
    now_us: u64,
    step_us: u64,
    fail: bool,
}
impl FakeClock {
    fn new(start: u64) -> Self {
        Self {
            now_us: start,
            step_us: 12_500,
            fail: false,
        }
    }
}
impl ErrorType for FakeClock {
    type Error = ErrorKind;
}
impl Clock for FakeClock {
    fn now_us(&mut self) -> Result<u64, Self::Error> {
        if self.fail {
            return Err(ErrorKind::Other);
        }
        let t = self.now_us;
        self.now_us += self.step_us;
        Ok(t)
    }
}

fn config() -> LoadCellConfig {
    LoadCellConfig {
        gain: Gain::A128,
        counts_per_newton: 100.0,
        offset_counts: 0,
        ready_poll_interval_us: 100,
        ready_timeout_polls: 5,
        sck_half_period_us: 1,
    }
}

/// DOUT for one frame: `busy` polls high, one low (ready), then the 24 bits MSB first.
fn dout_frame(busy: usize, raw: u32) -> Vec<PinTx> {
    let mut v = vec![PinTx::get(State::High); busy];
    v.push(PinTx::get(State::Low));
    for bit in (0..24).rev() {
        let level = if (raw >> bit) & 1 == 1 {
            State::High
        } else {
            State::Low
        };
        v.push(PinTx::get(level));
    }
    v
}

/// PD_SCK for one frame of `pulses` pulses.
fn sck_pulses(pulses: usize) -> Vec<PinTx> {
    (0..pulses)
        .flat_map(|_| [PinTx::set(State::High), PinTx::set(State::Low)])
        .collect()
}

/// PD_SCK high then low: the power-down reset.
fn sck_reset() -> Vec<PinTx> {
    vec![PinTx::set(State::High), PinTx::set(State::Low)]
}

type Cell<D> = LoadCell<PinMock, PinMock, D, FakeClock>;

fn build<D: embedded_hal::delay::DelayNs>(
    dout: &[PinTx],
    sck: &[PinTx],
    delay: D,
    cfg: LoadCellConfig,
) -> Cell<D> {
    match LoadCell::new(
        PinMock::new(dout),
        PinMock::new(sck),
        delay,
        FakeClock::new(5_000),
        cfg,
    ) {
        Ok(c) => c,
        Err(r) => panic!("config refused: {:?}", r.error),
    }
}

fn finish<D: embedded_hal::delay::DelayNs>(cell: Cell<D>) -> D {
    let (mut dout, mut sck, delay, _) = cell.destroy();
    dout.done();
    sck.done();
    delay
}

#[test]
fn conversion_is_clocked_msb_first_with_25_pulses_and_sign_extended() {
    // 0xFFFF38 is −200 in 24-bit two's complement → −2 N at 100 counts/N.
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25));
    let mut delay_script = vec![DelayTx::delay_us(80)];
    delay_script.extend(vec![DelayTx::delay_us(1); 50]);
    let mut cell = build(
        &dout_frame(0, 0xFF_FF38),
        &sck,
        CheckedDelay::new(&delay_script),
        config(),
    );
    cell.reset().unwrap();
    let s = cell.read_tension().unwrap();
    assert_eq!(s.tension_n, -2.0);
    assert!(s.valid);
    assert_eq!(s.t_us, 5_000);
    finish(cell).done();
}

#[test]
fn positive_code_is_scaled_by_offset_and_counts_per_newton() {
    // 0x012345 = 74565; (74565 − 565) / 100 = 740 N
    let cfg = LoadCellConfig {
        offset_counts: 565,
        ..config()
    };
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25));
    let mut cell = build(&dout_frame(2, 0x01_2345), &sck, NoopDelay::new(), cfg);
    cell.reset().unwrap();
    let (code, _) = cell.read_counts().unwrap();
    assert_eq!(code, 74_565);
    finish(cell);

    let mut sck = sck_reset();
    sck.extend(sck_pulses(25));
    let mut cell = build(&dout_frame(2, 0x01_2345), &sck, NoopDelay::new(), cfg);
    cell.reset().unwrap();
    assert_eq!(cell.read_tension().unwrap().tension_n, 740.0);
    finish(cell);
}

#[test]
fn first_read_without_reset_spends_one_conversion_to_program_the_gain() {
    // The pulse count programs the *next* conversion, so the unknown-gain first frame is
    // dropped and the second one returned.
    let mut dout = dout_frame(0, 0x00_0001);
    dout.extend(dout_frame(0, 0x00_0064));
    let mut cell = build(&dout, &sck_pulses(50), NoopDelay::new(), config());
    let s = cell.read_tension().unwrap();
    assert_eq!(s.tension_n, 1.0);
    assert_eq!(s.t_us, 5_000 + 12_500, "stamped at the second conversion");
    finish(cell);
}

#[test]
fn channel_b_gain_32_uses_26_pulses_and_a_priming_conversion() {
    let mut dout = dout_frame(0, 0x00_0000);
    dout.extend(dout_frame(0, 0x00_00C8));
    let mut sck = sck_reset();
    sck.extend(sck_pulses(26));
    sck.extend(sck_pulses(26));
    let mut cell = build(&dout, &sck, NoopDelay::new(), config());
    cell.reset().unwrap();
    cell.set_gain(Gain::B32);
    assert_eq!(cell.read_counts().unwrap().0, 200);
    finish(cell);
}

#[test]
fn channel_a_gain_64_uses_27_pulses() {
    let cfg = LoadCellConfig {
        gain: Gain::A64,
        ..config()
    };
    let mut dout = dout_frame(0, 0x00_0000);
    dout.extend(dout_frame(0, 0x00_0010));
    dout.extend(dout_frame(0, 0x00_0020));
    let mut sck = sck_reset();
    sck.extend(sck_pulses(27 * 3));
    let mut cell = build(&dout, &sck, NoopDelay::new(), cfg);
    cell.reset().unwrap();
    // after reset the chip is on A128: one priming frame, then on gain 64 every frame
    assert_eq!(cell.read_counts().unwrap().0, 16);
    assert_eq!(cell.read_counts().unwrap().0, 32);
    finish(cell);
}

#[test]
fn dout_that_never_falls_times_out_after_the_configured_polls() {
    let dout = vec![PinTx::get(State::High); 5];
    let delay = CheckedDelay::new(&vec![DelayTx::delay_us(100); 5]);
    let mut cell = build(&dout, &[], delay, config());
    let e = cell.read_tension().unwrap_err();
    assert_eq!(e, Error::Timeout);
    assert_eq!(e.kind(), ErrorKind::Timeout);
    finish(cell).done();
}

#[test]
fn saturation_codes_give_an_invalid_sample() {
    for (raw, valid) in [(0x7F_FFFF, false), (0x80_0000, false), (0x7F_FFFE, true)] {
        let mut sck = sck_reset();
        sck.extend(sck_pulses(25));
        let mut cell = build(&dout_frame(0, raw), &sck, NoopDelay::new(), config());
        cell.reset().unwrap();
        let s = cell.read_tension().unwrap();
        assert_eq!(s.valid, valid, "code {raw:#x}");
        finish(cell);
    }
}

#[test]
fn tare_sets_the_offset_to_the_mean_of_the_readings() {
    let mut dout = Vec::new();
    for raw in [1000, 1002, 998, 1004, 1101] {
        dout.extend(dout_frame(0, raw));
    }
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25 * 5));
    let mut cell = build(&dout, &sck, NoopDelay::new(), config());
    cell.reset().unwrap();
    assert_eq!(cell.tare(4).unwrap(), 1001);
    assert_eq!(cell.offset_counts(), 1001);
    assert_eq!(cell.read_tension().unwrap().tension_n, 1.0);
    finish(cell);
}

#[test]
fn calibration_from_a_known_load_sets_counts_per_newton() {
    // offset 1000; 10 N reads 3000 → 200 counts/N; then 1500 reads 2.5 N
    let cfg = LoadCellConfig {
        offset_counts: 1000,
        ..config()
    };
    let mut dout = Vec::new();
    for raw in [2999, 3001, 1500] {
        dout.extend(dout_frame(0, raw));
    }
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25 * 3));
    let mut cell = build(&dout, &sck, NoopDelay::new(), cfg);
    cell.reset().unwrap();
    assert_eq!(cell.calibrate(10.0, 2).unwrap(), 200.0);
    assert_eq!(cell.counts_per_newton(), 200.0);
    assert_eq!(cell.read_tension().unwrap().tension_n, 2.5);
    finish(cell);
}

#[test]
fn tare_refuses_a_clipped_reading() {
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25));
    let mut cell = build(&dout_frame(0, 0x80_0000), &sck, NoopDelay::new(), config());
    cell.reset().unwrap();
    let e = cell.tare(3).unwrap_err();
    assert_eq!(e, Error::Saturated);
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    assert_eq!(cell.offset_counts(), 0, "offset unchanged");
    finish(cell);
}

#[test]
fn calibration_refuses_a_bad_load_or_sample_count_without_touching_the_bus() {
    let mut cell = build(&[], &[], NoopDelay::new(), config());
    assert_eq!(cell.calibrate(0.0, 4), Err(Error::OutOfRange));
    assert_eq!(cell.calibrate(f32::NAN, 4), Err(Error::OutOfRange));
    assert_eq!(cell.calibrate(10.0, 0), Err(Error::OutOfRange));
    assert_eq!(cell.tare(0).unwrap_err().kind(), ErrorKind::OutOfRange);
    assert_eq!(cell.counts_per_newton(), 100.0);
    finish(cell);
}

#[test]
fn calibration_with_no_span_is_refused() {
    let mut sck = sck_reset();
    sck.extend(sck_pulses(25));
    let mut cell = build(&dout_frame(0, 0), &sck, NoopDelay::new(), config());
    cell.reset().unwrap();
    assert_eq!(cell.calibrate(10.0, 1), Err(Error::OutOfRange));
    finish(cell);
}

#[test]
fn dout_error_mid_frame_is_reported_sck_is_released_and_the_gain_reprogrammed() {
    let io = MockError::Io(std::io::ErrorKind::BrokenPipe);
    let mut dout = vec![
        PinTx::get(State::Low),
        PinTx::get(State::High).with_error(io),
    ];
    dout.extend(dout_frame(0, 0x00_0005));
    dout.extend(dout_frame(0, 0x00_0064));
    let mut sck = sck_reset();
    // first bit: PD_SCK up, the read fails, the driver pulls PD_SCK back down
    sck.extend(sck_pulses(1));
    // then the gain is unknown again: a priming frame and the real one
    sck.extend(sck_pulses(50));
    let mut cell = build(&dout, &sck, NoopDelay::new(), config());
    cell.reset().unwrap();
    let e = cell.read_tension().unwrap_err();
    assert!(matches!(e, Error::Dout(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Comm);
    assert_eq!(cell.read_tension().unwrap().tension_n, 1.0);
    finish(cell);
}

#[test]
fn sck_error_is_reported_as_a_comm_error() {
    let io = MockError::Io(std::io::ErrorKind::BrokenPipe);
    let sck = vec![PinTx::set(State::High).with_error(io)];
    let mut cell = build(&[], &sck, NoopDelay::new(), config());
    let e = cell.reset().unwrap_err();
    assert!(matches!(e, Error::Sck(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Comm);
    finish(cell);
}

#[test]
fn clock_error_keeps_the_clock_error_kind() {
    let sck = sck_reset();
    let mut cell = match LoadCell::new(
        PinMock::new(&[PinTx::get(State::Low)]),
        PinMock::new(&sck),
        NoopDelay::new(),
        FakeClock {
            now_us: 0,
            step_us: 0,
            fail: true,
        },
        config(),
    ) {
        Ok(c) => c,
        Err(r) => panic!("{:?}", r.error),
    };
    cell.reset().unwrap();
    let e = cell.read_tension().unwrap_err();
    assert_eq!(e, Error::Clock(ErrorKind::Other));
    assert_eq!(e.kind(), ErrorKind::Other);
    finish(cell);
}

#[test]
fn config_with_a_bad_field_is_rejected_by_name_and_the_parts_come_back() {
    let cases = [
        (
            LoadCellConfig {
                counts_per_newton: 0.0,
                ..config()
            },
            "counts_per_newton",
        ),
        (
            LoadCellConfig {
                sck_half_period_us: 60,
                ..config()
            },
            "sck_half_period_us",
        ),
        (
            LoadCellConfig {
                ready_timeout_polls: 0,
                ..config()
            },
            "ready_timeout_polls",
        ),
        (
            LoadCellConfig {
                offset_counts: 0x100_0000,
                ..config()
            },
            "offset_counts",
        ),
    ];
    for (cfg, field) in cases {
        match LoadCell::new(
            PinMock::new(&[]),
            PinMock::new(&[]),
            NoopDelay::new(),
            FakeClock::new(0),
            cfg,
        ) {
            Ok(_) => panic!("{field} accepted"),
            Err(r) => {
                assert_eq!(r.error.field, field);
                let (mut dout, mut sck, _, _) = r.parts;
                dout.done();
                sck.done();
            }
        }
    }
}
