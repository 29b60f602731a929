//! # chaplygin-lie
//!
//! Lie brackets of control vector fields, the rank of the distribution they span on the
//! configuration manifold, and Sussmann's sufficient condition (Section 4.3), computed
//! symbolically from the one generic definition of every surface and system and then
//! evaluated numerically at many points.
//!
//! The symbolic scalars ([`Expr`](chaplygin_expr::Expr)), their parser and compiler are
//! `chaplygin-expr`'s.
//!
//! - [`field`]: vector fields, the bracket `[f, g] = Dg f - Df g` (Section 2.9) and
//!   [`SymbolicSystem`], traced from a built-in system or read from a file ([`spec`]).
//! - [`basis`]: the Lyndon basis of brackets up to a depth, with degrees.
//! - [`tape`]: compiled straight-line code, evaluated at [`tape::LANES`] points at once.
//! - [`rank`]: the rank in an orthonormal basis of `T_q Q`, singular values and margin.
//! - [`analysis`]: the compiled bracket set of a system, Chow / accessibility rank at a
//!   point and Sussmann's check ([`sussmann`]).
//! - [`sketch`]: a mergeable quantile sketch with exact count, minimum and maximum.
//! - [`builtin`] and [`audit`]: the built-in systems and surfaces, seeded sampling on `Q`
//!   and the parallel rank sweep; the audit's requests, report and shard merge built on
//!   it are `chaplygin_api::audit`'s.
//! - [`growth`]: the growth vector, degree of nonholonomy and regular points.
//! - [`taylor`] and [`numeric`]: truncated Taylor series as a scalar, and brackets
//!   evaluated numerically from them along the fields' flows (no symbolic high
//!   derivatives).
//! - [`reference`]: larger reference systems (the car with `n` trailers, a chained form)
//!   as shipped system files.

pub mod analysis;
pub mod audit;
pub mod basis;
pub mod builtin;
pub mod decide;
pub mod double_double;
pub mod field;
pub mod growth;
pub mod numeric;
pub mod poly;
pub mod rank;
pub mod reference;
pub mod sketch;
pub mod spec;
pub mod sussmann;
pub mod tape;
pub mod taylor;

pub use chaplygin_expr::Expr;
pub use field::SymbolicSystem;
