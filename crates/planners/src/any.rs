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

use crate::dynamic::{self, BallDynamicPlan, KnifeEdgeDynamicPlan, at_rest};
use crate::error::PlanError;
use crate::general::{self, GeneralOptions};
use crate::plan::{
    BallPlan, DiskPlan, Flag, KnifeEdgePlan, PlanInfo, PlanOptions, TerminalError, VerifyMode,
};
use crate::timing::Timing;
use crate::{plan_knife_edge, plan_rolling_disk, plan_rolling_sphere};
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_systems::{
    KnifeEdgeDynamicState, KnifeEdgeState, RollingDiskState, RollingSphereDynamicState,
    RollingSphereState, SystemKind,
};
use nalgebra::Vector2;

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
    /// The knife edge with dynamic extension, rest to rest with accelerations of at most
    /// `max_accel` ([`dynamic`](crate::dynamic)).
    KnifeEdgeDynamic {
        /// The acceleration bound.
        max_accel: f64,
        /// The start (at rest).
        start: KnifeEdgeDynamicState,
        /// The goal (at rest).
        goal: KnifeEdgeDynamicState,
    },
    /// The rolling sphere of radius `r_s` with dynamic extension, rest to rest with
    /// angular accelerations of at most `max_accel` (the goal's frame is not a goal).
    RollingSphereDynamic {
        /// `r_s`.
        ball_radius: f64,
        /// The acceleration bound.
        max_accel: f64,
        /// The start (at rest).
        start: RollingSphereDynamicState,
        /// The goal (at rest).
        goal: RollingSphereDynamicState,
    },
}

impl Endpoints {
    /// The system planned ([`SystemKind::extends`] names the system a dynamic extension
    /// extends, whose planner makes its path).
    pub fn kind(&self) -> SystemKind {
        match self {
            Self::KnifeEdge { .. } => SystemKind::KnifeEdge,
            Self::RollingDisk { .. } => SystemKind::RollingDisk,
            Self::RollingSphere { .. } => SystemKind::RollingSphere,
            Self::KnifeEdgeDynamic { .. } => SystemKind::KnifeEdgeDynamic,
            Self::RollingSphereDynamic { .. } => SystemKind::RollingSphereDynamic,
        }
    }

    /// Whether the system is a dynamic extension (the plan is time-scaled).
    pub fn is_dynamic(&self) -> bool {
        matches!(
            self,
            Self::KnifeEdgeDynamic { .. } | Self::RollingSphereDynamic { .. }
        )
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
    /// A rest-to-rest plan of the knife edge with dynamic extension.
    KnifeEdgeDynamic(KnifeEdgeDynamicPlan),
    /// A rest-to-rest plan of the rolling sphere with dynamic extension.
    RollingSphereDynamic(BallDynamicPlan),
}

impl AnyPlan {
    /// The number of segments.
    pub fn len(&self) -> usize {
        match self {
            Self::KnifeEdge(p) => p.segments.len(),
            Self::RollingDisk(p) => p.segments.len(),
            Self::RollingSphere(p) => p.segments.len(),
            Self::KnifeEdgeDynamic(p) => p.plan.segments.len(),
            Self::RollingSphereDynamic(p) => p.plan.segments.len(),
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
            Self::KnifeEdgeDynamic(p) => p.plan.duration(),
            Self::RollingSphereDynamic(p) => p.plan.duration(),
        }
    }

    /// The terminal error of the integrated plan (`None` if it was not verified).
    pub fn error(&self) -> Option<TerminalError> {
        match self {
            Self::KnifeEdge(p) => p.verification.as_ref().map(|v| v.error),
            Self::RollingDisk(p) => p.verification.as_ref().map(|v| v.error),
            Self::RollingSphere(p) => p.verification.as_ref().map(|v| v.error),
            Self::KnifeEdgeDynamic(p) => p.plan.verification.as_ref().map(|v| v.error),
            Self::RollingSphereDynamic(p) => p.plan.verification.as_ref().map(|v| v.error),
        }
    }

    /// Null steps, choices made, projections.
    pub fn flags(&self) -> &[Flag] {
        match self {
            Self::KnifeEdge(p) => &p.flags,
            Self::RollingDisk(p) => &p.flags,
            Self::RollingSphere(p) => &p.flags,
            Self::KnifeEdgeDynamic(p) => &p.plan.flags,
            Self::RollingSphereDynamic(p) => &p.plan.flags,
        }
    }

    /// Planner-specific numbers.
    pub fn info(&self) -> &PlanInfo {
        match self {
            Self::KnifeEdge(p) => &p.info,
            Self::RollingDisk(p) => &p.info,
            Self::RollingSphere(p) => &p.info,
            Self::KnifeEdgeDynamic(p) => &p.plan.info,
            Self::RollingSphereDynamic(p) => &p.plan.info,
        }
    }

    /// The length of the contact point's path: `sum |V| T` (knife edge), `r int |omega_r|`
    /// (disk, its roll rate linear in each segment), `r_s sum |w| T` (ball); a dynamic
    /// extension's is its kinematic plan's (the path is the same).
    pub fn path_length(&self, endpoints: &Endpoints) -> f64 {
        match (self, endpoints) {
            (Self::KnifeEdge(p), _) => knife_length(p),
            (Self::KnifeEdgeDynamic(p), _) => knife_length(&p.kinematic),
            (
                Self::RollingSphereDynamic(p),
                Endpoints::RollingSphereDynamic { ball_radius, .. },
            ) => ball_length(&p.kinematic, *ball_radius),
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
                ball_length(p, *ball_radius)
            }
            // A plan of another system than the endpoints': no length.
            _ => f64::NAN,
        }
    }
}

/// `sum |V| T`.
fn knife_length(p: &KnifeEdgePlan) -> f64 {
    p.segments
        .iter()
        .map(|s| s.controls.speed.abs() * s.duration)
        .sum()
}

/// `r_s sum |w| T`.
fn ball_length(p: &BallPlan, ball_radius: f64) -> f64 {
    let angle: f64 = p
        .segments
        .iter()
        .map(|s| s.controls.rate.abs() * s.duration)
        .sum();
    ball_radius * angle
}

/// The kinematic options of a dynamic plan: the kinematic plan is not verified (the
/// dynamic plan is).
fn kinematic_options(options: &PlanOptions) -> PlanOptions {
    options.with_verify(VerifyMode::None)
}

const KNIFE_DYNAMIC: &str = "knife edge with dynamic extension";
const BALL_DYNAMIC: &str = "rolling sphere with dynamic extension";

/// Both states of a dynamic plan at rest.
fn both_at_rest(
    planner: &'static str,
    rates: [Vector2<f64>; 2],
    options: &PlanOptions,
) -> Result<(), PlanError> {
    let [start, goal] = rates;
    at_rest(planner, "start", &start, options.manifold_tolerance)?;
    at_rest(planner, "goal", &goal, options.manifold_tolerance)
}

fn knife_rates(s: &KnifeEdgeDynamicState) -> Vector2<f64> {
    Vector2::new(s.speed, s.turn_rate)
}

fn ball_rates(s: &RollingSphereDynamicState) -> Vector2<f64> {
    Vector2::new(s.omega1, s.omega2)
}

fn knife_of(s: &KnifeEdgeDynamicState) -> KnifeEdgeState {
    KnifeEdgeState {
        x: s.x,
        heading: s.heading,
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
        Endpoints::KnifeEdgeDynamic {
            max_accel,
            start,
            goal,
        } => {
            both_at_rest(
                KNIFE_DYNAMIC,
                [knife_rates(start), knife_rates(goal)],
                options,
            )?;
            let kinematic = plan_knife_edge(
                surface,
                &knife_of(start),
                &knife_of(goal),
                timing,
                &kinematic_options(options),
            )?;
            AnyPlan::KnifeEdgeDynamic(dynamic::knife_edge(
                surface,
                kinematic,
                *max_accel,
                options.verify,
            )?)
        }
        Endpoints::RollingSphereDynamic {
            ball_radius,
            max_accel,
            start,
            goal,
        } => {
            both_at_rest(BALL_DYNAMIC, [ball_rates(start), ball_rates(goal)], options)?;
            let kinematic = plan_rolling_sphere(
                surface,
                *ball_radius,
                &start.kinematic(),
                &goal.kinematic(),
                timing,
                &kinematic_options(options),
            )?;
            AnyPlan::RollingSphereDynamic(dynamic::rolling_sphere(
                surface,
                *ball_radius,
                kinematic,
                *max_accel,
                options.verify,
            )?)
        }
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
        Endpoints::KnifeEdgeDynamic {
            max_accel,
            start,
            goal,
        } => {
            both_at_rest(
                KNIFE_DYNAMIC,
                [knife_rates(start), knife_rates(goal)],
                options,
            )?;
            let kinematic = general::knife_edge(
                surface,
                &knife_of(start),
                &knife_of(goal),
                timing,
                &kinematic_options(options),
                general,
            )?
            .plan;
            AnyPlan::KnifeEdgeDynamic(dynamic::knife_edge_on_surface(
                surface,
                kinematic,
                *max_accel,
                options.verify,
            )?)
        }
        Endpoints::RollingSphereDynamic {
            ball_radius,
            max_accel,
            start,
            goal,
        } => {
            both_at_rest(BALL_DYNAMIC, [ball_rates(start), ball_rates(goal)], options)?;
            let kinematic = general::rolling_sphere(
                surface,
                *ball_radius,
                &start.kinematic(),
                &goal.kinematic(),
                timing,
                &kinematic_options(options),
                general,
            )?
            .plan;
            AnyPlan::RollingSphereDynamic(dynamic::rolling_sphere_on_surface(
                surface,
                *ball_radius,
                kinematic,
                *max_accel,
                options.verify,
            )?)
        }
    })
}
