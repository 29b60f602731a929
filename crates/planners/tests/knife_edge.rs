//! Knife-edge planners: the thesis's examples reproduced, degenerate inputs, and the
//! plans integrated.
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod support;

use approx::assert_relative_eq;
use chaplygin_geometry::{
    AnySurface, Ellipsoid, FormulaSurface, Hyperboloid, Plane, Sphere, Torus,
};
use chaplygin_planners::{
    FlagKind, KnifeEdgeControls, PlanError, PlanOptions, RulingFamily, Timing, VerifyMode,
    default_integrator, knife_edge, plan_knife_edge, verify_knife_edge,
};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
use nalgebra::Vector3;
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};
use support::{GOAL_TOL, rk4};

fn ke(x: [f64; 3], h: [f64; 3]) -> KnifeEdgeState {
    KnifeEdgeState {
        x: Vector3::from(x),
        heading: Vector3::from(h),
    }
}

fn controls(plan: &chaplygin_planners::KnifeEdgePlan) -> Vec<KnifeEdgeControls> {
    plan.segments.iter().map(|s| s.controls).collect()
}

#[test]
fn example_3_4_2_plane_controls_as_printed() {
    let plan = knife_edge::plane(
        &Plane::horizontal(),
        &ke([2.0, 2.0, 0.0], [0.0, 1.0, 0.0]),
        &ke([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::SwitchTimes(vec![2.0, 4.0, 6.0]),
        &PlanOptions::default(),
    )
    .unwrap();
    let c = controls(&plan);
    // Printed to 3 digits: 1.178, 1.414, 1.178; exactly 3 pi/8, sqrt 2, 3 pi/8. The
    // 1e-15 tolerance is a few ulps of the atan2 and norm evaluations.
    assert_relative_eq!(c[0].turn_rate, 3.0 * PI / 8.0, epsilon = 1e-15);
    assert_relative_eq!(c[0].speed, 0.0);
    assert_relative_eq!(c[1].speed, SQRT_2, epsilon = 1e-15);
    assert_relative_eq!(c[1].turn_rate, 0.0);
    assert_relative_eq!(c[2].turn_rate, 3.0 * PI / 8.0, epsilon = 1e-15);
    assert!((c[0].turn_rate - 1.178).abs() < 5e-4);
    assert!((c[1].speed - 1.414).abs() < 5e-4);
    let v = plan.verification.unwrap();
    assert!(v.error.max() < GOAL_TOL, "{:?}", v.error);
    assert!(plan.flags.is_empty());
}

#[test]
fn example_3_5_3_sphere_controls_as_printed() {
    let s2 = SQRT_2;
    let plan = knife_edge::sphere(
        &Sphere::centered(2.0).unwrap(),
        &ke([0.0, 0.0, 2.0], [0.0, 1.0, 0.0]),
        &ke([-s2, s2, 0.0], [-FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0]),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    let c = controls(&plan);
    // pi/8, pi/2 (V: arc R pi/2 = pi over 2 s), pi/4 as printed; ulp-level tolerance.
    assert_relative_eq!(c[0].turn_rate, PI / 8.0, epsilon = 1e-15);
    assert_relative_eq!(c[1].speed, PI / 2.0, epsilon = 1e-14);
    assert_relative_eq!(c[2].turn_rate, PI / 4.0, epsilon = 1e-15);
    let v = plan.verification.unwrap();
    assert!(v.error.max() < GOAL_TOL, "{:?}", v.error);
}

#[test]
fn plane_same_point_gives_null_steps_1_and_2() {
    let plan = knife_edge::plane(
        &Plane::horizontal(),
        &ke([1.0, 2.0, 0.0], [0.0, 1.0, 0.0]),
        &ke([1.0, 2.0, 0.0], [-1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 2]);
    assert_eq!(plan.segments.len(), 3);
    assert_eq!(plan.segments[0].controls, KnifeEdgeControls::default());
    assert_eq!(plan.segments[0].duration, 1.0);
    assert_relative_eq!(
        plan.segments[2].controls.turn_rate,
        PI / 2.0,
        epsilon = 1e-15
    );
    assert!(plan.verification.unwrap().error.max() < GOAL_TOL);
}

#[test]
fn plane_heading_aligned_gives_null_turns() {
    let plan = knife_edge::plane(
        &Plane::horizontal(),
        &ke([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &ke([3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 3]);
    assert!(plan.verification.unwrap().error.max() < GOAL_TOL);
}

#[test]
fn plane_turn_of_pi_is_planned() {
    let plan = knife_edge::plane(
        &Plane::horizontal(),
        &ke([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        &ke([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_relative_eq!(
        plan.segments[0].controls.turn_rate.abs(),
        PI,
        epsilon = 1e-15
    );
    assert!(plan.verification.unwrap().error.max() < GOAL_TOL);
}

#[test]
fn sphere_same_point_and_antipodal() {
    let sphere = Sphere::centered(3.0).unwrap();
    let same = knife_edge::sphere(
        &sphere,
        &ke([0.0, 0.0, 3.0], [1.0, 0.0, 0.0]),
        &ke([0.0, 0.0, 3.0], [0.0, 1.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(same.null_steps(), vec![1, 2]);
    assert!(same.verification.unwrap().error.max() < GOAL_TOL);
    let antipodal = knife_edge::sphere(
        &sphere,
        &ke([0.0, 0.0, 3.0], [1.0, 0.0, 0.0]),
        &ke([0.0, 0.0, -3.0], [0.0, 1.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(antipodal.null_steps(), vec![1]);
    assert!(
        antipodal
            .flags
            .iter()
            .any(|f| matches!(f.kind, FlagKind::Choice { .. }))
    );
    // The whole half great circle, 3 pi, in one second.
    assert_relative_eq!(
        antipodal.segments[1].controls.speed,
        3.0 * PI,
        epsilon = 1e-14
    );
    assert!(antipodal.verification.unwrap().error.max() < GOAL_TOL);
}

#[test]
fn off_manifold_start_is_refused_with_its_residual() {
    let err = knife_edge::plane(
        &Plane::horizontal(),
        &ke([0.0, 0.0, 1e-6], [1.0, 0.0, 0.0]),
        &ke([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap_err();
    match err {
        PlanError::OffManifold { which, source } => {
            assert_eq!(which, "start");
            assert!(format!("{source}").contains("1e-6"), "{source}");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn zero_duration_slot_for_a_real_turn_is_a_typed_error() {
    let err = knife_edge::plane(
        &Plane::horizontal(),
        &ke([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &ke([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::SwitchTimes(vec![0.0, 1.0, 2.0]),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, PlanError::ZeroDurationStep { step: 1, .. }),
        "{err:?}"
    );
    // A null step may have zero duration.
    let ok = knife_edge::plane(
        &Plane::horizontal(),
        &ke([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &ke([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &Timing::SwitchTimes(vec![0.0, 1.0, 2.0]),
        &PlanOptions::default(),
    )
    .unwrap();
    assert!(ok.verification.unwrap().error.max() < GOAL_TOL);
}

#[test]
fn bad_timing_is_a_typed_error() {
    let args = (
        ke([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ke([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    );
    for timing in [
        Timing::StepDuration(0.0),
        Timing::StepDuration(f64::NAN),
        Timing::SwitchTimes(vec![1.0, 2.0]),
        Timing::SwitchTimes(vec![1.0, 0.5, 2.0]),
        Timing::SwitchTimes(vec![1.0, f64::INFINITY, 2.0]),
    ] {
        let err = knife_edge::plane(
            &Plane::horizontal(),
            &args.0,
            &args.1,
            &timing,
            &PlanOptions::default(),
        );
        assert!(
            matches!(
                err,
                Err(PlanError::InvalidTiming { .. } | PlanError::WrongStepCount { .. })
            ),
            "{timing:?}: {err:?}"
        );
    }
}

/// The plan integrated by the RK4 cross-check and, once it exists, by the project's
/// DOP853 at 1e-13.
fn check_numeric(surface: &AnySurface, plan: &chaplygin_planners::KnifeEdgePlan) {
    let segs: Vec<_> = plan
        .segments
        .iter()
        .map(|s| (s.duration, s.controls.to_vector()))
        .collect();
    let q0 = plan.start.to_vector();
    let end = match surface {
        AnySurface::Hyperboloid(m) => rk4(&KnifeEdge::new(m.clone()), &q0, &segs, 2e-3),
        AnySurface::Torus(m) => rk4(&KnifeEdge::new(m.clone()), &q0, &segs, 2e-3),
        AnySurface::Plane(m) => rk4(&KnifeEdge::new(m.clone()), &q0, &segs, 2e-3),
        AnySurface::Sphere(m) => rk4(&KnifeEdge::new(m.clone()), &q0, &segs, 2e-3),
        other => panic!("no knife-edge planner on {}", other.name()),
    };
    let end = KnifeEdgeState::from_vector(&end);
    let dx = (end.x - plan.goal.x).norm();
    let dh = (end.heading - plan.goal.heading).norm();
    assert!(
        dx < GOAL_TOL && dh < GOAL_TOL,
        "RK4: dx {dx:e}, dheading {dh:e}"
    );
    {
        let v = verify_knife_edge(surface, plan, VerifyMode::Integrate(default_integrator()))
            .unwrap()
            .unwrap();
        assert!(v.error.max() < GOAL_TOL, "DOP853: {:?}", v.error);
    }
}

fn no_verify() -> PlanOptions {
    PlanOptions::default().with_verify(VerifyMode::None)
}

#[test]
fn example_3_6_2_hyperboloid_with_projection() {
    let surface = AnySurface::Hyperboloid(Hyperboloid::unit());
    let start = ke([2.828, 3.0, 4.0], [0.0, 0.8, 0.6]);
    let goal = ke([2.828, -3.0, -4.0], [0.0, 0.8, 0.6]);
    let timing = Timing::SwitchTimes((1..=7).map(|i| 2.0 * i as f64).collect());
    // As printed, x0 is 2e-4 off the surface: refused...
    let err = plan_knife_edge(&surface, &start, &goal, &timing, &no_verify()).unwrap_err();
    assert!(
        matches!(err, PlanError::OffManifold { which: "start", .. }),
        "{err:?}"
    );
    // ...and planned once projected.
    let options = no_verify().with_project_onto_manifold(true);
    for family in [RulingFamily::First, RulingFamily::Second] {
        let options = options.with_ruling_family(family);
        let plan = plan_knife_edge(&surface, &start, &goal, &timing, &options).unwrap();
        let projected: Vec<_> = plan
            .flags
            .iter()
            .filter_map(|f| match f.kind {
                FlagKind::Projected { which, distance } => Some((which, distance)),
                _ => None,
            })
            .collect();
        assert_eq!(projected.len(), 2);
        // phi(x0) = -0.0024 and |grad phi| = 2 sqrt(1 + 2 x3^2) ~ 11.4: ~2e-4 away.
        assert!(
            projected[0].1 > 1e-4 && projected[0].1 < 3e-4,
            "{projected:?}"
        );
        check_numeric(&surface, &plan);
    }
    // With 2 sqrt 2 for 2.828 it is on the surface as it stands.
    let exact = ke([2.0 * SQRT_2, 3.0, 4.0], [0.0, 0.8, 0.6]);
    let exact_goal = ke([2.0 * SQRT_2, -3.0, -4.0], [0.0, 0.8, 0.6]);
    let plan = plan_knife_edge(&surface, &exact, &exact_goal, &timing, &no_verify()).unwrap();
    assert!(plan.flags.is_empty(), "{:?}", plan.flags);
    check_numeric(&surface, &plan);
}

#[test]
fn hyperboloid_start_and_goal_on_the_waist() {
    let surface = AnySurface::Hyperboloid(Hyperboloid::new(1.5).unwrap());
    let plan = plan_knife_edge(
        &surface,
        &ke([1.5, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &ke([0.0, -1.5, 0.0], [0.0, 0.0, 1.0]),
        &Timing::StepDuration(1.0),
        &no_verify(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 2, 3, 5, 6]);
    check_numeric(&surface, &plan);
    // Same waist point, off the waist: steps 3-4 null.
    let plan = plan_knife_edge(
        &surface,
        &ke([1.5, 1.5, 1.5], [-FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0]),
        &ke([1.5, -1.5, -1.5], [-FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0]),
        &Timing::StepDuration(1.0),
        &no_verify(),
    );
    let plan = plan.unwrap();
    check_numeric(&surface, &plan);
}

#[test]
fn example_3_7_2_torus() {
    let surface = AnySurface::Torus(Torus::new(5.0, 2.0).unwrap());
    let timing = Timing::SwitchTimes((1..=7).map(|i| 2.0 * i as f64).collect());
    let h = [FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0];
    let plan = plan_knife_edge(
        &surface,
        &ke([-3.0, 4.0, 2.0], h),
        &ke([5.0, 0.0, 2.0], h),
        &timing,
        &no_verify(),
    )
    .unwrap();
    assert!(plan.flags.is_empty(), "{:?}", plan.flags);
    // Meridian quarter circles r pi/2 = pi in 2 s; the equator arc from u0 = atan2(4, -3)
    // to 0, (R + r) u0 = 7 * 2.2143 in 2 s.
    assert_relative_eq!(plan.segments[1].controls.speed, PI / 2.0, epsilon = 1e-14);
    assert_relative_eq!(
        plan.segments[3].controls.speed,
        7.0 * 4f64.atan2(-3.0) / 2.0,
        epsilon = 1e-13
    );
    check_numeric(&surface, &plan);
    // As printed the heading (0.7071, -0.7071, 0) is unit only to 1e-5: needs projection.
    #[allow(clippy::approx_constant)] // the printed digits, on purpose
    let printed = [0.7071, -0.7071, 0.0];
    let err = plan_knife_edge(
        &surface,
        &ke([-3.0, 4.0, 2.0], printed),
        &ke([5.0, 0.0, 2.0], printed),
        &timing,
        &no_verify(),
    )
    .unwrap_err();
    assert!(matches!(err, PlanError::OffManifold { .. }));
}

#[test]
fn torus_on_the_equators_and_same_meridian() {
    let torus = Torus::new(3.0, 1.0).unwrap();
    let surface = AnySurface::Torus(torus);
    // Outer equator to outer equator.
    let plan = plan_knife_edge(
        &surface,
        &ke([4.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        &ke([0.0, 4.0, 0.0], [0.0, 0.0, -1.0]),
        &Timing::StepDuration(1.0),
        &no_verify(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![1, 2, 5, 6]);
    check_numeric(&surface, &plan);
    // Inner equator to inner equator on the same meridian (u0 = uf): the meridian is
    // travelled down and back up.
    let plan = plan_knife_edge(
        &surface,
        &ke([2.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &ke([2.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
        &Timing::StepDuration(1.0),
        &no_verify(),
    )
    .unwrap();
    assert_eq!(plan.null_steps(), vec![3, 4]);
    assert_eq!(
        plan.flags
            .iter()
            .filter(|f| matches!(f.kind, FlagKind::Choice { .. }))
            .count(),
        2
    );
    check_numeric(&surface, &plan);
    // Half way round the outer equator (u difference pi).
    let plan = plan_knife_edge(
        &surface,
        &ke([3.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        &ke([-3.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        &Timing::StepDuration(1.0),
        &no_verify(),
    )
    .unwrap();
    check_numeric(&surface, &plan);
}

/// ERRATA check: the printed `tan^-1(y/x)` (plain atan) in 3.4.1 gives omega1 = -pi/8
/// for Example 3.4.2 and, integrated, misses the goal by 4 sqrt 2 = 5.66.
#[test]
fn printed_plain_atan_misses_example_3_4_2() {
    use chaplygin_integrator::Segment;
    use chaplygin_systems::ExactFlow;
    let (g0, g1) = (Vector3::y(), Vector3::new(-1.0, -1.0, 0.0) / SQRT_2);
    let omega1 = (Vector3::z().dot(&g0.cross(&g1)) / g0.dot(&g1)).atan() / 2.0;
    assert!((omega1 + PI / 8.0).abs() < 1e-15);
    let system = KnifeEdge::new(Plane::horizontal());
    let segs = [
        Segment {
            duration: 2.0,
            controls: nalgebra::Vector2::new(0.0, omega1),
        },
        Segment {
            duration: 2.0,
            controls: nalgebra::Vector2::new(SQRT_2, 0.0),
        },
    ];
    let q = segs
        .iter()
        .fold(ke([2.0, 2.0, 0.0], [0.0, 1.0, 0.0]).to_vector(), |q, s| {
            system.exact_flow(&q, &s.controls, s.duration).unwrap()
        });
    let miss = KnifeEdgeState::from_vector(&q).x.norm();
    assert!((miss - 4.0 * SQRT_2).abs() < 1e-12, "{miss}");
}

/// Where the dissertation has no knife-edge planner, the error says so, with the article
/// the surface's name takes.
#[test]
fn no_planner_on_the_ellipsoid_or_an_implicit_surface() {
    let start = ke([2.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let goal = ke([-2.0, 0.0, 0.0], [0.0, -1.0, 0.0]);
    let timing = Timing::StepDuration(1.0);
    let ellipsoid = AnySurface::Ellipsoid(Ellipsoid::new([2.0, 1.0, 1.0]).unwrap());
    let implicit = AnySurface::Formula(FormulaSurface::new("x1^2/4 + x2^2 + x3^2 - 1").unwrap());
    for (surface, message) in [
        (
            &ellipsoid,
            "the knife edge planner is not available on an ellipsoid",
        ),
        (
            &implicit,
            "the knife edge planner is not available on an implicit surface",
        ),
    ] {
        let err = plan_knife_edge(surface, &start, &goal, &timing, &no_verify()).unwrap_err();
        assert!(
            matches!(err, PlanError::UnsupportedSurface { .. }),
            "{err:?}"
        );
        assert_eq!(err.to_string(), message);
    }
}
