//! The typed errors of the systems layer.

use chaplygin_geometry::{GeometryError, Num};
use thiserror::Error;

/// Which constraint of a configuration manifold `Q` a state violates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// `phi(x) = 0`: the contact point lies on the surface (checked as the relative
    /// distance `|phi| / (|grad phi| max(|x|, L))`).
    OnSurface,
    /// `|v| = 1` for a heading or frame vector.
    UnitVector,
    /// `n(x) . v = 0`: a heading or frame vector lies in the tangent plane.
    Tangent,
    /// `gamma . sigma = 0` and `gamma x sigma = n` for a tangent frame.
    FrameOrthogonal,
    /// `R^T R = I`, `det R = 1`: the attitude is a rotation.
    Rotation,
    /// Every component is finite.
    Finite,
}

impl std::fmt::Display for Constraint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::OnSurface => {
                "|phi(x)| / (|grad phi| max(|x|, L)) (relative distance of the contact point to the surface)"
            }
            Self::UnitVector => "||v| - 1| (unit heading / frame vector)",
            Self::Tangent => "|n(x) . v| (heading / frame vector tangent to the surface)",
            Self::FrameOrthogonal => {
                "max(|gamma . sigma|, |gamma x sigma - n|) (orthogonal right-handed tangent frame)"
            }
            Self::Rotation => "||R^T R - I|| (attitude a rotation)",
            Self::Finite => "non-finite component",
        })
    }
}

/// What can go wrong in the systems layer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SystemError {
    /// A state is off its configuration manifold by more than the tolerance.
    #[error(
        "state is off the configuration manifold: {constraint} = {residual:e} > tolerance {tolerance:e} (in `{part}`)"
    )]
    OffManifold {
        /// The constraint violated.
        constraint: Constraint,
        /// The state part it concerns (`x`, `heading`, `attitude`, ...).
        part: &'static str,
        /// By how much.
        residual: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// A system parameter is out of range.
    #[error("invalid parameter `{parameter}` = {}: {requirement}", Num(*.value))]
    InvalidParameter {
        /// Which parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The projection onto the configuration manifold failed.
    #[error("projection onto the configuration manifold failed: {0}")]
    Projection(#[from] GeometryError),
}
