//! One integrator step of each method, and the T = 1000 torus run of
//! `chaplygin_integrator::reference::torus_knife_edge` (the drift test's problem).

// criterion_group! generates undocumented functions; indices are into the fixed
// reference problems, where a bad one is a bug that fails the bench.
#![allow(clippy::indexing_slicing, missing_docs)]

use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver, rk4_step};
use chaplygin_integrator::reference::torus_knife_edge;
use chaplygin_integrator::{IntegratorConfig, Method, simulate};
use chaplygin_systems::ControlAffine;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn one_step(c: &mut Criterion) {
    let r = torus_knife_edge(1.0).unwrap_or_else(|e| unreachable!("{e}"));
    let u = r.segments[0].controls;
    let mut f = |_t: f64, q: &nalgebra::SVector<f64, 6>| r.system.velocity(q, &u);
    let mut group = c.benchmark_group("one_step_knife_edge_torus");
    group.bench_function("rk4", |b| {
        b.iter(|| rk4_step(&mut f, 0.0, black_box(&r.start), 0.01))
    });
    for scheme in [AdaptiveScheme::Dopri5, AdaptiveScheme::Dop853] {
        let options = AdaptiveOptions::new(scheme, 1e-12, 1e-12);
        group.bench_function(scheme.name(), |b| {
            b.iter_batched(
                || {
                    let f = |_t: f64, q: &nalgebra::SVector<f64, 6>| r.system.velocity(q, &u);
                    AdaptiveSolver::new(scheme, f, 0.0, r.start, options)
                        .unwrap_or_else(|e| unreachable!("{e}"))
                },
                |mut solver| solver.step_fixed(black_box(0.05)),
                criterion::BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

fn torus_run(c: &mut Criterion) {
    let r = torus_knife_edge(1000.0).unwrap_or_else(|e| unreachable!("{e}"));
    let mut group = c.benchmark_group("torus_T1000");
    group.sample_size(20);
    for (name, config) in [
        ("dop853_1e-12_projected", IntegratorConfig::default()),
        (
            "dopri5_1e-12_projected",
            IntegratorConfig::default().with_method(Method::Dopri5),
        ),
        (
            "rk4_dt0.01_projected",
            IntegratorConfig::default().with_method(Method::Rk4 { dt: 0.01 }),
        ),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| simulate(&r.system, black_box(&r.start), &r.segments, &config, None))
        });
    }
    group.finish();
}

criterion_group!(benches, one_step, torus_run);
criterion_main!(benches);
