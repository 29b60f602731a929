//! The low-level integrators on `nalgebra::SVector<f64, N>`, driven by a closure
//! `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>`: usable without the systems crate.
//!
//! - [`rk4_step`]: one classical Runge-Kutta step of order 4.
//! - [`AdaptiveSolver`]: Dormand-Prince 5(4) (`DOPRI5`) and 8(5,3) (`DOP853`) with
//!   Hairer's error control and step-size controller, stepping one accepted step at a
//!   time towards a target time that it lands on exactly, with dense output
//!   ([`DenseOutput`], order 4 and 7) of the last accepted step.
//! - [`solve_adaptive`] and [`solve_rk4`]: whole integrations with samples every
//!   `sample_dt`.
//!
//! Nothing here allocates per step: the stages live in fixed-size arrays on the stack.

use crate::error::IntegratorError;
use crate::tableau::{
    DOP853_A, DOP853_BHH, DOP853_C, DOP853_D, DOP853_E5, DOPRI5_A, DOPRI5_C, DOPRI5_D, DOPRI5_E,
};
use nalgebra::SVector;

/// Counters of an integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Vector-field evaluations.
    pub evaluations: usize,
}

impl Stats {
    /// Accepted plus rejected steps: what `max_steps` limits.
    pub fn attempts(&self) -> usize {
        self.steps.saturating_add(self.rejected_steps)
    }
}

/// The index of the first non-finite component of `y`, if any.
pub fn first_non_finite<const N: usize>(y: &SVector<f64, N>) -> Option<usize> {
    y.iter().position(|v| !v.is_finite())
}

/// One classical RK4 step of size `h` from `(t, y)` (four evaluations of `f`).
///
/// ```
/// use chaplygin_integrator::ode::rk4_step;
/// use nalgebra::SVector;
/// use approx::assert_relative_eq;
/// // y' = y from y(0) = 1: one step of 0.1 is exp(0.1) to O(h^5).
/// let mut f = |_t: f64, y: &SVector<f64, 1>| *y;
/// let y = rk4_step(&mut f, 0.0, &SVector::from([1.0]), 0.1);
/// assert_relative_eq!(y[0], 0.1f64.exp(), epsilon = 1e-7);
/// ```
pub fn rk4_step<F, const N: usize>(
    f: &mut F,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let k1 = f(t, y);
    rk4_step_from(f, t, y, &k1, h)
}

/// One classical RK4 step when `k1 = f(t, y)` is already known (three evaluations).
pub fn rk4_step_from<F, const N: usize>(
    f: &mut F,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let half = 0.5 * h;
    let k2 = f(t + half, &(y + k1 * half));
    let k3 = f(t + half, &(y + k2 * half));
    let k4 = f(t + h, &(y + k3 * h));
    y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// The embedded pair of an [`AdaptiveSolver`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdaptiveScheme {
    /// Dormand-Prince 5(4), 7 stages (FSAL), dense output of order 4.
    Dopri5,
    /// Hairer's DOP853: order 8 with 5th- and 3rd-order error estimators, 12 stages plus
    /// FSAL, dense output of order 7 (3 extra stages, computed only when asked for).
    Dop853,
}

impl AdaptiveScheme {
    /// The order of the propagated solution.
    pub fn order(self) -> u32 {
        match self {
            Self::Dopri5 => 5,
            Self::Dop853 => 8,
        }
    }

    /// The method name used in errors and docs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Dopri5 => "dopri5",
            Self::Dop853 => "dop853",
        }
    }
}

/// Tolerances, controller constants and limits of an [`AdaptiveSolver`].
///
/// [`AdaptiveOptions::new`] gives Hairer's defaults for each scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct AdaptiveOptions {
    /// Relative tolerance (`> 10 eps`, Hairer's lower limit).
    pub rtol: f64,
    /// Absolute tolerance (`> 0`).
    pub atol: f64,
    /// Safety factor of the step-size controller (Hairer: 0.9).
    pub safety: f64,
    /// Smallest ratio new step / old step (Hairer's `fac1`: 0.2 DOPRI5, 0.333 DOP853).
    pub facmin: f64,
    /// Largest ratio new step / old step (Hairer's `fac2`: 10 DOPRI5, 6 DOP853).
    pub facmax: f64,
    /// Lund stabilisation exponent `beta` of the PI controller (0.04 DOPRI5, 0 DOP853).
    pub beta: f64,
    /// The largest step.
    pub max_step: f64,
    /// The smallest step the controller may ask for before giving up with
    /// [`IntegratorError::StepTooSmall`] (a step shortened to land on the target time is
    /// exempt).
    pub min_step: f64,
    /// The most accepted plus rejected steps (counted from the solver's [`Stats`]).
    pub max_steps: usize,
    /// The first trial step (`None`: Hairer's automatic choice `hinit`).
    pub initial_step: Option<f64>,
}

impl AdaptiveOptions {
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

    /// Sets [`safety`](Self::safety).
    #[must_use]
    pub fn with_safety(mut self, safety: f64) -> Self {
        self.safety = safety;
        self
    }

    /// Sets [`facmin`](Self::facmin).
    #[must_use]
    pub fn with_facmin(mut self, facmin: f64) -> Self {
        self.facmin = facmin;
        self
    }

    /// Sets [`facmax`](Self::facmax).
    #[must_use]
    pub fn with_facmax(mut self, facmax: f64) -> Self {
        self.facmax = facmax;
        self
    }

    /// Sets [`beta`](Self::beta).
    #[must_use]
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }

    /// Sets [`max_step`](Self::max_step).
    #[must_use]
    pub fn with_max_step(mut self, max_step: f64) -> Self {
        self.max_step = max_step;
        self
    }

    /// Sets [`min_step`](Self::min_step).
    #[must_use]
    pub fn with_min_step(mut self, min_step: f64) -> Self {
        self.min_step = min_step;
        self
    }

    /// Sets [`max_steps`](Self::max_steps).
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// Sets [`initial_step`](Self::initial_step).
    #[must_use]
    pub fn with_initial_step(mut self, initial_step: Option<f64>) -> Self {
        self.initial_step = initial_step;
        self
    }
}

impl AdaptiveOptions {
    /// Hairer's defaults for `scheme` at the given tolerances, no step limits beyond
    /// `max_steps = 10^7`.
    pub fn new(scheme: AdaptiveScheme, rtol: f64, atol: f64) -> Self {
        let (facmin, facmax, beta) = match scheme {
            AdaptiveScheme::Dopri5 => (0.2, 10.0, 0.04),
            AdaptiveScheme::Dop853 => (0.333, 6.0, 0.0),
        };
        Self {
            rtol,
            atol,
            safety: 0.9,
            facmin,
            facmax,
            beta,
            max_step: f64::INFINITY,
            min_step: 0.0,
            max_steps: 10_000_000,
            initial_step: None,
        }
    }

    /// Checks every setting, naming the first one out of range.
    pub fn validate(&self) -> Result<(), IntegratorError> {
        let bad = |setting, value, requirement| {
            Err(IntegratorError::InvalidConfig {
                setting,
                value,
                requirement,
            })
        };
        if !(self.rtol.is_finite() && self.rtol > 10.0 * f64::EPSILON) {
            return bad("rtol", self.rtol, "must be finite and > 10 eps (2.2e-15)");
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return bad("atol", self.atol, "must be finite and > 0");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", self.safety, "must lie in (0, 1)");
        }
        if !(self.facmin > 0.0 && self.facmin < 1.0) {
            return bad("facmin", self.facmin, "must lie in (0, 1)");
        }
        if !(self.facmax > 1.0 && self.facmax.is_finite()) {
            return bad("facmax", self.facmax, "must be finite and > 1");
        }
        if !(self.beta >= 0.0 && self.beta <= 0.2) {
            return bad("beta", self.beta, "must lie in [0, 0.2]");
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step", self.max_step, "must be > 0");
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return bad("min_step", self.min_step, "must be finite and >= 0");
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be >= 1");
        }
        if let Some(h) = self.initial_step {
            if !(h.is_finite() && h > 0.0) {
                return bad("initial_step", h, "must be finite and > 0");
            }
        }
        Ok(())
    }
}

/// `sum_j a_j k_j` over the stages (zero coefficients skipped).
#[inline]
fn combination<const N: usize>(k: &[SVector<f64, N>], a: &[f64]) -> SVector<f64, N> {
    let mut acc = SVector::<f64, N>::zeros();
    for (kj, aj) in k.iter().zip(a) {
        if *aj != 0.0 {
            acc += kj * *aj;
        }
    }
    acc
}

/// Stages of the largest scheme: DOP853's 12 + FSAL + 3 dense-output stages.
const STAGES: usize = 16;
const _: () = assert!(DOP853_A.len() <= STAGES && DOPRI5_A.len() <= STAGES);

/// The dense output of one accepted step: a polynomial in `theta = (t - t_old) / h`
/// (degree 4 for DOPRI5, 7 for DOP853) matching the step's end points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseOutput<const N: usize> {
    scheme: AdaptiveScheme,
    t_old: f64,
    h: f64,
    y_old: SVector<f64, N>,
    /// DOPRI5: Hairer's `rcont2..rcont5`; DOP853: SciPy's `F[0..7]`.
    coefficients: [SVector<f64, N>; 7],
}

impl<const N: usize> DenseOutput<N> {
    /// The start of the step.
    pub fn t_start(&self) -> f64 {
        self.t_old
    }

    /// The end of the step.
    pub fn t_end(&self) -> f64 {
        self.t_old + self.h
    }

    /// The interpolated state at `t` (meant for `t` in the step; outside it the
    /// polynomial is extrapolated).
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        let x = (t - self.t_old) / self.h;
        let x1 = 1.0 - x;
        let c = &self.coefficients;
        match self.scheme {
            AdaptiveScheme::Dopri5 => {
                // Hairer's contd5.
                self.y_old + (c[0] + (c[1] + (c[2] + c[3] * x1) * x) * x1) * x
            }
            AdaptiveScheme::Dop853 => {
                // SciPy's Dop853DenseOutput: Horner in alternating factors x, 1 - x.
                let mut y = SVector::<f64, N>::zeros();
                for (i, f) in c.iter().rev().enumerate() {
                    y += f;
                    y *= if i % 2 == 0 { x } else { x1 };
                }
                self.y_old + y
            }
        }
    }
}

/// An embedded Runge-Kutta solver (DOPRI5 or DOP853) that owns its vector field and
/// advances one accepted step at a time.
///
/// ```
/// use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
/// use nalgebra::SVector;
/// use approx::assert_relative_eq;
/// // The harmonic oscillator y'' = -y over one period.
/// let f = |_t: f64, y: &SVector<f64, 2>| SVector::from([y[1], -y[0]]);
/// let options = AdaptiveOptions::new(AdaptiveScheme::Dop853, 1e-12, 1e-12);
/// let mut solver =
///     AdaptiveSolver::new(AdaptiveScheme::Dop853, f, 0.0, SVector::from([1.0, 0.0]), options)?;
/// let period = 2.0 * std::f64::consts::PI;
/// while solver.t() < period {
///     solver.step(period)?;
///     // Dense output anywhere in the last step, without shortening it.
///     let mid = 0.5 * (solver.dense_output().t_start() + solver.t());
///     assert_relative_eq!(solver.dense_output().eval(mid)[0], mid.cos(), epsilon = 1e-10);
/// }
/// assert_relative_eq!(solver.t(), period); // lands exactly on the target
/// assert_relative_eq!(solver.y()[0], 1.0, epsilon = 1e-10);
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
#[derive(Debug, Clone)]
pub struct AdaptiveSolver<F, const N: usize> {
    scheme: AdaptiveScheme,
    f: F,
    options: AdaptiveOptions,
    t: f64,
    y: SVector<f64, N>,
    /// `f(t, y)`: the first stage of the next step (FSAL).
    f_current: SVector<f64, N>,
    /// The next trial step (`None` until the first step chooses one).
    h: Option<f64>,
    facold: f64,
    last_rejected: bool,
    stats: Stats,
    // The last accepted step, for dense output.
    has_step: bool,
    t_old: f64,
    h_last: f64,
    y_old: SVector<f64, N>,
    y_end: SVector<f64, N>,
    k: [SVector<f64, N>; STAGES],
    dense: Option<DenseOutput<N>>,
}

impl<F, const N: usize> AdaptiveSolver<F, N>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    /// A solver at `(t0, y0)`; evaluates `f(t0, y0)` once.
    ///
    /// Errors: [`IntegratorError::InvalidConfig`] for bad options or a non-finite `t0`,
    /// [`IntegratorError::NonFinite`] when `y0` or `f(t0, y0)` is not finite.
    pub fn new(
        scheme: AdaptiveScheme,
        mut f: F,
        t0: f64,
        y0: SVector<f64, N>,
        options: AdaptiveOptions,
    ) -> Result<Self, IntegratorError> {
        options.validate()?;
        if !t0.is_finite() {
            return Err(IntegratorError::InvalidConfig {
                setting: "t0",
                value: t0,
                requirement: "must be finite",
            });
        }
        if let Some(index) = first_non_finite(&y0) {
            return Err(IntegratorError::NonFinite { index, t: t0 });
        }
        let f0 = f(t0, &y0);
        if let Some(index) = first_non_finite(&f0) {
            return Err(IntegratorError::NonFinite { index, t: t0 });
        }
        Ok(Self {
            scheme,
            f,
            options,
            t: t0,
            y: y0,
            f_current: f0,
            h: options.initial_step,
            facold: 1e-4,
            last_rejected: false,
            stats: Stats {
                evaluations: 1,
                ..Stats::default()
            },
            has_step: false,
            t_old: t0,
            h_last: 0.0,
            y_old: y0,
            y_end: y0,
            k: [SVector::zeros(); STAGES],
            dense: None,
        })
    }

    /// Continues the counters of an earlier integration (so that `max_steps` limits the
    /// whole run, e.g. a schedule of segments).
    pub fn with_stats(mut self, earlier: Stats) -> Self {
        self.stats.steps = self.stats.steps.saturating_add(earlier.steps);
        self.stats.rejected_steps = self
            .stats
            .rejected_steps
            .saturating_add(earlier.rejected_steps);
        self.stats.evaluations = self.stats.evaluations.saturating_add(earlier.evaluations);
        self
    }

    /// The current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The current state.
    pub fn y(&self) -> &SVector<f64, N> {
        &self.y
    }

    /// The counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The step the controller will try next (`None` before the first step, unless an
    /// initial step was given).
    pub fn next_step(&self) -> Option<f64> {
        self.h
    }

    /// Replaces the current state (e.g. by its projection onto a manifold) and
    /// re-evaluates `f` there (one evaluation). The dense output of the last step is
    /// unchanged.
    pub fn replace_state(&mut self, y: SVector<f64, N>) -> Result<(), IntegratorError> {
        if let Some(index) = first_non_finite(&y) {
            return Err(IntegratorError::NonFinite { index, t: self.t });
        }
        let f = (self.f)(self.t, &y);
        self.stats.evaluations += 1;
        if let Some(index) = first_non_finite(&f) {
            return Err(IntegratorError::NonFinite { index, t: self.t });
        }
        self.y = y;
        self.f_current = f;
        Ok(())
    }

    /// Hairer's `hinit`: a first step from the sizes of `y`, `f` and a finite-difference
    /// estimate of `f'`, capped by `h_max` (one evaluation).
    fn initial_step(&mut self, h_max: f64) -> f64 {
        let (atol, rtol) = (self.options.atol, self.options.rtol);
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for (y, f) in self.y.iter().zip(self.f_current.iter()) {
            let sk = atol + rtol * y.abs();
            dnf += (f / sk) * (f / sk);
            dny += (y / sk) * (y / sk);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        let y1 = self.y + self.f_current * h;
        let f1 = (self.f)(self.t + h, &y1);
        self.stats.evaluations += 1;
        let mut der2 = 0.0;
        for ((y, f0), f1) in self.y.iter().zip(self.f_current.iter()).zip(f1.iter()) {
            let sk = atol + rtol * y.abs();
            der2 += ((f1 - f0) / sk) * ((f1 - f0) / sk);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / f64::from(self.scheme.order()))
        };
        // `min` ignores a NaN argument, so a non-finite estimate falls back to `h`.
        (100.0 * h).min(h1).min(h_max)
    }

    /// The stages of one trial step of size `h`: the new state and the scaled error norm
    /// (`<= 1` accepts).
    #[allow(
        clippy::indexing_slicing,
        reason = "stage indices enumerate a Butcher table with at most STAGES rows (asserted at compile time)"
    )]
    fn trial(&mut self, h: f64) -> (SVector<f64, N>, f64) {
        let t = self.t;
        let y = self.y;
        self.k[0] = self.f_current;
        match self.scheme {
            AdaptiveScheme::Dopri5 => {
                let mut y_new = y;
                for (s, (row, c)) in DOPRI5_A.iter().zip(DOPRI5_C).enumerate().skip(1) {
                    let ys = y + combination(&self.k, row) * h;
                    if s == 6 {
                        y_new = ys;
                    }
                    self.k[s] = (self.f)(t + c * h, &ys);
                }
                self.stats.evaluations += 6;
                let e = combination(&self.k, &DOPRI5_E);
                let mut sum = 0.0;
                for ((yi, yn), ei) in y.iter().zip(y_new.iter()).zip(e.iter()) {
                    let sk = self.options.atol + self.options.rtol * yi.abs().max(yn.abs());
                    let r = h * ei / sk;
                    sum += r * r;
                }
                (y_new, (sum / N.max(1) as f64).sqrt())
            }
            AdaptiveScheme::Dop853 => {
                for (s, (row, c)) in DOP853_A.iter().zip(DOP853_C).enumerate().take(12).skip(1) {
                    self.k[s] = (self.f)(t + c * h, &(y + combination(&self.k, row) * h));
                }
                self.stats.evaluations += 11;
                let incr = combination(&self.k, &DOP853_A[12]);
                let e5 = combination(&self.k, &DOP853_E5);
                let e3 = incr
                    - self.k[0] * DOP853_BHH[0]
                    - self.k[8] * DOP853_BHH[1]
                    - self.k[11] * DOP853_BHH[2];
                let y_new = y + incr * h;
                let (mut err, mut err2) = (0.0, 0.0);
                let scaled = y.iter().zip(y_new.iter()).zip(e5.iter().zip(e3.iter()));
                for ((yi, yn), (e5i, e3i)) in scaled {
                    let sk = self.options.atol + self.options.rtol * yi.abs().max(yn.abs());
                    err += (e5i / sk) * (e5i / sk);
                    err2 += (e3i / sk) * (e3i / sk);
                }
                let mut deno = err + 0.01 * err2;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                // `err / sqrt(n deno)`, not `err * sqrt(1 / (n deno))`: for a field of
                // size 1e-157 `err` underflows to 0 while `deno` is subnormal, and
                // `1 / deno` overflows (0 * inf = NaN, a rejected step at any size).
                (y_new, h.abs() * (err / (N.max(1) as f64 * deno).sqrt()))
            }
        }
    }

    /// Takes one accepted step towards `t_end` (rejecting and retrying as the error
    /// control demands) and returns the new time. A step that would end within 1% of a
    /// step short of `t_end` is stretched or shortened to land on `t_end` exactly, so a
    /// loop `while solver.t() < t_end { solver.step(t_end)?; }` ends on `t_end`.
    ///
    /// Errors: [`IntegratorError::MaxSteps`], [`IntegratorError::StepTooSmall`] (the
    /// controller wants a step below `min_step` or below 10 ulps of `t`),
    /// [`IntegratorError::NonFinite`] (the field is not finite even for tiny steps),
    /// [`IntegratorError::InvalidConfig`] if `t_end` is not finite or not after `t`.
    pub fn step(&mut self, t_end: f64) -> Result<f64, IntegratorError> {
        if !(t_end.is_finite() && t_end > self.t) {
            return Err(IntegratorError::InvalidConfig {
                setting: "t_end",
                value: t_end,
                requirement: "must be finite and after the current time",
            });
        }
        let remaining = t_end - self.t;
        let h_max = self.options.max_step.min(remaining);
        let mut h = match self.h {
            Some(h) => h,
            None => self.initial_step(h_max),
        }
        .min(self.options.max_step);
        if h.is_nan() || h <= 0.0 {
            h = h_max;
        }
        // Hairer's exponents: 1/5 - 0.75 beta (dopri5.f), 1/8 - 0.2 beta (dop853.f).
        let expo1 = match self.scheme {
            AdaptiveScheme::Dopri5 => 0.2 - self.options.beta * 0.75,
            AdaptiveScheme::Dop853 => 0.125 - self.options.beta * 0.2,
        };
        let (facc1, facc2) = (1.0 / self.options.facmin, 1.0 / self.options.facmax);
        loop {
            if self.stats.attempts() >= self.options.max_steps {
                return Err(IntegratorError::MaxSteps {
                    steps: self.stats.attempts(),
                    max_steps: self.options.max_steps,
                    t: self.t,
                    t_end,
                });
            }
            let last = self.t + 1.01 * h >= t_end;
            if last {
                h = t_end - self.t;
            } else if h < self.options.min_step || 0.1 * h <= self.t.abs() * f64::EPSILON {
                return Err(IntegratorError::StepTooSmall {
                    step: h,
                    min_step: self.options.min_step,
                    t: self.t,
                });
            }
            let (y_new, err) = self.trial(h);
            if !err.is_finite() {
                // The field left its domain somewhere in the step: retry much shorter.
                self.stats.rejected_steps += 1;
                self.last_rejected = true;
                h *= 0.1;
                if h < self
                    .options
                    .min_step
                    .max(self.t.abs() * f64::EPSILON * 10.0)
                {
                    let index = first_non_finite(&y_new).unwrap_or(0);
                    return Err(IntegratorError::NonFinite { index, t: self.t });
                }
                continue;
            }
            let fac11 = err.powf(expo1);
            // Lund stabilisation (Hairer's PI controller).
            let fac = fac11 / self.facold.powf(self.options.beta);
            let fac = (fac / self.options.safety).min(facc1).max(facc2);
            let mut h_new = h / fac;
            if err <= 1.0 {
                let t_new = if last { t_end } else { self.t + h };
                let f_new = match self.scheme {
                    // DOPRI5's 7th stage is already f(t + h, y_new).
                    AdaptiveScheme::Dopri5 => self.k[6],
                    AdaptiveScheme::Dop853 => {
                        self.stats.evaluations += 1;
                        let f_new = (self.f)(self.t + h, &y_new);
                        self.k[12] = f_new;
                        f_new
                    }
                };
                if first_non_finite(&f_new).is_some() {
                    self.stats.rejected_steps += 1;
                    self.last_rejected = true;
                    h *= 0.1;
                    continue;
                }
                self.facold = err.max(1e-4);
                if self.last_rejected {
                    h_new = h_new.min(h);
                }
                self.last_rejected = false;
                self.stats.steps += 1;
                self.has_step = true;
                self.t_old = self.t;
                self.h_last = h;
                self.y_old = self.y;
                self.y_end = y_new;
                self.dense = None;
                self.t = t_new;
                self.y = y_new;
                self.f_current = f_new;
                self.h = Some(h_new);
                return Ok(t_new);
            }
            self.stats.rejected_steps += 1;
            self.last_rejected = true;
            h /= facc1.min(fac11 / self.options.safety);
        }
    }

    /// Takes one step of exactly `h` and accepts it whatever its error estimate (no
    /// error control: the embedded pair used as a fixed-step method, e.g. to measure its
    /// order). Returns the scaled error estimate of the step (`<= 1` is within
    /// tolerance). The step counts towards `max_steps`; dense output is available.
    ///
    /// Errors: [`IntegratorError::InvalidConfig`] for a non-finite or non-positive `h`,
    /// [`IntegratorError::MaxSteps`], [`IntegratorError::NonFinite`].
    pub fn step_fixed(&mut self, h: f64) -> Result<f64, IntegratorError> {
        check_fixed_step("h", h)?;
        if self.stats.attempts() >= self.options.max_steps {
            return Err(IntegratorError::MaxSteps {
                steps: self.stats.attempts(),
                max_steps: self.options.max_steps,
                t: self.t,
                t_end: self.t + h,
            });
        }
        let (y_new, err) = self.trial(h);
        let f_new = match self.scheme {
            AdaptiveScheme::Dopri5 => self.k[6],
            AdaptiveScheme::Dop853 => {
                self.stats.evaluations += 1;
                let f_new = (self.f)(self.t + h, &y_new);
                self.k[12] = f_new;
                f_new
            }
        };
        let t_new = self.t + h;
        if let Some(index) = first_non_finite(&y_new).or_else(|| first_non_finite(&f_new)) {
            return Err(IntegratorError::NonFinite { index, t: t_new });
        }
        self.stats.steps += 1;
        self.has_step = true;
        self.t_old = self.t;
        self.h_last = h;
        self.y_old = self.y;
        self.y_end = y_new;
        self.dense = None;
        self.t = t_new;
        self.y = y_new;
        self.f_current = f_new;
        Ok(err)
    }

    /// The dense output of the last accepted step (for DOP853 the first call per step
    /// evaluates the three extra stages). Before any step it is the constant `y`.
    #[allow(
        clippy::indexing_slicing,
        reason = "stage indices enumerate a Butcher table with at most STAGES rows (asserted at compile time)"
    )]
    pub fn dense_output(&mut self) -> DenseOutput<N> {
        if let Some(d) = self.dense {
            return d;
        }
        let h = self.h_last;
        let zero = SVector::<f64, N>::zeros();
        let mut c = [zero; 7];
        if self.has_step {
            let dy = self.y_end - self.y_old;
            match self.scheme {
                AdaptiveScheme::Dopri5 => {
                    let bspl = self.k[0] * h - dy;
                    c[0] = dy;
                    c[1] = bspl;
                    c[2] = dy - self.k[6] * h - bspl;
                    c[3] = combination(&self.k, &DOPRI5_D) * h;
                }
                AdaptiveScheme::Dop853 => {
                    for (s, (row, c)) in DOP853_A.iter().zip(DOP853_C).enumerate().skip(13) {
                        let ys = self.y_old + combination(&self.k, row) * h;
                        self.k[s] = (self.f)(self.t_old + c * h, &ys);
                    }
                    self.stats.evaluations += 3;
                    c[0] = dy;
                    c[1] = self.k[0] * h - dy;
                    c[2] = dy * 2.0 - (self.k[12] + self.k[0]) * h;
                    for (row, ci) in DOP853_D.iter().zip(c.iter_mut().skip(3)) {
                        *ci = combination(&self.k, row) * h;
                    }
                }
            }
        }
        let dense = DenseOutput {
            scheme: self.scheme,
            t_old: self.t_old,
            h: if self.has_step { h } else { 1.0 },
            y_old: if self.has_step { self.y_old } else { self.y },
            coefficients: c,
        };
        self.dense = Some(dense);
        dense
    }
}

/// The result of [`solve_adaptive`] or [`solve_rk4`].
#[derive(Debug, Clone, PartialEq)]
pub struct OdeSolution<const N: usize> {
    /// The final time (the requested end).
    pub t: f64,
    /// The final state.
    pub y: SVector<f64, N>,
    /// `(t, y)` at `t0`, every `t0 + k sample_dt` inside the interval, and the end (empty
    /// without `sample_dt`).
    pub samples: Vec<(f64, SVector<f64, N>)>,
    /// The counters.
    pub stats: Stats,
}

/// Sample times `t0 + k dt` strictly inside `(t0, t_end)`, away from the end by more than
/// rounding.
fn interior_sample_count(t0: f64, t_end: f64, dt: f64) -> f64 {
    ((t_end - t0) / dt * (1.0 - 1e-12)).ceil() - 1.0
}

fn check_interval(t0: f64, t_end: f64, sample_dt: Option<f64>) -> Result<(), IntegratorError> {
    if !t0.is_finite() {
        return Err(IntegratorError::InvalidConfig {
            setting: "t0",
            value: t0,
            requirement: "must be finite",
        });
    }
    if !(t_end.is_finite() && t_end >= t0) {
        return Err(IntegratorError::InvalidConfig {
            setting: "t_end",
            value: t_end,
            requirement: "must be finite and >= t0",
        });
    }
    if let Some(dt) = sample_dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(IntegratorError::InvalidConfig {
                setting: "sample_dt",
                value: dt,
                requirement: "must be finite and > 0",
            });
        }
        if interior_sample_count(t0, t_end, dt) > crate::schedule::MAX_SAMPLES as f64 {
            return Err(IntegratorError::InvalidConfig {
                setting: "sample_dt",
                value: dt,
                requirement: "gives more than MAX_SAMPLES = 10^7 samples",
            });
        }
    }
    Ok(())
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` to `t_end >= t0` with DOPRI5 or DOP853,
/// sampling every `sample_dt` from the dense output (steps are never shortened for a
/// sample).
///
/// ```
/// use chaplygin_integrator::ode::{solve_adaptive, AdaptiveOptions, AdaptiveScheme};
/// use nalgebra::SVector;
/// use approx::assert_relative_eq;
/// let f = |_t: f64, y: &SVector<f64, 1>| -*y;
/// let options = AdaptiveOptions::new(AdaptiveScheme::Dopri5, 1e-10, 1e-12);
/// let sol = solve_adaptive(AdaptiveScheme::Dopri5, f, 0.0, SVector::from([1.0]), 2.0, &options, Some(0.25))?;
/// assert_eq!(sol.samples.len(), 9); // 0, 0.25, ..., 2
/// for (t, y) in &sol.samples {
///     assert_relative_eq!(y[0], (-t).exp(), epsilon = 1e-8);
/// }
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
pub fn solve_adaptive<F, const N: usize>(
    scheme: AdaptiveScheme,
    f: F,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    options: &AdaptiveOptions,
    sample_dt: Option<f64>,
) -> Result<OdeSolution<N>, IntegratorError>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    check_interval(t0, t_end, sample_dt)?;
    let mut solver = AdaptiveSolver::new(scheme, f, t0, y0, *options)?;
    let mut samples = Vec::new();
    let interior = sample_dt.map_or(0.0, |dt| interior_sample_count(t0, t_end, dt));
    let mut next = 1.0;
    if sample_dt.is_some() {
        samples.push((t0, y0));
    }
    while solver.t() < t_end {
        let t_new = solver.step(t_end)?;
        if let Some(dt) = sample_dt {
            while next <= interior && t0 + next * dt <= t_new {
                let ts = t0 + next * dt;
                samples.push((ts, solver.dense_output().eval(ts)));
                next += 1.0;
            }
        }
    }
    if sample_dt.is_some() && t_end > t0 {
        samples.push((t_end, *solver.y()));
    }
    Ok(OdeSolution {
        t: t_end,
        y: *solver.y(),
        samples,
        stats: solver.stats(),
    })
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` to `t_end` with classical RK4 of step `dt`
/// (the last step shortened to land on `t_end`); samples every `sample_dt` by a partial
/// RK4 step from the start of the step that contains them.
///
/// ```
/// use chaplygin_integrator::ode::solve_rk4;
/// use nalgebra::SVector;
/// use approx::assert_relative_eq;
/// let f = |_t: f64, y: &SVector<f64, 2>| SVector::from([y[1], -y[0]]);
/// let sol = solve_rk4(f, 0.0, SVector::from([1.0, 0.0]), 1.0, 1e-3, 10_000, None)?;
/// assert_relative_eq!(sol.y[0], 1.0f64.cos(), epsilon = 1e-12);
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
pub fn solve_rk4<F, const N: usize>(
    mut f: F,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    dt: f64,
    max_steps: usize,
    sample_dt: Option<f64>,
) -> Result<OdeSolution<N>, IntegratorError>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    check_interval(t0, t_end, sample_dt)?;
    check_fixed_step("dt", dt)?;
    if let Some(index) = first_non_finite(&y0) {
        return Err(IntegratorError::NonFinite { index, t: t0 });
    }
    let mut stats = Stats::default();
    let mut samples = Vec::new();
    if sample_dt.is_some() {
        samples.push((t0, y0));
    }
    let interior = sample_dt.map_or(0.0, |dt| interior_sample_count(t0, t_end, dt));
    let mut next = 1.0;
    let grid = FixedGrid::new(t0, t_end, dt);
    let mut y = y0;
    for i in 0..grid.steps {
        if stats.steps >= max_steps {
            return Err(IntegratorError::MaxSteps {
                steps: stats.steps,
                max_steps,
                t: grid.time(i),
                t_end,
            });
        }
        let (ta, tb) = (grid.time(i), grid.time(i + 1));
        let k1 = f(ta, &y);
        let y_new = rk4_step_from(&mut f, ta, &y, &k1, tb - ta);
        stats.evaluations += 4;
        stats.steps += 1;
        if let Some(index) = first_non_finite(&y_new) {
            return Err(IntegratorError::NonFinite { index, t: tb });
        }
        if let Some(sdt) = sample_dt {
            while next <= interior && t0 + next * sdt <= tb {
                let ts = t0 + next * sdt;
                samples.push((ts, rk4_step_from(&mut f, ta, &y, &k1, ts - ta)));
                stats.evaluations += 3;
                next += 1.0;
            }
        }
        y = y_new;
    }
    if sample_dt.is_some() && t_end > t0 {
        samples.push((t_end, y));
    }
    Ok(OdeSolution {
        t: t_end,
        y,
        samples,
        stats,
    })
}

/// `dt` of a fixed-step method: finite and > 0.
pub(crate) fn check_fixed_step(setting: &'static str, dt: f64) -> Result<(), IntegratorError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(IntegratorError::InvalidConfig {
            setting,
            value: dt,
            requirement: "must be finite and > 0",
        })
    }
}

/// The step grid of a fixed-step method on `[t0, t_end]`: steps of `dt`, the last one
/// shortened to land on `t_end` (a remainder within rounding of zero is merged into the
/// previous step rather than taken as a step of ~1e-16).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedGrid {
    t0: f64,
    t_end: f64,
    dt: f64,
    /// The number of steps.
    pub(crate) steps: usize,
}

impl FixedGrid {
    pub(crate) fn new(t0: f64, t_end: f64, dt: f64) -> Self {
        let ratio = (t_end - t0) / dt;
        // `as` saturates for huge ratios; `max_steps` stops such a run long before.
        let steps = if ratio > 0.0 {
            (ratio * (1.0 - 1e-12)).ceil().max(1.0) as usize
        } else {
            0
        };
        Self {
            t0,
            t_end,
            dt,
            steps,
        }
    }

    /// The time of grid point `i` (`t_end` exactly for the last).
    pub(crate) fn time(&self, i: usize) -> f64 {
        if i >= self.steps {
            self.t_end
        } else {
            self.t0 + i as f64 * self.dt
        }
    }
}
