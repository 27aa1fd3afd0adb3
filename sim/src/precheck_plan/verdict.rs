//! The pre-check's verdict for a scenario's initial state, made as the flight controller
//! makes it on its Check → Detumble tick.

use std::fmt::Write as _;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tst_controller::{
    precheck_approaching, Config, ConfigError, Params, PrecheckLimit, PrecheckParams,
    PrecheckReport, NEVER_S,
};

use crate::flight::{controller_config, Plant, Policy};
use crate::model::{system_frame, State};
use crate::scenario::{Dispersions, Scenario};
use crate::sim::measure;

use super::error::PlanError;

/// The pre-check of a scenario's initial state, and what it was given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verdict {
    /// who flies the detumble (the pre-check predicts the controller with or without its
    /// offset channel)
    pub policy: Policy,
    /// [s] the budget the verdict is judged against
    pub budget_s: f64,
    /// [rad/s] debris rate relative to `O` in `B2` at the initial state (what the
    /// controller passes: its estimate of it)
    pub omega_rel_b2_rad_s: [f64; 3],
    /// [-] unit vector from the debris anchor toward the tug in `B2` at the initial state
    pub e_b2: [f64; 3],
    /// [N] tether tension of the initial state (the truth)
    pub tension_initial_n: f64,
    /// [N] tension handed to the pre-check: the sustained towing tension `T_n`, or the
    /// measured one for a tow too weak to hold the tether taut
    /// (`PrecheckParams::sustained_tension_n`)
    pub tension_n: f64,
    /// [m] anchor lever `|a2|` (the pendulum's well is `2 T |a2|`)
    pub anchor_lever_m: f64,
    /// the pre-check's report
    pub report: PrecheckReport,
}

impl Verdict {
    /// [s] predicted time from the start of Detumble to Stable declared; `None` when the
    /// pre-check sees no stabilization (`NEVER_S`) or could not compute.
    pub fn time_to_stabilize_s(&self) -> Option<f64> {
        let t = self.report.time_to_stabilize_s;
        (self.report.computed && t.is_finite() && t < NEVER_S).then_some(f64::from(t))
    }

    /// [-] the verdict: stabilized within the budget.
    pub fn within_budget(&self) -> bool {
        self.report.computed && self.report.stabilizable_within_budget
    }
}

/// The budget the flight controller flying `policy` over `scenario` judges against:
/// `budget_s` when given (checked: positive and finite), else its configuration's
/// (`precheck_budget_s` of [`controller_config`]).
pub fn budget_of(
    scenario: &Scenario,
    policy: Policy,
    budget_s: Option<f64>,
) -> Result<f64, PlanError> {
    match budget_s {
        Some(b) if b.is_finite() && b > 0.0 => Ok(b),
        Some(b) => Err(PlanError::Budget(b)),
        None => Ok(f64::from(
            params_of(scenario, policy)?.precheck().budget_s(),
        )),
    }
}

/// The controller parameters of `policy` over `scenario`, as the flight computer builds
/// them.
fn params_of(scenario: &Scenario, policy: Policy) -> Result<Params, PlanError> {
    Params::new(&config_of(scenario, policy)?).map_err(PlanError::ControllerConfig)
}

/// The controller configuration of `policy` over `scenario` ([`controller_config`]: the
/// belief).
fn config_of(scenario: &Scenario, policy: Policy) -> Result<Config, PlanError> {
    let offset_enabled = policy
        .offset_enabled()
        .ok_or(PlanError::NoController(policy.as_str()))?;
    Ok(controller_config(scenario, offset_enabled))
}

/// What the pre-check is handed from a scenario's initial state (the truth, where the
/// controller has its estimates): the debris rate relative to `O` in `B2`, the tether
/// direction in `B2` and the tension of the initial state.
struct Inputs {
    w_rel: Vector3<f64>,
    e_b2: Vector3<f64>,
    tension_initial_n: f64,
    /// [m/s] the bodies' approach speed (minus the separation rate) at the initial state
    approach_m_s: f64,
}

impl Inputs {
    fn of(scenario: &Scenario) -> Inputs {
        let truth = scenario.truth();
        let (model, y) = (truth.model(), truth.state());
        let (m, sample, _) = measure(model, 0.0, y);
        let s = State::view(y);
        let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
        let frame = system_frame(&model.params, y);
        let d = s.r2 - s.r1;
        let approach_m_s = match d.try_normalize(1e-9) {
            Some(u) => -(s.v2 - s.v1).dot(&u),
            None => 0.0,
        };
        Inputs {
            w_rel: s.w2 - q_nb2.inverse_transform_vector(&frame.omega_on_n),
            e_b2: m.e_b2,
            tension_initial_n: sample.tension_n,
            approach_m_s,
        }
    }
}

/// The pre-check with the parameters `params` on the inputs `i`.
fn judge(
    policy: Policy,
    budget_s: f64,
    p: &PrecheckParams,
    i: &Inputs,
    anchor_lever_m: f64,
) -> Verdict {
    let tension_n = p.sustained_tension_n(Some(i.tension_initial_n as f32));
    let to_f32 = |v: &Vector3<f64>| v.map(|x| x as f32);
    let report = precheck_approaching(
        p,
        to_f32(&i.w_rel),
        to_f32(&i.e_b2),
        tension_n,
        budget_s as f32,
        i.approach_m_s as f32,
    );
    Verdict {
        policy,
        budget_s,
        omega_rel_b2_rad_s: i.w_rel.into(),
        e_b2: i.e_b2.into(),
        tension_initial_n: i.tension_initial_n,
        tension_n: f64::from(tension_n),
        anchor_lever_m,
        report,
    }
}

/// [m] the believed anchor lever `|a2|` of `scenario`.
fn anchor_lever_m(scenario: &Scenario) -> f64 {
    Vector3::from(Plant::believed(&scenario.file).debris_anchor_b2_m).norm()
}

/// The pre-check of the initial state of `scenario` for the controller flying `policy`,
/// against `budget_s` (default: the controller's own, see [`budget_of`]): the verdict of
/// the belief alone (the controller's configuration), as the flight controller makes it.
///
/// Made as on the controller's Check → Detumble tick: the parameters from the controller
/// configuration of the scenario ([`controller_config`]), the debris rate relative to `O`
/// in `B2` and the tether direction `e` in `B2` of the initial state (the truth, where the
/// controller has its estimates), and the tension `sustained_tension_n` picks from the
/// initial one (the towing tension `T_n` for any tow that holds the tether taut).
///
/// ```
/// use tst_sim::flight::Policy;
/// use tst_sim::precheck_plan::verdict;
/// use tst_sim::scenario::Scenario;
/// let s = Scenario::load(std::path::Path::new("../scenarios/detumble.toml"))?;
/// let v = verdict(&s, Policy::OffsetReel, None)?;
/// assert!(v.report.capturable && v.within_budget());
/// assert_eq!(v.budget_s, 120.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn verdict(
    scenario: &Scenario,
    policy: Policy,
    budget_s: Option<f64>,
) -> Result<Verdict, PlanError> {
    Ok(Planner::new(scenario, policy, budget_s)?.belief_verdict(scenario))
}

/// The pre-check's verdict over the declared uncertainty of `scenario` (its
/// `[dispersions]`) with the default plant set ([`PlantSet::default`]: 59 sampled
/// plants), see [`Planner::robust_verdict`].
///
/// ```
/// use tst_sim::flight::Policy;
/// use tst_sim::precheck_plan::robust_verdict;
/// use tst_sim::scenario::Scenario;
/// let s = Scenario::load(std::path::Path::new("../scenarios/detumble.toml"))?;
/// let r = robust_verdict(&s, Policy::OffsetReel, None)?;
/// assert_eq!(r.corners.len(), 60); // the belief and 59 plants drawn from the box
/// assert!(r.belief.within_budget() && r.within_budget);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn robust_verdict(
    scenario: &Scenario,
    policy: Policy,
    budget_s: Option<f64>,
) -> Result<RobustVerdict, PlanError> {
    Ok(Planner::new(scenario, policy, budget_s)?.robust_verdict(scenario))
}

/// Which plants of the declared uncertainty the robust verdict answers for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantSet {
    /// the 2⁶ = 64 corners of the `[dispersions]` box: the worst case. A "yes" holds for
    /// every plant of the box (as far as the per-plant pre-check does), and is refused
    /// wherever one corner misses, however unlikely that corner is.
    Corners,
    /// `plants` plants drawn uniformly from the box, as a Monte Carlo campaign draws them
    /// (each factor `1 + u·fraction`, `u` uniform in [−1, 1]), from a fixed seed: a stated
    /// probability. A "yes" (every drawn plant within) bounds the share of the box's
    /// plants that miss by `1 − 0.05^(1/plants)` at 95 % confidence (exact binomial;
    /// 5.0 % for 59 plants, Wilks' 95/95 number).
    Sampled {
        /// [-] plants drawn (the belief comes on top)
        plants: u32,
    },
}

impl Default for PlantSet {
    /// 59 sampled plants: "at least 95 % of the declared plants stabilize within the
    /// budget, at 95 % confidence" where every one of them is predicted to.
    fn default() -> Self {
        PlantSet::Sampled { plants: 59 }
    }
}

impl PlantSet {
    /// [-] a one-sided upper bound at 95 % confidence on the share of the box's plants
    /// that miss, when every one of the set's plants is within (`None` for the corners:
    /// the worst case, no probability).
    pub fn miss_bound_95(&self) -> Option<f64> {
        match *self {
            PlantSet::Corners => None,
            PlantSet::Sampled { plants } => {
                Some(1.0 - 0.05f64.powf(1.0 / f64::from(plants.max(1))))
            }
        }
    }

    /// The set as a person reads it: "the 64 corners of [dispersions]" or "59 plants drawn
    /// uniformly from [dispersions] (seed 19)".
    pub fn label(&self) -> String {
        match *self {
            PlantSet::Corners => "the 64 corners of [dispersions] (worst case)".into(),
            PlantSet::Sampled { plants } => {
                format!("{plants} plants drawn uniformly from [dispersions] (seed {SAMPLE_SEED})")
            }
        }
    }
}

/// [-] seed of the sampled plant set: fixed, so a scenario's verdict is reproducible and
/// every cell of an envelope is judged against the same plants (and never against the
/// plants an envelope or a campaign flies, which come from their own seeds and stream).
pub const SAMPLE_SEED: u64 = 19;

/// A plant of the declared uncertainty: the factor each plant quantity the pre-check uses
/// is given against the belief. The corners of the dispersion box have each factor at
/// `1 ± fraction` of the scenario's `[dispersions]`; the belief has them all 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Corner {
    /// [-] factor of each principal (diagonal) debris moment, `(J_xx, J_yy, J_zz)`; the
    /// products of inertia are kept (`inertia_fraction`)
    pub inertia: [f64; 3],
    /// [-] factor of the thrust (`thrust_fraction`)
    pub thrust: f64,
    /// [-] factor of the offset travel (`offset_travel_fraction`)
    pub travel: f64,
    /// [-] factor of the tether stiffness EA (`tether_stiffness_fraction`)
    pub ea: f64,
}

impl Corner {
    /// The belief itself: every factor 1.
    pub const BELIEF: Corner = Corner {
        inertia: [1.0; 3],
        thrust: 1.0,
        travel: 1.0,
        ea: 1.0,
    };

    /// The 2⁶ = 64 corners of the box `d` declares, in a fixed order (each factor low
    /// before high, the inertia's x moment slowest, EA fastest).
    pub fn corners(d: &Dispersions) -> Vec<Corner> {
        let pm = |f: f64, bit: bool| if bit { 1.0 + f } else { 1.0 - f };
        (0..64u32)
            .map(|k| {
                let b = |i: u32| (k >> (5 - i)) & 1 == 1;
                Corner {
                    inertia: [
                        pm(d.inertia_fraction, b(0)),
                        pm(d.inertia_fraction, b(1)),
                        pm(d.inertia_fraction, b(2)),
                    ],
                    thrust: pm(d.thrust_fraction, b(3)),
                    travel: pm(d.offset_travel_fraction, b(4)),
                    ea: pm(d.tether_stiffness_fraction, b(5)),
                }
            })
            .collect()
    }

    /// `n` plants drawn uniformly from the box `d` declares, from [`SAMPLE_SEED`]: each
    /// principal moment, the thrust, the travel and EA scaled by `1 + u·fraction` with `u`
    /// uniform in [−1, 1], drawn in that order (the products of inertia kept, as at the
    /// corners; the sensor noise and the rate are not pre-check inputs of the plant).
    pub fn sampled(d: &Dispersions, n: u32) -> Vec<Corner> {
        Corner::sampled_where(d, n, |_| true)
    }

    /// As [`Corner::sampled`], keeping only the draws `keep` accepts (the next draw of the
    /// same stream replaces a refused one), at most 100 draws per plant kept.
    pub fn sampled_where(d: &Dispersions, n: u32, keep: impl Fn(&Corner) -> bool) -> Vec<Corner> {
        let mut rng = ChaCha8Rng::seed_from_u64(SAMPLE_SEED);
        let mut u = |f: f64| 1.0 + f * (2.0 * rng.random::<f64>() - 1.0);
        let mut out = Vec::with_capacity(n as usize);
        for _ in 0..100 * u64::from(n) {
            if out.len() == n as usize {
                break;
            }
            let c = Corner {
                inertia: [
                    u(d.inertia_fraction),
                    u(d.inertia_fraction),
                    u(d.inertia_fraction),
                ],
                thrust: u(d.thrust_fraction),
                travel: u(d.offset_travel_fraction),
                ea: u(d.tether_stiffness_fraction),
            };
            if keep(&c) {
                out.push(c);
            }
        }
        out
    }

    /// The plant as a person reads it: "inertia ×(1.2, 1.2, 0.8), thrust ×0.9, travel
    /// ×0.9, EA ×0.8" ("the belief" for [`Corner::BELIEF`]).
    pub fn label(&self) -> String {
        if *self == Corner::BELIEF {
            return "the belief".into();
        }
        let f = |x: f64| {
            let t = format!("{x:.3}");
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        };
        let [a, b, c] = self.inertia.map(f);
        format!(
            "inertia ×({a}, {b}, {c}), thrust ×{}, travel ×{}, EA ×{}",
            f(self.thrust),
            f(self.travel),
            f(self.ea)
        )
    }
}

/// The pre-check's parameters for the plant `corner`: the controller configured from the
/// belief (its gains, floors and thresholds: `belief`) flying a plant whose quantities are
/// the corner's (each principal debris moment, the thrust, the offset travel, EA scaled
/// from the belief's configuration), through [`PrecheckParams::for_plant`].
fn corner_params(
    config: &Config,
    belief: &Params,
    corner: &Corner,
) -> Result<PrecheckParams, ConfigError> {
    let mut c = *config;
    for (k, f) in corner.inertia.iter().enumerate() {
        c.debris_inertia_b2_kg_m2[k][k] *= *f as f32;
    }
    c.thrust_n *= corner.thrust as f32;
    c.offset_travel_m *= corner.travel as f32;
    c.tether_ea_n *= corner.ea as f32;
    let plant = Params::new(&c)?;
    Ok(belief.precheck().for_plant(plant.precheck()))
}

/// The verdict of one plant of the declared uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CornerVerdict {
    /// the plant
    pub corner: Corner,
    /// the pre-check of the initial state for that plant (its tension the plant's
    /// `sustained_tension_n`)
    pub verdict: Verdict,
}

/// The verdict over the declared uncertainty: over the belief and the plants of the
/// `[dispersions]` box ([`PlantSet`]: its corners, or plants drawn from it) of the plant
/// quantities the pre-check uses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustVerdict {
    /// which plants of the box the verdict answers for
    pub set: PlantSet,
    /// the verdict of the belief alone (the controller's configuration)
    pub belief: Verdict,
    /// the belief first, then the plants of the set (only the belief without
    /// `[dispersions]`)
    pub corners: Vec<CornerVerdict>,
    /// index into `corners` of the worst plant: the first with the longest predicted time
    /// (never, or not computed, the longest)
    pub worst: usize,
    /// [-] every plant stabilizes within the budget
    pub within_budget: bool,
    /// [-] the scenario declares `[dispersions]` (else the verdict is the belief's)
    pub dispersed: bool,
}

impl RobustVerdict {
    /// The worst plant's verdict.
    pub fn worst(&self) -> &CornerVerdict {
        &self.corners[self.worst]
    }

    /// [-] plants that stabilize within the budget.
    pub fn plants_within_budget(&self) -> usize {
        self.corners
            .iter()
            .filter(|c| c.verdict.within_budget())
            .count()
    }
}

/// The pre-check as a planner makes it for one scenario and its cells: the parameters of
/// the belief and of every corner of the declared uncertainty, made once.
#[derive(Debug, Clone)]
pub struct Planner {
    policy: Policy,
    set: PlantSet,
    budget_s: f64,
    belief: Params,
    /// the plants of the set and their parameters (empty without `[dispersions]`)
    corners: Vec<(Corner, PrecheckParams)>,
}

impl Planner {
    /// The planner of `scenario` flown by `policy`, against `budget_s` (default: the
    /// controller's own, see [`budget_of`]). The cells of an envelope share it: they differ
    /// from the scenario only in their initial rate, which the configuration does not use.
    pub fn new(
        scenario: &Scenario,
        policy: Policy,
        budget_s: Option<f64>,
    ) -> Result<Planner, PlanError> {
        Planner::with_set(scenario, policy, budget_s, PlantSet::default())
    }

    /// As [`Planner::new`], the robust verdict over the plant set `set`.
    pub fn with_set(
        scenario: &Scenario,
        policy: Policy,
        budget_s: Option<f64>,
        set: PlantSet,
    ) -> Result<Planner, PlanError> {
        if set == (PlantSet::Sampled { plants: 0 }) {
            return Err(PlanError::Samples);
        }
        let config = config_of(scenario, policy)?;
        let belief = Params::new(&config).map_err(PlanError::ControllerConfig)?;
        let budget_s = match budget_s {
            Some(b) if b.is_finite() && b > 0.0 => b,
            Some(b) => return Err(PlanError::Budget(b)),
            None => f64::from(belief.precheck().budget_s()),
        };
        // a plant whose inertia is not physical (a slender body's small moment scaled up
        // past the sum of the others) does not exist: a corner is left out, a draw is
        // drawn again, as a Monte Carlo run's is
        let physical = |c: &Corner| {
            let mut j = config.debris_inertia_b2_kg_m2;
            for (k, f) in c.inertia.iter().enumerate() {
                j[k][k] *= *f as f32;
            }
            tst_hal::field::inertia("debris inertia", j).is_ok()
        };
        let corners = match &scenario.file.dispersions {
            None => Vec::new(),
            Some(d) => match set {
                PlantSet::Corners => Corner::corners(d).into_iter().filter(physical).collect(),
                PlantSet::Sampled { plants } => Corner::sampled_where(d, plants, physical),
            }
            .into_iter()
            .map(|c| {
                corner_params(&config, &belief, &c)
                    .map(|p| (c, p))
                    .map_err(PlanError::ControllerConfig)
            })
            .collect::<Result<_, _>>()?,
        };
        Ok(Planner {
            policy,
            set,
            budget_s,
            belief,
            corners,
        })
    }

    /// [s] the budget the verdicts are judged against.
    pub fn budget_s(&self) -> f64 {
        self.budget_s
    }

    /// The verdict of the belief alone on the initial state of `scenario` (the scenario
    /// of the planner, or one of its cells).
    pub fn belief_verdict(&self, scenario: &Scenario) -> Verdict {
        judge(
            self.policy,
            self.budget_s,
            self.belief.precheck(),
            &Inputs::of(scenario),
            anchor_lever_m(scenario),
        )
    }

    /// The robust verdict on the initial state of `scenario`: the pre-check of the belief
    /// and of each plant of the set, taken from the declared dispersion box (each principal
    /// debris moment ×(1 ± `inertia_fraction`), products of inertia unchanged; thrust ×(1 ±
    /// `thrust_fraction`); offset travel ×(1 ± `offset_travel_fraction`); EA ×(1 ±
    /// `tether_stiffness_fraction`)): its 64 corners, or plants drawn uniformly from it
    /// ([`PlantSet`]), each with its own sustained tension; "yes" only when every one says
    /// yes. The box is centred on the belief. Without `[dispersions]` it is the belief's
    /// verdict.
    pub fn robust_verdict(&self, scenario: &Scenario) -> RobustVerdict {
        let inputs = Inputs::of(scenario);
        let lever = anchor_lever_m(scenario);
        let mut corners = vec![CornerVerdict {
            corner: Corner::BELIEF,
            verdict: judge(
                self.policy,
                self.budget_s,
                self.belief.precheck(),
                &inputs,
                lever,
            ),
        }];
        for (c, p) in &self.corners {
            corners.push(CornerVerdict {
                corner: *c,
                verdict: judge(self.policy, self.budget_s, p, &inputs, lever),
            });
        }
        // the longest predicted time; never and not computed the longest of all
        let key = |v: &Verdict| match (v.report.computed, v.time_to_stabilize_s()) {
            (false, _) => (2, 0.0),
            (true, None) => (1, 0.0),
            (true, Some(t)) => (0, t),
        };
        let mut worst = 0;
        for (k, c) in corners.iter().enumerate() {
            let (a, b) = (key(&c.verdict), key(&corners[worst].verdict));
            if a.0 > b.0 || (a.0 == b.0 && a.1 > b.1) {
                worst = k;
            }
        }
        RobustVerdict {
            set: self.set,
            belief: corners[0].verdict,
            within_budget: corners.iter().all(|c| c.verdict.within_budget()),
            worst,
            dispersed: !self.corners.is_empty(),
            corners,
        }
    }
}

/// The limit that decides a "no", named with its numbers ("winch rate: anchor 0.42 m/s +
/// approach 0.00 m/s + tension correction 0.09 m/s = 0.51 m/s > winch 0.50 m/s"); `None`
/// for a yes or a report not computed.
pub fn limit_text(r: &PrecheckReport) -> Option<String> {
    let (v, b) = (r.limit_value_si, r.limit_bound_si);
    Some(match r.limit {
        PrecheckLimit::None => return None,
        PrecheckLimit::TensionFloor => format!(
            "tension floor: the mean tension {v:.2} N is not above the slack guard or T_min ({b:.2} N)"
        ),
        PrecheckLimit::TensionDip => format!(
            "tension floor: the reel's reference floor less 3σ of the load cell, {v:.2} N < T_min {b:.2} N"
        ),
        PrecheckLimit::WinchRate => format!(
            "winch rate: anchor {:.2} m/s + approach {:.2} m/s + tension correction {:.2} m/s = {v:.2} m/s > winch {b:.2} m/s",
            r.anchor_speed_m_s, r.approach_m_s, r.tension_correction_m_s
        ),
        PrecheckLimit::WinchAccel => {
            format!("winch acceleration: anchor {v:.2} m/s² > winch {b:.2} m/s²")
        }
        PrecheckLimit::SlackPerTurn => {
            format!("slack per turn {v:.1} s > slack timeout {b:.1} s")
        }
        PrecheckLimit::TautTracking => format!(
            "taut tracking: the reel's lag {:.1} mm > stretch margin {:.1} mm",
            v * 1000.0,
            b * 1000.0
        ),
        PrecheckLimit::OffsetReversal => format!(
            "offset stage: reversal phase {v:.2} rad ≥ π (it cannot reverse within half a swing)"
        ),
        PrecheckLimit::Budget => format!(
            "budget: {:.0} s predicted, {v:.0} s with the time model's margin, > {b:.0} s",
            r.time_to_stabilize_s
        ),
    })
}

/// One line on a plant's verdict: "131 s > 120 s budget (capturable: no; …)".
pub fn plant_line(v: &Verdict) -> String {
    let r = &v.report;
    if !r.computed {
        return "not computed (no usable inputs)".into();
    }
    let time = match v.time_to_stabilize_s() {
        Some(t) if v.within_budget() => format!("{t:.0} s ≤ {:.0} s budget", v.budget_s),
        Some(t) => format!("{t:.0} s, not within the {:.0} s budget", v.budget_s),
        None => "never stabilizes".into(),
    };
    let mut why = format!(
        "capturable {}: energy {:.1} J against {:.1} J",
        if r.capturable { "yes" } else { "no" },
        r.energy_j,
        r.capture_energy_j
    );
    if !r.capturable {
        let _ = write!(
            why,
            "; spin-down {}; slack per turn {:.2} s; span error {:.4} m against {:.4} m of stretch margin",
            if r.spin_down_s < NEVER_S {
                format!("{:.0} s", r.spin_down_s)
            } else {
                "never".into()
            },
            r.slack_per_turn_s,
            r.tracking_error_m,
            r.stretch_margin_m
        );
    }
    match limit_text(r) {
        Some(l) if r.limit != PrecheckLimit::Budget => {
            format!("{time}: {l} ({why}; tension {:.2} N)", r.tension_used_n)
        }
        _ => format!("{time} ({why}; tension {:.2} N)", r.tension_used_n),
    }
}

/// The robust verdict for a terminal: the verdict over the declared uncertainty, the
/// worst plant and why, the belief's verdict beside it; then the belief's report in
/// detail ([`verdict_text`]).
pub fn robust_text(scenario: &str, r: &RobustVerdict) -> String {
    let mut s = String::new();
    let b = &r.belief;
    let line = |s: &mut String, k: &str, val: String| {
        let _ = writeln!(s, "  {k:<27} {val}");
    };
    let _ = writeln!(
        s,
        "{scenario}: pre-check of the initial state over the declared uncertainty (policy {}, budget {:.0} s)",
        b.policy.as_str(),
        b.budget_s
    );
    let yes = |ok: bool| {
        if ok {
            "stabilizes within the budget"
        } else {
            "does NOT stabilize within the budget"
        }
    };
    if r.dispersed {
        line(
            &mut s,
            "ROBUST VERDICT",
            format!(
                "{} for {} ({} of {} plants within: the belief and {}, products of inertia unchanged)",
                yes(r.within_budget),
                match (r.set, r.within_budget) {
                    (PlantSet::Corners, true) => "every plant of the box",
                    (PlantSet::Sampled { .. }, true) => "every sampled plant",
                    (_, false) => "some plant",
                },
                r.plants_within_budget(),
                r.corners.len(),
                match r.set {
                    PlantSet::Corners if r.corners.len() < 65 => format!(
                        "{}; {} corners with a non-physical inertia left out",
                        r.set.label(),
                        65 - r.corners.len()
                    ),
                    _ => r.set.label(),
                }
            ),
        );
        if let (Some(p), true) = (r.set.miss_bound_95(), r.within_budget) {
            line(
                &mut s,
                "what the yes says",
                format!(
                    "at most {:.1} % of the plants [dispersions] allows miss the budget, at 95 % confidence (given the per-plant pre-check; `--corners` for the worst case)",
                    100.0 * p
                ),
            );
        }
        let w = r.worst();
        line(
            &mut s,
            "worst plant",
            format!("{}: {}", w.corner.label(), plant_line(&w.verdict)),
        );
    } else {
        line(
            &mut s,
            "ROBUST VERDICT",
            format!(
                "{} (no [dispersions] declared: the belief's verdict)",
                yes(r.within_budget)
            ),
        );
    }
    line(
        &mut s,
        "belief-only verdict",
        format!("{}: {}", yes(b.within_budget()), plant_line(b)),
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "the belief's pre-check in detail:");
    s.push_str(&verdict_text(scenario, b));
    s
}

/// `x` rounded to `digits` decimals, without a negative zero (`-1e-16` prints `0.000`).
fn tidy(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k + 0.0
}

/// The verdict as a short report for a terminal: the inputs, the verdict, the predicted
/// time and residual axial spin, the margins and the authority, with units.
pub fn verdict_text(scenario: &str, v: &Verdict) -> String {
    let r = &v.report;
    let deg = f64::to_degrees;
    let w = Vector3::from(v.omega_rel_b2_rad_s).map(deg);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{scenario}: pre-check of the initial state (policy {}, budget {:.0} s)",
        v.policy.as_str(),
        v.budget_s
    );
    if !r.computed {
        let _ = writeln!(
            s,
            "  not computed: the initial state gives no usable inputs"
        );
        return s;
    }
    let line = |s: &mut String, k: &str, val: String| {
        let _ = writeln!(s, "  {k:<27} {val}");
    };
    line(
        &mut s,
        "initial rate rel. O, B2",
        format!(
            "({:.2}, {:.2}, {:.2}) deg/s; ⟂ tether {:.2} deg/s",
            tidy(w.x, 2),
            tidy(w.y, 2),
            tidy(w.z, 2),
            deg(f64::from(r.omega_perp_rad_s))
        ),
    );
    line(
        &mut s,
        "tether direction e, B2",
        format!(
            "({:.3}, {:.3}, {:.3}); anchor angle {:.1}°",
            tidy(v.e_b2[0], 3),
            tidy(v.e_b2[1], 3),
            tidy(v.e_b2[2], 3),
            deg(f64::from(r.anchor_angle_rad))
        ),
    );
    line(
        &mut s,
        "tension used",
        format!(
            "{:.2} N (sustained towing tension; initial {:.2} N)",
            r.tension_used_n, v.tension_initial_n
        ),
    );
    let _ = writeln!(s);
    let time = v.time_to_stabilize_s();
    line(
        &mut s,
        "VERDICT",
        match (v.within_budget(), time) {
            (true, Some(t)) => format!(
                "stabilizes within the budget: {t:.0} s ≤ {:.0} s (margin {:.0} s)",
                v.budget_s,
                v.budget_s - t
            ),
            (_, Some(t)) => format!(
                "does NOT stabilize within the budget: {t:.0} s predicted, {:.0} s budget",
                v.budget_s
            ),
            (_, None) => "does NOT stabilize: the pre-check sees no way to hold the spin".into(),
        },
    );
    if let Some(l) = limit_text(r) {
        line(&mut s, "deciding limit", l);
    }
    line(
        &mut s,
        "time to stabilize",
        time.map_or("never".into(), |t| {
            format!("{t:.1} s (from the start of Detumble to Stable declared)")
        }),
    );
    line(
        &mut s,
        "residual axial spin",
        format!(
            "{:.3} deg/s (about the tether: no tether torque removes it)",
            deg(f64::from(r.residual_axial_spin_rad_s))
        ),
    );
    let (e0, cap) = (f64::from(r.energy_j), f64::from(r.capture_energy_j));
    line(
        &mut s,
        "capture in the first swing",
        format!(
            "{}: energy {e0:.1} J {} {cap:.1} J the well and the controller absorb (margin {:+.1} J, {:+.0} %; well alone 2T|a2| = {:.1} J)",
            if r.capturable { "yes" } else { "no" },
            if r.capturable { "<" } else { "≥" },
            cap - e0,
            if e0 > 0.0 { 100.0 * (cap - e0) / e0 } else { f64::INFINITY },
            2.0 * f64::from(r.tension_used_n) * v.anchor_lever_m
        ),
    );
    if !r.capturable {
        line(
            &mut s,
            "spin-down through turns",
            if r.spin_down_s < NEVER_S {
                format!(
                    "{:.1} s at {:.2} N·m mean decelerating torque",
                    r.spin_down_s, r.spin_down_torque_n_m
                )
            } else {
                "never: the tether is not held taut over the turns (below)".into()
            },
        );
        line(
            &mut s,
            "slack per turn",
            format!(
                "{:.2} s (0: the winch follows the anchor over the top)",
                r.slack_per_turn_s
            ),
        );
        line(
            &mut s,
            "taut tracking",
            format!(
                "span error {:.4} m against {:.4} m of stretch margin ({})",
                r.tracking_error_m,
                r.stretch_margin_m,
                if r.tracking_error_m <= r.stretch_margin_m {
                    "holds"
                } else {
                    "exceeded: the tether runs slack"
                }
            ),
        );
    }
    line(
        &mut s,
        "saturated damping phase",
        format!("{:.1} s", r.saturated_s),
    );
    line(
        &mut s,
        "damping torque",
        format!(
            "{:.2} N·m saturated; stage reversal efficiency {:.2}; reel tracking Re H(j2ω_n) {:.2}",
            r.damping_torque_n_m, r.swing_efficiency, r.reel_tracking
        ),
    );
    let a = r.alpha_max_rad_s2.map(|x| deg(f64::from(x)));
    let awl = r.alpha_max_working_limit_rad_s2.map(|x| deg(f64::from(x)));
    line(
        &mut s,
        "authority α_max (x, y, z)",
        format!(
            "({:.3}, {:.3}, {:.3}) deg/s² at the used tension; ({:.2}, {:.2}, {:.2}) deg/s² at the working limit (not sustainable)",
            a[0], a[1], a[2], awl[0], awl[1], awl[2]
        ),
    );
    s
}
