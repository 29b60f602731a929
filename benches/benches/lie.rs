//! Brackets + rank + margin (the audit's inner loop) for the knife edge on the torus and the
//! rolling disk on the sphere, batched and at a single point; the reference systems (the
//! car with 6 trailers at depth 7, the chained form with 10 states at depth 8): compile,
//! a batch of 64 samples, and the double-double recheck of one sample and of a group of
//! `WIDE_LANES` samples; and the same systems on the numeric brackets
//! (`chaplygin_lie::decide`, `PathChoice::Numeric`): the selection of the words, 64 samples
//! decided (rechecks included) and one double-double evaluation of the words.

// criterion_group! generates undocumented functions; indices and expects are on the
// fixed reference problems, where a failure is a bug that fails the bench.
#![allow(clippy::indexing_slicing, missing_docs, clippy::expect_used)]

use chaplygin_lie::analysis::{Analysis, WIDE_LANES};
use chaplygin_lie::builtin::{BuiltinRequest, SurfaceSpec, build, sample_seed};
use chaplygin_lie::rank::{RankOptions, RankSummary};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn setup(system: &str, surface: SurfaceSpec) -> (Analysis, Vec<f64>, usize) {
    let built = build(&BuiltinRequest {
        system: system.parse().expect("a built-in system"),
        surface,
        disk_radius: None,
        ball_radius: None,
        depth: None,
    })
    .expect("builds");
    let analysis = Analysis::lyndon(&built.symbolic, built.depth).expect("compiles");
    let points: Vec<f64> = (0..4096u64)
        .filter_map(|i| built.sampler.sample(sample_seed(3, i)))
        .flatten()
        .collect();
    let n = built.symbolic.state.len();
    (analysis, points, n)
}

fn bench(c: &mut Criterion) {
    let cases = [
        (
            "knife_edge_torus",
            "knife_edge",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
        ),
        (
            "rolling_disk_sphere",
            "rolling_disk",
            SurfaceSpec::sphere(1.0),
        ),
    ];
    let options = RankOptions::default();
    for (name, system, surface) in cases {
        let (analysis, points, n) = setup(system, surface);
        let m = points.len() / n;
        let mut group = c.benchmark_group(name);
        group.throughput(Throughput::Elements(m as u64));
        group.bench_function("batch_rank_4096", |b| {
            let mut ws = analysis.workspace();
            b.iter_batched_ref(
                || Vec::<RankSummary>::with_capacity(m),
                |out| analysis.rank_batch(black_box(&points), &options, &mut ws, out),
                BatchSize::SmallInput,
            );
        });
        group.throughput(Throughput::Elements(1));
        group.bench_function("single_point_rank", |b| {
            b.iter(|| {
                analysis
                    .rank_at(black_box(&points[..n]), &options)
                    .expect("rank")
            });
        });
        group.finish();
    }
}

fn reference(c: &mut Criterion) {
    use chaplygin_lie::reference::{car_trailers, chained_10};
    let options = RankOptions::default();
    for loaded in [car_trailers(6), chained_10()] {
        let built = loaded.expect("ships").built;
        let mut group = c.benchmark_group(built.system.as_str());
        group.sample_size(10);
        group.bench_function("compile", |b| {
            b.iter(|| Analysis::lyndon(black_box(&built.symbolic), built.depth).expect("compiles"))
        });
        let analysis = Analysis::lyndon(&built.symbolic, built.depth).expect("compiles");
        let points: Vec<f64> = (0..64u64)
            .filter_map(|i| built.sampler.sample(sample_seed(3, i)))
            .flatten()
            .collect();
        let n = built.symbolic.state.len();
        group.throughput(Throughput::Elements((points.len() / n) as u64));
        group.bench_function("batch_rank_64", |b| {
            let mut ws = analysis.workspace();
            b.iter_batched_ref(
                || Vec::<RankSummary>::with_capacity(64),
                |out| analysis.rank_batch(black_box(&points), &options, &mut ws, out),
                BatchSize::SmallInput,
            );
        });
        group.throughput(Throughput::Elements(1));
        group.bench_function("double_double_rank", |b| {
            b.iter(|| {
                analysis
                    .rank_at_double_double(black_box(&points[..n]), &options)
                    .expect("rank")
            });
        });
        let group_points: Vec<&[f64]> = points.chunks_exact(n).take(WIDE_LANES).collect();
        group.throughput(Throughput::Elements(group_points.len() as u64));
        group.bench_function("double_double_rank_group", |b| {
            b.iter(|| analysis.rank_many_double_double(black_box(&group_points), &options));
        });
        group.finish();
    }
}

fn numeric(c: &mut Criterion) {
    use chaplygin_lie::decide::{Decider, PathChoice};
    use chaplygin_lie::double_double::DoubleDouble;
    use chaplygin_lie::reference::{car_trailers, chained_10};
    let options = RankOptions::default();
    for loaded in [car_trailers(6), chained_10()] {
        let built = loaded.expect("ships").built;
        let mut group = c.benchmark_group(format!("{}_numeric", built.system));
        group.sample_size(10);
        let decide = || Decider::new(&built, built.depth, PathChoice::Numeric, &options);
        group.bench_function("select", |b| b.iter(|| decide().expect("selects")));
        let decider = decide().expect("selects");
        let basis = decider.numeric().expect("a numeric basis");
        let points: Vec<f64> = (0..64u64)
            .filter_map(|i| built.sampler.sample(sample_seed(3, i)))
            .flatten()
            .collect();
        let n = built.symbolic.state.len();
        let index: Vec<usize> = (0..points.len() / n).collect();
        group.throughput(Throughput::Elements(index.len() as u64));
        group.bench_function("decide_64", |b| {
            b.iter_batched_ref(
                || Vec::with_capacity(64),
                |out| decider.decide(black_box(&points), &index, &options, out),
                BatchSize::SmallInput,
            )
        });
        group.throughput(Throughput::Elements(1));
        let q: Vec<DoubleDouble> = points[..n].iter().map(|&x| DoubleDouble::from(x)).collect();
        let mut out = vec![DoubleDouble::default(); basis.words().len() * n];
        group.bench_function("double_double_words", |b| {
            b.iter(|| basis.evaluate(black_box(&q), &mut out))
        });
        group.finish();
    }
}

criterion_group!(benches, bench, reference, numeric);
criterion_main!(benches);
