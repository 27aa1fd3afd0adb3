//! The two links: telemetry frames fit and go out without waiting; sensor frames are
//! decoded and stamped, and the receiver recovers from bad lengths, UART errors, cut
//! frames and undecodable payloads.

use embedded_hal_mock::eh1::serial::{Mock, Transaction as Serial};
use embedded_hal_nb::nb;
use embedded_hal_nb::serial::ErrorKind as UartError;
use tst_board::link::{FrameRx, FrameTx, RxError, TxError, RX_BYTES, TX_BYTES};
use tst_board::{BoardTelemetry, SensorMsg, StageState};
use tst_hal::{ErrorKind, RelativePoseSample, TetherDirectionSample, TugAttitudeSample};

fn frame(msg: &SensorMsg) -> Vec<u8> {
    let mut buf = [0u8; 256];
    match tst_link::encode_frame(msg, &mut buf) {
        Ok(f) => f.to_vec(),
        Err(e) => panic!("did not encode: {e}"),
    }
}

fn tug(age_us: u32) -> SensorMsg {
    SensorMsg::TugAttitude {
        age_us,
        sample: TugAttitudeSample {
            t_us: 123,
            q_nb1: [1.0, 0.0, 0.0, 0.0],
            omega_b1_rad_s: [0.0; 3],
            omega_on_n_rad_s: [0.0, 0.0, 0.001],
            valid: true,
        },
    }
}

#[test]
fn the_largest_telemetry_and_sensor_frames_fit_their_buffers() {
    let worst = BoardTelemetry {
        winch_write_error: Some(ErrorKind::Comm),
        offset_write_error: Some(ErrorKind::Comm),
        winch_cycle_error: Some(ErrorKind::Comm),
        stage: StageState::HomingFailed,
        stage_error: Some(ErrorKind::Comm),
        load_cell_error: Some(ErrorKind::Comm),
        ..BoardTelemetry::default()
    };
    let mut buf = [0u8; 1024];
    let n = tst_link::encode_frame(&worst, &mut buf).map(|f| f.len());
    assert_eq!(n, Ok(348), "the largest telemetry frame (docs/board.md)");
    const { assert!(348 <= TX_BYTES) };
    let largest_sensor = [
        tug(0),
        SensorMsg::Pose {
            age_us: 0,
            sample: RelativePoseSample::default(),
        },
        SensorMsg::Direction {
            age_us: 0,
            sample: TetherDirectionSample::default(),
        },
    ]
    .iter()
    .map(|m| frame(m).len())
    .max();
    assert_eq!(largest_sensor, Some(56));
    const { assert!(56 <= RX_BYTES) };
}

#[test]
fn a_telemetry_frame_goes_out_as_the_uart_takes_it_and_a_busy_transmitter_drops_the_next() {
    let msg = BoardTelemetry {
        tick: 7,
        ..BoardTelemetry::default()
    };
    let mut buf = [0u8; 512];
    let bytes = match tst_link::encode_frame(&msg, &mut buf) {
        Ok(f) => f.to_vec(),
        Err(e) => panic!("{e}"),
    };
    let mut uart = Mock::new(&[
        Serial::write(bytes[0]),
        Serial::write_error(bytes[1], nb::Error::WouldBlock),
    ]);
    let mut tx = FrameTx::new(uart.clone());
    assert_eq!(tx.start(&msg), Ok(()));
    assert!(tx.busy());
    assert_eq!(tx.start(&msg), Err(TxError::Busy), "one frame at a time");
    assert_eq!(tx.dropped_count(), 1);
    uart.done();
    uart.update_expectations(&[Serial::write_many(&bytes[1..])]);
    assert_eq!(tx.pump(), Ok(()));
    assert!(!tx.busy());
    uart.done();
}

#[test]
fn a_uart_error_abandons_the_frame_being_sent() {
    let mut uart = Mock::new(&[Serial::write_error(1, nb::Error::Other(UartError::Other))]);
    let mut tx = FrameTx::new(uart.clone());
    // a one-byte payload: `false`
    assert_eq!(tx.start(&false), Err(TxError::Uart(UartError::Other)));
    assert!(!tx.busy());
    assert_eq!(tx.dropped_count(), 1);
    uart.done();
}

#[test]
fn sensor_frames_are_decoded_and_stamped_at_their_first_byte_less_their_age() {
    let f = frame(&tug(1_500));
    let (first, rest) = f.split_at(10);
    let mut uart = Mock::new(&[
        Serial::read_many(first),
        Serial::read_error(nb::Error::WouldBlock),
        Serial::read_many(rest),
    ]);
    let mut rx = FrameRx::new(uart.clone(), 2_000);
    assert_eq!(rx.poll(10_000), Ok(None), "half a frame");
    let got = match rx.poll(10_500) {
        Ok(Some(r)) => r,
        other => panic!("expected a frame, got {other:?}"),
    };
    assert_eq!(got.start_us, 10_000);
    match got.msg {
        SensorMsg::TugAttitude { sample, .. } => assert_eq!(sample.t_us, 10_000 - 1_500),
        other => panic!("wrong message {other:?}"),
    }
    assert_eq!(rx.frames_count(), 1);
    uart.done();
}

#[test]
fn after_a_bad_length_the_receiver_discards_until_a_pause_then_takes_the_next_frame() {
    let good = frame(&tug(0));
    // a header announcing 0x7FFF bytes, then what would have been its payload
    let mut uart = Mock::new(&[
        Serial::read_many(vec![0xFF, 0x7F]),
        Serial::read_many(good.clone()),
        Serial::read_error(nb::Error::WouldBlock),
        Serial::read_many(good.clone()),
    ]);
    let mut rx = FrameRx::new(uart.clone(), 2_000);
    assert_eq!(rx.poll(1_000), Err(RxError::Length(0x7FFF)));
    // the frame right behind the bad header is inside the same burst: discarded
    assert_eq!(rx.poll(1_100), Ok(None));
    // after a pause longer than the gap, the next frame is taken
    assert!(matches!(rx.poll(5_000), Ok(Some(_))));
    assert_eq!((rx.frames_count(), rx.rejected_count()), (1, 1));
    uart.done();
}

#[test]
fn a_frame_cut_by_a_pause_is_dropped_and_the_next_byte_starts_a_frame() {
    let good = frame(&tug(0));
    let mut uart = Mock::new(&[
        Serial::read_many(&good[..5]),
        Serial::read_error(nb::Error::WouldBlock),
        Serial::read_many(good.clone()),
    ]);
    let mut rx = FrameRx::new(uart.clone(), 2_000);
    assert_eq!(rx.poll(1_000), Ok(None));
    assert_eq!(rx.poll(4_000), Err(RxError::Cut));
    assert!(matches!(rx.poll(4_000), Ok(Some(_))));
    uart.done();
}

#[test]
fn a_uart_overrun_drops_the_frame_and_the_burst() {
    let good = frame(&tug(0));
    let mut uart = Mock::new(&[
        Serial::read_many(&good[..5]),
        Serial::read_error(nb::Error::Other(UartError::Overrun)),
        Serial::read_many(&good[5..]),
        Serial::read_error(nb::Error::WouldBlock),
        Serial::read_many(good.clone()),
    ]);
    let mut rx = FrameRx::new(uart.clone(), 2_000);
    assert_eq!(rx.poll(1_000), Err(RxError::Uart(UartError::Overrun)));
    assert_eq!(
        rx.poll(1_100),
        Ok(None),
        "the rest of the burst is discarded"
    );
    assert!(matches!(rx.poll(9_000), Ok(Some(_))));
    uart.done();
}

#[test]
fn an_undecodable_payload_is_refused_and_the_frame_behind_it_is_taken() {
    // a well-framed payload whose variant index (9) is no SensorMsg
    let mut bad = vec![1, 0, 9];
    bad.extend(frame(&tug(0)));
    let mut uart = Mock::new(&[Serial::read_many(bad)]);
    let mut rx = FrameRx::new(uart.clone(), 2_000);
    assert!(matches!(rx.poll(1_000), Err(RxError::Decode(_))));
    assert!(matches!(rx.poll(1_000), Ok(Some(_))));
    uart.done();
}
