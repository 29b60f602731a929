//! Planning on any surface: the geodesic boundary-value solver and the three general
//! planners (knife edge, rolling disk, rolling sphere), on an ellipsoid, the torus of
//! Example 3.7.2 and the formula surface `x3 = 0.3 sin(x1) cos(x2)`.

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use chaplygin_geometry::{Ellipsoid, FormulaSurface, Surface, Torus, so3};
use chaplygin_planners::general::{GeneralOptions, knife_edge, rolling_disk, rolling_sphere};
use chaplygin_planners::geodesic::{GeodesicOptions, solve_geodesic};
use chaplygin_planners::{PlanOptions, Timing, VerifyMode};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;

fn ellipsoid() -> Ellipsoid {
    Ellipsoid::new([2.0, 1.5, 1.0]).unwrap_or_else(|e| unreachable!("{e}"))
}

/// Two points of the ellipsoid (2, 1.5, 1) a third of the way round.
fn ellipsoid_pair() -> (Vector3<f64>, Vector3<f64>) {
    let p = |th: f64, ph: f64| {
        Vector3::new(
            2.0 * th.sin() * ph.cos(),
            1.5 * th.sin() * ph.sin(),
            th.cos(),
        )
    };
    (p(0.6, 0.3), p(2.2, 2.4))
}

fn geodesics(c: &mut Criterion) {
    let options = GeodesicOptions::default();
    let mut group = c.benchmark_group("geodesic_bvp");
    let e = ellipsoid();
    let (a, b) = ellipsoid_pair();
    group.bench_function("ellipsoid", |bench| {
        bench.iter(|| solve_geodesic(&e, black_box(&a), black_box(&b), &options))
    });
    let torus = Torus::new(5.0, 2.0).unwrap_or_else(|e| unreachable!("{e}"));
    let tp = |u: f64, v: f64| {
        Vector3::new(
            (5.0 + 2.0 * v.cos()) * u.cos(),
            (5.0 + 2.0 * v.cos()) * u.sin(),
            2.0 * v.sin(),
        )
    };
    let (ta, tb) = (tp(0.0, 2.0), tp(2.5, -1.0));
    group.bench_function("torus", |bench| {
        bench.iter(|| solve_geodesic(&torus, black_box(&ta), black_box(&tb), &options))
    });
    let graph =
        FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap_or_else(|e| unreachable!("{e}"));
    let gp = |x: f64, y: f64| Vector3::new(x, y, 0.3 * x.sin() * y.cos());
    let (ga, gb) = (gp(-2.0, 1.0), gp(2.5, -1.5));
    group.bench_function("formula_graph", |bench| {
        bench.iter(|| solve_geodesic(&graph, black_box(&ga), black_box(&gb), &options))
    });
    group.finish();
}

fn planners(c: &mut Criterion) {
    let e = ellipsoid();
    let (a, b) = ellipsoid_pair();
    let general = GeneralOptions::default();
    let t = Timing::StepDuration(1.0);
    let mut group = c.benchmark_group("general_planners_ellipsoid");
    group.sample_size(20);
    for (name, verify) in [
        ("plan", VerifyMode::None),
        ("plan+verify", VerifyMode::Auto),
    ] {
        let options = PlanOptions::default().with_verify(verify);
        let s = KnifeEdgeState {
            x: a,
            heading: e.normal(&a).cross(&Vector3::z()).normalize(),
        };
        let g = KnifeEdgeState {
            x: b,
            heading: e.normal(&b).cross(&Vector3::x()).normalize(),
        };
        group.bench_function(format!("knife_edge/{name}"), |bench| {
            bench.iter(|| knife_edge(&e, black_box(&s), black_box(&g), &t, &options, &general))
        });
        let rest = |k: KnifeEdgeState| RollingDiskState {
            x: k.x,
            heading: k.heading,
            roll_rate: 0.0,
            steer_rate: 0.0,
        };
        let (ds, dg) = (rest(s), rest(g));
        group.bench_function(format!("rolling_disk/{name}"), |bench| {
            bench.iter(|| {
                rolling_disk(
                    &e,
                    0.2,
                    black_box(&ds),
                    black_box(&dg),
                    &t,
                    &options,
                    &general,
                )
            })
        });
        let bs =
            RollingSphereState::with_default_frame(&e, a, so3::exp(&Vector3::new(0.3, -1.0, 2.0)));
        let bg =
            RollingSphereState::with_default_frame(&e, b, so3::exp(&Vector3::new(-1.2, 0.4, 0.7)));
        group.bench_function(format!("rolling_sphere/{name}"), |bench| {
            bench.iter(|| {
                rolling_sphere(
                    &e,
                    0.3,
                    black_box(&bs),
                    black_box(&bg),
                    &t,
                    &options,
                    &general,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, geodesics, planners);
criterion_main!(benches);
