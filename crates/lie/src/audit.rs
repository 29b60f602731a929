//! The controllability sweep: the rank of a system's bracket set at many seeded sample
//! configurations on `Q`, in parallel (rayon), summarised without hiding failures
//! (`rank_min`, the full-rank count, the worst sample), with exact sharding.
//!
//! Sample `i` of a sweep is drawn from a generator seeded by `(seed, system, surface, i)`
//! alone, so a shard (the contiguous `I`-th of `N` slices of `0..samples`,
//! [`shard_range`]) draws exactly the samples the unsharded run draws. A [`Sweep`] keeps
//! its margins in a [`QuantileSketch`] (constant memory, exact count, minimum and maximum,
//! quantiles within a stated relative error), which merges exactly: the sketch of several
//! shards merged is the sketch of the unsharded run. The exact sorted margins are kept
//! only on request ([`AuditOptions::keep_margins`]). The report built from sweeps, its
//! merge and its table are `chaplygin_api`'s.

use crate::analysis::AnalysisError;
use crate::builtin::{Built, SampleSeeds};
use crate::decide::{Decider, PathChoice};
use crate::growth::{GrowthSweep, growth_at};
use crate::rank::{RankOptions, RankSummary, RankVerdict};
use crate::sketch::QuantileSketch;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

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
    /// Keep every margin, sorted, beside the sketch (memory grows with the samples).
    pub keep_margins: bool,
    /// Also the growth vector at every sample ([`growth_at`]).
    pub growth: bool,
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
            growth: false,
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

impl Worst {
    /// The worse of two candidates: the smaller margin, ties to the lower sample index
    /// (so the worst sample does not depend on threads or shards).
    pub fn worse(a: Option<Self>, b: Option<Self>) -> Option<Self> {
        match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => {
                if b.margin < a.margin
                    || (b.margin.total_cmp(&a.margin).is_eq() && b.index < a.index)
                {
                    Some(b)
                } else {
                    Some(a)
                }
            }
        }
    }
}

/// The rank verdicts of a sweep ([`RankVerdict`]): in `f64`, and after the samples that
/// `f64` did not find full were re-decided in double-double
/// ([`Analysis::rank_at_double_double`]): every such sample of a system without
/// constraints; of a constrained system (projected onto `Q` in double-double first) the
/// ambiguous ones, not the deficient ones (on a row deficient everywhere, the equal-radius
/// balls, that recheck cost 23x the sample: docs/lie.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerdictCounts {
    /// Full in `f64`.
    pub full_f64: usize,
    /// Ambiguous in `f64`.
    pub ambiguous_f64: usize,
    /// Deficient in `f64`.
    pub deficient_f64: usize,
    /// Re-evaluated in double-double (the `f64` ambiguous and deficient samples).
    pub rechecked: usize,
    /// Of those, decided (full or deficient) in double-double.
    pub decided_by_recheck: usize,
    /// Full after the recheck.
    pub full: usize,
    /// Still ambiguous after the recheck.
    pub ambiguous: usize,
    /// Deficient after the recheck.
    pub deficient: usize,
    /// The smallest equilibrated margin (after the recheck; 0 for no sample).
    pub margin_equilibrated_min: f64,
    /// The deficient samples after the recheck, lowest index first, at most
    /// [`DEFICIENT_LISTED`] (`margin` is the equilibrated one).
    pub deficient_samples: Vec<Worst>,
}

/// How many deficient samples a report lists.
pub const DEFICIENT_LISTED: usize = 20;

impl VerdictCounts {
    fn total(&self) -> usize {
        self.full + self.ambiguous + self.deficient
    }

    /// Counts sample `index` at `q`: `first` the `f64` summary, `last` the final one
    /// (`rechecked`: computed in double-double). The smallest margin is the caller's to
    /// keep ([`margin_equilibrated_min`](Self::margin_equilibrated_min) is set once a
    /// chunk).
    fn add(
        &mut self,
        first: RankVerdict,
        last: &RankSummary,
        rechecked: bool,
        index: usize,
        q: &[f64],
    ) {
        match first {
            RankVerdict::Full => self.full_f64 += 1,
            RankVerdict::Ambiguous => self.ambiguous_f64 += 1,
            RankVerdict::Deficient => self.deficient_f64 += 1,
        }
        match last.verdict {
            RankVerdict::Full => self.full += 1,
            RankVerdict::Ambiguous => self.ambiguous += 1,
            RankVerdict::Deficient => self.deficient += 1,
        }
        if rechecked {
            self.rechecked += 1;
            if last.verdict != RankVerdict::Ambiguous {
                self.decided_by_recheck += 1;
            }
        }
        if last.verdict == RankVerdict::Deficient && self.deficient_samples.len() < DEFICIENT_LISTED
        {
            self.deficient_samples.push(Worst {
                index,
                state: q.to_vec(),
                margin: last.margin_equilibrated,
                rank: last.rank,
            });
        }
    }

    /// The counts of two disjoint sets of samples (two shards of a sweep).
    pub fn join(mut self, other: Self) -> Self {
        self.margin_equilibrated_min = match (self.total(), other.total()) {
            (0, _) => other.margin_equilibrated_min,
            (_, 0) => self.margin_equilibrated_min,
            _ => self
                .margin_equilibrated_min
                .min(other.margin_equilibrated_min),
        };
        self.full_f64 += other.full_f64;
        self.ambiguous_f64 += other.ambiguous_f64;
        self.deficient_f64 += other.deficient_f64;
        self.rechecked += other.rechecked;
        self.decided_by_recheck += other.decided_by_recheck;
        self.full += other.full;
        self.ambiguous += other.ambiguous;
        self.deficient += other.deficient;
        self.deficient_samples.extend(other.deficient_samples);
        self.deficient_samples.sort_by_key(|w| w.index);
        self.deficient_samples.truncate(DEFICIENT_LISTED);
        self
    }
}

/// One system's sweep over the samples of one shard.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// `dim Q`.
    pub dimension: usize,
    /// Bracket depth.
    pub depth: usize,
    /// The sample indices `[start, end)` covered.
    pub sample_range: [usize; 2],
    /// Samples evaluated (projection onto `Q` succeeded).
    pub samples: usize,
    /// Samples whose projection onto `Q` failed (not evaluated).
    pub failed_samples: usize,
    /// Smallest rank (0 when no sample was evaluated).
    pub rank_min: usize,
    /// Largest rank.
    pub rank_max: usize,
    /// Samples of full rank.
    pub full_rank_count: usize,
    /// Largest normal residual of the fields (0 for fields tangent to `Q`).
    pub normal_residual_max: f64,
    /// Samples where `dim T_q Q` from the constraints differs from `dimension`.
    pub tangent_dimension_mismatches: usize,
    /// The worst sample.
    pub worst: Option<Worst>,
    /// The brackets evaluated.
    pub brackets: Vec<String>,
    /// The margins `s_min / s_max` of the evaluated samples.
    pub sketch: QuantileSketch,
    /// Every margin, sorted (with [`AuditOptions::keep_margins`]).
    pub margins: Option<Vec<f64>>,
    /// Wall-clock seconds (sampling + brackets + rank).
    pub seconds: f64,
    /// Seconds deciding the samples' ranks: brackets, rank and rechecks (summed over
    /// threads).
    pub eval_seconds: f64,
    /// Full, ambiguous and deficient samples, in `f64` and after the recheck.
    pub verdicts: VerdictCounts,
    /// The growth vectors (with [`AuditOptions::growth`]).
    pub growth: Option<GrowthSweep>,
}

fn label_hash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, c| {
        (h ^ u64::from(c)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The key of `built`'s samples with seed `seed`: sample `i` is drawn from
/// `sample_seed(key, i)`.
pub fn sample_key(built: &Built, seed: u64) -> u64 {
    seed ^ label_hash(&built.system).rotate_left(17) ^ label_hash(&built.surface)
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
    sketch: QuantileSketch,
    margins: Vec<f64>,
    worst: Option<Worst>,
    eval_seconds: f64,
    verdicts: VerdictCounts,
    growth: GrowthSweep,
}

impl Partial {
    fn empty(dimension: usize) -> Self {
        Self {
            evaluated: 0,
            failed: 0,
            rank_min: usize::MAX,
            rank_max: 0,
            full: 0,
            normal_max: 0.0,
            mismatches: 0,
            sketch: QuantileSketch::new(),
            margins: Vec::new(),
            worst: None,
            eval_seconds: 0.0,
            verdicts: VerdictCounts::default(),
            growth: GrowthSweep::new(dimension),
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
        self.sketch.merge(&other.sketch);
        self.margins.extend(other.margins);
        self.eval_seconds += other.eval_seconds;
        self.worst = Worst::worse(self.worst, other.worst);
        self.verdicts = self.verdicts.join(other.verdicts);
        self.growth = self.growth.join(other.growth);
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
        AnalysisError::Rank { point, .. } | AnalysisError::Margin { point, .. } => *point,
        _ => 0,
    };
    match (a, b) {
        (Ok(a), Ok(b)) => Ok(a.join(b)),
        (Err(a), Err(b)) => Err(if point(&b) < point(&a) { b } else { a }),
        (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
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
) -> Result<Sweep, AnalysisError> {
    audit_range(
        built,
        options,
        shard_range(options.samples, options.shard),
        progress,
    )
}

/// Runs the sweep for one system over the samples `[lo, hi)` of `0..options.samples`
/// (clamped to it; [`audit`] runs `options.shard`'s): the pieces of a sweep cut anywhere
/// merge into the unsharded one as shards do. `options.shard` is not read.
///
/// # Errors
///
/// As [`audit`].
pub fn audit_range(
    built: &Built,
    options: &AuditOptions,
    [lo, hi]: [usize; 2],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Sweep, AnalysisError> {
    let start = Instant::now();
    let depth = options.depth.unwrap_or(built.depth);
    // The growth vectors need the Lyndon basis at every sample: then it decides too.
    let path = match options.growth {
        true => PathChoice::Tape,
        false => PathChoice::Auto,
    };
    let decider = Decider::new(built, depth, path, &options.rank)?;
    let dimension = built.symbolic.dimension;
    let n = built.symbolic.state.len();
    let hi = hi.min(options.samples);
    let lo = lo.min(hi);
    let key = sample_key(built, options.seed);
    const CHUNK: usize = 2048;
    let done = AtomicUsize::new(0);
    let chunks: Vec<usize> = (lo..hi).step_by(CHUNK).collect();
    let partial = chunks
        .par_iter()
        .map(|&c0| {
            let c1 = (c0 + CHUNK).min(hi);
            let mut part = Partial::empty(dimension);
            // Empty: a chunk drawn in full becomes the buffer (no copy).
            let mut points = Vec::new();
            let mut index = Vec::with_capacity(c1 - c0);
            // The per-sample seeds from one sweep-wide pre-mixed key, the chunk's states
            // drawn at once.
            let mut drawn = Vec::with_capacity(c1 - c0);
            built
                .sampler
                .sample_range(n, SampleSeeds::new(key), c0..c1, &mut points, &mut drawn);
            part.failed = drawn.iter().filter(|d| !**d).count();
            if part.failed == 0 {
                index.extend(c0..c1);
            } else {
                index.extend((c0..c1).zip(drawn).filter_map(|(i, d)| d.then_some(i)));
            }
            let t = Instant::now();
            let mut decisions = Vec::with_capacity(index.len());
            decider.decide(&points, &index, &options.rank, &mut decisions)?;
            part.eval_seconds = t.elapsed().as_secs_f64();
            // One decision per sampled state, in order (`n.max(1)`: with `n = 0` there
            // are no points and no decisions).
            let sampled = index.iter().zip(points.chunks_exact(n.max(1)));
            let mut margin_equilibrated_min = f64::INFINITY;
            for (decision, (&i, q)) in decisions.iter().zip(sampled) {
                let (first, r, again) = (decision.first, &decision.last, decision.rechecked);
                part.verdicts.add(first, r, again, i, q);
                // `min` and `max` by a comparison (NaN is skipped, as `f64::min` skips it,
                // without its NaN test).
                if r.margin_equilibrated < margin_equilibrated_min {
                    margin_equilibrated_min = r.margin_equilibrated;
                }
                if options.growth {
                    let g =
                        growth_at(decider.lyndon()?, q, &options.rank).map_err(|e| match e {
                            AnalysisError::Rank { source, .. } => {
                                AnalysisError::Rank { point: i, source }
                            }
                            other => other,
                        })?;
                    part.growth.add(i, &g);
                }
                part.evaluated += 1;
                part.rank_min = part.rank_min.min(r.rank);
                part.rank_max = part.rank_max.max(r.rank);
                if r.rank == dimension {
                    part.full += 1;
                }
                if r.tangent_dimension != dimension {
                    part.mismatches += 1;
                }
                if r.normal_residual > part.normal_max {
                    part.normal_max = r.normal_residual;
                }
                part.sketch
                    .add(r.margin)
                    .map_err(|_| AnalysisError::Margin {
                        point: i,
                        margin: r.margin,
                    })?;
                if options.keep_margins {
                    part.margins.push(r.margin);
                }
                let better = match &part.worst {
                    None => true,
                    Some(w) => r.margin < w.margin,
                };
                if better {
                    part.worst = Some(Worst {
                        index: i,
                        state: q.to_vec(),
                        margin: r.margin,
                        rank: r.rank,
                    });
                }
            }
            if part.verdicts.total() > 0 {
                part.verdicts.margin_equilibrated_min = margin_equilibrated_min;
            }
            let so_far = done.fetch_add(c1 - c0, Ordering::Relaxed) + (c1 - c0);
            progress(so_far);
            Ok(part)
        })
        .reduce(|| Ok(Partial::empty(dimension)), join_results)?;
    let margins = options.keep_margins.then(|| {
        let mut m = partial.margins;
        m.sort_by(f64::total_cmp);
        m
    });
    let evaluated = partial.evaluated;
    Ok(Sweep {
        dimension,
        depth,
        sample_range: [lo, hi],
        samples: evaluated,
        failed_samples: partial.failed,
        rank_min: if evaluated == 0 { 0 } else { partial.rank_min },
        rank_max: partial.rank_max,
        full_rank_count: partial.full,
        normal_residual_max: partial.normal_max,
        tangent_dimension_mismatches: partial.mismatches,
        worst: partial.worst,
        brackets: decider.labels()?,
        sketch: partial.sketch,
        margins,
        seconds: start.elapsed().as_secs_f64(),
        eval_seconds: partial.eval_seconds,
        verdicts: partial.verdicts,
        growth: options.growth.then_some(partial.growth),
    })
}
