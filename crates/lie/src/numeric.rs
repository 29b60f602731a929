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
use crate::taylor::Taylor;
use chaplygin_expr::{Expr, Real};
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
    pub fn field<S: Real + Copy>(&self, a: usize, q: &[S], out: &mut [S], regs: &mut Vec<S>) {
        if let Some(tape) = self.fields.get(a) {
            tape.eval(q, out, regs);
        }
    }

    /// `Da(q) v`, into `out` (length `n`).
    fn jacobian_times<S: Real + Copy>(&self, a: usize, q: &[S], v: &[S], out: &mut [S]) {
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
    pub fn chains<S: Real + Copy>(&self, a: usize, b: usize, q: &[S], order: usize, out: &mut [S]) {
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
    pub fn crosses<S: Real + Copy>(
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
