//! One vector-field evaluation (`velocity`) per system, on the torus.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_benches::torus_states;
use chaplygin_systems::ControlAffine;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;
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
    group.finish();
}

criterion_group!(benches, fields);
criterion_main!(benches);
