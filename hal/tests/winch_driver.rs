//! Winch driver against scripted SPI, PWM and pin mocks.
//!
//! Frame constants are re-typed here from the AS5047 datasheet, not imported from the
//! driver, so these tests check the driver rather than repeat it.

use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
use embedded_hal::spi::{self, Operation, SpiDevice};
use embedded_hal_mock::eh1::{
    digital::{Mock as PinMock, State, Transaction as PinTx},
    pwm::{Mock as PwmMock, Transaction as PwmTx},
    spi::{Mock as SpiMock, Transaction as SpiTx},
    MockError,
};
use tst_hal::drivers::winch::{Error, WinchConfig, WinchDrive};
use tst_hal::{Error as _, ErrorKind, Winch, WinchLimits};

/// [-] read ANGLECOM 0x3FFF with R/W and PARC set.
const READ_ANGLECOM: [u8; 2] = [0xFF, 0xFF];
/// [-] read NOP 0x0000 with R/W and PARC set.
const READ_NOP: [u8; 2] = [0xC0, 0x00];
/// [-] read ERRFL 0x0001 with R/W set, PARC clear.
const READ_ERRFL: [u8; 2] = [0x40, 0x01];
/// [m] one encoder count with a 0.5 m drum: 0.5 / 16384 = 2^-15.
const M_PER_COUNT: f32 = 1.0 / 32768.0;

fn config() -> WinchConfig {
    WinchConfig {
        drum_circumference_m: 0.5,
        length_at_zero_m: 50.0,
        counts_increase_paying_out: true,
        dir_high_pays_out: true,
        max_rate_m_s: 0.5,
        max_accel_m_s2: 0.5,
        min_length_m: 20.0,
        max_length_m: 100.0,
        update_period_s: 0.1,
        kff_duty_s_m: 1.0,
        kp_duty_s_m: 0.5,
        ki_duty_m: 0.2,
        max_duty_fraction: 0.9,
        stall_min_command_m_s: 0.05,
        stall_max_counts: 2,
        stall_updates: 3,
        runaway_rate_m_s: 1.0,
        max_missed_samples: 2,
    }
}

/// [-] a read-data frame: 14-bit value, EF, and even parity in bit 15 (independent of the
/// driver's parity code: uses `count_ones`).
fn data_frame(value: u16, error_flag: bool) -> [u8; 2] {
    let body = (value & 0x3FFF) | if error_flag { 0x4000 } else { 0 };
    let frame = if body.count_ones() % 2 == 1 {
        body | 0x8000
    } else {
        body
    };
    frame.to_be_bytes()
}

/// One frame as its own CSn transaction.
fn frame_tx(mosi: [u8; 2], miso: [u8; 2]) -> Vec<SpiTx<u8>> {
    vec![
        SpiTx::transaction_start(),
        SpiTx::transfer(mosi.to_vec(), miso.to_vec()),
        SpiTx::transaction_end(),
    ]
}

/// Read ANGLECOM, then fetch the answer with NOP.
fn angle_read(miso: [u8; 2]) -> Vec<SpiTx<u8>> {
    let mut v = frame_tx(READ_ANGLECOM, [0x00, 0x00]);
    v.extend(frame_tx(READ_NOP, miso));
    v
}

fn angle_reads(angles: &[u16]) -> Vec<SpiTx<u8>> {
    angles
        .iter()
        .flat_map(|&a| angle_read(data_frame(a, false)))
        .collect()
}

fn build(
    pwm: &[PwmTx],
    dir: &[PinTx],
    spi: &[SpiTx<u8>],
    cfg: WinchConfig,
) -> WinchDrive<PwmMock, PinMock, SpiMock<u8>> {
    let mut pwm_script = vec![PwmTx::max_duty_cycle(1000)];
    pwm_script.extend_from_slice(pwm);
    match WinchDrive::new(
        PwmMock::new(&pwm_script),
        PinMock::new(dir),
        SpiMock::new(spi),
        cfg,
    ) {
        Ok(d) => d,
        Err(r) => panic!("config refused: {:?}", r.error),
    }
}

fn finish(drive: WinchDrive<PwmMock, PinMock, SpiMock<u8>>) {
    let (mut pwm, mut dir, mut spi) = drive.destroy();
    pwm.done();
    dir.done();
    spi.done();
}

fn assert_close(actual: f32, expected: f32, tol: f32) {
    assert!(
        (actual - expected).abs() <= tol,
        "expected {expected}, got {actual}"
    );
}

/// An SPI device whose every transaction fails, to check bus-error reporting.
struct FailingSpi;
impl spi::ErrorType for FailingSpi {
    type Error = spi::ErrorKind;
}
impl SpiDevice for FailingSpi {
    fn transaction(&mut self, _: &mut [Operation<'_, u8>]) -> Result<(), Self::Error> {
        Err(spi::ErrorKind::ModeFault)
    }
}

/// A PWM that records every duty it is given (for loop-behaviour tests over many cycles).
#[derive(Default)]
struct RecordingPwm {
    duties: Vec<u16>,
}
impl PwmErrorType for RecordingPwm {
    type Error = core::convert::Infallible;
}
impl SetDutyCycle for RecordingPwm {
    fn max_duty_cycle(&self) -> u16 {
        1000
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        self.duties.push(duty);
        Ok(())
    }
}

/// An output pin that records its levels (for measurement tests where the loop brakes the
/// externally turned drum and the direction it picks is not the point).
#[derive(Default)]
struct RecordingPin {
    levels: Vec<bool>,
}
impl embedded_hal::digital::ErrorType for RecordingPin {
    type Error = core::convert::Infallible;
}
impl embedded_hal::digital::OutputPin for RecordingPin {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        self.levels.push(false);
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        self.levels.push(true);
        Ok(())
    }
}

/// A drive whose motor side only records: the encoder script is what is under test.
fn measuring(
    spi: &[SpiTx<u8>],
    cfg: WinchConfig,
) -> WinchDrive<RecordingPwm, RecordingPin, SpiMock<u8>> {
    match WinchDrive::new(
        RecordingPwm::default(),
        RecordingPin::default(),
        SpiMock::new(spi),
        cfg,
    ) {
        Ok(d) => d,
        Err(r) => panic!("config refused: {:?}", r.error),
    }
}

fn finish_measuring(drive: WinchDrive<RecordingPwm, RecordingPin, SpiMock<u8>>) {
    let (_, _, mut spi) = drive.destroy();
    spi.done();
}

#[test]
fn angle_is_read_with_anglecom_then_nop_frames_and_gives_length() {
    // 0x1234 has five ones, so the device sets PARD: 0x9234.
    let spi = angle_read([0x92, 0x34]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(0)],
        &[PinTx::set(State::Low)],
        &spi,
        config(),
    );
    drive.update(0.1, 1_000).unwrap();
    let r = drive.read().unwrap();
    assert_eq!(r.t_us, 1_000);
    assert_close(r.length_m, 50.0 + 4660.0 * M_PER_COUNT, 1e-5);
    assert_eq!(r.rate_m_s, 0.0);
    assert!(!r.faults.any_fault());
    finish(drive);
}

#[test]
fn reading_before_the_first_sample_is_not_ready() {
    let mut drive = build(&[], &[], &[], config());
    let e = drive.read().unwrap_err();
    assert_eq!(e, Error::NotReady);
    assert_eq!(e.kind(), ErrorKind::NotReady);
    finish(drive);
}

#[test]
fn rate_is_the_encoder_difference_over_the_update_period() {
    let spi = angle_reads(&[1000, 1328]);
    let mut drive = measuring(&spi, config());
    drive.update(0.1, 0).unwrap();
    drive.update(0.1, 100_000).unwrap();
    let r = drive.read().unwrap();
    // 328 counts × 2^-15 m in 0.1 s
    assert_close(r.rate_m_s, 0.100_097_66, 1e-6);
    assert_close(r.length_m, 50.0 + 1328.0 * M_PER_COUNT, 1e-5);
    finish_measuring(drive);
}

#[test]
fn turns_are_counted_across_the_zero_crossing_in_both_directions() {
    // 16300 → 84 is +168 counts through the wrap; back again is −168.
    let spi = angle_reads(&[16300, 84, 16300]);
    let mut drive = measuring(&spi, config());
    drive.update(0.1, 0).unwrap();
    let l0 = drive.read().unwrap().length_m;
    drive.update(0.1, 1).unwrap();
    let r1 = drive.read().unwrap();
    assert_close(r1.length_m - l0, 168.0 * M_PER_COUNT, 1e-5);
    assert_close(r1.rate_m_s, 168.0 * M_PER_COUNT / 0.1, 1e-5);
    assert!(
        r1.length_m > 50.0 + 0.5,
        "a full turn was added: {}",
        r1.length_m
    );
    drive.update(0.1, 2).unwrap();
    let r2 = drive.read().unwrap();
    assert_close(r2.length_m, l0, 1e-5);
    assert_close(r2.rate_m_s, -168.0 * M_PER_COUNT / 0.1, 1e-5);
    finish_measuring(drive);
}

#[test]
fn encoder_counting_down_while_paying_out_is_handled_by_the_sign_option() {
    let cfg = WinchConfig {
        counts_increase_paying_out: false,
        ..config()
    };
    let spi = angle_reads(&[84, 16300]);
    let mut drive = measuring(&spi, cfg);
    drive.update(0.1, 0).unwrap();
    drive.update(0.1, 1).unwrap();
    // counts fell by 168 through the wrap: that is paying out here
    assert_close(
        drive.read().unwrap().rate_m_s,
        168.0 * M_PER_COUNT / 0.1,
        1e-5,
    );
    finish_measuring(drive);
}

#[test]
fn parity_error_in_angle_frame_is_reported() {
    // 0x0001 has one '1' and no parity bit: odd frame.
    let spi = angle_read([0x00, 0x01]);
    let mut drive = build(&[], &[], &spi, config());
    let e = drive.update(0.1, 0).unwrap_err();
    assert_eq!(e, Error::Parity);
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    assert_eq!(drive.read().unwrap_err(), Error::NotReady);
    finish(drive);
}

#[test]
fn encoder_error_flag_is_reported_and_cleared_by_reading_errfl() {
    // EF set on angle 0: 0x4000 → parity set → 0xC000. ERRFL = PARERR (bit 2) → 0x8004.
    let mut spi = angle_read([0xC0, 0x00]);
    spi.extend(frame_tx(READ_ERRFL, [0x00, 0x00]));
    spi.extend(frame_tx(READ_NOP, [0x80, 0x04]));
    let mut drive = build(&[], &[], &spi, config());
    let e = drive.update(0.1, 0).unwrap_err();
    assert_eq!(
        e,
        Error::EncoderFlag {
            errfl: Some(0x0004)
        }
    );
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    finish(drive);
}

#[test]
fn spi_bus_error_is_reported_as_a_comm_error() {
    let pwm = PwmMock::new(&[PwmTx::max_duty_cycle(1000)]);
    let mut drive = match WinchDrive::new(pwm, PinMock::new(&[]), FailingSpi, config()) {
        Ok(d) => d,
        Err(r) => panic!("{:?}", r.error),
    };
    let e = drive.update(0.1, 0).unwrap_err();
    assert_eq!(e, Error::Spi(spi::ErrorKind::ModeFault));
    assert_eq!(e.kind(), ErrorKind::Comm);
    let (mut pwm, mut dir, _) = drive.destroy();
    pwm.done();
    dir.done();
}

#[test]
fn motor_is_cut_and_driver_fault_raised_after_too_many_missed_samples() {
    // max_missed_samples = 2: the third bad sample in a row cuts the motor (duty 0).
    let bad = [0x00, 0x01];
    let mut spi = angle_reads(&[0]);
    spi.extend(angle_read(bad));
    spi.extend(angle_read(bad));
    spi.extend(angle_read(bad));
    spi.extend(angle_reads(&[0]));
    let mut drive = build(
        &[
            PwmTx::set_duty_cycle(75),
            PwmTx::set_duty_cycle(0),
            // set-point 0.10, integrator reset by the cut: 0.10 + 0.5·0.10 = 0.150
            PwmTx::set_duty_cycle(150),
        ],
        &[PinTx::set(State::High)],
        &spi,
        config(),
    );
    drive.command_rate(0.5).unwrap();
    drive.update(0.1, 0).unwrap();
    assert_eq!(drive.update(0.1, 1), Err(Error::Parity));
    assert_eq!(drive.update(0.1, 2), Err(Error::Parity));
    assert!(
        !drive.read().unwrap().faults.driver_fault,
        "two misses are tolerated"
    );
    assert_eq!(drive.update(0.1, 3), Err(Error::Parity));
    let r = drive.read().unwrap();
    assert!(r.faults.driver_fault);
    assert!(r.faults.any_fault());
    assert_eq!(drive.duty_fraction(), 0.0);
    // a good sample clears the encoder fault and the loop resumes
    drive.update(0.1, 4).unwrap();
    assert!(!drive.read().unwrap().faults.driver_fault);
    finish(drive);
}

#[test]
fn command_beyond_max_rate_is_rejected_and_not_applied() {
    let spi = angle_reads(&[0]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(0)],
        &[PinTx::set(State::Low)],
        &spi,
        config(),
    );
    let e = drive.command_rate(0.51).unwrap_err();
    assert_eq!(e, Error::OutOfRange);
    assert_eq!(e.kind(), ErrorKind::OutOfRange);
    assert_eq!(drive.command_rate(f32::NAN), Err(Error::OutOfRange));
    assert_eq!(drive.command_rate(-0.6), Err(Error::OutOfRange));
    drive.update(0.1, 0).unwrap();
    assert_eq!(drive.setpoint_rate_m_s(), 0.0);
    finish(drive);
}

#[test]
fn rate_loop_applies_feedforward_and_pi_with_the_accel_slew() {
    // Setpoint slews 0.5 m/s² × 0.1 s = 0.05 m/s per update; drum held still.
    // 1st: e = 0.05, u = 1.0·0.05 + 0.5·0.05 = 0.075 → 75; I = 0.2·0.05·0.1 = 0.001
    // 2nd: e = 0.10, u = 0.10 + 0.05 + 0.001 = 0.151 → 151
    let spi = angle_reads(&[500, 500]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(75), PwmTx::set_duty_cycle(151)],
        &[PinTx::set(State::High)],
        &spi,
        config(),
    );
    drive.command_rate(0.5).unwrap();
    drive.update(0.1, 0).unwrap();
    assert_close(drive.setpoint_rate_m_s(), 0.05, 1e-6);
    drive.update(0.1, 1).unwrap();
    assert_close(drive.duty_fraction(), 0.151, 1e-5);
    finish(drive);
}

#[test]
fn reeling_in_drives_the_direction_pin_low() {
    // u = −0.075 → duty 75 with the pin low (high pays out)
    let spi = angle_reads(&[500]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(75)],
        &[PinTx::set(State::Low)],
        &spi,
        config(),
    );
    drive.command_rate(-0.5).unwrap();
    drive.update(0.1, 0).unwrap();
    assert_close(drive.duty_fraction(), -0.075, 1e-6);
    finish(drive);
}

#[test]
fn duty_never_exceeds_the_configured_fraction_of_pwm_full_scale() {
    let cfg = WinchConfig {
        kp_duty_s_m: 10.0,
        stall_updates: 1000,
        ..config()
    };
    let mut spi = Vec::new();
    for _ in 0..30 {
        spi.extend(angle_reads(&[500]));
    }
    let mut drive = match WinchDrive::new(
        RecordingPwm::default(),
        PinMock::new(&[PinTx::set(State::High)]),
        SpiMock::new(&spi),
        cfg,
    ) {
        Ok(d) => d,
        Err(r) => panic!("{:?}", r.error),
    };
    drive.command_rate(0.5).unwrap();
    for k in 0..30 {
        drive.update(0.1, k).unwrap();
    }
    let (pwm, mut dir, mut spi) = drive.destroy();
    dir.done();
    spi.done();
    assert_eq!(pwm.duties.iter().copied().max(), Some(900));
    assert!(pwm.duties.iter().all(|&d| d <= 900));
}

#[test]
fn integrator_does_not_wind_up_while_duty_is_saturated() {
    // Drum held still for 3 s at full command: the output saturates from the 2nd update.
    // Then the command drops to zero; once the set-point is back at zero the duty must be
    // the small integral from the unsaturated updates, not the 0.9 of a wound-up one.
    let cfg = WinchConfig {
        kp_duty_s_m: 10.0,
        stall_updates: 1000,
        ..config()
    };
    let n = 50;
    let mut spi = Vec::new();
    for _ in 0..n {
        spi.extend(angle_reads(&[500]));
    }
    let mut drive = match WinchDrive::new(
        RecordingPwm::default(),
        PinMock::new(&[PinTx::set(State::High)]),
        SpiMock::new(&spi),
        cfg,
    ) {
        Ok(d) => d,
        Err(r) => panic!("{:?}", r.error),
    };
    drive.command_rate(0.5).unwrap();
    for k in 0..30 {
        drive.update(0.1, k).unwrap();
    }
    assert_close(drive.duty_fraction(), 0.9, 1e-6);
    drive.command_rate(0.0).unwrap();
    for k in 30..n {
        drive.update(0.1, k).unwrap();
    }
    assert_eq!(drive.setpoint_rate_m_s(), 0.0);
    let (pwm, mut dir, mut spi) = drive.destroy();
    dir.done();
    spi.done();
    let last = *pwm.duties.last().unwrap();
    assert!(last <= 5, "integrator wound up: final duty {last}");
}

#[test]
fn stalled_drum_raises_the_stall_fault_and_cuts_the_motor() {
    // kp = 10: u1 = 0.05 + 0.5 = 0.55 → 550; from the 2nd update saturated at 900.
    // stall_updates = 3 saturated, still updates → the 4th update latches the stall.
    let cfg = WinchConfig {
        kp_duty_s_m: 10.0,
        ..config()
    };
    let spi = angle_reads(&[500, 501, 500, 502, 502, 502]);
    let mut drive = build(
        &[
            PwmTx::set_duty_cycle(550),
            PwmTx::set_duty_cycle(900),
            PwmTx::set_duty_cycle(900),
            PwmTx::set_duty_cycle(0),
            PwmTx::set_duty_cycle(0),
            // after clear_faults the loop restarts from a zero set-point: 0.05 → 550 again
            PwmTx::set_duty_cycle(550),
        ],
        &[PinTx::set(State::High)],
        &spi,
        cfg,
    );
    drive.command_rate(0.5).unwrap();
    for k in 0..3 {
        drive.update(0.1, k).unwrap();
        assert!(!drive.read().unwrap().faults.stalled, "update {k}");
    }
    drive.update(0.1, 3).unwrap();
    let r = drive.read().unwrap();
    assert!(r.faults.stalled);
    assert!(r.faults.any_fault());
    drive.update(0.1, 4).unwrap();
    assert_eq!(drive.duty_fraction(), 0.0);
    drive.clear_faults();
    drive.update(0.1, 5).unwrap();
    assert!(!drive.read().unwrap().faults.stalled);
    finish(drive);
}

#[test]
fn runaway_drum_latches_the_runaway_fault() {
    // 4000 counts in 0.1 s = 1.22 m/s, above runaway_rate_m_s = 1.0
    let spi = angle_reads(&[0, 4000]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(0), PwmTx::set_duty_cycle(0)],
        &[PinTx::set(State::Low)],
        &spi,
        config(),
    );
    drive.update(0.1, 0).unwrap();
    drive.update(0.1, 1).unwrap();
    let r = drive.read().unwrap();
    assert!(r.faults.runaway);
    assert!(r.faults.any_fault());
    finish(drive);
}

#[test]
fn drive_at_max_stop_refuses_to_pay_out_but_reels_in() {
    // 99.99 m + 400 counts × 2^-15 m = 100.0022 m ≥ max_length_m
    let cfg = WinchConfig {
        length_at_zero_m: 99.99,
        ..config()
    };
    let spi = angle_reads(&[400, 400]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(0), PwmTx::set_duty_cycle(75)],
        &[PinTx::set(State::Low)],
        &spi,
        cfg,
    );
    drive.command_rate(0.3).unwrap();
    drive.update(0.1, 0).unwrap();
    let r = drive.read().unwrap();
    assert!(r.faults.at_max_stop);
    assert!(!r.faults.at_min_stop);
    assert!(!r.faults.any_fault(), "a stop is not a fault");
    assert_eq!(drive.setpoint_rate_m_s(), 0.0);
    drive.command_rate(-0.3).unwrap();
    drive.update(0.1, 1).unwrap();
    assert_close(drive.duty_fraction(), -0.075, 1e-6);
    finish(drive);
}

#[test]
fn drive_at_min_stop_is_flagged() {
    let cfg = WinchConfig {
        length_at_zero_m: 19.0,
        ..config()
    };
    let spi = angle_reads(&[0]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(0)],
        &[PinTx::set(State::Low)],
        &spi,
        cfg,
    );
    drive.command_rate(-0.3).unwrap();
    drive.update(0.1, 0).unwrap();
    assert!(drive.read().unwrap().faults.at_min_stop);
    assert_eq!(drive.duty_fraction(), 0.0);
    finish(drive);
}

#[test]
fn pwm_error_is_reported_as_a_comm_error() {
    let spi = angle_reads(&[0]);
    let mut drive = build(
        &[PwmTx::set_duty_cycle(75).with_error(MockError::Io(std::io::ErrorKind::NotConnected))],
        &[PinTx::set(State::High)],
        &spi,
        config(),
    );
    drive.command_rate(0.5).unwrap();
    let e = drive.update(0.1, 0).unwrap_err();
    assert!(matches!(e, Error::Pwm(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Comm);
    finish(drive);
}

#[test]
fn direction_pin_error_is_reported_and_no_duty_is_written() {
    let spi = angle_reads(&[0]);
    let mut drive = build(
        &[],
        &[PinTx::set(State::High).with_error(MockError::Io(std::io::ErrorKind::NotConnected))],
        &spi,
        config(),
    );
    drive.command_rate(0.5).unwrap();
    let e = drive.update(0.1, 0).unwrap_err();
    assert!(matches!(e, Error::Pin(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Comm);
    finish(drive);
}

#[test]
fn update_with_a_period_far_from_the_configured_one_is_rejected() {
    let mut drive = build(&[], &[], &[], config());
    for dt in [0.0, 0.04, 0.21, f32::NAN, -0.1] {
        let e = drive.update(dt, 0).unwrap_err();
        assert_eq!(e, Error::UpdatePeriod, "dt = {dt}");
        assert_eq!(e.kind(), ErrorKind::OutOfRange);
    }
    finish(drive);
}

#[test]
fn limits_are_the_configured_ones() {
    let drive = build(&[], &[], &[], config());
    assert_eq!(
        drive.limits(),
        WinchLimits {
            max_rate_m_s: 0.5,
            max_accel_m_s2: 0.5,
            min_length_m: 20.0,
            max_length_m: 100.0,
        }
    );
    finish(drive);
}

#[test]
fn length_can_be_re_referenced_after_power_up() {
    let spi = angle_reads(&[1234, 1234 + 3276]);
    let mut drive = measuring(&spi, config());
    drive.update(0.1, 0).unwrap();
    drive.set_length_m(60.0).unwrap();
    assert_close(drive.read().unwrap().length_m, 60.0, 1e-6);
    drive.update(0.1, 1).unwrap();
    assert_close(
        drive.read().unwrap().length_m,
        60.0 + 3276.0 * M_PER_COUNT,
        1e-5,
    );
    finish_measuring(drive);
}

#[test]
fn config_with_a_bad_field_is_rejected_by_name_and_the_parts_come_back() {
    let cases: [(WinchConfig, &str); 6] = [
        (
            WinchConfig {
                drum_circumference_m: 0.0,
                ..config()
            },
            "drum_circumference_m",
        ),
        (
            WinchConfig {
                max_length_m: 10.0,
                ..config()
            },
            "max_length_m",
        ),
        (
            WinchConfig {
                max_duty_fraction: 1.5,
                ..config()
            },
            "max_duty_fraction",
        ),
        (
            WinchConfig {
                runaway_rate_m_s: 0.4,
                ..config()
            },
            "runaway_rate_m_s",
        ),
        (
            WinchConfig {
                update_period_s: f32::NAN,
                ..config()
            },
            "update_period_s",
        ),
        (
            WinchConfig {
                stall_updates: 0,
                ..config()
            },
            "stall_updates",
        ),
    ];
    for (cfg, field) in cases {
        let pwm = PwmMock::new(&[PwmTx::max_duty_cycle(1000)]);
        match WinchDrive::new(pwm, PinMock::new(&[]), SpiMock::new(&[]), cfg) {
            Ok(_) => panic!("{field} accepted"),
            Err(r) => {
                assert_eq!(r.error.field, field);
                assert_eq!(r.error.kind(), ErrorKind::OutOfRange);
                let (mut pwm, mut dir, mut spi) = r.parts;
                pwm.done();
                dir.done();
                spi.done();
            }
        }
    }
}

#[test]
fn zero_pwm_full_scale_is_rejected() {
    let pwm = PwmMock::new(&[PwmTx::max_duty_cycle(0)]);
    match WinchDrive::new(pwm, PinMock::new(&[]), SpiMock::new(&[]), config()) {
        Ok(_) => panic!("accepted"),
        Err(r) => {
            assert_eq!(r.error.field, "pwm.max_duty_cycle");
            let (mut pwm, mut dir, mut spi) = r.parts;
            pwm.done();
            dir.done();
            spi.done();
        }
    }
}
