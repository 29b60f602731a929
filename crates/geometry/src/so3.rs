//! The rotation group SO(3): exponential (Rodrigues), logarithm, the left and right
//! Jacobians with their inverses, and the rotation nearest to a matrix
//! ([`nearest_rotation`], the polar decomposition).
//!
//! # Conventions
//! - `exp(w) = I + sin(t)/t S(w) + (1 - cos t)/t^2 S(w)^2`, `t = |w|`: the rotation by
//!   `t` about `w / t` (right-handed), `S` the hat map of Section 2.3.
//! - `log(R)` is the rotation vector with `|w| <= pi`.
//! - The left Jacobian `Jl(w) = I + (1 - cos t)/t^2 S(w) + (t - sin t)/t^3 S(w)^2`
//!   satisfies `d/ds exp(w + s v) = S(Jl(w) v) exp(w)` (a perturbation of `w` is a
//!   left-multiplied rotation by `Jl v`); the right Jacobian `Jr(w) = Jl(-w) = Jl(w)^T`
//!   satisfies `d/ds exp(w + s v) = exp(w) S(Jr(w) v)`; `Jl(w) = exp(w) Jr(w)`.
//! - `Jl(w)^-1 v` is the derivative of `log(exp(s v) exp(w))`, `Jr(w)^-1 v` that of
//!   `log(exp(w) exp(s v))`, at `s = 0`.
//!
//! # Branches
//! Every coefficient has a Taylor branch below [`SERIES_ANGLE`] (no `sin(t)/t` at
//! `t ~ 0`), carried far enough that the truncation error is below `2e-18` relative;
//! [`exp`] switches to the unit-axis form `cos t I + sin t S(a) + (1 - cos t) a a^T`
//! above it. [`log`] takes the axis from the skew part of `R` below `2 pi / 3` and from
//! the symmetric part above ([`LOG_SYMMETRIC_COS`]), where the skew part, of size
//! `sin t`, carries little information about the axis.
//!
//! # Accuracy (measured: `tests/so3_reference.rs`, `tests/so3_laws.rs`)
//! `exp` is within 2 ulps (`4e-16`) of a 40-digit reference at every tested angle up to
//! `9.4`; `log(exp(w))` recovers `w` to `7e-16` relative for `|w| < pi - 1e-12` (and to
//! `2.4e-16` from a correctly rounded rotation); at `|w| = pi` the sign of the axis is
//! arbitrary. `exp(-w) = exp(w)^T` and `Jr(w) = Jl(w)^T` hold bit for bit.

use crate::error::GeometryError;
pub use crate::vector::{hat, vee};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Below this angle the Taylor branches of the coefficient functions are used. Each
/// series is carried far enough that its truncation error is below `2e-18` relative at
/// this angle (the first omitted term is quoted at each series), i.e. far below one ulp;
/// above it the closed forms lose at most a few ulps to cancellation in the matrix entries
/// they feed (see `docs/geometry.md` for the measured figures).
pub const SERIES_ANGLE: f64 = 0.5;

/// [`log`] uses the skew part of `R` while `cos(t) > LOG_SYMMETRIC_COS`, i.e. for angles
/// below `2 pi / 3`, and the symmetric part (which determines the axis well near `pi`)
/// above. At the switch `sin(t) = 0.866`, so both branches are accurate there.
pub const LOG_SYMMETRIC_COS: f64 = -0.5;

/// `1 / (2k+1)!`, k = 0..7: the Taylor coefficients of `sinc` (signs alternate).
const SINC_SERIES: [f64; 8] = [
    1.0,
    1.0 / 6.0,
    1.0 / 120.0,
    1.0 / 5040.0,
    1.0 / 362_880.0,
    1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    1.0 / 1_307_674_368_000.0,
];

/// `1 / (2k+3)!`, k = 0..6: the Taylor coefficients of `(t - sin t)/t^3` (signs alternate).
const T_MINUS_SIN_SERIES: [f64; 7] = [
    1.0 / 6.0,
    1.0 / 120.0,
    1.0 / 5040.0,
    1.0 / 362_880.0,
    1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    1.0 / 1_307_674_368_000.0,
];

/// `sum_k (-1)^k c_k x^k` by Horner: multiplications only (a division costs several
/// multiplications on the hot paths of `exp` and the Jacobians).
fn alternating(coefficients: &[f64], x: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, c| c - x * acc)
}

/// Below this angle three Taylor terms suffice: the fourth is below `t^6 / 5040 = 2e-22`
/// relative, so the short branches are exact to rounding and a few multiplications long.
const TINY_ANGLE: f64 = 1e-3;

/// `sin(t) / t`.
fn sinc(t: f64) -> f64 {
    if t.abs() < TINY_ANGLE {
        let t2 = t * t;
        1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0))
    } else if t.abs() < SERIES_ANGLE {
        // Up to t^14/15!; the first omitted term, t^16/17!, is 4.3e-20 at t = 0.5.
        alternating(&SINC_SERIES, t * t)
    } else {
        t.sin() / t
    }
}

/// `(1 - cos t) / t^2`, computed as `sinc(t/2)^2 / 2` (no cancellation anywhere).
fn one_minus_cos_over_t2(t: f64) -> f64 {
    if t.abs() < TINY_ANGLE {
        let t2 = t * t;
        // 1/2 - t^2/24 + t^4/720; the next term t^6/40320 is below 3e-23.
        return 0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0));
    }
    let s = sinc(0.5 * t);
    0.5 * s * s
}

/// `(t - sin t) / t^3`.
fn t_minus_sin_over_t3(t: f64) -> f64 {
    if t.abs() < SERIES_ANGLE {
        // Up to t^12/15!; the first omitted term, t^14/17!, is 1.7e-19 at t = 0.5 (1e-18
        // relative to the value 1/6).
        alternating(&T_MINUS_SIN_SERIES, t * t)
    } else {
        (t - t.sin()) / (t * t * t)
    }
}

/// The Taylor coefficients of `1/t^2 - (1 + cos t)/(2 t sin t) = sum_k c_k t^(2k)`:
/// `c_k = |B_(2k+2)| / (2k+2)!` (Bernoulli numbers; from `1 - x cot x`, `x = t/2`).
const INVERSE_JACOBIAN_SERIES: [f64; 8] = [
    1.0 / 12.0,
    1.0 / 720.0,
    1.0 / 30_240.0,
    1.0 / 1_209_600.0,
    1.0 / 47_900_160.0,
    691.0 / 1_307_674_368_000.0,
    1.0 / 74_724_249_600.0,
    3617.0 / 10_670_622_842_880_000.0,
];

/// `1/t^2 - (1 + cos t) / (2 t sin t)`, the `S(w)^2` coefficient of the inverse Jacobians.
fn inverse_jacobian_coefficient(t: f64) -> f64 {
    if t.abs() < SERIES_ANGLE {
        let t2 = t * t;
        // Horner up to c_7 t^14; the first omitted term c_8 t^16 = 8.6e-15 t^16 is
        // 1.3e-19 at t = 0.5 (1.6e-18 relative to the value 1/12).
        INVERSE_JACOBIAN_SERIES
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * t2 + c)
    } else {
        // (1 + cos t) / sin t = cot(t/2), without the cancellation of 1 + cos t near pi.
        let half = 0.5 * t;
        1.0 / (t * t) - half.cos() / (2.0 * t * half.sin())
    }
}

/// `S(w)^2 = w w^T - |w|^2 I`, entry by entry so that it is exactly symmetric (a matrix
/// product need not be: its summation order may differ between `(i, j)` and `(j, i)`).
fn hat_squared(w: &Vector3<f64>) -> Matrix3<f64> {
    let sq = w.component_mul(w);
    let (xy, xz, yz) = (w.x * w.y, w.x * w.z, w.y * w.z);
    Matrix3::new(
        -(sq.y + sq.z),
        xy,
        xz,
        xy,
        -(sq.x + sq.z),
        yz,
        xz,
        yz,
        -(sq.x + sq.y),
    )
}

/// The rotation `exp(S(w))` by angle `|w|` about `w / |w|` (Rodrigues' formula).
///
/// ```
/// use chaplygin_geometry::so3;
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// let r = so3::exp(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// assert_relative_eq!(r * Vector3::x(), Vector3::y(), epsilon = 1e-15);
/// ```
pub fn exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    if !(t >= SERIES_ANGLE && t.is_finite()) {
        // Small angles: I + sinc(t) S(w) + (1 - cos t)/t^2 S(w)^2, exact to first order
        // even for subnormal w.
        let k = hat(w);
        return Matrix3::identity() + k * sinc(t) + hat_squared(w) * one_minus_cos_over_t2(t);
    }
    // Larger angles: with the unit axis a, R = cos t I + sin t S(a) + (1 - cos t) a a^T,
    // 1 - cos t = 2 sin^2(t/2). Every term is O(1) (the form above multiplies entries of
    // S(w)^2 of size t^2 by a coefficient of size 1/t^2), which halves the rounding error
    // near pi: at most 2 ulps against a 40-digit reference (tests/so3_reference.rs).
    let a = w / t;
    let (s, c) = t.sin_cos();
    // 1 - cos t without cancellation: s^2 / (1 + c) while c > 0, else 1 - c directly.
    let omc = if c > 0.0 { s * s / (1.0 + c) } else { 1.0 - c };
    // a_i a_j is commutative in floating point: R(-w) = R(w)^T bit for bit.
    let sym = |ai: f64, aj: f64| omc * (ai * aj);
    let (xy, xz, yz) = (sym(a.x, a.y), sym(a.x, a.z), sym(a.y, a.z));
    Matrix3::new(
        c + sym(a.x, a.x),
        xy - s * a.z,
        xz + s * a.y,
        xy + s * a.z,
        c + sym(a.y, a.y),
        yz - s * a.x,
        xz - s * a.y,
        yz + s * a.x,
        c + sym(a.z, a.z),
    )
}

/// The rotation vector `w` with `exp(w) = r` and `|w| <= pi`.
///
/// `r` is assumed to be a rotation; for an input that is not orthogonal the result is
/// the log of a nearby rotation (the formulas use only its skew and symmetric parts), and
/// where those formulas leave their domain (`|vee(r)| > 1`, entries so large that the
/// trace overflows, ...) the log of [`nearest_rotation`], or 0 where there is none (a
/// reflection, a singular matrix). So every finite input gives a finite `w` with
/// `|w| <= pi`; an input holding a NaN or an infinity gives a non-finite `w`.
/// At exactly `pi` the sign of the axis is arbitrary.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    // |w|^2 <= (pi (1 + 4 eps))^2 is false for a NaN or infinite w: no sqrt on the hot path.
    const LIMIT: f64 = (PI * (1.0 + 4.0 * f64::EPSILON)) * (PI * (1.0 + 4.0 * f64::EPSILON));
    let w = log_near_rotation(r);
    if w.norm_squared() <= LIMIT || !r.iter().all(|x| x.is_finite()) {
        return w;
    }
    nearest_rotation(r).map_or_else(|_| Vector3::zeros(), |q| log_near_rotation(&q))
}

/// Newton steps of [`nearest_rotation`] before it reports
/// [`GeometryError::PolarNotConverged`]: the scaled iteration needs at most about 10 for
/// any nonsingular double-precision input (Higham 2008, §8.6), 2-3 near a rotation.
pub const POLAR_MAX_ITERATIONS: usize = 30;

/// [`nearest_rotation`] stops after a step `|X_(k+1) - X_k|_F` at most this: the next
/// one would be of order its square (quadratic convergence), i.e. rounding.
pub const POLAR_TOLERANCE: f64 = 1e-14;

/// The rotation nearest to `m` in the Frobenius norm: the orthogonal factor `U V^T` of
/// the polar decomposition `m = (U V^T)(V S V^T)` (`m = U S V^T` its SVD), which is a
/// rotation when `det m > 0` (Higham, *Functions of Matrices*, SIAM 2008, Theorem 8.4).
///
/// Computed by Newton's iteration `X_(k+1) = (g X_k + (g X_k)^-T) / 2` from
/// `X_0 = m / max |m_ij|` (Higham, "Computing the polar decomposition — with
/// applications", SIAM J. Sci. Stat. Comput. 7 (1986); *Functions of Matrices* §8.3,
/// §8.6), with the Frobenius-norm scaling `g = sqrt(|X_k^-1|_F / |X_k|_F)` while the
/// steps are above `1e-2` and `g = 1` after (the quadratic phase), until a step is at
/// most [`POLAR_TOLERANCE`], for at most [`POLAR_MAX_ITERATIONS`] steps. The iteration
/// keeps the singular vectors and the sign of the determinant, so a reflection is
/// detected up front rather than flipped into some rotation.
///
/// # Errors
///
/// [`GeometryError::Reflection`] for `det m < 0`; [`GeometryError::SingularMatrix`] for a
/// singular matrix or one with a NaN or an infinity; [`GeometryError::PolarNotConverged`]
/// when the iteration limit is reached.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Result<Matrix3<f64>, GeometryError> {
    let singular = || GeometryError::SingularMatrix {
        determinant: m.determinant(),
    };
    let scale = m.amax();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(singular());
    }
    let mut x = m / scale;
    let det = x.determinant();
    if det.is_nan() || det == 0.0 {
        return Err(singular());
    }
    if det < 0.0 {
        return Err(GeometryError::Reflection {
            determinant: m.determinant(),
        });
    }
    let mut step = f64::INFINITY;
    for _ in 0..POLAR_MAX_ITERATIONS {
        let inverse = x.try_inverse().ok_or_else(singular)?;
        let g = if step > 1e-2 {
            (inverse.norm() / x.norm()).sqrt()
        } else {
            1.0
        };
        let next = (x * g + inverse.transpose() / g) * 0.5;
        step = (next - x).norm();
        x = next;
        if !step.is_finite() {
            return Err(singular());
        }
        if step <= POLAR_TOLERANCE {
            return Ok(x);
        }
    }
    Err(GeometryError::PolarNotConverged {
        iterations: POLAR_MAX_ITERATIONS,
        residual: step,
    })
}

/// [`log`] by the closed forms, for a rotation or a matrix near one.
fn log_near_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = vee(r); // sin(t) * axis
    let c = 0.5 * (r.trace() - 1.0); // cos(t)
    let s = v.norm();
    // The angle t from whichever of s = sin t, c = cos t determines it well: asin(s)
    // below pi/4 and above 2 pi/3 (condition number 1/cos <= 2), acos(c) between
    // (1/sin <= 1.42). As accurate as atan2(s, c) and about three times cheaper.
    if c > LOG_SYMMETRIC_COS {
        // t < 2 pi / 3: w = t / sin(t) * v with sin(t) = |v|; asin(s)/s is accurate down
        // to the smallest normal s, and s = 0 is the identity.
        if s.is_nan() || s <= 0.0 {
            return v;
        }
        if s < TINY_ANGLE {
            // asin(s)/s = 1 + s^2/6 + 3 s^4/40 + ...; the next term 5 s^6/112 < 5e-20.
            let s2 = s * s;
            return v * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0)));
        }
        let t = if c > FRAC_1_SQRT_2 {
            s.asin()
        } else {
            c.acos()
        };
        return v * (t / s);
    }
    let t = PI - s.min(1.0).asin();
    // Near pi: the axis from the symmetric part, a a^T = (R + R^T - 2 c I) / (2 (1 - c)):
    // its column k, for the largest diagonal entry R_kk (so that a_k^2 >= 1/3), is a_k a,
    // which only needs normalising; the sign comes from the skew part.
    let sym = |i: usize, j: usize| 0.5 * (r[(i, j)] + r[(j, i)]);
    let (d0, d1, d2) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let mut axis = if d0 >= d1 && d0 >= d2 {
        Vector3::new(d0 - c, sym(1, 0), sym(2, 0))
    } else if d1 >= d2 {
        Vector3::new(sym(0, 1), d1 - c, sym(2, 1))
    } else {
        Vector3::new(sym(0, 2), sym(1, 2), d2 - c)
    };
    let len = axis.norm();
    if !(len > 0.0 && len.is_finite()) {
        // Not a rotation (e.g. a symmetric matrix with trace -1 and a zero column).
        return v;
    }
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * (t / len)
}

/// The left Jacobian `Jl(w) = I + (1 - cos t)/t^2 S(w) + (t - sin t)/t^3 S(w)^2`.
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    let k = hat(w);
    Matrix3::identity() + k * one_minus_cos_over_t2(t) + hat_squared(w) * t_minus_sin_over_t3(t)
}

/// The right Jacobian `Jr(w) = Jl(-w) = Jl(w)^T`.
pub fn right_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    left_jacobian(&-w)
}

/// `Jl(w)^-1 = I - S(w)/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) S(w)^2`, valid for
/// `|w| < 2 pi`.
pub fn left_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    let k = hat(w);
    Matrix3::identity() - k * 0.5 + hat_squared(w) * inverse_jacobian_coefficient(t)
}

/// `Jr(w)^-1 = Jl(-w)^-1`.
pub fn right_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    left_jacobian_inverse(&-w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values of (sinc, (1-cos)/t^2, (t-sin)/t^3, inverse-Jacobian coefficient)
    /// computed with mpmath at 50 digits (`scripts/so3_coefficients.py`), on both sides of the branch switch at 0.5.
    /// The digits are kept as printed by mpmath; the compiler rounds them correctly.
    #[allow(clippy::excessive_precision)]
    const REFERENCE: [(f64, [f64; 4]); 12] = [
        (
            1e-8,
            [
                0.999_999_999_999_999_983_33,
                0.499_999_999_999_999_995_83,
                0.166_666_666_666_666_665_83,
                0.083_333_333_333_333_333_472,
            ],
        ),
        (
            1e-4,
            [
                0.999_999_998_333_333_334_17,
                0.499_999_999_583_333_333_47,
                0.166_666_666_583_333_333_35,
                0.083_333_333_347_222_222_226,
            ],
        ),
        (
            0.1,
            [
                0.998_334_166_468_281_523_07,
                0.499_583_472_197_423_390_44,
                0.166_583_353_171_847_693_19,
                0.083_347_225_529_927_457_498,
            ],
        ),
        (
            0.3,
            [
                0.985_067_355_537_798_583_68,
                0.496_261_231_937_710_892_86,
                0.165_918_271_802_237_959_06,
                0.083_458_601_794_527_613_32,
            ],
        ),
        (
            0.49,
            [
                0.960_460_996_267_669_461_59,
                0.490_075_557_642_142_875_03,
                0.164_677_233_370_806_074_16,
                0.083_668_723_417_759_487_244,
            ],
        ),
        (
            0.499_999_9,
            [
                0.958_851_093_462_107_520_64,
                0.489_669_756_536_194_273_19,
                0.164_595_691_989_840_129_55,
                0.083_682_635_213_501_948_798,
            ],
        ),
        (
            0.5,
            [
                0.958_851_077_208_406_000_55,
                0.489_669_752_438_509_135_53,
                0.164_595_691_166_375_997_81,
                0.083_682_635_354_059_894_959,
            ],
        ),
        (
            0.500_000_1,
            [
                0.958_851_060_954_701_393_43,
                0.489_669_748_340_823_205_75,
                0.164_595_690_342_911_705_31,
                0.083_682_635_494_617_869_906,
            ],
        ),
        (
            0.7,
            [
                0.920_310_981_768_130_076_68,
                0.479_913_903_501_044_028_05,
                0.162_630_649_452_795_761_89,
                0.084_021_927_185_052_769_425,
            ],
        ),
        (
            1.0,
            [
                0.841_470_984_807_896_506_65,
                0.459_697_694_131_860_282_6,
                0.158_529_015_192_103_493_35,
                0.084_756_139_143_774_040_366,
            ],
        ),
        (
            2.0,
            [
                0.454_648_713_412_840_847_7,
                0.354_036_709_136_785_596_75,
                0.136_337_821_646_789_788_08,
                0.089_476_846_016_417_324_248,
            ],
        ),
        (
            3.0,
            [
                0.047_040_002_686_622_407_367,
                0.221_110_277_400_049_495_25,
                0.105_884_444_145_930_843_63,
                0.099_291_970_394_002_369_646,
            ],
        ),
    ];

    #[test]
    fn coefficient_functions_match_high_precision_reference() {
        let eps = f64::EPSILON;
        for (t, [a, b, c, d]) in REFERENCE {
            let series = t < SERIES_ANGLE;
            // Series branch: Horner with positive, quickly decreasing terms, truncation
            // < 2e-18: at most ~2 ulps. sin(t)/t: sin and the division, each <= 1 ulp.
            let tol_a = 4.0 * eps;
            // sinc(t/2)^2 / 2: two sinc errors and a product.
            let tol_b = 6.0 * eps;
            // (t - sin t)/t^3 cancels by t / (t - sin t) ~ 6 / t^2 in the closed form.
            let tol_c = if series {
                4.0 * eps
            } else {
                4.0 * eps * (1.0 + 6.0 / (t * t))
            };
            // 1/t^2 - cot(t/2)/(2t) cancels by (1/t^2) / (1/12) = 12 / t^2.
            let tol_d = if series {
                4.0 * eps
            } else {
                4.0 * eps * (1.0 + 12.0 / (t * t))
            };
            let rel = |x: f64, r: f64| ((x - r) / r).abs();
            assert!(rel(sinc(t), a) <= tol_a, "sinc({t}): {:e}", rel(sinc(t), a));
            let bt = one_minus_cos_over_t2(t);
            assert!(rel(bt, b) <= tol_b, "B({t}): {:e}", rel(bt, b));
            let ct = t_minus_sin_over_t3(t);
            assert!(rel(ct, c) <= tol_c, "C({t}): {:e}", rel(ct, c));
            let dt = inverse_jacobian_coefficient(t);
            assert!(rel(dt, d) <= tol_d, "D({t}): {:e}", rel(dt, d));
        }
    }

    #[test]
    fn coefficient_functions_are_even_and_finite_at_zero() {
        for f in [
            sinc,
            one_minus_cos_over_t2,
            t_minus_sin_over_t3,
            inverse_jacobian_coefficient,
        ] {
            assert!(f(0.0).is_finite());
            assert!((f(0.3) - f(-0.3)).abs() <= f64::EPSILON * f(0.3).abs());
            assert!((f(1.3) - f(-1.3)).abs() <= f64::EPSILON * f(1.3).abs());
        }
        assert!((sinc(0.0) - 1.0).abs() <= 0.0);
        assert!((inverse_jacobian_coefficient(0.0) - 1.0 / 12.0).abs() <= 0.0);
    }
}
