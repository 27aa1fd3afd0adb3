//! The estimator's covariance kernels: the 6×6 products, out of line to keep the
//! firmware's flash (`docs/firmware.md`), the symmetric bound that keeps the covariance
//! positive definite, and the definiteness tests (a straight-line LDLᵀ for the 6×6, the
//! Sylvester criterion for the 3×3 innovation covariance).

use nalgebra::{Matrix3, SMatrix};

/// [-] the error-state covariance `[δθ, δω]` and its transition matrices.
pub(crate) type Mat6 = SMatrix<f32, 6, 6>;

/// [rad²] largest attitude variance kept on the covariance diagonal.
pub const MAX_ATTITUDE_VARIANCE_RAD2: f32 = 10.0;
/// [rad²/s²] largest rate variance kept on the covariance diagonal.
pub const MAX_RATE_VARIANCE_RAD2_S2: f32 = 4.0;
/// [-] smallest variance kept on the covariance diagonal (rad² or rad²/s²): a smaller one
/// is raised to it by adding to the diagonal, which keeps the matrix positive definite.
pub const MIN_VARIANCE: f32 = 1.0e-12;

/// `a·b` for 6×6 matrices, out of line: one shared copy instead of one inlined per call
/// site (about 1 KB of the firmware's flash), and just as fast.
#[inline(never)]
pub(crate) fn mul6(a: &Mat6, b: &Mat6) -> Mat6 {
    a * b
}

/// `y ← x·y`, element by element.
///
/// A loop, kept one: the length passes through `black_box`, so the 36 updates of a 6×6 are
/// not unrolled (≈ 300 B of flash each time, for about one instruction per element more).
#[inline(never)]
pub(crate) fn scale_in_place(y: &mut [f32], x: f32) {
    let n = core::hint::black_box(y.len());
    if let Some(y) = y.get_mut(..n) {
        for v in y {
            *v *= x;
        }
    }
}

/// `y ← y + x·b`, element by element (a loop, kept one, as in [`scale_in_place`]).
#[inline(never)]
pub(crate) fn axpy_in_place(y: &mut [f32], x: f32, b: &[f32]) {
    let n = core::hint::black_box(y.len());
    if let (Some(y), Some(b)) = (y.get_mut(..n), b.get(..n)) {
        for (v, b) in y.iter_mut().zip(b) {
            *v += b * x;
        }
    }
}

/// `a·p·aᵀ` for 6×6 matrices (covariance transport), out of line for the same reason.
#[inline(never)]
pub(crate) fn sandwich6(a: &Mat6, p: &Mat6) -> Mat6 {
    mul6(&mul6(a, p), &a.transpose())
}

/// The covariance made exactly symmetric (its lower triangle mirrored: the products that
/// build it leave the two triangles a few ulp apart), with its diagonal kept inside physical
/// bounds without breaking its definiteness: a variance above its bound has its row and
/// column scaled by `√(bound / variance)` (the congruence `D P D` with a positive diagonal
/// `D`, which keeps `P` positive definite and its correlations), and one below
/// [`MIN_VARIANCE`] is raised to it by adding to the diagonal.
#[inline(never)]
pub(crate) fn symmetric_bounded(p: &Mat6) -> Mat6 {
    let mut out = *p;
    mirror_lower(&mut out);
    // the scale of each row and column: 1, or √(bound / variance) above the bound
    let mut d = Mat6::identity();
    let mut any = false;
    for i in 0..6 {
        let max = if i < 3 {
            MAX_ATTITUDE_VARIANCE_RAD2
        } else {
            MAX_RATE_VARIANCE_RAD2_S2
        };
        match (out.get((i, i)).copied(), d.get_mut((i, i))) {
            (Some(v), Some(s)) if v > max => {
                *s = libm::sqrtf(max / v);
                any = true;
            }
            _ => {}
        }
    }
    if any {
        // rare (a long dropout): the shared product, not 36 unrolled scalings; its rounding
        // differs between the two triangles, so mirror again
        out = mul6(&mul6(&d, &out), &d);
        mirror_lower(&mut out);
    }
    for i in 0..6 {
        if let Some(v) = out.get_mut((i, i)) {
            if *v > 0.0 && *v < MIN_VARIANCE {
                *v = MIN_VARIANCE;
            }
        }
    }
    out
}

/// Copy the lower triangle of `p` onto its upper triangle (fifteen moves, unrolled by hand:
/// the generic loop checks every index).
fn mirror_lower(p: &mut Mat6) {
    p.m12 = p.m21;
    p.m13 = p.m31;
    p.m23 = p.m32;
    p.m14 = p.m41;
    p.m24 = p.m42;
    p.m34 = p.m43;
    p.m15 = p.m51;
    p.m25 = p.m52;
    p.m35 = p.m53;
    p.m45 = p.m54;
    p.m16 = p.m61;
    p.m26 = p.m62;
    p.m36 = p.m63;
    p.m46 = p.m64;
    p.m56 = p.m65;
}

/// [-] the symmetric 6×6 `p` (lower triangle read) is positive definite: every pivot of
/// its LDLᵀ factorisation is positive and finite. No square root; NaN fails.
///
/// Written out in straight-line code (`w_ij = l_ij d_j`): the loop form, with its index
/// checks, cost about 960 instructions a tick on the M4F, this about a fifth of that.
#[inline(never)]
#[allow(clippy::many_single_char_names, clippy::too_many_lines)]
pub(crate) fn positive_definite6(p: &Mat6) -> bool {
    let d1 = p.m11;
    if !pivot_ok(d1) {
        return false;
    }
    let inv1 = 1.0 / d1;
    let w21 = p.m21;
    let l21 = w21 * inv1;
    let w31 = p.m31;
    let l31 = w31 * inv1;
    let w41 = p.m41;
    let l41 = w41 * inv1;
    let w51 = p.m51;
    let l51 = w51 * inv1;
    let w61 = p.m61;
    let l61 = w61 * inv1;
    let d2 = p.m22 - l21 * w21;
    if !pivot_ok(d2) {
        return false;
    }
    let inv2 = 1.0 / d2;
    let w32 = p.m32 - l31 * w21;
    let l32 = w32 * inv2;
    let w42 = p.m42 - l41 * w21;
    let l42 = w42 * inv2;
    let w52 = p.m52 - l51 * w21;
    let l52 = w52 * inv2;
    let w62 = p.m62 - l61 * w21;
    let l62 = w62 * inv2;
    let d3 = p.m33 - l31 * w31 - l32 * w32;
    if !pivot_ok(d3) {
        return false;
    }
    let inv3 = 1.0 / d3;
    let w43 = p.m43 - l41 * w31 - l42 * w32;
    let l43 = w43 * inv3;
    let w53 = p.m53 - l51 * w31 - l52 * w32;
    let l53 = w53 * inv3;
    let w63 = p.m63 - l61 * w31 - l62 * w32;
    let l63 = w63 * inv3;
    let d4 = p.m44 - l41 * w41 - l42 * w42 - l43 * w43;
    if !pivot_ok(d4) {
        return false;
    }
    let inv4 = 1.0 / d4;
    let w54 = p.m54 - l51 * w41 - l52 * w42 - l53 * w43;
    let l54 = w54 * inv4;
    let w64 = p.m64 - l61 * w41 - l62 * w42 - l63 * w43;
    let l64 = w64 * inv4;
    let d5 = p.m55 - l51 * w51 - l52 * w52 - l53 * w53 - l54 * w54;
    if !pivot_ok(d5) {
        return false;
    }
    let inv5 = 1.0 / d5;
    let w65 = p.m65 - l61 * w51 - l62 * w52 - l63 * w53 - l64 * w54;
    let l65 = w65 * inv5;
    let d6 = p.m66 - l61 * w61 - l62 * w62 - l63 * w63 - l64 * w64 - l65 * w65;
    if !pivot_ok(d6) {
        return false;
    }
    true
}

/// [-] an LDLᵀ pivot that keeps the matrix positive definite: positive and finite.
#[inline]
fn pivot_ok(d: f32) -> bool {
    d > 0.0 && d < f32::INFINITY
}

/// The inverse of the symmetric 3×3 `s` (upper triangle read) if it is positive definite:
/// its leading principal minors positive (Sylvester), the determinant finite. NaN fails.
pub(crate) fn inverse_if_positive_definite(s: &Matrix3<f32>) -> Option<Matrix3<f32>> {
    let (a, b, c, d, e, f) = (s.m11, s.m12, s.m13, s.m22, s.m23, s.m33);
    let (c11, c12, c13) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let minor2 = a * d - b * b;
    let det = a * c11 + b * c12 + c * c13;
    if !(a > 0.0 && minor2 > 0.0 && det > 0.0 && det < f32::INFINITY) {
        return None;
    }
    let (c22, c23) = (a * f - c * c, b * c - a * e);
    let inv = Matrix3::new(c11, c12, c13, c12, c22, c23, c13, c23, minor2) * (1.0 / det);
    inv.iter().all(|x| x.is_finite()).then_some(inv)
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::{inverse_if_positive_definite, positive_definite6, symmetric_bounded, Mat6};
    use super::{MAX_ATTITUDE_VARIANCE_RAD2, MIN_VARIANCE};
    use nalgebra::Matrix3;

    /// xorshift: a deterministic stream of numbers in [-1, 1)
    fn stream(seed: u64) -> impl FnMut() -> f32 {
        let mut x = seed | 1;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 23) as f32 - 1.0
        }
    }

    /// [-] f64 Cholesky succeeds (an independent definiteness test)
    fn cholesky_ok(p: &Mat6) -> bool {
        let a: nalgebra::SMatrix<f64, 6, 6> = p.map(f64::from);
        a.cholesky().is_some()
    }

    #[test]
    fn the_straight_line_ldlt_agrees_with_an_f64_cholesky() {
        let mut r = stream(5);
        let (mut pd, mut not) = (0, 0);
        for _ in 0..20_000 {
            // A Aᵀ + shift I: positive definite for shift > 0, indefinite for a negative
            // shift larger than the smallest eigenvalue
            let a = Mat6::from_fn(|_, _| r());
            let shift = r() * 0.5;
            let p = a * a.transpose() + Mat6::identity() * shift;
            let reference = cholesky_ok(&p);
            // away from the boundary the two must agree
            let near = (p + Mat6::identity() * 1e-4).cholesky().is_some()
                != (p - Mat6::identity() * 1e-4).cholesky().is_some();
            if !near {
                assert_eq!(positive_definite6(&p), reference, "{p}");
                if reference {
                    pd += 1;
                } else {
                    not += 1;
                }
            }
        }
        assert!(pd > 1000 && not > 1000, "{pd} definite, {not} not");
        let mut nan = Mat6::identity();
        nan[(4, 2)] = f32::NAN;
        nan[(2, 4)] = f32::NAN;
        assert!(!positive_definite6(&nan));
        let mut inf = Mat6::identity();
        inf[(5, 5)] = f32::INFINITY;
        assert!(!positive_definite6(&inf));
    }

    #[test]
    fn the_bound_scales_a_row_and_a_column_where_clipping_the_diagonal_would_break_definiteness() {
        // strongly correlated attitude variances of 100 rad² (bound 10)
        let mut p = Mat6::identity() * 1.0e-4;
        p[(0, 0)] = 100.0;
        p[(1, 1)] = 100.0;
        p[(0, 1)] = 99.0;
        p[(1, 0)] = 99.0;
        assert!(positive_definite6(&p));
        // the old bound: the diagonal clipped to 10, 99 left off it — indefinite
        let mut clipped = p;
        clipped[(0, 0)] = MAX_ATTITUDE_VARIANCE_RAD2;
        clipped[(1, 1)] = MAX_ATTITUDE_VARIANCE_RAD2;
        assert!(!cholesky_ok(&clipped));
        let b = symmetric_bounded(&p);
        assert!(cholesky_ok(&b) && positive_definite6(&b));
        assert!((b[(0, 0)] - MAX_ATTITUDE_VARIANCE_RAD2).abs() < 1e-5);
        // the correlation is kept: 99 / 100
        assert!((b[(0, 1)] / (b[(0, 0)] * b[(1, 1)]).sqrt() - 0.99).abs() < 1e-5);
        assert_eq!(b, b.transpose());
        // a tiny positive variance is raised to the floor, a negative one is left for the
        // definiteness test to refuse
        let mut tiny = Mat6::identity();
        tiny[(3, 3)] = 1.0e-20;
        tiny[(4, 4)] = -1.0;
        let t = symmetric_bounded(&tiny);
        assert_eq!((t[(3, 3)], t[(4, 4)]), (MIN_VARIANCE, -1.0));
        assert!(!positive_definite6(&t));
    }

    #[test]
    fn the_innovation_inverse_exists_only_for_a_positive_definite_matrix() {
        let s = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let inv = inverse_if_positive_definite(&s).expect("positive definite");
        assert!((inv * s - Matrix3::identity()).norm() < 1e-6);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(inverse_if_positive_definite(&indefinite).is_none());
        assert!(inverse_if_positive_definite(&(-Matrix3::identity())).is_none());
        let mut nan = Matrix3::identity();
        nan[(1, 1)] = f32::NAN;
        assert!(inverse_if_positive_definite(&nan).is_none());
    }
}
