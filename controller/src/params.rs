//! The configuration parsed once: the plant, and one validated parameter set per stage.
//!
//! [`Params::new`] runs every field rule of [`Config`], derives the plant quantities once
//! ([`Plant`]: anchor geometry, inertia and its inverse, `T_n`, `m*`, the pendulum's
//! stiffness and critical damping) and hands each stage only its own set, built from the
//! configuration and the plant. It is the one place that sees every stage's parameters:
//! the pre-check, which predicts the laws, gets copies of their derived gains from here
//! (`LawGains`), so no stage reads another's. The parameter types have private fields
//! and no other constructor, so a stage never sees an unvalidated value and none needs a
//! fallback.

use crate::config::Config;
use crate::plant::Plant;
use crate::precheck::{LawGains, PrecheckParams, ReelLoop};
use crate::stages::estimator::EstimatorParams;
use crate::stages::gate::GateParams;
use crate::stages::offset_law::OffsetParams;
use crate::stages::reel_law::ReelParams;
use crate::stages::supervisor::SupervisorParams;
use crate::stages::time::TimeParams;
use crate::stages::tracking::TrackingParams;
use nalgebra::Vector3;
use tst_hal::FieldError;

/// [-] how much shorter than the deployed length the pose sensor must see the span before
/// Safe takes up slack, in σ of its position noise (`pose_position_sigma_m`; 0.2 m in the
/// scenario of record).
pub const SLACK_CONFIRM_SIGMAS: f32 = 4.0;

/// The controller's own parameters (beyond its stages'): when Safe takes up the slack the
/// pose sensor confirms (`Config::safe_take_up_slack`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TakeUpParams {
    /// [-] Safe for a slack or broken tether alone takes up the confirmed slack
    enabled: bool,
    /// [m] tether exit on the tug, from `C1`, in `B1`
    tug_exit_a1_b1_m: Vector3<f32>,
    /// [m] margin the span must be short of the deployed length by,
    /// [`SLACK_CONFIRM_SIGMAS`] σ of the pose position noise
    margin_m: f32,
    /// [m] deployed length the take-up stops at after the burn
    floor_m: f32,
}

impl TakeUpParams {
    /// The take-up's parameters (the controller parses them with the stages', from the
    /// configuration [`Params::new`] validated).
    pub(crate) fn of(config: &Config) -> TakeUpParams {
        TakeUpParams {
            enabled: config.safe_take_up_slack,
            tug_exit_a1_b1_m: Vector3::from(config.tug_exit_a1_b1_m),
            margin_m: SLACK_CONFIRM_SIGMAS * config.pose_position_sigma_m,
            floor_m: config.burn_end_take_up_floor_m,
        }
    }

    /// [-] Safe for a slack or broken tether alone takes up the confirmed slack.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// [m] tether exit on the tug, from `C1`, in `B1`.
    pub fn tug_exit_a1_b1_m(&self) -> Vector3<f32> {
        self.tug_exit_a1_b1_m
    }

    /// [m] how much shorter than the deployed length the span must be seen.
    pub fn margin_m(&self) -> f32 {
        self.margin_m
    }

    /// [m] deployed length the take-up stops at after the burn
    /// (`Config::burn_end_take_up_floor_m`).
    pub fn floor_m(&self) -> f32 {
        self.floor_m
    }
}

/// The parsed configuration: the plant and one parameter set per stage.
///
/// ```
/// use tst_controller::{Config, Params, ReelLaw};
/// let p = Params::new(&Config::scenario_of_record())?;
/// let law = ReelLaw::new(p.reel());
/// assert!(law.proportional_gain(50.0) > 0.0);
/// # Ok::<(), tst_hal::FieldError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    time: TimeParams,
    gate: GateParams,
    estimator: EstimatorParams,
    supervisor: SupervisorParams,
    offset: OffsetParams,
    reel: ReelParams,
    precheck: PrecheckParams,
    tracking: TrackingParams,
}

impl Params {
    /// Validate `config` and parse it; the error names the first offending field.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(config: &Config) -> Result<Params, FieldError> {
        config.check_fields()?;
        let plant = Plant::of(config)?;
        let reel = ReelParams::of(config, &plant);
        let offset = OffsetParams::of(config, &plant);
        let laws = LawGains {
            offset_damping_gain_n_m_s: offset.damping_gain_n_m_s(),
            reel: reel_loop(&reel, config.tether_nominal_length_m),
            slack_guard_n: reel.slack_guard_n(),
        };
        Ok(Params {
            time: TimeParams::of(config),
            gate: GateParams::of(config, *plant.anchor()),
            estimator: EstimatorParams::of(config, &plant),
            precheck: PrecheckParams::of(config, &plant, &laws),
            supervisor: SupervisorParams::of(config),
            offset,
            reel,
            tracking: TrackingParams::of(config),
        })
    }

    /// The time base's parameters.
    pub fn time(&self) -> &TimeParams {
        &self.time
    }

    /// The sensor gate's parameters.
    pub fn gate(&self) -> &GateParams {
        &self.gate
    }

    /// The estimator's parameters.
    pub fn estimator(&self) -> &EstimatorParams {
        &self.estimator
    }

    /// The actuator tracking monitor's parameters.
    pub fn tracking(&self) -> &TrackingParams {
        &self.tracking
    }

    /// The supervisor's parameters.
    pub fn supervisor(&self) -> &SupervisorParams {
        &self.supervisor
    }

    /// The pre-check's parameters.
    pub fn precheck(&self) -> &PrecheckParams {
        &self.precheck
    }

    /// The offset law's parameters.
    pub fn offset(&self) -> &OffsetParams {
        &self.offset
    }

    /// The reel law's parameters.
    pub fn reel(&self) -> &ReelParams {
        &self.reel
    }
}

/// The reel law's tension loop at the planned length `length_m`, as the pre-check models
/// it: copies of the law's gains there, rooms zero.
fn reel_loop(reel: &ReelParams, length_m: f32) -> ReelLoop {
    // the length the law's gains are scheduled on: inside the winch's range
    let length_m = reel.length_in_range_m(length_m);
    ReelLoop {
        stiffness_n_m: reel.stiffness_n_m(length_m),
        reduced_mass_kg: reel.reduced_mass_kg(),
        kp_m_s_n: reel.proportional_gain(length_m),
        observer_s: reel.observer_time_constant_s(),
        outer_stiffness_n_m: reel.outer_stiffness_n_m(),
        outer_damping_n_s_m: reel.outer_damping_n_s_m(),
        winch_lag_s: reel.winch_lag_s(),
        base_s: reel.base_tension_time_constant_s(),
        slew_n_s: reel.tension_ref_rate_n_s(),
        gain_n_s_m: reel.energy_gain_n_s_m(),
        floor_n: reel.tension_ref_floor_n(),
        ceiling_n: reel.tension_ref_ceiling_n(),
        room_dn_n: 0.0,
        room_up_n: 0.0,
    }
}

impl Config {
    /// Check every field; the error names the first offending one.
    ///
    /// The same answer as [`Params::new`] (which it runs): `Ok` exactly when a controller
    /// can be built from this configuration.
    ///
    /// ```
    /// let mut c = tst_controller::Config::scenario_of_record();
    /// c.tick_s = -1.0;
    /// assert_eq!(c.validate().unwrap_err().field, "tick_s");
    /// ```
    pub fn validate(&self) -> Result<(), FieldError> {
        Params::new(self).map(|_| ())
    }
}
