//! The scalar abstraction every equation in chaplygin is written over.
//!
//! A surface's `phi` and a system's vector fields are written once, generic over
//! [`Real`]. Evaluated at `f64` they are the numeric fields the integrator steps; at
//! `chaplygin_geometry::jet::Jet` they give exact derivatives (gradient, Hessian,
//! Jacobians); at a symbolic [`Expr`](crate::Expr) they give the formulas that Lie
//! brackets are taken of. Only operations every such scalar can provide are required:
//! field arithmetic and a few elementary functions, no comparisons.

use nalgebra::{ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign};
use num_traits::{One, Zero};
use std::ops::Neg;

/// A scalar that the one generic definition of a surface or a vector field can be
/// evaluated on: `f64`, a jet (`chaplygin_geometry::jet::Jet`) or a symbolic
/// [`Expr`](crate::Expr).
///
/// The trait asks for arithmetic and elementary functions only; there is no ordering,
/// so generic code cannot branch on values and the same code is valid symbolically.
pub trait Real:
    nalgebra::Scalar
    + Zero
    + One
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + ClosedDivAssign
    + Neg<Output = Self>
    + Send
    + Sync
{
    /// The constant `v`.
    fn from_f64(v: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Natural exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Quadrant-aware arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// `self * self`, written so that symbolic scalars can keep it as one power.
    fn square(self) -> Self {
        self.powi(2)
    }
}

impl Real for f64 {
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn square(self) -> Self {
        self * self
    }
}
