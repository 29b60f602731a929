//! The state formats of the three systems, read from a request's `"start"` and written
//! in the response, and the check that a start lies on its configuration manifold `Q`.
//!
//! | system | JSON state |
//! | --- | --- |
//! | `knife_edge` | `{"x": [..], "heading": [..]}` |
//! | `rolling_disk` | `{"x": [..], "heading": [..], "roll_rate": w_r, "steer_rate": w_s}` |
//! | `rolling_sphere` | `{"x": [..], "attitude": [[R11, R12, R13], [..], [..]], "frame": {"gamma": [..], "sigma": [..]}}` |
//! | `knife_edge_dynamic` | `{"x": [..], "heading": [..], "speed": V, "turn_rate": omega}` |
//! | `rolling_sphere_dynamic` | the `rolling_sphere` state and `"omega1": w1, "omega2": w2` |
//! | `ball_gravity` | `{"x": [..], "attitude": [..], "angular_velocity": [..]}` |
//!
//! A `ball_gravity` start may give, instead of `"angular_velocity"` (the ball's `Omega` in
//! space), `"velocity"` (of the contact point, tangent at `x`) and optionally `"spin"`
//! (`Omega . n`, default 0): `Omega = S(n) (I + r N) velocity / r + spin n`
//! ([`BallGravity::state`]).
//!
//! The attitude is written row by row; a start may give it instead as
//! `{"quaternion_wxyz": [w, x, y, z]}` (normalised) or `{"axis_angle": [..]}` (the
//! rotation vector). `"frame"` is optional in a start (default: [`default_frame`]) and
//! always present in a response.

use crate::checked::{Finite, Rows3, Vec3, present};
use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::{Surface, so3};
use chaplygin_systems::{
    BallGravity, BallGravityState, ConfigurationManifold, Constraint, KnifeEdge, KnifeEdgeDynamic,
    KnifeEdgeDynamicState, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere,
    RollingSphereDynamic, RollingSphereDynamicState, RollingSphereState, SystemError,
    default_frame,
};
use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion, Vector3};
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;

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

/// A state of the knife edge with dynamic extension
/// `{"x", "heading", "speed", "turn_rate"}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a knife-edge state with rates {\"x\", \"heading\", \"speed\", \"turn_rate\"}"
)]
pub(crate) struct KnifeEdgeDynamicStateJson {
    x: Vec3,
    heading: Vec3,
    speed: Finite,
    turn_rate: Finite,
}

impl From<KnifeEdgeDynamicStateJson> for KnifeEdgeDynamicState {
    fn from(s: KnifeEdgeDynamicStateJson) -> Self {
        Self {
            x: s.x.get(),
            heading: s.heading.get(),
            speed: s.speed.get(),
            turn_rate: s.turn_rate.get(),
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

/// An attitude as a start writes it: the rows of `R`; `{"quaternion_wxyz": [w, x, y, z]}`,
/// a quaternion with its scalar first, normalised (as SciPy's `Rotation.from_quat`
/// does; the zero quaternion is refused); or `{"axis_angle": [v1, v2, v3]}`, the
/// rotation vector `v = theta a` (unit axis `a`, angle `theta` in radians),
/// `R = exp(S(v))` ([`so3::exp`]).
struct AttitudeJson(Matrix3<f64>);

/// The two object forms of [`AttitudeJson`].
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an attitude {\"quaternion_wxyz\": [w, x, y, z]} or {\"axis_angle\": [v1, v2, v3]}"
)]
struct AttitudeForm {
    #[serde(default, deserialize_with = "present")]
    quaternion_wxyz: Option<[Finite; 4]>,
    #[serde(default, deserialize_with = "present")]
    axis_angle: Option<Vec3>,
}

impl AttitudeForm {
    fn matrix(self) -> Result<Matrix3<f64>, String> {
        match (self.quaternion_wxyz, self.axis_angle) {
            (Some(q), None) => {
                let [w, x, y, z] = q.map(Finite::get);
                // Scaled by its largest entry first, so that no square overflows.
                let largest = [w, x, y, z].iter().fold(0.0_f64, |m, c| m.max(c.abs()));
                if largest == 0.0 {
                    return Err(
                        "[0, 0, 0, 0] is not a rotation: its norm is 0 (give a unit quaternion w, x, y, z)"
                            .to_owned(),
                    );
                }
                let q = Quaternion::new(w, x, y, z) / largest;
                Ok(UnitQuaternion::new_normalize(q)
                    .to_rotation_matrix()
                    .into_inner())
            }
            (None, Some(v)) => Ok(so3::exp(&v.get())),
            (Some(_), Some(_)) => {
                Err("give one of `quaternion_wxyz` and `axis_angle`, not both".to_owned())
            }
            (None, None) => Err(
                "{} gives no attitude: give {\"quaternion_wxyz\": [w, x, y, z]} or {\"axis_angle\": [v1, v2, v3]}"
                    .to_owned(),
            ),
        }
    }
}

impl<'de> Deserialize<'de> for AttitudeJson {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Form;
        impl<'de> Visitor<'de> for Form {
            type Value = AttitudeJson;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "an attitude: 3 rows of 3 numbers, {\"quaternion_wxyz\": [w, x, y, z]} or {\"axis_angle\": [v1, v2, v3]}",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<AttitudeJson, A::Error> {
                Rows3::deserialize(SeqAccessDeserializer::new(seq)).map(|r| AttitudeJson(r.get()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AttitudeJson, A::Error> {
                AttitudeForm::deserialize(MapAccessDeserializer::new(map))?
                    .matrix()
                    .map(AttitudeJson)
                    .map_err(de::Error::custom)
            }
        }
        d.deserialize_any(Form)
    }
}

/// A rolling-sphere state `{"x", "attitude", "frame"?}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a rolling-sphere state {\"x\", \"attitude\", \"frame\"?}"
)]
struct RollingSphereStateJson {
    x: Vec3,
    attitude: AttitudeJson,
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
            attitude: s.attitude.0,
            frame: s.frame.map(|f| (f.gamma.get(), f.sigma.get())),
        }
    }
}

/// A state of the rolling sphere with dynamic extension
/// `{"x", "attitude", "frame"?, "omega1", "omega2"}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a rolling-sphere state with rates {\"x\", \"attitude\", \"frame\"?, \"omega1\", \"omega2\"}"
)]
struct RollingSphereDynamicStateJson {
    x: Vec3,
    attitude: AttitudeJson,
    #[serde(default)]
    frame: Option<FrameStartJson>,
    omega1: Finite,
    omega2: Finite,
}

/// A start of the rolling sphere with dynamic extension: the ball's start and its rates.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(from = "RollingSphereDynamicStateJson")]
pub struct RollingSphereDynamicStart {
    /// The contact point, attitude and frame (if given).
    pub ball: RollingSphereStart,
    /// The rolling rate `omega1` about `gamma`.
    pub omega1: f64,
    /// The rolling rate `omega2` about `sigma`.
    pub omega2: f64,
}

impl From<RollingSphereDynamicStateJson> for RollingSphereDynamicStart {
    fn from(s: RollingSphereDynamicStateJson) -> Self {
        Self {
            ball: RollingSphereStart {
                x: s.x.get(),
                attitude: s.attitude.0,
                frame: s.frame.map(|f| (f.gamma.get(), f.sigma.get())),
            },
            omega1: s.omega1.get(),
            omega2: s.omega2.get(),
        }
    }
}

impl RollingSphereDynamicStart {
    /// The typed state, the frame (when none is given) the [`default_frame`] of the normal
    /// `n` at `x`.
    pub fn state(&self, n: &Vector3<f64>) -> RollingSphereDynamicState {
        let (gamma, sigma) = self.ball.frame.unwrap_or_else(|| default_frame(n));
        RollingSphereDynamicState {
            x: self.ball.x,
            attitude: self.ball.attitude,
            gamma,
            sigma,
            omega1: self.omega1,
            omega2: self.omega2,
        }
    }
}

/// A `ball_gravity` start as written: the pose, and the motion as `"angular_velocity"` or
/// as `"velocity"` with an optional `"spin"`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a ball_gravity state {\"x\", \"attitude\", \"velocity\", \"spin\"?} or {\"x\", \"attitude\", \"angular_velocity\"}"
)]
struct BallGravityStartJson {
    x: Vec3,
    attitude: AttitudeJson,
    #[serde(default, deserialize_with = "present")]
    velocity: Option<Vec3>,
    #[serde(default, deserialize_with = "present")]
    spin: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    angular_velocity: Option<Vec3>,
}

/// How a `ball_gravity` start gives the ball's motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BallMotion {
    /// `"velocity"` of the contact point (tangent at `x`) and `"spin"` about the normal.
    Contact {
        /// The contact velocity.
        velocity: Vector3<f64>,
        /// `Omega . n` (0 when not given).
        spin: f64,
    },
    /// `"angular_velocity"`: `Omega` in space.
    Angular(Vector3<f64>),
}

/// A `ball_gravity` start (not yet checked against `Q`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "BallGravityStartJson")]
pub struct BallGravityStart {
    /// The contact point.
    pub x: Vector3<f64>,
    /// The attitude `R`.
    pub attitude: Matrix3<f64>,
    /// The motion.
    pub motion: BallMotion,
}

impl TryFrom<BallGravityStartJson> for BallGravityStart {
    type Error = String;

    fn try_from(s: BallGravityStartJson) -> Result<Self, String> {
        let motion = match (s.velocity, s.spin, s.angular_velocity) {
            (Some(v), spin, None) => BallMotion::Contact {
                velocity: v.get(),
                spin: spin.map_or(0.0, Finite::get),
            },
            (None, None, Some(w)) => BallMotion::Angular(w.get()),
            (None, Some(_), None) => {
                return Err(
                    "`spin` given without `velocity`: give {\"velocity\", \"spin\"?} or {\"angular_velocity\"}"
                        .to_owned(),
                );
            }
            (None, None, None) => {
                return Err(
                    "missing field `velocity` (the contact point's, tangent at x; or give `angular_velocity`)"
                        .to_owned(),
                );
            }
            (_, _, Some(_)) => {
                return Err(
                    "`angular_velocity` given with `velocity` / `spin`: give {\"velocity\", \"spin\"?} or {\"angular_velocity\"}"
                        .to_owned(),
                );
            }
        };
        Ok(Self {
            x: s.x.get(),
            attitude: s.attitude.0,
            motion,
        })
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

/// Checks that `normal(x)` is a finite, non-zero vector, i.e. that `grad phi` does not
/// vanish at `x`. Closed-form normals are unit only on the surface (the sphere's is
/// `x / R`), so a point off the surface passes here and is refused, with its projection,
/// by the check against `Q`.
fn regular_at<M: Surface>(surface: &M, x: &Vector3<f64>, field: &str) -> Result<(), ApiError> {
    let n = surface.normal(x);
    if n.iter().all(|c| c.is_finite()) && n.norm() > 0.0 {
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

/// How a start that may lie off `Q` is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnQ {
    /// Checked to [`START_TOLERANCE`]. A refusal shows the start projected onto `Q`
    /// ([`ConfigurationManifold::project`]) and, if the request has one, the field that
    /// starts there instead (`"project_start": true`).
    Check {
        /// The request's option that projects the start, as it is written.
        projects: Option<&'static str>,
    },
    /// Projected onto `Q` first, then checked (the projection of a point far from `Q`
    /// may fail or land on another sheet; the check and `regular_at` still apply).
    Project,
}

impl OnQ {
    /// Checked, with no option in the request that would project it.
    pub const CHECK: Self = Self::Check { projects: None };
}

/// `q` projected onto `Q` when `on_q` says so, a failed projection named after `field`.
fn taken_onto_q<Sys: ConfigurationManifold<N>, const N: usize>(
    system: &Sys,
    q: SVector<f64, N>,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, N>, ApiError> {
    match on_q {
        OnQ::Check { .. } => Ok(q),
        OnQ::Project => system
            .project(&q)
            .map_err(|e| ApiError::invalid(field, format!("cannot be projected onto Q: {e}"))),
    }
}

/// `error` (a start refused as off `Q`) with the start projected onto `Q` written as its
/// JSON `S`, and the request's option that would start there.
fn with_projection<Sys, S, const N: usize>(
    error: ApiError,
    system: &Sys,
    q: &SVector<f64, N>,
    on_q: OnQ,
) -> ApiError
where
    Sys: ConfigurationManifold<N>,
    S: StateJson<N>,
{
    let (ApiError::Invalid { field, message }, OnQ::Check { projects }) = (&error, on_q) else {
        return error;
    };
    let Some(projected) = system
        .project(q)
        .ok()
        .filter(|p| system.check(p, START_TOLERANCE).is_ok())
        .and_then(|p| serde_json::to_string(&S::from_state(&p)).ok())
    else {
        return error;
    };
    let option = projects.map_or_else(String::new, |o| format!("; {o} starts there"));
    ApiError::invalid(
        field.clone(),
        format!("{message}; projected onto Q it is {projected}{option}"),
    )
}

/// `q` (a start with contact point `x` and heading `heading`) taken onto `Q` as `on_q`
/// says and checked to [`START_TOLERANCE`], failures named after `field`'s parts.
fn heading_start<Sys, S, M, const N: usize>(
    system: &Sys,
    surface: &M,
    q: SVector<f64, N>,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, N>, ApiError>
where
    Sys: ConfigurationManifold<N>,
    S: StateJson<N>,
    M: Surface,
{
    let q = taken_onto_q(system, q, on_q, field)?;
    // Both heading states begin with `(x, gamma)`.
    let (x, heading): (Vector3<f64>, Vector3<f64>) =
        (q.fixed_rows::<3>(0).into(), q.fixed_rows::<3>(3).into());
    system.check(&q, START_TOLERANCE).map_err(|e| {
        let error = off_manifold(e, field, |part| match part {
            "x" => (format!("{field}.x"), quote_vector(&x)),
            _ => (format!("{field}.heading"), quote_vector(&heading)),
        });
        with_projection::<Sys, S, N>(error, system, &q, on_q)
    })?;
    regular_at(surface, &x, field)?;
    Ok(q)
}

/// The ambient state of a knife-edge start at `field`, taken onto `Q` as `on_q` says and
/// checked to lie on `Q` to [`START_TOLERANCE`].
pub fn knife_edge_start<M: Surface>(
    system: &KnifeEdge<M>,
    start: &KnifeEdgeState,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 6>, ApiError> {
    heading_start::<_, KnifeEdgeJson, _, 6>(
        system,
        system.surface(),
        start.to_vector(),
        on_q,
        field,
    )
}

/// The ambient state of a rolling-disk start at `field`, taken onto `Q` as `on_q` says
/// and checked to lie on `Q`.
pub fn rolling_disk_start<M: Surface>(
    system: &RollingDisk<M>,
    start: &RollingDiskState,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 8>, ApiError> {
    heading_start::<_, RollingDiskJson, _, 8>(
        system,
        system.surface(),
        start.to_vector(),
        on_q,
        field,
    )
}

/// The ambient state of a rolling-sphere start at `field` (with the default frame if
/// none is given), taken onto `Q` as `on_q` says and checked to lie on `Q` (the systems'
/// frame residual includes right-handedness, `gamma x sigma = n(x)`). Projected, a
/// start without a frame gets the default frame at the projected contact point.
pub fn rolling_sphere_start<M: Surface>(
    system: &RollingSphere<M>,
    start: &RollingSphereStart,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 18>, ApiError> {
    framed_start::<_, RollingSphereJson, _, 18>(
        system,
        system.surface(),
        start,
        on_q,
        field,
        &|s| s.to_vector(),
        &RollingSphereState::from_vector,
    )
}

/// The ambient state of a start of the rolling sphere with dynamic extension at
/// `field`: the ball's start as [`rolling_sphere_start`] takes it, with its rates.
pub fn rolling_sphere_dynamic_start<M: Surface>(
    system: &RollingSphereDynamic<M>,
    start: &RollingSphereDynamicStart,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 20>, ApiError> {
    let with_rates = |s: &RollingSphereState| {
        RollingSphereDynamicState {
            x: s.x,
            attitude: s.attitude,
            gamma: s.gamma,
            sigma: s.sigma,
            omega1: start.omega1,
            omega2: start.omega2,
        }
        .to_vector()
    };
    framed_start::<_, RollingSphereDynamicJson, _, 20>(
        system,
        system.surface(),
        &start.ball,
        on_q,
        field,
        &with_rates,
        &|z| RollingSphereDynamicState::from_vector(z).kinematic(),
    )
}

/// A framed ball's start in the ambient state of `system`: `extend` makes it from the
/// ball's state, `ball` reads the ball's state back.
fn framed_start<Sys, S, M, const N: usize>(
    system: &Sys,
    surface: &M,
    start: &RollingSphereStart,
    on_q: OnQ,
    field: &str,
    extend: &dyn Fn(&RollingSphereState) -> SVector<f64, N>,
    ball: &dyn Fn(&SVector<f64, N>) -> RollingSphereState,
) -> Result<SVector<f64, N>, ApiError>
where
    Sys: ConfigurationManifold<N>,
    S: StateJson<N>,
    M: Surface,
{
    let frame_at = |x: &Vector3<f64>| {
        start
            .frame
            .unwrap_or_else(|| default_frame(&surface.normal(x)))
    };
    let (gamma, sigma) = frame_at(&start.x);
    let given = RollingSphereState {
        x: start.x,
        attitude: start.attitude,
        gamma,
        sigma,
    };
    let mut state = ball(&taken_onto_q(system, extend(&given), on_q, field)?);
    if on_q == OnQ::Project && start.frame.is_none() {
        (state.gamma, state.sigma) = frame_at(&state.x);
    }
    regular_at(surface, &state.x, field)?;
    let q = extend(&state);
    let frame_value = || {
        format!(
            "{{\"gamma\": {}, \"sigma\": {}}}",
            quote_vector(&state.gamma),
            quote_vector(&state.sigma)
        )
    };
    system.check(&q, START_TOLERANCE).map_err(|e| {
        let error = off_manifold(e, field, |part| match part {
            "x" => (format!("{field}.x"), quote_vector(&state.x)),
            "attitude" => (format!("{field}.attitude"), quote_rows(&state.attitude)),
            _ => (format!("{field}.frame"), frame_value()),
        });
        with_projection::<_, S, N>(error, system, &q, on_q)
    })?;
    Ok(q)
}

/// The ambient state of a start of the knife edge with dynamic extension at `field`,
/// taken onto `Q` as `on_q` says and checked to lie on `Q` (the rates are free).
pub fn knife_edge_dynamic_start<M: Surface>(
    system: &KnifeEdgeDynamic<M>,
    start: &KnifeEdgeDynamicState,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 8>, ApiError> {
    heading_start::<_, KnifeEdgeDynamicJson, _, 8>(
        system,
        system.surface(),
        start.to_vector(),
        on_q,
        field,
    )
}

/// The ambient state `(x, R, Omega)` of a `ball_gravity` start at `field`: the pose taken
/// onto `Q` as `on_q` says and checked as the ball's; a contact velocity checked tangent
/// at `x` to [`START_TOLERANCE`] relative to its length (projected onto `T_x M` with
/// [`OnQ::Project`]) and turned into `Omega` by [`BallGravity::state`].
pub fn ball_gravity_start<M: Surface>(
    system: &BallGravity<M>,
    start: &BallGravityStart,
    on_q: OnQ,
    field: &str,
) -> Result<SVector<f64, 15>, ApiError> {
    let surface = system.surface();
    let omega =
        |x: &Vector3<f64>, attitude: &Matrix3<f64>, velocity: &Vector3<f64>| match start.motion {
            BallMotion::Angular(w) => w,
            BallMotion::Contact { spin, .. } => {
                system.state(*x, *attitude, velocity, spin).angular_velocity
            }
        };
    let given_velocity = match start.motion {
        BallMotion::Contact { velocity, .. } => velocity,
        BallMotion::Angular(_) => Vector3::zeros(),
    };
    let given = BallGravityState {
        x: start.x,
        attitude: start.attitude,
        angular_velocity: omega(&start.x, &start.attitude, &given_velocity),
    };
    let q = taken_onto_q(system, given.to_vector(), on_q, field)?;
    let pose = BallGravityState::from_vector(&q);
    regular_at(surface, &pose.x, field)?;
    system.check(&q, START_TOLERANCE).map_err(|e| {
        let error = off_manifold(e, field, |part| match part {
            "attitude" => (format!("{field}.attitude"), quote_rows(&pose.attitude)),
            _ => (format!("{field}.x"), quote_vector(&pose.x)),
        });
        with_projection::<_, BallGravityJson, 15>(error, system, &q, on_q)
    })?;
    let BallMotion::Contact { velocity, .. } = start.motion else {
        return Ok(q);
    };
    let n = surface.normal(&pose.x);
    let tangent = velocity - n * n.dot(&velocity);
    let defect = n.dot(&velocity).abs();
    if on_q == (OnQ::Project) || json::at_most(defect, START_TOLERANCE * velocity.norm()) {
        let state = BallGravityState {
            angular_velocity: omega(&pose.x, &pose.attitude, &tangent),
            ..pose
        };
        return Ok(state.to_vector());
    }
    let option = match on_q {
        OnQ::Check {
            projects: Some(o), ..
        } => format!("; {o} starts there"),
        _ => String::new(),
    };
    Err(ApiError::invalid(
        format!("{field}.velocity"),
        format!(
            "{} is not tangent at x = {} (normal {}): |n . velocity| = {} > tolerance {} |velocity|; projected onto T_x M it is {}{option}",
            quote_vector(&velocity),
            quote_vector(&pose.x),
            quote_vector(&n),
            json::num(defect),
            json::num(START_TOLERANCE),
            quote_vector(&tangent)
        ),
    ))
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

/// The state of the knife edge with dynamic extension
/// `{"x", "heading", "speed", "turn_rate"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnifeEdgeDynamicJson {
    /// The contact point.
    pub x: [f64; 3],
    /// The heading `gamma`.
    pub heading: [f64; 3],
    /// The speed `V`.
    pub speed: f64,
    /// The turn rate `omega`.
    pub turn_rate: f64,
}

impl StateJson<8> for KnifeEdgeDynamicJson {
    fn from_state(q: &SVector<f64, 8>) -> Self {
        let s = KnifeEdgeDynamicState::from_vector(q);
        Self {
            x: arr(&s.x),
            heading: arr(&s.heading),
            speed: s.speed,
            turn_rate: s.turn_rate,
        }
    }
}

/// The state of the rolling sphere with dynamic extension: the rolling-sphere state and
/// `"omega1"`, `"omega2"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RollingSphereDynamicJson {
    /// The contact point, attitude and frame.
    #[serde(flatten)]
    pub ball: RollingSphereJson,
    /// The rolling rate `omega1` about `gamma`.
    pub omega1: f64,
    /// The rolling rate `omega2` about `sigma`.
    pub omega2: f64,
}

impl StateJson<20> for RollingSphereDynamicJson {
    fn from_state(q: &SVector<f64, 20>) -> Self {
        let s = RollingSphereDynamicState::from_vector(q);
        Self {
            ball: RollingSphereJson::from_state(&s.kinematic().to_vector()),
            omega1: s.omega1,
            omega2: s.omega2,
        }
    }
}

/// The state of the ball under gravity `{"x", "attitude" (rows), "angular_velocity"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BallGravityJson {
    /// The contact point.
    pub x: [f64; 3],
    /// The attitude `R`, row by row.
    pub attitude: [[f64; 3]; 3],
    /// The ball's angular velocity `Omega` in space.
    pub angular_velocity: [f64; 3],
}

impl StateJson<15> for BallGravityJson {
    fn from_state(q: &SVector<f64, 15>) -> Self {
        let s = BallGravityState::from_vector(q);
        let r = &s.attitude;
        Self {
            x: arr(&s.x),
            attitude: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
            angular_velocity: arr(&s.angular_velocity),
        }
    }
}
