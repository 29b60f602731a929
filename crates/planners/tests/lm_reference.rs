#![allow(clippy::print_stdout)] // the measurements are the point of this test
//! Levenberg-Marquardt iteration counts on the reference problems of the `general`
//! benches (`docs/performance.md`, "Levenberg-Marquardt"); run with `--nocapture` to
//! see them. Asserts convergence only: the counts are measurements, not contracts.

use chaplygin_geometry::{Ellipsoid, FormulaSurface, Torus, so3};
use chaplygin_planners::general::{GeneralOptions, rolling_sphere};
use chaplygin_planners::geodesic::{GeodesicOptions, solve_geodesic};
use chaplygin_planners::{PlanOptions, Timing, VerifyMode};
use chaplygin_systems::RollingSphereState;
use nalgebra::Vector3;

fn ellipsoid() -> Ellipsoid {
    Ellipsoid::new([2.0, 1.5, 1.0]).unwrap_or_else(|e| unreachable!("{e}"))
}

fn ellipsoid_point(th: f64, ph: f64) -> Vector3<f64> {
    Vector3::new(
        2.0 * th.sin() * ph.cos(),
        1.5 * th.sin() * ph.sin(),
        th.cos(),
    )
}

#[test]
fn reference_problem_iterations() {
    let options = GeodesicOptions::default();
    let e = ellipsoid();
    let (a, b) = (ellipsoid_point(0.6, 0.3), ellipsoid_point(2.2, 2.4));
    let torus = Torus::new(5.0, 2.0).unwrap_or_else(|e| unreachable!("{e}"));
    let tp = |u: f64, v: f64| {
        Vector3::new(
            (5.0 + 2.0 * v.cos()) * u.cos(),
            (5.0 + 2.0 * v.cos()) * u.sin(),
            2.0 * v.sin(),
        )
    };
    let graph =
        FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap_or_else(|e| unreachable!("{e}"));
    let gp = |x: f64, y: f64| Vector3::new(x, y, 0.3 * x.sin() * y.cos());
    let runs = [
        ("ellipsoid", solve_geodesic(&e, &a, &b, &options)),
        (
            "torus",
            solve_geodesic(&torus, &tp(0.0, 2.0), &tp(2.5, -1.0), &options),
        ),
        (
            "formula_graph",
            solve_geodesic(&graph, &gp(-2.0, 1.0), &gp(2.5, -1.5), &options),
        ),
    ];
    for (name, run) in runs {
        let g = run.unwrap_or_else(|err| panic!("{name}: {err}"));
        println!(
            "geodesic {name}: length {:.12}, {} LM iterations over all starts, {} converged, residual {:.2e}",
            g.length, g.iterations, g.converged_starts, g.residual
        );
    }
    let bs = RollingSphereState::with_default_frame(&e, a, so3::exp(&Vector3::new(0.3, -1.0, 2.0)));
    let bg = RollingSphereState::with_default_frame(&e, b, so3::exp(&Vector3::new(-1.2, 0.4, 0.7)));
    let plan = rolling_sphere(
        &e,
        0.3,
        &bs,
        &bg,
        &Timing::StepDuration(1.0),
        &PlanOptions::default().with_verify(VerifyMode::None),
        &GeneralOptions::default(),
    )
    .unwrap_or_else(|err| panic!("ball: {err}"));
    let solve = plan.solve.unwrap_or_else(|| panic!("ball: no solve"));
    println!(
        "ball ellipsoid r_s = 0.3: {} LM iterations ({}), residual {:.2e} from {:.2e}",
        solve.iterations, solve.guess, solve.residual, solve.initial_residual
    );
    // Seeded spread: 12 pairs on the ellipsoid.
    let mut total = 0;
    for k in 0..12 {
        let t = f64::from(k);
        let (p, q) = (
            ellipsoid_point(0.3 + 0.2 * t, 0.5 * t),
            ellipsoid_point(2.5 - 0.15 * t, 1.0 + 0.4 * t),
        );
        let s = RollingSphereState::with_default_frame(
            &e,
            p,
            so3::exp(&Vector3::new(0.1 * t, 0.5, -0.3)),
        );
        let g = RollingSphereState::with_default_frame(
            &e,
            q,
            so3::exp(&Vector3::new(-0.4, 0.2 * t, 0.9)),
        );
        let plan = rolling_sphere(
            &e,
            0.05 + 0.03 * t,
            &s,
            &g,
            &Timing::StepDuration(1.0),
            &PlanOptions::default().with_verify(VerifyMode::None),
            &GeneralOptions::default(),
        )
        .unwrap_or_else(|err| panic!("ball pair {k}: {err}"));
        let used = plan.solve.map_or(0, |s| s.iterations);
        total += used;
        println!(
            "ball pair {k}: {used} LM iterations, geodesic {} iterations",
            plan.geodesic.iterations
        );
    }
    println!("ball pairs: {total} LM iterations in all");
}
