//! A plan is data: segments of constant controls (each labelled with the thesis step it
//! implements), the state after each segment, flags, and optionally the verification
//! result (the plan integrated, and its terminal error).

use chaplygin_integrator::{IntegratorConfig, Method};
use nalgebra::{Vector2, Vector3};
use std::fmt;

use crate::error::PlanError;

/// One segment: constant `controls` held for `duration`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSegment<C> {
    /// How long (>= 0; a null step keeps its time slot).
    pub duration: f64,
    /// The constant controls.
    pub controls: C,
    /// The thesis step it implements, e.g. `"3.4.1 step 2: translate along the line"`.
    pub label: &'static str,
    /// The 1-based step number within the plan.
    pub step: usize,
}

/// Knife-edge controls (3.1)-(3.2): speed `V` and turn rate `omega`
/// (`chaplygin simulate` names: `speed`, `turn_rate`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KnifeEdgeControls {
    /// `V`.
    pub speed: f64,
    /// `omega`.
    pub turn_rate: f64,
}

impl KnifeEdgeControls {
    /// `(V, omega)` in the order of `KnifeEdge::control_names`.
    pub fn to_vector(&self) -> Vector2<f64> {
        Vector2::new(self.speed, self.turn_rate)
    }
}

/// Rolling-disk controls (4.8): rolling and steering accelerations
/// (`chaplygin simulate` names: `roll_accel`, `steer_accel`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DiskControls {
    /// `u1`, the rolling acceleration.
    pub roll_accel: f64,
    /// `u2`, the steering acceleration.
    pub steer_accel: f64,
}

impl DiskControls {
    /// `(u1, u2)` in the order of `RollingDisk::control_names`.
    pub fn to_vector(&self) -> Vector2<f64> {
        Vector2::new(self.roll_accel, self.steer_accel)
    }
}

/// Rolling-sphere controls (5.1): roll about the unit tangent axis `chi` (given at the
/// segment start and parallel transported) at the reduced rate `w`, so that
/// `xdot = r_s w (chi x n)`; equivalently the constant `(omega1, omega2) =
/// w (chi . gamma, chi . sigma)` in the transported frame at the segment start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallControls {
    /// `chi` at the segment start (zero for a null step).
    pub axis: Vector3<f64>,
    /// `w`.
    pub rate: f64,
    /// `(omega1, omega2)`, the controls of `RollingSphere`.
    pub omega: Vector2<f64>,
}

impl BallControls {
    /// The null control.
    pub fn zero() -> Self {
        Self {
            axis: Vector3::zeros(),
            rate: 0.0,
            omega: Vector2::zeros(),
        }
    }

    /// `(omega1, omega2)`.
    pub fn to_vector(&self) -> Vector2<f64> {
        self.omega
    }
}

/// Which family of rulings of the hyperboloid the 3.6 planner travels on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RulingFamily {
    /// `x = a (cos u - v sin u, sin u + v cos u, v)`: the family whose waist point the
    /// thesis's `u_1 = tan^-1((x2 - x1 x3) / (x1 + x2 x3))` finds (the default, `1`).
    #[default]
    First,
    /// `x = a (cos u + v sin u, sin u - v cos u, v)` (`2`).
    Second,
}

impl RulingFamily {
    /// `1` -> `First`, `2` -> `Second` (the JSON's `"ruling_family"`).
    pub fn from_index(index: i64) -> Result<Self, PlanError> {
        match index {
            1 => Ok(Self::First),
            2 => Ok(Self::Second),
            other => Err(PlanError::InvalidOption {
                option: "ruling_family",
                value: other as f64,
                requirement: "must be 1 or 2",
            }),
        }
    }
}

/// What a flag reports about a plan.
#[derive(Debug, Clone, PartialEq)]
pub enum FlagKind {
    /// The step has nothing to do (a degenerate input): zero control in its time slot.
    NullStep {
        /// Why, e.g. `"x0 = xf"`.
        reason: &'static str,
    },
    /// A degenerate input left a free choice, and this one was made.
    Choice {
        /// Which, e.g. `"antipodal points: great circle along the current heading"`.
        reason: &'static str,
    },
    /// The start or goal was projected onto the configuration manifold.
    Projected {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The Euclidean distance moved in the ambient state space.
        distance: f64,
    },
}

/// A remark on a plan: a null step, a choice, a projection.
#[derive(Debug, Clone, PartialEq)]
pub struct Flag {
    /// The 1-based step it concerns, if any.
    pub step: Option<usize>,
    /// What.
    pub kind: FlagKind,
}

impl fmt::Display for Flag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(step) = self.step {
            write!(f, "step {step}: ")?;
        }
        match &self.kind {
            FlagKind::NullStep { reason } => write!(f, "null step ({reason})"),
            FlagKind::Choice { reason } => write!(f, "choice: {reason}"),
            FlagKind::Projected { which, distance } => {
                write!(
                    f,
                    "{which} projected onto the manifold (distance {distance:e})"
                )
            }
        }
    }
}

/// Planner-specific results.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanInfo {
    /// Rolling sphere: the number `l` of full ball turns per slip leg (0: no slip needed).
    pub slip_turns: Option<u32>,
    /// Rolling sphere: the twist angle used (plane: `Phi` of 5.3.1; sphere: the
    /// holonomy-corrected angle solved for).
    pub twist_angle: Option<f64>,
    /// Hyperboloid: the ruling family used.
    pub ruling_family: Option<RulingFamily>,
}

/// How to verify a plan after making it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum VerifyMode {
    /// Do not verify.
    None,
    /// The closed-form flows where they exist (plane, sphere), otherwise DOP853 at
    /// `rtol = atol = 1e-13` with projection ([`default_integrator`]).
    #[default]
    Auto,
    /// Integrate with this configuration (any method `simulate` accepts).
    Integrate(IntegratorConfig),
}

/// DOP853 at `rtol = atol = 1e-13` with projection onto `Q`: tight enough that the
/// integration error of a 14-segment plan stays below 1e-10, the margin under the 1e-9
/// goal tolerance.
pub fn default_integrator() -> IntegratorConfig {
    IntegratorConfig::default()
        .with_method(Method::Dop853)
        .with_rtol(1e-13)
        .with_atol(1e-13)
        .with_project(true)
}

/// Options common to all planners.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PlanOptions {
    /// Hyperboloid only: which family of rulings (default the thesis's).
    pub ruling_family: RulingFamily,
    /// Project a start or goal that is off `Q` by more than `manifold_tolerance` instead
    /// of refusing it; the projection distance is reported in the flags.
    pub project_onto_manifold: bool,
    /// How far off `Q` (largest residual) a start or goal may be without projection.
    pub manifold_tolerance: f64,
    /// Verification after planning.
    pub verify: VerifyMode,
}

impl PlanOptions {
    /// Sets [`ruling_family`](Self::ruling_family).
    #[must_use]
    pub fn with_ruling_family(mut self, ruling_family: RulingFamily) -> Self {
        self.ruling_family = ruling_family;
        self
    }

    /// Sets [`project_onto_manifold`](Self::project_onto_manifold).
    #[must_use]
    pub fn with_project_onto_manifold(mut self, project_onto_manifold: bool) -> Self {
        self.project_onto_manifold = project_onto_manifold;
        self
    }

    /// Sets [`manifold_tolerance`](Self::manifold_tolerance).
    #[must_use]
    pub fn with_manifold_tolerance(mut self, manifold_tolerance: f64) -> Self {
        self.manifold_tolerance = manifold_tolerance;
        self
    }

    /// Sets [`verify`](Self::verify).
    #[must_use]
    pub fn with_verify(mut self, verify: VerifyMode) -> Self {
        self.verify = verify;
        self
    }
}

impl Default for PlanOptions {
    /// The thesis's ruling family, no projection, tolerance 1e-9 (the issue's), verify
    /// with [`VerifyMode::Auto`].
    fn default() -> Self {
        Self {
            ruling_family: RulingFamily::First,
            project_onto_manifold: false,
            manifold_tolerance: 1e-9,
            verify: VerifyMode::Auto,
        }
    }
}

/// The terminal error of an integrated plan: the fields that apply to the system.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TerminalError {
    /// `|x - x^f|`.
    pub position: f64,
    /// The angle between the final and the goal heading (knife edge, disk).
    pub heading: Option<f64>,
    /// `|log(R^T R^f)|` (rolling sphere).
    pub attitude: Option<f64>,
    /// `max(|omega_r|, |omega_s|)` at the end (disk: rest to rest).
    pub rest: Option<f64>,
}

impl TerminalError {
    /// The largest of the errors.
    pub fn max(&self) -> f64 {
        [self.heading, self.attitude, self.rest]
            .into_iter()
            .flatten()
            .fold(self.position, f64::max)
    }
}

/// How a plan was verified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VerifiedBy {
    /// Composition of the closed-form flows (`ExactFlow`).
    ExactFlow,
    /// Numerical integration with this configuration.
    Integrator(IntegratorConfig),
}

/// The plan integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification<S> {
    /// The state reached by integrating the segments from the start.
    pub final_state: S,
    /// Its distance from the goal.
    pub error: TerminalError,
    /// How.
    pub method: VerifiedBy,
}

/// A plan: what to do, where it goes, and what is special about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan<S, C> {
    /// The segments, in order.
    pub segments: Vec<PlanSegment<C>>,
    /// The planned state after each segment (the last is the goal).
    pub waypoints: Vec<S>,
    /// Null steps, choices made, projections.
    pub flags: Vec<Flag>,
    /// The start actually planned from (after projection, if any).
    pub start: S,
    /// The goal actually planned to (after projection, if any).
    pub goal: S,
    /// Planner-specific numbers.
    pub info: PlanInfo,
    /// The verification result, when asked for.
    pub verification: Option<Verification<S>>,
}

impl<S, C> Plan<S, C> {
    /// The total duration.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.duration).sum()
    }

    /// The null steps (1-based), in order, each once.
    pub fn null_steps(&self) -> Vec<usize> {
        let mut steps: Vec<usize> = self
            .flags
            .iter()
            .filter(|f| matches!(f.kind, FlagKind::NullStep { .. }))
            .filter_map(|f| f.step)
            .collect();
        steps.sort_unstable();
        steps.dedup();
        steps
    }
}

/// A knife-edge plan.
pub type KnifeEdgePlan = Plan<chaplygin_systems::KnifeEdgeState, KnifeEdgeControls>;
/// A rolling-disk plan.
pub type DiskPlan = Plan<chaplygin_systems::RollingDiskState, DiskControls>;
/// A rolling-sphere plan.
pub type BallPlan = Plan<chaplygin_systems::RollingSphereState, BallControls>;

/// Below this an angle (rad) or a relative distance is taken as zero and its step made
/// null: the error left, at most 1e-14 relative, is five orders under the 1e-9 goal
/// tolerance, and it avoids 0/0 axes.
pub(crate) const NULL_TOLERANCE: f64 = 1e-14;

/// Collects segments and flags step by step.
#[derive(Debug)]
pub(crate) struct Builder<C> {
    durations: Vec<f64>,
    pub(crate) segments: Vec<PlanSegment<C>>,
    pub(crate) flags: Vec<Flag>,
}

impl<C: Copy> Builder<C> {
    pub(crate) fn new(durations: Vec<f64>, flags: Vec<Flag>) -> Self {
        Self {
            durations,
            segments: Vec::new(),
            flags,
        }
    }

    /// The duration of the 1-based `step`'s slot.
    pub(crate) fn duration(&self, step: usize) -> f64 {
        self.durations
            .get(step.wrapping_sub(1))
            .copied()
            .unwrap_or(0.0)
    }

    /// The rate covering `amount` in `step`'s slot; `0` for a zero amount.
    pub(crate) fn rate(
        &self,
        step: usize,
        label: &'static str,
        amount: f64,
    ) -> Result<f64, PlanError> {
        if !amount.is_finite() {
            return Err(PlanError::NonFinite { what: label });
        }
        if amount == 0.0 {
            return Ok(0.0);
        }
        let t = self.duration(step);
        if t == 0.0 {
            return Err(PlanError::ZeroDurationStep {
                step,
                label,
                amount,
            });
        }
        Ok(amount / t)
    }

    /// Appends a segment filling `step`'s whole slot.
    pub(crate) fn push(&mut self, step: usize, label: &'static str, controls: C) {
        let duration = self.duration(step);
        self.push_duration(step, label, duration, controls);
    }

    /// Appends a segment of an explicit duration (a part of a slot).
    pub(crate) fn push_duration(
        &mut self,
        step: usize,
        label: &'static str,
        duration: f64,
        controls: C,
    ) {
        self.segments.push(PlanSegment {
            duration,
            controls,
            label,
            step,
        });
    }

    /// Flags `step` as null.
    pub(crate) fn null(&mut self, step: usize, reason: &'static str) {
        self.flags.push(Flag {
            step: Some(step),
            kind: FlagKind::NullStep { reason },
        });
    }

    /// Records a choice made at `step`.
    pub(crate) fn choice(&mut self, step: usize, reason: &'static str) {
        self.flags.push(Flag {
            step: Some(step),
            kind: FlagKind::Choice { reason },
        });
    }
}
