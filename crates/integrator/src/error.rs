//! The typed errors of the integrator.

use chaplygin_geometry::Num;
use chaplygin_systems::SystemError;
use thiserror::Error;

/// Why an integration stopped before the end of its schedule.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IntegratorError {
    /// The step budget `max_steps` was used up.
    #[error("step limit reached: {steps} steps (max_steps = {max_steps}) at t = {} of {}", Num(*.t), Num(*.t_end))]
    MaxSteps {
        /// Steps taken.
        steps: usize,
        /// The limit.
        max_steps: usize,
        /// Where it stopped.
        t: f64,
        /// Where it was going.
        t_end: f64,
    },
    /// An adaptive method needed a step below `min_step`.
    #[error("step size {step:e} fell below min_step = {min_step:e} at t = {}", Num(*.t))]
    StepTooSmall {
        /// The step it wanted.
        step: f64,
        /// The limit.
        min_step: f64,
        /// Where.
        t: f64,
    },
    /// The vector field or the state became NaN or infinite.
    #[error("non-finite state component {index} at t = {}", Num(*.t))]
    NonFinite {
        /// Which component of the ambient state.
        index: usize,
        /// Where.
        t: f64,
    },
    /// A component of the initial state is NaN or infinite.
    #[error("initial state component {index} is not finite (got {})", Num(*.value))]
    InvalidInitialState {
        /// Which component of the ambient state.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A segment of the schedule is invalid.
    #[error("segment {index}: {reason} (got {})", Num(*.value))]
    InvalidSegment {
        /// Its index.
        index: usize,
        /// What is wrong.
        reason: &'static str,
        /// The offending number.
        value: f64,
    },
    /// A configuration value is out of range.
    #[error("invalid integrator setting `{setting}` = {}: {requirement}", Num(*.value))]
    InvalidConfig {
        /// Which setting.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The method asked for does not apply (e.g. `Exact` on a torus, `Rkmk4` for a knife edge).
    #[error("method {method} does not apply here: {reason}")]
    MethodNotApplicable {
        /// The method.
        method: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// Projection onto the configuration manifold failed.
    #[error("projection failed at t = {}: {source}", Num(*.t))]
    Projection {
        /// Where.
        t: f64,
        /// The cause.
        source: SystemError,
    },
}
