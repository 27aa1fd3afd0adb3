//! Stage 5 of the tick, actuator tracking: the winch rate and the offset position that the
//! commands the devices hold give through their known dynamics, against the readbacks.
//!
//! The models are the drives of SPEC §3: the winch rate loop
//! `l̈ = clamp((l̇_cmd − l̇)/τ_w, ±a_w)` and the offset servo
//! `δ̇ = clamp((δ_cmd − δ)/τ_off, ±v_off)`, each solved exactly over the tick with its
//! command held. They run on the command each device *holds*: the one written last tick,
//! or the one before if that write failed (or what the host reports it wrote, after the
//! device's own limits). A model is synchronised on its readback whenever there is nothing
//! to compare (no new readback, a device fault flag, a drum on a stop, a stage that lost
//! its home), so a residual is always one of a device that answers and claims to be fine.
//! The supervisor turns a residual held beyond its threshold into `winch_tracking` or
//! `offset_tracking`.

use crate::config::Config;
use crate::stages::gate::Sensed;
use crate::types::WriteReport;

/// [-] the servo solution evaluates `e^{−x}` on arguments halved down to at most this
/// (then squared back up), where its Padé (2,2) form is within 1e-8 of the exact value
/// (each squaring doubles the relative error: within 1e-5 up to `x = 4`).
const DECAY_ARGUMENT_MAX: f32 = 0.125;
/// [-] beyond this argument `e^{−x}` is below the smallest `f32` (it is 0).
const DECAY_ZERO_BEYOND: f32 = 104.0;

/// The tracking monitor's parameters: the actuators' known dynamics and the thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingParams {
    /// [s] winch rate-loop time constant `τ_w`
    winch_tau_s: f32,
    /// [m/s²] winch acceleration limit `a_w`
    winch_max_accel_m_s2: f32,
    /// [m/s] winch rate limit
    winch_max_rate_m_s: f32,
    /// [m/s] winch rate residual beyond which the drive counts as not tracking
    winch_error_m_s: f32,
    /// [s] offset servo time constant `τ_off`
    offset_tau_s: f32,
    /// [m/s] offset rate limit `v_off`
    offset_max_rate_m_s: f32,
    /// [m] offset travel per axis
    offset_travel_m: f32,
    /// [m] offset position residual beyond which the stage counts as not tracking
    offset_error_m: f32,
    /// [-] the offset stage is in use
    offset_enabled: bool,
}

impl TrackingParams {
    pub(crate) fn of(c: &Config) -> TrackingParams {
        TrackingParams {
            winch_tau_s: c.winch_time_constant_s,
            winch_max_accel_m_s2: c.winch_max_accel_m_s2,
            winch_max_rate_m_s: c.winch_max_rate_m_s,
            winch_error_m_s: c.winch_tracking_error_m_s,
            offset_tau_s: c.offset_time_constant_s,
            offset_max_rate_m_s: c.offset_max_rate_m_s,
            offset_travel_m: c.offset_travel_m,
            offset_error_m: c.offset_tracking_error_m,
            offset_enabled: c.offset_enabled,
        }
    }
}

/// What the tracking stage passes on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tracking {
    /// [m/s] winch rate readback minus the model (0 when there is nothing to compare)
    pub winch_residual_m_s: f32,
    /// [m] largest offset readback minus the model over both axes, in magnitude (0 when
    /// there is nothing to compare)
    pub offset_residual_m: f32,
    /// [-] the winch residual is beyond its threshold this tick
    pub winch_off: bool,
    /// [-] the offset residual is beyond its threshold this tick
    pub offset_off: bool,
}

/// The actuator models and the commands the devices hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorMonitor {
    params: TrackingParams,
    /// [m/s, m, m] the last commands: reel rate, offset `u`, `v`
    commanded: [f32; 3],
    /// [m/s, m, m] the commands the devices hold
    held: [f32; 3],
    /// [m/s] modelled drum rate (None: to be synchronised on the readback)
    winch_m_s: Option<f32>,
    /// [m] modelled stage position `(u, v)` (None: to be synchronised on the readback)
    offset_m: Option<(f32, f32)>,
}

impl ActuatorMonitor {
    /// A monitor with both devices at rest, holding zero commands.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &TrackingParams) -> ActuatorMonitor {
        ActuatorMonitor {
            params: *params,
            commanded: [0.0; 3],
            held: [0.0; 3],
            winch_m_s: None,
            offset_m: None,
        }
    }

    /// Back to the state of [`ActuatorMonitor::new`].
    pub fn reset(&mut self) {
        *self = ActuatorMonitor::new(&self.params);
    }

    /// [m/s, m, m] the commands the devices are taken to hold: reel rate, offset `u`, `v`.
    pub fn held(&self) -> [f32; 3] {
        self.held
    }

    /// Remember this tick's commands (the devices hold them from the next tick on, unless
    /// the write fails).
    pub fn commanded(&mut self, reel_rate_m_s: f32, offset_m: (f32, f32)) {
        self.commanded = [reel_rate_m_s, offset_m.0, offset_m.1];
    }

    /// Stage 5 of the tick: advance the models over `dt_s` on the held commands and
    /// compare them with this tick's readbacks.
    ///
    /// ```
    /// use tst_controller::{ActuatorMonitor, Config, Params, Sensed, WriteReport};
    /// use tst_controller::gate::WinchState;
    /// let p = Params::new(&Config::scenario_of_record())?;
    /// let mut m = ActuatorMonitor::new(p.tracking());
    /// let drum = |rate_m_s| Sensed {
    ///     winch: Some(WinchState { is_new: true, rate_m_s, ..WinchState::default() }),
    ///     ..Sensed::default()
    /// };
    /// m.update(0.1, &WriteReport::default(), &drum(0.0)); // synchronised at rest
    /// m.commanded(0.1, (0.0, 0.0));
    /// // the drum should be at 0.1 (1 − e^{−0.5}) = 0.039 m/s; it has not moved
    /// let t = m.update(0.1, &WriteReport::default(), &drum(0.0));
    /// assert!((t.winch_residual_m_s + 0.0393).abs() < 1e-4 && t.winch_off);
    /// # Ok::<(), tst_hal::FieldError>(())
    /// ```
    pub fn update(&mut self, dt_s: f32, last_write: &WriteReport, sensed: &Sensed) -> Tracking {
        self.held = if last_write.held_known {
            [
                last_write.reel_rate_m_s,
                last_write.offset_u_m,
                last_write.offset_v_m,
            ]
        } else {
            let e = &last_write.errors;
            let [reel, u, v] = self.commanded;
            let [held_reel, held_u, held_v] = self.held;
            let reel = if e.winch.is_some() { held_reel } else { reel };
            let (u, v) = if e.offset.is_some() {
                (held_u, held_v)
            } else {
                (u, v)
            };
            [reel, u, v]
        };
        let p = self.params;
        let dt = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        let mut out = Tracking::default();
        // the winch: a new reading of a drive that reports no fault and is off its stops
        match sensed.winch.filter(|w| {
            w.is_new && !w.fault && !w.at_min_stop && !w.at_max_stop && w.rate_m_s.is_finite()
        }) {
            Some(w) => {
                let cmd = clamp_finite(self.held[0], p.winch_max_rate_m_s);
                let model = match self.winch_m_s {
                    Some(m) => servo_step(m, cmd, p.winch_tau_s, p.winch_max_accel_m_s2, dt),
                    None => w.rate_m_s,
                };
                out.winch_residual_m_s = w.rate_m_s - model;
                out.winch_off = beyond(out.winch_residual_m_s.abs(), p.winch_error_m_s);
                self.winch_m_s = Some(model);
            }
            None => self.winch_m_s = None,
        }
        // the offset stage: a new readback of a homed stage with no stuck axis
        let o = &sensed.offset;
        if p.offset_enabled && o.fresh && o.is_new && !o.fault && !o.not_homed {
            let step = |x: f32, cmd: f32| {
                let cmd = clamp_finite(cmd, p.offset_travel_m);
                servo_step(x, cmd, p.offset_tau_s, p.offset_max_rate_m_s, dt)
            };
            let model = match self.offset_m {
                Some((u, v)) => (step(u, self.held[1]), step(v, self.held[2])),
                None => (o.u_m, o.v_m),
            };
            out.offset_residual_m = (o.u_m - model.0).abs().max((o.v_m - model.1).abs());
            out.offset_off = beyond(out.offset_residual_m, p.offset_error_m);
            self.offset_m = Some(model);
        } else {
            self.offset_m = None;
        }
        out
    }
}

/// [-] `x` is beyond `limit`, or not a number.
fn beyond(x: f32, limit: f32) -> bool {
    x.is_nan() || x > limit
}

/// `x` within `±limit`; 0 when not a number.
fn clamp_finite(x: f32, limit: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.max(-limit).min(limit)
    }
}

/// `x` after `dt` of `ẋ = clamp((cmd − x)/τ, ±v)` with `cmd` held: a ramp at `±v` while
/// `|cmd − x| > vτ`, then the exponential approach.
#[inline(never)]
fn servo_step(x: f32, cmd: f32, tau: f32, v: f32, dt: f32) -> f32 {
    let e = cmd - x;
    let linear = v * tau;
    let beyond = e.abs() - linear;
    let (x, t_left) = if beyond > 0.0 {
        let t_ramp = beyond / v;
        if t_ramp >= dt {
            return x + v.copysign(e) * dt;
        }
        (cmd - linear.copysign(e), dt - t_ramp)
    } else {
        (x, dt)
    };
    cmd - (cmd - x) * decay(t_left / tau)
}

/// [-] `e^{−x}` for `x ≥ 0`: halved until at most [`DECAY_ARGUMENT_MAX`], the Padé (2,2)
/// form there, squared back. In `f32` only (`libm::expf` computes in `f64`, which the M4F
/// does in software).
fn decay(x: f32) -> f32 {
    if x.is_nan() || x <= 0.0 {
        return 1.0;
    }
    if x > DECAY_ZERO_BEYOND {
        return 0.0;
    }
    // at most ten halvings from DECAY_ZERO_BEYOND
    let (mut y, mut halvings) = (x, 0);
    while y > DECAY_ARGUMENT_MAX {
        y *= 0.5;
        halvings += 1;
    }
    let y2 = y * y / 12.0;
    let mut d = (1.0 - 0.5 * y + y2) / (1.0 + 0.5 * y + y2);
    for _ in 0..halvings {
        d *= d;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::{decay, servo_step};

    #[test]
    fn the_decay_is_the_exponential_within_1e_5_relative_and_1e_6_absolute() {
        for i in 0..400 {
            let x = i as f32 * 0.05;
            let (d, exact) = (decay(x) as f64, (-(x as f64)).exp());
            assert!((d - exact).abs() <= 1.0e-6, "{x}: {d} vs {exact}");
            if x <= 4.0 {
                assert!((d - exact).abs() <= 1.0e-5 * exact, "{x}: {d} vs {exact}");
            }
        }
        assert_eq!(decay(0.0), 1.0);
        assert_eq!(decay(f32::NAN), 1.0);
        assert!(decay(1.0e30) < 1.0e-30);
    }

    #[test]
    fn the_servo_step_matches_a_fine_euler_integration() {
        for (x0, cmd) in [(0.0f32, 0.5f32), (0.3, -0.4), (0.1, 0.12), (-0.2, -0.2)] {
            let (tau, v, dt) = (0.5f32, 0.1f32, 0.1f32);
            let mut x = x0 as f64;
            for _ in 0..100_000 {
                let r = ((cmd as f64 - x) / tau as f64).clamp(-v as f64, v as f64);
                x += r * (dt as f64 / 100_000.0);
            }
            let step = servo_step(x0, cmd, tau, v, dt);
            assert!(
                (step as f64 - x).abs() < 2.0e-6,
                "{x0} → {cmd}: {step} vs {x}"
            );
        }
    }
}
