//! The two links, in checked frames: telemetry frames fit and go out without waiting;
//! sensor frames are decoded and stamped, and the receiver skips what fails its checks
//! (bad lengths, UART errors, cut frames, undecodable payloads, a noisy line) without
//! losing the good frame behind it, and counts each refusal.

use std::collections::VecDeque;

use embedded_hal_mock::eh1::serial::{Mock, Transaction as Serial};
use embedded_hal_nb::nb;
use embedded_hal_nb::serial::{ErrorKind as UartError, ErrorType, Read};
use tst_board::link::{FrameRx, FrameTx, RxError, TxError, RX_BYTES, TX_BYTES};
use tst_board::{BoardTelemetry, SensorMsg, StageState};
use tst_hal::{ErrorKind, RelativePoseSample, TetherDirectionSample, TugAttitudeSample};

fn frame(msg: &SensorMsg) -> Vec<u8> {
    numbered(msg, 1)
}

fn numbered(msg: &SensorMsg, seq: u16) -> Vec<u8> {
    let mut buf = [0u8; 256];
    match tst_link::encode_checked_frame(msg, seq, &mut buf) {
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
    let mut outputs = tst_controller::Outputs::default();
    // the largest acknowledgement: a command with a payload, refused
    outputs.telemetry.command = Some(tst_controller::CommandAck {
        command: tst_controller::Telecommand::SetPrecheckBudget { budget_s: 1.0 },
        refused: Some(tst_controller::CommandRefusal::OutOfRange),
    });
    let worst = BoardTelemetry {
        outputs,
        winch_write_error: Some(ErrorKind::Comm),
        offset_write_error: Some(ErrorKind::Comm),
        winch_cycle_error: Some(ErrorKind::Comm),
        stage: StageState::HomingFailed,
        stage_error: Some(ErrorKind::Comm),
        load_cell_error: Some(ErrorKind::Comm),
        ..BoardTelemetry::default()
    };
    let mut buf = [0u8; 1024];
    let n = tst_link::encode_checked_frame(&worst, 1, &mut buf).map(|f| f.len());
    assert_eq!(n, Ok(390), "the largest telemetry frame (docs/board.md)");
    const { assert!(390 <= TX_BYTES) };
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
    assert_eq!(largest_sensor, Some(62));
    const { assert!(62 <= RX_BYTES) };
}

#[test]
fn a_telemetry_frame_goes_out_as_the_uart_takes_it_and_a_busy_transmitter_drops_the_next() {
    let msg = BoardTelemetry {
        tick: 7,
        ..BoardTelemetry::default()
    };
    let mut buf = [0u8; 512];
    let bytes = match tst_link::encode_checked_frame(&msg, 1, &mut buf) {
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
    let mut uart = Mock::new(&[Serial::write_error(
        tst_link::SYNC[0],
        nb::Error::Other(UartError::Other),
    )]);
    let mut tx = FrameTx::new(uart.clone());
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
    let mut rx = FrameRx::new(uart.clone());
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
fn a_header_announcing_too_much_is_refused_and_the_frame_behind_it_is_taken() {
    let good = numbered(&tug(0), 2);
    // a marker and a header announcing 0x7FFF bytes
    let mut uart = Mock::new(&[
        Serial::read_many(vec![0xA5, 0x5A, 1, 0, 0xFF, 0x7F]),
        Serial::read_many(good.clone()),
    ]);
    let mut rx = FrameRx::new(uart.clone());
    // 68 bytes: more than one poll takes
    assert_eq!(rx.poll(1_000), Ok(None));
    assert!(
        matches!(rx.poll(1_100), Ok(Some(_))),
        "the good frame behind it"
    );
    assert_eq!(rx.rejects().oversized, 1);
    assert_eq!((rx.frames_count(), rx.rejected_count()), (1, 1));
    uart.done();
}

#[test]
fn a_frame_cut_short_by_the_next_is_refused_as_truncated_and_the_next_is_taken() {
    let first = numbered(&tug(0), 1);
    let second = numbered(&tug(0), 2);
    let mut uart = Mock::new(&[
        Serial::read_many(&first[..20]),
        Serial::read_error(nb::Error::WouldBlock),
        Serial::read_many(second.clone()),
        Serial::read_error(nb::Error::WouldBlock),
    ]);
    let mut rx = FrameRx::new(uart.clone());
    assert_eq!(rx.poll(1_000), Ok(None), "waits for the rest of the first");
    // the second frame starts inside what the first announced: the first is truncated
    let got = rx.poll(4_000);
    assert!(matches!(got, Ok(Some(r)) if r.start_us == 4_000), "{got:?}");
    assert_eq!(rx.poll(4_000), Ok(None));
    assert_eq!(rx.rejects().truncated, 1);
    assert_eq!((rx.frames_count(), rx.rejected_count()), (1, 1));
    uart.done();
}

#[test]
fn a_uart_overrun_is_reported_and_the_frame_it_cut_is_refused_but_not_the_next() {
    let first = numbered(&tug(0), 1);
    let second = numbered(&tug(0), 2);
    let mut uart = Mock::new(&[
        Serial::read_many(&first[..5]),
        Serial::read_error(nb::Error::Other(UartError::Overrun)),
        // the byte the overrun lost
        Serial::read_many(&first[6..]),
        Serial::read_many(second.clone()),
        Serial::read_error(nb::Error::WouldBlock),
    ]);
    let mut rx = FrameRx::new(uart.clone());
    assert_eq!(rx.poll(1_000), Err(RxError::Uart(UartError::Overrun)));
    // 118 bytes: two polls
    assert_eq!(rx.poll(1_100), Ok(None));
    assert!(matches!(rx.poll(1_200), Ok(Some(_))), "the next frame");
    assert_eq!(rx.poll(1_200), Ok(None));
    assert_eq!(rx.frames_count(), 1);
    // the overrun and the frame it cut (truncated by the next)
    assert_eq!(rx.rejects().truncated, 1);
    assert_eq!(rx.rejected_count(), 2);
    uart.done();
}

#[test]
fn an_undecodable_payload_is_refused_and_the_frame_behind_it_is_taken() {
    // a good checked frame whose payload (variant index 9) is no SensorMsg
    let mut buf = [0u8; 64];
    let mut bad = match tst_link::encode_checked_frame(&9u32, 1, &mut buf) {
        Ok(f) => f.to_vec(),
        Err(e) => panic!("{e}"),
    };
    bad.extend(numbered(&tug(0), 2));
    let mut uart = Mock::new(&[Serial::read_many(bad)]);
    let mut rx = FrameRx::new(uart.clone());
    assert!(matches!(rx.poll(1_000), Err(RxError::Decode(_))));
    assert!(matches!(rx.poll(1_000), Ok(Some(_))));
    assert_eq!(rx.rejects().malformed, 1);
    uart.done();
}

// ---- a noisy line -------------------------------------------------------------------

/// A UART that hands out a byte stream in bursts (`WouldBlock` between them).
struct Line {
    bytes: VecDeque<u8>,
    /// bytes left in the current burst
    burst: usize,
}

impl ErrorType for Line {
    type Error = UartError;
}

impl Read<u8> for Line {
    fn read(&mut self) -> nb::Result<u8, UartError> {
        if self.burst == 0 {
            return Err(nb::Error::WouldBlock);
        }
        self.burst -= 1;
        self.bytes.pop_front().ok_or(nb::Error::WouldBlock)
    }
}

/// xorshift64: the same stream on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// [-] true with probability `p`
    fn chance(&mut self, p: f64) -> bool {
        (self.next() % 1_000_000) as f64 / 1.0e6 < p
    }
    fn float(&mut self) -> f32 {
        (self.next() % 2_000_001) as f32 / 1.0e6 - 1.0
    }
}

fn random_msg(rng: &mut Rng, k: u32) -> SensorMsg {
    let f = |rng: &mut Rng| rng.float();
    match rng.next() % 3 {
        0 => SensorMsg::TugAttitude {
            age_us: k,
            sample: TugAttitudeSample {
                t_us: u64::from(k),
                q_nb1: [f(rng), f(rng), f(rng), f(rng)],
                omega_b1_rad_s: [f(rng), f(rng), f(rng)],
                omega_on_n_rad_s: [f(rng), f(rng), f(rng)],
                valid: rng.next().is_multiple_of(2),
            },
        },
        1 => SensorMsg::Pose {
            age_us: k,
            sample: RelativePoseSample {
                t_us: u64::from(k),
                q_b1b2: [f(rng), f(rng), f(rng), f(rng)],
                r_b1_m: [50.0 * f(rng), f(rng), f(rng)],
                valid: rng.next().is_multiple_of(2),
            },
        },
        _ => SensorMsg::Direction {
            age_us: k,
            sample: TetherDirectionSample {
                t_us: u64::from(k),
                u_b1: [f(rng), f(rng), f(rng)],
                valid: rng.next().is_multiple_of(2),
            },
        },
    }
}

/// Issue 20's check: 10,000 sensor frames over a line that flips a bit in 1 % of the bytes
/// and drops 1 % of them. Nothing corrupt is accepted (every message handed out is the one
/// its sender numbered so, bit for bit); every frame the noise did not touch is handed out,
/// the one after a corrupted frame included; and the refusals account for the corrupted
/// frames.
#[test]
fn a_noisy_line_never_delivers_a_corrupt_sample_and_loses_no_good_frame() {
    const FRAMES: u32 = 10_000;
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut sent = Vec::new();
    let mut stream = VecDeque::new();
    // which frames the noise touched
    let mut hit = Vec::new();
    let (mut flips, mut drops) = (0u32, 0u32);
    for k in 1..=FRAMES {
        let msg = random_msg(&mut rng, k);
        let bytes = numbered(&msg, k as u16);
        let mut touched = false;
        for &b in &bytes {
            if rng.chance(0.01) {
                drops += 1;
                touched = true;
                continue;
            }
            if rng.chance(0.01) {
                flips += 1;
                touched = true;
                stream.push_back(b ^ (1 << (rng.next() % 8)));
            } else {
                stream.push_back(b);
            }
        }
        sent.push(msg);
        hit.push(touched);
    }
    let corrupted = hit.iter().filter(|&&h| h).count();
    let line = Line {
        bytes: stream,
        burst: 0,
    };
    let mut rx = FrameRx::new(line);
    let mut got: Vec<SensorMsg> = Vec::new();
    let mut now_us = 0u64;
    // serviced every millisecond, a few dozen bytes each time, as the board does
    loop {
        now_us += 1_000;
        let burst = 1 + (rng.next() % 80) as usize;
        let more = {
            let line = rx.uart_mut();
            line.burst = burst;
            !line.bytes.is_empty()
        };
        loop {
            match rx.poll(now_us) {
                Ok(Some(r)) => got.push(r.msg),
                Ok(None) => break,
                Err(RxError::Decode(e)) => panic!("a corrupt frame passed its CRC: {e:?}"),
                Err(RxError::Uart(e)) => panic!("{e:?}"),
            }
        }
        if !more {
            break;
        }
    }
    // every message handed out is, bit for bit, one that was sent, in order (its sample
    // time is the board's stamp, not the sender's: compared without it)
    let mut next = 0usize;
    for m in &got {
        let at = sent[next..]
            .iter()
            .position(|s| s.stamped(0) == m.stamped(0))
            .unwrap_or_else(|| panic!("a message that was never sent: {m:?}"));
        next += at + 1;
    }
    let untouched = hit.iter().filter(|&&h| !h).count();
    let rejects = rx.rejects();
    println!(
        "{FRAMES} frames, {flips} bits flipped, {drops} bytes dropped: {corrupted} frames \
         corrupted, {} delivered ({untouched} untouched), rejects {rejects:?}",
        got.len()
    );
    assert_eq!(
        got.len(),
        untouched,
        "every untouched frame, and only those"
    );
    // the sequence numbers count the lost frames exactly: every corrupted frame up to the
    // last one delivered
    let last_good = hit.iter().rposition(|&h| !h).unwrap_or(0);
    let lost = hit[..last_good].iter().filter(|&&h| h).count();
    assert_eq!(
        rx.missed_count() as usize,
        lost,
        "missed by sequence number"
    );
    // the reasons: a run of corrupted frames back to back is one stretch the receiver
    // rejects, and costs at least one count (a dropped byte makes a frame claim the
    // start of the next, which is then not counted again); never more than two per frame
    // (a shortened length leaves the rest of its frame as garbage)
    let runs = hit.windows(2).filter(|w| !w[0] && w[1]).count() + usize::from(hit[0]);
    assert!(
        rejects.replayed == 0 && rejects.malformed == 0,
        "{rejects:?}"
    );
    assert!(
        rejects.total() as usize >= runs && rejects.total() as usize <= 2 * corrupted,
        "{rejects:?}: {runs} runs of corrupted frames, {corrupted} frames"
    );
    for (name, n) in [
        ("bad CRC", rejects.bad_crc),
        ("truncated", rejects.truncated),
        ("garbage", rejects.garbage),
        ("oversized", rejects.oversized),
    ] {
        assert!(n > 0, "no {name} among {rejects:?}");
    }
}
