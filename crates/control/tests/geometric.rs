//! The geometric (Kanayama) tracker: the knife edge and the disk on circles of constant
//! controls on every test surface, from a start perturbed by 1e-2, every run integrated;
//! and its typed errors.
#![allow(clippy::unwrap_used, clippy::print_stderr, clippy::panic)] // tests

mod common;

use chaplygin_control::chart::retract;
use chaplygin_control::{ControlError, Controller, Disturbance, GeometricTracker, KanayamaGains};
use chaplygin_systems::{KnifeEdge, RollingDisk};
use nalgebra::Vector2;

#[test]
fn knife_edge_geometric_tracker_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let knife = KnifeEdge::new(surface);
        let q0 = common::knife_start(name, knife.surface());
        let horizon = 12.0;
        let reference =
            common::constant_reference(&knife, &q0, horizon, Vector2::new(1.0, 0.5), 1e-2);
        let mut tracker =
            GeometricTracker::new(reference.clone(), KanayamaGains::default()).unwrap();
        let e0 = common::knife_e0();
        let start = retract(&knife, &q0, &e0).unwrap();
        let run = common::closed_loop(
            &knife,
            &mut tracker,
            &reference,
            &start,
            Disturbance::default(),
        );
        let ratio = run.final_error() / e0.norm();
        eprintln!("geometric knife {name}: final/initial = {ratio:e}");
        assert!(ratio <= 1e-6, "knife edge on the {name}: {ratio:e}");
    }
}

#[test]
fn disk_geometric_tracker_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let disk = RollingDisk::new(surface, 0.3).unwrap();
        let q0 = common::disk_start(name, disk.surface(), 3.0, 0.5);
        let horizon = 12.0;
        let reference = common::constant_reference(&disk, &q0, horizon, Vector2::zeros(), 1e-2);
        let mut tracker =
            GeometricTracker::new(reference.clone(), KanayamaGains::default()).unwrap();
        let e0 = common::disk_e0();
        let start = retract(&disk, &q0, &e0).unwrap();
        let run = common::closed_loop(
            &disk,
            &mut tracker,
            &reference,
            &start,
            Disturbance::default(),
        );
        let ratio = run.final_error() / e0.norm();
        eprintln!("geometric disk {name}: final/initial = {ratio:e}");
        assert!(ratio <= 1e-6, "disk on the {name}: {ratio:e}");
    }
}

#[test]
fn geometric_tracker_typed_errors() {
    let (name, surface) = common::surfaces().remove(0);
    let knife = KnifeEdge::new(surface);
    let q0 = common::knife_start(name, knife.surface());
    let reference = common::constant_reference(&knife, &q0, 1.0, Vector2::zeros(), 1e-2);
    let mut bad = KanayamaGains::default();
    bad.cross = -1.0;
    match GeometricTracker::new(reference.clone(), bad) {
        Err(ControlError::InvalidSetting { setting, .. }) => assert_eq!(setting, "gains.cross"),
        other => panic!("expected InvalidSetting, got {other:?}"),
    }
    let mut tracker = GeometricTracker::new(reference, KanayamaGains::default()).unwrap();
    assert!(matches!(
        tracker.control(0.5, &q0),
        Err(ControlError::ReferenceAtRest { .. })
    ));
}
