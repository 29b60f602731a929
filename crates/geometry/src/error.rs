//! The typed errors of the geometry layer.

use crate::num::Num;
use thiserror::Error;

/// What can go wrong in the geometry layer; every variant carries the numbers involved.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A surface parameter is out of its valid range.
    #[error("invalid {surface} parameter `{parameter}` = {value}: {requirement}")]
    InvalidParameter {
        /// Which surface.
        surface: &'static str,
        /// Which parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// A vector that must be non-zero and finite was not.
    #[error("`{what}` must be a finite non-zero vector, got [{}, {}, {}]", .value[0], .value[1], .value[2])]
    DegenerateVector {
        /// Which vector.
        what: &'static str,
        /// Its components.
        value: [f64; 3],
    },
    /// Newton projection onto the surface did not converge within its iteration limit.
    #[error(
        "projection onto the surface did not converge in {iterations} iterations: last distance step |phi|/|grad phi| = {residual:e} > tolerance {tolerance:e}"
    )]
    ProjectionNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// The last Newton step `|phi| / |grad phi|` (a distance).
        residual: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
    /// A matrix with `det < 0` where a rotation was asked for: its nearest orthogonal
    /// matrix is a reflection ([`so3::nearest_rotation`](crate::so3::nearest_rotation)).
    #[error("the matrix is a reflection, not near a rotation: det = {determinant:e} < 0")]
    Reflection {
        /// Its determinant.
        determinant: f64,
    },
    /// A singular or non-finite matrix where a rotation was asked for (no polar factor).
    #[error("the matrix is singular or not finite (det = {determinant:e}): no nearest rotation")]
    SingularMatrix {
        /// Its determinant.
        determinant: f64,
    },
    /// The polar decomposition's Newton iteration did not converge within its limit.
    #[error("polar decomposition not converged in {iterations} iterations: last step {residual:e}")]
    PolarNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// The last step `|X_(k+1) - X_k|_F`.
        residual: f64,
    },
    /// The gradient of `phi` vanished (or was not finite) where a normal was needed.
    #[error(
        "grad phi vanishes at [{}, {}, {}] (|grad phi| = {gradient_norm:e}): no normal there",
        Num(.point[0]), Num(.point[1]), Num(.point[2])
    )]
    SingularPoint {
        /// The point.
        point: [f64; 3],
        /// `|grad phi|` there.
        gradient_norm: f64,
    },
}
