//! The Runge-Kutta-Munthe-Kaas method of order 4 on `R^N x SO(3)`.
//!
//! For `z' = g(t, z, R)`, `R' = S(Omega(t, z, R)) R`, write `R(t) = exp(S(theta(t))) R0`.
//! Since `d/dt exp(theta) = S(Jl(theta) theta') exp(theta)` (left Jacobian, see
//! `chaplygin_geometry::so3`), `theta` solves the Euclidean equation
//! `theta' = Jl(theta)^-1 Omega` with `theta(0) = 0`. RKMK4 applies the classical RK4
//! stages to `(z, theta)` jointly and maps back with `R1 = exp(theta1) R0`: the result is
//! a rotation to rounding (no projection), and the method has order 4.

use chaplygin_geometry::so3;
use nalgebra::{Matrix3, SVector, Vector3};

/// One RKMK4 step of size `h` from `(t, z, R)` (four evaluations of `f`, which returns
/// `(z', Omega)`).
///
/// ```
/// use chaplygin_integrator::rkmk::rkmk4_step;
/// use chaplygin_geometry::so3;
/// use nalgebra::{Matrix3, SVector, Vector3};
/// use approx::assert_relative_eq;
/// // Constant angular velocity: the step is exp(h Omega) R exactly.
/// let omega = Vector3::new(0.3, -1.0, 2.0);
/// let mut f = |_t: f64, _z: &SVector<f64, 1>, _r: &Matrix3<f64>| (SVector::from([1.0]), omega);
/// let (z, r) = rkmk4_step(&mut f, 0.0, &SVector::from([0.0]), &Matrix3::identity(), 0.5);
/// assert_relative_eq!(z[0], 0.5, epsilon = 1e-15);
/// assert_relative_eq!(r, so3::exp(&(omega * 0.5)), epsilon = 1e-14);
/// ```
pub fn rkmk4_step<F, const N: usize>(
    f: &mut F,
    t: f64,
    z: &SVector<f64, N>,
    r: &Matrix3<f64>,
    h: f64,
) -> (SVector<f64, N>, Matrix3<f64>)
where
    F: FnMut(f64, &SVector<f64, N>, &Matrix3<f64>) -> (SVector<f64, N>, Vector3<f64>),
{
    let half = 0.5 * h;
    // Stage 1: theta = 0, dexp^-1 = I.
    let (k1, u1) = f(t, z, r);
    // Stage 2.
    let th2 = u1 * half;
    let (k2, w2) = f(t + half, &(z + k1 * half), &(so3::exp(&th2) * r));
    let u2 = so3::left_jacobian_inverse(&th2) * w2;
    // Stage 3.
    let th3 = u2 * half;
    let (k3, w3) = f(t + half, &(z + k2 * half), &(so3::exp(&th3) * r));
    let u3 = so3::left_jacobian_inverse(&th3) * w3;
    // Stage 4.
    let th4 = u3 * h;
    let (k4, w4) = f(t + h, &(z + k3 * h), &(so3::exp(&th4) * r));
    let u4 = so3::left_jacobian_inverse(&th4) * w4;
    let sixth = h / 6.0;
    let z1 = z + (k1 + (k2 + k3) * 2.0 + k4) * sixth;
    let theta = (u1 + (u2 + u3) * 2.0 + u4) * sixth;
    (z1, so3::exp(&theta) * r)
}
