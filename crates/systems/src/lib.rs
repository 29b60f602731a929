//! # chaplygin-systems
//!
//! The three nonholonomic systems of the dissertation, each on any
//! [`Surface`](chaplygin_geometry::Surface), written once over any
//! [`Real`](chaplygin_geometry::Real) as a control-affine system
//! `qdot = f(q) + sum_i g_i(q) u_i` ([`ControlAffine`]) on a configuration manifold `Q`
//! ([`ConfigurationManifold`]):
//!
//! - [`KnifeEdge`] (3.1)-(3.2) and [`KnifeEdgeSigma`] (3.4)-(3.5): state `(x, gamma)`,
//!   controls speed and turn rate;
//! - [`RollingDisk`] (4.4)-(4.7): the knife edge with a dynamic extension, controls the
//!   rolling and steering accelerations (a system with drift);
//! - [`RollingSphere`] (5.1)-(5.4): `(x, R)` and the transported frame, rolling without
//!   slip or twist; [`RollingSphereAttitude`], the same ball on `M x SO(3)` without the
//!   frame (`dim Q = 5`);
//! - [`KnifeEdgeDynamic`] and [`RollingSphereDynamic`]: the knife edge and the ball with
//!   dynamic extension ([`DynamicExtension`]), controls the accelerations;
//! - [`BallGravity`]: the homogeneous ball rolling under gravity (`x, R, Omega`), with
//!   optional tangent torques.
//!
//! Where constant controls have a closed-form flow (plane and sphere), [`ExactFlow`]
//! gives it. This crate knows nothing of integrators, brackets or planners.

pub mod ball_gravity;
pub mod dynamic;
pub mod error;
mod kind;
pub mod knife_edge;
mod parts;
pub mod rolling_disk;
pub mod rolling_sphere;
pub mod traits;

pub use ball_gravity::{BallGravity, BallGravityState};
pub use dynamic::{
    DynamicExtension, KnifeEdgeDynamic, KnifeEdgeDynamicState, RollingSphereDynamic,
    RollingSphereDynamicState,
};
pub use error::{Constraint, SystemError};
pub use kind::SystemKind;
pub use knife_edge::{KnifeEdge, KnifeEdgeSigma, KnifeEdgeState};
pub use rolling_disk::{RollingDisk, RollingDiskState};
pub use rolling_sphere::{
    RollingSphere, RollingSphereAttitude, RollingSphereAttitudeState, RollingSphereState,
    default_frame,
};
pub use traits::{
    ConfigurationManifold, ControlAffine, ExactFlow, Fields, Residuals, has_exact_flow,
};

/// The README's library example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;
