//! Shared inputs of the control tests: the surfaces and a start on each.
#![allow(dead_code, clippy::unwrap_used)] // each test file uses a part; unwrap fails the test

use chaplygin_geometry::{AnySurface, FormulaSurface, Plane, Sphere, Torus};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge, RollingDisk, RollingDiskState};
use nalgebra::{SVector, Vector3};

/// Plane, unit sphere, torus (2, 0.7) and an implicit quartic surface.
pub(crate) fn surfaces() -> Vec<(&'static str, AnySurface)> {
    vec![
        ("plane", Plane::horizontal().into()),
        ("sphere", Sphere::centered(1.0).unwrap().into()),
        ("torus", Torus::new(2.0, 0.7).unwrap().into()),
        (
            "formula",
            FormulaSurface::new("x1^2 + 2*x2^2 + x3^2 + 0.2*x1^2*x3^2 - 1")
                .unwrap()
                .into(),
        ),
    ]
}

/// A point near each surface (projected by the systems) and a heading guess.
pub(crate) fn guess(name: &str) -> (Vector3<f64>, Vector3<f64>) {
    match name {
        "plane" => (Vector3::new(0.3, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.0)),
        "torus" => (Vector3::new(2.5, 0.3, 0.3), Vector3::new(0.2, 1.0, 0.1)),
        _ => (Vector3::new(0.6, 0.3, 0.6), Vector3::new(0.1, 1.0, -0.2)),
    }
}

pub(crate) fn knife_start(name: &str, surface: &AnySurface) -> SVector<f64, 6> {
    let knife = KnifeEdge::new(surface.clone());
    let (x, h) = guess(name);
    let mut q = SVector::<f64, 6>::zeros();
    q.fixed_rows_mut::<3>(0).copy_from(&x);
    q.fixed_rows_mut::<3>(3).copy_from(&h);
    knife.project(&q).unwrap()
}

pub(crate) fn disk_start(
    name: &str,
    surface: &AnySurface,
    roll: f64,
    steer: f64,
) -> SVector<f64, 8> {
    let disk = RollingDisk::new(surface.clone(), 0.3).unwrap();
    let q = knife_start(name, surface);
    let state = RollingDiskState {
        x: q.fixed_rows::<3>(0).into_owned(),
        heading: q.fixed_rows::<3>(3).into_owned(),
        roll_rate: roll,
        steer_rate: steer,
    };
    disk.project(&state.to_vector()).unwrap()
}
