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
    ClosedLoopOptions, ControlError, DiskLqr, Disturbance, KnifeEdgeLqr, LqrOptions, LqrWeights,
    simulate_closed_loop,
};
use chaplygin_systems::{KnifeEdge, RollingDisk};
use nalgebra::{SMatrix, SVector, Vector2};

#[test]
fn knife_edge_lqr_tracks_a_circle_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let knife = KnifeEdge::new(surface);
        let q0 = common::knife_start(name, knife.surface());
        let horizon = 12.0;
        let reference =
            common::constant_reference(&knife, &q0, horizon, Vector2::new(1.0, 0.5), 5e-3);
        let tracker = KnifeEdgeLqr::new(
            reference.clone(),
            LqrWeights::diagonal(1.0, 0.05, 1.0),
            &LqrOptions::default(),
        )
        .unwrap();
        let mut controller = tracker;
        let e0 = common::knife_e0();
        let start = retract(&knife, &q0, &e0).unwrap();
        let run = common::closed_loop(
            &knife,
            &mut controller,
            &reference,
            &start,
            Disturbance::default(),
        );
        let ratio = run.final_error() / e0.norm();
        eprintln!("knife {name}: final/initial = {ratio:e}");
        // The figure the issue names for references that keep moving: 1e-6.
        assert!(ratio <= 1e-6, "knife edge on the {name}: {ratio:e}");
        common::assert_replays(&knife, &start, &run);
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
        let reference = common::constant_reference(&disk, &q0, horizon, Vector2::zeros(), 5e-3);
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
        let e0 = common::disk_e0();
        let start = retract(&disk, &q0, &e0).unwrap();
        let run = common::closed_loop(
            &disk,
            &mut controller,
            &reference,
            &start,
            Disturbance::default(),
        );
        let ratio = run.final_error() / e0.norm();
        eprintln!("disk {name}: final/initial = {ratio:e}");
        assert!(ratio <= 1e-6, "disk on the {name}: {ratio:e}");
        common::assert_replays(&disk, &start, &run);
    }
}

#[test]
fn a_reference_at_rest_is_uncontrollable_with_the_gramian_rank() {
    let (name, surface) = common::surfaces().remove(0);
    let knife = KnifeEdge::new(surface);
    let q0 = common::knife_start(name, knife.surface());
    let reference = common::constant_reference(&knife, &q0, 2.0, Vector2::zeros(), 1e-2);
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
    let reference = common::constant_reference(&knife, &q0, 2.0, Vector2::new(1.0, 0.2), 1e-2);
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
    for period in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let options = LqrOptions::default().with_sample_period(period);
        match KnifeEdgeLqr::new(reference.clone(), LqrWeights::default(), &options) {
            Err(ControlError::InvalidSetting { setting, .. }) => {
                assert_eq!(setting, "sample_period");
            }
            other => panic!("expected InvalidSetting for sample_period {period}, got {other:?}"),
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
