//! The state formats of the three systems, read from a request's `"start"` and written
//! in the response, and the check that a start lies on its configuration manifold `Q`.
//!
//! | system | JSON state |
//! | --- | --- |
//! | `knife_edge` | `{"x": [..], "heading": [..]}` |
//! | `rolling_disk` | `{"x": [..], "heading": [..], "roll_rate": w_r, "steer_rate": w_s}` |
//! | `rolling_sphere` | `{"x": [..], "attitude": [[R11, R12, R13], [..], [..]], "frame": {"gamma": [..], "sigma": [..]}}` |
//!
//! The attitude is written row by row; `"frame"` is optional in a start (default:
//! [`default_frame`]) and always present in a response.

use crate::checked::{Finite, Rows3, Vec3};
use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::Surface;
use chaplygin_systems::{
    ConfigurationManifold, Constraint, KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState,
    RollingSphere, RollingSphereState, SystemError, default_frame,
};
use nalgebra::{Matrix3, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// How far a start may be off `Q`: each residual (the relative distance to the surface
/// `|phi| / (|grad phi| max(|x|, L))`, `||gamma| - 1|`,
/// `|n . gamma|`, `|gamma . sigma|`, `||R^T R - I||_F`, `|gamma x sigma - n|`) at most this.
pub const START_TOLERANCE: f64 = 1e-9;

/// A knife-edge state `{"x", "heading"}` (not yet checked against `Q`).
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a knife-edge state {\"x\", \"heading\"}"
)]
pub(crate) struct KnifeEdgeStateJson {
    x: Vec3,
    heading: Vec3,
}

impl From<KnifeEdgeStateJson> for KnifeEdgeState {
    fn from(s: KnifeEdgeStateJson) -> Self {
        Self {
            x: s.x.get(),
            heading: s.heading.get(),
        }
    }
}

/// A rolling-disk state `{"x", "heading", "roll_rate", "steer_rate"}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a rolling-disk state {\"x\", \"heading\", \"roll_rate\", \"steer_rate\"}"
)]
pub(crate) struct RollingDiskStateJson {
    x: Vec3,
    heading: Vec3,
    roll_rate: Finite,
    steer_rate: Finite,
}

impl From<RollingDiskStateJson> for RollingDiskState {
    fn from(s: RollingDiskStateJson) -> Self {
        Self {
            x: s.x.get(),
            heading: s.heading.get(),
            roll_rate: s.roll_rate.get(),
            steer_rate: s.steer_rate.get(),
        }
    }
}

/// A tangent frame `{"gamma", "sigma"}` as a start gives it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a frame {\"gamma\", \"sigma\"}")]
struct FrameStartJson {
    gamma: Vec3,
    sigma: Vec3,
}

/// A rolling-sphere state `{"x", "attitude", "frame"?}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a rolling-sphere state {\"x\", \"attitude\", \"frame\"?}"
)]
struct RollingSphereStateJson {
    x: Vec3,
    attitude: Rows3,
    #[serde(default)]
    frame: Option<FrameStartJson>,
}

/// A rolling-sphere start: the frame may be left to [`default_frame`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(from = "RollingSphereStateJson")]
pub struct RollingSphereStart {
    /// The contact point.
    pub x: Vector3<f64>,
    /// The attitude `R`.
    pub attitude: Matrix3<f64>,
    /// The tangent frame `(gamma, sigma)`, if given.
    pub frame: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl From<RollingSphereStateJson> for RollingSphereStart {
    fn from(s: RollingSphereStateJson) -> Self {
        Self {
            x: s.x.get(),
            attitude: s.attitude.get(),
            frame: s.frame.map(|f| (f.gamma.get(), f.sigma.get())),
        }
    }
}

/// Turns a failed [`ConfigurationManifold::check`] into an error naming the field:
/// `locate(part)` gives the field path and the quoted value for a state part.
fn off_manifold(
    error: SystemError,
    field: &str,
    locate: impl Fn(&str) -> (String, String),
) -> ApiError {
    match error {
        SystemError::OffManifold {
            constraint: Constraint::Finite,
            part,
            ..
        } => {
            let (f, v) = locate(part);
            ApiError::invalid(
                f,
                format!("{v}: a residual is not finite (is the surface normal defined at x?)"),
            )
        }
        SystemError::OffManifold {
            constraint,
            part,
            residual,
            tolerance,
        } => {
            let (f, v) = locate(part);
            ApiError::invalid(
                f,
                format!(
                    "{v} is off the configuration manifold: {constraint} = {} > tolerance {}",
                    json::num(residual),
                    json::num(tolerance)
                ),
            )
        }
        other => ApiError::invalid(field, other.to_string()),
    }
}

/// Checks that `normal(x)` is a finite unit vector, i.e. the surface is regular at `x`.
fn regular_at<M: Surface>(surface: &M, x: &Vector3<f64>, field: &str) -> Result<(), ApiError> {
    let n = surface.normal(x);
    if n.iter().all(|c| c.is_finite()) && (n.norm() - 1.0).abs() < 1e-6 {
        Ok(())
    } else {
        Err(ApiError::invalid(
            format!("{field}.x"),
            format!(
                "{}: the surface has no normal there (grad phi vanishes)",
                quote_vector(x)
            ),
        ))
    }
}

/// `q` (a start with contact point `x` and heading `heading`) checked to lie on `Q` to
/// [`START_TOLERANCE`], failures named after `field`'s parts.
fn heading_start<Sys: ConfigurationManifold<N>, M: Surface, const N: usize>(
    system: &Sys,
    surface: &M,
    q: SVector<f64, N>,
    (x, heading): (&Vector3<f64>, &Vector3<f64>),
    field: &str,
) -> Result<SVector<f64, N>, ApiError> {
    system.check(&q, START_TOLERANCE).map_err(|e| {
        off_manifold(e, field, |part| match part {
            "x" => (format!("{field}.x"), quote_vector(x)),
            _ => (format!("{field}.heading"), quote_vector(heading)),
        })
    })?;
    regular_at(surface, x, field)?;
    Ok(q)
}

/// The ambient state of a knife-edge start at `field`, checked to lie on `Q` to
/// [`START_TOLERANCE`].
pub fn knife_edge_start<M: Surface>(
    system: &KnifeEdge<M>,
    start: &KnifeEdgeState,
    field: &str,
) -> Result<SVector<f64, 6>, ApiError> {
    let parts = (&start.x, &start.heading);
    heading_start(system, system.surface(), start.to_vector(), parts, field)
}

/// The ambient state of a rolling-disk start at `field`, checked to lie on `Q`.
pub fn rolling_disk_start<M: Surface>(
    system: &RollingDisk<M>,
    start: &RollingDiskState,
    field: &str,
) -> Result<SVector<f64, 8>, ApiError> {
    let parts = (&start.x, &start.heading);
    heading_start(system, system.surface(), start.to_vector(), parts, field)
}

/// The ambient state of a rolling-sphere start at `field` (with the default frame if
/// none is given), checked to lie on `Q` (the systems' frame residual includes
/// right-handedness, `gamma x sigma = n(x)`).
pub fn rolling_sphere_start<M: Surface>(
    system: &RollingSphere<M>,
    start: &RollingSphereStart,
    field: &str,
) -> Result<SVector<f64, 18>, ApiError> {
    let surface = system.surface();
    regular_at(surface, &start.x, field)?;
    let n = surface.normal(&start.x);
    let (gamma, sigma) = start.frame.unwrap_or_else(|| default_frame(&n));
    let state = RollingSphereState {
        x: start.x,
        attitude: start.attitude,
        gamma,
        sigma,
    };
    let q = state.to_vector();
    let frame_value = || {
        format!(
            "{{\"gamma\": {}, \"sigma\": {}}}",
            quote_vector(&gamma),
            quote_vector(&sigma)
        )
    };
    system.check(&q, START_TOLERANCE).map_err(|e| {
        off_manifold(e, field, |part| match part {
            "x" => (format!("{field}.x"), quote_vector(&start.x)),
            "attitude" => (format!("{field}.attitude"), quote_rows(&start.attitude)),
            _ => (format!("{field}.frame"), frame_value()),
        })
    })?;
    Ok(q)
}

/// A matrix as JSON rows.
pub fn quote_rows(m: &Matrix3<f64>) -> String {
    let rows: Vec<String> = (0..3)
        .map(|i| quote_vector(&m.row(i).transpose()))
        .collect();
    format!("[{}]", rows.join(", "))
}

/// A state as written in a response, built from the ambient state vector.
pub trait StateJson<const N: usize>: Serialize {
    /// The JSON form of the ambient state `q`.
    fn from_state(q: &SVector<f64, N>) -> Self;
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The knife-edge state `{"x", "heading"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnifeEdgeJson {
    /// The contact point.
    pub x: [f64; 3],
    /// The heading `gamma`.
    pub heading: [f64; 3],
}

impl StateJson<6> for KnifeEdgeJson {
    fn from_state(q: &SVector<f64, 6>) -> Self {
        let s = KnifeEdgeState::from_vector(q);
        Self {
            x: arr(&s.x),
            heading: arr(&s.heading),
        }
    }
}

/// The rolling-disk state `{"x", "heading", "roll_rate", "steer_rate"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RollingDiskJson {
    /// The contact point.
    pub x: [f64; 3],
    /// The heading `gamma`.
    pub heading: [f64; 3],
    /// The rolling rate `omega_r`.
    pub roll_rate: f64,
    /// The steering rate `omega_s`.
    pub steer_rate: f64,
}

impl StateJson<8> for RollingDiskJson {
    fn from_state(q: &SVector<f64, 8>) -> Self {
        let s = RollingDiskState::from_vector(q);
        Self {
            x: arr(&s.x),
            heading: arr(&s.heading),
            roll_rate: s.roll_rate,
            steer_rate: s.steer_rate,
        }
    }
}

/// A tangent frame `{"gamma", "sigma"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameJson {
    /// `gamma`.
    pub gamma: [f64; 3],
    /// `sigma = n x gamma`.
    pub sigma: [f64; 3],
}

/// The rolling-sphere state `{"x", "attitude" (rows), "frame"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RollingSphereJson {
    /// The contact point.
    pub x: [f64; 3],
    /// The attitude `R`, row by row.
    pub attitude: [[f64; 3]; 3],
    /// The transported frame.
    pub frame: FrameJson,
}

impl StateJson<18> for RollingSphereJson {
    fn from_state(q: &SVector<f64, 18>) -> Self {
        let s = RollingSphereState::from_vector(q);
        let r = &s.attitude;
        Self {
            x: arr(&s.x),
            attitude: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
            frame: FrameJson {
                gamma: arr(&s.gamma),
                sigma: arr(&s.sigma),
            },
        }
    }
}
