//! The ball's radius estimated from measured states and the LQR with its feed-forward:
//! the estimate converges to the plant's radius on every surface under seeded control
//! noise (the closed loop integrated), the typed errors of degenerate windows, and the
//! closed loop under noise and a 1 % larger ball against the open-loop replay.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

mod common;

use chaplygin_control::{
    BallLqr, ControlError, Disturbance, EstimatedRadiusLqr, LqrOptions, LqrWeights, OpenLoop,
    RadiusEstimator, Reference,
};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_systems::RollingSphere;
use nalgebra::{SMatrix, SVector, Vector2};

/// The benchmark's rest-to-rest weights: `Q` on the five tracked coordinates,
/// `R = 1e-4 I`, `Q_f = 1000 Q`.
fn plan_weights() -> LqrWeights<6, 2> {
    let q = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1.0, 1.0, 1.0, 1.0, 1.0, 0.0]));
    LqrWeights::new(q, SMatrix::identity() * 1e-4, q * 1000.0)
}

fn tracked(e: &SVector<f64, 6>) -> f64 {
    e.fixed_rows::<5>(0).norm()
}

fn noise(seed: u64) -> Disturbance<2> {
    let mut noise = Disturbance::default();
    noise.seed = seed;
    noise.control_relative = 0.01;
    noise
}

/// On every surface, a ball 1 % larger than the model under 1 % control noise: the
/// estimate after the window of 0.2 s (20 periods) is the plant's radius. The applied
/// controls are fitted per period, so the noise does not bias it: the tolerance 1e-6
/// relative is the Gauss-Newton fit's (flows integrated to 1e-12, Jacobian to 1e-6).
#[test]
fn the_estimate_converges_to_the_plants_radius_on_every_surface() {
    for (name, surface) in common::ball_surfaces() {
        let (reference, _) = common::ball_plan_reference(name, &surface);
        let plant = RollingSphere::new(surface.clone(), 1.01 * common::BALL_RADIUS).unwrap();
        let options = LqrOptions::default().with_sample_period(0.01);
        let controller =
            EstimatedRadiusLqr::new(reference.clone(), plan_weights(), &options, 0.2).unwrap();
        for seed in 0..2 {
            let mut c = controller.clone();
            let start = reference.states()[0];
            let run = common::closed_loop(&plant, &mut c, &reference, &start, noise(seed));
            common::assert_replays(&plant, &start, &run);
            let estimate = c.estimate().unwrap();
            let relative = estimate.radius / plant.radius() - 1.0;
            eprintln!(
                "{name} seed {seed}: radius {} ({relative:e}), {} periods, information {:e}, final {:e}",
                estimate.radius,
                estimate.periods,
                estimate.information,
                tracked(run.errors.last().unwrap())
            );
            assert!(relative.abs() <= 1e-6, "{name}: {relative:e}");
            assert_eq!(estimate.periods, 20, "{name}");
        }
    }
}

/// A ball at rest carries no information: [`ControlError::NotIdentifiable`]; so does a
/// single record (no period). A time that does not increase and a non-finite measurement
/// are refused, naming them.
#[test]
fn degenerate_windows_are_typed_errors() {
    let (name, surface) = common::ball_surfaces().remove(1);
    let model = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
    let q0 = common::ball_start(name, &surface);
    let mut estimator = RadiusEstimator::new(model.clone());
    estimator.record(0.0, &q0, &Vector2::zeros()).unwrap();
    assert!(matches!(
        estimator.estimate(),
        Err(ControlError::NotIdentifiable { periods: 0, .. })
    ));
    for k in 1..=5 {
        estimator
            .record(0.01 * f64::from(k), &q0, &Vector2::zeros())
            .unwrap();
    }
    let error = estimator.estimate().unwrap_err();
    assert!(
        matches!(error, ControlError::NotIdentifiable { periods: 5, .. }),
        "{error}"
    );
    assert!(error.to_string().contains("ball_radius"), "{error}");
    let error = estimator.record(0.05, &q0, &Vector2::zeros()).unwrap_err();
    assert!(
        matches!(error, ControlError::InvalidSetting { setting: "t", .. }),
        "{error}"
    );
    let mut bad = q0;
    bad[4] = f64::NAN;
    assert!(matches!(
        estimator.record(0.06, &bad, &Vector2::zeros()),
        Err(ControlError::NonFiniteMeasurement { index: 4, .. })
    ));
    // A ball at rest through the whole window: the controller names the estimate.
    let rest = vec![Segment::new(0.5, Vector2::zeros())];
    let reference =
        Reference::from_segments(&model, &q0, &rest, &IntegratorConfig::default(), 5e-3).unwrap();
    let options = LqrOptions::default().with_sample_period(0.01);
    assert!(matches!(
        EstimatedRadiusLqr::new(reference, plan_weights(), &options, 0.2),
        Err(ControlError::Uncontrollable { .. })
    ));
    let (reference, _) = common::ball_plan_reference(name, &surface);
    for window in [0.0, -1.0, f64::NAN, 5.0] {
        assert!(matches!(
            EstimatedRadiusLqr::new(reference.clone(), plan_weights(), &options, window),
            Err(ControlError::InvalidSetting {
                setting: "window",
                ..
            })
        ));
    }
    assert!(matches!(
        EstimatedRadiusLqr::new(reference, plan_weights(), &LqrOptions::default(), 0.2),
        Err(ControlError::InvalidSetting {
            setting: "sample_period",
            ..
        })
    ));
}

/// The rest-to-rest plans under 1 % control noise and a ball 1 % larger: the LQR with
/// the estimated radius's feed-forward ends at most half as far from the plan's end as
/// the plain sampled LQR (median of 3 seeds; measured 2.3 to 4.2 times closer), and
/// below the open-loop replay under the same seeds; the applied controls replay to the
/// reported states. The 100-run ratios are control-bench's.
#[test]
fn the_estimated_radius_halves_the_final_error() {
    for (name, surface) in common::ball_surfaces() {
        let (reference, _) = common::ball_plan_reference(name, &surface);
        let plant = RollingSphere::new(surface.clone(), 1.01 * common::BALL_RADIUS).unwrap();
        let options = LqrOptions::default().with_sample_period(0.01);
        let estimated =
            EstimatedRadiusLqr::new(reference.clone(), plan_weights(), &options, 0.2).unwrap();
        let plain = BallLqr::new(reference.clone(), plan_weights(), &options).unwrap();
        let start = reference.states()[0];
        let (mut closed, mut nominal, mut open) = (Vec::new(), Vec::new(), Vec::new());
        for seed in 0..3 {
            let mut c = estimated.clone();
            let run = common::closed_loop(&plant, &mut c, &reference, &start, noise(seed));
            if seed == 0 {
                common::assert_replays(&plant, &start, &run);
            }
            closed.push(tracked(run.errors.last().unwrap()));
            let mut c = plain.clone();
            let run = common::closed_loop(&plant, &mut c, &reference, &start, noise(seed));
            nominal.push(tracked(run.errors.last().unwrap()));
            let mut replay = OpenLoop::new(reference.clone());
            let run = common::closed_loop(&plant, &mut replay, &reference, &start, noise(seed));
            open.push(tracked(run.errors.last().unwrap()));
        }
        let ratio = common::median(open.clone()) / common::median(closed.clone());
        eprintln!(
            "{name}: estimated {closed:?}, nominal {nominal:?}, open {open:?}, ratio {ratio}"
        );
        let closed = common::median(closed);
        assert!(closed <= common::median(nominal) / 2.0, "{name}");
        assert!(ratio > 1.0, "{name}: open/closed = {ratio}");
    }
}
