//! The SPEC §6 telemetry contract: `telemetry.csv` (one row per control tick, SI units)
//! and `summary.json`.

use std::path::Path;

use serde::{Serialize, Serializer};
use tst_controller::FaultFlags;

/// One control tick: truth (from the model state, never from the devices), controller
/// outputs, and derived measures.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Row {
    /// [s] time
    pub t: f64,
    /// [m] tug position in `N`
    pub r1_x: f64,
    /// [m]
    pub r1_y: f64,
    /// [m]
    pub r1_z: f64,
    /// [m/s] tug velocity in `N`
    pub v1_x: f64,
    /// [m/s]
    pub v1_y: f64,
    /// [m/s]
    pub v1_z: f64,
    /// [-] `q_NB1` scalar
    pub q1_w: f64,
    /// [-]
    pub q1_x: f64,
    /// [-]
    pub q1_y: f64,
    /// [-]
    pub q1_z: f64,
    /// [rad/s] tug inertial rate in `B1`
    pub w1_x: f64,
    /// [rad/s]
    pub w1_y: f64,
    /// [rad/s]
    pub w1_z: f64,
    /// [m] debris position in `N`
    pub r2_x: f64,
    /// [m]
    pub r2_y: f64,
    /// [m]
    pub r2_z: f64,
    /// [m/s] debris velocity in `N`
    pub v2_x: f64,
    /// [m/s]
    pub v2_y: f64,
    /// [m/s]
    pub v2_z: f64,
    /// [-] `q_NB2` scalar
    pub q2_w: f64,
    /// [-]
    pub q2_x: f64,
    /// [-]
    pub q2_y: f64,
    /// [-]
    pub q2_z: f64,
    /// [rad/s] debris inertial rate in `B2`
    pub w2_x: f64,
    /// [rad/s]
    pub w2_y: f64,
    /// [rad/s]
    pub w2_z: f64,
    /// [m] unstretched deployed length `l`
    pub len: f64,
    /// [m/s] `l̇`
    pub len_rate: f64,
    /// [m] offset along `M2` column 1 (debris `y`)
    pub off_u: f64,
    /// [m] offset along `M2` column 2 (debris `z`)
    pub off_v: f64,
    /// [N] tether tension
    pub tension: f64,
    /// controller mode (`hold` when no controller runs)
    pub mode: &'static str,
    /// [rad/s] estimated debris inertial rate in `B2` (NaN when no estimator runs)
    pub est_w2_x: f64,
    /// [rad/s]
    pub est_w2_y: f64,
    /// [rad/s]
    pub est_w2_z: f64,
    /// [-] estimated `q_NB2` scalar (NaN when no estimator runs)
    pub est_q2_w: f64,
    /// [-]
    pub est_q2_x: f64,
    /// [-]
    pub est_q2_y: f64,
    /// [-]
    pub est_q2_z: f64,
    /// [m/s] reel-rate command
    pub cmd_reel_rate: f64,
    /// [m] offset command `u`
    pub cmd_off_u: f64,
    /// [m] offset command `v`
    pub cmd_off_v: f64,
    /// [rad/s] true debris rate relative to `O`, perpendicular to the tether
    pub w_perp: f64,
    /// [rad/s] true debris rate relative to `O`, along the tether
    pub w_par: f64,
    /// [deg] angle between the anchor vector `p2` and the tether direction `e`
    pub anchor_angle_deg: f64,
    /// [m] anchor-to-anchor distance ρ
    pub rho: f64,
    /// [m] centre-of-mass separation
    pub separation: f64,
    /// [-] tether direction `e` (debris anchor toward tug) in `B2`
    pub e2_x: f64,
    /// [-]
    pub e2_y: f64,
    /// [-]
    pub e2_z: f64,
    /// [kg·m²] the controller's identified debris moment `J_xx` (NaN without controller)
    pub est_j_xx: f64,
    /// [kg·m²] identified `J_yy`
    pub est_j_yy: f64,
    /// [kg·m²] identified `J_zz`
    pub est_j_zz: f64,
    /// [kg·m²] 1σ of the identified `J_xx`
    pub est_j_xx_sigma: f64,
    /// [kg·m²] 1σ of the identified `J_yy`
    pub est_j_yy_sigma: f64,
    /// [kg·m²] 1σ of the identified `J_zz`
    pub est_j_zz_sigma: f64,
    /// [-] the supervisor's active faults, snake_case names joined by `+` (empty when none)
    #[serde(serialize_with = "fault_names")]
    pub faults: FaultFlags,
    /// [-] the telecommand this tick carried (kebab-case; empty when none)
    pub command: &'static str,
    /// [-] `accepted` or why it was refused (kebab-case; empty when none)
    pub command_result: &'static str,
}

/// The active faults' names joined by `+` (`tension_stale+slack`; empty when none).
pub fn joined_fault_names(f: &FaultFlags) -> String {
    f.active().collect::<Vec<_>>().join("+")
}

fn fault_names<S: Serializer>(f: &FaultFlags, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&joined_fault_names(f))
}

/// Write the rows as CSV with a header row.
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(path)?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The lumped tether at one control tick (`tether.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct TetherRow {
    /// [s] time
    pub t: f64,
    /// [N] tension of the segment at the tug (the telemetry's `tension`)
    pub tension_tug_n: f64,
    /// [N] tension of the segment at the debris
    pub tension_debris_n: f64,
    /// [N] largest segment tension
    pub tension_max_n: f64,
    /// [N] smallest segment tension
    pub tension_min_n: f64,
    /// [m] bead positions in `N`, tug to debris
    pub beads_n_m: Vec<[f64; 3]>,
}

/// Write a lumped tether's rows as `tether.csv`: `t`, the tensions of the segments at the
/// tug and the debris, the largest and smallest segment tension [N], then each bead's
/// position in `N` [m], `b1_x, b1_y, b1_z, …` from the tug toward the debris.
pub fn write_tether_csv(path: &Path, rows: &[TetherRow]) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(path)?;
    let beads = rows.first().map_or(0, |r| r.beads_n_m.len());
    let mut header: Vec<String> = [
        "t",
        "tension_tug",
        "tension_debris",
        "tension_max",
        "tension_min",
    ]
    .map(String::from)
    .to_vec();
    for k in 1..=beads {
        for c in ["x", "y", "z"] {
            header.push(format!("b{k}_{c}"));
        }
    }
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![
            r.t.to_string(),
            r.tension_tug_n.to_string(),
            r.tension_debris_n.to_string(),
            r.tension_max_n.to_string(),
            r.tension_min_n.to_string(),
        ];
        for b in &r.beads_n_m {
            rec.extend(b.iter().map(f64::to_string));
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}
