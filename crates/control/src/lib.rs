//! # chaplygin-control
//!
//! Closed-loop tracking of the knife edge, the rolling disk and the rolling sphere on any
//! surface, written on each system's one definition (its [`ControlAffine`](chaplygin_systems::ControlAffine)
//! fields and its constraints, evaluated at jets for exact derivatives); no equation is
//! typed twice. Every law is derived in `docs/control.md`.
//!
//! - [`model`]: [`TrackedSystem`], the typed controls and smooth tangent directions of a
//!   system;
//! - [`ball`]: the rolling sphere's chart on `M x SO(3)` (with `log`), its frame as a
//!   gauge and its slip;
//! - [`chart`]: the orthonormal frame of `T_q Q`, the error `e = local(q_ref, q)` and its
//!   inverse [`retract`](chart::retract);
//! - [`reference`]: a schedule integrated once and looked up in O(1);
//! - [`linearise`](mod@linearise): `A(t)`, `B(t)` of the error dynamics;
//! - [`lqr`]: the time-varying LQR tracker (backward Riccati, Gramian check);
//! - [`geometric`]: Kanayama's tracker written intrinsically (knife edge, disk);
//! - [`radius`]: the ball's radius estimated from measured states, and the LQR with the
//!   feed-forward of the estimate;
//! - [`replan`]: point stabilisation by re-planning at the end of each plan, its steps
//!   on control-period boundaries, and [`Handover`] from a tracker to it at the end of a
//!   rest-to-rest reference;
//! - [`time_varying`]: the smooth time-varying stabiliser of the knife edge on the plane
//!   (the classical baseline);
//! - [`closed_loop`]: the step API [`Controller`], the sample-and-hold simulator with
//!   seeded [`Disturbance`]s, and the [`OpenLoop`] baseline.

pub mod ball;
pub mod chart;
pub mod closed_loop;
pub mod error;
pub mod geometric;
pub mod linearise;
pub mod lqr;
pub mod model;
pub mod radius;
pub mod reference;
pub mod replan;
pub mod time_varying;

pub use ball::BallRates;
pub use closed_loop::{
    ClosedLoopOptions, ClosedLoopRun, Controller, Disturbance, OpenLoop, simulate_closed_loop,
};
pub use error::ControlError;
pub use geometric::{GeometricTracker, KanayamaGains};
pub use linearise::{Linearisation, linearise};
pub use lqr::{
    BallLqr, DiskLqr, KnifeEdgeDynamicLqr, KnifeEdgeLqr, LqrOptions, LqrTracker, LqrWeights,
};
pub use model::{ControlVector, Slip, TrackedSystem};
pub use radius::{EstimatedRadiusLqr, RadiusEstimate, RadiusEstimator};
pub use reference::{Located, Reference};
pub use replan::{Handover, PointToPoint, Replanner};
pub use time_varying::TimeVaryingStabiliser;
