//! The request/response mirror of `chaplygin plan`: a response's segments, fed to the
//! integrator as `chaplygin simulate` would (by control name), end where `final` says.
#![allow(clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

use chaplygin_geometry::{AnySurface, Plane, Sphere, Torus};
use chaplygin_integrator::{Segment, simulate};
use chaplygin_planners::request::{
    PlanRequest, PlanResponse, SegmentControls, StateSpec, SystemSpec, plan,
};
use chaplygin_planners::{PlanError, PlanOptions, RulingFamily, Timing, default_integrator};
use chaplygin_systems::{KnifeEdge, RollingDisk, RollingSphere, RollingSphereState};
use nalgebra::{SVector, Vector2, Vector3};

/// Integration tolerance of DOP853 at 1e-13 over the plans below: < 1e-10.
const TOL: f64 = 1e-9;

/// The two scalar controls of a knife-edge or disk segment, in the order of `simulate`.
fn pair(controls: &SegmentControls) -> Vector2<f64> {
    match *controls {
        SegmentControls::KnifeEdge { speed, turn_rate } => Vector2::new(speed, turn_rate),
        SegmentControls::RollingDisk {
            roll_accel,
            steer_accel,
        } => Vector2::new(roll_accel, steer_accel),
        SegmentControls::RollingSphere { .. } => panic!("a ball segment"),
    }
}

fn final_x(r: &PlanResponse) -> [f64; 3] {
    match r.final_state.unwrap() {
        StateSpec::KnifeEdge { x, .. }
        | StateSpec::RollingDisk { x, .. }
        | StateSpec::RollingSphere { x, .. } => x,
    }
}

#[test]
fn knife_edge_torus_response_feeds_simulate() {
    let surface = Torus::new(4.0, 1.5).unwrap();
    let request = PlanRequest {
        system: SystemSpec::KnifeEdge,
        surface: AnySurface::Torus(surface.clone()),
        start: StateSpec::KnifeEdge {
            x: [5.5, 0.0, 0.0],
            heading: [0.0, 1.0, 0.0],
        },
        goal: StateSpec::KnifeEdge {
            x: [0.0, -4.0, 1.5],
            heading: [1.0, 0.0, 0.0],
        },
        timing: Timing::StepDuration(1.0),
        options: PlanOptions::default(),
    };
    let r = plan(&request).unwrap();
    assert!(r.error.unwrap().max() < TOL);
    let segs: Vec<Segment<2>> = r
        .segments
        .iter()
        .map(|s| Segment {
            duration: s.duration,
            controls: pair(&s.controls),
        })
        .collect();
    let q0 = SVector::<f64, 6>::from([5.5, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let end = simulate(
        &KnifeEdge::new(surface),
        &q0,
        &segs,
        &default_integrator(),
        None,
    )
    .unwrap();
    let fx = Vector3::from(final_x(&r));
    assert!((end.final_state.fixed_rows::<3>(0) - fx).norm() < TOL);
}

#[test]
fn disk_response_feeds_simulate() {
    let surface = Sphere::centered(3.0).unwrap();
    let request = PlanRequest {
        system: SystemSpec::RollingDisk { disk_radius: 0.4 },
        surface: AnySurface::Sphere(surface.clone()),
        start: StateSpec::RollingDisk {
            x: [0.0, 0.0, 3.0],
            heading: [1.0, 0.0, 0.0],
            roll_rate: 0.0,
            steer_rate: 0.0,
        },
        goal: StateSpec::RollingDisk {
            x: [3.0, 0.0, 0.0],
            heading: [0.0, 1.0, 0.0],
            roll_rate: 0.0,
            steer_rate: 0.0,
        },
        timing: Timing::SwitchTimes(vec![1.0, 3.0, 4.0]),
        options: PlanOptions::default(),
    };
    let r = plan(&request).unwrap();
    let segs: Vec<Segment<2>> = r
        .segments
        .iter()
        .map(|s| Segment {
            duration: s.duration,
            controls: pair(&s.controls),
        })
        .collect();
    let q0 = SVector::<f64, 8>::from([0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    let system = RollingDisk::new(surface, 0.4).unwrap();
    let end = simulate(&system, &q0, &segs, &default_integrator(), None).unwrap();
    assert!((end.final_state.fixed_rows::<3>(0) - Vector3::from(final_x(&r))).norm() < TOL);
    assert!((end.final_state.fixed_rows::<3>(0) - Vector3::new(3.0, 0.0, 0.0)).norm() < TOL);
}

#[test]
fn ball_response_axis_rate_feeds_simulate() {
    let surface = Sphere::centered(8.0).unwrap();
    let rz = |a: f64| {
        [
            [a.cos(), -a.sin(), 0.0],
            [a.sin(), a.cos(), 0.0],
            [0.0, 0.0, 1.0],
        ]
    };
    let request = PlanRequest {
        system: SystemSpec::RollingSphere { ball_radius: 1.0 },
        surface: AnySurface::Sphere(surface.clone()),
        start: StateSpec::RollingSphere {
            x: [0.0, 0.0, 8.0],
            attitude: rz(0.0),
            frame: None,
        },
        goal: StateSpec::RollingSphere {
            x: [0.0, 8.0, 0.0],
            attitude: rz(1.0),
            frame: None,
        },
        timing: Timing::StepDuration(1.0),
        options: PlanOptions::default(),
    };
    let r = plan(&request).unwrap();
    assert!(r.error.unwrap().max() < TOL);
    assert!(r.info.slip_turns.is_some() && r.info.twist_angle.is_some());
    // As `chaplygin simulate` would: each segment {axis, rate} becomes
    // (omega1, omega2) = rate (axis . gamma, axis . sigma) in the frame at its start.
    let system = RollingSphere::new(surface, 1.0).unwrap();
    let StateSpec::RollingSphere {
        frame: Some((g, s)),
        ..
    } = r.waypoints[0]
    else {
        panic!()
    };
    let _ = (g, s);
    let mut q = RollingSphereState::with_default_frame(
        system.surface(),
        Vector3::new(0.0, 0.0, 8.0),
        nalgebra::Matrix3::identity(),
    )
    .to_vector();
    for seg in &r.segments {
        let SegmentControls::RollingSphere { axis, rate } = seg.controls else {
            panic!("not a ball segment")
        };
        let st = RollingSphereState::from_vector(&q);
        let axis = Vector3::from(axis);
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
    assert!((end.x - Vector3::from(final_x(&r))).norm() < TOL);
    assert!((end.x - Vector3::new(0.0, 8.0, 0.0)).norm() < TOL);
}

#[test]
fn request_errors() {
    assert_eq!(RulingFamily::from_index(2).unwrap(), RulingFamily::Second);
    assert!(matches!(
        RulingFamily::from_index(3),
        Err(PlanError::InvalidOption { .. })
    ));
    let bad = PlanRequest {
        system: SystemSpec::RollingDisk { disk_radius: 1.0 },
        surface: AnySurface::Plane(Plane::horizontal()),
        start: StateSpec::KnifeEdge {
            x: [0.0; 3],
            heading: [1.0, 0.0, 0.0],
        },
        goal: StateSpec::KnifeEdge {
            x: [0.0; 3],
            heading: [1.0, 0.0, 0.0],
        },
        timing: Timing::StepDuration(1.0),
        options: PlanOptions::default(),
    };
    // Knife-edge states (dimension 6) for the rolling disk (8).
    assert!(matches!(
        plan(&bad),
        Err(PlanError::WrongSystemState {
            expected: 8,
            given: 6
        })
    ));
}
