//! `chaplygin plan`: read a planning request (the `simulate` system, surface and state
//! formats plus a goal and a timing), check the start and the goal against `Q`, plan
//! with [`chaplygin_planners::any`] (which also verifies the plan by integration) and
//! build the typed response.
//!
//! Every failure is a one-line [`ApiError`] naming the request field: the shape of the
//! request is checked here (unknown fields, missing timing, a state of the wrong
//! system), the start and goal against `Q` with the checks of `simulate`
//! ([`crate::state`]), and every [`PlanError`] is mapped onto the field it concerns.
//! The response is checked for non-finite numbers before it is printed.

use crate::checked::{Finite, Flag, Positive, from_value_at, present};
use crate::error::ApiError;
use crate::json::{self, quote};
use crate::request as sim;
use crate::simulate;
use crate::state::{
    self, FrameJson, KnifeEdgeDynamicJson, KnifeEdgeDynamicStateJson, KnifeEdgeJson,
    KnifeEdgeStateJson, OnQ, RollingDiskJson, RollingDiskStateJson, RollingSphereDynamicJson,
    RollingSphereDynamicStart, RollingSphereJson, RollingSphereStart,
};
use chaplygin_geometry::{AnySurface, Surface, SurfaceVisitor};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::dynamic::{BallDynamicControls, KnifeEdgeDynamicControls};
use chaplygin_planners::{
    BallControls, DiskControls, GeneralOptions, GeodesicError, KnifeEdgeControls, Plan, PlanError,
    PlanOptions, RulingFamily, Timing, VerifyMode,
};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeDynamic, KnifeEdgeDynamicState, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereDynamic, RollingSphereDynamicState,
    RollingSphereState, SystemError, SystemKind, default_frame,
};
use nalgebra::{Matrix3, Vector3};
use serde::de::{self, Deserializer, IgnoredAny};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The request and response format of `plan`, as the command line's help shows it.
pub const FORMAT: &str = "\
Plans a motion from \"start\" to \"goal\", integrates the plan and prints the segments,
the waypoints, the state reached and its error. Planners: the dissertation's (corrected,
see docs/planners.md) where it has one, otherwise the geodesic planner, which plans on
any surface (turn, geodesic, turn for the knife edge and the disk; eleven rolls with
solved rates for the ball).

--plot FILE: also draw the plan, integrated, into FILE (SVG, or PNG if it ends in .png):
the figure of `chaplygin simulate --plot`, with the goal marked.
--simulate-request: print, instead of the plan, the `simulate` request that replays it
(system, surface and radius as given, the start planned from, the segments):
`chaplygin plan R.json --simulate-request | chaplygin simulate -`.

Request (JSON object; unknown fields are refused):
  \"system\", \"surface\", \"disk_radius\" / \"ball_radius\", \"start\": as for `chaplygin simulate`,
              any surface, including {\"type\": \"implicit\", \"phi\": \"x1^2/4 + x2^2 + x3^2 - 1\"}
              dissertation planners: knife_edge on plane, sphere, hyperboloid, torus;
              rolling_disk (start and goal at rest) and rolling_sphere on plane, sphere
              (the ball's goal frame is not a goal); knife_edge_dynamic and
              rolling_sphere_dynamic (start and goal at rest) where their kinematic
              systems have planners, time-scaled rest to rest (bang-bang, (4.9))
  \"goal\":   a state in the format of \"start\"
  exactly one of
  \"step_duration\": T                  every step lasts T > 0 (t_i = i T)
  \"switch_times\": [t1, .., tf]        0 <= t1 <= .. <= tf, one per step:
              knife_edge 3 (plane, sphere, geodesic) or 7 (hyperboloid, torus),
              rolling_disk 3 (phase ends; 6 segments), rolling_sphere 10 (11 geodesic)
  \"options\"?: {\"planner\"?: \"dissertation\" | \"geodesic\"  (default: dissertation where it
                                                   has a planner, else geodesic)
               \"ruling_family\"?: 1 | 2          (hyperboloid only; default 1)
               \"project_onto_manifold\"?: false  (true: project start and goal onto Q)
               \"max_accel\": a > 0}             (knife_edge_dynamic, rolling_sphere_dynamic:
                                                   required; the acceleration bound)
  start and goal must lie on Q to 1e-9 unless projected.

Response: {\"segments\": [{\"duration\", \"controls\", \"label\"}, ..], \"waypoints\": [<state>, ..],
           \"final\": <state>, \"error\": {\"position\", \"heading\" | \"attitude\", \"rest\"?},
           \"flags\": [..], \"info\": {\"slip_turns\"?, \"twist_angle\"?, \"ruling_family\"?,
           \"planner\", \"path_length\", \"compared\"?: {\"planner\", \"path_length\" | \"error\"}},
           \"start\", \"goal\"}  (the states planned between, after any projection)
  compared: knife_edge on the torus and the hyperboloid, the other planner's path length.
  controls: knife_edge {\"speed\", \"turn_rate\"}, rolling_disk {\"roll_accel\", \"steer_accel\"},
            rolling_sphere {\"axis\", \"rate\"}, knife_edge_dynamic {\"accel\", \"turn_accel\"},
            rolling_sphere_dynamic {\"alpha1\", \"alpha2\"}: \"segments\" with \"start\" feed
            `chaplygin simulate`.
See docs/plan.md for the full description.
";

/// A whole, validated `plan` request.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The surface.
    pub surface: AnySurface,
    /// The system, its radius and acceleration bound, the start and the goal (read,
    /// not yet checked against `Q`; a ball state without a frame is given the systems'
    /// [`default_frame`] of the surface normal at its `x`, which is not a goal).
    pub endpoints: Endpoints,
    /// `"step_duration"` or `"switch_times"`.
    pub timing: Timing,
    /// `"options"` (verification: the planners' default, closed-form flows on the plane
    /// and the sphere, DOP853 at `1e-13` elsewhere).
    pub options: PlanOptions,
    /// `"options.planner"`.
    pub planner: PlannerChoice,
}

/// A `plan` request as written, for a system with state `S` (`"system"` and
/// `"surface"` are read before it, as for `simulate`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a request object")]
struct Body<S> {
    #[serde(rename = "system")]
    _system: IgnoredAny,
    #[serde(rename = "surface")]
    _surface: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    disk_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    ball_radius: Option<Positive>,
    start: S,
    goal: S,
    #[serde(default)]
    step_duration: Option<Positive>,
    #[serde(default)]
    switch_times: Option<SwitchTimes>,
    #[serde(default)]
    options: Option<OptionsJson>,
}

/// The top-level fields of a `plan` request: read first, so that a misspelt or a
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
    #[serde(rename = "start")]
    _start: IgnoredAny,
    #[serde(rename = "goal")]
    _goal: IgnoredAny,
    #[serde(default, rename = "step_duration")]
    _step_duration: Option<IgnoredAny>,
    #[serde(default, rename = "switch_times")]
    _switch_times: Option<IgnoredAny>,
    #[serde(default, rename = "options")]
    _options: Option<IgnoredAny>,
}

/// `"switch_times"`: at least one time.
#[derive(Deserialize)]
#[serde(try_from = "Vec<Finite>")]
struct SwitchTimes(Vec<f64>);

impl TryFrom<Vec<Finite>> for SwitchTimes {
    type Error = &'static str;

    fn try_from(times: Vec<Finite>) -> Result<Self, Self::Error> {
        if times.is_empty() {
            return Err("[] is empty: give one switching time per step");
        }
        Ok(Self(times.into_iter().map(Finite::get).collect()))
    }
}

/// `"options"` as written.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "options {\"planner\"?, \"ruling_family\"?, \"project_onto_manifold\"?, \"max_accel\"?}"
)]
struct OptionsJson {
    #[serde(default)]
    planner: Option<PlannerName>,
    #[serde(default)]
    ruling_family: Option<Family>,
    #[serde(default)]
    project_onto_manifold: Option<Flag>,
    #[serde(default)]
    max_accel: Option<Positive>,
}

/// `"planner"`: `"dissertation"` or `"geodesic"`.
struct PlannerName(PlannerChoice);

impl<'de> Deserialize<'de> for PlannerName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        match value.as_str() {
            Some("dissertation") => Ok(Self(PlannerChoice::Dissertation)),
            Some("geodesic") => Ok(Self(PlannerChoice::Geodesic)),
            _ => Err(de::Error::custom(format!(
                "{} must be \"dissertation\" or \"geodesic\" (or omitted: the dissertation's where it has one)",
                quote(&value)
            ))),
        }
    }
}

/// `"ruling_family"`: 1 or 2.
struct Family(RulingFamily);

impl<'de> Deserialize<'de> for Family {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        value
            .as_i64()
            .and_then(|i| RulingFamily::from_index(i).ok())
            .map(Self)
            .ok_or_else(|| {
                de::Error::custom(format!(
                    "{} must be 1 or 2 (the two families of rulings of the hyperboloid)",
                    quote(&value)
                ))
            })
    }
}

/// `"options": {"planner": ..}`: which planner plans the request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerChoice {
    /// (No `"planner"`.) The dissertation's planner where it has one for the system on
    /// the surface, otherwise the geodesic planner.
    #[default]
    Auto,
    /// `"dissertation"`: the dissertation's planner (refused where it has none).
    Dissertation,
    /// `"geodesic"`: the general planner on any surface (turn, geodesic, turn for the
    /// knife edge and the disk; solved rolls for the ball).
    Geodesic,
}

/// Which planner made a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerUsed {
    /// The dissertation's (corrected) planner.
    Dissertation,
    /// The general planner on any surface.
    Geodesic,
}

/// The surfaces each system has a dissertation planner on (for messages; a dynamic
/// extension's are those of the system it extends).
fn supported_list(system: SystemKind) -> &'static str {
    match system.extends().unwrap_or(system) {
        SystemKind::KnifeEdge => "plane, sphere, hyperboloid, torus",
        SystemKind::BallGravity => "none",
        _ => "plane, sphere",
    }
}

/// Whether the dissertation has a planner for `system` (for a dynamic extension, for the
/// system it extends) on `surface`.
pub fn has_dissertation_planner(system: SystemKind, surface: &AnySurface) -> bool {
    let system = system.extends().unwrap_or(system);
    if system == SystemKind::BallGravity {
        return false;
    }
    match surface {
        AnySurface::Plane(_) | AnySurface::Sphere(_) => true,
        AnySurface::Hyperboloid(_) | AnySurface::Torus(_) => system == SystemKind::KnifeEdge,
        AnySurface::Ellipsoid(_) | AnySurface::Cylinder(_) | AnySurface::Formula(_) => false,
    }
}

fn unsupported(system: SystemKind, surface: &str) -> ApiError {
    ApiError::invalid(
        "options.planner",
        format!(
            "\"dissertation\": the dissertation has no {} planner on the {surface} (it has one on: {}); omit \"planner\" or give \"geodesic\" to plan on any surface",
            system.as_str(),
            supported_list(system)
        ),
    )
}

fn timing(
    step_duration: Option<Positive>,
    switch_times: Option<SwitchTimes>,
) -> Result<Timing, ApiError> {
    match (step_duration, switch_times) {
        (Some(_), Some(_)) => Err(ApiError::invalid(
            "step_duration",
            "and \"switch_times\" are both given: give exactly one",
        )),
        (None, None) => Err(ApiError::invalid(
            "step_duration",
            "missing: give exactly one of \"step_duration\": T (every step T) or \"switch_times\": [t1, .., tf]",
        )),
        (Some(t), None) => Ok(Timing::StepDuration(t.get())),
        (None, Some(times)) => Ok(Timing::SwitchTimes(times.0)),
    }
}

/// `"options.max_accel"` of a dynamic extension: required.
fn max_accel(raw: Option<&OptionsJson>, system: SystemKind) -> Result<f64, ApiError> {
    raw.and_then(|o| o.max_accel).map(Positive::get).ok_or_else(|| {
        ApiError::invalid(
            "options.max_accel",
            format!(
                "missing (required for {}: the bound on the accelerations of the rest-to-rest plan, a finite number > 0)",
                system.as_str()
            ),
        )
    })
}

/// `"options.max_accel"` of a system without dynamic extension: refused.
fn no_max_accel(raw: Option<&OptionsJson>, system: SystemKind) -> Result<(), ApiError> {
    match raw.and_then(|o| o.max_accel) {
        Some(a) if system.extends().is_none() => Err(ApiError::invalid(
            "options.max_accel",
            format!(
                "{} given, but it applies to knife_edge_dynamic and rolling_sphere_dynamic only, not {}",
                json::num(a.get()),
                system.as_str()
            ),
        )),
        _ => Ok(()),
    }
}

/// `"system": "ball_gravity"` in a plan request.
fn no_planner(system: SystemKind) -> ApiError {
    ApiError::invalid(
        "system",
        format!(
            "\"{system}\" has no planner (it is driven by gravity): plan knife_edge, rolling_disk, rolling_sphere, knife_edge_dynamic or rolling_sphere_dynamic"
        ),
    )
}

fn options(
    raw: Option<OptionsJson>,
    surface: &AnySurface,
) -> Result<(PlanOptions, PlannerChoice), ApiError> {
    let mut options = PlanOptions::default();
    let Some(raw) = raw else {
        return Ok((options, PlannerChoice::Auto));
    };
    let planner = raw.planner.map_or(PlannerChoice::Auto, |p| p.0);
    if let Some(v) = raw.project_onto_manifold {
        options.project_onto_manifold = v.0;
    }
    if let Some(Family(family)) = raw.ruling_family {
        if !matches!(surface, AnySurface::Hyperboloid(_)) {
            return Err(ApiError::invalid(
                "options.ruling_family",
                format!(
                    "{} given, but it applies to the hyperboloid only, not the {}",
                    match family {
                        RulingFamily::First => 1,
                        RulingFamily::Second => 2,
                    },
                    surface.name()
                ),
            ));
        }
        options.ruling_family = family;
    }
    Ok((options, planner))
}

impl Request {
    /// Parses and validates a request from JSON text.
    pub fn from_json_text(text: &str) -> Result<Self, ApiError> {
        Self::from_value(json::parse_text(text)?)
    }

    /// Parses and validates a request from a JSON value (everything but the check
    /// against `Q`, which [`run`] does).
    pub fn from_value(value: Value) -> Result<Self, ApiError> {
        // Refused before its fields are read: no plan request has them.
        if value.get("system").and_then(Value::as_str) == Some(SystemKind::BallGravity.as_str()) {
            return Err(no_planner(SystemKind::BallGravity));
        }
        let (system, surface) = sim::head::<Fields>(&value)?;
        // A ball state without a frame: the default frame at its contact point.
        let ball = |s: &RollingSphereStart| {
            let (gamma, sigma) = s
                .frame
                .unwrap_or_else(|| default_frame(&surface.normal(&s.x)));
            RollingSphereState {
                x: s.x,
                attitude: s.attitude,
                gamma,
                sigma,
            }
        };
        let (endpoints, step_duration, switch_times, raw_options) = match system {
            SystemKind::KnifeEdge => {
                let b: Body<KnifeEdgeStateJson> = from_value_at(value, "")?;
                let endpoints = Endpoints::KnifeEdge {
                    start: b.start.into(),
                    goal: b.goal.into(),
                };
                (endpoints, b.step_duration, b.switch_times, b.options)
            }
            SystemKind::RollingDisk => {
                let b: Body<RollingDiskStateJson> = from_value_at(value, "")?;
                let endpoints = Endpoints::RollingDisk {
                    disk_radius: sim::radius(b.disk_radius, "disk_radius")?,
                    start: b.start.into(),
                    goal: b.goal.into(),
                };
                (endpoints, b.step_duration, b.switch_times, b.options)
            }
            SystemKind::RollingSphere => {
                let b: Body<RollingSphereStart> = from_value_at(value, "")?;
                let endpoints = Endpoints::RollingSphere {
                    ball_radius: sim::radius(b.ball_radius, "ball_radius")?,
                    start: ball(&b.start),
                    goal: ball(&b.goal),
                };
                (endpoints, b.step_duration, b.switch_times, b.options)
            }
            SystemKind::KnifeEdgeDynamic => {
                let b: Body<KnifeEdgeDynamicStateJson> = from_value_at(value, "")?;
                let endpoints = Endpoints::KnifeEdgeDynamic {
                    max_accel: max_accel(b.options.as_ref(), system)?,
                    start: b.start.into(),
                    goal: b.goal.into(),
                };
                (endpoints, b.step_duration, b.switch_times, b.options)
            }
            SystemKind::RollingSphereDynamic => {
                let b: Body<RollingSphereDynamicStart> = from_value_at(value, "")?;
                let with_frame =
                    |s: &RollingSphereDynamicStart| s.state(&surface.normal(&s.ball.x));
                let endpoints = Endpoints::RollingSphereDynamic {
                    ball_radius: sim::radius(b.ball_radius, "ball_radius")?,
                    max_accel: max_accel(b.options.as_ref(), system)?,
                    start: with_frame(&b.start),
                    goal: with_frame(&b.goal),
                };
                (endpoints, b.step_duration, b.switch_times, b.options)
            }
            SystemKind::BallGravity => return Err(no_planner(system)),
        };
        no_max_accel(raw_options.as_ref(), system)?;
        let timing = timing(step_duration, switch_times)?;
        let (options, planner) = options(raw_options, &surface)?;
        Ok(Self {
            surface,
            endpoints,
            timing,
            options,
            planner,
        })
    }
}

/// A start or goal off `Q` is refused with its projection and the option that plans
/// from it.
const PROJECTS: OnQ = OnQ::Check {
    projects: Some("\"options\": {\"project_onto_manifold\": true}"),
};

/// A ball state as a start whose frame is given.
fn framed(s: &RollingSphereState) -> RollingSphereStart {
    RollingSphereStart {
        x: s.x,
        attitude: s.attitude,
        frame: Some((s.gamma, s.sigma)),
    }
}

/// A dynamic ball state as a start whose frame is given.
fn framed_dynamic(s: &RollingSphereDynamicState) -> RollingSphereDynamicStart {
    RollingSphereDynamicStart {
        ball: framed(&s.kinematic()),
        omega1: s.omega1,
        omega2: s.omega2,
    }
}

/// Checks the start and the goal against `Q` to [`state::START_TOLERANCE`] (the error
/// names the field, e.g. `goal.heading`, and the residual).
fn check_on_q<M: Surface>(surface: M, endpoints: &Endpoints) -> Result<(), ApiError> {
    let radius_error = |e: SystemError| ApiError::invalid("ball_radius", e.to_string());
    match endpoints {
        Endpoints::KnifeEdge { start, goal } => {
            let system = KnifeEdge::new(surface);
            state::knife_edge_start(&system, start, PROJECTS, "start")?;
            state::knife_edge_start(&system, goal, PROJECTS, "goal")?;
        }
        Endpoints::RollingDisk {
            disk_radius,
            start,
            goal,
        } => {
            let system = RollingDisk::new(surface, *disk_radius)
                .map_err(|e| ApiError::invalid("disk_radius", e.to_string()))?;
            state::rolling_disk_start(&system, start, PROJECTS, "start")?;
            state::rolling_disk_start(&system, goal, PROJECTS, "goal")?;
        }
        Endpoints::RollingSphere {
            ball_radius,
            start,
            goal,
        } => {
            let system = RollingSphere::new(surface, *ball_radius).map_err(radius_error)?;
            state::rolling_sphere_start(&system, &framed(start), PROJECTS, "start")?;
            state::rolling_sphere_start(&system, &framed(goal), PROJECTS, "goal")?;
        }
        Endpoints::KnifeEdgeDynamic { start, goal, .. } => {
            let system = KnifeEdgeDynamic::new(surface);
            state::knife_edge_dynamic_start(&system, start, PROJECTS, "start")?;
            state::knife_edge_dynamic_start(&system, goal, PROJECTS, "goal")?;
        }
        Endpoints::RollingSphereDynamic {
            ball_radius,
            start,
            goal,
            ..
        } => {
            let system = RollingSphereDynamic::new(surface, *ball_radius).map_err(radius_error)?;
            let (start, goal) = (framed_dynamic(start), framed_dynamic(goal));
            state::rolling_sphere_dynamic_start(&system, &start, PROJECTS, "start")?;
            state::rolling_sphere_dynamic_start(&system, &goal, PROJECTS, "goal")?;
        }
    }
    Ok(())
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

impl Request {
    /// The planner [`Request::planner`] selects here: an explicit choice, else the
    /// dissertation's where it has one, else the geodesic planner.
    pub fn planner_used(&self) -> PlannerUsed {
        match self.planner {
            PlannerChoice::Dissertation => PlannerUsed::Dissertation,
            PlannerChoice::Geodesic => PlannerUsed::Geodesic,
            PlannerChoice::Auto => {
                if has_dissertation_planner(self.endpoints.kind(), &self.surface) {
                    PlannerUsed::Dissertation
                } else {
                    PlannerUsed::Geodesic
                }
            }
        }
    }
}

/// Plans `request` with `which` planner, with `timing` and `options` in place of the
/// request's own (the comparison uses its own timing and no verification).
fn plan_with(
    request: &Request,
    which: PlannerUsed,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<AnyPlan, PlanError> {
    let endpoints = &request.endpoints;
    match which {
        PlannerUsed::Dissertation => any::plan(&request.surface, endpoints, timing, options),
        PlannerUsed::Geodesic => request.surface.visit(Geodesic {
            endpoints,
            timing,
            options,
        }),
    }
}

/// The geodesic planner on the concrete surface of the request.
struct Geodesic<'a> {
    endpoints: &'a any::Endpoints,
    timing: &'a Timing,
    options: &'a PlanOptions,
}

impl SurfaceVisitor for Geodesic<'_> {
    type Output = Result<AnyPlan, PlanError>;
    fn visit<M: Surface + Clone + 'static>(self, surface: &M) -> Self::Output {
        any::plan_on_surface(
            surface,
            self.endpoints,
            self.timing,
            self.options,
            &GeneralOptions::default(),
        )
    }
}

/// The plan and, for the knife edge on the torus and the hyperboloid (where both the
/// dissertation's 7-step route and the geodesic route exist), the other planner's path
/// length (planned with one time unit per step and not verified: only its length is
/// reported; a failure of the other planner is reported, not raised).
fn plan_and_compare(
    request: &Request,
) -> Result<(AnyPlan, PlannerUsed, Option<ComparedOut>), ApiError> {
    let used = request.planner_used();
    if used == PlannerUsed::Dissertation
        && !has_dissertation_planner(request.endpoints.kind(), &request.surface)
    {
        return Err(unsupported(
            request.endpoints.kind(),
            request.surface.name(),
        ));
    }
    let plan = plan_with(request, used, &request.timing, &request.options)
        .map_err(|e| plan_error(e, request))?;
    let both = request.endpoints.kind() == SystemKind::KnifeEdge
        && matches!(
            request.surface,
            AnySurface::Torus(_) | AnySurface::Hyperboloid(_)
        );
    let compared = both.then(|| {
        let other = match used {
            PlannerUsed::Dissertation => PlannerUsed::Geodesic,
            PlannerUsed::Geodesic => PlannerUsed::Dissertation,
        };
        let options = request.options.with_verify(VerifyMode::None);
        match plan_with(request, other, &Timing::StepDuration(1.0), &options) {
            Ok(p) => ComparedOut {
                planner: other,
                path_length: Some(p.path_length(&request.endpoints)),
                error: None,
            },
            Err(e) => ComparedOut {
                planner: other,
                path_length: None,
                error: Some(plan_error(e, request).one_line()),
            },
        }
    });
    Ok((plan, used, compared))
}

/// The field a [`SystemError`] about the `which` state concerns (`goal.heading`).
fn state_field(which: &str, source: &SystemError) -> String {
    match source {
        SystemError::OffManifold { part, .. } if *part != "state" => format!("{which}.{part}"),
        _ => which.to_owned(),
    }
}

/// A [`PlanError`] as a one-line error naming the request field it concerns.
pub fn plan_error(error: PlanError, request: &Request) -> ApiError {
    let radius = match request.endpoints {
        Endpoints::RollingSphere { .. } | Endpoints::RollingSphereDynamic { .. } => "ball_radius",
        Endpoints::RollingDisk { .. } => "disk_radius",
        Endpoints::KnifeEdge { .. } | Endpoints::KnifeEdgeDynamic { .. } => "system",
    };
    match error {
        PlanError::InvalidTiming {
            reason,
            index,
            value,
        } => match request.timing {
            Timing::StepDuration(_) => {
                ApiError::invalid("step_duration", format!("{}: {reason}", json::num(value)))
            }
            Timing::SwitchTimes(_) => ApiError::invalid(
                format!("switch_times[{index}]"),
                format!("{}: {reason}", json::num(value)),
            ),
        },
        PlanError::WrongStepCount {
            planner,
            expected,
            got,
        } => ApiError::invalid(
            "switch_times",
            format!(
                "{got} switching times given, but the {planner} planner has {expected} steps: give t1..tf, one per step"
            ),
        ),
        PlanError::ZeroDurationStep {
            step,
            label,
            amount,
        } => ApiError::invalid(
            format!("switch_times[{}]", step.saturating_sub(1)),
            format!(
                "step {step} ({label}) must cover {} but its time slot has zero duration",
                json::num(amount)
            ),
        ),
        PlanError::OffManifold { which, source } => {
            ApiError::invalid(state_field(which, &source), source.to_string())
        }
        PlanError::Projection { which, source } => ApiError::invalid(
            which,
            format!("projection onto the configuration manifold failed: {source}"),
        ),
        PlanError::NotAtRest { which, rate } => {
            let (roll, steer) = match &request.endpoints {
                Endpoints::RollingDisk { start, goal, .. } => {
                    let s = if which == "goal" { goal } else { start };
                    (s.roll_rate, s.steer_rate)
                }
                _ => (rate, 0.0),
            };
            let part = if roll.abs() >= steer.abs() {
                "roll_rate"
            } else {
                "steer_rate"
            };
            ApiError::invalid(
                format!("{which}.{part}"),
                format!(
                    "roll_rate = {}, steer_rate = {}: the rolling-disk planner is rest to rest (both must be 0 to 1e-9)",
                    json::num(roll),
                    json::num(steer)
                ),
            )
        }
        PlanError::MovingEndpoint { which, .. } => moving_endpoint(which, &request.endpoints),
        PlanError::InvalidOption {
            option,
            value,
            requirement,
        } => ApiError::invalid(
            format!("options.{option}"),
            format!("{}: {requirement}", json::num(value)),
        ),
        PlanError::System(source) => ApiError::invalid(radius, source.to_string()),
        PlanError::UnsupportedSurface { surface, .. } => {
            unsupported(request.endpoints.kind(), surface)
        }
        PlanError::NoSlip {
            ball_radius,
            surface_radius,
            ratio,
            delta,
            max_turns,
            reason,
        } => ApiError::invalid(
            radius,
            format!(
                "{}: no slip exists for this ball on the sphere of radius {} (R_s/r_s = {}; contact angle to cover {} rad, searched l = 1..={max_turns} turns per leg): {reason}",
                json::num(ball_radius),
                json::num(surface_radius),
                json::num(ratio),
                json::num(delta)
            ),
        ),
        PlanError::TwistNotFound {
            ratio,
            best_residual,
        } => ApiError::invalid(
            radius,
            format!(
                "no twist angle closes the sphere-on-sphere plan for R_s/r_s = {} and this start and goal (smallest residual twist {} rad)",
                json::num(ratio),
                json::num(best_residual)
            ),
        ),
        e @ PlanError::NonFinite { .. } => {
            ApiError::invalid("request", format!("the planner stopped: {e}"))
        }
        PlanError::Verification(e) => ApiError::Integration(e),
        PlanError::Geodesic(e) => geodesic_error(e),
        e @ PlanError::BallNotConverged { .. } => ApiError::invalid("goal", e.to_string()),
        // Variants the planners may add later: the message still names the numbers.
        other => ApiError::invalid("request", other.to_string()),
    }
}

/// A dynamic extension's start or goal (`which`) that is not at rest, against its
/// largest rate.
fn moving_endpoint(which: &str, endpoints: &Endpoints) -> ApiError {
    let pick = |start: [(&'static str, f64); 2], goal: [(&'static str, f64); 2]| {
        if which == "goal" { goal } else { start }
    };
    let rates = match endpoints {
        Endpoints::KnifeEdgeDynamic { start, goal, .. } => pick(
            [("speed", start.speed), ("turn_rate", start.turn_rate)],
            [("speed", goal.speed), ("turn_rate", goal.turn_rate)],
        ),
        Endpoints::RollingSphereDynamic { start, goal, .. } => pick(
            [("omega1", start.omega1), ("omega2", start.omega2)],
            [("omega1", goal.omega1), ("omega2", goal.omega2)],
        ),
        _ => [("state", f64::NAN), ("state", f64::NAN)],
    };
    let [(a, va), (b, vb)] = rates;
    // A NaN rate is the one named.
    let part = if va.is_nan() || va.abs() >= vb.abs() {
        a
    } else {
        b
    };
    ApiError::invalid(
        format!("{which}.{part}"),
        format!(
            "{a} = {}, {b} = {}: the plans of the dynamic extensions are rest to rest (both must be 0 to 1e-9)",
            json::num(va),
            json::num(vb)
        ),
    )
}

/// A geodesic solver's error, against the field it concerns: an endpoint off the surface
/// names that endpoint's `x`; a solve that did not converge names `goal.x` (the solver
/// shoots from `start.x`).
fn geodesic_error(error: GeodesicError) -> ApiError {
    match error {
        GeodesicError::OffSurface { which, .. } => {
            ApiError::invalid(format!("{which}.x"), error.to_string())
        }
        GeodesicError::Integration(e) => ApiError::Integration(e),
        e @ GeodesicError::NotConverged { .. } => ApiError::invalid(
            "goal.x",
            format!("{e} (the geodesic planner shoots from start.x; see docs/planners.md)"),
        ),
        // The solver's own options are not part of a request.
        other => ApiError::invalid("request", format!("the geodesic planner failed: {other}")),
    }
}

/// A state in its system's JSON format (that of `simulate`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum StateOut {
    /// `{"x", "heading"}`.
    KnifeEdge(KnifeEdgeJson),
    /// `{"x", "heading", "roll_rate", "steer_rate"}`.
    RollingDisk(RollingDiskJson),
    /// `{"x", "attitude", "frame"}`.
    RollingSphere(RollingSphereJson),
    /// `{"x", "heading", "speed", "turn_rate"}`.
    KnifeEdgeDynamic(KnifeEdgeDynamicJson),
    /// `{"x", "attitude", "frame", "omega1", "omega2"}`.
    RollingSphereDynamic(RollingSphereDynamicJson),
}

impl StateOut {
    /// The contact point.
    pub fn x(&self) -> [f64; 3] {
        match self {
            Self::KnifeEdge(s) => s.x,
            Self::RollingDisk(s) => s.x,
            Self::RollingSphere(s) => s.x,
            Self::KnifeEdgeDynamic(s) => s.x,
            Self::RollingSphereDynamic(s) => s.ball.x,
        }
    }
}

/// The controls of one segment, written with the names and in the order of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ControlsOut {
    /// `{"speed", "turn_rate"}`.
    KnifeEdge {
        /// `V`.
        speed: f64,
        /// `omega`.
        turn_rate: f64,
    },
    /// `{"roll_accel", "steer_accel"}`.
    RollingDisk {
        /// `u1`.
        roll_accel: f64,
        /// `u2`.
        steer_accel: f64,
    },
    /// `{"axis", "rate"}`: a unit tangent axis at the segment's start and the rate about it.
    RollingSphere {
        /// The axis.
        axis: [f64; 3],
        /// The rate.
        rate: f64,
    },
    /// `{"accel", "turn_accel"}`.
    KnifeEdgeDynamic {
        /// `a = V'`.
        accel: f64,
        /// `alpha = omega'`.
        turn_accel: f64,
    },
    /// `{"alpha1", "alpha2"}`.
    RollingSphereDynamic {
        /// `omega1'`.
        alpha1: f64,
        /// `omega2'`.
        alpha2: f64,
    },
}

impl ControlsOut {
    /// Each number with its field name (`"axis"` as three), in the order written.
    fn numbers(&self) -> Vec<(String, f64)> {
        match *self {
            Self::KnifeEdge { speed, turn_rate } => {
                vec![("speed".into(), speed), ("turn_rate".into(), turn_rate)]
            }
            Self::RollingDisk {
                roll_accel,
                steer_accel,
            } => vec![
                ("roll_accel".into(), roll_accel),
                ("steer_accel".into(), steer_accel),
            ],
            Self::RollingSphere { axis, rate } => axis
                .iter()
                .enumerate()
                .map(|(i, a)| (format!("axis[{i}]"), *a))
                .chain([("rate".into(), rate)])
                .collect(),
            Self::KnifeEdgeDynamic { accel, turn_accel } => {
                vec![("accel".into(), accel), ("turn_accel".into(), turn_accel)]
            }
            Self::RollingSphereDynamic { alpha1, alpha2 } => {
                vec![("alpha1".into(), alpha1), ("alpha2".into(), alpha2)]
            }
        }
    }
}

/// One segment: constant controls for `duration`, `label` naming the thesis step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentOut {
    /// How long.
    pub duration: f64,
    /// The controls.
    pub controls: ControlsOut,
    /// The thesis step.
    pub label: String,
}

/// The terminal error of the integrated plan; the fields that apply to the system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorOut {
    /// `|x - x^f|`.
    pub position: f64,
    /// The angle between the final and the goal heading (knife edge, disk).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    /// `|log(R^T R^f)|` (rolling sphere).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attitude: Option<f64>,
    /// The largest rate at the end (rolling disk: `max(|omega_r|, |omega_s|)`; the dynamic
    /// extensions: `max(|V|, |omega|)`, `max(|omega1|, |omega2|)`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest: Option<f64>,
}

/// What the planner chose: the ball's slip turns and twist angle, the hyperboloid's
/// ruling family (only the fields that apply).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfoOut {
    /// Rolling sphere: full ball turns per slip leg (0: no slip needed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slip_turns: Option<u32>,
    /// Rolling sphere: the twist angle used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub twist_angle: Option<f64>,
    /// Hyperboloid: the ruling family travelled, 1 or 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ruling_family: Option<u8>,
    /// The planner that made the plan.
    pub planner: PlannerUsed,
    /// The length of the contact point's path.
    pub path_length: f64,
    /// The dynamic extensions: the acceleration bound of the rest-to-rest plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_accel: Option<f64>,
    /// Knife edge on the torus and the hyperboloid: the other planner's path length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compared: Option<ComparedOut>,
}

/// The other planner's route (knife edge on the torus and the hyperboloid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparedOut {
    /// Which planner.
    pub planner: PlannerUsed,
    /// Its path length, if it planned.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path_length: Option<f64>,
    /// Why it did not, if it failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The response of `chaplygin plan`, in the documented field order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanOut {
    /// The segments, in order.
    pub segments: Vec<SegmentOut>,
    /// The state after each segment (closed-form flows where they exist).
    pub waypoints: Vec<StateOut>,
    /// The state reached by integrating the segments from `start`.
    #[serde(rename = "final")]
    pub final_state: StateOut,
    /// `final` against `goal`.
    pub error: ErrorOut,
    /// Null steps, choices, projections.
    pub flags: Vec<String>,
    /// Slip turns, twist angle, ruling family.
    pub info: InfoOut,
    /// The start planned from (after any projection).
    pub start: StateOut,
    /// The goal planned to (after any projection).
    pub goal: StateOut,
}

fn knife_out(s: &KnifeEdgeState) -> StateOut {
    StateOut::KnifeEdge(KnifeEdgeJson {
        x: arr(&s.x),
        heading: arr(&s.heading),
    })
}

fn disk_out(s: &RollingDiskState) -> StateOut {
    StateOut::RollingDisk(RollingDiskJson {
        x: arr(&s.x),
        heading: arr(&s.heading),
        roll_rate: s.roll_rate,
        steer_rate: s.steer_rate,
    })
}

fn ball_json(s: &RollingSphereState) -> RollingSphereJson {
    RollingSphereJson {
        x: arr(&s.x),
        attitude: rows(&s.attitude),
        frame: FrameJson {
            gamma: arr(&s.gamma),
            sigma: arr(&s.sigma),
        },
    }
}

fn ball_out(s: &RollingSphereState) -> StateOut {
    StateOut::RollingSphere(ball_json(s))
}

/// The response's segments, states and error of a typed plan; `controls` writes a
/// segment's controls given the state it starts from.
fn plan_out<S, C>(
    plan: &Plan<S, C>,
    state: fn(&S) -> StateOut,
    controls: impl Fn(&C, &S) -> ControlsOut,
) -> Result<(Vec<SegmentOut>, Vec<StateOut>, StateOut, ErrorOut), ApiError> {
    let Some(verified) = &plan.verification else {
        return Err(ApiError::invalid(
            "request",
            "the plan was not verified (no final state): nothing to report",
        ));
    };
    let starts = std::iter::once(&plan.start).chain(&plan.waypoints);
    let segments = plan
        .segments
        .iter()
        .zip(starts)
        .map(|(s, at)| SegmentOut {
            duration: s.duration,
            controls: controls(&s.controls, at),
            label: s.label.to_owned(),
        })
        .collect();
    let e = verified.error;
    let error = ErrorOut {
        position: e.position,
        heading: e.heading,
        attitude: e.attitude,
        rest: e.rest,
    };
    Ok((
        segments,
        plan.waypoints.iter().map(state).collect(),
        state(&verified.final_state),
        error,
    ))
}

fn knife_dynamic_out(s: &KnifeEdgeDynamicState) -> StateOut {
    StateOut::KnifeEdgeDynamic(KnifeEdgeDynamicJson {
        x: arr(&s.x),
        heading: arr(&s.heading),
        speed: s.speed,
        turn_rate: s.turn_rate,
    })
}

fn ball_dynamic_out(s: &RollingSphereDynamicState) -> StateOut {
    StateOut::RollingSphereDynamic(RollingSphereDynamicJson {
        ball: ball_json(&s.kinematic()),
        omega1: s.omega1,
        omega2: s.omega2,
    })
}

fn knife_dynamic_controls(c: &KnifeEdgeDynamicControls, _: &KnifeEdgeDynamicState) -> ControlsOut {
    ControlsOut::KnifeEdgeDynamic {
        accel: c.accel,
        turn_accel: c.turn_accel,
    }
}

fn ball_dynamic_controls(c: &BallDynamicControls, _: &RollingSphereDynamicState) -> ControlsOut {
    ControlsOut::RollingSphereDynamic {
        alpha1: c.alpha.x,
        alpha2: c.alpha.y,
    }
}

fn knife_controls(c: &KnifeEdgeControls, _: &KnifeEdgeState) -> ControlsOut {
    ControlsOut::KnifeEdge {
        speed: c.speed,
        turn_rate: c.turn_rate,
    }
}

fn disk_controls(c: &DiskControls, _: &RollingDiskState) -> ControlsOut {
    ControlsOut::RollingDisk {
        roll_accel: c.roll_accel,
        steer_accel: c.steer_accel,
    }
}

/// A null roll of the ball has no axis (`[0, 0, 0]`, rate 0), which `simulate` would
/// refuse; it is given the frame's `gamma` at the segment's start (any unit tangent
/// does: the rate is 0).
fn ball_controls(c: &BallControls, at: &RollingSphereState) -> ControlsOut {
    let axis = if c.axis == Vector3::zeros() {
        at.gamma
    } else {
        c.axis
    };
    ControlsOut::RollingSphere {
        axis: arr(&axis),
        rate: c.rate,
    }
}

/// Builds the response of a verified plan.
/// `used` and `compared` say which planner made the plan and what the other one gave.
pub fn response(
    plan: &AnyPlan,
    request: &Request,
    used: PlannerUsed,
    compared: Option<ComparedOut>,
) -> Result<PlanOut, ApiError> {
    let ((segments, waypoints, final_state, error), start, goal) = match plan {
        AnyPlan::KnifeEdge(p) => (
            plan_out(p, knife_out, knife_controls)?,
            knife_out(&p.start),
            knife_out(&p.goal),
        ),
        AnyPlan::RollingDisk(p) => (
            plan_out(p, disk_out, disk_controls)?,
            disk_out(&p.start),
            disk_out(&p.goal),
        ),
        AnyPlan::RollingSphere(p) => (
            plan_out(p, ball_out, ball_controls)?,
            ball_out(&p.start),
            ball_out(&p.goal),
        ),
        AnyPlan::KnifeEdgeDynamic(p) => (
            plan_out(&p.plan, knife_dynamic_out, knife_dynamic_controls)?,
            knife_dynamic_out(&p.plan.start),
            knife_dynamic_out(&p.plan.goal),
        ),
        AnyPlan::RollingSphereDynamic(p) => (
            plan_out(&p.plan, ball_dynamic_out, ball_dynamic_controls)?,
            ball_dynamic_out(&p.plan.start),
            ball_dynamic_out(&p.plan.goal),
        ),
    };
    let max_accel = match plan {
        AnyPlan::KnifeEdgeDynamic(p) => Some(p.max_accel),
        AnyPlan::RollingSphereDynamic(p) => Some(p.max_accel),
        _ => None,
    };
    let info = plan.info();
    let out = PlanOut {
        segments,
        waypoints,
        final_state,
        error,
        flags: plan.flags().iter().map(ToString::to_string).collect(),
        info: InfoOut {
            slip_turns: info.slip_turns,
            twist_angle: info.twist_angle,
            ruling_family: info.ruling_family.map(|f| match f {
                RulingFamily::First => 1,
                RulingFamily::Second => 2,
            }),
            planner: used,
            path_length: plan.path_length(&request.endpoints),
            max_accel,
            compared,
        },
        start,
        goal,
    };
    finite(&out)?;
    Ok(out)
}

/// Refuses a response holding a non-finite number (JSON has none: serde_json would write
/// `null`), naming where it is: the first one in the order the response is written
/// (`segments[2].controls.rate`, `waypoints[0].heading[1]`, `final.x[1]`,
/// `error.heading`, `info.compared.path_length`, ...).
fn finite(out: &PlanOut) -> Result<(), ApiError> {
    match non_finite_path(out) {
        None => Ok(()),
        Some(path) => Err(ApiError::invalid(
            "request",
            format!("the plan holds a non-finite value at {path}: refused"),
        )),
    }
}

/// The path of the first non-finite number of `out` (its JSON path: fields by their
/// serialised names, array items by index), walking the typed fields in the order they
/// are written; `None` when every number is finite. Paths are built only for the one
/// found.
fn non_finite_path(out: &PlanOut) -> Option<String> {
    /// `path` when `v` is not finite.
    fn number(v: f64, path: impl FnOnce() -> String) -> Option<String> {
        (!v.is_finite()).then(path)
    }
    /// `path[i]` for the first non-finite `values[i]`.
    fn numbers(values: &[f64], path: impl FnOnce() -> String) -> Option<String> {
        let i = values.iter().position(|v| !v.is_finite())?;
        Some(format!("{}[{i}]", path()))
    }
    fn state(s: &StateOut, at: &dyn Fn() -> String) -> Option<String> {
        let field = |name: &str| format!("{}.{name}", at());
        match s {
            StateOut::KnifeEdge(k) => {
                numbers(&k.x, || field("x")).or_else(|| numbers(&k.heading, || field("heading")))
            }
            StateOut::RollingDisk(d) => numbers(&d.x, || field("x"))
                .or_else(|| numbers(&d.heading, || field("heading")))
                .or_else(|| number(d.roll_rate, || field("roll_rate")))
                .or_else(|| number(d.steer_rate, || field("steer_rate"))),
            StateOut::RollingSphere(b) => numbers(&b.x, || field("x"))
                .or_else(|| {
                    b.attitude
                        .iter()
                        .enumerate()
                        .find_map(|(i, row)| numbers(row, || format!("{}[{i}]", field("attitude"))))
                })
                .or_else(|| numbers(&b.frame.gamma, || field("frame.gamma")))
                .or_else(|| numbers(&b.frame.sigma, || field("frame.sigma"))),
            StateOut::KnifeEdgeDynamic(k) => numbers(&k.x, || field("x"))
                .or_else(|| numbers(&k.heading, || field("heading")))
                .or_else(|| number(k.speed, || field("speed")))
                .or_else(|| number(k.turn_rate, || field("turn_rate"))),
            StateOut::RollingSphereDynamic(b) => state(&StateOut::RollingSphere(b.ball), at)
                .or_else(|| number(b.omega1, || field("omega1")))
                .or_else(|| number(b.omega2, || field("omega2"))),
        }
    }
    fn segment(i: usize, s: &SegmentOut) -> Option<String> {
        let field = |name: &str| format!("segments[{i}].{name}");
        number(s.duration, || field("duration")).or_else(|| {
            s.controls
                .numbers()
                .into_iter()
                .find_map(|(name, v)| number(v, || field(&format!("controls.{name}"))))
        })
    }
    fn error(e: &ErrorOut) -> Option<String> {
        let optional =
            |v: Option<f64>, name: &str| v.and_then(|v| number(v, || format!("error.{name}")));
        number(e.position, || "error.position".to_owned())
            .or_else(|| optional(e.heading, "heading"))
            .or_else(|| optional(e.attitude, "attitude"))
            .or_else(|| optional(e.rest, "rest"))
    }
    fn info(info: &InfoOut) -> Option<String> {
        info.twist_angle
            .and_then(|v| number(v, || "info.twist_angle".to_owned()))
            .or_else(|| number(info.path_length, || "info.path_length".to_owned()))
            .or_else(|| {
                info.max_accel
                    .and_then(|v| number(v, || "info.max_accel".to_owned()))
            })
            .or_else(|| {
                let length = info.compared.as_ref()?.path_length?;
                number(length, || "info.compared.path_length".to_owned())
            })
    }
    out.segments
        .iter()
        .enumerate()
        .find_map(|(i, s)| segment(i, s))
        .or_else(|| {
            out.waypoints
                .iter()
                .enumerate()
                .find_map(|(i, w)| state(w, &|| format!("waypoints[{i}]")))
        })
        .or_else(|| state(&out.final_state, &|| "final".to_owned()))
        .or_else(|| error(&out.error))
        .or_else(|| info(&out.info))
        .or_else(|| state(&out.start, &|| "start".to_owned()))
        .or_else(|| state(&out.goal, &|| "goal".to_owned()))
}

/// Plans a validated request: checks the start and the goal against `Q` (unless they
/// are to be projected), plans, verifies the plan by integration and builds the response.
pub fn run(request: &Request) -> Result<PlanOut, ApiError> {
    if !request.options.project_onto_manifold {
        check_on_q(request.surface.clone(), &request.endpoints)?;
    }
    let (plan, used, compared) = plan_and_compare(request)?;
    response(&plan, request, used, compared)
}

fn to_value<T: Serialize>(v: &T) -> Result<Value, ApiError> {
    serde_json::to_value(v).map_err(|e| ApiError::invalid("response", e.to_string()))
}

/// The `simulate` request that replays a plan, as JSON: `"system"`, `"surface"` and the
/// radius exactly as the plan request gave them (`request`, the JSON of a request that
/// [`Request::from_value`] accepted), the start planned from and the plan's segments.
/// `chaplygin plan R.json --simulate-request | chaplygin simulate -` integrates the plan.
pub fn simulate_request(request: &Value, out: &PlanOut) -> Result<Value, ApiError> {
    let mut replay = serde_json::Map::new();
    for field in ["system", "surface", "disk_radius", "ball_radius"] {
        if let Some(v) = request.get(field) {
            replay.insert(field.to_owned(), v.clone());
        }
    }
    replay.insert("start".to_owned(), to_value(&out.start)?);
    replay.insert("segments".to_owned(), to_value(&out.segments)?);
    Ok(Value::Object(replay))
}

/// The plan's segments from its start as a `simulate` request (read back through the
/// `simulate` parsers, so that it integrates exactly what `simulate` would), sampled
/// `samples` times with the default integrator; and the goal's contact
/// point, which a figure of the replay marks.
pub fn replay_request(
    request: &Request,
    out: &PlanOut,
    samples: simulate::PlotSamples,
) -> Result<(sim::Request, [f64; 3]), ApiError> {
    let start = to_value(&out.start)?;
    let segments = to_value(&out.segments)?;
    let system = match &request.endpoints {
        Endpoints::KnifeEdge { .. } => sim::SystemSpec::KnifeEdge {
            start: from_value_at::<KnifeEdgeStateJson>(start, "start")?.into(),
            segments: sim::segments::<sim::KnifeEdgeControls>(segments)?.schedule(),
        },
        Endpoints::RollingDisk { disk_radius, .. } => sim::SystemSpec::RollingDisk {
            disk_radius: *disk_radius,
            start: from_value_at::<RollingDiskStateJson>(start, "start")?.into(),
            segments: sim::segments::<sim::RollingDiskControls>(segments)?.schedule(),
        },
        Endpoints::RollingSphere { ball_radius, .. } => sim::SystemSpec::RollingSphere {
            ball_radius: *ball_radius,
            start: from_value_at::<RollingSphereStart>(start, "start")?,
            segments: sim::segments::<sim::SphereControls>(segments)?.schedule(),
        },
        Endpoints::KnifeEdgeDynamic { .. } => sim::SystemSpec::KnifeEdgeDynamic {
            start: from_value_at::<KnifeEdgeDynamicStateJson>(start, "start")?.into(),
            segments: sim::segments::<sim::KnifeEdgeDynamicControls>(segments)?.schedule(),
        },
        Endpoints::RollingSphereDynamic { ball_radius, .. } => {
            sim::SystemSpec::RollingSphereDynamic {
                ball_radius: *ball_radius,
                start: from_value_at::<RollingSphereDynamicStart>(start, "start")?,
                segments: sim::segments::<sim::SphereDynamicControls>(segments)?.schedule(),
            }
        }
    };
    let total: f64 = out.segments.iter().map(|s| s.duration).sum();
    let run = sim::Request {
        surface: request.surface.clone(),
        system,
        sample_dt: (total > 0.0).then(|| total / samples.get() as f64),
        integrator: sim::IntegratorSpec::default(),
        project_start: false,
    };
    Ok((run, out.goal.x()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodesic_errors_name_their_field() {
        let off = GeodesicError::OffSurface {
            which: "start",
            residual: 1e-3,
        };
        assert_eq!(geodesic_error(off).field(), Some("start.x"));
        let stuck = GeodesicError::NotConverged {
            best_residual: 1.0,
            tolerance: 1e-12,
            starts: 8,
            iterations: 40,
        };
        let e = geodesic_error(stuck);
        assert_eq!(e.field(), Some("goal.x"));
        assert!(e.to_string().contains("shoots from start.x"), "{e}");
    }
    use serde_json::json;

    fn knife_request(extra: Value) -> Value {
        let mut r = json!({
            "system": "knife_edge",
            "surface": {"type": "plane"},
            "start": {"x": [2, 2, 0], "heading": [0, 1, 0]},
            "goal": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        });
        if let (Some(r), Some(extra)) = (r.as_object_mut(), extra.as_object()) {
            r.extend(extra.clone());
        }
        r
    }

    fn field_of(result: Result<Request, ApiError>) -> Option<String> {
        match result {
            Err(ApiError::Invalid { field, .. }) => Some(field),
            _ => None,
        }
    }

    #[test]
    fn timing_exactly_one() {
        let both = knife_request(json!({"step_duration": 2, "switch_times": [2, 4, 6]}));
        assert_eq!(
            field_of(Request::from_value(both)).as_deref(),
            Some("step_duration")
        );
        let neither = knife_request(json!({}));
        assert_eq!(
            field_of(Request::from_value(neither)).as_deref(),
            Some("step_duration")
        );
        let bad = knife_request(json!({"switch_times": [2, "x", 6]}));
        assert_eq!(
            field_of(Request::from_value(bad)).as_deref(),
            Some("switch_times[1]")
        );
        let ok = Request::from_value(knife_request(json!({"switch_times": [2, 4, 6]})));
        assert_eq!(
            ok.map(|r| r.timing).ok(),
            Some(Timing::SwitchTimes(vec![2.0, 4.0, 6.0]))
        );
    }

    #[test]
    fn options_are_checked() {
        let plane_family =
            knife_request(json!({"step_duration": 2, "options": {"ruling_family": 1}}));
        assert_eq!(
            field_of(Request::from_value(plane_family)).as_deref(),
            Some("options.ruling_family")
        );
        let typo = knife_request(json!({"step_duration": 2, "options": {"project": true}}));
        assert_eq!(
            field_of(Request::from_value(typo)).as_deref(),
            Some("options")
        );
    }

    /// A finite response: a knife-edge segment and a ball segment, a disk and a ball
    /// waypoint (the check walks each state as it is, whatever the system).
    fn finite_plan() -> PlanOut {
        let knife = StateOut::KnifeEdge(KnifeEdgeJson {
            x: [0.0, 1.0, 2.0],
            heading: [1.0, 0.0, 0.0],
        });
        let disk = StateOut::RollingDisk(RollingDiskJson {
            x: [0.0, 1.0, 2.0],
            heading: [1.0, 0.0, 0.0],
            roll_rate: 0.0,
            steer_rate: 0.0,
        });
        let ball = StateOut::RollingSphere(RollingSphereJson {
            x: [0.0, 0.0, 0.0],
            attitude: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            frame: FrameJson {
                gamma: [1.0, 0.0, 0.0],
                sigma: [0.0, 1.0, 0.0],
            },
        });
        let segment = |controls| SegmentOut {
            duration: 1.0,
            controls,
            label: "step".to_owned(),
        };
        PlanOut {
            segments: vec![
                segment(ControlsOut::KnifeEdge {
                    speed: 1.0,
                    turn_rate: 0.5,
                }),
                segment(ControlsOut::RollingSphere {
                    axis: [1.0, 0.0, 0.0],
                    rate: 2.0,
                }),
            ],
            waypoints: vec![disk, ball],
            final_state: knife,
            error: ErrorOut {
                position: 0.0,
                heading: Some(0.0),
                attitude: None,
                rest: Some(0.0),
            },
            flags: vec!["a flag".to_owned()],
            info: InfoOut {
                slip_turns: Some(1),
                twist_angle: Some(0.25),
                ruling_family: None,
                planner: PlannerUsed::Dissertation,
                path_length: 3.0,
                max_accel: None,
                compared: Some(ComparedOut {
                    planner: PlannerUsed::Geodesic,
                    path_length: Some(4.0),
                    error: None,
                }),
            },
            start: knife,
            goal: ball,
        }
    }

    /// The path of the first `null` of the serialised response: what the check named
    /// when it walked the JSON (the oracle for one non-finite number).
    fn null_path(value: &Value, path: &str) -> Option<String> {
        match value {
            Value::Null => Some(path.to_owned()),
            Value::Array(items) => items
                .iter()
                .enumerate()
                .find_map(|(i, v)| null_path(v, &format!("{path}[{i}]"))),
            Value::Object(map) => map.iter().find_map(|(k, v)| {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                null_path(v, &p)
            }),
            _ => None,
        }
    }

    fn message(out: &PlanOut) -> Option<String> {
        match finite(out) {
            Err(ApiError::Invalid { field, message }) if field == "request" => Some(message),
            _ => None,
        }
    }

    #[test]
    fn finite_names_the_path_of_a_non_finite_value() {
        let plan = finite_plan();
        assert!(finite(&plan).is_ok());
        type Edit = Box<dyn Fn(&mut PlanOut)>;
        let cases: Vec<(&str, Edit)> = vec![
            (
                "segments[0].duration",
                Box::new(|p| p.segments[0].duration = f64::NAN),
            ),
            (
                "segments[0].controls.turn_rate",
                Box::new(|p| {
                    if let ControlsOut::KnifeEdge { turn_rate, .. } = &mut p.segments[0].controls {
                        *turn_rate = f64::NAN;
                    }
                }),
            ),
            (
                "segments[1].controls.axis[2]",
                Box::new(|p| {
                    if let ControlsOut::RollingSphere { axis, .. } = &mut p.segments[1].controls {
                        *axis = [0.0, 1.0, f64::INFINITY];
                    }
                }),
            ),
            (
                "segments[1].controls.rate",
                Box::new(|p| {
                    if let ControlsOut::RollingSphere { rate, .. } = &mut p.segments[1].controls {
                        *rate = f64::NEG_INFINITY;
                    }
                }),
            ),
            (
                "waypoints[0].steer_rate",
                Box::new(|p| {
                    if let StateOut::RollingDisk(d) = &mut p.waypoints[0] {
                        d.steer_rate = f64::NAN;
                    }
                }),
            ),
            (
                "waypoints[1].attitude[2][1]",
                Box::new(|p| {
                    if let StateOut::RollingSphere(b) = &mut p.waypoints[1] {
                        b.attitude[2][1] = f64::NAN;
                    }
                }),
            ),
            (
                "waypoints[1].frame.sigma[0]",
                Box::new(|p| {
                    if let StateOut::RollingSphere(b) = &mut p.waypoints[1] {
                        b.frame.sigma[0] = f64::NAN;
                    }
                }),
            ),
            (
                "final.x[1]",
                Box::new(|p| {
                    if let StateOut::KnifeEdge(k) = &mut p.final_state {
                        k.x[1] = f64::NAN;
                    }
                }),
            ),
            (
                "error.heading",
                Box::new(|p| p.error.heading = Some(f64::NAN)),
            ),
            (
                "error.rest",
                Box::new(|p| p.error.rest = Some(f64::INFINITY)),
            ),
            (
                "info.twist_angle",
                Box::new(|p| p.info.twist_angle = Some(f64::NAN)),
            ),
            (
                "info.path_length",
                Box::new(|p| p.info.path_length = f64::NAN),
            ),
            (
                "info.compared.path_length",
                Box::new(|p| {
                    if let Some(c) = &mut p.info.compared {
                        c.path_length = Some(f64::NAN);
                    }
                }),
            ),
            (
                "start.heading[0]",
                Box::new(|p| {
                    if let StateOut::KnifeEdge(k) = &mut p.start {
                        k.heading[0] = f64::NAN;
                    }
                }),
            ),
            (
                "goal.frame.gamma[2]",
                Box::new(|p| {
                    if let StateOut::RollingSphere(b) = &mut p.goal {
                        b.frame.gamma[2] = f64::NAN;
                    }
                }),
            ),
        ];
        for (path, edit) in &cases {
            let mut plan = finite_plan();
            edit(&mut plan);
            let expected = format!("the plan holds a non-finite value at {path}: refused");
            assert_eq!(message(&plan).as_deref(), Some(expected.as_str()), "{path}");
            // The same path as the walk of the serialised response names.
            let json = to_value(&plan).ok();
            assert_eq!(
                json.and_then(|v| null_path(&v, "")).as_deref(),
                Some(*path),
                "{path}"
            );
        }
        // Several at once: the first in the order the response is written.
        let mut plan = finite_plan();
        for edit in [&cases[12].1, &cases[7].1, &cases[3].1] {
            edit(&mut plan);
        }
        assert_eq!(
            message(&plan).as_deref(),
            Some("the plan holds a non-finite value at segments[1].controls.rate: refused")
        );
    }

    #[test]
    fn controls_keep_their_order() {
        let c = ControlsOut::KnifeEdge {
            speed: 1.5,
            turn_rate: 0.0,
        };
        assert_eq!(
            serde_json::to_string(&c).ok().as_deref(),
            Some(r#"{"speed":1.5,"turn_rate":0.0}"#)
        );
    }
}
