//! A system's bracket set compiled to one tape, with the rank of the distribution it
//! spans at one point ([`Analysis::rank_at`]) or at many ([`Analysis::rank_batch`]).
//!
//! Chow's condition (Section 2.10) for a driftless system and the accessibility rank
//! condition (Theorem 2.1) for a system with drift are the same computation: the rank of
//! the chosen brackets (for a system with drift, `f` is a letter of the alphabet) in
//! `T_q Q`, compared with `dim Q`.

use crate::basis::{BracketTerm, lyndon_basis};
use crate::double_double::DoubleDouble;
use crate::field::SymbolicSystem;
use crate::rank::{LaneRank, RankError, RankOptions, RankSummary, RankWorkspace};
use crate::tape::{BatchScratch, LANES, Tape, TapeError};
use chaplygin_expr::Real;
use serde::Serialize;
use thiserror::Error;

/// Errors of the analysis.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Compilation failed (a symbol without a value).
    #[error(transparent)]
    Tape(#[from] TapeError),
    /// A point or field of the wrong length.
    #[error("{what}: expected {expected} components, found {found}")]
    Dimension {
        /// Which vector.
        what: String,
        /// The system's state dimension.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// A point off the configuration manifold.
    #[error("the point is off Q: constraint {index} = {residual:e} (tolerance {tolerance:e})")]
    OffManifold {
        /// Which constraint.
        index: usize,
        /// Its value.
        residual: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// A bracket that is not finite at the point (a field singular there, e.g. `1/x` at
    /// `x = 0`): no rank or verdict can be given.
    #[error("the bracket {bracket} is not finite at this point")]
    NotFinite {
        /// The bracket's label.
        bracket: String,
    },
    /// Sussmann's check needs an equilibrium: `f(q0) = 0`.
    #[error("not an equilibrium: |f(q0)| = {residual:e} (tolerance {tolerance:e})")]
    NotEquilibrium {
        /// `|f(q0)|`.
        residual: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// The rank kernel gave a margin that is not a finite number `>= 0` at a point.
    #[error("rank at point {point}: margin {} is not a finite number >= 0", chaplygin_geometry::Num(*.margin))]
    Margin {
        /// Which point (as for [`AnalysisError::Rank`]).
        point: usize,
        /// The margin.
        margin: f64,
    },
    /// The rank computation failed at a point.
    #[error("rank at point {point}: {source}")]
    Rank {
        /// Which point: its index in the batch ([`Analysis::rank_batch`]), in the sweep
        /// (the audit), 0 for [`Analysis::rank_at`].
        point: usize,
        /// Why.
        source: RankError,
    },
}

/// The rank report at one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RankReport {
    /// `dim Q` as the system states it.
    pub dimension: usize,
    /// The summary (tangent dimension found, rank, margin, normal residual).
    pub summary: RankSummary,
    /// The singular values, descending.
    pub singular_values: Vec<f64>,
    /// The labels of the brackets used (identically zero ones left out).
    pub brackets: Vec<String>,
    /// Whether `rank == dim Q` (Chow / accessibility rank condition at this point).
    pub full_rank: bool,
}

/// Buffers for [`Analysis::rank_batch`], one per thread.
#[derive(Debug, Clone)]
pub struct BatchWorkspace {
    scratch: BatchScratch,
    rank: RankWorkspace,
    lanes: Box<LaneRank<GROUP>>,
    fields: Vec<f64>,
    jac: Vec<f64>,
}

/// Points per group of [`Analysis::rank_many_double_double`]. Measured on the car with 6
/// trailers (`benches/lie`, `double_double_rank_group`): 8, 16 and 32 lanes give 111,
/// 136 and 126 rechecks/s (71 rechecks/s one at a time); 16 double-double lanes of its
/// 54 796 registers are 14 MB.
pub const WIDE_LANES: usize = 16;

/// Lanes per rank kernel call (a divisor of [`LANES`]). Measured (`bench-lie`, one
/// thread, audit samples/s, 32-lane tape): 16 lanes give the knife edge, the rolling disk
/// and the ball 14%, 5% and 5% more than 32; 8 lanes lose 6% on the ball against 16.
const GROUP: usize = 16;

thread_local! {
    static RANK_WORKSPACE: std::cell::RefCell<RankWorkspace> =
        std::cell::RefCell::new(RankWorkspace::default());
}

/// Bracket values, constraint Jacobian and constraint values at one point.
pub type Evaluated = (Vec<f64>, Vec<f64>, Vec<f64>);

/// A system with a chosen set of brackets, compiled.
#[derive(Debug, Clone)]
pub struct Analysis {
    system: SymbolicSystem,
    brackets: Vec<BracketTerm>,
    active: Vec<usize>,
    tape: Tape,
    /// The constraint Jacobian (`k x n`) and the constraint values alone: what the
    /// projection onto `Q` in double-double evaluates at each step.
    constraint_tape: Tape,
    n: usize,
    k: usize,
}

thread_local! {
    static WIDE_WORKSPACE: std::cell::RefCell<RankWorkspace<DoubleDouble>> =
        std::cell::RefCell::new(RankWorkspace::default());
}

impl Analysis {
    /// Compiles `brackets` of `system` together with its constraint Jacobian.
    /// Identically zero brackets are kept in [`brackets`](Self::brackets) but not
    /// evaluated.
    pub fn new(system: &SymbolicSystem, brackets: Vec<BracketTerm>) -> Result<Self, AnalysisError> {
        let n = system.state.len();
        for b in &brackets {
            if b.field.len() != n {
                return Err(AnalysisError::Dimension {
                    what: format!("bracket {}", b.label),
                    expected: n,
                    found: b.field.len(),
                });
            }
        }
        let active: Vec<usize> = brackets
            .iter()
            .enumerate()
            .filter(|(_, b)| !b.is_identically_zero())
            .map(|(i, _)| i)
            .collect();
        let jac = system.constraint_jacobian();
        let k = jac.len();
        let mut constraint_outputs = Vec::with_capacity(k * n + k);
        for row in &jac {
            constraint_outputs.extend(row.iter().cloned());
        }
        constraint_outputs.extend(system.constraints.iter().cloned());
        let mut outputs = Vec::with_capacity(active.len() * n + constraint_outputs.len());
        for b in brackets.iter().filter(|b| !b.is_identically_zero()) {
            outputs.extend(b.field.iter().cloned());
        }
        outputs.extend(constraint_outputs.iter().cloned());
        let params = system.parameters.clone();
        let parameter = |name: &str| params.iter().find(|(p, _)| p == name).map(|(_, v)| *v);
        let tape = Tape::compile(&outputs, &system.state, &parameter)?;
        let constraint_tape = Tape::compile(&constraint_outputs, &system.state, &parameter)?;
        Ok(Self {
            system: system.clone(),
            brackets,
            active,
            tape,
            constraint_tape,
            n,
            k,
        })
    }

    /// The Lyndon basis up to `depth` ([`lyndon_basis`]), compiled.
    pub fn lyndon(system: &SymbolicSystem, depth: usize) -> Result<Self, AnalysisError> {
        Self::new(system, lyndon_basis(system, depth))
    }

    /// The system.
    pub fn system(&self) -> &SymbolicSystem {
        &self.system
    }

    /// All brackets (including identically zero ones).
    pub fn brackets(&self) -> &[BracketTerm] {
        &self.brackets
    }

    /// The labels of the evaluated (not identically zero) brackets.
    pub fn active_labels(&self) -> Vec<String> {
        // `active` holds indices into `brackets` (made so by `new`).
        self.active
            .iter()
            .filter_map(|&i| self.brackets.get(i))
            .map(|b| b.label.clone())
            .collect()
    }

    /// The indices (into [`brackets`](Self::brackets)) of the evaluated brackets.
    pub fn active(&self) -> &[usize] {
        &self.active
    }

    /// The number of constraints `c(q) = 0` defining `Q` (0: `Q` is an open set of
    /// `R^n`).
    pub fn constraint_count(&self) -> usize {
        self.k
    }

    /// The compiled tape.
    pub fn tape(&self) -> &Tape {
        &self.tape
    }

    fn check_len(&self, q: &[f64]) -> Result<(), AnalysisError> {
        if q.len() == self.n {
            Ok(())
        } else {
            Err(AnalysisError::Dimension {
                what: "state".into(),
                expected: self.n,
                found: q.len(),
            })
        }
    }

    /// Evaluates at `q`: the active brackets (`active.len() x n`, field-major), the
    /// constraint Jacobian (`k x n`) and the constraint values (`k`).
    pub fn evaluate(&self, q: &[f64]) -> Result<Evaluated, AnalysisError> {
        self.check_len(q)?;
        let mut out = vec![0.0; self.tape.n_outputs()];
        self.tape.eval(q, &mut out, &mut Vec::new());
        let nf = self.active.len() * self.n;
        let nj = self.k * self.n;
        let constraints = out.split_off(nf + nj);
        let jac = out.split_off(nf);
        Ok((out, jac, constraints))
    }

    /// Checks that `q` lies on `Q`: every constraint within `tolerance`.
    pub fn check_on_manifold(&self, q: &[f64], tolerance: f64) -> Result<(), AnalysisError> {
        let (_, _, c) = self.evaluate(q)?;
        for (index, residual) in c.into_iter().enumerate() {
            if residual.is_nan() || residual.abs() > tolerance {
                return Err(AnalysisError::OffManifold {
                    index,
                    residual,
                    tolerance,
                });
            }
        }
        Ok(())
    }

    /// The rank of the brackets at `q` in `T_q Q`, with singular values and margin.
    ///
    /// # Errors
    ///
    /// [`AnalysisError::Dimension`] for a state of the wrong length,
    /// [`AnalysisError::Rank`] when the rank computation fails ([`RankError`]).
    pub fn rank_at(&self, q: &[f64], options: &RankOptions) -> Result<RankReport, AnalysisError> {
        let (fields, jac, _) = self.evaluate(q)?;
        // One workspace per thread: no allocation per point once warmed up.
        let (summary, singular_values) = RANK_WORKSPACE
            .with(|cell| {
                let mut fresh = RankWorkspace::default();
                let mut guard = cell.try_borrow_mut();
                let ws = match guard {
                    Ok(ref mut ws) => &mut **ws,
                    Err(_) => &mut fresh,
                };
                let summary = ws.rank(self.n, &fields, &jac, options);
                summary.map(|s| (s, ws.singular_values().to_vec()))
            })
            .map_err(|source| AnalysisError::Rank { point: 0, source })?;
        Ok(RankReport {
            dimension: self.system.dimension,
            summary,
            singular_values,
            brackets: self.active_labels(),
            full_rank: summary.rank == self.system.dimension,
        })
    }

    /// [`evaluate`](Self::evaluate) in double-double: the same tape run on
    /// [`DoubleDouble`] ([`Tape::eval`]): the active brackets and the constraint
    /// Jacobian. With constraints, at `q` moved onto `Q` in double-double first: up to
    /// three minimum-norm Gauss-Newton steps `q -= J^T (J J^T)^-1 c(q)` (from an `f64`
    /// sample, whose constraints are at `f64` rounding, one step reaches double-double
    /// rounding), each on a tape of the constraints and their Jacobian alone, and the
    /// brackets once, at the projected point; without, at `q` taken as exact.
    ///
    /// # Errors
    ///
    /// [`AnalysisError::Dimension`] for a state of the wrong length.
    pub fn evaluate_double_double(
        &self,
        q: &[f64],
    ) -> Result<(Vec<DoubleDouble>, Vec<DoubleDouble>), AnalysisError> {
        self.check_len(q)?;
        let mut inputs: Vec<DoubleDouble> = q.iter().map(|&x| DoubleDouble::from_f64(x)).collect();
        let mut registers = Vec::new();
        let nf = self.active.len() * self.n;
        let nj = self.k * self.n;
        // Onto Q in double-double: an f64 sample satisfies the constraints only to f64
        // rounding, and off Q brackets that are dependent on it need not be.
        if self.k > 0 {
            let mut constraints = vec![DoubleDouble::default(); self.constraint_tape.n_outputs()];
            for _ in 0..PROJECTION_STEPS {
                self.constraint_tape
                    .eval(&inputs, &mut constraints, &mut registers);
                let (jac, c) = constraints.split_at(nj.min(constraints.len()));
                let Some(step) = min_norm_step(jac, c, self.n) else {
                    break;
                };
                for (x, d) in inputs.iter_mut().zip(&step) {
                    *x -= *d;
                }
            }
        }
        let mut out = vec![DoubleDouble::default(); self.tape.n_outputs()];
        self.tape.eval(&inputs, &mut out, &mut registers);
        out.truncate(nf + nj);
        let jac = out.split_off(nf);
        Ok((out, jac))
    }

    /// The rank at `q` with the brackets and the constraint Jacobian evaluated in
    /// double-double ([`evaluate_double_double`](Self::evaluate_double_double)) and the
    /// rank kernel run on [`DoubleDouble`], its tolerances scaled to that precision
    /// ([`KernelScalar`](crate::rank::KernelScalar)): how a point that `f64` leaves
    /// [`Ambiguous`](crate::rank::RankVerdict::Ambiguous) is re-decided.
    ///
    /// With constraints, `q` is first projected onto `Q` in double-double
    /// ([`evaluate_double_double`](Self::evaluate_double_double)): an `f64` sample is on
    /// `Q` only to `f64` rounding, and brackets that depend on each other on `Q` do not
    /// off it.
    ///
    /// # Errors
    ///
    /// As [`rank_at`](Self::rank_at).
    pub fn rank_at_double_double(
        &self,
        q: &[f64],
        options: &RankOptions,
    ) -> Result<RankSummary, AnalysisError> {
        let (fields, jac) = self.evaluate_double_double(q)?;
        WIDE_WORKSPACE
            .with(|cell| {
                let mut fresh = RankWorkspace::default();
                let mut guard = cell.try_borrow_mut();
                let ws = match guard {
                    Ok(ref mut ws) => &mut **ws,
                    Err(_) => &mut fresh,
                };
                ws.rank(self.n, &fields, &jac, options)
            })
            .map_err(|source| AnalysisError::Rank { point: 0, source })
    }

    /// [`rank_at_double_double`](Self::rank_at_double_double) at many points, one result
    /// per point in order. Without constraints the points go [`WIDE_LANES`] at a time
    /// through the tape ([`Tape::eval_lanes`]) and the rank kernel
    /// ([`LaneRank`] on [`DoubleDouble`]), which read their instructions once per group:
    /// each lane computes what the single point computes, so the results are bitwise
    /// those of [`rank_at_double_double`](Self::rank_at_double_double) (a lane the kernel
    /// flags is recomputed alone). With constraints (a projection onto `Q` per point)
    /// each point is rechecked alone.
    pub fn rank_many_double_double(
        &self,
        points: &[&[f64]],
        options: &RankOptions,
    ) -> Vec<Result<RankSummary, AnalysisError>> {
        let mut out = Vec::with_capacity(points.len());
        if self.k > 0 {
            out.extend(
                points
                    .iter()
                    .map(|q| self.rank_at_double_double(q, options)),
            );
            return out;
        }
        let zero = [DoubleDouble::default(); WIDE_LANES];
        let mut registers = Vec::new();
        let mut values = vec![zero; self.tape.n_outputs()];
        let mut lanes = Box::<LaneRank<WIDE_LANES, DoubleDouble>>::default();
        let p = self.active.len();
        for group in points.chunks(WIDE_LANES) {
            // A group costs its WIDE_LANES lanes however many are used, about what
            // WIDE_LANES / 2 points cost alone (the figures above): fewer go alone.
            if group.len() < WIDE_LANES / 2 || group.iter().any(|q| q.len() != self.n) {
                out.extend(group.iter().map(|q| self.rank_at_double_double(q, options)));
                continue;
            }
            // Unused lanes repeat the first point (valid input, ignored).
            let coordinate = |l: usize, i: usize| {
                let q = group.get(l).or(group.first());
                DoubleDouble::from(q.and_then(|q| q.get(i)).copied().unwrap_or(0.0))
            };
            let inputs: Vec<[DoubleDouble; WIDE_LANES]> = (0..self.n)
                .map(|i| std::array::from_fn(|l| coordinate(l, i)))
                .collect();
            self.tape.eval_lanes(&inputs, &mut values, &mut registers);
            let field = |o: usize| values.get(o).copied().unwrap_or(zero);
            lanes.load(self.n, 0, p, field, |_| zero);
            let ok = lanes.run(options);
            for (l, q) in group.iter().enumerate() {
                out.push(match (ok.get(l), lanes.summaries.get(l)) {
                    (Some(true), Some(s)) => {
                        s.map_err(|source| AnalysisError::Rank { point: 0, source })
                    }
                    _ => self.rank_at_double_double(q, options),
                });
            }
        }
        out
    }

    /// Buffers for [`rank_batch`](Self::rank_batch).
    pub fn workspace(&self) -> BatchWorkspace {
        BatchWorkspace {
            scratch: self.tape.batch_scratch(),
            rank: RankWorkspace::default(),
            lanes: Box::default(),
            fields: Vec::new(),
            jac: Vec::new(),
        }
    }

    /// Rank summaries at many points (`points` holds `m` states of length `n`
    /// consecutively), appended to `out`; evaluated [`LANES`] points per tape pass.
    /// A trailing partial state (`points.len()` not a multiple of `n`) is ignored.
    ///
    /// # Errors
    ///
    /// [`AnalysisError::Rank`] with the index of the first point whose rank computation
    /// fails ([`RankError`]); `out` then holds the summaries of the points before it.
    pub fn rank_batch(
        &self,
        points: &[f64],
        options: &RankOptions,
        ws: &mut BatchWorkspace,
        out: &mut Vec<RankSummary>,
    ) -> Result<(), AnalysisError> {
        let n = self.n;
        let p = self.active.len();
        if n == 0 {
            // No state has coordinates: nothing to evaluate (and no chunk size).
            return Ok(());
        }
        let first = out.len();
        for chunk in points.chunks(n * LANES) {
            let m = chunk.len() / n;
            if m == 0 {
                break;
            }
            {
                let inputs = self.tape.batch_inputs(&mut ws.scratch);
                for (i, lane) in inputs.iter_mut().enumerate() {
                    for (l, v) in lane.iter_mut().enumerate() {
                        // Unused lanes repeat the first point (valid input, ignored).
                        let src = if l < m { l } else { 0 };
                        // In range: `src < m` and `i < n`, `m * n <= chunk.len()`.
                        if let Some(&x) = chunk.get(src * n + i) {
                            *v = x;
                        }
                    }
                }
            }
            self.tape.run_batch(&mut ws.scratch);
            // All lanes at once (structure of arrays, straight from the registers);
            // lanes flagged by the kernel (constraint gradients of a lower rank than the
            // other lanes') are recomputed alone, exactly as `rank_at` does.
            // Groups of GROUP lanes: a group's lane vectors stay in registers.
            let mut ok = [false; LANES];
            let mut summaries = [Ok(RankSummary::default()); LANES];
            {
                let (tape, scratch) = (&self.tape, &ws.scratch);
                let groups = ok
                    .chunks_exact_mut(GROUP)
                    .zip(summaries.chunks_exact_mut(GROUP))
                    .enumerate()
                    .take(m.div_ceil(GROUP));
                for (g, (group_ok, group_summaries)) in groups {
                    #[allow(
                        clippy::indexing_slicing,
                        reason = "`g < m.div_ceil(GROUP) <= LANES / GROUP` (`m <= LANES`, \
                                  `GROUP` divides `LANES`), so the group's lanes lie in the \
                                  `LANES` of an output; kept as a slice copy, which the \
                                  compiler inlines into `load` (a checked copy does not)"
                    )]
                    let pick = |o: usize| {
                        let mut v = [0.0; GROUP];
                        v.copy_from_slice(
                            &tape.batch_output(scratch, o)[g * GROUP..(g + 1) * GROUP],
                        );
                        v
                    };
                    let lanes_ok =
                        ws.lanes
                            .load_and_run((n, self.k, p), pick, |o| pick(p * n + o), options);
                    // `run` leaves one summary per lane; lanes without one stay not ok.
                    if let Some(lane_summaries) = ws.lanes.summaries.get(..GROUP) {
                        group_ok.copy_from_slice(&lanes_ok);
                        group_summaries.copy_from_slice(lane_summaries);
                    }
                }
            }
            for (l, lane_ok) in ok.iter().enumerate().take(m) {
                let summary = match summaries.get(l) {
                    Some(s) if *lane_ok => *s,
                    _ => {
                        ws.fields.clear();
                        self.tape.gather(&ws.scratch, 0..p * n, l, &mut ws.fields);
                        ws.jac.clear();
                        self.tape
                            .gather(&ws.scratch, p * n..(p + self.k) * n, l, &mut ws.jac);
                        ws.rank.rank(n, &ws.fields, &ws.jac, options)
                    }
                };
                let point = out.len() - first;
                out.push(summary.map_err(|source| AnalysisError::Rank { point, source })?);
            }
        }
        Ok(())
    }
}

/// Gauss-Newton steps of [`Analysis::evaluate_double_double`] onto `Q`.
const PROJECTION_STEPS: usize = 3;

/// The minimum-norm step `J^T (J J^T)^-1 c` for the `k x n` Jacobian `jac` (rows) and
/// the constraint values `c`, in double-double (Gaussian elimination with partial
/// pivoting on the `k x k` Gram matrix); `None` when `c` is already 0 or the Gram
/// matrix is singular (dependent constraint gradients: the point stays where it is).
fn min_norm_step(jac: &[DoubleDouble], c: &[DoubleDouble], n: usize) -> Option<Vec<DoubleDouble>> {
    let k = c.len();
    if k == 0 || jac.len() != k * n || c.iter().all(|x| *x == DoubleDouble::default()) {
        return None;
    }
    let row = |i: usize| jac.get(i * n..(i + 1) * n).unwrap_or_default();
    let dot = |a: &[DoubleDouble], b: &[DoubleDouble]| {
        a.iter()
            .zip(b)
            .fold(DoubleDouble::default(), |s, (x, y)| s + *x * *y)
    };
    // The augmented Gram system [J J^T | c], eliminated in place.
    let mut m: Vec<Vec<DoubleDouble>> = (0..k)
        .map(|i| {
            let mut r: Vec<DoubleDouble> = (0..k).map(|j| dot(row(i), row(j))).collect();
            r.push(c.get(i).copied().unwrap_or_default());
            r
        })
        .collect();
    let scale = m
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.get(i))
        .fold(0.0_f64, |s, x| s.max(x.abs().hi()));
    for col in 0..k {
        let pivot = (col..k).max_by(|&a, &b| {
            let v = |i: usize| {
                m.get(i)
                    .and_then(|r| r.get(col))
                    .map_or(0.0, |x| x.abs().hi())
            };
            v(a).total_cmp(&v(b))
        })?;
        m.swap(col, pivot);
        let p = *m.get(col)?.get(col)?;
        if p.abs().hi() <= 1e-28 * scale {
            return None;
        }
        let pivot_row = m.get(col)?.clone();
        for (i, r) in m.iter_mut().enumerate() {
            if i == col {
                continue;
            }
            let f = *r.get(col)? / p;
            for (x, y) in r.iter_mut().zip(&pivot_row).skip(col) {
                *x -= f * *y;
            }
        }
    }
    let y: Vec<DoubleDouble> = m
        .iter()
        .enumerate()
        .map(|(i, r)| Some(*r.get(k)? / *r.get(i)?))
        .collect::<Option<_>>()?;
    Some(
        (0..n)
            .map(|j| {
                (0..k).fold(DoubleDouble::default(), |s, i| {
                    s + y.get(i).copied().unwrap_or_default()
                        * jac.get(i * n + j).copied().unwrap_or_default()
                })
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use chaplygin_expr::Expr;
    use chaplygin_expr::parse::parse;

    fn system(controls: &[[&str; 3]]) -> SymbolicSystem {
        SymbolicSystem {
            name: "test".into(),
            state: vec!["x".into(), "y".into(), "z".into()],
            drift: None,
            controls: controls
                .iter()
                .map(|g| {
                    g.iter()
                        .map(|t| parse(t).unwrap_or_else(|_| Expr::constant(f64::NAN)))
                        .collect()
                })
                .collect(),
            constraints: vec![],
            dimension: 3,
            parameters: vec![],
        }
    }

    #[test]
    fn not_controllable_at_every_depth() {
        let s = system(&[["1", "0", "0"], ["0", "1", "0"]]);
        for depth in 0..5 {
            let a = Analysis::lyndon(&s, depth);
            let r = a.and_then(|a| a.rank_at(&[0.3, -0.2, 0.9], &RankOptions::default()));
            assert!(
                matches!(r, Ok(ref r) if r.summary.rank == 2 && !r.full_rank),
                "depth {depth}: {r:?}"
            );
        }
    }

    #[test]
    fn rank_needs_depth_two_at_x_zero() {
        let s = system(&[["1", "0", "0"], ["0", "1", "x^2"]]);
        let q = [0.0, 0.4, -1.0];
        let rank = |depth| {
            Analysis::lyndon(&s, depth)
                .and_then(|a| a.rank_at(&q, &RankOptions::default()))
                .map(|r| r.summary.rank)
        };
        assert_eq!(rank(1), Ok(2));
        assert_eq!(rank(2), Ok(3));
        // Away from x = 0 depth 1 already suffices.
        let r1 = Analysis::lyndon(&s, 1)
            .and_then(|a| a.rank_at(&[0.5, 0.0, 0.0], &RankOptions::default()));
        assert!(matches!(r1, Ok(r) if r.summary.rank == 3));
    }

    #[test]
    fn batch_equals_single_point_and_the_reference_on_every_builtin() {
        use crate::builtin::{build, every_formulation, sample_seed};
        let requests = every_formulation();
        let options = RankOptions::default();
        for request in &requests {
            let built = build(request);
            assert!(built.is_ok(), "{request:?}");
            let Ok(built) = built else { continue };
            let a = Analysis::lyndon(&built.symbolic, built.depth);
            assert!(a.is_ok(), "{request:?}");
            let Ok(a) = a else { continue };
            // 40 points: one full batch of 32 and a partial one.
            let points: Vec<f64> = (0..40u64)
                .filter_map(|i| built.sampler.sample(sample_seed(5, i)))
                .flatten()
                .collect();
            let mut ws = a.workspace();
            let mut out = Vec::new();
            assert_eq!(a.rank_batch(&points, &options, &mut ws, &mut out), Ok(()));
            assert_eq!(out.len() * a.n, points.len());
            for (q, fast) in points.chunks(a.n).zip(&out) {
                let single = a.rank_at(q, &options);
                assert!(
                    matches!(single, Ok(ref s) if s.summary == *fast),
                    "{request:?}"
                );
                let Ok(single) = single else { continue };
                let Ok((fields, jac, _)) = a.evaluate(q) else {
                    continue;
                };
                // An independent reference (nalgebra's SVDs of `C` and `P F`).
                let (d, sv, normal) =
                    crate::rank::reference(a.n, &fields, &jac, options.constraint_tolerance);
                let what = format!("{} on {} at {q:?}", built.system, built.surface);
                assert_eq!(fast.tangent_dimension, d, "{what}");
                let s_max = sv.first().copied().unwrap_or(0.0);
                let rank = sv
                    .iter()
                    .filter(|s| **s > options.tolerance * s_max)
                    .count();
                assert_eq!(fast.rank, rank, "{what}");
                for (x, y) in single.singular_values.iter().zip(&sv) {
                    assert!((x - y).abs() <= 1e-12 * s_max, "{what}: {x} vs {y}");
                }
                let margin = sv.last().copied().unwrap_or(0.0) / s_max;
                assert!((fast.margin - margin).abs() <= 1e-10, "{what}");
                assert!((fast.s_max - s_max).abs() <= 1e-12 * s_max, "{what}");
                assert!((fast.normal_residual - normal).abs() <= 1e-12, "{what}");
            }
        }
    }

    #[test]
    fn batch_equals_single_point() {
        let s = system(&[["1", "0", "-y/2"], ["0", "1", "x/2"]]);
        let Ok(a) = Analysis::lyndon(&s, 1) else {
            return;
        };
        let pts: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.01 - 0.5).collect();
        let pts = &pts[..99];
        let mut ws = a.workspace();
        let mut out = Vec::new();
        assert_eq!(
            a.rank_batch(pts, &RankOptions::default(), &mut ws, &mut out),
            Ok(())
        );
        assert_eq!(out.len(), 33);
        for (q, r) in pts.chunks(3).zip(&out) {
            let single = a.rank_at(q, &RankOptions::default());
            assert!(matches!(single, Ok(ref s) if s.summary == *r));
        }
    }

    #[test]
    fn batch_ignores_a_trailing_partial_state() {
        let s = system(&[["1", "0", "-y/2"], ["0", "1", "x/2"]]);
        let Ok(a) = Analysis::lyndon(&s, 1) else {
            return;
        };
        let mut ws = a.workspace();
        // 32 states and one coordinate more (a full batch), then 2 and 2 more.
        for (len, states) in [(97, 32), (8, 2), (2, 0)] {
            let pts: Vec<f64> = (0..len).map(|i| f64::from(i) * 0.01).collect();
            let mut out = Vec::new();
            assert_eq!(
                a.rank_batch(&pts, &RankOptions::default(), &mut ws, &mut out),
                Ok(())
            );
            assert_eq!(out.len(), states, "{len} values");
        }
    }
}
