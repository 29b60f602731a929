//! The rotation group SO(3): exponential (Rodrigues), logarithm, and the left and right
//! Jacobians with their inverses.
//!
//! Every map has an explicit small-angle Taylor branch (no `sin(t)/t` at `t ~ 0`), and
//! the logarithm switches to the symmetric part of `R` near `pi`, where the skew part
//! carries no information about the axis. Conventions: `exp(w) = I + A S(w) + B S(w)^2`;
//! the left Jacobian `Jl(w)` satisfies `d/dt exp(w(t)) = S(Jl(w) w') exp(w)`, the right
//! Jacobian `Jr(w) = Jl(-w) = Jl(w)^T` satisfies `d/dt exp(w) = exp(w) S(Jr(w) w')`.

pub use crate::vector::{hat, vee};
use nalgebra::{Matrix3, Vector3};

/// Below this angle the Taylor branches are used (their truncation error is below
/// 1e-17 relative there; see the coefficient functions).
const SERIES_ANGLE: f64 = 0.5;

/// `sin(t) / t`.
fn sinc(t: f64) -> f64 {
    if t.abs() < SERIES_ANGLE {
        let t2 = t * t;
        // 1 - t^2/3! + t^4/5! - t^6/7! + t^8/9! - t^10/11!
        1.0 - t2 / 6.0
            * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))))
    } else {
        t.sin() / t
    }
}

/// `(1 - cos t) / t^2`, computed as `sinc(t/2)^2 / 2` (no cancellation anywhere).
fn one_minus_cos_over_t2(t: f64) -> f64 {
    let s = sinc(0.5 * t);
    0.5 * s * s
}

/// `(t - sin t) / t^3`.
fn t_minus_sin_over_t3(t: f64) -> f64 {
    if t.abs() < SERIES_ANGLE {
        let t2 = t * t;
        // sum_k (-1)^k t^(2k) / (2k+3)!
        (1.0 - t2 / 20.0
            * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0 * (1.0 - t2 / 156.0)))))
            / 6.0
    } else {
        (t - t.sin()) / (t * t * t)
    }
}

/// `1/t^2 - (1 + cos t) / (2 t sin t)`, the `S(w)^2` coefficient of the inverse Jacobians.
fn inverse_jacobian_coefficient(t: f64) -> f64 {
    if t.abs() < SERIES_ANGLE {
        let t2 = t * t;
        1.0 / 12.0
            + t2 * (1.0 / 720.0
                + t2 * (1.0 / 30240.0 + t2 * (1.0 / 1_209_600.0 + t2 / 47_900_160.0)))
    } else {
        let half = 0.5 * t;
        1.0 / (t * t) - half.cos() / (2.0 * t * half.sin())
    }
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
    let k = hat(w);
    Matrix3::identity() + k * sinc(t) + k * k * one_minus_cos_over_t2(t)
}

/// The rotation vector `w` with `exp(w) = r` and `|w| <= pi`.
///
/// `r` is assumed to be a rotation; for an input that is not orthogonal the result is
/// the log of a nearby rotation (the formulas use only its skew and symmetric parts).
/// At exactly `pi` the sign of the axis is arbitrary.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = vee(r); // sin(t) * axis
    let c = 0.5 * (r.trace() - 1.0); // cos(t)
    let s = v.norm();
    let t = s.atan2(c);
    if c > -0.5 {
        // t < 2 pi / 3: w = t / sin(t) * v, with sin(t) = |v|.
        return v / sinc(t);
    }
    // Near pi: the axis from the symmetric part, a a^T = (R + R^T - 2 c I) / (2 (1 - c)).
    let sym = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let aat = sym / (1.0 - c);
    let k = (0..3)
        .max_by(|&i, &j| aat[(i, i)].total_cmp(&aat[(j, j)]))
        .unwrap_or(0);
    let mut axis = aat.column(k).into_owned() / aat[(k, k)].max(f64::MIN_POSITIVE).sqrt();
    axis /= axis.norm();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * t
}

/// The left Jacobian `Jl(w) = I + (1 - cos t)/t^2 S(w) + (t - sin t)/t^3 S(w)^2`.
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    let k = hat(w);
    Matrix3::identity() + k * one_minus_cos_over_t2(t) + k * k * t_minus_sin_over_t3(t)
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
    Matrix3::identity() - k * 0.5 + k * k * inverse_jacobian_coefficient(t)
}

/// `Jr(w)^-1 = Jl(-w)^-1`.
pub fn right_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    left_jacobian_inverse(&-w)
}
