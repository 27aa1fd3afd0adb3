//! The pre-check's parameters: the plant, the limits it judges against, and copies of the
//! gains of the laws whose work it predicts.

use crate::config::Config;
use crate::plant::{Anchor, Plant};
use crate::precheck::offset_stage::OffsetStage;
use crate::precheck::reel_loop::ReelLoop;
use nalgebra::Matrix3;

/// [s] time constant of the low-pass that refines the residual axial spin in Detumble
/// and Stable (the estimate at Check comes from a just-converged filter).
pub const RESIDUAL_SPIN_FILTER_S: f32 = 20.0;

/// The pre-check's parameters: the plant, and the limits and gains of the stages whose
/// behaviour it predicts (offset law, reel law, supervisor): their limits from the
/// configuration, their derived gains as copies (`LawGains`, made by `Params::new`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecheckParams {
    /// [kg·m²] nominal debris inertia
    pub(super) j_b2: Matrix3<f32>,
    /// [kg·m²] axial moment of the end state, the tether along the anchor: `â2ᵀ J â2`
    pub(super) axial_moment_end_kg_m2: f32,
    /// [m] anchor geometry
    pub(super) anchor: Anchor,
    /// [N] steady towing tension `T_n`
    pub(super) nominal_tension_n: f32,
    /// [N] tether working-load limit
    pub(super) working_limit_n: f32,
    /// [N] minimum tension the mission accepts
    pub(super) tension_min_n: f32,
    /// [N] 1σ load-cell noise
    pub(super) tension_sigma_n: f32,
    /// [-] the offset channel is in use
    pub(super) offset_enabled: bool,
    /// [m] offset travel `δ_max`
    pub(super) travel_m: f32,
    /// [N·m] desired-torque saturation of the offset law
    pub(super) torque_limit_n_m: f32,
    /// [N·m·s] damping gain of the offset law
    pub(super) damping_gain_n_m_s: f32,
    /// [-] the offset stage's motion limits
    pub(super) stage: OffsetStage,
    /// [-] the reel law's tension loop, rooms still zero (set around the tension used)
    pub(super) reel: ReelLoop,
    /// [N] slack threshold of the reel law
    pub(super) slack_guard_n: f32,
    /// [m/s] winch rate limit
    pub(super) winch_max_rate_m_s: f32,
    /// [m/s²] winch acceleration limit
    pub(super) winch_max_accel_m_s2: f32,
    /// [s] slack longer than this is a fault (the supervisor's)
    pub(super) slack_timeout_s: f32,
    /// [m] deployed length the mission plans with
    pub(super) planned_length_m: f32,
    /// [N] tether axial stiffness EA
    pub(super) ea_n: f32,
    /// [rad/s] Detumble → Stable threshold on the perpendicular rate
    pub(super) stable_omega_perp_rad_s: f32,
    /// [rad] Detumble → Stable threshold on the anchor angle
    pub(super) stable_anchor_angle_rad: f32,
    /// [s] Detumble → Stable hold time
    pub(super) stable_hold_s: f32,
    /// [s] time budget the detumble is judged against
    pub(super) budget_s: f32,
    /// [-] declared uncertainty of the time model (a yes needs `t (1 + margin) ≤ budget`)
    pub(super) time_margin: f32,
    /// [-] per-tick weight of the residual-spin refinement, `min(tick / 20 s, 1)`
    pub(super) residual_filter_weight: f32,
}

impl PrecheckParams {
    /// The pre-check's parameters from the configuration, the plant and the laws' gains.
    pub(crate) fn of(config: &Config, plant: &Plant, laws: &LawGains) -> PrecheckParams {
        let inertia = plant.inertia();
        let a2_hat = plant.anchor().a2_hat_b2();
        PrecheckParams {
            j_b2: *inertia.j_b2(),
            axial_moment_end_kg_m2: a2_hat.dot(&(inertia.j_b2() * a2_hat)),
            anchor: *plant.anchor(),
            nominal_tension_n: plant.nominal_tension_n(),
            working_limit_n: config.tension_working_limit_n,
            tension_min_n: config.tension_min_n,
            tension_sigma_n: config.tension_sigma_n,
            offset_enabled: config.offset_enabled,
            travel_m: config.offset_travel_m,
            torque_limit_n_m: config.offset_torque_limit_n_m,
            damping_gain_n_m_s: laws.offset_damping_gain_n_m_s,
            stage: OffsetStage {
                rate_m_s: config.offset_max_rate_m_s,
                accel_m_s2: config.offset_max_accel_m_s2,
                lag_s: config.offset_time_constant_s,
            },
            reel: laws.reel,
            slack_guard_n: laws.slack_guard_n,
            winch_max_rate_m_s: config.winch_max_rate_m_s,
            winch_max_accel_m_s2: config.winch_max_accel_m_s2,
            slack_timeout_s: config.slack_timeout_s,
            planned_length_m: config.tether_nominal_length_m,
            ea_n: config.tether_ea_n,
            stable_omega_perp_rad_s: config.stable_enter_omega_perp_rad_s,
            stable_anchor_angle_rad: config.stable_enter_anchor_angle_rad,
            stable_hold_s: config.stable_hold_s,
            budget_s: config.precheck_budget_s,
            time_margin: config.precheck_time_margin,
            residual_filter_weight: (config.tick_s / RESIDUAL_SPIN_FILTER_S).min(1.0),
        }
    }

    /// The controller these parameters describe (its gains, limits and thresholds: the
    /// belief it was configured with) flying the plant of `plant` (parameters built from a
    /// configuration that describes another debris, thrust, stage travel or tether): what
    /// the robust verdict evaluates at each plant the declared uncertainty allows
    /// (`docs/precheck.md` §4e).
    ///
    /// From `plant`: the inertia, the mean tension the thrust makes, the tether's
    /// stiffness and the reduced mass the reel's loop acts on, the stage's travel (the
    /// controller commands up to its own, the stage moves up to its own: the smaller).
    /// From `self`: every gain, the reference's floor and ceiling, the offset torque limit
    /// and every threshold.
    pub fn for_plant(&self, plant: &PrecheckParams) -> PrecheckParams {
        PrecheckParams {
            j_b2: plant.j_b2,
            axial_moment_end_kg_m2: plant.axial_moment_end_kg_m2,
            nominal_tension_n: plant.nominal_tension_n,
            travel_m: self.travel_m.min(plant.travel_m),
            ea_n: plant.ea_n,
            reel: ReelLoop {
                stiffness_n_m: plant.reel.stiffness_n_m,
                reduced_mass_kg: plant.reel.reduced_mass_kg,
                ..self.reel
            },
            ..*self
        }
    }

    /// [s] time budget the detumble is judged against.
    pub fn budget_s(&self) -> f32 {
        self.budget_s
    }

    /// Set the budget (a telecommand, validated by the supervisor).
    pub(crate) fn set_budget_s(&mut self, budget_s: f32) {
        self.budget_s = budget_s;
    }

    /// [N] the tension the prediction is made at: the towing tension `T_n`, or the
    /// measured one when the tow is too weak to hold the tether taut (`T_n ≤ T_min`).
    pub fn sustained_tension_n(&self, measured_n: Option<f32>) -> f32 {
        if self.nominal_tension_n > self.tension_min_n {
            self.nominal_tension_n
        } else {
            measured_n.unwrap_or(0.0)
        }
    }
}

/// The derived gains of the laws the pre-check predicts, copied from their parameters when
/// the configuration is parsed (`Params::new`, the one place that sees every stage's
/// parameters): the pre-check models the laws without reading their parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LawGains {
    /// [N·m·s] the offset law's damping gain `K_d`
    pub(crate) offset_damping_gain_n_m_s: f32,
    /// [-] the reel law's tension loop at the planned length, rooms zero
    pub(crate) reel: ReelLoop,
    /// [N] the reel law's slack threshold (scaled down for a weak tow)
    pub(crate) slack_guard_n: f32,
}
