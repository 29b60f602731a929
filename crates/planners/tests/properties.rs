//! Property tests: random starts, goals, radii and timings on every surface, for every
//! planner. Each case must reach its goal to 1e-8 (the tolerance for random
//! inputs) or return a documented typed error; never NaN, never a panic.
//!
//! Seeded (deterministic): 256 cases per planner by default; set `PROPTEST_CASES=10000`
//! for the long run (proptest reads it).
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

use chaplygin_geometry::{AnySurface, Hyperboloid, Plane, Sphere, Surface, Torus, so3};
use chaplygin_planners::rolling_sphere::ball_state;
use chaplygin_planners::{
    PlanError, PlanOptions, RulingFamily, Timing, plan_knife_edge, plan_rolling_disk,
    plan_rolling_sphere,
};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, default_frame};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::f64::consts::PI;

/// Random inputs: the tolerance is 1e-8 as the issue asks (the examples are held to
/// 1e-9); long rolls at large rates accumulate a few more ulps than the examples.
const TOL: f64 = 1e-8;

fn config(seed: u64) -> Config {
    Config {
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn unit(theta: f64, phi: f64) -> Vector3<f64> {
    Vector3::new(phi.cos() * theta.cos(), phi.cos() * theta.sin(), phi.sin())
}

/// A unit tangent at `x` at angle `a` in the default frame.
fn tangent<M: Surface>(m: &M, x: &Vector3<f64>, a: f64) -> Vector3<f64> {
    let (e1, e2) = default_frame(&m.normal(x));
    e1 * a.cos() + e2 * a.sin()
}

fn timing(t: f64, explicit: bool, n: usize) -> Timing {
    if explicit {
        Timing::SwitchTimes((1..=n).map(|i| t * i as f64).collect())
    } else {
        Timing::StepDuration(t)
    }
}

fn knife(surface: &AnySurface, start: KnifeEdgeState, goal: KnifeEdgeState, t: Timing) {
    let options = PlanOptions::default().with_ruling_family(RulingFamily::First);
    let plan = plan_knife_edge(surface, &start, &goal, &t, &options).unwrap();
    assert!(
        plan.segments
            .iter()
            .all(|s| s.controls.speed.is_finite() && s.controls.turn_rate.is_finite())
    );
    let v = plan.verification.unwrap();
    assert!(
        v.error.max() < TOL,
        "{:?} from {start:?} to {goal:?}",
        v.error
    );
}

proptest! {
    #![proptest_config(config(0x3401))]
    #[test]
    fn knife_edge_plane(
        (nt, np) in (0.0..2.0 * PI, -1.5..1.5f64),
        (a, b, c, d) in (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64),
        (h0, hf) in (-PI..PI, -PI..PI),
        t in 0.1..5.0f64, explicit: bool,
    ) {
        let plane = Plane::new(Vector3::new(1.0, -2.0, 0.5), unit(nt, np)).unwrap();
        let (e1, e2) = default_frame(plane.unit_normal());
        let p = |u: f64, v: f64| plane.point() + e1 * u + e2 * v;
        let (x0, xf) = (p(a, b), p(c, d));
        knife(
            &AnySurface::Plane(plane.clone()),
            KnifeEdgeState { x: x0, heading: tangent(&plane, &x0, h0) },
            KnifeEdgeState { x: xf, heading: tangent(&plane, &xf, hf) },
            timing(t, explicit, 3),
        );
    }

    #[test]
    fn knife_edge_sphere(
        radius in 0.2..20.0f64,
        (t0, p0, tf, pf) in (0.0..2.0 * PI, -1.5..1.5f64, 0.0..2.0 * PI, -1.5..1.5f64),
        (h0, hf) in (-PI..PI, -PI..PI),
        t in 0.1..5.0f64, explicit: bool,
    ) {
        let sphere = Sphere::new(Vector3::new(0.5, -1.0, 2.0), radius).unwrap();
        let x = |t: f64, p: f64| sphere.center() + unit(t, p) * radius;
        let (x0, xf) = (x(t0, p0), x(tf, pf));
        knife(
            &AnySurface::Sphere(sphere.clone()),
            KnifeEdgeState { x: x0, heading: tangent(&sphere, &x0, h0) },
            KnifeEdgeState { x: xf, heading: tangent(&sphere, &xf, hf) },
            timing(t, explicit, 3),
        );
    }
}

proptest! {
    #![proptest_config(config(0x3601))]
    #[test]
    fn knife_edge_hyperboloid(
        waist in 0.3..3.0f64,
        (u0, v0, uf, vf) in (-PI..PI, -3.0..3.0f64, -PI..PI, -3.0..3.0f64),
        (h0, hf) in (-PI..PI, -PI..PI),
        second: bool, t in 0.5..3.0f64,
    ) {
        let m = Hyperboloid::new(waist).unwrap();
        let x = |u: f64, v: f64| Vector3::new(u.cos() - v * u.sin(), u.sin() + v * u.cos(), v) * waist;
        let (x0, xf) = (x(u0, v0), x(uf, vf));
        let options = PlanOptions::default().with_ruling_family(if second { RulingFamily::Second } else { RulingFamily::First });
        let start = KnifeEdgeState { x: x0, heading: tangent(&m, &x0, h0) };
        let goal = KnifeEdgeState { x: xf, heading: tangent(&m, &xf, hf) };
        let plan = plan_knife_edge(&AnySurface::Hyperboloid(m), &start, &goal,
            &Timing::StepDuration(t), &options).unwrap();
        let v = plan.verification.unwrap();
        prop_assert!(v.error.max() < TOL, "{:?}", v.error);
    }

    #[test]
    fn knife_edge_torus(
        major in 1.0..6.0f64, ratio in 0.05..0.9f64,
        (u0, v0, uf, vf) in (-PI..PI, -PI..PI, -PI..PI, -PI..PI),
        (h0, hf) in (-PI..PI, -PI..PI),
        t in 0.5..3.0f64,
    ) {
        let minor = major * ratio;
        let m = Torus::new(major, minor).unwrap();
        let x = |u: f64, v: f64| Vector3::new(
            (major + minor * v.cos()) * u.cos(), (major + minor * v.cos()) * u.sin(), minor * v.sin());
        let (x0, xf) = (x(u0, v0), x(uf, vf));
        knife(
            &AnySurface::Torus(m.clone()),
            KnifeEdgeState { x: x0, heading: tangent(&m, &x0, h0) },
            KnifeEdgeState { x: xf, heading: tangent(&m, &xf, hf) },
            Timing::StepDuration(t),
        );
    }
}

fn disk(
    surface: &AnySurface,
    r: f64,
    x0: Vector3<f64>,
    g0: Vector3<f64>,
    xf: Vector3<f64>,
    gf: Vector3<f64>,
    t: Timing,
) {
    let at = |x, heading| RollingDiskState {
        x,
        heading,
        roll_rate: 0.0,
        steer_rate: 0.0,
    };
    let plan = plan_rolling_disk(
        surface,
        r,
        &at(x0, g0),
        &at(xf, gf),
        &t,
        &PlanOptions::default(),
    )
    .unwrap();
    let v = plan.verification.unwrap();
    assert!(v.error.max() < TOL, "{:?}", v.error);
}

proptest! {
    #![proptest_config(config(0x4401))]
    #[test]
    fn rolling_disk_plane(
        r in 0.05..2.0f64,
        (a, b, c, d) in (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64),
        (h0, hf) in (-PI..PI, -PI..PI),
        t in 0.1..5.0f64, explicit: bool,
    ) {
        let m = Plane::horizontal();
        let (x0, xf) = (Vector3::new(a, b, 0.0), Vector3::new(c, d, 0.0));
        disk(&AnySurface::Plane(m.clone()), r, x0, tangent(&m, &x0, h0), xf,
            tangent(&m, &xf, hf), timing(t, explicit, 3));
    }

    #[test]
    fn rolling_disk_sphere(
        r in 0.05..2.0f64, radius in 0.5..10.0f64,
        (t0, p0, tf, pf) in (0.0..2.0 * PI, -1.5..1.5f64, 0.0..2.0 * PI, -1.5..1.5f64),
        (h0, hf) in (-PI..PI, -PI..PI),
        t in 0.1..5.0f64, explicit: bool,
    ) {
        let m = Sphere::centered(radius).unwrap();
        let (x0, xf) = (unit(t0, p0) * radius, unit(tf, pf) * radius);
        disk(&AnySurface::Sphere(m.clone()), r, x0, tangent(&m, &x0, h0), xf,
            tangent(&m, &xf, hf), timing(t, explicit, 3));
    }
}

fn rotation(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    so3::exp(&Vector3::new(a, b, c))
}

proptest! {
    #![proptest_config(config(0x5301))]
    #[test]
    fn rolling_sphere_plane(
        r_s in 0.1..3.0f64,
        (a, b, c, d) in (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64),
        (w0, wf) in ((-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64), (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64)),
        t in 0.1..5.0f64, explicit: bool,
    ) {
        let m = Plane::horizontal();
        let start = ball_state(&m, Vector3::new(a, b, 0.0), rotation(w0.0, w0.1, w0.2));
        let goal = ball_state(&m, Vector3::new(c, d, 0.0), rotation(wf.0, wf.1, wf.2));
        let plan = plan_rolling_sphere(&AnySurface::Plane(m), r_s, &start, &goal,
            &timing(t, explicit, 10), &PlanOptions::default()).unwrap();
        let v = plan.verification.unwrap();
        prop_assert!(v.error.max() < TOL, "{:?}", v.error);
    }

    #[test]
    fn rolling_sphere_sphere(
        r_s in 0.1..2.0f64, ratio in 1.05..20.0f64,
        (t0, p0, tf, pf) in (0.0..2.0 * PI, -1.5..1.5f64, 0.0..2.0 * PI, -1.5..1.5f64),
        (w0, wf) in ((-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64), (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64)),
        t in 0.5..3.0f64,
    ) {
        let radius = r_s * ratio;
        let m = Sphere::centered(radius).unwrap();
        let start = ball_state(&m, unit(t0, p0) * radius, rotation(w0.0, w0.1, w0.2));
        let goal = ball_state(&m, unit(tf, pf) * radius, rotation(wf.0, wf.1, wf.2));
        match plan_rolling_sphere(&AnySurface::Sphere(m), r_s, &start, &goal,
            &Timing::StepDuration(t), &PlanOptions::default()) {
            Ok(plan) => {
                let v = plan.verification.unwrap();
                prop_assert!(v.error.max() < TOL, "{:?}", v.error);
            }
            // Documented: no slip for any l <= 1000 from where the rectangle reaches, or
            // no root of the twist equation (seen near R_s/r_s = 2 and at a few exact
            // rationals such as 6/5; docs/planners.md, "Limits and open items").
            Err(PlanError::NoSlip { .. } | PlanError::TwistNotFound { .. }) => {}
            Err(other) => prop_assert!(false, "undocumented error {other:?}"),
        }
    }
}
