//! The ball rolling under gravity, integrated: energy conserved without torques, uniform
//! motion on a horizontal plane, 5/7 g sin(theta) down an incline, and the small-oscillation
//! period in a spherical bowl that the linearisation predicts (docs/systems.md).

#![allow(clippy::unwrap_used, clippy::print_stdout)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{FormulaSurface, Plane, Surface, Torus};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{BallGravity, BallGravityState, ConfigurationManifold};
use nalgebra::{Matrix3, SVector, Vector3};

fn coast(t: f64) -> [Segment<3>; 1] {
    [Segment::new(t, SVector::zeros())]
}

#[test]
fn energy_is_conserved_on_a_torus() {
    let torus = Torus::new(5.0, 2.0).unwrap();
    let gravity = Vector3::new(1.0, -2.0, -9.0);
    let ball = BallGravity::new(torus, 0.4, 2.0, gravity).unwrap();
    let x = Vector3::new(0.0, 7.0, 0.0);
    let q0 = ball
        .state(x, Matrix3::identity(), &Vector3::new(1.5, 0.0, 0.7), 0.8)
        .to_vector();
    let run = simulate(
        &ball,
        &q0,
        &coast(200.0),
        &IntegratorConfig::default(),
        Some(1.0),
    )
    .unwrap();
    let e0 = ball.energy(&q0);
    let worst = run
        .samples
        .iter()
        .map(|s| ((ball.energy(&s.state) - e0) / e0.abs()).abs())
        .fold(0.0, f64::max);
    println!(
        "torus, T = 200: max relative energy error {worst:e}, {} steps",
        run.steps
    );
    // The brief's bound; DOP853 at 1e-12 with projection.
    assert!(worst < 1e-10, "{worst:e}");
    assert!(run.samples.len() > 100);
    // It moved: not a trivial equilibrium.
    let end = BallGravityState::from_vector(&run.final_state);
    assert!((end.x - x).norm() > 1.0);
    ball.check(&run.final_state, 1e-12).unwrap();
}

#[test]
fn on_a_horizontal_plane_the_ball_keeps_its_velocity() {
    let plane = Plane::new(Vector3::z(), Vector3::new(0.0, 0.0, 1.0)).unwrap();
    let ball = BallGravity::new(plane, 0.5, 1.0, Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let v = Vector3::new(0.6, -0.8, 0.0);
    let q0 = ball
        .state(Vector3::new(1.0, 2.0, 1.0), Matrix3::identity(), &v, 1.3)
        .to_vector();
    let run = simulate(&ball, &q0, &coast(50.0), &IntegratorConfig::default(), None).unwrap();
    let end = BallGravityState::from_vector(&run.final_state);
    // Omega is constant (its derivative is exactly zero here): rounding only.
    assert_relative_eq!(
        end.angular_velocity,
        BallGravityState::from_vector(&q0).angular_velocity,
        epsilon = 1e-13
    );
    assert_relative_eq!(
        ball.contact_velocity(&end.x, &end.angular_velocity),
        v,
        epsilon = 1e-13
    );
    assert_relative_eq!(
        end.x,
        Vector3::new(1.0, 2.0, 1.0) + v * 50.0,
        epsilon = 1e-10
    );
    assert_relative_eq!(ball.spin(&run.final_state), 1.3, epsilon = 1e-13);
}

#[test]
fn down_an_incline_the_centre_accelerates_at_five_sevenths_g_sin_theta() {
    let theta: f64 = 0.3;
    let normal = Vector3::new(-theta.sin(), 0.0, theta.cos());
    let plane = Plane::new(Vector3::zeros(), normal).unwrap();
    let ball = BallGravity::new(plane, 0.5, 1.0, Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let q0 = ball
        .state(
            Vector3::zeros(),
            Matrix3::identity(),
            &Vector3::zeros(),
            0.0,
        )
        .to_vector();
    let t = 2.0;
    let run = simulate(&ball, &q0, &coast(t), &IntegratorConfig::default(), None).unwrap();
    let end = BallGravityState::from_vector(&run.final_state);
    let downhill = -Vector3::new(theta.cos(), 0.0, theta.sin());
    let travelled = 0.5 * 5.0 / 7.0 * 9.81 * theta.sin() * t * t;
    // Quadratic in t: DOP853 is exact up to rounding.
    assert_relative_eq!(end.x, downhill * travelled, epsilon = 1e-11);
}

/// Inside a spherical bowl of radius `R` (the surface `R^2 - |x|^2 = 0`, whose normal
/// points inwards, so the ball lies inside), the centre moves on the sphere of radius
/// `R - r` and small oscillations have `omega^2 = g / ((1 + k)(R - r))`, `k = 2/5`.
#[test]
fn small_oscillations_in_a_bowl_have_the_linearised_period() {
    let (big_r, r, g) = (2.0, 0.5, 9.81);
    let bowl = FormulaSurface::new("4 - x1^2 - x2^2 - x3^2").unwrap();
    let ball = BallGravity::new(bowl.clone(), r, 1.0, Vector3::new(0.0, 0.0, -g)).unwrap();
    let amplitude: f64 = 1e-3;
    let x = Vector3::new(big_r * amplitude.sin(), 0.0, -big_r * amplitude.cos());
    assert!(bowl.normal(&x).z > 0.0, "the normal points into the bowl");
    let q0 = ball
        .state(x, Matrix3::identity(), &Vector3::zeros(), 0.0)
        .to_vector();
    let predicted = 2.0 * std::f64::consts::PI * ((1.4 * (big_r - r)) / g).sqrt();
    let dt = predicted / 2000.0;
    let run = simulate(
        &ball,
        &q0,
        &coast(3.0 * predicted),
        &IntegratorConfig::default(),
        Some(dt),
    )
    .unwrap();
    // Upward zero crossings of x1, located by linear interpolation between samples.
    let crossings: Vec<f64> = run
        .samples
        .windows(2)
        .filter(|w| w[0].state[0] < 0.0 && w[1].state[0] >= 0.0)
        .map(|w| {
            let (a, b) = (w[0].state[0], w[1].state[0]);
            w[0].t + (w[1].t - w[0].t) * a / (a - b)
        })
        .collect();
    assert!(crossings.len() >= 2, "{crossings:?}");
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    println!("bowl: period {measured} (linearised {predicted})");
    // Amplitude 1e-3: the nonlinear correction is O(amplitude^2) ~ 1e-7 relative; the
    // interpolation error (dt / T)^2 ~ 2.5e-7.
    assert_relative_eq!(measured, predicted, max_relative = 1e-5);
}
