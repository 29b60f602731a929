//! One vector-field evaluation (`velocity`) per system, on the torus (the dynamic
//! extensions and the ball under gravity included).

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_benches::torus_states;
use chaplygin_systems::ControlAffine;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use std::hint::black_box;

fn fields(c: &mut Criterion) {
    let s = torus_states();
    let u = Vector2::new(1.0, 0.3);
    let mut group = c.benchmark_group("velocity_on_torus");
    group.bench_function("knife_edge", |b| {
        b.iter(|| s.knife.velocity(black_box(&s.knife_q), black_box(&u)))
    });
    group.bench_function("rolling_disk", |b| {
        b.iter(|| s.disk.velocity(black_box(&s.disk_q), black_box(&u)))
    });
    group.bench_function("rolling_sphere", |b| {
        b.iter(|| s.ball.velocity(black_box(&s.ball_q), black_box(&u)))
    });
    group.bench_function("knife_edge_dynamic", |b| {
        b.iter(|| {
            s.knife_dynamic
                .velocity(black_box(&s.knife_dynamic_q), black_box(&u))
        })
    });
    group.bench_function("rolling_sphere_dynamic", |b| {
        b.iter(|| {
            s.ball_dynamic
                .velocity(black_box(&s.ball_dynamic_q), black_box(&u))
        })
    });
    let torque = Vector3::new(0.1, -0.2, 0.0);
    group.bench_function("ball_gravity", |b| {
        b.iter(|| {
            s.ball_gravity
                .velocity(black_box(&s.ball_gravity_q), black_box(&torque))
        })
    });
    group.finish();
}

criterion_group!(benches, fields);
criterion_main!(benches);
