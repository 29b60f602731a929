//! The rank verdicts of the audit at its samples, by one of two evaluation paths chosen
//! per system: the symbolic Lyndon basis compiled to a tape ([`Analysis`]), or the
//! numeric brackets of a small basis of chains and crosses ([`crate::numeric`]), whose
//! cost grows polynomially with the depth, with the Lyndon basis compiled only for the
//! samples the small basis does not decide full.
//!
//! **The choice** ([`PathChoice::Auto`]). The numeric path is taken when the system has
//! no constraints, its words reach `dim Q` at the selection points
//! ([`numeric::select`], [`SELECTION_POINTS`] seeded samples) and the Lyndon tape would
//! cost more per sample than the numeric words. The tape's size is measured, not
//! guessed: the Lyndon basis is built depth by depth and its expression graph counted
//! (each node is one tape instruction); when the count at the target depth, or its
//! extrapolation from the last two depths (the growth ratio of the graph), exceeds
//! [`NUMERIC_WEIGHT`] times the numeric words' operation count
//! ([`NumericBasis::cost`]), the numeric path is taken and no more is built; otherwise
//! the basis built is compiled. Both counts are deterministic, so the choice (and every
//! reported number) depends on the system and the depth alone.
//!
//! **Verdicts on the numeric path.** A sample the numeric words find full in `f64` is
//! full; one they do not is re-evaluated in double-double through the same generic code
//! and found full there, or else decided on the Lyndon basis exactly as on the tape path
//! (`f64`, then double-double for what is ambiguous or, without constraints, deficient).
//! The words lie in the span of the Lyndon brackets of the same length, so a sample full
//! on them is full on the Lyndon basis, and no verdict is worse than the tape path's. The
//! margins reported are those of the path that decided each sample.

use crate::analysis::{Analysis, AnalysisError};
use crate::basis::lyndon_basis;
use crate::builtin::{Built, sample_seed};
use crate::double_double::DoubleDouble;
use crate::numeric::{self, NumericBasis};
use crate::rank::{RankOptions, RankSummary, RankVerdict, RankWorkspace};
use chaplygin_expr::Expr;
use std::sync::OnceLock;

/// Seeded samples at which the numeric words are selected.
pub const SELECTION_POINTS: u64 = 8;

/// The key the selection points are drawn with (`sample_seed(key ^ SELECTION_KEY, i)`,
/// `key` the system's sample key at seed 0): the words do not depend on the audit's seed.
const SELECTION_KEY: u64 = 0x9e37_79b9_7f4a_7c15;

/// Tape instructions per operation of [`NumericBasis::cost`] at equal time: measured on
/// the car with 6 trailers at depth 7 (release build): the tape ~1.2-2.3 ms a sample for
/// 880 461 instructions (~2 ns each), the numeric words 38 us for ~8 000 counted
/// operations (~5 ns each), docs/lie.md "Numeric brackets".
pub const NUMERIC_WEIGHT: f64 = 2.5;

/// How the samples are decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PathChoice {
    /// By cost, as the module documentation says.
    #[default]
    Auto,
    /// The Lyndon basis's tape.
    Tape,
    /// The numeric words first whenever [`numeric::select`] finds a basis.
    Numeric,
}

/// Which path decided a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Path {
    /// The numeric words in `f64`.
    NumericF64,
    /// The numeric words in double-double (`f64` did not find the sample full).
    NumericDoubleDouble,
    /// The Lyndon basis's tape.
    Tape,
}

/// A sample's verdicts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The `f64` verdict of the path that decided.
    pub first: RankVerdict,
    /// The final summary.
    pub last: RankSummary,
    /// Whether `last` was computed in double-double.
    pub rechecked: bool,
    /// Which path decided.
    pub path: Path,
}

/// A system's evaluation path at a depth, with the Lyndon basis compiled on first use.
#[derive(Debug)]
pub struct Decider {
    system: crate::field::SymbolicSystem,
    depth: usize,
    numeric: Option<NumericBasis>,
    lyndon: OnceLock<Result<Analysis, AnalysisError>>,
}

impl Decider {
    /// The path of `built` at `depth` by `choice`.
    ///
    /// # Errors
    ///
    /// Compilation errors ([`AnalysisError::Tape`]) of the letters or, on the tape path,
    /// of the Lyndon basis.
    pub fn new(
        built: &Built,
        depth: usize,
        choice: PathChoice,
        options: &RankOptions,
    ) -> Result<Self, AnalysisError> {
        let system = &built.symbolic;
        let decider = |numeric, lyndon: Option<Result<Analysis, AnalysisError>>| {
            let cell = OnceLock::new();
            if let Some(l) = lyndon {
                let _ = cell.set(l);
            }
            Self {
                system: system.clone(),
                depth,
                numeric,
                lyndon: cell,
            }
        };
        let selected = match choice {
            PathChoice::Tape => None,
            PathChoice::Auto | PathChoice::Numeric => {
                let key = crate::audit::sample_key(built, 0) ^ SELECTION_KEY;
                let points: Vec<Vec<f64>> = (0..SELECTION_POINTS)
                    .filter_map(|i| built.sampler.sample(sample_seed(key, i)))
                    .collect();
                numeric::select(system, depth, &points, options)?
            }
        };
        let lyndon = match (choice, selected) {
            (PathChoice::Numeric, Some(basis)) => return Ok(decider(Some(basis), None)),
            (PathChoice::Auto, Some(basis)) => {
                match lyndon_within(system, depth, NUMERIC_WEIGHT * basis.cost()) {
                    None => return Ok(decider(Some(basis), None)),
                    Some(terms) => Analysis::new(system, terms),
                }
            }
            _ => Analysis::lyndon(system, depth),
        };
        Ok(decider(None, Some(Ok(lyndon?))))
    }

    /// The numeric words, when the samples are decided on them first.
    pub fn numeric(&self) -> Option<&NumericBasis> {
        self.numeric.as_ref()
    }

    /// The Lyndon basis of the depth, compiled (on the first call on the numeric path).
    ///
    /// # Errors
    ///
    /// Its compilation error.
    pub fn lyndon(&self) -> Result<&Analysis, AnalysisError> {
        self.lyndon
            .get_or_init(|| Analysis::lyndon(&self.system, self.depth))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// Whether the Lyndon basis has been compiled.
    pub fn lyndon_compiled(&self) -> bool {
        self.lyndon.get().is_some()
    }

    /// The labels of the brackets the samples are decided on first.
    ///
    /// # Errors
    ///
    /// The Lyndon basis's compilation error (on the tape path).
    pub fn labels(&self) -> Result<Vec<String>, AnalysisError> {
        match &self.numeric {
            Some(basis) => Ok(basis.labels()),
            None => Ok(self.lyndon()?.active_labels()),
        }
    }

    /// The decisions at `points` (states of length `n` consecutively, `index[j]` naming
    /// point `j` in errors), appended to `out`, one per point, in order.
    ///
    /// # Errors
    ///
    /// [`AnalysisError::Rank`] of the Lyndon path, naming `index` of the point; a rank
    /// failure on the numeric words sends the point to the Lyndon basis instead.
    pub fn decide(
        &self,
        points: &[f64],
        index: &[usize],
        options: &RankOptions,
        out: &mut Vec<Decision>,
    ) -> Result<(), AnalysisError> {
        let n = self.system.state.len().max(1);
        let count = (points.len() / n).min(index.len());
        let Some(basis) = &self.numeric else {
            let name = |k: usize| index.get(k).copied().unwrap_or(k);
            let points = points.get(..count * n).unwrap_or_default();
            return self.decide_on_tape(points, &name, options, |_, d| {
                out.push(d);
            });
        };
        let mut slots: Vec<Option<Decision>> = vec![None; count];
        let mut rest: Vec<usize> = Vec::new();
        let p = basis.words().len();
        let mut ws = RankWorkspace::default();
        let mut wide = RankWorkspace::<DoubleDouble>::default();
        let mut values = vec![0.0; p * n];
        let mut wide_values = vec![DoubleDouble::default(); p * n];
        for (j, slot) in slots.iter_mut().enumerate() {
            let q = points.get(j * n..(j + 1) * n).unwrap_or_default();
            basis.evaluate(q, &mut values);
            let Ok(first) = ws.rank(n, &values, &[], options) else {
                rest.push(j);
                continue;
            };
            if first.verdict == RankVerdict::Full {
                *slot = Some(Decision {
                    first: first.verdict,
                    last: first,
                    rechecked: false,
                    path: Path::NumericF64,
                });
                continue;
            }
            let qd: Vec<DoubleDouble> = q.iter().map(|&x| DoubleDouble::from(x)).collect();
            basis.evaluate(&qd, &mut wide_values);
            match wide.rank(n, &wide_values, &[], options) {
                Ok(last) if last.verdict == RankVerdict::Full => {
                    *slot = Some(Decision {
                        first: first.verdict,
                        last,
                        rechecked: true,
                        path: Path::NumericDoubleDouble,
                    });
                }
                _ => rest.push(j),
            }
        }
        if !rest.is_empty() {
            let gathered: Vec<f64> = rest
                .iter()
                .flat_map(|&j| points.get(j * n..(j + 1) * n).unwrap_or_default())
                .copied()
                .collect();
            let name = |k: usize| {
                rest.get(k)
                    .and_then(|&r| index.get(r))
                    .copied()
                    .unwrap_or(k)
            };
            self.decide_on_tape(&gathered, &name, options, |k, d| {
                if let Some(slot) = rest.get(k).and_then(|&j| slots.get_mut(j)) {
                    *slot = Some(d);
                }
            })?;
        }
        // Every point has its decision: the tape gives one for each point sent to it.
        out.extend(slots.into_iter().flatten());
        Ok(())
    }

    /// The states `points` (of length `n` consecutively; `name(k)` names point `k` in
    /// errors) on the Lyndon basis's tape, each decision given to `emit` with its point
    /// (in order):
    /// `f64` in batches, then in double-double (in groups,
    /// [`Analysis::rank_many_double_double`]) what `f64` finds ambiguous and, without
    /// constraints, deficient (with constraints a deficient sample keeps its `f64`
    /// verdict: the projected recheck costs ~23x the sample on a row deficient
    /// everywhere, docs/lie.md).
    fn decide_on_tape(
        &self,
        points: &[f64],
        name: &dyn Fn(usize) -> usize,
        options: &RankOptions,
        mut emit: impl FnMut(usize, Decision),
    ) -> Result<(), AnalysisError> {
        let n = self.system.state.len().max(1);
        let lyndon = self.lyndon()?;
        let unconstrained = lyndon.constraint_count() == 0;
        let mut ws = lyndon.workspace();
        let mut summaries = Vec::with_capacity(points.len() / n);
        lyndon
            .rank_batch(points, options, &mut ws, &mut summaries)
            .map_err(|e| match e {
                AnalysisError::Rank { point, source } => AnalysisError::Rank {
                    point: name(point),
                    source,
                },
                other => other,
            })?;
        let again = |s: &RankSummary| match s.verdict {
            RankVerdict::Full => false,
            RankVerdict::Ambiguous => true,
            RankVerdict::Deficient => unconstrained,
        };
        let wanted: Vec<&[f64]> = summaries
            .iter()
            .zip(points.chunks_exact(n))
            .filter(|(s, _)| again(s))
            .map(|(_, q)| q)
            .collect();
        let mut wide = lyndon.rank_many_double_double(&wanted, options).into_iter();
        for (k, (s, q)) in summaries.iter().zip(points.chunks_exact(n)).enumerate() {
            let rechecked = again(s);
            let last = match rechecked {
                true => wide
                    .next()
                    .unwrap_or_else(|| lyndon.rank_at_double_double(q, options))
                    .map_err(|e| match e {
                        AnalysisError::Rank { source, .. } => AnalysisError::Rank {
                            point: name(k),
                            source,
                        },
                        other => other,
                    })?,
                false => *s,
            };
            emit(
                k,
                Decision {
                    first: s.verdict,
                    last,
                    rechecked,
                    path: Path::Tape,
                },
            );
        }
        Ok(())
    }
}

/// The Lyndon basis of `system` up to `depth` when its expression graph stays within
/// `budget` nodes, `None` as soon as the graph at some depth, or its extrapolation to
/// `depth` at the growth ratio of the last two depths, exceeds it.
fn lyndon_within(
    system: &crate::field::SymbolicSystem,
    depth: usize,
    budget: f64,
) -> Option<Vec<crate::basis::BracketTerm>> {
    let mut previous: Option<f64> = None;
    for d in 0..=depth {
        let terms = lyndon_basis(system, d);
        let outputs: Vec<Expr> = terms.iter().flat_map(|t| t.field.iter().cloned()).collect();
        let nodes = Expr::topological(&outputs).len() as f64;
        let ratio = previous.map_or(1.0, |p| (nodes / p.max(1.0)).max(1.0));
        let projected = nodes * ratio.powi((depth - d) as i32);
        if projected > budget {
            return None;
        }
        if d == depth {
            return Some(terms);
        }
        previous = Some(nodes);
    }
    None
}
