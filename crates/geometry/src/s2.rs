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

/// A unit vector perpendicular to `v` (non-zero): `v` crossed with the standard basis
/// vector least aligned with it, normalised. Deterministic.
pub fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let e = Vector3::ith(v.iamin(), 1.0);
    v.cross(&e).normalize()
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
    pub fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        let c = a.cross(b);
        let s = c.norm();
        let angle = s.atan2(a.dot(b));
        let axis = if s > 0.0 && s.is_finite() {
            c / s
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
