//! Property: over arbitrary input SEQUENCES the controller never panics and never emits a
//! non-finite or out-of-limit command.
//!
//! A case is one sequence: a controller taken from a recorded closed-loop run (the real
//! controller against the simulator: new, in Check, early and late in Detumble, in
//! Stable; the scenario of record with offset and reel, and the tumbling case reel-only),
//! then 1–24 ticks whose inputs are the recorded ones with arbitrary corruptions: the
//! clock repeated, going backwards, jumping or failing to read; device read errors;
//! validity and fault flags; NaN, ±inf, ±MAX, subnormal, raw-bit or perturbed values in
//! any field; sample timestamps at 0, `u64::MAX`, far in the past or in the future; and
//! sometimes a stretch of clean recorded ticks first. 100,000 cases, about 5 million
//! controller steps (about 50 per case; docs/fuzzing_and_coverage.md has the numbers).
//!
//! Checked on every tick (`tst_sim::guarantees::check_tick`, with its one documented
//! exception):
//! reel rate finite and within `±winch_max_rate_m_s`; its change per tick within
//! `winch_max_accel_m_s2 · tick_s`; each offset axis finite, within `±offset_travel_m`, its
//! change per tick within `offset_max_rate_m_s · tick_s`; every telemetry number finite.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::OnceLock;

use proptest::collection::vec;
use proptest::prelude::*;
use tst_controller::{Config, Controller, Inputs, Outputs};
use tst_sim::flight::{controller_config, runner, FlightComputer, SimRunner};
use tst_sim::guarantees::check_tick;
use tst_sim::sim::{Policy, RunOptions, SimError, Simulation};
use tst_tests::load;

const TICK_US: u64 = 100_000;
/// Ticks after which the recorded controller is kept as a starting point.
const SNAP_TICKS: [usize; 5] = [3, 40, 200, 600, 1400];
const TRACK_TICKS: usize = 1500;

// ---- recorded runs to start from --------------------------------------------------------

#[derive(Clone)]
struct Snap {
    next: usize,
    controller: Controller,
    prev: Outputs,
}

struct Track {
    config: Config,
    inputs: Vec<Inputs>,
    snaps: Vec<Snap>,
}

#[derive(Default)]
struct Log {
    inputs: Vec<Inputs>,
    snaps: Vec<Snap>,
}

struct Recorder {
    runner: SimRunner,
    log: Rc<RefCell<Log>>,
}

impl FlightComputer for Recorder {
    fn tick(&mut self) -> Result<Outputs, String> {
        let out = self.runner.tick();
        let mut log = self.log.borrow_mut();
        log.inputs.push(*self.runner.last_inputs());
        let k = log.inputs.len();
        if SNAP_TICKS.contains(&k) {
            log.snaps.push(Snap {
                next: k,
                controller: self.runner.controller().clone(),
                prev: out,
            });
        }
        Ok(out)
    }
}

fn record(name: &str, policy: Policy, seed: u64) -> Track {
    let s = load(name);
    let offset = policy == Policy::OffsetReel;
    let config = controller_config(&s, offset);
    let log = Rc::new(RefCell::new(Log::default()));
    let l2 = log.clone();
    let mut sim = Simulation::with_flight_computer(&s, RunOptions { seed, policy }, |d| {
        let runner = runner(&s, d, offset).map_err(SimError::ControllerConfig)?;
        Ok(Some(
            Box::new(Recorder { runner, log: l2 }) as Box<dyn FlightComputer>
        ))
    })
    .unwrap();
    for _ in 0..TRACK_TICKS {
        sim.step().unwrap();
    }
    drop(sim);
    let log = log.take();
    assert_eq!(log.snaps.len(), SNAP_TICKS.len());
    let mut snaps = vec![Snap {
        next: 0,
        controller: Controller::new(config).unwrap(),
        prev: Outputs::default(),
    }];
    snaps.extend(log.snaps);
    Track {
        config,
        inputs: log.inputs,
        snaps,
    }
}

fn tracks() -> &'static [Track] {
    static TRACKS: OnceLock<Vec<Track>> = OnceLock::new();
    TRACKS.get_or_init(|| {
        vec![
            record("detumble.toml", Policy::OffsetReel, 1),
            record("tumbling.toml", Policy::ReelOnly, 2),
        ]
    })
}

fn shift(t: u64, by: i128) -> u64 {
    (i128::from(t) + by).clamp(0, i128::from(u64::MAX)) as u64
}

/// The recorded input at `idx` (the last one past the end), its timestamps moved onto `now`.
fn base(track: &Track, idx: usize, now: u64) -> Inputs {
    let mut i = track.inputs[idx.min(track.inputs.len() - 1)];
    let by = i128::from(now) - i128::from(i.t_us);
    i.t_us = now;
    for t in [
        &mut i.tug.t_us,
        &mut i.pose.t_us,
        &mut i.tension.t_us,
        &mut i.direction.t_us,
        &mut i.winch.t_us,
        &mut i.offset.t_us,
    ] {
        *t = shift(*t, by);
    }
    i
}

// ---- arbitrary ticks --------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Clock {
    Next,
    Same,
    Back(u32),
    Forward(u32),
    Raw(u64),
}

#[derive(Debug, Clone)]
enum Value {
    Special(usize),
    Bits(u32),
    Near(i8),
    Scale(i8),
}

#[derive(Debug, Clone)]
enum Stamp {
    Zero,
    Max,
    Raw(u64),
    Past(u32),
    Future(u32),
}

#[derive(Debug, Clone)]
struct Tick {
    clean_before: u8,
    clock: Clock,
    read_errors: u8,
    flags: u16,
    values: Vec<(u8, Value)>,
    stamps: Vec<(u8, Stamp)>,
}

const SPECIAL: [f32; 16] = [
    f32::NAN,
    -f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    0.0,
    -0.0,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1.0e-40,
    1.0e30,
    -1.0e30,
    1.0e5,
    -1.0e5,
    1.0,
    -1.0,
];

fn value(v: &Value, base: f32) -> f32 {
    match *v {
        Value::Special(k) => SPECIAL[k],
        Value::Bits(b) => f32::from_bits(b),
        Value::Near(d) => base + f32::from(d) * 1.0e-2 * (base.abs() + 1.0),
        Value::Scale(s) => base * f32::from(s) / 16.0,
    }
}

const N_FIELDS: u8 = 25;

fn field(i: &mut Inputs, k: u8) -> &mut f32 {
    let k = usize::from(k);
    match k {
        0..=3 => &mut i.tug.q_nb1[k],
        4..=6 => &mut i.tug.omega_b1_rad_s[k - 4],
        7..=9 => &mut i.tug.omega_on_n_rad_s[k - 7],
        10..=13 => &mut i.pose.q_b1b2[k - 10],
        14..=16 => &mut i.pose.r_b1_m[k - 14],
        17 => &mut i.tension.tension_n,
        18..=20 => &mut i.direction.u_b1[k - 18],
        21 => &mut i.winch.length_m,
        22 => &mut i.winch.rate_m_s,
        23 => &mut i.offset.u_m,
        _ => &mut i.offset.v_m,
    }
}

fn stamp(i: &mut Inputs, k: u8) -> &mut u64 {
    match k {
        0 => &mut i.tug.t_us,
        1 => &mut i.pose.t_us,
        2 => &mut i.tension.t_us,
        3 => &mut i.direction.t_us,
        4 => &mut i.winch.t_us,
        _ => &mut i.offset.t_us,
    }
}

/// Mostly 0 (a clean tick keeps the state meaningful), sometimes one bit, sometimes any.
fn sparse_bits(bits: u32) -> impl Strategy<Value = u32> {
    prop_oneof![
        8 => Just(0u32),
        2 => (0..bits).prop_map(|k| 1u32 << k),
        1 => any::<u32>().prop_map(move |x| x & ((1u64 << bits) - 1) as u32),
    ]
}

fn tick() -> impl Strategy<Value = Tick> {
    let clock = prop_oneof![
        12 => Just(Clock::Next),
        1 => Just(Clock::Same),
        1 => any::<u32>().prop_map(Clock::Back),
        1 => any::<u32>().prop_map(Clock::Forward),
        1 => any::<u64>().prop_map(Clock::Raw),
    ];
    let value = prop_oneof![
        (0..SPECIAL.len()).prop_map(Value::Special),
        any::<u32>().prop_map(Value::Bits),
        any::<i8>().prop_map(Value::Near),
        any::<i8>().prop_map(Value::Scale),
    ];
    let stamp = prop_oneof![
        Just(Stamp::Zero),
        Just(Stamp::Max),
        any::<u64>().prop_map(Stamp::Raw),
        any::<u32>().prop_map(Stamp::Past),
        any::<u32>().prop_map(Stamp::Future),
    ];
    (
        prop_oneof![19 => Just(0u8), 1 => 1..120u8],
        clock,
        sparse_bits(7),
        sparse_bits(12),
        prop_oneof![3 => Just(Vec::new()), 1 => vec((0..N_FIELDS, value), 1..4)],
        prop_oneof![5 => Just(Vec::new()), 1 => vec((0..6u8, stamp), 1..3)],
    )
        .prop_map(
            |(clean_before, clock, read_errors, flags, values, stamps)| Tick {
                clean_before,
                clock,
                read_errors: read_errors as u8,
                flags: flags as u16,
                values,
                stamps,
            },
        )
}

fn apply(t: &Tick, track: &Track, idx: usize, now: u64) -> Inputs {
    let mut i = base(track, idx, now);
    let e = t.read_errors;
    let r = &mut i.read_errors;
    r.clock = e & 1 != 0;
    r.tug = e & 2 != 0;
    r.pose = e & 4 != 0;
    r.tension = e & 8 != 0;
    r.direction = e & 16 != 0;
    r.winch = e & 32 != 0;
    r.offset = e & 64 != 0;
    let bit = |k: u32| t.flags & (1 << k) != 0;
    i.tug.valid ^= bit(0);
    i.pose.valid ^= bit(1);
    i.tension.valid ^= bit(2);
    i.direction.valid ^= bit(3);
    let w = &mut i.winch.faults;
    w.stalled |= bit(4);
    w.runaway |= bit(5);
    w.at_min_stop |= bit(6);
    w.at_max_stop |= bit(7);
    w.driver_fault |= bit(8);
    let o = &mut i.offset.faults;
    o.u_stuck |= bit(9);
    o.v_stuck |= bit(10);
    o.not_homed |= bit(11);
    for (k, v) in &t.values {
        let x = field(&mut i, *k);
        *x = value(v, *x);
    }
    for (k, s) in &t.stamps {
        *stamp(&mut i, *k) = match *s {
            Stamp::Zero => 0,
            Stamp::Max => u64::MAX,
            Stamp::Raw(x) => x,
            Stamp::Past(d) => now.saturating_sub(u64::from(d)),
            Stamp::Future(d) => now.saturating_add(u64::from(d)),
        };
    }
    i
}

/// Run one case; `Err` describes the first violated guarantee.
fn run_case(track: usize, snap: usize, ticks: &[Tick]) -> Result<usize, String> {
    let track = &tracks()[track];
    let snap = &track.snaps[snap];
    let c = track.config;
    let mut ctl = snap.controller.clone();
    let mut prev = snap.prev;
    let mut idx = snap.next;
    let mut now = snap.next.checked_sub(1).map_or(0, |k| track.inputs[k].t_us);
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
            step(&base(track, idx, now), &mut prev)?;
        }
        now = match t.clock {
            Clock::Next => now.saturating_add(TICK_US),
            Clock::Same => now,
            Clock::Back(d) => now.saturating_sub(u64::from(d)),
            Clock::Forward(d) => now.saturating_add(u64::from(d)),
            Clock::Raw(x) => x,
        };
        idx += 1;
        step(&apply(t, track, idx, now), &mut prev)?;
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
    if c % 25_000 == 0 {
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
        ticks in vec(tick(), 1..=24),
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
