//! Rest-to-rest plans of the dynamic extensions: every plan's accelerations integrated
//! from rest at the start (DOP853 on the dynamic system, independently of the plan's own
//! verification) reach the goal at rest, pass through every planned waypoint (so the
//! kinematic path is followed) and respect the bounds; on every surface with a kinematic
//! planner.
#![allow(clippy::unwrap_used, clippy::panic, clippy::indexing_slicing)] // test helpers

use chaplygin_geometry::{AnySurface, Ellipsoid, FormulaSurface, Surface, Torus};
use chaplygin_integrator::{Segment, simulate};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::dynamic::{self, Phase};
use chaplygin_planners::thesis;
use chaplygin_planners::{
    GeneralOptions, PlanError, PlanOptions, Timing, VerifiedBy, VerifyMode, default_integrator,
};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdgeDynamic, KnifeEdgeDynamicState, KnifeEdgeState,
    RollingSphereDynamic, RollingSphereDynamicState, RollingSphereState,
};
use nalgebra::{SVector, Vector2, Vector3};

/// The kinematic plans' goal tolerance (1e-9 on the dissertation's surfaces, 1e-8 on
/// any surface, as their own tests); DOP853 at 1e-13 adds < 1e-10 over these plans.
const TOL: f64 = 1e-9;
const GENERAL_TOL: f64 = 1e-8;

/// Acceleration bounds: a triangle on every segment (0.05), mixed (1), trapezoids (50).
const BOUNDS: [f64; 3] = [0.05, 1.0, 50.0];

/// The dynamic plan's segments integrated from `z0` by DOP853 (1e-13, projection): the
/// state after each segment.
fn integrate<D, const NM: usize>(
    system: &D,
    z0: &SVector<f64, NM>,
    segments: &[(f64, Vector2<f64>)],
) -> Vec<SVector<f64, NM>>
where
    D: ControlAffine<NM, 2> + ConfigurationManifold<NM>,
{
    let mut z = *z0;
    segments
        .iter()
        .map(|&(t, u)| {
            z = simulate(
                system,
                &z,
                &[Segment::new(t, u)],
                &default_integrator(),
                None,
            )
            .unwrap()
            .final_state;
            z
        })
        .collect()
}

/// The checks shared by both systems: the integrated states match the planned
/// waypoints (`distance`), the last is at rest; each acceleration is at most `a`, each
/// rate at most the kinematic segment's `|u|_inf`.
fn check_scaled<S, C, KS, KC>(
    plan: &dynamic::DynamicPlan<S, C, KS, KC>,
    accel: impl Fn(&C) -> Vector2<f64>,
    kinematic_rate: impl Fn(&KC) -> f64,
    rates: impl Fn(&S) -> Vector2<f64>,
) {
    let a = plan.max_accel;
    assert_eq!(plan.phases.len(), plan.plan.segments.len());
    assert_eq!(plan.plan.waypoints.len(), plan.plan.segments.len());
    for ((segment, from), waypoint) in plan
        .plan
        .segments
        .iter()
        .zip(&plan.phases)
        .zip(&plan.plan.waypoints)
    {
        let k = &plan.kinematic.segments[from.segment];
        assert_eq!((segment.label, segment.step), (k.label, k.step));
        assert!(accel(&segment.controls).amax() <= a * (1.0 + 1e-15));
        let peak = kinematic_rate(&k.controls);
        assert!(rates(waypoint).amax() <= peak * (1.0 + 1e-12) + 1e-15);
        if matches!(from.phase, Phase::Decelerate | Phase::Rest) {
            assert_eq!(rates(waypoint), Vector2::zeros());
        }
    }
    // A kinematic null step keeps its slot at rest; every other step is two or three parts.
    for (k, s) in plan.kinematic.segments.iter().enumerate() {
        let parts = plan.phases.iter().filter(|p| p.segment == k).count();
        if kinematic_rate(&s.controls) == 0.0 || s.duration == 0.0 {
            assert_eq!(parts, 1, "segment {k}");
        } else {
            assert!((2..=3).contains(&parts), "segment {k}: {parts}");
        }
    }
}

fn knife_check(surface: &AnySurface, plan: &dynamic::KnifeEdgeDynamicPlan, tol: f64) {
    check_scaled(
        plan,
        |c| c.to_vector(),
        |c| c.to_vector().amax(),
        |s| Vector2::new(s.speed, s.turn_rate),
    );
    let verified = plan.plan.verification.as_ref().unwrap();
    assert!(verified.error.max() < tol, "{:?}", verified.error);
    if let (AnySurface::Plane(_) | AnySurface::Sphere(_), VerifiedBy::Integrator(_)) =
        (surface, verified.method)
    {
        panic!("plane and sphere verify by the closed forms");
    }
    let segments: Vec<_> = plan
        .plan
        .segments
        .iter()
        .map(|s| (s.duration, s.controls.to_vector()))
        .collect();
    let states = integrate(
        &KnifeEdgeDynamic::new(surface.clone()),
        &plan.plan.start.to_vector(),
        &segments,
    );
    for (z, w) in states.iter().zip(&plan.plan.waypoints) {
        let s = KnifeEdgeDynamicState::from_vector(z);
        assert!((s.x - w.x).norm() < tol, "{:?} vs {:?}", s, w);
        assert!((s.heading - w.heading).norm() < tol);
        assert!((s.speed - w.speed).abs() < tol && (s.turn_rate - w.turn_rate).abs() < tol);
    }
    let end = KnifeEdgeDynamicState::from_vector(states.last().unwrap());
    assert!((end.x - plan.plan.goal.x).norm() < tol);
    assert!((end.heading - plan.plan.goal.heading).norm() < tol);
    assert!(end.speed.abs().max(end.turn_rate.abs()) < tol);
}

fn knife_endpoints(start: &KnifeEdgeState, goal: &KnifeEdgeState, a: f64) -> Endpoints {
    let rest = |s: &KnifeEdgeState| KnifeEdgeDynamicState {
        x: s.x,
        heading: s.heading,
        speed: 0.0,
        turn_rate: 0.0,
    };
    Endpoints::KnifeEdgeDynamic {
        max_accel: a,
        start: rest(start),
        goal: rest(goal),
    }
}

fn ball_endpoints(
    r: f64,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    a: f64,
) -> Endpoints {
    let rest = |s: &RollingSphereState| RollingSphereDynamicState {
        x: s.x,
        attitude: s.attitude,
        gamma: s.gamma,
        sigma: s.sigma,
        omega1: 0.0,
        omega2: 0.0,
    };
    Endpoints::RollingSphereDynamic {
        ball_radius: r,
        max_accel: a,
        start: rest(start),
        goal: rest(goal),
    }
}

/// Examples 3.4.2, 3.5.3, 3.6.2, 3.7.2 rest to rest: plane, sphere, hyperboloid, torus.
#[test]
fn knife_edge_thesis_examples_rest_to_rest() {
    for example in thesis::knife_edge().unwrap() {
        for a in BOUNDS {
            let endpoints = knife_endpoints(&example.start, &example.goal, a);
            let AnyPlan::KnifeEdgeDynamic(plan) = any::plan(
                &example.surface,
                &endpoints,
                &example.timing,
                &example.options,
            )
            .unwrap() else {
                panic!("not a dynamic knife-edge plan")
            };
            knife_check(&example.surface, &plan, TOL);
            // Slower than the kinematic plan, never faster: the rates are at most its own.
            assert!(plan.plan.duration() >= plan.kinematic.duration() * (1.0 - 1e-12));
        }
    }
}

/// The geodesic planner's paths on an ellipsoid and a formula surface, rest to rest.
#[test]
fn knife_edge_on_any_surface_rest_to_rest() {
    let ellipsoid = Ellipsoid::new([2.0, 1.5, 1.0]).unwrap();
    let start = KnifeEdgeState {
        x: Vector3::new(2.0, 0.0, 0.0),
        heading: Vector3::z(),
    };
    let goal = KnifeEdgeState {
        x: Vector3::new(0.0, 0.0, 1.0),
        heading: Vector3::y(),
    };
    let formula = FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap();
    let at = |x: f64, y: f64| Vector3::new(x, y, 0.3 * x.sin() * y.cos());
    let on_graph = |x: Vector3<f64>| {
        let n = formula.normal(&x);
        let h = Vector3::x() - n * n.x;
        KnifeEdgeState {
            x,
            heading: h.normalize(),
        }
    };
    let cases = [
        (AnySurface::Ellipsoid(ellipsoid), start, goal),
        (
            AnySurface::Formula(formula.clone()),
            on_graph(at(-1.0, 0.5)),
            on_graph(at(1.2, -0.4)),
        ),
    ];
    for (surface, start, goal) in cases {
        for a in [0.05, 2.0] {
            let plan = any::plan_on_surface(
                &surface,
                &knife_endpoints(&start, &goal, a),
                &Timing::StepDuration(1.0),
                &PlanOptions::default(),
                &GeneralOptions::default(),
            )
            .unwrap();
            let AnyPlan::KnifeEdgeDynamic(plan) = plan else {
                panic!("not a dynamic knife-edge plan")
            };
            knife_check(&surface, &plan, GENERAL_TOL);
        }
    }
}

fn ball_check(surface: &AnySurface, radius: f64, plan: &dynamic::BallDynamicPlan, tol: f64) {
    check_scaled(
        plan,
        |c| c.to_vector(),
        |c| c.omega.amax(),
        |s| Vector2::new(s.omega1, s.omega2),
    );
    let verified = plan.plan.verification.as_ref().unwrap();
    assert!(verified.error.max() < tol, "{:?}", verified.error);
    let segments: Vec<_> = plan
        .plan
        .segments
        .iter()
        .map(|s| (s.duration, s.controls.to_vector()))
        .collect();
    let system = RollingSphereDynamic::new(surface.clone(), radius).unwrap();
    let states = integrate(&system, &plan.plan.start.to_vector(), &segments);
    for (z, w) in states.iter().zip(&plan.plan.waypoints) {
        let s = RollingSphereDynamicState::from_vector(z);
        assert!((s.x - w.x).norm() < tol, "{:?} vs {:?}", s.x, w.x);
        assert!((s.attitude - w.attitude).norm() < tol);
        assert!((s.omega1 - w.omega1).abs() < tol && (s.omega2 - w.omega2).abs() < tol);
    }
    let end = RollingSphereDynamicState::from_vector(states.last().unwrap());
    assert!((end.x - plan.plan.goal.x).norm() < tol);
    assert!((end.attitude - plan.plan.goal.attitude).norm() < tol);
    assert!(end.omega1.abs().max(end.omega2.abs()) < tol);
}

/// Examples 5.3.2 (plane) and 5.4.2 (sphere) rest to rest.
#[test]
fn rolling_sphere_thesis_examples_rest_to_rest() {
    for example in thesis::rolling_sphere().unwrap() {
        let r = example.radius.unwrap();
        for a in BOUNDS {
            let endpoints = ball_endpoints(r, &example.start, &example.goal, a);
            let AnyPlan::RollingSphereDynamic(plan) = any::plan(
                &example.surface,
                &endpoints,
                &example.timing,
                &example.options,
            )
            .unwrap() else {
                panic!("not a dynamic ball plan")
            };
            assert_eq!(
                plan.plan.verification.as_ref().unwrap().method,
                VerifiedBy::ExactFlow
            );
            ball_check(&example.surface, r, &plan, TOL);
        }
    }
}

/// The ball's solved rolls on a torus, rest to rest.
#[test]
fn rolling_sphere_on_a_torus_rest_to_rest() {
    let torus = Torus::new(3.0, 1.0).unwrap();
    let surface = AnySurface::Torus(torus.clone());
    let x0 = Vector3::new(4.0, 0.0, 0.0);
    let xf = Vector3::new(0.0, 4.0, 0.0);
    let start = RollingSphereState::with_default_frame(&torus, x0, nalgebra::Matrix3::identity());
    let goal = RollingSphereState::with_default_frame(
        &torus,
        xf,
        chaplygin_geometry::so3::exp(&Vector3::new(0.2, -0.4, 0.9)),
    );
    let plan = any::plan_on_surface(
        &torus,
        &ball_endpoints(0.5, &start, &goal, 1.0),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
        &GeneralOptions::default(),
    )
    .unwrap();
    let AnyPlan::RollingSphereDynamic(plan) = plan else {
        panic!("not a dynamic ball plan")
    };
    ball_check(&surface, 0.5, &plan, GENERAL_TOL);
}

/// A path length is the kinematic plan's: the path is the same.
#[test]
fn path_length_is_the_kinematic_one() {
    let [example, ..] = thesis::knife_edge().unwrap();
    let endpoints = knife_endpoints(&example.start, &example.goal, 0.3);
    let plan = any::plan(
        &example.surface,
        &endpoints,
        &example.timing,
        &example.options,
    )
    .unwrap();
    let kinematic = any::plan(
        &example.surface,
        &Endpoints::KnifeEdge {
            start: example.start,
            goal: example.goal,
        },
        &example.timing,
        &example.options,
    )
    .unwrap();
    assert_eq!(
        plan.path_length(&endpoints),
        kinematic.path_length(&Endpoints::KnifeEdge {
            start: example.start,
            goal: example.goal
        })
    );
    assert!(endpoints.is_dynamic());
}

#[test]
fn bad_bounds_and_moving_endpoints_are_refused() {
    let [example, ..] = thesis::knife_edge().unwrap();
    for a in [0.0, -2.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let endpoints = knife_endpoints(&example.start, &example.goal, a);
        let err = any::plan(
            &example.surface,
            &endpoints,
            &example.timing,
            &example.options,
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                PlanError::InvalidOption {
                    option: "max_accel",
                    ..
                }
            ),
            "{a}: {err}"
        );
    }
    let Endpoints::KnifeEdgeDynamic { start, goal, .. } =
        knife_endpoints(&example.start, &example.goal, 1.0)
    else {
        unreachable!()
    };
    for (which, speed) in [("start", 0.1), ("goal", f64::NAN)] {
        let moving = KnifeEdgeDynamicState { speed, ..start };
        let (s, g) = if which == "start" {
            (moving, goal)
        } else {
            (start, KnifeEdgeDynamicState { speed, ..goal })
        };
        let endpoints = Endpoints::KnifeEdgeDynamic {
            max_accel: 1.0,
            start: s,
            goal: g,
        };
        let err = any::plan(
            &example.surface,
            &endpoints,
            &example.timing,
            &example.options,
        )
        .unwrap_err();
        assert!(
            matches!(err, PlanError::MovingEndpoint { which: w, .. } if w == which),
            "{err}"
        );
        assert!(err.to_string().contains("rest to rest"), "{err}");
    }
}

/// `VerifyMode::None` plans without integrating; `Integrate` uses the integrator given.
#[test]
fn verify_modes() {
    let [example, ..] = thesis::knife_edge().unwrap();
    let endpoints = knife_endpoints(&example.start, &example.goal, 1.0);
    let none = any::plan(
        &example.surface,
        &endpoints,
        &example.timing,
        &example.options.with_verify(VerifyMode::None),
    )
    .unwrap();
    assert!(none.error().is_none());
    let config = default_integrator().with_rtol(1e-12);
    let integrated = any::plan(
        &example.surface,
        &endpoints,
        &example.timing,
        &example.options.with_verify(VerifyMode::Integrate(config)),
    )
    .unwrap();
    let AnyPlan::KnifeEdgeDynamic(p) = integrated else {
        panic!("not a dynamic knife-edge plan")
    };
    let v = p.plan.verification.unwrap();
    assert_eq!(v.method, VerifiedBy::Integrator(config));
    assert!(v.error.max() < TOL);
}
