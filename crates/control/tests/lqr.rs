//! The time-varying LQR tracker: references with constant controls (a circle of the
//! knife edge, constant rates of the disk) tracked from a start perturbed by 1e-2, every
//! run integrated; and its typed errors.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

mod common;

use chaplygin_control::chart::retract;
use chaplygin_control::{
    ClosedLoopOptions, ClosedLoopRun, ControlError, DiskLqr, KnifeEdgeLqr, LqrOptions, LqrWeights,
    Reference, simulate_closed_loop,
};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{ConfigurationManifold, ControlAffine};
use chaplygin_systems::{KnifeEdge, RollingDisk};
use nalgebra::{SMatrix, SVector, Vector2, Vector3};

/// The applied controls, integrated from the same start, give the reported states (the
/// same integrator segment by segment: equal to rounding of the projection).
fn check_segments_reproduce<Sys, const N: usize, const M: usize, const D: usize>(
    plant: &Sys,
    start: &SVector<f64, N>,
    run: &ClosedLoopRun<N, M, D>,
) where
    Sys: ControlAffine<N, M> + ConfigurationManifold<N>,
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
        assert!(
            (end - state).amax() <= 1e-12,
            "replay differs by {:e}",
            (end - state).amax()
        );
    }
}

#[test]
fn knife_edge_lqr_tracks_a_circle_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let knife = KnifeEdge::new(surface);
        let q0 = common::knife_start(name, knife.surface());
        let horizon = 12.0;
        let reference = Reference::from_segments(
            &knife,
            &q0,
            &[Segment::new(horizon, Vector2::new(1.0, 0.5))],
            &IntegratorConfig::default(),
            5e-3,
        )
        .unwrap();
        let tracker = KnifeEdgeLqr::new(
            reference.clone(),
            LqrWeights::diagonal(1.0, 0.05, 1.0),
            &LqrOptions::default(),
        )
        .unwrap();
        let mut controller = tracker;
        let e0 = Vector3::new(0.6, -0.5, 0.62).normalize() * 1e-2;
        let start = retract(&knife, &q0, &e0).unwrap();
        let run = simulate_closed_loop(
            &knife,
            &mut controller,
            &reference,
            &start,
            &ClosedLoopOptions::new(0.01, horizon),
        )
        .unwrap();
        let ratio = run.final_error() / e0.norm();
        eprintln!("knife {name}: final/initial = {ratio:e}");
        // The figure the issue names for references that keep moving: 1e-6.
        assert!(ratio <= 1e-6, "knife edge on the {name}: {ratio:e}");
        check_segments_reproduce(&knife, &start, &run);
    }
}

#[test]
fn disk_lqr_tracks_constant_rates_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let disk = RollingDisk::new(surface, 0.3).unwrap();
        let q0 = common::disk_start(name, disk.surface(), 3.0, 0.5);
        // The slowest closed-loop mode (along-track with the rolling rate) decays at
        // about 1.1/s with these weights: 16 s for 1e-6.
        let horizon = 16.0;
        let reference = Reference::from_segments(
            &disk,
            &q0,
            &[Segment::new(horizon, Vector2::zeros())],
            &IntegratorConfig::default(),
            5e-3,
        )
        .unwrap();
        let mut controller = DiskLqr::new(
            reference.clone(),
            {
                // Positions weighted above the rates (the rates are the disk's way to
                // move); Q_f = Q keeps the gains up to the horizon.
                let q = SMatrix::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
                LqrWeights::new(q, SMatrix::identity() * 0.002, q)
            },
            &LqrOptions::default(),
        )
        .unwrap();
        let e0 = SVector::<f64, 5>::from([0.5, -0.4, 0.5, 0.3, -0.3]).normalize() * 1e-2;
        let start = retract(&disk, &q0, &e0).unwrap();
        let run = simulate_closed_loop(
            &disk,
            &mut controller,
            &reference,
            &start,
            &ClosedLoopOptions::new(0.01, horizon),
        )
        .unwrap();
        let ratio = run.final_error() / e0.norm();
        eprintln!("disk {name}: final/initial = {ratio:e}");
        assert!(ratio <= 1e-6, "disk on the {name}: {ratio:e}");
        check_segments_reproduce(&disk, &start, &run);
    }
}

#[test]
fn a_reference_at_rest_is_uncontrollable_with_the_gramian_rank() {
    let (name, surface) = common::surfaces().remove(0);
    let knife = KnifeEdge::new(surface);
    let q0 = common::knife_start(name, knife.surface());
    let reference = Reference::from_segments(
        &knife,
        &q0,
        &[Segment::new(2.0, Vector2::zeros())],
        &IntegratorConfig::default(),
        1e-2,
    )
    .unwrap();
    let err =
        KnifeEdgeLqr::new(reference, LqrWeights::default(), &LqrOptions::default()).unwrap_err();
    match err {
        ControlError::Uncontrollable {
            rank, dimension, ..
        } => assert_eq!((rank, dimension), (2, 3)),
        other => panic!("expected Uncontrollable, got {other}"),
    }
}

#[test]
fn bad_weights_and_periods_are_typed_errors() {
    let (name, surface) = common::surfaces().remove(0);
    let knife = KnifeEdge::new(surface);
    let q0 = common::knife_start(name, knife.surface());
    let reference = Reference::from_segments(
        &knife,
        &q0,
        &[Segment::new(2.0, Vector2::new(1.0, 0.2))],
        &IntegratorConfig::default(),
        1e-2,
    )
    .unwrap();
    let bad_control = LqrWeights::diagonal(1.0, 0.0, 1.0);
    let asymmetric = LqrWeights::new(
        SMatrix::from_row_slice(&[1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        SMatrix::identity(),
        SMatrix::identity(),
    );
    let indefinite = LqrWeights::diagonal(-1.0, 1.0, 1.0);
    for (weights, setting) in [
        (bad_control, "weights.control"),
        (asymmetric, "weights.state"),
        (indefinite, "weights.state"),
    ] {
        match KnifeEdgeLqr::new(reference.clone(), weights, &LqrOptions::default()) {
            Err(ControlError::InvalidSetting { setting: s, .. }) => assert_eq!(s, setting),
            other => panic!("expected InvalidSetting for {setting}, got {other:?}"),
        }
    }
    let mut tracker = KnifeEdgeLqr::new(
        reference.clone(),
        LqrWeights::default(),
        &LqrOptions::default(),
    )
    .unwrap();
    for (options, setting) in [
        (ClosedLoopOptions::new(3.0, 2.0), "control_period"),
        (ClosedLoopOptions::new(0.0, 2.0), "control_period"),
        (ClosedLoopOptions::new(0.1, 5.0), "horizon"),
        (ClosedLoopOptions::new(0.1, f64::NAN), "horizon"),
    ] {
        match simulate_closed_loop(&knife, &mut tracker, &reference, &q0, &options) {
            Err(ControlError::InvalidSetting { setting: s, .. }) => assert_eq!(s, setting),
            other => panic!("expected InvalidSetting for {setting}, got {other:?}"),
        }
    }
    let mut nan = q0;
    nan[4] = f64::NAN;
    assert!(matches!(
        tracker.control_vector(0.5, &nan),
        Err(ControlError::NonFiniteMeasurement { index: 4, .. })
    ));
    assert!(matches!(
        tracker.control_vector(2.5, &q0),
        Err(ControlError::OutsideReference { .. })
    ));
}
