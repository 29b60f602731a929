//! Lie brackets evaluated numerically at a point from truncated Taylor series of the
//! fields along a flow, with no symbolic derivative beyond the first: the evaluation
//! path whose cost grows polynomially with the bracket length.
//!
//! **Chains.** Let `x(t)` be the integral curve of the letter `a` through `q`
//! (`x' = a(x)`, `x(0) = q`) and `W_k(t) = (ad_a^k b)(x(t))`, with `ad_a b = [a, b] =
//! Db a - Da b` (the convention of Section 2.9, [`crate::field::bracket`]). Along the
//! curve `d/dt w(x(t)) = Dw(x(t)) a(x(t))`, so
//!
//! ```text
//! W_{k+1}(t) = W_k'(t) - A(t) W_k(t),    A(t) = Da(x(t)),    W_0(t) = b(x(t)),
//! ```
//!
//! and `ad_a^k b (q) = W_k(0)`. In truncated Taylor series in `t` ([`Taylor`]): the curve
//! by Picard's recurrence `x_{k+1} = a(x)_k / (k + 1)` (one more coefficient per pass of
//! `a`'s tape), `A` and `W_0` by one pass each of the tapes of `Da` and `b` on the series,
//! then the recurrence above, each step one coefficient shorter. All of
//! `ad_a^k b (q)`, `k = 0..K`, cost `K` passes of `a`'s tape and one of `Da` and `b` on
//! series of `K + 1` coefficients (`O(K^2)` each) plus `O(n^2 K^3)`; the symbolic
//! brackets need the `K`-th derivatives of the fields, a graph that grows exponentially
//! with `K` on the cars with trailers.
//!
//! **Crosses.** `[c, V]` for `V = ad_a^k b`: the whole computation above run on dual
//! numbers (`Taylor<S, 2>`) at `q + eps c(q)` gives `V(q)` and `DV(q) c(q)`, and
//! `[c, V] = DV c - Dc V`.
//!
//! Everything is generic over the scalar (`f64`, or
//! [`DoubleDouble`](crate::double_double::DoubleDouble) for the rechecks), through the
//! same tapes.

use crate::analysis::AnalysisError;
use crate::field::{SymbolicSystem, jacobian_columns};
use crate::tape::Tape;
use crate::taylor::{Coefficient, Taylor};
use chaplygin_expr::Expr;
use num_traits::Zero;

/// Series length of the chains: `ad_a^k b` for `k < SERIES` (brackets of up to
/// `SERIES` letters).
pub const SERIES: usize = 10;

/// A series in the flow time.
type Series<S> = Taylor<S, SERIES>;

/// A numerically evaluated bracket: a chain `ad_a^k b` or a cross `[c, ad_a^k b]`
/// (letters by their index in [`SymbolicSystem::letters`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Word {
    /// `ad_a^k b = [a, [a, .. [a, b]]]` (`k = 0`: the letter `b`).
    Chain {
        /// The letter whose flow is followed.
        a: usize,
        /// The innermost letter.
        b: usize,
        /// How many times `ad_a` is applied.
        k: usize,
    },
    /// `[c, ad_a^k b]`.
    Cross {
        /// The outer letter.
        c: usize,
        /// As in [`Word::Chain`].
        a: usize,
        /// As in [`Word::Chain`].
        b: usize,
        /// As in [`Word::Chain`].
        k: usize,
    },
}

impl Word {
    /// The number of letters.
    pub fn length(&self) -> usize {
        match *self {
            Word::Chain { k, .. } => k + 1,
            Word::Cross { k, .. } => k + 2,
        }
    }

    /// The bracket as text (`[g1,[g1,g2]]`), as [`crate::basis::bracket_from_text`]
    /// reads it, with the letters' `names`.
    pub fn label(&self, names: &[String]) -> String {
        let name = |i: usize| names.get(i).map_or("?", String::as_str);
        let chain = |a: usize, b: usize, k: usize| {
            let mut s = name(b).to_string();
            for _ in 0..k {
                s = format!("[{},{s}]", name(a));
            }
            s
        };
        match *self {
            Word::Chain { a, b, k } => chain(a, b, k),
            Word::Cross { c, a, b, k } => format!("[{},{}]", name(c), chain(a, b, k)),
        }
    }
}

/// The letters of a system compiled for [`Word`] evaluation: each field and its
/// Jacobian (its structurally non-zero entries), as small tapes.
#[derive(Debug, Clone)]
pub struct NumericFields {
    n: usize,
    names: Vec<String>,
    fields: Vec<Tape>,
    /// Per letter, the Jacobian's non-zero entries `(i, j)` (`d a_i / d x_j`) and their
    /// tape.
    jacobians: Vec<(Vec<(usize, usize)>, Tape)>,
}

impl NumericFields {
    /// Compiles the letters of `system` (`g1..gm`, then `f`) and their Jacobians.
    ///
    /// # Errors
    ///
    /// [`AnalysisError::Tape`] when a field names a symbol without a value.
    pub fn new(system: &SymbolicSystem) -> Result<Self, AnalysisError> {
        let n = system.state.len();
        let parameter = |name: &str| system.parameter(name);
        let letters = system.letters();
        let mut fields = Vec::with_capacity(letters.len());
        let mut jacobians = Vec::with_capacity(letters.len());
        for (_, g) in &letters {
            if g.len() != n {
                return Err(AnalysisError::Dimension {
                    what: "field".into(),
                    expected: n,
                    found: g.len(),
                });
            }
            fields.push(Tape::compile(g, &system.state, &parameter)?);
            let columns = jacobian_columns(g, &system.state);
            let mut entries = Vec::new();
            let mut outputs: Vec<Expr> = Vec::new();
            for (j, column) in columns.into_iter().enumerate() {
                for (i, e) in column.into_iter().enumerate() {
                    if !e.is_zero() {
                        entries.push((i, j));
                        outputs.push(e);
                    }
                }
            }
            jacobians.push((entries, Tape::compile(&outputs, &system.state, &parameter)?));
        }
        Ok(Self {
            n,
            names: letters.into_iter().map(|(name, _)| name).collect(),
            fields,
            jacobians,
        })
    }

    /// The state dimension `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The letters' names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of letters.
    pub fn letter_count(&self) -> usize {
        self.fields.len()
    }

    /// Instructions in all the letters' tapes (fields and Jacobians).
    pub fn instructions(&self) -> usize {
        self.fields.iter().map(Tape::len).sum::<usize>()
            + self.jacobians.iter().map(|(_, t)| t.len()).sum::<usize>()
    }

    /// Letter `a` at `q`, into `out` (length `n`).
    pub fn field<S: Coefficient>(&self, a: usize, q: &[S], out: &mut [S], regs: &mut Vec<S>) {
        if let Some(tape) = self.fields.get(a) {
            tape.eval(q, out, regs);
        }
    }

    /// `Da(q) v`, into `out` (length `n`).
    fn jacobian_times<S: Coefficient>(&self, a: usize, q: &[S], v: &[S], out: &mut [S]) {
        for o in out.iter_mut() {
            *o = S::zero();
        }
        let Some((entries, tape)) = self.jacobians.get(a) else {
            return;
        };
        let mut values = vec![S::zero(); entries.len()];
        tape.eval(q, &mut values, &mut Vec::new());
        for (&(i, j), d) in entries.iter().zip(&values) {
            if let (Some(o), Some(x)) = (out.get_mut(i), v.get(j)) {
                *o += *d * *x;
            }
        }
    }

    /// `ad_a^k b (q)` for `k = 0..=order` (`order < SERIES`), field after field into
    /// `out` (length `(order + 1) n`).
    pub fn chains<S: Coefficient>(&self, a: usize, b: usize, q: &[S], order: usize, out: &mut [S]) {
        let n = self.n;
        let order = order.min(SERIES - 1);
        let (Some(field_a), Some(field_b), Some((entries, jacobian_a))) = (
            self.fields.get(a),
            self.fields.get(b),
            self.jacobians.get(a),
        ) else {
            return;
        };
        let mut regs: Vec<Series<S>> = Vec::new();
        // The integral curve of `a` through `q`, one coefficient per pass.
        let mut x: Vec<Series<S>> = q
            .iter()
            .map(|&v| {
                let mut c = [S::zero(); SERIES];
                if let Some(c0) = c.first_mut() {
                    *c0 = v;
                }
                Series::from_coefficients(c, 1)
            })
            .collect();
        let mut ax = vec![Series::<S>::zero(); n];
        for k in 0..order {
            field_a.eval(&x, &mut ax, &mut regs);
            let scale = S::from_f64(1.0 / (k + 1) as f64);
            for (xi, ai) in x.iter_mut().zip(&ax) {
                xi.set(k + 1, ai.coefficient(k) * scale);
            }
        }
        let mut jac = vec![Series::<S>::zero(); entries.len()];
        jacobian_a.eval(&x, &mut jac, &mut regs);
        let mut w = vec![Series::<S>::zero(); n];
        field_b.eval(&x, &mut w, &mut regs);
        let mut next = vec![Series::<S>::zero(); n];
        for k in 0..=order {
            for (o, wi) in out.iter_mut().skip(k * n).take(n).zip(&w) {
                *o = wi.coefficient(0);
            }
            if k == order {
                break;
            }
            // W_{k+1} = W_k' - A W_k.
            for (ni, wi) in next.iter_mut().zip(&w) {
                *ni = wi.derivative();
            }
            for (&(i, j), d) in entries.iter().zip(&jac) {
                if let (Some(ni), Some(wj)) = (next.get_mut(i), w.get(j)) {
                    *ni -= *d * *wj;
                }
            }
            std::mem::swap(&mut w, &mut next);
        }
    }

    /// `ad_a^k b (q)` and `[c, ad_a^k b] (q)` for `k = 0..=order`, into `chain` and
    /// `cross` (each `(order + 1) n`, field after field).
    pub fn crosses<S: Coefficient>(
        &self,
        (c, a, b): (usize, usize, usize),
        q: &[S],
        order: usize,
        chain: &mut [S],
        cross: &mut [S],
    ) {
        let n = self.n;
        let order = order.min(SERIES - 1);
        let mut regs = Vec::new();
        let mut direction = vec![S::zero(); n];
        self.field(c, q, &mut direction, &mut regs);
        let seeded: Vec<Taylor<S, 2>> = q
            .iter()
            .zip(&direction)
            .map(|(&v, &d)| Taylor::variable(v, d))
            .collect();
        let mut dual = vec![Taylor::<S, 2>::zero(); (order + 1) * n];
        self.chains(a, b, &seeded, order, &mut dual);
        let mut dcv = vec![S::zero(); n];
        for k in 0..=order {
            let v: Vec<S> = dual
                .iter()
                .skip(k * n)
                .take(n)
                .map(|d| d.coefficient(0))
                .collect();
            self.jacobian_times(c, q, &v, &mut dcv);
            let values = dual.iter().skip(k * n).take(n);
            let outs = chain
                .iter_mut()
                .skip(k * n)
                .take(n)
                .zip(cross.iter_mut().skip(k * n).take(n));
            for (((value, bracket), d), dc) in outs.zip(values).zip(&dcv) {
                *value = d.coefficient(0);
                *bracket = d.coefficient(1) - *dc;
            }
        }
    }
}

/// How a [`NumericBasis`] computes its words: one pass per letter, chain or cross, each
/// pass giving the words it serves (`(k, column)`: `ad_a^k b` or `[c, ad_a^k b]` into
/// that column).
#[derive(Debug, Clone)]
enum Pass {
    Letter {
        b: usize,
        column: usize,
    },
    Chain {
        a: usize,
        b: usize,
        order: usize,
        columns: Vec<(usize, usize)>,
    },
    Cross {
        c: usize,
        a: usize,
        b: usize,
        order: usize,
        chains: Vec<(usize, usize)>,
        crosses: Vec<(usize, usize)>,
    },
}

/// A set of [`Word`]s of a system, evaluated numerically at a point (the columns of the
/// rank problem, in the order of [`words`](Self::words)).
#[derive(Debug, Clone)]
pub struct NumericBasis {
    fields: NumericFields,
    words: Vec<Word>,
    passes: Vec<Pass>,
}

impl NumericBasis {
    /// The basis of `words` over the compiled letters `fields`. A chain whose letters a
    /// cross pass also follows (to at least its order) is read from that pass.
    pub fn new(fields: NumericFields, words: Vec<Word>) -> Self {
        let mut passes: Vec<Pass> = Vec::new();
        for (column, w) in words.iter().enumerate() {
            if let Word::Cross { c, a, b, k } = *w {
                let found = passes.iter_mut().find_map(|p| match p {
                    Pass::Cross {
                        c: pc,
                        a: pa,
                        b: pb,
                        order,
                        crosses,
                        ..
                    } if (*pc, *pa, *pb) == (c, a, b) => {
                        *order = (*order).max(k);
                        Some(crosses)
                    }
                    _ => None,
                });
                match found {
                    Some(crosses) => crosses.push((k, column)),
                    None => passes.push(Pass::Cross {
                        c,
                        a,
                        b,
                        order: k,
                        chains: Vec::new(),
                        crosses: vec![(k, column)],
                    }),
                }
            }
        }
        for (column, w) in words.iter().enumerate() {
            match *w {
                Word::Chain { b, k: 0, .. } => passes.push(Pass::Letter { b, column }),
                Word::Chain { a, b, k } => {
                    let found = passes.iter_mut().find_map(|p| match p {
                        Pass::Cross {
                            a: pa,
                            b: pb,
                            order,
                            chains,
                            ..
                        } if (*pa, *pb) == (a, b) && *order >= k => Some(chains),
                        Pass::Chain {
                            a: pa,
                            b: pb,
                            order,
                            columns,
                        } if (*pa, *pb) == (a, b) => {
                            *order = (*order).max(k);
                            Some(columns)
                        }
                        _ => None,
                    });
                    match found {
                        Some(columns) => columns.push((k, column)),
                        None => passes.push(Pass::Chain {
                            a,
                            b,
                            order: k,
                            columns: vec![(k, column)],
                        }),
                    }
                }
                Word::Cross { .. } => {}
            }
        }
        Self {
            fields,
            words,
            passes,
        }
    }

    /// The words, one column each.
    pub fn words(&self) -> &[Word] {
        &self.words
    }

    /// The compiled letters.
    pub fn fields(&self) -> &NumericFields {
        &self.fields
    }

    /// The words' labels (`[g1,[g1,g2]]`).
    pub fn labels(&self) -> Vec<String> {
        self.words
            .iter()
            .map(|w| w.label(self.fields.names()))
            .collect()
    }

    /// The words at `q`, field after field into `out` (length `words.len() n`).
    pub fn evaluate<S: Coefficient>(&self, q: &[S], out: &mut [S]) {
        let n = self.fields.n;
        let mut put = |column: usize, k: usize, from: &[S]| {
            let src = from.iter().skip(k * n).take(n);
            for (o, v) in out.iter_mut().skip(column * n).take(n).zip(src) {
                *o = *v;
            }
        };
        let mut regs = Vec::new();
        for pass in &self.passes {
            match pass {
                Pass::Letter { b, column } => {
                    let mut v = vec![S::zero(); n];
                    self.fields.field(*b, q, &mut v, &mut regs);
                    put(*column, 0, &v);
                }
                Pass::Chain {
                    a,
                    b,
                    order,
                    columns,
                } => {
                    let mut v = vec![S::zero(); (order + 1) * n];
                    self.fields.chains(*a, *b, q, *order, &mut v);
                    for &(k, column) in columns {
                        put(column, k, &v);
                    }
                }
                Pass::Cross {
                    c,
                    a,
                    b,
                    order,
                    chains,
                    crosses,
                } => {
                    let mut v = vec![S::zero(); (order + 1) * n];
                    let mut x = vec![S::zero(); (order + 1) * n];
                    self.fields.crosses((*c, *a, *b), q, *order, &mut v, &mut x);
                    for &(k, column) in chains {
                        put(column, k, &v);
                    }
                    for &(k, column) in crosses {
                        put(column, k, &x);
                    }
                }
            }
        }
    }

    /// An operation count of one evaluation: per pass, the series products of the
    /// Picard passes, of the Jacobian and field tapes on series of `order + 1`
    /// coefficients and of the recurrence (a product of two series of `L` coefficients
    /// counted `L^2 / 2`), three times that for a cross (dual numbers). What the choice
    /// between this path and the symbolic tape compares ([`crate::decide`]).
    pub fn cost(&self) -> f64 {
        let tape = |i: usize| self.fields.fields.get(i).map_or(0, Tape::len) as f64;
        let jac = |i: usize| {
            self.fields
                .jacobians
                .get(i)
                .map_or((0.0, 0.0), |(e, t)| (e.len() as f64, t.len() as f64))
        };
        let chain = |a: usize, b: usize, order: usize| {
            let l = (order + 1) as f64;
            let (nnz, jt) = jac(a);
            let picard: f64 = (1..=order).map(|k| ((k + 1) * (k + 1)) as f64 / 2.0).sum();
            picard * tape(a) + (jt + tape(b)) * l * l / 2.0 + nnz * l * l * l / 6.0
        };
        self.passes
            .iter()
            .map(|p| match *p {
                Pass::Letter { b, .. } => tape(b),
                Pass::Chain { a, b, order, .. } => chain(a, b, order),
                Pass::Cross { c, a, b, order, .. } => {
                    3.0 * chain(a, b, order) + tape(c) + jac(c).1 * (order + 1) as f64
                }
            })
            .sum()
    }
}

/// Chooses a [`NumericBasis`] of `system` up to `depth` nested brackets from the values
/// of candidate words at `points` (states of length `n`): by length, the letters, then
/// the chains `ad_a^(l-1) b` (`a != b`), then the crosses `[c, ad_a^(l-2) b]` (`c != a`);
/// a candidate is kept when it raises the rank at some point; the selection ends when
/// every point is of full rank or at length `depth + 1`.
///
/// `None` when the system has constraints (this path evaluates no constraint Jacobian),
/// when `depth + 1 > SERIES`, or when the kept words reach `dim Q` at no more than half
/// of the points. Sound however the points fall: every word has at most `depth + 1`
/// letters, so it lies in the span of the Lyndon brackets up to that length, and a set
/// of full rank at a sample proves that span full there.
///
/// # Errors
///
/// [`AnalysisError::Tape`] when a field names a symbol without a value.
pub fn select(
    system: &SymbolicSystem,
    depth: usize,
    points: &[Vec<f64>],
    options: &crate::rank::RankOptions,
) -> Result<Option<NumericBasis>, AnalysisError> {
    if !system.constraints.is_empty() || depth + 1 > SERIES || points.is_empty() {
        return Ok(None);
    }
    let fields = NumericFields::new(system)?;
    let n = fields.n;
    let dimension = system.dimension;
    let m = fields.letter_count();
    let mut ws = crate::rank::RankWorkspace::default();
    let mut kept: Vec<Word> = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); points.len()];
    let mut ranks: Vec<usize> = vec![0; points.len()];
    for length in 1..=depth + 1 {
        let mut candidates = Vec::new();
        if length == 1 {
            candidates.extend((0..m).map(|b| Word::Chain { a: b, b, k: 0 }));
        } else {
            for a in 0..m {
                for b in (0..m).filter(|&b| b != a) {
                    candidates.push(Word::Chain {
                        a,
                        b,
                        k: length - 1,
                    });
                }
            }
            if length >= 3 {
                for a in 0..m {
                    for b in (0..m).filter(|&b| b != a) {
                        for c in (0..m).filter(|&c| c != a) {
                            candidates.push(Word::Cross {
                                c,
                                a,
                                b,
                                k: length - 2,
                            });
                        }
                    }
                }
            }
        }
        for word in candidates {
            if ranks.iter().all(|&r| r >= dimension) {
                break;
            }
            let single = NumericBasis::new(fields.clone(), vec![word]);
            let mut tried = Vec::with_capacity(points.len());
            for (q, v) in points.iter().zip(&mut values) {
                let mut column = vec![0.0; n];
                single.evaluate(q, &mut column);
                if !column.iter().all(|x| x.is_finite()) {
                    tried.push(None);
                    continue;
                }
                v.extend_from_slice(&column);
                tried.push(ws.rank(n, v, &[], options).ok().map(|s| (s.rank, column)));
                v.truncate(v.len() - n);
            }
            let raised = tried
                .iter()
                .zip(&ranks)
                .any(|(t, &r)| t.as_ref().is_some_and(|(rank, _)| *rank > r));
            if !raised {
                continue;
            }
            for ((t, v), r) in tried.into_iter().zip(&mut values).zip(&mut ranks) {
                // A point where the word is not finite keeps its rank; zeros stand in.
                match t {
                    Some((rank, column)) => {
                        v.extend_from_slice(&column);
                        *r = (*r).max(rank);
                    }
                    None => v.extend(std::iter::repeat_n(0.0, n)),
                }
            }
            kept.push(word);
        }
        if ranks.iter().all(|&r| r >= dimension) {
            break;
        }
    }
    let full = ranks.iter().filter(|&&r| r >= dimension).count();
    if 2 * full <= points.len() {
        return Ok(None);
    }
    Ok(Some(NumericBasis::new(fields, kept)))
}
