//! The printed closed-form trajectories of Examples 3.4.2 (plane) and 3.5.3 (sphere of
//! radius 2) against the integration of their printed controls, at many sample times.
//!
//! Tolerance 1e-10 throughout (the brief's figure): DOP853/DOPRI5 run at
//! rtol = atol = 1e-13 and RK4 at dt = 1e-3 have global errors below 1e-12 on these
//! six-second runs (rotations at rates <= 1.2 rad/s), so 1e-10 leaves two orders of margin
//! while still catching any wrong sign, axis or switching time.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{Plane, Sphere};
use chaplygin_integrator::{
    IntegratorConfig, Method, Segment, Trajectory, simulate, simulate_exact,
};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
use nalgebra::{Vector2, Vector3};
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};

const TOL: f64 = 1e-10;

/// `(x, gamma, sigma)` at a time.
type Pose = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

fn configs() -> Vec<IntegratorConfig> {
    let base = IntegratorConfig::default()
        .with_rtol(1e-13)
        .with_atol(1e-13);
    vec![
        base.with_method(Method::Dop853),
        base.with_method(Method::Dop853).with_project(false),
        base.with_method(Method::Dopri5),
        base.with_method(Method::Rk4 { dt: 1e-3 }),
    ]
}

/// Example 3.4.2, with 3 pi / 8 for the printed 1.178: `(x, gamma, sigma)` at `t`.
fn plane_printed(t: f64) -> Pose {
    let w = 3.0 * PI / 8.0;
    if t < 2.0 {
        let (s, c) = (w * t).sin_cos();
        (
            Vector3::new(2.0, 2.0, 0.0),
            Vector3::new(-s, c, 0.0),
            Vector3::new(-c, -s, 0.0),
        )
    } else if t < 4.0 {
        (
            Vector3::new(2.0, 2.0, 0.0) - Vector3::new(1.0, 1.0, 0.0) * (t - 2.0),
            Vector3::new(-1.0, -1.0, 0.0) / SQRT_2,
            Vector3::new(1.0, -1.0, 0.0) / SQRT_2,
        )
    } else {
        let (s3, c3) = (w * (t - 4.0)).sin_cos();
        (
            Vector3::zeros(),
            Vector3::new(-c3 + s3, -s3 - c3, 0.0) / SQRT_2,
            Vector3::new(c3 + s3, s3 - c3, 0.0) / SQRT_2,
        )
    }
}

/// Example 3.5.3 on the sphere of radius 2: `(x, gamma, sigma)` at `t`.
fn sphere_printed(t: f64) -> Pose {
    if t < 2.0 {
        let (s, c) = (PI * t / 8.0).sin_cos();
        (
            Vector3::new(0.0, 0.0, 2.0),
            Vector3::new(-s, c, 0.0),
            Vector3::new(-c, -s, 0.0),
        )
    } else if t < 4.0 {
        let (s2, c2) = (PI * (t - 2.0) / 4.0).sin_cos();
        (
            Vector3::new(-SQRT_2 * s2, SQRT_2 * s2, 2.0 * c2),
            Vector3::new(-c2 / SQRT_2, c2 / SQRT_2, -s2),
            Vector3::new(-1.0, -1.0, 0.0) / SQRT_2,
        )
    } else {
        let (s3, c3) = (PI * (t - 4.0) / 4.0).sin_cos();
        (
            Vector3::new(-SQRT_2, SQRT_2, 0.0),
            Vector3::new(-s3 / SQRT_2, -s3 / SQRT_2, -c3),
            Vector3::new(-c3 / SQRT_2, -c3 / SQRT_2, s3),
        )
    }
}

fn plane_schedule() -> [Segment<2>; 3] {
    let w = 3.0 * PI / 8.0;
    [
        Segment::new(2.0, Vector2::new(0.0, w)),
        Segment::new(2.0, Vector2::new(SQRT_2, 0.0)),
        Segment::new(2.0, Vector2::new(0.0, w)),
    ]
}

fn sphere_schedule() -> [Segment<2>; 3] {
    [
        Segment::new(2.0, Vector2::new(0.0, PI / 8.0)),
        Segment::new(2.0, Vector2::new(PI / 2.0, 0.0)),
        Segment::new(2.0, Vector2::new(0.0, PI / 4.0)),
    ]
}

fn check_against<M: chaplygin_geometry::Surface>(
    surface: &M,
    traj: &Trajectory<6>,
    printed: fn(f64) -> Pose,
    label: &str,
) {
    // 6 s at sample_dt = 0.05: 121 samples (the switching times are grid points).
    assert_eq!(traj.samples.len(), 121, "{label}");
    for sample in &traj.samples {
        let s = KnifeEdgeState::from_vector(&sample.state);
        // At a switching time the printed formulas give the left limit's value by
        // continuity; evaluate them at the sample time.
        let (x, gamma, sigma) = printed(sample.t);
        assert_relative_eq!(s.x, x, epsilon = TOL);
        assert_relative_eq!(s.heading, gamma, epsilon = TOL);
        assert_relative_eq!(s.sigma(surface), sigma, epsilon = TOL);
    }
}

#[test]
fn example_3_4_2_plane() {
    let knife = KnifeEdge::new(Plane::horizontal());
    let q0 = KnifeEdgeState {
        x: Vector3::new(2.0, 2.0, 0.0),
        heading: Vector3::new(0.0, 1.0, 0.0),
    }
    .to_vector();
    for config in configs() {
        let traj = simulate(&knife, &q0, &plane_schedule(), &config, Some(0.05)).unwrap();
        check_against(
            knife.surface(),
            &traj,
            plane_printed,
            &format!("{:?}", config.method),
        );
        // The goal of the maneuver: x^f = 0, gamma^f = e1.
        let end = KnifeEdgeState::from_vector(&traj.final_state);
        assert_relative_eq!(end.x, Vector3::zeros(), epsilon = TOL);
        assert_relative_eq!(end.heading, Vector3::x(), epsilon = TOL);
    }
    let exact = simulate_exact(&knife, &q0, &plane_schedule(), Some(0.05)).unwrap();
    check_against(knife.surface(), &exact, plane_printed, "exact");
}

#[test]
fn example_3_5_3_sphere() {
    let knife = KnifeEdge::new(Sphere::centered(2.0).unwrap());
    let q0 = KnifeEdgeState {
        x: Vector3::new(0.0, 0.0, 2.0),
        heading: Vector3::new(0.0, 1.0, 0.0),
    }
    .to_vector();
    for config in configs() {
        let traj = simulate(&knife, &q0, &sphere_schedule(), &config, Some(0.05)).unwrap();
        check_against(
            knife.surface(),
            &traj,
            sphere_printed,
            &format!("{:?}", config.method),
        );
        let end = KnifeEdgeState::from_vector(&traj.final_state);
        assert_relative_eq!(end.x, Vector3::new(-SQRT_2, SQRT_2, 0.0), epsilon = TOL);
        assert_relative_eq!(
            end.heading,
            Vector3::new(-FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0),
            epsilon = TOL
        );
    }
    let exact = simulate_exact(&knife, &q0, &sphere_schedule(), Some(0.05)).unwrap();
    check_against(knife.surface(), &exact, sphere_printed, "exact");
}
