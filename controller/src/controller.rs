//! The controller core: one pure, deterministic `step(&Inputs) -> Outputs` per tick.

use crate::config::{Config, ConfigError};
use crate::estimator::{Estimator, TorqueModel};
use crate::math::{angle_between, arr3, exp_map, quat, quat_array, unit3, vec3};
use crate::offset_law::OffsetLaw;
use crate::precheck::{precheck, PrecheckReport};
use crate::reel_law::ReelLaw;
use crate::supervisor::{Health, Measures, Supervisor};
use crate::types::{Inputs, Mode, Outputs, Telemetry};
use nalgebra::{UnitQuaternion, Vector3};

/// [µs] how far a sample timestamp may lead the controller clock and still be believed.
const FUTURE_TOLERANCE_US: u64 = 500_000;
/// [s] time over which the reel feed-forward of the anchor motion is faded in or out.
const FEEDFORWARD_BLEND_S: f32 = 10.0;
/// [s] oldest pose sample the estimator still applies (older ones are only counted).
const MAX_POSE_LAG_S: f32 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq)]
struct TugState {
    t_us: u64,
    q_nb1: UnitQuaternion<f32>,
    omega_b1_rad_s: Vector3<f32>,
    omega_on_n_rad_s: Vector3<f32>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Memory {
    now_us: Option<u64>,
    first_us: u64,
    tug: Option<TugState>,
    tug_good_us: Option<u64>,
    pose_valid_us: Option<u64>,
    last_pose_t_us: Option<u64>,
    tension_good_us: Option<u64>,
    tension_n: f32,
    tension_last_t_us: Option<u64>,
    tension_last_raw: f32,
    tension_repeats: u32,
    direction_good_us: Option<u64>,
    e_n: Option<Vector3<f32>>,
    winch_good_us: Option<u64>,
    length_m: f32,
    at_min_stop: bool,
    at_max_stop: bool,
    winch_fault: bool,
    offset_good_us: Option<u64>,
    offset_u_m: f32,
    offset_v_m: f32,
    offset_fault: bool,
    offset_stuck: [bool; 2],
    reel_cmd_m_s: f32,
    offset_cmd_u_m: f32,
    offset_cmd_v_m: f32,
    offset_step_u_m: f32,
    offset_step_v_m: f32,
    feedforward_weight: f32,
}

/// The flight controller: estimator, offset and reel laws, pre-check, supervisor.
#[derive(Debug, Clone)]
pub struct Controller {
    config: Config,
    estimator: Estimator,
    offset_law: OffsetLaw,
    reel_law: ReelLaw,
    supervisor: Supervisor,
    mem: Memory,
    precheck: PrecheckReport,
}

fn age_s(now_us: u64, t_us: Option<u64>) -> Option<f32> {
    t_us.map(|t| now_us.saturating_sub(t) as f32 * 1.0e-6)
}

impl Controller {
    /// A controller for a configuration, which is validated first.
    ///
    /// ```
    /// use tst_controller::{Config, ConfigError, Controller, Inputs, Mode};
    /// let mut c = Controller::new(Config::scenario_of_record())?;
    /// let out = c.step(&Inputs::default());
    /// assert_eq!(out.mode, Mode::Standby);
    /// assert_eq!(out.reel_rate_cmd_m_s, 0.0);
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub fn new(config: Config) -> Result<Controller, ConfigError> {
        config.validate()?;
        Ok(Controller {
            config,
            estimator: Estimator::new(&config),
            offset_law: OffsetLaw::new(&config),
            reel_law: ReelLaw::new(&config),
            supervisor: Supervisor::new(&config),
            mem: Memory::default(),
            precheck: PrecheckReport::default(),
        })
    }

    /// Back to the state right after [`Controller::new`].
    pub fn reset(&mut self) {
        self.estimator = Estimator::new(&self.config);
        self.reel_law = ReelLaw::new(&self.config);
        self.supervisor = Supervisor::new(&self.config);
        self.mem = Memory::default();
        self.precheck = PrecheckReport::default();
    }

    /// The configuration in use.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The estimator (read-only, for tests and telemetry).
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    fn sample_time_ok(now_us: u64, t_us: u64) -> bool {
        t_us <= now_us.saturating_add(FUTURE_TOLERANCE_US)
    }

    /// Advance one tick.
    pub fn step(&mut self, inputs: &Inputs) -> Outputs {
        let c = self.config;
        let tick_us = (c.tick_s * 1.0e6) as u64;
        let re = inputs.read_errors;

        // ---- time -------------------------------------------------------------------
        let mut clock_backwards = false;
        let (now, dt_s) = match self.mem.now_us {
            None => {
                self.mem.first_us = inputs.t_us;
                (inputs.t_us, 0.0)
            }
            Some(prev) if re.clock => (prev.saturating_add(tick_us), c.tick_s),
            Some(prev) if inputs.t_us < prev => {
                // Resynchronise on the new clock: old timestamps mean nothing any more.
                clock_backwards = true;
                self.forget_timestamps();
                (inputs.t_us, c.tick_s)
            }
            Some(prev) => {
                let dt = (inputs.t_us - prev) as f32 * 1.0e-6;
                (inputs.t_us, dt.min(1.0))
            }
        };
        self.mem.now_us = Some(now);

        // ---- sensors ----------------------------------------------------------------
        let tug = inputs.tug;
        if !re.tug && tug.valid && Self::sample_time_ok(now, tug.t_us) {
            if let (Some(q), Some(w), Some(won)) = (
                quat(tug.q_nb1),
                vec3(tug.omega_b1_rad_s),
                vec3(tug.omega_on_n_rad_s),
            ) {
                if w.norm() < 10.0 && won.norm() < 1.0 {
                    self.mem.tug = Some(TugState {
                        t_us: tug.t_us,
                        q_nb1: q,
                        omega_b1_rad_s: w,
                        omega_on_n_rad_s: won,
                    });
                    self.mem.tug_good_us = Some(tug.t_us);
                }
            }
        }
        let tug_fresh = matches!(age_s(now, self.mem.tug_good_us), Some(a) if a <= c.tug_timeout_s);

        let ts = inputs.tension;
        // A live load cell always shows noise; bit-identical new samples mean a frozen
        // reading: a fault of its own (the value still feeds the overload and slack checks).
        if !re.tension && self.mem.tension_last_t_us != Some(ts.t_us) {
            self.mem.tension_last_t_us = Some(ts.t_us);
            let same = ts.tension_n.to_bits() == self.mem.tension_last_raw.to_bits();
            self.mem.tension_repeats = if same {
                self.mem.tension_repeats.saturating_add(1)
            } else {
                0
            };
            self.mem.tension_last_raw = ts.tension_n;
        }
        let tension_stuck =
            c.tension_stuck_samples > 0 && self.mem.tension_repeats >= c.tension_stuck_samples;
        if !re.tension
            && ts.valid
            && ts.tension_n.is_finite()
            && ts.tension_n > -10.0
            && ts.tension_n < 1.0e5
            && Self::sample_time_ok(now, ts.t_us)
        {
            self.mem.tension_good_us = Some(ts.t_us);
            self.mem.tension_n = ts.tension_n.max(0.0);
        }
        let tension = match age_s(now, self.mem.tension_good_us) {
            Some(a) if a <= c.tension_timeout_s => Some(self.mem.tension_n),
            _ => None,
        };

        let wr = inputs.winch;
        if !re.winch
            && wr.length_m.is_finite()
            && wr.rate_m_s.is_finite()
            && wr.length_m.abs() < 1.0e5
            && Self::sample_time_ok(now, wr.t_us)
        {
            self.mem.winch_good_us = Some(wr.t_us);
            self.mem.length_m = wr.length_m;
            self.mem.at_min_stop = wr.faults.at_min_stop;
            self.mem.at_max_stop = wr.faults.at_max_stop;
            self.mem.winch_fault = wr.faults.any_fault();
        }
        let winch_fresh =
            matches!(age_s(now, self.mem.winch_good_us), Some(a) if a <= c.winch_timeout_s);
        let length = if winch_fresh {
            Some(self.mem.length_m)
        } else {
            None
        };

        let orr = inputs.offset;
        let travel_ok = |x: f32| x.is_finite() && x.abs() <= 2.0 * c.offset_travel_m;
        if !re.offset
            && travel_ok(orr.u_m)
            && travel_ok(orr.v_m)
            && Self::sample_time_ok(now, orr.t_us)
        {
            self.mem.offset_good_us = Some(orr.t_us);
            self.mem.offset_u_m = orr.u_m;
            self.mem.offset_v_m = orr.v_m;
            self.mem.offset_fault = orr.faults.any_fault();
            self.mem.offset_stuck = [orr.faults.u_stuck, orr.faults.v_stuck];
        }
        let offset_fresh =
            matches!(age_s(now, self.mem.offset_good_us), Some(a) if a <= c.offset_timeout_s);
        let (u_now, v_now) = if offset_fresh {
            (self.mem.offset_u_m, self.mem.offset_v_m)
        } else {
            (self.mem.offset_cmd_u_m, self.mem.offset_cmd_v_m)
        };
        let p2_b2 = self.offset_law.anchor_b2_m(u_now, v_now);

        // Tether direction: the exit sensor first, the pose geometry as a fallback.
        let dir = inputs.direction;
        let mut direction_from_pose = false;
        let tug_state = if tug_fresh { self.mem.tug } else { None };
        if let Some(tg) = tug_state {
            let mut got = false;
            if !re.direction && dir.valid && Self::sample_time_ok(now, dir.t_us) {
                if let Some(u_b1) = unit3(dir.u_b1) {
                    self.mem.e_n = Some(tg.q_nb1 * (-u_b1));
                    self.mem.direction_good_us = Some(dir.t_us);
                    got = true;
                }
            }
            let pose = inputs.pose;
            if !got && !re.pose && pose.valid && Self::sample_time_ok(now, pose.t_us) {
                let young = now.saturating_sub(pose.t_us) as f32 * 1.0e-6 <= 0.5;
                if let (true, Some(q_b1b2), Some(r_b1), Some(a1)) = (
                    young,
                    quat(pose.q_b1b2),
                    vec3(pose.r_b1_m),
                    vec3(c.tug_exit_a1_b1_m),
                ) {
                    let d_b1 = a1 - r_b1 - q_b1b2 * p2_b2;
                    if let Some(e_b1) = crate::math::normalize(d_b1) {
                        self.mem.e_n = Some(tg.q_nb1 * e_b1);
                        self.mem.direction_good_us = Some(pose.t_us);
                        direction_from_pose = true;
                    }
                }
            }
        }
        let direction_fresh =
            matches!(age_s(now, self.mem.direction_good_us), Some(a) if a <= c.direction_timeout_s);
        let e_n = if direction_fresh { self.mem.e_n } else { None };

        // ---- estimator --------------------------------------------------------------
        let a2_len = self.offset_law.a2_b2_m.norm();
        let extra_sigma = if tension.is_none() || e_n.is_none() {
            c.nominal_tension_n().max(c.tension_min_n) * a2_len
        } else {
            0.0
        };
        let torque_model = TorqueModel {
            tension_n: tension.unwrap_or(0.0),
            e_n,
            p2_b2_m: p2_b2,
            extra_sigma_n_m: extra_sigma,
        };
        self.estimator.propagate(dt_s, &torque_model);

        let pose = inputs.pose;
        if !re.pose && pose.valid && Self::sample_time_ok(now, pose.t_us) {
            if let (Some(q_b1b2), Some(_)) = (quat(pose.q_b1b2), vec3(pose.r_b1_m)) {
                self.mem.pose_valid_us = Some(pose.t_us);
                let is_new = self.mem.last_pose_t_us != Some(pose.t_us);
                self.mem.last_pose_t_us = Some(pose.t_us);
                let lag_s = now.saturating_sub(pose.t_us) as f32 * 1.0e-6;
                if let (true, true, Some(tg)) = (is_new, lag_s <= MAX_POSE_LAG_S, tug_state) {
                    // Tug attitude at the image time, from its rate.
                    let dt_tp = if pose.t_us >= tg.t_us {
                        (pose.t_us - tg.t_us) as f32 * 1.0e-6
                    } else {
                        -((tg.t_us - pose.t_us) as f32 * 1.0e-6)
                    };
                    let dt_tp = dt_tp.clamp(-1.0, 1.0);
                    let q_nb1 = tg.q_nb1 * exp_map(tg.omega_b1_rad_s * dt_tp);
                    let _ = self.estimator.update_pose(q_nb1 * q_b1b2, pose.t_us, lag_s);
                }
            }
        }

        // ---- measures ---------------------------------------------------------------
        let q_nb2 = self.estimator.q_nb2();
        let omega_b2 = self.estimator.omega_b2_rad_s();
        let est_ok = self.estimator.is_initialised();
        // the estimator is not touched again this tick
        let est_converged = self.estimator.is_converged();
        let omega_on_n = tug_state
            .map(|t| t.omega_on_n_rad_s)
            .unwrap_or_else(Vector3::zeros);
        let omega_rel_b2 = if est_ok {
            omega_b2 - q_nb2.inverse_transform_vector(&omega_on_n)
        } else {
            Vector3::zeros()
        };
        let e_b2 = match (est_ok, e_n) {
            (true, Some(e)) => Some(q_nb2.inverse_transform_vector(&e)),
            _ => None,
        };
        let (omega_perp, omega_par, anchor_angle) = match e_b2 {
            Some(e) => {
                let par = omega_rel_b2.dot(&e);
                (
                    (omega_rel_b2 - e * par).norm(),
                    par,
                    angle_between(&p2_b2, &e),
                )
            }
            None => (0.0, 0.0, 0.0),
        };

        // ---- supervisor -------------------------------------------------------------
        let health = Health {
            clock_backwards,
            clock_read_error: re.clock,
            tug_age_s: age_s(now, self.mem.tug_good_us),
            pose_age_s: age_s(now, self.mem.pose_valid_us),
            tension_age_s: age_s(now, self.mem.tension_good_us),
            direction_age_s: age_s(now, self.mem.direction_good_us),
            winch_age_s: age_s(now, self.mem.winch_good_us),
            offset_age_s: age_s(now, self.mem.offset_good_us),
            tension_n: tension,
            tension_stuck,
            winch_fault: winch_fresh && self.mem.winch_fault,
            offset_fault: offset_fresh && self.mem.offset_fault,
        };
        let measures = Measures {
            initialised: est_ok && e_b2.is_some(),
            converged: est_converged && e_b2.is_some(),
            omega_perp_rad_s: omega_perp,
            anchor_angle_rad: anchor_angle,
        };
        let mode = self.supervisor.update(&health, &measures);
        if self.supervisor.precheck_due() {
            let t_sustained = if c.nominal_tension_n() > c.tension_min_n {
                c.nominal_tension_n()
            } else {
                tension.unwrap_or(0.0)
            };
            self.precheck = precheck(
                &c,
                omega_rel_b2,
                e_b2.unwrap_or_else(Vector3::x),
                t_sustained,
                c.precheck_budget_s,
            );
        }
        // The spin that stays is reported all along, not only at Check: the estimate made
        // there comes from a just-converged filter, so it is refined (20 s low-pass) as the
        // estimate improves.
        if matches!(mode, Mode::Detumble | Mode::Stable) && self.precheck.computed {
            if let Some(e) = e_b2 {
                let live = crate::precheck::residual_axial_spin_rad_s(&c, &omega_rel_b2, &e);
                let a = (c.tick_s / 20.0).min(1.0);
                let r = &mut self.precheck.residual_axial_spin_rad_s;
                *r += (live - *r) * a;
                if !r.is_finite() {
                    *r = 0.0;
                }
            }
        }

        // ---- laws -------------------------------------------------------------------
        let prev_off = (self.mem.offset_cmd_u_m, self.mem.offset_cmd_v_m);
        let mut terms = crate::reel_law::ReelTerms::default();
        let mut tau_d = Vector3::zeros();
        let active = matches!(mode, Mode::Detumble | Mode::Stable);
        let mut dtm = 0.0;
        let off_target = match (active, e_b2, tension) {
            (true, Some(e), Some(t)) => {
                dtm = self.reel_law.modulation_n(&omega_rel_b2, &p2_b2, &e);
                let (off, td) = self.offset_law.target(&omega_rel_b2, &e, t);
                tau_d = td;
                if self.supervisor.offset_degraded() && c.offset_enabled {
                    let usable = [!self.mem.offset_stuck[0], !self.mem.offset_stuck[1]];
                    self.offset_law
                        .solve_masked(&td, &e, t, usable, (u_now, v_now))
                } else {
                    off
                }
            }
            _ => (0.0, 0.0),
        };
        // A stuck axis is never driven: its target is where it stands, in every mode, so the
        // command (and the reel feed-forward built on it) matches what the stage does.
        let off_target = (
            if self.mem.offset_stuck[0] && offset_fresh {
                u_now
            } else {
                off_target.0
            },
            if self.mem.offset_stuck[1] && offset_fresh {
                v_now
            } else {
                off_target.1
            },
        );
        let prev_step = (self.mem.offset_step_u_m, self.mem.offset_step_v_m);
        // Safe holds the anchor where it is: with the winch or a sensor in doubt, a moving
        // anchor would change the span the reel may not follow. Elsewhere the command is
        // acceleration-limited so the reel can follow the span rate it causes.
        let off_cmd = if mode == Mode::Safe {
            let hold = (
                if self.mem.offset_stuck[0] && offset_fresh {
                    u_now
                } else {
                    prev_off.0
                },
                if self.mem.offset_stuck[1] && offset_fresh {
                    v_now
                } else {
                    prev_off.1
                },
            );
            self.offset_law.limit(prev_off, hold)
        } else {
            self.offset_law
                .limit_smooth(prev_off, prev_step, off_target)
        };
        self.mem.offset_step_u_m = off_cmd.0 - prev_off.0;
        self.mem.offset_step_v_m = off_cmd.1 - prev_off.1;
        // Span rate the anchor motion causes (debris rotation plus the offset stage over the
        // next tick, servo model from the readback): the anchor moving toward the tug
        // shortens the span, and the stiff tether would turn that into a tension swing.
        // The feed-forward is blended in and out over FEEDFORWARD_BLEND_S: switched on as a
        // step while the anchor already moves it would itself ring the axial mode.
        let ff_ok = matches!(mode, Mode::Check | Mode::Detumble | Mode::Stable) && est_converged;
        let w_step = c.tick_s / FEEDFORWARD_BLEND_S;
        let w = self.mem.feedforward_weight + if ff_ok { w_step } else { -w_step };
        self.mem.feedforward_weight = w.clamp(0.0, 1.0);
        let feedforward = match e_b2 {
            Some(e) if ff_ok || self.mem.feedforward_weight > 0.0 => {
                let rate = |cmd: f32, now: f32| {
                    ((cmd - now) / c.offset_time_constant_s)
                        .clamp(-c.offset_max_rate_m_s, c.offset_max_rate_m_s)
                };
                let v_stage = if c.offset_enabled {
                    self.offset_law.axis_u_b2 * rate(off_cmd.0, u_now)
                        + self.offset_law.axis_v_b2 * rate(off_cmd.1, v_now)
                } else {
                    Vector3::zeros()
                };
                // the stage's own motion is known from the command, so it is fed forward in
                // full; only the estimated rotation part is blended in
                -e.dot(&(omega_rel_b2.cross(&p2_b2) * self.mem.feedforward_weight + v_stage))
            }
            _ => 0.0,
        };
        let reel_target = match mode {
            Mode::Standby => {
                self.reel_law.reset();
                0.0
            }
            Mode::Safe => {
                self.reel_law.reset();
                self.reel_law.safe_rate(tension)
            }
            Mode::Check => {
                let (r, t) = self
                    .reel_law
                    .desired_rate(tension, length, 0.0, feedforward);
                terms = t;
                r
            }
            Mode::Detumble | Mode::Stable => {
                let (r, t) = self
                    .reel_law
                    .desired_rate(tension, length, dtm, feedforward);
                terms = t;
                r
            }
        };
        let reel_cmd = self.reel_law.limit(
            self.mem.reel_cmd_m_s,
            reel_target,
            length,
            winch_fresh && self.mem.at_min_stop,
            winch_fresh && self.mem.at_max_stop,
        );
        self.mem.reel_cmd_m_s = reel_cmd;
        self.mem.offset_cmd_u_m = off_cmd.0;
        self.mem.offset_cmd_v_m = off_cmd.1;

        // ---- telemetry --------------------------------------------------------------
        let e_tel = e_b2.unwrap_or_else(Vector3::zeros);
        let tau_off = self.offset_law.offset_torque_b2_n_m(
            tension.unwrap_or(0.0),
            &e_tel,
            off_cmd.0,
            off_cmd.1,
        );
        let telemetry = Telemetry {
            t_s: now.saturating_sub(self.mem.first_us) as f32 * 1.0e-6,
            mode_time_s: self.supervisor.mode_time_s(),
            q_nb2_est: quat_array(&q_nb2),
            omega_b2_est_rad_s: arr3(&omega_b2),
            omega_rel_b2_est_rad_s: arr3(&omega_rel_b2),
            omega_perp_est_rad_s: omega_perp,
            omega_par_est_rad_s: omega_par,
            e_b2_est: arr3(&e_tel),
            anchor_angle_est_rad: anchor_angle,
            tension_filtered_n: terms.tension_filtered_n,
            tension_ref_n: terms.tension_ref_n,
            tension_modulation_n: terms.modulation_n,
            torque_des_b2_n_m: arr3(&tau_d),
            torque_offset_b2_n_m: arr3(&tau_off),
            faults: self.supervisor.faults(),
            precheck: self.precheck,
            estimator_initialised: est_ok,
            estimator_converged: est_converged,
            attitude_sigma_rad: self.estimator.attitude_sigma_rad(),
            rate_sigma_rad_s: self.estimator.rate_sigma_rad_s(),
            pose_accepted_count: self.estimator.accepted_count(),
            pose_rejected_count: self.estimator.rejected_count(),
            estimator_reinit_count: self.estimator.reinit_count(),
            pose_age_s: self.estimator.time_since_accept_s(),
            direction_from_pose,
        };
        Outputs {
            reel_rate_cmd_m_s: reel_cmd,
            offset_cmd_u_m: off_cmd.0,
            offset_cmd_v_m: off_cmd.1,
            mode,
            telemetry: sanitize(telemetry),
        }
    }

    fn forget_timestamps(&mut self) {
        let m = &mut self.mem;
        m.tug_good_us = None;
        m.pose_valid_us = None;
        m.last_pose_t_us = None;
        m.tension_good_us = None;
        m.direction_good_us = None;
        m.winch_good_us = None;
        m.offset_good_us = None;
        m.tug = None;
    }
}

/// Replace any non-finite telemetry number by zero (telemetry must serialise cleanly).
fn sanitize(mut t: Telemetry) -> Telemetry {
    let f = |x: &mut f32| {
        if !x.is_finite() {
            *x = 0.0;
        }
    };
    f(&mut t.t_s);
    f(&mut t.mode_time_s);
    t.q_nb2_est.iter_mut().for_each(f);
    t.omega_b2_est_rad_s.iter_mut().for_each(f);
    t.omega_rel_b2_est_rad_s.iter_mut().for_each(f);
    t.e_b2_est.iter_mut().for_each(f);
    t.torque_des_b2_n_m.iter_mut().for_each(f);
    t.torque_offset_b2_n_m.iter_mut().for_each(f);
    f(&mut t.omega_perp_est_rad_s);
    f(&mut t.omega_par_est_rad_s);
    f(&mut t.anchor_angle_est_rad);
    f(&mut t.tension_filtered_n);
    f(&mut t.tension_ref_n);
    f(&mut t.tension_modulation_n);
    f(&mut t.attitude_sigma_rad);
    f(&mut t.rate_sigma_rad_s);
    f(&mut t.pose_age_s);
    t
}
