//! Configuration-manifold checks name the failed constraint and its residual, and the
//! projection onto `Q` lands on `Q`.

#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod common;

use chaplygin_geometry::{Plane, Surface, Torus};
use chaplygin_systems::{
    ConfigurationManifold, Constraint, KnifeEdge, KnifeEdgeState, RollingDisk, RollingSphere,
    RollingSphereState, SystemError,
};
use common::{point_and_heading, rng, rotation, surfaces};
use nalgebra::{Matrix3, SVector, Vector3};

fn constraint_of(result: Result<(), SystemError>) -> (Constraint, f64) {
    match result {
        Err(SystemError::OffManifold {
            constraint,
            residual,
            ..
        }) => (constraint, residual),
        other => panic!("expected OffManifold, got {other:?}"),
    }
}

#[test]
fn checks_name_the_constraint_and_the_residual() {
    let knife = KnifeEdge::new(Plane::horizontal());
    let good = KnifeEdgeState {
        x: Vector3::new(1.0, 2.0, 0.0),
        heading: Vector3::x(),
    };
    knife.check(&good.to_vector(), 1e-9).unwrap();

    let off = KnifeEdgeState {
        x: Vector3::new(1.0, 2.0, 1e-6),
        ..good
    };
    let (c, r) = constraint_of(knife.check(&off.to_vector(), 1e-9));
    assert_eq!(c, Constraint::OnSurface);
    // The relative distance: 1e-6 off the plane at |x| = sqrt 5.
    assert!((r - 1e-6 / off.x.norm()).abs() < 1e-18, "{r:e}");

    let long = KnifeEdgeState {
        heading: Vector3::new(1.0 + 1e-6, 0.0, 0.0),
        ..good
    };
    assert_eq!(
        constraint_of(knife.check(&long.to_vector(), 1e-9)).0,
        Constraint::UnitVector
    );

    let tilted = KnifeEdgeState {
        heading: Vector3::new(0.6, 0.0, 0.8),
        ..good
    };
    let (c, r) = constraint_of(knife.check(&tilted.to_vector(), 1e-9));
    assert_eq!(c, Constraint::Tangent);
    assert!((r - 0.8).abs() < 1e-15);

    let nan = KnifeEdgeState {
        x: Vector3::new(f64::NAN, 0.0, 0.0),
        ..good
    };
    assert_eq!(
        constraint_of(knife.check(&nan.to_vector(), 1e-9)).0,
        Constraint::Finite
    );
}

/// planners-1: the on-surface check is the distance to `M` relative to
/// `max(|x|, L)`, so it means the same at every scale. An exact point of the hyperboloid
/// of waist 3000 carries `|phi| ~ 1.5e-8` from rounding alone (the absolute `|phi| <= 1e-9`
/// of before refused it); a point of a sphere of radius 1e-3 that is 1e-10 off (relative
/// 1e-7) is refused (the absolute check passed it: `|phi| = 2e-13`).
#[test]
fn the_surface_check_is_relative_to_the_scale() {
    use chaplygin_geometry::{Hyperboloid, Sphere, Surface};
    let h = KnifeEdge::new(Hyperboloid::new(3000.0).unwrap());
    // Points of the parametrisation a (cosh v cos u, cosh v sin u, sinh v): exact up to
    // rounding, which leaves |phi| up to ~ eps |x|^2.
    let on = |k: u32| {
        let (u, v) = (0.1 * f64::from(k), 1.3 + 0.01 * f64::from(k));
        Vector3::new(v.cosh() * u.cos(), v.cosh() * u.sin(), v.sinh()) * 3000.0
    };
    let x = (0..100)
        .map(on)
        .find(|x| h.surface().phi(x).abs() > 1e-9)
        .unwrap();
    let n = h.surface().normal(&x);
    let heading = Vector3::z().cross(&n).normalize();
    h.check(&KnifeEdgeState { x, heading }.to_vector(), 1e-9)
        .unwrap();

    let small = KnifeEdge::new(Sphere::centered(1e-3).unwrap());
    let off = KnifeEdgeState {
        x: Vector3::new(0.0, 0.0, 1e-3 + 1e-10),
        heading: Vector3::x(),
    };
    let (c, r) = constraint_of(small.check(&off.to_vector(), 1e-9));
    assert_eq!(c, Constraint::OnSurface);
    assert!((r - 1e-7).abs() < 1e-12, "{r:e}");
}

#[test]
fn the_ball_checks_its_attitude_and_frame() {
    let ball = RollingSphere::new(Plane::horizontal(), 1.0).unwrap();
    let good = RollingSphereState {
        x: Vector3::zeros(),
        attitude: Matrix3::identity(),
        gamma: Vector3::x(),
        sigma: Vector3::y(),
    };
    ball.check(&good.to_vector(), 1e-12).unwrap();
    let sheared = RollingSphereState {
        attitude: Matrix3::new(1.0, 1e-3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        ..good
    };
    assert_eq!(
        constraint_of(ball.check(&sheared.to_vector(), 1e-9)).0,
        Constraint::Rotation
    );
    let reflected = RollingSphereState {
        attitude: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
        ..good
    };
    assert_eq!(
        constraint_of(ball.check(&reflected.to_vector(), 1e-9)).0,
        Constraint::Rotation
    );
    let skew_frame = RollingSphereState {
        sigma: Vector3::new(0.6, 0.8, 0.0),
        ..good
    };
    assert_eq!(
        constraint_of(ball.check(&skew_frame.to_vector(), 1e-9)).0,
        Constraint::FrameOrthogonal
    );
}

#[test]
fn bad_radii_are_refused() {
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            RollingDisk::new(Plane::horizontal(), r),
            Err(SystemError::InvalidParameter {
                parameter: "disk_radius",
                ..
            })
        ));
        assert!(matches!(
            RollingSphere::new(Plane::horizontal(), r),
            Err(SystemError::InvalidParameter {
                parameter: "ball_radius",
                ..
            })
        ));
    }
}

/// Perturbed states project back onto `Q` to rounding, on the torus (the least trivial
/// built-in), for the knife edge and the ball.
#[test]
fn projection_lands_on_q() {
    let torus = Torus::new(5.0, 2.0).unwrap();
    let knife = KnifeEdge::new(torus.clone());
    let ball = RollingSphere::new(torus.clone(), 0.5).unwrap();
    let mut r = rng(7);
    for k in 0..100 {
        let (x, heading) = point_and_heading(&torus, &mut r);
        let scale = 10f64.powi(-(k % 8) - 1);
        let noise = |r: &mut rand::rngs::StdRng| {
            SVector::<f64, 18>::from_fn(|_, _| (rand::Rng::random::<f64>(r) - 0.5) * scale)
        };
        let q = KnifeEdgeState { x, heading }.to_vector() + noise(&mut r).fixed_rows::<6>(0);
        let p = knife.project(&q).unwrap();
        // Residuals of order one ulp of |x| ~ 7: the projection's own stopping rule.
        knife.check(&p, 1e-13).unwrap();
        let n = torus.normal(&x);
        let qb = RollingSphereState {
            x,
            attitude: rotation(&mut r),
            gamma: heading,
            sigma: n.cross(&heading),
        }
        .to_vector()
            + noise(&mut r);
        let pb = ball.project(&qb).unwrap();
        ball.check(&pb, 1e-13).unwrap();
    }
}

#[test]
fn a_heading_along_the_normal_cannot_be_projected() {
    let knife = KnifeEdge::new(Plane::horizontal());
    let q = KnifeEdgeState {
        x: Vector3::zeros(),
        heading: Vector3::z(),
    }
    .to_vector();
    assert!(matches!(knife.project(&q), Err(SystemError::Projection(_))));
}

#[test]
fn sampled_states_are_on_q_for_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    let mut r = rng(9);
    macro_rules! on_q {
        ($($s:expr),*) => {$(
            for _ in 0..20 {
                let (x, heading) = point_and_heading(&$s, &mut r);
                KnifeEdge::new($s.clone()).check(&KnifeEdgeState { x, heading }.to_vector(), 1e-12).unwrap();
            }
        )*};
    }
    on_q!(plane, sphere, torus, hyperboloid, ellipsoid, cylinder);
}
