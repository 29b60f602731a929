//! `A(t)`, `B(t)` of the error dynamics against finite differences of the integrated
//! nonlinear system, for the knife edge and the disk on every test surface, and for the ball on those and
//! the ellipsoid.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // a failed unwrap is a failed test

mod common;

use approx::assert_relative_eq;
use chaplygin_control::chart::{local, retract};
use chaplygin_control::{Reference, TrackedSystem, linearise};
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, solve_adaptive};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{KnifeEdge, RollingDisk, RollingSphere};
use nalgebra::{SMatrix, SVector, Vector2};

/// The transition `Phi(tau)` and the control map `Gamma(tau) = int Phi(tau, s) B(s) ds`
/// of the linearisation (`K = D (D + M)` entries), integrated along the reference.
fn linear_maps<Sys, const N: usize, const M: usize, const D: usize, const K: usize>(
    reference: &Reference<Sys, N, M>,
    tau: f64,
) -> (SMatrix<f64, D, D>, SMatrix<f64, D, M>)
where
    Sys: TrackedSystem<N, M, D>,
{
    let mut y0 = SVector::<f64, K>::zeros();
    for i in 0..D {
        y0[i * D + i] = 1.0;
    }
    let f = |t: f64, y: &SVector<f64, K>| {
        let (q, u) = reference.at(t).unwrap();
        let lin = linearise(reference.system(), &q, &u);
        let phi = SMatrix::<f64, D, D>::from_column_slice(&y.as_slice()[..D * D]);
        let gamma = SMatrix::<f64, D, M>::from_column_slice(&y.as_slice()[D * D..]);
        let mut out = SVector::<f64, K>::zeros();
        out.as_mut_slice()[..D * D].copy_from_slice((lin.a * phi).as_slice());
        out.as_mut_slice()[D * D..].copy_from_slice((lin.a * gamma + lin.b).as_slice());
        out
    };
    let options = AdaptiveOptions::new(AdaptiveScheme::Dop853, 1e-11, 1e-13);
    let y = solve_adaptive(AdaptiveScheme::Dop853, f, 0.0, y0, tau, &options, None)
        .unwrap()
        .y;
    (
        SMatrix::from_column_slice(&y.as_slice()[..D * D]),
        SMatrix::from_column_slice(&y.as_slice()[D * D..]),
    )
}

fn check<Sys, const N: usize, const M: usize, const D: usize, const K: usize>(
    name: &str,
    system: &Sys,
    q0: &SVector<f64, N>,
    u: SVector<f64, M>,
) where
    Sys: TrackedSystem<N, M, D>,
{
    let tau = 0.6;
    let config = IntegratorConfig::default();
    let reference =
        Reference::from_segments(system, q0, &[Segment::new(tau, u)], &config, 5e-3).unwrap();
    let (phi, gamma) = linear_maps::<Sys, N, M, D, K>(&reference, tau);
    let (q_end, _) = reference.at(tau).unwrap();
    let flow = |q: &SVector<f64, N>, u: SVector<f64, M>| {
        let end = simulate(system, q, &[Segment::new(tau, u)], &config, None)
            .unwrap()
            .final_state;
        local(system, &q_end, &end)
    };
    // Central differences with step 1e-4: truncation ~1e-8 (second derivatives of order
    // 1), integration error 1e-12 / 1e-4 = 1e-8; 1e-6 leaves a margin of 100.
    let h = 1e-4;
    for j in 0..D {
        let mut e = SVector::<f64, D>::zeros();
        e[j] = h;
        let plus = flow(&retract(system, q0, &e).unwrap(), u);
        let minus = flow(&retract(system, q0, &-e).unwrap(), u);
        let fd = (plus - minus) / (2.0 * h);
        assert_relative_eq!(phi.column(j).into_owned(), fd, epsilon = 1e-6);
        assert!(fd.norm() > 0.1, "{name}: degenerate column {j}");
    }
    for j in 0..M {
        let mut du = SVector::<f64, M>::zeros();
        du[j] = h;
        let fd = (flow(q0, u + du) - flow(q0, u - du)) / (2.0 * h);
        assert_relative_eq!(gamma.column(j).into_owned(), fd, epsilon = 1e-6);
    }
}

#[test]
fn knife_edge_linearisation_matches_finite_differences() {
    for (name, surface) in common::surfaces() {
        let q0 = common::knife_start(name, &surface);
        check::<_, 6, 2, 3, 15>(name, &KnifeEdge::new(surface), &q0, Vector2::new(0.9, 0.7));
    }
}

#[test]
fn disk_linearisation_matches_finite_differences() {
    for (name, surface) in common::surfaces() {
        let q0 = common::disk_start(name, &surface, 2.0, 0.5);
        let disk = RollingDisk::new(surface, 0.3).unwrap();
        check::<_, 8, 2, 5, 35>(name, &disk, &q0, Vector2::new(0.3, -0.2));
    }
}

#[test]
fn ball_linearisation_matches_finite_differences() {
    for (name, surface) in common::ball_surfaces() {
        let q0 = common::ball_start(name, &surface);
        let ball = RollingSphere::new(surface, common::BALL_RADIUS).unwrap();
        check::<_, 18, 2, 6, 48>(name, &ball, &q0, Vector2::new(0.8, -1.1));
    }
}
