//! The smooth time-varying stabiliser of the knife edge on the plane: integrated in
//! closed loop, it converges at the averaged rate `z_3^2 ~ 1 / (1 / z_3(0)^2 + t / 2)`;
//! and its typed errors.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    clippy::panic
)] // tests

use chaplygin_control::{
    ClosedLoopOptions, ControlError, Controller, Reference, TimeVaryingStabiliser,
    simulate_closed_loop,
};
use chaplygin_geometry::{AnySurface, Plane, Sphere};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge};
use nalgebra::{SVector, Vector2};

fn state(knife: &KnifeEdge<AnySurface>, x: f64, y: f64, theta: f64) -> SVector<f64, 6> {
    knife
        .project(&SVector::from([x, y, 0.0, theta.cos(), theta.sin(), 0.0]))
        .unwrap()
}

#[test]
fn converges_at_the_averaged_rate() {
    let knife = KnifeEdge::new(AnySurface::from(Plane::horizontal()));
    let goal = state(&knife, 0.2, 0.1, 0.3);
    let start = state(&knife, 0.7, -0.4, 1.0);
    let mut law = TimeVaryingStabiliser::new(&knife, &goal, 1.0, 1.0).unwrap();
    let z0 = law.chained(&start);
    let horizon = 120.0;
    let at_goal = Reference::from_segments(
        &knife,
        &goal,
        &[Segment::new(horizon, Vector2::zeros())],
        &IntegratorConfig::default(),
        0.1,
    )
    .unwrap();
    let options = ClosedLoopOptions::new(0.01, horizon);
    let run = simulate_closed_loop(&knife, &mut law, &at_goal, &start, &options).unwrap();
    let z: Vec<_> = run.states.iter().map(|q| law.chained(q)).collect();
    // The envelope of |z_3| over each period 2 pi, against the averaged prediction.
    let predicted = |t: f64| (1.0 / (1.0 / (z0.z * z0.z) + t / 2.0)).sqrt();
    let mut report = Vec::new();
    for t_end in [20.0, 60.0, 120.0] {
        let k_end = (t_end / 0.01_f64).round() as usize;
        let k_start = k_end - (std::f64::consts::TAU / 0.01).round() as usize;
        let envelope = z[k_start..=k_end]
            .iter()
            .map(|z| z.z.abs())
            .fold(0.0, f64::max);
        let goal_error = run.errors[k_end].norm();
        report.push((t_end, envelope, predicted(t_end), goal_error));
        // Averaging is first order in z_3: within a factor 2 once z_3 is small.
        assert!(
            envelope < 2.0 * predicted(t_end) && envelope > 0.25 * predicted(t_end),
            "t = {t_end}: |z_3| {envelope:e} against {:e}",
            predicted(t_end)
        );
    }
    eprintln!("(t, envelope |z_3|, averaged prediction, |e|): {report:?}");
    // Converging: the goal error decreases from period to period, and z_1, z_2 follow
    // z_3 (z_1 ~ z_3, z_2 ~ z_3^2).
    assert!(report[2].3 < report[1].3 && report[1].3 < report[0].3);
    assert!(report[2].3 < 0.2 * run.errors[0].norm());
    let last = z.last().unwrap();
    assert!(last.x.abs() < 2.0 * report[2].1 && last.y.abs() < 2.0 * report[2].1.powi(2) + 1e-6);
}

#[test]
fn bad_settings_are_typed_errors() {
    let knife = KnifeEdge::new(AnySurface::from(Plane::horizontal()));
    let goal = state(&knife, 0.0, 0.0, 0.0);
    for (gain, frequency, setting) in [
        (0.0, 1.0, "gain"),
        (1.0, f64::NAN, "frequency"),
        (1.0, -1.0, "frequency"),
    ] {
        match TimeVaryingStabiliser::new(&knife, &goal, gain, frequency) {
            Err(ControlError::InvalidSetting { setting: s, .. }) => assert_eq!(s, setting),
            other => panic!("expected InvalidSetting for {setting}, got {other:?}"),
        }
    }
    let sphere = KnifeEdge::new(AnySurface::from(Sphere::centered(1.0).unwrap()));
    let on_sphere = sphere
        .project(&SVector::from([0.0, 0.0, 1.0, 1.0, 0.0, 0.0]))
        .unwrap();
    match TimeVaryingStabiliser::new(&sphere, &on_sphere, 1.0, 1.0) {
        Err(ControlError::InvalidSetting { setting, .. }) => assert_eq!(setting, "surface"),
        other => panic!("expected InvalidSetting for the surface, got {other:?}"),
    }
    let mut law = TimeVaryingStabiliser::new(&knife, &goal, 1.0, 1.0).unwrap();
    let mut bad = goal;
    bad[4] = f64::INFINITY;
    match law.control(0.0, &bad) {
        Err(ControlError::NonFiniteMeasurement { index: 4, .. }) => {}
        other => panic!("expected NonFiniteMeasurement, got {other:?}"),
    }
}
