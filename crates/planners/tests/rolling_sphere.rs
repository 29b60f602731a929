//! Rolling-sphere planners: Examples 5.3.2 and 5.4.2, degenerate inputs, typed errors.
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod support;

use chaplygin_geometry::{AnySurface, Plane, Sphere, so3};
use chaplygin_planners::rolling_sphere::ball_state;
use chaplygin_planners::{
    BallPlan, PlanError, PlanOptions, Timing, VerifyMode, default_integrator, plan_rolling_sphere,
    verify_rolling_sphere,
};
use chaplygin_systems::RollingSphereState;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::FRAC_1_SQRT_2 as H;
use support::GOAL_TOL;

fn check(surface: &AnySurface, r_s: f64, plan: &BallPlan) {
    let v = plan.verification.as_ref().unwrap();
    assert!(v.error.max() < GOAL_TOL, "exact flow: {:?}", v.error);
    // The project's DOP853 at 1e-13 with projection, as an independent check.
    let mode = VerifyMode::Integrate(default_integrator());
    let v = verify_rolling_sphere(surface, r_s, plan, mode)
        .unwrap()
        .unwrap();
    assert!(v.error.max() < GOAL_TOL, "DOP853: {:?}", v.error);
}

fn state(surface: &AnySurface, x: [f64; 3], r: Matrix3<f64>) -> RollingSphereState {
    match surface {
        AnySurface::Plane(p) => ball_state(p, Vector3::from(x), r),
        AnySurface::Sphere(s) => ball_state(s, Vector3::from(x), r),
        _ => unreachable!(),
    }
}

#[test]
fn example_5_3_2_plane() {
    let surface = AnySurface::Plane(Plane::horizontal());
    let r0 = Matrix3::new(0.0, H, H, 0.0, H, -H, -1.0, 0.0, 0.0);
    let rf = Matrix3::new(-H, 0.0, H, -H, 0.0, -H, 0.0, -1.0, 0.0);
    let plan = plan_rolling_sphere(
        &surface,
        2.0,
        &state(&surface, [0.0, 0.0, 0.0], r0),
        &state(&surface, [5.0, 8.0, 0.0], rf),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.segments.len(), 10);
    let l = plan.info.slip_turns.unwrap();
    assert!(l >= 1);
    eprintln!(
        "5.3.2: {:?}, {:?}",
        plan.info,
        plan.verification.as_ref().unwrap().error
    );
    check(&surface, 2.0, &plan);
}

#[test]
fn example_5_4_2_sphere() {
    let surface = AnySurface::Sphere(Sphere::centered(10.0).unwrap());
    let r0 = Matrix3::new(H, H, 0.0, -H, H, 0.0, 0.0, 0.0, 1.0);
    let xf = 10.0 / 3f64.sqrt();
    let plan = plan_rolling_sphere(
        &surface,
        2.0,
        &state(&surface, [10.0, 0.0, 0.0], r0),
        &state(&surface, [xf, xf, xf], Matrix3::identity()),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.segments.len(), 10);
    assert!(plan.info.slip_turns.unwrap() >= 1);
    eprintln!(
        "5.4.2: {:?}, {:?}",
        plan.info,
        plan.verification.as_ref().unwrap().error
    );
    check(&surface, 2.0, &plan);
}

#[test]
fn sphere_ratio_one_and_two_have_no_slip() {
    for big_r in [2.0, 4.0] {
        let surface = AnySurface::Sphere(Sphere::centered(big_r).unwrap());
        let err = plan_rolling_sphere(
            &surface,
            2.0,
            &state(&surface, [big_r, 0.0, 0.0], Matrix3::identity()),
            &state(
                &surface,
                [0.0, big_r, 0.0],
                so3::exp(&Vector3::new(0.1, 0.2, 0.3)),
            ),
            &Timing::StepDuration(1.0),
            &PlanOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(err, PlanError::NoSlip { .. }), "{err:?}");
    }
}

#[test]
fn plane_everything_aligned_is_ten_null_steps() {
    let surface = AnySurface::Plane(Plane::horizontal());
    let s = state(&surface, [1.0, 2.0, 0.0], Matrix3::identity());
    let plan = plan_rolling_sphere(
        &surface,
        0.7,
        &s,
        &s,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), (1..=10).collect::<Vec<_>>());
    assert_eq!(plan.info.slip_turns, Some(0));
    assert_eq!(plan.info.twist_angle, Some(0.0));
    check(&surface, 0.7, &plan);
}

#[test]
fn plane_twist_of_pi_only() {
    let surface = AnySurface::Plane(Plane::horizontal());
    let s = state(&surface, [0.0, 0.0, 0.0], Matrix3::identity());
    let g = state(
        &surface,
        [0.0, 0.0, 0.0],
        so3::exp(&Vector3::new(0.0, 0.0, std::f64::consts::PI)),
    );
    let plan = plan_rolling_sphere(
        &surface,
        1.0,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 2, 3, 4, 10]);
    // Twist of pi (either sign: +-pi are the same rotation about n).
    let phi = plan.info.twist_angle.unwrap();
    assert!((phi.abs() - std::f64::consts::PI).abs() < 1e-15, "{phi}");
    check(&surface, 1.0, &plan);
}

#[test]
fn plane_b3_opposite_the_normal() {
    let surface = AnySurface::Plane(Plane::horizontal());
    let upside_down = so3::exp(&Vector3::new(std::f64::consts::PI, 0.0, 0.0));
    let s = state(&surface, [0.0, 0.0, 0.0], upside_down);
    let g = state(&surface, [0.0, 0.0, 0.0], upside_down);
    let plan = plan_rolling_sphere(
        &surface,
        1.0,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert!(plan.flags.iter().any(
        |f| f.step == Some(2) && matches!(f.kind, chaplygin_planners::FlagKind::Choice { .. })
    ));
    check(&surface, 1.0, &plan);
}

#[test]
fn sphere_degenerate_inputs() {
    let surface = AnySurface::Sphere(Sphere::new(Vector3::new(1.0, 0.0, -1.0), 5.0).unwrap());
    let x = [1.0, 0.0, 4.0];
    // b3 = n at x: everything null.
    let s = state(&surface, x, Matrix3::identity());
    let plan = plan_rolling_sphere(
        &surface,
        1.0,
        &s,
        &s,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), (1..=10).collect::<Vec<_>>());
    check(&surface, 1.0, &plan);
    // A pure twist about the normal: solved with the holonomy-corrected rectangle.
    let g = state(&surface, x, so3::exp(&Vector3::new(0.0, 0.0, 1.0)));
    let plan = plan_rolling_sphere(
        &surface,
        1.0,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 2, 10]);
    check(&surface, 1.0, &plan);
    // Antipodal start and goal.
    let g = state(
        &surface,
        [1.0, 0.0, -6.0],
        so3::exp(&Vector3::new(0.3, 0.0, 1.0)),
    );
    let plan = plan_rolling_sphere(
        &surface,
        1.0,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert!(plan.flags.iter().any(|f| f.step == Some(1)));
    check(&surface, 1.0, &plan);
}

#[test]
fn unsupported_surface_and_bad_radius() {
    let torus = AnySurface::Torus(chaplygin_geometry::Torus::new(3.0, 1.0).unwrap());
    let p = Plane::horizontal();
    let s = ball_state(&p, Vector3::zeros(), Matrix3::identity());
    let err = plan_rolling_sphere(
        &torus,
        1.0,
        &s,
        &s,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, PlanError::UnsupportedSurface { .. }));
    assert_eq!(
        err.to_string(),
        "the rolling sphere planner is not available on a torus"
    );
    let plane = AnySurface::Plane(p);
    let err = plan_rolling_sphere(
        &plane,
        0.0,
        &s,
        &s,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, PlanError::System(_)));
}

/// ERRATA check: the printed order of 5.4.1 (slip to x4, then the planar twist
/// rectangle at x4 by Phi = angle(b2^4, b2^a), then the final roll) does not close on
/// the sphere. Steps 1-2 are shared with the corrected plan; the slip and the rectangle
/// are rebuilt here independently with the systems' exact flow.
#[test]
fn printed_sphere_twist_order_misses_the_goal() {
    use chaplygin_geometry::s2;
    use chaplygin_systems::{ExactFlow, RollingSphere};
    use nalgebra::{SVector, Vector2};
    use std::f64::consts::{PI, TAU};
    let sphere = Sphere::centered(10.0).unwrap();
    let surface = AnySurface::Sphere(sphere.clone());
    let r_s = 2.0;
    let rho = r_s / 10.0;
    let r0 = Matrix3::new(H, H, 0.0, -H, H, 0.0, 0.0, 0.0, 1.0);
    let xf = Vector3::repeat(10.0 / 3f64.sqrt());
    let plan = plan_rolling_sphere(
        &surface,
        r_s,
        &state(&surface, [10.0, 0.0, 0.0], r0),
        &ball_state(&sphere, xf, Matrix3::identity()),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    let system = RollingSphere::new(sphere, r_s).unwrap();
    let roll = |q: &SVector<f64, 18>, axis: &Vector3<f64>, psi: f64| {
        let s = RollingSphereState::from_vector(q);
        let u = Vector2::new(axis.dot(&s.gamma), axis.dot(&s.sigma)) * psi;
        system.exact_flow(q, &u, 1.0).unwrap()
    };
    let mut q = plan.waypoints[1].to_vector();
    // The auxiliary state (x4, R^a) from the goal (b3f = e3, nf = xf / 10).
    let nf = xf / 10.0;
    let b3f = Vector3::z();
    let chi_a = b3f.cross(&nf).normalize();
    let alpha_a = s2::angle_between(&b3f, &nf);
    let n4 = so3::exp(&(chi_a * (rho * alpha_a))) * nf;
    let r_a = so3::exp(&(chi_a * ((1.0 + rho) * alpha_a)));
    // Slip x2 -> x4 with the smallest l that has a midpoint.
    let n2 = RollingSphereState::from_vector(&q).x / 10.0;
    let delta = s2::angle_between(&n2, &n4);
    let (l, n3, sign) = (1..100u32)
        .find_map(|l| {
            let alpha = TAU * (f64::from(l) * rho).fract();
            let a = alpha.cos() / (delta / 2.0).cos();
            (a.abs() <= 1.0).then(|| {
                let n3 =
                    (n2 + n4).normalize() * a + n2.cross(&n4).normalize() * (1.0 - a * a).sqrt();
                (l, n3, alpha.sin().signum())
            })
        })
        .unwrap();
    let psi = TAU * f64::from(l);
    q = roll(&q, &(n2.cross(&n3).normalize() * sign), psi);
    q = roll(&q, &(n3.cross(&n4).normalize() * sign), psi);
    let at4 = RollingSphereState::from_vector(&q);
    assert!(
        (at4.x / 10.0 - n4).norm() < 1e-12,
        "the slip itself reaches x4"
    );
    // The printed twist at x4.
    let phi = s2::signed_angle(
        &at4.attitude.column(1).into_owned(),
        &r_a.column(1).into_owned(),
        &n4,
    );
    for (c, psi) in [
        (Vector2::new(0.0, 1.0), PI / 2.0),
        (Vector2::new(1.0, 0.0), phi / 2.0),
        (Vector2::new(0.0, -1.0), PI),
        (Vector2::new(-1.0, 0.0), phi / 2.0),
        (Vector2::new(0.0, 1.0), PI / 2.0),
    ] {
        let s = RollingSphereState::from_vector(&q);
        q = roll(&q, &(s.gamma * c.x + s.sigma * c.y), psi);
    }
    q = roll(&q, &-chi_a, alpha_a);
    let end = RollingSphereState::from_vector(&q);
    let dx = (end.x - xf).norm();
    let dr = so3::log(&end.attitude).norm();
    eprintln!(
        "printed 5.4.1 order on Example 5.4.2: l = {l}, Phi = {phi}, miss dx = {dx}, dR = {dr}"
    );
    // ERRATA reports 0.034 and 0.064 rad for this example; anything above 1e-3 is a miss
    // by six orders of the goal tolerance.
    assert!(dx > 1e-3 && dr > 1e-3, "printed plan: dx {dx}, dR {dr}");
}
