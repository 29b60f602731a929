//! Planning alone and planning plus verification for every planner, on the thesis's worked
//! examples (`chaplygin_planners::thesis`). Issue targets (release, one core): the knife
//! edge on the plane under 1 us to plan; the torus plan with verification under 1 ms; the
//! sphere-on-sphere 10-step plan with its twist solve under 2 ms.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_planners::{
    PlanOptions, VerifyMode, plan_knife_edge, plan_rolling_disk, plan_rolling_sphere, thesis,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn unverified(options: &PlanOptions) -> PlanOptions {
    PlanOptions {
        verify: VerifyMode::None,
        ..*options
    }
}

fn planners(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    for e in thesis::knife_edge().unwrap_or_else(|err| unreachable!("{err}")) {
        let quick = unverified(&e.options);
        group.bench_function(format!("knife_edge_{}", e.number), |b| {
            b.iter(|| plan_knife_edge(&e.surface, black_box(&e.start), &e.goal, &e.timing, &quick))
        });
        group.bench_function(format!("knife_edge_{}_verified", e.number), |b| {
            b.iter(|| {
                plan_knife_edge(
                    &e.surface,
                    black_box(&e.start),
                    &e.goal,
                    &e.timing,
                    &e.options,
                )
            })
        });
    }
    for e in thesis::rolling_disk().unwrap_or_else(|err| unreachable!("{err}")) {
        let (r, quick) = (e.radius.unwrap_or(0.2), unverified(&e.options));
        group.bench_function(format!("rolling_disk_{}", e.number), |b| {
            b.iter(|| {
                plan_rolling_disk(
                    &e.surface,
                    r,
                    black_box(&e.start),
                    &e.goal,
                    &e.timing,
                    &quick,
                )
            })
        });
        group.bench_function(format!("rolling_disk_{}_verified", e.number), |b| {
            b.iter(|| {
                plan_rolling_disk(
                    &e.surface,
                    r,
                    black_box(&e.start),
                    &e.goal,
                    &e.timing,
                    &e.options,
                )
            })
        });
    }
    for e in thesis::rolling_sphere().unwrap_or_else(|err| unreachable!("{err}")) {
        let (r, quick) = (e.radius.unwrap_or(2.0), unverified(&e.options));
        group.bench_function(format!("rolling_sphere_{}", e.number), |b| {
            b.iter(|| {
                plan_rolling_sphere(
                    &e.surface,
                    r,
                    black_box(&e.start),
                    &e.goal,
                    &e.timing,
                    &quick,
                )
            })
        });
        group.bench_function(format!("rolling_sphere_{}_verified", e.number), |b| {
            b.iter(|| {
                plan_rolling_sphere(
                    &e.surface,
                    r,
                    black_box(&e.start),
                    &e.goal,
                    &e.timing,
                    &e.options,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, planners);
criterion_main!(benches);
