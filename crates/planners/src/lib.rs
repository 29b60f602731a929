//! # chaplygin-planners
//!
//! The motion planners of the dissertation for the knife edge (Chapter 3), the rolling
//! disk (Chapter 4) and the rolling sphere (Chapter 5), with the printed formulas
//! corrected (every correction is derived in `docs/planners.md`) and every plan
//! verifiable by integrating it with the project's integrator.
//!
//! A plan is data ([`Plan`]): segments of constant controls, each labelled with the thesis
//! step it implements; the state after each segment; flags (null steps of degenerate
//! inputs, choices made, projections); and, unless switched off, the [`Verification`]:
//! the plan integrated from its start and the terminal error against the goal.
//!
//! Entry points: [`plan_knife_edge`], [`plan_rolling_disk`], [`plan_rolling_sphere`]
//! (each dispatching on an [`AnySurface`](chaplygin_geometry::AnySurface)); the
//! per-surface planners live in
//! [`knife_edge`], [`rolling_disk`], [`rolling_sphere`]. [`any`] plans any of the three
//! systems through one entry point, typed states in and an [`AnyPlan`] out. Beyond the thesis,
//! [`general`] plans all three systems on any surface (generic over `Surface`, e.g. one
//! given by a formula) with the geodesic solver of [`geodesic`]. The derivation of every
//! correction to the printed formulas is in `docs/planners.md`.

pub mod any;
pub mod common;
pub mod dynamic;
pub mod error;
pub mod general;
pub mod geodesic;
pub mod knife_edge;
pub(crate) mod lm;
pub mod plan;
pub mod rolling_disk;
pub mod rolling_sphere;
pub mod thesis;
pub mod timing;
pub mod verify;

pub use any::{AnyPlan, Endpoints};
pub use dynamic::{
    BallDynamicControls, BallDynamicPlan, DynamicPlan, KnifeEdgeDynamicControls,
    KnifeEdgeDynamicPlan,
};
pub use error::PlanError;
pub use general::{BallSolve, GeneralOptions, SurfacePlan};
pub use geodesic::{Geodesic, GeodesicError, GeodesicOptions, solve_geodesic};
pub use knife_edge::plan_knife_edge;
pub use plan::{
    BallControls, BallPlan, DiskControls, DiskPlan, Flag, FlagKind, KnifeEdgeControls,
    KnifeEdgePlan, Plan, PlanInfo, PlanOptions, PlanSegment, RulingFamily, TerminalError,
    Verification, VerifiedBy, VerifyMode, default_integrator,
};
pub use rolling_disk::plan_rolling_disk;
pub use rolling_sphere::plan_rolling_sphere;
pub use timing::Timing;
pub use verify::{verify_knife_edge, verify_rolling_disk, verify_rolling_sphere};
