//! The checked frame and its receiver: the layout, and every rejection rule of
//! `link/src/checked.rs` with the byte stream delivered whole and in pieces of every size;
//! never a lost good frame, never a panic on arbitrary bytes.

use proptest::prelude::*;
use tst_controller::Inputs;
use tst_link::{
    crc16, encode_checked_frame, CheckedReceiver, HostMsg, Rejects, MAX_CHECKED_PAYLOAD,
    MAX_FRAME_BYTES, SYNC,
};

fn frame(msg: &HostMsg, seq: u16) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_BYTES];
    encode_checked_frame(msg, seq, &mut buf).unwrap().to_vec()
}

fn tick(k: u64) -> HostMsg {
    HostMsg::Tick(Inputs {
        t_us: 100_000 * k,
        ..Default::default()
    })
}

/// Feed `stream` in pieces of at most `piece` bytes, polling after each; the messages.
fn feed(rx: &mut CheckedReceiver, stream: &[u8], piece: usize) -> Vec<HostMsg> {
    let mut got = Vec::new();
    let mut rest = stream;
    loop {
        while let Some(m) = rx.poll::<HostMsg>() {
            got.push(m);
        }
        if rest.is_empty() {
            return got;
        }
        let space = rx.space();
        assert!(!space.is_empty());
        let n = space.len().min(rest.len()).min(piece);
        space[..n].copy_from_slice(&rest[..n]);
        rx.filled(n);
        rest = &rest[n..];
    }
}

/// Every piece size gives the same messages and counts.
fn run(stream: &[u8]) -> (Vec<HostMsg>, Rejects) {
    let mut whole = CheckedReceiver::new();
    let msgs = feed(&mut whole, stream, usize::MAX);
    for piece in [1, 2, 3, 7, 64, 200] {
        let mut rx = CheckedReceiver::new();
        assert_eq!(feed(&mut rx, stream, piece), msgs, "piece {piece}");
        assert_eq!(rx.rejects(), whole.rejects(), "piece {piece}");
    }
    (msgs, whole.rejects())
}

/// Garbage without a marker byte.
fn garbage(n: usize, seed: u8) -> Vec<u8> {
    (0..n)
        .map(|i| (i as u8).wrapping_mul(37).wrapping_add(seed))
        .map(|b| if b == SYNC[0] { 0 } else { b })
        .collect()
}

fn oversized(len: usize) -> Vec<u8> {
    let mut f = vec![SYNC[0], SYNC[1], 9, 0];
    f.extend((len as u16).to_le_bytes());
    f.extend(garbage(len, 3));
    let crc = crc16(&f[2..]);
    f.extend(crc.to_le_bytes());
    f
}

#[test]
fn crc16_is_ccitt_false() {
    assert_eq!(crc16(b"123456789"), 0x29B1);
    assert_eq!(crc16(b""), 0xFFFF);
}

#[test]
fn layout_marker_sequence_plain_frame_crc() {
    let f = frame(&HostMsg::Finish, 0x1234);
    // marker, seq 0x1234, length 1, variant 2 (Finish), CRC
    assert_eq!(&f[..7], &[0xA5, 0x5A, 0x34, 0x12, 1, 0, 2]);
    assert_eq!(f.len(), 9);
    assert_eq!(u16::from_le_bytes([f[7], f[8]]), crc16(&f[2..7]));
}

#[test]
fn clean_stream_every_message_once_nothing_rejected() {
    let msgs: Vec<HostMsg> = (0..20).map(tick).collect();
    let stream: Vec<u8> = msgs
        .iter()
        .enumerate()
        .flat_map(|(i, m)| frame(m, i as u16 + 1))
        .collect();
    let (got, rejects) = run(&stream);
    assert_eq!(got, msgs);
    assert_eq!(rejects, Rejects::default());
}

#[test]
fn each_kind_is_rejected_counted_and_the_next_good_frame_found() {
    // sequence numbers 1, 3, 5, ...: a gap is allowed (a newer number is enough)
    let good: Vec<Vec<u8>> = (0..8).map(|k| frame(&tick(k), 2 * k as u16 + 1)).collect();
    let mut flipped = good[3].clone();
    flipped[20] ^= 0x10;
    // sequence number 10, between good[4] and good[5]; variant 9: there is none such
    let mut wrong_payload = vec![SYNC[0], SYNC[1], 10, 0, 1, 0, 9];
    let crc = crc16(&wrong_payload[2..]);
    wrong_payload.extend(crc.to_le_bytes());
    let stream: Vec<u8> = [
        good[0].clone(),
        garbage(37, 1), // garbage
        good[1].clone(),
        good[2][..50].to_vec(), // truncated, the rest arrives
        good[2].clone(),
        flipped, // bad CRC
        good[3].clone(),
        oversized(MAX_CHECKED_PAYLOAD + 1), // oversized, sent whole
        good[4].clone(),
        good[1].clone(),       // replayed (older)
        good[4].clone(),       // replayed (the same)
        wrong_payload,         // malformed
        good[5][..7].to_vec(), // truncated right after its header
        good[5].clone(),
        garbage(3, 7),
        good[6][..100].to_vec(), // several in a row
        good[0].clone(),
        good[7].clone(),
    ]
    .concat();
    let (got, rejects) = run(&stream);
    let want: Vec<HostMsg> = [0, 1, 2, 3, 4, 5, 7].map(tick).to_vec();
    // tick 6 was sent only truncated: it is not there to be received
    assert_eq!(got, want);
    assert_eq!(
        rejects,
        Rejects {
            garbage: 2,
            bad_crc: 1,
            truncated: 3,
            oversized: 1,
            replayed: 3,
            malformed: 1,
        }
    );
}

#[test]
fn a_truncated_frame_longer_than_what_follows_is_cut_not_waited_for() {
    // a Config's header announces more than the Tick behind it holds
    let config = frame(
        &HostMsg::Config(tst_controller::Config::scenario_of_record()),
        1,
    );
    let t = frame(&tick(1), 2);
    assert!(config.len() > 100 + t.len());
    let stream = [config[..100].to_vec(), t].concat();
    let (got, rejects) = run(&stream);
    assert_eq!(got, vec![tick(1)]);
    assert_eq!(
        rejects,
        Rejects {
            truncated: 1,
            ..Rejects::default()
        }
    );
}

#[test]
fn a_large_oversized_frame_is_skipped_through_several_buffers() {
    let stream = [
        frame(&tick(0), 1),
        oversized(3000),
        frame(&tick(1), 2),
        garbage(2500, 9),
        frame(&tick(2), 3),
    ]
    .concat();
    let (got, rejects) = run(&stream);
    assert_eq!(got, vec![tick(0), tick(1), tick(2)]);
    assert_eq!(
        rejects,
        Rejects {
            oversized: 1,
            garbage: 1,
            ..Rejects::default()
        }
    );
}

#[test]
fn sequence_numbers_wrap_and_may_skip() {
    let seqs = [1u16, 20_000, 40_000, 60_000, 65_535, 0, 1, 3, 32_770];
    let stream: Vec<u8> = seqs
        .iter()
        .enumerate()
        .flat_map(|(k, &s)| frame(&tick(k as u64), s))
        .collect();
    let (got, rejects) = run(&stream);
    assert_eq!(got.len(), seqs.len());
    assert_eq!(rejects, Rejects::default());
    // half the circle or more back is old: 3 + 32_768 = 32_771 ahead of 3 is behind
    let stream = [frame(&tick(0), 3), frame(&tick(1), 32_771)].concat();
    assert_eq!(run(&stream).1.replayed, 1);
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic_and_a_good_frame_after_them_is_received(
        noise in proptest::collection::vec(any::<u8>(), 0..3000),
        piece in 1usize..300,
    ) {
        // the marker may occur in the noise; a candidate it starts can hold at most
        // MAX_CHECKED_PAYLOAD + 8 bytes, so enough good frames behind it always get through
        let mut rx = CheckedReceiver::new();
        let mut stream = noise.clone();
        for k in 0..8 {
            stream.extend(frame(&tick(k), 30_000 + k as u16));
        }
        let got = feed(&mut rx, &stream, piece);
        prop_assert!(got.contains(&tick(7)), "last good frame lost: {got:?}");
    }
}

#[test]
fn a_tick_frame_is_197_bytes_and_a_config_fits_the_receiver() {
    let config = frame(
        &HostMsg::Config(tst_controller::Config::scenario_of_record()),
        1,
    );
    let reply = tst_link::TargetMsg::Tick(tst_link::TickReply {
        outputs: tst_controller::Outputs::default(),
        step_systicks: 0,
        rejects: Rejects::default(),
    });
    let mut buf = [0u8; MAX_FRAME_BYTES];
    let reply = tst_link::encode(&reply, &mut buf).unwrap().len();
    eprintln!(
        "checked Config frame {} B; Tick reply payload {reply} B",
        config.len()
    );
    assert_eq!(frame(&tick(1), 2).len(), 197);
    assert!(config.len() <= MAX_CHECKED_PAYLOAD + tst_link::CHECKED_OVERHEAD);
}

/// The stream positions a receiver that notes arrival times relies on: after any number of
/// shifts of the buffer, `last_frame_start` is the index of the marker of the frame just
/// handed out, `stream_end` the count of bytes handed in, and `last_seq` its number.
#[test]
fn the_stream_index_of_each_frame_handed_out_is_its_markers() {
    let mut stream = Vec::new();
    let mut starts = Vec::new();
    for k in 1..=200u16 {
        // garbage of varying length between the frames (no marker byte in it)
        stream.extend(garbage(usize::from(k % 7), k as u8));
        starts.push(stream.len() as u32);
        stream.extend(frame(&tick(u64::from(k)), k));
    }
    let mut rx = CheckedReceiver::new();
    let mut got = Vec::new();
    for piece in stream.chunks(37) {
        let space = rx.space();
        space[..piece.len()].copy_from_slice(piece);
        rx.filled(piece.len());
        while let Some(m) = rx.poll::<HostMsg>() {
            got.push((m, rx.last_frame_start(), rx.last_seq()));
        }
    }
    assert_eq!(rx.stream_end(), stream.len() as u32);
    assert_eq!(got.len(), 200);
    for (k, (m, start, seq)) in got.into_iter().enumerate() {
        assert_eq!(m, tick(k as u64 + 1));
        assert_eq!(start, starts[k], "frame {}", k + 1);
        assert_eq!(seq, k as u16 + 1);
    }
}
