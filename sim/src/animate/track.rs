//! The telemetry of a run read back, each row turned into the poses of the bodies and the
//! tether attachments in the orbital frame `O` of the system centre of mass.

use std::path::Path;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::error::AnimateError;
use super::scene::Scene;

/// The columns of `telemetry.csv` the drawing reads (SPEC §6); the others are ignored.
#[derive(Debug, Deserialize)]
struct CsvRow {
    t: f64,
    r1_x: f64,
    r1_y: f64,
    r1_z: f64,
    v1_x: f64,
    v1_y: f64,
    v1_z: f64,
    q1_w: f64,
    q1_x: f64,
    q1_y: f64,
    q1_z: f64,
    r2_x: f64,
    r2_y: f64,
    r2_z: f64,
    v2_x: f64,
    v2_y: f64,
    v2_z: f64,
    q2_w: f64,
    q2_x: f64,
    q2_y: f64,
    q2_z: f64,
    len: f64,
    off_u: f64,
    off_v: f64,
    tension: f64,
    mode: String,
    w_perp: f64,
    w_par: f64,
    anchor_angle_deg: f64,
}

/// A rigid body's pose in `O`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// [m] centre of mass in `O`, relative to the system centre of mass
    pub r_o_m: Vector3<f64>,
    /// [-] rotation `R_OB`: body vectors into `O`
    pub r_ob: Matrix3<f64>,
}

/// One telemetry row as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// [s] time
    pub t_s: f64,
    /// tug (`B1`)
    pub tug: Pose,
    /// debris (`B2`)
    pub debris: Pose,
    /// [m] tug tether attachment `P1` in `O`, relative to the system centre of mass
    pub p1_o_m: Vector3<f64>,
    /// [m] debris tether attachment `P2 = C2 + R_OB2 (a2 + M2 δ)` in `O`, relative to the
    /// system centre of mass
    pub p2_o_m: Vector3<f64>,
    /// [m] offset `δ = (off_u, off_v)`
    pub offset_m: [f64; 2],
    /// [m] unstretched deployed length
    pub len_m: f64,
    /// [N] tension
    pub tension_n: f64,
    /// [deg/s] debris rate relative to `O` perpendicular to the tether
    pub w_perp_deg_s: f64,
    /// [deg/s] debris rate relative to `O` along the tether
    pub w_par_deg_s: f64,
    /// [deg] angle between `p2` and the tether direction
    pub anchor_angle_deg: f64,
    /// controller mode
    pub mode: String,
    /// [m] a lumped tether's beads in `O`, relative to the system centre of mass, tug to
    /// debris (empty for a massless tether or a run without `tether.csv`)
    pub beads_o_m: Vec<Vector3<f64>>,
    /// [m] the system centre of mass in `N`
    r_cm_n_m: Vector3<f64>,
    /// [-] `R_ON` at this row
    r_on: Matrix3<f64>,
}

/// [-] `R_ON` (rows: `x_O, y_O, z_O` in `N`) of the orbital frame of a centre of mass at
/// `r_n_m` moving at `v_n_m_s`: `x` radial, `z` along `r × v`, `y = z × x` (SPEC §2).
/// `None` when undefined (no orbit, or `r ∥ v`).
pub fn orbital_frame(r_n_m: &Vector3<f64>, v_n_m_s: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let h = r_n_m.cross(v_n_m_s);
    let (rn, hn) = (r_n_m.norm(), h.norm());
    if !(rn > 0.0 && hn > 1e-12 * rn * v_n_m_s.norm()) {
        return None;
    }
    let x = r_n_m / rn;
    let z = h / hn;
    let y = z.cross(&x);
    Some(Matrix3::from_rows(&[
        x.transpose(),
        y.transpose(),
        z.transpose(),
    ]))
}

/// Every row of a run, as drawn.
#[derive(Debug, Clone)]
pub struct Track {
    /// the rows in time order
    pub snapshots: Vec<Snapshot>,
}

impl Track {
    /// Read `telemetry.csv` and compute the poses with the scene's masses and anchors.
    pub fn read(path: &Path, scene: &Scene) -> Result<Self, AnimateError> {
        let bad = |reason: String| AnimateError::BadTelemetry {
            path: path.to_path_buf(),
            reason,
        };
        let mut reader = csv::Reader::from_path(path).map_err(|e| match e.kind() {
            csv::ErrorKind::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
                AnimateError::MissingTelemetry {
                    path: path.to_path_buf(),
                }
            }
            _ => bad(e.to_string()),
        })?;
        let mut snapshots = Vec::new();
        for row in reader.deserialize::<CsvRow>() {
            let row = row.map_err(|e| bad(e.to_string()))?;
            let s = snapshot(&row, scene).ok_or_else(|| {
                bad(format!(
                    "row at t = {} s: the time, a position, velocity, attitude or offset is not finite",
                    row.t
                ))
            })?;
            if snapshots.last().is_some_and(|p: &Snapshot| s.t_s <= p.t_s) {
                return Err(bad(format!("time not increasing at t = {} s", s.t_s)));
            }
            snapshots.push(s);
        }
        if snapshots.is_empty() {
            return Err(bad("no rows".into()));
        }
        Ok(Self { snapshots })
    }

    /// Add a lumped tether's bead positions from its `tether.csv` (`b{k}_x, b{k}_y, b{k}_z`
    /// in `N`, one row per telemetry row): each row's beads go into the orbital frame of its
    /// telemetry row. A file whose rows do not match the telemetry's is refused.
    pub fn read_beads(&mut self, path: &Path) -> Result<(), AnimateError> {
        let bad = |reason: String| AnimateError::BadTelemetry {
            path: path.to_path_buf(),
            reason,
        };
        let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
        let header = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
        let first_bead = header.iter().position(|h| h == "b1_x");
        let Some(first_bead) = first_bead else {
            return Err(bad("no bead columns (b1_x, ...)".into()));
        };
        let beads = (header.len() - first_bead) / 3;
        let mut n = 0usize;
        for (i, rec) in reader.records().enumerate() {
            let rec = rec.map_err(|e| bad(e.to_string()))?;
            let Some(s) = self.snapshots.get_mut(i) else {
                return Err(bad("more rows than telemetry.csv".into()));
            };
            let num = |k: usize| -> Result<f64, AnimateError> {
                rec.get(k)
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("row {i}: column {k} is not a finite number")))
            };
            let t = num(0)?;
            if (t - s.t_s).abs() > 1e-6 {
                return Err(bad(format!(
                    "row {i}: t = {t} s, telemetry.csv has {} s",
                    s.t_s
                )));
            }
            s.beads_o_m.clear();
            for b in 0..beads {
                let k = first_bead + 3 * b;
                let r_n = Vector3::new(num(k)?, num(k + 1)?, num(k + 2)?);
                s.beads_o_m.push(s.r_on * (r_n - s.r_cm_n_m));
            }
            n += 1;
        }
        if n != self.snapshots.len() {
            return Err(bad(format!(
                "{n} rows, telemetry.csv has {}",
                self.snapshots.len()
            )));
        }
        Ok(())
    }

    /// [s] first and last time.
    pub fn time_range_s(&self) -> (f64, f64) {
        let first = self.snapshots.first().map_or(0.0, |s| s.t_s);
        let last = self.snapshots.last().map_or(0.0, |s| s.t_s);
        (first, last)
    }

    /// Index of the row nearest to `t_s` (clamped to the run).
    pub fn nearest(&self, t_s: f64) -> usize {
        let i = self.snapshots.partition_point(|s| s.t_s < t_s);
        if i == 0 {
            return 0;
        }
        if i >= self.snapshots.len() {
            return self.snapshots.len() - 1;
        }
        if t_s - self.snapshots[i - 1].t_s <= self.snapshots[i].t_s - t_s {
            i - 1
        } else {
            i
        }
    }
}

fn snapshot(r: &CsvRow, scene: &Scene) -> Option<Snapshot> {
    let v3 = |x, y, z| Vector3::new(x, y, z);
    let (r1, v1) = (v3(r.r1_x, r.r1_y, r.r1_z), v3(r.v1_x, r.v1_y, r.v1_z));
    let (r2, v2) = (v3(r.r2_x, r.r2_y, r.r2_z), v3(r.v2_x, r.v2_y, r.v2_z));
    let q1 = Quaternion::new(r.q1_w, r.q1_x, r.q1_y, r.q1_z);
    let q2 = Quaternion::new(r.q2_w, r.q2_x, r.q2_y, r.q2_z);
    let finite = r.t.is_finite()
        && [r1, v1, r2, v2]
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()))
        && q1
            .coords
            .iter()
            .chain(q2.coords.iter())
            .all(|c| c.is_finite())
        && q1.norm() > 0.0
        && q2.norm() > 0.0
        && r.off_u.is_finite()
        && r.off_v.is_finite();
    if !finite {
        return None;
    }
    let (m1, m2) = (scene.tug_mass_kg, scene.debris_mass_kg);
    let r_cm = (r1 * m1 + r2 * m2) / (m1 + m2);
    let v_cm = (v1 * m1 + v2 * m2) / (m1 + m2);
    let r_on = if scene.orbit {
        orbital_frame(&r_cm, &v_cm).unwrap_or_else(Matrix3::identity)
    } else {
        Matrix3::identity()
    };
    let r_nb1 = UnitQuaternion::from_quaternion(q1).to_rotation_matrix();
    let r_nb2 = UnitQuaternion::from_quaternion(q2).to_rotation_matrix();
    let tug = Pose {
        r_o_m: r_on * (r1 - r_cm),
        r_ob: r_on * r_nb1.matrix(),
    };
    let debris = Pose {
        r_o_m: r_on * (r2 - r_cm),
        r_ob: r_on * r_nb2.matrix(),
    };
    let [mu, mv] = scene.offset_axes_b2.map(Vector3::from);
    let p2_b2_m = Vector3::from(scene.debris_anchor_b2_m) + mu * r.off_u + mv * r.off_v;
    Some(Snapshot {
        t_s: r.t,
        p1_o_m: tug.r_o_m + tug.r_ob * Vector3::from(scene.tug_anchor_b1_m),
        p2_o_m: debris.r_o_m + debris.r_ob * p2_b2_m,
        tug,
        debris,
        offset_m: [r.off_u, r.off_v],
        len_m: r.len,
        tension_n: r.tension,
        w_perp_deg_s: r.w_perp.to_degrees(),
        w_par_deg_s: r.w_par.to_degrees(),
        anchor_angle_deg: r.anchor_angle_deg,
        mode: r.mode.clone(),
        beads_o_m: Vec::new(),
        r_cm_n_m: r_cm,
        r_on,
    })
}
