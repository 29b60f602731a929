//! The knife edge with dynamic extension (`(x, gamma, V, omega)`, controls the
//! accelerations; the dissertation's 3.8): a circle held at constant rates tracked by the
//! LQR and the geometric law on every surface from a start perturbed by 1e-2, the goal
//! reached by re-planning alone within 10 periods, and the applied controls replayed.
//! Every run integrates the plant.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

mod common;

use chaplygin_control::chart::retract;
use chaplygin_control::{
    ClosedLoopOptions, ClosedLoopRun, ControlError, Controller, Disturbance, GeometricTracker,
    KanayamaGains, KnifeEdgeDynamicLqr, LqrOptions, LqrWeights, Replanner, simulate_closed_loop,
};
use chaplygin_geometry::AnySurface;
use chaplygin_planners::dynamic::KnifeEdgeDynamicControls;
use chaplygin_systems::{ConfigurationManifold, KnifeEdgeDynamic};
use nalgebra::{SMatrix, SVector, Vector2};

/// Re-planning alone from `start` to `goal` (steps of `periods_per_step` periods) over
/// `horizon`, against the reference resting at the goal: the run and the controller.
fn replan_to_goal(
    system: &KnifeEdgeDynamic<AnySurface>,
    goal: &SVector<f64, 8>,
    start: &SVector<f64, 8>,
    period: f64,
    periods_per_step: u32,
    horizon: f64,
) -> (
    ClosedLoopRun<8, 2, 5>,
    Replanner<KnifeEdgeDynamic<AnySurface>, 8>,
) {
    let mut controller = Replanner::new(system.clone(), goal, period, periods_per_step).unwrap();
    let at_goal =
        common::constant_reference(system, controller.goal(), horizon, Vector2::zeros(), 1e-2);
    let options = ClosedLoopOptions::new(period, horizon);
    let run = simulate_closed_loop(system, &mut controller, &at_goal, start, &options).unwrap();
    (run, controller)
}

/// The knife edge's start on each surface moving at `V = 1`, `omega = 0.5`.
fn moving_start(name: &str, surface: &AnySurface) -> SVector<f64, 8> {
    let knife = common::knife_start(name, surface);
    KnifeEdgeDynamic::<AnySurface>::join(&knife, &Vector2::new(1.0, 0.5))
}

/// The initial error: `|e0| = 1e-2`, every component (pose and rates) non-zero.
fn e0() -> SVector<f64, 5> {
    common::disk_e0()
}

#[test]
fn lqr_and_geometric_track_a_circle_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let system = KnifeEdgeDynamic::new(surface.clone());
        let q0 = system.project(&moving_start(name, &surface)).unwrap();
        let horizon = 16.0;
        let reference = common::constant_reference(&system, &q0, horizon, Vector2::zeros(), 5e-3);
        let q =
            SMatrix::<f64, 5, 5>::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
        let lqr = KnifeEdgeDynamicLqr::new(
            reference.clone(),
            LqrWeights::new(q, SMatrix::identity() * 0.002, q * 10.0),
            &LqrOptions::default(),
        )
        .unwrap();
        let geometric = GeometricTracker::new(reference.clone(), KanayamaGains::default()).unwrap();
        let start = retract(&system, &q0, &e0()).unwrap();
        let mut c = lqr;
        let run = common::closed_loop(&system, &mut c, &reference, &start, Disturbance::default());
        let lqr_ratio = run.final_error() / e0().norm();
        common::assert_replays(&system, &start, &run);
        let mut c = geometric;
        let run = common::closed_loop(&system, &mut c, &reference, &start, Disturbance::default());
        let geometric_ratio = run.final_error() / e0().norm();
        common::assert_replays(&system, &start, &run);
        eprintln!("knife edge dynamic {name}: lqr {lqr_ratio:e}, geometric {geometric_ratio:e}");
        // The figure the issue names for references that keep moving: 1e-6.
        assert!(lqr_ratio <= 1e-6, "lqr on the {name}: {lqr_ratio:e}");
        assert!(
            geometric_ratio <= 1e-6,
            "geometric on the {name}: {geometric_ratio:e}"
        );
    }
}

/// Re-planning alone from rest 0.1 off the goal, steps of two periods of 0.1 (each
/// kinematic step of turn-geodesic-turn flown as two phases): one plan reaches the goal
/// to 1e-9 when it ends, after 6 periods, on every surface; the applied controls replay.
#[test]
fn replanning_reaches_the_goal_within_ten_periods() {
    let period = 0.1;
    for (name, surface) in common::surfaces() {
        let system = KnifeEdgeDynamic::new(surface.clone());
        let goal = system
            .project(&KnifeEdgeDynamic::<AnySurface>::join(
                &common::knife_start(name, &surface),
                &Vector2::zeros(),
            ))
            .unwrap();
        let offset = SVector::<f64, 5>::from([0.06, -0.05, 0.06, 0.0, 0.0]);
        let start = retract(&system, &goal, &offset).unwrap();
        let (run, controller) = replan_to_goal(&system, &goal, &start, period, 2, 1.5);
        let norms = run.error_norms();
        let reached = norms.iter().rposition(|&e| e >= 1e-9).map_or(0, |k| k + 1);
        eprintln!(
            "knife edge dynamic {name}: 1e-9 from period {reached}, plans at {:?}, end {:e}",
            controller.replans(),
            norms.last().unwrap()
        );
        assert!(reached <= 10, "{name}: {reached} periods");
        assert_eq!(controller.replans().len(), 1, "{name}");
        common::assert_replays(&system, &start, &run);
    }
}

/// Re-planning from rest 1e-5 to 1e-9 off the goal, behind and across the heading,
/// period 0.01 and steps of 10 periods (the benchmark's hand-over setting), on every
/// surface: one plan reaches the goal to 1e-9, no turn rate exceeds that of a quarter
/// turn in one step (a displacement behind the heading is a reverse, not a turn by `pi`
/// and back), and the hold after it (70 periods braking the rates left to rounding)
/// integrates.
#[test]
fn replanning_near_the_goal_turns_at_most_a_quarter_turn() {
    let period = 0.01;
    let step = 10.0 * period;
    // A quarter turn in a step of triangle phases peaks at twice its mean rate; 5 % over
    // for the goal's heading carried to the start and the geodesic's heading error at
    // lengths down to 1e-9 (docs/control.md).
    let quarter_turn_rate = 2.0 * std::f64::consts::FRAC_PI_2 / step * 1.05;
    let mut runs = 0;
    for (name, surface) in common::surfaces() {
        let system = KnifeEdgeDynamic::new(surface.clone());
        let goal = system
            .project(&KnifeEdgeDynamic::<AnySurface>::join(
                &common::knife_start(name, &surface),
                &Vector2::zeros(),
            ))
            .unwrap();
        for eps in [1e-5, 1e-7, 1e-9] {
            // (along, across) in the goal's chart: ahead of the goal (so the goal is
            // behind the heading), across it, diagonally behind.
            for (what, along, across) in [
                ("behind", 1.0, 0.0),
                ("across", 0.0, 1.0),
                ("diagonally behind", 0.8, 0.6),
            ] {
                let offset = SVector::<f64, 5>::from([along * eps, across * eps, 0.0, 0.0, 0.0]);
                let start = retract(&system, &goal, &offset).unwrap();
                let (run, controller) = replan_to_goal(&system, &goal, &start, period, 10, 1.0);
                let label = format!("{name}, eps {eps:e}, goal {what}");
                let end = run.final_error();
                let turn_rate = run
                    .states
                    .iter()
                    .map(|q| KnifeEdgeDynamic::<AnySurface>::rates(q).y.abs())
                    .fold(0.0, f64::max);
                let speed = run
                    .states
                    .iter()
                    .map(|q| KnifeEdgeDynamic::<AnySurface>::rates(q).x)
                    .fold(0.0, |a: f64, v| if v.abs() > a.abs() { v } else { a });
                assert!(end < 1e-9, "{label}: goal error {end:e}");
                assert_eq!(controller.replans().len(), 1, "{label}");
                assert!(
                    turn_rate <= quarter_turn_rate,
                    "{label}: turn rate {turn_rate} > {quarter_turn_rate}"
                );
                if what == "behind" {
                    assert!(speed < 0.0, "{label}: fastest speed {speed}");
                }
                common::assert_replays(&system, &start, &run);
                runs += 1;
            }
        }
    }
    assert_eq!(runs, 36);
}

/// A turn acceleration of 1e300 from `t = 0.05` on: the heading spins at 1e298 rad/s
/// within the period, which no step size resolves.
struct Runaway;

impl Controller<8, 2> for Runaway {
    type Controls = KnifeEdgeDynamicControls;
    fn control(
        &mut self,
        t: f64,
        _measured: &SVector<f64, 8>,
    ) -> Result<KnifeEdgeDynamicControls, ControlError> {
        let turn_accel = if t < 0.05 { 0.0 } else { 1e300 };
        Ok(KnifeEdgeDynamicControls {
            accel: 0.0,
            turn_accel,
        })
    }
}

/// A plant the integrator cannot follow is a typed error that names the control period,
/// the state it started from and the controls held.
#[test]
fn a_plant_that_cannot_be_integrated_is_a_typed_error() {
    let surface: AnySurface = chaplygin_geometry::Plane::horizontal().into();
    let system = KnifeEdgeDynamic::new(surface.clone());
    let q0 = system
        .project(&KnifeEdgeDynamic::<AnySurface>::join(
            &common::knife_start("plane", &surface),
            &Vector2::zeros(),
        ))
        .unwrap();
    let reference = common::constant_reference(&system, &q0, 1.0, Vector2::zeros(), 1e-2);
    let options = ClosedLoopOptions::new(0.01, 1.0);
    let error = simulate_closed_loop(&system, &mut Runaway, &reference, &q0, &options).unwrap_err();
    let ControlError::PlantIntegration {
        t,
        t_end,
        state,
        controls,
        ..
    } = &error
    else {
        panic!("{error}");
    };
    assert!(
        (t - 0.05).abs() < 1e-12 && (t_end - 0.06).abs() < 1e-12,
        "{error}"
    );
    assert_eq!(controls, &vec![0.0, 1e300]);
    assert_eq!(state.len(), 8);
    let message = error.to_string();
    assert!(
        message.contains("[0.05, 0.06]") && message.contains("1e300"),
        "{message}"
    );
}
