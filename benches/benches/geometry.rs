//! SO(3) exp and log against nalgebra's `Rotation3::new` / `scaled_axis`, in one run so
//! the ratios are comparable; and the surface normal/N of each built-in.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_benches::angles;
use chaplygin_geometry::{Surface, Torus, so3};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Rotation3, Vector3};
use std::hint::black_box;

fn exp_log(c: &mut Criterion) {
    let mut group = c.benchmark_group("so3");
    for (name, w) in angles() {
        group.bench_with_input(BenchmarkId::new("chaplygin_exp", name), &w, |b, w| {
            b.iter(|| so3::exp(black_box(w)))
        });
        group.bench_with_input(BenchmarkId::new("nalgebra_exp", name), &w, |b, w| {
            b.iter(|| Rotation3::new(*black_box(w)))
        });
        let r = so3::exp(&w);
        let rot = Rotation3::from_matrix_unchecked(r);
        group.bench_with_input(BenchmarkId::new("chaplygin_log", name), &r, |b, r| {
            b.iter(|| so3::log(black_box(r)))
        });
        group.bench_with_input(BenchmarkId::new("nalgebra_log", name), &rot, |b, r| {
            b.iter(|| black_box(r).scaled_axis())
        });
    }
    group.finish();
}

fn normals(c: &mut Criterion) {
    let torus = Torus::new(5.0, 2.0).unwrap_or_else(|e| unreachable!("{e}"));
    let x = Vector3::new(6.0, 1.0, 1.5);
    let mut group = c.benchmark_group("torus_normal_and_jacobian");
    group.bench_function("closed_form", |b| {
        b.iter(|| torus.normal_and_jacobian(black_box(&x)))
    });
    group.bench_function("from_phi_by_jets", |b| {
        b.iter(|| {
            let (_, g, h) =
                chaplygin_geometry::jet::value_gradient_hessian(|y| torus.phi(y), black_box(&x));
            chaplygin_geometry::surface::normal_and_jacobian_from_derivatives(&g, &h)
        })
    });
    group.finish();
}

criterion_group!(benches, exp_log, normals);
criterion_main!(benches);
