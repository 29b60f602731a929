//! The surface abstraction: a two-dimensional manifold `M = {x in R^3 : phi(x) = 0}`
//! (Section 3.2), with its unit normal `n(x) = grad phi / |grad phi|` and the matrix
//! `N(x) = dn/dx` that the kinematics (3.2), (4.5), (5.3)-(5.4) use.
//!
//! A surface is written once, as `phi` generic over [`Real`]. Everything else has a
//! default derived from that one definition by exact forward-mode differentiation
//! ([`jet`](crate::jet)): the gradient, the Hessian, `n`, and
//! `N = (I - n n^T) Hess(phi) / |grad phi|`, the Jacobian of `grad phi / |grad phi|`.
//! A built-in may override `normal_and_jacobian` with a cheaper closed form (the thesis
//! prints (3.18)-(3.19) and (3.24)-(3.25)); such a closed form may extend `n` differently
//! off the surface, so it must agree with the default on the tangent plane, where the
//! dynamics live (`tests/closed_forms.rs` checks this for every built-in).

use crate::Real;
use crate::jet::value_gradient_hessian;
use crate::vector::{norm, outer};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;

/// A smooth surface `M = {phi(x) = 0}` in `R^3` with `grad phi != 0` on `M`.
///
/// Implement [`phi`](Surface::phi) (generic over the scalar) to plug in a new surface;
/// every other method has an exact default derived from it.
///
/// ```
/// use chaplygin_geometry::{Real, Surface};
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
///
/// /// The paraboloid x3 = x1^2 + x2^2.
/// #[derive(Debug)]
/// struct Paraboloid;
/// impl Surface for Paraboloid {
///     fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
///         x[0].clone().square() + x[1].clone().square() - x[2].clone()
///     }
/// }
/// let (n, big_n) = Paraboloid.normal_and_jacobian(&Vector3::new(0.0, 0.0, 0.0));
/// assert_relative_eq!(n, Vector3::new(0.0, 0.0, -1.0));
/// // At the vertex the shape operator is twice the identity on the tangent plane.
/// assert_relative_eq!(big_n[(0, 0)], 2.0);
/// ```
pub trait Surface: Debug + Send + Sync {
    /// The defining function `phi`, written once for every scalar.
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S;

    /// `grad phi(x)`.
    fn gradient<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        value_gradient_hessian(|y| self.phi(y), x).1
    }

    /// The Hessian of `phi` at `x`.
    fn hessian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        value_gradient_hessian(|y| self.phi(y), x).2
    }

    /// The unit normal `n(x)` and `N(x) = dn/dx` in one pass (the hot path of every
    /// vector field).
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let (_, g, h) = value_gradient_hessian(|y| self.phi(y), x);
        normal_and_jacobian_from_derivatives(&g, &h)
    }

    /// The unit normal `n(x) = grad phi / |grad phi|`.
    fn normal<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        self.normal_and_jacobian(x).0
    }

    /// `N(x) = dn/dx`.
    fn normal_jacobian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        self.normal_and_jacobian(x).1
    }

    /// The size of the surface's features (a radius, a waist, `R + r`), for tolerances
    /// that scale with the problem: a distance to `M` is judged relative to
    /// `max(|x|, length_scale)` ([`relative_distance`], the projection's stopping rule).
    ///
    /// The rounding floor of the Newton step `|phi| / |grad phi|` is a few `eps` times
    /// the coordinates and lengths that enter `phi`, so a built-in returns its largest
    /// length. The default, 1, makes tolerances absolute below unit size.
    fn length_scale(&self) -> f64 {
        1.0
    }
}

/// `M` with the normal extended off `M` as the normalised gradient, `n = grad phi /
/// |grad phi|` and `N = (I - n n^T) Hess(phi) / |grad phi|`, in place of a built-in's
/// closed form (such as the torus's (3.24)-(3.25), which is not unit off `M`).
///
/// On `M` the two agree; off `M` only this one keeps `|n| = 1`, and then
/// `(n . gamma)' = V gamma^T N gamma (1 - |n|^2) = 0` along the knife edge's and the
/// disk's ambient equations, so their `Q` (`phi = 0`, `|gamma| = 1`, `n . gamma = 0`) is
/// invariant: an integration without projection drifts off `Q` only by its own truncation
/// error instead of amplifying it (docs/integrator.md). Costs a jet evaluation of `phi`
/// per normal.
///
/// ```
/// use chaplygin_geometry::{surface::UnitNormal, Surface, Torus};
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// let torus = Torus::new(5.0, 2.0).unwrap();
/// let off = Vector3::new(7.5, 0.0, 0.0); // 0.5 outside the tube
/// assert_relative_eq!(torus.normal(&off).norm(), 1.25, epsilon = 1e-15);
/// assert_relative_eq!(UnitNormal(torus).normal(&off).norm(), 1.0, epsilon = 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct UnitNormal<M>(pub M);

impl<M: Surface> Surface for UnitNormal<M> {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        self.0.phi(x)
    }
    fn gradient<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        self.0.gradient(x)
    }
    fn hessian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        self.0.hessian(x)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let (_, g, h) = value_gradient_hessian(|y| self.0.phi(y), x);
        normal_and_jacobian_from_derivatives(&g, &h)
    }
    fn length_scale(&self) -> f64 {
        self.0.length_scale()
    }
}

/// The first-order distance of `x` to `M`, `|phi(x)| / |grad phi(x)|`, relative to
/// `max(|x|, length_scale)`: the scale-free measure of "on the surface" that the
/// on-`Q` checks of every system use (an absolute `|phi|` has the units of `phi`, and
/// its rounding floor grows with the square of the scale for a sphere).
///
/// Infinite where `grad phi` vanishes with `phi != 0` or `phi = 0` (no normal: not a
/// regular point of `M`); NaN for a non-finite `x`.
///
/// ```
/// use chaplygin_geometry::{surface::relative_distance, Sphere};
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// // A sphere of radius 1000 and a point 1e-6 above it: relative distance 1e-9.
/// let s = Sphere::centered(1000.0).unwrap();
/// let d = relative_distance(&s, &Vector3::new(0.0, 0.0, 1000.0 + 1e-6));
/// assert_relative_eq!(d, 1e-9, max_relative = 1e-6);
/// ```
pub fn relative_distance<M: Surface + ?Sized>(surface: &M, x: &Vector3<f64>) -> f64 {
    let phi = surface.phi(x);
    let g = surface.gradient(x).norm();
    if x.iter().any(|c| !c.is_finite()) || phi.is_nan() || g.is_nan() {
        return f64::NAN;
    }
    if g == 0.0 {
        return f64::INFINITY;
    }
    phi.abs() / (g * scale_at(surface, x))
}

/// The length a distance near `x` is judged against: `max(|x|, length_scale)` (the
/// size of the coordinates, or of the surface's features where those are larger).
pub fn scale_at<M: Surface + ?Sized>(surface: &M, x: &Vector3<f64>) -> f64 {
    x.norm().max(surface.length_scale())
}

/// `n = g / |g|` and `N = (I - n n^T) H / |g|` from the gradient `g` and Hessian `H` of
/// `phi`: the exact Jacobian of `grad phi / |grad phi|` (see `docs/geometry.md`).
pub fn normal_and_jacobian_from_derivatives<S: Real>(
    g: &Vector3<S>,
    h: &Matrix3<S>,
) -> (Vector3<S>, Matrix3<S>) {
    let len = norm(g);
    let n = g / len.clone();
    let projector = Matrix3::identity() - outer(&n, &n);
    let big_n = projector * h / len;
    (n, big_n)
}

impl<T: Surface + ?Sized> Surface for &T {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        (**self).phi(x)
    }
    fn gradient<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        (**self).gradient(x)
    }
    fn hessian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        (**self).hessian(x)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        (**self).normal_and_jacobian(x)
    }
    fn normal<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        (**self).normal(x)
    }
    fn normal_jacobian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        (**self).normal_jacobian(x)
    }
    fn length_scale(&self) -> f64 {
        (**self).length_scale()
    }
}
