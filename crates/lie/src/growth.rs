//! The growth vector of a distribution at a point and the degree of nonholonomy
//! (Bellaïche, "The tangent space in sub-Riemannian geometry", 1996, §1.4; Murray, Li &
//! Sastry §7.2): with `D^1` the span of the fields and `D^{L+1} = D^L + [D^1, D^L]`, the
//! growth vector at `q` is `(dim D^1(q), dim D^2(q), ..)`, the degree of nonholonomy the
//! smallest `L` with `dim D^L(q) = dim Q`, and `q` is regular when its growth vector is
//! the generic one (the largest, attained on an open dense set).
//!
//! `D^L(q)` is spanned by the Lyndon brackets of length at most `L` (every bracket of
//! length `L` is a combination of them), so the growth vector is the rank of growing
//! prefixes of one compiled [`Analysis`], each decided as
//! [`RankSummary::rank`](crate::rank::RankSummary) is (equilibrated, with the verdict);
//! a point with an ambiguous prefix in `f64` is re-decided in double-double (projected
//! onto `Q` in double-double first: [`Analysis::evaluate_double_double`]).
//!
//! ```
//! use chaplygin_lie::analysis::Analysis;
//! use chaplygin_lie::growth::growth_at;
//! use chaplygin_lie::rank::RankOptions;
//! use chaplygin_lie::reference::car_trailers;
//! let car = car_trailers(1).unwrap().built.symbolic;
//! let analysis = Analysis::lyndon(&car, 3).unwrap();
//! let g = growth_at(&analysis, &[0.0, 0.0, 0.3, -0.2], &RankOptions::default()).unwrap();
//! assert_eq!(g.ranks, vec![2, 3, 4, 4]);
//! assert_eq!(g.degree, Some(3));
//! ```

use crate::analysis::{Analysis, AnalysisError};
use crate::audit::sample_key;
use crate::builtin::{Built, sample_seed};
use crate::double_double::DoubleDouble;
use crate::rank::{KernelScalar, RankOptions, RankVerdict, RankWorkspace};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// The growth vector at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Growth {
    /// `dim Q`.
    pub dimension: usize,
    /// `ranks[L - 1] = dim D^L(q)` for `L = 1..=` the longest bracket compiled.
    pub ranks: Vec<usize>,
    /// The verdict of each rank (full here means `dim D^L = dim T_q Q`).
    pub verdicts: Vec<RankVerdict>,
    /// The smallest `L` with `dim D^L(q) = dim Q` (`None`: not within the lengths
    /// compiled).
    pub degree: Option<usize>,
    /// Whether the ranks were decided in double-double (some prefix was ambiguous in
    /// `f64`).
    pub double_double: bool,
}

impl fmt::Display for Growth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ranks: Vec<String> = self.ranks.iter().map(ToString::to_string).collect();
        write!(
            f,
            "growth vector ({}) of dim Q = {}; ",
            ranks.join(", "),
            self.dimension
        )?;
        match self.degree {
            Some(d) => write!(f, "degree of nonholonomy {d}")?,
            None => write!(f, "not full rank up to length {}", self.ranks.len())?,
        }
        let ambiguous = self
            .verdicts
            .iter()
            .filter(|v| **v == RankVerdict::Ambiguous)
            .count();
        if ambiguous > 0 {
            write!(f, " ({ambiguous} rank(s) still ambiguous)")?;
        }
        if self.double_double {
            write!(f, " [decided in double-double]")?;
        }
        Ok(())
    }
}

/// The ranks of the prefixes `length <= L` of the active brackets, `fields` as
/// [`Analysis::evaluate`] lays them out.
fn prefix_ranks<T: KernelScalar>(
    analysis: &Analysis,
    fields: &[T],
    jacobian: &[T],
    options: &RankOptions,
) -> Result<(Vec<usize>, Vec<RankVerdict>), AnalysisError> {
    let n = analysis.system().state.len();
    let lengths: Vec<usize> = analysis
        .active()
        .iter()
        .filter_map(|&i| analysis.brackets().get(i).map(|b| b.length))
        .collect();
    let longest = analysis
        .brackets()
        .iter()
        .map(|b| b.length)
        .max()
        .unwrap_or(0);
    let mut ws = RankWorkspace::<T>::default();
    let mut subset = Vec::with_capacity(fields.len());
    let (mut ranks, mut verdicts) = (Vec::new(), Vec::new());
    for length in 1..=longest {
        subset.clear();
        for (f, _) in fields
            .chunks_exact(n.max(1))
            .zip(&lengths)
            .filter(|(_, l)| **l <= length)
        {
            subset.extend_from_slice(f);
        }
        let r = ws
            .rank(n, &subset, jacobian, options)
            .map_err(|source| AnalysisError::Rank { point: 0, source })?;
        ranks.push(r.rank);
        verdicts.push(r.verdict);
    }
    Ok((ranks, verdicts))
}

/// The growth vector at `q` up to the longest bracket `analysis` compiled
/// ([`Analysis::lyndon`] with depth `K` gives lengths `1..=K + 1`).
///
/// # Errors
///
/// As [`Analysis::rank_at`].
pub fn growth_at(
    analysis: &Analysis,
    q: &[f64],
    options: &RankOptions,
) -> Result<Growth, AnalysisError> {
    let (fields, jacobian, _) = analysis.evaluate(q)?;
    let (mut ranks, mut verdicts) = prefix_ranks(analysis, &fields, &jacobian, options)?;
    let double_double = verdicts.contains(&RankVerdict::Ambiguous);
    if double_double {
        let (fields, jacobian) = analysis.evaluate_double_double(q)?;
        (ranks, verdicts) = prefix_ranks::<DoubleDouble>(analysis, &fields, &jacobian, options)?;
    }
    let dimension = analysis.system().dimension;
    let degree = ranks.iter().position(|r| *r == dimension).map(|i| i + 1);
    Ok(Growth {
        dimension,
        ranks,
        verdicts,
        degree,
        double_double,
    })
}

/// The samples sharing one growth vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrowthClass {
    /// The growth vector.
    pub ranks: Vec<usize>,
    /// Its degree of nonholonomy (`None`: not full within the lengths compiled).
    pub degree: Option<usize>,
    /// How many samples have it.
    pub count: usize,
    /// Their seeded indices, ascending, the lowest [`NON_GENERIC_LISTED`].
    pub indices: Vec<usize>,
}

/// The growth vectors over seeded samples: the generic one, the histogram of degrees and
/// the non-generic samples. The classes (one per growth vector met) are what merges
/// ([`join`](Self::join)): the other fields are computed from them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrowthSweep {
    /// `dim Q`.
    pub dimension: usize,
    /// Samples evaluated.
    pub samples: usize,
    /// The generic growth vector: the largest rank at each length over the samples
    /// (rank is lower semicontinuous, so the generic value is the largest).
    pub generic: Vec<usize>,
    /// The degree of nonholonomy of the generic growth vector.
    pub generic_degree: Option<usize>,
    /// `(degree, samples)`, ascending (`None`: not full within the lengths compiled).
    pub degrees: Vec<(Option<usize>, usize)>,
    /// Samples decided in double-double.
    pub double_double: usize,
    /// The seeded indices of the samples whose growth vector is not the generic one
    /// (ascending, at most [`NON_GENERIC_LISTED`]), with their growth vectors.
    pub non_generic: Vec<(usize, Vec<usize>)>,
    /// How many samples are not generic in all.
    pub non_generic_count: usize,
    /// The samples by growth vector, ascending.
    pub classes: Vec<GrowthClass>,
}

/// How many non-generic samples a [`GrowthSweep`] lists.
pub const NON_GENERIC_LISTED: usize = 50;

impl GrowthSweep {
    /// No samples yet, of a `Q` of dimension `dimension`.
    pub fn new(dimension: usize) -> Self {
        Self {
            dimension,
            ..Self::default()
        }
    }

    /// Counts sample `index` with growth `growth`.
    pub fn add(&mut self, index: usize, growth: &Growth) {
        self.samples += 1;
        if growth.double_double {
            self.double_double += 1;
        }
        let at = self
            .classes
            .binary_search_by(|c| c.ranks.cmp(&growth.ranks));
        match at {
            Ok(i) => {
                if let Some(c) = self.classes.get_mut(i) {
                    c.count += 1;
                    let k = c.indices.partition_point(|&j| j < index);
                    c.indices.insert(k, index);
                    c.indices.truncate(NON_GENERIC_LISTED);
                }
            }
            Err(i) => self.classes.insert(
                i,
                GrowthClass {
                    ranks: growth.ranks.clone(),
                    degree: growth.degree,
                    count: 1,
                    indices: vec![index],
                },
            ),
        }
        self.summarise();
    }

    /// The sweep of two disjoint sets of samples (two shards): exact.
    pub fn join(mut self, other: Self) -> Self {
        self.dimension = self.dimension.max(other.dimension);
        self.samples += other.samples;
        self.double_double += other.double_double;
        for c in other.classes {
            match self.classes.binary_search_by(|d| d.ranks.cmp(&c.ranks)) {
                Ok(i) => {
                    if let Some(d) = self.classes.get_mut(i) {
                        d.count += c.count;
                        d.indices.extend(c.indices);
                        d.indices.sort_unstable();
                        d.indices.truncate(NON_GENERIC_LISTED);
                    }
                }
                Err(i) => self.classes.insert(i, c),
            }
        }
        self.summarise();
        self
    }

    /// Recomputes the generic vector, the degrees and the non-generic samples from the
    /// classes.
    fn summarise(&mut self) {
        let longest = self
            .classes
            .iter()
            .map(|c| c.ranks.len())
            .max()
            .unwrap_or(0);
        let mut generic = vec![0; longest];
        for c in &self.classes {
            for (m, r) in generic.iter_mut().zip(&c.ranks) {
                *m = (*m).max(*r);
            }
        }
        let mut degrees: BTreeMap<Option<usize>, usize> = BTreeMap::new();
        let mut non_generic = Vec::new();
        let mut non_generic_count = 0;
        for c in &self.classes {
            *degrees.entry(c.degree).or_default() += c.count;
            if c.ranks != generic {
                non_generic_count += c.count;
                non_generic.extend(c.indices.iter().map(|&i| (i, c.ranks.clone())));
            }
        }
        non_generic.sort_by_key(|(i, _)| *i);
        non_generic.truncate(NON_GENERIC_LISTED);
        self.generic_degree = generic
            .iter()
            .position(|r| *r == self.dimension)
            .map(|i| i + 1);
        self.generic = generic;
        self.degrees = degrees.into_iter().collect();
        self.non_generic = non_generic;
        self.non_generic_count = non_generic_count;
    }

    /// Whether `growth` is the generic growth vector of these samples.
    pub fn is_regular(&self, growth: &Growth) -> bool {
        growth.ranks == self.generic
    }
}

impl fmt::Display for GrowthSweep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let generic: Vec<String> = self.generic.iter().map(ToString::to_string).collect();
        writeln!(
            f,
            "generic growth vector ({}) of dim Q = {} over {} samples; degree of nonholonomy {}",
            generic.join(", "),
            self.dimension,
            self.samples,
            self.generic_degree
                .map_or_else(|| "not reached".to_owned(), |d| d.to_string())
        )?;
        for (degree, count) in &self.degrees {
            let d = degree.map_or_else(|| "not full".to_owned(), |d| d.to_string());
            writeln!(f, "  degree {d}: {count} samples")?;
        }
        writeln!(
            f,
            "  {} samples not regular, {} decided in double-double",
            self.non_generic_count, self.double_double
        )?;
        for (index, ranks) in &self.non_generic {
            let r: Vec<String> = ranks.iter().map(ToString::to_string).collect();
            writeln!(f, "  sample {index}: ({})", r.join(", "))?;
        }
        if self.non_generic_count > self.non_generic.len() {
            writeln!(
                f,
                "  ({} more not listed)",
                self.non_generic_count - self.non_generic.len()
            )?;
        }
        Ok(())
    }
}

/// The growth vectors at the samples `0..samples` of seed `seed` (the samples the
/// audit draws with that seed) with the brackets `analysis` compiled for `built`.
///
/// # Errors
///
/// As [`growth_at`], naming the sample index.
pub fn growth_sweep_of(
    analysis: &Analysis,
    built: &Built,
    samples: std::ops::Range<usize>,
    seed: u64,
    options: &RankOptions,
) -> Result<GrowthSweep, AnalysisError> {
    use rayon::prelude::*;
    let key = sample_key(built, seed);
    let dimension = built.symbolic.dimension;
    samples
        .into_par_iter()
        .filter_map(|i| {
            let q = built.sampler.sample(sample_seed(key, i as u64))?;
            Some(
                growth_at(analysis, &q, options)
                    .map(|g| {
                        let mut s = GrowthSweep::new(dimension);
                        s.add(i, &g);
                        s
                    })
                    .map_err(|e| match e {
                        AnalysisError::Rank { source, .. } => {
                            AnalysisError::Rank { point: i, source }
                        }
                        other => other,
                    }),
            )
        })
        .try_reduce(|| GrowthSweep::new(dimension), |a, b| Ok(a.join(b)))
}

/// The growth vectors of `built` at the samples `0..samples` of seed `seed` up to
/// bracket depth `depth` ([`growth_sweep_of`] with [`Analysis::lyndon`]).
///
/// # Errors
///
/// As [`growth_at`], naming the sample index.
pub fn growth_sweep(
    built: &Built,
    depth: usize,
    samples: usize,
    seed: u64,
    options: &RankOptions,
) -> Result<GrowthSweep, AnalysisError> {
    let analysis = Analysis::lyndon(&built.symbolic, depth)?;
    growth_sweep_of(&analysis, built, 0..samples, seed, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{car_trailers, chained_10};

    #[test]
    fn car_with_trailers_has_growth_one_per_length_and_degree_n_plus_2() {
        // Regular points of the car with n trailers: (2, 3, .., n + 3), degree n + 2
        // (Sørdalen 1993); every sample regular away from hitch angles of +-pi/2.
        for n in 1..=3 {
            let built = car_trailers(n).map(|l| l.built);
            let Some(built) = built else {
                panic!("car with {n} trailers loads");
            };
            let sweep = growth_sweep(&built, n + 1, 60, 1, &RankOptions::default());
            let Ok(sweep) = sweep else {
                panic!("{sweep:?}");
            };
            let expected: Vec<usize> = (2..=n + 3).collect();
            assert_eq!(sweep.generic, expected, "{n}");
            assert_eq!(sweep.generic_degree, Some(n + 2));
            assert_eq!(sweep.samples, 60);
            let regular = sweep.degrees.iter().find(|(d, _)| *d == Some(n + 2));
            assert!(regular.is_some_and(|(_, c)| *c >= 55), "{n}: {sweep}");
        }
    }

    #[test]
    fn a_right_hitch_angle_raises_the_degree() {
        // Two trailers with the first hitch angle theta_0 - theta_1 = pi/2: growth
        // (2, 3, 4, 4, 5), degree 5 instead of 4; the last hitch at pi/2 is regular.
        let Some(car) = car_trailers(2) else {
            panic!("loads");
        };
        let a = Analysis::lyndon(&car.built.symbolic, 4);
        let Ok(a) = a else { panic!("compiles") };
        let half_pi = std::f64::consts::FRAC_PI_2;
        let options = RankOptions::default();
        let at = |q: [f64; 5]| growth_at(&a, &q, &options);
        let singular = at([0.0, 0.0, 0.3, 0.3 - half_pi, 0.1]);
        let Ok(g) = singular else {
            panic!("{singular:?}")
        };
        assert_eq!(
            (g.ranks.as_slice(), g.degree),
            (&[2, 3, 4, 4, 5][..], Some(5)),
            "{g}"
        );
        let text = g.to_string();
        assert!(
            text.starts_with("growth vector (2, 3, 4, 4, 5) of dim Q = 5; degree of nonholonomy 5"),
            "{text}"
        );
        let json = serde_json::to_value(&g).map(|v| v["degree"].clone());
        assert_eq!(json.ok(), Some(serde_json::json!(5)));
        let last = at([0.0, 0.0, 0.3, 0.1, 0.1 - half_pi]);
        assert!(matches!(last, Ok(ref g) if g.degree == Some(4)), "{last:?}");
    }

    #[test]
    fn a_prefix_with_exactly_dependent_brackets_converges() {
        // At length 4 the car with 3 trailers has [[g1,g2],g2] = -g1 at this point: the
        // QR of the 7 fields leaves a column at rounding level (norm^2 ~ 1e-310), which
        // the Jacobi rotation must still handle (no overflow of zeta^2).
        let Some(car) = car_trailers(3) else {
            panic!("loads");
        };
        let a = Analysis::lyndon(&car.built.symbolic, 4);
        let Ok(a) = a else { panic!("compiles") };
        let g = growth_at(&a, &[0.0, 0.0, 0.0, 0.2, 0.4, 0.6], &RankOptions::default());
        assert!(
            matches!(g, Ok(ref g) if g.ranks == [2, 3, 4, 5, 6]),
            "{g:?}"
        );
    }

    #[test]
    fn chained_form_is_regular_everywhere() {
        let Some(chained) = chained_10() else {
            panic!("loads");
        };
        let sweep = growth_sweep(&chained.built, 8, 20, 0, &RankOptions::default());
        let Ok(sweep) = sweep else {
            panic!("{sweep:?}")
        };
        assert_eq!(sweep.generic, (2..=10).collect::<Vec<_>>());
        assert_eq!(
            (sweep.non_generic_count, sweep.generic_degree),
            (0, Some(9))
        );
    }
}
