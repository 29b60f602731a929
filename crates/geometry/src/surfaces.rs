//! The built-in surfaces: the plane and sphere of Sections 3.4-3.5, the one-sheet
//! hyperboloid (3.17), the torus (3.23), an ellipsoid and a cylinder.
//!
//! Each is a [`Surface`] with `phi` written once; where the thesis prints a closed form
//! for `n` and `N` (or one is obvious) it overrides `normal_and_jacobian` with it, and
//! `tests/closed_forms.rs` checks it against the derivative of `phi` on the tangent
//! plane. Constructors validate their parameters and return a typed error.

use crate::Real;
use crate::error::GeometryError;
use crate::surface::{Surface, normal_and_jacobian_from_derivatives};
use crate::vector::norm;
use nalgebra::{Matrix3, Vector3};

/// The lengths a surface parameter may have: between [`MIN_LENGTH`] and
/// [`MAX_LENGTH`], so that the cubes of lengths the closed forms take (the torus's
/// `rho^3` in (3.25)) stay normal floats and `n`, `N` come out right; beyond them a
/// closed form would silently overflow or flush to zero.
pub const MIN_LENGTH: f64 = 1e-100;

/// See [`MIN_LENGTH`].
pub const MAX_LENGTH: f64 = 1e100;

/// `value` if a length in `[MIN_LENGTH, MAX_LENGTH]`, else the typed error naming the
/// surface parameter.
pub(crate) fn length(
    surface: &'static str,
    parameter: &'static str,
    value: f64,
) -> Result<f64, GeometryError> {
    if (MIN_LENGTH..=MAX_LENGTH).contains(&value) {
        Ok(value)
    } else {
        Err(GeometryError::InvalidParameter {
            surface,
            parameter,
            value,
            requirement: "must be a length in [1e-100, 1e100] (finite and > 0; cubes of lengths must stay normal floats)",
        })
    }
}

fn finite_vector(what: &'static str, v: &Vector3<f64>) -> Result<(), GeometryError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::DegenerateVector {
            what,
            value: [v.x, v.y, v.z],
        })
    }
}

fn constant<S: Real>(v: &Vector3<f64>) -> Vector3<S> {
    v.map(S::from_f64)
}

/// The plane through `point` with unit normal `normal`: `phi(x) = normal . (x - point)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    point: Vector3<f64>,
    normal: Vector3<f64>,
}

impl Plane {
    /// The plane through `point` normal to `normal` (normalised here, after rescaling,
    /// so any finite non-zero vector works, `1e-300` or `1e300` alike).
    ///
    /// # Errors
    /// [`GeometryError::DegenerateVector`] for a zero or non-finite `normal` or a
    /// non-finite `point`.
    pub fn new(point: Vector3<f64>, normal: Vector3<f64>) -> Result<Self, GeometryError> {
        finite_vector("plane point", &point)?;
        finite_vector("plane normal", &normal)?;
        let scale = normal.amax();
        let scaled = if scale > 0.0 { normal / scale } else { normal };
        let len = scaled.norm();
        if len == 0.0 || !len.is_finite() {
            return Err(GeometryError::DegenerateVector {
                what: "plane normal",
                value: [normal.x, normal.y, normal.z],
            });
        }
        Ok(Self {
            point,
            normal: scaled / len,
        })
    }

    /// The plane `x3 = 0` of Section 3.4, normal `e3`.
    pub fn horizontal() -> Self {
        Self {
            point: Vector3::zeros(),
            normal: Vector3::z(),
        }
    }

    /// A point of the plane.
    pub fn point(&self) -> &Vector3<f64> {
        &self.point
    }

    /// The unit normal.
    pub fn unit_normal(&self) -> &Vector3<f64> {
        &self.normal
    }
}

impl Surface for Plane {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        constant::<S>(&self.normal).dot(&(x - constant::<S>(&self.point)))
    }
    fn normal_and_jacobian<S: Real>(&self, _x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        (constant(&self.normal), Matrix3::zeros())
    }
    /// `max(1, |point|)`: `phi` subtracts the stored point.
    fn length_scale(&self) -> f64 {
        self.point.norm().max(1.0)
    }
}

/// The sphere `|x - center|^2 - radius^2 = 0` of (3.11); closed form `n = (x - c) / R`,
/// `N = I / R` (Section 3.5).
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    center: Vector3<f64>,
    radius: f64,
}

impl Sphere {
    /// The sphere of `radius` about `center`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] unless `radius` is a length in
    /// `[MIN_LENGTH, MAX_LENGTH]`;
    /// [`GeometryError::DegenerateVector`] for a non-finite `center`.
    pub fn new(center: Vector3<f64>, radius: f64) -> Result<Self, GeometryError> {
        finite_vector("sphere center", &center)?;
        Ok(Self {
            center,
            radius: length("sphere", "radius", radius)?,
        })
    }

    /// The sphere of `radius` about the origin.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] unless `radius` is a length in
    /// `[MIN_LENGTH, MAX_LENGTH]`.
    pub fn centered(radius: f64) -> Result<Self, GeometryError> {
        Self::new(Vector3::zeros(), radius)
    }

    /// The centre.
    pub fn center(&self) -> &Vector3<f64> {
        &self.center
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Surface for Sphere {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        let d = x - constant::<S>(&self.center);
        d.dot(&d) - S::from_f64(self.radius * self.radius)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let inv = S::from_f64(1.0 / self.radius);
        let n = (x - constant::<S>(&self.center)) * inv.clone();
        (n, Matrix3::identity() * inv)
    }
    fn length_scale(&self) -> f64 {
        self.radius
    }
}

/// The one-sheet circular hyperboloid `x1^2 + x2^2 - x3^2 - a^2 = 0` about `e3`, with
/// waist radius `a`; `a = 1` is (3.17). Closed form (3.18)-(3.19) generalised to `a`:
/// `n = (x1, x2, -x3) / w`, `w = sqrt(a^2 + 2 x3^2)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperboloid {
    waist: f64,
}

impl Hyperboloid {
    /// The hyperboloid with waist radius `waist`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] unless `waist` is a length in
    /// `[MIN_LENGTH, MAX_LENGTH]`.
    pub fn new(waist: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            waist: length("hyperboloid", "waist", waist)?,
        })
    }

    /// The hyperboloid (3.17): waist radius 1.
    pub fn unit() -> Self {
        Self { waist: 1.0 }
    }

    /// The waist radius.
    pub fn waist(&self) -> f64 {
        self.waist
    }
}

impl Surface for Hyperboloid {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        x[0].clone().square() + x[1].clone().square()
            - x[2].clone().square()
            - S::from_f64(self.waist * self.waist)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        // (3.18)-(3.19): the derivative of this extension of n off M.
        let (x1, x2, x3) = (x[0].clone(), x[1].clone(), x[2].clone());
        let w2 = S::from_f64(self.waist * self.waist) + S::from_f64(2.0) * x3.clone().square();
        let w = w2.clone().sqrt();
        let m = Vector3::new(x1, x2, -x3.clone());
        let n = &m / w.clone();
        let two_x3_over_w2 = S::from_f64(2.0) * x3 / w2;
        let mut big_n = Matrix3::from_diagonal(&Vector3::new(S::one(), S::one(), -S::one()));
        for (e, mi) in big_n.column_mut(2).iter_mut().zip(m.iter()) {
            *e -= mi.clone() * two_x3_over_w2.clone();
        }
        (n, big_n / w)
    }
    fn length_scale(&self) -> f64 {
        self.waist
    }
}

/// The torus `(R - sqrt(x1^2 + x2^2))^2 + x3^2 - r^2 = 0` of (3.23) about `e3`, major
/// radius `R`, minor radius `0 < r < R`; closed form (3.24)-(3.25).
#[derive(Debug, Clone, PartialEq)]
pub struct Torus {
    major: f64,
    minor: f64,
}

impl Torus {
    /// The torus with major radius `major` and minor radius `minor`, `0 < minor < major`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] unless both are finite and positive and
    /// `minor < major` (a ring torus; `minor >= major` touches or crosses the axis).
    pub fn new(major: f64, minor: f64) -> Result<Self, GeometryError> {
        let major = length("torus", "major_radius", major)?;
        let minor = length("torus", "minor_radius", minor)?;
        if minor >= major {
            return Err(GeometryError::InvalidParameter {
                surface: "torus",
                parameter: "minor_radius",
                value: minor,
                requirement: "must be < major_radius (a ring torus)",
            });
        }
        Ok(Self { major, minor })
    }

    /// The major radius `R`.
    pub fn major_radius(&self) -> f64 {
        self.major
    }

    /// The minor radius `r`.
    pub fn minor_radius(&self) -> f64 {
        self.minor
    }

    /// The point at angle `u` about the axis `e3` and `v` about the tube (`v = 0` on the
    /// outer equator): `((R + r cos v) cos u, (R + r cos v) sin u, r sin v)`.
    pub fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let rho = self.major + self.minor * v.cos();
        Vector3::new(rho * u.cos(), rho * u.sin(), self.minor * v.sin())
    }
}

impl Surface for Torus {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        let rho = (x[0].clone().square() + x[1].clone().square()).sqrt();
        (S::from_f64(self.major) - rho).square() + x[2].clone().square()
            - S::from_f64(self.minor * self.minor)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let (x1, x2, x3) = (x[0].clone(), x[1].clone(), x[2].clone());
        let rho = (x1.clone().square() + x2.clone().square()).sqrt();
        let big_r = S::from_f64(self.major);
        let inv_r = S::from_f64(1.0 / self.minor);
        // (3.24)
        let radial = (rho.clone() - big_r.clone()) / rho.clone();
        let n = Vector3::new(x1.clone() * radial.clone(), x2.clone() * radial, x3) * inv_r.clone();
        // (3.25)
        let k = big_r / rho.powi(3);
        let z = S::zero();
        let big_n = Matrix3::new(
            S::one() - k.clone() * x2.clone().square(),
            k.clone() * x1.clone() * x2.clone(),
            z.clone(),
            k.clone() * x1.clone() * x2,
            S::one() - k * x1.square(),
            z.clone(),
            z.clone(),
            z,
            S::one(),
        ) * inv_r;
        (n, big_n)
    }
    /// `R + r`: near the hole, `R - rho` carries the rounding of `R`.
    fn length_scale(&self) -> f64 {
        self.major + self.minor
    }
}

/// The ellipsoid `(x1/a)^2 + (x2/b)^2 + (x3/c)^2 - 1 = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    semi_axes: Vector3<f64>,
}

impl Ellipsoid {
    /// The ellipsoid with semi-axes `(a, b, c)`, each a length in
    /// `[MIN_LENGTH, MAX_LENGTH]`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] naming the first offending semi-axis.
    pub fn new(semi_axes: [f64; 3]) -> Result<Self, GeometryError> {
        let names = ["semi_axes[0]", "semi_axes[1]", "semi_axes[2]"];
        for (a, name) in semi_axes.iter().zip(names) {
            length("ellipsoid", name, *a)?;
        }
        Ok(Self {
            semi_axes: Vector3::from(semi_axes),
        })
    }

    /// The semi-axes.
    pub fn semi_axes(&self) -> &Vector3<f64> {
        &self.semi_axes
    }
}

impl Surface for Ellipsoid {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        x.iter()
            .zip(self.semi_axes.iter())
            .map(|(xi, a)| (xi.clone() / S::from_f64(*a)).square())
            .fold(-S::one(), |acc, t| acc + t)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let d = self.semi_axes.map(|a| 2.0 / (a * a));
        let g = Vector3::from_iterator(
            x.iter()
                .zip(d.iter())
                .map(|(xi, di)| S::from_f64(*di) * xi.clone()),
        );
        let h = Matrix3::from_diagonal(&constant(&d));
        normal_and_jacobian_from_derivatives(&g, &h)
    }
    fn length_scale(&self) -> f64 {
        self.semi_axes.max()
    }
}

/// The circular cylinder `x1^2 + x2^2 - r^2 = 0` about `e3`; closed form
/// `n = (x1, x2, 0) / r`, `N = diag(1, 1, 0) / r`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    radius: f64,
}

impl Cylinder {
    /// The cylinder of `radius` about the `e3` axis.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] unless `radius` is a length in
    /// `[MIN_LENGTH, MAX_LENGTH]`.
    pub fn new(radius: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            radius: length("cylinder", "radius", radius)?,
        })
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Surface for Cylinder {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        x[0].clone().square() + x[1].clone().square() - S::from_f64(self.radius * self.radius)
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        let inv = S::from_f64(1.0 / self.radius);
        let n = Vector3::new(
            x[0].clone() * inv.clone(),
            x[1].clone() * inv.clone(),
            S::zero(),
        );
        let big_n = Matrix3::from_diagonal(&Vector3::new(inv.clone(), inv, S::zero()));
        (n, big_n)
    }
    fn length_scale(&self) -> f64 {
        self.radius
    }
}

/// `|grad phi(x)|`, for checks that a normal exists at `x`.
pub fn gradient_norm<M: Surface>(surface: &M, x: &Vector3<f64>) -> f64 {
    norm(&surface.gradient(x))
}
