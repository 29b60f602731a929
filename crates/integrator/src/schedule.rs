//! Piecewise-constant control schedules: integrate segment by segment, landing exactly
//! on each switching time.

use crate::config::IntegratorConfig;
use crate::error::IntegratorError;
use chaplygin_geometry::Surface;
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, Residuals, RollingSphere,
};
use nalgebra::SVector;

/// One segment of a schedule: constant controls held for `duration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment<const M: usize> {
    /// How long (finite, >= 0).
    pub duration: f64,
    /// The constant controls, in the order of the system's `control_names`.
    pub controls: SVector<f64, M>,
}

/// A trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const N: usize> {
    /// The time.
    pub t: f64,
    /// The ambient state.
    pub state: SVector<f64, N>,
}

/// The result of integrating a schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory<const N: usize> {
    /// The state at the end of the schedule.
    pub final_state: SVector<f64, N>,
    /// The state at the end of every segment (the last equals `final_state`).
    pub segment_ends: Vec<SVector<f64, N>>,
    /// Samples every `sample_dt` (from dense output for the adaptive methods) plus every
    /// segment end, in time order; empty when no `sample_dt` was asked for.
    pub samples: Vec<Sample<N>>,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive methods).
    pub rejected_steps: usize,
    /// Vector-field evaluations.
    pub evaluations: usize,
    /// The constraint residuals of `final_state`.
    pub residuals: Residuals,
    /// The largest residual of each kind seen at any step.
    pub max_residuals: Residuals,
}

/// Integrates `system` from `q0` through `segments` with `config.method` (RK4, DOPRI5 or
/// DOP853; `Exact` and `Rkmk4` have their own entry points).
pub fn simulate<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    config: &IntegratorConfig,
    sample_dt: Option<f64>,
) -> Result<Trajectory<N>, IntegratorError>
where
    Sys: ControlAffine<N, M> + ConfigurationManifold<N>,
{
    let _ = (system, q0, segments, config, sample_dt);
    Err(IntegratorError::MethodNotApplicable {
        method: "any",
        reason: "not implemented yet",
    })
}

/// The closed-form flow of each segment (`Method::Exact`), sampled like [`simulate`].
pub fn simulate_exact<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    sample_dt: Option<f64>,
) -> Result<Trajectory<N>, IntegratorError>
where
    Sys: ExactFlow<N, M> + ConfigurationManifold<N>,
{
    let _ = (system, q0, segments, sample_dt);
    Err(IntegratorError::MethodNotApplicable {
        method: "exact",
        reason: "not implemented yet",
    })
}

/// The rolling sphere with any method of `config`, including `Rkmk4` (the attitude
/// advanced on SO(3) by exponentials).
pub fn simulate_rolling_sphere<M: Surface>(
    system: &RollingSphere<M>,
    q0: &SVector<f64, 18>,
    segments: &[Segment<2>],
    config: &IntegratorConfig,
    sample_dt: Option<f64>,
) -> Result<Trajectory<18>, IntegratorError> {
    let _ = (system, q0, segments, config, sample_dt);
    Err(IntegratorError::MethodNotApplicable {
        method: "rkmk4",
        reason: "not implemented yet",
    })
}
