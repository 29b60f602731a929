//! Planning alone and planning plus verification for every planner, on the thesis's worked
//! examples (`chaplygin_planners::thesis`). Issue targets (release, one core): the knife
//! edge on the plane under 1 us to plan; the torus plan with verification under 1 ms; the
//! sphere-on-sphere 10-step plan with its twist solve under 2 ms.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_planners::{
    PlanOptions, VerifyMode, plan_knife_edge, plan_rolling_disk, plan_rolling_sphere, thesis,
};
use criterion::{
    BenchmarkGroup, Criterion, criterion_group, criterion_main, measurement::WallTime,
};
use std::hint::black_box;

/// `name` (planning only) and `name_verified` (with the example's own verification).
fn pair<R>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: String,
    options: &PlanOptions,
    plan: impl Fn(&PlanOptions) -> R,
) {
    let quick = options.with_verify(VerifyMode::None);
    group.bench_function(name.clone(), |b| b.iter(|| plan(black_box(&quick))));
    group.bench_function(format!("{name}_verified"), |b| {
        b.iter(|| plan(black_box(options)))
    });
}

fn planners(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    for e in thesis::knife_edge().unwrap_or_else(|err| unreachable!("{err}")) {
        pair(
            &mut group,
            format!("knife_edge_{}", e.number),
            &e.options,
            |o| plan_knife_edge(&e.surface, &e.start, &e.goal, &e.timing, o),
        );
    }
    for e in thesis::rolling_disk().unwrap_or_else(|err| unreachable!("{err}")) {
        let r = e
            .radius
            .unwrap_or_else(|| unreachable!("disk examples have a radius"));
        pair(
            &mut group,
            format!("rolling_disk_{}", e.number),
            &e.options,
            |o| plan_rolling_disk(&e.surface, r, &e.start, &e.goal, &e.timing, o),
        );
    }
    for e in thesis::rolling_sphere().unwrap_or_else(|err| unreachable!("{err}")) {
        let r = e
            .radius
            .unwrap_or_else(|| unreachable!("ball examples have a radius"));
        pair(
            &mut group,
            format!("rolling_sphere_{}", e.number),
            &e.options,
            |o| plan_rolling_sphere(&e.surface, r, &e.start, &e.goal, &e.timing, o),
        );
    }
    group.finish();
}

criterion_group!(benches, planners);
criterion_main!(benches);
