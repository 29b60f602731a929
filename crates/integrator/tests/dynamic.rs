//! The dynamic extensions integrated: residuals stay at rounding level, without
//! projection over moderate runs and with projection over long ones, and the numerical
//! flow agrees with the closed form where there is one.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{Sphere, Surface, Torus};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate, simulate_exact};
use chaplygin_systems::{
    ConfigurationManifold, KnifeEdgeDynamic, KnifeEdgeDynamicState, RollingSphereDynamic,
    RollingSphereDynamicState,
};
use nalgebra::{Vector2, Vector3};

/// Piecewise-constant accelerations that keep the rates of order 1.
fn bumpy() -> Vec<Segment<2>> {
    [
        (0.4, -0.3),
        (-0.2, 0.5),
        (0.1, 0.1),
        (-0.3, -0.2),
        (0.0, 0.0),
    ]
    .into_iter()
    .cycle()
    .take(20)
    .map(|(a, b)| Segment::new(2.0, Vector2::new(a, b)))
    .collect()
}

fn on_torus() -> (Torus, Vector3<f64>, Vector3<f64>) {
    let torus = Torus::new(5.0, 2.0).unwrap();
    (torus, Vector3::new(7.0, 0.0, 0.0), Vector3::y())
}

#[test]
fn knife_edge_dynamic_stays_on_q() {
    let (torus, x, heading) = on_torus();
    let system = KnifeEdgeDynamic::new(torus);
    let z0 = KnifeEdgeDynamicState {
        x,
        heading,
        speed: 0.5,
        turn_rate: 0.1,
    }
    .to_vector();
    // Without projection, DOP853 at 1e-12 over T = 40: the local errors accumulate
    // (measured 2.6e-12; the ball 8.0e-12); 1e-10 leaves room for platform rounding.
    let plain = IntegratorConfig::default().with_project(false);
    let run = simulate(&system, &z0, &bumpy(), &plain, Some(1.0)).unwrap();
    println!(
        "knife edge, T = 40, no projection: {:e}",
        run.max_residuals.max()
    );
    assert!(run.max_residuals.max() < 1e-10, "{:?}", run.max_residuals);
    // With projection over ten times as long: Newton and normalisation leave a few ulps.
    let long: Vec<_> = (0..10).flat_map(|_| bumpy()).collect();
    let run = simulate(
        &system,
        &z0,
        &long,
        &IntegratorConfig::default(),
        Some(10.0),
    )
    .unwrap();
    assert!(run.max_residuals.max() < 1e-12, "{:?}", run.max_residuals);
}

#[test]
fn rolling_sphere_dynamic_stays_on_q() {
    let (torus, x, gamma) = on_torus();
    let system = RollingSphereDynamic::new(torus.clone(), 0.5).unwrap();
    let z0 = RollingSphereDynamicState {
        x,
        attitude: nalgebra::Matrix3::identity(),
        gamma,
        sigma: torus.normal(&x).cross(&gamma),
        omega1: 0.3,
        omega2: -0.6,
    }
    .to_vector();
    let plain = IntegratorConfig::default().with_project(false);
    let run = simulate(&system, &z0, &bumpy(), &plain, None).unwrap();
    // As for the knife edge, plus the attitude.
    println!("ball, T = 40, no projection: {:e}", run.max_residuals.max());
    assert!(run.max_residuals.max() < 1e-10, "{:?}", run.max_residuals);
    let projected = simulate(&system, &z0, &bumpy(), &IntegratorConfig::default(), None).unwrap();
    assert!(projected.residuals.max() < 1e-12);
    system.check(&projected.final_state, 1e-12).unwrap();
}

/// Rest to rest along one direction on a sphere: accelerate, coast, decelerate; the
/// closed form and DOP853 agree, and the rates end at zero.
#[test]
fn closed_form_matches_the_numerical_flow() {
    let sphere = Sphere::new(Vector3::new(0.5, 0.0, -1.0), 2.0).unwrap();
    let x = Vector3::new(2.5, 0.0, -1.0);
    let d = Vector2::new(0.8, -0.6);
    let segments = [
        Segment::new(1.0, d),
        Segment::new(1.5, Vector2::zeros()),
        Segment::new(1.0, -d),
    ];
    let knife = KnifeEdgeDynamic::new(sphere.clone());
    let z0 = KnifeEdgeDynamicState {
        x,
        heading: Vector3::z(),
        speed: 0.0,
        turn_rate: 0.0,
    }
    .to_vector();
    let exact = simulate_exact(&knife, &z0, &segments, None).unwrap();
    let numeric = simulate(&knife, &z0, &segments, &IntegratorConfig::default(), None).unwrap();
    // DOP853 at 1e-12 over T = 3.5 with O(1) states.
    assert_relative_eq!(exact.final_state, numeric.final_state, epsilon = 1e-10);
    let end = KnifeEdgeDynamicState::from_vector(&exact.final_state);
    assert!(end.speed.abs() < 1e-15 && end.turn_rate.abs() < 1e-15);

    let ball = RollingSphereDynamic::new(sphere.clone(), 0.5).unwrap();
    let z0 = RollingSphereDynamicState {
        x,
        attitude: nalgebra::Matrix3::identity(),
        gamma: Vector3::z(),
        sigma: sphere.normal(&x).cross(&Vector3::z()),
        omega1: 0.0,
        omega2: 0.0,
    }
    .to_vector();
    let exact = simulate_exact(&ball, &z0, &segments, None).unwrap();
    let numeric = simulate(&ball, &z0, &segments, &IntegratorConfig::default(), None).unwrap();
    assert_relative_eq!(exact.final_state, numeric.final_state, epsilon = 1e-10);
}
