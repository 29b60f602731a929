//! Point stabilisation by re-planning: the goal reached to 1e-9 within 10 periods
//! without disturbance (knife edge on the plane and the ellipsoid, disk on the plane),
//! the error bounded by the noise with it, and the typed errors. Every run integrates
//! the plant.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

mod common;

use chaplygin_control::{
    ClosedLoopOptions, ClosedLoopRun, ControlError, Disturbance, PointToPoint, Reference,
    Replanner, TrackedSystem, simulate_closed_loop,
};
use chaplygin_geometry::{AnySurface, Ellipsoid, Plane};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge, RollingDisk};
use nalgebra::{SVector, Vector2, Vector3};

const PERIOD: f64 = 0.1;

/// The closed loop of the re-planner over `plans` plans; errors are `local(goal, q)`
/// (the reference rests at the goal).
fn run<Sys, const N: usize, const D: usize>(
    model: &Sys,
    start: &SVector<f64, N>,
    goal: &SVector<f64, N>,
    periods_per_step: u32,
    horizon: f64,
    disturbance: Disturbance<2>,
) -> (ClosedLoopRun<N, 2, D>, Vec<f64>)
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + chaplygin_control::Slip<N>,
{
    let mut controller = Replanner::new(model.clone(), goal, PERIOD, periods_per_step).unwrap();
    let at_goal =
        common::constant_reference(model, controller.goal(), horizon, Vector2::zeros(), 1e-2);
    let options = ClosedLoopOptions::new(PERIOD, horizon).with_disturbance(disturbance);
    let r = simulate_closed_loop(model, &mut controller, &at_goal, start, &options).unwrap();
    (r, controller.replans().to_vec())
}

fn knife_state(knife: &KnifeEdge<AnySurface>, x: Vector3<f64>, h: Vector3<f64>) -> SVector<f64, 6> {
    let mut q = SVector::<f64, 6>::zeros();
    q.fixed_rows_mut::<3>(0).copy_from(&x);
    q.fixed_rows_mut::<3>(3).copy_from(&h);
    knife.project(&q).unwrap()
}

#[test]
fn knife_edge_reaches_the_goal_within_ten_periods() {
    let surfaces: Vec<(&str, AnySurface, [Vector3<f64>; 4])> = vec![
        (
            "plane",
            Plane::horizontal().into(),
            [
                Vector3::new(0.3, -0.2, 0.0),
                Vector3::new(1.0, 0.4, 0.0),
                Vector3::new(1.2, 0.7, 0.0),
                Vector3::new(0.0, 1.0, 0.0),
            ],
        ),
        (
            "ellipsoid",
            Ellipsoid::new([2.0, 1.5, 1.0]).unwrap().into(),
            [
                Vector3::new(1.2, 0.6, 0.6),
                Vector3::new(0.1, 1.0, -0.2),
                Vector3::new(0.8, 1.0, 0.5),
                Vector3::new(-1.0, 0.3, 0.2),
            ],
        ),
    ];
    for (name, surface, [x0, h0, x1, h1]) in surfaces {
        let knife = KnifeEdge::new(surface);
        let (start, goal) = (knife_state(&knife, x0, h0), knife_state(&knife, x1, h1));
        // Three steps of three periods: the plan ends after 9 periods.
        let (r, replans) = run::<_, 6, 3>(&knife, &start, &goal, 3, 2.0, Disturbance::default());
        let errors = r.error_norms();
        eprintln!(
            "knife {name}: |e| at periods 0, 9, 18, 20: {:e} {:e} {:e} {:e}; replans at {replans:?}",
            errors[0], errors[9], errors[18], errors[20]
        );
        // The planner verifies its plans to 1e-12; 1e-9 is the figure.
        assert!(errors[9] < 1e-9, "{name}: {:e} after 9 periods", errors[9]);
        assert!(errors[9..].iter().all(|&e| e < 1e-9), "{name}: {errors:?}");
        assert!(errors[0] > 0.5, "{name}: a real maneuver ({:e})", errors[0]);
        // One plan; at its end the state is at the goal to the planner's error, inside
        // the hold tolerance, and the controller holds.
        assert_eq!(replans.len(), 1, "{name}: {replans:?}");
    }
}

#[test]
fn disk_reaches_the_goal_within_ten_periods_and_noise_stays_bounded() {
    let disk = RollingDisk::new(AnySurface::from(Plane::horizontal()), 0.3).unwrap();
    let state = |x: Vector3<f64>, h: Vector3<f64>| {
        let mut q = SVector::<f64, 8>::zeros();
        q.fixed_rows_mut::<3>(0).copy_from(&x);
        q.fixed_rows_mut::<3>(3).copy_from(&h);
        disk.project(&q).unwrap()
    };
    let start = state(Vector3::new(0.3, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.0));
    let goal = state(Vector3::new(1.2, 0.7, 0.0), Vector3::new(0.0, 1.0, 0.0));
    // Steps of two periods (two phases of one period): the plan ends after 6 periods.
    let (r, _) = run::<_, 8, 5>(&disk, &start, &goal, 2, 1.8, Disturbance::default());
    let errors = r.error_norms();
    eprintln!(
        "disk: |e| at periods 0, 6, 12, 18: {:e} {:e} {:e} {:e}",
        errors[0], errors[6], errors[12], errors[18]
    );
    assert!(errors[6] < 1e-9, "{:e} after 6 periods", errors[6]);
    assert!(errors[6..].iter().all(|&e| e < 1e-9), "{errors:?}");
    // With 1 % relative control noise and 1e-3 additive, steps of 10 periods (1 s):
    // each plan starts from the measured state, so the error at a plan's end is what the
    // noise added during that plan, whatever the error before; it does not grow from
    // plan to plan.
    let mut noise = Disturbance::default();
    noise.seed = 3;
    noise.control_relative = 0.01;
    noise.control_additive = 1e-3;
    let (r, _) = run::<_, 8, 5>(&disk, &start, &goal, 10, 30.0, noise);
    let pose = |k: usize| r.errors[k].fixed_rows::<3>(0).norm();
    let ends: Vec<f64> = (1..=10).map(|k| pose(30 * k)).collect();
    let full: Vec<f64> = (1..=10).map(|k| r.errors[30 * k].norm()).collect();
    eprintln!("disk with noise: pose |e| at the plans' ends {ends:?}, full {full:?}");
    // Bounded, not shrinking to zero: near the goal turn-go-turn turns by up to pi and
    // back for any offset across the heading, and 1 % noise on 2 pi of turning is
    // 0.063 rad. Measured at most 0.075 over ten plans; 0.15 is twice that.
    let worst = ends.iter().copied().fold(0.0, f64::max);
    assert!(worst < 0.15, "{ends:?}");
    assert!(
        ends[0] < 1e-2,
        "the first plan ends at the noise's share of 1.05: {ends:?}"
    );
}

#[test]
fn bad_settings_are_typed_errors() {
    let disk = RollingDisk::new(AnySurface::from(Plane::horizontal()), 0.3).unwrap();
    let mut q = SVector::<f64, 8>::zeros();
    q[3] = 1.0;
    for (period, k, setting) in [
        (0.0, 2, "control_period"),
        (f64::NAN, 2, "control_period"),
        (0.1, 0, "periods_per_step"),
        (0.1, 3, "periods_per_step"),
    ] {
        match Replanner::new(disk.clone(), &q, period, k) {
            Err(ControlError::InvalidSetting { setting: s, .. }) => assert_eq!(s, setting),
            other => panic!("expected InvalidSetting for {setting}, got {other:?}"),
        }
    }
    let knife = KnifeEdge::new(AnySurface::from(Plane::horizontal()));
    match Replanner::new(
        knife.clone(),
        &SVector::<f64, 6>::from([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        0.1,
        1,
    )
    .unwrap()
    .with_hold_tolerance(-1.0)
    {
        Err(ControlError::InvalidSetting { setting, .. }) => assert_eq!(setting, "hold_tolerance"),
        other => panic!("expected InvalidSetting, got {other:?}"),
    }
    let mut c = Replanner::new(
        knife,
        &SVector::<f64, 6>::from([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        0.1,
        1,
    )
    .unwrap();
    let mut bad = SVector::<f64, 6>::zeros();
    bad[0] = f64::NAN;
    use chaplygin_control::Controller;
    match c.control(0.0, &bad) {
        Err(ControlError::NonFiniteMeasurement { index: 0, .. }) => {}
        other => panic!("expected NonFiniteMeasurement, got {other:?}"),
    }
}

/// The LQR tracks a rest-to-rest plan from a start 1e-2 off it, then hands over to
/// re-planning from the measured state: the goal reached to 1e-9 (the figure),
/// on the plane for both systems and on the ellipsoid (turn-geodesic-turn) for the
/// knife edge.
fn track_then_replan<Sys, const N: usize, const D: usize, const DD: usize>(
    name: &str,
    model: &Sys,
    start: &SVector<f64, N>,
    goal: &SVector<f64, N>,
    weights: chaplygin_control::LqrWeights<D, 2>,
    periods_per_step: u32,
    plans: usize,
) where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + chaplygin_control::Slip<N>,
{
    use chaplygin_control::{Handover, LqrOptions, LqrTracker, chart::retract};
    use chaplygin_planners::{GeneralOptions, PlanError, PlanOptions, Timing, any};
    let period = 0.01;
    let timing = Timing::StepDuration(1.0);
    let endpoints = model.endpoints(start, goal);
    let surface = model.plan_surface();
    let plan = match any::plan(surface, &endpoints, &timing, &PlanOptions::default()) {
        Err(PlanError::UnsupportedSurface { .. }) => any::plan_on_surface(
            surface,
            &endpoints,
            &timing,
            &PlanOptions::default(),
            &GeneralOptions::default(),
        ),
        other => other,
    }
    .unwrap();
    let segments = model.schedule(&plan);
    let config = IntegratorConfig::default();
    let plan_ref = Reference::from_segments(model, start, &segments, &config, 5e-3).unwrap();
    let duration = plan_ref.duration();
    let tracker =
        LqrTracker::<Sys, N, 2, D, DD>::new(plan_ref, weights, &LqrOptions::default()).unwrap();
    let replanner = Replanner::new(model.clone(), goal, period, periods_per_step).unwrap();
    let mut controller = Handover::new(tracker, replanner, duration).unwrap();
    // The reference rests at the plan's end after it: zero controls keep it there.
    let hold = 1.0;
    let mut extended = segments;
    extended.push(Segment::new(hold, Vector2::zeros()));
    let reference = Reference::from_segments(model, start, &extended, &config, 5e-3).unwrap();
    let mut e0 = SVector::<f64, D>::from_fn(|i, _| if i % 2 == 0 { 1.0 } else { -0.5 });
    e0 *= 1e-2 / e0.norm();
    let perturbed = retract(model, start, &e0).unwrap();
    let options = ClosedLoopOptions::new(period, duration + hold);
    let r: ClosedLoopRun<N, 2, D> =
        simulate_closed_loop(model, &mut controller, &reference, &perturbed, &options).unwrap();
    let at_end = (duration / period).round() as usize;
    let errors = r.error_norms();
    let replans = controller.replanner().replans().to_vec();
    eprintln!(
        "{name}: |e| {:e} at 0, {:e} at the plan's end (t = {duration}), {:e} at {}; replans at {replans:?}",
        errors[0],
        errors[at_end],
        r.final_error(),
        duration + hold
    );
    // LQR alone: at most 1e-2 of the initial error at the plan's end (control-bench).
    assert!(
        errors[at_end] <= 1e-2 * errors[0],
        "{name}: {:e}",
        errors[at_end]
    );
    // `plans` plans of three steps of `periods_per_step` periods, then held. The
    // planner verifies its plans to 1e-12; 1e-9 is the figure.
    let settled = at_end + plans * 3 * periods_per_step as usize;
    assert!(
        errors[settled..].iter().all(|&e| e < 1e-9),
        "{name}: {:?}",
        &errors[at_end..]
    );
    assert!(errors[at_end] > 1e-8, "{name}: the handover has work to do");
    assert_eq!(replans.len(), plans, "{name}: {replans:?}");
}

#[test]
fn replanning_after_a_tracked_plan_reaches_the_goal() {
    let plane = AnySurface::from(Plane::horizontal());
    let knife = KnifeEdge::new(plane.clone());
    let start = knife_state(
        &knife,
        Vector3::new(0.3, -0.2, 0.0),
        Vector3::new(1.0, 0.4, 0.0),
    );
    let goal = knife_state(
        &knife,
        Vector3::new(1.2, 0.7, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
    );
    // Q_f = 100 Q: the plan ends with a turn on the spot (docs/control.md).
    let weights = chaplygin_control::LqrWeights::diagonal(1.0, 0.05, 100.0);
    track_then_replan::<_, 6, 3, 9>("knife plane", &knife, &start, &goal, weights, 3, 1);
    let ellipsoid = KnifeEdge::new(AnySurface::from(Ellipsoid::new([2.0, 1.5, 1.0]).unwrap()));
    let start = knife_state(
        &ellipsoid,
        Vector3::new(1.2, 0.6, 0.6),
        Vector3::new(0.1, 1.0, -0.2),
    );
    let goal = knife_state(
        &ellipsoid,
        Vector3::new(0.8, 1.0, 0.5),
        Vector3::new(-1.0, 0.3, 0.2),
    );
    track_then_replan::<_, 6, 3, 9>("knife ellipsoid", &ellipsoid, &start, &goal, weights, 3, 1);
    let disk = RollingDisk::new(plane, 0.3).unwrap();
    let state = |x: Vector3<f64>, h: Vector3<f64>| {
        let mut q = SVector::<f64, 8>::zeros();
        q.fixed_rows_mut::<3>(0).copy_from(&x);
        q.fixed_rows_mut::<3>(3).copy_from(&h);
        disk.project(&q).unwrap()
    };
    let start = state(Vector3::new(0.3, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.0));
    let goal = state(Vector3::new(1.2, 0.7, 0.0), Vector3::new(0.0, 1.0, 0.0));
    let q = nalgebra::SMatrix::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
    let weights =
        chaplygin_control::LqrWeights::new(q, nalgebra::SMatrix::identity() * 0.002, q * 100.0);
    // The disk ends the tracked plan with rates off by about 1e-4; the first plan brakes
    // them during its first phase and rolls meanwhile, which it does not plan for (second
    // order: 1.1e-7 left); the second plan starts at rest.
    track_then_replan::<_, 8, 5, 25>("disk plane", &disk, &start, &goal, weights, 2, 2);
}

/// The ball re-planned to a goal about 0.1 off in contact point and attitude (and 0.2 rad
/// in its frame, a gauge the goal does not fix), steps of one period: one plan reaches
/// the contact point and the attitude to 1e-9 on every surface within 10 periods (the
/// dissertation's 10-step plan on the plane and the sphere, the general roll plan with
/// its first roll of zero length, ten rolls, elsewhere); every run integrated.
#[test]
fn ball_reaches_the_goal_by_replanning() {
    use chaplygin_control::chart::retract;
    use chaplygin_systems::RollingSphere;
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
        let goal = common::ball_start(name, &surface);
        let start = retract(
            &ball,
            &goal,
            &SVector::<f64, 6>::from([0.06, -0.05, 0.04, 0.05, -0.03, 0.2]),
        )
        .unwrap();
        let (r, replans) = run(&ball, &start, &goal, 1, 2.5, Disturbance::default());
        let offset = |q: &SVector<f64, 18>| (q - goal).fixed_rows::<12>(0).amax();
        let periods = r
            .states
            .iter()
            .position(|q| offset(q) < 1e-9)
            .unwrap_or(usize::MAX);
        let end = offset(r.states.last().unwrap());
        eprintln!(
            "ball {name}: plans at {replans:?}, 1e-9 after {periods} periods, {end:e} at the end"
        );
        assert!(periods <= 10, "{name}: {periods} periods");
        assert_eq!(replans.len(), 1, "{name}");
        assert!(end < 1e-9, "{name}: {end:e}");
    }
}
