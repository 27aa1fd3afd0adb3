//! Small numeric helpers shared by the laws: sanitising raw arrays, saturations.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Vector from an array if every element is finite.
pub(crate) fn vec3(a: [f32; 3]) -> Option<Vector3<f32>> {
    let [x, y, z] = a;
    if x.is_finite() && y.is_finite() && z.is_finite() {
        Some(Vector3::new(x, y, z))
    } else {
        None
    }
}

/// Unit vector from an array whose norm is plausibly 1 (a sensor reporting a unit vector).
pub(crate) fn unit3(a: [f32; 3]) -> Option<Vector3<f32>> {
    let v = vec3(a)?;
    let n = v.norm();
    if n.is_finite() && n > 0.5 && n < 2.0 {
        Some(v / n)
    } else {
        None
    }
}

/// Normalised vector, if the norm is usable.
pub(crate) fn normalize(v: Vector3<f32>) -> Option<Vector3<f32>> {
    let n = v.norm();
    if n.is_finite() && n > 1.0e-9 {
        Some(v / n)
    } else {
        None
    }
}

/// Unit quaternion from `[w, x, y, z]` if finite and of plausible norm.
pub(crate) fn quat(a: [f32; 4]) -> Option<UnitQuaternion<f32>> {
    let [w, x, y, z] = a;
    if !(w.is_finite() && x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let n2 = w * w + x * x + y * y + z * z;
    if !(0.25..4.0).contains(&n2) {
        return None;
    }
    Some(UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}

/// `[w, x, y, z]` of a unit quaternion.
pub(crate) fn quat_array(q: &UnitQuaternion<f32>) -> [f32; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Array of a vector.
pub(crate) fn arr3(v: &Vector3<f32>) -> [f32; 3] {
    [v.x, v.y, v.z]
}

/// Rotation vector of the small rotation `q` (shortest way round).
pub(crate) fn rotation_vector(q: &UnitQuaternion<f32>) -> Vector3<f32> {
    // Choose the hemisphere with w >= 0 so the residual is the short rotation.
    let (w, v) = if q.w < 0.0 {
        (-q.w, Vector3::new(-q.i, -q.j, -q.k))
    } else {
        (q.w, Vector3::new(q.i, q.j, q.k))
    };
    let s = v.norm();
    if s < 1.0e-7 {
        return v * 2.0;
    }
    let angle = 2.0 * libm::atan2f(s, w);
    v * (angle / s)
}

/// Rotation by the rotation vector `phi`.
pub(crate) fn exp_map(phi: Vector3<f32>) -> UnitQuaternion<f32> {
    let angle = phi.norm();
    if !angle.is_finite() {
        return UnitQuaternion::identity();
    }
    if angle < 1.0e-7 {
        return UnitQuaternion::from_quaternion(Quaternion::new(
            1.0,
            0.5 * phi.x,
            0.5 * phi.y,
            0.5 * phi.z,
        ));
    }
    let h = 0.5 * angle;
    let s = libm::sinf(h) / angle;
    UnitQuaternion::from_quaternion(Quaternion::new(
        libm::cosf(h),
        s * phi.x,
        s * phi.y,
        s * phi.z,
    ))
}

/// Skew-symmetric cross-product matrix `[v]×`.
pub(crate) fn skew(v: &Vector3<f32>) -> Matrix3<f32> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Move `prev` toward `target` by at most `step` (rate or acceleration limit).
pub(crate) fn slew(prev: f32, target: f32, step: f32) -> f32 {
    let d = target - prev;
    if !d.is_finite() {
        return prev;
    }
    prev + d.clamp(-step, step)
}

/// Vector with its norm limited to `max`.
pub(crate) fn saturate(v: Vector3<f32>, max: f32) -> Vector3<f32> {
    let n = v.norm();
    if !n.is_finite() {
        return Vector3::zeros();
    }
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}

/// Angle between two vectors [rad], robust near 0 and π.
pub(crate) fn angle_between(a: &Vector3<f32>, b: &Vector3<f32>) -> f32 {
    let c = a.cross(b).norm();
    let d = a.dot(b);
    let ang = libm::atan2f(c, d);
    if ang.is_finite() {
        ang
    } else {
        0.0
    }
}
