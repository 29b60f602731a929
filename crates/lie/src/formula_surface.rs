//! A surface `M = {phi(x) = 0}` given by a formula in `x1, x2, x3`, compiled once to a
//! straight-line program that is evaluated on any [`Real`] scalar: at `f64` it is `phi`,
//! at the geometry layer's jets it gives the exact gradient, Hessian, `n` and `N` (so the
//! systems, the integrator and the planners on any surface use it like a built-in).
//!
//! Unlike [`ImplicitSurface`](crate::builtin::ImplicitSurface), which walks the
//! expression graph on every call, the program is a flat list of operations on a value
//! stack: the hot path (`normal_and_jacobian` in every vector field) does no hashing.
//!
//! ```
//! use chaplygin_lie::formula_surface::FormulaSurface;
//! use chaplygin_geometry::Surface;
//! use nalgebra::Vector3;
//! use approx::assert_relative_eq;
//! let m = FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap();
//! let (n, _) = m.normal_and_jacobian(&Vector3::new(0.0, 0.0, 0.0));
//! // grad phi = (-0.3, 0, 1) at the origin.
//! assert_relative_eq!(n, Vector3::new(-0.3, 0.0, 1.0).normalize(), epsilon = 1e-15);
//! assert!(FormulaSurface::new("x1 + y").is_err());
//! ```

use chaplygin_expr::expr::{Expr, Node};
use chaplygin_expr::parse::{ParseError, parse_with};
use chaplygin_geometry::{Real, Surface};
use nalgebra::Vector3;
use std::collections::HashMap;
use thiserror::Error;

/// Why a formula is not a surface.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FormulaError {
    /// The text does not parse (or names a symbol other than `x1, x2, x3`).
    #[error("invalid surface formula: {0}")]
    Parse(#[from] ParseError),
    /// The formula does not depend on `x1, x2, x3` (its gradient vanishes everywhere).
    #[error("the surface formula `{formula}` does not depend on x1, x2, x3")]
    Constant {
        /// The formula.
        formula: String,
    },
}

/// One instruction; operands are indices of earlier results.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Neg(usize),
    Powi(usize, i32),
    Sqrt(usize),
    Sin(usize),
    Cos(usize),
    Exp(usize),
    Ln(usize),
    Atan2(usize, usize),
}

/// `M = {phi(x) = 0}` for a formula `phi` in `x1, x2, x3` (functions `sqrt sin cos tan
/// exp ln log atan2`, constant `pi`, integer powers: the grammar of
/// [`chaplygin_expr::parse`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FormulaSurface {
    formula: String,
    program: Vec<Op>,
}

impl FormulaSurface {
    /// Parses and compiles `phi`.
    ///
    /// # Errors
    ///
    /// [`FormulaError::Parse`] (with the position) for a syntax error or another
    /// symbol; [`FormulaError::Constant`] when no `x_i` occurs.
    pub fn new(phi: &str) -> Result<Self, FormulaError> {
        let resolve = |n: &str| matches!(n, "x1" | "x2" | "x3").then(|| Expr::symbol(n));
        let expr = parse_with(phi, &resolve, &|| "x1, x2, x3".into())?;
        if expr.symbols().is_empty() {
            return Err(FormulaError::Constant {
                formula: phi.to_string(),
            });
        }
        let order = Expr::topological(std::slice::from_ref(&expr));
        let mut index: HashMap<Expr, usize> = HashMap::with_capacity(order.len());
        let mut program = Vec::with_capacity(order.len());
        for e in &order {
            let at = |c: &Expr| index.get(c).copied().unwrap_or(0);
            let op = match e.node() {
                Node::Const(c) => Op::Const(*c),
                Node::Sym(s) => Op::Var(match &**s {
                    "x1" => 0,
                    "x2" => 1,
                    _ => 2,
                }),
                Node::Add(a, b) => Op::Add(at(a), at(b)),
                Node::Sub(a, b) => Op::Sub(at(a), at(b)),
                Node::Mul(a, b) => Op::Mul(at(a), at(b)),
                Node::Div(a, b) => Op::Div(at(a), at(b)),
                Node::Neg(a) => Op::Neg(at(a)),
                Node::Powi(a, n) => Op::Powi(at(a), *n),
                Node::Sqrt(a) => Op::Sqrt(at(a)),
                Node::Sin(a) => Op::Sin(at(a)),
                Node::Cos(a) => Op::Cos(at(a)),
                Node::Exp(a) => Op::Exp(at(a)),
                Node::Ln(a) => Op::Ln(at(a)),
                Node::Atan2(y, x) => Op::Atan2(at(y), at(x)),
            };
            index.insert(e.clone(), program.len());
            program.push(op);
        }
        Ok(Self {
            formula: phi.to_string(),
            program,
        })
    }

    /// The formula as given.
    pub fn formula(&self) -> &str {
        &self.formula
    }

    /// The number of instructions of the compiled program.
    pub fn len(&self) -> usize {
        self.program.len()
    }

    /// Whether the program is empty (never, for a successfully built surface).
    pub fn is_empty(&self) -> bool {
        self.program.is_empty()
    }
}

impl Surface for FormulaSurface {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        let mut v: Vec<S> = Vec::with_capacity(self.program.len());
        for op in &self.program {
            // Operands always precede their use (topological order), so `get` succeeds;
            // zero would only stand for the impossible case rather than a panic.
            let g = |i: usize| v.get(i).cloned().unwrap_or_else(S::zero);
            let r = match *op {
                Op::Const(c) => S::from_f64(c),
                Op::Var(i) => x[i.min(2)].clone(),
                Op::Add(a, b) => g(a) + g(b),
                Op::Sub(a, b) => g(a) - g(b),
                Op::Mul(a, b) => g(a) * g(b),
                Op::Div(a, b) => g(a) / g(b),
                Op::Neg(a) => -g(a),
                Op::Powi(a, n) => g(a).powi(n),
                Op::Sqrt(a) => g(a).sqrt(),
                Op::Sin(a) => g(a).sin(),
                Op::Cos(a) => g(a).cos(),
                Op::Exp(a) => g(a).exp(),
                Op::Ln(a) => g(a).ln(),
                Op::Atan2(a, b) => g(a).atan2(g(b)),
            };
            v.push(r);
        }
        v.pop().unwrap_or_else(S::zero)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use chaplygin_geometry::{Ellipsoid, Torus};

    #[derive(Debug)]
    struct Graph;
    impl Surface for Graph {
        fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
            x[2].clone() - S::from_f64(0.3) * x[0].clone().sin() * x[1].clone().cos()
        }
    }

    /// The compiled formula and the hand-written surface are the same function: n and N
    /// agree to rounding (1e-14: a few ulps of O(1) entries).
    #[test]
    fn formula_matches_hand_written_surfaces() -> Result<(), FormulaError> {
        let graph = FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)")?;
        let torus = FormulaSurface::new("(5 - sqrt(x1^2 + x2^2))^2 + x3^2 - 4")?;
        let ellipsoid = FormulaSurface::new("x1^2/4 + x2^2/2.25 + x3^2 - 1")?;
        let (Ok(t), Ok(e)) = (Torus::new(5.0, 2.0), Ellipsoid::new([2.0, 1.5, 1.0])) else {
            return Ok(());
        };
        for x in [
            Vector3::new(0.3, -1.2, 0.3 * 0.3f64.sin() * (-1.2f64).cos()),
            Vector3::new(6.0, 1.0, 1.2),
            Vector3::new(1.0, 0.5, 0.4),
        ] {
            let (n1, m1) = graph.normal_and_jacobian(&x);
            let (n2, m2) = Graph.normal_and_jacobian(&x);
            assert_relative_eq!(n1, n2, epsilon = 1e-14);
            assert_relative_eq!(m1, m2, epsilon = 1e-14);
            // The torus built-in overrides n and N by a closed form; phi, its gradient and
            // Hessian (by jets of the same phi) are the comparable parts.
            assert_relative_eq!(torus.phi(&x), t.phi(&x), epsilon = 1e-13);
            assert_relative_eq!(torus.gradient(&x), t.gradient(&x), epsilon = 1e-13);
            assert_relative_eq!(torus.hessian(&x), t.hessian(&x), epsilon = 1e-13);
            assert_relative_eq!(ellipsoid.gradient(&x), e.gradient(&x), epsilon = 1e-14);
            assert_relative_eq!(ellipsoid.phi(&x), e.phi(&x), epsilon = 1e-14);
        }
        Ok(())
    }

    #[test]
    fn constant_and_unknown_symbols_are_refused() {
        assert!(matches!(
            FormulaSurface::new("2 + 3"),
            Err(FormulaError::Constant { .. })
        ));
        assert!(matches!(
            FormulaSurface::new("x1 + r"),
            Err(FormulaError::Parse(ParseError::UnknownSymbol { .. }))
        ));
    }
}
