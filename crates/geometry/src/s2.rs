//! Helpers on the unit sphere S^2 and on great circles of any sphere: angles between
//! directions (always `atan2`, never `acos` or a bare `atan`: see `../ERRATA.md`), the
//! rotation taking one direction to another, great-circle geodesics and parallel
//! transport along them.
//!
//! Degenerate inputs are handled, not refused: equal directions give the identity and
//! a zero angle; opposite directions rotate by `pi` about
//! [`any_perpendicular`] of the first.

use crate::so3;
use nalgebra::{Matrix3, Vector3};

/// The unsigned angle in `[0, pi]` between `a` and `b` (any lengths, non-zero):
/// `atan2(|a x b|, a . b)`, accurate at `0` and `pi` where `acos` is not.
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The signed angle in `(-pi, pi]` of the turn about `axis` (a unit vector) taking the
/// direction `a` to `b`, both perpendicular to `axis`: `atan2(axis . (a x b), a . b)`.
pub fn signed_angle(a: &Vector3<f64>, b: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    axis.dot(&a.cross(b)).atan2(a.dot(b))
}

/// A unit vector perpendicular to `v`: `v` crossed with the standard basis vector least
/// aligned with it, normalised. Deterministic; `v` is rescaled first, so tiny (`1e-300`)
/// and huge (`1e300`) vectors work. For `v = 0`, which every vector is perpendicular to,
/// it returns `e1`.
///
/// ```
/// use chaplygin_geometry::s2::any_perpendicular;
/// use nalgebra::Vector3;
/// let v = Vector3::new(0.0, 3.0, 4.0);
/// let p = any_perpendicular(&v);
/// assert!(p.dot(&v).abs() <= 1e-15 && (p.norm() - 1.0).abs() <= 1e-15);
/// ```
pub fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let scale = v.amax();
    if scale == 0.0 {
        return Vector3::x();
    }
    let u = if scale.is_finite() { v / scale } else { *v };
    let e = Vector3::ith(u.iamin(), 1.0);
    u.cross(&e).normalize()
}

/// A great-circle arc on the unit sphere: rotation by `angle` about the unit `axis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreatCircleArc {
    /// The unit axis (the arc's plane normal), `a x b / |a x b|` when defined.
    pub axis: Vector3<f64>,
    /// The arc angle in `[0, pi]`.
    pub angle: f64,
}

impl GreatCircleArc {
    /// The shortest arc from unit `a` to unit `b`. Equal directions give angle 0 about
    /// [`any_perpendicular`]`(a)`; opposite ones angle `pi` about it (every great circle
    /// through `a` is then a geodesic).
    ///
    /// The axis is made perpendicular to `a` to rounding: for nearly antipodal inputs
    /// `a x b` is tiny and its rounding error (`~eps` absolute) has a component along `a`
    /// of relative size `eps / |a x b|`, which a half turn would turn into an error
    /// `~eps / |a x b|` in `R a` (`1e-4` at `1e-12` off antipodal). Removing it keeps
    /// `R a = b` to a few ulps for every pair.
    ///
    /// ```
    /// use chaplygin_geometry::s2::GreatCircleArc;
    /// use nalgebra::Vector3;
    /// let a = Vector3::new(1.0, 0.0, 0.0);
    /// let b = Vector3::new(-1.0, 1e-12, 0.0).normalize();
    /// let arc = GreatCircleArc::between(&a, &b);
    /// assert!((arc.rotation() * a - b).norm() <= 1e-15);
    /// ```
    pub fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        let c = a.cross(b);
        let s = c.norm();
        let angle = s.atan2(a.dot(b));
        let axis = if s > 0.0 && s.is_finite() {
            let u = c / s;
            let u = u - a * (u.dot(a) / a.norm_squared());
            let len = u.norm();
            if len > 0.0 && len.is_finite() {
                u / len
            } else {
                any_perpendicular(a)
            }
        } else {
            any_perpendicular(a)
        };
        Self { axis, angle }
    }

    /// The rotation of the whole arc, `exp(angle axis)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        so3::exp(&(self.axis * self.angle))
    }

    /// The point at fraction `s` in `[0, 1]` of the arc from `a`.
    pub fn point(&self, a: &Vector3<f64>, s: f64) -> Vector3<f64> {
        so3::exp(&(self.axis * (self.angle * s))) * a
    }

    /// The length of the arc on a sphere of `radius`.
    pub fn length(&self, radius: f64) -> f64 {
        self.angle * radius
    }
}

/// The rotation about `a x b` that takes the unit vector `a` to the unit vector `b`
/// (identity when equal; a half turn about [`any_perpendicular`]`(a)` when opposite).
pub fn rotation_between(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    GreatCircleArc::between(a, b).rotation()
}

/// The great-circle distance between `a` and `b` on the sphere of `radius` about the
/// origin (the points are normalised first).
pub fn geodesic_length(a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> f64 {
    angle_between(a, b) * radius
}

/// Parallel transport of a tangent vector `v` at `a` along the shortest great circle to
/// `b` (unit vectors): the arc's rotation applied to `v`.
pub fn parallel_transport(a: &Vector3<f64>, b: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    rotation_between(a, b) * v
}
