//! The singular values of dynamic-size bracket matrices (`n` states x `p` brackets,
//! the brackets' values at seeded samples of the reference systems) by the crate's rank
//! kernel (`chaplygin_lie::rank`: 32 lanes at once, and one point at a time), by
//! nalgebra's SVD and by faer's: which one the audit's rank step should use.
//!
//! `cargo bench -p chaplygin-benches --features faer --bench svd`; the figures are in
//! `docs/lie.md` ("faer against nalgebra and the lane kernel").

// criterion_group! generates undocumented functions; indices and expects are on the
// fixed reference problems, where a failure is a bug that fails the bench.
#![allow(
    clippy::indexing_slicing,
    missing_docs,
    clippy::expect_used,
    clippy::print_stderr
)]

use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::builtin::{Built, sample_seed};
use chaplygin_lie::double_double::DoubleDouble;
use chaplygin_lie::rank::{LaneRank, RankOptions, RankWorkspace};
use chaplygin_lie::reference::{car_trailers, chained_10};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{ComputeSvdVectors, svd, svd_scratch};
use faer::{MatRef, Par};
use std::hint::black_box;

/// Matrices at a time (one lane group of the kernel).
const COUNT: usize = 32;

/// The evaluated brackets of `analysis` at `COUNT` seeded samples of `built`: `(n, p,
/// matrices)`, each `n x p` column-major (column `j` = bracket `j`).
fn matrices(built: &Built, analysis: &Analysis) -> (usize, usize, Vec<Vec<f64>>) {
    let n = built.symbolic.state.len();
    let out: Vec<Vec<f64>> = (0..COUNT as u64)
        .map(|i| {
            let q = built.sampler.sample(sample_seed(5, i)).expect("samples");
            analysis.evaluate(&q).expect("evaluates").0
        })
        .collect();
    let p = out[0].len() / n;
    (n, p, out)
}

fn bench(c: &mut Criterion) {
    let options = RankOptions::default();
    let car = |n| car_trailers(n).expect("ships").built;
    let mut cases = Vec::new();
    let car6 = car(6);
    let lyndon = Analysis::lyndon(&car6.symbolic, car6.depth).expect("compiles");
    cases.push(("car_6_lyndon", matrices(&car6, &lyndon)));
    let car4 = car(4);
    let lyndon = Analysis::lyndon(&car4.symbolic, car4.depth).expect("compiles");
    cases.push(("car_4_lyndon", matrices(&car4, &lyndon)));
    let chained = chained_10().expect("ships").built;
    let lyndon = Analysis::lyndon(&chained.symbolic, chained.depth).expect("compiles");
    cases.push(("chained_10_lyndon", matrices(&chained, &lyndon)));
    let car2 = car(2);
    let lyndon = Analysis::lyndon(&car2.symbolic, car2.depth).expect("compiles");
    cases.push(("car_2_lyndon", matrices(&car2, &lyndon)));
    for (name, (n, p, mats)) in &cases {
        let (n, p) = (*n, *p);
        accuracy(name, n, p, mats, &options);
        let mut group = c.benchmark_group(format!("svd_{name}_{n}x{p}"));
        group.throughput(Throughput::Elements(COUNT as u64));
        group.bench_function("lane_kernel_32", |b| {
            let mut lanes = Box::<LaneRank<COUNT>>::default();
            b.iter(|| {
                lanes.load(
                    n,
                    0,
                    p,
                    |o| std::array::from_fn(|l| mats[l][o]),
                    |_| [0.0; COUNT],
                );
                black_box(lanes.run(&options))
            });
        });
        group.bench_function("lane_kernel_1", |b| {
            let mut ws = RankWorkspace::default();
            b.iter(|| {
                for m in mats {
                    black_box(ws.rank(n, black_box(m), &[], &options).expect("rank"));
                }
            });
        });
        group.bench_function("nalgebra", |b| {
            b.iter(|| {
                for m in mats {
                    let a = nalgebra::DMatrix::from_column_slice(n, p, black_box(m));
                    black_box(a.singular_values());
                }
            });
        });
        group.bench_function("faer", |b| {
            let k = n.min(p);
            let mut s = faer::diag::Diag::<f64>::zeros(k);
            let req = svd_scratch::<f64>(
                n,
                p,
                ComputeSvdVectors::No,
                ComputeSvdVectors::No,
                Par::Seq,
                Default::default(),
            );
            let mut buf = MemBuffer::new(req);
            b.iter(|| {
                for m in mats {
                    let a = MatRef::from_column_major_slice(black_box(m.as_slice()), n, p);
                    let stack = MemStack::new(&mut buf);
                    svd(
                        a,
                        s.as_mut(),
                        None,
                        None,
                        Par::Seq,
                        stack,
                        Default::default(),
                    )
                    .expect("converges");
                    black_box(&s);
                }
            });
        });
        group.finish();
    }
}

/// The equilibrated margin `s_min / s_max` of the matrices scaled to unit columns, by the
/// lane kernel in `f64`, by nalgebra and by faer, against the lane kernel in
/// double-double on the same `f64` data: the largest relative deviation of each, printed
/// (the accuracy the speed figures come with).
fn accuracy(name: &str, n: usize, p: usize, mats: &[Vec<f64>], options: &RankOptions) {
    let mut ws = RankWorkspace::default();
    let mut wide = RankWorkspace::<DoubleDouble>::default();
    let mut worst = [0.0_f64; 3];
    let mut smallest = f64::INFINITY;
    for m in mats {
        let dd: Vec<DoubleDouble> = m.iter().map(|&x| DoubleDouble::from(x)).collect();
        let exact = wide
            .rank(n, &dd, &[], options)
            .expect("rank")
            .margin_equilibrated;
        let lane = ws
            .rank(n, m, &[], options)
            .expect("rank")
            .margin_equilibrated;
        let mut unit = m.clone();
        for c in unit.chunks_exact_mut(n) {
            let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > options.zero_floor {
                c.iter_mut().for_each(|x| *x /= norm);
            } else {
                c.iter_mut().for_each(|x| *x = 0.0);
            }
        }
        let ratio = |sv: &[f64]| {
            let max = sv.iter().copied().fold(0.0, f64::max);
            let min = if sv.len() < n {
                0.0
            } else {
                sv.iter().copied().fold(f64::INFINITY, f64::min)
            };
            min / max
        };
        let na: Vec<f64> = nalgebra::DMatrix::from_column_slice(n, p, &unit)
            .singular_values()
            .iter()
            .copied()
            .collect();
        let fa = MatRef::from_column_major_slice(unit.as_slice(), n, p)
            .singular_values()
            .expect("converges");
        for (w, x) in worst.iter_mut().zip([lane, ratio(&na), ratio(&fa)]) {
            *w = w.max(((x - exact) / exact).abs());
        }
        smallest = smallest.min(exact);
    }
    eprintln!(
        "{name} ({n} x {p}): smallest equilibrated margin {smallest:.2e}; largest relative \
         deviation from double-double: lane kernel {:.1e}, nalgebra {:.1e}, faer {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
