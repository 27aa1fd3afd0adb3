//! One field-error type and one set of validation checks for every configuration in the
//! workspace: the drivers' settings, the flight controller's configuration and the
//! simulator's scenario files all refuse a bad value with a [`FieldError`] that names it.
//!
//! The checks are generic over [`Real`] (`f32` in flight code, `f64` in the simulator), so
//! the same rule, with the same tolerance for each precision, applies everywhere.

use core::fmt;

/// A configuration field that failed validation: which one, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FieldError {
    /// [-] name of the offending field, spelled as in its struct (or file section)
    pub field: &'static str,
    /// [-] what is wrong with the value
    pub reason: &'static str,
}

impl FieldError {
    /// A refusal of `field` for `reason`.
    pub const fn new(field: &'static str, reason: &'static str) -> FieldError {
        FieldError { field, reason }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid field `{}`: {}", self.field, self.reason)
    }
}

impl core::error::Error for FieldError {}

impl crate::error::Error for FieldError {
    fn kind(&self) -> crate::error::ErrorKind {
        crate::error::ErrorKind::OutOfRange
    }
}

/// A floating-point precision the checks work in.
pub trait Real:
    Copy
    + PartialOrd
    + core::ops::Add<Output = Self>
    + core::ops::Sub<Output = Self>
    + core::ops::Mul<Output = Self>
    + core::ops::Div<Output = Self>
    + core::ops::Neg<Output = Self>
{
    /// [-] zero
    const ZERO: Self;
    /// [-] one
    const ONE: Self;
    /// [-] one half
    const HALF: Self;
    /// [-] one third
    const THIRD: Self;
    /// [-] one sixth
    const SIXTH: Self;
    /// [rad] 2π/3
    const TWO_THIRDS_PI: Self;
    /// [-] relative tolerance of the matrix checks (symmetry, definiteness)
    const TOL: Self;
    /// [-] tolerance of a unit vector's norm `|n − 1|` and of the cosine between two axes
    /// meant to be orthogonal
    const UNIT_TOL: Self;
    /// [-] true unless NaN or infinite
    fn finite(self) -> bool;
    /// [-] absolute value
    fn magnitude(self) -> Self;
    /// [-] square root
    fn root(self) -> Self;
    /// [rad] arc cosine
    fn arccos(self) -> Self;
    /// [-] cosine of an angle in radians
    fn cosine(self) -> Self;
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    const HALF: f32 = 0.5;
    const THIRD: f32 = 1.0 / 3.0;
    const SIXTH: f32 = 1.0 / 6.0;
    const TWO_THIRDS_PI: f32 = 2.0 * core::f32::consts::FRAC_PI_3;
    const TOL: f32 = 1.0e-4;
    const UNIT_TOL: f32 = 1.0e-3;
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn magnitude(self) -> f32 {
        libm::fabsf(self)
    }
    fn root(self) -> f32 {
        libm::sqrtf(self)
    }
    fn arccos(self) -> f32 {
        libm::acosf(self)
    }
    fn cosine(self) -> f32 {
        libm::cosf(self)
    }
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    const HALF: f64 = 0.5;
    const THIRD: f64 = 1.0 / 3.0;
    const SIXTH: f64 = 1.0 / 6.0;
    const TWO_THIRDS_PI: f64 = 2.0 * core::f64::consts::FRAC_PI_3;
    const TOL: f64 = 1.0e-9;
    const UNIT_TOL: f64 = 1.0e-6;
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn magnitude(self) -> f64 {
        libm::fabs(self)
    }
    fn root(self) -> f64 {
        libm::sqrt(self)
    }
    fn arccos(self) -> f64 {
        libm::acos(self)
    }
    fn cosine(self) -> f64 {
        libm::cos(self)
    }
}

/// `Ok(())` when `ok`, else a [`FieldError`] for `field` with `reason`.
pub fn require(field: &'static str, ok: bool, reason: &'static str) -> Result<(), FieldError> {
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(field, reason))
    }
}

// The checks are out of line: called for every field, inlined they are a quarter of the
// firmware's start-up code.

/// The value, when it is finite.
#[inline]
pub fn finite<T: Real>(field: &'static str, x: T) -> Result<T, FieldError> {
    require(field, x.finite(), "must be finite")?;
    Ok(x)
}

/// The value, when it is finite and strictly positive.
///
/// ```
/// use tst_hal::field::positive;
/// assert!(positive("tick_s", 0.1_f32).is_ok());
/// assert_eq!(positive("tick_s", 0.0_f32).unwrap_err().reason, "must be positive");
/// assert_eq!(positive("tick_s", f64::NAN).unwrap_err().reason, "must be finite");
/// ```
#[inline]
pub fn positive<T: Real>(field: &'static str, x: T) -> Result<T, FieldError> {
    signed(field, x, true)
}

/// The value, when it is finite and not negative.
#[inline]
pub fn non_negative<T: Real>(field: &'static str, x: T) -> Result<T, FieldError> {
    signed(field, x, false)
}

/// The value, when it is finite and `> 0` (`strict`) or `≥ 0`: one body for
/// [`positive`] and [`non_negative`].
#[inline(never)]
fn signed<T: Real>(field: &'static str, x: T, strict: bool) -> Result<T, FieldError> {
    finite(field, x)?;
    if strict {
        require(field, x > T::ZERO, "must be positive")?;
    } else {
        require(field, x >= T::ZERO, "must not be negative")?;
    }
    Ok(x)
}

/// The value, when it is finite and inside `[lo, hi]`.
#[inline(never)]
pub fn in_range<T: Real>(field: &'static str, x: T, lo: T, hi: T) -> Result<T, FieldError> {
    finite(field, x)?;
    require(field, x >= lo && x <= hi, "out of range")?;
    Ok(x)
}

/// The vector, when every component is finite.
#[inline(never)]
pub fn finite3<T: Real>(field: &'static str, v: [T; 3]) -> Result<[T; 3], FieldError> {
    require(field, v.iter().all(|x| x.finite()), "must be finite")?;
    Ok(v)
}

fn dot<T: Real>(a: &[T; 3], b: &[T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The vector, when it is finite and of unit length (`|n − 1| ≤ UNIT_TOL`).
#[inline(never)]
pub fn unit3<T: Real>(field: &'static str, v: [T; 3]) -> Result<[T; 3], FieldError> {
    finite3(field, v)?;
    // |n − 1| ≤ tol checked as |n² − 1| ≤ 2·tol, free of square roots
    require(
        field,
        (dot(&v, &v) - T::ONE).magnitude() <= T::UNIT_TOL + T::UNIT_TOL,
        "must be a unit vector",
    )?;
    Ok(v)
}

/// The pair, when both are unit vectors and orthogonal to each other; the error names
/// `field_v` when only the orthogonality fails.
#[inline(never)]
pub fn orthonormal_pair<T: Real>(
    field_u: &'static str,
    u: [T; 3],
    field_v: &'static str,
    v: [T; 3],
) -> Result<(), FieldError> {
    unit3(field_u, u)?;
    unit3(field_v, v)?;
    require(
        field_v,
        dot(&u, &v).magnitude() <= T::UNIT_TOL,
        "must be orthogonal to the first axis",
    )
}

/// [kg·m²] the principal moments of a symmetric 3×3 tensor, ascending (the closed form
/// for symmetric 3×3 matrices: trace, deviator norm and the angle of its determinant).
pub fn principal_moments<T: Real>(j: &[[T; 3]; 3]) -> [T; 3] {
    let [[a, b, c], [_, e, f], [_, _, i]] = *j;
    let off = b * b + c * c + f * f;
    let q = (a + e + i) * T::THIRD;
    let (da, de, di) = (a - q, e - q, i - q);
    let p2 = da * da + de * de + di * di + off + off;
    if p2 <= T::ZERO {
        return [q, q, q];
    }
    let p = (p2 * T::SIXTH).root();
    // det((J − qI)/p) / 2, in [−1, 1] up to rounding
    let det = da * (de * di - f * f) - b * (b * di - f * c) + c * (b * f - de * c);
    let r = det / (p * p * p) * T::HALF;
    let r = if r < -T::ONE {
        -T::ONE
    } else if r > T::ONE {
        T::ONE
    } else {
        r
    };
    let phi = r.arccos() * T::THIRD;
    let big = q + (p + p) * phi.cosine();
    let small = q + (p + p) * (phi + T::TWO_THIRDS_PI).cosine();
    let mid = q + q + q - big - small;
    [small, mid, big]
}

/// A physically possible inertia tensor: finite, symmetric, positive definite, and
/// principal moments obeying the triangle inequality `J_a + J_b ≥ J_c` (within the
/// precision's relative tolerance).
///
/// Decided without computing the moments (no trigonometry: on a single-precision target
/// `cosf` would pull software double arithmetic into the flash), with the same answer as
/// comparing [`principal_moments`]: positive definite by Sylvester's criterion (leading
/// minors `> 0`); then the triangle inequality is `λ_max ≤ s = tr J / (2 − TOL)`, and as
/// the moments are positive and sum to `tr J`, at most one of them can exceed `s`, so
/// `det(s I − J) ≥ 0` exactly when none does.
///
/// ```
/// use tst_hal::field::inertia;
/// let ok = [[900.0_f32, 5.0, 0.0], [5.0, 1300.0, 0.0], [0.0, 0.0, 1100.0]];
/// assert!(inertia("j", ok).is_ok());
/// let rod_too_long = [[100.0_f64, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 250.0]];
/// assert_eq!(inertia("j", rod_too_long).unwrap_err().reason,
///            "violates the triangle inequality");
/// ```
#[inline(never)]
pub fn inertia<T: Real>(field: &'static str, j: [[T; 3]; 3]) -> Result<[[T; 3]; 3], FieldError> {
    for row in &j {
        finite3(field, *row)?;
    }
    let [[a, b, c], [d, e, f], [g, h, i]] = j;
    let tol = T::TOL * (a.magnitude() + e.magnitude() + i.magnitude());
    require(
        field,
        (b - d).magnitude() <= tol && (c - g).magnitude() <= tol && (f - h).magnitude() <= tol,
        "must be symmetric",
    )?;
    require(
        field,
        a > T::ZERO && a * e - b * b > T::ZERO && det_sym(a, b, c, e, f, i) > T::ZERO,
        "must be positive definite",
    )?;
    let s = (a + e + i) / (T::ONE + T::ONE - T::TOL);
    require(
        field,
        det_sym(s - a, -b, -c, s - e, -f, s - i) >= T::ZERO,
        "violates the triangle inequality",
    )?;
    Ok(j)
}

/// The determinant of the symmetric matrix `[[a, b, c], [b, e, f], [c, f, i]]`.
fn det_sym<T: Real>(a: T, b: T, c: T, e: T, f: T, i: T) -> T {
    a * (e * i - f * f) - b * (b * i - f * c) + c * (b * f - e * c)
}
