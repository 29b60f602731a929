//! # chaplygin-integrator
//!
//! Integration of the control systems of `chaplygin-systems` under piecewise-constant
//! controls: fixed-step classical RK4, adaptive Dormand-Prince 5(4) and 8(5,3) with error
//! control and dense output, a Lie-group Runge-Kutta-Munthe-Kaas method of order 4 for
//! the attitude of the rolling sphere, and the closed-form flows where they exist.
//!
//! Every schedule is integrated segment by segment, landing exactly on each switching
//! time; limits come from [`IntegratorConfig`] and a limit hit is a typed
//! [`IntegratorError`], never a loop or a NaN result.
//!
//! Layers:
//! - [`ode`]: generic integrators on `nalgebra::SVector<f64, N>` with a closure
//!   `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>` (no systems needed);
//! - [`rkmk`]: the RKMK4 step on `R^N x SO(3)`;
//! - [`schedule`]: systems, control schedules, projection, samples and residuals;
//! - [`tableau`]: the Butcher tableaux and their sources.

pub mod config;
pub mod error;
pub mod ode;
pub mod reference;
pub mod rkmk;
pub mod schedule;
pub mod tableau;

pub use config::{IntegratorConfig, Method};
pub use error::IntegratorError;
pub use ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver, DenseOutput, Stats};
pub use schedule::{
    Sample, Segment, Trajectory, simulate, simulate_exact, simulate_rolling_sphere,
};
