//! A surface `M = {phi(x) = 0}` given by a formula in `x1, x2, x3`: the one type behind
//! `{"type": "implicit", "phi": ..}` in every request (the audit's, `simulate`'s and
//! `plan`'s).
//!
//! The formula is parsed and compiled once to a [`Program`] (chaplygin-expr's compiler),
//! which runs on any [`Real`]: at `f64` it is `phi`, at this crate's jets it gives the
//! exact gradient, Hessian, `n` and `N` (so the systems, the integrator and the planners
//! use it like a built-in), at a symbolic scalar it is the formula that brackets are taken
//! of. The hot path (`normal_and_jacobian` in every vector field) is one pass over a flat
//! list of operations, with no hashing.
//!
//! ```
//! use chaplygin_geometry::{FormulaError, FormulaSurface, Surface};
//! use nalgebra::Vector3;
//! use approx::assert_relative_eq;
//! let m = FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap();
//! let (n, _) = m.normal_and_jacobian(&Vector3::new(0.0, 0.0, 0.0));
//! // grad phi = (-0.3, 0, 1) at the origin.
//! assert_relative_eq!(n, Vector3::new(-0.3, 0.0, 1.0).normalize(), epsilon = 1e-15);
//! assert!(matches!(FormulaSurface::new("x1 + y"), Err(FormulaError::Parse(_))));
//! assert!(matches!(FormulaSurface::new("x1 - x1 + 2"), Err(FormulaError::Constant { .. })));
//! ```

use crate::{Real, Surface};
use chaplygin_expr::parse::{ParseError, parse_with};
use chaplygin_expr::{Expr, Program};
use nalgebra::Vector3;
use thiserror::Error;

/// The symbols a surface formula may name, in input order.
const COORDINATES: [&str; 3] = ["x1", "x2", "x3"];

/// Why a formula is not a surface.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FormulaError {
    /// The text does not parse, or names a symbol other than `x1, x2, x3` (the message
    /// is the parser's, with the position).
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// The formula does not depend on `x1, x2, x3` (its gradient vanishes everywhere).
    #[error("the surface formula `{formula}` does not depend on x1, x2, x3")]
    Constant {
        /// The formula.
        formula: String,
    },
    /// A part of the formula that depends on no coordinate is infinite or NaN
    /// (`1e308*10`, `1/0`, `ln(0)`), so `phi` is nowhere a finite function.
    #[error("the surface formula `{formula}` has a part that is not finite: `{part}`")]
    NonFinite {
        /// The formula.
        formula: String,
        /// The part, as printed.
        part: String,
    },
}

/// `M = {phi(x) = 0}` for a formula `phi` in `x1, x2, x3` (functions `sqrt sin cos tan
/// exp ln log atan2`, constant `pi`, integer powers: the grammar of
/// [`chaplygin_expr::parse`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FormulaSurface {
    formula: String,
    program: Program,
}

impl FormulaSurface {
    /// Parses and compiles `phi`.
    ///
    /// # Errors
    ///
    /// [`FormulaError::Parse`] (with the position) for a syntax error or another
    /// symbol; [`FormulaError::Constant`] when no `x_i` occurs (after simplification:
    /// `x1 - x1` is constant); [`FormulaError::NonFinite`] when a constant part is
    /// infinite or NaN.
    pub fn new(phi: &str) -> Result<Self, FormulaError> {
        let resolve = |n: &str| COORDINATES.contains(&n).then(|| Expr::symbol(n));
        let expr = parse_with(phi, &resolve, &|| COORDINATES.join(", "))?;
        if expr.symbols().is_empty() {
            return Err(FormulaError::Constant {
                formula: phi.to_string(),
            });
        }
        if let Some(part) = expr.non_finite_part() {
            return Err(FormulaError::NonFinite {
                formula: phi.to_string(),
                part: part.to_string(),
            });
        }
        // The parser resolved only the coordinates, so every symbol has its slot.
        let slot = &mut |n: &str| COORDINATES.iter().position(|c| *c == n).unwrap_or(0);
        let program = Program::compile(std::slice::from_ref(&expr), slot);
        Ok(Self {
            formula: phi.to_string(),
            program,
        })
    }

    /// The formula as given.
    pub fn formula(&self) -> &str {
        &self.formula
    }
}

impl Surface for FormulaSurface {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        // The program reads at most three inputs (x1, x2, x3) and has one root, so the
        // run succeeds with one value; NaN would only mark the impossible case.
        self.program
            .run(x.as_slice())
            .ok()
            .and_then(|mut v| v.pop())
            .unwrap_or_else(|| S::from_f64(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Ellipsoid, Torus};
    use approx::assert_relative_eq;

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

    /// Evaluated on symbols, the surface gives back its formula (what the audit traces).
    #[test]
    fn on_symbols_phi_is_the_parsed_formula() {
        let text = "x1^2/4 + x2^2 + atan2(x3, x1) - 1";
        let m = FormulaSurface::new(text).unwrap();
        let x = Vector3::new(Expr::symbol("x1"), Expr::symbol("x2"), Expr::symbol("x3"));
        assert_eq!(m.phi(&x), chaplygin_expr::parse::parse(text).unwrap());
        assert_eq!(m.formula(), text);
    }

    #[test]
    fn constant_non_finite_and_unknown_symbols_are_refused() {
        for constant in ["2 + 3", "x2 - x2", "0*x1 + 1"] {
            let e = FormulaSurface::new(constant).unwrap_err();
            assert!(matches!(e, FormulaError::Constant { .. }), "{constant}");
            assert!(
                e.to_string().contains("does not depend on x1, x2, x3"),
                "{e}"
            );
        }
        for (text, part) in [
            ("x3 - 1e308*10", "(1e308*10)"),
            ("x3 + 1/0", "1/0"),
            ("x3 - ln(0)*x1", "ln(0)"),
            ("x3 + sqrt(-1)", "sqrt(-1)"),
        ] {
            assert_eq!(
                FormulaSurface::new(text),
                Err(FormulaError::NonFinite {
                    formula: text.into(),
                    part: part.into()
                })
            );
        }
        let e = FormulaSurface::new("x1 + r").unwrap_err();
        assert!(matches!(
            e,
            FormulaError::Parse(ParseError::UnknownSymbol { .. })
        ));
        // The parser's message, unchanged (the field it came from is named by the caller).
        assert_eq!(
            e.to_string(),
            "at position 5: unknown symbol `r` (known: x1, x2, x3)"
        );
    }
}
