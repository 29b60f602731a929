//! The cost of one control call (gain lookup and law) of the LQR tracker, the one-time
//! cost of building it (Gramian and backward Riccati over the horizon), and the cost of
//! one linearisation (jets through the system's fields and constraints). Issue target:
//! under 1 us per control call. Figures in docs/control.md.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_control::{KnifeEdgeLqr, LqrOptions, LqrWeights, Reference, linearise};
use chaplygin_geometry::{AnySurface, Torus};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_systems::{ConfigurationManifold, KnifeEdge, KnifeEdgeState};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use std::hint::black_box;

fn control(c: &mut Criterion) {
    let surface: AnySurface = Torus::new(2.0, 0.7)
        .unwrap_or_else(|e| unreachable!("{e}"))
        .into();
    let knife = KnifeEdge::new(surface);
    let guess = KnifeEdgeState {
        x: Vector3::new(2.5, 0.3, 0.3),
        heading: Vector3::new(0.2, 1.0, 0.1),
    };
    let q0 = knife
        .project(&guess.to_vector())
        .unwrap_or_else(|e| unreachable!("{e}"));
    let reference = Reference::from_segments(
        &knife,
        &q0,
        &[Segment::new(12.0, Vector2::new(1.0, 0.5))],
        &IntegratorConfig::default(),
        5e-3,
    )
    .unwrap_or_else(|e| unreachable!("{e}"));
    let weights = LqrWeights::diagonal(1.0, 0.05, 1.0);
    let tracker = KnifeEdgeLqr::new(reference.clone(), weights, &LqrOptions::default())
        .unwrap_or_else(|e| unreachable!("{e}"));
    let mut measured = q0;
    measured.x += 1e-3;
    let mut group = c.benchmark_group("control");
    group.bench_function("lqr_call_knife_edge_torus", |b| {
        let mut t = 0.0;
        b.iter(|| {
            // March through the reference so the lookup is not always the same bucket.
            t = if t > 11.0 { 0.0 } else { t + 0.0137 };
            tracker.control_vector(black_box(t), black_box(&measured))
        })
    });
    group.bench_function("linearise_knife_edge_torus", |b| {
        b.iter(|| linearise(&knife, black_box(&q0), black_box(&Vector2::new(1.0, 0.5))))
    });
    group.sample_size(10);
    group.bench_function("lqr_build_knife_edge_torus_12s", |b| {
        b.iter(|| KnifeEdgeLqr::new(reference.clone(), weights, &LqrOptions::default()))
    });
    group.finish();
}

criterion_group!(benches, control);
criterion_main!(benches);
