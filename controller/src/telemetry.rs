//! Stage 10 of the tick, telemetry: the record of what the controller knew and decided,
//! from the data the stages passed on ([`Telemetry`]), returned with the commands and the
//! mode ([`Outputs`]). Stateless; every number finite.

use crate::math::{arr3, quat_array};
use crate::precheck::PrecheckReport;
use crate::stages::estimator::{Estimate, IntegrityLoss};
use crate::stages::gate::Sensed;
use crate::stages::measures::EstimatedMeasures;
use crate::stages::offset_law::OffsetCommand;
use crate::stages::reel_law::ReelCommand;
use crate::stages::time::Tick;
use crate::stages::tracking::Tracking;
use crate::types::{CommandAck, FaultFlags, Mode, ReadErrors, WriteErrors};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What the controller knows and decided this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// [s] controller time since the first tick
    pub t_s: f32,
    /// [s] time in the current mode
    pub mode_time_s: f32,
    /// [-] estimated debris attitude `q_NB2`, scalar first
    pub q_nb2_est: [f32; 4],
    /// [rad/s] estimated debris inertial body rate in `B2`
    pub omega_b2_est_rad_s: [f32; 3],
    /// [rad/s] estimated debris rate relative to `O`, in `B2`
    pub omega_rel_b2_est_rad_s: [f32; 3],
    /// [rad/s] estimated rate relative to `O` perpendicular to the tether
    pub omega_perp_est_rad_s: f32,
    /// [rad/s] estimated rate relative to `O` along the tether (toward the tug)
    pub omega_par_est_rad_s: f32,
    /// [-] estimated unit vector from the debris anchor toward the tug, in `B2`
    pub e_b2_est: [f32; 3],
    /// [rad] estimated angle between `p2` and `e`
    pub anchor_angle_est_rad: f32,
    /// [N] filtered measured tension
    pub tension_filtered_n: f32,
    /// [N] tension reference of the reel law
    pub tension_ref_n: f32,
    /// [N] tension modulation `ΔT`
    pub tension_modulation_n: f32,
    /// [N·m] desired damping torque on the debris, in `B2`
    pub torque_des_b2_n_m: [f32; 3],
    /// [N·m] torque the commanded offset realises (at the measured tension), in `B2`
    pub torque_offset_b2_n_m: [f32; 3],
    /// [-] active faults
    pub faults: FaultFlags,
    /// [-] last pre-check (`computed` false until Check has run)
    pub precheck: PrecheckReport,
    /// [-] the estimator has a state (two pose samples seen)
    pub estimator_initialised: bool,
    /// [-] the estimator covariance is below the convergence thresholds
    pub estimator_converged: bool,
    /// [rad] 1σ attitude uncertainty (largest axis)
    pub attitude_sigma_rad: f32,
    /// [rad/s] 1σ rate uncertainty (largest axis)
    pub rate_sigma_rad_s: f32,
    /// [kg·m²] identified debris moments `(J_xx, J_yy, J_zz)` about the `B2` axes
    pub inertia_est_kg_m2: [f32; 3],
    /// [kg·m²] their 1σ
    pub inertia_sigma_kg_m2: [f32; 3],
    /// [-] pose samples accepted by the gate
    pub pose_accepted_count: u32,
    /// [-] pose samples rejected by the gate
    pub pose_rejected_count: u32,
    /// [-] re-initialisations after consecutive rejections
    pub estimator_reinit_count: u32,
    /// [s] time since the last accepted pose sample
    pub pose_age_s: f32,
    /// [-] the tether direction came from the pose sensor this tick (direction sensor unusable)
    pub direction_from_pose: bool,
    /// [-] the device reads that failed this tick, and how
    pub read_errors: ReadErrors,
    /// [-] the command writes of the previous tick that failed, and how
    pub write_errors: WriteErrors,
    /// [-] Check has waited `check_max_s` for the estimator to converge (it waits on: the
    /// laws never act on an unconverged estimate)
    pub check_overdue: bool,
    /// [-] re-initialisations of the estimator after a loss of integrity (a covariance that
    /// is no longer positive definite, a non-finite or diverged state)
    pub estimator_integrity_resets: u32,
    /// [-] why the estimator last lost its integrity
    pub estimator_last_loss: IntegrityLoss,
    /// [m/s] winch rate readback minus the rate the held command gives through the drive lag
    pub winch_tracking_residual_m_s: f32,
    /// [m] largest offset readback minus the position the held command gives through the
    /// stage servo, over both axes
    pub offset_tracking_residual_m: f32,
    /// [-] the telecommand this tick carried and whether it was accepted (None: none came)
    pub command: Option<CommandAck>,
}

/// Commands and telemetry of one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// [m/s] reel rate command, positive pays out; finite, within the winch limits
    pub reel_rate_cmd_m_s: f32,
    /// [m] offset command along the first stage axis; finite, within travel, rate-limited
    pub offset_cmd_u_m: f32,
    /// [m] offset command along the second stage axis; finite, within travel, rate-limited
    pub offset_cmd_v_m: f32,
    /// [-] controller mode
    pub mode: Mode,
    /// [-] telemetry
    pub telemetry: Telemetry,
}

/// What the supervisor reports for the record.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SupervisorReport {
    /// [s] time in the current mode
    pub mode_time_s: f32,
    /// [-] active faults
    pub faults: FaultFlags,
    /// [-] Check has waited `check_max_s` for the estimator to converge
    pub check_overdue: bool,
}

/// Everything a tick's record is made of: the stages' outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickData<'a> {
    /// [-] time base
    pub tick: &'a Tick,
    /// [-] sensor gate
    pub sensed: &'a Sensed,
    /// [-] estimator
    pub estimate: &'a Estimate,
    /// [-] measures
    pub measured: &'a EstimatedMeasures,
    /// [-] actuator tracking
    pub tracking: &'a Tracking,
    /// [-] supervisor
    pub supervisor: SupervisorReport,
    /// [-] pre-check
    pub precheck: &'a PrecheckReport,
    /// [-] offset law
    pub offset: &'a OffsetCommand,
    /// [-] reel law
    pub reel: &'a ReelCommand,
}

/// The telemetry record of a tick.
#[inline]
pub fn record(d: &TickData<'_>) -> Telemetry {
    let (est, m, terms) = (d.estimate, d.measured, &d.reel.terms);
    sanitize(Telemetry {
        t_s: d.tick.t_s,
        mode_time_s: d.supervisor.mode_time_s,
        q_nb2_est: quat_array(&est.q_nb2),
        omega_b2_est_rad_s: arr3(&est.omega_b2_rad_s),
        omega_rel_b2_est_rad_s: arr3(&m.omega_rel_b2_rad_s),
        omega_perp_est_rad_s: m.omega_perp_rad_s,
        omega_par_est_rad_s: m.omega_par_rad_s,
        e_b2_est: arr3(&m.e_b2.unwrap_or_else(Vector3::zeros)),
        anchor_angle_est_rad: m.anchor_angle_rad,
        tension_filtered_n: terms.tension_filtered_n,
        tension_ref_n: terms.tension_ref_n,
        tension_modulation_n: terms.modulation_n,
        torque_des_b2_n_m: arr3(&d.offset.torque_des_b2_n_m),
        torque_offset_b2_n_m: arr3(&d.offset.torque_offset_b2_n_m),
        faults: d.supervisor.faults,
        precheck: *d.precheck,
        estimator_initialised: est.initialised,
        estimator_converged: est.converged,
        attitude_sigma_rad: est.attitude_sigma_rad,
        rate_sigma_rad_s: est.rate_sigma_rad_s,
        inertia_est_kg_m2: est.inertia_kg_m2,
        inertia_sigma_kg_m2: est.inertia_sigma_kg_m2,
        pose_accepted_count: est.accepted_count,
        pose_rejected_count: est.rejected_count,
        estimator_reinit_count: est.reinit_count,
        pose_age_s: est.since_accept_s,
        direction_from_pose: d.sensed.direction_from_pose,
        read_errors: d.sensed.read_errors,
        write_errors: d.sensed.write_errors,
        check_overdue: d.supervisor.check_overdue,
        estimator_integrity_resets: est.integrity_resets,
        estimator_last_loss: est.last_loss,
        winch_tracking_residual_m_s: d.tracking.winch_residual_m_s,
        offset_tracking_residual_m: d.tracking.offset_residual_m,
        // set by the controller after the record (`Controller::step`)
        command: None,
    })
}

/// Zero `x` if it is not finite.
fn finite_or_zero(x: &mut f32) {
    if !x.is_finite() {
        *x = 0.0;
    }
}

/// Replace any non-finite telemetry number by zero (telemetry must serialise cleanly).
fn sanitize(mut t: Telemetry) -> Telemetry {
    let f = finite_or_zero;
    f(&mut t.t_s);
    f(&mut t.mode_time_s);
    t.q_nb2_est.iter_mut().for_each(f);
    t.omega_b2_est_rad_s.iter_mut().for_each(f);
    t.omega_rel_b2_est_rad_s.iter_mut().for_each(f);
    t.e_b2_est.iter_mut().for_each(f);
    t.torque_des_b2_n_m.iter_mut().for_each(f);
    t.torque_offset_b2_n_m.iter_mut().for_each(f);
    t.inertia_est_kg_m2.iter_mut().for_each(f);
    t.inertia_sigma_kg_m2.iter_mut().for_each(f);
    f(&mut t.omega_perp_est_rad_s);
    f(&mut t.omega_par_est_rad_s);
    f(&mut t.anchor_angle_est_rad);
    f(&mut t.tension_filtered_n);
    f(&mut t.tension_ref_n);
    f(&mut t.tension_modulation_n);
    f(&mut t.attitude_sigma_rad);
    f(&mut t.rate_sigma_rad_s);
    f(&mut t.pose_age_s);
    f(&mut t.winch_tracking_residual_m_s);
    f(&mut t.offset_tracking_residual_m);
    t
}
