//! Controller configuration: plant parameters, actuator limits, sensor noise, gains.
//!
//! Every field is SI and carries its unit in its name. [`Config::validate`] rejects a bad
//! configuration with a [`ConfigError`] that names the field; [`Controller::new`]
//! (crate::Controller::new) calls it, so a running controller always has a valid one.

use core::fmt;

const DEG: f32 = core::f32::consts::PI / 180.0;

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
    /// [-] estimator process noise: relative inertia uncertainty (scales gyroscopic and tether torque)
    pub est_inertia_uncertainty: f32,
    /// [rad/√s] estimator process noise on attitude (numerical robustness)
    pub est_attitude_noise_rad: f32,
    /// [-] chi-square gate on the 3-DOF attitude residual
    pub est_gate_chi2: f32,
    /// [-] consecutive rejected pose samples after which the estimator re-initialises
    pub est_reinit_after_rejections: u32,
    /// [-] RK4 sub-steps per tick
    pub est_substeps: u32,
    /// [rad/s] largest plausible debris rate (initialisation sanity check, state clamp)
    pub est_max_rate_rad_s: f32,
    /// [rad/s] 1σ rate uncertainty below which the estimator counts as converged
    pub est_converged_rate_sigma_rad_s: f32,
    /// [rad] 1σ attitude uncertainty below which the estimator counts as converged
    pub est_converged_attitude_sigma_rad: f32,
    /// [N·m·s] offset law damping gain on the perpendicular rate
    pub offset_damping_gain_n_m_s: f32,
    /// [N·m] offset law alignment gain on `â2 × e` (0 = rely on the pendulum)
    pub offset_align_gain_n_m: f32,
    /// [N·m] saturation of the desired damping torque
    pub offset_torque_limit_n_m: f32,
    /// [-] least-squares regularisation, fraction of `T` (keeps δ bounded near rank loss)
    pub offset_regularisation: f32,
    /// [-] damping ratio the reel tension loop is designed for
    pub reel_damping_ratio: f32,
    /// [-] integral gain of the tension loop as a fraction of the axial stiffness ω_n²
    pub reel_integral_ratio: f32,
    /// [s] leak time constant of the tension integrator
    pub reel_integral_leak_s: f32,
    /// [s] tension low-pass time constant
    pub reel_tension_filter_s: f32,
    /// [N·s/m] tension modulation gain `k_E` in `ΔT = −k_E ω·(p2 × e)`
    pub reel_energy_gain_n_s_m: f32,
    /// [N] lower bound of the tension reference
    pub reel_tension_ref_min_n: f32,
    /// [N] upper bound of the tension reference
    pub reel_tension_ref_max_n: f32,
    /// [N/s] slew limit of the tension reference (a step would ring the axial mode)
    pub reel_tension_ref_rate_n_s: f32,
    /// [s] time constant of the base-tension tracker (mean tension is set by thrust)
    pub reel_base_tension_time_constant_s: f32,
    /// [1/s] weak length-hold gain
    pub reel_length_hold_gain_per_s: f32,
    /// [-] fraction of the working limit above which the reel pays out to shed load
    pub reel_overload_fraction: f32,
    /// [m/(s·N)] extra pay-out rate per newton above the overload threshold
    pub reel_overload_gain_m_s_n: f32,
    /// [N] tension below which slack prevention reels in
    pub reel_slack_tension_n: f32,
    /// [m/s] minimum reel-in rate while slack
    pub reel_slack_rate_m_s: f32,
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
}

/// A configuration field that failed validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConfigError {
    /// [-] name of the offending field
    pub field: &'static str,
    /// [-] what is wrong with it
    pub reason: &'static str,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid config field `{}`: {}", self.field, self.reason)
    }
}

fn err(field: &'static str, reason: &'static str) -> ConfigError {
    ConfigError { field, reason }
}

// Out of line: called for every field, inlined it is a quarter of the firmware's
// start-up code.
#[inline(never)]
fn positive(field: &'static str, x: f32) -> Result<(), ConfigError> {
    if !x.is_finite() {
        Err(err(field, "must be finite"))
    } else if x <= 0.0 {
        Err(err(field, "must be positive"))
    } else {
        Ok(())
    }
}

#[inline(never)]
fn non_negative(field: &'static str, x: f32) -> Result<(), ConfigError> {
    if !x.is_finite() {
        Err(err(field, "must be finite"))
    } else if x < 0.0 {
        Err(err(field, "must not be negative"))
    } else {
        Ok(())
    }
}

#[inline(never)]
fn finite3(field: &'static str, v: [f32; 3]) -> Result<(), ConfigError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(err(field, "must be finite"))
    }
}

#[inline(never)]
fn unit3(field: &'static str, v: [f32; 3]) -> Result<(), ConfigError> {
    finite3(field, v)?;
    let n = libm::sqrtf(v.iter().map(|x| x * x).sum::<f32>());
    if (n - 1.0).abs() > 1.0e-3 {
        Err(err(field, "must be a unit vector"))
    } else {
        Ok(())
    }
}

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
            est_inertia_uncertainty: 0.02,
            est_attitude_noise_rad: 1.0e-4,
            est_gate_chi2: 16.27,
            est_reinit_after_rejections: 6,
            est_substeps: 2,
            est_max_rate_rad_s: 1.0,
            est_converged_rate_sigma_rad_s: 0.08 * DEG,
            est_converged_attitude_sigma_rad: 1.0 * DEG,
            offset_damping_gain_n_m_s: 200.0,
            offset_align_gain_n_m: 0.0,
            offset_torque_limit_n_m: 20.0,
            offset_regularisation: 0.1,
            reel_damping_ratio: 0.7,
            reel_integral_ratio: 0.5,
            reel_integral_leak_s: 30.0,
            reel_tension_filter_s: 0.0,
            reel_energy_gain_n_s_m: 100.0,
            reel_tension_ref_min_n: 5.0,
            reel_tension_ref_max_n: 40.0,
            reel_tension_ref_rate_n_s: 5.0,
            reel_base_tension_time_constant_s: 60.0,
            reel_length_hold_gain_per_s: 0.005,
            reel_overload_fraction: 0.6,
            reel_overload_gain_m_s_n: 5.0e-3,
            reel_slack_tension_n: 4.5,
            reel_slack_rate_m_s: 0.1,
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
        }
    }

    /// [N] steady towing tension `T_n = F m2 / (m1 + m2)`.
    pub fn nominal_tension_n(&self) -> f32 {
        let m = self.tug_mass_kg + self.debris_mass_kg;
        if m > 0.0 {
            self.thrust_n * self.debris_mass_kg / m
        } else {
            0.0
        }
    }

    /// [kg] reduced mass of the two bodies `m* = m1 m2 / (m1 + m2)`.
    pub fn reduced_mass_kg(&self) -> f32 {
        let m = self.tug_mass_kg + self.debris_mass_kg;
        if m > 0.0 {
            self.tug_mass_kg * self.debris_mass_kg / m
        } else {
            0.0
        }
    }

    /// Check every field; the error names the first offending one.
    ///
    /// ```
    /// let mut c = tst_controller::Config::scenario_of_record();
    /// c.tick_s = -1.0;
    /// assert_eq!(c.validate().unwrap_err().field, "tick_s");
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("tick_s", self.tick_s)?;
        if self.tick_s > 10.0 {
            return Err(err("tick_s", "must be at most 10 s"));
        }
        self.validate_inertia()?;
        positive("debris_mass_kg", self.debris_mass_kg)?;
        positive("tug_mass_kg", self.tug_mass_kg)?;
        non_negative("thrust_n", self.thrust_n)?;
        finite3("anchor_a2_b2_m", self.anchor_a2_b2_m)?;
        if self.anchor_a2_b2_m.iter().map(|x| x * x).sum::<f32>() < 1.0e-6 {
            return Err(err("anchor_a2_b2_m", "must not be at the centre of mass"));
        }
        unit3("offset_axis_u_b2", self.offset_axis_u_b2)?;
        unit3("offset_axis_v_b2", self.offset_axis_v_b2)?;
        let [a, b, c] = self.offset_axis_u_b2;
        let [d, e, f] = self.offset_axis_v_b2;
        if (a * d + b * e + c * f).abs() > 1.0e-3 {
            return Err(err(
                "offset_axis_v_b2",
                "must be orthogonal to offset_axis_u_b2",
            ));
        }
        finite3("tug_exit_a1_b1_m", self.tug_exit_a1_b1_m)?;
        positive("tether_ea_n", self.tether_ea_n)?;
        positive("winch_max_rate_m_s", self.winch_max_rate_m_s)?;
        positive("winch_max_accel_m_s2", self.winch_max_accel_m_s2)?;
        positive("winch_min_length_m", self.winch_min_length_m)?;
        positive("winch_max_length_m", self.winch_max_length_m)?;
        if self.winch_max_length_m <= self.winch_min_length_m {
            return Err(err("winch_max_length_m", "must exceed winch_min_length_m"));
        }
        positive("winch_time_constant_s", self.winch_time_constant_s)?;
        non_negative("winch_stop_margin_m", self.winch_stop_margin_m)?;
        if 2.0 * self.winch_stop_margin_m >= self.winch_max_length_m - self.winch_min_length_m {
            return Err(err(
                "winch_stop_margin_m",
                "must be less than half the length range",
            ));
        }
        positive("offset_travel_m", self.offset_travel_m)?;
        positive("offset_max_rate_m_s", self.offset_max_rate_m_s)?;
        positive("offset_max_accel_m_s2", self.offset_max_accel_m_s2)?;
        positive("offset_time_constant_s", self.offset_time_constant_s)?;
        positive("tension_working_limit_n", self.tension_working_limit_n)?;
        non_negative("tension_min_n", self.tension_min_n)?;
        if self.tension_min_n >= self.tension_working_limit_n {
            return Err(err(
                "tension_min_n",
                "must be below tension_working_limit_n",
            ));
        }
        positive("pose_attitude_sigma_rad", self.pose_attitude_sigma_rad)?;
        positive("pose_period_s", self.pose_period_s)?;
        positive("pose_position_sigma_m", self.pose_position_sigma_m)?;
        positive("tension_sigma_n", self.tension_sigma_n)?;
        positive("direction_sigma_rad", self.direction_sigma_rad)?;
        non_negative("tug_attitude_sigma_rad", self.tug_attitude_sigma_rad)?;
        positive("tug_timeout_s", self.tug_timeout_s)?;
        positive("pose_timeout_s", self.pose_timeout_s)?;
        positive("tension_timeout_s", self.tension_timeout_s)?;
        positive("direction_timeout_s", self.direction_timeout_s)?;
        positive("winch_timeout_s", self.winch_timeout_s)?;
        positive("offset_timeout_s", self.offset_timeout_s)?;
        positive("clock_timeout_s", self.clock_timeout_s)?;
        non_negative("startup_grace_s", self.startup_grace_s)?;
        positive("est_torque_noise_n_m", self.est_torque_noise_n_m)?;
        non_negative("est_inertia_uncertainty", self.est_inertia_uncertainty)?;
        non_negative("est_attitude_noise_rad", self.est_attitude_noise_rad)?;
        positive("est_gate_chi2", self.est_gate_chi2)?;
        if self.est_reinit_after_rejections == 0 {
            return Err(err("est_reinit_after_rejections", "must be at least 1"));
        }
        if self.est_substeps == 0 || self.est_substeps > 20 {
            return Err(err("est_substeps", "must be in 1..=20"));
        }
        positive("est_max_rate_rad_s", self.est_max_rate_rad_s)?;
        positive(
            "est_converged_rate_sigma_rad_s",
            self.est_converged_rate_sigma_rad_s,
        )?;
        positive(
            "est_converged_attitude_sigma_rad",
            self.est_converged_attitude_sigma_rad,
        )?;
        non_negative("offset_damping_gain_n_m_s", self.offset_damping_gain_n_m_s)?;
        non_negative("offset_align_gain_n_m", self.offset_align_gain_n_m)?;
        positive("offset_torque_limit_n_m", self.offset_torque_limit_n_m)?;
        positive("offset_regularisation", self.offset_regularisation)?;
        positive("reel_damping_ratio", self.reel_damping_ratio)?;
        non_negative("reel_integral_ratio", self.reel_integral_ratio)?;
        positive("reel_integral_leak_s", self.reel_integral_leak_s)?;
        non_negative("reel_tension_filter_s", self.reel_tension_filter_s)?;
        non_negative("reel_energy_gain_n_s_m", self.reel_energy_gain_n_s_m)?;
        positive("reel_tension_ref_min_n", self.reel_tension_ref_min_n)?;
        positive("reel_tension_ref_max_n", self.reel_tension_ref_max_n)?;
        if self.reel_tension_ref_min_n <= self.tension_min_n {
            return Err(err("reel_tension_ref_min_n", "must exceed tension_min_n"));
        }
        if self.reel_tension_ref_max_n <= self.reel_tension_ref_min_n {
            return Err(err(
                "reel_tension_ref_max_n",
                "must exceed reel_tension_ref_min_n",
            ));
        }
        if self.reel_tension_ref_max_n >= self.tension_working_limit_n {
            return Err(err(
                "reel_tension_ref_max_n",
                "must be below tension_working_limit_n",
            ));
        }
        positive("reel_tension_ref_rate_n_s", self.reel_tension_ref_rate_n_s)?;
        positive(
            "reel_base_tension_time_constant_s",
            self.reel_base_tension_time_constant_s,
        )?;
        non_negative(
            "reel_length_hold_gain_per_s",
            self.reel_length_hold_gain_per_s,
        )?;
        positive("reel_overload_fraction", self.reel_overload_fraction)?;
        if self.reel_overload_fraction >= 1.0 {
            return Err(err("reel_overload_fraction", "must be below 1"));
        }
        if self.reel_overload_fraction * self.tension_working_limit_n <= self.reel_tension_ref_max_n
        {
            return Err(err(
                "reel_overload_fraction",
                "threshold must exceed reel_tension_ref_max_n",
            ));
        }
        non_negative("reel_overload_gain_m_s_n", self.reel_overload_gain_m_s_n)?;
        non_negative("reel_slack_tension_n", self.reel_slack_tension_n)?;
        if self.reel_slack_tension_n >= self.reel_tension_ref_min_n {
            return Err(err(
                "reel_slack_tension_n",
                "must be below reel_tension_ref_min_n",
            ));
        }
        non_negative("reel_slack_rate_m_s", self.reel_slack_rate_m_s)?;
        if self.reel_slack_rate_m_s > self.winch_max_rate_m_s {
            return Err(err(
                "reel_slack_rate_m_s",
                "must not exceed winch_max_rate_m_s",
            ));
        }
        non_negative("check_max_s", self.check_max_s)?;
        positive(
            "stable_enter_omega_perp_rad_s",
            self.stable_enter_omega_perp_rad_s,
        )?;
        positive(
            "stable_enter_anchor_angle_rad",
            self.stable_enter_anchor_angle_rad,
        )?;
        non_negative("stable_hold_s", self.stable_hold_s)?;
        if self.stable_exit_omega_perp_rad_s <= self.stable_enter_omega_perp_rad_s
            || !self.stable_exit_omega_perp_rad_s.is_finite()
        {
            return Err(err(
                "stable_exit_omega_perp_rad_s",
                "must exceed stable_enter_omega_perp_rad_s",
            ));
        }
        if self.stable_exit_anchor_angle_rad <= self.stable_enter_anchor_angle_rad
            || !self.stable_exit_anchor_angle_rad.is_finite()
        {
            return Err(err(
                "stable_exit_anchor_angle_rad",
                "must exceed stable_enter_anchor_angle_rad",
            ));
        }
        non_negative("stable_exit_hold_s", self.stable_exit_hold_s)?;
        positive("slack_timeout_s", self.slack_timeout_s)?;
        positive("tether_nominal_length_m", self.tether_nominal_length_m)?;
        non_negative("break_tension_n", self.break_tension_n)?;
        if self.break_tension_n > self.tension_min_n {
            return Err(err("break_tension_n", "must not exceed tension_min_n"));
        }
        positive("break_timeout_s", self.break_timeout_s)?;
        positive("overload_timeout_s", self.overload_timeout_s)?;
        non_negative("safe_clear_s", self.safe_clear_s)?;
        positive("precheck_budget_s", self.precheck_budget_s)?;
        Ok(())
    }

    fn validate_inertia(&self) -> Result<(), ConfigError> {
        const F: &str = "debris_inertia_b2_kg_m2";
        let j = self.debris_inertia_b2_kg_m2;
        if !j.iter().flatten().all(|x| x.is_finite()) {
            return Err(err(F, "must be finite"));
        }
        let [[a, b, c], [d, e, f], [g, h, i]] = j;
        let scale = a.abs() + e.abs() + i.abs();
        if (b - d).abs() > 1.0e-4 * scale
            || (c - g).abs() > 1.0e-4 * scale
            || (f - h).abs() > 1.0e-4 * scale
        {
            return Err(err(F, "must be symmetric"));
        }
        // Sylvester: leading principal minors positive.
        let m2 = a * e - b * d;
        let m3 = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
        if a <= 0.0 || m2 <= 0.0 || m3 <= 0.0 {
            return Err(err(F, "must be positive definite"));
        }
        // Triangle inequality on the principal moments, checked through the diagonal
        // (each diagonal moment about a body axis obeys it for a physical body).
        if a > e + i || e > a + i || i > a + e {
            return Err(err(F, "violates the triangle inequality"));
        }
        Ok(())
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::scenario_of_record()
    }
}
