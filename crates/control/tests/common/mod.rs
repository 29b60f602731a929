//! Shared parts of the control tests: the surfaces and a start on each, the initial
//! errors, constant-control references, the closed loop with period 0.01 and the check
//! that the applied controls replay to the reported states.
#![allow(dead_code, clippy::unwrap_used, clippy::panic)] // each test file uses a part; unwrap and panic fail the test

use chaplygin_control::chart::retract;
use chaplygin_control::{
    ClosedLoopOptions, ClosedLoopRun, Controller, Disturbance, Reference, Slip, TrackedSystem,
    simulate_closed_loop,
};
use chaplygin_geometry::{
    AnySurface, Ellipsoid, FormulaSurface, Plane, Sphere, Surface, Torus, so3,
};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::{GeneralOptions, PlanOptions, Timing};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, RollingDisk, RollingDiskState, RollingSphere,
    RollingSphereState,
};
use nalgebra::{SVector, Vector2, Vector3};

/// Plane, unit sphere, torus (2, 0.7) and an implicit quartic surface.
pub(crate) fn surfaces() -> Vec<(&'static str, AnySurface)> {
    vec![
        ("plane", Plane::horizontal().into()),
        ("sphere", Sphere::centered(1.0).unwrap().into()),
        ("torus", Torus::new(2.0, 0.7).unwrap().into()),
        (
            "formula",
            FormulaSurface::new("x1^2 + 2*x2^2 + x3^2 + 0.2*x1^2*x3^2 - 1")
                .unwrap()
                .into(),
        ),
    ]
}

/// The four surfaces of [`surfaces`] and the ellipsoid (2, 1.5, 1): the ball's set.
pub(crate) fn ball_surfaces() -> Vec<(&'static str, AnySurface)> {
    let mut all = surfaces();
    all.insert(
        3,
        ("ellipsoid", Ellipsoid::new([2.0, 1.5, 1.0]).unwrap().into()),
    );
    all
}

/// The ball's radius in the tests: below every radius of curvature of the test surfaces
/// (torus tube 0.7, ellipsoid 0.5), so it touches at one point.
pub(crate) const BALL_RADIUS: f64 = 0.3;

/// A ball state on each surface: the knife edge's start point, a tilted attitude and the
/// frame with `gamma` along the knife edge's heading.
pub(crate) fn ball_start(name: &str, surface: &AnySurface) -> SVector<f64, 18> {
    let q = knife_start(name, surface);
    let x = q.fixed_rows::<3>(0).into_owned();
    let gamma = q.fixed_rows::<3>(3).into_owned();
    let state = RollingSphereState {
        x,
        attitude: so3::exp(&Vector3::new(0.3, -0.2, 0.5)),
        gamma,
        sigma: surface.normal(&x).cross(&gamma),
    };
    let ball = RollingSphere::new(surface.clone(), BALL_RADIUS).unwrap();
    ball.project(&state.to_vector()).unwrap()
}

/// A point near each surface (projected by the systems) and a heading guess.
pub(crate) fn guess(name: &str) -> (Vector3<f64>, Vector3<f64>) {
    match name {
        "plane" => (Vector3::new(0.3, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.0)),
        "torus" => (Vector3::new(2.5, 0.3, 0.3), Vector3::new(0.2, 1.0, 0.1)),
        _ => (Vector3::new(0.6, 0.3, 0.6), Vector3::new(0.1, 1.0, -0.2)),
    }
}

pub(crate) fn knife_start(name: &str, surface: &AnySurface) -> SVector<f64, 6> {
    let knife = KnifeEdge::new(surface.clone());
    let (x, h) = guess(name);
    let mut q = SVector::<f64, 6>::zeros();
    q.fixed_rows_mut::<3>(0).copy_from(&x);
    q.fixed_rows_mut::<3>(3).copy_from(&h);
    knife.project(&q).unwrap()
}

pub(crate) fn disk_start(
    name: &str,
    surface: &AnySurface,
    roll: f64,
    steer: f64,
) -> SVector<f64, 8> {
    let disk = RollingDisk::new(surface.clone(), 0.3).unwrap();
    let q = knife_start(name, surface);
    let state = RollingDiskState {
        x: q.fixed_rows::<3>(0).into_owned(),
        heading: q.fixed_rows::<3>(3).into_owned(),
        roll_rate: roll,
        steer_rate: steer,
    };
    disk.project(&state.to_vector()).unwrap()
}

/// The knife edge's initial error of the tracking tests: `|e0| = 1e-2`, every component
/// non-zero.
pub(crate) fn knife_e0() -> Vector3<f64> {
    Vector3::new(0.6, -0.5, 0.62).normalize() * 1e-2
}

/// The disk's initial error of the tracking tests: `|e0| = 1e-2`, every component
/// non-zero.
pub(crate) fn disk_e0() -> SVector<f64, 5> {
    SVector::<f64, 5>::from([0.5, -0.4, 0.5, 0.3, -0.3]).normalize() * 1e-2
}

/// The reference of `system` from `q0` under the constant controls `u` for `horizon`,
/// integrated with the default configuration and sampled every `dt`.
pub(crate) fn constant_reference<Sys, const N: usize, const D: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    horizon: f64,
    u: Vector2<f64>,
    dt: f64,
) -> Reference<Sys, N, 2>
where
    Sys: TrackedSystem<N, 2, D>,
{
    Reference::from_segments(
        system,
        q0,
        &[Segment::new(horizon, u)],
        &IntegratorConfig::default(),
        dt,
    )
    .unwrap()
}

/// `controller` in closed loop on `plant` over the whole reference, period 0.01.
pub(crate) fn closed_loop<P, Sys, C, const N: usize, const M: usize, const D: usize>(
    plant: &P,
    controller: &mut C,
    reference: &Reference<Sys, N, M>,
    start: &SVector<f64, N>,
    disturbance: Disturbance<M>,
) -> ClosedLoopRun<N, M, D>
where
    P: ControlAffine<N, M> + ConfigurationManifold<N> + Slip<N>,
    Sys: TrackedSystem<N, M, D>,
    C: Controller<N, M>,
{
    let options = ClosedLoopOptions::new(0.01, reference.duration()).with_disturbance(disturbance);
    simulate_closed_loop(plant, controller, reference, start, &options).unwrap()
}

/// The applied controls, integrated from the same start in one `simulate` call, give the
/// reported states (the same integrator: equal to its tolerance, 1e-12).
pub(crate) fn assert_replays<P, const N: usize, const M: usize, const D: usize>(
    plant: &P,
    start: &SVector<f64, N>,
    run: &ClosedLoopRun<N, M, D>,
) where
    P: ControlAffine<N, M> + ConfigurationManifold<N>,
{
    let replay = simulate(
        plant,
        start,
        &run.segments,
        &IntegratorConfig::default(),
        None,
    )
    .unwrap();
    assert_eq!(replay.segment_ends.len() + 1, run.states.len());
    for (end, state) in replay.segment_ends.iter().zip(run.states.iter().skip(1)) {
        let gap = (end - state).amax();
        assert!(gap <= 1e-12, "replay differs by {gap:e}");
    }
}

/// The median of a non-empty list.
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap()
}

/// The rest-to-rest plan of the benchmark: from the start to `retract(q0, (0.3, 0.2,
/// 0.3, -0.2, 0.4, 0))`, steps of 0.2 s (the dissertation's where it has one).
pub(crate) fn ball_plan_reference(
    name: &str,
    surface: &AnySurface,
) -> (
    Reference<RollingSphere<AnySurface>, 18, 2>,
    SVector<f64, 18>,
) {
    let ball = RollingSphere::new(surface.clone(), BALL_RADIUS).unwrap();
    let q0 = ball_start(name, surface);
    let goal = retract(
        &ball,
        &q0,
        &SVector::<f64, 6>::from([0.3, 0.2, 0.3, -0.2, 0.4, 0.0]),
    )
    .unwrap();
    let endpoints = Endpoints::RollingSphere {
        ball_radius: BALL_RADIUS,
        start: RollingSphereState::from_vector(&q0),
        goal: RollingSphereState::from_vector(&goal),
    };
    let timing = Timing::StepDuration(0.2);
    let plan = any::plan(surface, &endpoints, &timing, &PlanOptions::default())
        .or_else(|_| {
            any::plan_on_surface(
                surface,
                &endpoints,
                &timing,
                &PlanOptions::default(),
                &GeneralOptions::default(),
            )
        })
        .unwrap();
    let AnyPlan::RollingSphere(plan) = plan else {
        panic!("{name}: not a ball plan");
    };
    let segments: Vec<_> = plan
        .segments
        .iter()
        .map(|s| Segment::new(s.duration, s.controls.to_vector()))
        .collect();
    let reference =
        Reference::from_segments(&ball, &q0, &segments, &IntegratorConfig::default(), 5e-3)
            .unwrap();
    (reference, goal)
}
