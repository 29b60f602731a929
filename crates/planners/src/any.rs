//! Planning any of the three systems through one entry point: [`Endpoints`] (the system,
//! its radius, the start and the goal as the systems' typed states) in, [`AnyPlan`] (the
//! typed plan of that system) out. [`plan`] runs the dissertation's planners,
//! [`plan_on_surface`] the planners of [`general`](crate::general) that plan on any
//! surface; a front end picks one and serialises the plan it gets.
//!
//! ```
//! use chaplygin_planners::any::{self, AnyPlan, Endpoints};
//! use chaplygin_planners::{PlanOptions, Timing};
//! use chaplygin_geometry::{AnySurface, Plane};
//! use chaplygin_systems::KnifeEdgeState;
//! use nalgebra::Vector3;
//! let endpoints = Endpoints::KnifeEdge {
//!     start: KnifeEdgeState { x: Vector3::new(2.0, 2.0, 0.0), heading: Vector3::y() },
//!     goal: KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() },
//! };
//! let surface = AnySurface::Plane(Plane::horizontal());
//! let plan = any::plan(&surface, &endpoints, &Timing::StepDuration(2.0), &PlanOptions::default())?;
//! let AnyPlan::KnifeEdge(plan) = plan else { unreachable!() };
//! assert_eq!(plan.segments.len(), 3);
//! assert_eq!(plan.segments[0].controls.speed, 0.0);
//! approx::assert_abs_diff_eq!(plan.verification.unwrap().error.position, 0.0, epsilon = 1e-12);
//! # Ok::<(), chaplygin_planners::PlanError>(())
//! ```

use crate::error::PlanError;
use crate::general::{self, GeneralOptions};
use crate::plan::{BallPlan, DiskPlan, Flag, KnifeEdgePlan, PlanInfo, PlanOptions, TerminalError};
use crate::timing::Timing;
use crate::{plan_knife_edge, plan_rolling_disk, plan_rolling_sphere};
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState, SystemKind};

/// A system with its radius, and the start and goal to plan between.
#[derive(Debug, Clone, PartialEq)]
pub enum Endpoints {
    /// The knife edge.
    KnifeEdge {
        /// The start.
        start: KnifeEdgeState,
        /// The goal.
        goal: KnifeEdgeState,
    },
    /// The rolling disk of radius `r`.
    RollingDisk {
        /// `r`.
        disk_radius: f64,
        /// The start.
        start: RollingDiskState,
        /// The goal.
        goal: RollingDiskState,
    },
    /// The rolling sphere of radius `r_s` (the goal's frame is not a goal).
    RollingSphere {
        /// `r_s`.
        ball_radius: f64,
        /// The start.
        start: RollingSphereState,
        /// The goal.
        goal: RollingSphereState,
    },
}

impl Endpoints {
    /// The system planned.
    pub fn kind(&self) -> SystemKind {
        match self {
            Self::KnifeEdge { .. } => SystemKind::KnifeEdge,
            Self::RollingDisk { .. } => SystemKind::RollingDisk,
            Self::RollingSphere { .. } => SystemKind::RollingSphere,
        }
    }
}

/// The plan of one of the three systems.
#[derive(Debug, Clone, PartialEq)]
#[expect(
    clippy::large_enum_variant,
    reason = "one value per plan, built once and matched on: boxing buys nothing"
)]
pub enum AnyPlan {
    /// A knife-edge plan.
    KnifeEdge(KnifeEdgePlan),
    /// A rolling-disk plan.
    RollingDisk(DiskPlan),
    /// A rolling-sphere plan.
    RollingSphere(BallPlan),
}

impl AnyPlan {
    /// The number of segments.
    pub fn len(&self) -> usize {
        match self {
            Self::KnifeEdge(p) => p.segments.len(),
            Self::RollingDisk(p) => p.segments.len(),
            Self::RollingSphere(p) => p.segments.len(),
        }
    }

    /// Whether the plan has no segments.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The total duration.
    pub fn duration(&self) -> f64 {
        match self {
            Self::KnifeEdge(p) => p.duration(),
            Self::RollingDisk(p) => p.duration(),
            Self::RollingSphere(p) => p.duration(),
        }
    }

    /// The terminal error of the integrated plan (`None` if it was not verified).
    pub fn error(&self) -> Option<TerminalError> {
        match self {
            Self::KnifeEdge(p) => p.verification.as_ref().map(|v| v.error),
            Self::RollingDisk(p) => p.verification.as_ref().map(|v| v.error),
            Self::RollingSphere(p) => p.verification.as_ref().map(|v| v.error),
        }
    }

    /// Null steps, choices made, projections.
    pub fn flags(&self) -> &[Flag] {
        match self {
            Self::KnifeEdge(p) => &p.flags,
            Self::RollingDisk(p) => &p.flags,
            Self::RollingSphere(p) => &p.flags,
        }
    }

    /// Planner-specific numbers.
    pub fn info(&self) -> &PlanInfo {
        match self {
            Self::KnifeEdge(p) => &p.info,
            Self::RollingDisk(p) => &p.info,
            Self::RollingSphere(p) => &p.info,
        }
    }

    /// The length of the contact point's path: `sum |V| T` (knife edge), `r int |omega_r|`
    /// (disk, its roll rate linear in each segment), `r_s sum |w| T` (ball).
    pub fn path_length(&self, endpoints: &Endpoints) -> f64 {
        match (self, endpoints) {
            (Self::KnifeEdge(p), _) => p
                .segments
                .iter()
                .map(|s| s.controls.speed.abs() * s.duration)
                .sum(),
            (Self::RollingDisk(p), Endpoints::RollingDisk { disk_radius, .. }) => {
                let starts = std::iter::once(&p.start).chain(&p.waypoints);
                let angle: f64 = p
                    .segments
                    .iter()
                    .zip(starts)
                    .map(|(s, q)| abs_integral(q.roll_rate, s.controls.roll_accel, s.duration))
                    .sum();
                disk_radius * angle
            }
            (Self::RollingSphere(p), Endpoints::RollingSphere { ball_radius, .. }) => {
                let angle: f64 = p
                    .segments
                    .iter()
                    .map(|s| s.controls.rate.abs() * s.duration)
                    .sum();
                ball_radius * angle
            }
            // A plan of another system than the endpoints': no length.
            _ => f64::NAN,
        }
    }
}

/// `int_0^T |w0 + u t| dt`: the rolling angle of a segment of constant acceleration.
fn abs_integral(w0: f64, u: f64, duration: f64) -> f64 {
    let w1 = w0 + u * duration;
    if w0 * w1 >= 0.0 {
        0.5 * (w0.abs() + w1.abs()) * duration
    } else {
        // The rate changes sign at t* = -w0 / u inside the segment: two triangles.
        let t_star = -w0 / u;
        0.5 * (w0.abs() * t_star + w1.abs() * (duration - t_star))
    }
}

/// Plans with the dissertation's planner of the system on `surface` (verified by
/// integration as `options.verify` asks); [`PlanError::UnsupportedSurface`] where the
/// dissertation has none.
pub fn plan(
    surface: &AnySurface,
    endpoints: &Endpoints,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<AnyPlan, PlanError> {
    Ok(match endpoints {
        Endpoints::KnifeEdge { start, goal } => {
            AnyPlan::KnifeEdge(plan_knife_edge(surface, start, goal, timing, options)?)
        }
        Endpoints::RollingDisk {
            disk_radius,
            start,
            goal,
        } => AnyPlan::RollingDisk(plan_rolling_disk(
            surface,
            *disk_radius,
            start,
            goal,
            timing,
            options,
        )?),
        Endpoints::RollingSphere {
            ball_radius,
            start,
            goal,
        } => AnyPlan::RollingSphere(plan_rolling_sphere(
            surface,
            *ball_radius,
            start,
            goal,
            timing,
            options,
        )?),
    })
}

/// Plans on any surface `M` with the planners of [`general`](crate::general): turn,
/// geodesic, turn for the knife edge and the disk; eleven solved rolls for the ball.
///
/// ```
/// use chaplygin_planners::any::{self, AnyPlan, Endpoints};
/// use chaplygin_planners::{GeneralOptions, PlanOptions, Timing};
/// use chaplygin_geometry::Ellipsoid;
/// use chaplygin_systems::KnifeEdgeState;
/// use nalgebra::Vector3;
/// let e = Ellipsoid::new([2.0, 1.5, 1.0])?;
/// let endpoints = Endpoints::KnifeEdge {
///     start: KnifeEdgeState { x: Vector3::new(2.0, 0.0, 0.0), heading: Vector3::z() },
///     goal: KnifeEdgeState { x: Vector3::new(0.0, 0.0, 1.0), heading: Vector3::y() },
/// };
/// let plan = any::plan_on_surface(
///     &e,
///     &endpoints,
///     &Timing::StepDuration(1.0),
///     &PlanOptions::default(),
///     &GeneralOptions::default(),
/// )
/// .unwrap();
/// assert_eq!(plan.len(), 3);
/// assert!(plan.error().unwrap().position < 1e-8);
/// # Ok::<(), chaplygin_geometry::GeometryError>(())
/// ```
pub fn plan_on_surface<M: Surface + Clone>(
    surface: &M,
    endpoints: &Endpoints,
    timing: &Timing,
    options: &PlanOptions,
    general: &GeneralOptions,
) -> Result<AnyPlan, PlanError> {
    Ok(match endpoints {
        Endpoints::KnifeEdge { start, goal } => AnyPlan::KnifeEdge(
            general::knife_edge(surface, start, goal, timing, options, general)?.plan,
        ),
        Endpoints::RollingDisk {
            disk_radius,
            start,
            goal,
        } => AnyPlan::RollingDisk(
            general::rolling_disk(surface, *disk_radius, start, goal, timing, options, general)?
                .plan,
        ),
        Endpoints::RollingSphere {
            ball_radius,
            start,
            goal,
        } => AnyPlan::RollingSphere(
            general::rolling_sphere(surface, *ball_radius, start, goal, timing, options, general)?
                .plan,
        ),
    })
}
