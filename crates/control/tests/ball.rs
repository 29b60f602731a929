//! The rolling sphere: its gauge against the fields, the LQR tracker on a short moving
//! reference on every surface (the closed loop integrated), the Gramian at rest, and the
//! attitude slip.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

mod common;

use approx::assert_relative_eq;
use chaplygin_control::ball::loop_segments;
use chaplygin_control::chart::{local, retract};
use chaplygin_control::{
    BallLqr, ControlError, Disturbance, LqrOptions, LqrWeights, OpenLoop, Reference, Slip,
    TrackedSystem,
};
use chaplygin_geometry::Surface;
use chaplygin_integrator::IntegratorConfig;
use chaplygin_systems::{ConfigurationManifold, ControlAffine, RollingSphere, RollingSphereState};
use nalgebra::{SVector, Vector2, Vector3};

/// The ball's initial error of the tracking tests: `|e0| = 1e-2` on the five tracked
/// coordinates, every component non-zero, and a frame angle of 0.02 (the gauge).
pub(crate) fn ball_e0() -> SVector<f64, 6> {
    let e = SVector::<f64, 5>::from([0.5, -0.4, 0.3, -0.5, 0.4]).normalize() * 1e-2;
    SVector::<f64, 6>::from([e[0], e[1], e[2], e[3], e[4], 0.02])
}

fn tracked(e: &SVector<f64, 6>) -> f64 {
    e.fixed_rows::<5>(0).norm()
}

/// Controls for the frame turned into the reference's gauge are the same motion in the
/// plant's own frame: the contact velocity and the attitude rate of `G(q) u` equal those
/// of `G(q') u'` (`q'` = `q` with the gauge frame), read from the fields.
#[test]
fn gauge_controls_are_the_same_motion() {
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
        let q_ref = common::ball_start(name, &surface);
        let mut e = ball_e0();
        e[5] = 0.7;
        let q = retract(&ball, &q_ref, &e).unwrap();
        let s = RollingSphereState::from_vector(&q);
        let r = RollingSphereState::from_vector(&q_ref);
        let n = surface.normal(&s.x);
        let g = (r.gamma - n * n.dot(&r.gamma)).normalize();
        let gauged = RollingSphereState {
            gamma: g,
            sigma: n.cross(&g),
            ..s
        }
        .to_vector();
        let u_gauge = Vector2::new(0.8, -1.3);
        let u = ball.gauge_controls(&q_ref, &q, u_gauge);
        let (v, v_gauge) = (ball.velocity(&q, &u), ball.velocity(&gauged, &u_gauge));
        // x (0..3) and R (3..12): the motion; the frame's own rates differ by the gauge.
        assert_relative_eq!(
            v.fixed_rows::<12>(0).into_owned(),
            v_gauge.fixed_rows::<12>(0).into_owned(),
            epsilon = 1e-14
        );
        assert!((u - u_gauge).norm() > 0.5, "{name}: the gauge did not turn");
    }
}

/// A ball rolling round a loop (`loop_segments`: rate 10, turning at 2 rad/s, 320
/// segments) for 16 s from a start 1e-2 off (and its frame 0.02 rad off), LQR with
/// sample and hold at 0.01: the tracked error at the horizon is at most 1e-6 of the
/// initial one on every surface, and the applied controls replay.
#[test]
fn ball_lqr_tracks_a_loop_on_every_surface() {
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface, common::BALL_RADIUS).unwrap();
        let q0 = common::ball_start(name, ball.surface());
        let horizon = 16.0;
        let reference = Reference::from_segments(
            &ball,
            &q0,
            &loop_segments(10.0, 2.0, horizon, 320),
            &IntegratorConfig::default(),
            5e-3,
        )
        .unwrap();
        let mut controller = BallLqr::new(
            reference.clone(),
            LqrWeights::diagonal(1.0, 0.001, 10.0),
            &LqrOptions::default(),
        )
        .unwrap();
        let e0 = ball_e0();
        let start = retract(&ball, &q0, &e0).unwrap();
        let run = common::closed_loop(
            &ball,
            &mut controller,
            &reference,
            &start,
            Disturbance::default(),
        );
        let ratio = tracked(run.errors.last().unwrap()) / tracked(&e0);
        eprintln!("ball {name}: final/initial = {ratio:e}");
        // The figure the issue names for references that keep moving: 1e-6.
        assert!(ratio <= 1e-6, "ball on the {name}: {ratio:e}");
        common::assert_replays(&ball, &start, &run);
    }
}

/// The rest-to-rest plans of the ball (the dissertation's 10-step plan on the sphere, the
/// general roll plan on the torus and the formula surface, steps of 0.2 s) tracked by
/// the sampled-data LQR (`R = 1e-4 I`, `Q_f = 1000 Q`, period 0.01) from starts 1e-2 off
/// in two directions: the tracked error at the plan's end is at most 1e-2 of the initial
/// one (the figure), and the applied controls replay. The continuous design with
/// the same weights is printed beside it (1.2e-2 to 2.2e-2 at its worst of 100 runs:
/// docs/control.md).
#[test]
fn sampled_lqr_tracks_the_ball_rest_to_rest_plans() {
    for (name, surface) in common::ball_surfaces() {
        if !matches!(name, "sphere" | "torus" | "formula") {
            continue;
        }
        let ball = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
        let q0 = common::ball_start(name, &surface);
        let (reference, _) = common::ball_plan_reference(name, &surface);
        let q = nalgebra::SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([
            1.0, 1.0, 1.0, 1.0, 1.0, 0.0,
        ]));
        let weights = LqrWeights::new(q, nalgebra::SMatrix::identity() * 1e-4, q * 1000.0);
        let sampled = BallLqr::new(
            reference.clone(),
            weights,
            &LqrOptions::default().with_sample_period(0.01),
        )
        .unwrap();
        let continuous = BallLqr::new(reference.clone(), weights, &LqrOptions::default()).unwrap();
        let other = SVector::<f64, 6>::from([-0.2, 0.6, 0.1, 0.4, -0.5, 0.3]).normalize() * 1e-2;
        for e0 in [ball_e0(), other] {
            let start = retract(&ball, &q0, &e0).unwrap();
            let mut ratios = Vec::new();
            for lqr in [&sampled, &continuous] {
                let mut c = lqr.clone();
                let run =
                    common::closed_loop(&ball, &mut c, &reference, &start, Disturbance::default());
                ratios.push(tracked(run.errors.last().unwrap()) / tracked(&e0));
                if ratios.len() == 1 {
                    common::assert_replays(&ball, &start, &run);
                }
            }
            eprintln!(
                "ball {name}: sampled {:e}, continuous {:e}",
                ratios[0], ratios[1]
            );
            // The figure for rest-to-rest plans: 1e-2 of the initial error.
            assert!(ratios[0] <= 1e-2, "ball on the {name}: {:e}", ratios[0]);
        }
    }
}

/// Constant controls: the linearisation along one field reaches 4 of the 5 tracked
/// directions (see `loop_segments`), on every surface.
#[test]
fn constant_rolling_is_not_linearly_controllable() {
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface, common::BALL_RADIUS).unwrap();
        let q0 = common::ball_start(name, ball.surface());
        let reference = common::constant_reference(&ball, &q0, 6.0, Vector2::new(1.0, 2.5), 1e-2);
        match BallLqr::new(reference, LqrWeights::default(), &LqrOptions::default()) {
            Err(ControlError::Uncontrollable {
                rank, dimension, ..
            }) => assert_eq!((rank, dimension), (4, 5), "{name}"),
            other => panic!("{name}: expected Uncontrollable, got {other:?}"),
        }
    }
}

/// At rest the linearisation is `A = 0` with `B` of rank 2: the Gramian has rank 2 of
/// the five tracked coordinates.
#[test]
fn a_ball_at_rest_is_uncontrollable_with_the_gramian_rank() {
    let (name, surface) = common::ball_surfaces().remove(0);
    let ball = RollingSphere::new(surface, common::BALL_RADIUS).unwrap();
    let q0 = common::ball_start(name, ball.surface());
    let reference = common::constant_reference(&ball, &q0, 2.0, Vector2::zeros(), 1e-2);
    match BallLqr::new(reference, LqrWeights::default(), &LqrOptions::default()) {
        Err(ControlError::Uncontrollable {
            rank, dimension, ..
        }) => assert_eq!((rank, dimension), (2, 5)),
        other => panic!("expected Uncontrollable, got {other:?}"),
    }
}

/// A slip turns the attitude about the normal, keeps the state on `Q`, and shows in the
/// chart as an attitude error along `n` only.
#[test]
fn attitude_slip_stays_on_q() {
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
        let q = common::ball_start(name, &surface);
        let kicked = ball.slip(&q, 0.1);
        ball.check(&kicked, 1e-13).unwrap();
        let e = local(&ball, &q, &kicked);
        let n: Vector3<f64> = surface.normal(&q.fixed_rows::<3>(0).into_owned());
        assert_relative_eq!(
            e,
            SVector::<f64, 6>::from([0.0, 0.0, 0.1 * n.x, 0.1 * n.y, 0.1 * n.z, 0.0]),
            epsilon = 1e-14
        );
    }
}

/// The ball's loop on the torus for 16 s, 1 % relative control noise and a plant ball 1 %
/// larger (0.303 against the model's 0.3), 3 seeds: the LQR's median tracked error at
/// the horizon at least 20 times below the open-loop replay's under the same seeds
/// (measured 37 for one seed); and the applied controls replay to the reported states.
#[test]
fn ball_with_noise_and_radius_mismatch_beats_open_loop() {
    let (name, surface) = common::ball_surfaces().remove(2);
    let model = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
    let plant = RollingSphere::new(surface, 1.01 * common::BALL_RADIUS).unwrap();
    let q0 = common::ball_start(name, model.surface());
    let reference = Reference::from_segments(
        &model,
        &q0,
        &loop_segments(10.0, 2.0, 16.0, 320),
        &IntegratorConfig::default(),
        5e-3,
    )
    .unwrap();
    let tracker = BallLqr::new(
        reference.clone(),
        LqrWeights::diagonal(1.0, 0.001, 10.0),
        &LqrOptions::default(),
    )
    .unwrap();
    let start = retract(&model, &q0, &ball_e0()).unwrap();
    let (mut closed, mut open) = (Vec::new(), Vec::new());
    for seed in 0..3 {
        let mut noise = Disturbance::default();
        noise.seed = seed;
        noise.control_relative = 0.01;
        let mut lqr = tracker.clone();
        let run = common::closed_loop(&plant, &mut lqr, &reference, &start, noise);
        closed.push(tracked(run.errors.last().unwrap()));
        if seed == 0 {
            common::assert_replays(&plant, &start, &run);
        }
        let mut replay = OpenLoop::new(reference.clone());
        let run = common::closed_loop(&plant, &mut replay, &reference, &start, noise);
        open.push(tracked(run.errors.last().unwrap()));
    }
    let ratio = common::median(open.clone()) / common::median(closed.clone());
    eprintln!("ball {name}: closed {closed:?}, open {open:?}, ratio {ratio}");
    assert!(ratio >= 20.0, "open/closed = {ratio}");
}

/// Attitude kicks at 2/s of 0.05 rad, seeded: the run lists them, the same seed gives the
/// same run, and the closed loop ends below the open-loop replay under the same kicks.
#[test]
fn ball_attitude_slip_is_seeded_and_corrected() {
    let (name, surface) = common::ball_surfaces().remove(1);
    let ball = RollingSphere::new(surface, common::BALL_RADIUS).unwrap();
    let q0 = common::ball_start(name, ball.surface());
    let reference = Reference::from_segments(
        &ball,
        &q0,
        &loop_segments(10.0, 2.0, 6.0, 120),
        &IntegratorConfig::default(),
        5e-3,
    )
    .unwrap();
    let tracker = BallLqr::new(
        reference.clone(),
        LqrWeights::diagonal(1.0, 0.001, 10.0),
        &LqrOptions::default(),
    )
    .unwrap();
    let mut noise = Disturbance::default();
    noise.seed = 3;
    noise.slip_rate = 2.0;
    noise.slip_angle = 0.05;
    let mut again = tracker.clone();
    let mut tracker = tracker;
    let run = common::closed_loop(&ball, &mut tracker, &reference, &q0, noise);
    assert!(!run.slips.is_empty());
    assert_eq!(
        common::closed_loop(&ball, &mut again, &reference, &q0, noise),
        run
    );
    for q in &run.states {
        ball.check(q, 1e-9).unwrap();
    }
    let open = common::closed_loop(
        &ball,
        &mut OpenLoop::new(reference.clone()),
        &reference,
        &q0,
        noise,
    );
    let (c, o) = (
        tracked(run.errors.last().unwrap()),
        tracked(open.errors.last().unwrap()),
    );
    eprintln!(
        "ball slip {name}: {} kicks, closed {c:e}, open {o:e}",
        run.slips.len()
    );
    assert!(c < o, "closed {c:e} >= open {o:e}");
}
