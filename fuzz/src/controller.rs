//! Fuzz bytes → a sequence of controller inputs.
//!
//! Header: which recorded run (`tst_testkit::hostile::inputs`, shared with the property test
//! `tests/tests/prop_controller.rs`) and which snapshot of it to start from.
//! Then, per tick, one op byte `b` and what it asks for:
//!
//! - `b & 7`: the clock: 0–3 one tick on, 4 the same time again, 5 back by a `u32` of µs,
//!   6 forward by a `u32` of µs, 7 a raw `u64`;
//! - `b & 0x08`: a byte of read errors (clock, tug, pose, tension, direction, winch, offset);
//! - `b & 0x10`: a `u16` toggling the validity and device fault flags (bits 0–11; not
//!   homed is bit 11), whose top four bits ask for more:
//!   - bit 12: a byte of write errors for the previous tick's report
//!     (`WriteErrors::unpacked`: low nibble the winch, high nibble the offset; 0 none);
//!   - bit 13: a byte corrupting the held-command report (bit 0 toggles `held_known`,
//!     bits 1–2 how many of the held reel rate and offset commands are replaced, each a
//!     field byte and a value as below);
//!   - bit 14: a `u16` pose lag, `0.1 s + n·45 µs` (0.1–3.05 s: inside and beyond the
//!     controller's 1 s limit), the pose sample of that long ago with its old stamp;
//!   - bit 15: a byte `n`: this tick's clock op and corruption are repeated on the `n`
//!     following ticks (a clock frozen for `n` ticks, then running on from the frozen
//!     value; a pose stream lagging for seconds; writes failing; the stage not homed);
//! - `b & 0x20`: 1–8 value corruptions (field, then a value near it, special or raw);
//! - `b & 0x40`: 1–4 sample-timestamp corruptions (0, `u64::MAX`, raw, far past, future);
//! - `b & 0x80`: first up to 255 clean ticks of the recorded run (reach deep states cheaply).
//!
//! Uncorrupted fields follow the recorded run, its timestamps shifted onto the fuzzed clock.

use tst_controller::{Controller, Inputs, Outputs, WriteErrors};
use tst_testkit::hostile::inputs::{
    telecommand, tracks, Clock, Corruption, Held, Stamp, Value, POSE_LAG_US, SPECIAL, TICK_US,
};

use crate::check::{check_tick, same_bits};
use crate::tape::Tape;

/// Longest sequence decoded from one input.
pub const MAX_TICKS: usize = 4096;

/// A corrupted value read from the tape: special, raw bits, near or scaled.
fn value(tape: &mut Tape) -> Value {
    match tape.u8() {
        sel @ 0..=15 => Value::Special(usize::from(sel) % SPECIAL.len()),
        16..=47 => Value::Bits(tape.u32()),
        48..=175 => Value::Near(tape.u8() as i8),
        _ => Value::Scale(tape.u8() as i8),
    }
}

/// One decoded tick: how the clock moves, the corruption, and on how many following ticks
/// both repeat.
#[derive(Debug, Clone, PartialEq)]
pub struct Op {
    /// the clock op
    pub clock: Clock,
    /// the corruption of the inputs
    pub corruption: Corruption,
    /// the following ticks that repeat this one
    pub repeat: u8,
}

/// Decode one tick with op byte `b`.
pub fn decode_tick(tape: &mut Tape, b: u8) -> Op {
    let clock = match b & 7 {
        0..=3 => Clock::Next,
        4 => Clock::Same,
        5 => Clock::Back(tape.u32()),
        6 => Clock::Forward(tape.u32()),
        _ => Clock::Raw(tape.u64()),
    };
    let mut c = Corruption::default();
    let mut repeat = 0;
    if b & 0x08 != 0 {
        c.read_errors = tape.u8();
        // bit 7 (no device): a telecommand comes with the tick
        if c.read_errors & 0x80 != 0 {
            c.command = Some(telecommand(tape.u8(), tape.u32()));
        }
    }
    if b & 0x10 != 0 {
        c.flags = tape.u16();
        if c.flags & 1 << 12 != 0 {
            c.write_errors = Some(WriteErrors::unpacked(tape.u8()));
        }
        if c.flags & 1 << 13 != 0 {
            let h = tape.u8();
            let mut held = Held {
                toggle_known: h & 1 != 0,
                values: Vec::new(),
            };
            for _ in 0..(h >> 1) & 3 {
                let k = tape.u8();
                held.values.push((k, value(tape)));
            }
            c.held = Some(held);
        }
        if c.flags & 1 << 14 != 0 {
            c.pose_lag_us = Some(POSE_LAG_US.0 + u32::from(tape.u16()) * 45);
        }
        if c.flags & 1 << 15 != 0 {
            repeat = tape.u8();
        }
    }
    if b & 0x20 != 0 {
        for _ in 0..(tape.u8() % 8 + 1) {
            let k = tape.u8();
            c.values.push((k, value(tape)));
        }
    }
    if b & 0x40 != 0 {
        for _ in 0..(tape.u8() % 4 + 1) {
            let k = tape.u8();
            let s = match tape.u8() % 5 {
                0 => Stamp::Zero,
                1 => Stamp::Max,
                2 => Stamp::Raw(tape.u64()),
                3 => Stamp::Past(tape.u32()),
                _ => Stamp::Future(tape.u32()),
            };
            c.stamps.push((k, s));
        }
    }
    Op {
        clock,
        corruption: c,
        repeat,
    }
}

/// Run the sequence `data` decodes to; panic on any violated property.
pub fn run(data: &[u8]) {
    let mut tape = Tape::new(data);
    let all = tracks();
    let Some(track) = all.get(usize::from(tape.u8()) % all.len().max(1)) else {
        return;
    };
    let Some(snap) = track
        .snaps
        .get(usize::from(tape.u8()) % track.snaps.len().max(1))
    else {
        return;
    };
    let config = track.config;
    let mut ctl: Controller = snap.controller.clone();
    let mut twin = ctl.clone();
    let mut prev: Outputs = snap.prev;
    let mut idx = snap.next;
    let mut now = track.time_before(snap);
    let mut ticks = 0usize;
    let mut step = |inp: &Inputs, prev: &mut Outputs| {
        let out = ctl.step(inp);
        let out2 = twin.step(inp);
        if !same_bits(&out, &out2) {
            panic!("non-deterministic step on {inp:?}:\n{out:?}\n{out2:?}");
        }
        if let Err(e) = check_tick(&config, prev, &out) {
            panic!("{e}\nmode {:?}, inputs {inp:?}", out.mode);
        }
        *prev = out;
    };
    while !tape.is_empty() && ticks < MAX_TICKS {
        let b = tape.u8();
        if b & 0x80 != 0 {
            // clean ticks of the recorded run first
            let n = usize::from(tape.u8());
            for _ in 0..n.min(MAX_TICKS - ticks) {
                idx += 1;
                now = now.saturating_add(TICK_US);
                step(&track.base(idx, now), &mut prev);
                ticks += 1;
            }
        }
        let op = decode_tick(&mut tape, b);
        for _ in 0..=usize::from(op.repeat).min(MAX_TICKS.saturating_sub(ticks + 1)) {
            now = op.clock.after(now);
            idx += 1;
            step(&track.corrupted(idx, now, &op.corruption), &mut prev);
            ticks += 1;
        }
    }
}
