//! `chaplygin simulate`: check the start against `Q`, integrate the schedule with the
//! chosen method, and build the response.
//!
//! Every system runs on the request's [`AnySurface`]; `"method": "exact"` steps the
//! systems' [`ExactFlow`] on it, which has closed forms on the plane and the sphere.

use crate::error::ApiError;
use crate::output::{self, Response};
use crate::request::{
    self, IntegratorSpec, MethodName, Request, SphereControls, SphereSegment, SystemSpec,
};
use crate::state::{
    self, BallGravityJson, KnifeEdgeDynamicJson, KnifeEdgeJson, OnQ, RollingDiskJson,
    RollingSphereDynamicJson, RollingSphereJson, StateJson,
};
use chaplygin_geometry::{AnySurface, Surface, SurfaceVisitor};
use chaplygin_integrator::{
    IntegratorError, Sample, Segment, Trajectory, simulate, simulate_exact, simulate_rolling_sphere,
};
use chaplygin_systems::{
    BallGravity, ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeDynamic,
    RollingDisk, RollingSphere, RollingSphereDynamic, RollingSphereState, SystemError,
};
use nalgebra::{SVector, Vector2};
use serde::Serialize;

/// The request and response format of `simulate`, as the command line's help shows it.
pub const FORMAT: &str = concat!(
    "\
Request (JSON object; unknown fields are refused):
  \"system\":   \"knife_edge\" | \"rolling_disk\" | \"rolling_sphere\" | \"knife_edge_dynamic\"
            | \"rolling_sphere_dynamic\" | \"ball_gravity\"
",
    crate::surface::surface_format!(),
    "            (\"field\"?: v: optional, v when left out; the schema of the system files
            of `chaplygin brackets`, which need \"sample_box\" for an implicit surface)
  \"disk_radius\": r                                 (rolling_disk only, required)
  \"ball_radius\": r       (rolling_sphere, rolling_sphere_dynamic, ball_gravity; required)
  \"mass\"?: 1, \"gravity\"?: [0, 0, -9.81]           (ball_gravity only)
  \"start\":    knife_edge:     {\"x\": [..], \"heading\": [..]}
              rolling_disk:   {\"x\", \"heading\", \"roll_rate\", \"steer_rate\"}
              rolling_sphere: {\"x\", \"attitude\": [[R11,R12,R13],[..],[..]] (rows)
                               | {\"quaternion_wxyz\": [..]} | {\"axis_angle\": [..]},
                               \"frame\"?: {\"gamma\": [..], \"sigma\": [..]}}
              knife_edge_dynamic: {\"x\", \"heading\", \"speed\", \"turn_rate\"}
              rolling_sphere_dynamic: rolling_sphere's and \"omega1\", \"omega2\"
              ball_gravity:   {\"x\", \"attitude\", \"velocity\": [..] (tangent), \"spin\"?: 0}
                            | {\"x\", \"attitude\", \"angular_velocity\": [..]}
            on Q to 1e-9 (x on the surface, unit tangent heading/frame, R in SO(3),
            gamma x sigma = n)
  \"segments\": [{\"duration\": T >= 0, \"controls\": {..}}, ..]  (at least one)
              knife_edge:     {\"speed\": V, \"turn_rate\": omega}
              rolling_disk:   {\"roll_accel\": u1, \"steer_accel\": u2}
              rolling_sphere: {\"omega1\": w1, \"omega2\": w2}
                            | {\"axis\": [..] (unit, tangent at the segment start), \"rate\": w}
              knife_edge_dynamic: {\"accel\": a, \"turn_accel\": alpha}
              rolling_sphere_dynamic: {\"alpha1\": a1, \"alpha2\": a2}
              ball_gravity:   {\"torque1\", \"torque2\", \"torque3\"} (optional: no torque)
  \"sample_dt\"?: dt      samples every dt plus every segment end
  \"integrator\"?: {\"method\"?: \"dop853\" (default) | \"dopri5\" | \"rk4\" | \"exact\" | \"rkmk4\",
                  \"rtol\"?: 1e-12, \"atol\"?: 1e-12, \"dt\"?: 1e-3 (rk4, rkmk4),
                  \"project\"?: true, \"max_steps\"?: 10000000}
              exact: plane and sphere only, not ball_gravity; rkmk4: rolling_sphere only

Response: {\"final\", \"segment_ends\", \"trajectory\": [{\"t\", ..state}], \"residuals\",
           \"max_residuals\", \"steps\", \"rejected_steps\", \"evaluations\"}
          ball_gravity adds \"energy\": {\"start\", \"final\", \"max_change\"}
See docs/simulate.md for the full description.
"
);

/// A finished run: the response, and the samples a figure of it draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The response, as `chaplygin simulate` prints it.
    pub response: SimulateResponse,
    /// The schedule as integrated (a ball segment given by an axis resolved into its
    /// constant rates `(omega1, omega2)`); for the ball under gravity, whose three
    /// torques are in [`RunSamples::BallGravity`], the durations with no controls.
    pub schedule: Vec<Segment<2>>,
}

/// The response of one system's run, serialised as the state format of that system.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SimulateResponse {
    /// `"knife_edge"`.
    KnifeEdge(Response<KnifeEdgeJson>),
    /// `"rolling_disk"`.
    RollingDisk(Response<RollingDiskJson>),
    /// `"rolling_sphere"`.
    RollingSphere(Response<RollingSphereJson>),
    /// `"knife_edge_dynamic"`.
    KnifeEdgeDynamic(Response<KnifeEdgeDynamicJson>),
    /// `"rolling_sphere_dynamic"`.
    RollingSphereDynamic(Response<RollingSphereDynamicJson>),
    /// `"ball_gravity"`.
    BallGravity(BallGravityResponse),
}

/// The response of a `ball_gravity` run: the run in the state format, and its energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BallGravityResponse {
    /// The run.
    #[serde(flatten)]
    pub run: Response<BallGravityJson>,
    /// The energy along it.
    pub energy: Energy,
}

/// The energy of a `ball_gravity` run ([`BallGravity::energy`]). Without torques it is
/// conserved, so `max_change` is then what the integrator lost or gained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Energy {
    /// At the start (after projection onto `Q`).
    pub start: f64,
    /// At the end of the schedule.
    #[serde(rename = "final")]
    pub final_energy: f64,
    /// The largest `|E - E(0)|` over the segment ends, the trajectory's samples and the
    /// final state.
    pub max_change: f64,
}

impl Energy {
    /// The energy of `system` along a run from `q0`.
    fn of<M: Surface>(
        system: &BallGravity<M>,
        q0: &SVector<f64, 15>,
        run: &Trajectory<15>,
    ) -> Self {
        let start = system.energy(q0);
        let max_change = run
            .segment_ends
            .iter()
            .chain(run.samples.iter().map(|s| &s.state))
            .chain(std::iter::once(&run.final_state))
            .map(|q| (system.energy(q) - start).abs())
            .fold(0.0, f64::max);
        Self {
            start,
            final_energy: system.energy(&run.final_state),
            max_change,
        }
    }
}

/// The samples of a run on a figure's time grid, from the start.
#[derive(Debug, Clone, PartialEq)]
pub enum RunSamples {
    /// The knife edge `(x, gamma)`.
    KnifeEdge(Vec<Sample<6>>),
    /// The rolling disk `(x, gamma, omega_r, omega_s)`.
    RollingDisk(Vec<Sample<8>>),
    /// The rolling sphere `(x, R, gamma, sigma)`.
    RollingSphere(Vec<Sample<18>>),
    /// The knife edge with dynamic extension `(x, gamma, V, omega)`.
    KnifeEdgeDynamic(Vec<Sample<8>>),
    /// The rolling sphere with dynamic extension `(x, R, gamma, sigma, omega1, omega2)`.
    RollingSphereDynamic(Vec<Sample<20>>),
    /// The ball under gravity `(x, R, Omega)`, the torques of its segments and its
    /// energy at each sample ([`BallGravity::energy`]).
    BallGravity {
        /// The samples.
        samples: Vec<Sample<15>>,
        /// The schedule of torques.
        torques: Vec<Segment<3>>,
        /// The energy at each sample.
        energy: Vec<f64>,
    },
}

/// Runs a validated request.
pub fn run(request: &Request) -> Result<Simulation, ApiError> {
    Ok(request
        .surface
        .visit(Run {
            request,
            figure: None,
        })?
        .0)
}

/// The run on the concrete surface of the request (one match, then monomorphised code).
struct Run<'a> {
    request: &'a Request,
    /// The number of samples a figure draws, if one is drawn.
    figure: Option<usize>,
}

impl SurfaceVisitor for Run<'_> {
    type Output = Result<(Simulation, Option<RunSamples>), ApiError>;
    fn visit<M: Surface + Clone + 'static>(self, surface: &M) -> Self::Output {
        run_on(surface, self.request, self.figure)
    }
}

/// Runs a request like [`run`] and also returns the samples a figure draws: the run on
/// a grid of `samples` steps ([`PLOT_SAMPLES`] unless asked), whatever the request's
/// `sample_dt` (the response's own trajectory when it is on that grid, else the run
/// again). A bad request fails exactly as in [`run`].
pub fn run_with_samples(
    request: &Request,
    samples: PlotSamples,
) -> Result<(Simulation, RunSamples), ApiError> {
    let (simulation, samples) = request.surface.visit(Run {
        request,
        figure: Some(samples.get()),
    })?;
    let samples = samples.ok_or_else(|| ApiError::invalid("sample_dt", "no samples were taken"))?;
    Ok((simulation, samples))
}

/// Samples per run in a plot, unless asked otherwise.
pub const PLOT_SAMPLES: usize = 600;

/// The number of samples a figure draws: from [`PlotSamples::MIN`] to
/// [`PlotSamples::MAX`] (`--plot-samples`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotSamples(usize);

impl PlotSamples {
    /// The fewest: a start and an end.
    pub const MIN: usize = 2;
    /// The most (about 100 MB of samples of the ball).
    pub const MAX: usize = 1_000_000;

    /// `n` samples, if within [`Self::MIN`] ..= [`Self::MAX`].
    ///
    /// # Errors
    /// The range, with `n`.
    pub fn new(n: usize) -> Result<Self, String> {
        if (Self::MIN..=Self::MAX).contains(&n) {
            Ok(Self(n))
        } else {
            Err(format!(
                "{n}: a figure draws {} to {} samples",
                Self::MIN,
                Self::MAX
            ))
        }
    }

    /// The number.
    pub fn get(self) -> usize {
        self.0
    }
}

impl Default for PlotSamples {
    fn default() -> Self {
        Self(PLOT_SAMPLES)
    }
}

impl std::fmt::Display for PlotSamples {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::str::FromStr for PlotSamples {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let n = text
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("expected a whole number of samples, got `{text}`"))?;
        Self::new(n)
    }
}

/// The sampling interval of a plot of `samples` samples: the run's duration over
/// `samples` (`None` for a run of zero duration).
fn plot_dt(segments: impl Iterator<Item = f64>, samples: usize) -> Option<f64> {
    let total: f64 = segments.sum();
    (total > 0.0).then(|| total / samples as f64)
}

/// How the request's start is taken onto `Q`.
fn on_q(request: &Request) -> OnQ {
    if request.project_start {
        OnQ::Project
    } else {
        OnQ::Check {
            projects: Some("\"project_start\": true"),
        }
    }
}

/// The generic run over a concrete surface `M`.
fn run_on<M: Surface + Clone>(
    surface: &M,
    request: &Request,
    figure: Option<usize>,
) -> Result<(Simulation, Option<RunSamples>), ApiError> {
    let spec = &request.integrator;
    let sample_dt = request.sample_dt;
    match &request.system {
        SystemSpec::KnifeEdge { start, segments } => {
            let system = KnifeEdge::new(surface.clone());
            let exact = KnifeEdge::new(request.surface.clone());
            let q0 = state::knife_edge_start(&system, start, on_q(request), "start")?;
            let (response, samples) =
                run_plain(&system, &exact, q0, segments, request, figure, false)?;
            Ok((
                Simulation {
                    response: SimulateResponse::KnifeEdge(response),
                    schedule: segments.clone(),
                },
                samples.map(RunSamples::KnifeEdge),
            ))
        }
        SystemSpec::RollingDisk {
            disk_radius,
            start,
            segments,
        } => {
            let radius_error = |e: SystemError| ApiError::invalid("disk_radius", e.to_string());
            let system = RollingDisk::new(surface.clone(), *disk_radius).map_err(radius_error)?;
            let exact =
                RollingDisk::new(request.surface.clone(), *disk_radius).map_err(radius_error)?;
            let q0 = state::rolling_disk_start(&system, start, on_q(request), "start")?;
            let (response, samples) =
                run_plain(&system, &exact, q0, segments, request, figure, false)?;
            Ok((
                Simulation {
                    response: SimulateResponse::RollingDisk(response),
                    schedule: segments.clone(),
                },
                samples.map(RunSamples::RollingDisk),
            ))
        }
        SystemSpec::RollingSphere {
            ball_radius,
            start,
            segments,
        } => {
            let radius_error = |e: SystemError| ApiError::invalid("ball_radius", e.to_string());
            let system = RollingSphere::new(surface.clone(), *ball_radius).map_err(radius_error)?;
            let exact =
                RollingSphere::new(request.surface.clone(), *ball_radius).map_err(radius_error)?;
            let ball = Ball {
                system: &system,
                exact: &exact,
            };
            let q0 = state::rolling_sphere_start(&system, start, on_q(request), "start")?;
            let q0 = project_start(&system, q0, spec)?;
            let (trajectory, resolved) = rolling_sphere(&ball, &q0, segments, spec, sample_dt)?;
            let times = cumulative(segments.iter().map(|s| s.duration));
            let response = output::response(&trajectory, &q0, &times, true)?;
            let samples = figure
                .map(|n| {
                    plot_samples(trajectory, sample_dt, &q0, segments, n, |dt| {
                        Ok(rolling_sphere(&ball, &q0, segments, spec, dt)?.0)
                    })
                })
                .transpose()?;
            Ok((
                Simulation {
                    response: SimulateResponse::RollingSphere(response),
                    schedule: resolved,
                },
                samples.map(RunSamples::RollingSphere),
            ))
        }
        SystemSpec::KnifeEdgeDynamic { start, segments } => {
            let system = KnifeEdgeDynamic::new(surface.clone());
            let exact = KnifeEdgeDynamic::new(request.surface.clone());
            let q0 = state::knife_edge_dynamic_start(&system, start, on_q(request), "start")?;
            let (response, samples) =
                run_plain(&system, &exact, q0, segments, request, figure, false)?;
            Ok((
                Simulation {
                    response: SimulateResponse::KnifeEdgeDynamic(response),
                    schedule: segments.clone(),
                },
                samples.map(RunSamples::KnifeEdgeDynamic),
            ))
        }
        SystemSpec::RollingSphereDynamic {
            ball_radius,
            start,
            segments,
        } => {
            let radius_error = |e: SystemError| ApiError::invalid("ball_radius", e.to_string());
            let system =
                RollingSphereDynamic::new(surface.clone(), *ball_radius).map_err(radius_error)?;
            let exact = RollingSphereDynamic::new(request.surface.clone(), *ball_radius)
                .map_err(radius_error)?;
            let q0 = state::rolling_sphere_dynamic_start(&system, start, on_q(request), "start")?;
            let (response, samples) =
                run_plain(&system, &exact, q0, segments, request, figure, true)?;
            Ok((
                Simulation {
                    response: SimulateResponse::RollingSphereDynamic(response),
                    schedule: segments.clone(),
                },
                samples.map(RunSamples::RollingSphereDynamic),
            ))
        }
        SystemSpec::BallGravity {
            ball_radius,
            mass,
            gravity,
            start,
            segments,
        } => {
            let parameter_error = |e: SystemError| {
                let field = match &e {
                    SystemError::InvalidParameter { parameter, .. } => *parameter,
                    _ => "ball_radius",
                };
                ApiError::invalid(field, e.to_string())
            };
            let system = BallGravity::new(surface.clone(), *ball_radius, *mass, *gravity)
                .map_err(parameter_error)?;
            let q0 = state::ball_gravity_start(&system, start, on_q(request), "start")?;
            let q0 = project_start(&system, q0, spec)?;
            let run = |dt: Option<f64>| {
                simulate(&system, &q0, segments, &spec.config, dt)
                    .map_err(|e| integration_error(e, &system.state_names(), &ends(segments)))
            };
            let trajectory = run(sample_dt)?;
            let response = BallGravityResponse {
                run: output::response(&trajectory, &q0, &ends(segments), true)?,
                energy: Energy::of(&system, &q0, &trajectory),
            };
            let samples = figure
                .map(|n| plot_samples(trajectory, sample_dt, &q0, segments, n, run))
                .transpose()?;
            Ok((
                Simulation {
                    response: SimulateResponse::BallGravity(response),
                    schedule: segments
                        .iter()
                        .map(|s| Segment::new(s.duration, Vector2::zeros()))
                        .collect(),
                },
                samples.map(|samples| RunSamples::BallGravity {
                    energy: samples.iter().map(|s| system.energy(&s.state)).collect(),
                    samples,
                    torques: segments.clone(),
                }),
            ))
        }
    }
}

/// The systems with two controls and one schedule (the knife edge, the rolling disk, the
/// dynamic extensions) from `q0` (checked on `Q`): projected onto `Q` if asked,
/// integrated in one call, the response (its residuals those of a frame if `has_frame`,
/// else of a heading), and with `figure` the samples a figure draws.
fn run_plain<Sys, Exact, S, const N: usize>(
    system: &Sys,
    exact: &Exact,
    q0: SVector<f64, N>,
    segments: &[Segment<2>],
    request: &Request,
    figure: Option<usize>,
    has_frame: bool,
) -> Result<(Response<S>, Option<Vec<Sample<N>>>), ApiError>
where
    Sys: ControlAffine<N, 2> + ConfigurationManifold<N>,
    Exact: ConfigurationManifold<N> + ExactFlow<N, 2>,
    S: StateJson<N>,
{
    let (spec, sample_dt) = (&request.integrator, request.sample_dt);
    let q0 = project_start(system, q0, spec)?;
    let run = |dt| integrate(system, exact, &q0, segments, spec, dt);
    let trajectory = run(sample_dt)?;
    let response = output::response(&trajectory, &q0, &ends(segments), has_frame)?;
    let samples = figure
        .map(|n| plot_samples(trajectory, sample_dt, &q0, segments, n, run))
        .transpose()?;
    Ok((response, samples))
}

/// The `samples` samples a plot draws, from the start: the response's own trajectory
/// when it was sampled on the plot's grid, else the run again (`rerun`) at that grid.
fn plot_samples<T, const N: usize>(
    trajectory: Trajectory<N>,
    sample_dt: Option<f64>,
    q0: &SVector<f64, N>,
    segments: &[T],
    samples: usize,
    rerun: impl FnOnce(Option<f64>) -> Result<Trajectory<N>, ApiError>,
) -> Result<Vec<Sample<N>>, ApiError>
where
    T: HasDuration,
{
    let dt = plot_dt(segments.iter().map(HasDuration::duration), samples);
    let dense = if dt == sample_dt {
        trajectory
    } else {
        rerun(dt)?
    };
    Ok(with_start(&dense, q0))
}

/// A schedule entry with a duration (the plain and the rolling-sphere segments).
trait HasDuration {
    fn duration(&self) -> f64;
}

impl<const K: usize> HasDuration for Segment<K> {
    fn duration(&self) -> f64 {
        self.duration
    }
}

impl HasDuration for SphereSegment {
    fn duration(&self) -> f64 {
        self.duration
    }
}

/// With projection on, the start (within [`state::START_TOLERANCE`] of `Q`) is moved
/// onto `Q` to rounding first.
fn project_start<Sys: ConfigurationManifold<N>, const N: usize>(
    system: &Sys,
    q0: SVector<f64, N>,
    spec: &IntegratorSpec,
) -> Result<SVector<f64, N>, ApiError> {
    if spec.config.project {
        system
            .project(&q0)
            .map_err(|e| ApiError::invalid("start", e.to_string()))
    } else {
        Ok(q0)
    }
}

/// The samples of a trajectory or, without samples (only a run of zero duration is
/// plotted unsampled, so every time is 0), the start and the segment ends.
fn with_start<const N: usize>(trajectory: &Trajectory<N>, q0: &SVector<f64, N>) -> Vec<Sample<N>> {
    if trajectory.samples.is_empty() {
        std::iter::once(q0)
            .chain(&trajectory.segment_ends)
            .map(|q| Sample { t: 0.0, state: *q })
            .collect()
    } else {
        trajectory.samples.clone()
    }
}

fn cumulative(durations: impl Iterator<Item = f64>) -> Vec<f64> {
    durations
        .scan(0.0, |t, d| {
            *t += d;
            Some(*t)
        })
        .collect()
}

fn ends<const K: usize>(segments: &[Segment<K>]) -> Vec<f64> {
    cumulative(segments.iter().map(|s| s.duration))
}

/// The knife edge and the rolling disk: one integrator call for the whole schedule.
/// `system` on the concrete surface is integrated; `exact` is the same system on the
/// request's [`AnySurface`], whose [`ExactFlow`] steps `"method": "exact"` (refused when
/// the request is read on a surface without closed forms).
fn integrate<Sys, Exact, const N: usize>(
    system: &Sys,
    exact: &Exact,
    q0: &SVector<f64, N>,
    segments: &[Segment<2>],
    spec: &IntegratorSpec,
    sample_dt: Option<f64>,
) -> Result<Trajectory<N>, ApiError>
where
    Sys: ControlAffine<N, 2> + ConfigurationManifold<N>,
    Exact: ConfigurationManifold<N> + ExactFlow<N, 2>,
{
    let result = match spec.method {
        MethodName::Exact => simulate_exact(exact, q0, segments, sample_dt),
        _ => simulate(system, q0, segments, &spec.config, sample_dt),
    };
    result.map_err(|e| integration_error(e, &system.state_names(), &ends(segments)))
}

/// An integrator error. A non-finite state is reported against the segment it arose in
/// (`segments[k]`, from the segments' `ends`), with the state component named (`x1`,
/// `R12`, ...).
fn integration_error(error: IntegratorError, names: &[&'static str], ends: &[f64]) -> ApiError {
    match error {
        IntegratorError::NonFinite { index, t } => {
            // The segment whose interval [start, end) holds t: the integrator reports the
            // start of the step that failed.
            let k = ends
                .iter()
                .position(|&end| t < end)
                .unwrap_or(ends.len().saturating_sub(1));
            let from = k
                .checked_sub(1)
                .and_then(|j| ends.get(j))
                .copied()
                .unwrap_or(0.0);
            let to = ends.get(k).copied().unwrap_or(t);
            ApiError::invalid(
                format!("segments[{k}]"),
                format!(
                    "the integration produced a non-finite value in state component {} at t = {} (this segment runs over t = {} .. {}): its controls or its duration are too large",
                    names.get(index).copied().unwrap_or("?"),
                    crate::json::num(t),
                    crate::json::num(from),
                    crate::json::num(to),
                ),
            )
        }
        other => ApiError::Integration(other),
    }
}

/// The rolling sphere. A segment with `{"axis", "rate"}` controls needs the frame at its
/// start: the schedule up to each such segment is integrated first (without samples) to
/// find it, and then the whole resolved schedule is integrated in one call, so that the
/// samples lie on one grid `k sample_dt` as for the other systems.
/// The ball on the concrete surface, and on the request's [`AnySurface`] for its closed
/// forms.
struct Ball<'a, M> {
    system: &'a RollingSphere<M>,
    exact: &'a RollingSphere<AnySurface>,
}

fn rolling_sphere<M: Surface>(
    ball: &Ball<'_, M>,
    q0: &SVector<f64, 18>,
    segments: &[SphereSegment],
    spec: &IntegratorSpec,
    sample_dt: Option<f64>,
) -> Result<(Trajectory<18>, Vec<Segment<2>>), ApiError> {
    let system = ball.system;
    let run = |q: &SVector<f64, 18>, schedule: &[Segment<2>], sample_dt: Option<f64>| {
        let result = match spec.method {
            MethodName::Exact => simulate_exact(ball.exact, q, schedule, sample_dt),
            _ => simulate_rolling_sphere(system, q, schedule, &spec.config, sample_dt),
        };
        result.map_err(|e| integration_error(e, &system.state_names(), &ends(schedule)))
    };
    let mut resolved: Vec<Segment<2>> = Vec::with_capacity(segments.len());
    // `q` is the state at the end of `resolved[..done]`; `resolved` holds segments `..i`.
    let mut q = *q0;
    let mut done = 0;
    for (i, segment) in segments.iter().enumerate() {
        if matches!(segment.controls, SphereControls::Axis { .. }) && i > done {
            q = run(&q, resolved.get(done..).unwrap_or_default(), None)?.final_state;
            done = i;
        }
        resolved.push(resolve(system, &q, segment, i)?);
    }
    Ok((run(q0, &resolved, sample_dt)?, resolved))
}

/// The ball's schedule from `q0` with every `{"axis", "rate"}` segment resolved to its
/// constant `(omega1, omega2)`, as `simulate` resolves it (`track` reads a ball's
/// reference through this).
pub(crate) fn resolve_sphere_segments(
    system: &RollingSphere<AnySurface>,
    q0: &SVector<f64, 18>,
    segments: &[SphereSegment],
    spec: &IntegratorSpec,
) -> Result<Vec<Segment<2>>, ApiError> {
    let ball = Ball {
        system,
        exact: system,
    };
    rolling_sphere(&ball, q0, segments, spec, None).map(|(_, resolved)| resolved)
}

/// The constant `(omega1, omega2)` of segment `index` starting at `q`.
fn resolve<M: Surface>(
    system: &RollingSphere<M>,
    q: &SVector<f64, 18>,
    segment: &SphereSegment,
    index: usize,
) -> Result<Segment<2>, ApiError> {
    let controls = match segment.controls {
        SphereControls::Rates(u) => u,
        SphereControls::Axis { axis, rate } => {
            let s = RollingSphereState::from_vector(q);
            let n = system.surface().normal(&s.x);
            request::check_axis(&axis, &n, &s.x, &format!("segments[{index}].controls.axis"))?;
            Vector2::new(axis.dot(&s.gamma), axis.dot(&s.sigma)) * rate
        }
    };
    Ok(Segment {
        duration: segment.duration,
        controls,
    })
}
