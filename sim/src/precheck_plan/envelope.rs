//! The envelope: the pre-check, and optionally the closed loop, on every cell of a grid of
//! initial rates perpendicular to the tether (magnitude × direction).

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::flight::{Plant, Policy};
use crate::montecarlo::{disperse, run_seed};
use crate::scenario::{Scenario, ScenarioFile};
use crate::sim::{RunOptions, Simulation};

use super::error::PlanError;
use super::grid::Grid;
use super::verdict::{Planner, PlantSet};

/// [s] how long a simulated run continues past the budget: a stabilization counts when it
/// holds from its start to the end of the run, so one declared at the budget has held
/// this long (as in `tests/tests/precheck_grid.rs`: runs of budget + 60 s).
pub const HOLD_S: f64 = 60.0;

/// [N] SPEC §5: least tension after the first 10 s.
const TENSION_MIN_N: f64 = 2.0;
/// [N] SPEC §5: largest tension after the first 10 s.
const TENSION_MAX_N: f64 = 500.0;
/// [m] SPEC §5: least centre-of-mass separation.
const SEPARATION_MIN_M: f64 = 10.0;

/// What an envelope is asked to do.
#[derive(Debug, Clone)]
pub struct Envelope {
    /// the scenario whose initial state is varied (its rate perpendicular to the tether)
    pub scenario: Scenario,
    /// who flies the detumble (the flight controller, with or without the offset)
    pub policy: Policy,
    /// the cells
    pub grid: Grid,
    /// [s] the budget (`None`: the flight controller's, see [`budget_of`](crate::precheck_plan::budget_of))
    pub budget_s: Option<f64>,
    /// also run the closed loop on every cell
    pub simulate: bool,
    /// [-] seed of every random stream of the simulated runs
    pub seed: u64,
    /// [-] worker threads (`None`: one per core)
    pub jobs: Option<usize>,
    /// [-] with `simulate`: this many dispersed plants per cell, drawn from the scenario's
    /// `[dispersions]` (which must be declared), the controller configured from the belief
    /// (`None`: the scenario's own plant, one row per cell)
    pub plants: Option<usize>,
    /// which verdict predicts the cells
    pub prediction: Prediction,
    /// with the robust prediction: the plants of the declared uncertainty it answers for
    pub plant_set: PlantSet,
}

/// Which verdict an envelope predicts its cells with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Prediction {
    /// the belief alone: the controller's own pre-check ([`verdict`](crate::precheck_plan::verdict()))
    #[default]
    Belief,
    /// the verdict over the declared uncertainty ([`Planner::robust_verdict`], over the
    /// envelope's [`PlantSet`]; the belief's where the scenario declares no
    /// `[dispersions]`)
    Robust,
}

/// Who is told how an envelope advances (a progress bar, or nobody: `()`).
pub trait Progress: Sync {
    /// The envelope starts its `cells` cells.
    fn start(&self, _cells: u64) {}
    /// One cell is done (from any worker thread).
    fn cell_done(&self, _cell: &Cell) {}
    /// Every cell is done; the files are written next.
    fn finish(&self) {}
}

impl Progress for () {}

/// The plane perpendicular to the tether at the scenario's initial state, in which the
/// cells turn the initial rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plane {
    /// [-] tether direction (anchor toward tug) in `B2` at the initial state
    pub e_b2: [f64; 3],
    /// [-] direction 0°: the debris `y` axis made perpendicular to `e` (`z` if `e ∥ y`)
    pub u_b2: [f64; 3],
    /// [-] direction 90°: `e × u`
    pub v_b2: [f64; 3],
    /// [deg/s] the scenario's initial rate along `e`, kept in every cell
    pub axial_deg_s: f64,
}

impl Plane {
    /// The plane of `e_b2` (unit) for a scenario whose `debris.initial_rate_deg_s` is
    /// `rate_b2_deg_s`.
    pub fn new(e_b2: [f64; 3], rate_b2_deg_s: [f64; 3]) -> Plane {
        let e = Vector3::from(e_b2);
        let pick = |a: Vector3<f64>| (a - e * a.dot(&e)).try_normalize(1e-6);
        let u = pick(Vector3::y())
            .or_else(|| pick(Vector3::z()))
            .unwrap_or_else(Vector3::y);
        let v = e.cross(&u);
        // components rounded to 1e-12: a tether along a body axis (to rounding of the
        // initial state's rotations) gives exactly that axis, so a cell's rate is exactly
        // `(axial, r cos ψ, r sin ψ)` for `e = x`
        let snap = |a: Vector3<f64>| a.map(|x| (x * 1e12).round() / 1e12 + 0.0);
        let e = snap(e);
        Plane {
            e_b2: e.into(),
            u_b2: snap(u).into(),
            v_b2: snap(v).into(),
            axial_deg_s: Vector3::from(rate_b2_deg_s).dot(&e),
        }
    }

    /// [deg/s] the initial rate of the cell `rate_deg_s` ⟂ the tether at `direction_deg`
    /// from `u` toward `v`, plus the axial rate, in `B2`.
    pub fn rate_b2_deg_s(&self, rate_deg_s: f64, direction_deg: f64) -> [f64; 3] {
        let (sn, cs) = direction_deg.to_radians().sin_cos();
        let w = Vector3::from(self.e_b2) * self.axial_deg_s
            + (Vector3::from(self.u_b2) * cs + Vector3::from(self.v_b2) * sn) * rate_deg_s;
        w.into()
    }

    /// `(rate [deg/s], direction [deg] in [0, 360))` of a rate in `B2`: its part ⟂ the tether.
    pub fn cell_of(&self, rate_b2_deg_s: [f64; 3]) -> (f64, f64) {
        let w = Vector3::from(rate_b2_deg_s);
        let (a, b) = (
            w.dot(&Vector3::from(self.u_b2)),
            w.dot(&Vector3::from(self.v_b2)),
        );
        (a.hypot(b), b.atan2(a).to_degrees().rem_euclid(360.0))
    }
}

/// One cell: its initial rate, the pre-check's verdict and, when simulated, the closed
/// loop's outcome. A row of `envelope.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// [-] which plant of the cell (with `--plants N`: 1 to N, each drawn from
    /// `[dispersions]`; absent, as the whole column, for the scenario's own plant, plant 0)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<u32>,
    /// [deg/s] initial rate magnitude ⟂ the tether
    pub rate_deg_s: f64,
    /// [deg] its direction in the plane ⟂ the tether (see [`Plane`])
    pub direction_deg: f64,
    /// [deg/s] the cell's initial debris rate relative to `O` in `B2`, x
    pub omega_b2_x_deg_s: f64,
    /// [deg/s] same, y
    pub omega_b2_y_deg_s: f64,
    /// [deg/s] same, z
    pub omega_b2_z_deg_s: f64,
    /// [-] pre-check: the pendulum and the controller hold the first swing
    pub predicted_capturable: bool,
    /// [-] pre-check: stabilized within the budget (the robust verdict when the envelope
    /// predicts with it: every plant of the declared uncertainty)
    pub predicted_within_budget: bool,
    /// [s] pre-check: time from the start of Detumble to Stable declared (empty: never)
    pub predicted_time_s: Option<f64>,
    /// [deg/s] pre-check: the axial spin that stays
    pub predicted_residual_axial_deg_s: f64,
    /// [-] robust prediction only: the belief's own verdict (column absent otherwise)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_belief_within_budget: Option<bool>,
    /// robust prediction only: the worst plant of the declared uncertainty (column absent
    /// otherwise)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_worst_plant: Option<String>,
    /// [-] closed loop: stabilized (SPEC §5) by the budget, and held to the end of the
    /// run (empty: not simulated)
    pub simulated_within_budget: Option<bool>,
    /// [s] closed loop: first time from which the SPEC §5 criterion holds to the end of
    /// the run (empty: never, or not simulated)
    pub simulated_time_s: Option<f64>,
    /// [s] closed loop: time with a slack tether
    pub simulated_slack_s: Option<f64>,
    /// [s] closed loop: time in the Safe mode
    pub simulated_safe_s: Option<f64>,
    /// [N] closed loop: peak tension
    pub simulated_peak_tension_n: Option<f64>,
    /// [-] closed loop: the SPEC §5 constraints held (tension in [2, 500] N after the
    /// first 10 s, separation ≥ 10 m; as a Monte Carlo run's); not part of the verdict
    pub simulated_constraints_met: Option<bool>,
    /// [-] the two verdicts agree: the pre-check's "within the budget" equals the closed
    /// loop's "within the budget and every constraint met" (empty: not simulated)
    pub agree: Option<bool>,
    /// [-] dispersed plant only: its trace of inertia over the nominal's
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_inertia_scale: Option<f64>,
    /// [N] dispersed plant only: its thrust
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_thrust_n: Option<f64>,
    /// [m] dispersed plant only: its offset travel
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_offset_travel_m: Option<f64>,
    /// [N] dispersed plant only: its tether stiffness EA
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_tether_ea_n: Option<f64>,
    /// [-] dispersed plant only: its common sensor-noise factor
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_sensor_noise_scale: Option<f64>,
    /// dispersed plant only, and only where the row counts against the pre-check or SPEC
    /// §5 (a constraint broken, or a predicted yes the loop missed): the run again, as a
    /// scenario file and seed ([`Reproducer`]); not a column
    #[serde(skip)]
    pub reproducer: Option<Box<Reproducer>>,
}

/// A dispersed-plant run of an envelope as `tst-sim run` flies it again: the drawn truth,
/// with the controller's belief (the cell's scenario) written out in `[controller]`, and
/// the run's seed (its sensor streams).
#[derive(Debug, Clone, PartialEq)]
pub struct Reproducer {
    /// the drawn plant, the belief in `[controller]`, the cell's initial rate and duration
    pub file: ScenarioFile,
    /// [-] seed of the run's random streams (`tst-sim run --seed`)
    pub seed: u64,
    /// who flew it (`tst-sim run --policy`)
    pub policy: Policy,
}

/// `truth` with every plant quantity the controller of `nominal` believes written into its
/// `[controller]` section, so that a controller configured from the result is configured
/// as one configured from `nominal` (the hardware limits are not beliefs, and a dispersed
/// plant keeps them).
fn with_belief_of(truth: &ScenarioFile, nominal: &ScenarioFile) -> ScenarioFile {
    let base = nominal.controller.clone().unwrap_or_default();
    let mut f = truth.clone();
    f.controller = Some(Plant::believed(nominal).as_controller_section(base));
    f
}

impl Cell {
    /// [-] the closed loop's "yes": stabilized within the budget and every constraint met
    /// (`None`: not simulated).
    pub fn loop_yes(&self) -> Option<bool> {
        self.simulated_within_budget
            .map(|w| w && self.simulated_constraints_met == Some(true))
    }
}

/// What an envelope was and what it found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeMeta {
    /// scenario name
    pub scenario: String,
    /// who flies the detumble
    pub policy: Policy,
    /// [s] the budget
    pub budget_s: f64,
    /// [s] length of each simulated run, budget + [`HOLD_S`] (none when not simulated)
    pub run_duration_s: Option<f64>,
    /// [-] seed of the simulated runs
    pub seed: u64,
    /// the grid
    pub grid: Grid,
    /// the plane the directions turn in
    pub plane: Plane,
    /// `(rate [deg/s], direction [deg])` of the scenario's own initial state
    pub scenario_cell: (f64, f64),
    /// [-] dispersed plants per cell (absent: the scenario's own plant)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plants: Option<usize>,
    /// which verdict predicts the cells
    pub prediction: Prediction,
    /// with the robust prediction: the plants of the declared uncertainty it answers for
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_set: Option<PlantSet>,
}

/// Agreement of the pre-check with the closed loop over the simulated cells (or rows).
/// The loop says "yes" when it stabilizes within the budget *and* meets every constraint
/// (tension in [2, 500] N after the first 10 s, separation ≥ 10 m); with dispersed plants
/// a cell's loop says yes only when every plant does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// [-] both say yes
    pub yes_yes: usize,
    /// [-] both say no
    pub no_no: usize,
    /// [-] the pre-check says yes, the loop misses the budget or violates a constraint (a
    /// false yes: a promise the loop does not keep)
    pub yes_no: usize,
    /// [-] the pre-check says no, the loop yes (a conservative miss)
    pub no_yes: usize,
}

impl Confusion {
    /// [-] simulated cells.
    pub fn cells(&self) -> usize {
        self.yes_yes + self.no_no + self.yes_no + self.no_yes
    }

    /// [-] cells where the verdicts agree.
    pub fn agreeing(&self) -> usize {
        self.yes_yes + self.no_no
    }

    /// [-] share of the cells where the verdicts agree (NaN without a cell).
    pub fn agreement(&self) -> f64 {
        self.agreeing() as f64 / self.cells() as f64
    }
}

/// An envelope's result: what it was, and its cells, rate by rate, in the grid's order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeResult {
    /// what the envelope was
    pub meta: EnvelopeMeta,
    /// the cells
    pub cells: Vec<Cell>,
}

impl EnvelopeResult {
    /// The agreement counts per cell; `None` when nothing was simulated. With dispersed
    /// plants a cell's loop says yes only when every plant of it does.
    pub fn confusion(&self) -> Option<Confusion> {
        let mut groups: Vec<(bool, bool)> = Vec::new();
        let mut last: Option<(f64, f64)> = None;
        for cell in &self.cells {
            let Some(ok) = cell.loop_yes() else {
                continue;
            };
            let key = (cell.rate_deg_s, cell.direction_deg);
            match groups.last_mut() {
                Some((_, all)) if last == Some(key) => *all &= ok,
                _ => groups.push((cell.predicted_within_budget, ok)),
            }
            last = Some(key);
        }
        Confusion::of(groups)
    }

    /// The agreement counts per row (per cell and plant); the same as
    /// [`EnvelopeResult::confusion`] with one plant per cell.
    pub fn row_confusion(&self) -> Option<Confusion> {
        Confusion::of(
            self.cells
                .iter()
                .filter_map(|c| c.loop_yes().map(|ok| (c.predicted_within_budget, ok))),
        )
    }

    /// The rows where the verdicts disagree.
    pub fn disagreements(&self) -> impl Iterator<Item = &Cell> {
        self.cells.iter().filter(|c| c.agree == Some(false))
    }
}

impl Confusion {
    /// The counts of `(pre-check yes, loop yes)` pairs; `None` without one.
    fn of(pairs: impl IntoIterator<Item = (bool, bool)>) -> Option<Confusion> {
        let mut c = Confusion {
            yes_yes: 0,
            no_no: 0,
            yes_no: 0,
            no_yes: 0,
        };
        let mut any = false;
        for (pred, sim) in pairs {
            any = true;
            match (pred, sim) {
                (true, true) => c.yes_yes += 1,
                (false, false) => c.no_no += 1,
                (true, false) => c.yes_no += 1,
                (false, true) => c.no_yes += 1,
            }
        }
        any.then_some(c)
    }
}

/// The scenario of one cell: `base` with its initial debris rate replaced and the
/// duration of a run judged against `budget_s`.
fn cell_scenario(
    base: &Scenario,
    plane: &Plane,
    rate_deg_s: f64,
    direction_deg: f64,
    duration_s: f64,
) -> Result<Scenario, PlanError> {
    let mut f = base.file.clone();
    f.debris.initial_rate_deg_s = plane.rate_b2_deg_s(rate_deg_s, direction_deg);
    f.duration_s = duration_s;
    Scenario::from_file(f).map_err(|source| PlanError::CellScenario {
        rate_deg_s,
        direction_deg,
        source,
    })
}

/// The seed of plant `plant` (1, 2, …) of the cell `(rate_deg_s, direction_deg)` of an
/// envelope seeded `seed`: from those alone, whatever the grid, the number of plants or
/// the threads. It seeds both the plant's draws and its sensor streams, as a Monte Carlo
/// run's seed does.
fn plant_seed(seed: u64, rate_deg_s: f64, direction_deg: f64, plant: u32) -> u64 {
    let cell = run_seed(
        run_seed(seed, rate_deg_s.to_bits()),
        direction_deg.to_bits(),
    );
    run_seed(cell, u64::from(plant))
}

/// One row: a cell's scenario `s` (the belief's), and the plant it is flown on.
struct Task {
    rate_deg_s: f64,
    direction_deg: f64,
    /// `None`: the scenario's own plant
    plant: Option<u32>,
}

/// The prediction of one cell: the belief's verdict, or the robust one.
#[derive(Clone)]
struct Predicted {
    capturable: bool,
    within_budget: bool,
    time_s: Option<f64>,
    residual_axial_deg_s: f64,
    belief_within_budget: Option<bool>,
    worst_plant: Option<String>,
}

fn predict(e: &Envelope, planner: &Planner, s: &Scenario) -> Predicted {
    match e.prediction {
        Prediction::Belief => {
            let v = planner.belief_verdict(s);
            Predicted {
                capturable: v.report.capturable,
                within_budget: v.within_budget(),
                time_s: v.time_to_stabilize_s(),
                residual_axial_deg_s: f64::from(v.report.residual_axial_spin_rad_s).to_degrees(),
                belief_within_budget: None,
                worst_plant: None,
            }
        }
        Prediction::Robust => {
            let r = planner.robust_verdict(s);
            let w = r.worst();
            Predicted {
                capturable: r.corners.iter().all(|c| c.verdict.report.capturable),
                within_budget: r.within_budget,
                time_s: w.verdict.time_to_stabilize_s(),
                residual_axial_deg_s: f64::from(r.belief.report.residual_axial_spin_rad_s)
                    .to_degrees(),
                belief_within_budget: Some(r.belief.within_budget()),
                worst_plant: Some(w.corner.label()),
            }
        }
    }
}

/// One row: the cell's scenario, the prediction and, with `e.simulate`, the closed loop's
/// outcome on the cell's own plant or on its dispersed plant `task.plant`.
fn one_row(
    e: &Envelope,
    plane: &Plane,
    budget_s: f64,
    planner: &Planner,
    task: &Task,
) -> Result<Cell, PlanError> {
    let (rate_deg_s, direction_deg) = (task.rate_deg_s, task.direction_deg);
    let s = cell_scenario(
        &e.scenario,
        plane,
        rate_deg_s,
        direction_deg,
        budget_s + HOLD_S,
    )?;
    let p = predict(e, planner, &s);
    let w = s.file.debris.initial_rate_deg_s;
    let mut cell = Cell {
        plant: task.plant,
        rate_deg_s,
        direction_deg,
        omega_b2_x_deg_s: w[0],
        omega_b2_y_deg_s: w[1],
        omega_b2_z_deg_s: w[2],
        predicted_capturable: p.capturable,
        predicted_within_budget: p.within_budget,
        predicted_time_s: p.time_s,
        predicted_residual_axial_deg_s: p.residual_axial_deg_s,
        predicted_belief_within_budget: p.belief_within_budget,
        predicted_worst_plant: p.worst_plant,
        simulated_within_budget: None,
        simulated_time_s: None,
        simulated_slack_s: None,
        simulated_safe_s: None,
        simulated_peak_tension_n: None,
        simulated_constraints_met: None,
        agree: None,
        plant_inertia_scale: None,
        plant_thrust_n: None,
        plant_offset_travel_m: None,
        plant_tether_ea_n: None,
        plant_sensor_noise_scale: None,
        reproducer: None,
    };
    if e.simulate {
        let fail = |source| PlanError::CellRun {
            rate_deg_s,
            direction_deg,
            source,
        };
        let (truth, seed) = match (task.plant, &e.scenario.file.dispersions) {
            (Some(k), Some(d)) => {
                let seed = plant_seed(e.seed, rate_deg_s, direction_deg, k);
                let mut a = disperse(&s.file, d, seed);
                // the cell's initial rate exactly as the cell defines it
                a.file.debris.initial_rate_deg_s = s.file.debris.initial_rate_deg_s;
                cell.plant_inertia_scale = Some(a.inertia_scale);
                cell.plant_thrust_n = Some(a.file.tug.thrust.thrust_n);
                cell.plant_offset_travel_m = Some(a.file.offset.travel_m);
                cell.plant_tether_ea_n = Some(a.file.tether.ea_n);
                cell.plant_sensor_noise_scale = Some(a.sensor_noise_scale);
                let truth =
                    Scenario::from_file(a.file).map_err(|source| PlanError::CellScenario {
                        rate_deg_s,
                        direction_deg,
                        source,
                    })?;
                (Some(truth), seed)
            }
            (Some(_), None) => return Err(PlanError::NoDispersions),
            (None, _) => (None, e.seed),
        };
        let opts = RunOptions {
            seed,
            policy: e.policy,
        };
        // the truth the dispersed plant, the controller configured from the cell's scenario
        // (the belief), as a Monte Carlo run is flown
        let sim = match &truth {
            Some(t) => Simulation::with_nominal(t, opts, &s),
            None => Simulation::new(&s, opts),
        };
        let out = sim.map_err(fail)?.run(|_, _| {}).map_err(fail)?;
        let sm = &out.summary;
        let within = sm.stabilization_time_s.is_some_and(|t| t <= budget_s);
        let safe_ticks = out.rows.iter().filter(|r| r.mode == "safe").count();
        let met = sm.min_tension_after_10s_n >= TENSION_MIN_N
            && sm.max_tension_after_10s_n <= TENSION_MAX_N
            && sm.min_separation_m >= SEPARATION_MIN_M;
        cell.simulated_within_budget = Some(within);
        cell.simulated_time_s = sm.stabilization_time_s;
        cell.simulated_slack_s = Some(sm.slack_s);
        cell.simulated_safe_s = Some(safe_ticks as f64 * s.tick_s());
        cell.simulated_peak_tension_n = Some(sm.peak_tension_n);
        cell.simulated_constraints_met = Some(met);
        cell.agree = Some((within && met) == cell.predicted_within_budget);
        if let Some(t) = truth
            .as_ref()
            .filter(|_| !met || (p.within_budget && !within))
        {
            cell.reproducer = Some(Box::new(Reproducer {
                file: with_belief_of(&t.file, &s.file),
                seed,
                policy: e.policy,
            }));
        }
    }
    Ok(cell)
}

/// Evaluate the envelope: the prediction (the belief's [`verdict`](crate::precheck_plan::verdict()), or the robust one) on
/// every cell and, with `simulate`, the closed loop (on the scenario's own plant, or on
/// `plants` dispersed plants per cell), in parallel on `jobs` threads; `progress` hears of
/// each row. The result does not depend on the number of threads.
pub fn run_envelope(e: &Envelope, progress: &dyn Progress) -> Result<EnvelopeResult, PlanError> {
    if e.plants.is_some() && e.scenario.file.dispersions.is_none() {
        return Err(PlanError::NoDispersions);
    }
    if e.plants == Some(0) {
        return Err(PlanError::Plants);
    }
    let planner = Planner::with_set(&e.scenario, e.policy, e.budget_s, e.plant_set)?;
    let budget_s = planner.budget_s();
    let base = planner.belief_verdict(&e.scenario);
    let plane = Plane::new(base.e_b2, e.scenario.file.debris.initial_rate_deg_s);
    let meta = EnvelopeMeta {
        scenario: e.scenario.name().to_string(),
        policy: e.policy,
        budget_s,
        run_duration_s: e.simulate.then_some(budget_s + HOLD_S),
        seed: e.seed,
        grid: e.grid.clone(),
        plane,
        scenario_cell: plane.cell_of(e.scenario.file.debris.initial_rate_deg_s),
        plants: e.plants,
        prediction: e.prediction,
        plant_set: (e.prediction == Prediction::Robust).then_some(e.plant_set),
    };
    let plants: Vec<Option<u32>> = match e.plants {
        Some(n) if e.simulate => (1..=n as u32).map(Some).collect(),
        _ => vec![None],
    };
    let todo: Vec<Task> = e
        .grid
        .cells()
        .into_iter()
        .flat_map(|(rate_deg_s, direction_deg)| {
            plants.iter().map(move |&plant| Task {
                rate_deg_s,
                direction_deg,
                plant,
            })
        })
        .collect();
    progress.start(todo.len() as u64);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(e.jobs.unwrap_or(0))
        .build()?;
    let cells = pool.install(|| {
        todo.par_iter()
            .map(|task| {
                let c = one_row(e, &plane, budget_s, &planner, task);
                if let Ok(c) = &c {
                    progress.cell_done(c);
                }
                c
            })
            .collect::<Result<Vec<Cell>, PlanError>>()
    });
    progress.finish();
    Ok(EnvelopeResult {
        meta,
        cells: cells?,
    })
}
