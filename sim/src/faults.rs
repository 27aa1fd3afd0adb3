//! Fault injection, scheduled from the scenario file (`[[faults]]`): what a user fears —
//! sensor dropouts, outliers, frozen or non-finite values, biased or stuck load cells,
//! jammed or runaway winches, stuck offset axes, slack and snatch loads, a broken tether,
//! a clock that jumps back.
//!
//! Model faults set the truth model's discrete state at each control tick; sensor faults
//! rewrite the samples the simulated devices hold, after they were taken and before the
//! controller reads them. Drive faults are also reported the way a real drive's monitor
//! would: after a detection delay, in the device's fault flags.

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::devices::{Bench, DriveFaults};
use crate::model::Model;
use crate::scenario::ScenarioError;

/// Which fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// the relative-pose sensor produces no new sample
    PoseDropout,
    /// a `fraction` of pose samples are wild (random attitude, position metres off)
    PoseOutliers,
    /// the tug attitude solution stops updating (stale: old timestamp, old values)
    TugAttitudeFrozen,
    /// every float field of `sensor` becomes `value` (NaN, inf, -inf)
    NonFinite,
    /// the load cell reads `factor` times the true tension
    TensionBias,
    /// the load cell keeps reporting the value it had at the start (fresh timestamps)
    TensionStuck,
    /// the winch drum jams: the reel rate goes to zero whatever the command
    WinchStall,
    /// the winch ignores commands and runs at `rate_m_s`
    WinchRunaway,
    /// both offset axes stick where they are
    OffsetStuck,
    /// offset axis `axis` (0 = u, 1 = v) sticks where it is
    OffsetAxisDead,
    /// the tug thrust is multiplied by `factor` (0: a thrust cut, the slack event; 5: a snatch load)
    ThrustScale,
    /// the tether breaks at `start_s` (permanent)
    TetherBreak,
    /// the on-board time base jumps by `jump_s` (negative: backwards) at `start_s` (permanent)
    ClockJump,
}

/// A sensor that a non-finite fault corrupts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorName {
    /// relative pose
    Pose,
    /// load cell
    Tension,
    /// tether exit direction
    Direction,
    /// tug ADCS solution
    TugAttitude,
    /// winch readback
    Winch,
    /// offset readback
    Offset,
}

/// A non-finite value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BadValue {
    /// NaN
    Nan,
    /// +∞
    Inf,
    /// −∞
    NegInf,
}

impl BadValue {
    fn f32(self) -> f32 {
        match self {
            Self::Nan => f32::NAN,
            Self::Inf => f32::INFINITY,
            Self::NegInf => f32::NEG_INFINITY,
        }
    }
}

/// One `[[faults]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// which fault
    pub kind: FaultKind,
    /// [s] start time
    pub start_s: f64,
    /// [s] duration (absent: to the end of the run)
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// [-] fraction of samples affected (`pose-outliers`)
    #[serde(default)]
    pub fraction: Option<f64>,
    /// [-] multiplier (`tension-bias`, `thrust-scale`)
    #[serde(default)]
    pub factor: Option<f64>,
    /// [m/s] runaway reel rate (`winch-runaway`)
    #[serde(default)]
    pub rate_m_s: Option<f64>,
    /// [-] axis index (`offset-axis-dead`)
    #[serde(default)]
    pub axis: Option<u8>,
    /// which sensor (`non-finite`)
    #[serde(default)]
    pub sensor: Option<SensorName>,
    /// which value (`non-finite`)
    #[serde(default)]
    pub value: Option<BadValue>,
    /// [s] time-base jump (`clock-jump`)
    #[serde(default)]
    pub jump_s: Option<f64>,
}

impl FaultSpec {
    /// Is the fault active at `t`?
    pub fn active(&self, t: f64) -> bool {
        t + 1e-9 >= self.start_s && self.duration_s.is_none_or(|d| t + 1e-9 < self.start_s + d)
    }
}

/// Validate the `[[faults]]` entries (field-naming errors like the rest of the loader).
pub fn validate(faults: &[FaultSpec], duration_s: f64) -> Result<(), ScenarioError> {
    let err = |k: usize, f: &str, why: String| ScenarioError {
        field: format!("faults[{k}].{f}"),
        reason: why,
    };
    for (k, f) in faults.iter().enumerate() {
        if !(f.start_s.is_finite() && f.start_s >= 0.0 && f.start_s <= duration_s) {
            return Err(err(
                k,
                "start_s",
                format!("must be in [0, duration_s], got {}", f.start_s),
            ));
        }
        if let Some(d) = f.duration_s {
            if !(d.is_finite() && d > 0.0) {
                return Err(err(k, "duration_s", format!("must be > 0, got {d}")));
            }
        }
        let need = |name: &str, present: bool| {
            if present {
                Ok(())
            } else {
                Err(err(k, name, format!("required for kind {:?}", f.kind)))
            }
        };
        match f.kind {
            FaultKind::PoseOutliers => {
                need("fraction", f.fraction.is_some())?;
                let x = f.fraction.unwrap_or(0.0);
                if !(0.0..=1.0).contains(&x) {
                    return Err(err(k, "fraction", format!("must be in [0, 1], got {x}")));
                }
            }
            FaultKind::NonFinite => {
                need("sensor", f.sensor.is_some())?;
                need("value", f.value.is_some())?;
            }
            FaultKind::TensionBias | FaultKind::ThrustScale => {
                need("factor", f.factor.is_some())?;
                let x = f.factor.unwrap_or(0.0);
                if !(x.is_finite() && x >= 0.0) {
                    return Err(err(k, "factor", format!("must be finite and ≥ 0, got {x}")));
                }
            }
            FaultKind::WinchRunaway => {
                need("rate_m_s", f.rate_m_s.is_some())?;
                let x = f.rate_m_s.unwrap_or(0.0);
                if !x.is_finite() {
                    return Err(err(k, "rate_m_s", format!("must be finite, got {x}")));
                }
            }
            FaultKind::OffsetAxisDead => {
                need("axis", f.axis.is_some())?;
                if f.axis.unwrap_or(0) > 1 {
                    return Err(err(k, "axis", "must be 0 (u) or 1 (v)".into()));
                }
            }
            FaultKind::ClockJump => {
                need("jump_s", f.jump_s.is_some())?;
                let x = f.jump_s.unwrap_or(0.0);
                if !x.is_finite() {
                    return Err(err(k, "jump_s", format!("must be finite, got {x}")));
                }
            }
            FaultKind::TetherBreak if f.duration_s.is_some() => {
                return Err(err(k, "duration_s", "a tether break is permanent".into()));
            }
            _ => {}
        }
    }
    Ok(())
}

/// [s] how long a simulated drive's monitor takes to flag a stall, runaway or stuck axis.
pub const DRIVE_DETECTION_S: f64 = 0.3;

/// Applies a scenario's fault schedule to the model and the bench, tick by tick.
#[derive(Debug, Clone)]
pub struct FaultInjector {
    specs: Vec<FaultSpec>,
    rng: ChaCha8Rng,
    frozen_tug: Option<tst_hal::TugAttitudeSample>,
    frozen_pose: Option<tst_hal::RelativePoseSample>,
    frozen_tension: Option<f32>,
    last_pose_t_us: u64,
    jumped: Vec<bool>,
    stall_s: f64,
    runaway_s: f64,
    stuck_s: [f64; 2],
}

impl FaultInjector {
    /// An injector for `specs` with its own random stream from `seed`.
    pub fn new(specs: &[FaultSpec], seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(100);
        Self {
            specs: specs.to_vec(),
            rng,
            frozen_tug: None,
            frozen_pose: None,
            frozen_tension: None,
            last_pose_t_us: 0,
            jumped: vec![false; specs.len()],
            stall_s: 0.0,
            runaway_s: 0.0,
            stuck_s: [0.0; 2],
        }
    }

    /// No faults scheduled.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    fn any(&self, t: f64, kind: FaultKind) -> Option<&FaultSpec> {
        self.specs.iter().find(|s| s.kind == kind && s.active(t))
    }

    /// Set the model's discrete state for the interval starting at `t`.
    pub fn apply_model(&mut self, t: f64, model: &mut Model) {
        if self.specs.is_empty() {
            return;
        }
        let d = &mut model.discrete;
        d.winch_stalled = self.any(t, FaultKind::WinchStall).is_some();
        d.winch_runaway_m_s = self
            .any(t, FaultKind::WinchRunaway)
            .and_then(|s| s.rate_m_s);
        let all_stuck = self.any(t, FaultKind::OffsetStuck).is_some();
        let dead = self
            .specs
            .iter()
            .filter(|s| s.kind == FaultKind::OffsetAxisDead && s.active(t))
            .filter_map(|s| s.axis)
            .fold([false; 2], |mut a, i| {
                if let Some(x) = a.get_mut(usize::from(i)) {
                    *x = true;
                }
                a
            });
        d.offset_stuck = [all_stuck || dead[0], all_stuck || dead[1]];
        d.thrust_scale = self
            .specs
            .iter()
            .filter(|s| s.kind == FaultKind::ThrustScale && s.active(t))
            .filter_map(|s| s.factor)
            .product();
        if self.any(t, FaultKind::TetherBreak).is_some() && !d.tether_broken {
            d.tether_broken = true;
            d.tether_taut = false;
        }
    }

    /// Apply the clock faults before the bench samples at `t`.
    pub fn apply_clock(&mut self, t: f64, bench: &mut Bench) {
        for (i, s) in self.specs.iter().enumerate() {
            if s.kind == FaultKind::ClockJump && s.active(t) && !self.jumped[i] {
                self.jumped[i] = true;
                bench.shift_time_base(s.jump_s.unwrap_or(0.0));
            }
        }
    }

    /// Rewrite the samples the bench holds at `t` (after it sampled the truth), and raise
    /// the drives' fault flags when their monitors would. `model` gives the drive states.
    pub fn apply_sensors(&mut self, t: f64, tick_s: f64, model: &Model, bench: &mut Bench) {
        if self.specs.is_empty() {
            return;
        }
        // drive monitors
        let d = &model.discrete;
        let cmd = bench.commands;
        self.stall_s = if d.winch_stalled && cmd.reel_rate_m_s.abs() > 0.01 {
            self.stall_s + tick_s
        } else {
            0.0
        };
        self.runaway_s = if d.winch_runaway_m_s.is_some() {
            self.runaway_s + tick_s
        } else {
            0.0
        };
        for j in 0..2 {
            self.stuck_s[j] = if d.offset_stuck[j] {
                self.stuck_s[j] + tick_s
            } else {
                0.0
            };
        }
        bench.drive_faults = DriveFaults {
            winch_stalled: self.stall_s >= DRIVE_DETECTION_S,
            winch_runaway: self.runaway_s >= DRIVE_DETECTION_S,
            offset_stuck: [
                self.stuck_s[0] >= DRIVE_DETECTION_S,
                self.stuck_s[1] >= DRIVE_DETECTION_S,
            ],
        };

        let specs = self.specs.clone();
        let l = bench.latest_mut();
        // pose
        let new_pose = l.pose.t_us != self.last_pose_t_us;
        if self.any(t, FaultKind::PoseDropout).is_some() {
            if let Some(p) = self.frozen_pose {
                *l.pose = p;
            }
        } else {
            if new_pose {
                if let Some(f) = self
                    .any(t, FaultKind::PoseOutliers)
                    .and_then(|s| s.fraction)
                {
                    use rand::RngExt;
                    if self.rng.random::<f64>() < f {
                        let g = |r: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(r) };
                        let axis =
                            Vector3::new(g(&mut self.rng), g(&mut self.rng), g(&mut self.rng));
                        let q = UnitQuaternion::from_scaled_axis(
                            axis.normalize() * std::f64::consts::PI * self.rng.random::<f64>(),
                        );
                        l.pose.q_b1b2 = [q.w as f32, q.i as f32, q.j as f32, q.k as f32];
                        for c in l.pose.r_b1_m.iter_mut() {
                            *c += (5.0 * g(&mut self.rng)) as f32;
                        }
                    }
                }
            }
            self.frozen_pose = Some(*l.pose);
        }
        self.last_pose_t_us = l.pose.t_us;
        // tug attitude
        if self.any(t, FaultKind::TugAttitudeFrozen).is_some() {
            if let Some(s) = self.frozen_tug {
                *l.tug = s;
            }
        } else {
            self.frozen_tug = Some(*l.tug);
        }
        // tension
        if let Some(f) = self.any(t, FaultKind::TensionBias).and_then(|s| s.factor) {
            l.tension.tension_n *= f as f32;
        }
        if self.any(t, FaultKind::TensionStuck).is_some() {
            let v = *self.frozen_tension.get_or_insert(l.tension.tension_n);
            l.tension.tension_n = v;
        } else {
            self.frozen_tension = None;
        }
        // non-finite values
        for s in specs
            .iter()
            .filter(|s| s.kind == FaultKind::NonFinite && s.active(t))
        {
            let (Some(sensor), Some(value)) = (s.sensor, s.value) else {
                continue;
            };
            let x = value.f32();
            match sensor {
                SensorName::Pose => {
                    l.pose.q_b1b2 = [x; 4];
                    l.pose.r_b1_m = [x; 3];
                }
                SensorName::Tension => l.tension.tension_n = x,
                SensorName::Direction => l.direction.u_b1 = [x; 3],
                SensorName::TugAttitude => {
                    l.tug.q_nb1 = [x; 4];
                    l.tug.omega_b1_rad_s = [x; 3];
                    l.tug.omega_on_n_rad_s = [x; 3];
                }
                SensorName::Winch => {
                    l.winch.length_m = x;
                    l.winch.rate_m_s = x;
                }
                SensorName::Offset => {
                    l.offset.u_m = x;
                    l.offset.v_m = x;
                }
            }
        }
    }
}
