//! Vector fields on `R^n` as vectors of expressions, the Lie bracket of Section 2.9, and
//! symbolic systems traced from the one generic definition of a built-in.

use chaplygin_expr::Expr;
use chaplygin_geometry::Real;
use chaplygin_systems::{ConfigurationManifold, ControlAffine};
use nalgebra::SVector;
use num_traits::Zero;
use rustc_hash::FxHashMap;

/// The Jacobian `d v_i / d x_j` of an expression vector, as columns `j` (one symbolic
/// pass over the graph per variable).
pub fn jacobian_columns(v: &[Expr], vars: &[String]) -> Vec<Vec<Expr>> {
    vars.iter().map(|x| Expr::diff_many(v, x)).collect()
}

/// `[f, g] = Dg f - Df g` (Section 2.9), the components taken in the order of `vars`.
///
/// ```
/// use chaplygin_expr::Expr;
/// use chaplygin_lie::field::bracket;
/// use num_traits::{One, Zero};
/// // Section 2.9: [(1, 0), (0, x)] = (0, 1).
/// let vars = ["x".to_string(), "y".to_string()];
/// let f = [Expr::one(), Expr::zero()];
/// let g = [Expr::zero(), Expr::symbol("x")];
/// let b = bracket(&f, &g, &vars);
/// assert!(b[0].is_zero());
/// assert_eq!(b[1], Expr::one());
/// ```
pub fn bracket(f: &[Expr], g: &[Expr], vars: &[String]) -> Vec<Expr> {
    Brackets::new(vars).bracket(f, g)
}

/// Lie brackets over the variables `vars` that share their derivatives: one memo per
/// variable holds every node differentiated so far ([`Expr::diff_many_memo`]), so the
/// brackets of a basis, whose operands share most of their graph, differentiate each
/// node once instead of once per bracket.
#[derive(Debug, Clone)]
pub struct Brackets {
    vars: Vec<String>,
    memo: Vec<FxHashMap<Expr, Expr>>,
}

impl Brackets {
    /// No derivative computed yet.
    pub fn new(vars: &[String]) -> Self {
        Self {
            vars: vars.to_vec(),
            memo: vars.iter().map(|_| FxHashMap::default()).collect(),
        }
    }

    /// `[f, g] = Dg f - Df g` (Section 2.9), as [`bracket`].
    pub fn bracket(&mut self, f: &[Expr], g: &[Expr]) -> Vec<Expr> {
        let n = f.len().min(g.len()).min(self.vars.len());
        let mut out: Vec<Expr> = vec![Expr::zero(); n];
        for (((x, memo), fj), gj) in self.vars.iter().zip(&mut self.memo).zip(f).zip(g) {
            if !fj.is_zero() {
                for (o, dg) in out.iter_mut().zip(Expr::diff_many_memo(g, x, memo)) {
                    *o = o.clone() + dg * fj.clone();
                }
            }
            if !gj.is_zero() {
                for (o, df) in out.iter_mut().zip(Expr::diff_many_memo(f, x, memo)) {
                    *o = o.clone() - df * gj.clone();
                }
            }
        }
        out
    }
}

/// A control-affine system `qdot = f(q) + sum_i g_i(q) u_i` on `Q = {c(q) = 0}` in
/// symbolic form: what the bracket engine, the rank and Sussmann's check work on.
#[derive(Debug, Clone)]
pub struct SymbolicSystem {
    /// A name for reports.
    pub name: String,
    /// The ambient coordinates, in order (`x1`, `heading1`, ...).
    pub state: Vec<String>,
    /// The drift `f`, `None` for a driftless system.
    pub drift: Option<Vec<Expr>>,
    /// The control fields `g_1, ..., g_m`.
    pub controls: Vec<Vec<Expr>>,
    /// The constraints `c(q) = 0` cutting `Q` out of `R^n` (empty: `Q = R^n`).
    pub constraints: Vec<Expr>,
    /// `dim Q` as the system states it.
    pub dimension: usize,
    /// Named parameters left symbolic in the expressions, with their values.
    pub parameters: Vec<(String, f64)>,
}

impl SymbolicSystem {
    /// Traces a built-in system from its one generic definition: its
    /// [`fields`](ControlAffine::fields) and [`constraints`](ConfigurationManifold::constraints)
    /// evaluated on the symbols named by its `state_names`.
    pub fn trace<const N: usize, const M: usize, T>(name: &str, system: &T) -> Self
    where
        T: ControlAffine<N, M> + ConfigurationManifold<N>,
    {
        let names = system.state_names();
        let q: SVector<Expr, N> = SVector::from_iterator(names.iter().map(|n| Expr::symbol(n)));
        let fields = system.fields(&q);
        let drift = system
            .has_drift()
            .then(|| fields.drift.iter().cloned().collect());
        Self {
            name: name.to_string(),
            state: names.iter().map(|s| (*s).to_string()).collect(),
            drift,
            controls: fields
                .controls
                .iter()
                .map(|g| g.iter().cloned().collect())
                .collect(),
            constraints: system.constraints(&q),
            dimension: system.dimension(),
            parameters: Vec::new(),
        }
    }

    /// The value of a named parameter.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }

    /// The fields as letters of the bracket alphabet: `g1..gm`, then `f` if there is a
    /// drift (this order makes the Lyndon basis contain `[g1, f]`, as the thesis writes).
    pub fn letters(&self) -> Vec<(String, Vec<Expr>)> {
        let mut out: Vec<(String, Vec<Expr>)> = self
            .controls
            .iter()
            .enumerate()
            .map(|(i, g)| (format!("g{}", i + 1), g.clone()))
            .collect();
        if let Some(f) = &self.drift {
            out.push(("f".to_string(), f.clone()));
        }
        out
    }

    /// The constraint Jacobian rows `grad c_k`, symbolic.
    pub fn constraint_jacobian(&self) -> Vec<Vec<Expr>> {
        // Transposes the columns `d c / d x_j` (each as long as `constraints`) into rows.
        let mut rows = vec![Vec::with_capacity(self.state.len()); self.constraints.len()];
        for column in jacobian_columns(&self.constraints, &self.state) {
            for (row, e) in rows.iter_mut().zip(column) {
                row.push(e);
            }
        }
        rows
    }
}

/// Formats an expression vector as `(a, b, c)`.
pub fn format_field(v: &[Expr]) -> String {
    let parts: Vec<String> = v.iter().map(ToString::to_string).collect();
    format!("({})", parts.join(", "))
}

/// Formats an expression vector in the polynomial normal form
/// ([`Printer`](crate::poly::Printer), every term) of each component.
pub fn format_field_normal(v: &[Expr]) -> String {
    crate::poly::Printer::default().field_string(v).0
}

/// `v` with every component multiplied by `s`.
pub fn scale(v: &[Expr], s: &Expr) -> Vec<Expr> {
    v.iter().map(|c| c.clone() * s.clone()).collect()
}

/// Evaluates an expression vector at `f64` with symbol values from `value`.
pub fn eval_field(
    v: &[Expr],
    value: &dyn Fn(&str) -> Option<f64>,
) -> Result<Vec<f64>, chaplygin_expr::expr::EvalError> {
    v.iter().map(|c| c.eval(value)).collect()
}

/// `S(v) w = v x w` on expression 3-vectors (for writing the thesis's printed formulas).
pub fn cross(v: &[Expr; 3], w: &[Expr; 3]) -> [Expr; 3] {
    [
        v[1].clone() * w[2].clone() - v[2].clone() * w[1].clone(),
        v[2].clone() * w[0].clone() - v[0].clone() * w[2].clone(),
        v[0].clone() * w[1].clone() - v[1].clone() * w[0].clone(),
    ]
}

/// The constant `v` as an expression (shorthand).
pub fn c(v: f64) -> Expr {
    Expr::from_f64(v)
}
