//! Seeded random configurations on the built-in surfaces, shared by the systems tests.

#![allow(dead_code, clippy::unwrap_used)] // shared by several test crates; helpers outside #[test] fns

use chaplygin_geometry::{Cylinder, Ellipsoid, Hyperboloid, Plane, Sphere, Surface, Torus};
use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

pub(crate) fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A point on `surface` from its parametrisation at random parameters `(u, v)` in [0, 1)^2.
pub(crate) trait Parametrised: Surface {
    fn point(&self, u: f64, v: f64) -> Vector3<f64>;
}

impl Parametrised for Plane {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let n = self.unit_normal();
        let a = chaplygin_geometry::s2::any_perpendicular(n);
        let b = n.cross(&a);
        self.point() + a * (8.0 * u - 4.0) + b * (8.0 * v - 4.0)
    }
}
impl Parametrised for Sphere {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let (th, z) = (2.0 * PI * u, 2.0 * v - 1.0);
        let s = (1.0 - z * z).sqrt();
        self.center() + Vector3::new(s * th.cos(), s * th.sin(), z) * self.radius()
    }
}
impl Parametrised for Torus {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let (a, b) = (2.0 * PI * u, 2.0 * PI * v);
        let rho = self.major_radius() + self.minor_radius() * b.cos();
        Vector3::new(rho * a.cos(), rho * a.sin(), self.minor_radius() * b.sin())
    }
}
impl Parametrised for Hyperboloid {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let (a, z) = (2.0 * PI * u, 6.0 * v - 3.0);
        let rho = (self.waist() * self.waist() + z * z).sqrt();
        Vector3::new(rho * a.cos(), rho * a.sin(), z)
    }
}
impl Parametrised for Ellipsoid {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let (th, z) = (2.0 * PI * u, 2.0 * v - 1.0);
        let s = (1.0 - z * z).sqrt();
        self.semi_axes()
            .component_mul(&Vector3::new(s * th.cos(), s * th.sin(), z))
    }
}
impl Parametrised for Cylinder {
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        let a = 2.0 * PI * u;
        Vector3::new(
            self.radius() * a.cos(),
            self.radius() * a.sin(),
            6.0 * v - 3.0,
        )
    }
}

/// A random point of `surface` and a random unit tangent vector there.
pub(crate) fn point_and_heading<M: Parametrised>(
    surface: &M,
    rng: &mut StdRng,
) -> (Vector3<f64>, Vector3<f64>) {
    let x = surface.point(rng.random(), rng.random());
    let n = surface.normal(&x);
    let e = Vector3::new(
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
    );
    let t = e - n * n.dot(&e);
    (x, t.normalize())
}

/// A random rotation.
pub(crate) fn rotation(rng: &mut StdRng) -> Matrix3<f64> {
    let w = Vector3::new(
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
    ) * 6.0;
    chaplygin_geometry::so3::exp(&w)
}

/// Runs `check` on every built-in surface (with non-trivial parameters).
pub(crate) fn surfaces() -> (Plane, Sphere, Torus, Hyperboloid, Ellipsoid, Cylinder) {
    (
        Plane::new(Vector3::new(0.3, -0.2, 1.0), Vector3::new(0.2, -0.4, 1.0)).unwrap(),
        Sphere::new(Vector3::new(0.5, -1.0, 0.25), 2.0).unwrap(),
        Torus::new(5.0, 2.0).unwrap(),
        Hyperboloid::unit(),
        Ellipsoid::new([3.0, 2.0, 1.5]).unwrap(),
        Cylinder::new(1.5).unwrap(),
    )
}
