//! The rolling sphere: DOP853 and RKMK4 against the closed-form flows on the plane and
//! the sphere; on an ellipsoid, staying on M, rolling without slip and without twist.

#![allow(clippy::indexing_slicing, clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{Ellipsoid, Plane, Sphere, Surface, so3};
use chaplygin_integrator::{
    IntegratorConfig, Method, Segment, Trajectory, simulate_exact, simulate_rolling_sphere,
};
use chaplygin_systems::{ConfigurationManifold, ExactFlow, RollingSphere, RollingSphereState};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

fn schedule() -> [Segment<2>; 4] {
    [
        Segment::new(1.5, Vector2::new(1.0, 0.0)),
        Segment::new(2.0, Vector2::new(0.3, -0.8)),
        Segment::new(0.7, Vector2::new(0.0, 0.0)),
        Segment::new(2.3, Vector2::new(-1.1, 0.4)),
    ]
}

fn attitude0() -> Matrix3<f64> {
    so3::exp(&Vector3::new(0.4, -0.2, 1.0))
}

fn rkmk(dt: f64) -> IntegratorConfig {
    IntegratorConfig::default()
        .with_method(Method::Rkmk4 { dt })
        .with_project(false)
}

fn assert_samples_close(a: &Trajectory<18>, b: &Trajectory<18>, tol: f64, label: &str) {
    assert_eq!(a.samples.len(), b.samples.len(), "{label}");
    for (sa, sb) in a.samples.iter().zip(&b.samples) {
        assert_eq!(sa.t, sb.t);
        assert_relative_eq!(sa.state, sb.state, epsilon = tol);
    }
}

fn check_against_exact<M: Surface>(ball: &RollingSphere<M>, q0: &SVector<f64, 18>, rkmk_tol: f64)
where
    RollingSphere<M>: ExactFlow<18, 2>,
{
    let exact = simulate_exact(ball, q0, &schedule(), Some(0.1)).unwrap();
    let dop = simulate_rolling_sphere(
        ball,
        q0,
        &schedule(),
        &IntegratorConfig::default(),
        Some(0.1),
    )
    .unwrap();
    // DOP853 at rtol = atol = 1e-12 over 6.5 s: global error ~1e-11.
    assert_samples_close(&dop, &exact, 1e-10, "dop853");
    let lie = simulate_rolling_sphere(ball, q0, &schedule(), &rkmk(1e-3), Some(0.1)).unwrap();
    assert_samples_close(&lie, &exact, rkmk_tol, "rkmk4");
    // The attitude stays a rotation to rounding without projection: each step multiplies
    // by exp(theta), orthogonal to a few ulps, so ||R^T R - I|| grows by at most ~eps
    // per step (measured 1.4e-13 and 2.5e-13 after 6500 steps, bound 1.4e-12).
    let bound = lie.steps as f64 * f64::EPSILON;
    assert!(
        lie.max_residuals.rotation.unwrap() < bound,
        "{:?}",
        lie.max_residuals
    );
}

#[test]
fn matches_the_exact_flow_on_the_plane() {
    let ball = RollingSphere::new(Plane::horizontal(), 0.5).unwrap();
    let q0 = RollingSphereState::with_default_frame(
        ball.surface(),
        Vector3::new(1.0, -2.0, 0.0),
        attitude0(),
    )
    .to_vector();
    // On the plane the frame is fixed and Omega constant per segment: RKMK4 is exact
    // (exp of a constant), up to rounding of 6500 steps (~1e-13).
    check_against_exact(&ball, &q0, 1e-12);
}

#[test]
fn matches_the_exact_flow_on_a_sphere() {
    let ball = RollingSphere::new(Sphere::centered(2.0).unwrap(), 0.5).unwrap();
    let x = Vector3::new(1.0, 1.0, 1.0).normalize() * 2.0;
    let q0 = RollingSphereState::with_default_frame(ball.surface(), x, attitude0()).to_vector();
    // RKMK4 at dt = 1e-3: global error C dt^4 T ~ 1e-12 (measured below 1e-12); the
    // Euclidean frame drifts like plain RK4's, at the same order.
    check_against_exact(&ball, &q0, 1e-10);
}

#[test]
fn rkmk4_keeps_the_attitude_in_so3_where_rk4_does_not() {
    let ball = RollingSphere::new(Ellipsoid::new([3.0, 2.0, 1.5]).unwrap(), 0.5).unwrap();
    let x = Vector3::new(3.0, 0.0, 0.0);
    let q0 = RollingSphereState::with_default_frame(ball.surface(), x, attitude0()).to_vector();
    let long = [Segment::new(50.0, Vector2::new(0.8, 0.5))];
    let lie = simulate_rolling_sphere(&ball, &q0, &long, &rkmk(0.01), None).unwrap();
    let rk4 = simulate_rolling_sphere(
        &ball,
        &q0,
        &long,
        &IntegratorConfig::default()
            .with_method(Method::Rk4 { dt: 0.01 })
            .with_project(false),
        None,
    )
    .unwrap();
    let (r_lie, r_rk4) = (
        lie.max_residuals.rotation.unwrap(),
        rk4.max_residuals.rotation.unwrap(),
    );
    println!("rotation residual after 5000 steps: rkmk4 {r_lie:e}, rk4 {r_rk4:e}");
    // 5000 products exp(theta) R: rounding grows by at most ~eps per step (bound 1.1e-12,
    // measured 1.5e-14).
    assert!(r_lie < lie.steps as f64 * f64::EPSILON);
    // Plain RK4 leaves SO(3) by its truncation error (measured ~1e-10).
    assert!(r_rk4 > 100.0 * r_lie);
}

/// `(cdot + Omega x (x - c), Omega . n)` at the interior samples of `traj` by central
/// differences (Omega from R: S(Omega) = Rdot R^T).
fn slip_and_twist<M: Surface>(ball: &RollingSphere<M>, traj: &Trajectory<18>) -> (f64, f64) {
    let centre = |q: &SVector<f64, 18>| {
        let s = RollingSphereState::from_vector(q);
        s.x + ball.surface().normal(&s.x) * ball.radius()
    };
    let (mut slip, mut twist) = (0.0f64, 0.0f64);
    let switches = [1.5, 3.5, 4.2];
    for w in traj.samples.windows(3) {
        let (a, b, c) = (&w[0], &w[1], &w[2]);
        // A triple centred on a switching time straddles a kink of the velocity.
        if switches.iter().any(|s| (b.t - s).abs() < 1e-9) {
            continue;
        }
        let d = c.t - a.t;
        let s = RollingSphereState::from_vector(&b.state);
        let cdot = (centre(&c.state) - centre(&a.state)) / d;
        let rdot = (RollingSphereState::from_vector(&c.state).attitude
            - RollingSphereState::from_vector(&a.state).attitude)
            / d;
        let omega = so3::vee(&(rdot * s.attitude.transpose()));
        let material = cdot + omega.cross(&(s.x - centre(&b.state)));
        slip = slip.max(material.norm());
        twist = twist.max(omega.dot(&ball.surface().normal(&s.x)).abs());
    }
    (slip, twist)
}

#[test]
fn rolls_on_an_ellipsoid_without_slip_or_twist() {
    let ball = RollingSphere::new(Ellipsoid::new([3.0, 2.0, 1.5]).unwrap(), 0.5).unwrap();
    let d = Vector3::<f64>::new(1.0, 1.0, 1.0);
    let x = d / (d.x * d.x / 9.0 + d.y * d.y / 4.0 + d.z * d.z / 2.25).sqrt();
    let q0 = RollingSphereState::with_default_frame(ball.surface(), x, attitude0()).to_vector();
    for (label, config) in [
        ("dop853", IntegratorConfig::default()),
        (
            "rkmk4",
            IntegratorConfig::default().with_method(Method::Rkmk4 { dt: 1e-3 }),
        ),
    ] {
        let traj = simulate_rolling_sphere(&ball, &q0, &schedule(), &config, Some(1e-3)).unwrap();
        // With projection every constraint of Q holds to rounding.
        assert!(
            traj.max_residuals.max() < 1e-12,
            "{label}: {:?}",
            traj.max_residuals
        );
        for s in &traj.samples {
            assert!(ball.residuals(&s.state).surface < 1e-12);
        }
        let (slip, twist) = slip_and_twist(&ball, &traj);
        println!("{label}: slip {slip:e}, twist {twist:e}");
        // Central differences over 2e-3 have truncation error (d/2)^2/6 |c'''| ~ 1e-6 for
        // rates ~1 (triples centred on a switching time are skipped); 1e-5 leaves
        // margin, while a wrong Omega (e.g. without the r_s N term) gives O(0.1).
        assert!(slip < 1e-5, "{label}: slip {slip:e}");
        assert!(twist < 1e-5, "{label}: twist {twist:e}");
    }
}
