//! Stage 8 of the tick, the offset law: place the debris-side anchor so the tether torque
//! damps the spin.
//!
//! The tether torque on the debris is `τ = T p2 × e` with `p2 = a2 + u·m_u + v·m_v`. The
//! fixed part `T a2 × e` is the undamped pendulum; the offset adds `A δ` with
//! `A = T [m_u × e, m_v × e]` (3×2). The law asks for a damping torque
//! `τ_d = −K_d ω_rel⊥` (plus an optional alignment term), `K_d = ζ_d · 2√(T_n |a2| J⊥)`
//! derived from the nominal plant, solves the regularised least squares
//! `(AᵀA + λI) δ = Aᵀ τ_d`, then clamps to the travel in force (the configured one or the
//! stage's own readback, whichever is smaller) and rate-limits against the previous
//! command. Derivation: `docs/controller.md` §2.

use crate::config::Config;
use crate::math::ClampTo;
use crate::math::{normalize, saturate, slew};
use crate::plant::{Anchor, Plant};
use crate::stages::gate::OffsetState;
use crate::stages::measures::EstimatedMeasures;
use nalgebra::Vector3;

/// [N] the regularisation scales with the tension, but never below this one (keeps the
/// solution bounded on a slack tether).
pub const MIN_REGULARISATION_TENSION_N: f32 = 1.0;
/// [rad] largest phase the stage's reversal may cost at the pendulum frequency: a
/// saturated (bang-bang) target of amplitude `A` takes `2A/v_off` to reverse, which lags
/// the swing by about `ω_p A / v_off`; near a quarter period the offset's torque does no
/// work and the law settles into a limit cycle (seen on a light debris at high tension,
/// `docs/controller.md` §2). The amplitude is held to `FOLLOW_PHASE_RAD · v_off / ω_p`.
pub const FOLLOW_PHASE_RAD: f32 = 0.6;

/// The offset law's parameters (and the stage it commands).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetParams {
    /// [m] anchor geometry `p2 = a2 + M2 δ`
    anchor: Anchor,
    /// [m] travel per axis
    travel_m: f32,
    /// [m] largest command change per tick (`v_off · tick`)
    step_m: f32,
    /// [m] largest change of the per-tick step per tick (`a_off · tick²`)
    step_change_m: f32,
    /// [m/s] stage rate limit
    max_rate_m_s: f32,
    /// [m/s²] acceleration limit on the command
    max_accel_m_s2: f32,
    /// [s] stage servo time constant
    time_constant_s: f32,
    /// [m] largest target amplitude: what the rate-limited stage can reverse within
    /// `FOLLOW_PHASE_RAD` of the swing at the pendulum frequency `√(T_n|a2|/J⊥)`
    follow_amplitude_m: f32,
    /// [N·m·s] damping gain
    damping_gain_n_m_s: f32,
    /// [N·m] alignment gain
    align_gain_n_m: f32,
    /// [N·m] desired-torque saturation
    torque_limit_n_m: f32,
    /// [-] regularisation as a fraction of `T`
    regularisation: f32,
    /// [-] false: reel-only policy, command is always zero
    enabled: bool,
}

impl OffsetParams {
    /// The law's parameters from the configuration and the plant: the damping gain is
    /// `ζ_d` times the pendulum's critical damping, the follow amplitude is set by the
    /// pendulum frequency `√(T_n |a2| / J⊥)`.
    pub(crate) fn of(config: &Config, plant: &Plant) -> OffsetParams {
        OffsetParams {
            anchor: *plant.anchor(),
            travel_m: config.offset_travel_m,
            step_m: config.offset_max_rate_m_s * config.tick_s,
            step_change_m: config.offset_max_accel_m_s2 * config.tick_s * config.tick_s,
            max_rate_m_s: config.offset_max_rate_m_s,
            max_accel_m_s2: config.offset_max_accel_m_s2,
            time_constant_s: config.offset_time_constant_s,
            follow_amplitude_m: {
                let k = plant.pendulum_stiffness_n_m();
                let w_p = libm::sqrtf(k / plant.swing_moment_kg_m2());
                let a = FOLLOW_PHASE_RAD * config.offset_max_rate_m_s / w_p;
                if a.is_finite() && a > 0.0 {
                    a.min(config.offset_travel_m)
                } else {
                    config.offset_travel_m
                }
            },
            damping_gain_n_m_s: config.offset_damping_ratio * plant.critical_damping_n_m_s(),
            align_gain_n_m: config.offset_align_gain_n_m,
            torque_limit_n_m: config.offset_torque_limit_n_m,
            regularisation: config.offset_regularisation,
            enabled: config.offset_enabled,
        }
    }

    /// [m] the anchor geometry.
    pub fn anchor(&self) -> &Anchor {
        &self.anchor
    }

    /// [m] travel per axis.
    pub fn travel_m(&self) -> f32 {
        self.travel_m
    }

    /// [m/s] stage rate limit.
    pub fn max_rate_m_s(&self) -> f32 {
        self.max_rate_m_s
    }

    /// [m/s²] acceleration limit on the command.
    pub fn max_accel_m_s2(&self) -> f32 {
        self.max_accel_m_s2
    }

    /// [s] stage servo time constant.
    pub fn time_constant_s(&self) -> f32 {
        self.time_constant_s
    }

    /// [N·m·s] damping gain.
    pub fn damping_gain_n_m_s(&self) -> f32 {
        self.damping_gain_n_m_s
    }

    /// [m] largest target amplitude the rate-limited stage can reverse in time at the
    /// pendulum frequency (the travel when that is larger).
    pub fn follow_amplitude_m(&self) -> f32 {
        self.follow_amplitude_m
    }

    /// [N·m] desired-torque saturation.
    pub fn torque_limit_n_m(&self) -> f32 {
        self.torque_limit_n_m
    }

    /// [-] the offset is commanded (false: reel-only policy).
    pub fn enabled(&self) -> bool {
        self.enabled
    }
}

/// What the offset law is told to do this tick: the controller picks it from the
/// supervisor's mode and the estimate's convergence (`law_modes`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum OffsetLawMode {
    /// Hold the anchor where it is, rate-limited only (Safe; Standby, whose reel is parked).
    #[default]
    Hold,
    /// Bring the anchor back to zero offset, acceleration-limited (Check; Detumble and
    /// Stable on an estimate that has not converged).
    Recentre,
    /// Damp the swing: the damping target, acceleration-limited (Detumble and Stable).
    Damp,
}

/// What the offset stage passes on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OffsetCommand {
    /// [m] command along the first stage axis; finite, within travel, rate-limited
    pub u_m: f32,
    /// [m] command along the second stage axis; finite, within travel, rate-limited
    pub v_m: f32,
    /// [N·m] desired damping torque on the debris, in `B2` (0 when the law is idle)
    pub torque_des_b2_n_m: Vector3<f32>,
    /// [N·m] torque the command realises at the measured tension, in `B2`
    pub torque_offset_b2_n_m: Vector3<f32>,
    /// [m/s] velocity of the anchor on the stage over the next tick (servo model from the
    /// position taken this tick), in `B2`
    pub stage_velocity_b2_m_s: Vector3<f32>,
}

/// The offset law and its command limiter (its state: the last command and step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetLaw {
    params: OffsetParams,
    /// [m] last command `(u, v)`
    cmd_m: (f32, f32),
    /// [m] last command change `(Δu, Δv)` (the acceleration limit's reference)
    step_m: (f32, f32),
    /// [m] travel in force: the configured one, or the stage's readback when smaller (a
    /// command beyond it would not be followed, and the reel feed-forward would predict
    /// motion that does not happen)
    travel_m: f32,
}

impl OffsetLaw {
    /// The law, at rest at zero offset, for its parameters.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &OffsetParams) -> OffsetLaw {
        OffsetLaw {
            params: *params,
            cmd_m: (0.0, 0.0),
            step_m: (0.0, 0.0),
            travel_m: params.travel_m,
        }
    }

    /// Back to the state of [`OffsetLaw::new`].
    pub fn reset(&mut self) {
        *self = OffsetLaw::new(&self.params);
    }

    /// The law's parameters.
    pub fn params(&self) -> &OffsetParams {
        &self.params
    }

    /// [m] the last command `(u, v)`.
    pub fn command_m(&self) -> (f32, f32) {
        self.cmd_m
    }

    /// Stage 8 of the tick: target, stuck-axis rules and limits; returns the command.
    ///
    /// The law damps ([`OffsetLawMode::Damp`]) with a direction and a tension, elsewhere
    /// the target is zero. Degraded (an acknowledged stage fault), only the axes that still
    /// move are solved for. A stuck axis is never driven: its target is where it stands,
    /// in every mode, so the command (and the reel feed-forward built on it) matches what
    /// the stage does. Safe holds the anchor where it is: with the winch or a sensor in
    /// doubt, a moving anchor would change the span the reel may not follow
    /// ([`OffsetLawMode::Hold`]). Elsewhere the
    /// command is acceleration-limited so the reel can follow the span rate it causes.
    pub fn update(
        &mut self,
        mode: OffsetLawMode,
        degraded: bool,
        m: &EstimatedMeasures,
        tension_n: Option<f32>,
        stage: &OffsetState,
    ) -> OffsetCommand {
        self.travel_m = stage
            .travel_m
            .map_or(self.params.travel_m, |t| t.min(self.params.travel_m));
        let prev = self.cmd_m;
        let active = mode == OffsetLawMode::Damp;
        let here = (stage.u_m, stage.v_m);
        let (target, tau_d) = match (active, m.e_b2, tension_n) {
            (true, Some(e), Some(t)) => {
                let (off, td) = self.target(&m.omega_rel_b2_rad_s, &e, t);
                let off = self.followable(off);
                if degraded && self.params.enabled {
                    let usable = [!stage.stuck[0], !stage.stuck[1]];
                    (self.solve_masked(&td, &e, t, usable, here), td)
                } else {
                    (off, td)
                }
            }
            _ => ((0.0, 0.0), Vector3::zeros()),
        };
        let cmd = if mode == OffsetLawMode::Hold {
            self.limit(prev, hold_stuck(stage, prev))
        } else {
            self.limit_smooth(prev, self.step_m, hold_stuck(stage, target))
        };
        self.step_m = (cmd.0 - prev.0, cmd.1 - prev.1);
        self.cmd_m = cmd;
        let e_tel = m.e_b2.unwrap_or_else(Vector3::zeros);
        OffsetCommand {
            u_m: cmd.0,
            v_m: cmd.1,
            torque_des_b2_n_m: tau_d,
            torque_offset_b2_n_m: self.offset_torque_b2_n_m(
                tension_n.unwrap_or(0.0),
                &e_tel,
                cmd.0,
                cmd.1,
            ),
            stage_velocity_b2_m_s: self.stage_velocity_b2_m_s(cmd, here),
        }
    }

    /// [m] `target` with its amplitude held to what the rate-limited stage can reverse in
    /// time at the pendulum frequency (`OffsetParams::follow_amplitude_m`).
    fn followable(&self, target: (f32, f32)) -> (f32, f32) {
        let a = self.params.follow_amplitude_m.min(self.travel_m);
        let cap = |x: f32| if x.is_finite() { x.max(-a).min(a) } else { 0.0 };
        (cap(target.0), cap(target.1))
    }

    /// [m/s] velocity of the anchor on the stage when it follows the command `cmd` from
    /// `now` (first-order servo, rate-limited), in `B2`; zero with the law disabled.
    pub fn stage_velocity_b2_m_s(&self, cmd: (f32, f32), now: (f32, f32)) -> Vector3<f32> {
        let p = &self.params;
        if !p.enabled {
            return Vector3::zeros();
        }
        let rate = |cmd: f32, now: f32| {
            ((cmd - now) / p.time_constant_s).clamp_to(-p.max_rate_m_s, p.max_rate_m_s)
        };
        p.anchor.axis_u_b2() * rate(cmd.0, now.0) + p.anchor.axis_v_b2() * rate(cmd.1, now.1)
    }

    /// [m] anchor position `p2 = a2 + u m_u + v m_v` in `B2`.
    pub fn anchor_b2_m(&self, u_m: f32, v_m: f32) -> Vector3<f32> {
        self.params.anchor.p2_b2_m(u_m, v_m)
    }

    /// [N·m] torque the offset `(u, v)` adds at tension `T` and direction `e_b2`, in `B2`.
    pub fn offset_torque_b2_n_m(
        &self,
        tension_n: f32,
        e_b2: &Vector3<f32>,
        u_m: f32,
        v_m: f32,
    ) -> Vector3<f32> {
        self.params.anchor.offset_b2_m(u_m, v_m).cross(e_b2) * tension_n
    }

    /// [N·m] desired torque `τ_d ⟂ e`: damping of the perpendicular rate, optional alignment.
    pub fn desired_torque_b2_n_m(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        e_b2: &Vector3<f32>,
    ) -> Vector3<f32> {
        let Some(e) = normalize(*e_b2) else {
            return Vector3::zeros();
        };
        let w_perp = omega_rel_b2_rad_s - e * omega_rel_b2_rad_s.dot(&e);
        let p = &self.params;
        let mut tau = -w_perp * p.damping_gain_n_m_s;
        if p.align_gain_n_m > 0.0 {
            tau += p.anchor.a2_hat_b2().cross(&e) * p.align_gain_n_m;
        }
        // Only the part ⟂ e is realisable by any tether torque.
        let tau = tau - e * tau.dot(&e);
        saturate(tau, p.torque_limit_n_m)
    }

    /// [m] unconstrained regularised least-squares offset realising `tau_d` (before limits).
    pub fn solve(
        &self,
        tau_d_b2_n_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
    ) -> (f32, f32) {
        let t = if tension_n.is_finite() {
            tension_n.max(0.0)
        } else {
            0.0
        };
        let Some(e) = normalize(*e_b2) else {
            return (0.0, 0.0);
        };
        let (cu, cv, lambda) = self.columns(&e, t);
        let a = cu.dot(&cu) + lambda;
        let b = cu.dot(&cv);
        let d = cv.dot(&cv) + lambda;
        let ru = cu.dot(tau_d_b2_n_m);
        let rv = cv.dot(tau_d_b2_n_m);
        let det = a * d - b * b;
        if !(det.is_finite() && det > 0.0) {
            return (0.0, 0.0);
        }
        let u = (d * ru - b * rv) / det;
        let v = (a * rv - b * ru) / det;
        if u.is_finite() && v.is_finite() {
            (u, v)
        } else {
            (0.0, 0.0)
        }
    }

    /// [m] like [`OffsetLaw::solve`] with only the axes in `usable`; an unusable axis stays
    /// at `held` and its (fixed) contribution is taken out of the desired torque first.
    pub fn solve_masked(
        &self,
        tau_d_b2_n_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
        usable: [bool; 2],
        held: (f32, f32),
    ) -> (f32, f32) {
        match usable {
            [true, true] => return self.solve(tau_d_b2_n_m, e_b2, tension_n),
            [false, false] => return held,
            _ => {}
        }
        let t = if tension_n.is_finite() {
            tension_n.max(0.0)
        } else {
            0.0
        };
        let Some(e) = normalize(*e_b2) else {
            return held;
        };
        let (cu, cv, lambda) = self.columns(&e, t);
        let one = |c: &Vector3<f32>, fixed: Vector3<f32>| {
            let r = c.dot(&(tau_d_b2_n_m - fixed));
            let x = r / (c.dot(c) + lambda);
            if x.is_finite() {
                x
            } else {
                0.0
            }
        };
        if usable[0] {
            (one(&cu, cv * held.1), held.1)
        } else {
            (held.0, one(&cv, cu * held.0))
        }
    }

    /// The columns `T m_u × e`, `T m_v × e` of `A` and the regularisation `λ`.
    fn columns(&self, e: &Vector3<f32>, t: f32) -> (Vector3<f32>, Vector3<f32>, f32) {
        let p = &self.params;
        let cu = p.anchor.axis_u_b2().cross(e) * t;
        let cv = p.anchor.axis_v_b2().cross(e) * t;
        // λ keeps δ bounded where a column vanishes (anchor angle near 90°) or T → 0.
        let t_reg = p.regularisation * t.max(MIN_REGULARISATION_TENSION_N);
        (cu, cv, t_reg * t_reg)
    }

    /// [m] clamp `target` to the travel and rate-limit it against `prev` (both axes).
    pub fn limit(&self, prev: (f32, f32), target: (f32, f32)) -> (f32, f32) {
        let (travel, step) = (self.travel_m, self.params.step_m);
        let lim = |p: f32, t: f32| {
            let p = if p.is_finite() {
                p.clamp_to(-travel, travel)
            } else {
                0.0
            };
            let t = if t.is_finite() {
                t.clamp_to(-travel, travel)
            } else {
                p
            };
            slew(p, t, step).clamp_to(-travel, travel)
        };
        (lim(prev.0, target.0), lim(prev.1, target.1))
    }

    /// [m] like [`OffsetLaw::limit`], and also acceleration-limited: `prev_step` is the
    /// previous tick's command change. The step toward the target is the largest that can
    /// still brake within the remaining distance.
    pub fn limit_smooth(
        &self,
        prev: (f32, f32),
        prev_step: (f32, f32),
        target: (f32, f32),
    ) -> (f32, f32) {
        let (travel, step_max, a) = (self.travel_m, self.params.step_m, self.params.step_change_m);
        let lim = |p: f32, ps: f32, t: f32| {
            let p = if p.is_finite() {
                p.clamp_to(-travel, travel)
            } else {
                0.0
            };
            let ps = if ps.is_finite() {
                ps.clamp_to(-step_max, step_max)
            } else {
                0.0
            };
            let t = if t.is_finite() {
                t.clamp_to(-travel, travel)
            } else {
                p
            };
            let d = t - p;
            // Braking curve in per-tick units: step² ≤ 2·a·|d|.
            let brake = libm::sqrtf(2.0 * a * d.abs());
            let want = d.signum() * brake.min(d.abs()).min(step_max);
            let step = want.clamp_to(ps - a, ps + a).clamp_to(-step_max, step_max);
            (p + step).clamp_to(-travel, travel)
        };
        (
            lim(prev.0, prev_step.0, target.0),
            lim(prev.1, prev_step.1, target.1),
        )
    }

    /// [m] the unlimited target offset and the desired torque (zero when disabled).
    pub fn target(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        e_b2: &Vector3<f32>,
        tension_n: f32,
    ) -> ((f32, f32), Vector3<f32>) {
        if !self.params.enabled {
            return ((0.0, 0.0), Vector3::zeros());
        }
        let tau_d = self.desired_torque_b2_n_m(omega_rel_b2_rad_s, e_b2);
        (self.solve(&tau_d, e_b2, tension_n), tau_d)
    }
}

/// [m] `target` with every stuck axis replaced by where the stage stands (fresh readback
/// only: a stale position is the last command, which is no evidence).
fn hold_stuck(stage: &OffsetState, target: (f32, f32)) -> (f32, f32) {
    (
        if stage.stuck[0] && stage.fresh {
            stage.u_m
        } else {
            target.0
        },
        if stage.stuck[1] && stage.fresh {
            stage.v_m
        } else {
            target.1
        },
    )
}
