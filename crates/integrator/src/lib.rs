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

pub mod config;
pub mod error;
pub mod schedule;

pub use config::{IntegratorConfig, Method};
pub use error::IntegratorError;
pub use schedule::{
    Sample, Segment, Trajectory, simulate, simulate_exact, simulate_rolling_sphere,
};
