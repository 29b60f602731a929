//! Convergence orders on the knife edge on the torus R = 5, r = 2 (no closed form):
//! RK4 shows order 4 and DOPRI5 order 5 against DOP853 references.
//!
//! DOPRI5's principal error coefficient is small by design, so its h^6 term dominates
//! down to h ~ 0.05 here (measured slope ~5.9 over h in [0.05, 0.4]); the asymptotic
//! order 5 shows for h <= 0.05, where the errors (3e-10 .. 3e-12) approach the ~1e-12
//! global error of DOP853 at rtol = atol = 1e-13. DOPRI5 is therefore measured against
//! DOP853 with fixed steps h = 0.004 (error ~3e-14, checked against h = 0.002), which is
//! itself checked against the adaptive 1e-13 run.

#![allow(clippy::indexing_slicing, clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use chaplygin_geometry::Torus;
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
use chaplygin_integrator::reference::torus_knife_edge;
use chaplygin_integrator::{IntegratorConfig, Method, Segment, simulate};
use chaplygin_systems::{ControlAffine, KnifeEdge};
use nalgebra::{SVector, Vector2};

const T: f64 = 10.0;

fn setup() -> (KnifeEdge<Torus>, SVector<f64, 6>, Vector2<f64>) {
    let r = torus_knife_edge(T).unwrap();
    (r.system, r.start, r.segments[0].controls)
}

fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// Every method integrates the same ambient ODE without projection, so the errors are
/// the methods' own.
fn reference() -> SVector<f64, 6> {
    let (knife, q0, u) = setup();
    let config = IntegratorConfig::default()
        .with_method(Method::Dop853)
        .with_rtol(1e-13)
        .with_atol(1e-13)
        .with_project(false);
    simulate(&knife, &q0, &[Segment::new(T, u)], &config, None)
        .unwrap()
        .final_state
}

#[test]
fn rk4_has_order_4_on_the_torus() {
    let (knife, q0, u) = setup();
    let reference = reference();
    let points: Vec<_> = [0.2, 0.1, 0.05, 0.025]
        .iter()
        .map(|&dt| {
            let config = IntegratorConfig::default()
                .with_method(Method::Rk4 { dt })
                .with_project(false);
            let traj = simulate(&knife, &q0, &[Segment::new(T, u)], &config, None).unwrap();
            (dt, (traj.final_state - reference).amax())
        })
        .collect();
    let p = slope(&points);
    println!("fitted order {p}: {points:?}");
    // The smallest error (~1e-7) is 10^5 above the reference's (~1e-12), so the fit sees
    // RK4 alone; 0.15 allows for the pre-asymptotic h^5 term at dt = 0.2.
    assert!((p - 4.0).abs() < 0.15, "RK4 order {p}: {points:?}");
}

/// `scheme` with fixed steps `h` over `[0, T]` (no error control).
fn fixed(scheme: AdaptiveScheme, h: f64) -> SVector<f64, 6> {
    let (knife, q0, u) = setup();
    let f = |_t: f64, y: &SVector<f64, 6>| knife.velocity(y, &u);
    let options = AdaptiveOptions::new(scheme, 1e-3, 1e-3);
    let mut s = AdaptiveSolver::new(scheme, f, 0.0, q0, options).unwrap();
    for _ in 0..(T / h).round() as usize {
        s.step_fixed(h).unwrap();
    }
    *s.y()
}

#[test]
fn dop853_references_agree() {
    let fine = fixed(AdaptiveScheme::Dop853, 0.004);
    // Order 8: halving the step changes the result by ~1e-14 (rounding of 2500 steps).
    assert!((fine - fixed(AdaptiveScheme::Dop853, 0.002)).amax() < 1e-13);
    // The adaptive run at 1e-13 is within its tolerance-proportional global error
    // (measured 1.1e-12).
    assert!((fine - reference()).amax() < 3e-12);
}

#[test]
fn dopri5_has_order_5_on_the_torus() {
    let reference = fixed(AdaptiveScheme::Dop853, 0.004);
    let points: Vec<_> = [0.05, 0.04, 0.025, 0.02]
        .iter()
        .map(|&h| (h, (fixed(AdaptiveScheme::Dopri5, h) - reference).amax()))
        .collect();
    let p = slope(&points);
    println!("fitted order {p}: {points:?}");
    // The smallest error (~3e-12) is 100x the reference's; 0.2 for the fit (measured
    // ~5.1: the h^6 term still contributes a little at h = 0.05).
    assert!((p - 5.0).abs() < 0.2, "DOPRI5 order {p}: {points:?}");
}
