//! The ball on `M x SO(3)` ([`RollingSphereAttitude`]): every state off `Q` by a little
//! projects onto `Q` (the contact point onto `M`, the attitude onto SO(3)), whatever the
//! normal is; the state layout `split` / `join` of the framed ball round-trips.

#![allow(clippy::indexing_slicing, clippy::unwrap_used)] // test helpers outside #[test] fns

mod common;

use chaplygin_geometry::{Plane, Surface, so3};
use chaplygin_systems::rolling_sphere::{join, split};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, RollingSphere, RollingSphereAttitude,
    RollingSphereAttitudeState, RollingSphereState,
};
use common::{Parametrised, point_and_heading, rng, rotation, surfaces};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use rand::Rng;

/// A projection that lifted the state to the framed ball with a fixed probe heading,
/// `(0.6, -0.48, 0.64) + x / 10`, would fail where the probe is along `n`: on the plane
/// `x3 = 0` at `(-6, 4.8, 0)` it is `(0, 0, 0.64)`. The projection involves no heading.
#[test]
fn a_state_where_a_probe_heading_is_along_the_normal_projects() {
    let ball = RollingSphereAttitude::new(Plane::horizontal(), 0.5).unwrap();
    let attitude = so3::exp(&Vector3::new(0.3, -1.1, 0.4));
    let state = RollingSphereAttitudeState {
        x: Vector3::new(-6.0, 4.8, 0.0),
        attitude,
    };
    let q = state.to_vector();
    ball.check(&q, 1e-12).unwrap();
    let p = ball.project(&q).unwrap();
    ball.check(&p, 1e-13).unwrap();
    // Already on Q: moved by rounding only.
    assert!((p - q).amax() < 1e-14, "{}", (p - q).amax());
}

/// On every built-in surface: valid states stay put, perturbed ones (off `M` and off
/// SO(3) by `1e-1 .. 1e-8`) land on `Q`, and projecting twice changes nothing beyond
/// rounding.
fn projection_sweep_on<M: Parametrised + Clone>(surface: M, seed: u64) {
    let ball = RollingSphereAttitude::new(surface.clone(), 0.4).unwrap();
    let mut r = rng(seed);
    for k in 0..100 {
        let (x, _) = point_and_heading(&surface, &mut r);
        let q = RollingSphereAttitudeState {
            x,
            attitude: rotation(&mut r),
        }
        .to_vector();
        ball.check(&q, 1e-12).unwrap();
        let p = ball.project(&q).unwrap();
        // |x| up to ~7 on these surfaces: a few ulps of it.
        assert!((p - q).amax() < 1e-13, "{}", (p - q).amax());

        let scale = 10f64.powi(-(k % 8) - 1);
        let noise = SVector::<f64, 12>::from_fn(|_, _| (r.random::<f64>() - 0.5) * scale);
        let off = q + noise;
        let p = ball.project(&off).unwrap();
        ball.check(&p, 1e-13).unwrap();
        let again = ball.project(&p).unwrap();
        assert!((again - p).amax() < 1e-13, "{}", (again - p).amax());
    }
}

#[test]
fn every_perturbed_state_projects_onto_q_on_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    projection_sweep_on(plane, 11);
    projection_sweep_on(sphere, 12);
    projection_sweep_on(torus, 13);
    projection_sweep_on(hyperboloid, 14);
    projection_sweep_on(ellipsoid, 15);
    projection_sweep_on(cylinder, 16);
    // The plane x3 = 0 of the failing case, over a grid that contains it.
    let ball = RollingSphereAttitude::new(Plane::horizontal(), 0.5).unwrap();
    for i in -10..=10 {
        for j in -10..=10 {
            let x = Vector3::new(0.6 * f64::from(i), 0.48 * f64::from(j), 1e-3);
            let q = RollingSphereAttitudeState {
                x,
                attitude: Matrix3::new(1.0, 0.01, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            }
            .to_vector();
            ball.check(&ball.project(&q).unwrap(), 1e-13).unwrap();
        }
    }
}

/// `split` then `join` is the identity on the framed ball's state, and
/// [`RollingSphere::group_velocity`] is the same motion as `velocity`: `zdot` is its
/// Euclidean part and `S(Omega) R` its attitude part.
#[test]
fn split_join_and_the_group_velocity_agree_with_the_state_layout() {
    let (_, _, torus, ..) = surfaces();
    let ball = RollingSphere::new(torus.clone(), 0.5).unwrap();
    let mut r = rng(21);
    for _ in 0..20 {
        let (x, gamma) = point_and_heading(&torus, &mut r);
        let s = RollingSphereState {
            x,
            attitude: rotation(&mut r),
            gamma,
            sigma: torus.normal(&x).cross(&gamma),
        };
        let q = s.to_vector();
        let (z, attitude) = split(&q);
        assert_eq!(attitude, s.attitude);
        assert_eq!(z.fixed_rows::<3>(0), s.x);
        assert_eq!(join(&z, &attitude), q);

        let u = Vector2::new(r.random::<f64>() - 0.5, r.random::<f64>() - 0.5);
        let (zdot, omega) = ball.group_velocity(&z, &attitude, &u);
        let qdot = ball.velocity(&q, &u);
        let (zdot_expected, rdot) = split(&qdot);
        assert_eq!(zdot, zdot_expected);
        let rdot_group = so3::hat(&omega) * attitude;
        assert!(
            (rdot_group - rdot).amax() < 1e-14,
            "{}",
            (rdot_group - rdot).amax()
        );
    }
}
