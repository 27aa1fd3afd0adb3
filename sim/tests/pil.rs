//! Processor in the loop on the scenario of record: the firmware on an emulated
//! Cortex-M4F closes the loop, stabilises the debris like the host SIL run, and commands
//! what the host build of the same controller commands on the same inputs.
//!
//! Needs `qemu-system-arm` and the firmware ELF (`TST_PIL_ELF`, default
//! `firmware/target/thumbv7em-none-eabihf/release/tst-firmware`). Without them the test
//! prints a notice and passes, unless `TST_PIL_REQUIRED=1` (set by `.ci/pil`), when it
//! fails instead.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use tst_link::{Rejects, SYNC};
use tst_sim::flight::{controller_config, Policy};
use tst_sim::pil::{qemu_available, BadFrame, PilOptions, RejectReason};
use tst_sim::sim::{RunOptions, Simulation};

/// [m/s], [m] largest command difference accepted between target and host, tick by tick
/// on identical inputs. Both builds run the same IEEE-754 single-precision code with no
/// FMA contraction and the same libm, so they are expected to agree bit for bit; the
/// bound leaves room for one rounding step in a command of order 0.5 (m/s or m).
const COMMAND_BOUND: f64 = 1.0e-6;

fn firmware_elf() -> PathBuf {
    std::env::var_os("TST_PIL_ELF").map_or_else(
        || {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../firmware/target/thumbv7em-none-eabihf/release/tst-firmware")
        },
        PathBuf::from,
    )
}

/// `None` (after a notice) when the test cannot run here and is not required to.
fn prerequisites() -> Option<(PathBuf, PilOptions)> {
    let required = std::env::var("TST_PIL_REQUIRED").is_ok_and(|v| v == "1");
    let elf = firmware_elf();
    let options = PilOptions::default();
    let missing = if !qemu_available(&options.qemu) {
        Some(format!("{} not found", options.qemu.display()))
    } else if !elf.is_file() {
        Some(format!("firmware ELF {} not built", elf.display()))
    } else {
        None
    };
    match missing {
        None => Some((elf, options)),
        Some(why) if required => panic!("PIL test required but {why} (see .ci/pil)"),
        Some(why) => {
            eprintln!("SKIPPED: processor-in-the-loop test: {why}; run `bash .ci/pil`");
            None
        }
    }
}

#[test]
fn firmware_in_the_loop_stabilises_the_scenario_of_record_and_matches_the_host_build() {
    let Some((elf, options)) = prerequisites() else {
        return;
    };
    let scenario = tst_testkit::load("detumble.toml");
    let run = RunOptions {
        seed: 1,
        policy: Policy::OffsetReel,
    };

    let t0 = Instant::now();
    let sil = Simulation::new(&scenario, run)
        .and_then(|s| s.run(|_, _| {}))
        .expect("SIL run");
    let sil_wall = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let (sim, stats) =
        tst_sim::pil::simulation(&scenario, run, &elf, &options).expect("PIL launch");
    let pil = sim.run(|_, _| {}).expect("PIL run");
    let pil_wall = t1.elapsed().as_secs_f64();
    let stats = stats.borrow().clone();

    let ips = stats.instructions_per_systick().expect("calibration");
    let (mean, max) = stats.instructions_per_step().expect("tick measurements");
    let report = stats.report.expect("target report");
    let shadow = stats.shadow.expect("shadow comparison");
    let mut closed_loop_diff = 0.0f64;
    for (a, b) in sil.rows.iter().zip(&pil.rows) {
        closed_loop_diff = closed_loop_diff
            .max((a.cmd_reel_rate - b.cmd_reel_rate).abs())
            .max((a.cmd_off_u - b.cmd_off_u).abs())
            .max((a.cmd_off_v - b.cmd_off_v).abs());
    }
    let est_identical = sil.rows.iter().zip(&pil.rows).all(|(a, b)| {
        [a.est_w2_x, a.est_w2_y, a.est_w2_z, a.est_q2_w].map(f64::to_bits)
            == [b.est_w2_x, b.est_w2_y, b.est_w2_z, b.est_q2_w].map(f64::to_bits)
    });
    eprintln!(
        "PIL: {} ticks in {pil_wall:.1} s wall (SIL {sil_wall:.1} s); {ips:.1} instructions per \
         SysTick count; Controller::step mean {mean:.0} / max {max:.0} instructions; stack \
         high-water {} B; overruns {}",
        report.ticks, report.stack_used_bytes, report.overruns
    );
    eprintln!(
        "PIL vs host build, same inputs: {} of {} ticks bit-identical, max |Δreel| {:.3e} m/s, \
         max |Δoffset| {:.3e} m, mode mismatches {}; closed loop PIL vs SIL max |Δcmd| \
         {closed_loop_diff:.3e}, estimates identical {est_identical}",
        shadow.identical_ticks,
        shadow.ticks,
        shadow.max_reel_rate_diff_m_s,
        shadow.max_offset_diff_m,
        shadow.mode_mismatches
    );
    eprintln!(
        "SIL stabilised {} at {:?} s; PIL stabilised {} at {:?} s",
        sil.summary.stabilized,
        sil.summary.stabilization_time_s,
        pil.summary.stabilized,
        pil.summary.stabilization_time_s
    );

    // The loop ran through the target for the whole scenario of record.
    assert_eq!(pil.rows.len(), sil.rows.len());
    assert_eq!(u64::from(report.ticks), shadow.ticks);
    assert_eq!(shadow.ticks as usize, pil.rows.len());
    assert_eq!(stats.write_error_count, 0);
    assert_eq!(report.overruns, 0);
    assert_eq!(
        stats.ready.map(|r| r.cpacr & 0x00F0_0000),
        Some(0x00F0_0000)
    );

    // It stabilises like the SIL run.
    assert!(sil.summary.stabilized, "SIL did not stabilise");
    assert!(pil.summary.stabilized, "PIL did not stabilise");
    let (ts, tp) = (
        sil.summary.stabilization_time_s.unwrap_or(f64::NAN),
        pil.summary.stabilization_time_s.unwrap_or(f64::NAN),
    );
    assert!((ts - tp).abs() <= 1.0, "stabilised at {tp} s (SIL {ts} s)");
    assert_eq!(pil.summary.final_mode, sil.summary.final_mode);

    // Tick by tick on the same inputs, the target commands what the host build commands.
    assert_eq!(shadow.mode_mismatches, 0);
    assert!(shadow.max_reel_rate_diff_m_s <= COMMAND_BOUND);
    assert!(shadow.max_offset_diff_m <= COMMAND_BOUND);
    // And so the closed loops coincide.
    assert!(
        closed_loop_diff <= COMMAND_BOUND,
        "closed loop |Δcmd| {closed_loop_diff}"
    );

    // Budgets of docs/firmware.md.
    assert!(
        max <= 20_000.0,
        "Controller::step took up to {max} instructions"
    );
    // Stack: the painted high-water mark (firmware/src/stack.rs) under its 12 KiB budget,
    // and below the painted ceiling (a mark at the ceiling would only be a lower bound).
    assert!(
        report.stack_used_bytes <= STACK_BUDGET_BYTES,
        "stack high-water {} B over the {STACK_BUDGET_BYTES} B budget",
        report.stack_used_bytes
    );
    assert!(
        report.stack_used_bytes < report.stack_painted_bytes,
        "stack high-water {} B reached the painted ceiling {} B: not a measurement",
        report.stack_used_bytes,
        report.stack_painted_bytes
    );
}

/// [B] stack budget of docs/firmware.md (the M4F image's 12 KiB).
const STACK_BUDGET_BYTES: u32 = 12 * 1024;

/// The modes a run went through, each once per stretch.
fn mode_sequence(rows: &[tst_sim::telemetry::Row]) -> Vec<&'static str> {
    let mut seq: Vec<&'static str> = Vec::new();
    for r in rows {
        if seq.last() != Some(&r.mode) {
            seq.push(r.mode);
        }
    }
    seq
}

/// The bad frames of the link test, by tick, and how many of each kind: every kind
/// [`INJECTIONS_PER_KIND`] times on its own, then [`COMBINATIONS`] ticks with several bad
/// frames in a row, from right after the `Config` to the last minute of the run.
fn injection_plan(ticks: u64) -> (BTreeMap<u64, Vec<BadFrame>>, Rejects) {
    // xorshift64: the plan is the same on every run
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % n
    };
    // no marker byte in it, so it is garbage and nothing else (a marker would start a
    // candidate frame, see link/src/checked.rs)
    let garbage = |n: usize, next: &mut dyn FnMut(u64) -> u64| -> BadFrame {
        let bytes = (0..n)
            .map(|_| next(255) as u8)
            .map(|b| if b == SYNC[0] { 0xFF } else { b })
            .collect();
        BadFrame::Garbage(bytes)
    };
    let mut single = Vec::new();
    for i in 0..INJECTIONS_PER_KIND {
        let i = i as usize;
        single.push(garbage(1 + next(300) as usize, &mut next));
        // a Tick frame is 197 B: from just its header to well inside it
        single.push(BadFrame::Truncated(6 + (i * 29) % 178));
        single.push(BadFrame::Oversized(
            tst_link::MAX_CHECKED_PAYLOAD + 1 + next(3000) as usize,
        ));
        // 1: the previous frame (the same sequence number less one), up to 20 back
        single.push(BadFrame::Replay(1 + (i * 7) % 20));
        single.push(BadFrame::BitFlip(next(197 * 8) as usize));
    }
    // several in a row before one good frame; a garbage run first, as inside a
    // truncated frame's announced bytes it would be part of that frame
    let combos: Vec<Vec<BadFrame>> = (0..COMBINATIONS)
        .map(|i| match i % 3 {
            0 => vec![
                garbage(40, &mut next),
                BadFrame::Replay(3),
                BadFrame::Truncated(90),
            ],
            1 => vec![
                BadFrame::BitFlip(77),
                BadFrame::Oversized(2000),
                BadFrame::Replay(1),
            ],
            _ => vec![
                garbage(5, &mut next),
                BadFrame::Oversized(1100),
                garbage(7, &mut next),
                BadFrame::BitFlip(1000),
                BadFrame::Truncated(6),
            ],
        })
        .collect();
    let mut plan = BTreeMap::new();
    // the first right after the Config (replaying the Config itself); then spread over
    // the run, the last ones in its final minute
    plan.insert(0, vec![BadFrame::Replay(1)]);
    let n = (single.len() + combos.len()) as u64;
    let step = (ticks - 300) / n;
    for (k, frames) in single
        .into_iter()
        .map(|b| vec![b])
        .chain(combos)
        .enumerate()
    {
        plan.insert(100 + k as u64 * step + next(step / 2), frames);
    }
    let mut expected = Rejects::default();
    for b in plan.values().flatten() {
        let counter = match b.reason() {
            RejectReason::Garbage => &mut expected.garbage,
            RejectReason::BadCrc => &mut expected.bad_crc,
            RejectReason::Truncated => &mut expected.truncated,
            RejectReason::Oversized => &mut expected.oversized,
            RejectReason::Replayed => &mut expected.replayed,
        };
        *counter += 1;
    }
    (plan, expected)
}

/// [-] bad frames of each kind sent on their own by the link test
const INJECTIONS_PER_KIND: u32 = 8;
/// [-] ticks of the link test with several bad frames before the good one
const COMBINATIONS: u32 = 6;

#[test]
fn bad_frames_between_good_ones_are_rejected_counted_and_the_loop_goes_on() {
    let Some((elf, mut options)) = prerequisites() else {
        return;
    };
    let scenario = tst_testkit::load("detumble.toml");
    let run = RunOptions {
        seed: 1,
        policy: Policy::OffsetReel,
    };
    let sil = Simulation::new(&scenario, run)
        .and_then(|s| s.run(|_, _| {}))
        .expect("SIL run");
    let ticks = sil.rows.len() as u64;
    assert!(ticks >= 600, "at least 60 s at 10 Hz: {ticks} ticks");

    let (plan, expected) = injection_plan(ticks);
    options.inject = plan.clone();
    let t0 = Instant::now();
    let (sim, stats) =
        tst_sim::pil::simulation(&scenario, run, &elf, &options).expect("PIL launch");
    let pil = sim.run(|_, _| {}).expect("PIL run with bad frames");
    let wall = t0.elapsed().as_secs_f64();
    let stats = stats.borrow().clone();
    let report = stats.report.expect("target report");
    let shadow = stats.shadow.expect("shadow comparison");
    let bad: usize = plan.values().map(Vec::len).sum();
    eprintln!(
        "PIL with {bad} bad frames on {} of {ticks} ticks in {wall:.1} s wall: target counted \
         {:?}; expected {expected:?}",
        plan.len(),
        stats.rejects
    );

    // Every bad frame rejected and counted for its kind, and nothing else.
    assert_eq!(stats.rejects, expected);
    assert_eq!(stats.rejects.malformed, 0);
    // ... tick by tick: the counters change on the reply to the good frame right behind
    // the bad ones, by what was injected there, and never elsewhere.
    let mut want = Rejects::default();
    let mut want_log = Vec::new();
    for (&tick, frames) in &plan {
        for b in frames {
            match b.reason() {
                RejectReason::Garbage => want.garbage += 1,
                RejectReason::BadCrc => want.bad_crc += 1,
                RejectReason::Truncated => want.truncated += 1,
                RejectReason::Oversized => want.oversized += 1,
                RejectReason::Replayed => want.replayed += 1,
            }
        }
        want_log.push((tick, want));
    }
    assert_eq!(stats.reject_log, want_log);

    // No good frame lost (or taken twice): the target ran every tick once, in order, on
    // the inputs the host build of the controller saw, and answered each.
    assert_eq!(u64::from(report.ticks), ticks);
    assert_eq!(shadow.ticks, ticks);
    assert_eq!(pil.rows.len(), sil.rows.len());
    assert_eq!(
        shadow.identical_ticks, ticks,
        "a target output differed from the host build's"
    );
    assert_eq!(shadow.mode_mismatches, 0);
    assert_eq!(report.overruns, 0);
    assert_eq!(stats.write_error_count, 0);

    // Every command finite and within its limits.
    let config = controller_config(&scenario, true);
    let (rate, travel) = (
        f64::from(config.winch_max_rate_m_s),
        f64::from(config.offset_travel_m),
    );
    for r in &pil.rows {
        assert!(
            r.cmd_reel_rate.is_finite() && r.cmd_reel_rate.abs() <= rate,
            "t {} s: reel rate command {}",
            r.t,
            r.cmd_reel_rate
        );
        for c in [r.cmd_off_u, r.cmd_off_v] {
            assert!(
                c.is_finite() && c.abs() <= travel,
                "t {} s: offset command {c}",
                r.t
            );
        }
    }

    // The run is the run without bad frames: the same modes, the same stabilisation,
    // the same commands bit for bit.
    assert_eq!(mode_sequence(&pil.rows), mode_sequence(&sil.rows));
    assert!(pil.summary.stabilized, "PIL did not stabilise");
    assert_eq!(
        pil.summary.stabilization_time_s,
        sil.summary.stabilization_time_s
    );
    assert_eq!(pil.summary.final_mode, sil.summary.final_mode);
    for (a, b) in sil.rows.iter().zip(&pil.rows) {
        assert_eq!(
            [a.cmd_reel_rate, a.cmd_off_u, a.cmd_off_v].map(f64::to_bits),
            [b.cmd_reel_rate, b.cmd_off_u, b.cmd_off_v].map(f64::to_bits),
            "t {} s: commands differ from the SIL run",
            a.t
        );
    }
    eprintln!(
        "modes {:?}; stabilised at {:?} s as without bad frames",
        mode_sequence(&pil.rows),
        pil.summary.stabilization_time_s
    );
}

#[test]
fn the_oracle_policy_is_refused_in_the_loop_with_the_firmware() {
    // refused before QEMU is started: the target never sees the truth
    let r = tst_sim::pil::simulation(
        &tst_testkit::load("detumble.toml"),
        RunOptions {
            seed: 1,
            policy: Policy::OffsetReelTruth,
        },
        std::path::Path::new("/nonexistent/tst-firmware"),
        &PilOptions::default(),
    );
    let e = r.err().expect("refused").to_string();
    assert!(e.contains("offset-reel-truth"), "{e}");
}

/// Telecommands ride to the target in the tick's inputs and come back acknowledged in its
/// telemetry (issue 20): the latched run of `tests/tests/sil_faults.rs` is cleared at 60 s
/// by the firmware itself, tick for tick as the host build does.
#[test]
fn a_telecommand_goes_through_the_firmware_and_is_acknowledged() {
    let Some((elf, options)) = prerequisites() else {
        return;
    };
    let text = tst_testkit::text("detumble.toml")
        .replace("duration_s = 900.0", "duration_s = 120.0")
        + "\n[[faults]]\nkind = \"winch-ignores-commands\"\nstart_s = 20.0\nduration_s = 20.0\n"
        + "\n[[commands]]\nt_s = 60.0\nkind = \"clear-safe-latch\"\n"
        + "\n[[commands]]\nt_s = 61.0\nkind = \"clear-safe-latch\"\n";
    let scenario = tst_sim::scenario::Scenario::from_toml_str(&text).expect("scenario");
    let run = RunOptions {
        seed: 1,
        policy: Policy::OffsetReel,
    };
    let sil = Simulation::new(&scenario, run)
        .and_then(|s| s.run(|_, _| {}))
        .expect("SIL run");
    let (sim, stats) =
        tst_sim::pil::simulation(&scenario, run, &elf, &options).expect("PIL launch");
    let pil = sim.run(|_, _| {}).expect("PIL run");
    let acks = |rows: &[tst_sim::telemetry::Row]| -> Vec<(i64, &'static str, &'static str)> {
        rows.iter()
            .filter(|r| !r.command.is_empty())
            .map(|r| (r.t.round() as i64, r.command, r.command_result))
            .collect()
    };
    let expected = vec![
        (60, "clear-safe-latch", "accepted"),
        (61, "clear-safe-latch", "not-latched"),
    ];
    assert_eq!(acks(&pil.rows), expected);
    assert_eq!(acks(&sil.rows), expected);
    let shadow = stats.borrow().shadow.expect("shadow comparison");
    assert_eq!(
        shadow.identical_ticks, shadow.ticks,
        "the target answers as the host build"
    );
    let mode_at = |t: f64| pil.rows.iter().find(|r| r.t >= t).map(|r| r.mode);
    assert_eq!(mode_at(59.0), Some("safe"), "latched before the command");
    assert_ne!(pil.summary.final_mode, "safe", "cleared by the command");
}
