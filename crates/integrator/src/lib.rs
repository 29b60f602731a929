//! # chaplygin-integrator
//!
//! Integration of the control systems of `chaplygin-systems` under piecewise-constant
//! controls.
