//! Rolling-disk planners: Examples 4.4.3 and 4.5.3, degenerate inputs, rest to rest.
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod support;

use approx::assert_relative_eq;
use chaplygin_geometry::{AnySurface, Plane, Sphere, Torus};
use chaplygin_planners::{
    DiskPlan, PlanError, PlanOptions, Timing, VerifyMode, default_integrator, plan_rolling_disk,
    verify_rolling_disk,
};
use chaplygin_systems::{RollingDisk, RollingDiskState};
use nalgebra::Vector3;
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};
use support::{GOAL_TOL, rk4};

fn at(x: [f64; 3], h: [f64; 3]) -> RollingDiskState {
    RollingDiskState {
        x: Vector3::from(x),
        heading: Vector3::from(h),
        roll_rate: 0.0,
        steer_rate: 0.0,
    }
}

/// Exact-flow verification (the default) plus the RK4 cross-check and, once available,
/// the project's DOP853.
fn check(surface: &AnySurface, r: f64, plan: &DiskPlan) {
    let v = plan.verification.as_ref().unwrap();
    assert!(v.error.max() < GOAL_TOL, "exact: {:?}", v.error);
    let segs: Vec<_> = plan
        .segments
        .iter()
        .map(|s| (s.duration, s.controls.to_vector()))
        .collect();
    let q0 = plan.start.to_vector();
    let end = match surface {
        AnySurface::Plane(m) => rk4(&RollingDisk::new(m.clone(), r).unwrap(), &q0, &segs, 1e-3),
        AnySurface::Sphere(m) => rk4(&RollingDisk::new(m.clone(), r).unwrap(), &q0, &segs, 1e-3),
        _ => unreachable!(),
    };
    let end = RollingDiskState::from_vector(&end);
    // RK4 at h = 1e-3 on rates up to ~60 rad/s: ~1e-10.
    assert!((end.x - plan.goal.x).norm() < GOAL_TOL, "{end:?}");
    assert!((end.heading - plan.goal.heading).norm() < GOAL_TOL);
    assert!(end.roll_rate.abs() < GOAL_TOL && end.steer_rate.abs() < GOAL_TOL);
    {
        let mode = VerifyMode::Integrate(default_integrator());
        let v = verify_rolling_disk(surface, r, plan, mode)
            .unwrap()
            .unwrap();
        assert!(v.error.max() < GOAL_TOL, "DOP853: {:?}", v.error);
    }
}

#[test]
fn example_4_4_3_plane() {
    let surface = AnySurface::Plane(Plane::horizontal());
    let plan = plan_rolling_disk(
        &surface,
        0.2,
        &at([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &at([5.0, 10.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(plan.segments.len(), 6);
    // omega_s1 = (2/T) atan2(-1, 2) = -0.4636, u2 = +-2 omega_s1 / T; omega_r2 =
    // 2 sqrt(125) / (T r) = 55.90; omega_s3 = (2/T) atan2(-2, 1) = -1.1071.
    let ws1 = (-1f64).atan2(2.0);
    let wr2 = 2.0 * 125f64.sqrt() / (2.0 * 0.2);
    let ws3 = (-2f64).atan2(1.0);
    let c: Vec<_> = plan.segments.iter().map(|s| s.controls).collect();
    // Ulp-level: each is one atan2 or sqrt and two products.
    assert_relative_eq!(c[0].steer_accel, ws1, epsilon = 1e-14);
    assert_relative_eq!(c[1].steer_accel, -ws1, epsilon = 1e-14);
    assert_relative_eq!(c[2].roll_accel, wr2, epsilon = 1e-12);
    assert_relative_eq!(c[3].roll_accel, -wr2, epsilon = 1e-12);
    assert_relative_eq!(c[4].steer_accel, ws3, epsilon = 1e-14);
    assert!(plan.segments.iter().all(|s| s.duration == 1.0));
    check(&surface, 0.2, &plan);
}

#[test]
fn example_4_5_3_sphere() {
    let surface = AnySurface::Sphere(Sphere::centered(2.0).unwrap());
    let plan = plan_rolling_disk(
        &surface,
        0.2,
        &at([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]),
        &at([SQRT_2, -SQRT_2, 0.0], [FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0]),
        &Timing::StepDuration(2.0),
        &PlanOptions::default(),
    )
    .unwrap();
    // Steer by -pi/4 (from e1 to (1, -1, 0)/sqrt 2), roll a quarter great circle
    // R pi/2 = pi (omega_r* = 2 pi / (T r) = 5 pi), steer by +pi/2 at xf.
    let c: Vec<_> = plan.segments.iter().map(|s| s.controls).collect();
    assert_relative_eq!(c[0].steer_accel, -PI / 4.0, epsilon = 1e-14);
    assert_relative_eq!(c[2].roll_accel, 5.0 * PI, epsilon = 1e-12);
    assert_relative_eq!(c[4].steer_accel.abs(), PI / 2.0, epsilon = 1e-14);
    check(&surface, 0.2, &plan);
}

#[test]
fn disk_same_point_antipodal_aligned() {
    let plane = AnySurface::Plane(Plane::horizontal());
    let same = plan_rolling_disk(
        &plane,
        0.5,
        &at([1.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        &at([1.0, 1.0, 0.0], [0.0, -1.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(same.null_steps(), vec![1, 2]);
    check(&plane, 0.5, &same);
    let aligned = plan_rolling_disk(
        &plane,
        0.5,
        &at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &at([2.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.0),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(aligned.null_steps(), vec![1, 3]);
    check(&plane, 0.5, &aligned);
    let sphere = AnySurface::Sphere(Sphere::centered(1.5).unwrap());
    let antipodal = plan_rolling_disk(
        &sphere,
        0.3,
        &at([0.0, 1.5, 0.0], [0.0, 0.0, 1.0]),
        &at([0.0, -1.5, 0.0], [1.0, 0.0, 0.0]),
        &Timing::StepDuration(1.5),
        &PlanOptions::default(),
    )
    .unwrap();
    assert_eq!(antipodal.null_steps(), vec![1]);
    check(&sphere, 0.3, &antipodal);
}

#[test]
fn disk_typed_errors() {
    let plane = AnySurface::Plane(Plane::horizontal());
    let moving = RollingDiskState {
        roll_rate: 1.0,
        ..at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    };
    let goal = at([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    let t = Timing::StepDuration(1.0);
    let o = PlanOptions::default();
    let err = plan_rolling_disk(&plane, 0.5, &moving, &goal, &t, &o).unwrap_err();
    assert!(
        matches!(err, PlanError::NotAtRest { which: "start", .. }),
        "{err:?}"
    );
    let start = at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    let err = plan_rolling_disk(&plane, -1.0, &start, &goal, &t, &o).unwrap_err();
    assert!(matches!(err, PlanError::System(_)), "{err:?}");
    let torus = AnySurface::Torus(Torus::new(3.0, 1.0).unwrap());
    let err = plan_rolling_disk(&torus, 0.5, &start, &goal, &t, &o).unwrap_err();
    assert!(
        matches!(err, PlanError::UnsupportedSurface { .. }),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "the rolling disk planner is not available on a torus"
    );
    let err = plan_rolling_disk(
        &plane,
        0.5,
        &start,
        &goal,
        &Timing::SwitchTimes(vec![1.0; 6]),
        &o,
    )
    .unwrap_err();
    assert!(matches!(
        err,
        PlanError::WrongStepCount {
            expected: 3,
            got: 6,
            ..
        }
    ));
}

#[test]
fn disk_explicit_switch_times() {
    let plane = AnySurface::Plane(Plane::horizontal());
    let plan = plan_rolling_disk(
        &plane,
        0.25,
        &at([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        &at([-3.0, 1.0, 0.0], [0.0, -1.0, 0.0]),
        &Timing::SwitchTimes(vec![0.5, 3.0, 3.7]),
        &PlanOptions::default(),
    )
    .unwrap();
    let d: Vec<_> = plan.segments.iter().map(|s| s.duration).collect();
    assert_relative_eq!(d[0], 0.25);
    assert_relative_eq!(d[2], 1.25);
    assert_relative_eq!(d[4], 0.35, epsilon = 1e-15);
    check(&plane, 0.25, &plan);
}
