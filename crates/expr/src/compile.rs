//! The compiler from expressions to a straight-line [`Program`] that runs on any
//! [`Real`] scalar.
//!
//! The hash-consed graph of a set of roots is flattened once, children before parents,
//! into a list of operations whose operands are the indices of earlier results, and each
//! symbol is bound to an input slot. Running the program is one pass over that list with
//! no hashing: at `f64` it is the value, at a jet the exact derivatives, at an [`Expr`]
//! the formula again (through the simplifying constructors). [`Expr::eval`] and the
//! formula surfaces of `chaplygin-geometry` both evaluate through it.
//!
//! ```
//! use chaplygin_expr::{parse::parse, Program};
//! use approx::assert_relative_eq;
//! let roots = [parse("x*y + sin(x)").unwrap(), parse("(x*y)^2").unwrap()];
//! let names = ["x", "y"];
//! let program = Program::compile(&roots, &mut |n| names.iter().position(|v| *v == n).unwrap_or(0));
//! let out = program.run(&[2.0, 3.0]).unwrap();
//! assert_relative_eq!(out[0], 6.0 + 2f64.sin());
//! assert_relative_eq!(out[1], 36.0);
//! ```

use crate::Real;
use crate::expr::{EvalError, Expr, Node};
use std::collections::HashMap;

/// One instruction; operands are indices of earlier results.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Input(usize),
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

/// A set of expressions compiled to straight-line code over numbered inputs (see the
/// [module documentation](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    ops: Vec<Op>,
    outputs: Vec<usize>,
    inputs: usize,
}

impl Program {
    /// Compiles `roots`, binding each symbol to the input slot `input(name)` (called once
    /// per symbol, children before parents); the number of inputs [`run`](Self::run)
    /// needs is one more than the largest slot bound.
    pub fn compile(roots: &[Expr], input: &mut dyn FnMut(&str) -> usize) -> Self {
        let order = Expr::topological(roots);
        let mut index: HashMap<&Expr, usize> = HashMap::with_capacity(order.len());
        let mut ops = Vec::with_capacity(order.len());
        let mut inputs = 0;
        for e in &order {
            // Children precede their parents in `order`, so every lookup succeeds.
            let at = |c: &Expr| index.get(c).copied().unwrap_or(0);
            let op = match e.node() {
                Node::Const(c) => Op::Const(*c),
                Node::Sym(s) => {
                    let slot = input(s);
                    inputs = inputs.max(slot + 1);
                    Op::Input(slot)
                }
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
            index.insert(e, ops.len());
            ops.push(op);
        }
        let outputs = roots
            .iter()
            .map(|r| index.get(r).copied().unwrap_or(0))
            .collect();
        Self {
            ops,
            outputs,
            inputs,
        }
    }

    /// The number of inputs [`run`](Self::run) reads.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The number of instructions (distinct nodes of the roots' graph).
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether there are no instructions (no roots).
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// The value of every root, in order, with input slot `i` holding `x[i]`.
    ///
    /// # Errors
    ///
    /// [`EvalError::Inputs`] when `x` has fewer than [`inputs`](Self::inputs) values.
    pub fn run<S: Real>(&self, x: &[S]) -> Result<Vec<S>, EvalError> {
        if x.len() < self.inputs {
            return Err(EvalError::Inputs {
                expected: self.inputs,
                found: x.len(),
            });
        }
        let mut v: Vec<S> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            // Operands precede their use and inputs are in range (checked above), so
            // `get` succeeds; zero would only stand for the impossible case.
            let g = |i: usize| v.get(i).cloned().unwrap_or_else(S::zero);
            let r = match *op {
                Op::Const(c) => S::from_f64(c),
                Op::Input(i) => x.get(i).cloned().unwrap_or_else(S::zero),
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
        Ok(self
            .outputs
            .iter()
            .map(|&i| v.get(i).cloned().unwrap_or_else(S::zero))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::parse;

    fn xy(n: &str) -> usize {
        usize::from(n == "y")
    }

    /// Run at `Expr` inputs, the program rebuilds its roots (the same interned nodes).
    #[test]
    fn running_on_symbols_rebuilds_the_roots() {
        let roots = [
            parse("atan2(y, x)*exp(-y)/(1 + x) - sqrt(x^2 + y^2)").unwrap(),
            Expr::symbol("y"),
        ];
        let p = Program::compile(&roots, &mut xy);
        let out = p.run(&[Expr::symbol("x"), Expr::symbol("y")]).unwrap();
        assert_eq!(out, roots);
    }

    #[test]
    fn missing_inputs_are_an_error() {
        let p = Program::compile(&[Expr::symbol("y")], &mut xy);
        assert_eq!(p.inputs(), 2);
        assert_eq!(
            p.run(&[1.0]),
            Err(EvalError::Inputs {
                expected: 2,
                found: 1
            })
        );
        assert_eq!(p.run(&[1.0, 4.0]), Ok(vec![4.0]));
    }
}
