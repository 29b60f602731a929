//! The basin of the geometric tracker on curved surfaces: for each surface and initial
//! error size, the worst final-to-initial error ratio over 12 fixed directions at the
//! horizon `T = 12` (knife edge, circle `V = 1`, `omega = 0.5`, period 0.01). Printed as
//! a table for docs/control.md (`cargo bench -p chaplygin-control --bench basin`).

#![allow(clippy::print_stdout, missing_docs)] // a measurement that prints its table

use chaplygin_control::chart::retract;
use chaplygin_control::{
    ClosedLoopOptions, GeometricTracker, KanayamaGains, Reference, simulate_closed_loop,
};
use chaplygin_geometry::{AnySurface, FormulaSurface, Sphere, Torus};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge};
use nalgebra::{SVector, Vector2, Vector3};

fn main() {
    let surfaces: Vec<(&str, AnySurface, Vector3<f64>)> = vec![
        (
            "sphere",
            Sphere::centered(1.0)
                .map(Into::into)
                .unwrap_or_else(|e| unreachable!("{e}")),
            Vector3::new(0.6, 0.3, 0.6),
        ),
        (
            "torus",
            Torus::new(2.0, 0.7)
                .map(Into::into)
                .unwrap_or_else(|e| unreachable!("{e}")),
            Vector3::new(2.5, 0.3, 0.3),
        ),
        (
            "formula",
            FormulaSurface::new("x1^2 + 2*x2^2 + x3^2 + 0.2*x1^2*x3^2 - 1")
                .map(Into::into)
                .unwrap_or_else(|e| unreachable!("{e}")),
            Vector3::new(0.6, 0.3, 0.6),
        ),
    ];
    let horizon = 12.0;
    println!("| surface | |e0| | worst |e(T)|/|e0| | runs failed | no start (chart) |");
    println!("|---|---|---|---|---|");
    for (name, surface, x) in surfaces {
        let knife = KnifeEdge::new(surface);
        let mut guess = SVector::<f64, 6>::zeros();
        guess.fixed_rows_mut::<3>(0).copy_from(&x);
        guess
            .fixed_rows_mut::<3>(3)
            .copy_from(&Vector3::new(0.2, 1.0, 0.1));
        let Ok(q0) = knife.project(&guess) else {
            continue;
        };
        let Ok(reference) = Reference::from_segments(
            &knife,
            &q0,
            &[Segment::new(horizon, Vector2::new(1.0, 0.5))],
            &IntegratorConfig::default(),
            1e-2,
        ) else {
            continue;
        };
        for size in [0.01, 0.1, 0.3, 0.6, 1.0] {
            let mut worst = 0.0f64;
            let mut failures = 0;
            let mut no_start = 0;
            for k in 0..12 {
                // Fixed directions spread over the unit sphere of error coordinates.
                let a = f64::from(k) * 2.399_963;
                let z = 1.0 - (2.0 * f64::from(k) + 1.0) / 12.0;
                let r = (1.0 - z * z).sqrt();
                let e0 = Vector3::new(r * a.cos(), r * a.sin(), z) * size;
                let Ok(start) = retract(&knife, &q0, &e0) else {
                    no_start += 1;
                    continue;
                };
                let run = {
                    let tracker =
                        GeometricTracker::new(reference.clone(), KanayamaGains::default());
                    tracker.and_then(|mut tracker| {
                        simulate_closed_loop(
                            &knife,
                            &mut tracker,
                            &reference,
                            &start,
                            &ClosedLoopOptions::new(0.01, horizon),
                        )
                    })
                };
                match run {
                    Ok(run) => worst = worst.max(run.final_error() / size),
                    Err(_) => failures += 1,
                }
            }
            println!("| {name} | {size} | {worst:.1e} | {failures} | {no_start} |");
        }
    }
}
