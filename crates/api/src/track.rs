//! `chaplygin track`: closed-loop tracking of a reference by the knife edge, the rolling
//! disk or the rolling sphere, on a plant that may differ from the model, under seeded
//! disturbances.
//!
//! The request names the system, the model's surface (and disk or ball radius), the plant's
//! start, the reference (`{"start", "segments"}`, or a `plan` response unchanged), the
//! controller (`"lqr"`, `"geometric"`, `"open_loop"`, or `"replan"` to a `goal`, alone or
//! after tracking the reference), the control period, the horizon, the disturbance and
//! the integrator. It is read as typed structs of
//! [`checked`](crate::checked) values with `deny_unknown_fields` through
//! [`from_value_at`], so that every error names the field and the value. The run is
//! [`chaplygin_control`]'s: the reference integrated once on the model, the controller
//! built on it, and [`simulate_closed_loop`] on the plant. The response reports the
//! states, the reference states and the errors at every control instant, the applied
//! controls as one segment per period in the `simulate` format (what the plant
//! received, noise included), and a summary.

use crate::checked::{Count, Finite, NonNegative, Positive, from_value_at, present};
use crate::error::ApiError;
use crate::json::{self, quote};
use crate::request::{
    self as sim, IntegratorJson, IntegratorSpec, KnifeEdgeControls, KnifeEdgeDynamicControls,
    MethodName, RollingDiskControls, Segments, SphereControls, SphereSegment,
};
use crate::state::{
    self, KnifeEdgeDynamicJson, KnifeEdgeDynamicStateJson, KnifeEdgeJson, KnifeEdgeStateJson, OnQ,
    RollingDiskJson, RollingDiskStateJson, RollingSphereJson, RollingSphereStart, StateJson,
};
use crate::surface;
use chaplygin_control::{
    ClosedLoopOptions, ClosedLoopRun, ControlError, ControlVector, Controller, Disturbance,
    EstimatedRadiusLqr, GeometricTracker, Handover, KanayamaGains, LqrOptions, LqrTracker,
    LqrWeights, OpenLoop, PointToPoint, Reference, Replanner, Slip, TrackedSystem,
    simulate_closed_loop,
};
use chaplygin_geometry::AnySurface;
use chaplygin_integrator::Segment;
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeDynamicState,
    KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere, SystemKind,
};
use nalgebra::{DMatrix, SMatrix, SVector, Vector2};
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};
use serde_json::Value;

mod step;
pub use step::StepController;

/// The request and response format of `track`, as the command line's help shows it.
pub const FORMAT: &str = "\
Runs a feedback law in closed loop on a plant and prints the run: the states, the
reference states and the errors at every control instant, the controls the plant
received (one segment per control period, in the format of `chaplygin simulate`), and
a summary.

--plot FILE: also draw the run into FILE (SVG, or PNG if it ends in .png): the reference
and the actual path of the contact point, the error against time (log10 |e| and its
components) and the applied controls.

Request (JSON object; unknown fields are refused):
  \"system\":   \"knife_edge\" | \"rolling_disk\" | \"rolling_sphere\" | \"knife_edge_dynamic\"
              (the last: states {\"x\", \"heading\", \"speed\", \"turn_rate\"}, controls
              {\"accel\", \"turn_accel\"}; its weights are 5 x 5 as the disk's)
  \"surface\":  the model's surface, as for `chaplygin simulate`
  \"disk_radius\": r                (rolling_disk only, required): the model's radius
  \"ball_radius\": r                (rolling_sphere only, required): the model's radius
  \"plant\"?:   {\"surface\"?: .., \"disk_radius\"?: r, \"ball_radius\"?: r}  the plant, if it
              differs from the model (default: the model); the controller sees only its
              measured state
  \"start\":    the plant's start, a state as for `simulate`, on the plant's Q to 1e-9
  \"reference\": {\"start\": <state>, \"segments\": [..]} (as for `simulate`, on the model's
              Q), or a `chaplygin plan` response unchanged (not with \"replan\" alone)
  \"goal\"?:    the goal of \"replan\" (required there, refused elsewhere), on the model's Q
  \"controller\": {\"kind\": \"lqr\", \"weights\"?: {\"state\"?: Q, \"control\"?: R, \"terminal\"?: Q_f},
                \"design\"?: \"continuous\" (default) | \"sampled\" (the discrete Riccati
                recursion over the control periods: for high gains under sample and hold),
                \"estimate_radius\"?: {\"window\": s} (rolling_sphere only, sampled design:
                the ball's radius estimated from the measured states over [0, s], then
                the feed-forward of the estimate; with \"replan\", re-planning with it)}
              each weight a number (times I), the diagonal, or the matrix (rows);
              Q, Q_f symmetric positive semi-definite, R positive definite; default
              knife_edge Q = Q_f = I, R = 0.05 I; rolling_disk Q = Q_f =
              diag(100, 100, 100, 1, 1), R = 0.002 I; rolling_sphere (5 x 5: contact
              point and attitude; the frame angle is a gauge) Q = I, R = 0.001 I,
              Q_f = 10 I; knife_edge_dynamic Q = diag(100, 100, 100, 1, 1),
              R = 0.002 I, Q_f = 10 Q
            | {\"kind\": \"geometric\", \"gains\"?: {\"along\"?: 2, \"cross\"?: 4, \"heading\"?: 4,
              \"integral\"?: 0 (along-track integral action, >= 0), \"cross_integral\"?:
              0 (cross-track integral action, >= 0), \"rate\"?: 10
              (rolling_disk only), \"min_speed\"?: 1e-6}}  (Kanayama's law; not for
              rolling_sphere)
            | {\"kind\": \"open_loop\"}   (replays the reference's controls: the baseline)
            | {\"kind\": \"replan\", \"periods_per_step\"?: 10, \"hold_tolerance\"?: 1e-10,
              \"track\"?: <an lqr, geometric or open_loop controller>}  plans from the
              measured state to \"goal\" (each plan step periods_per_step periods, even
              for rolling_disk) and applies the plan, re-planning at its end; with
              \"track\", tracks the reference first and re-plans from its end on
  \"control_period\": h > 0          sample and hold; at most the horizon
  \"horizon\"?: T                   default: the reference's duration (at most that);
              required by \"replan\" (with \"track\" it may be longer than the reference,
              which then rests at its end)
  \"reference_dt\"?: 5e-3            the reference's sampling (gains, Hermite lookup)
  \"disturbance\"?: {\"seed\"?: 0, \"measurement\"?: s, \"control_relative\"?: s,
              \"control_additive\"?: s, \"saturation\"?: <controls> (limits > 0),
              \"slip_rate\"?: kicks per unit time, \"slip_angle\"?: s (heading kicks; the
              ball's attitude about the normal)}
              Gaussian standard deviations >= 0, drawn each period from the seed
  \"integrator\"?: as for `simulate` (not \"exact\"): the plant and the reference

Response: {\"controller\", \"summary\": {\"initial_error\", \"final_error\", \"rms_error\",
           \"max_error\", \"control_effort\"}, \"start\", \"segments\": [{\"duration\",
           \"controls\"}, ..], \"times\", \"states\", \"reference_states\", \"errors\",
           \"error_names\", \"slips\"?: [{\"t\", \"angle\"}], \"gramian_singular_values\"? (lqr),
           \"replans\"? (replan: the times of the plans)}
  errors: e = local(q_ref, q) in the model's chart at each time; \"start\" and
  \"segments\" with the plant's surface and radius feed `chaplygin simulate`.
See docs/track.md for the full description.
";

/// The most control periods (or reference samples) a request may ask for.
pub const MAX_PERIODS: f64 = 1e6;

/// The default sampling interval of the reference.
pub const DEFAULT_REFERENCE_DT: f64 = 5e-3;

/// Which feedback law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The time-varying LQR tracker.
    Lqr,
    /// Kanayama's geometric tracker.
    Geometric,
    /// The open-loop replay of the reference's controls.
    OpenLoop,
    /// Point stabilisation by re-planning to `goal` (after tracking the reference, if
    /// `track` is given).
    Replan,
}

impl ControllerKind {
    /// The name in a request.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lqr => "lqr",
            Self::Geometric => "geometric",
            Self::OpenLoop => "open_loop",
            Self::Replan => "replan",
        }
    }
}

/// The default periods per plan step of the re-planning controller.
pub const DEFAULT_PERIODS_PER_STEP: u32 = 10;

/// The default hold tolerance of the re-planning controller.
pub const DEFAULT_HOLD_TOLERANCE: f64 = 1e-10;

/// The controller with its settings, read and sized for the system (weights are
/// `D x D` and `2 x 2`, `D = dim Q`).
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// `"lqr"`: the weights given (`None`: the system's default) and the design.
    Lqr {
        /// `Q`.
        state: Option<DMatrix<f64>>,
        /// `R`.
        control: Option<DMatrix<f64>>,
        /// `Q_f`.
        terminal: Option<DMatrix<f64>>,
        /// The design: continuous Riccati (default) or sampled-data for the request's
        /// control period.
        design: LqrDesign,
        /// The ball's radius estimated over `[0, window]` and its feed-forward applied
        /// from then on (`None`: the model's radius; the sampled design).
        estimate_radius: Option<f64>,
    },
    /// `"geometric"`.
    Geometric(KanayamaGains),
    /// `"open_loop"`.
    OpenLoop,
    /// `"replan"`: re-planning to the request's `goal`, every plan step
    /// `periods_per_step` control periods; after `track` has tracked the reference to
    /// its end, if given.
    Replan {
        /// Control periods per plan step.
        periods_per_step: u32,
        /// The distance to the goal under which the controller holds.
        hold_tolerance: f64,
        /// The tracker of the reference before the handover.
        track: Option<Box<ControllerSpec>>,
    },
}

impl ControllerSpec {
    /// The kind.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::Lqr { .. } => ControllerKind::Lqr,
            Self::Geometric(_) => ControllerKind::Geometric,
            Self::OpenLoop => ControllerKind::OpenLoop,
            Self::Replan { .. } => ControllerKind::Replan,
        }
    }
}

/// How the LQR gains are computed (docs/control.md, "The sampled design").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LqrDesign {
    /// The continuous Riccati equation, gains interpolated between reference samples.
    #[default]
    Continuous,
    /// The discrete Riccati recursion over the control periods of the sample-and-hold
    /// loop, one gain per period.
    Sampled,
}

/// The system, its model and plant parameters, the plant's start and the reference.
#[derive(Debug, Clone, PartialEq)]
pub enum Tracked {
    /// `"knife_edge"`.
    KnifeEdge {
        /// The plant's start.
        start: KnifeEdgeState,
        /// The reference's start.
        reference_start: KnifeEdgeState,
        /// The reference's schedule (the goal held for the horizon when the re-planning
        /// controller has no reference).
        segments: Vec<Segment<2>>,
        /// The re-planning controller's goal.
        goal: Option<KnifeEdgeState>,
    },
    /// `"rolling_disk"`.
    RollingDisk {
        /// The model's radius.
        disk_radius: f64,
        /// The plant's radius.
        plant_radius: f64,
        /// The plant's start.
        start: RollingDiskState,
        /// The reference's start.
        reference_start: RollingDiskState,
        /// The reference's schedule (the goal held for the horizon when the re-planning
        /// controller has no reference).
        segments: Vec<Segment<2>>,
        /// The re-planning controller's goal.
        goal: Option<RollingDiskState>,
    },
    /// `"knife_edge_dynamic"`.
    KnifeEdgeDynamic {
        /// The plant's start.
        start: KnifeEdgeDynamicState,
        /// The reference's start.
        reference_start: KnifeEdgeDynamicState,
        /// The reference's schedule (the goal held for the horizon when the re-planning
        /// controller has no reference).
        segments: Vec<Segment<2>>,
        /// The re-planning controller's goal.
        goal: Option<KnifeEdgeDynamicState>,
    },
    /// `"rolling_sphere"`.
    RollingSphere {
        /// The model's radius.
        ball_radius: f64,
        /// The plant's radius.
        plant_radius: f64,
        /// The plant's start.
        start: Box<RollingSphereStart>,
        /// The reference's start.
        reference_start: Box<RollingSphereStart>,
        /// The reference's schedule (`{"axis", "rate"}` segments are resolved on the
        /// reference's start when the run begins).
        segments: Vec<SphereSegment>,
        /// The re-planning controller's goal.
        goal: Option<Box<RollingSphereStart>>,
    },
}

/// A whole, validated `track` request.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The model's surface.
    pub surface: AnySurface,
    /// The plant's surface.
    pub plant_surface: AnySurface,
    /// The system, start and reference.
    pub system: Tracked,
    /// The controller.
    pub controller: ControllerSpec,
    /// The sample-and-hold period.
    pub control_period: f64,
    /// The run's length.
    pub horizon: f64,
    /// The reference's sampling interval.
    pub reference_dt: f64,
    /// The disturbances.
    pub disturbance: Disturbance<2>,
    /// How the plant and the reference are integrated.
    pub integrator: IntegratorSpec,
}

/// The top-level fields of a `track` request, read first so that a misspelt or a
/// missing field is reported before any value.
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
    #[serde(default, rename = "plant")]
    _plant: Option<IgnoredAny>,
    #[serde(rename = "start")]
    _start: IgnoredAny,
    #[serde(default, rename = "reference")]
    _reference: Option<IgnoredAny>,
    #[serde(default, rename = "goal")]
    _goal: Option<IgnoredAny>,
    #[serde(rename = "controller")]
    _controller: IgnoredAny,
    #[serde(rename = "control_period")]
    _control_period: IgnoredAny,
    #[serde(default, rename = "horizon")]
    _horizon: Option<IgnoredAny>,
    #[serde(default, rename = "reference_dt")]
    _reference_dt: Option<IgnoredAny>,
    #[serde(default, rename = "disturbance")]
    _disturbance: Option<IgnoredAny>,
    #[serde(default, rename = "integrator")]
    _integrator: Option<IgnoredAny>,
}

/// `"plant"` as written.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a plant {\"surface\"?, \"disk_radius\"?, \"ball_radius\"?}"
)]
struct PlantJson {
    #[serde(default, deserialize_with = "present")]
    surface: Option<Value>,
    #[serde(default, deserialize_with = "present")]
    disk_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    ball_radius: Option<Positive>,
}

/// `"reference"`: `{"start", "segments"}`, or a `plan` response, whose other fields are
/// read and ignored.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a reference {\"start\", \"segments\"} or a plan response"
)]
struct ReferenceJson<S, C> {
    start: S,
    segments: Segments<C>,
    #[serde(default, rename = "waypoints")]
    _waypoints: Option<IgnoredAny>,
    #[serde(default, rename = "final")]
    _final: Option<IgnoredAny>,
    #[serde(default, rename = "error")]
    _error: Option<IgnoredAny>,
    #[serde(default, rename = "flags")]
    _flags: Option<IgnoredAny>,
    #[serde(default, rename = "info")]
    _info: Option<IgnoredAny>,
    #[serde(default, rename = "goal")]
    _goal: Option<IgnoredAny>,
}

/// `"disturbance"` as written, with the saturation limits as the system's controls.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a disturbance {\"seed\"?, \"measurement\"?, \"control_relative\"?, \"control_additive\"?, \"saturation\"?, \"slip_rate\"?, \"slip_angle\"?}",
    bound = "C: Deserialize<'de>"
)]
struct DisturbanceJson<C> {
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    measurement: Option<NonNegative>,
    #[serde(default)]
    control_relative: Option<NonNegative>,
    #[serde(default)]
    control_additive: Option<NonNegative>,
    #[serde(default, deserialize_with = "present")]
    saturation: Option<C>,
    #[serde(default)]
    slip_rate: Option<NonNegative>,
    #[serde(default)]
    slip_angle: Option<NonNegative>,
}

/// A `track` request as written, for a system with state `S`, segment controls `C` and
/// saturation limits `L` (`"system"`, `"surface"` and `"controller"` are read apart).
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a request object",
    bound = "S: Deserialize<'de>, C: Deserialize<'de>, L: Deserialize<'de>"
)]
struct Body<S, C, L> {
    #[serde(rename = "system")]
    _system: IgnoredAny,
    #[serde(rename = "surface")]
    _surface: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    disk_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    ball_radius: Option<Positive>,
    #[serde(default)]
    plant: Option<PlantJson>,
    start: S,
    #[serde(default, deserialize_with = "present")]
    reference: Option<ReferenceJson<S, C>>,
    #[serde(default, deserialize_with = "present")]
    goal: Option<S>,
    #[serde(rename = "controller")]
    _controller: IgnoredAny,
    control_period: Positive,
    #[serde(default)]
    horizon: Option<Positive>,
    #[serde(default)]
    reference_dt: Option<Positive>,
    #[serde(default)]
    disturbance: Option<DisturbanceJson<L>>,
    #[serde(default)]
    integrator: Option<IntegratorJson>,
}

/// The ball's saturation limits `{"omega1", "omega2"}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "rolling-sphere limits {\"omega1\", \"omega2\"}"
)]
struct BallRatesJson {
    omega1: Finite,
    omega2: Finite,
}

/// `{"kind": "lqr", "weights"?, "design"?, "estimate_radius"?}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an LQR controller {\"kind\", \"weights\"?, \"design\"?, \"estimate_radius\"?}"
)]
struct LqrJson {
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
    #[serde(default)]
    weights: Option<WeightsJson>,
    #[serde(default, deserialize_with = "present")]
    design: Option<LqrDesign>,
    #[serde(default, deserialize_with = "present")]
    estimate_radius: Option<EstimateRadiusJson>,
}

/// `{"window": s}`: the ball's radius estimated over `[0, s]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a radius estimate {\"window\"}")]
struct EstimateRadiusJson {
    window: Positive,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "weights {\"state\"?, \"control\"?, \"terminal\"?}"
)]
struct WeightsJson {
    #[serde(default, deserialize_with = "present")]
    state: Option<Value>,
    #[serde(default, deserialize_with = "present")]
    control: Option<Value>,
    #[serde(default, deserialize_with = "present")]
    terminal: Option<Value>,
}

/// `{"kind": "geometric", "gains"?}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a geometric controller {\"kind\", \"gains\"?}"
)]
struct GeometricJson {
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
    #[serde(default)]
    gains: Option<GainsJson>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "gains {\"along\"?, \"cross\"?, \"heading\"?, \"integral\"?, \"cross_integral\"?, \"rate\"?, \"min_speed\"?}"
)]
struct GainsJson {
    #[serde(default)]
    along: Option<Positive>,
    #[serde(default)]
    cross: Option<Positive>,
    #[serde(default)]
    heading: Option<Positive>,
    #[serde(default)]
    integral: Option<NonNegative>,
    #[serde(default)]
    cross_integral: Option<NonNegative>,
    #[serde(default, deserialize_with = "present")]
    rate: Option<Positive>,
    #[serde(default)]
    min_speed: Option<Positive>,
}

/// `{"kind": "replan", "periods_per_step"?, "hold_tolerance"?, "track"?}`.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a re-planning controller {\"kind\", \"periods_per_step\"?, \"hold_tolerance\"?, \"track\"?}"
)]
struct ReplanJson {
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
    #[serde(default)]
    periods_per_step: Option<Count>,
    #[serde(default)]
    hold_tolerance: Option<NonNegative>,
    #[serde(default, deserialize_with = "present")]
    track: Option<Value>,
}

/// `{"kind": "open_loop"}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an open-loop controller {\"kind\"}")]
struct OpenLoopJson {
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
}

/// A weight at `field`: a number `w` (`w I`), `k` diagonal entries, or a `k x k` matrix
/// given row by row.
fn weight(value: &Value, k: usize, field: &str) -> Result<DMatrix<f64>, ApiError> {
    let bad = || {
        ApiError::invalid(
            field,
            format!(
                "expected a number (times I), {k} diagonal entries or a {k} x {k} matrix (rows), got {}",
                quote(value)
            ),
        )
    };
    let number = |v: &Value, at: &str| from_value_at::<Finite>(v.clone(), at).map(Finite::get);
    match value {
        Value::Number(_) => Ok(DMatrix::identity(k, k) * number(value, field)?),
        Value::Array(rows) if rows.len() == k && rows.iter().all(Value::is_number) => {
            let diagonal = rows
                .iter()
                .enumerate()
                .map(|(i, v)| number(v, &format!("{field}[{i}]")))
                .collect::<Result<Vec<f64>, _>>()?;
            Ok(DMatrix::from_diagonal(&nalgebra::DVector::from_vec(
                diagonal,
            )))
        }
        Value::Array(rows) if rows.len() == k => {
            let mut m = DMatrix::zeros(k, k);
            for (i, row) in rows.iter().enumerate() {
                let Value::Array(entries) = row else {
                    return Err(bad());
                };
                if entries.len() != k {
                    return Err(bad());
                }
                for (j, v) in entries.iter().enumerate() {
                    if let Some(slot) = m.get_mut((i, j)) {
                        *slot = number(v, &format!("{field}[{i}][{j}]"))?;
                    }
                }
            }
            Ok(m)
        }
        _ => Err(bad()),
    }
}

/// The `"controller"` object at `at` for `system` (`dimension = dim Q`).
fn controller(
    value: &Value,
    system: SystemKind,
    dimension: usize,
    at: &str,
) -> Result<ControllerSpec, ApiError> {
    if !value.is_object() {
        return Err(ApiError::invalid(
            at,
            format!("expected an object {{\"kind\": ..}}, got {}", quote(value)),
        ));
    }
    let kind: ControllerKind = from_value_at(
        value
            .get("kind")
            .cloned()
            .ok_or_else(|| ApiError::invalid(at, "missing field `kind`"))?,
        &format!("{at}.kind"),
    )?;
    match kind {
        ControllerKind::Lqr => {
            let c: LqrJson = from_value_at(value.clone(), at)?;
            let w = c.weights.unwrap_or(WeightsJson {
                state: None,
                control: None,
                terminal: None,
            });
            let read = |v: &Option<Value>, k: usize, name: &str| {
                v.as_ref()
                    .map(|v| weight(v, k, &format!("{at}.weights.{name}")))
                    .transpose()
            };
            let estimate_radius = c.estimate_radius.map(|e| e.window.get());
            if let Some(window) = estimate_radius {
                if system != SystemKind::RollingSphere {
                    return Err(ApiError::invalid(
                        format!("{at}.estimate_radius"),
                        format!(
                            "{{\"window\": {}}} given, but the radius estimate applies to rolling_sphere only, not {}",
                            json::num(window),
                            system.as_str()
                        ),
                    ));
                }
                if c.design == Some(LqrDesign::Continuous) {
                    return Err(ApiError::invalid(
                        format!("{at}.design"),
                        "\"continuous\" given, but \"estimate_radius\" needs the sampled design (its feed-forward is over the control periods): give \"sampled\" or leave it out",
                    ));
                }
            }
            let design = match (c.design, estimate_radius) {
                (Some(design), _) => design,
                (None, Some(_)) => LqrDesign::Sampled,
                (None, None) => LqrDesign::default(),
            };
            Ok(ControllerSpec::Lqr {
                state: read(&w.state, dimension, "state")?,
                control: read(&w.control, 2, "control")?,
                terminal: read(&w.terminal, dimension, "terminal")?,
                design,
                estimate_radius,
            })
        }
        ControllerKind::Geometric => {
            let c: GeometricJson = from_value_at(value.clone(), at)?;
            let mut gains = KanayamaGains::default();
            if let Some(g) = c.gains {
                let rates = matches!(
                    system,
                    SystemKind::RollingDisk | SystemKind::KnifeEdgeDynamic
                );
                if let (Some(rate), false) = (g.rate, rates) {
                    return Err(ApiError::invalid(
                        format!("{at}.gains.rate"),
                        format!(
                            "{} given, but the rate loop applies to rolling_disk and knife_edge_dynamic only, not {}",
                            json::num(rate.get()),
                            system.as_str()
                        ),
                    ));
                }
                let set = |slot: &mut f64, v: Option<Positive>| {
                    if let Some(v) = v {
                        *slot = v.get();
                    }
                };
                set(&mut gains.along, g.along);
                set(&mut gains.cross, g.cross);
                set(&mut gains.heading, g.heading);
                set(&mut gains.rate, g.rate);
                set(&mut gains.min_speed, g.min_speed);
                if let Some(k_i) = g.integral {
                    gains.integral = k_i.get();
                }
                if let Some(k_iy) = g.cross_integral {
                    gains.cross_integral = k_iy.get();
                }
            }
            Ok(ControllerSpec::Geometric(gains))
        }
        ControllerKind::OpenLoop => {
            from_value_at::<OpenLoopJson>(value.clone(), at)?;
            Ok(ControllerSpec::OpenLoop)
        }
        ControllerKind::Replan => {
            let c: ReplanJson = from_value_at(value.clone(), at)?;
            let periods_per_step = match c.periods_per_step {
                None => DEFAULT_PERIODS_PER_STEP,
                Some(k) => u32::try_from(k.get()).map_err(|_| {
                    ApiError::invalid(
                        format!("{at}.periods_per_step"),
                        format!("{} is more than {}", k.get(), u32::MAX),
                    )
                })?,
            };
            let track = match &c.track {
                None => None,
                Some(v) => {
                    let inner_at = format!("{at}.track");
                    let inner = controller(v, system, dimension, &inner_at)?;
                    if inner.kind() == ControllerKind::Replan {
                        return Err(ApiError::invalid(
                            format!("{inner_at}.kind"),
                            "\"replan\" does not track a reference: give \"lqr\", \"geometric\" or \"open_loop\"",
                        ));
                    }
                    Some(Box::new(inner))
                }
            };
            Ok(ControllerSpec::Replan {
                periods_per_step,
                hold_tolerance: c
                    .hold_tolerance
                    .map_or(DEFAULT_HOLD_TOLERANCE, NonNegative::get),
                track,
            })
        }
    }
}

/// What [`Request::from_value`] reads per system before the parts shared by both.
struct Common {
    plant: Option<PlantJson>,
    control_period: Positive,
    horizon: Option<Positive>,
    reference_dt: Option<Positive>,
    disturbance: Disturbance<2>,
    integrator: Option<IntegratorJson>,
}

/// The controls of a system as the vector `u` (the saturation limits).
trait ControlsVector {
    fn vector(&self) -> Vector2<f64>;
}

impl ControlsVector for KnifeEdgeControls {
    fn vector(&self) -> Vector2<f64> {
        self.0
    }
}

impl ControlsVector for RollingDiskControls {
    fn vector(&self) -> Vector2<f64> {
        self.0
    }
}

impl ControlsVector for KnifeEdgeDynamicControls {
    fn vector(&self) -> Vector2<f64> {
        self.0
    }
}

impl ControlsVector for BallRatesJson {
    fn vector(&self) -> Vector2<f64> {
        Vector2::new(self.omega1.get(), self.omega2.get())
    }
}

fn body<S: DeserializeOwned, C: DeserializeOwned, L: DeserializeOwned + ControlsVector>(
    value: Value,
) -> Result<(Body<S, C, L>, Common), ApiError> {
    let mut b: Body<S, C, L> = from_value_at(value, "")?;
    let mut disturbance = Disturbance::default();
    if let Some(d) = b.disturbance.take() {
        disturbance.seed = d.seed.unwrap_or(0);
        disturbance.measurement = d.measurement.map_or(0.0, NonNegative::get);
        disturbance.control_relative = d.control_relative.map_or(0.0, NonNegative::get);
        disturbance.control_additive = d.control_additive.map_or(0.0, NonNegative::get);
        disturbance.saturation = d.saturation.map(|c| c.vector());
        disturbance.slip_rate = d.slip_rate.map_or(0.0, NonNegative::get);
        disturbance.slip_angle = d.slip_angle.map_or(0.0, NonNegative::get);
    }
    let common = Common {
        plant: b.plant.take(),
        control_period: b.control_period,
        horizon: b.horizon,
        reference_dt: b.reference_dt,
        disturbance,
        integrator: b.integrator.take(),
    };
    Ok((b, common))
}

/// The reference's start and schedule and the goal of a request: the reference as
/// given; or, for the re-planning controller without `track`, the goal held at zero
/// controls for the horizon (which that controller requires).
/// (The reference's start is `None` where it is the goal.)
type ReferenceParts<S, G> = (Option<S>, Vec<G>, Option<S>);

fn reference_of<S, G>(
    given: Option<(S, Vec<G>)>,
    goal: Option<S>,
    spec: &ControllerSpec,
    horizon: Option<Positive>,
    rest: fn(f64) -> G,
) -> Result<ReferenceParts<S, G>, ApiError> {
    let ControllerSpec::Replan { track, .. } = spec else {
        if goal.is_some() {
            return Err(ApiError::invalid(
                "goal",
                format!(
                    "given, but only the \"replan\" controller uses it, not {:?}",
                    spec.kind().as_str()
                ),
            ));
        }
        let (start, segments) =
            given.ok_or_else(|| ApiError::invalid("request", "missing field `reference`"))?;
        return Ok((Some(start), segments, None));
    };
    let goal = goal.ok_or_else(|| {
        ApiError::invalid(
            "request",
            "missing field `goal` (the \"replan\" controller's goal, a state as for `simulate`)",
        )
    })?;
    let horizon = horizon.ok_or_else(|| {
        ApiError::invalid(
            "request",
            "missing field `horizon` (the run's length, required by the \"replan\" controller)",
        )
    })?;
    match (given, track) {
        (Some((start, segments)), Some(_)) => Ok((Some(start), segments, Some(goal))),
        (None, None) => Ok((None, vec![rest(horizon.get())], Some(goal))),
        (None, Some(_)) => Err(ApiError::invalid(
            "request",
            "missing field `reference` (controller.track tracks it before re-planning)",
        )),
        (Some(_), None) => Err(ApiError::invalid(
            "reference",
            "given, but the \"replan\" controller without `track` plans from the measured state: give controller.track to track the reference first",
        )),
    }
}

/// Zero controls for `duration`: the goal held by the re-planning controller alone.
/// A request's states in the system's types: the plant's start, the reference's start
/// (the goal's when the re-planning controller has no reference), its schedule and the
/// goal ([`reference_of`]).
struct States<S> {
    start: S,
    reference_start: S,
    segments: Vec<Segment<2>>,
    goal: Option<S>,
}

/// [`States`] of the states as written (`J`) and the given reference.
fn states<J: Into<S>, S: Copy>(
    start: J,
    given: Option<(J, Vec<Segment<2>>)>,
    goal: Option<J>,
    controller: &ControllerSpec,
    horizon: Option<Positive>,
) -> Result<States<S>, ApiError> {
    let (reference_start, segments, goal) =
        reference_of(given, goal, controller, horizon, at_rest)?;
    let goal: Option<S> = goal.map(Into::into);
    Ok(States {
        start: start.into(),
        reference_start: reference_start
            .map(Into::into)
            .or(goal)
            .ok_or_else(|| ApiError::invalid("request", "missing field `reference`"))?,
        segments,
        goal,
    })
}

fn at_rest(duration: f64) -> Segment<2> {
    Segment::new(duration, Vector2::zeros())
}

/// The periods (or samples) of `span / step`, refused above [`MAX_PERIODS`].
fn count_check(span: f64, step: f64, field: &str, what: &str) -> Result<(), ApiError> {
    let count = span / step;
    if json::at_most(count, MAX_PERIODS) {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            format!(
                "{} gives {count:e} {what} over {}, more than the limit {MAX_PERIODS:e}",
                json::num(step),
                json::num(span)
            ),
        ))
    }
}

impl Request {
    /// Parses and validates a request from JSON text.
    pub fn from_json_text(text: &str) -> Result<Self, ApiError> {
        Self::from_value(json::parse_text(text)?)
    }

    /// Parses and validates a request from a JSON value (everything but the checks
    /// against `Q`, which [`run`] does).
    pub fn from_value(value: Value) -> Result<Self, ApiError> {
        let (system, surface) = sim::head::<Fields>(&value)?;
        // The weights' size: dim Q, less the ball's frame angle (a gauge).
        let dimension = match system {
            SystemKind::KnifeEdge => 3,
            SystemKind::RollingDisk | SystemKind::RollingSphere | SystemKind::KnifeEdgeDynamic => 5,
            other @ (SystemKind::RollingSphereDynamic | SystemKind::BallGravity) => {
                return Err(ApiError::invalid(
                    "system",
                    format!(
                        "\"{other}\" has no tracker yet: track \"knife_edge\", \"rolling_disk\", \"rolling_sphere\" or \"knife_edge_dynamic\""
                    ),
                ));
            }
        };
        let controller = controller(
            value.get("controller").unwrap_or(&Value::Null),
            system,
            dimension,
            "controller",
        )?;
        if system == SystemKind::RollingSphere {
            let geometric = match &controller {
                ControllerSpec::Geometric(_) => Some("controller.kind"),
                ControllerSpec::Replan { track: Some(t), .. }
                    if t.kind() == ControllerKind::Geometric =>
                {
                    Some("controller.track.kind")
                }
                _ => None,
            };
            if let Some(field) = geometric {
                return Err(ApiError::invalid(
                    field,
                    "\"geometric\" (Kanayama's law) applies to knife_edge and rolling_disk, not rolling_sphere: give \"lqr\", \"open_loop\" or \"replan\"",
                ));
            }
        }
        let (tracked, common) = match system {
            SystemKind::KnifeEdge => {
                let (b, common): (
                    Body<KnifeEdgeStateJson, KnifeEdgeControls, KnifeEdgeControls>,
                    _,
                ) = body(value)?;
                let given = b.reference.map(|r| (r.start, r.segments.schedule()));
                let s = states(b.start, given, b.goal, &controller, common.horizon)?;
                let tracked = Tracked::KnifeEdge {
                    start: s.start,
                    reference_start: s.reference_start,
                    segments: s.segments,
                    goal: s.goal,
                };
                (tracked, common)
            }
            SystemKind::KnifeEdgeDynamic => {
                let (b, common): (
                    Body<
                        KnifeEdgeDynamicStateJson,
                        KnifeEdgeDynamicControls,
                        KnifeEdgeDynamicControls,
                    >,
                    _,
                ) = body(value)?;
                let given = b.reference.map(|r| (r.start, r.segments.schedule()));
                let s = states(b.start, given, b.goal, &controller, common.horizon)?;
                let tracked = Tracked::KnifeEdgeDynamic {
                    start: s.start,
                    reference_start: s.reference_start,
                    segments: s.segments,
                    goal: s.goal,
                };
                (tracked, common)
            }
            SystemKind::RollingSphere => {
                let (b, common): (Body<RollingSphereStart, SphereControls, BallRatesJson>, _) =
                    body(value)?;
                let ball_radius = sim::radius(b.ball_radius, "ball_radius")?;
                let plant_radius = common
                    .plant
                    .as_ref()
                    .and_then(|p| p.ball_radius)
                    .map_or(ball_radius, Positive::get);
                let given = b.reference.map(|r| (r.start, r.segments.schedule()));
                let (reference_start, segments, goal) =
                    reference_of(given, b.goal, &controller, common.horizon, |duration| {
                        SphereSegment {
                            duration,
                            controls: SphereControls::Rates(Vector2::zeros()),
                        }
                    })?;
                let tracked = Tracked::RollingSphere {
                    ball_radius,
                    plant_radius,
                    start: Box::new(b.start),
                    reference_start: Box::new(reference_start.or(goal).ok_or_else(|| {
                        ApiError::invalid("request", "missing field `reference`")
                    })?),
                    segments,
                    goal: goal.map(Box::new),
                };
                (tracked, common)
            }
            _ => {
                let (b, common): (
                    Body<RollingDiskStateJson, RollingDiskControls, RollingDiskControls>,
                    _,
                ) = body(value)?;
                let disk_radius = sim::radius(b.disk_radius, "disk_radius")?;
                let plant_radius = common
                    .plant
                    .as_ref()
                    .and_then(|p| p.disk_radius)
                    .map_or(disk_radius, Positive::get);
                let given = b.reference.map(|r| (r.start, r.segments.schedule()));
                let s = states(b.start, given, b.goal, &controller, common.horizon)?;
                let tracked = Tracked::RollingDisk {
                    disk_radius,
                    plant_radius,
                    start: s.start,
                    reference_start: s.reference_start,
                    segments: s.segments,
                    goal: s.goal,
                };
                (tracked, common)
            }
        };
        let plant = common.plant.unwrap_or(PlantJson {
            surface: None,
            disk_radius: None,
            ball_radius: None,
        });
        for (field, radius, owner) in [
            (
                "plant.disk_radius",
                plant.disk_radius,
                SystemKind::RollingDisk,
            ),
            (
                "plant.ball_radius",
                plant.ball_radius,
                SystemKind::RollingSphere,
            ),
        ] {
            if let (Some(r), true) = (radius, system != owner) {
                return Err(ApiError::invalid(
                    field,
                    format!(
                        "{} given, but it applies to {owner} only, not {system}",
                        json::num(r.get())
                    ),
                ));
            }
        }
        let plant_surface = match plant.surface {
            Some(v) => surface::from_json(v, "plant.surface")?,
            None => surface.clone(),
        };
        let integrator = sim::integrator(common.integrator, system)?;
        if integrator.method == MethodName::Rkmk4 {
            return Err(ApiError::invalid(
                "integrator.method",
                "\"rkmk4\" is not available in closed loop: give \"dop853\" (default), \"dopri5\" or \"rk4\"",
            ));
        }
        if integrator.method == MethodName::Exact {
            return Err(ApiError::invalid(
                "integrator.method",
                "\"exact\" steps whole segments in closed form and is not available in closed loop: give \"dop853\" (default), \"dopri5\" or \"rk4\"",
            ));
        }
        let total: f64 = match &tracked {
            Tracked::KnifeEdge { segments, .. }
            | Tracked::RollingDisk { segments, .. }
            | Tracked::KnifeEdgeDynamic { segments, .. } => {
                segments.iter().map(|s| s.duration).sum()
            }
            Tracked::RollingSphere { segments, .. } => segments.iter().map(|s| s.duration).sum(),
        };
        if !(total.is_finite() && total > 0.0) {
            return Err(ApiError::invalid(
                "reference.segments",
                format!(
                    "the total duration {} must be finite and > 0",
                    json::num(total)
                ),
            ));
        }
        let horizon = common.horizon.map_or(total, Positive::get);
        // A horizon longer than the reference by rounding is its end. The re-planning
        // controller holds the reference at its end after it.
        let replan = controller.kind() == ControllerKind::Replan;
        if horizon > total * (1.0 + 1e-12) && !replan {
            return Err(ApiError::invalid(
                "horizon",
                format!(
                    "{} is longer than the reference ({})",
                    json::num(horizon),
                    json::num(total)
                ),
            ));
        }
        let horizon = if replan { horizon } else { horizon.min(total) };
        let control_period = common.control_period.get();
        if control_period > horizon {
            return Err(ApiError::invalid(
                "control_period",
                format!(
                    "{} is longer than the horizon {}",
                    json::num(control_period),
                    json::num(horizon)
                ),
            ));
        }
        count_check(horizon, control_period, "control_period", "periods")?;
        let reference_dt = common
            .reference_dt
            .map_or(DEFAULT_REFERENCE_DT, Positive::get);
        count_check(total.max(horizon), reference_dt, "reference_dt", "samples")?;
        let disturbance = common.disturbance;
        if let Some(limits) = &disturbance.saturation {
            let names = system.control_names();
            if let Some((name, l)) = names.iter().zip(limits.iter()).find(|(_, l)| **l <= 0.0) {
                return Err(ApiError::invalid(
                    format!("disturbance.saturation.{name}"),
                    format!("{} must be > 0 (a limit |u| <= limit)", json::num(*l)),
                ));
            }
        }
        Ok(Self {
            surface,
            plant_surface,
            system: tracked,
            controller,
            control_period,
            horizon,
            reference_dt,
            disturbance,
            integrator,
        })
    }
}

/// The controls of one applied segment, named as the system names them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlsOut {
    /// The system's control names.
    pub names: [&'static str; 2],
    /// The values.
    pub values: [f64; 2],
}

impl Serialize for ControlsOut {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(2))?;
        for (name, value) in self.names.iter().zip(&self.values) {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// One control period: what the plant received, held for `duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentOut {
    /// How long.
    pub duration: f64,
    /// The controls.
    pub controls: ControlsOut,
}

/// The summary of a run; errors are `|e|` in the model's chart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// `|e(0)|`.
    pub initial_error: f64,
    /// `|e(T)|`.
    pub final_error: f64,
    /// `sqrt(mean |e(t_k)|^2)` over the control instants.
    pub rms_error: f64,
    /// `max |e(t_k)|`.
    pub max_error: f64,
    /// `int_0^T |u|^2 dt` of the applied controls.
    pub control_effort: f64,
}

/// The response of `chaplygin track`, for a system whose states are written as `S`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackOut<S> {
    /// The controller that ran.
    pub controller: ControllerKind,
    /// The summary.
    pub summary: Summary,
    /// The plant's start as integrated (after any projection onto `Q`).
    pub start: S,
    /// The applied controls, one segment per control period.
    pub segments: Vec<SegmentOut>,
    /// The control instants `0, h, 2h, .., T`.
    pub times: Vec<f64>,
    /// The plant's state at each time.
    pub states: Vec<S>,
    /// The reference's state at each time.
    pub reference_states: Vec<S>,
    /// `e = local(q_ref, q)` at each time.
    pub errors: Vec<Vec<f64>>,
    /// The names of the error components.
    pub error_names: Vec<&'static str>,
    /// The heading kicks of the slip disturbance (none: not written).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub slips: Vec<SlipOut>,
    /// LQR: the singular values of the reachability Gramian over the reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gramian_singular_values: Option<Vec<f64>>,
    /// Re-planning: the times at which a plan was made from the measured state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replans: Option<Vec<f64>>,
}

/// One heading kick: at the end of the period ending at `t`, by `angle` about the
/// normal (the state reported at `t` is after it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlipOut {
    /// When.
    pub t: f64,
    /// The angle (radians).
    pub angle: f64,
}

/// The response of either system.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum TrackResponse {
    /// `"knife_edge"`.
    KnifeEdge(TrackOut<KnifeEdgeJson>),
    /// `"rolling_disk"`.
    RollingDisk(TrackOut<RollingDiskJson>),
    /// `"rolling_sphere"`.
    RollingSphere(TrackOut<RollingSphereJson>),
    /// `"knife_edge_dynamic"`.
    KnifeEdgeDynamic(TrackOut<KnifeEdgeDynamicJson>),
}

/// A finished run: the response, and what a figure of it draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The response, as `chaplygin track` prints it.
    pub response: TrackResponse,
    /// The applied controls as integrator segments.
    pub schedule: Vec<Segment<2>>,
    /// The system's control names.
    pub control_names: [&'static str; 2],
    /// The plant's contact point at each control instant.
    pub actual_path: Vec<[f64; 3]>,
    /// The reference's contact point at each of its samples up to the horizon.
    pub reference_path: Vec<[f64; 3]>,
    /// The control instants.
    pub times: Vec<f64>,
    /// The error at each control instant.
    pub errors: Vec<Vec<f64>>,
    /// `|e|` over the tracked components at each control instant (all but a gauge, the
    /// ball's frame angle): the norm the summary's errors are of.
    pub error_norms: Vec<f64>,
    /// The names of the error components.
    pub error_names: Vec<&'static str>,
}

/// The error components of the knife edge's chart (the disk adds its two rates).
pub(crate) const KNIFE_ERRORS: [&str; 3] = ["along_track", "cross_track", "heading"];
/// The dynamic knife edge's error names: the pose, then the rates.
pub(crate) const DYNAMIC_ERRORS: [&str; 5] = [
    "along_track",
    "cross_track",
    "heading",
    "speed",
    "turn_rate",
];
pub(crate) const DISK_ERRORS: [&str; 5] = [
    "along_track",
    "cross_track",
    "heading",
    "roll_rate",
    "steer_rate",
];
/// The ball's chart: the contact point along the reference's `gamma` and `sigma`, the
/// attitude's rotation vector `log(R R_ref^T)` and the frame angle (a gauge).
pub(crate) const BALL_ERRORS: [&str; 6] = [
    "along_track",
    "cross_track",
    "attitude1",
    "attitude2",
    "attitude3",
    "frame_angle",
];

/// A control-layer error as the request field it concerns.
pub(crate) fn control_error(error: ControlError) -> ApiError {
    match error {
        ControlError::InvalidSetting {
            setting,
            value,
            requirement,
        } => {
            let field = if setting.starts_with("weights.") || setting.starts_with("gains.") {
                format!("controller.{setting}")
            } else {
                match setting {
                    "sample_dt" => "reference_dt".to_owned(),
                    "reference duration" => "reference.segments".to_owned(),
                    "control_period" | "horizon" => setting.to_owned(),
                    "periods_per_step" | "hold_tolerance" => format!("controller.{setting}"),
                    "window" => "controller.estimate_radius.window".to_owned(),
                    s if s.starts_with("disturbance.") => s.to_owned(),
                    _ => "controller".to_owned(),
                }
            };
            ApiError::invalid(field, format!("{} {requirement}", json::num(value)))
        }
        e @ (ControlError::Uncontrollable { .. } | ControlError::RiccatiBlowUp { .. }) => {
            ApiError::invalid("reference", format!("not trackable by LQR: {e}"))
        }
        e @ ControlError::Plan(_) => ApiError::invalid("goal", e.to_string()),
        e @ ControlError::NotIdentifiable { .. } => {
            ApiError::invalid("controller.estimate_radius", e.to_string())
        }
        e @ ControlError::ReferenceAtRest { .. } => {
            ApiError::invalid("controller.kind", format!("\"geometric\": {e}"))
        }
        ControlError::Integrator(e) => ApiError::Integration(e),
        e @ ControlError::PlantIntegration { .. } => ApiError::invalid("controller", e.to_string()),
        ControlError::System(e) => ApiError::invalid("start", e.to_string()),
        other => ApiError::invalid("request", other.to_string()),
    }
}

/// `error` with its field under `from` moved under `to` (a nested controller's errors).
fn moved(error: ApiError, from: &str, to: &str) -> ApiError {
    match error {
        ApiError::Invalid { field, message } => match field.strip_prefix(from) {
            Some(rest) => ApiError::Invalid {
                field: format!("{to}{rest}"),
                message,
            },
            None => ApiError::Invalid { field, message },
        },
        other => other,
    }
}

/// `m` as a `K x L` matrix (its size was checked when it was read).
fn fixed<const K: usize, const L: usize>(m: &DMatrix<f64>) -> SMatrix<f64, K, L> {
    SMatrix::from_fn(|i, j| m.get((i, j)).copied().unwrap_or(0.0))
}

/// The plant's and the reference's start, each checked on its `Q` and projected when
/// the integrator projects.
fn project<Sys: ConfigurationManifold<N>, const N: usize>(
    system: &Sys,
    q: SVector<f64, N>,
    spec: &IntegratorSpec,
    field: &str,
) -> Result<SVector<f64, N>, ApiError> {
    if spec.config.project {
        system
            .project(&q)
            .map_err(|e| ApiError::invalid(field, e.to_string()))
    } else {
        Ok(q)
    }
}

fn x_of<const N: usize>(q: &SVector<f64, N>) -> [f64; 3] {
    [q[0], q[1], q[2]]
}

/// A system's geometric tracker: Kanayama's law for the knife edge and the disk; none
/// for the ball (refused when the request is read, and here again).
pub(crate) trait GeometricLaw<const N: usize>: Sized + EstimatedLaw<N> {
    /// The tracker.
    type Tracker: Controller<N, 2>;
    /// The tracker of `reference` with `gains`.
    fn geometric(
        reference: &Reference<Self, N, 2>,
        gains: KanayamaGains,
    ) -> Result<Self::Tracker, ApiError>;
}

impl GeometricLaw<6> for KnifeEdge<AnySurface> {
    type Tracker = GeometricTracker<Self, 6, 2>;
    fn geometric(
        reference: &Reference<Self, 6, 2>,
        gains: KanayamaGains,
    ) -> Result<Self::Tracker, ApiError> {
        GeometricTracker::new(reference.clone(), gains).map_err(control_error)
    }
}

impl GeometricLaw<8> for RollingDisk<AnySurface> {
    type Tracker = GeometricTracker<Self, 8, 2>;
    fn geometric(
        reference: &Reference<Self, 8, 2>,
        gains: KanayamaGains,
    ) -> Result<Self::Tracker, ApiError> {
        GeometricTracker::new(reference.clone(), gains).map_err(control_error)
    }
}

impl GeometricLaw<8> for KnifeEdgeDynamic<AnySurface> {
    type Tracker = GeometricTracker<Self, 8, 2>;
    fn geometric(
        reference: &Reference<Self, 8, 2>,
        gains: KanayamaGains,
    ) -> Result<Self::Tracker, ApiError> {
        GeometricTracker::new(reference.clone(), gains).map_err(control_error)
    }
}

/// The LQR with an estimated parameter of a request: its weights as read (`None`: the
/// system's default), the estimation window, the control period, and the re-planning
/// after the reference (`(goal, periods per step, hold tolerance)`), if any.
pub(crate) struct EstimatedSpec<'a, const N: usize> {
    state: Option<&'a DMatrix<f64>>,
    control: Option<&'a DMatrix<f64>>,
    terminal: Option<&'a DMatrix<f64>>,
    window: f64,
    period: f64,
    replanning: Option<(&'a SVector<f64, N>, u32, f64)>,
}

impl<'a, const N: usize> EstimatedSpec<'a, N> {
    /// The estimated LQR that `spec` asks for, if it does: an LQR with
    /// `estimate_radius`, with the control `period` and the re-planning after the
    /// reference.
    fn of(
        spec: &'a ControllerSpec,
        period: f64,
        replanning: Option<(&'a SVector<f64, N>, u32, f64)>,
    ) -> Option<Self> {
        let ControllerSpec::Lqr {
            state,
            control,
            terminal,
            estimate_radius: Some(window),
            ..
        } = spec
        else {
            return None;
        };
        Some(Self {
            state: state.as_ref(),
            control: control.as_ref(),
            terminal: terminal.as_ref(),
            window: *window,
            period,
            replanning,
        })
    }
}

/// A controller with an estimated parameter, as [`Law`] steps it.
pub(crate) trait EstimatedController<const N: usize>: Send + Sync {
    /// The controls `u` at `t` for the measured state.
    fn control_vector(
        &mut self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<Vector2<f64>, ControlError>;
    /// The re-planning controller's plan times, once handed over to (`None` without
    /// re-planning).
    fn replans(&self) -> Option<Vec<f64>>;
}

impl EstimatedController<18> for EstimatedRadiusLqr {
    fn control_vector(
        &mut self,
        t: f64,
        measured: &SVector<f64, 18>,
    ) -> Result<Vector2<f64>, ControlError> {
        self.control(t, measured).map(|u| u.to_vector())
    }
    fn replans(&self) -> Option<Vec<f64>> {
        self.replanning().then(|| {
            self.replanner()
                .map_or(Vec::new(), |r| r.replans().to_vec())
        })
    }
}

/// A system's LQR with an estimated parameter: the ball's radius
/// ([`EstimatedRadiusLqr`]); none for the others (refused when the request is read, and
/// here again: the default).
pub(crate) trait EstimatedLaw<const N: usize>: Sized {
    /// The controller of `reference` with `spec`.
    fn estimated(
        _reference: &Reference<Self, N, 2>,
        _spec: &EstimatedSpec<'_, N>,
    ) -> Result<Box<dyn EstimatedController<N>>, ApiError> {
        Err(ApiError::invalid(
            "controller.estimate_radius",
            "the radius estimate applies to rolling_sphere only",
        ))
    }
}

impl EstimatedLaw<6> for KnifeEdge<AnySurface> {}
impl EstimatedLaw<8> for RollingDisk<AnySurface> {}
impl EstimatedLaw<8> for KnifeEdgeDynamic<AnySurface> {}

impl EstimatedLaw<18> for RollingSphere<AnySurface> {
    fn estimated(
        reference: &Reference<Self, 18, 2>,
        spec: &EstimatedSpec<'_, 18>,
    ) -> Result<Box<dyn EstimatedController<18>>, ApiError> {
        let defaults = rolling_sphere_weights();
        let weights = LqrWeights::new(
            spec.state.map_or(defaults.state, fixed),
            spec.control.map_or(defaults.control, fixed),
            spec.terminal.map_or(defaults.terminal, fixed),
        );
        let options = LqrOptions::default().with_sample_period(spec.period);
        let mut law = EstimatedRadiusLqr::new(reference.clone(), weights, &options, spec.window)
            .map_err(control_error)?;
        if let Some((goal, periods_per_step, hold_tolerance)) = spec.replanning {
            law = law
                .with_replanning(goal, spec.period, periods_per_step, hold_tolerance)
                .map_err(control_error)?;
        }
        Ok(Box::new(law))
    }
}

/// No geometric tracker: a type without values.
pub(crate) enum NoTracker {}

impl Controller<18, 2> for NoTracker {
    type Controls = chaplygin_control::BallRates;
    fn control(
        &mut self,
        _t: f64,
        _measured: &SVector<f64, 18>,
    ) -> Result<Self::Controls, ControlError> {
        match *self {}
    }
}

impl GeometricLaw<18> for RollingSphere<AnySurface> {
    type Tracker = NoTracker;
    fn geometric(
        _reference: &Reference<Self, 18, 2>,
        _gains: KanayamaGains,
    ) -> Result<Self::Tracker, ApiError> {
        Err(ApiError::invalid(
            "controller.kind",
            "\"geometric\" (Kanayama's law) applies to knife_edge and rolling_disk, not rolling_sphere",
        ))
    }
}

/// A feedback law of a request, built on its reference: what [`run`] steps in closed
/// loop and what [`StepController`] steps in a caller's own loop.
pub(crate) enum Law<Sys: GeometricLaw<N>, const N: usize, const D: usize, const DD: usize> {
    /// The time-varying LQR tracker.
    Lqr(Box<LqrTracker<Sys, N, 2, D, DD>>),
    /// Kanayama's law.
    Geometric(Sys::Tracker),
    /// The replay of the reference's controls.
    OpenLoop(OpenLoop<Sys, N, 2, D>),
    /// Re-planning to the goal from the measured state.
    Replan(Box<Replanner<Sys, N>>),
    /// A tracker of the reference, then re-planning from its end.
    TrackThenReplan(Box<Handover<Law<Sys, N, D, DD>, Replanner<Sys, N>>>),
    /// The LQR with an estimated parameter (the ball's radius), re-planning with it
    /// after the reference if asked.
    Estimated(Box<dyn EstimatedController<N>>),
}

impl<Sys, const N: usize, const D: usize, const DD: usize> Law<Sys, N, D, DD>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + GeometricLaw<N>,
{
    /// The law of `spec` on `reference` (the LQR weights not given are
    /// `default_weights`; the re-planning controller's `goal` on the model's `Q` and
    /// its control `period`), with the LQR's Gramian singular values.
    pub(crate) fn build(
        reference: &Reference<Sys, N, 2>,
        spec: &ControllerSpec,
        default_weights: LqrWeights<D, 2>,
        goal: Option<&SVector<f64, N>>,
        period: f64,
    ) -> Result<(Self, Option<Vec<f64>>), ApiError> {
        match spec {
            ControllerSpec::Replan {
                periods_per_step,
                hold_tolerance,
                track,
            } => {
                let goal =
                    goal.ok_or_else(|| ApiError::invalid("request", "missing field `goal`"))?;
                let replanner =
                    Replanner::new(reference.system().clone(), goal, period, *periods_per_step)
                        .and_then(|r| r.with_hold_tolerance(*hold_tolerance))
                        .map_err(control_error)?;
                match track.as_deref() {
                    None => Ok((Self::Replan(Box::new(replanner)), None)),
                    Some(inner)
                        if let Some(spec) = EstimatedSpec::of(
                            inner,
                            period,
                            Some((goal, *periods_per_step, *hold_tolerance)),
                        ) =>
                    {
                        let law = Sys::estimated(reference, &spec)
                            .map_err(|e| moved(e, "controller", "controller.track"))?;
                        Ok((Self::Estimated(law), None))
                    }
                    Some(inner) => {
                        let (tracker, gramian) =
                            Self::build(reference, inner, default_weights, None, period)
                                .map_err(|e| moved(e, "controller", "controller.track"))?;
                        let handover = Handover::new(tracker, replanner, reference.duration())
                            .map_err(control_error)?;
                        Ok((Self::TrackThenReplan(Box::new(handover)), gramian))
                    }
                }
            }
            _ if let Some(estimated) = EstimatedSpec::of(spec, period, None) => Ok((
                Self::Estimated(Sys::estimated(reference, &estimated)?),
                None,
            )),
            ControllerSpec::Lqr {
                state,
                control,
                terminal,
                design,
                ..
            } => {
                let weights = LqrWeights::new(
                    state.as_ref().map_or(default_weights.state, fixed),
                    control.as_ref().map_or(default_weights.control, fixed),
                    terminal.as_ref().map_or(default_weights.terminal, fixed),
                );
                let options = match design {
                    LqrDesign::Continuous => LqrOptions::default(),
                    LqrDesign::Sampled => LqrOptions::default().with_sample_period(period),
                };
                let tracker =
                    LqrTracker::<Sys, N, 2, D, DD>::new(reference.clone(), weights, &options)
                        .map_err(control_error)?;
                let gramian = tracker.gramian_singular_values().to_vec();
                Ok((Self::Lqr(Box::new(tracker)), Some(gramian)))
            }
            ControllerSpec::Geometric(gains) => {
                Ok((Self::Geometric(Sys::geometric(reference, *gains)?), None))
            }
            ControllerSpec::OpenLoop => {
                Ok((Self::OpenLoop(OpenLoop::new(reference.clone())), None))
            }
        }
    }
}

impl<Sys, const N: usize, const D: usize, const DD: usize> Controller<N, 2> for Law<Sys, N, D, DD>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + GeometricLaw<N>,
{
    type Controls = <Sys as TrackedSystem<N, 2, D>>::Controls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<<Sys as TrackedSystem<N, 2, D>>::Controls, ControlError> {
        match self {
            Self::Lqr(law) => law.control(t, measured),
            Self::Geometric(law) => law
                .control(t, measured)
                .map(|u| <Sys as TrackedSystem<N, 2, D>>::Controls::from_vector(&u.to_vector())),
            Self::OpenLoop(law) => law.control(t, measured),
            Self::Replan(law) => law
                .control(t, measured)
                .map(|u| <Sys as TrackedSystem<N, 2, D>>::Controls::from_vector(&u.to_vector())),
            Self::TrackThenReplan(law) => law
                .control(t, measured)
                .map(|u| <Sys as TrackedSystem<N, 2, D>>::Controls::from_vector(&u.to_vector())),
            Self::Estimated(law) => law
                .control_vector(t, measured)
                .map(|u| <Sys as TrackedSystem<N, 2, D>>::Controls::from_vector(&u)),
        }
    }
}

impl<Sys: PointToPoint<N> + GeometricLaw<N>, const N: usize, const D: usize, const DD: usize>
    Law<Sys, N, D, DD>
{
    /// The re-planning controller's plan times (`None` for a tracker alone).
    pub(crate) fn replans(&self) -> Option<Vec<f64>> {
        match self {
            Self::Replan(law) => Some(law.replans().to_vec()),
            Self::TrackThenReplan(law) => Some(law.replanner().replans().to_vec()),
            Self::Estimated(law) => law.replans(),
            _ => None,
        }
    }
}

/// The run of a checked request on `model` (the reference's system) and `plant`.
#[allow(clippy::too_many_arguments)]
fn run_system<Sys, Plant, S, const N: usize, const D: usize, const DD: usize>(
    model: &Sys,
    plant: &Plant,
    q_ref0: SVector<f64, N>,
    q0: SVector<f64, N>,
    goal: Option<SVector<f64, N>>,
    segments: &[Segment<2>],
    request: &Request,
    default_weights: LqrWeights<D, 2>,
    error_names: &[&'static str],
    wrap: fn(TrackOut<S>) -> TrackResponse,
) -> Result<Tracking, ApiError>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + GeometricLaw<N>,
    Plant: ControlAffine<N, 2> + ConfigurationManifold<N> + Slip<N>,
    S: StateJson<N>,
{
    let config = request.integrator.config;
    let tracked = Reference::from_segments(model, &q_ref0, segments, &config, request.reference_dt)
        .map_err(control_error)?;
    let options = ClosedLoopOptions::new(request.control_period, request.horizon)
        .with_integrator(config)
        .with_disturbance(request.disturbance);
    let (mut law, gramian) = Law::<Sys, N, D, DD>::build(
        &tracked,
        &request.controller,
        default_weights,
        goal.as_ref(),
        request.control_period,
    )?;
    // After its end the reference rests where it ended (the re-planning controller's
    // horizon may be longer): zero controls hold a state at rest.
    let rest = request.horizon - tracked.duration();
    let reference = if rest > 1e-12 * request.horizon {
        let mut extended = segments.to_vec();
        extended.push(Segment::new(rest, Vector2::zeros()));
        Reference::from_segments(model, &q_ref0, &extended, &config, request.reference_dt)
            .map_err(control_error)?
    } else {
        tracked
    };
    let run: ClosedLoopRun<N, 2, D> =
        simulate_closed_loop(plant, &mut law, &reference, &q0, &options).map_err(control_error)?;
    let names = model.control_names();
    // The tracked coordinates: all but a gauge (the ball's frame angle).
    let tracked_dimension = D - Sys::GAUGE;
    let norms: Vec<f64> = run
        .errors
        .iter()
        .map(|e| e.rows(0, tracked_dimension).norm())
        .collect();
    let count = norms.len().max(1) as f64;
    let summary = Summary {
        initial_error: norms.first().copied().unwrap_or(0.0),
        final_error: norms.last().copied().unwrap_or(0.0),
        rms_error: (norms.iter().map(|e| e * e).sum::<f64>() / count).sqrt(),
        max_error: norms.iter().copied().fold(0.0, f64::max),
        control_effort: run
            .segments
            .iter()
            .map(|s| s.duration * s.controls.norm_squared())
            .sum(),
    };
    let errors: Vec<Vec<f64>> = run
        .errors
        .iter()
        .map(|e| e.iter().copied().collect())
        .collect();
    let out = TrackOut {
        controller: request.controller.kind(),
        summary,
        start: S::from_state(&q0),
        segments: run
            .segments
            .iter()
            .map(|s| SegmentOut {
                duration: s.duration,
                controls: ControlsOut {
                    names,
                    values: [s.controls.x, s.controls.y],
                },
            })
            .collect(),
        times: run.times.clone(),
        states: run.states.iter().map(S::from_state).collect(),
        reference_states: run.reference_states.iter().map(S::from_state).collect(),
        errors: errors.clone(),
        error_names: error_names.to_vec(),
        slips: run
            .slips
            .iter()
            .map(|&(t, angle)| SlipOut { t, angle })
            .collect(),
        gramian_singular_values: gramian,
        replans: law.replans(),
    };
    let finite = [
        summary.final_error,
        summary.rms_error,
        summary.max_error,
        summary.control_effort,
    ]
    .iter()
    .chain(errors.iter().flatten())
    .chain(run.segments.iter().flat_map(|s| s.controls.iter()))
    .all(|v| v.is_finite());
    if !finite {
        return Err(ApiError::NonFinite {
            what: "the closed-loop run".to_owned(),
            t: run.times.last().copied().unwrap_or(0.0),
        });
    }
    let horizon = request.horizon;
    let tracking = Tracking {
        response: wrap(out),
        schedule: run.segments.clone(),
        control_names: names,
        actual_path: run.states.iter().map(x_of).collect(),
        reference_path: reference
            .times()
            .iter()
            .zip(reference.states())
            .filter(|(t, _)| **t <= horizon * (1.0 + 1e-12))
            .map(|(_, q)| x_of(q))
            .collect(),
        times: run.times,
        errors,
        error_norms: norms,
        error_names: error_names.to_vec(),
    };
    Ok(tracking)
}

/// The model and the plant of a request with the reference's and the plant's starts,
/// each checked on its `Q` and projected when the integrator projects.
pub(crate) struct Setup<Sys, const N: usize> {
    /// The reference's system.
    pub(crate) model: Sys,
    /// The plant.
    pub(crate) plant: Sys,
    /// The reference's start.
    pub(crate) q_ref0: SVector<f64, N>,
    /// The plant's start.
    pub(crate) q0: SVector<f64, N>,
    /// The re-planning controller's goal, on the model's `Q`.
    pub(crate) goal: Option<SVector<f64, N>>,
}

/// The knife edge's [`Setup`].
pub(crate) fn knife_edge_setup(
    request: &Request,
    start: &KnifeEdgeState,
    reference_start: &KnifeEdgeState,
    goal: Option<&KnifeEdgeState>,
) -> Result<Setup<KnifeEdge<AnySurface>, 6>, ApiError> {
    let spec = &request.integrator;
    let model = KnifeEdge::new(request.surface.clone());
    let plant = KnifeEdge::new(request.plant_surface.clone());
    // The goal first: it is the reference's start when re-planning has no reference.
    let goal = goal
        .map(|g| state::knife_edge_start(&model, g, OnQ::CHECK, "goal"))
        .transpose()?;
    let q_ref0 = state::knife_edge_start(&model, reference_start, OnQ::CHECK, "reference.start")?;
    let q0 = state::knife_edge_start(&plant, start, OnQ::CHECK, "start")?;
    let q_ref0 = project(&model, q_ref0, spec, "reference.start")?;
    let q0 = project(&plant, q0, spec, "start")?;
    Ok(Setup {
        model,
        plant,
        q_ref0,
        q0,
        goal,
    })
}

/// The rolling disk's [`Setup`].
pub(crate) fn rolling_disk_setup(
    request: &Request,
    disk_radius: f64,
    plant_radius: f64,
    start: &RollingDiskState,
    reference_start: &RollingDiskState,
    goal: Option<&RollingDiskState>,
) -> Result<Setup<RollingDisk<AnySurface>, 8>, ApiError> {
    let spec = &request.integrator;
    let model = RollingDisk::new(request.surface.clone(), disk_radius)
        .map_err(|e| ApiError::invalid("disk_radius", e.to_string()))?;
    let plant = RollingDisk::new(request.plant_surface.clone(), plant_radius)
        .map_err(|e| ApiError::invalid("plant.disk_radius", e.to_string()))?;
    // The goal first: it is the reference's start when re-planning has no reference.
    let goal = goal
        .map(|g| state::rolling_disk_start(&model, g, OnQ::CHECK, "goal"))
        .transpose()?;
    let q_ref0 = state::rolling_disk_start(&model, reference_start, OnQ::CHECK, "reference.start")?;
    let q0 = state::rolling_disk_start(&plant, start, OnQ::CHECK, "start")?;
    let q_ref0 = project(&model, q_ref0, spec, "reference.start")?;
    let q0 = project(&plant, q0, spec, "start")?;
    Ok(Setup {
        model,
        plant,
        q_ref0,
        q0,
        goal,
    })
}

/// The dynamic knife edge's [`Setup`].
pub(crate) fn knife_edge_dynamic_setup(
    request: &Request,
    start: &KnifeEdgeDynamicState,
    reference_start: &KnifeEdgeDynamicState,
    goal: Option<&KnifeEdgeDynamicState>,
) -> Result<Setup<KnifeEdgeDynamic<AnySurface>, 8>, ApiError> {
    let spec = &request.integrator;
    let model = KnifeEdgeDynamic::new(request.surface.clone());
    let plant = KnifeEdgeDynamic::new(request.plant_surface.clone());
    // The goal first: it is the reference's start when re-planning has no reference.
    let goal = goal
        .map(|g| state::knife_edge_dynamic_start(&model, g, OnQ::CHECK, "goal"))
        .transpose()?;
    let q_ref0 =
        state::knife_edge_dynamic_start(&model, reference_start, OnQ::CHECK, "reference.start")?;
    let q0 = state::knife_edge_dynamic_start(&plant, start, OnQ::CHECK, "start")?;
    let q_ref0 = project(&model, q_ref0, spec, "reference.start")?;
    let q0 = project(&plant, q0, spec, "start")?;
    Ok(Setup {
        model,
        plant,
        q_ref0,
        q0,
        goal,
    })
}

/// The rolling sphere's [`Setup`]; the reference's segments resolved on its start.
pub(crate) fn rolling_sphere_setup(
    request: &Request,
    ball_radius: f64,
    plant_radius: f64,
    start: &RollingSphereStart,
    reference_start: &RollingSphereStart,
    goal: Option<&RollingSphereStart>,
    segments: &[SphereSegment],
) -> Result<(Setup<RollingSphere<AnySurface>, 18>, Vec<Segment<2>>), ApiError> {
    let spec = &request.integrator;
    let model = RollingSphere::new(request.surface.clone(), ball_radius)
        .map_err(|e| ApiError::invalid("ball_radius", e.to_string()))?;
    let plant = RollingSphere::new(request.plant_surface.clone(), plant_radius)
        .map_err(|e| ApiError::invalid("plant.ball_radius", e.to_string()))?;
    // The goal first: it is the reference's start when re-planning has no reference.
    let goal = goal
        .map(|g| state::rolling_sphere_start(&model, g, OnQ::CHECK, "goal"))
        .transpose()?;
    let q_ref0 =
        state::rolling_sphere_start(&model, reference_start, OnQ::CHECK, "reference.start")?;
    let q0 = state::rolling_sphere_start(&plant, start, OnQ::CHECK, "start")?;
    let q_ref0 = project(&model, q_ref0, spec, "reference.start")?;
    let q0 = project(&plant, q0, spec, "start")?;
    let resolved = crate::simulate::resolve_sphere_segments(&model, &q_ref0, segments, spec)
        .map_err(|e| moved(e, "segments", "reference.segments"))?;
    Ok((
        Setup {
            model,
            plant,
            q_ref0,
            q0,
            goal,
        },
        resolved,
    ))
}

/// The rolling sphere's default LQR weights on the five tracked coordinates:
/// `Q = I`, `R = 0.001 I`, `Q_f = 10 I` (the frame angle's row and column are zero).
pub(crate) fn rolling_sphere_weights() -> LqrWeights<6, 2> {
    let q = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1.0, 1.0, 1.0, 1.0, 1.0, 0.0]));
    LqrWeights::new(q, SMatrix::identity() * 0.001, q * 10.0)
}

/// The knife edge's default LQR weights: `Q = Q_f = I`, `R = 0.05 I`.
pub(crate) fn knife_edge_weights() -> LqrWeights<3, 2> {
    LqrWeights::diagonal(1.0, 0.05, 1.0)
}

/// The rolling disk's default LQR weights: `Q = Q_f = diag(100, 100, 100, 1, 1)`,
/// `R = 0.002 I`.
pub(crate) fn rolling_disk_weights() -> LqrWeights<5, 2> {
    let q = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
    LqrWeights::new(q, SMatrix::identity() * 0.002, q)
}

/// The dynamic knife edge's default LQR weights: `Q = diag(100, 100, 100, 1, 1)` (the
/// pose, then the rates `V`, `omega`), `R = 0.002 I`, `Q_f = 10 Q`.
pub(crate) fn knife_edge_dynamic_weights() -> LqrWeights<5, 2> {
    let q = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
    LqrWeights::new(q, SMatrix::identity() * 0.002, q * 10.0)
}

/// Runs a validated request: checks the plant's start on the plant's `Q` and the
/// reference's start on the model's, integrates the reference, builds the controller
/// and runs the closed loop.
pub fn run(request: &Request) -> Result<Tracking, ApiError> {
    match &request.system {
        Tracked::KnifeEdge {
            start,
            reference_start,
            segments,
            goal,
        } => {
            let s = knife_edge_setup(request, start, reference_start, goal.as_ref())?;
            run_system::<_, _, KnifeEdgeJson, 6, 3, 9>(
                &s.model,
                &s.plant,
                s.q_ref0,
                s.q0,
                s.goal,
                segments,
                request,
                knife_edge_weights(),
                &KNIFE_ERRORS,
                TrackResponse::KnifeEdge,
            )
        }
        Tracked::RollingDisk {
            disk_radius,
            plant_radius,
            start,
            reference_start,
            segments,
            goal,
        } => {
            let s = rolling_disk_setup(
                request,
                *disk_radius,
                *plant_radius,
                start,
                reference_start,
                goal.as_ref(),
            )?;
            run_system::<_, _, RollingDiskJson, 8, 5, 25>(
                &s.model,
                &s.plant,
                s.q_ref0,
                s.q0,
                s.goal,
                segments,
                request,
                rolling_disk_weights(),
                &DISK_ERRORS,
                TrackResponse::RollingDisk,
            )
        }
        Tracked::KnifeEdgeDynamic {
            start,
            reference_start,
            segments,
            goal,
        } => {
            let s = knife_edge_dynamic_setup(request, start, reference_start, goal.as_ref())?;
            run_system::<_, _, KnifeEdgeDynamicJson, 8, 5, 25>(
                &s.model,
                &s.plant,
                s.q_ref0,
                s.q0,
                s.goal,
                segments,
                request,
                knife_edge_dynamic_weights(),
                &DYNAMIC_ERRORS,
                TrackResponse::KnifeEdgeDynamic,
            )
        }
        Tracked::RollingSphere {
            ball_radius,
            plant_radius,
            start,
            reference_start,
            segments,
            goal,
        } => {
            let (s, resolved) = rolling_sphere_setup(
                request,
                *ball_radius,
                *plant_radius,
                start,
                reference_start,
                goal.as_deref(),
                segments,
            )?;
            run_system::<_, _, RollingSphereJson, 18, 6, 36>(
                &s.model,
                &s.plant,
                s.q_ref0,
                s.q0,
                s.goal,
                &resolved,
                request,
                rolling_sphere_weights(),
                &BALL_ERRORS,
                TrackResponse::RollingSphere,
            )
        }
    }
}
