//! Planning alone and planning plus verification for every planner, on the thesis's worked
//! examples (`chaplygin_planners::thesis`). Issue targets (release, one core): the knife
//! edge on the plane under 1 us to plan; the torus plan with verification under 1 ms; the
//! sphere-on-sphere 10-step plan with its twist solve under 2 ms. The dynamic extensions:
//! Examples 3.4.2 and 5.4.2 rest to rest (`any::plan`, acceleration bound 1): the
//! kinematic plan and its time scaling, with the verification by the closed forms.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_planners::any::{self, Endpoints};
use chaplygin_planners::{
    PlanOptions, VerifyMode, plan_knife_edge, plan_rolling_disk, plan_rolling_sphere, thesis,
};
use chaplygin_systems::{KnifeEdgeDynamicState, RollingSphereDynamicState};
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

/// The acceleration bound of the rest-to-rest benches.
const MAX_ACCEL: f64 = 1.0;

fn dynamic(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_rest_to_rest");
    let [k342, ..] = thesis::knife_edge().unwrap_or_else(|err| unreachable!("{err}"));
    let rest = |s: &chaplygin_systems::KnifeEdgeState| KnifeEdgeDynamicState {
        x: s.x,
        heading: s.heading,
        speed: 0.0,
        turn_rate: 0.0,
    };
    let knife = Endpoints::KnifeEdgeDynamic {
        max_accel: MAX_ACCEL,
        start: rest(&k342.start),
        goal: rest(&k342.goal),
    };
    pair(
        &mut group,
        "knife_edge_dynamic_3.4.2".to_owned(),
        &k342.options,
        |o| any::plan(&k342.surface, &knife, &k342.timing, o),
    );
    let [_, b542] = thesis::rolling_sphere().unwrap_or_else(|err| unreachable!("{err}"));
    let ball_rest = |s: &chaplygin_systems::RollingSphereState| RollingSphereDynamicState {
        x: s.x,
        attitude: s.attitude,
        gamma: s.gamma,
        sigma: s.sigma,
        omega1: 0.0,
        omega2: 0.0,
    };
    let ball = Endpoints::RollingSphereDynamic {
        ball_radius: b542
            .radius
            .unwrap_or_else(|| unreachable!("ball examples have a radius")),
        max_accel: MAX_ACCEL,
        start: ball_rest(&b542.start),
        goal: ball_rest(&b542.goal),
    };
    pair(
        &mut group,
        "rolling_sphere_dynamic_5.4.2".to_owned(),
        &b542.options,
        |o| any::plan(&b542.surface, &ball, &b542.timing, o),
    );
    group.finish();
}

criterion_group!(benches, planners, dynamic);
criterion_main!(benches);
