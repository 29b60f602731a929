//! `chaplygin simulate`: check the start against `Q`, integrate the schedule with the
//! chosen method, and build the response.
//!
//! Each system is run by a generic function over the concrete surface, monomorphised
//! per built-in through [`with_surface!`](crate::with_surface). The closed-form flows
//! exist only for some surface types; [`ClosedForms`] says which, so that
//! `"method": "exact"` dispatches to them without a trait object.

use crate::error::CliError;
use crate::output::{self, Response};
use crate::plot::{self, RunPlot, Samples};
use crate::request::{
    self, IntegratorSpec, MethodName, Request, SphereControls, SphereSegment, SystemSpec,
};
use crate::state::{self, KnifeEdgeJson, RollingDiskJson, RollingSphereJson, StateJson};
use crate::with_surface;
use chaplygin_geometry::{
    Cylinder, Ellipsoid, FormulaSurface, Hyperboloid, Plane, Sphere, Surface, Torus,
};
use chaplygin_integrator::{
    IntegratorError, Sample, Segment, Trajectory, simulate, simulate_exact, simulate_rolling_sphere,
};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, RollingDisk, RollingSphere, RollingSphereState,
};
use nalgebra::{SVector, Vector2};
use std::path::Path;

/// The result of a closed-form run, where the surface has one.
pub type ExactResult<const N: usize> = Option<Result<Trajectory<N>, IntegratorError>>;

/// The closed-form flows a surface type offers (`None`: none). Implemented for every
/// built-in; the plane and the sphere override every method.
pub trait ClosedForms: Surface + Sized {
    /// The knife edge's closed-form run.
    fn knife_edge_exact(
        system: &KnifeEdge<Self>,
        q0: &SVector<f64, 6>,
        segments: &[Segment<2>],
        sample_dt: Option<f64>,
    ) -> ExactResult<6> {
        let _ = (system, q0, segments, sample_dt);
        None
    }

    /// The rolling disk's closed-form run.
    fn rolling_disk_exact(
        system: &RollingDisk<Self>,
        q0: &SVector<f64, 8>,
        segments: &[Segment<2>],
        sample_dt: Option<f64>,
    ) -> ExactResult<8> {
        let _ = (system, q0, segments, sample_dt);
        None
    }

    /// The rolling sphere's closed-form run.
    fn rolling_sphere_exact(
        system: &RollingSphere<Self>,
        q0: &SVector<f64, 18>,
        segments: &[Segment<2>],
        sample_dt: Option<f64>,
    ) -> ExactResult<18> {
        let _ = (system, q0, segments, sample_dt);
        None
    }
}

macro_rules! closed_forms {
    ($($t:ty),*) => {$(
        impl ClosedForms for $t {
            fn knife_edge_exact(
                system: &KnifeEdge<Self>,
                q0: &SVector<f64, 6>,
                segments: &[Segment<2>],
                sample_dt: Option<f64>,
            ) -> ExactResult<6> {
                Some(simulate_exact(system, q0, segments, sample_dt))
            }
            fn rolling_disk_exact(
                system: &RollingDisk<Self>,
                q0: &SVector<f64, 8>,
                segments: &[Segment<2>],
                sample_dt: Option<f64>,
            ) -> ExactResult<8> {
                Some(simulate_exact(system, q0, segments, sample_dt))
            }
            fn rolling_sphere_exact(
                system: &RollingSphere<Self>,
                q0: &SVector<f64, 18>,
                segments: &[Segment<2>],
                sample_dt: Option<f64>,
            ) -> ExactResult<18> {
                Some(simulate_exact(system, q0, segments, sample_dt))
            }
        }
    )*};
}

closed_forms!(Plane, Sphere);
impl ClosedForms for Hyperboloid {}
impl ClosedForms for Torus {}
impl ClosedForms for Ellipsoid {}
impl ClosedForms for Cylinder {}
impl ClosedForms for FormulaSurface {}

/// Runs a request and returns the response as JSON text (indented if `pretty`), its
/// fields in the documented order.
pub fn run_request(request: &Request, pretty: bool) -> Result<String, CliError> {
    run_request_with_plot(request, pretty, None)
}

/// Runs a request like [`run_request`] and, if `plot` is given, also draws the run
/// ([`RunPlot::overview`]: position, direction vectors, controls and the path) into
/// that file (PNG if it ends in `.png`, SVG otherwise). The plot is drawn only after
/// the response was built, so a bad request fails exactly as without `plot`.
pub fn run_request_with_plot(
    request: &Request,
    pretty: bool,
    plot: Option<&Path>,
) -> Result<String, CliError> {
    run_request_with_plot_and_goal(request, pretty, plot, None)
}

/// [`run_request_with_plot`] with the path's last point marked as `goal` (the contact
/// point of a plan's goal: `chaplygin plan --plot`) instead of as the run's end.
pub fn run_request_with_plot_and_goal(
    request: &Request,
    pretty: bool,
    plot: Option<&Path>,
    goal: Option<[f64; 3]>,
) -> Result<String, CliError> {
    let plot = plot.map(|path| (path, goal));
    with_surface!(request.surface.clone(), |m| run(m, request, pretty, plot))
}

/// Reads the request at `input` (a path, or `-` for standard input), runs it and
/// returns the response text.
pub fn command(input: &str, pretty: bool) -> Result<String, CliError> {
    command_with_plot(input, pretty, None)
}

/// [`command`], also drawing the run into `plot` if given.
pub fn command_with_plot(
    input: &str,
    pretty: bool,
    plot: Option<&Path>,
) -> Result<String, CliError> {
    let text = read_input(input)?;
    let request = Request::from_json_text(&text)?;
    run_request_with_plot(&request, pretty, plot)
}

/// Samples per run in a plot of a request without `sample_dt`.
pub const PLOT_SAMPLES: f64 = 600.0;

/// The sampling interval of a plot: the request's, or the run's duration over
/// [`PLOT_SAMPLES`] (`None` for a run of zero duration).
fn plot_dt(request_dt: Option<f64>, segments: impl Iterator<Item = f64>) -> Option<f64> {
    let total: f64 = segments.sum();
    request_dt.or((total > 0.0).then(|| total / PLOT_SAMPLES))
}

/// Draws `run` into `path`.
fn draw(run: &RunPlot<'_>, path: &Path) -> Result<(), CliError> {
    plot::write(&run.overview(), path).map_err(CliError::from)
}

/// The text at `input`: a file, or standard input for `-`.
pub fn read_input(input: &str) -> Result<String, CliError> {
    use std::io::Read;
    if input == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| CliError::Read {
                source_name: "standard input".to_owned(),
                message: e.to_string(),
            })?;
        Ok(text)
    } else {
        std::fs::read_to_string(input).map_err(|e| CliError::Read {
            source_name: input.to_owned(),
            message: e.to_string(),
        })
    }
}

/// The generic run over a concrete surface `M`.
fn run<M: ClosedForms>(
    surface: M,
    request: &Request,
    pretty: bool,
    plot: Option<(&Path, Option<[f64; 3]>)>,
) -> Result<String, CliError> {
    let spec = &request.integrator;
    let sample_dt = request.sample_dt;
    match &request.system {
        SystemSpec::KnifeEdge { start, segments } => {
            let system = KnifeEdge::new(surface);
            let q0 = state::knife_edge_start(&system, start, "start")?;
            let q0 = project_start(&system, q0, spec)?;
            let trajectory = integrate(&system, &q0, segments, spec, sample_dt, || {
                M::knife_edge_exact(&system, &q0, segments, sample_dt)
            })?;
            let text =
                to_json::<KnifeEdgeJson, 6>(&trajectory, &q0, &ends(segments), false, pretty)?;
            if let Some((path, goal)) = plot {
                let samples = plot_samples(trajectory, sample_dt, &q0, segments, |dt| {
                    integrate(&system, &q0, segments, spec, dt, || {
                        M::knife_edge_exact(&system, &q0, segments, dt)
                    })
                })?;
                draw(
                    &RunPlot {
                        surface: &request.surface,
                        samples: Samples::KnifeEdge(&samples),
                        segments,
                        goal,
                    },
                    path,
                )?;
            }
            Ok(text)
        }
        SystemSpec::RollingDisk {
            disk_radius,
            start,
            segments,
        } => {
            let system = RollingDisk::new(surface, *disk_radius)
                .map_err(|e| CliError::invalid("disk_radius", e.to_string()))?;
            let q0 = state::rolling_disk_start(&system, start, "start")?;
            let q0 = project_start(&system, q0, spec)?;
            let trajectory = integrate(&system, &q0, segments, spec, sample_dt, || {
                M::rolling_disk_exact(&system, &q0, segments, sample_dt)
            })?;
            let text =
                to_json::<RollingDiskJson, 8>(&trajectory, &q0, &ends(segments), false, pretty)?;
            if let Some((path, goal)) = plot {
                let samples = plot_samples(trajectory, sample_dt, &q0, segments, |dt| {
                    integrate(&system, &q0, segments, spec, dt, || {
                        M::rolling_disk_exact(&system, &q0, segments, dt)
                    })
                })?;
                draw(
                    &RunPlot {
                        surface: &request.surface,
                        samples: Samples::RollingDisk(&samples),
                        segments,
                        goal,
                    },
                    path,
                )?;
            }
            Ok(text)
        }
        SystemSpec::RollingSphere {
            ball_radius,
            start,
            segments,
        } => {
            let system = RollingSphere::new(surface, *ball_radius)
                .map_err(|e| CliError::invalid("ball_radius", e.to_string()))?;
            let q0 = state::rolling_sphere_start(&system, start, "start")?;
            let q0 = project_start(&system, q0, spec)?;
            let (trajectory, resolved) = rolling_sphere(&system, &q0, segments, spec, sample_dt)?;
            let times = cumulative(segments.iter().map(|s| s.duration));
            let text = to_json::<RollingSphereJson, 18>(&trajectory, &q0, &times, true, pretty)?;
            if let Some((path, goal)) = plot {
                let samples = plot_samples(trajectory, sample_dt, &q0, segments, |dt| {
                    Ok(rolling_sphere(&system, &q0, segments, spec, dt)?.0)
                })?;
                draw(
                    &RunPlot {
                        surface: &request.surface,
                        samples: Samples::RollingSphere(&samples),
                        segments: &resolved,
                        goal,
                    },
                    path,
                )?;
            }
            Ok(text)
        }
    }
}

/// The samples a plot draws, from the start: the response's own trajectory when it was
/// sampled on the plot's grid, else the run again (`rerun`) at that grid.
fn plot_samples<T, const N: usize>(
    trajectory: Trajectory<N>,
    sample_dt: Option<f64>,
    q0: &SVector<f64, N>,
    segments: &[T],
    rerun: impl FnOnce(Option<f64>) -> Result<Trajectory<N>, CliError>,
) -> Result<Vec<Sample<N>>, CliError>
where
    T: HasDuration,
{
    let dt = plot_dt(sample_dt, segments.iter().map(HasDuration::duration));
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

impl HasDuration for Segment<2> {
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
) -> Result<SVector<f64, N>, CliError> {
    if spec.config.project {
        system
            .project(&q0)
            .map_err(|e| CliError::invalid("start", e.to_string()))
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

fn ends(segments: &[Segment<2>]) -> Vec<f64> {
    cumulative(segments.iter().map(|s| s.duration))
}

fn to_json<S: StateJson<N>, const N: usize>(
    trajectory: &Trajectory<N>,
    q0: &SVector<f64, N>,
    times: &[f64],
    has_frame: bool,
    pretty: bool,
) -> Result<String, CliError> {
    let response: Response<S> = output::response(trajectory, q0, times, has_frame)?;
    let text = if pretty {
        serde_json::to_string_pretty(&response)
    } else {
        serde_json::to_string(&response)
    };
    text.map_err(|e| CliError::Output(e.to_string()))
}

/// A closed form that does not exist here (refused when the request was read, so this
/// is a second line of defence).
fn no_closed_form() -> CliError {
    CliError::invalid(
        "integrator.method",
        "\"exact\" has no closed form on this surface",
    )
}

/// The knife edge and the rolling disk: one integrator call for the whole schedule.
fn integrate<Sys, const N: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[Segment<2>],
    spec: &IntegratorSpec,
    sample_dt: Option<f64>,
    exact: impl FnOnce() -> ExactResult<N>,
) -> Result<Trajectory<N>, CliError>
where
    Sys: ControlAffine<N, 2> + ConfigurationManifold<N>,
{
    let result = match spec.method {
        MethodName::Exact => exact().ok_or_else(no_closed_form)?,
        _ => simulate(system, q0, segments, &spec.config, sample_dt),
    };
    result.map_err(|e| integration_error(e, &system.state_names()))
}

/// An integrator error, with a non-finite state component named (`x1`, `R12`, ...).
fn integration_error(error: IntegratorError, names: &[&'static str]) -> CliError {
    match error {
        IntegratorError::NonFinite { index, t } => CliError::NonFinite {
            what: format!(
                "state component {}",
                names.get(index).copied().unwrap_or("?")
            ),
            t,
        },
        other => CliError::Integration(other),
    }
}

/// The rolling sphere. A segment with `{"axis", "rate"}` controls needs the frame at its
/// start: the schedule up to each such segment is integrated first (without samples) to
/// find it, and then the whole resolved schedule is integrated in one call, so that the
/// samples lie on one grid `k sample_dt` as for the other systems.
fn rolling_sphere<M: ClosedForms>(
    system: &RollingSphere<M>,
    q0: &SVector<f64, 18>,
    segments: &[SphereSegment],
    spec: &IntegratorSpec,
    sample_dt: Option<f64>,
) -> Result<(Trajectory<18>, Vec<Segment<2>>), CliError> {
    let run = |q: &SVector<f64, 18>, schedule: &[Segment<2>], sample_dt: Option<f64>| {
        let result = match spec.method {
            MethodName::Exact => M::rolling_sphere_exact(system, q, schedule, sample_dt)
                .ok_or_else(no_closed_form)?,
            _ => simulate_rolling_sphere(system, q, schedule, &spec.config, sample_dt),
        };
        result.map_err(|e| integration_error(e, &system.state_names()))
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

/// The constant `(omega1, omega2)` of segment `index` starting at `q`.
fn resolve<M: Surface>(
    system: &RollingSphere<M>,
    q: &SVector<f64, 18>,
    segment: &SphereSegment,
    index: usize,
) -> Result<Segment<2>, CliError> {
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
