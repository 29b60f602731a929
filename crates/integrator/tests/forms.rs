//! The heading form (3.1)-(3.2) and the sigma form (3.4)-(3.5) of the knife edge give
//! the same motion, with sigma = n x gamma.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::{Ellipsoid, Surface, Torus};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{KnifeEdge, KnifeEdgeSigma, KnifeEdgeState};
use nalgebra::{SVector, Vector2, Vector3};

fn compare<M: Surface + Clone>(surface: M, x: Vector3<f64>) {
    let n = surface.normal(&x);
    let v = Vector3::new(0.3, 1.0, 0.7);
    let gamma = (v - n * n.dot(&v)).normalize();
    let sigma = n.cross(&gamma);
    let q_gamma = KnifeEdgeState { x, heading: gamma }.to_vector();
    let mut q_sigma = SVector::<f64, 6>::zeros();
    q_sigma.fixed_rows_mut::<3>(0).copy_from(&x);
    q_sigma.fixed_rows_mut::<3>(3).copy_from(&sigma);
    let segments = [
        Segment::new(3.0, Vector2::new(1.0, 0.3)),
        Segment::new(2.5, Vector2::new(-0.7, 1.1)),
        Segment::new(4.0, Vector2::new(1.3, -0.2)),
    ];
    let config = IntegratorConfig::default();
    let a = simulate(
        &KnifeEdge::new(surface.clone()),
        &q_gamma,
        &segments,
        &config,
        Some(0.1),
    )
    .unwrap();
    let b = simulate(
        &KnifeEdgeSigma::new(surface.clone()),
        &q_sigma,
        &segments,
        &config,
        Some(0.1),
    )
    .unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    for (sa, sb) in a.samples.iter().zip(&b.samples) {
        assert_eq!(sa.t, sb.t);
        let ka = KnifeEdgeState::from_vector(&sa.state);
        let xb: Vector3<f64> = sb.state.fixed_rows::<3>(0).into_owned();
        let sigma_b: Vector3<f64> = sb.state.fixed_rows::<3>(3).into_owned();
        // Two independent DOP853 runs at 1e-12 over 9.5 s: each within ~1e-11 of the
        // true motion, so they agree to 1e-9 with margin.
        assert_relative_eq!(ka.x, xb, epsilon = 1e-9);
        assert_relative_eq!(ka.sigma(&surface), sigma_b, epsilon = 1e-9);
    }
}

#[test]
fn gamma_and_sigma_forms_agree_on_the_torus() {
    compare(Torus::new(5.0, 2.0).unwrap(), Vector3::new(7.0, 0.0, 0.0));
}

#[test]
fn gamma_and_sigma_forms_agree_on_an_ellipsoid() {
    let e = Ellipsoid::new([3.0, 2.0, 1.5]).unwrap();
    // A point of the ellipsoid off every symmetry plane.
    let d = Vector3::<f64>::new(1.0, 1.0, 1.0);
    let scale = 1.0 / (d.x * d.x / 9.0 + d.y * d.y / 4.0 + d.z * d.z / 2.25).sqrt();
    compare(e, d * scale);
}
