//! The request of `chaplygin simulate` (and, later, `chaplygin plan`): which system, on
//! which surface, from which start, under which controls, integrated how.
//!
//! Parsing happens in two stages. [`serde`] checks the shape of each object
//! (`deny_unknown_fields`, missing fields, unknown variant names) with every number kept
//! as a raw JSON value; then each value is read by the helpers of [`json`] with
//! its full path, so that every error names the field (`segments[1].duration`) and the
//! value. Everything that does not need the surface is validated here; the check that
//! the start lies on `Q` needs the concrete surface and is done in [`crate::simulate`].

use crate::error::ApiError;
use crate::json::{self, quote, quote_vector};
use crate::state::{self, RollingSphereStart};
use crate::surface;
use chaplygin_geometry::AnySurface;
use chaplygin_integrator::{IntegratorConfig, Method, Segment};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState};
use nalgebra::{Vector2, Vector3};
use serde::Deserialize;
use serde_json::Value;

/// The most trajectory samples a request may ask for (`total duration / sample_dt`).
pub const MAX_SAMPLES: f64 = 1e6;

/// The system names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SystemName {
    /// The knife edge (Chapter 3).
    KnifeEdge,
    /// The rolling disk with its dynamic extension (Chapter 4).
    RollingDisk,
    /// The rolling sphere (Chapter 5).
    RollingSphere,
}

impl SystemName {
    /// The JSON name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::KnifeEdge => "knife_edge",
            Self::RollingDisk => "rolling_disk",
            Self::RollingSphere => "rolling_sphere",
        }
    }
}

/// The controls of one rolling-sphere segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SphereControls {
    /// `{"omega1": w1, "omega2": w2}`: rates about the transported frame `(gamma, sigma)`.
    Rates(Vector2<f64>),
    /// `{"axis": [..], "rate": w}`: a unit tangent axis at the segment's start, carried by
    /// parallel transport; `(omega1, omega2) = w (axis . gamma, axis . sigma)`.
    Axis {
        /// The axis (unit, tangent at the segment's start; checked when the segment starts).
        axis: Vector3<f64>,
        /// The rate `w`.
        rate: f64,
    },
}

/// One rolling-sphere segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereSegment {
    /// How long.
    pub duration: f64,
    /// Its controls.
    pub controls: SphereControls,
}

/// The system with its parameters, start and schedule.
#[derive(Debug, Clone, PartialEq)]
pub enum SystemSpec {
    /// `"knife_edge"`: controls `(speed, turn_rate)`.
    KnifeEdge {
        /// The start (not yet checked against `Q`).
        start: KnifeEdgeState,
        /// The schedule.
        segments: Vec<Segment<2>>,
    },
    /// `"rolling_disk"`: controls `(roll_accel, steer_accel)`.
    RollingDisk {
        /// The disk radius.
        disk_radius: f64,
        /// The start.
        start: RollingDiskState,
        /// The schedule.
        segments: Vec<Segment<2>>,
    },
    /// `"rolling_sphere"`: controls `(omega1, omega2)` or an axis and a rate.
    RollingSphere {
        /// The ball radius.
        ball_radius: f64,
        /// The start.
        start: RollingSphereStart,
        /// The schedule.
        segments: Vec<SphereSegment>,
    },
}

impl SystemSpec {
    /// The system's name.
    pub fn name(&self) -> SystemName {
        match self {
            Self::KnifeEdge { .. } => SystemName::KnifeEdge,
            Self::RollingDisk { .. } => SystemName::RollingDisk,
            Self::RollingSphere { .. } => SystemName::RollingSphere,
        }
    }
}

/// The integration methods by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodName {
    /// Adaptive Dormand-Prince 8(5,3) (the default).
    Dop853,
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
    /// Fixed-step classical RK4 with step `dt`.
    Rk4,
    /// The closed-form flow (plane and sphere only).
    Exact,
    /// Runge-Kutta-Munthe-Kaas of order 4 on SO(3) with step `dt` (rolling sphere only).
    Rkmk4,
}

impl MethodName {
    /// The JSON name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Dop853 => "dop853",
            Self::Dopri5 => "dopri5",
            Self::Rk4 => "rk4",
            Self::Exact => "exact",
            Self::Rkmk4 => "rkmk4",
        }
    }
}

/// The `"integrator"` object, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSpec {
    /// The method.
    pub method: MethodName,
    /// The integrator configuration (for `exact` only `project` is used, on the start).
    pub config: IntegratorConfig,
}

impl IntegratorSpec {
    /// The default step of the fixed-step methods.
    pub const DEFAULT_DT: f64 = 1e-3;
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        Self {
            method: MethodName::Dop853,
            config: IntegratorConfig::default(),
        }
    }
}

/// A whole, validated request.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The surface.
    pub surface: AnySurface,
    /// The system, its start and schedule.
    pub system: SystemSpec,
    /// The sampling interval of the trajectory, if any.
    pub sample_dt: Option<f64>,
    /// How to integrate.
    pub integrator: IntegratorSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    system: Value,
    surface: Value,
    #[serde(default)]
    disk_radius: Option<Value>,
    #[serde(default)]
    ball_radius: Option<Value>,
    start: Value,
    segments: Value,
    #[serde(default)]
    sample_dt: Option<Value>,
    #[serde(default)]
    integrator: Option<Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    duration: Value,
    controls: Value,
    /// A name for the segment (`chaplygin plan` writes one), ignored; a string if given.
    #[serde(default)]
    label: Option<Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKnifeEdgeControls {
    speed: Value,
    turn_rate: Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRollingDiskControls {
    roll_accel: Value,
    steer_accel: Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRates {
    omega1: Value,
    omega2: Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    axis: Value,
    rate: Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntegrator {
    #[serde(default)]
    method: Option<Value>,
    #[serde(default)]
    rtol: Option<Value>,
    #[serde(default)]
    atol: Option<Value>,
    #[serde(default)]
    dt: Option<Value>,
    #[serde(default)]
    project: Option<Value>,
    #[serde(default)]
    max_steps: Option<Value>,
}

/// What every request is checked for first: a JSON object whose `"system"`, if given,
/// is known (an unknown system is the first thing to report).
pub(crate) fn check_object_and_system(value: &Value) -> Result<(), ApiError> {
    if !value.is_object() {
        return Err(ApiError::invalid(
            "request",
            format!("expected a JSON object, got {}", quote(value)),
        ));
    }
    if let Some(system) = value.get("system") {
        json::parse::<SystemName>(system.clone(), "system")?;
    }
    Ok(())
}

/// `disk_radius` and `ball_radius` of a request for `system`: each required for its own
/// system and refused for the others.
pub(crate) fn radii(
    disk_radius: Option<Value>,
    ball_radius: Option<Value>,
    system: SystemName,
) -> Result<(Option<f64>, Option<f64>), ApiError> {
    Ok((
        system_parameter(disk_radius, "disk_radius", SystemName::RollingDisk, system)?,
        system_parameter(
            ball_radius,
            "ball_radius",
            SystemName::RollingSphere,
            system,
        )?,
    ))
}

/// A parameter (`disk_radius`, `ball_radius`) that belongs to one system only:
/// required (finite, `> 0`) for `owner`, refused for any other `system`.
fn system_parameter(
    value: Option<Value>,
    name: &str,
    owner: SystemName,
    system: SystemName,
) -> Result<Option<f64>, ApiError> {
    match (value, owner == system) {
        (Some(v), true) => json::positive(&v, name).map(Some),
        (None, true) => Err(ApiError::invalid(
            name,
            format!("missing (required for {})", owner.as_str()),
        )),
        (Some(v), false) => Err(ApiError::invalid(
            name,
            format!(
                "{} given, but it applies to {} only, not {}",
                quote(&v),
                owner.as_str(),
                system.as_str()
            ),
        )),
        (None, false) => Ok(None),
    }
}

/// The `"segments"` array: each `{"duration", "controls"}`, the duration finite and
/// `>= 0`, the controls read by `controls` (one of [`knife_edge_controls`],
/// [`rolling_disk_controls`], [`rolling_sphere_controls`]).
pub fn segments<C>(
    value: &Value,
    controls: impl Fn(Value, &str) -> Result<C, ApiError>,
) -> Result<Vec<(f64, C)>, ApiError> {
    let items = json::array(value, "segments")?;
    if items.is_empty() {
        return Err(ApiError::invalid(
            "segments",
            "[] is empty: give at least one segment",
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let field = format!("segments[{i}]");
            let raw: RawSegment = json::parse(item.clone(), &field)?;
            if let Some(label) = raw.label.as_ref().filter(|l| !l.is_string()) {
                return Err(ApiError::invalid(
                    format!("{field}.label"),
                    format!("expected a string, got {}", quote(label)),
                ));
            }
            let duration = json::number(&raw.duration, &format!("{field}.duration"))?;
            if duration < 0.0 {
                return Err(ApiError::invalid(
                    format!("{field}.duration"),
                    format!("{} is negative (must be >= 0)", json::num(duration)),
                ));
            }
            let c = controls(raw.controls, &format!("{field}.controls"))?;
            Ok((duration, c))
        })
        .collect()
}

/// Knife-edge controls `{"speed", "turn_rate"}` at `field`.
pub fn knife_edge_controls(value: Value, field: &str) -> Result<Vector2<f64>, ApiError> {
    let raw: RawKnifeEdgeControls = json::parse(value, field)?;
    Ok(Vector2::new(
        json::number(&raw.speed, &format!("{field}.speed"))?,
        json::number(&raw.turn_rate, &format!("{field}.turn_rate"))?,
    ))
}

/// Rolling-disk controls `{"roll_accel", "steer_accel"}` at `field`.
pub fn rolling_disk_controls(value: Value, field: &str) -> Result<Vector2<f64>, ApiError> {
    let raw: RawRollingDiskControls = json::parse(value, field)?;
    Ok(Vector2::new(
        json::number(&raw.roll_accel, &format!("{field}.roll_accel"))?,
        json::number(&raw.steer_accel, &format!("{field}.steer_accel"))?,
    ))
}

/// Rolling-sphere controls `{"omega1", "omega2"}` or `{"axis", "rate"}` at `field`.
pub fn rolling_sphere_controls(value: Value, field: &str) -> Result<SphereControls, ApiError> {
    let is_axis = value
        .as_object()
        .is_some_and(|o| o.contains_key("axis") || o.contains_key("rate"));
    if is_axis {
        let raw: RawAxis = json::parse(value, field)?;
        Ok(SphereControls::Axis {
            axis: json::vector3(&raw.axis, &format!("{field}.axis"))?,
            rate: json::number(&raw.rate, &format!("{field}.rate"))?,
        })
    } else {
        let raw: RawRates = json::parse(value, field)?;
        Ok(SphereControls::Rates(Vector2::new(
            json::number(&raw.omega1, &format!("{field}.omega1"))?,
            json::number(&raw.omega2, &format!("{field}.omega2"))?,
        )))
    }
}

/// The knife edge's or the disk's `(duration, controls)` as integrator segments.
pub fn to_segments(raw: Vec<(f64, Vector2<f64>)>) -> Vec<Segment<2>> {
    raw.into_iter()
        .map(|(duration, controls)| Segment { duration, controls })
        .collect()
}

/// The optional `"integrator"` object (default: DOP853 at `1e-12` with projection);
/// `rkmk4` is refused for systems other than `system = rolling_sphere`.
pub fn parse_integrator(
    value: Option<Value>,
    system: SystemName,
) -> Result<IntegratorSpec, ApiError> {
    let Some(value) = value else {
        return Ok(IntegratorSpec::default());
    };
    let raw: RawIntegrator = json::parse(value, "integrator")?;
    let method = match raw.method {
        Some(v) => json::parse::<MethodName>(v, "integrator.method")?,
        None => MethodName::Dop853,
    };
    let mut config = IntegratorConfig::default();
    if let Some(v) = raw.rtol {
        config.rtol = json::positive(&v, "integrator.rtol")?;
    }
    if let Some(v) = raw.atol {
        config.atol = json::positive(&v, "integrator.atol")?;
    }
    if let Some(v) = raw.project {
        config.project = json::boolean(&v, "integrator.project")?;
    }
    if let Some(v) = raw.max_steps {
        config.max_steps = match v.as_u64() {
            Some(n) if n >= 1 => usize::try_from(n).unwrap_or(usize::MAX),
            _ => {
                return Err(ApiError::invalid(
                    "integrator.max_steps",
                    format!("expected an integer >= 1, got {}", quote(&v)),
                ));
            }
        };
    }
    let dt = match raw.dt {
        Some(v) => json::positive(&v, "integrator.dt")?,
        None => IntegratorSpec::DEFAULT_DT,
    };
    config.method = match method {
        MethodName::Dop853 | MethodName::Exact => Method::Dop853,
        MethodName::Dopri5 => Method::Dopri5,
        MethodName::Rk4 => Method::Rk4 { dt },
        MethodName::Rkmk4 => {
            if system != SystemName::RollingSphere {
                return Err(ApiError::invalid(
                    "integrator.method",
                    format!(
                        "\"rkmk4\" integrates the attitude on SO(3) and applies to rolling_sphere only, not {}",
                        system.as_str()
                    ),
                ));
            }
            Method::Rkmk4 { dt }
        }
    };
    if method == MethodName::Exact {
        config.method = Method::Exact;
    }
    Ok(IntegratorSpec { method, config })
}

impl Request {
    /// Parses and validates a request from JSON text.
    pub fn from_json_text(text: &str) -> Result<Self, ApiError> {
        let value: Value = serde_json::from_str(text).map_err(|e| {
            let near = excerpt(text, e.line(), e.column());
            ApiError::invalid("request", format!("{e} (near `{near}`)"))
        })?;
        Self::from_value(value)
    }

    /// Parses and validates a request from a JSON value.
    pub fn from_value(value: Value) -> Result<Self, ApiError> {
        check_object_and_system(&value)?;
        let raw: RawRequest = json::parse(value, "request")?;
        let system: SystemName = json::parse(raw.system, "system")?;
        let surface = surface::from_json(raw.surface, "surface")?;
        let (disk_radius, ball_radius) = radii(raw.disk_radius, raw.ball_radius, system)?;
        let spec = match system {
            SystemName::KnifeEdge => SystemSpec::KnifeEdge {
                start: state::parse_knife_edge(raw.start, "start")?,
                segments: to_segments(segments(&raw.segments, knife_edge_controls)?),
            },
            SystemName::RollingDisk => SystemSpec::RollingDisk {
                disk_radius: disk_radius.unwrap_or(1.0),
                start: state::parse_rolling_disk(raw.start, "start")?,
                segments: to_segments(segments(&raw.segments, rolling_disk_controls)?),
            },
            SystemName::RollingSphere => SystemSpec::RollingSphere {
                ball_radius: ball_radius.unwrap_or(1.0),
                start: state::parse_rolling_sphere(raw.start, "start")?,
                segments: segments(&raw.segments, rolling_sphere_controls)?
                    .into_iter()
                    .map(|(duration, controls)| SphereSegment { duration, controls })
                    .collect(),
            },
        };
        let integrator = parse_integrator(raw.integrator, system)?;
        if integrator.method == MethodName::Exact && !surface::has_closed_form(&surface) {
            return Err(ApiError::invalid(
                "integrator.method",
                format!(
                    "\"exact\" needs a closed-form flow, which exists on the plane and the sphere only, not on the {}",
                    surface.name()
                ),
            ));
        }
        let total: f64 = match &spec {
            SystemSpec::KnifeEdge { segments, .. } | SystemSpec::RollingDisk { segments, .. } => {
                segments.iter().map(|s| s.duration).sum()
            }
            SystemSpec::RollingSphere { segments, .. } => segments.iter().map(|s| s.duration).sum(),
        };
        if !total.is_finite() {
            return Err(ApiError::invalid(
                "segments",
                format!("the total duration {} is not finite", json::num(total)),
            ));
        }
        let sample_dt = match raw.sample_dt {
            None => None,
            Some(v) => {
                let dt = json::positive(&v, "sample_dt")?;
                let samples = total / dt;
                if !json::at_most(samples, MAX_SAMPLES) {
                    return Err(ApiError::invalid(
                        "sample_dt",
                        format!(
                            "{} gives {samples:e} samples over the total duration {}, more than the limit {MAX_SAMPLES:e}",
                            json::num(dt),
                            json::num(total)
                        ),
                    ));
                }
                Some(dt)
            }
        };
        Ok(Self {
            surface,
            system: spec,
            sample_dt,
            integrator,
        })
    }
}

/// The text just before (1-based) `line`, `column`, where a JSON syntax error was found:
/// it shows the field and the value that could not be read.
fn excerpt(text: &str, line: usize, column: usize) -> String {
    const BEFORE: usize = 40;
    const AFTER: usize = 10;
    let Some(l) = text.lines().nth(line.saturating_sub(1)) else {
        return String::new();
    };
    let chars: Vec<char> = l.chars().collect();
    let end = column.saturating_add(AFTER).min(chars.len());
    let start = column.min(chars.len()).saturating_sub(BEFORE);
    chars
        .iter()
        .skip(start)
        .take(end.saturating_sub(start))
        .collect::<String>()
        .trim()
        .to_owned()
}

/// Checks that a rolling-sphere axis is a unit tangent vector at `x` (normal `n`) to
/// [`AXIS_TOLERANCE`], naming `field` otherwise.
pub fn check_axis(
    axis: &Vector3<f64>,
    n: &Vector3<f64>,
    x: &Vector3<f64>,
    field: &str,
) -> Result<(), ApiError> {
    let unit = (axis.norm() - 1.0).abs();
    let tangent = axis.dot(n).abs();
    if !json::at_most(unit, AXIS_TOLERANCE) {
        return Err(ApiError::invalid(
            field,
            format!(
                "{} is not a unit vector: ||axis| - 1| = {} > tolerance {}",
                quote_vector(axis),
                json::num(unit),
                json::num(AXIS_TOLERANCE)
            ),
        ));
    }
    if !json::at_most(tangent, AXIS_TOLERANCE) {
        return Err(ApiError::invalid(
            field,
            format!(
                "{} is not tangent at the segment's start x = {} (normal {}): |n . axis| = {} > tolerance {}",
                quote_vector(axis),
                quote_vector(x),
                quote_vector(n),
                json::num(tangent),
                json::num(AXIS_TOLERANCE)
            ),
        ));
    }
    Ok(())
}

/// How far a rolling-sphere axis may be from a unit tangent vector.
pub const AXIS_TOLERANCE: f64 = 1e-9;
