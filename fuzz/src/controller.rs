//! Fuzz bytes → a sequence of controller inputs.
//!
//! Header: which recorded run ([`crate::track`]) and which snapshot of it to start from.
//! Then, per tick, one op byte `b` and what it asks for:
//!
//! - `b & 7`: the clock: 0–3 one tick on, 4 the same time again, 5 back by a `u32` of µs,
//!   6 forward by a `u32` of µs, 7 a raw `u64`;
//! - `b & 0x08`: a byte of read errors (clock, tug, pose, tension, direction, winch, offset);
//! - `b & 0x10`: a `u16` toggling the validity flags and setting the device fault flags;
//! - `b & 0x20`: 1–8 value corruptions (field, then a value near it, special or raw);
//! - `b & 0x40`: 1–4 sample-timestamp corruptions (0, `u64::MAX`, raw, far past, future);
//! - `b & 0x80`: first up to 255 clean ticks of the recorded run (reach deep states cheaply).
//!
//! Uncorrupted fields follow the recorded run, its timestamps shifted onto the fuzzed clock.

use tst_controller::{Controller, Inputs, Outputs};

use crate::check::{check_tick, same_bits};
use crate::tape::Tape;
use crate::track::{tracks, Track};

/// Longest sequence decoded from one input.
pub const MAX_TICKS: usize = 4096;
const TICK_US: u64 = 100_000;

fn shift(t: u64, by: i128) -> u64 {
    (i128::from(t) + by).clamp(0, i128::from(u64::MAX)) as u64
}

/// The recorded input at `idx` (the last one repeated past the end), moved onto `now`.
fn base(track: &Track, idx: usize, now: u64) -> Inputs {
    let mut i = track
        .inputs
        .get(idx.min(track.inputs.len().saturating_sub(1)))
        .copied()
        .unwrap_or_default();
    let by = i128::from(now) - i128::from(i.t_us);
    i.t_us = now;
    i.tug.t_us = shift(i.tug.t_us, by);
    i.pose.t_us = shift(i.pose.t_us, by);
    i.tension.t_us = shift(i.tension.t_us, by);
    i.direction.t_us = shift(i.direction.t_us, by);
    i.winch.t_us = shift(i.winch.t_us, by);
    i.offset.t_us = shift(i.offset.t_us, by);
    i
}

/// Number of corruptible scalar fields, see [`field`].
pub const N_FIELDS: u8 = 25;

/// The `k`-th corruptible scalar of `i`.
pub fn field(i: &mut Inputs, k: u8) -> &mut f32 {
    match k % N_FIELDS {
        0..=3 => &mut i.tug.q_nb1[usize::from(k % 4)],
        4..=6 => &mut i.tug.omega_b1_rad_s[usize::from((k - 4) % 3)],
        7..=9 => &mut i.tug.omega_on_n_rad_s[usize::from((k - 7) % 3)],
        10..=13 => &mut i.pose.q_b1b2[usize::from((k - 10) % 4)],
        14..=16 => &mut i.pose.r_b1_m[usize::from((k - 14) % 3)],
        17 => &mut i.tension.tension_n,
        18..=20 => &mut i.direction.u_b1[usize::from((k - 18) % 3)],
        21 => &mut i.winch.length_m,
        22 => &mut i.winch.rate_m_s,
        23 => &mut i.offset.u_m,
        _ => &mut i.offset.v_m,
    }
}

/// The `k`-th sample timestamp of `i`.
pub fn stamp(i: &mut Inputs, k: u8) -> &mut u64 {
    match k % 6 {
        0 => &mut i.tug.t_us,
        1 => &mut i.pose.t_us,
        2 => &mut i.tension.t_us,
        3 => &mut i.direction.t_us,
        4 => &mut i.winch.t_us,
        _ => &mut i.offset.t_us,
    }
}

/// Decode one tick with op byte `b` (the clock `now` and the recorded index `idx` advance).
pub fn decode_tick(
    tape: &mut Tape,
    b: u8,
    track: &Track,
    idx: &mut usize,
    now: &mut u64,
) -> Inputs {
    *now = match b & 7 {
        0..=3 => now.saturating_add(TICK_US),
        4 => *now,
        5 => now.saturating_sub(u64::from(tape.u32())),
        6 => now.saturating_add(u64::from(tape.u32())),
        _ => tape.u64(),
    };
    *idx += 1;
    let mut i = base(track, *idx, *now);
    if b & 0x08 != 0 {
        let e = tape.u8();
        let r = &mut i.read_errors;
        r.clock = e & 1 != 0;
        r.tug = e & 2 != 0;
        r.pose = e & 4 != 0;
        r.tension = e & 8 != 0;
        r.direction = e & 16 != 0;
        r.winch = e & 32 != 0;
        r.offset = e & 64 != 0;
    }
    if b & 0x10 != 0 {
        let f = tape.u16();
        let bit = |k: u32| f & (1 << k) != 0;
        i.tug.valid ^= bit(0);
        i.pose.valid ^= bit(1);
        i.tension.valid ^= bit(2);
        i.direction.valid ^= bit(3);
        let w = &mut i.winch.faults;
        w.stalled = bit(4);
        w.runaway = bit(5);
        w.at_min_stop = bit(6);
        w.at_max_stop = bit(7);
        w.driver_fault = bit(8);
        let o = &mut i.offset.faults;
        o.u_stuck = bit(9);
        o.v_stuck = bit(10);
        o.not_homed = bit(11);
    }
    if b & 0x20 != 0 {
        for _ in 0..(tape.u8() % 8 + 1) {
            let k = tape.u8();
            let x = field(&mut i, k);
            *x = tape.f32_near(*x);
        }
    }
    if b & 0x40 != 0 {
        for _ in 0..(tape.u8() % 4 + 1) {
            let k = tape.u8();
            let how = tape.u8();
            let n = *now;
            let t = stamp(&mut i, k);
            *t = match how % 5 {
                0 => 0,
                1 => u64::MAX,
                2 => tape.u64(),
                3 => n.saturating_sub(u64::from(tape.u32())),
                _ => n.saturating_add(u64::from(tape.u32())),
            };
        }
    }
    i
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
    let mut now = match snap.next.checked_sub(1) {
        Some(k) => track.inputs.get(k).map_or(0, |i| i.t_us),
        None => 0,
    };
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
                step(&base(track, idx, now), &mut prev);
                ticks += 1;
            }
        }
        let inp = decode_tick(&mut tape, b, track, &mut idx, &mut now);
        step(&inp, &mut prev);
        ticks += 1;
    }
}
