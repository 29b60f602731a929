//! The error chart: orthonormal, tangent, smooth, and `local` / `retract` inverse to each
//! other, for the knife edge and the disk on every test surface.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // a failed unwrap is a failed test

mod common;

use approx::assert_relative_eq;
use chaplygin_control::TrackedSystem;
use chaplygin_control::chart::{
    chart_rows_derivative, constraint_gradients, frame, frame_derivative, local, retract,
};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge, RollingDisk, RollingSphere};
use nalgebra::SVector;

fn check_chart<Sys, const N: usize, const M: usize, const D: usize>(
    name: &str,
    system: &Sys,
    q: &SVector<f64, N>,
) where
    Sys: TrackedSystem<N, M, D>,
{
    let f = frame(system, q);
    let gradients = constraint_gradients(system, q);
    // Orthonormal to rounding (two Gram-Schmidt passes) and tangent: every constraint
    // gradient is orthogonal to every frame vector.
    for (i, a) in f.tangent.iter().enumerate() {
        for (j, b) in f.tangent.iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert_relative_eq!(a.dot(b), expected, epsilon = 1e-14);
        }
        for g in &gradients {
            assert!(
                g.dot(a).abs() <= 1e-13 * g.norm(),
                "{name}: frame not tangent"
            );
        }
    }
    // local(retract(e)) = e exactly (to rounding), for errors up to 0.05.
    let e = SVector::<f64, D>::from_fn(|i, _| 0.05 * (0.7 - 0.3 * i as f64));
    let q2 = retract(system, q, &e).unwrap();
    system.check(&q2, 1e-13).unwrap();
    assert_relative_eq!(local(system, q, &q2), e, epsilon = 1e-14);
    // retract(local(q')) = q' for a point of Q near q.
    let back = retract(system, q, &local(system, q, &q2)).unwrap();
    assert_relative_eq!(back, q2, epsilon = 1e-13);
    // The frame derivative against central differences of the frame along a tangent
    // direction (step 1e-5: truncation 1e-10, rounding 1e-11).
    let v = f
        .tangent
        .iter()
        .fold(SVector::<f64, N>::zeros(), |acc, t| acc + t * 0.8);
    let (_, dedq) = frame_derivative(system, q, &v);
    let h = 1e-5;
    let fp = frame(system, &(q + v * h));
    let fm = frame(system, &(q - v * h));
    for k in 0..D {
        let fd = (fp.tangent[k] - fm.tangent[k]) / (2.0 * h);
        assert_relative_eq!(dedq.column(k).into_owned(), fd, epsilon = 1e-8);
    }
    // The chart's rows L are the derivative of local(q, .) at q: against central
    // differences of local along each frame vector, the points put back on Q by the
    // system's projection (step 1e-5: truncation 1e-10, rounding 1e-16 / 1e-5 = 1e-11).
    let (rows, rows_dot) = chart_rows_derivative(system, q, &v);
    for (k, t) in f.tangent.iter().enumerate() {
        let plus = system.project(&(q + t * h)).unwrap();
        let minus = system.project(&(q - t * h)).unwrap();
        let fd = (local(system, q, &plus) - local(system, q, &minus)) / (2.0 * h);
        assert_relative_eq!(rows * t, fd, epsilon = 1e-8);
        assert!(
            fd.norm() > 0.5,
            "{name}: chart degenerate along frame vector {k}"
        );
    }
    // dL/dq [v] against central differences of L.
    let (rp, _) = chart_rows_derivative(system, &(q + v * h), &v);
    let (rm, _) = chart_rows_derivative(system, &(q - v * h), &v);
    assert_relative_eq!(rows_dot, (rp - rm) / (2.0 * h), epsilon = 1e-8);
}

#[test]
fn knife_edge_chart_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let q = common::knife_start(name, &surface);
        check_chart(name, &KnifeEdge::new(surface), &q);
    }
}

#[test]
fn disk_chart_on_every_surface() {
    for (name, surface) in common::surfaces() {
        let q = common::disk_start(name, &surface, 1.5, -0.4);
        check_chart(name, &RollingDisk::new(surface, 0.3).unwrap(), &q);
    }
}

#[test]
fn ball_chart_on_every_surface() {
    for (name, surface) in common::ball_surfaces() {
        let q = common::ball_start(name, &surface);
        check_chart(
            name,
            &RollingSphere::new(surface, common::BALL_RADIUS).unwrap(),
            &q,
        );
    }
}

/// The ball's chart is global up to the cut locus of `log` and the frame angle's `pi`:
/// an attitude error of 3 rad and a frame angle of -3 rad come back exactly; beyond, the
/// inverse refuses naming the component.
#[test]
fn ball_chart_large_errors_and_refusals() {
    use chaplygin_control::ControlError;
    for (name, surface) in common::ball_surfaces() {
        let ball = RollingSphere::new(surface.clone(), common::BALL_RADIUS).unwrap();
        let q = common::ball_start(name, &surface);
        let w = nalgebra::Vector3::new(1.0, -2.0, 2.0).normalize() * 3.0;
        let e = SVector::<f64, 6>::from([0.02, -0.01, w.x, w.y, w.z, -3.0]);
        let q2 = retract(&ball, &q, &e).unwrap();
        ball.check(&q2, 1e-13).unwrap();
        // 3 rad of log: its conditioning near pi costs two digits.
        assert_relative_eq!(local(&ball, &q, &q2), e, epsilon = 1e-12);
        for (e, setting) in [
            (
                SVector::<f64, 6>::from([0.0, 0.0, 3.2, 0.0, 0.0, 0.0]),
                "error (attitude)",
            ),
            (
                SVector::<f64, 6>::from([0.0, 0.0, 0.0, 0.0, 0.0, 3.2]),
                "error (frame angle)",
            ),
            (
                SVector::<f64, 6>::from([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
                "error",
            ),
        ] {
            match retract(&ball, &q, &e) {
                Err(ControlError::InvalidSetting { setting: s, .. }) => assert_eq!(s, setting),
                other => panic!("{name}: expected InvalidSetting {setting}, got {other:?}"),
            }
        }
    }
}
