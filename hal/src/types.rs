//! Plain message structs exchanged with the devices.
//!
//! Every field names its frame and unit; every doc comment starts with the unit.
//! Quaternions are `[w, x, y, z]` (Hamilton, scalar first); `q_ab` maps `b` vectors to `a`.

use serde::{Deserialize, Serialize};

/// Fault flags reported by the winch drive.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WinchFaults {
    /// [-] the drum does not follow the rate command (stall, jam, brake stuck)
    pub stalled: bool,
    /// [-] the drum turns without or against the command (runaway)
    pub runaway: bool,
    /// [-] resting on the minimum-length hard stop
    pub at_min_stop: bool,
    /// [-] resting on the maximum-length hard stop
    pub at_max_stop: bool,
    /// [-] motor driver fault (over-current, over-temperature, encoder lost)
    pub driver_fault: bool,
}

impl WinchFaults {
    /// [-] true when any flag that makes the winch unusable is raised (stops are not faults).
    pub fn any_fault(&self) -> bool {
        self.stalled || self.runaway || self.driver_fault
    }
}

/// Winch readback.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WinchReading {
    /// [µs] time of the sample
    pub t_us: u64,
    /// [m] deployed (unstretched) tether length
    pub length_m: f32,
    /// [m/s] reel rate, positive paying out
    pub rate_m_s: f32,
    /// [-] fault flags
    pub faults: WinchFaults,
}

/// Limits of a winch drive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WinchLimits {
    /// [m/s] maximum reel rate magnitude
    pub max_rate_m_s: f32,
    /// [m/s²] maximum reel acceleration magnitude
    pub max_accel_m_s2: f32,
    /// [m] minimum deployed length (hard stop)
    pub min_length_m: f32,
    /// [m] maximum deployed length (hard stop)
    pub max_length_m: f32,
}

/// Fault flags reported by the offset stage, one per axis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OffsetFaults {
    /// [-] `u` axis does not follow its command
    pub u_stuck: bool,
    /// [-] `v` axis does not follow its command
    pub v_stuck: bool,
    /// [-] the stage has not been homed; positions are not trustworthy
    pub not_homed: bool,
}

impl OffsetFaults {
    /// [-] true when any flag is raised.
    pub fn any_fault(&self) -> bool {
        self.u_stuck || self.v_stuck || self.not_homed
    }
}

/// Offset stage readback.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct OffsetReading {
    /// [µs] time of the sample
    pub t_us: u64,
    /// [m] anchor position along the first stage axis (`M2` column 1, debris `y`)
    pub u_m: f32,
    /// [m] anchor position along the second stage axis (`M2` column 2, debris `z`)
    pub v_m: f32,
    /// [-] fault flags
    pub faults: OffsetFaults,
}

/// Limits of the offset stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OffsetLimits {
    /// [m] travel limit per axis, `|u|, |v| <= travel_m`
    pub travel_m: f32,
    /// [m/s] rate limit per axis
    pub max_rate_m_s: f32,
}

/// Tether tension from the load cell.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TensionSample {
    /// [µs] time of the sample
    pub t_us: u64,
    /// [N] tether tension (zero when slack)
    pub tension_n: f32,
    /// [-] the sensor vouches for the value
    pub valid: bool,
}

/// Tether direction where it leaves the tug.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TetherDirectionSample {
    /// [µs] time of the sample
    pub t_us: u64,
    /// [-] unit vector in `B1` from the tug exit along the tether toward the debris
    pub u_b1: [f32; 3],
    /// [-] the sensor vouches for the value (false e.g. when the tether is slack)
    pub valid: bool,
}

/// Tug attitude and navigation data from the tug's ADCS.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TugAttitudeSample {
    /// [µs] time of the sample
    pub t_us: u64,
    /// [-] tug attitude `q_NB1`
    pub q_nb1: [f32; 4],
    /// [rad/s] tug inertial angular rate in `B1`
    pub omega_b1_rad_s: [f32; 3],
    /// [rad/s] angular velocity of the orbital frame `O` relative to `N`, in `N`
    pub omega_on_n_rad_s: [f32; 3],
    /// [-] the ADCS vouches for the values
    pub valid: bool,
}

/// Pose of the debris relative to the tug from the relative-pose sensor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RelativePoseSample {
    /// [µs] time the image (or scan) was taken
    pub t_us: u64,
    /// [-] debris attitude relative to the tug `q_B1B2`
    pub q_b1b2: [f32; 4],
    /// [m] debris centre of mass relative to the tug centre of mass, in `B1`
    pub r_b1_m: [f32; 3],
    /// [-] the sensor produced a solution for this sample
    pub valid: bool,
}
