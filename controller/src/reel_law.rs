//! Reel law: the winch as a tension servo that damps the tether axial mode, modulates the
//! tension to drain rotational energy through the fixed-anchor torque, and keeps the tether
//! away from slack, overload and the hard stops.
//!
//! `l̇_cmd = k_P (T_f − T_ref) + k_I ∫_leaky (T_f − T_ref) − k_L (l − l_ref)`, gains scheduled
//! on the axial stiffness `k = EA/l`: `k_P = 2ζ/√(k m*)`, `k_I = β/m*`.
//! `T_ref = clamp(T_base + ΔT)`, `ΔT = −k_E ω_rel·(p2 × e)`. Derivation and the stability
//! check with the 10 Hz tick and the winch lag: `docs/controller.md` §3.

use crate::config::Config;
use nalgebra::Vector3;

use crate::math::slew;

/// Reel law parameters and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReelLaw {
    tick_s: f32,
    ea_n: f32,
    reduced_mass_kg: f32,
    zeta: f32,
    beta: f32,
    leak_s: f32,
    filter_s: f32,
    energy_gain_n_s_m: f32,
    ref_min_n: f32,
    ref_max_n: f32,
    ref_rate_n_s: f32,
    nominal_tension_n: f32,
    base_tc_s: f32,
    length_hold_per_s: f32,
    overload_n: f32,
    overload_gain: f32,
    slack_n: f32,
    slack_rate_m_s: f32,
    max_rate_m_s: f32,
    max_accel_m_s2: f32,
    min_length_m: f32,
    max_length_m: f32,
    stop_margin_m: f32,
    state: ReelState,
}

/// Internal state of the tension loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ReelState {
    primed: bool,
    tension_filt_n: f32,
    integral_n_s: f32,
    base_tension_n: f32,
    tension_ref_n: f32,
    length_ref_m: f32,
}

/// Reference and intermediate values of one reel-law evaluation (for telemetry).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReelTerms {
    /// [N] filtered tension
    pub tension_filtered_n: f32,
    /// [N] tension reference
    pub tension_ref_n: f32,
    /// [N] tension modulation after clamping
    pub modulation_n: f32,
    /// [m/s] desired rate before envelope and limits
    pub desired_rate_m_s: f32,
}

impl ReelLaw {
    /// The law for a (validated) configuration.
    pub fn new(config: &Config) -> ReelLaw {
        ReelLaw {
            tick_s: config.tick_s,
            ea_n: config.tether_ea_n,
            reduced_mass_kg: config.reduced_mass_kg(),
            zeta: config.reel_damping_ratio,
            beta: config.reel_integral_ratio,
            leak_s: config.reel_integral_leak_s,
            filter_s: config.reel_tension_filter_s,
            energy_gain_n_s_m: config.reel_energy_gain_n_s_m,
            // A weak tow (low thrust) has a low mean tension: the floors scale down with it
            // so the modulation keeps room below the mean and the slack guard does not
            // fire on ordinary swings.
            ref_min_n: config
                .reel_tension_ref_min_n
                .min(0.75 * config.nominal_tension_n())
                .max(config.tension_min_n),
            ref_max_n: config.reel_tension_ref_max_n,
            ref_rate_n_s: config.reel_tension_ref_rate_n_s,
            nominal_tension_n: config.nominal_tension_n(),
            base_tc_s: config.reel_base_tension_time_constant_s,
            length_hold_per_s: config.reel_length_hold_gain_per_s,
            overload_n: config.reel_overload_fraction * config.tension_working_limit_n,
            overload_gain: config.reel_overload_gain_m_s_n,
            slack_n: config
                .reel_slack_tension_n
                .min(0.5 * config.nominal_tension_n())
                .max(config.tension_min_n),
            slack_rate_m_s: config.reel_slack_rate_m_s,
            max_rate_m_s: config.winch_max_rate_m_s,
            max_accel_m_s2: config.winch_max_accel_m_s2,
            min_length_m: config.winch_min_length_m,
            max_length_m: config.winch_max_length_m,
            stop_margin_m: config.winch_stop_margin_m,
            state: ReelState::default(),
        }
    }

    /// Forget the loop state; the next call re-primes filter, base tension and length hold.
    pub fn reset(&mut self) {
        self.state = ReelState::default();
    }

    /// [m/s / N] proportional gain `2ζ/√(k m*)` at deployed length `l`.
    pub fn proportional_gain(&self, length_m: f32) -> f32 {
        let k = self.stiffness(length_m);
        let km = k * self.reduced_mass_kg;
        if km > 0.0 {
            2.0 * self.zeta / libm::sqrtf(km)
        } else {
            0.0
        }
    }

    /// [m/s / (N·s)] integral gain `β/m*`.
    pub fn integral_gain(&self) -> f32 {
        if self.reduced_mass_kg > 0.0 {
            self.beta / self.reduced_mass_kg
        } else {
            0.0
        }
    }

    fn stiffness(&self, length_m: f32) -> f32 {
        let l = if length_m.is_finite() {
            length_m.clamp(self.min_length_m, self.max_length_m)
        } else {
            self.min_length_m
        };
        self.ea_n / l
    }

    /// [N] unclamped tension modulation `ΔT = −k_E ω_rel·(p2 × e)`.
    pub fn modulation_n(
        &self,
        omega_rel_b2_rad_s: &Vector3<f32>,
        p2_b2_m: &Vector3<f32>,
        e_b2: &Vector3<f32>,
    ) -> f32 {
        let dt = -self.energy_gain_n_s_m * omega_rel_b2_rad_s.dot(&p2_b2_m.cross(e_b2));
        if dt.is_finite() {
            dt
        } else {
            0.0
        }
    }

    /// [m/s] desired rate from the tension loop (before the stop envelope and limits).
    ///
    /// `tension_n` None (unusable) holds zero and freezes the loop. `modulation_n` is the
    /// requested `ΔT` (0 in Check).
    /// `feedforward_m_s` is the predicted span rate the controller itself causes (the
    /// offset stage moving the anchor along the tether); the reel follows it so the stiff
    /// tether does not turn it into a tension step.
    pub fn desired_rate(
        &mut self,
        tension_n: Option<f32>,
        length_m: Option<f32>,
        modulation_n: f32,
        feedforward_m_s: f32,
    ) -> (f32, ReelTerms) {
        let dt = self.tick_s;
        let Some(t_meas) = tension_n.filter(|t| t.is_finite()) else {
            return (0.0, self.terms(0.0, 0.0, 0.0));
        };
        let t_meas = t_meas.clamp(0.0, 1.0e4);
        let length = length_m.filter(|l| l.is_finite());
        if !self.state.primed {
            let base = self.nominal_tension_n.clamp(self.ref_min_n, self.ref_max_n);
            self.state = ReelState {
                primed: true,
                tension_filt_n: t_meas,
                integral_n_s: 0.0,
                base_tension_n: base,
                tension_ref_n: base,
                length_ref_m: length.unwrap_or(0.5 * (self.min_length_m + self.max_length_m)),
            };
        }
        let s = &mut self.state;
        let alpha = dt / (self.filter_s + dt);
        s.tension_filt_n += alpha * (t_meas - s.tension_filt_n);
        let tf = s.tension_filt_n;
        // The mean tension is set by the thrust, not by the reel: track it slowly so the
        // integrator sees only the modulation and does not wind the tether onto a stop.
        s.base_tension_n += dt / (self.base_tc_s + dt) * (tf - s.base_tension_n);
        s.base_tension_n = s.base_tension_n.clamp(self.ref_min_n, self.ref_max_n);
        let dtm = if modulation_n.is_finite() {
            modulation_n
        } else {
            0.0
        };
        let t_target = (s.base_tension_n + dtm).clamp(self.ref_min_n, self.ref_max_n);
        let t_ref = slew(s.tension_ref_n, t_target, self.ref_rate_n_s * dt)
            .clamp(self.ref_min_n, self.ref_max_n);
        s.tension_ref_n = t_ref;
        let dtm = t_ref - s.base_tension_n;
        let err = tf - t_ref;

        let l_now = length.unwrap_or(s.length_ref_m);
        let kp = {
            let k = self.ea_n / l_now.clamp(self.min_length_m, self.max_length_m);
            let km = k * self.reduced_mass_kg;
            if km > 0.0 {
                2.0 * self.zeta / libm::sqrtf(km)
            } else {
                0.0
            }
        };
        let ki = if self.reduced_mass_kg > 0.0 {
            self.beta / self.reduced_mass_kg
        } else {
            0.0
        };
        let slack = tf < self.slack_n;
        let overload = tf > self.overload_n;
        if !slack && !overload {
            s.integral_n_s += dt * (err - s.integral_n_s / self.leak_s);
        }
        // Anti-windup: the integral alone may ask for at most half the winch rate.
        if ki > 0.0 {
            let lim = 0.5 * self.max_rate_m_s / ki;
            s.integral_n_s = s.integral_n_s.clamp(-lim, lim);
        }
        if !s.integral_n_s.is_finite() {
            s.integral_n_s = 0.0;
        }
        let ff = if feedforward_m_s.is_finite() {
            feedforward_m_s.clamp(-self.max_rate_m_s, self.max_rate_m_s)
        } else {
            0.0
        };
        let mut rate =
            kp * err + ki * s.integral_n_s - self.length_hold_per_s * (l_now - s.length_ref_m) + ff;
        if overload {
            // Shed load: pay out, harder the closer to the working limit.
            rate = rate.max(0.0) + self.overload_gain * (tf - self.overload_n);
        }
        if slack {
            rate = rate.min(-self.slack_rate_m_s);
        }
        let rate = if rate.is_finite() { rate } else { 0.0 };
        (rate, self.terms(t_ref, dtm, rate))
    }

    fn terms(&self, t_ref: f32, dtm: f32, rate: f32) -> ReelTerms {
        ReelTerms {
            tension_filtered_n: self.state.tension_filt_n,
            tension_ref_n: t_ref,
            modulation_n: dtm,
            desired_rate_m_s: rate,
        }
    }

    /// [m/s] rate in Safe: zero, except paying out to shed an overload.
    pub fn safe_rate(&self, tension_n: Option<f32>) -> f32 {
        match tension_n {
            Some(t) if t.is_finite() && t > self.overload_n => {
                (self.overload_gain * (t - self.overload_n)).min(self.max_rate_m_s)
            }
            _ => 0.0,
        }
    }

    /// [m/s] final command: stop envelope, rate limit, acceleration limit against `prev`.
    ///
    /// Inside the stop margin the command never points toward the stop; that rule
    /// outranks the acceleration limit (the drive ramps a step anyway).
    pub fn limit(
        &self,
        prev_m_s: f32,
        target_m_s: f32,
        length_m: Option<f32>,
        at_min_stop: bool,
        at_max_stop: bool,
    ) -> f32 {
        let vmax = self.max_rate_m_s;
        let prev = if prev_m_s.is_finite() {
            prev_m_s.clamp(-vmax, vmax)
        } else {
            0.0
        };
        let mut t = if target_m_s.is_finite() {
            target_m_s.clamp(-vmax, vmax)
        } else {
            0.0
        };
        let length = length_m.filter(|l| l.is_finite());
        // Braking envelope: with 80 % of the acceleration the drum stops before the margin.
        let a_brake = 0.8 * self.max_accel_m_s2;
        let mut near_min = at_min_stop;
        let mut near_max = at_max_stop;
        if let Some(l) = length {
            let d_min = l - (self.min_length_m + self.stop_margin_m);
            let d_max = (self.max_length_m - self.stop_margin_m) - l;
            let v_in = libm::sqrtf(2.0 * a_brake * d_min.max(0.0));
            let v_out = libm::sqrtf(2.0 * a_brake * d_max.max(0.0));
            t = t.clamp(-v_in.min(vmax), v_out.min(vmax));
            near_min |= d_min <= 0.0;
            near_max |= d_max <= 0.0;
        }
        if at_min_stop {
            t = t.max(0.0);
        }
        if at_max_stop {
            t = t.min(0.0);
        }
        let mut cmd = slew(prev, t, self.max_accel_m_s2 * self.tick_s);
        if near_min {
            cmd = cmd.max(0.0);
        }
        if near_max {
            cmd = cmd.min(0.0);
        }
        if cmd.is_finite() {
            cmd.clamp(-vmax, vmax)
        } else {
            0.0
        }
    }
}
