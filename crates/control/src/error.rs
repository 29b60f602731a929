//! The typed errors of the control layer.

use chaplygin_geometry::Num;
use chaplygin_integrator::IntegratorError;
use chaplygin_systems::SystemError;
use thiserror::Error;

/// Why a reference, a linearisation, a controller or a closed-loop run failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A setting or a weight is out of range.
    #[error("invalid `{setting}` = {}: {requirement}", Num(*.value))]
    InvalidSetting {
        /// Which setting (`control_period`, `weights.control`, ...).
        setting: &'static str,
        /// The offending number.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A controller or a reference was asked for a time outside the reference.
    #[error(
        "time t = {} is outside the reference [{}, {}]",
        Num(*.t),
        Num(*.start),
        Num(*.end)
    )]
    OutsideReference {
        /// The time asked for.
        t: f64,
        /// The reference's first time.
        start: f64,
        /// Its last time.
        end: f64,
    },
    /// The measured state has a non-finite component.
    #[error("measured state component {index} is not finite (got {})", Num(*.value))]
    NonFiniteMeasurement {
        /// Which component of the ambient state.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The chart's inverse (Newton along the normal space at the reference point) did not
    /// reach the configuration manifold.
    #[error(
        "chart inverse did not converge: constraint residual {residual:e} after {iterations} Newton steps"
    )]
    ChartNotConverged {
        /// The largest constraint residual left.
        residual: f64,
        /// The Newton steps taken.
        iterations: usize,
    },
    /// The Riccati solution grew beyond the limit (or stopped being finite): the
    /// reference is not trackable with these weights.
    #[error(
        "Riccati blow-up at t = {}: ||P|| = {norm:e} > max_riccati_norm = {limit:e} (the reference is not trackable with these weights)",
        Num(*.t)
    )]
    RiccatiBlowUp {
        /// The reference time where it happened.
        t: f64,
        /// `||P||_F` there (NaN or infinite if the integration failed).
        norm: f64,
        /// The limit.
        limit: f64,
    },
    /// The linearisation along the reference is not controllable over the horizon.
    #[error(
        "linearisation is not controllable over [0, {}]: controllability Gramian rank {rank} < dim Q = {dimension} (singular values {singular_values:?})",
        Num(*.horizon)
    )]
    Uncontrollable {
        /// The numerical rank of the Gramian.
        rank: usize,
        /// `dim Q`.
        dimension: usize,
        /// The horizon.
        horizon: f64,
        /// The Gramian's singular values, descending.
        singular_values: Vec<f64>,
    },
    /// The geometric tracker needs a moving reference.
    #[error(
        "the geometric tracker needs a reference speed |V_ref| >= {} (got {} at t = {})",
        Num(*.min_speed),
        Num(*.speed),
        Num(*.t)
    )]
    ReferenceAtRest {
        /// The reference speed.
        speed: f64,
        /// The smallest speed accepted.
        min_speed: f64,
        /// Where.
        t: f64,
    },
    /// A parameter cannot be estimated from the measurements so far (they carry no
    /// information on it: the system did not move).
    #[error(
        "the {parameter} cannot be estimated from {periods} measured periods: information {information:e} (the motion is too small)"
    )]
    NotIdentifiable {
        /// Which parameter (`ball_radius`).
        parameter: &'static str,
        /// The periods measured.
        periods: usize,
        /// The information the periods carried (dimensionless).
        information: f64,
    },
    /// The re-planning controller's planner refused the measured state or the goal.
    #[error("planning from the measured state failed: {0}")]
    Plan(#[from] chaplygin_planners::PlanError),
    /// Integrating the reference or an auxiliary equation failed.
    #[error("integration failed: {0}")]
    Integrator(#[from] IntegratorError),
    /// Integrating the plant over one control period of a closed-loop run failed.
    #[error(
        "plant integration failed over the control period [{}, {}] from the state {state:?} with the controls {controls:?} held: {source}",
        Num(*.t),
        Num(*.t_end)
    )]
    PlantIntegration {
        /// The run's time at the period's start.
        t: f64,
        /// The period's end.
        t_end: f64,
        /// The plant's state at `t`.
        state: Vec<f64>,
        /// The controls applied over the period (what the plant received, noise included).
        controls: Vec<f64>,
        /// The integrator's error (boxed: the variant stays as small as the others).
        source: Box<IntegratorError>,
    },
    /// A state is off its configuration manifold, or its projection failed.
    #[error("{0}")]
    System(#[from] SystemError),
}
