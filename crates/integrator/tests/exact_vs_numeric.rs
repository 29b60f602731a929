//! Every numerical method against `simulate_exact` for the knife edge and the rolling
//! disk on the plane and the sphere.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{Plane, Sphere, Surface};
use chaplygin_integrator::{
    IntegratorConfig, IntegratorError, Method, Segment, simulate, simulate_exact,
};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeState, RollingDisk,
    RollingDiskState,
};
use nalgebra::{SVector, Vector2, Vector3};

/// Each method with the tolerance it meets on these ~8 s runs with rates <= 1.5:
/// DOP853 and DOPRI5 at 1e-13 have global errors ~1e-12 (1e-10 allowed); RK4 at
/// dt = 1e-3 has C dt^4 T ~ 1e-12 (1e-10 allowed); with and without projection.
fn methods() -> Vec<(IntegratorConfig, f64)> {
    let base = IntegratorConfig::default()
        .with_rtol(1e-13)
        .with_atol(1e-13);
    let mut out = Vec::new();
    for project in [true, false] {
        for method in [Method::Dop853, Method::Dopri5, Method::Rk4 { dt: 1e-3 }] {
            out.push((base.with_method(method).with_project(project), 1e-10));
        }
    }
    out
}

fn compare<Sys, const N: usize>(system: &Sys, q0: &SVector<f64, N>, segments: &[Segment<2>])
where
    Sys: ControlAffine<N, 2> + ConfigurationManifold<N> + ExactFlow<N, 2>,
{
    let exact = simulate_exact(system, q0, segments, Some(0.25)).unwrap();
    assert_eq!(exact.segment_ends.len(), segments.len());
    for (config, tol) in methods() {
        let traj = simulate(system, q0, segments, &config, Some(0.25)).unwrap();
        assert_eq!(traj.samples.len(), exact.samples.len());
        for (a, b) in traj.samples.iter().zip(&exact.samples) {
            assert_eq!(a.t, b.t);
            assert_relative_eq!(a.state, b.state, epsilon = tol);
        }
        for (a, b) in traj.segment_ends.iter().zip(&exact.segment_ends) {
            assert_relative_eq!(a, b, epsilon = tol);
        }
    }
}

fn knife_segments() -> Vec<Segment<2>> {
    vec![
        Segment::new(1.3, Vector2::new(1.0, 0.0)),
        Segment::new(0.9, Vector2::new(0.0, -1.2)),
        Segment::new(2.2, Vector2::new(0.8, 0.6)),
        Segment::new(0.0, Vector2::new(5.0, 5.0)),
        Segment::new(1.7, Vector2::new(-1.5, 0.4)),
    ]
}

/// Schedules the rolling disk's closed form covers: from rates (0.7, 0.4), a circle at
/// constant rates; from (0.7, 0), roll accelerations while not steering and steer
/// accelerations while not rolling.
fn disk_cases() -> [((f64, f64), Vec<Segment<2>>); 2] {
    [
        ((0.7, 0.4), vec![Segment::new(3.0, Vector2::new(0.0, 0.0))]),
        (
            (0.7, 0.0),
            vec![
                Segment::new(1.5, Vector2::new(0.0, 0.0)), // geodesic roll
                Segment::new(2.0, Vector2::new(-0.35, 0.0)), // roll rate 0.7 -> 0
                Segment::new(1.5, Vector2::new(0.0, 0.8)), // turn on the spot, speeding up
                Segment::new(1.5, Vector2::new(0.0, -0.8)), // ... and slowing down to 0
                Segment::new(1.0, Vector2::new(0.9, 0.0)), // roll from rest
            ],
        ),
    ]
}

fn tangent_heading<M: Surface>(surface: &M, x: &Vector3<f64>) -> Vector3<f64> {
    let n = surface.normal(x);
    let v = Vector3::new(0.2, 1.0, -0.4);
    (v - n * n.dot(&v)).normalize()
}

#[test]
fn knife_edge_on_the_plane() {
    let plane = Plane::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.3, -0.2, 1.0)).unwrap();
    let x = Vector3::new(0.0, 0.0, 1.0);
    let q0 = KnifeEdgeState {
        x,
        heading: tangent_heading(&plane, &x),
    }
    .to_vector();
    compare(&KnifeEdge::new(plane), &q0, &knife_segments());
}

#[test]
fn knife_edge_on_the_sphere() {
    let sphere = Sphere::new(Vector3::new(1.0, 0.0, -1.0), 1.5).unwrap();
    let x = Vector3::new(1.0, 0.0, -1.0) + Vector3::new(0.3, 0.5, 0.8).normalize() * 1.5;
    let q0 = KnifeEdgeState {
        x,
        heading: tangent_heading(&sphere, &x),
    }
    .to_vector();
    compare(&KnifeEdge::new(sphere), &q0, &knife_segments());
}

fn disk_state<M: Surface>(surface: &M, x: Vector3<f64>, rates: (f64, f64)) -> SVector<f64, 8> {
    RollingDiskState {
        x,
        heading: tangent_heading(surface, &x),
        roll_rate: rates.0,
        steer_rate: rates.1,
    }
    .to_vector()
}

#[test]
fn rolling_disk_on_the_plane() {
    let plane = Plane::horizontal();
    for (rates, segments) in disk_cases() {
        let q0 = disk_state(&plane, Vector3::new(1.0, 2.0, 0.0), rates);
        compare(
            &RollingDisk::new(plane.clone(), 0.5).unwrap(),
            &q0,
            &segments,
        );
    }
}

#[test]
fn rolling_disk_on_the_sphere() {
    let sphere = Sphere::centered(3.0).unwrap();
    for (rates, segments) in disk_cases() {
        let q0 = disk_state(&sphere, Vector3::new(0.0, 3.0, 0.0), rates);
        compare(
            &RollingDisk::new(sphere.clone(), 0.5).unwrap(),
            &q0,
            &segments,
        );
    }
}

#[test]
fn exact_is_not_applicable_where_there_is_no_closed_form() {
    // Rolling and steering accelerations at once: no closed form.
    let disk = RollingDisk::new(Plane::horizontal(), 0.5).unwrap();
    let q0 = disk_state(&Plane::horizontal(), Vector3::zeros(), (0.7, 0.4));
    let err = simulate_exact(
        &disk,
        &q0,
        &[Segment::new(1.0, Vector2::new(0.1, 0.2))],
        None,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            IntegratorError::MethodNotApplicable {
                method: "exact",
                ..
            }
        ),
        "{err}"
    );
    // `Method::Exact` through `simulate` points to `simulate_exact`.
    let config = IntegratorConfig::default().with_method(Method::Exact);
    let err = simulate(
        &disk,
        &q0,
        &[Segment::new(1.0, Vector2::new(0.0, 0.0))],
        &config,
        None,
    )
    .unwrap_err();
    assert!(matches!(
        err,
        IntegratorError::MethodNotApplicable {
            method: "exact",
            ..
        }
    ));
}
