//! `summary.json` (SPEC §6): the summary of a finished run.

use std::collections::BTreeMap;

use serde::Serialize;
use tst_controller::FaultFlags;

use crate::flight::{ControllerBelief, Policy};
use crate::integrate::Stats;
use crate::scenario::Scenario;
use crate::telemetry::{Row, TetherRow};

use super::options::RunOptions;
use super::timescale::TimeScale;

/// The rows and summary of a finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// one row per tick
    pub rows: Vec<Row>,
    /// the summary
    pub summary: Summary,
    /// one row per tick of the tether's shape and segment loads (a lumped tether only;
    /// empty for a massless one)
    pub tether: Vec<TetherRow>,
}

/// What `summary.json` says of a lumped tether (absent for a massless one).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LumpedTetherSummary {
    /// [-] always `lumped`
    pub model: &'static str,
    /// [-] number of beads
    pub nodes: usize,
    /// [kg/m] linear density
    pub linear_density_kg_m: f64,
    /// [kg] mass of one bead
    pub bead_mass_kg: f64,
    /// [N] largest tension of any segment over the run
    pub peak_segment_tension_n: f64,
    /// [N] largest tension of the segment at the debris
    pub peak_debris_end_tension_n: f64,
    /// [N] smallest tension of the segment at the debris after the first 10 s
    pub min_debris_end_tension_after_10s_n: f64,
    /// [s] time with some segment slack (zero tension), at tick resolution
    pub any_segment_slack_s: f64,
}

impl LumpedTetherSummary {
    /// The summary of the tether rows `rows` of a run with `nodes` beads of `bead_mass_kg`
    /// each on a tether of `linear_density_kg_m`, ticks of `tick_s`.
    pub fn of(
        rows: &[TetherRow],
        nodes: usize,
        linear_density_kg_m: f64,
        bead_mass_kg: f64,
        tick_s: f64,
    ) -> Self {
        let after10 = rows.iter().filter(|r| r.t >= 10.0);
        Self {
            model: "lumped",
            nodes,
            linear_density_kg_m,
            bead_mass_kg,
            peak_segment_tension_n: rows.iter().map(|r| r.tension_max_n).fold(0.0, f64::max),
            peak_debris_end_tension_n: rows.iter().map(|r| r.tension_debris_n).fold(0.0, f64::max),
            min_debris_end_tension_after_10s_n: after10
                .map(|r| r.tension_debris_n)
                .fold(f64::INFINITY, f64::min),
            any_segment_slack_s: rows.iter().filter(|r| r.tension_min_n <= 0.0).count() as f64
                * tick_s,
        }
    }
}

/// `summary.json` (SPEC §6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// scenario name
    pub scenario: String,
    /// policy
    pub policy: Policy,
    /// seed
    pub seed: u64,
    /// integrator kind
    pub integrator: String,
    /// [s] simulated duration
    pub duration_s: f64,
    /// [-] stabilized (SPEC §5: ω⊥ < 0.2 deg/s and anchor angle < 5°, held to the end)
    pub stabilized: bool,
    /// [s] detumble time: the earliest time from which the criterion holds to the end
    pub stabilization_time_s: Option<f64>,
    /// [s] the run's time scale `t* = |H⊥0| / (T_n δ_max)` (SPEC §5): initial debris
    /// angular momentum perpendicular to the tether (true inertia, rate relative to `O`)
    /// over the nominal tension of the thrust at t = 0 times the offset travel
    pub t_star_s: Option<f64>,
    /// [-] stabilization time over `t*` (empty when never stabilized)
    pub stabilization_over_t_star: Option<f64>,
    /// [s] first time, from 10 s on, the tension is below the 2 N floor (empty if never)
    pub first_low_tension_s: Option<f64>,
    /// [deg/s] ω⊥ at the end
    pub final_w_perp_deg_s: f64,
    /// [deg/s] ω∥ at the end (the spin along the tether that stays)
    pub final_w_par_deg_s: f64,
    /// [deg] anchor angle at the end
    pub final_anchor_angle_deg: f64,
    /// [deg] largest anchor angle
    pub peak_anchor_angle_deg: f64,
    /// [s] period of the tether direction's `y_B2` component (rotation about `z_B2`)
    pub pendulum_period_about_z_s: Option<f64>,
    /// [s] period of the tether direction's `z_B2` component (rotation about `y_B2`)
    pub pendulum_period_about_y_s: Option<f64>,
    /// [N] peak tension
    pub peak_tension_n: f64,
    /// [N] lowest tension after the first 10 s
    pub min_tension_after_10s_n: f64,
    /// [N] highest tension after the first 10 s
    pub max_tension_after_10s_n: f64,
    /// [s] time slack (zero tension), whole run, at tick resolution
    pub slack_s: f64,
    /// [s] time slack after the first 10 s
    pub slack_after_10s_s: f64,
    /// [m] smallest centre-of-mass separation
    pub min_separation_m: f64,
    /// [m] shortest and longest deployed length
    pub length_range_m: [f64; 2],
    /// [m] largest |offset| on either axis
    pub max_offset_m: f64,
    /// [m/s] largest |reel rate|
    pub max_reel_rate_m_s: f64,
    /// [s] wall time of the run
    pub wall_time_s: f64,
    /// [-] simulated seconds per wall second
    pub real_time_factor: f64,
    /// right-hand-side evaluations
    pub rhs_evals: u64,
    /// accepted integration steps
    pub steps: u64,
    /// located events (slack/taut, stops, break)
    pub events: u64,
    /// final controller mode (`hold` without controller)
    pub final_mode: String,
    /// [s] each fault the supervisor raised (snake_case name), and when it first did
    pub faults: BTreeMap<String, f64>,
    /// what the flight controller believed about the plant, and whether that is the
    /// truth the run simulated (`plant_known`); null without a controller (`hold`)
    pub controller_belief: Option<ControllerBelief>,
    /// the telecommands the flight controller received, in order, with its answers
    pub commands: Vec<CommandRecord>,
    /// the lumped tether and its segment loads (absent for the massless tether)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lumped_tether: Option<LumpedTetherSummary>,
}

/// A telecommand the flight controller received, and its answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommandRecord {
    /// [s] the tick that carried it
    pub t_s: f64,
    /// [-] the command (kebab-case)
    pub command: String,
    /// [-] `accepted` or why it was refused (kebab-case)
    pub result: String,
}

/// The telecommands of `rows`, with their answers.
pub fn commands(rows: &[Row]) -> Vec<CommandRecord> {
    rows.iter()
        .filter(|r| !r.command.is_empty())
        .map(|r| CommandRecord {
            t_s: r.t,
            command: r.command.to_string(),
            result: r.command_result.to_string(),
        })
        .collect()
}

/// [s] each fault raised in `rows` and the time it was first raised.
pub fn first_faults(rows: &[Row]) -> BTreeMap<String, f64> {
    let mut first = BTreeMap::new();
    for r in rows {
        if r.faults != FaultFlags::default() {
            for name in r.faults.active() {
                first.entry(name.to_string()).or_insert(r.t);
            }
        }
    }
    first
}

/// [N] the tension floor of SPEC §5 (after the first 10 s)
pub const LOW_TENSION_N: f64 = 2.0;

/// Mean period of a signal from its mean-crossings (`None` with fewer than 3).
pub fn crossing_period(t: &[f64], x: &[f64]) -> Option<f64> {
    let n = x.len().min(t.len());
    if n < 3 {
        return None;
    }
    let mean = x.iter().take(n).sum::<f64>() / n as f64;
    let mut crossings = Vec::new();
    for i in 1..n {
        let (a, b) = (x[i - 1] - mean, x[i] - mean);
        if (a < 0.0) != (b < 0.0) && a != b {
            crossings.push(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
        }
    }
    if crossings.len() < 3 {
        return None;
    }
    let span = crossings[crossings.len() - 1] - crossings[0];
    Some(2.0 * span / (crossings.len() - 1) as f64)
}

impl Summary {
    /// Summarise a run whose controller (if any) was configured from `scenario` itself;
    /// a run configured from another scenario sets [`Summary::controller_belief`] after.
    pub fn of(
        scenario: &Scenario,
        opts: &RunOptions,
        rows: &[Row],
        stats: &Stats,
        wall_s: f64,
    ) -> Self {
        let w_lim = 0.2f64.to_radians();
        let a_lim = 5.0;
        let mut stab_from: Option<usize> = None;
        for (i, r) in rows.iter().enumerate().rev() {
            if r.w_perp < w_lim && r.anchor_angle_deg < a_lim {
                stab_from = Some(i);
            } else {
                break;
            }
        }
        let tick = scenario.tick_s();
        let after10: Vec<&Row> = rows.iter().filter(|r| r.t >= 10.0).collect();
        let fold =
            |it: &mut dyn Iterator<Item = f64>, init: f64, f: fn(f64, f64) -> f64| it.fold(init, f);
        let last = rows.last().copied().unwrap_or_default();
        let ts: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let ey: Vec<f64> = rows.iter().map(|r| r.e2_y).collect();
        let ez: Vec<f64> = rows.iter().map(|r| r.e2_z).collect();
        let duration = scenario.file.duration_s;
        let stabilization_time_s = stab_from.map(|i| rows[i].t);
        let t_star_s = TimeScale::of(scenario).finite_t_star_s();
        Self {
            scenario: scenario.name().to_string(),
            policy: opts.policy,
            seed: opts.seed,
            integrator: format!("{:?}", scenario.file.integrator.kind).to_lowercase(),
            duration_s: duration,
            stabilized: stab_from.is_some(),
            stabilization_time_s,
            t_star_s,
            stabilization_over_t_star: match (stabilization_time_s, t_star_s) {
                (Some(t), Some(ts)) if ts > 0.0 => Some(t / ts),
                _ => None,
            },
            first_low_tension_s: after10
                .iter()
                .find(|r| r.tension < LOW_TENSION_N)
                .map(|r| r.t),
            final_w_perp_deg_s: last.w_perp.to_degrees(),
            final_w_par_deg_s: last.w_par.to_degrees(),
            final_anchor_angle_deg: last.anchor_angle_deg,
            peak_anchor_angle_deg: fold(
                &mut rows.iter().map(|r| r.anchor_angle_deg),
                0.0,
                f64::max,
            ),
            pendulum_period_about_z_s: crossing_period(&ts, &ey),
            pendulum_period_about_y_s: crossing_period(&ts, &ez),
            peak_tension_n: fold(&mut rows.iter().map(|r| r.tension), 0.0, f64::max),
            min_tension_after_10s_n: fold(
                &mut after10.iter().map(|r| r.tension),
                f64::INFINITY,
                f64::min,
            ),
            max_tension_after_10s_n: fold(&mut after10.iter().map(|r| r.tension), 0.0, f64::max),
            slack_s: rows.iter().filter(|r| r.tension <= 0.0).count() as f64 * tick,
            slack_after_10s_s: after10.iter().filter(|r| r.tension <= 0.0).count() as f64 * tick,
            min_separation_m: fold(
                &mut rows.iter().map(|r| r.separation),
                f64::INFINITY,
                f64::min,
            ),
            length_range_m: [
                fold(&mut rows.iter().map(|r| r.len), f64::INFINITY, f64::min),
                fold(&mut rows.iter().map(|r| r.len), f64::NEG_INFINITY, f64::max),
            ],
            max_offset_m: fold(
                &mut rows.iter().map(|r| r.off_u.abs().max(r.off_v.abs())),
                0.0,
                f64::max,
            ),
            max_reel_rate_m_s: fold(&mut rows.iter().map(|r| r.len_rate.abs()), 0.0, f64::max),
            wall_time_s: wall_s,
            real_time_factor: if wall_s > 0.0 {
                duration / wall_s
            } else {
                f64::INFINITY
            },
            rhs_evals: stats.rhs_evals,
            steps: stats.steps,
            events: stats.events,
            final_mode: last.mode.to_string(),
            faults: first_faults(rows),
            commands: commands(rows),
            lumped_tether: None,
            controller_belief: opts
                .policy
                .offset_enabled()
                .map(|_| ControllerBelief::of(scenario, scenario)),
        }
    }
}
