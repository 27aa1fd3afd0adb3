//! The integration and control loop does not touch the heap: after a warm-up, the per-tick
//! `Simulation::step` (sense, decide, integrate) makes no allocation, whichever integrator.
//!
//! A counting global allocator wraps the system one and counts only the allocations made
//! on the thread that runs the simulation (the test harness's own threads may allocate at
//! any time, more so on a loaded machine: counting them made the test flaky).
// A `GlobalAlloc` implementation is `unsafe` by definition; it only forwards to `System`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use tst_sim::flight::Policy;
use tst_sim::scenario::{IntegratorKind, ThrustSegmentSection};
use tst_sim::sim::{RunOptions, Simulation};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// this thread's allocations are counted (const-initialised: no allocation to read it)
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Faults of every family active inside the counted ticks (5–155 s): sensor rewrites
/// (outliers, non-finite, bias, stuck, frozen), drive faults, a thrust cut and time-base
/// faults, some overlapping, so the injector's per-tick paths are all walked.
const FAULTS: &str = r#"
[[faults]]
kind = "pose-outliers"
start_s = 10.0
duration_s = 40.0
fraction = 0.3

[[faults]]
kind = "non-finite"
start_s = 20.0
duration_s = 5.0
sensor = "tension"
value = "nan"

[[faults]]
kind = "tension-bias"
start_s = 30.0
duration_s = 20.0
factor = 1.3

[[faults]]
kind = "tension-stuck"
start_s = 60.0
duration_s = 5.0

[[faults]]
kind = "tug-attitude-frozen"
start_s = 70.0
duration_s = 5.0

[[faults]]
kind = "pose-dropout"
start_s = 80.0
duration_s = 3.0

[[faults]]
kind = "winch-stall"
start_s = 90.0
duration_s = 5.0

[[faults]]
kind = "offset-stuck"
start_s = 100.0
duration_s = 5.0

[[faults]]
kind = "thrust-scale"
start_s = 110.0
duration_s = 10.0
factor = 0.0

[[faults]]
kind = "pose-lag"
start_s = 125.0
duration_s = 5.0
latency_s = 0.5

[[faults]]
kind = "clock-jump"
start_s = 135.0
jump_s = 0.3

[[faults]]
kind = "write-error"
start_s = 140.0
duration_s = 3.0
device = "winch"
"#;

#[test]
fn the_per_tick_step_allocates_nothing_with_faults_scheduled() {
    for kind in [IntegratorKind::Rk4, IntegratorKind::Adaptive] {
        let text = tst_testkit::text("detumble.toml") + FAULTS;
        let mut s = tst_sim::scenario::Scenario::from_toml_str(&text).unwrap();
        s.file.integrator.kind = kind;
        assert_eq!(s.file.faults.len(), 12);
        let mut sim = Simulation::new(
            &s,
            RunOptions {
                seed: 7,
                policy: Policy::OffsetReel,
            },
        )
        .unwrap();
        for _ in 0..50 {
            sim.step().unwrap();
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        COUNTING.with(|c| c.set(true));
        let mut ticks = 0;
        while ticks < 1500 && !sim.finished() {
            std::hint::black_box(sim.step().unwrap());
            ticks += 1;
        }
        COUNTING.with(|c| c.set(false));
        let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(
            n, 0,
            "{kind:?} with faults: {n} allocations in {ticks} ticks"
        );
    }
}

#[test]
fn the_per_tick_step_allocates_nothing_after_warm_up() {
    for (name, kind, schedule) in [
        ("detumble.toml", IntegratorKind::Rk4, false),
        ("detumble.toml", IntegratorKind::Adaptive, false),
        ("tumbling.toml", IntegratorKind::Rk4, false),
        // thrust breakpoints inside control intervals: the integration stops there
        ("detumble.toml", IntegratorKind::Rk4, true),
        ("detumble.toml", IntegratorKind::Adaptive, true),
    ] {
        for policy in [Policy::Hold, Policy::OffsetReel, Policy::OffsetReelTruth] {
            let mut s = tst_testkit::load(name);
            s.file.integrator.kind = kind;
            if schedule {
                s.file.tug.thrust.schedule = [(10.05, 20.05, 15.0), (30.03, 40.07, 25.0)]
                    .map(|(start_s, end_s, thrust_n)| ThrustSegmentSection {
                        start_s,
                        end_s,
                        thrust_n,
                        end_thrust_n: None,
                    })
                    .to_vec();
            }
            let mut sim = Simulation::new(&s, RunOptions { seed: 7, policy }).unwrap();
            // warm-up: the first ticks fill the sensor queues and settle the controller
            for _ in 0..50 {
                sim.step().unwrap();
            }
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            COUNTING.with(|c| c.set(true));
            let mut ticks = 0;
            while ticks < 1500 && !sim.finished() {
                std::hint::black_box(sim.step().unwrap());
                ticks += 1;
            }
            COUNTING.with(|c| c.set(false));
            let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
            assert_eq!(
                n,
                0,
                "{name}, {kind:?}, schedule {schedule}, {}: {n} allocations in {ticks} ticks",
                policy.as_str()
            );
        }
    }
}
