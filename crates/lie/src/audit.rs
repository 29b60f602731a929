//! The controllability audit: the rank of a system's bracket set at many seeded sample
//! configurations on `Q`, in parallel (rayon), summarised without hiding failures
//! (`rank_min`, `full_rank_fraction`, the worst sample), with exact sharding.
//!
//! Sample `i` of a sweep is drawn from a generator seeded by `(seed, system, surface, i)`
//! alone, so `--shard I/N` (the contiguous `I`-th of `N` slices of `0..samples`) draws
//! exactly the samples the unsharded run draws, and [`merge`] recombines shard reports
//! exactly: the shard reports carry their sorted margins, from which the merged
//! quantiles are recomputed.

use crate::analysis::{Analysis, AnalysisError};
use crate::builtin::{Built, sample_seed};
use crate::rank::{RankOptions, RankSummary};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use thiserror::Error;

/// Options of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AuditOptions {
    /// Samples in the whole (unsharded) sweep.
    pub samples: usize,
    /// Bracket depth (`None`: the system's default).
    pub depth: Option<usize>,
    /// The seed.
    pub seed: u64,
    /// `(index, count)`: run the `index`-th of `count` slices.
    pub shard: (usize, usize),
    /// Rank tolerances.
    pub rank: RankOptions,
    /// Keep the sorted margins in the report (always for a shard).
    pub keep_margins: bool,
}

impl Default for AuditOptions {
    fn default() -> Self {
        Self {
            samples: 100_000,
            depth: None,
            seed: 0,
            shard: (0, 1),
            rank: RankOptions::default(),
            keep_margins: false,
        }
    }
}

/// The sample with the smallest margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// Its index in the sweep.
    pub index: usize,
    /// Its state.
    pub state: Vec<f64>,
    /// Its margin.
    pub margin: f64,
    /// Its rank.
    pub rank: usize,
}

/// One system's audit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AuditReport {
    /// The system.
    pub system: String,
    /// The surface.
    pub surface: String,
    /// `dim Q`.
    pub dimension: usize,
    /// Bracket depth.
    pub depth: usize,
    /// The seed.
    pub seed: u64,
    /// Samples in the whole sweep.
    pub total_samples: usize,
    /// The sample indices `[start, end)` covered by this report.
    pub sample_range: [usize; 2],
    /// Samples evaluated (projection onto `Q` succeeded).
    pub samples: usize,
    /// Samples whose projection onto `Q` failed (not evaluated).
    pub failed_samples: usize,
    /// Smallest rank.
    pub rank_min: usize,
    /// Largest rank.
    pub rank_max: usize,
    /// Samples of full rank.
    pub full_rank_count: usize,
    /// `full_rank_count / samples`.
    pub full_rank_fraction: f64,
    /// Smallest margin `s_min / s_max`.
    pub margin_min: f64,
    /// The 1% quantile of the margin (lower nearest rank).
    pub margin_p01: f64,
    /// The median margin (lower nearest rank).
    pub margin_median: f64,
    /// Largest normal residual of the fields (0 for fields tangent to `Q`).
    pub normal_residual_max: f64,
    /// Samples where `dim T_q Q` from the constraints differs from `dimension`.
    pub tangent_dimension_mismatches: usize,
    /// The worst sample.
    pub worst: Option<Worst>,
    /// The brackets evaluated.
    pub brackets: Vec<String>,
    /// Wall-clock seconds (sampling + brackets + rank).
    pub seconds: f64,
    /// `samples / seconds`.
    pub samples_per_second: f64,
    /// Seconds in the bracket + rank evaluation alone (summed over threads).
    pub eval_seconds: f64,
    /// The sorted margins (shard reports; omitted otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margins: Option<Vec<f64>>,
}

/// The JSON file written by the audit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AuditFile {
    /// One report per system.
    pub reports: Vec<AuditReport>,
}

/// Errors of [`merge`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MergeError {
    /// Shards of one system overlap or leave gaps.
    #[error("{system} on {surface}: shards do not tile 0..{total}: {detail}")]
    Coverage {
        /// The system.
        system: String,
        /// The surface.
        surface: String,
        /// The sweep size.
        total: usize,
        /// What is wrong.
        detail: String,
    },
    /// A shard report without its margins.
    #[error("{system} on {surface}: shard report {start}..{end} has no margins (run with --shard)")]
    NoMargins {
        /// The system.
        system: String,
        /// The surface.
        surface: String,
        /// Range start.
        start: usize,
        /// Range end.
        end: usize,
    },
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    // Lower nearest rank: index floor(q (n - 1)); exact under merging.
    let i = (q * (sorted.len() - 1) as f64).floor() as usize;
    sorted.get(i).or(sorted.last()).copied().unwrap_or(f64::NAN)
}

fn label_hash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, c| {
        (h ^ u64::from(c)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The sample range of shard `index` of `count` over `0..samples`.
pub fn shard_range(samples: usize, (index, count): (usize, usize)) -> [usize; 2] {
    let count = count.max(1);
    [samples * index / count, samples * (index + 1) / count]
}

struct Partial {
    evaluated: usize,
    failed: usize,
    rank_min: usize,
    rank_max: usize,
    full: usize,
    normal_max: f64,
    mismatches: usize,
    margins: Vec<f64>,
    worst: Option<(f64, usize, Vec<f64>, usize)>,
    eval_seconds: f64,
}

impl Partial {
    fn empty() -> Self {
        Self {
            evaluated: 0,
            failed: 0,
            rank_min: usize::MAX,
            rank_max: 0,
            full: 0,
            normal_max: 0.0,
            mismatches: 0,
            margins: Vec::new(),
            worst: None,
            eval_seconds: 0.0,
        }
    }
    fn join(mut self, other: Self) -> Self {
        self.evaluated += other.evaluated;
        self.failed += other.failed;
        self.rank_min = self.rank_min.min(other.rank_min);
        self.rank_max = self.rank_max.max(other.rank_max);
        self.full += other.full;
        self.normal_max = self.normal_max.max(other.normal_max);
        self.mismatches += other.mismatches;
        self.margins.extend(other.margins);
        self.eval_seconds += other.eval_seconds;
        self.worst = better_worst(self.worst, other.worst);
        self
    }
}

/// [`Partial::join`], or the error of the lowest sample index (so the error reported does
/// not depend on the threads or the shards).
fn join_results(
    a: Result<Partial, AnalysisError>,
    b: Result<Partial, AnalysisError>,
) -> Result<Partial, AnalysisError> {
    let point = |e: &AnalysisError| match e {
        AnalysisError::Rank { point, .. } => *point,
        _ => 0,
    };
    match (a, b) {
        (Ok(a), Ok(b)) => Ok(a.join(b)),
        (Err(a), Err(b)) => Err(if point(&b) < point(&a) { b } else { a }),
        (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
    }
}

type WorstCandidate = Option<(f64, usize, Vec<f64>, usize)>;

/// The smaller margin; ties go to the lower sample index (independent of sharding).
fn better_worst(a: WorstCandidate, b: WorstCandidate) -> WorstCandidate {
    match (a, b) {
        (None, x) | (x, None) => x,
        (Some(a), Some(b)) => {
            if b.0 < a.0 || (b.0.total_cmp(&a.0).is_eq() && b.1 < a.1) {
                Some(b)
            } else {
                Some(a)
            }
        }
    }
}

/// Runs the sweep for one system. `progress(done)` is called (from worker threads) with
/// the number of samples finished so far in this run.
///
/// # Errors
///
/// Compilation errors of the analysis; [`AnalysisError::Rank`] naming the lowest sample
/// index whose rank computation failed.
pub fn audit(
    built: &Built,
    options: &AuditOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<AuditReport, AnalysisError> {
    let start = Instant::now();
    let depth = options.depth.unwrap_or(built.depth);
    let analysis = Analysis::lyndon(&built.symbolic, depth)?;
    let dimension = built.symbolic.dimension;
    let n = built.symbolic.state.len();
    let [lo, hi] = shard_range(options.samples, options.shard);
    let key = options.seed ^ label_hash(&built.system).rotate_left(17) ^ label_hash(&built.surface);
    const CHUNK: usize = 2048;
    let done = AtomicUsize::new(0);
    let chunks: Vec<usize> = (lo..hi).step_by(CHUNK).collect();
    let partial = chunks
        .par_iter()
        .map(|&c0| {
            let c1 = (c0 + CHUNK).min(hi);
            let mut part = Partial::empty();
            let mut points = Vec::with_capacity((c1 - c0) * n);
            let mut index = Vec::with_capacity(c1 - c0);
            for i in c0..c1 {
                let seed = sample_seed(key, i as u64);
                match (built.sampler)(seed) {
                    Some(q) if q.len() == n => {
                        points.extend_from_slice(&q);
                        index.push(i);
                    }
                    _ => part.failed += 1,
                }
            }
            let t = Instant::now();
            let mut ws = analysis.workspace();
            let mut out: Vec<RankSummary> = Vec::with_capacity(index.len());
            analysis
                .rank_batch(&points, &options.rank, &mut ws, &mut out)
                .map_err(|e| match e {
                    // The batch's point is the sweep's sample `index[point]`.
                    AnalysisError::Rank { point, source } => AnalysisError::Rank {
                        point: index.get(point).copied().unwrap_or(point),
                        source,
                    },
                    other => other,
                })?;
            part.eval_seconds = t.elapsed().as_secs_f64();
            // One summary per sampled state, in order (`n.max(1)`: with `n = 0` there
            // are no points and no summaries).
            let sampled = index.iter().zip(points.chunks_exact(n.max(1)));
            for (r, (&i, q)) in out.iter().zip(sampled) {
                part.evaluated += 1;
                part.rank_min = part.rank_min.min(r.rank);
                part.rank_max = part.rank_max.max(r.rank);
                if r.rank == dimension {
                    part.full += 1;
                }
                if r.tangent_dimension != dimension {
                    part.mismatches += 1;
                }
                part.normal_max = part.normal_max.max(r.normal_residual);
                part.margins.push(r.margin);
                let better = match &part.worst {
                    None => true,
                    Some((m, _, _, _)) => r.margin < *m,
                };
                if better {
                    part.worst = Some((r.margin, i, q.to_vec(), r.rank));
                }
            }
            let so_far = done.fetch_add(c1 - c0, Ordering::Relaxed) + (c1 - c0);
            progress(so_far);
            Ok(part)
        })
        .reduce(|| Ok(Partial::empty()), join_results)?;
    let mut margins = partial.margins;
    margins.sort_by(f64::total_cmp);
    let seconds = start.elapsed().as_secs_f64();
    let evaluated = partial.evaluated;
    let keep = options.keep_margins || options.shard.1 > 1;
    Ok(AuditReport {
        system: built.system.clone(),
        surface: built.surface.clone(),
        dimension,
        depth,
        seed: options.seed,
        total_samples: options.samples,
        sample_range: [lo, hi],
        samples: evaluated,
        failed_samples: partial.failed,
        rank_min: if evaluated == 0 { 0 } else { partial.rank_min },
        rank_max: partial.rank_max,
        full_rank_count: partial.full,
        full_rank_fraction: if evaluated == 0 {
            0.0
        } else {
            partial.full as f64 / evaluated as f64
        },
        margin_min: margins.first().copied().unwrap_or(f64::NAN),
        margin_p01: quantile(&margins, 0.01),
        margin_median: quantile(&margins, 0.5),
        normal_residual_max: partial.normal_max,
        tangent_dimension_mismatches: partial.mismatches,
        worst: partial.worst.map(|(margin, index, state, rank)| Worst {
            index,
            state,
            margin,
            rank,
        }),
        brackets: analysis.active_labels(),
        seconds,
        samples_per_second: evaluated as f64 / seconds.max(1e-12),
        eval_seconds: partial.eval_seconds,
        margins: keep.then_some(margins),
    })
}

/// Combines shard reports (of any number of files) into one report per system, exactly
/// as the unsharded run would have reported (timings are summed).
pub fn merge(files: &[AuditFile]) -> Result<AuditFile, MergeError> {
    let mut groups: Vec<Vec<&AuditReport>> = Vec::new();
    for r in files.iter().flat_map(|f| &f.reports) {
        let same = |g: &Vec<&AuditReport>| {
            g.first().is_some_and(|x| {
                x.system == r.system
                    && x.surface == r.surface
                    && x.depth == r.depth
                    && x.seed == r.seed
                    && x.total_samples == r.total_samples
            })
        };
        match groups.iter_mut().find(|g| same(g)) {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    let mut reports = Vec::new();
    for mut g in groups {
        g.sort_by_key(|r| r.sample_range[0]);
        // Every group was started with one report.
        let Some(&first) = g.first() else {
            continue;
        };
        let err = |detail: String| MergeError::Coverage {
            system: first.system.clone(),
            surface: first.surface.clone(),
            total: first.total_samples,
            detail,
        };
        let mut next = 0;
        for r in &g {
            if r.sample_range[0] != next {
                return Err(err(format!(
                    "expected a shard starting at {next}, found {}..{}",
                    r.sample_range[0], r.sample_range[1]
                )));
            }
            next = r.sample_range[1];
        }
        if next != first.total_samples {
            return Err(err(format!("covered only 0..{next}")));
        }
        let mut margins = Vec::new();
        for r in &g {
            match &r.margins {
                Some(m) => margins.extend_from_slice(m),
                None if g.len() == 1 => {}
                None => {
                    return Err(MergeError::NoMargins {
                        system: r.system.clone(),
                        surface: r.surface.clone(),
                        start: r.sample_range[0],
                        end: r.sample_range[1],
                    });
                }
            }
        }
        if g.len() == 1 {
            reports.push(first.clone());
            continue;
        }
        margins.sort_by(f64::total_cmp);
        let samples: usize = g.iter().map(|r| r.samples).sum();
        let full: usize = g.iter().map(|r| r.full_rank_count).sum();
        let seconds: f64 = g.iter().map(|r| r.seconds).sum();
        let worst = g
            .iter()
            .filter_map(|r| r.worst.clone())
            .map(|w| Some((w.margin, w.index, w.state, w.rank)))
            .fold(None, better_worst)
            .map(|(margin, index, state, rank)| Worst {
                index,
                state,
                margin,
                rank,
            });
        let nonempty: Vec<&&AuditReport> = g.iter().filter(|r| r.samples > 0).collect();
        reports.push(AuditReport {
            sample_range: [0, first.total_samples],
            samples,
            failed_samples: g.iter().map(|r| r.failed_samples).sum(),
            rank_min: nonempty.iter().map(|r| r.rank_min).min().unwrap_or(0),
            rank_max: g.iter().map(|r| r.rank_max).max().unwrap_or(0),
            full_rank_count: full,
            full_rank_fraction: if samples == 0 {
                0.0
            } else {
                full as f64 / samples as f64
            },
            margin_min: margins.first().copied().unwrap_or(f64::NAN),
            margin_p01: quantile(&margins, 0.01),
            margin_median: quantile(&margins, 0.5),
            normal_residual_max: g.iter().map(|r| r.normal_residual_max).fold(0.0, f64::max),
            tangent_dimension_mismatches: g.iter().map(|r| r.tangent_dimension_mismatches).sum(),
            worst,
            seconds,
            samples_per_second: samples as f64 / seconds.max(1e-12),
            eval_seconds: g.iter().map(|r| r.eval_seconds).sum(),
            margins: None,
            ..first.clone()
        });
    }
    Ok(AuditFile { reports })
}

/// The Markdown table of a set of reports.
pub fn markdown_table(reports: &[AuditReport]) -> String {
    let mut s = String::from(
        "| system | surface | dim | depth | samples | rank min..max | full rank | margin min | p01 | median | samples/s |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in reports {
        let flag = if r.rank_min < r.dimension {
            " **NOT FULL**"
        } else {
            ""
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {}{} | {}..{}{} | {:.2}% | {:.2e} | {:.2e} | {:.2e} | {:.3e} |\n",
            r.system,
            r.surface,
            r.dimension,
            r.depth,
            r.samples,
            if r.failed_samples > 0 {
                format!(" ({} failed)", r.failed_samples)
            } else {
                String::new()
            },
            r.rank_min,
            r.rank_max,
            flag,
            100.0 * r.full_rank_fraction,
            r.margin_min,
            r.margin_p01,
            r.margin_median,
            r.samples_per_second,
        ));
    }
    s
}
