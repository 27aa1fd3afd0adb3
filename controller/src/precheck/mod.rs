//! Capability pre-check (the paper's "estimation formula"): can the tether hold and damp
//! the debris spin, how long will it take, and what axial spin stays.
//!
//! [`precheck()`] is a pure function of the parameters and the state at the start of
//! detumbling (`formula.rs`); [`Precheck`] is the tick's stage around it (stage 7, run on
//! the Check → Detumble tick, the residual axial spin refined afterwards). Its parameters
//! (`params.rs`) hold the plant and copies of the gains of the laws it predicts; the
//! models it predicts them with are the reel law's tension loop (`reel_loop.rs`) and the
//! offset stage's reversal (`offset_stage.rs`). Derivation, assumptions and the numbers
//! it was checked against: `docs/precheck.md`.

mod formula;
mod offset_stage;
mod params;
mod reel_loop;

pub use formula::{
    precheck, precheck_approaching, residual_axial_spin_rad_s, PrecheckLimit, PrecheckReport,
    MIN_STRETCH_STIFFNESS_N, NEVER_S,
};
pub use offset_stage::INSTANT_REVERSAL_RAD;
pub(crate) use params::LawGains;
pub use params::{PrecheckParams, RESIDUAL_SPIN_FILTER_S};
pub(crate) use reel_loop::ReelLoop;

use crate::stages::measures::EstimatedMeasures;
use crate::stages::reel_law::SeparationTracker;
use crate::types::Mode;
use nalgebra::Vector3;

/// The pre-check stage: runs [`precheck()`] on the tick the supervisor asks for it, then
/// refines the residual axial spin while the laws work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Precheck {
    params: PrecheckParams,
    report: PrecheckReport,
    /// [-] the supervisor asked for the pre-check on a tick that had a pose update: it
    /// runs on the next tick
    pending: bool,
    /// the bodies' separation and its rate, from the pose sensor
    separation: SeparationTracker,
}

impl Precheck {
    /// No report yet (`computed` false).
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &PrecheckParams) -> Precheck {
        Precheck {
            params: *params,
            report: PrecheckReport::default(),
            pending: false,
            separation: SeparationTracker::default(),
        }
    }

    /// Back to the state of [`Precheck::new`].
    pub fn reset(&mut self) {
        *self = Precheck::new(&self.params);
    }

    /// Set the time budget the next pre-check judges against (a telecommand).
    pub fn set_budget_s(&mut self, budget_s: f32) {
        self.params.set_budget_s(budget_s);
    }

    /// The last report.
    pub fn report(&self) -> &PrecheckReport {
        &self.report
    }

    /// [-] the last pre-check, made for the detumble now under way (none is pending),
    /// found the tether cannot be held taut through it
    /// ([`PrecheckLimit::tether_cannot_be_held`]): the supervisor keeps it taut instead
    /// ([`Mode::Taut`]).
    pub fn refuses_detumble(&self) -> bool {
        !self.pending && self.report.computed && self.report.limit.tether_cannot_be_held()
    }

    /// Stage 7 of the tick. `due`: the supervisor hands Check over to Detumble now.
    /// `pose_tick`: this tick's estimator has already run a pose update (with the inertia
    /// identification, the tick's heaviest stage); a pre-check due then runs one tick
    /// later, so the two never share a tick's instruction budget (`docs/firmware.md`).
    /// Only the report waits: the laws do not read it, and the supervisor reads its
    /// verdict ([`Precheck::refuses_detumble`]) at the next tick's start.
    ///
    /// The spin that stays is reported all along, not only at Check: the estimate made
    /// there comes from a just-converged filter, so it is refined (low-pass over
    /// [`RESIDUAL_SPIN_FILTER_S`]) as the estimate improves.
    pub fn update(
        &mut self,
        due: bool,
        pose_tick: bool,
        mode: Mode,
        m: &EstimatedMeasures,
        tension_n: Option<f32>,
        pose: Option<(u64, f32)>,
    ) -> PrecheckReport {
        if let Some((t_us, separation_m)) = pose {
            self.separation.update(t_us, separation_m, 0.0);
        }
        let p = &self.params;
        let run = (due && !pose_tick) || self.pending;
        self.pending = due && pose_tick && !self.pending;
        if run {
            self.report = precheck_approaching(
                p,
                m.omega_rel_b2_rad_s,
                m.e_b2.unwrap_or_else(Vector3::x),
                p.sustained_tension_n(tension_n),
                p.budget_s,
                self.separation.approach_m_s(),
            );
        }
        if matches!(mode, Mode::Detumble | Mode::Stable) && self.report.computed {
            if let Some(e) = m.e_b2 {
                let live = residual_axial_spin_rad_s(p, &m.omega_rel_b2_rad_s, &e);
                let r = &mut self.report.residual_axial_spin_rad_s;
                *r += (live - *r) * p.residual_filter_weight;
                if !r.is_finite() {
                    *r = 0.0;
                }
            }
        }
        self.report
    }
}
