//! Stage 2 of the tick, the sensor gate: which samples are believed, how old the last good
//! one of each device is, and the geometry taken from them (anchor position, tether
//! direction).
//!
//! A sample is *good* when its read succeeded, it is `valid`, finite, plausible (unit
//! vectors and quaternions of norm ≈ 1, values inside the bounds below) and its timestamp
//! is not more than [`FUTURE_TOLERANCE_US`] ahead of the controller clock. Only a sample
//! newer than the last good one refreshes a device. A device is *fresh* while its last good
//! sample is younger than its timeout; that single age covers read errors, invalid flags,
//! non-finite data and a stuck timestamp. Ages are counted in ticks from the sample's
//! arrival (plus its age on arrival), so a clock that stops or jumps cannot make a sample
//! look fresh. Each device has its own small gate holding its last good sample.

use crate::config::Config;
use crate::math::{normalize, quat, unit3, vec3};
use crate::plant::Anchor;
use crate::stages::time::{age_s, Tick};
use crate::types::{Inputs, ReadErrors, WriteErrors};
use nalgebra::{UnitQuaternion, Vector3};
use tst_hal::{
    ErrorKind, OffsetReading, RelativePoseSample, TensionSample, TetherDirectionSample,
    TugAttitudeSample, WinchReading,
};

/// [µs] how far a sample timestamp may lead the controller clock and still be believed.
pub const FUTURE_TOLERANCE_US: u64 = 500_000;
/// [rad/s] fastest tug body rate believed from the ADCS.
pub const MAX_TUG_RATE_RAD_S: f32 = 10.0;
/// [rad/s] fastest orbital-frame rate believed from the ADCS (any orbit: ≈ 1e-3 rad/s).
pub const MAX_ORBIT_RATE_RAD_S: f32 = 1.0;
/// [N] lowest load-cell reading believed (a few newtons below zero are bias and noise).
pub const MIN_TENSION_READING_N: f32 = -10.0;
/// [N] highest load-cell reading believed.
pub const MAX_TENSION_READING_N: f32 = 1.0e5;
/// [m] largest deployed length believed from the winch encoder.
pub const MAX_LENGTH_READING_M: f32 = 1.0e5;
/// [-] offset readbacks up to this multiple of the travel are believed (an overshooting
/// stage still reports where it is).
pub const OFFSET_READBACK_TRAVEL_FACTOR: f32 = 2.0;
/// [s] oldest pose sample the tether-direction fallback uses.
pub const MAX_POSE_DIRECTION_AGE_S: f32 = 0.5;

/// The sensor gate's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateParams {
    /// [s] tick period (ages count ticks)
    tick_s: f32,
    /// [s] tug attitude older than this is not used
    tug_timeout_s: f32,
    /// [s] tension older than this is not used
    tension_timeout_s: f32,
    /// [s] winch reading older than this is not used
    winch_timeout_s: f32,
    /// [s] offset readback older than this is not used (the last command stands in)
    offset_timeout_s: f32,
    /// [s] tether direction older than this is not used
    direction_timeout_s: f32,
    /// [-] identical consecutive load-cell samples that mean a frozen reading (0: off)
    tension_stuck_samples: u32,
    /// [m] largest offset readback believed (`OFFSET_READBACK_TRAVEL_FACTOR` × travel)
    offset_readback_limit_m: f32,
    /// [m] tether exit on the tug, from `C1`, in `B1`
    tug_exit_a1_b1_m: Vector3<f32>,
    /// [m] debris-side anchor geometry
    anchor: Anchor,
}

impl GateParams {
    pub(crate) fn of(config: &Config, anchor: Anchor) -> GateParams {
        GateParams {
            tick_s: config.tick_s,
            tug_timeout_s: config.tug_timeout_s,
            tension_timeout_s: config.tension_timeout_s,
            winch_timeout_s: config.winch_timeout_s,
            offset_timeout_s: config.offset_timeout_s,
            direction_timeout_s: config.direction_timeout_s,
            tension_stuck_samples: config.tension_stuck_samples,
            offset_readback_limit_m: OFFSET_READBACK_TRAVEL_FACTOR * config.offset_travel_m,
            tug_exit_a1_b1_m: Vector3::from(config.tug_exit_a1_b1_m),
            anchor,
        }
    }
}

/// A good tug attitude sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TugState {
    /// [µs] sample time
    pub t_us: u64,
    /// [-] tug attitude `q_NB1`
    pub q_nb1: UnitQuaternion<f32>,
    /// [rad/s] tug inertial body rate in `B1`
    pub omega_b1_rad_s: Vector3<f32>,
    /// [rad/s] rate of the orbital frame `O` relative to `N`, in `N`
    pub omega_on_n_rad_s: Vector3<f32>,
}

/// A good relative-pose sample this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseFix {
    /// [µs] image time
    pub t_us: u64,
    /// [-] debris attitude relative to the tug `q_B1B2`
    pub q_b1b2: UnitQuaternion<f32>,
    /// [m] debris position from `C1`, in `B1`
    pub r_b1_m: Vector3<f32>,
    /// [s] age of the image at this tick
    pub lag_s: f32,
    /// [-] a new image (its timestamp differs from the last good sample's)
    pub is_new: bool,
}

/// A fresh winch reading.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WinchState {
    /// [-] a new reading this tick (else the last good one, still fresh)
    pub is_new: bool,
    /// [m] deployed length
    pub length_m: f32,
    /// [m/s] reel rate readback, positive paying out
    pub rate_m_s: f32,
    /// [-] resting on the minimum-length stop
    pub at_min_stop: bool,
    /// [-] resting on the maximum-length stop
    pub at_max_stop: bool,
    /// [-] the drive reports stall, runaway or a driver fault
    pub fault: bool,
}

/// The offset stage as the controller takes it this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OffsetState {
    /// [-] the readback is fresh (else `u_m, v_m` are the last command)
    pub fresh: bool,
    /// [-] a new readback this tick
    pub is_new: bool,
    /// [m] position along the first axis: readback, or the last command when stale or not
    /// homed
    pub u_m: f32,
    /// [m] position along the second axis: readback, or the last command when stale or not
    /// homed
    pub v_m: f32,
    /// [-] axes that must not be driven: stuck flags of the last good readback (kept while
    /// it is stale), both while the stage is not homed
    pub stuck: [bool; 2],
    /// [-] the stage reports a stuck axis (fresh readback only)
    pub fault: bool,
    /// [-] the stage reports it has lost its home (fresh readback only): its position is
    /// unknown, so it is held at the last command and never driven
    pub not_homed: bool,
    /// [m] travel limit the stage reports, when believable (finite, positive)
    pub travel_m: Option<f32>,
}

/// [s] Ages of the last good sample of each device (None: never had one).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ages {
    /// [s] tug attitude
    pub tug_s: Option<f32>,
    /// [s] relative pose: the last sample the sensor delivered (read, flagged valid, a new
    /// timestamp), believable or not (acceptance is the estimator's)
    pub pose_s: Option<f32>,
    /// [s] tension
    pub tension_s: Option<f32>,
    /// [s] tether direction (sensor or pose-derived)
    pub direction_s: Option<f32>,
    /// [s] winch reading
    pub winch_s: Option<f32>,
    /// [s] offset readback
    pub offset_s: Option<f32>,
}

/// What the gate passes on: the believed measurements of this tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sensed {
    /// [-] device reads that failed this tick, and how
    pub read_errors: ReadErrors,
    /// [-] command writes of the previous tick that failed, and how
    pub write_errors: WriteErrors,
    /// [-] fresh tug attitude
    pub tug: Option<TugState>,
    /// [-] good pose sample of this tick
    pub pose: Option<PoseFix>,
    /// [-] the pose sensor delivered a sample this tick (read, flagged valid, a new
    /// timestamp), believable or not
    pub pose_delivered: bool,
    /// [N] fresh tension (negative readings count as 0)
    pub tension_n: Option<f32>,
    /// [-] the load cell repeats one value: frozen
    pub tension_stuck: bool,
    /// [-] fresh winch reading
    pub winch: Option<WinchState>,
    /// [-] offset stage position and flags
    pub offset: OffsetState,
    /// [m] anchor position `p2` from `C2` in `B2`, at the offset taken above
    pub p2_b2_m: Vector3<f32>,
    /// [-] fresh tether direction, unit vector from the debris anchor toward the tug, in `N`
    pub e_n: Option<Vector3<f32>>,
    /// [-] the direction came from the pose sensor this tick
    pub direction_from_pose: bool,
    /// [s] ages of the last good samples
    pub ages: Ages,
}

fn time_ok(now_us: u64, t_us: u64) -> bool {
    t_us <= now_us.saturating_add(FUTURE_TOLERANCE_US)
}

/// When a device's last good sample was taken and when it arrived: its age counts ticks
/// from the arrival, plus its age on arrival.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Freshness {
    /// [µs] timestamp of the last good sample (None: none yet, or forgotten on a clock step)
    t_us: Option<u64>,
    /// [-] tick of its arrival and [s] its age then (None: never had one)
    arrival: Option<(u32, f32)>,
}

impl Freshness {
    /// [-] `t_us` is newer than the last good sample (any is, after a clock step).
    fn is_newer(&self, t_us: u64) -> bool {
        self.t_us.is_none_or(|last| t_us > last)
    }

    /// Take the sample stamped `t_us` as the last good one, if it is newer; returns whether.
    #[inline(never)]
    fn refresh(&mut self, t_us: u64, tick: &Tick) -> bool {
        let newer = self.is_newer(t_us);
        if newer {
            self.t_us = Some(t_us);
            self.arrival = Some((tick.index, age_s(tick.now_us, t_us)));
        }
        newer
    }

    /// [s] age of the last good sample at `tick` (None: never had one).
    #[inline(never)]
    fn age_s(&self, tick: &Tick, tick_s: f32) -> Option<f32> {
        self.arrival
            .map(|(at, lag_s)| lag_s + tick.index.saturating_sub(at) as f32 * tick_s)
    }
}

/// [-] an age is at most `timeout_s` (None: never had a sample).
fn fresh(age_s: Option<f32>, timeout_s: f32) -> bool {
    matches!(age_s, Some(a) if a <= timeout_s)
}

/// The tug attitude's gate: the last good sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TugGate {
    seen: Freshness,
    last: Option<TugState>,
}

impl TugGate {
    fn update(&mut self, s: &TugAttitudeSample, error: Option<ErrorKind>, tick: &Tick) {
        if error.is_some()
            || !s.valid
            || !time_ok(tick.now_us, s.t_us)
            || !self.seen.is_newer(s.t_us)
        {
            return;
        }
        if let (Some(q), Some(w), Some(won)) = (
            quat(s.q_nb1),
            vec3(s.omega_b1_rad_s),
            vec3(s.omega_on_n_rad_s),
        ) {
            if w.norm() < MAX_TUG_RATE_RAD_S && won.norm() < MAX_ORBIT_RATE_RAD_S {
                self.seen.refresh(s.t_us, tick);
                self.last = Some(TugState {
                    t_us: s.t_us,
                    q_nb1: q,
                    omega_b1_rad_s: w,
                    omega_on_n_rad_s: won,
                });
            }
        }
    }
}

/// The load cell's gate: last good value and the frozen-reading detector.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TensionGate {
    seen: Freshness,
    value_n: f32,
    /// [µs] timestamp of the last sample counted by the detector (not forgotten on a
    /// clock step: it only tells new samples from repeated ones)
    last_t_us: Option<u64>,
    last_raw_n: f32,
    repeats: u32,
}

impl TensionGate {
    /// Returns whether the reading is frozen.
    fn update(
        &mut self,
        s: &TensionSample,
        error: Option<ErrorKind>,
        tick: &Tick,
        stuck_samples: u32,
    ) -> bool {
        // A live load cell always shows noise; bit-identical new samples mean a frozen
        // reading: a fault of its own (the value still feeds the overload and slack checks).
        // Not at or below zero: a slack or broken tether reads the cell's floor, exactly,
        // every sample, and that is the slack detector's business.
        if error.is_none() && self.last_t_us != Some(s.t_us) {
            self.last_t_us = Some(s.t_us);
            let same = s.tension_n.to_bits() == self.last_raw_n.to_bits();
            self.repeats = if same && s.tension_n > 0.0 {
                self.repeats.saturating_add(1)
            } else {
                0
            };
            self.last_raw_n = s.tension_n;
        }
        if error.is_none()
            && s.valid
            && s.tension_n.is_finite()
            && s.tension_n > MIN_TENSION_READING_N
            && s.tension_n < MAX_TENSION_READING_N
            && time_ok(tick.now_us, s.t_us)
            && self.seen.refresh(s.t_us, tick)
        {
            self.value_n = s.tension_n.max(0.0);
        }
        stuck_samples > 0 && self.repeats >= stuck_samples
    }
}

/// The winch encoder's gate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct WinchGate {
    seen: Freshness,
    last: WinchState,
}

impl WinchGate {
    /// Returns whether a new good reading came this tick.
    fn update(&mut self, r: &WinchReading, error: Option<ErrorKind>, tick: &Tick) -> bool {
        let good = error.is_none()
            && r.length_m.is_finite()
            && r.rate_m_s.is_finite()
            && r.length_m.abs() < MAX_LENGTH_READING_M
            && time_ok(tick.now_us, r.t_us)
            && self.seen.refresh(r.t_us, tick);
        if good {
            self.last = WinchState {
                is_new: true,
                length_m: r.length_m,
                rate_m_s: r.rate_m_s,
                at_min_stop: r.faults.at_min_stop,
                at_max_stop: r.faults.at_max_stop,
                fault: r.faults.any_fault(),
            };
        } else if error.is_none() {
            // The drive's fault flags are its state now, not the sample's: a drive whose
            // encoder keeps failing reports its last good sample's time with a driver
            // fault that must still count (the board's winch, tests/sensor_errors.rs).
            self.last.fault = r.faults.any_fault();
        }
        good
    }
}

/// The offset stage readback's gate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct OffsetGate {
    seen: Freshness,
    u_m: f32,
    v_m: f32,
    stuck: [bool; 2],
    not_homed: bool,
}

impl OffsetGate {
    /// Returns whether a new good readback came this tick.
    fn update(
        &mut self,
        r: &OffsetReading,
        error: Option<ErrorKind>,
        tick: &Tick,
        limit_m: f32,
    ) -> bool {
        let believable = |x: f32| x.is_finite() && x.abs() <= limit_m;
        let good = error.is_none()
            && believable(r.u_m)
            && believable(r.v_m)
            && time_ok(tick.now_us, r.t_us)
            && self.seen.refresh(r.t_us, tick);
        if good {
            self.u_m = r.u_m;
            self.v_m = r.v_m;
            self.stuck = [r.faults.u_stuck, r.faults.v_stuck];
            self.not_homed = r.faults.not_homed;
        }
        good
    }
}

/// The relative-pose sensor's gate: what the sensor delivers, and which of it is good.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PoseGate {
    /// the last good sample (believable, not from the future)
    good: Freshness,
    /// the last delivered sample (read, flagged valid, a timestamp other than the last)
    delivered: Freshness,
}

impl PoseGate {
    /// Returns the good sample (if any) and whether a sample was delivered this tick.
    fn update(
        &mut self,
        s: &RelativePoseSample,
        error: Option<ErrorKind>,
        tick: &Tick,
    ) -> (Option<PoseFix>, bool) {
        if error.is_some() || !s.valid {
            return (None, false);
        }
        let delivered = self.delivered.t_us != Some(s.t_us);
        if delivered {
            // delivered, whatever its content or timestamp: the stream is alive
            self.delivered.t_us = None;
            self.delivered.refresh(s.t_us, tick);
        }
        if !time_ok(tick.now_us, s.t_us) {
            return (None, delivered);
        }
        let (Some(q_b1b2), Some(r_b1_m)) = (quat(s.q_b1b2), vec3(s.r_b1_m)) else {
            return (None, delivered);
        };
        let is_new = self.good.refresh(s.t_us, tick);
        if !is_new && self.good.t_us != Some(s.t_us) {
            // older than the last good sample: out of order, not used
            return (None, delivered);
        }
        let fix = PoseFix {
            t_us: s.t_us,
            q_b1b2,
            r_b1_m,
            lag_s: age_s(tick.now_us, s.t_us),
            is_new,
        };
        (Some(fix), delivered)
    }
}

/// The tether direction's gate: the exit sensor first, the pose geometry as a fallback.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct DirectionGate {
    seen: Freshness,
    e_n: Option<Vector3<f32>>,
}

impl DirectionGate {
    /// Returns whether the direction came from the pose sensor. Needs the tug attitude:
    /// both sources measure in `B1`. `d_b1_of` gives the anchor-to-anchor vector `P1 − P2`
    /// in `B1` from a pose sample (evaluated only when the fallback is needed).
    fn update(
        &mut self,
        s: &TetherDirectionSample,
        error: Option<ErrorKind>,
        tick: &Tick,
        tug: &TugState,
        pose: Option<&PoseFix>,
        d_b1_of: impl FnOnce(&PoseFix) -> Vector3<f32>,
    ) -> bool {
        if error.is_none() && s.valid && time_ok(tick.now_us, s.t_us) {
            if let Some(u_b1) = unit3(s.u_b1) {
                // the sensor answers: its sample stands (a repeated one only ages)
                if self.seen.refresh(s.t_us, tick) {
                    self.e_n = Some(tug.q_nb1 * (-u_b1));
                }
                return false;
            }
        }
        let Some(pose) = pose.filter(|f| f.lag_s <= MAX_POSE_DIRECTION_AGE_S) else {
            return false;
        };
        match normalize(d_b1_of(pose)) {
            Some(e_b1) => {
                // the geometry of the latest image, seen from the current tug attitude
                self.e_n = Some(tug.q_nb1 * e_b1);
                self.seen.refresh(pose.t_us, tick);
                true
            }
            None => false,
        }
    }
}

/// The sensor gate: one gate per device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorGate {
    params: GateParams,
    tug: TugGate,
    tension: TensionGate,
    winch: WinchGate,
    offset: OffsetGate,
    pose: PoseGate,
    direction: DirectionGate,
}

impl SensorGate {
    /// A gate that has seen no sample.
    #[inline(never)] // start-up code: one copy, not one per caller (firmware flash)
    pub fn new(params: &GateParams) -> SensorGate {
        SensorGate {
            params: *params,
            tug: TugGate::default(),
            tension: TensionGate::default(),
            winch: WinchGate::default(),
            offset: OffsetGate::default(),
            pose: PoseGate::default(),
            direction: DirectionGate::default(),
        }
    }

    /// Back to the state of [`SensorGate::new`].
    pub fn reset(&mut self) {
        *self = SensorGate::new(&self.params);
    }

    /// Forget every sample timestamp (the clock went backwards: they mean nothing on the
    /// new clock, and the next sample of each device is taken as new). Values and ages stay:
    /// ages count ticks.
    fn forget_timestamps(&mut self) {
        self.tug.seen.t_us = None;
        self.pose.good.t_us = None;
        self.tension.seen.t_us = None;
        self.direction.seen.t_us = None;
        self.winch.seen.t_us = None;
        self.offset.seen.t_us = None;
    }

    /// Gate this tick's samples. `offset_cmd_m` is the offset commanded last tick: where
    /// the stage is taken to be while its readback is stale or it is not homed.
    pub fn update(&mut self, inputs: &Inputs, tick: &Tick, offset_cmd_m: (f32, f32)) -> Sensed {
        if tick.clock_backwards {
            self.forget_timestamps();
        }
        let (p, re) = (&self.params, inputs.read_errors);
        self.tug.update(&inputs.tug, re.tug, tick);
        let tension_stuck =
            self.tension
                .update(&inputs.tension, re.tension, tick, p.tension_stuck_samples);
        let winch_new = self.winch.update(&inputs.winch, re.winch, tick);
        let offset_new =
            self.offset
                .update(&inputs.offset, re.offset, tick, p.offset_readback_limit_m);
        let (pose, pose_delivered) = self.pose.update(&inputs.pose, re.pose, tick);
        let age = |f: &Freshness| f.age_s(tick, p.tick_s);
        let mut ages = Ages {
            tug_s: age(&self.tug.seen),
            pose_s: age(&self.pose.delivered),
            tension_s: age(&self.tension.seen),
            direction_s: None,
            winch_s: age(&self.winch.seen),
            offset_s: age(&self.offset.seen),
        };
        let tug = self.tug.last.filter(|_| fresh(ages.tug_s, p.tug_timeout_s));
        let tension_n = fresh(ages.tension_s, p.tension_timeout_s).then_some(self.tension.value_n);
        let winch = fresh(ages.winch_s, p.winch_timeout_s).then_some(WinchState {
            is_new: winch_new,
            ..self.winch.last
        });
        let offset = OffsetState {
            is_new: offset_new,
            ..self.offset_state(
                fresh(ages.offset_s, p.offset_timeout_s),
                offset_cmd_m,
                inputs.offset_travel_m,
            )
        };
        let p2_b2_m = p.anchor.p2_b2_m(offset.u_m, offset.v_m);
        let mut direction_from_pose = false;
        if let Some(tg) = &tug {
            let a1 = p.tug_exit_a1_b1_m;
            // P1 − P2 in B1: the exit minus the debris anchor the pose sensor sees
            let d_b1_of = |f: &PoseFix| a1 - f.r_b1_m - f.q_b1b2 * p2_b2_m;
            direction_from_pose = self.direction.update(
                &inputs.direction,
                re.direction,
                tick,
                tg,
                pose.as_ref(),
                d_b1_of,
            );
        }
        ages.direction_s = age(&self.direction.seen);
        let e_n = self
            .direction
            .e_n
            .filter(|_| fresh(ages.direction_s, p.direction_timeout_s));
        Sensed {
            read_errors: re,
            write_errors: inputs.last_write.errors,
            tug,
            pose,
            pose_delivered,
            tension_n,
            tension_stuck,
            winch,
            offset,
            p2_b2_m,
            e_n,
            direction_from_pose,
            ages,
        }
    }

    fn offset_state(
        &self,
        fresh: bool,
        offset_cmd_m: (f32, f32),
        travel_m: Option<f32>,
    ) -> OffsetState {
        let o = &self.offset;
        let not_homed = fresh && o.not_homed;
        // A stage that lost its home does not know where it is: it is taken to be where it
        // was last told to be, and neither axis is driven (the offset law holds an axis
        // that must not move at the position given here, in every mode).
        let (u_m, v_m) = if fresh && !not_homed {
            (o.u_m, o.v_m)
        } else {
            offset_cmd_m
        };
        OffsetState {
            fresh,
            is_new: false,
            u_m,
            v_m,
            stuck: [o.stuck[0] || not_homed, o.stuck[1] || not_homed],
            fault: fresh && (o.stuck[0] || o.stuck[1]),
            not_homed,
            travel_m: travel_m.filter(|t| t.is_finite() && *t > 0.0),
        }
    }
}
