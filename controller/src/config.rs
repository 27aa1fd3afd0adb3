//! Controller configuration: plant parameters, actuator limits, sensor noise, gains.
//!
//! [`Config`] is the file and wire format (serde): every field is SI and carries its unit
//! in its name. It is parsed once, by [`Params::new`](crate::Params::new) (which
//! [`Controller::new`](crate::Controller::new) calls), into one validated parameter set
//! per stage; a bad configuration is refused with a [`FieldError`] that names the field.
//!
//! The bottom layer of the crate with `math` and `types`: this module imports nothing of
//! it. The rules on the fields alone are here; the plant quantities derived from them
//! (`T_n`, `m*`: [`Config::nominal_tension_n`]) are in `plant.rs`, and
//! [`Config::validate`], which parses, in `params.rs`.

use tst_hal::field::{self, finite3, inertia, orthonormal_pair};
use tst_hal::FieldError;

/// [-] largest `ω_c · tick` the reel's tension loop may be designed for (a sampled loop
/// much faster than its tick has no phase margin left)
const MAX_CROSSOVER_TICKS: f32 = 1.0;

const DEG: f32 = core::f32::consts::PI / 180.0;
/// [s] longest tick period accepted (beyond it no timeout or filter of the design holds)
const MAX_TICK_S: f32 = 10.0;
/// [m²] smallest squared anchor lever `|a2|²` accepted (an anchor at `C2` has no pendulum)
const MIN_ANCHOR_LEVER_SQ_M2: f32 = 1.0e-6;
/// [-] most RK4 sub-steps per tick the estimator may be configured with
const MAX_EST_SUBSTEPS: u32 = 20;
/// [-] most Safe entries the latch may be configured to count (the supervisor keeps this
/// many entry times)
pub const MAX_SAFE_LATCH_ENTRIES: u32 = 8;

/// All parameters of the controller.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Config {
    /// [s] controller tick period
    pub tick_s: f32,
    /// [kg·m²] nominal debris inertia about its centre of mass, in `B2` (row-major)
    pub debris_inertia_b2_kg_m2: [[f32; 3]; 3],
    /// [kg] debris mass
    pub debris_mass_kg: f32,
    /// [kg] tug mass
    pub tug_mass_kg: f32,
    /// [N] tug thrust during the stabilisation phase (sets the towing tension)
    pub thrust_n: f32,
    /// [m] debris-side anchor at zero offset, from `C2`, in `B2`
    pub anchor_a2_b2_m: [f32; 3],
    /// [-] first offset stage axis (`M2` column 1), unit vector in `B2`
    pub offset_axis_u_b2: [f32; 3],
    /// [-] second offset stage axis (`M2` column 2), unit vector in `B2`
    pub offset_axis_v_b2: [f32; 3],
    /// [m] tether exit on the tug, from `C1`, in `B1`
    pub tug_exit_a1_b1_m: [f32; 3],
    /// [N] tether axial stiffness EA
    pub tether_ea_n: f32,
    /// [m/s] winch maximum reel rate magnitude
    pub winch_max_rate_m_s: f32,
    /// [m/s²] winch maximum reel acceleration magnitude
    pub winch_max_accel_m_s2: f32,
    /// [m] winch minimum deployed length (hard stop)
    pub winch_min_length_m: f32,
    /// [m] winch maximum deployed length (hard stop)
    pub winch_max_length_m: f32,
    /// [s] winch rate-loop time constant (used for gain checks and docs)
    pub winch_time_constant_s: f32,
    /// [m] distance from a hard stop inside which the winch is only driven away from it
    pub winch_stop_margin_m: f32,
    /// [m] offset travel per axis, `|u|, |v| <= travel`
    pub offset_travel_m: f32,
    /// [m/s] offset rate limit per axis
    pub offset_max_rate_m_s: f32,
    /// [m/s²] acceleration limit the controller puts on its own offset command (the winch,
    /// lagging 0.2 s, must follow the span rate the stage causes)
    pub offset_max_accel_m_s2: f32,
    /// [s] offset servo time constant
    pub offset_time_constant_s: f32,
    /// [N] tether working-load limit
    pub tension_working_limit_n: f32,
    /// [N] minimum tension the mission accepts (below it the tether counts as slack)
    pub tension_min_n: f32,
    /// [rad] 1σ per-axis attitude noise of the relative-pose sensor
    pub pose_attitude_sigma_rad: f32,
    /// [s] nominal relative-pose sample period
    pub pose_period_s: f32,
    /// [m] 1σ per-axis position noise of the relative-pose sensor
    pub pose_position_sigma_m: f32,
    /// [N] 1σ load-cell noise
    pub tension_sigma_n: f32,
    /// [rad] 1σ per-axis noise of the tether direction sensor
    pub direction_sigma_rad: f32,
    /// [rad] 1σ per-axis noise of the tug attitude
    pub tug_attitude_sigma_rad: f32,
    /// [-] false = reel-only policy: offset command held at zero, everything else identical
    pub offset_enabled: bool,
    /// [s] tug attitude older than this is a fault
    pub tug_timeout_s: f32,
    /// [s] no valid relative-pose sample for this long is a fault (dropouts shorter are ridden through)
    pub pose_timeout_s: f32,
    /// [s] tension sample older than this is a fault
    pub tension_timeout_s: f32,
    /// [s] tether direction (sensor or pose-derived) older than this is a fault
    pub direction_timeout_s: f32,
    /// [s] winch reading older than this is a fault
    pub winch_timeout_s: f32,
    /// [s] offset reading older than this is a fault
    pub offset_timeout_s: f32,
    /// [s] clock read errors for longer than this are a fault
    pub clock_timeout_s: f32,
    /// [s] grace after boot before a device that never answered counts as a fault
    pub startup_grace_s: f32,
    /// [N·m/√Hz] estimator process noise: unmodelled torque spectral density
    pub est_torque_noise_n_m: f32,
    /// [-] estimator process noise: relative 1σ inertia uncertainty of the nominal plant
    /// (scales gyroscopic and tether torque); 0.1 is the 1σ of a debris known to ±20 %
    pub est_inertia_uncertainty: f32,
    /// [rad/√s] estimator process noise on attitude (numerical robustness)
    pub est_attitude_noise_rad: f32,
    /// [-] identify the debris's moments of inertia online (`inertia_id.rs`); false: the
    /// nominal inertia throughout
    pub est_identify_inertia: bool,
    /// [-] chi-square gate on the 3-DOF attitude residual
    pub est_gate_chi2: f32,
    /// [-] consecutive rejected pose samples after which the estimator re-initialises
    pub est_reinit_after_rejections: u32,
    /// [-] RK4 sub-steps per tick
    pub est_substeps: u32,
    /// [rad/s] largest plausible debris rate (initialisation sanity check, state clamp)
    pub est_max_rate_rad_s: f32,
    /// [rad/s] 1σ rate uncertainty below which the estimator counts as converged: the
    /// span-rate error it leaves in the reel feed-forward, `σ_ω |a2|`, costs
    /// `σ_ω |a2| k / ω_c` of tension (≈ 0.75 N at 0.005 rad/s on the scenario of record)
    pub est_converged_rate_sigma_rad_s: f32,
    /// [rad] 1σ attitude uncertainty below which the estimator counts as converged
    pub est_converged_attitude_sigma_rad: f32,
    /// [-] damping ratio of the offset law on the small-angle pendulum about the towing
    /// line: the damping gain is `K_d = ζ_d · 2√(T_n |a2| J⊥)` (`docs/controller.md` §2)
    pub offset_damping_ratio: f32,
    /// [N·m] offset law alignment gain on `â2 × e` (0 = rely on the pendulum)
    pub offset_align_gain_n_m: f32,
    /// [N·m] saturation of the desired damping torque
    pub offset_torque_limit_n_m: f32,
    /// [-] least-squares regularisation, fraction of `T` (keeps δ bounded near rank loss)
    pub offset_regularisation: f32,
    /// [-] damping ratio of the reel's outer loop on the relative motion of the two bodies
    pub reel_damping_ratio: f32,
    /// [rad/s] crossover of the reel's inner tension loop (`k_P = ω_c / k`, `k = EA/l`)
    pub reel_crossover_rad_s: f32,
    /// [s] time constant of the span-rate observer (winch rate and tension derivative,
    /// filtered alike)
    pub reel_observer_time_constant_s: f32,
    /// [rad/s] natural frequency of the reel's outer loop on the relative motion
    pub reel_outer_loop_rad_s: f32,
    /// [-] damping ratio of the tension modulation `ΔT = k_E ρ̇_anchor` on the pendulum:
    /// `k_E = ζ_E · 2√(T_n |a2| J⊥) / |a2|²`
    pub reel_energy_damping_ratio: f32,
    /// [N] lower bound of the tension reference
    pub reel_tension_ref_min_n: f32,
    /// [N] upper bound of the tension reference
    pub reel_tension_ref_max_n: f32,
    /// [N/s] slew limit of the tension reference (a step would ring the axial mode)
    pub reel_tension_ref_rate_n_s: f32,
    /// [s] time constant of the base-tension tracker (mean tension is set by thrust)
    pub reel_base_tension_time_constant_s: f32,
    /// [-] fraction of the working limit above which the reel pays out to shed load
    pub reel_overload_fraction: f32,
    /// [m/(s·N)] extra pay-out rate per newton above the overload threshold
    pub reel_overload_gain_m_s_n: f32,
    /// [N] tension below which slack prevention reels in
    pub reel_slack_tension_n: f32,
    /// [m/s] minimum reel-in rate while slack
    pub reel_slack_rate_m_s: f32,
    /// [-] Safe for a slack or broken tether alone takes in the slack the pose sensor
    /// confirms, instead of parking the drum (`docs/faults.md`): a thrust outage then
    /// leaves little slack to snatch taut when the thrust returns. On in the scenario of
    /// record.
    pub safe_take_up_slack: bool,
    /// [m] after the burn (`Telecommand::EndOfBurn`), the deployed length Safe's take-up
    /// stops at: the slack inside it is left. Nothing will pull the bodies apart again and
    /// a tether can only pull them together, so a line shorter than their coast's closest
    /// approach would snatch taut and start a new closing (docs/controller.md "After the
    /// burn"). 30 m in the scenario of record: the 10 m no-contact distance, the lever arms
    /// and a margin. During the burn the take-up goes to the drum's stop (the thrust pulls
    /// the bodies apart again after an outage).
    pub burn_end_take_up_floor_m: f32,
    /// [s] longest time spent in Check waiting for the estimator to converge
    pub check_max_s: f32,
    /// [rad/s] Detumble → Stable: perpendicular rate below this
    pub stable_enter_omega_perp_rad_s: f32,
    /// [rad] Detumble → Stable: anchor angle below this
    pub stable_enter_anchor_angle_rad: f32,
    /// [s] Detumble → Stable: both conditions held this long
    pub stable_hold_s: f32,
    /// [rad/s] Stable → Detumble: perpendicular rate above this
    pub stable_exit_omega_perp_rad_s: f32,
    /// [rad] Stable → Detumble: anchor angle above this
    pub stable_exit_anchor_angle_rad: f32,
    /// [s] Stable → Detumble: exit condition held this long
    pub stable_exit_hold_s: f32,
    /// [s] tension below `tension_min_n` this long is a slack fault
    pub slack_timeout_s: f32,
    /// [-] identical consecutive load-cell samples that mean a frozen reading (0: off)
    pub tension_stuck_samples: u32,
    /// [m] deployed tether length the mission plans with (the pre-check's stretch margin)
    pub tether_nominal_length_m: f32,
    /// [N] tension below this counts toward a tether break
    pub break_tension_n: f32,
    /// [s] tension below `break_tension_n` this long is a tether-break fault
    pub break_timeout_s: f32,
    /// [s] tension above the working limit this long is an overload fault
    pub overload_timeout_s: f32,
    /// [s] faults clear for this long before Safe → Standby
    pub safe_clear_s: f32,
    /// [s] time budget the pre-check judges the detumble against
    pub precheck_budget_s: f32,
    /// [-] declared uncertainty of the pre-check's time model: a "yes" needs the predicted
    /// time times `1 + margin` within the budget (`docs/precheck.md` §4e: the loop's time
    /// scatters with the direction of the initial rate by more than the model's)
    pub precheck_time_margin: f32,
    /// [s] a clock advancing less than half a tick per tick for longer than this is a fault
    pub clock_frozen_timeout_s: f32,
    /// [s] pose samples arriving with none accepted by the estimator for longer than this
    /// is a fault (the estimator propagates meanwhile, as in a dropout)
    pub pose_rejected_timeout_s: f32,
    /// [m/s] winch rate readback departing from the drive model by more than this counts
    /// toward a tracking fault
    pub winch_tracking_error_m_s: f32,
    /// [m] offset readback departing from the stage model by more than this (either axis)
    /// counts toward a tracking fault
    pub offset_tracking_error_m: f32,
    /// [s] a winch or offset tracking error held this long is a fault
    pub actuator_tracking_timeout_s: f32,
    /// [-] Safe entered this many times within `safe_latch_window_s` for an equipment or
    /// data fault latches Safe (0: never); entries for the tether's own state alone (slack,
    /// overload, break) do not count
    pub safe_latch_entries: u32,
    /// [s] window of the Safe latch
    pub safe_latch_window_s: f32,
}

/// A configuration field that failed validation: the workspace's one field-error type.
pub type ConfigError = FieldError;

impl Config {
    /// The scenario of record (`SPEC.md` §5).
    ///
    /// ```
    /// let c = tst_controller::Config::scenario_of_record();
    /// assert!(c.validate().is_ok());
    /// assert_eq!(c.tick_s, 0.1);
    /// ```
    pub fn scenario_of_record() -> Config {
        Config {
            tick_s: 0.1,
            debris_inertia_b2_kg_m2: [[900.0, 0.0, 0.0], [0.0, 1300.0, 0.0], [0.0, 0.0, 1100.0]],
            debris_mass_kg: 1200.0,
            tug_mass_kg: 600.0,
            thrust_n: 20.0,
            anchor_a2_b2_m: [1.2, 0.0, 0.0],
            offset_axis_u_b2: [0.0, 1.0, 0.0],
            offset_axis_v_b2: [0.0, 0.0, 1.0],
            tug_exit_a1_b1_m: [-1.0, 0.0, 0.0],
            tether_ea_n: 5.0e4,
            winch_max_rate_m_s: 0.5,
            winch_max_accel_m_s2: 0.5,
            winch_min_length_m: 20.0,
            winch_max_length_m: 100.0,
            winch_time_constant_s: 0.2,
            winch_stop_margin_m: 1.0,
            offset_travel_m: 0.5,
            offset_max_rate_m_s: 0.1,
            offset_max_accel_m_s2: 0.05,
            offset_time_constant_s: 0.5,
            tension_working_limit_n: 500.0,
            tension_min_n: 2.0,
            pose_attitude_sigma_rad: 1.0 * DEG,
            pose_period_s: 0.2,
            pose_position_sigma_m: 0.05,
            tension_sigma_n: 0.5,
            direction_sigma_rad: 0.3 * DEG,
            tug_attitude_sigma_rad: 0.01 * DEG,
            offset_enabled: true,
            tug_timeout_s: 1.0,
            pose_timeout_s: 90.0,
            tension_timeout_s: 0.5,
            direction_timeout_s: 1.0,
            winch_timeout_s: 0.5,
            offset_timeout_s: 0.5,
            clock_timeout_s: 0.5,
            startup_grace_s: 30.0,
            est_torque_noise_n_m: 0.2,
            est_inertia_uncertainty: 0.1,
            est_attitude_noise_rad: 1.0e-4,
            est_identify_inertia: true,
            est_gate_chi2: 16.27,
            est_reinit_after_rejections: 6,
            est_substeps: 1,
            est_max_rate_rad_s: 1.0,
            est_converged_rate_sigma_rad_s: 0.005,
            est_converged_attitude_sigma_rad: 1.0 * DEG,
            offset_damping_ratio: 1.0,
            offset_align_gain_n_m: 0.0,
            offset_torque_limit_n_m: 20.0,
            offset_regularisation: 0.1,
            reel_damping_ratio: 0.7,
            reel_crossover_rad_s: 8.0,
            reel_observer_time_constant_s: 0.15,
            reel_outer_loop_rad_s: 0.08,
            reel_energy_damping_ratio: 0.5,
            reel_tension_ref_min_n: 8.0,
            reel_tension_ref_max_n: 40.0,
            reel_tension_ref_rate_n_s: 50.0,
            reel_base_tension_time_constant_s: 60.0,
            reel_overload_fraction: 0.6,
            reel_overload_gain_m_s_n: 5.0e-3,
            reel_slack_tension_n: 4.5,
            reel_slack_rate_m_s: 0.1,
            safe_take_up_slack: true,
            burn_end_take_up_floor_m: 30.0,
            check_max_s: 15.0,
            stable_enter_omega_perp_rad_s: 0.15 * DEG,
            stable_enter_anchor_angle_rad: 4.0 * DEG,
            stable_hold_s: 5.0,
            stable_exit_omega_perp_rad_s: 0.3 * DEG,
            stable_exit_anchor_angle_rad: 8.0 * DEG,
            stable_exit_hold_s: 2.0,
            slack_timeout_s: 5.0,
            tension_stuck_samples: 20,
            tether_nominal_length_m: 50.0,
            break_tension_n: 0.5,
            break_timeout_s: 30.0,
            overload_timeout_s: 0.3,
            safe_clear_s: 5.0,
            precheck_budget_s: 120.0,
            precheck_time_margin: 0.15,
            clock_frozen_timeout_s: 1.0,
            pose_rejected_timeout_s: 3.0,
            winch_tracking_error_m_s: 0.01,
            offset_tracking_error_m: 0.01,
            actuator_tracking_timeout_s: 0.5,
            safe_latch_entries: 3,
            safe_latch_window_s: 600.0,
        }
    }

    /// Every rule on the fields alone, in field order (the parse adds the checks that need
    /// the parsed form).
    pub(crate) fn check_fields(&self) -> Result<(), FieldError> {
        let mut r = Rules { first: Ok(()) };
        self.check_plant(&mut r);
        self.check_actuators(&mut r);
        self.check_sensors_and_timeouts(&mut r);
        self.check_estimator(&mut r);
        self.check_laws(&mut r);
        self.check_tension_reference(&mut r);
        self.check_supervisor(&mut r);
        self.check_integrity(&mut r);
        r.first
    }

    fn check_plant(&self, r: &mut Rules) {
        r.positive("tick_s", self.tick_s);
        r.require("tick_s", self.tick_s <= MAX_TICK_S, "must be at most 10 s");
        r.keep(inertia(
            "debris_inertia_b2_kg_m2",
            self.debris_inertia_b2_kg_m2,
        ));
        r.positive("debris_mass_kg", self.debris_mass_kg);
        r.positive("tug_mass_kg", self.tug_mass_kg);
        r.non_negative("thrust_n", self.thrust_n);
        r.keep(finite3("anchor_a2_b2_m", self.anchor_a2_b2_m));
        let [x, y, z] = self.anchor_a2_b2_m;
        r.require(
            "anchor_a2_b2_m",
            x * x + y * y + z * z >= MIN_ANCHOR_LEVER_SQ_M2,
            "must not be at the centre of mass",
        );
        r.keep(orthonormal_pair(
            "offset_axis_u_b2",
            self.offset_axis_u_b2,
            "offset_axis_v_b2",
            self.offset_axis_v_b2,
        ));
        r.keep(finite3("tug_exit_a1_b1_m", self.tug_exit_a1_b1_m));
        r.positive("tether_ea_n", self.tether_ea_n);
    }

    fn check_actuators(&self, r: &mut Rules) {
        r.positive("winch_max_rate_m_s", self.winch_max_rate_m_s);
        r.positive("winch_max_accel_m_s2", self.winch_max_accel_m_s2);
        r.positive("winch_min_length_m", self.winch_min_length_m);
        r.positive("winch_max_length_m", self.winch_max_length_m);
        r.require(
            "winch_max_length_m",
            self.winch_max_length_m > self.winch_min_length_m,
            "must exceed winch_min_length_m",
        );
        r.positive("winch_time_constant_s", self.winch_time_constant_s);
        r.non_negative("winch_stop_margin_m", self.winch_stop_margin_m);
        r.require(
            "winch_stop_margin_m",
            2.0 * self.winch_stop_margin_m < self.winch_max_length_m - self.winch_min_length_m,
            "must be less than half the length range",
        );
        r.positive("offset_travel_m", self.offset_travel_m);
        r.positive("offset_max_rate_m_s", self.offset_max_rate_m_s);
        r.positive("offset_max_accel_m_s2", self.offset_max_accel_m_s2);
        r.positive("offset_time_constant_s", self.offset_time_constant_s);
        r.positive("tension_working_limit_n", self.tension_working_limit_n);
        r.non_negative("tension_min_n", self.tension_min_n);
        r.require(
            "tension_min_n",
            self.tension_min_n < self.tension_working_limit_n,
            "must be below tension_working_limit_n",
        );
    }

    fn check_sensors_and_timeouts(&self, r: &mut Rules) {
        r.positive("pose_attitude_sigma_rad", self.pose_attitude_sigma_rad);
        r.positive("pose_period_s", self.pose_period_s);
        r.positive("pose_position_sigma_m", self.pose_position_sigma_m);
        r.positive("tension_sigma_n", self.tension_sigma_n);
        r.positive("direction_sigma_rad", self.direction_sigma_rad);
        r.non_negative("tug_attitude_sigma_rad", self.tug_attitude_sigma_rad);
        r.positive("tug_timeout_s", self.tug_timeout_s);
        r.positive("pose_timeout_s", self.pose_timeout_s);
        r.positive("tension_timeout_s", self.tension_timeout_s);
        r.positive("direction_timeout_s", self.direction_timeout_s);
        r.positive("winch_timeout_s", self.winch_timeout_s);
        r.positive("offset_timeout_s", self.offset_timeout_s);
        r.positive("clock_timeout_s", self.clock_timeout_s);
        r.non_negative("startup_grace_s", self.startup_grace_s);
    }

    fn check_estimator(&self, r: &mut Rules) {
        r.positive("est_torque_noise_n_m", self.est_torque_noise_n_m);
        r.non_negative("est_inertia_uncertainty", self.est_inertia_uncertainty);
        r.non_negative("est_attitude_noise_rad", self.est_attitude_noise_rad);
        r.positive("est_gate_chi2", self.est_gate_chi2);
        r.require(
            "est_reinit_after_rejections",
            self.est_reinit_after_rejections >= 1,
            "must be at least 1",
        );
        r.require(
            "est_substeps",
            (1..=MAX_EST_SUBSTEPS).contains(&self.est_substeps),
            "must be in 1..=20",
        );
        r.positive("est_max_rate_rad_s", self.est_max_rate_rad_s);
        r.positive(
            "est_converged_rate_sigma_rad_s",
            self.est_converged_rate_sigma_rad_s,
        );
        r.positive(
            "est_converged_attitude_sigma_rad",
            self.est_converged_attitude_sigma_rad,
        );
    }

    fn check_laws(&self, r: &mut Rules) {
        r.non_negative("offset_damping_ratio", self.offset_damping_ratio);
        r.non_negative("offset_align_gain_n_m", self.offset_align_gain_n_m);
        r.positive("offset_torque_limit_n_m", self.offset_torque_limit_n_m);
        r.positive("offset_regularisation", self.offset_regularisation);
        r.positive("reel_damping_ratio", self.reel_damping_ratio);
        r.positive("reel_crossover_rad_s", self.reel_crossover_rad_s);
        r.require(
            "reel_crossover_rad_s",
            self.reel_crossover_rad_s * self.tick_s <= MAX_CROSSOVER_TICKS,
            "must stay well below the tick rate (ω_c · tick ≤ 1)",
        );
        r.positive(
            "reel_observer_time_constant_s",
            self.reel_observer_time_constant_s,
        );
        r.positive("reel_outer_loop_rad_s", self.reel_outer_loop_rad_s);
        r.require(
            "reel_outer_loop_rad_s",
            self.reel_outer_loop_rad_s < self.reel_crossover_rad_s,
            "must be below reel_crossover_rad_s",
        );
        r.non_negative("reel_energy_damping_ratio", self.reel_energy_damping_ratio);
        r.non_negative("reel_slack_rate_m_s", self.reel_slack_rate_m_s);
        r.require(
            "reel_slack_rate_m_s",
            self.reel_slack_rate_m_s <= self.winch_max_rate_m_s,
            "must not exceed winch_max_rate_m_s",
        );
    }

    /// The ordering `tension_min < ref_min < ref_max < overload threshold < working limit`
    /// and `slack < ref_min` the reel law's clamps rely on.
    fn check_tension_reference(&self, r: &mut Rules) {
        r.positive("reel_tension_ref_min_n", self.reel_tension_ref_min_n);
        r.positive("reel_tension_ref_max_n", self.reel_tension_ref_max_n);
        r.require(
            "reel_tension_ref_min_n",
            self.reel_tension_ref_min_n > self.tension_min_n,
            "must exceed tension_min_n",
        );
        r.require(
            "reel_tension_ref_max_n",
            self.reel_tension_ref_max_n > self.reel_tension_ref_min_n,
            "must exceed reel_tension_ref_min_n",
        );
        r.require(
            "reel_tension_ref_max_n",
            self.reel_tension_ref_max_n < self.tension_working_limit_n,
            "must be below tension_working_limit_n",
        );
        r.positive("reel_tension_ref_rate_n_s", self.reel_tension_ref_rate_n_s);
        r.positive(
            "reel_base_tension_time_constant_s",
            self.reel_base_tension_time_constant_s,
        );
        r.positive("reel_overload_fraction", self.reel_overload_fraction);
        r.require(
            "reel_overload_fraction",
            self.reel_overload_fraction < 1.0,
            "must be below 1",
        );
        r.require(
            "reel_overload_fraction",
            self.reel_overload_fraction * self.tension_working_limit_n
                > self.reel_tension_ref_max_n,
            "threshold must exceed reel_tension_ref_max_n",
        );
        r.non_negative("reel_overload_gain_m_s_n", self.reel_overload_gain_m_s_n);
        r.non_negative("reel_slack_tension_n", self.reel_slack_tension_n);
        r.require(
            "reel_slack_tension_n",
            self.reel_slack_tension_n < self.reel_tension_ref_min_n,
            "must be below reel_tension_ref_min_n",
        );
    }

    fn check_supervisor(&self, r: &mut Rules) {
        r.non_negative("check_max_s", self.check_max_s);
        r.non_negative("burn_end_take_up_floor_m", self.burn_end_take_up_floor_m);
        r.positive(
            "stable_enter_omega_perp_rad_s",
            self.stable_enter_omega_perp_rad_s,
        );
        r.positive(
            "stable_enter_anchor_angle_rad",
            self.stable_enter_anchor_angle_rad,
        );
        r.non_negative("stable_hold_s", self.stable_hold_s);
        r.require(
            "stable_exit_omega_perp_rad_s",
            self.stable_exit_omega_perp_rad_s > self.stable_enter_omega_perp_rad_s
                && self.stable_exit_omega_perp_rad_s.is_finite(),
            "must exceed stable_enter_omega_perp_rad_s",
        );
        r.require(
            "stable_exit_anchor_angle_rad",
            self.stable_exit_anchor_angle_rad > self.stable_enter_anchor_angle_rad
                && self.stable_exit_anchor_angle_rad.is_finite(),
            "must exceed stable_enter_anchor_angle_rad",
        );
        r.non_negative("stable_exit_hold_s", self.stable_exit_hold_s);
        r.positive("slack_timeout_s", self.slack_timeout_s);
        r.positive("tether_nominal_length_m", self.tether_nominal_length_m);
        r.non_negative("break_tension_n", self.break_tension_n);
        r.require(
            "break_tension_n",
            self.break_tension_n <= self.tension_min_n,
            "must not exceed tension_min_n",
        );
        r.positive("break_timeout_s", self.break_timeout_s);
        r.positive("overload_timeout_s", self.overload_timeout_s);
        r.non_negative("safe_clear_s", self.safe_clear_s);
        r.positive("precheck_budget_s", self.precheck_budget_s);
        r.non_negative("precheck_time_margin", self.precheck_time_margin);
        r.require(
            "precheck_time_margin",
            self.precheck_time_margin <= 1.0,
            "must be at most 1",
        );
    }
}

impl Config {
    /// The flight-integrity monitors: clock, pose acceptance, actuator tracking, command
    /// writes, the Safe latch.
    fn check_integrity(&self, r: &mut Rules) {
        r.positive("clock_frozen_timeout_s", self.clock_frozen_timeout_s);
        r.positive("pose_rejected_timeout_s", self.pose_rejected_timeout_s);
        r.positive("winch_tracking_error_m_s", self.winch_tracking_error_m_s);
        r.positive("offset_tracking_error_m", self.offset_tracking_error_m);
        r.positive(
            "actuator_tracking_timeout_s",
            self.actuator_tracking_timeout_s,
        );
        r.require(
            "safe_latch_entries",
            self.safe_latch_entries <= MAX_SAFE_LATCH_ENTRIES,
            "must be at most 8",
        );
        r.positive("safe_latch_window_s", self.safe_latch_window_s);
    }
}

/// The first failed rule of a run of checks, in the order they are made. Every rule is
/// evaluated (a later one may see a value an earlier one refused), only the first failure
/// is kept: one plain call per rule keeps the flight target's start-up code small.
struct Rules {
    first: Result<(), FieldError>,
}

impl Rules {
    fn keep<T>(&mut self, result: Result<T, FieldError>) {
        if let (Ok(()), Err(e)) = (&self.first, result) {
            self.first = Err(e);
        }
    }

    #[inline(never)]
    fn positive(&mut self, field: &'static str, x: f32) {
        self.keep(field::positive(field, x));
    }

    #[inline(never)]
    fn non_negative(&mut self, field: &'static str, x: f32) {
        self.keep(field::non_negative(field, x));
    }

    #[inline(never)]
    fn require(&mut self, field: &'static str, ok: bool, reason: &'static str) {
        self.keep(field::require(field, ok, reason));
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::scenario_of_record()
    }
}
