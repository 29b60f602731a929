//! The built-in surfaces at several parameter choices, shared by the integration tests,
//! and a macro running one generic check over all of them.

#![allow(dead_code, clippy::unwrap_used)] // shared by several test crates; helpers outside #[test] fns

use chaplygin_geometry::{Cylinder, Ellipsoid, Hyperboloid, Plane, Sphere, Torus};
use nalgebra::Vector3;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};

pub(crate) fn planes() -> Vec<Plane> {
    vec![
        Plane::horizontal(),
        Plane::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(1.0, -1.0, 2.0)).unwrap(),
        Plane::new(Vector3::new(0.0, 0.0, -5.0), Vector3::new(0.0, 1e-3, 1.0)).unwrap(),
    ]
}

pub(crate) fn spheres() -> Vec<Sphere> {
    vec![
        Sphere::centered(1.0).unwrap(),
        Sphere::new(Vector3::new(1.0, -2.0, 0.5), 3.0).unwrap(),
        Sphere::centered(0.2).unwrap(),
    ]
}

pub(crate) fn hyperboloids() -> Vec<Hyperboloid> {
    vec![
        Hyperboloid::unit(),
        Hyperboloid::new(2.5).unwrap(),
        Hyperboloid::new(0.3).unwrap(),
    ]
}

pub(crate) fn tori() -> Vec<Torus> {
    vec![
        Torus::new(5.0, 2.0).unwrap(),
        Torus::new(1.0, 0.3).unwrap(),
        Torus::new(3.0, 2.9).unwrap(),
    ]
}

pub(crate) fn ellipsoids() -> Vec<Ellipsoid> {
    vec![
        Ellipsoid::new([1.0, 2.0, 3.0]).unwrap(),
        Ellipsoid::new([0.5, 0.5, 4.0]).unwrap(),
        Ellipsoid::new([3.0, 1.0, 0.2]).unwrap(),
    ]
}

pub(crate) fn cylinders() -> Vec<Cylinder> {
    vec![
        Cylinder::new(1.0).unwrap(),
        Cylinder::new(0.25).unwrap(),
        Cylinder::new(4.0).unwrap(),
    ]
}

/// The smallest length scale of a surface (for offsets and tolerances): the radius of
/// curvature bound below which the surface bends.
pub(crate) trait Scale {
    fn scale(&self) -> f64;
}
impl Scale for Plane {
    fn scale(&self) -> f64 {
        1.0
    }
}
impl Scale for Sphere {
    fn scale(&self) -> f64 {
        self.radius()
    }
}
impl Scale for Hyperboloid {
    fn scale(&self) -> f64 {
        self.waist()
    }
}
impl Scale for Torus {
    fn scale(&self) -> f64 {
        self.minor_radius()
    }
}
impl Scale for Ellipsoid {
    fn scale(&self) -> f64 {
        let a = self.semi_axes();
        // Smallest radius of curvature of an ellipsoid: min over pairs of a_i^2 / a_j.
        let mut m = f64::INFINITY;
        for i in 0..3 {
            for j in 0..3 {
                m = m.min(a[i] * a[i] / a[j]);
            }
        }
        m
    }
}
impl Scale for Cylinder {
    fn scale(&self) -> f64 {
        self.radius()
    }
}

/// Runs `$check(name, &surface)` for every built-in surface of the lists above; `$check`
/// is a generic function.
#[macro_export]
macro_rules! for_each_builtin {
    ($check:ident) => {{
        for s in common::planes() {
            $check("plane", &s);
        }
        for s in common::spheres() {
            $check("sphere", &s);
        }
        for s in common::hyperboloids() {
            $check("hyperboloid", &s);
        }
        for s in common::tori() {
            $check("torus", &s);
        }
        for s in common::ellipsoids() {
            $check("ellipsoid", &s);
        }
        for s in common::cylinders() {
            $check("cylinder", &s);
        }
    }};
}

/// The proptest configuration of every property test: fixed seed, no persistence file.
pub(crate) fn proptest_config(seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}
