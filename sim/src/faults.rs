//! Fault injection, scheduled from the scenario file (`[[faults]]`, the [`FaultSpec`]s of
//! the schema): what a user fears — sensor dropouts, outliers, frozen or non-finite values, biased or stuck load cells,
//! jammed or runaway winches, stuck offset axes, slack and snatch loads, a broken tether,
//! a clock that jumps or stops, late pose samples, a lost offset home, a winch that ignores
//! its commands, command writes that fail.
//!
//! Model faults set the truth model's discrete state at each control tick; sensor faults
//! rewrite the samples the simulated devices hold, after they were taken and before the
//! controller reads them. Drive faults are also reported the way a real drive's monitor
//! would: after a detection delay, in the device's fault flags.

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::devices::{Bench, DriveFaults, DriveWrites};
use crate::model::Model;
use crate::scenario::schema::{DeviceName, FaultKind, FaultSpec, SensorName};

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
        if self.any(t, FaultKind::ClockFreeze).is_some() {
            bench.freeze_time_base(t);
        } else {
            bench.resume_time_base(t);
        }
    }

    /// Set, before the bench samples at `t`, how the drives treat writes and how late the
    /// pose samples taken now arrive.
    pub fn apply_devices(&mut self, t: f64, bench: &mut Bench) {
        let failing = |device: DeviceName| {
            self.specs
                .iter()
                .any(|s| s.kind == FaultKind::WriteError && s.active(t) && s.device == Some(device))
        };
        bench.drive_writes = DriveWrites {
            winch_fails: failing(DeviceName::Winch),
            offset_fails: failing(DeviceName::Offset),
            winch_ignores: self.any(t, FaultKind::WinchIgnoresCommands).is_some(),
        };
        bench.pose_extra_latency_s = self
            .specs
            .iter()
            .filter(|s| s.kind == FaultKind::PoseLag && s.active(t))
            .filter_map(|s| s.latency_s)
            .sum();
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
            offset_not_homed: self.any(t, FaultKind::OffsetNotHomed).is_some(),
        };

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
        for s in self
            .specs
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
