//! Verification: integrate a plan from its start with the project's integrator (the
//! closed-form flows where they exist, otherwise `simulate`) and measure the distance of
//! the end state from the goal.

use crate::error::PlanError;
use crate::knife_edge::heading_error;
use crate::plan::{
    BallPlan, DiskPlan, KnifeEdgePlan, TerminalError, Verification, VerifiedBy, VerifyMode,
    default_integrator,
};
use chaplygin_geometry::{AnySurface, Surface, so3};
use chaplygin_integrator::{
    IntegratorConfig, IntegratorError, Segment, simulate, simulate_rolling_sphere,
};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::{SVector, Vector2};

/// The composition of the closed-form flows of each segment.
pub(crate) fn compose_exact<Sys: ExactFlow<N, M> + ?Sized, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
) -> Result<SVector<f64, N>, PlanError> {
    segments.iter().try_fold(*q0, |q, s| {
        system
            .exact_flow(&q, &s.controls, s.duration)
            .ok_or(PlanError::Verification(
                IntegratorError::MethodNotApplicable {
                    method: "exact",
                    reason: "no closed-form flow for this segment",
                },
            ))
    })
}

fn integrate<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    config: &IntegratorConfig,
) -> Result<SVector<f64, N>, PlanError>
where
    Sys: ControlAffine<N, M> + ConfigurationManifold<N>,
{
    Ok(simulate(system, q0, segments, config, None)?.final_state)
}

/// How one plan is run: exact flow or an integrator configuration.
enum Run {
    Exact,
    Integrate(IntegratorConfig),
}

fn run_mode(mode: VerifyMode, has_exact: bool) -> Option<Run> {
    match mode {
        VerifyMode::None => None,
        VerifyMode::Auto if has_exact => Some(Run::Exact),
        VerifyMode::Auto => Some(Run::Integrate(default_integrator())),
        VerifyMode::Integrate(c) => Some(Run::Integrate(c)),
    }
}

fn method(run: &Run) -> VerifiedBy {
    match run {
        Run::Exact => VerifiedBy::ExactFlow,
        Run::Integrate(c) => VerifiedBy::Integrator(*c),
    }
}

fn segments<C, F: Fn(&C) -> Vector2<f64>>(
    plan: &[crate::plan::PlanSegment<C>],
    f: F,
) -> Vec<Segment<2>> {
    plan.iter()
        .map(|s| Segment {
            duration: s.duration,
            controls: f(&s.controls),
        })
        .collect()
}

fn knife_error(end: &KnifeEdgeState, goal: &KnifeEdgeState) -> TerminalError {
    TerminalError {
        position: (end.x - goal.x).norm(),
        heading: Some(heading_error(&end.heading, &goal.heading)),
        ..TerminalError::default()
    }
}

fn run_knife<M: Surface + Clone>(
    surface: &M,
    run: &Run,
    plan: &KnifeEdgePlan,
) -> Result<SVector<f64, 6>, PlanError>
where
    KnifeEdge<M>: ExactFlow<6, 2>,
{
    let system = KnifeEdge::new(surface.clone());
    let segs = segments(&plan.segments, |c| c.to_vector());
    let q0 = plan.start.to_vector();
    match run {
        Run::Exact => compose_exact(&system, &q0, &segs),
        Run::Integrate(c) => integrate(&system, &q0, &segs, c),
    }
}

fn run_knife_numeric<M: Surface + Clone>(
    surface: &M,
    config: &IntegratorConfig,
    plan: &KnifeEdgePlan,
) -> Result<SVector<f64, 6>, PlanError> {
    let system = KnifeEdge::new(surface.clone());
    let segs = segments(&plan.segments, |c| c.to_vector());
    integrate(&system, &plan.start.to_vector(), &segs, config)
}

/// Integrates a knife-edge plan from its start and compares with its goal. `Auto` uses
/// the exact flow on the plane and the sphere and DOP853 (1e-13) on the hyperboloid and
/// the torus; `None` returns `Ok(None)`.
pub fn verify_knife_edge(
    surface: &AnySurface,
    plan: &KnifeEdgePlan,
    mode: VerifyMode,
) -> Result<Option<Verification<KnifeEdgeState>>, PlanError> {
    let has_exact = chaplygin_systems::has_exact_flow(surface);
    let Some(run) = run_mode(mode, has_exact) else {
        return Ok(None);
    };
    let end = match (surface, &run) {
        (AnySurface::Plane(m), _) => run_knife(m, &run, plan)?,
        (AnySurface::Sphere(m), _) => run_knife(m, &run, plan)?,
        (AnySurface::Hyperboloid(m), Run::Integrate(c)) => run_knife_numeric(m, c, plan)?,
        (AnySurface::Torus(m), Run::Integrate(c)) => run_knife_numeric(m, c, plan)?,
        (
            other @ (AnySurface::Ellipsoid(_) | AnySurface::Cylinder(_) | AnySurface::Formula(_)),
            _,
        ) => {
            return Err(PlanError::UnsupportedSurface {
                planner: "knife edge",
                surface: other.name(),
            });
        }
        (_, Run::Exact) => {
            return Err(PlanError::Verification(
                IntegratorError::MethodNotApplicable {
                    method: "exact",
                    reason: "no closed-form flow on this surface",
                },
            ));
        }
    };
    let final_state = KnifeEdgeState::from_vector(&end);
    Ok(Some(Verification {
        error: knife_error(&final_state, &plan.goal),
        final_state,
        method: method(&run),
    }))
}

fn run_disk<M: Surface + Clone>(
    surface: &M,
    radius: f64,
    run: &Run,
    plan: &DiskPlan,
) -> Result<SVector<f64, 8>, PlanError>
where
    RollingDisk<M>: ExactFlow<8, 2>,
{
    let system = RollingDisk::new(surface.clone(), radius)?;
    let segs = segments(&plan.segments, |c| c.to_vector());
    let q0 = plan.start.to_vector();
    match run {
        Run::Exact => compose_exact(&system, &q0, &segs),
        Run::Integrate(c) => integrate(&system, &q0, &segs, c),
    }
}

/// Integrates a rolling-disk plan (disk of `radius`) and compares with its goal,
/// including the rest condition `omega_r = omega_s = 0`.
pub fn verify_rolling_disk(
    surface: &AnySurface,
    radius: f64,
    plan: &DiskPlan,
    mode: VerifyMode,
) -> Result<Option<Verification<RollingDiskState>>, PlanError> {
    let Some(run) = run_mode(mode, true) else {
        return Ok(None);
    };
    let end = match surface {
        AnySurface::Plane(m) => run_disk(m, radius, &run, plan)?,
        AnySurface::Sphere(m) => run_disk(m, radius, &run, plan)?,
        other => {
            return Err(PlanError::UnsupportedSurface {
                planner: "rolling disk",
                surface: other.name(),
            });
        }
    };
    let f = RollingDiskState::from_vector(&end);
    let g = &plan.goal;
    Ok(Some(Verification {
        error: TerminalError {
            position: (f.x - g.x).norm(),
            heading: Some(heading_error(&f.heading, &g.heading)),
            rest: Some(f.roll_rate.abs().max(f.steer_rate.abs())),
            ..TerminalError::default()
        },
        final_state: f,
        method: method(&run),
    }))
}

fn run_ball<M: Surface + Clone>(
    surface: &M,
    radius: f64,
    run: &Run,
    plan: &BallPlan,
) -> Result<SVector<f64, 18>, PlanError>
where
    RollingSphere<M>: ExactFlow<18, 2>,
{
    let system = RollingSphere::new(surface.clone(), radius)?;
    let segs = segments(&plan.segments, |c| c.to_vector());
    let q0 = plan.start.to_vector();
    match run {
        Run::Exact => compose_exact(&system, &q0, &segs),
        Run::Integrate(c) => Ok(simulate_rolling_sphere(&system, &q0, &segs, c, None)?.final_state),
    }
}

/// `|log(R^T R^f)|`, the attitude error.
pub(crate) fn attitude_error(r: &nalgebra::Matrix3<f64>, goal: &nalgebra::Matrix3<f64>) -> f64 {
    so3::log(&(r.transpose() * goal)).norm()
}

/// Integrates a rolling-sphere plan (ball of `radius`) and compares position and
/// attitude with its goal (the transported frame is not part of the goal).
pub fn verify_rolling_sphere(
    surface: &AnySurface,
    radius: f64,
    plan: &BallPlan,
    mode: VerifyMode,
) -> Result<Option<Verification<RollingSphereState>>, PlanError> {
    let Some(run) = run_mode(mode, true) else {
        return Ok(None);
    };
    let end = match surface {
        AnySurface::Plane(m) => run_ball(m, radius, &run, plan)?,
        AnySurface::Sphere(m) => run_ball(m, radius, &run, plan)?,
        other => {
            return Err(PlanError::UnsupportedSurface {
                planner: "rolling sphere",
                surface: other.name(),
            });
        }
    };
    let f = RollingSphereState::from_vector(&end);
    let g = &plan.goal;
    Ok(Some(Verification {
        error: TerminalError {
            position: (f.x - g.x).norm(),
            attitude: Some(attitude_error(&f.attitude, &g.attitude)),
            ..TerminalError::default()
        },
        final_state: f,
        method: method(&run),
    }))
}
