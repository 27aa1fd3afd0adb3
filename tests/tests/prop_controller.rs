//! Property: over arbitrary input SEQUENCES the controller never panics and never emits a
//! non-finite or out-of-limit command.
//!
//! A case is one sequence: a controller taken from a recorded closed-loop run (the real
//! controller against the simulator: new, in Check, early and late in Detumble, in
//! Stable; the scenario of record with offset and reel, and the tumbling case reel-only),
//! then 1–24 ticks whose inputs are the recorded ones with arbitrary corruptions: the
//! clock repeated, going backwards, jumping or failing to read; device read errors;
//! validity and fault flags; NaN, ±inf, ±MAX, subnormal, raw-bit or perturbed values in
//! any field; sample timestamps at 0, `u64::MAX`, far in the past or in the future; the
//! previous tick's write errors and held-command report; a pose stream lagging 0.1–3 s;
//! and sometimes a stretch of clean recorded ticks first. One tick in eight is a sustained
//! fault, its clock op and corruption repeated over 5–80 ticks: the clock frozen (then
//! running on from the frozen value) or jumping, the pose lagging, writes failing, the
//! held-command report wrong, the offset stage not homed. 100,000 cases
//! (docs/fuzzing_and_coverage.md has the step count and the wall time).
//!
//! Checked on every tick (`tst_testkit::guarantees::check_tick`, with its one documented
//! exception):
//! reel rate finite and within `±winch_max_rate_m_s`; its change per tick within
//! `winch_max_accel_m_s2 · tick_s`; each offset axis finite, within `±offset_travel_m`, its
//! change per tick within `offset_max_rate_m_s · tick_s`; every telemetry number finite.

use proptest::collection::vec;
use proptest::prelude::*;
use tst_controller::{Inputs, Outputs, WriteErrors};
use tst_hal::ErrorKind;
use tst_testkit::guarantees::check_tick;
use tst_testkit::hostile::inputs::{
    telecommand, tracks, Clock, Corruption, Held, Stamp, Value, N_FIELDS, N_HELD, POSE_LAG_US,
    SNAP_TICKS, SPECIAL, TICK_US, TRACK_TICKS,
};

// The recorded runs to start from and the corruptions: `tst_testkit::hostile::inputs`, shared
// with the fuzz target `fuzz/src/controller.rs`.

/// One arbitrary tick: clean recorded ticks first, then the clock and the corruption,
/// repeated on `repeat` more ticks.
#[derive(Debug, Clone)]
struct Tick {
    clean_before: u8,
    clock: Clock,
    corruption: Corruption,
    repeat: u8,
}

/// Mostly 0 (a clean tick keeps the state meaningful), sometimes one bit, sometimes any.
fn sparse_bits(bits: u32) -> impl Strategy<Value = u32> {
    prop_oneof![
        8 => Just(0u32),
        2 => (0..bits).prop_map(|k| 1u32 << k),
        1 => any::<u32>().prop_map(move |x| x & ((1u64 << bits) - 1) as u32),
    ]
}

fn clock() -> impl Strategy<Value = Clock> {
    prop_oneof![
        12 => Just(Clock::Next),
        1 => Just(Clock::Same),
        1 => any::<u32>().prop_map(Clock::Back),
        1 => any::<u32>().prop_map(Clock::Forward),
        1 => any::<u64>().prop_map(Clock::Raw),
    ]
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        (0..SPECIAL.len()).prop_map(Value::Special),
        any::<u32>().prop_map(Value::Bits),
        any::<i8>().prop_map(Value::Near),
        any::<i8>().prop_map(Value::Scale),
    ]
}

/// A device's write error: none, or any kind.
fn write_error() -> impl Strategy<Value = Option<ErrorKind>> {
    prop_oneof![
        1 => Just(None),
        2 => (0..ErrorKind::ALL.len()).prop_map(|k| Some(ErrorKind::ALL[k])),
    ]
}

fn write_errors() -> impl Strategy<Value = WriteErrors> {
    (write_error(), write_error()).prop_map(|(winch, offset)| WriteErrors { winch, offset })
}

fn held() -> impl Strategy<Value = Held> {
    (any::<bool>(), vec((0..N_HELD, value()), 0..=3)).prop_map(|(toggle_known, values)| Held {
        toggle_known,
        values,
    })
}

fn pose_lag() -> impl Strategy<Value = u32> {
    POSE_LAG_US.0..=POSE_LAG_US.1
}

/// An ordinary arbitrary tick: each corruption drawn sparsely so that state survives.
fn tick() -> impl Strategy<Value = Tick> {
    let stamp = prop_oneof![
        Just(Stamp::Zero),
        Just(Stamp::Max),
        any::<u64>().prop_map(Stamp::Raw),
        any::<u32>().prop_map(Stamp::Past),
        any::<u32>().prop_map(Stamp::Future),
    ];
    (
        (
            prop_oneof![19 => Just(0u8), 1 => 1..120u8],
            clock(),
            sparse_bits(7),
            sparse_bits(12),
            prop_oneof![3 => Just(Vec::new()), 1 => vec((0..N_FIELDS, value()), 1..4)],
            prop_oneof![5 => Just(Vec::new()), 1 => vec((0..6u8, stamp), 1..3)],
        ),
        (
            proptest::option::weighted(0.05, write_errors()),
            proptest::option::weighted(0.05, held()),
            proptest::option::weighted(0.05, pose_lag()),
            prop_oneof![15 => Just(0u8), 1 => 1..=64u8],
            proptest::option::weighted(
                0.05,
                (any::<u8>(), any::<u32>()).prop_map(|(sel, bits)| telecommand(sel, bits)),
            ),
        ),
    )
        .prop_map(
            |(
                (clean_before, clock, read_errors, flags, values, stamps),
                (write_errors, held, pose_lag_us, repeat, command),
            )| Tick {
                clean_before,
                clock,
                corruption: Corruption {
                    read_errors: read_errors as u8,
                    flags: flags as u16,
                    values,
                    stamps,
                    write_errors,
                    held,
                    pose_lag_us,
                    command,
                },
                repeat,
            },
        )
}

/// A sustained fault: one of the new inputs held over 5–80 ticks, otherwise clean.
fn sustained() -> impl Strategy<Value = Tick> {
    let not_homed = 1u16 << 11;
    let fault = prop_oneof![
        // the clock frozen (then on from the frozen value), or frozen at any raw value
        Just((Clock::Same, Corruption::default())),
        any::<u64>().prop_map(|t| (Clock::Raw(t), Corruption::default())),
        // the clock jumping forward or back on every tick, by up to 10 s
        (0..10_000_000u32).prop_map(|d| (Clock::Forward(d), Corruption::default())),
        (0..10_000_000u32).prop_map(|d| (Clock::Back(d), Corruption::default())),
        // a pose stream lagging inside and beyond the limit
        pose_lag().prop_map(|lag| (
            Clock::Next,
            Corruption {
                pose_lag_us: Some(lag),
                ..Corruption::default()
            }
        )),
        // writes failing, the held report wrong
        (write_errors(), proptest::option::of(held())).prop_map(|(e, held)| (
            Clock::Next,
            Corruption {
                write_errors: Some(e),
                held,
                ..Corruption::default()
            }
        )),
        held().prop_map(|h| (
            Clock::Next,
            Corruption {
                held: Some(h),
                ..Corruption::default()
            }
        )),
        // the offset stage not homed
        Just((
            Clock::Next,
            Corruption {
                flags: not_homed,
                ..Corruption::default()
            }
        )),
    ];
    (fault, 4..80u8).prop_map(|((clock, corruption), repeat)| Tick {
        clean_before: 0,
        clock,
        corruption,
        repeat,
    })
}

fn any_tick() -> impl Strategy<Value = Tick> {
    prop_oneof![7 => tick(), 1 => sustained()]
}

/// Run one case; `Err` describes the first violated guarantee.
fn run_case(track: usize, snap: usize, ticks: &[Tick]) -> Result<usize, String> {
    let track = &tracks()[track];
    let snap = &track.snaps[snap];
    let c = track.config;
    let mut ctl = snap.controller.clone();
    let mut prev = snap.prev;
    let mut idx = snap.next;
    let mut now = track.time_before(snap);
    let mut steps = 0;
    let mut step = |inp: &Inputs, prev: &mut Outputs| -> Result<(), String> {
        let out = ctl.step(inp);
        steps += 1;
        check_tick(&c, prev, &out)
            .map_err(|e| format!("{e}\nmode {:?}\ninputs {inp:?}", out.mode))?;
        *prev = out;
        Ok(())
    };
    for t in ticks {
        for _ in 0..t.clean_before {
            idx += 1;
            now = now.saturating_add(TICK_US);
            step(&track.base(idx, now), &mut prev)?;
        }
        for _ in 0..=t.repeat {
            now = t.clock.after(now);
            idx += 1;
            step(&track.corrupted(idx, now, &t.corruption), &mut prev)?;
        }
    }
    Ok(steps)
}

/// Tally of cases and controller steps, printed every 25,000 cases (`--nocapture`).
fn count(steps: usize) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static CASES: AtomicUsize = AtomicUsize::new(0);
    static STEPS: AtomicUsize = AtomicUsize::new(0);
    let c = CASES.fetch_add(1, Ordering::Relaxed) + 1;
    let s = STEPS.fetch_add(steps, Ordering::Relaxed) + steps;
    if c.is_multiple_of(25_000) {
        println!("{c} cases, {s} controller steps");
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 100_000,
        max_shrink_iters: 2_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn controller_never_panics_and_keeps_every_command_finite_and_inside_its_limits(
        track in 0..2usize,
        snap in 0..=SNAP_TICKS.len(),
        ticks in vec(any_tick(), 1..=24),
    ) {
        let r = run_case(track, snap, &ticks);
        if let Ok(n) = r {
            count(n);
        }
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }
}

/// The recorded runs really reach the states the cases start from.
#[test]
fn the_recorded_runs_reach_check_detumble_and_stable() {
    use tst_controller::Mode;
    let t = &tracks()[0];
    let modes: Vec<Mode> = t.snaps.iter().skip(1).map(|s| s.prev.mode).collect();
    assert!(modes.contains(&Mode::Detumble), "{modes:?}");
    assert!(modes.contains(&Mode::Stable), "{modes:?}");
    assert!(t.inputs.len() == TRACK_TICKS);
}
