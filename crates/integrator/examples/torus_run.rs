//! The performance run of docs/integrator.md: the knife edge on the torus R = 5, r = 2,
//! V = 1, omega = 0.3 for T = 1000, with DOP853 at rtol = atol = 1e-12 and projection.
//!
//! `cargo run --release -p chaplygin-integrator --example torus_run`

#![allow(clippy::print_stdout)] // an example reports on stdout

use chaplygin_geometry::Torus;
use chaplygin_integrator::reference::torus_knife_edge;
use chaplygin_integrator::{IntegratorConfig, Method, Segment, Trajectory, simulate};
use chaplygin_systems::KnifeEdge;
use std::time::Instant;

fn run(
    knife: &KnifeEdge<Torus>,
    q0: &nalgebra::SVector<f64, 6>,
    segments: &[Segment<2>],
    config: &IntegratorConfig,
) -> Result<(Trajectory<6>, f64), chaplygin_integrator::IntegratorError> {
    // Best of several repetitions: the figure is the cost of the run, not of a cold cache.
    let mut best = f64::INFINITY;
    let mut traj = simulate(knife, q0, segments, config, None)?;
    for _ in 0..20 {
        let start = Instant::now();
        traj = simulate(knife, q0, segments, config, None)?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok((traj, best))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The shared reference problem (also the criterion bench's and the drift test's).
    let reference = torus_knife_edge(1000.0)?;
    let (knife, q0, segments) = (reference.system, reference.start, reference.segments);
    for (label, config) in [
        ("DOP853 1e-12, projection", IntegratorConfig::default()),
        (
            "DOP853 1e-12, no projection",
            IntegratorConfig::default().with_project(false),
        ),
        (
            "DOPRI5 1e-12, projection",
            IntegratorConfig::default().with_method(Method::Dopri5),
        ),
        (
            "RK4 dt=0.01, projection",
            IntegratorConfig::default().with_method(Method::Rk4 { dt: 0.01 }),
        ),
        (
            "RK4 dt=0.01, no projection",
            IntegratorConfig::default()
                .with_method(Method::Rk4 { dt: 0.01 })
                .with_project(false),
        ),
    ] {
        let (traj, seconds) = match run(&knife, &q0, &segments, &config) {
            Ok(result) => result,
            Err(e) => {
                println!("{label:30} failed: {e}");
                continue;
            }
        };
        println!(
            "{label:30} {:8.3} ms  steps {:6}  rejected {:4}  evals {:7}  max residual {:.2e} (surface {:.2e}, unit {:.2e}, tangent {:.2e})",
            seconds * 1e3,
            traj.steps,
            traj.rejected_steps,
            traj.evaluations,
            traj.max_residuals.max(),
            traj.max_residuals.surface,
            traj.max_residuals.unit.unwrap_or(0.0),
            traj.max_residuals.tangent.unwrap_or(0.0),
        );
    }
    // Accuracy of the headline run: against DOP853 at 1e-13 (both projected).
    let a = simulate(&knife, &q0, &segments, &IntegratorConfig::default(), None)?;
    let tight = IntegratorConfig::default()
        .with_rtol(1e-13)
        .with_atol(1e-13);
    let b = simulate(&knife, &q0, &segments, &tight, None)?;
    println!(
        "final state at 1e-12 vs 1e-13: max difference {:.2e}",
        (a.final_state - b.final_state).amax()
    );
    Ok(())
}
