//! Planning on any surface: the geodesic solver against closed forms, and the three
//! general planners on seeded random inputs, each plan verified by integration.

use chaplygin_geometry::sample::{
    sample_hyperboloid_point, sample_rotation, sample_unit_tangent, sample_unit_vector,
};
use chaplygin_geometry::{
    AnySurface, Ellipsoid, Hyperboloid, Plane, Real, Sphere, Surface, Torus, s2,
};
use chaplygin_planners::general::{
    GeneralOptions, knife_edge, path_length, rolling_disk, rolling_sphere,
};
use chaplygin_planners::geodesic::{GeodesicError, GeodesicOptions, solve_geodesic};
use chaplygin_planners::{PlanError, PlanOptions, Timing, plan_knife_edge};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// The goal tolerance for plans on any surface.
const GOAL_TOL: f64 = 1e-8;
/// The tolerance for geodesics against closed forms: the solver stops at
/// 1e-11 relative residual and integrates at 1e-13, so 1e-10 has an order of margin.
const CLOSED_FORM_TOL: f64 = 1e-10;

/// The graph `x3 = 0.3 sin(x1) cos(x2)` as `phi = x3 - 0.3 sin(x1) cos(x2)` (the same
/// function `chaplygin_geometry::FormulaSurface` compiles from that text; the equivalence
/// is tested there).
#[derive(Debug, Clone)]
struct Graph;
impl Surface for Graph {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        x[2].clone() - S::from_f64(0.3) * x[0].clone().sin() * x[1].clone().cos()
    }
}

fn graph_point(rng: &mut StdRng) -> Vector3<f64> {
    let (x, y): (f64, f64) = (rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
    Vector3::new(x, y, 0.3 * x.sin() * y.cos())
}

fn ellipsoid() -> Result<Ellipsoid, Box<dyn std::error::Error>> {
    Ok(Ellipsoid::new([2.0, 1.5, 1.0])?)
}

/// A point of the ellipsoid (2, 1.5, 1) from its parametrisation (on M to rounding).
fn ellipsoid_point(rng: &mut StdRng) -> Vector3<f64> {
    let th: f64 = rng.random_range(0.0..PI);
    let ph: f64 = rng.random_range(0.0..TAU);
    Vector3::new(
        2.0 * th.sin() * ph.cos(),
        1.5 * th.sin() * ph.sin(),
        th.cos(),
    )
}

fn torus_point(big: f64, r: f64, u: f64, v: f64) -> Vector3<f64> {
    Vector3::new(
        (big + r * v.cos()) * u.cos(),
        (big + r * v.cos()) * u.sin(),
        r * v.sin(),
    )
}

#[test]
fn sphere_geodesics_match_great_circles() -> TestResult {
    let mut rng = StdRng::seed_from_u64(601);
    let options = GeodesicOptions::default();
    for _ in 0..40 {
        let radius = rng.random_range(0.5..4.0);
        let c = sample_unit_vector(&mut rng) * rng.random_range(0.0..2.0);
        let sphere = Sphere::new(c, radius)?;
        let (n0, nf) = (sample_unit_vector(&mut rng), sample_unit_vector(&mut rng));
        let (x0, xf) = (c + n0 * radius, c + nf * radius);
        let g = solve_geodesic(&sphere, &x0, &xf, &options)?;
        // Closed form (3.5.2): arc length R angle, headings sigma1 x n0 and sigma1 x nf.
        let sigma1 = n0.cross(&nf).normalize();
        assert!((g.length - radius * s2::angle_between(&n0, &nf)).abs() < CLOSED_FORM_TOL);
        assert!((g.heading_start - sigma1.cross(&n0)).norm() < CLOSED_FORM_TOL);
        assert!((g.heading_end - sigma1.cross(&nf)).norm() < CLOSED_FORM_TOL);
    }
    Ok(())
}

#[test]
fn plane_geodesics_are_segments() -> TestResult {
    let mut rng = StdRng::seed_from_u64(602);
    for _ in 0..40 {
        let n = sample_unit_vector(&mut rng);
        let p = sample_unit_vector(&mut rng);
        let plane = Plane::new(p, n)?;
        let on = |v: Vector3<f64>| v - n * n.dot(&v) + n * n.dot(&p);
        let x0 = on(sample_unit_vector(&mut rng) * 3.0);
        let xf = on(sample_unit_vector(&mut rng) * 3.0);
        let g = solve_geodesic(&plane, &x0, &xf, &GeodesicOptions::default())?;
        let d = xf - x0;
        assert!((g.length - d.norm()).abs() < CLOSED_FORM_TOL);
        assert!((g.heading_start - d.normalize()).norm() < CLOSED_FORM_TOL);
        assert!((g.heading_end - d.normalize()).norm() < CLOSED_FORM_TOL);
    }
    Ok(())
}

#[test]
fn torus_meridians_and_outer_equator_are_recovered() -> TestResult {
    let (big, r) = (5.0, 2.0);
    let torus = Torus::new(big, r)?;
    let options = GeodesicOptions::default();
    let mut rng = StdRng::seed_from_u64(603);
    for _ in 0..20 {
        // A meridian arc of |dv| < 2: shorter than the conjugate distance, and much
        // shorter than any path leaving the meridian.
        let u = rng.random_range(-PI..PI);
        let v0 = rng.random_range(-1.0..1.0);
        let vf = v0 + rng.random_range(0.2..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let g = solve_geodesic(
            &torus,
            &torus_point(big, r, u, v0),
            &torus_point(big, r, u, vf),
            &options,
        )?;
        assert!((g.length - r * (vf - v0).abs()).abs() < CLOSED_FORM_TOL);
        let tv = |v: f64| Vector3::new(-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos());
        let sign = (vf - v0).signum();
        assert!((g.heading_start - tv(v0) * sign).norm() < CLOSED_FORM_TOL);
        assert!((g.heading_end - tv(vf) * sign).norm() < CLOSED_FORM_TOL);
        // The outer equator, |du| <= 1.2: within the conjugate distance pi sqrt(14)
        // = 11.75 of the equator (K = 1/14 there), so it is the minimiser.
        let u0 = rng.random_range(-PI..PI);
        let du = rng.random_range(0.2..1.2) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let g = solve_geodesic(
            &torus,
            &torus_point(big, r, u0, 0.0),
            &torus_point(big, r, u0 + du, 0.0),
            &options,
        )?;
        assert!((g.length - (big + r) * du.abs()).abs() < CLOSED_FORM_TOL);
        let tu = |u: f64| Vector3::new(-u.sin(), u.cos(), 0.0) * du.signum();
        assert!((g.heading_start - tu(u0)).norm() < CLOSED_FORM_TOL);
        assert!((g.heading_end - tu(u0 + du)).norm() < CLOSED_FORM_TOL);
    }
    Ok(())
}

#[test]
fn antipodes_and_coincident_points() -> TestResult {
    let sphere = Sphere::centered(2.0)?;
    let options = GeodesicOptions::default();
    // Every great circle joins the poles: any one of length 2 pi.
    let g = solve_geodesic(
        &sphere,
        &(Vector3::z() * 2.0),
        &(Vector3::z() * -2.0),
        &options,
    )?;
    assert!((g.length - 2.0 * PI).abs() < CLOSED_FORM_TOL);
    let x = Vector3::new(2.0, 0.0, 0.0);
    let g = solve_geodesic(&sphere, &x, &x, &options)?;
    assert_eq!(g.length, 0.0);
    Ok(())
}

#[test]
fn geodesic_errors_are_typed() -> TestResult {
    let sphere = Sphere::centered(1.0)?;
    let off = solve_geodesic(
        &sphere,
        &Vector3::new(0.0, 0.0, 1.1),
        &Vector3::x(),
        &GeodesicOptions::default(),
    );
    assert!(matches!(
        off,
        Err(GeodesicError::OffSurface { which: "start", .. })
    ));
    // A tolerance no integration can reach, one iteration, no fan: the best residual is
    // reported.
    let strict = GeodesicOptions::default()
        .with_tolerance(1e-300)
        .with_max_iterations(1)
        .with_fan_headings(0);
    match solve_geodesic(&sphere, &Vector3::z(), &Vector3::x(), &strict) {
        Err(GeodesicError::NotConverged {
            best_residual,
            starts: 1,
            iterations: 1,
            ..
        }) => assert!(best_residual.is_finite() && best_residual < 1.0),
        other => return Err(format!("expected NotConverged, got {other:?}").into()),
    }
    let bad = GeodesicOptions::default().with_max_starts(0);
    assert!(matches!(
        solve_geodesic(&sphere, &Vector3::z(), &Vector3::x(), &bad),
        Err(GeodesicError::InvalidOption {
            option: "max_starts",
            ..
        })
    ));
    Ok(())
}

/// Seeded start/goal pairs for all three planners; every plan must reach its goal to
/// 1e-8 by DOP853 integration. On 200 pairs per surface (docs/planners.md) no typed
/// error occurred, so none is accepted here either.
fn all_planners_reach_goals<M: Surface + Clone>(
    surface: &M,
    point: &dyn Fn(&mut StdRng) -> Vector3<f64>,
    seed: u64,
    cases: usize,
) -> TestResult {
    let mut rng = StdRng::seed_from_u64(seed);
    let general = GeneralOptions::default();
    let options = PlanOptions::default();
    for case in 0..cases {
        let (a, b) = (point(&mut rng), point(&mut rng));
        let ha = sample_unit_tangent(surface, &a, &mut rng)?;
        let hb = sample_unit_tangent(surface, &b, &mut rng)?;
        let t = Timing::StepDuration(rng.random_range(0.5..2.0));
        let ke = |x, heading| KnifeEdgeState { x, heading };
        let p = knife_edge(surface, &ke(a, ha), &ke(b, hb), &t, &options, &general)?;
        let e = p.plan.verification.ok_or("no verification")?.error.max();
        assert!(e < GOAL_TOL, "knife edge case {case}: {e:e}");
        // The geodesic leg is no longer than the fan bound and at least the chord.
        assert!(p.geodesic.length >= (b - a).norm() - 1e-12);

        let radius = rng.random_range(0.05..0.5);
        let ds = |x, heading| RollingDiskState {
            x,
            heading,
            roll_rate: 0.0,
            steer_rate: 0.0,
        };
        let p = rolling_disk(
            surface,
            radius,
            &ds(a, ha),
            &ds(b, hb),
            &t,
            &options,
            &general,
        )?;
        assert_eq!(p.plan.segments.len(), 6);
        let err = p.plan.verification.ok_or("no verification")?.error;
        assert!(err.max() < GOAL_TOL, "disk case {case}: {:e}", err.max());
        assert!(err.rest.is_some_and(|r| r < GOAL_TOL));

        let r_s = rng.random_range(0.05..0.5);
        let s = RollingSphereState::with_default_frame(surface, a, sample_rotation(&mut rng));
        let g = RollingSphereState::with_default_frame(surface, b, sample_rotation(&mut rng));
        let p = rolling_sphere(surface, r_s, &s, &g, &t, &options, &general)?;
        assert_eq!(p.plan.segments.len(), 11);
        let err = p.plan.verification.ok_or("no verification")?.error;
        assert!(err.max() < GOAL_TOL, "ball case {case}: {:e}", err.max());
    }
    Ok(())
}

#[test]
fn ellipsoid_random_pairs_reach_their_goals() -> TestResult {
    all_planners_reach_goals(&ellipsoid()?, &ellipsoid_point, 604, 24)
}

#[test]
fn implicit_graph_random_pairs_reach_their_goals() -> TestResult {
    all_planners_reach_goals(&Graph, &graph_point, 605, 24)
}

/// The three-step geodesic route against the thesis's 7-step routes: both reach the
/// goal, and the geodesic route is never longer (the 7-step route is a path of
/// geodesics, so the minimiser is at most as long; a longer result would mean the
/// solver missed it).
#[test]
fn geodesic_routes_are_shorter_than_the_seven_step_routes() -> TestResult {
    let mut rng = StdRng::seed_from_u64(606);
    let torus = Torus::new(5.0, 2.0)?;
    let hyperboloid = Hyperboloid::unit();
    let options = PlanOptions::default();
    let general = GeneralOptions::default();
    let t = Timing::StepDuration(1.0);
    for _ in 0..20 {
        for kind in [
            AnySurface::Torus(torus.clone()),
            AnySurface::Hyperboloid(hyperboloid.clone()),
        ] {
            let (a, b) = match &kind {
                AnySurface::Torus(_) => (
                    torus_point(
                        5.0,
                        2.0,
                        rng.random_range(-PI..PI),
                        rng.random_range(-PI..PI),
                    ),
                    torus_point(
                        5.0,
                        2.0,
                        rng.random_range(-PI..PI),
                        rng.random_range(-PI..PI),
                    ),
                ),
                _ => (
                    sample_hyperboloid_point(&hyperboloid, 2.0, &mut rng)?,
                    sample_hyperboloid_point(&hyperboloid, 2.0, &mut rng)?,
                ),
            };
            let (s, g, route) = match &kind {
                AnySurface::Torus(m) => {
                    let s = KnifeEdgeState {
                        x: a,
                        heading: sample_unit_tangent(m, &a, &mut rng)?,
                    };
                    let g = KnifeEdgeState {
                        x: b,
                        heading: sample_unit_tangent(m, &b, &mut rng)?,
                    };
                    let route = knife_edge(m, &s, &g, &t, &options, &general)?;
                    (s, g, route)
                }
                AnySurface::Hyperboloid(m) => {
                    let s = KnifeEdgeState {
                        x: a,
                        heading: sample_unit_tangent(m, &a, &mut rng)?,
                    };
                    let g = KnifeEdgeState {
                        x: b,
                        heading: sample_unit_tangent(m, &b, &mut rng)?,
                    };
                    let route = knife_edge(m, &s, &g, &t, &options, &general)?;
                    (s, g, route)
                }
                _ => continue,
            };
            let seven = plan_knife_edge(&kind, &s, &g, &t, &options)?;
            let e7 = seven
                .verification
                .as_ref()
                .ok_or("no verification")?
                .error
                .max();
            let e3 = route
                .plan
                .verification
                .as_ref()
                .ok_or("no verification")?
                .error
                .max();
            assert!(e7 < GOAL_TOL && e3 < GOAL_TOL);
            // 1e-9: the lengths are integrals of the same geodesics to ~1e-11.
            assert!(path_length(&route.plan) <= path_length(&seven) + 1e-9);
        }
    }
    Ok(())
}

#[test]
fn general_ball_on_a_plane_needs_no_iteration() -> TestResult {
    // On a plane the first guess (straight roll + 5.3.1) is exact: zero iterations.
    let plane = Plane::horizontal();
    let mut rng = StdRng::seed_from_u64(607);
    let s =
        RollingSphereState::with_default_frame(&plane, Vector3::zeros(), sample_rotation(&mut rng));
    let g = RollingSphereState::with_default_frame(
        &plane,
        Vector3::new(2.0, -1.0, 0.0),
        sample_rotation(&mut rng),
    );
    let p = rolling_sphere(
        &plane,
        0.5,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
        &GeneralOptions::default(),
    )?;
    let solve = p.solve.ok_or("no solve")?;
    assert_eq!((solve.guess, solve.iterations), ("roll first", 0));
    assert!(p.plan.verification.ok_or("no verification")?.error.max() < GOAL_TOL);
    Ok(())
}

#[test]
fn planner_errors_are_typed() -> TestResult {
    let e = ellipsoid()?;
    let options = PlanOptions::default();
    let general = GeneralOptions::default();
    let t = Timing::StepDuration(1.0);
    let on = KnifeEdgeState {
        x: Vector3::new(2.0, 0.0, 0.0),
        heading: Vector3::z(),
    };
    let off = KnifeEdgeState {
        x: Vector3::new(2.1, 0.0, 0.0),
        heading: Vector3::z(),
    };
    assert!(matches!(
        knife_edge(&e, &off, &on, &t, &options, &general),
        Err(PlanError::OffManifold { which: "start", .. })
    ));
    assert!(matches!(
        knife_edge(
            &e,
            &on,
            &on,
            &Timing::SwitchTimes(vec![1.0]),
            &options,
            &general
        ),
        Err(PlanError::WrongStepCount {
            expected: 3,
            got: 1,
            ..
        })
    ));
    let moving = RollingDiskState {
        x: on.x,
        heading: on.heading,
        roll_rate: 1.0,
        steer_rate: 0.0,
    };
    assert!(matches!(
        rolling_disk(&e, 0.2, &moving, &moving, &t, &options, &general),
        Err(PlanError::NotAtRest { which: "start", .. })
    ));
    // One iteration cannot close a curved-surface ball plan: the best residual is
    // reported.
    let mut rng = StdRng::seed_from_u64(608);
    let s = RollingSphereState::with_default_frame(&e, on.x, sample_rotation(&mut rng));
    let g = RollingSphereState::with_default_frame(
        &e,
        Vector3::new(0.0, 0.0, 1.0),
        sample_rotation(&mut rng),
    );
    let tight = GeneralOptions::default().with_ball_max_iterations(1);
    match rolling_sphere(&e, 0.3, &s, &g, &t, &options, &tight) {
        Err(PlanError::BallNotConverged {
            best_residual,
            guesses: 2,
            iterations: 2,
            ..
        }) => {
            assert!(best_residual.is_finite() && best_residual > tight.ball_tolerance)
        }
        other => return Err(format!("expected BallNotConverged, got {other:?}").into()),
    }
    Ok(())
}

#[test]
fn coincident_contact_points_turn_only() -> TestResult {
    let e = ellipsoid()?;
    let x = Vector3::new(0.0, 0.0, 1.0);
    let s = KnifeEdgeState {
        x,
        heading: Vector3::x(),
    };
    let g = KnifeEdgeState {
        x,
        heading: Vector3::y(),
    };
    let p = knife_edge(
        &e,
        &s,
        &g,
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
        &GeneralOptions::default(),
    )?;
    assert_eq!(p.plan.null_steps(), vec![1, 2]);
    assert!((p.plan.segments[2].controls.turn_rate - PI / 2.0).abs() < 1e-14);
    assert!(p.plan.verification.ok_or("no verification")?.error.max() < GOAL_TOL);
    Ok(())
}
