//! The error chart: orthonormal, tangent, smooth, and `local` / `retract` inverse to each
//! other, for the knife edge and the disk on every test surface.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // a failed unwrap is a failed test

mod common;

use approx::assert_relative_eq;
use chaplygin_control::TrackedSystem;
use chaplygin_control::chart::{constraint_gradients, frame, frame_derivative, local, retract};
use chaplygin_systems::{KnifeEdge, RollingDisk};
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
