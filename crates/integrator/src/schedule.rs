//! Piecewise-constant control schedules: integrate segment by segment, landing exactly
//! on each switching time.
//!
//! Every segment is integrated on its own (a fresh adaptive solver, or a fixed-step grid
//! whose last step is shortened), so no step ever straddles a switching time, where the
//! vector field is discontinuous. Samples every `sample_dt` come from the dense output of
//! the step containing them (adaptive methods) or from a partial step from its start
//! (fixed-step methods); steps are never shortened for a sample.

use crate::config::{IntegratorConfig, Method};
use crate::error::IntegratorError;
use crate::ode::{
    AdaptiveOptions, AdaptiveScheme, AdaptiveSolver, FixedGrid, Stats, check_fixed_step,
    first_non_finite, rk4_step,
};
use crate::rkmk::rkmk4_step;
use chaplygin_geometry::Surface;
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, Residuals, RollingSphere, rolling_sphere,
};
use nalgebra::{Matrix3, SVector};

/// The most samples one integration may ask for (`sample_dt` against the total time):
/// beyond this `sample_dt` is rejected as [`IntegratorError::InvalidConfig`] rather than
/// filling memory.
pub const MAX_SAMPLES: usize = 10_000_000;

/// One segment of a schedule: constant controls held for `duration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment<const M: usize> {
    /// How long (finite, >= 0).
    pub duration: f64,
    /// The constant controls, in the order of the system's `control_names`.
    pub controls: SVector<f64, M>,
}

impl<const M: usize> Segment<M> {
    /// The segment holding `controls` for `duration`.
    pub fn new(duration: f64, controls: SVector<f64, M>) -> Self {
        Self { duration, controls }
    }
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
    /// Samples at `t = 0`, every `k sample_dt` (from dense output for the adaptive
    /// methods) and every segment end, in time order without repeated times; empty when
    /// no `sample_dt` was asked for. A grid time within `1e-12 max(1, |t|)` of a switching
    /// time is represented by the segment end. With `project`, samples are projected too.
    pub samples: Vec<Sample<N>>,
    /// Accepted steps (for `simulate_exact`: closed-form segments evaluated).
    pub steps: usize,
    /// Rejected steps (adaptive methods).
    pub rejected_steps: usize,
    /// Vector-field evaluations (for `simulate_exact`: closed-form flow evaluations).
    pub evaluations: usize,
    /// The constraint residuals of `final_state`.
    pub residuals: Residuals,
    /// The largest residual of each kind seen at `q0` and after every accepted step
    /// (after projection, when on) and every sample.
    pub max_residuals: Residuals,
}

/// Checks `q0`, the segments and `sample_dt`; returns the total duration.
fn validate_inputs<const N: usize, const M: usize>(
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    sample_dt: Option<f64>,
) -> Result<f64, IntegratorError> {
    if let Some(index) = first_non_finite(q0) {
        return Err(IntegratorError::InvalidInitialState {
            index,
            value: q0[index],
        });
    }
    let mut total = 0.0;
    for (index, s) in segments.iter().enumerate() {
        if s.duration.is_nan() {
            return Err(IntegratorError::InvalidSegment {
                index,
                reason: "duration is NaN",
                value: s.duration,
            });
        }
        if s.duration < 0.0 {
            return Err(IntegratorError::InvalidSegment {
                index,
                reason: "duration is negative",
                value: s.duration,
            });
        }
        if !s.duration.is_finite() {
            return Err(IntegratorError::InvalidSegment {
                index,
                reason: "duration is infinite",
                value: s.duration,
            });
        }
        if let Some(value) = s.controls.iter().copied().find(|c| !c.is_finite()) {
            return Err(IntegratorError::InvalidSegment {
                index,
                reason: "a control is not finite",
                value,
            });
        }
        total += s.duration;
    }
    if !total.is_finite() {
        return Err(IntegratorError::InvalidSegment {
            index: segments.len().saturating_sub(1),
            reason: "the total duration overflows",
            value: total,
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
        if total / dt > MAX_SAMPLES as f64 {
            return Err(IntegratorError::InvalidConfig {
                setting: "sample_dt",
                value: dt,
                requirement: "gives more than MAX_SAMPLES = 10^7 samples",
            });
        }
    }
    Ok(total)
}

impl IntegratorConfig {
    /// Checks every setting the method uses, naming the first one out of range.
    pub fn validate(&self) -> Result<(), IntegratorError> {
        if self.max_steps == 0 {
            return Err(IntegratorError::InvalidConfig {
                setting: "max_steps",
                value: 0.0,
                requirement: "must be >= 1",
            });
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return Err(IntegratorError::InvalidConfig {
                setting: "min_step",
                value: self.min_step,
                requirement: "must be finite and >= 0",
            });
        }
        match self.method {
            Method::Rk4 { dt } | Method::Rkmk4 { dt } => check_fixed_step("dt", dt),
            Method::Dopri5 => self.adaptive_options(AdaptiveScheme::Dopri5).validate(),
            Method::Dop853 => self.adaptive_options(AdaptiveScheme::Dop853).validate(),
            Method::Exact => Ok(()),
        }
    }

    /// The low-level options of an adaptive `scheme` under this configuration (Hairer's
    /// controller constants, with `rtol`, `atol`, `min_step`, `max_steps` and
    /// `initial_step` from here).
    pub fn adaptive_options(&self, scheme: AdaptiveScheme) -> AdaptiveOptions {
        AdaptiveOptions {
            min_step: self.min_step,
            max_steps: self.max_steps,
            initial_step: self.initial_step,
            ..AdaptiveOptions::new(scheme, self.rtol, self.atol)
        }
    }
}

/// The elementwise maximum of two residual records.
pub fn max_residuals(a: &Residuals, b: &Residuals) -> Residuals {
    fn m(a: Option<f64>, b: Option<f64>) -> Option<f64> {
        match (a, b) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, None) => x,
            (None, y) => y,
        }
    }
    Residuals {
        surface: a.surface.max(b.surface),
        surface_distance: a.surface_distance.max(b.surface_distance),
        unit: m(a.unit, b.unit),
        tangent: m(a.tangent, b.tangent),
        frame: m(a.frame, b.frame),
        rotation: m(a.rotation, b.rotation),
    }
}

/// Whether every residual is a number.
fn residuals_finite(r: &Residuals) -> bool {
    [r.unit, r.tangent, r.frame, r.rotation]
        .into_iter()
        .flatten()
        .chain([r.surface, r.surface_distance])
        .all(f64::is_finite)
}

/// Relative tolerance under which a sample time counts as a switching time.
fn time_tolerance(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// The bookkeeping shared by every method: samples, segment ends, residuals, counters.
struct Recorder<'a, Sys, const N: usize> {
    system: &'a Sys,
    project: bool,
    sample_dt: Option<f64>,
    /// Index of the next grid time `k sample_dt`.
    next: u64,
    samples: Vec<Sample<N>>,
    segment_ends: Vec<SVector<f64, N>>,
    max_residuals: Residuals,
    stats: Stats,
}

impl<'a, Sys, const N: usize> Recorder<'a, Sys, N>
where
    Sys: ConfigurationManifold<N>,
{
    fn new(
        system: &'a Sys,
        q0: &SVector<f64, N>,
        project: bool,
        sample_dt: Option<f64>,
        segments: usize,
    ) -> Result<Self, IntegratorError> {
        let residuals = system.residuals(q0);
        if !residuals_finite(&residuals) {
            return Err(IntegratorError::NonFinite { index: 0, t: 0.0 });
        }
        let mut samples = Vec::new();
        if sample_dt.is_some() {
            samples.push(Sample { t: 0.0, state: *q0 });
        }
        Ok(Self {
            system,
            project,
            sample_dt,
            next: 1,
            samples,
            segment_ends: Vec::with_capacity(segments),
            max_residuals: residuals,
            stats: Stats::default(),
        })
    }

    /// The next grid time that is due by `t_reached` and lies before the segment end
    /// `t_end` (by more than rounding).
    fn due(&self, t_reached: f64, t_end: f64) -> Option<f64> {
        let dt = self.sample_dt?;
        let ts = self.next as f64 * dt;
        (ts <= t_reached && ts < t_end - time_tolerance(t_end)).then_some(ts)
    }

    /// Projects (when asked) and checks a state; updates the largest residuals.
    fn accept(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, IntegratorError> {
        if let Some(index) = first_non_finite(y) {
            return Err(IntegratorError::NonFinite { index, t });
        }
        let y = if self.project {
            let p = self
                .system
                .project(y)
                .map_err(|source| IntegratorError::Projection { t, source })?;
            if let Some(index) = first_non_finite(&p) {
                return Err(IntegratorError::NonFinite { index, t });
            }
            p
        } else {
            *y
        };
        let r = self.system.residuals(&y);
        if !residuals_finite(&r) {
            return Err(IntegratorError::NonFinite { index: 0, t });
        }
        self.max_residuals = max_residuals(&self.max_residuals, &r);
        Ok(y)
    }

    /// Records a grid sample at `t` (already accepted).
    fn push_sample(&mut self, t: f64, y: SVector<f64, N>) {
        self.samples.push(Sample { t, state: y });
        self.next += 1;
    }

    /// Records the end of a segment at `t_end`.
    fn end_segment(&mut self, t_end: f64, y: SVector<f64, N>) {
        self.segment_ends.push(y);
        if let Some(dt) = self.sample_dt {
            let repeated = self
                .samples
                .last()
                .is_some_and(|s| (s.t - t_end).abs() <= time_tolerance(t_end));
            if !repeated {
                self.samples.push(Sample { t: t_end, state: y });
            }
            // Skip the grid times at or within rounding of this switching time.
            let limit = t_end + time_tolerance(t_end);
            let k = (limit / dt).floor();
            if k >= self.next as f64 {
                // `as` saturates; MAX_SAMPLES keeps k far below u64::MAX.
                self.next = k as u64 + 1;
            }
            while (self.next as f64) * dt <= limit {
                self.next += 1;
            }
        }
    }

    fn finish(self, q: SVector<f64, N>) -> Trajectory<N> {
        Trajectory {
            final_state: q,
            residuals: self.system.residuals(&q),
            segment_ends: self.segment_ends,
            samples: self.samples,
            steps: self.stats.steps,
            rejected_steps: self.stats.rejected_steps,
            evaluations: self.stats.evaluations,
            max_residuals: self.max_residuals,
        }
    }
}

/// Integrates `system` from `q0` through `segments` with `config.method` (RK4, DOPRI5 or
/// DOP853; `Exact` and `Rkmk4` have their own entry points and give
/// [`IntegratorError::MethodNotApplicable`] here).
///
/// With `config.project` the state is projected onto `Q`
/// ([`ConfigurationManifold::project`]) after every accepted step.
///
/// ```
/// use chaplygin_integrator::{simulate, IntegratorConfig, Method, Segment};
/// use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
/// use chaplygin_geometry::Plane;
/// use nalgebra::{Vector2, Vector3};
/// use approx::assert_relative_eq;
/// let knife = KnifeEdge::new(Plane::horizontal());
/// let q0 = KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() }.to_vector();
/// // Drive straight for 1 s, then turn on the spot by pi/2 in 1 s.
/// let segments = [
///     Segment::new(1.0, Vector2::new(2.0, 0.0)),
///     Segment::new(1.0, Vector2::new(0.0, std::f64::consts::FRAC_PI_2)),
/// ];
/// let traj = simulate(&knife, &q0, &segments, &IntegratorConfig::default(), Some(0.5))?;
/// let end = KnifeEdgeState::from_vector(&traj.final_state);
/// assert_relative_eq!(end.x, Vector3::new(2.0, 0.0, 0.0), epsilon = 1e-12);
/// assert_relative_eq!(end.heading, Vector3::y(), epsilon = 1e-12);
/// assert_eq!(traj.samples.len(), 5); // t = 0, 0.5, 1, 1.5, 2
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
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
    validate_inputs(q0, segments, sample_dt)?;
    config.validate()?;
    match config.method {
        Method::Rk4 { dt } => {
            let step = |u: &SVector<f64, M>, t: f64, q: &SVector<f64, N>, h: f64| {
                let mut f = |_t: f64, y: &SVector<f64, N>| system.velocity(y, u);
                rk4_step(&mut f, t, q, h)
            };
            run_fixed(system, q0, segments, config, sample_dt, dt, 4, step)
        }
        Method::Dopri5 => run_adaptive(
            system,
            q0,
            segments,
            config,
            sample_dt,
            AdaptiveScheme::Dopri5,
        ),
        Method::Dop853 => run_adaptive(
            system,
            q0,
            segments,
            config,
            sample_dt,
            AdaptiveScheme::Dop853,
        ),
        Method::Rkmk4 { .. } => Err(IntegratorError::MethodNotApplicable {
            method: "rkmk4",
            reason: "the Lie-group method is for the rolling sphere: use simulate_rolling_sphere",
        }),
        Method::Exact => Err(IntegratorError::MethodNotApplicable {
            method: "exact",
            reason: "closed-form flows go through simulate_exact",
        }),
    }
}

/// A fixed-step method over the schedule: `step(u, t, q, h)` advances one step under the
/// controls `u` with `evaluations` field evaluations.
#[allow(clippy::too_many_arguments)] // internal: the shared driver of RK4 and RKMK4
fn run_fixed<Sys, Step, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    config: &IntegratorConfig,
    sample_dt: Option<f64>,
    dt: f64,
    evaluations: usize,
    mut step: Step,
) -> Result<Trajectory<N>, IntegratorError>
where
    Sys: ConfigurationManifold<N>,
    Step: FnMut(&SVector<f64, M>, f64, &SVector<f64, N>, f64) -> SVector<f64, N>,
{
    let mut rec = Recorder::new(system, q0, config.project, sample_dt, segments.len())?;
    let mut q = *q0;
    let mut t_start = 0.0;
    for segment in segments {
        let t_end = t_start + segment.duration;
        let grid = FixedGrid::new(t_start, t_end, dt);
        for i in 0..grid.steps {
            let (ta, tb) = (grid.time(i), grid.time(i + 1));
            if rec.stats.steps >= config.max_steps {
                return Err(IntegratorError::MaxSteps {
                    steps: rec.stats.steps,
                    max_steps: config.max_steps,
                    t: ta,
                    t_end,
                });
            }
            let q_new = step(&segment.controls, ta, &q, tb - ta);
            rec.stats.steps += 1;
            rec.stats.evaluations += evaluations;
            while let Some(ts) = rec.due(tb, t_end) {
                let y = step(&segment.controls, ta, &q, ts - ta);
                rec.stats.evaluations += evaluations;
                let y = rec.accept(ts, &y)?;
                rec.push_sample(ts, y);
            }
            q = rec.accept(tb, &q_new)?;
        }
        rec.end_segment(t_end, q);
        t_start = t_end;
    }
    Ok(rec.finish(q))
}

/// DOPRI5 or DOP853 over the schedule: a fresh solver per segment, landing on its end.
fn run_adaptive<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    config: &IntegratorConfig,
    sample_dt: Option<f64>,
    scheme: AdaptiveScheme,
) -> Result<Trajectory<N>, IntegratorError>
where
    Sys: ControlAffine<N, M> + ConfigurationManifold<N>,
{
    let options = config.adaptive_options(scheme);
    let mut rec = Recorder::new(system, q0, config.project, sample_dt, segments.len())?;
    let mut q = *q0;
    let mut t_start = 0.0;
    for segment in segments {
        let t_end = t_start + segment.duration;
        if t_end > t_start {
            let u = segment.controls;
            let f = |_t: f64, y: &SVector<f64, N>| system.velocity(y, &u);
            let mut solver =
                AdaptiveSolver::new(scheme, f, t_start, q, options)?.with_stats(rec.stats);
            while solver.t() < t_end {
                let t_new = solver.step(t_end)?;
                while let Some(ts) = rec.due(t_new, t_end) {
                    let y = solver.dense_output().eval(ts);
                    let y = rec.accept(ts, &y)?;
                    rec.push_sample(ts, y);
                }
                let y = rec.accept(t_new, solver.y())?;
                if config.project {
                    solver.replace_state(y)?;
                }
            }
            rec.stats = solver.stats();
            q = *solver.y();
        }
        rec.end_segment(t_end, q);
        t_start = t_end;
    }
    Ok(rec.finish(q))
}

/// The closed-form flow of each segment (`Method::Exact`), sampled like [`simulate`].
///
/// Errors: [`IntegratorError::MethodNotApplicable`] where
/// [`ExactFlow::exact_flow`] returns `None` (e.g. the rolling disk rolling and steering
/// at once with non-zero accelerations), [`IntegratorError::NonFinite`] if a flow is not
/// finite, and the input errors of [`simulate`].
///
/// ```
/// use chaplygin_integrator::{simulate_exact, Segment};
/// use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
/// use chaplygin_geometry::Plane;
/// use nalgebra::{Vector2, Vector3};
/// use approx::assert_relative_eq;
/// let knife = KnifeEdge::new(Plane::horizontal());
/// let q0 = KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() }.to_vector();
/// let traj = simulate_exact(&knife, &q0, &[Segment::new(2.0, Vector2::new(1.0, 0.0))], None)?;
/// assert_relative_eq!(traj.final_state[0], 2.0, epsilon = 1e-15);
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
pub fn simulate_exact<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<M>],
    sample_dt: Option<f64>,
) -> Result<Trajectory<N>, IntegratorError>
where
    Sys: ExactFlow<N, M> + ConfigurationManifold<N>,
{
    validate_inputs(q0, segments, sample_dt)?;
    let mut rec = Recorder::new(system, q0, false, sample_dt, segments.len())?;
    let not_applicable = IntegratorError::MethodNotApplicable {
        method: "exact",
        reason: "no closed-form flow for this system, surface and controls (ExactFlow returned None)",
    };
    let mut q = *q0;
    let mut t_start = 0.0;
    for segment in segments {
        let t_end = t_start + segment.duration;
        if t_end > t_start {
            while let Some(ts) = rec.due(t_end, t_end) {
                let y = system
                    .exact_flow(&q, &segment.controls, ts - t_start)
                    .ok_or_else(|| not_applicable.clone())?;
                rec.stats.evaluations += 1;
                let y = rec.accept(ts, &y)?;
                rec.push_sample(ts, y);
            }
            let y = system
                .exact_flow(&q, &segment.controls, segment.duration)
                .ok_or_else(|| not_applicable.clone())?;
            rec.stats.evaluations += 1;
            rec.stats.steps += 1;
            q = rec.accept(t_end, &y)?;
        }
        rec.end_segment(t_end, q);
        t_start = t_end;
    }
    Ok(rec.finish(q))
}

/// One RKMK4 step of the rolling sphere under controls `u` on `R^9 x SO(3)` (the state's
/// [`split`](rolling_sphere::split)): the Euclidean part by the RK4 stages of its
/// velocity, the attitude by `exp` of the dexp^-1-corrected angular velocity, both from
/// [`RollingSphere::group_velocity`].
pub fn rolling_sphere_rkmk4_step<M: Surface>(
    system: &RollingSphere<M>,
    u: &SVector<f64, 2>,
    t: f64,
    q: &SVector<f64, 18>,
    h: f64,
) -> SVector<f64, 18> {
    let mut f = |_t: f64, z: &SVector<f64, 9>, r: &Matrix3<f64>| system.group_velocity(z, r, u);
    let (z, r) = rolling_sphere::split(q);
    let (z, r) = rkmk4_step(&mut f, t, &z, &r, h);
    rolling_sphere::join(&z, &r)
}

/// The rolling sphere with any method of `config`, including `Rkmk4` (the attitude
/// advanced on SO(3) by exponentials, so that it stays a rotation to rounding without
/// projection). `Exact` is [`simulate_exact`]'s (the closed forms exist on the plane and
/// the sphere only).
///
/// ```
/// use chaplygin_integrator::{simulate_rolling_sphere, IntegratorConfig, Method, Segment};
/// use chaplygin_systems::{ConfigurationManifold, RollingSphere, RollingSphereState};
/// use chaplygin_geometry::Plane;
/// use nalgebra::{Matrix3, Vector2, Vector3};
/// use approx::assert_relative_eq;
/// let ball = RollingSphere::new(Plane::horizontal(), 0.5).unwrap();
/// let q0 = RollingSphereState::with_default_frame(ball.surface(), Vector3::zeros(), Matrix3::identity()).to_vector();
/// let config = IntegratorConfig::default().with_method(Method::Rkmk4 { dt: 0.01 }).with_project(false);
/// let traj = simulate_rolling_sphere(&ball, &q0, &[Segment::new(3.0, Vector2::new(1.0, -0.5))], &config, None)?;
/// assert!(traj.max_residuals.rotation.unwrap() < 1e-13); // R stays in SO(3)
/// # Ok::<(), chaplygin_integrator::IntegratorError>(())
/// ```
pub fn simulate_rolling_sphere<M: Surface>(
    system: &RollingSphere<M>,
    q0: &SVector<f64, 18>,
    segments: &[Segment<2>],
    config: &IntegratorConfig,
    sample_dt: Option<f64>,
) -> Result<Trajectory<18>, IntegratorError> {
    match config.method {
        Method::Rkmk4 { dt } => {
            validate_inputs(q0, segments, sample_dt)?;
            config.validate()?;
            let step = |u: &SVector<f64, 2>, t: f64, q: &SVector<f64, 18>, h: f64| {
                rolling_sphere_rkmk4_step(system, u, t, q, h)
            };
            run_fixed(system, q0, segments, config, sample_dt, dt, 4, step)
        }
        Method::Exact => Err(IntegratorError::MethodNotApplicable {
            method: "exact",
            reason: "closed-form flows go through simulate_exact (plane and sphere only)",
        }),
        Method::Rk4 { .. } | Method::Dopri5 | Method::Dop853 => {
            simulate(system, q0, segments, config, sample_dt)
        }
    }
}
