//! State layout and typed views.

use nalgebra::{Quaternion, SVector, Vector3};

/// Length of the flat state vector.
pub const N_STATE: usize = 32;
/// The flat state vector integrated by the integrators.
pub type StateVec = SVector<f64, N_STATE>;

/// Offsets of each quantity in [`StateVec`].
pub mod idx {
    /// [m] tug position in `N`
    pub const R1: usize = 0;
    /// [m/s] tug velocity in `N`
    pub const V1: usize = 3;
    /// [-] `q_NB1` (w, x, y, z)
    pub const Q1: usize = 6;
    /// [rad/s] tug inertial rate in `B1`
    pub const W1: usize = 10;
    /// [m] debris position in `N`
    pub const R2: usize = 13;
    /// [m/s] debris velocity in `N`
    pub const V2: usize = 16;
    /// [-] `q_NB2` (w, x, y, z)
    pub const Q2: usize = 19;
    /// [rad/s] debris inertial rate in `B2`
    pub const W2: usize = 23;
    /// [m] unstretched deployed tether length `l`
    pub const LEN: usize = 26;
    /// [m/s] `l̇`
    pub const LEN_RATE: usize = 27;
    /// [m] debris-side anchor offset δ (2)
    pub const OFFSET: usize = 28;
    /// [m] tug-side anchor offset δ1 (2)
    pub const TUG_OFFSET: usize = 30;
}

/// A typed copy of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// [m] tug position in `N`
    pub r1: Vector3<f64>,
    /// [m/s] tug velocity in `N`
    pub v1: Vector3<f64>,
    /// [-] `q_NB1`
    pub q1: Quaternion<f64>,
    /// [rad/s] tug inertial rate in `B1`
    pub w1: Vector3<f64>,
    /// [m] debris position in `N`
    pub r2: Vector3<f64>,
    /// [m/s] debris velocity in `N`
    pub v2: Vector3<f64>,
    /// [-] `q_NB2`
    pub q2: Quaternion<f64>,
    /// [rad/s] debris inertial rate in `B2`
    pub w2: Vector3<f64>,
    /// [m] unstretched deployed length
    pub len: f64,
    /// [m/s] reel rate
    pub len_rate: f64,
    /// [m] debris-side offset
    pub offset: [f64; 2],
    /// [m/s] debris-side offset rate (not integrated state: zero in a plain view)
    pub offset_rate: [f64; 2],
    /// [m] tug-side offset
    pub tug_offset: [f64; 2],
    /// [m/s] tug-side offset rate (not integrated state: zero in a plain view)
    pub tug_offset_rate: [f64; 2],
}

fn v3(y: &StateVec, i: usize) -> Vector3<f64> {
    Vector3::new(y[i], y[i + 1], y[i + 2])
}
fn q4(y: &StateVec, i: usize) -> Quaternion<f64> {
    Quaternion::new(y[i], y[i + 1], y[i + 2], y[i + 3])
}

/// Time derivative of the state, by parts.
#[derive(Debug, Clone, Copy)]
pub struct Derivative {
    /// [m/s]
    pub v1: Vector3<f64>,
    /// [m/s²]
    pub a1: Vector3<f64>,
    /// [1/s]
    pub q1dot: Quaternion<f64>,
    /// [rad/s²]
    pub w1dot: Vector3<f64>,
    /// [m/s]
    pub v2: Vector3<f64>,
    /// [m/s²]
    pub a2: Vector3<f64>,
    /// [1/s]
    pub q2dot: Quaternion<f64>,
    /// [rad/s²]
    pub w2dot: Vector3<f64>,
    /// [m/s]
    pub len_rate: f64,
    /// [m/s²]
    pub len_acc: f64,
    /// [m/s]
    pub offset_rate: [f64; 2],
    /// [m/s]
    pub tug_offset_rate: [f64; 2],
}

impl State {
    /// Read the state out of a flat vector (offset rates are zero: they are not state).
    #[inline]
    pub fn view(y: &StateVec) -> Self {
        Self {
            r1: v3(y, idx::R1),
            v1: v3(y, idx::V1),
            q1: q4(y, idx::Q1),
            w1: v3(y, idx::W1),
            r2: v3(y, idx::R2),
            v2: v3(y, idx::V2),
            q2: q4(y, idx::Q2),
            w2: v3(y, idx::W2),
            len: y[idx::LEN],
            len_rate: y[idx::LEN_RATE],
            offset: [y[idx::OFFSET], y[idx::OFFSET + 1]],
            offset_rate: [0.0; 2],
            tug_offset: [y[idx::TUG_OFFSET], y[idx::TUG_OFFSET + 1]],
            tug_offset_rate: [0.0; 2],
        }
    }

    /// Write the state into a flat vector.
    #[inline]
    pub fn to_vec(&self) -> StateVec {
        let mut y = StateVec::zeros();
        let put3 = |y: &mut StateVec, i: usize, v: &Vector3<f64>| {
            y.fixed_rows_mut::<3>(i).copy_from(v);
        };
        let put4 = |y: &mut StateVec, i: usize, q: &Quaternion<f64>| {
            y[i] = q.w;
            y[i + 1] = q.i;
            y[i + 2] = q.j;
            y[i + 3] = q.k;
        };
        put3(&mut y, idx::R1, &self.r1);
        put3(&mut y, idx::V1, &self.v1);
        put4(&mut y, idx::Q1, &self.q1);
        put3(&mut y, idx::W1, &self.w1);
        put3(&mut y, idx::R2, &self.r2);
        put3(&mut y, idx::V2, &self.v2);
        put4(&mut y, idx::Q2, &self.q2);
        put3(&mut y, idx::W2, &self.w2);
        y[idx::LEN] = self.len;
        y[idx::LEN_RATE] = self.len_rate;
        y[idx::OFFSET] = self.offset[0];
        y[idx::OFFSET + 1] = self.offset[1];
        y[idx::TUG_OFFSET] = self.tug_offset[0];
        y[idx::TUG_OFFSET + 1] = self.tug_offset[1];
        y
    }

    /// Write a derivative into a flat vector.
    #[inline]
    pub fn write_derivative(d: &mut StateVec, der: &Derivative) {
        let s = State {
            r1: der.v1,
            v1: der.a1,
            q1: der.q1dot,
            w1: der.w1dot,
            r2: der.v2,
            v2: der.a2,
            q2: der.q2dot,
            w2: der.w2dot,
            len: der.len_rate,
            len_rate: der.len_acc,
            offset: der.offset_rate,
            offset_rate: [0.0; 2],
            tug_offset: der.tug_offset_rate,
            tug_offset_rate: [0.0; 2],
        };
        *d = s.to_vec();
    }
}

/// Renormalise both quaternions of a state in place (done at control-tick boundaries:
/// the exact flow keeps them unit, the integrator only approximately).
pub fn normalize_quaternions(y: &mut StateVec) {
    for i in [idx::Q1, idx::Q2] {
        let n =
            (y[i] * y[i] + y[i + 1] * y[i + 1] + y[i + 2] * y[i + 2] + y[i + 3] * y[i + 3]).sqrt();
        if n > 0.0 {
            for k in 0..4 {
                y[i + k] /= n;
            }
        }
    }
}
