//! Planning through [`chaplygin_planners::any`]: each plan's segments, fed to the
//! integrator as `chaplygin simulate` would, end where the plan's verification says.
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

use chaplygin_geometry::{AnySurface, Sphere, Torus};
use chaplygin_integrator::{Segment, simulate};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::{PlanError, PlanOptions, RulingFamily, Timing, default_integrator};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::{Rotation3, Vector2, Vector3};

/// Integration tolerance of DOP853 at 1e-13 over the plans below: < 1e-10.
const TOL: f64 = 1e-9;

#[test]
fn knife_edge_torus_plan_feeds_simulate() {
    let surface = Torus::new(4.0, 1.5).unwrap();
    let start = KnifeEdgeState {
        x: Vector3::new(5.5, 0.0, 0.0),
        heading: Vector3::y(),
    };
    let endpoints = Endpoints::KnifeEdge {
        start,
        goal: KnifeEdgeState {
            x: Vector3::new(0.0, -4.0, 1.5),
            heading: Vector3::x(),
        },
    };
    let timing = Timing::StepDuration(1.0);
    let surface_any = AnySurface::Torus(surface.clone());
    let AnyPlan::KnifeEdge(p) =
        any::plan(&surface_any, &endpoints, &timing, &PlanOptions::default()).unwrap()
    else {
        panic!("not a knife-edge plan")
    };
    let verified = p.verification.as_ref().unwrap();
    assert!(verified.error.max() < TOL);
    let segs: Vec<Segment<2>> = p
        .segments
        .iter()
        .map(|s| Segment {
            duration: s.duration,
            controls: s.controls.to_vector(),
        })
        .collect();
    let system = KnifeEdge::new(surface);
    let end = simulate(
        &system,
        &start.to_vector(),
        &segs,
        &default_integrator(),
        None,
    )
    .unwrap();
    assert!((end.final_state.fixed_rows::<3>(0) - verified.final_state.x).norm() < TOL);
}

#[test]
fn disk_plan_feeds_simulate() {
    let surface = Sphere::centered(3.0).unwrap();
    let rest = |x: Vector3<f64>, heading: Vector3<f64>| RollingDiskState {
        x,
        heading,
        roll_rate: 0.0,
        steer_rate: 0.0,
    };
    let start = rest(Vector3::new(0.0, 0.0, 3.0), Vector3::x());
    let endpoints = Endpoints::RollingDisk {
        disk_radius: 0.4,
        start,
        goal: rest(Vector3::new(3.0, 0.0, 0.0), Vector3::y()),
    };
    let timing = Timing::SwitchTimes(vec![1.0, 3.0, 4.0]);
    let surface_any = AnySurface::Sphere(surface.clone());
    let plan = any::plan(&surface_any, &endpoints, &timing, &PlanOptions::default()).unwrap();
    let AnyPlan::RollingDisk(p) = &plan else {
        panic!("not a disk plan")
    };
    let segs: Vec<Segment<2>> = p
        .segments
        .iter()
        .map(|s| Segment {
            duration: s.duration,
            controls: s.controls.to_vector(),
        })
        .collect();
    let system = RollingDisk::new(surface, 0.4).unwrap();
    let end = simulate(
        &system,
        &start.to_vector(),
        &segs,
        &default_integrator(),
        None,
    )
    .unwrap();
    let x = end.final_state.fixed_rows::<3>(0).into_owned();
    assert!((x - p.verification.as_ref().unwrap().final_state.x).norm() < TOL);
    assert!((x - Vector3::new(3.0, 0.0, 0.0)).norm() < TOL);
    // The contact point's path is r times the roll angle (the roll rate linear in each
    // segment): here a quarter of a great circle of the sphere of radius 3 (the turns do
    // not move the contact point).
    let length = plan.path_length(&endpoints);
    assert!(
        (length - 1.5 * std::f64::consts::PI).abs() < TOL,
        "{length}"
    );
}

#[test]
fn ball_plan_axis_rate_feeds_simulate() {
    let surface = Sphere::centered(8.0).unwrap();
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner();
    let system = RollingSphere::new(surface.clone(), 1.0).unwrap();
    let start = RollingSphereState::with_default_frame(
        system.surface(),
        Vector3::new(0.0, 0.0, 8.0),
        rz(0.0),
    );
    let goal = RollingSphereState::with_default_frame(
        system.surface(),
        Vector3::new(0.0, 8.0, 0.0),
        rz(1.0),
    );
    let endpoints = Endpoints::RollingSphere {
        ball_radius: 1.0,
        start,
        goal,
    };
    let timing = Timing::StepDuration(1.0);
    let surface_any = AnySurface::Sphere(surface);
    let AnyPlan::RollingSphere(p) =
        any::plan(&surface_any, &endpoints, &timing, &PlanOptions::default()).unwrap()
    else {
        panic!("not a ball plan")
    };
    assert!(p.verification.as_ref().unwrap().error.max() < TOL);
    assert!(p.info.slip_turns.is_some() && p.info.twist_angle.is_some());
    // As `chaplygin simulate` would: each segment {axis, rate} becomes
    // (omega1, omega2) = rate (axis . gamma, axis . sigma) in the frame at its start.
    let mut q = start.to_vector();
    for seg in &p.segments {
        let st = RollingSphereState::from_vector(&q);
        let (axis, rate) = (seg.controls.axis, seg.controls.rate);
        let u = Vector2::new(axis.dot(&st.gamma), axis.dot(&st.sigma)) * rate;
        let seg = Segment {
            duration: seg.duration,
            controls: u,
        };
        q = simulate(&system, &q, &[seg], &default_integrator(), None)
            .unwrap()
            .final_state;
    }
    let end = RollingSphereState::from_vector(&q);
    assert!((end.x - p.verification.as_ref().unwrap().final_state.x).norm() < TOL);
    assert!((end.x - Vector3::new(0.0, 8.0, 0.0)).norm() < TOL);
}

#[test]
fn ruling_family_index() {
    assert_eq!(RulingFamily::from_index(2).unwrap(), RulingFamily::Second);
    assert!(matches!(
        RulingFamily::from_index(3),
        Err(PlanError::InvalidOption { .. })
    ));
}
