//! The low-level integrators on known solutions: orders of the steps and of the dense
//! output, error control, landing on the end time, sampling.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_integrator::ode::{
    AdaptiveOptions, AdaptiveScheme, AdaptiveSolver, rk4_step, solve_adaptive, solve_rk4,
};
use nalgebra::SVector;

/// y1 = tan t (Riccati, nonlinear), y2 = exp(sin t) (non-autonomous).
fn field(t: f64, y: &SVector<f64, 2>) -> SVector<f64, 2> {
    SVector::from([1.0 + y[0] * y[0], y[1] * t.cos()])
}

fn exact(t: f64) -> SVector<f64, 2> {
    SVector::from([t.tan(), t.sin().exp()])
}

/// Least-squares slope of log(err) against log(h).
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn fixed_step_error(scheme: AdaptiveScheme, h: f64, t_end: f64) -> f64 {
    let options = AdaptiveOptions::new(scheme, 1e-3, 1e-3);
    let mut s = AdaptiveSolver::new(scheme, field, 0.0, exact(0.0), options).unwrap();
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        s.step_fixed(h).unwrap();
    }
    (s.y() - exact(t_end)).amax()
}

#[test]
fn global_orders_of_the_embedded_pairs() {
    // Step sizes chosen so that the errors stay above rounding (>= 1e-12). The fitted
    // slope must reach the order (less 0.3 for the fit): a wrong coefficient drops it to
    // at most order - 1. It may exceed it: DOPRI5's principal error coefficient is small
    // by design, so on this problem the h^6 term still dominates (measured slope ~6.1);
    // the exact-order fits are on the torus in `convergence.rs`.
    let d5: Vec<_> = [0.1, 0.05, 0.025, 0.0125]
        .iter()
        .map(|&h| (h, fixed_step_error(AdaptiveScheme::Dopri5, h, 1.2)))
        .collect();
    let p5 = slope(&d5);
    assert!(p5 > 4.7, "DOPRI5 order {p5}: {d5:?}");
    let d8: Vec<_> = [0.12, 0.08, 0.06, 0.04]
        .iter()
        .map(|&h| (h, fixed_step_error(AdaptiveScheme::Dop853, h, 1.2)))
        .collect();
    let p8 = slope(&d8);
    assert!(p8 > 7.7, "DOP853 order {p8}: {d8:?}");
}

#[test]
fn rk4_global_order() {
    let points: Vec<_> = [0.1, 0.05, 0.025, 0.0125]
        .iter()
        .map(|&h| {
            let sol = solve_rk4(field, 0.0, exact(0.0), 1.2, h, 1_000, None).unwrap();
            (h, (sol.y - exact(1.2)).amax())
        })
        .collect();
    let p = slope(&points);
    // Within 0.2 of 4 (see above).
    assert!((p - 4.0).abs() < 0.2, "RK4 order {p}: {points:?}");
}

/// Local error of the dense output at `theta` inside one step of `h` from the exact
/// initial value.
fn dense_error(scheme: AdaptiveScheme, h: f64, theta: f64) -> f64 {
    let t0 = 0.3;
    let options = AdaptiveOptions::new(scheme, 1e-3, 1e-3);
    let mut s = AdaptiveSolver::new(scheme, field, t0, exact(t0), options).unwrap();
    s.step_fixed(h).unwrap();
    let t = t0 + theta * h;
    (s.dense_output().eval(t) - exact(t)).amax()
}

#[test]
fn dense_output_orders() {
    // An interpolant of order q has local error O(h^(q+1)): slope >= 5 for DOPRI5
    // (order 4), >= 8 for DOP853 (order 7), less 0.3 for the fit; a wrong dense
    // coefficient drops the slope by at least 1. Above the bound is expected: the step's
    // own local error O(h^(p+1)) and higher interpolation terms still weigh in at steps
    // large enough to stay clear of rounding (measured ~5.1 and ~8.8).
    for theta in [0.3, 0.5, 0.8] {
        let d5: Vec<_> = [0.2, 0.1, 0.05, 0.025]
            .iter()
            .map(|&h| (h, dense_error(AdaptiveScheme::Dopri5, h, theta)))
            .collect();
        let p5 = slope(&d5);
        assert!(p5 > 4.7, "DOPRI5 dense order+1 {p5} at {theta}: {d5:?}");
        let d8: Vec<_> = [0.2, 0.15, 0.1, 0.075]
            .iter()
            .map(|&h| (h, dense_error(AdaptiveScheme::Dop853, h, theta)))
            .collect();
        let p8 = slope(&d8);
        assert!(p8 > 7.7, "DOP853 dense order+1 {p8} at {theta}: {d8:?}");
    }
}

#[test]
fn dense_output_matches_the_step_end_points() {
    for scheme in [AdaptiveScheme::Dopri5, AdaptiveScheme::Dop853] {
        let options = AdaptiveOptions::new(scheme, 1e-3, 1e-3);
        let mut s = AdaptiveSolver::new(scheme, field, 0.0, exact(0.0), options).unwrap();
        let y0 = *s.y();
        s.step_fixed(0.1).unwrap();
        let d = s.dense_output();
        // The interpolant reproduces both ends to rounding (|y| ~ 1).
        assert_relative_eq!(d.eval(0.0), y0, epsilon = 1e-15);
        assert_relative_eq!(d.eval(0.1), *s.y(), epsilon = 1e-15);
    }
}

#[test]
fn adaptive_error_follows_the_tolerance() {
    for scheme in [AdaptiveScheme::Dopri5, AdaptiveScheme::Dop853] {
        let mut last = f64::INFINITY;
        for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
            let options = AdaptiveOptions::new(scheme, tol, tol);
            let sol = solve_adaptive(scheme, field, 0.0, exact(0.0), 1.2, &options, None).unwrap();
            let err = (sol.y - exact(1.2)).amax();
            // Hairer's local control keeps the global error within a modest multiple of
            // tol on this short non-stiff run (tan grows to 2.6: factor <= 100 allowed),
            // and tightening the tolerance never makes it worse.
            assert!(err < 100.0 * tol, "{scheme:?} tol {tol}: err {err}");
            assert!(err < last, "{scheme:?} tol {tol}: err {err} !< {last}");
            last = err;
            assert_eq!(sol.t, 1.2);
        }
    }
}

#[test]
fn samples_come_from_dense_output_without_shortening_steps() {
    let options = AdaptiveOptions::new(AdaptiveScheme::Dop853, 1e-12, 1e-12);
    let plain = solve_adaptive(
        AdaptiveScheme::Dop853,
        field,
        0.0,
        exact(0.0),
        1.2,
        &options,
        None,
    )
    .unwrap();
    let sampled = solve_adaptive(
        AdaptiveScheme::Dop853,
        field,
        0.0,
        exact(0.0),
        1.2,
        &options,
        Some(0.01),
    )
    .unwrap();
    // Same steps whether or not 121 samples are asked for.
    assert_eq!(plain.stats.steps, sampled.stats.steps);
    assert_eq!(plain.y, sampled.y);
    assert_eq!(sampled.samples.len(), 121);
    for (t, y) in &sampled.samples {
        // The order-7 interpolant is as accurate as the steps (global error ~1e-12 here;
        // 1e-10 relative allows for tan's growth).
        assert_relative_eq!(*y, exact(*t), max_relative = 1e-10);
    }
}

#[test]
fn rk4_step_is_exact_on_cubics() {
    // y' = 3 t^2 + 2 t: RK4 integrates polynomials of degree <= 3 in t exactly (Simpson).
    let mut f = |t: f64, _y: &SVector<f64, 1>| SVector::from([3.0 * t * t + 2.0 * t]);
    let y = rk4_step(&mut f, 1.0, &SVector::from([2.0]), 0.5);
    let exact = 2.0 + (1.5f64.powi(3) + 1.5 * 1.5) - (1.0 + 1.0);
    assert_relative_eq!(y[0], exact, epsilon = 1e-14);
}
