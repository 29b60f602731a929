//! Integrator configuration: the method and its limits, in one struct.

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical fixed-step Runge-Kutta of order 4 with step `dt` (the last step of each
    /// segment is shortened to land on the switching time).
    Rk4 {
        /// The step.
        dt: f64,
    },
    /// Adaptive Dormand-Prince 5(4) with error control (`rtol`, `atol`) and dense output.
    Dopri5,
    /// Adaptive Dormand-Prince 8(5,3) (Hairer's DOP853) with error control and dense output.
    Dop853,
    /// Runge-Kutta-Munthe-Kaas of order 4 on `R^n x SO(3)` with fixed step `dt` (rolling
    /// sphere only: the attitude stays exactly in SO(3)).
    Rkmk4 {
        /// The step.
        dt: f64,
    },
    /// The closed-form flow (plane and sphere only).
    Exact,
}

/// Method, tolerances and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorConfig {
    /// The method.
    pub method: Method,
    /// Relative tolerance of the adaptive methods.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods.
    pub atol: f64,
    /// Project the state back onto the configuration manifold `Q` after every step.
    pub project: bool,
    /// The most steps (accepted plus rejected) over the whole schedule.
    pub max_steps: usize,
    /// The smallest step an adaptive method may take before it gives up.
    pub min_step: f64,
    /// The first trial step of an adaptive method (`None`: chosen automatically).
    pub initial_step: Option<f64>,
}

impl Default for IntegratorConfig {
    /// DOP853 at `rtol = atol = 1e-12`, with projection, at most 10^7 steps.
    fn default() -> Self {
        Self {
            method: Method::Dop853,
            rtol: 1e-12,
            atol: 1e-12,
            project: true,
            max_steps: 10_000_000,
            min_step: 1e-14,
            initial_step: None,
        }
    }
}
