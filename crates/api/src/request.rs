//! The request of `chaplygin simulate`: which system, on which surface, from which
//! start, under which controls, integrated how (the start and system formats are shared
//! by `plan` and `track`).
//!
//! The request is read in one typed pass per system: `"system"` first (it decides the
//! shape of `"start"` and `"controls"`), then the surface ([`crate::surface`]), then a
//! struct of [`checked`](crate::checked) values with `deny_unknown_fields`, through
//! [`from_value_at`], so that every error names the field (`segments[1].duration`) and
//! the value. What involves several fields (the radius of the right system, `rkmk4`
//! for the ball only, `exact` on a surface with a closed-form flow, the number of
//! samples) is checked after it. The check that the start lies on `Q` needs the
//! concrete surface and is done in [`crate::simulate`].

use crate::checked::{
    Count, Finite, Flag, NonNegative, Positive, Text, Vec3, from_value_at, present,
};
use crate::error::ApiError;
use crate::json::{self, quote, quote_vector};
use crate::state::{
    BallGravityStart, KnifeEdgeDynamicStateJson, KnifeEdgeStateJson, RollingDiskStateJson,
    RollingSphereDynamicStart, RollingSphereStart,
};
use crate::surface;
use chaplygin_geometry::AnySurface;
use chaplygin_integrator::{IntegratorConfig, Method, Segment};
use chaplygin_systems::ball_gravity::DEFAULT_GRAVITY;
use chaplygin_systems::{KnifeEdgeDynamicState, KnifeEdgeState, RollingDiskState, SystemKind};
use nalgebra::{Vector2, Vector3};
use serde::Deserialize;
use serde::de::{
    self, DeserializeOwned, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, Visitor,
};
use serde_json::Value;
use std::fmt;

/// The most trajectory samples a request may ask for (`total duration / sample_dt`).
pub const MAX_SAMPLES: f64 = 1e6;

/// The controls of one rolling-sphere segment.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "SphereControlsJson")]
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
    /// `"knife_edge_dynamic"`: controls `(accel, turn_accel)`.
    KnifeEdgeDynamic {
        /// The start, with its rates.
        start: KnifeEdgeDynamicState,
        /// The schedule.
        segments: Vec<Segment<2>>,
    },
    /// `"rolling_sphere_dynamic"`: controls `(alpha1, alpha2)`.
    RollingSphereDynamic {
        /// The ball radius.
        ball_radius: f64,
        /// The start, with its rates.
        start: RollingSphereDynamicStart,
        /// The schedule.
        segments: Vec<Segment<2>>,
    },
    /// `"ball_gravity"`: controls the torques `(torque1, torque2, torque3)` (none: zero).
    BallGravity {
        /// The ball radius.
        ball_radius: f64,
        /// The mass (default 1).
        mass: f64,
        /// The gravity (default [`DEFAULT_GRAVITY`]).
        gravity: Vector3<f64>,
        /// The start.
        start: BallGravityStart,
        /// The schedule.
        segments: Vec<Segment<3>>,
    },
}

impl SystemSpec {
    /// The system's name.
    pub fn name(&self) -> SystemKind {
        match self {
            Self::KnifeEdge { .. } => SystemKind::KnifeEdge,
            Self::RollingDisk { .. } => SystemKind::RollingDisk,
            Self::RollingSphere { .. } => SystemKind::RollingSphere,
            Self::KnifeEdgeDynamic { .. } => SystemKind::KnifeEdgeDynamic,
            Self::RollingSphereDynamic { .. } => SystemKind::RollingSphereDynamic,
            Self::BallGravity { .. } => SystemKind::BallGravity,
        }
    }

    /// The total duration of the schedule.
    pub fn duration(&self) -> f64 {
        match self {
            Self::KnifeEdge { segments, .. }
            | Self::RollingDisk { segments, .. }
            | Self::KnifeEdgeDynamic { segments, .. }
            | Self::RollingSphereDynamic { segments, .. } => {
                segments.iter().map(|s| s.duration).sum()
            }
            Self::RollingSphere { segments, .. } => segments.iter().map(|s| s.duration).sum(),
            Self::BallGravity { segments, .. } => segments.iter().map(|s| s.duration).sum(),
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
    /// Whether the start is projected onto `Q` before it is checked
    /// (`"project_start": true`; default `false`: a start off `Q` is refused, and the
    /// refusal shows its projection).
    pub project_start: bool,
}

/// The knife edge's controls `{"speed", "turn_rate"}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnifeEdgeControls(pub Vector2<f64>);

/// The rolling disk's controls `{"roll_accel", "steer_accel"}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingDiskControls(pub Vector2<f64>);

/// The controls of the knife edge with dynamic extension `{"accel", "turn_accel"}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnifeEdgeDynamicControls(pub Vector2<f64>);

/// The controls of the rolling sphere with dynamic extension `{"alpha1", "alpha2"}`: the
/// angular accelerations of the rates in the transported frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereDynamicControls(pub Vector2<f64>);

/// The torques of the ball under gravity `{"torque1", "torque2", "torque3"}`: a torque
/// `tau` in space, of which the tangent part `(I - n n^T) tau` acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torques(pub Vector3<f64>);

/// Each system's controls are read by [`named_controls`] under the names
/// [`SystemKind::control_names`] gives, so that a request spells them as the system does.
macro_rules! deserialize_named {
    ($ty:ty, $kind:ident, $names:ident, $vector:ident) => {
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let values = named_controls(d, SystemKind::$kind, &SystemKind::$names)?;
                Ok(Self($vector::from(values)))
            }
        }
    };
}

deserialize_named!(KnifeEdgeControls, KnifeEdge, KNIFE_EDGE_CONTROLS, Vector2);
deserialize_named!(
    RollingDiskControls,
    RollingDisk,
    ROLLING_DISK_CONTROLS,
    Vector2
);
deserialize_named!(
    KnifeEdgeDynamicControls,
    KnifeEdgeDynamic,
    KNIFE_EDGE_DYNAMIC_CONTROLS,
    Vector2
);
deserialize_named!(
    SphereDynamicControls,
    RollingSphereDynamic,
    ROLLING_SPHERE_DYNAMIC_CONTROLS,
    Vector2
);
deserialize_named!(Torques, BallGravity, BALL_GRAVITY_CONTROLS, Vector3);

/// Reads `{"name": number, ..}` with exactly `names`, each a finite number, in any order:
/// an unknown, repeated or missing name is refused as serde's derive would refuse it (an
/// unknown name while the key is read, so that the error's path ends at the key).
fn named_controls<'de, D: Deserializer<'de>, const M: usize>(
    d: D,
    kind: SystemKind,
    names: &'static [&'static str; M],
) -> Result<[f64; M], D::Error> {
    struct Named<const M: usize> {
        kind: SystemKind,
        names: &'static [&'static str; M],
    }
    /// One key: the index of its name in `names`.
    struct Name<const M: usize>(&'static [&'static str; M]);
    impl<'de, const M: usize> DeserializeSeed<'de> for Name<M> {
        type Value = usize;
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
            d.deserialize_identifier(self)
        }
    }
    impl<'de, const M: usize> Visitor<'de> for Name<M> {
        type Value = usize;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a control's name")
        }
        fn visit_str<E: de::Error>(self, key: &str) -> Result<usize, E> {
            self.0
                .iter()
                .position(|name| *name == key)
                .ok_or_else(|| E::unknown_field(key, self.0))
        }
    }
    impl<'de, const M: usize> Visitor<'de> for Named<M> {
        type Value = [f64; M];
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            let names: Vec<String> = self.names.iter().map(|n| format!("\"{n}\"")).collect();
            write!(f, "{} controls {{{}}}", self.kind, names.join(", "))
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut values = [None; M];
            while let Some(index) = map.next_key_seed(Name(self.names))? {
                #[allow(
                    clippy::indexing_slicing,
                    reason = "`Name` returns a position in `names`, which `values` matches"
                )]
                let (name, slot) = (self.names[index], &mut values[index]);
                if slot.is_some() {
                    return Err(de::Error::duplicate_field(name));
                }
                *slot = Some(map.next_value::<Finite>()?.get());
            }
            let mut out = [0.0; M];
            for ((o, v), name) in out.iter_mut().zip(values).zip(self.names) {
                *o = v.ok_or_else(|| de::Error::missing_field(name))?;
            }
            Ok(out)
        }
    }
    d.deserialize_struct(kind.as_str(), names, Named { kind, names })
}

/// The rolling sphere's controls as written: the rates, or an axis and a rate.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "rolling-sphere controls {\"omega1\", \"omega2\"} or {\"axis\", \"rate\"}"
)]
struct SphereControlsJson {
    #[serde(default, deserialize_with = "present")]
    omega1: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    omega2: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    axis: Option<Vec3>,
    #[serde(default, deserialize_with = "present")]
    rate: Option<Finite>,
}

impl TryFrom<SphereControlsJson> for SphereControls {
    type Error = String;

    /// `{"omega1", "omega2"}` or `{"axis", "rate"}`, nothing of the other form.
    fn try_from(c: SphereControlsJson) -> Result<Self, String> {
        let missing = |name: &str| format!("missing field `{name}`");
        if c.axis.is_some() || c.rate.is_some() {
            if let Some(name) = [("omega1", c.omega1), ("omega2", c.omega2)]
                .iter()
                .find_map(|(name, v)| v.map(|_| *name))
            {
                return Err(format!(
                    "`{name}` given with `axis` / `rate`: give either {{\"omega1\", \"omega2\"}} or {{\"axis\", \"rate\"}}"
                ));
            }
            Ok(Self::Axis {
                axis: c.axis.ok_or_else(|| missing("axis"))?.get(),
                rate: c.rate.ok_or_else(|| missing("rate"))?.get(),
            })
        } else {
            Ok(Self::Rates(Vector2::new(
                c.omega1.ok_or_else(|| missing("omega1"))?.get(),
                c.omega2.ok_or_else(|| missing("omega2"))?.get(),
            )))
        }
    }
}

/// One segment as a request writes it: `{"duration", "controls", "label"?}` (the label,
/// which `chaplygin plan` writes, is read and ignored).
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a segment {\"duration\", \"controls\", \"label\"?}"
)]
struct SegmentJson<C> {
    duration: NonNegative,
    controls: C,
    #[serde(default, rename = "label")]
    _label: Option<Text>,
}

/// The `"segments"` array: at least one `(duration, controls)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "Vec<SegmentJson<C>>", bound = "C: Deserialize<'de>")]
pub struct Segments<C>(pub Vec<(f64, C)>);

impl<C> TryFrom<Vec<SegmentJson<C>>> for Segments<C> {
    type Error = &'static str;

    fn try_from(segments: Vec<SegmentJson<C>>) -> Result<Self, Self::Error> {
        if segments.is_empty() {
            return Err("[] is empty: give at least one segment");
        }
        Ok(Self(
            segments
                .into_iter()
                .map(|s| (s.duration.get(), s.controls))
                .collect(),
        ))
    }
}

impl Segments<KnifeEdgeControls> {
    /// As integrator segments.
    pub fn schedule(self) -> Vec<Segment<2>> {
        self.0
            .into_iter()
            .map(|(duration, c)| Segment {
                duration,
                controls: c.0,
            })
            .collect()
    }
}

impl Segments<RollingDiskControls> {
    /// As integrator segments.
    pub fn schedule(self) -> Vec<Segment<2>> {
        self.0
            .into_iter()
            .map(|(duration, c)| Segment {
                duration,
                controls: c.0,
            })
            .collect()
    }
}

impl Segments<KnifeEdgeDynamicControls> {
    /// As integrator segments.
    pub fn schedule(self) -> Vec<Segment<2>> {
        self.0
            .into_iter()
            .map(|(duration, c)| Segment {
                duration,
                controls: c.0,
            })
            .collect()
    }
}

impl Segments<SphereDynamicControls> {
    /// As integrator segments.
    pub fn schedule(self) -> Vec<Segment<2>> {
        self.0
            .into_iter()
            .map(|(duration, c)| Segment {
                duration,
                controls: c.0,
            })
            .collect()
    }
}

impl Segments<Option<Torques>> {
    /// As integrator segments (a segment without controls: no torque).
    pub fn schedule(self) -> Vec<Segment<3>> {
        self.0
            .into_iter()
            .map(|(duration, c)| Segment {
                duration,
                controls: c.map_or_else(Vector3::zeros, |t| t.0),
            })
            .collect()
    }
}

impl Segments<SphereControls> {
    /// As the ball's segments.
    pub fn schedule(self) -> Vec<SphereSegment> {
        self.0
            .into_iter()
            .map(|(duration, controls)| SphereSegment { duration, controls })
            .collect()
    }
}

/// The `"integrator"` object as written.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an integrator {\"method\"?, \"rtol\"?, \"atol\"?, \"dt\"?, \"project\"?, \"max_steps\"?}"
)]
pub(crate) struct IntegratorJson {
    #[serde(default)]
    method: Option<MethodName>,
    #[serde(default)]
    rtol: Option<Positive>,
    #[serde(default)]
    atol: Option<Positive>,
    #[serde(default)]
    dt: Option<Positive>,
    #[serde(default)]
    project: Option<Flag>,
    #[serde(default)]
    max_steps: Option<Count>,
}

/// A `simulate` request as written, for a system with state `Start` and controls `C`
/// (`"system"` and `"surface"` are read before it, the systems' parameters checked by
/// [`check_parameters`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a request object")]
struct Body<Start, C> {
    #[serde(rename = "system")]
    _system: IgnoredAny,
    #[serde(rename = "surface")]
    _surface: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    disk_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    ball_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    mass: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    gravity: Option<Vec3>,
    start: Start,
    segments: Segments<C>,
    #[serde(default)]
    sample_dt: Option<Positive>,
    #[serde(default)]
    integrator: Option<IntegratorJson>,
    #[serde(default)]
    project_start: Option<Flag>,
}

/// The top-level fields of a `simulate` request: read first, so that a misspelt or a
/// missing field is what is reported, before the values of the others.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a request object")]
struct Fields {
    #[serde(rename = "system")]
    _system: IgnoredAny,
    #[serde(rename = "surface")]
    _surface: IgnoredAny,
    #[serde(default, rename = "disk_radius")]
    _disk_radius: Option<IgnoredAny>,
    #[serde(default, rename = "ball_radius")]
    _ball_radius: Option<IgnoredAny>,
    #[serde(default, rename = "mass")]
    _mass: Option<IgnoredAny>,
    #[serde(default, rename = "gravity")]
    _gravity: Option<IgnoredAny>,
    #[serde(rename = "start")]
    _start: IgnoredAny,
    #[serde(rename = "segments")]
    _segments: IgnoredAny,
    #[serde(default, rename = "sample_dt")]
    _sample_dt: Option<IgnoredAny>,
    #[serde(default, rename = "integrator")]
    _integrator: Option<IgnoredAny>,
    #[serde(default, rename = "project_start")]
    _project_start: Option<IgnoredAny>,
}

/// What every request is checked for first: a JSON object whose `"system"`, if given,
/// is known (an unknown system is the first thing to report).
fn check_object_and_system(value: &Value) -> Result<Option<SystemKind>, ApiError> {
    if !value.is_object() {
        return Err(ApiError::invalid(
            "request",
            format!("expected a JSON object, got {}", quote(value)),
        ));
    }
    value
        .get("system")
        .map(|system| from_value_at::<SystemKind>(system.clone(), "system"))
        .transpose()
}

/// The systems' own parameters: each name, the systems it applies to, and whether they
/// need it.
const PARAMETERS: [(&str, &[SystemKind], bool); 4] = [
    ("disk_radius", &[SystemKind::RollingDisk], true),
    (
        "ball_radius",
        &[
            SystemKind::RollingSphere,
            SystemKind::RollingSphereDynamic,
            SystemKind::BallGravity,
        ],
        true,
    ),
    ("mass", &[SystemKind::BallGravity], false),
    ("gravity", &[SystemKind::BallGravity], false),
];

/// Checks that each of the systems' parameters ([`PARAMETERS`]: `disk_radius`,
/// `ball_radius`, `mass`, `gravity`) is given only for a system it applies to, and, if
/// required, given.
fn check_parameters(value: &Value, system: SystemKind) -> Result<(), ApiError> {
    for (name, owners, required) in PARAMETERS {
        match (value.get(name), owners.contains(&system)) {
            (None, true) if required => {
                return Err(ApiError::invalid(
                    name,
                    format!("missing (required for {})", system.as_str()),
                ));
            }
            (Some(v), false) => {
                let names: Vec<&str> = owners.iter().map(|o| o.as_str()).collect();
                return Err(ApiError::invalid(
                    name,
                    format!(
                        "{} given, but it applies to {} only, not {}",
                        quote(v),
                        names.join(", "),
                        system.as_str()
                    ),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The radius a checked request has for its system (see [`check_parameters`]).
pub(crate) fn radius(value: Option<Positive>, name: &str) -> Result<f64, ApiError> {
    value
        .map(Positive::get)
        .ok_or_else(|| ApiError::invalid(name, "missing"))
}

/// The `"system"` of a request: it must be given.
fn system_of(value: &Value) -> Result<SystemKind, ApiError> {
    check_object_and_system(value)?
        .ok_or_else(|| ApiError::invalid("request", "missing field `system`"))
}

/// What a request of every command reads first: its top-level fields `F` (a misspelt or
/// missing one is reported before any value), its `"system"`, its surface, and whether
/// the systems' parameters (`disk_radius`, `ball_radius`, `mass`, `gravity`) belong to
/// the system.
pub(crate) fn head<F: DeserializeOwned>(
    value: &Value,
) -> Result<(SystemKind, AnySurface), ApiError> {
    check_object_and_system(value)?;
    from_value_at::<F>(value.clone(), "")?;
    let system = system_of(value)?;
    let surface = surface::from_json(
        value
            .get("surface")
            .cloned()
            .ok_or_else(|| ApiError::invalid("request", "missing field `surface`"))?,
        "surface",
    )?;
    check_parameters(value, system)?;
    Ok((system, surface))
}

/// The `"segments"` of a request (or of a plan's response) for the controls `C`.
pub fn segments<C: DeserializeOwned>(value: Value) -> Result<Segments<C>, ApiError> {
    from_value_at(value, "segments")
}

/// The `"integrator"` object (default: DOP853 at `1e-12` with projection); `rkmk4` is
/// refused for systems other than `rolling_sphere`, `exact` for `ball_gravity` (which has
/// no closed-form flow).
pub(crate) fn integrator(
    raw: Option<IntegratorJson>,
    system: SystemKind,
) -> Result<IntegratorSpec, ApiError> {
    let Some(raw) = raw else {
        return Ok(IntegratorSpec::default());
    };
    let method = raw.method.unwrap_or(MethodName::Dop853);
    let mut config = IntegratorConfig::default();
    if let Some(v) = raw.rtol {
        config.rtol = v.get();
    }
    if let Some(v) = raw.atol {
        config.atol = v.get();
    }
    if let Some(v) = raw.project {
        config.project = v.0;
    }
    if let Some(v) = raw.max_steps {
        config.max_steps = v.get();
    }
    let dt = raw.dt.map_or(IntegratorSpec::DEFAULT_DT, Positive::get);
    config.method = match method {
        MethodName::Dop853 => Method::Dop853,
        MethodName::Exact if system == SystemKind::BallGravity => {
            return Err(ApiError::invalid(
                "integrator.method",
                "\"exact\": ball_gravity has no closed-form flow; give \"dop853\" (default), \"dopri5\" or \"rk4\"",
            ));
        }
        MethodName::Exact => Method::Exact,
        MethodName::Dopri5 => Method::Dopri5,
        MethodName::Rk4 => Method::Rk4 { dt },
        MethodName::Rkmk4 => {
            if system != SystemKind::RollingSphere {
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
    Ok(IntegratorSpec { method, config })
}

impl Request {
    /// Parses and validates a request from JSON text.
    pub fn from_json_text(text: &str) -> Result<Self, ApiError> {
        Self::from_value(json::parse_text(text)?)
    }

    /// Parses and validates a request from a JSON value.
    pub fn from_value(value: Value) -> Result<Self, ApiError> {
        let (system, surface) = head::<Fields>(&value)?;
        let (spec, sample_dt, raw_integrator, project_start) = match system {
            SystemKind::KnifeEdge => {
                let b: Body<KnifeEdgeStateJson, KnifeEdgeControls> = from_value_at(value, "")?;
                let spec = SystemSpec::KnifeEdge {
                    start: b.start.into(),
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
            SystemKind::RollingDisk => {
                let b: Body<RollingDiskStateJson, RollingDiskControls> = from_value_at(value, "")?;
                let spec = SystemSpec::RollingDisk {
                    disk_radius: radius(b.disk_radius, "disk_radius")?,
                    start: b.start.into(),
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
            SystemKind::RollingSphere => {
                let b: Body<RollingSphereStart, SphereControls> = from_value_at(value, "")?;
                let spec = SystemSpec::RollingSphere {
                    ball_radius: radius(b.ball_radius, "ball_radius")?,
                    start: b.start,
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
            SystemKind::KnifeEdgeDynamic => {
                let b: Body<KnifeEdgeDynamicStateJson, KnifeEdgeDynamicControls> =
                    from_value_at(value, "")?;
                let spec = SystemSpec::KnifeEdgeDynamic {
                    start: b.start.into(),
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
            SystemKind::RollingSphereDynamic => {
                let b: Body<RollingSphereDynamicStart, SphereDynamicControls> =
                    from_value_at(value, "")?;
                let spec = SystemSpec::RollingSphereDynamic {
                    ball_radius: radius(b.ball_radius, "ball_radius")?,
                    start: b.start,
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
            SystemKind::BallGravity => {
                let b: Body<BallGravityStart, Option<Torques>> = from_value_at(value, "")?;
                let spec = SystemSpec::BallGravity {
                    ball_radius: radius(b.ball_radius, "ball_radius")?,
                    mass: b.mass.map_or(1.0, Positive::get),
                    gravity: b
                        .gravity
                        .map_or(Vector3::from(DEFAULT_GRAVITY), |g| g.get()),
                    start: b.start,
                    segments: b.segments.schedule(),
                };
                (spec, b.sample_dt, b.integrator, b.project_start)
            }
        };
        let integrator = integrator(raw_integrator, system)?;
        if integrator.method == MethodName::Exact && !surface::has_closed_form(&surface) {
            return Err(ApiError::invalid(
                "integrator.method",
                format!(
                    "\"exact\" needs a closed-form flow, which exists on the plane and the sphere only, not on the {}",
                    surface.name()
                ),
            ));
        }
        let total = spec.duration();
        if !total.is_finite() {
            return Err(ApiError::invalid(
                "segments",
                format!("the total duration {} is not finite", json::num(total)),
            ));
        }
        let sample_dt = match sample_dt.map(Positive::get) {
            None => None,
            Some(dt) => {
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
            project_start: project_start.is_some_and(|f| f.0),
        })
    }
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
