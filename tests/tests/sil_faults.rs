//! Injected faults, closed loop: for each fault the specified behaviour (docs/faults.md):
//! detected within the stated time, the named mode entered, every command finite and
//! inside actuator limits at every tick, tension below the working limit where physics
//! allows, and recovery when the fault clears where recovery makes sense.

use tst_sim::flight::Policy;
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, Simulation};
use tst_testkit::load;
use tst_testkit::sil::constraint_violations;

/// What a faulted run did.
#[derive(Debug)]
struct Report {
    /// [s] first tick in Safe at or after the fault start
    safe_at_s: Option<f64>,
    /// [s] first tick in Safe before the fault (must be none)
    safe_before_s: Option<f64>,
    /// [s] first tick back out of Safe after the last Safe tick
    left_safe_s: Option<f64>,
    /// [N] peak tension after the fault start
    peak_tension_n: f64,
    /// final mode
    final_mode: String,
    /// stabilized at the end (SPEC §5 criterion held to the end)
    stabilized_from_s: Option<f64>,
    /// constraint violations (commands, travel, rates, lengths) — tension ones filtered out
    command_violations: Vec<String>,
    /// every command finite
    commands_finite: bool,
    /// [deg/s] ω⊥ at the end
    final_w_perp_deg_s: f64,
    /// [s] largest pose age the controller reported
    max_pose_age_s: f32,
    /// pose samples the estimator rejected
    pose_rejected: u32,
    /// fault flags raised at any tick (names)
    flags_seen: Vec<&'static str>,
    /// [s] when each flag was first raised
    first_raised: std::collections::BTreeMap<&'static str, f64>,
    /// mode changes: (time [s], new mode), the first row's mode first
    modes: Vec<(f64, &'static str)>,
    /// the telemetry rows
    rows: Vec<tst_sim::telemetry::Row>,
}

impl Report {
    /// The telecommands' acknowledgements: (time rounded to the second, command, result).
    fn acks(&self) -> Vec<(i64, &'static str, &'static str)> {
        self.rows
            .iter()
            .filter(|x| !x.command.is_empty())
            .map(|x| (x.t.round() as i64, x.command, x.command_result))
            .collect()
    }

    /// [s] when `flag` was first raised, at or after `after_s`.
    fn raised(&self, flag: &str, after_s: f64) -> Option<f64> {
        self.rows
            .iter()
            .find(|r| r.t >= after_s && r.faults.active().any(|n| n == flag))
            .map(|r| r.t)
    }
}

fn scenario_with(base: &str, duration_s: f64, faults_toml: &str) -> Scenario {
    let text = std::fs::read_to_string(tst_testkit::scenario_path(base)).unwrap();
    let text = text.replace(
        "duration_s = 900.0",
        &format!("duration_s = {duration_s:.1}"),
    );
    Scenario::from_toml_str(&format!("{text}\n{faults_toml}\n")).unwrap_or_else(|e| panic!("{e}"))
}

fn run_fault(s: &Scenario, fault_start_s: f64) -> Report {
    let sim = Simulation::new(
        s,
        RunOptions {
            seed: 1,
            policy: Policy::OffsetReel,
        },
    )
    .unwrap();
    run_sim(s, sim, fault_start_s)
}

/// Run `sim` (built on `s`, seed 1, offset + reel) to its end and report.
fn run_sim(s: &Scenario, mut sim: Simulation, fault_start_s: f64) -> Report {
    let mut rows = Vec::new();
    let (mut max_pose_age_s, mut pose_rejected) = (0.0f32, 0u32);
    let mut flags_seen: Vec<&'static str> = Vec::new();
    let mut first_raised = std::collections::BTreeMap::new();
    while !sim.finished() {
        let row = sim.step().unwrap();
        for name in row.faults.active() {
            if !flags_seen.contains(&name) {
                flags_seen.push(name);
                first_raised.insert(name, row.t);
            }
        }
        rows.push(row);
        if let Some(o) = sim.last_outputs() {
            max_pose_age_s = max_pose_age_s.max(o.telemetry.pose_age_s);
            pose_rejected = o.telemetry.pose_rejected_count;
        }
    }
    let summary = tst_sim::sim::Summary::of(
        s,
        &RunOptions {
            seed: 1,
            policy: Policy::OffsetReel,
        },
        &rows,
        &sim.stats,
        0.0,
    );
    let safe_at_s = rows
        .iter()
        .find(|r| r.t >= fault_start_s && r.mode == "safe")
        .map(|r| r.t);
    let safe_before_s = rows
        .iter()
        .find(|r| r.t < fault_start_s && r.mode == "safe")
        .map(|r| r.t);
    let last_safe = rows.iter().rposition(|r| r.mode == "safe");
    let left_safe_s = last_safe.and_then(|i| rows.get(i + 1)).map(|r| r.t);
    let peak_tension_n = rows
        .iter()
        .filter(|r| r.t >= fault_start_s)
        .map(|r| r.tension)
        .fold(0.0, f64::max);
    let command_violations = constraint_violations(s, &rows)
        .into_iter()
        .filter(|v| !v.contains("tension"))
        .collect();
    let commands_finite = rows
        .iter()
        .all(|r| r.cmd_reel_rate.is_finite() && r.cmd_off_u.is_finite() && r.cmd_off_v.is_finite());
    let mut modes: Vec<(f64, &'static str)> = Vec::new();
    for r in &rows {
        if modes.last().is_none_or(|&(_, m)| m != r.mode) {
            modes.push((r.t, r.mode));
        }
    }
    Report {
        safe_at_s,
        safe_before_s,
        left_safe_s,
        peak_tension_n,
        final_mode: summary.final_mode.clone(),
        stabilized_from_s: summary.stabilization_time_s,
        command_violations,
        commands_finite,
        final_w_perp_deg_s: summary.final_w_perp_deg_s,
        max_pose_age_s,
        pose_rejected,
        flags_seen,
        first_raised,
        modes,
        rows,
    }
}

/// Common checks: commands finite and within limits at every tick, no Safe before the fault,
/// tension below the working limit.
fn common(name: &str, r: &Report) {
    println!(
        "{name}: Safe at {:?}, left Safe at {:?}, peak tension after the fault {:.1} N, \
         final mode {}, stabilized from {:?}, final ω⊥ {:.3} deg/s, max pose age {:.1} s, \
         pose rejected {}, first raised {:?}, modes {}",
        r.safe_at_s,
        r.left_safe_s,
        r.peak_tension_n,
        r.final_mode,
        r.stabilized_from_s,
        r.final_w_perp_deg_s,
        r.max_pose_age_s,
        r.pose_rejected,
        r.first_raised,
        r.modes
            .iter()
            .map(|(t, m)| format!("{m}@{t:.1}"))
            .collect::<Vec<_>>()
            .join(" → ")
    );
    assert!(r.commands_finite, "{name}: non-finite command");
    assert!(
        r.command_violations.is_empty(),
        "{name}: {:?}",
        &r.command_violations[..r.command_violations.len().min(3)]
    );
    assert!(
        r.safe_before_s.is_none(),
        "{name}: Safe before the fault at {:?}",
        r.safe_before_s
    );
    assert!(
        r.peak_tension_n < 500.0,
        "{name}: peak tension {} N",
        r.peak_tension_n
    );
}

fn detected_within(name: &str, r: &Report, start_s: f64, within_s: f64) {
    let t = r
        .safe_at_s
        .unwrap_or_else(|| panic!("{name}: never entered Safe"));
    assert!(
        t - start_s <= within_s + 1e-6,
        "{name}: Safe {:.1} s after the fault, allowed {within_s} s",
        t - start_s
    );
}

fn recovers(name: &str, r: &Report, by_s: f64) {
    assert_eq!(r.final_mode, "stable", "{name}: final mode");
    let t = r.stabilized_from_s.unwrap_or(f64::INFINITY);
    assert!(
        t <= by_s,
        "{name}: stabilized again only from {t} s, expected by {by_s} s"
    );
}

fn fault(kind: &str, start: f64, duration: Option<f64>, extra: &str) -> String {
    let d = duration.map_or(String::new(), |d| format!("duration_s = {d:.1}\n"));
    format!("[[faults]]\nkind = \"{kind}\"\nstart_s = {start:.1}\n{d}{extra}\n")
}

#[test]
fn pose_dropout_of_60_s_during_detumble_is_ridden_through() {
    let s = scenario_with(
        "detumble.toml",
        400.0,
        &fault("pose-dropout", 30.0, Some(60.0), ""),
    );
    let r = run_fault(&s, 30.0);
    common("pose dropout", &r);
    assert!(
        r.safe_at_s.is_none(),
        "a 60 s dropout is within the pose timeout: no Safe"
    );
    assert!(
        r.max_pose_age_s > 55.0,
        "the dropout must show in the pose age ({} s)",
        r.max_pose_age_s
    );
    recovers("pose dropout", &r, 200.0);
}

#[test]
fn ten_percent_wild_pose_samples_are_rejected_and_the_record_case_still_stabilizes_in_time() {
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("pose-outliers", 0.0, None, "fraction = 0.1"),
    );
    let r = run_fault(&s, 0.0);
    common("pose outliers", &r);
    assert!(r.safe_at_s.is_none());
    // 10% of 4500 samples are wild; nearly all must be rejected
    assert!(r.pose_rejected > 300, "rejected {}", r.pose_rejected);
    recovers("pose outliers", &r, 120.0);
}

#[test]
fn a_frozen_tug_attitude_is_detected_within_1_2_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("tug-attitude-frozen", 200.0, Some(20.0), ""),
    );
    let r = run_fault(&s, 200.0);
    common("tug attitude frozen", &r);
    detected_within("tug attitude frozen", &r, 200.0, 1.2);
    assert!(r.flags_seen.contains(&"tug_stale"));
    recovers("tug attitude frozen", &r, 400.0);
}

#[test]
fn non_finite_values_in_every_sensor_keep_every_command_finite_and_in_limits() {
    for (sensor, value) in [
        ("tension", "nan"),
        ("tension", "inf"),
        ("tug-attitude", "nan"),
        ("winch", "nan"),
        ("winch", "neg-inf"),
        ("offset", "nan"),
        ("direction", "nan"),
        ("pose", "nan"),
        ("pose", "inf"),
    ] {
        let name = format!("non-finite {sensor} {value}");
        let s = scenario_with(
            "detumble.toml",
            600.0,
            &fault(
                "non-finite",
                200.0,
                Some(10.0),
                &format!("sensor = \"{sensor}\"\nvalue = \"{value}\""),
            ),
        );
        let r = run_fault(&s, 200.0);
        common(&name, &r);
        match sensor {
            // the controller cannot work without these: Safe within the sensor's timeout
            "tension" | "tug-attitude" | "winch" | "offset" => {
                detected_within(&name, &r, 200.0, 1.2)
            }
            // samples arrive and none is accepted: pose_rejected after 3 s
            "pose" => {
                raised_within(&name, &r, "pose_rejected", 200.0, 3.5);
            }
            // the direction falls back on the pose geometry
            _ => assert!(r.safe_at_s.is_none(), "{name}: Safe at {:?}", r.safe_at_s),
        }
        recovers(&name, &r, 400.0);
    }
}

#[test]
fn a_tension_bias_of_50_percent_does_not_destabilize_the_debris() {
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("tension-bias", 100.0, None, "factor = 1.5"),
    );
    let r = run_fault(&s, 100.0);
    common("tension bias", &r);
    assert!(r.safe_at_s.is_none());
    recovers("tension bias", &r, 120.0);
}

#[test]
fn a_stuck_load_cell_is_detected_within_2_5_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("tension-stuck", 200.0, Some(30.0), ""),
    );
    let r = run_fault(&s, 200.0);
    common("tension stuck", &r);
    detected_within("tension stuck", &r, 200.0, 2.5);
    assert!(r.flags_seen.contains(&"tension_stuck"));
    recovers("tension stuck", &r, 450.0);
}

#[test]
fn a_winch_stall_during_detumble_is_detected_within_1_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("winch-stall", 20.0, Some(10.0), ""),
    );
    let r = run_fault(&s, 20.0);
    common("winch stall", &r);
    detected_within("winch stall", &r, 20.0, 1.0);
    assert!(r.flags_seen.contains(&"winch_fault"));
    recovers("winch stall", &r, 400.0);
}

#[test]
fn a_winch_stall_that_comes_back_each_time_the_reel_restarts_latches_safe() {
    // 30 s of stall: the drive flags it whenever it is commanded, so each restart from
    // Check meets it again; the fourth Safe entry latches Safe (safe_latch_entries)
    let s = scenario_with(
        "detumble.toml",
        300.0,
        &fault("winch-stall", 20.0, Some(30.0), ""),
    );
    let r = run_fault(&s, 20.0);
    common("winch stall 30 s", &r);
    detected_within("winch stall 30 s", &r, 20.0, 1.0);
    let latched = r.raised("safe_latched", 20.0).expect("never latched");
    assert!(
        latched < 50.0,
        "latched at {latched:.1} s, while the stall lasts"
    );
    assert_eq!(
        r.final_mode, "safe",
        "latched: until the controller is reset"
    );
}

#[test]
fn a_winch_runaway_is_detected_within_1_s_and_the_loop_recovers_after_it() {
    let s = scenario_with(
        "detumble.toml",
        700.0,
        &fault("winch-runaway", 200.0, Some(20.0), "rate_m_s = 0.1"),
    );
    let r = run_fault(&s, 200.0);
    common("winch runaway", &r);
    detected_within("winch runaway", &r, 200.0, 1.0);
    recovers("winch runaway", &r, 500.0);
}

#[test]
fn a_stuck_offset_stage_is_detected_within_1_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("offset-stuck", 25.0, Some(30.0), ""),
    );
    let r = run_fault(&s, 25.0);
    common("offset stuck", &r);
    detected_within("offset stuck", &r, 25.0, 1.0);
    assert!(r.flags_seen.contains(&"offset_fault"));
    recovers("offset stuck", &r, 400.0);
}

#[test]
fn one_dead_offset_axis_is_detected_within_1_s_and_the_detumble_goes_on_with_the_other() {
    // Dead during the detumble, stuck near its travel limit: Safe at once, then after the
    // Safe hold the fault is acknowledged and the detumble resumes with the axis that
    // still moves. One axis reaches one pendulum mode; the other is left to the tension
    // modulation, so the SPEC criterion is not reached in 900 s, but the debris ends far
    // calmer than with the reel alone (measured here on the same scenario).
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("offset-axis-dead", 25.0, None, "axis = 1"),
    );
    let r = run_fault(&s, 25.0);
    common("offset axis dead", &r);
    detected_within("offset axis dead", &r, 25.0, 1.0);
    let resumed = r.left_safe_s.expect("leaves Safe in degraded mode");
    assert!(
        resumed - 25.0 <= 12.0,
        "degraded detumble resumed {resumed} s"
    );
    let final_w = r.final_w_perp_deg_s;
    let reel_only = tst_testkit::sil::run(&s, Policy::ReelOnly, 1)
        .summary
        .final_w_perp_deg_s;
    println!("offset axis dead: final ω⊥ {final_w:.3} deg/s, reel-only {reel_only:.3} deg/s");
    assert!(
        final_w < 0.5 * reel_only,
        "degraded {final_w} deg/s vs reel-only {reel_only} deg/s"
    );
    // Dead after the debris is stable: it stays stable.
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("offset-axis-dead", 300.0, None, "axis = 1"),
    );
    let r = run_fault(&s, 300.0);
    common("offset axis dead when stable", &r);
    recovers("offset axis dead when stable", &r, 120.0);
}

/// [N] lowest tension from `from_s` to `to_s`.
fn min_tension(r: &Report, from_s: f64, to_s: f64) -> f64 {
    r.rows
        .iter()
        .filter(|x| x.t >= from_s && x.t < to_s)
        .map(|x| x.tension)
        .fold(f64::INFINITY, f64::min)
}

/// [m/s] fastest reel-in (most negative drum rate) from `from_s` to `to_s`.
fn fastest_reel_in(r: &Report, from_s: f64, to_s: f64) -> f64 {
    r.rows
        .iter()
        .filter(|x| x.t >= from_s && x.t < to_s)
        .map(|x| x.len_rate)
        .fold(f64::INFINITY, f64::min)
}

/// [m] closest approach of the two bodies' centres from `from_s` on.
fn min_separation(r: &Report, from_s: f64) -> f64 {
    r.rows
        .iter()
        .filter(|x| x.t >= from_s)
        .map(|x| x.separation)
        .fold(f64::INFINITY, f64::min)
}

// Thrust outages with the shipped configuration (issue 20). Without the tow only the
// tension acts between the bodies: a reel that holds the tension by reeling in pulls them
// together, faster the longer it lasts (before issue 20: 0.38 m/s after 20 s, a 60 s cut
// down to 24.5 m and 647 N on re-tightening, a 120 s cut to 5.6 m). The tow monitor
// (reel law) sees the closing the tension does not explain and lets the tether go slack;
// Safe takes up the slack the pose sensor sees, so the re-tightening is gentle; and no
// tension on a tether the pose sees slack is never a break.
#[test]
fn thrust_cuts_of_20_to_300_s_stay_inside_the_working_limit_and_never_bring_the_bodies_together() {
    for cut_s in [20.0, 40.0, 60.0, 120.0, 300.0] {
        let s = scenario_with(
            "detumble.toml",
            900.0,
            &fault("thrust-scale", 200.0, Some(cut_s), "factor = 0.0"),
        );
        let r = run_fault(&s, 200.0);
        let name = format!("thrust cut {cut_s} s");
        common(&name, &r);
        let sep = min_separation(&r, 200.0);
        println!(
            "{name}: peak {:.1} N, closest {sep:.1} m, lowest tension during the cut {:.2} N, \
             fastest reel-in {:.3} m/s",
            r.peak_tension_n,
            min_tension(&r, 200.0, 200.0 + cut_s),
            fastest_reel_in(&r, 200.0, 200.0 + cut_s)
        );
        assert!(r.peak_tension_n <= 500.0, "{name}: {} N", r.peak_tension_n);
        assert!(sep > 10.0, "{name}: the bodies came within {sep:.1} m");
        assert!(
            !r.flags_seen.contains(&"tether_break"),
            "{name}: a slack tether read as broken"
        );
        assert!(
            !r.flags_seen.contains(&"safe_latched"),
            "{name}: the tether's own state does not latch"
        );
        // back to Stable once the thrust is back; after 300 s of free drift the debris is
        // still being calmed 400 s later (Detumble and Stable in turn, ω⊥ about 0.2 deg/s):
        // docs/faults.md
        if cut_s <= 120.0 {
            assert_eq!(r.final_mode, "stable", "{name}");
        }
    }
}

/// The end of the burn (issue 21; docs/controller.md, "After the burn"): the tug's guidance
/// sends `end-of-burn` as it stops the thrust (`scenarios/burn_end*.toml`: at 300 s, an abrupt
/// cut and a 30 s ramp-down; and late, at the ramp's end). Safe latches, the drum is parked
/// but for the slack the pose confirms, taken up no shorter than the 30 m floor. Over more
/// than an orbit of coasting (6000 s; the orbit is 6052 s) the bodies never come within
/// 10 m and the tension stays inside the working limit. Without the command the ramp
/// brings them to 9.1 m in 900 s: the tension loop reels in with no thrust to hold against.
#[test]
fn after_an_end_of_burn_command_the_bodies_coast_apart_for_an_orbit_and_the_line_keeps_its_floor() {
    let late = [
        command(330.0, "end-of-burn", ""),
        command(331.0, "end-of-burn", ""),
    ]
    .concat();
    let ramp = std::fs::read_to_string(tst_testkit::scenario_path("burn_end_ramp.toml")).unwrap();
    let without = ramp.replace("kind = \"end-of-burn\"", "kind = \"arm-detumble\"");
    assert_ne!(ramp, without, "burn_end_ramp.toml sends end-of-burn");
    for (name, base, text, sent_s) in [
        ("abrupt cut", "burn_end.toml", None, 300.0),
        ("ramp-down", "burn_end_ramp.toml", None, 300.0),
        (
            "ramp-down, command at its end",
            "burn_end_ramp.toml",
            Some(&without),
            330.0,
        ),
    ] {
        let s = match text {
            None => scenario_with(base, 6000.0, ""),
            Some(t) => Scenario::from_toml_str(&format!(
                "{}\n{late}\n",
                t.replace("duration_s = 900.0", "duration_s = 6000.0")
            ))
            .unwrap(),
        };
        // the thrust starts to fall at 300 s: the tether may go slack before a late command
        let r = run_fault(&s, 300.0);
        common(name, &r);
        let sep = min_separation(&r, 300.0);
        let after = || r.rows.iter().filter(|x| x.t >= sent_s + 0.15);
        let shortest_m = after().map(|x| x.len).fold(f64::INFINITY, f64::min);
        println!(
            "{name}: closest {sep:.2} m, peak {:.1} N, shortest line {shortest_m:.2} m",
            r.peak_tension_n
        );
        assert!(sep > 10.0, "{name}: the bodies came within {sep:.2} m");
        assert!(r.peak_tension_n <= 500.0, "{name}: {} N", r.peak_tension_n);
        assert!(after().all(|x| x.mode == "safe"), "{name}: left Safe");
        // an unloaded line at its full span is no break once the burn is over
        assert!(
            after().all(|x| !x.faults.active().any(|f| f == "tether_break")),
            "{name}: tether_break raised after end-of-burn"
        );
        assert!(
            shortest_m >= 30.0 - 0.01,
            "{name}: line taken in to {shortest_m} m"
        );
        let acks = r.acks();
        let expected = if text.is_none() {
            vec![(300, "end-of-burn", "accepted")]
        } else {
            vec![
                (300, "arm-detumble", "not-held"),
                (330, "end-of-burn", "accepted"),
                (331, "end-of-burn", "already-ended"),
            ]
        };
        assert_eq!(acks, expected, "{name}");
    }
}

#[test]
fn a_snatch_load_of_five_times_the_thrust_is_held_below_the_working_limit() {
    let s = scenario_with(
        "detumble.toml",
        700.0,
        &fault("thrust-scale", 200.0, Some(60.0), "factor = 5.0"),
    );
    let r = run_fault(&s, 200.0);
    common("snatch", &r);
    // documented: not a fault (the load stays far below the working limit), no Safe
    assert!(r.safe_at_s.is_none(), "Safe at {:?}", r.safe_at_s);
    assert!(r.flags_seen.is_empty(), "{:?}", r.flags_seen);
    recovers("snatch", &r, 500.0);
}

#[test]
fn a_tether_break_is_detected_within_6_s_and_safe_is_held() {
    let s = scenario_with(
        "detumble.toml",
        400.0,
        &fault("tether-break", 200.0, None, ""),
    );
    let r = run_fault(&s, 200.0);
    common("tether break", &r);
    detected_within("tether break", &r, 200.0, 6.0);
    assert!(
        r.flags_seen.contains(&"slack"),
        "loss of tension is reported first"
    );
    assert!(
        r.flags_seen.contains(&"tether_break"),
        "then classified as a break"
    );
    assert_eq!(r.final_mode, "safe", "a broken tether never recovers");
}

#[test]
fn a_clock_jumping_back_5_s_is_detected_at_once_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("clock-jump", 200.0, None, "jump_s = -5.0"),
    );
    let r = run_fault(&s, 200.0);
    common("clock jump", &r);
    detected_within("clock jump", &r, 200.0, 0.2);
    assert!(r.flags_seen.contains(&"clock_backwards"));
    recovers("clock jump", &r, 400.0);
}

#[test]
fn debris_inertia_30_percent_off_the_nominal_still_stabilizes_within_120_s() {
    let mut s = load("detumble.toml");
    let j = s.file.debris.inertia_kg_m2.map(|r| r.map(|x| x * 1.3));
    s.file.controller = Some(tst_sim::scenario::ControllerSection {
        nominal_debris_inertia_kg_m2: Some(j),
        ..Default::default()
    });
    let r = run_fault(&s, 0.0);
    common("inertia +30%", &r);
    assert!(r.safe_at_s.is_none());
    recovers("inertia +30%", &r, 120.0);
    let mut s = load("detumble.toml");
    let j = s.file.debris.inertia_kg_m2.map(|r| r.map(|x| x * 0.7));
    s.file.controller = Some(tst_sim::scenario::ControllerSection {
        nominal_debris_inertia_kg_m2: Some(j),
        ..Default::default()
    });
    let r = run_fault(&s, 0.0);
    common("inertia -30%", &r);
    recovers("inertia -30%", &r, 120.0);
}

// ---- issue 12: the faults the supervisor missed -----------------------------------------

/// The fault `flag` raised within `within_s` of `start_s`, with Safe at the same tick.
fn raised_within(name: &str, r: &Report, flag: &str, start_s: f64, within_s: f64) -> f64 {
    let t = r
        .raised(flag, start_s)
        .unwrap_or_else(|| panic!("{name}: {flag} never raised"));
    assert!(
        t - start_s <= within_s + 1e-6,
        "{name}: {flag} {:.1} s after the fault, allowed {within_s} s",
        t - start_s
    );
    assert!(
        r.safe_at_s.is_some_and(|s| s <= t),
        "{name}: Safe at {:?}, {flag} at {t}",
        r.safe_at_s
    );
    t
}

#[test]
fn a_frozen_time_base_is_clock_frozen_within_1_5_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("clock-freeze", 200.0, Some(5.0), ""),
    );
    let r = run_fault(&s, 200.0);
    common("clock freeze", &r);
    raised_within("clock freeze", &r, "clock_frozen", 200.0, 1.5);
    // every timestamp stopped with the clock: the devices go stale on their own timeouts,
    // counted in ticks
    assert!(r.flags_seen.contains(&"tension_stale"));
    recovers("clock freeze", &r, 400.0);
}

#[test]
fn a_forward_jump_of_the_time_base_is_clock_jump_within_0_5_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("clock-jump", 200.0, None, "jump_s = 5.0"),
    );
    let r = run_fault(&s, 200.0);
    common("clock jump forward", &r);
    raised_within("clock jump forward", &r, "clock_jump", 200.0, 0.5);
    assert_eq!(
        r.flags_seen,
        ["clock_jump"],
        "no sample ages with the jump: ages count ticks"
    );
    recovers("clock jump forward", &r, 400.0);
}

#[test]
fn pose_samples_arriving_1_5_s_late_are_pose_rejected_within_3_5_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("pose-lag", 200.0, Some(20.0), "latency_s = 1.5"),
    );
    let r = run_fault(&s, 200.0);
    common("pose lag 1.5 s", &r);
    raised_within("pose lag 1.5 s", &r, "pose_rejected", 200.0, 3.5);
    assert!(
        !r.flags_seen.contains(&"pose_stale"),
        "the dropout limit is 90 s"
    );
    recovers("pose lag 1.5 s", &r, 400.0);
}

#[test]
fn pose_samples_0_3_s_late_for_the_whole_run_are_modelled_and_the_record_case_stabilizes() {
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("pose-lag", 0.0, None, "latency_s = 0.3"),
    );
    let r = run_fault(&s, 0.0);
    common("pose lag 0.3 s", &r);
    assert!(r.safe_at_s.is_none() && r.flags_seen.is_empty());
    assert!(r.pose_rejected < 10, "rejected {}", r.pose_rejected);
    recovers("pose lag 0.3 s", &r, 120.0);
}

#[test]
fn a_stage_that_lost_its_home_is_offset_not_homed_within_1_s_and_never_driven() {
    let s = scenario_with(
        "detumble.toml",
        900.0,
        &fault("offset-not-homed", 25.0, None, ""),
    );
    let r = run_fault(&s, 25.0);
    common("offset not homed", &r);
    let t = raised_within("offset not homed", &r, "offset_not_homed", 25.0, 1.0);
    let k = r.rows.iter().position(|row| row.t >= t).unwrap();
    let held = (r.rows[k].cmd_off_u, r.rows[k].cmd_off_v);
    for row in &r.rows[k..] {
        assert_eq!(
            (row.cmd_off_u, row.cmd_off_v),
            held,
            "driven at {:.1} s",
            row.t
        );
    }
    // the reel goes on alone: out of Safe after the hold, never back
    let resumed = r.left_safe_s.expect("the reel goes on alone");
    assert!(resumed - t <= 12.0, "resumed at {resumed:.1} s");
    assert_ne!(r.final_mode, "safe");
    // re-homed after 30 s: the offset works again and the debris is stabilized
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("offset-not-homed", 25.0, Some(30.0), ""),
    );
    let r = run_fault(&s, 25.0);
    common("offset not homed 30 s", &r);
    recovers("offset not homed 30 s", &r, 300.0);
}

#[test]
fn a_winch_that_ignores_its_commands_is_winch_tracking_within_2_s_and_the_loop_recovers() {
    let s = scenario_with(
        "detumble.toml",
        600.0,
        &fault("winch-ignores-commands", 20.0, Some(10.0), ""),
    );
    let r = run_fault(&s, 20.0);
    common("winch ignores commands", &r);
    raised_within("winch ignores commands", &r, "winch_tracking", 20.0, 2.0);
    assert!(
        !r.flags_seen.contains(&"winch_fault"),
        "the drive raises no flag"
    );
    recovers("winch ignores commands", &r, 400.0);
}

#[test]
fn failing_writes_to_either_drive_are_write_error_within_1_s_and_the_loop_recovers() {
    for device in ["winch", "offset"] {
        let name = format!("write error {device}");
        let s = scenario_with(
            "detumble.toml",
            600.0,
            &fault(
                "write-error",
                20.0,
                Some(5.0),
                &format!("device = \"{device}\""),
            ),
        );
        let r = run_fault(&s, 20.0);
        common(&name, &r);
        raised_within(&name, &r, "write_error", 20.0, 1.0);
        assert!(
            !r.flags_seen.contains(&"winch_tracking") && !r.flags_seen.contains(&"offset_tracking"),
            "{name}: the models run on the held command: {:?}",
            r.flags_seen
        );
        recovers(&name, &r, 400.0);
    }
}

#[test]
fn the_record_case_without_a_fault_raises_nothing_and_stabilizes_within_120_s() {
    // the reference the rows' stabilization times compare with
    let s = scenario_with("detumble.toml", 900.0, "");
    let r = run_fault(&s, 0.0);
    common("no fault", &r);
    assert!(
        r.safe_at_s.is_none() && r.flags_seen.is_empty(),
        "{:?}",
        r.flags_seen
    );
    recovers("no fault", &r, 120.0);
}

#[test]
fn pose_samples_0_1_and_0_5_s_late_for_the_whole_run_are_modelled_and_the_record_case_stabilizes() {
    // the ends of the 0.1–0.5 s latency range (0.3 s is the case above)
    for latency in [0.1, 0.5] {
        let name = format!("pose lag {latency} s");
        let s = scenario_with(
            "detumble.toml",
            900.0,
            &fault("pose-lag", 0.0, None, &format!("latency_s = {latency}")),
        );
        let r = run_fault(&s, 0.0);
        common(&name, &r);
        assert!(
            r.safe_at_s.is_none() && r.flags_seen.is_empty(),
            "{name}: {:?}",
            r.flags_seen
        );
        assert!(r.pose_rejected < 10, "{name}: rejected {}", r.pose_rejected);
        recovers(&name, &r, 120.0);
    }
}

/// An offset stage that takes its commands (the write succeeds) and does not move, with no
/// flag: the simulated stage is wrapped so that, from `from_us` to `to_us` on the on-board
/// clock, `command_position` returns `Ok` and passes nothing on (the simulator's own
/// fault kinds have no silent stage: its monitor flags every stuck axis).
struct DeafOffset {
    inner: tst_sim::devices::SimOffsetActuator,
    clock: tst_sim::devices::SimClock,
    from_us: u64,
    to_us: u64,
}

impl tst_hal::ErrorType for DeafOffset {
    type Error = tst_sim::devices::SimDeviceError;
}

impl tst_hal::OffsetActuator for DeafOffset {
    fn command_position(&mut self, u_m: f32, v_m: f32) -> Result<(), Self::Error> {
        let now = tst_hal::Clock::now_us(&mut self.clock)?;
        if (self.from_us..self.to_us).contains(&now) {
            Ok(())
        } else {
            self.inner.command_position(u_m, v_m)
        }
    }
    fn read(&mut self) -> Result<tst_hal::OffsetReading, Self::Error> {
        self.inner.read()
    }
    fn limits(&self) -> tst_hal::OffsetLimits {
        self.inner.limits()
    }
}

type DeafRunner = tst_controller::Runner<
    tst_sim::devices::SimClock,
    tst_sim::devices::SimTugAttitude,
    tst_sim::devices::SimPoseSensor,
    tst_sim::devices::SimTensionSensor,
    tst_sim::devices::SimDirectionSensor,
    tst_sim::devices::SimWinch,
    DeafOffset,
>;

struct DeafOffsetComputer(DeafRunner);

impl tst_sim::flight::FlightComputer for DeafOffsetComputer {
    fn tick(&mut self) -> Result<tst_controller::Outputs, tst_sim::flight::TickError> {
        Ok(self.0.tick())
    }

    fn command(&mut self, command: tst_controller::Telecommand) {
        self.0.command(command);
    }
}

#[test]
fn an_offset_stage_that_ignores_its_commands_is_offset_tracking_and_the_loop_recovers() {
    // deaf from 30 s (the detumble drives the stage) for 10 s
    let (start_s, duration_s) = (30.0, 10.0);
    let s = scenario_with("detumble.toml", 600.0, "");
    let sim = Simulation::with_flight_computer(
        &s,
        RunOptions {
            seed: 1,
            policy: Policy::OffsetReel,
        },
        |devices| {
            let d = tst_sim::flight::ctl_devices(devices);
            let offset = DeafOffset {
                inner: d.offset,
                clock: d.clock.clone(),
                from_us: (start_s * 1e6) as u64,
                to_us: ((start_s + duration_s) * 1e6) as u64,
            };
            let devices = tst_controller::RunnerDevices {
                clock: d.clock,
                tug: d.tug,
                pose: d.pose,
                tension: d.tension,
                direction: d.direction,
                winch: d.winch,
                offset,
            };
            let config = tst_sim::flight::controller_config(&s, true);
            let controller = tst_controller::Controller::new(config)
                .map_err(tst_sim::sim::SimError::ControllerConfig)?;
            let runner: DeafRunner = tst_controller::Runner::new(devices, controller);
            let fc: Box<dyn tst_sim::flight::FlightComputer> = Box::new(DeafOffsetComputer(runner));
            Ok(Some(fc))
        },
    )
    .unwrap();
    let r = run_sim(&s, sim, start_s);
    common("offset ignores commands", &r);
    // the residual must build up to the 0.01 m threshold (as fast as the law moves the
    // stage, at most 0.1 m/s) and be held for the 0.5 s tracking timeout; the issue gives
    // no limit for this fault, the test holds it to the winch's 2 s
    raised_within(
        "offset ignores commands",
        &r,
        "offset_tracking",
        start_s,
        2.0,
    );
    assert!(
        !r.flags_seen.contains(&"offset_fault"),
        "the stage raises no flag"
    );
    recovers("offset ignores commands", &r, 400.0);
}

// ---- telecommands (issue 20) ----------------------------------------------------------

/// `[[commands]]` TOML for one telecommand.
fn command(t_s: f64, kind: &str, extra: &str) -> String {
    format!("\n[[commands]]\nt_s = {t_s}\nkind = \"{kind}\"\n{extra}\n")
}

/// The operator's way out of a latched Safe: a 20 s `winch-ignores-commands` fault latches
/// Safe (three entries within the window, 32.4 s); without a command the run stays there
/// to the end, the debris still turning; `clear-safe-latch` at 60 s, acknowledged in the
/// telemetry, brings it to Stable by the end.
#[test]
fn a_clear_safe_latch_command_brings_a_latched_run_to_stable() {
    let fault = fault("winch-ignores-commands", 20.0, Some(20.0), "");
    let latched = run_fault(&scenario_with("detumble.toml", 900.0, &fault), 20.0);
    common("latched", &latched);
    assert!(latched.flags_seen.contains(&"safe_latched"));
    assert_eq!(
        latched.final_mode, "safe",
        "without a command, latched to the end"
    );
    assert!(latched.stabilized_from_s.is_none());

    let s = scenario_with(
        "detumble.toml",
        900.0,
        &(fault + &command(60.0, "clear-safe-latch", "")),
    );
    let r = run_fault(&s, 20.0);
    common("cleared at 60 s", &r);
    let acks: Vec<_> = r
        .rows
        .iter()
        .filter(|x| !x.command.is_empty())
        .map(|x| (x.t, x.command, x.command_result))
        .collect();
    assert_eq!(acks, vec![(60.0, "clear-safe-latch", "accepted")]);
    assert_eq!(r.final_mode, "stable");
    let t = r
        .stabilized_from_s
        .expect("stabilized after the latch was cleared");
    println!("cleared at 60 s: stabilized from {t:.1} s");
    assert!(t > 60.0);
}

/// Each command is checked against the mode: refused whole and reported when it is not
/// allowed (and nothing changes), acted on when it is.
#[test]
fn telecommands_are_refused_when_not_allowed_and_acted_on_when_they_are() {
    let cmds = [
        // not latched: refused, and the run goes on as without it
        command(1.0, "clear-safe-latch", ""),
        // not held
        command(2.0, "arm-detumble", ""),
        // in Check or Detumble by 30 s: too late for the budget
        command(30.0, "set-precheck-budget", "budget_s = 200.0"),
        // hold in Standby from 100 s (the debris is stable by then) ...
        command(100.0, "hold-standby", ""),
        command(101.0, "hold-standby", ""),
        // ... a budget is allowed there, if in range
        command(110.0, "set-precheck-budget", "budget_s = 0.5"),
        command(111.0, "set-precheck-budget", "budget_s = 200.0"),
        // ... and armed again at 150 s
        command(150.0, "arm-detumble", ""),
        // abort to Safe at 300 s: latched, so a second abort is refused; cleared at 320 s
        command(300.0, "abort-to-safe", ""),
        command(301.0, "abort-to-safe", ""),
        command(320.0, "clear-safe-latch", ""),
    ]
    .concat();
    let s = scenario_with("detumble.toml", 600.0, &cmds);
    let r = run_fault(&s, 0.0);
    common("telecommands", &r);
    let acks = r.acks();
    assert_eq!(
        acks,
        vec![
            (1, "clear-safe-latch", "not-latched"),
            (2, "arm-detumble", "not-held"),
            (30, "set-precheck-budget", "not-before-detumble"),
            (100, "hold-standby", "accepted"),
            (101, "hold-standby", "already-held"),
            (110, "set-precheck-budget", "out-of-range"),
            (111, "set-precheck-budget", "accepted"),
            (150, "arm-detumble", "accepted"),
            (300, "abort-to-safe", "accepted"),
            (301, "abort-to-safe", "already-latched"),
            (320, "clear-safe-latch", "accepted"),
        ]
    );
    let mode_at = |t: f64| {
        r.rows
            .iter()
            .find(|x| x.t >= t)
            .map(|x| x.mode)
            .unwrap_or("none")
    };
    // the early refusals changed nothing: stable as without them
    assert_eq!(mode_at(90.0), "stable");
    // held in Standby from 100 s to 150 s, the drum parked
    for t in [100.0, 120.0, 149.9] {
        assert_eq!(mode_at(t), "standby", "at {t} s");
    }
    assert!(r
        .rows
        .iter()
        .filter(|x| x.t >= 100.5 && x.t < 150.0)
        .all(|x| x.cmd_reel_rate == 0.0));
    // armed: on through Check (converged already: one tick) to Detumble, whose pre-check
    // judges the 200 s budget
    assert_eq!(mode_at(150.0), "check");
    assert_eq!(mode_at(150.1), "detumble");
    // aborted: Safe, latched, from 300 s to the clearing at 320 s
    for t in [300.0, 310.0, 319.9] {
        assert_eq!(mode_at(t), "safe", "at {t} s");
    }
    assert!(r.flags_seen.contains(&"safe_latched"));
    // cleared: out of Safe and stable again by the end
    assert_eq!(r.final_mode, "stable");
}
