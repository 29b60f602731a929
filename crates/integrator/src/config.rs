//! Integrator configuration: the method and its limits, in one struct, built from
//! [`IntegratorConfig::default`] by its `with_*` setters (the struct is
//! `#[non_exhaustive]`: a setting can be added without breaking a caller).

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
#[non_exhaustive]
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

impl IntegratorConfig {
    /// Sets [`method`](Self::method).
    #[must_use]
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// Sets [`rtol`](Self::rtol).
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }

    /// Sets [`atol`](Self::atol).
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.atol = atol;
        self
    }

    /// Sets [`project`](Self::project).
    #[must_use]
    pub fn with_project(mut self, project: bool) -> Self {
        self.project = project;
        self
    }

    /// Sets [`max_steps`](Self::max_steps).
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// Sets [`min_step`](Self::min_step).
    #[must_use]
    pub fn with_min_step(mut self, min_step: f64) -> Self {
        self.min_step = min_step;
        self
    }

    /// Sets [`initial_step`](Self::initial_step).
    #[must_use]
    pub fn with_initial_step(mut self, initial_step: Option<f64>) -> Self {
        self.initial_step = initial_step;
        self
    }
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
