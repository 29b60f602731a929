//! # chaplygin-expr
//!
//! The scalars chaplygin's equations are written over, and the symbolic ones among
//! them: the layer below the geometry, so that a surface given as a formula needs no
//! more than this crate.
//!
//! - [`Real`]: the scalar trait every surface and vector field is generic over
//!   (implemented here for `f64` and [`Expr`]; `chaplygin-geometry` adds its jets).
//! - [`expr`]: hash-consed symbolic expressions ([`Expr`]) with simplification, exact
//!   derivatives and a printer; [`parse`]: the parser, with positioned errors.
//! - [`compile`]: the compiler from expressions to a straight-line [`Program`] that runs
//!   on any [`Real`].
//!
//! This crate knows nothing of surfaces, systems or brackets.

pub mod compile;
pub mod expr;
pub mod parse;
pub mod real;

pub use compile::Program;
pub use expr::Expr;
pub use real::Real;
