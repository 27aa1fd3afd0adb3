//! Central gravity, J2 and the gravity-gradient torque.

use nalgebra::{Matrix3, Vector3};

/// [m³/s²] Earth's gravitational parameter (SPEC §3)
pub const MU_EARTH_M3_S2: f64 = 3.986004418e14;
/// [-] Earth's J2
pub const J2_EARTH: f64 = 1.08263e-3;
/// [m] Earth's equatorial radius
pub const R_EARTH_M: f64 = 6378137.0;

/// The gravity field acting on both bodies.
#[derive(Debug, Clone, Copy)]
pub struct Gravity {
    /// [m³/s²] gravitational parameter μ (0: free space)
    pub mu_m3_s2: f64,
    /// [-] J2 coefficient (0: point mass)
    pub j2: f64,
    /// [m] reference radius for J2
    pub r_eq_m: f64,
    /// [-] apply the gravity-gradient torque to the bodies
    pub gravity_gradient: bool,
}

impl Gravity {
    /// [m/s²] acceleration at position `r` [m] in `N` (J2 about the `N` z axis).
    #[inline]
    pub fn acceleration(&self, r: &Vector3<f64>) -> Vector3<f64> {
        if self.mu_m3_s2 == 0.0 {
            return Vector3::zeros();
        }
        let r2 = r.norm_squared();
        let rn = r2.sqrt();
        let mut a = -r * (self.mu_m3_s2 / (r2 * rn));
        if self.j2 != 0.0 {
            let k = 1.5 * self.j2 * self.mu_m3_s2 * self.r_eq_m * self.r_eq_m / (r2 * r2 * rn);
            let zr2 = r.z * r.z / r2;
            a += Vector3::new(
                k * r.x * (5.0 * zr2 - 1.0),
                k * r.y * (5.0 * zr2 - 1.0),
                k * r.z * (5.0 * zr2 - 3.0),
            );
        }
        a
    }

    /// [N·m] gravity-gradient torque `3μ/|r|⁵ (r_B × J r_B)` for body-frame position `r_b`.
    #[inline]
    pub fn gravity_gradient_torque(
        &self,
        r_b: &Vector3<f64>,
        inertia: &Matrix3<f64>,
    ) -> Vector3<f64> {
        if self.mu_m3_s2 == 0.0 {
            return Vector3::zeros();
        }
        let rn = r_b.norm();
        r_b.cross(&(inertia * r_b)) * (3.0 * self.mu_m3_s2 / rn.powi(5))
    }

    /// [J/kg] gravitational potential (point mass plus J2) at `r`.
    pub fn potential(&self, r: &Vector3<f64>) -> f64 {
        if self.mu_m3_s2 == 0.0 {
            return 0.0;
        }
        let rn = r.norm();
        let s = r.z / rn;
        let p2 = 0.5 * (3.0 * s * s - 1.0);
        -self.mu_m3_s2 / rn * (1.0 - self.j2 * (self.r_eq_m / rn).powi(2) * p2)
    }
}
