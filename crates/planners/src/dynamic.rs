//! Rest-to-rest plans for the dynamic extensions [`KnifeEdgeDynamic`] and
//! [`RollingSphereDynamic`] (controls: the accelerations of the kinematic controls), made
//! from any kinematic plan by the bang-bang time scaling of (4.9).
//!
//! A kinematic segment holds the controls `u` for `T`. Write `m = |u|_inf`, `d = u / m`
//! (so `|d|_inf = 1`) and `L = m T`: the configuration follows the flow of the one field
//! `d . g` for the parameter length `L`. The dynamic segment drives the rates along the
//! same direction, `v(t) = s'(t) d`, with `s'' = +-a` (`a` the acceleration bound, reached
//! by the largest component): accelerate for `t_a = p / a`, coast at the peak rate `p`,
//! decelerate for `t_a`, with
//!
//! `p = min(m, sqrt(a L))`, `t_coast = L / p - p / a`, duration `L / p + p / a`
//!
//! (a triangle, no coast, when the segment is too short to reach the kinematic rate `m`).
//! Since `q' = s'(t) (d . g)(q)` is the field `d . g` reparametrised by `s`, the
//! configuration traces the kinematic path exactly and ends where the kinematic segment
//! ends, at rest; so the goal of the kinematic plan is reached at rest (derivation in
//! `docs/planners.md`, "Dynamic extensions"). A null kinematic segment stays a null
//! segment at rest in its time slot. Every dynamic segment keeps the label and step of
//! the kinematic segment it scales; [`DynamicPlan::phases`] says which part it is.
//!
//! [`knife_edge`] and [`rolling_sphere`] scale a plan on an
//! [`AnySurface`](chaplygin_geometry::AnySurface) (closed-form flows on the plane and the
//! sphere, DOP853 elsewhere); [`knife_edge_on_surface`] and
//! [`rolling_sphere_on_surface`] on any [`Surface`], by integration.
//!
//! ```
//! use approx::assert_abs_diff_eq;
//! use chaplygin_geometry::{AnySurface, Plane};
//! use chaplygin_planners::{PlanOptions, Timing, VerifyMode, dynamic, plan_knife_edge};
//! use chaplygin_systems::KnifeEdgeState;
//! use nalgebra::Vector3;
//! // Example 3.4.2 driven by accelerations of at most 1.
//! let surface = AnySurface::Plane(Plane::horizontal());
//! let kinematic = plan_knife_edge(
//!     &surface,
//!     &KnifeEdgeState { x: Vector3::new(2.0, 2.0, 0.0), heading: Vector3::y() },
//!     &KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() },
//!     &Timing::StepDuration(2.0),
//!     &PlanOptions::default(),
//! )?;
//! let plan = dynamic::knife_edge(&surface, kinematic, 1.0, VerifyMode::Auto)?;
//! // Three segments per kinematic step: accelerate, coast, decelerate.
//! assert_eq!(plan.plan.segments.len(), 9);
//! let error = plan.plan.verification.unwrap().error;
//! assert_abs_diff_eq!(error.max(), 0.0, epsilon = 1e-12);
//! assert_eq!(error.rest, Some(0.0));
//! # Ok::<(), chaplygin_planners::PlanError>(())
//! ```

use crate::error::PlanError;
use crate::plan::{
    BallControls, BallPlan, Flag, KnifeEdgeControls, KnifeEdgePlan, Plan, PlanSegment,
    TerminalError, Verification, VerifiedBy, VerifyMode, default_integrator,
};
use crate::verify::{attitude_error, compose_exact};
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeDynamic,
    KnifeEdgeDynamicState, KnifeEdgeState, RollingSphere, RollingSphereDynamic,
    RollingSphereDynamicState, RollingSphereState,
};
use nalgebra::{SVector, Vector2};

/// The controls of [`KnifeEdgeDynamic`]: the acceleration `a = V'` and the turn
/// acceleration `alpha = omega'` (`chaplygin simulate` names: `accel`, `turn_accel`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KnifeEdgeDynamicControls {
    /// `a`.
    pub accel: f64,
    /// `alpha`.
    pub turn_accel: f64,
}

impl KnifeEdgeDynamicControls {
    /// `(a, alpha)` in the order of the system's control names.
    pub fn to_vector(&self) -> Vector2<f64> {
        Vector2::new(self.accel, self.turn_accel)
    }
}

/// The controls of [`RollingSphereDynamic`]: the angular accelerations
/// `(alpha1, alpha2) = (omega1', omega2')` of the rolling rates in the transported frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BallDynamicControls {
    /// `(alpha1, alpha2)`.
    pub alpha: Vector2<f64>,
}

impl BallDynamicControls {
    /// `(alpha1, alpha2)`.
    pub fn to_vector(&self) -> Vector2<f64> {
        self.alpha
    }
}

/// Which part of the scaled kinematic segment a dynamic segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// From rest to the peak rate, at `+a d`.
    Accelerate,
    /// At the peak rate, zero acceleration.
    Coast,
    /// From the peak rate to rest, at `-a d`.
    Decelerate,
    /// A null kinematic segment: at rest for its time slot.
    Rest,
}

impl Phase {
    /// `"accelerate"`, `"coast"`, `"decelerate"`, `"rest"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Accelerate => "accelerate",
            Self::Coast => "coast",
            Self::Decelerate => "decelerate",
            Self::Rest => "rest",
        }
    }
}

/// Where a dynamic segment comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScaledFrom {
    /// Its part of the kinematic segment.
    pub phase: Phase,
    /// The kinematic segment, as an index into the kinematic plan's segments.
    pub segment: usize,
}

/// A rest-to-rest plan of a dynamic extension and the kinematic plan whose path it
/// follows.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicPlan<S, C, KS, KC> {
    /// The dynamic plan: segments of constant accelerations, the state after each (the
    /// rates included), flags and info of the kinematic plan, the verification.
    pub plan: Plan<S, C>,
    /// Per segment of `plan`: which part of which kinematic segment it is.
    pub phases: Vec<ScaledFrom>,
    /// The kinematic plan (its verification is not run: the dynamic plan's is).
    pub kinematic: Plan<KS, KC>,
    /// The acceleration bound `a`.
    pub max_accel: f64,
}

/// A rest-to-rest plan of the knife edge with dynamic extension.
pub type KnifeEdgeDynamicPlan =
    DynamicPlan<KnifeEdgeDynamicState, KnifeEdgeDynamicControls, KnifeEdgeState, KnifeEdgeControls>;

/// A rest-to-rest plan of the rolling sphere with dynamic extension.
pub type BallDynamicPlan =
    DynamicPlan<RollingSphereDynamicState, BallDynamicControls, RollingSphereState, BallControls>;

/// The bang-bang profile of one kinematic segment: ramp up for `ramp` at `+a`, coast
/// for `coast` at `peak`, ramp down for `ramp` at `-a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// The peak rate `p = min(m, sqrt(a L))`.
    pub peak: f64,
    /// The time `p / a` of each ramp.
    pub ramp: f64,
    /// The coasting time `L / p - p / a` (0 for a triangle).
    pub coast: f64,
}

impl Profile {
    /// The segment of rate `m = |u|_inf > 0` held for `duration` (parameter length
    /// `L = m T`), driven at acceleration `a` (finite, > 0 and `duration >= 0`, checked
    /// by the callers).
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use chaplygin_planners::dynamic::Profile;
    /// // Long enough to reach m = 2 at a = 4: ramps of 0.5, coast 2.5 (L = 6 = 2 * 0.5 + 2 * 2.5).
    /// let p = Profile::new(2.0, 3.0, 4.0);
    /// assert_eq!((p.peak, p.ramp, p.coast), (2.0, 0.5, 2.5));
    /// // Too short: a triangle of peak sqrt(a L) = sqrt(0.5 * 6).
    /// let p = Profile::new(2.0, 3.0, 0.5);
    /// assert_relative_eq!(p.peak, 3f64.sqrt());
    /// assert_relative_eq!(p.ramp * p.peak, 6.0);
    /// assert_eq!(p.coast, 0.0);
    /// ```
    pub fn new(rate: f64, duration: f64, max_accel: f64) -> Self {
        if rate <= max_accel * duration {
            let ramp = rate / max_accel;
            Self {
                peak: rate,
                ramp,
                coast: (duration - ramp).max(0.0),
            }
        } else {
            let peak = (max_accel * rate * duration).sqrt();
            Self {
                peak,
                ramp: peak / max_accel,
                coast: 0.0,
            }
        }
    }

    /// The duration `2 ramp + coast`.
    pub fn duration(&self) -> f64 {
        2.0 * self.ramp + self.coast
    }
}

/// One dynamic segment and where its end lies on the kinematic segment: the
/// parameter `s` travelled along `d` and the rate `s'` there.
#[derive(Debug, Clone, Copy)]
struct Scaled {
    duration: f64,
    accel: Vector2<f64>,
    from: ScaledFrom,
    /// `(direction d, s, s')` at the segment's end; `None` at its kinematic end at rest.
    inside: Option<(Vector2<f64>, f64, f64)>,
}

/// The time scaling of `segments` (`(T, u)` each) with the acceleration bound `a`.
fn scale(segments: &[(f64, Vector2<f64>)], a: f64) -> Result<Vec<Scaled>, PlanError> {
    if !(a.is_finite() && a > 0.0) {
        return Err(PlanError::InvalidOption {
            option: "max_accel",
            value: a,
            requirement: "must be finite and > 0",
        });
    }
    let mut out = Vec::with_capacity(3 * segments.len());
    for (segment, &(duration, u)) in segments.iter().enumerate() {
        let m = u.amax();
        let at = |phase| ScaledFrom { phase, segment };
        if m == 0.0 || duration == 0.0 {
            out.push(Scaled {
                duration,
                accel: Vector2::zeros(),
                from: at(Phase::Rest),
                inside: None,
            });
            continue;
        }
        let d = u / m;
        let p = Profile::new(m, duration, a);
        let up = d * a;
        let ramp_length = 0.5 * p.peak * p.ramp;
        out.push(Scaled {
            duration: p.ramp,
            accel: up,
            from: at(Phase::Accelerate),
            inside: Some((d, ramp_length, p.peak)),
        });
        if p.coast > 0.0 {
            out.push(Scaled {
                duration: p.coast,
                accel: Vector2::zeros(),
                from: at(Phase::Coast),
                inside: Some((d, ramp_length + p.peak * p.coast, p.peak)),
            });
        }
        // `-up` exactly, so that the rates return to exactly zero under the exact flows.
        out.push(Scaled {
            duration: p.ramp,
            accel: -up,
            from: at(Phase::Decelerate),
            inside: None,
        });
    }
    if out
        .iter()
        .any(|s| !(s.duration.is_finite() && s.accel.iter().all(|c| c.is_finite())))
    {
        return Err(PlanError::NonFinite {
            what: "the time-scaled segments",
        });
    }
    Ok(out)
}

/// The kinematic flow of `u` for `t` from `q`: the closed form when given, else DOP853.
fn kinematic_flow<K, const N: usize>(
    system: &K,
    exact: Option<&dyn ExactFlow<N, 2>>,
    q: &SVector<f64, N>,
    u: &Vector2<f64>,
    t: f64,
) -> Result<SVector<f64, N>, PlanError>
where
    K: ControlAffine<N, 2> + ConfigurationManifold<N>,
{
    let segment = [Segment::new(t, *u)];
    match exact {
        Some(flow) => compose_exact(flow, q, &segment),
        None => Ok(simulate(system, q, &segment, &default_integrator(), None)?.final_state),
    }
}

/// The scaled segments with the planned state after each: on the kinematic path at the
/// parameter reached (the kinematic flow of `u` for `s / m` from the segment's start) with
/// the rates `s' d`, and the kinematic waypoint at rest at the end of each segment.
fn waypoints<K, const N: usize, const NM: usize>(
    system: &K,
    exact: Option<&dyn ExactFlow<N, 2>>,
    q0: &SVector<f64, N>,
    kinematic: &[(f64, Vector2<f64>)],
    kinematic_waypoints: &[SVector<f64, N>],
    scaled: &[Scaled],
) -> Result<Vec<SVector<f64, NM>>, PlanError>
where
    K: ControlAffine<N, 2> + ConfigurationManifold<N>,
{
    if kinematic_waypoints.len() != kinematic.len() {
        return Err(PlanError::NonFinite {
            what: "the kinematic plan (one waypoint per segment expected)",
        });
    }
    let join = |q: &SVector<f64, N>, v: &Vector2<f64>| {
        let mut z = SVector::<f64, NM>::zeros();
        z.fixed_rows_mut::<N>(0).copy_from(q);
        z.fixed_rows_mut::<2>(N).copy_from(v);
        z
    };
    let missing = PlanError::NonFinite {
        what: "the kinematic plan's segments",
    };
    scaled
        .iter()
        .map(|s| {
            let k = s.from.segment;
            match s.inside {
                None => kinematic_waypoints
                    .get(k)
                    .map(|q| join(q, &Vector2::zeros()))
                    .ok_or(missing.clone()),
                Some((d, travelled, rate)) => {
                    let start = match k.checked_sub(1) {
                        None => q0,
                        Some(j) => kinematic_waypoints.get(j).ok_or(missing.clone())?,
                    };
                    let &(_, u) = kinematic.get(k).ok_or(missing.clone())?;
                    let m = u.amax();
                    let q = kinematic_flow(system, exact, start, &u, travelled / m)?;
                    Ok(join(&q, &(d * rate)))
                }
            }
        })
        .collect()
}

/// Integrates the dynamic plan from `z0`: the composed closed forms when given (and the
/// mode is `Auto`), else the mode's integrator (`Auto`: DOP853 at 1e-13 with projection).
fn verify<D, const NM: usize>(
    system: &D,
    exact: Option<&dyn ExactFlow<NM, 2>>,
    z0: &SVector<f64, NM>,
    segments: &[Segment<2>],
    mode: VerifyMode,
) -> Result<Option<(SVector<f64, NM>, VerifiedBy)>, PlanError>
where
    D: ControlAffine<NM, 2> + ConfigurationManifold<NM>,
{
    let integrate = |config: IntegratorConfig| -> Result<_, PlanError> {
        let end = simulate(system, z0, segments, &config, None)?.final_state;
        Ok(Some((end, VerifiedBy::Integrator(config))))
    };
    match (mode, exact) {
        (VerifyMode::None, _) => Ok(None),
        (VerifyMode::Auto, Some(flow)) => Ok(Some((
            compose_exact(flow, z0, segments)?,
            VerifiedBy::ExactFlow,
        ))),
        (VerifyMode::Auto, None) => integrate(default_integrator()),
        (VerifyMode::Integrate(config), _) => integrate(config),
    }
}

/// The scaled plan's parts, before they are typed: segments, waypoints, final state.
struct Scaling<const NM: usize> {
    scaled: Vec<Scaled>,
    waypoints: Vec<SVector<f64, NM>>,
    verified: Option<(SVector<f64, NM>, VerifiedBy)>,
}

/// The kinematic and dynamic systems with their closed-form flows, if any.
struct Systems<'a, K, D, const N: usize, const NM: usize> {
    kinematic: &'a K,
    dynamic: &'a D,
    exact: Option<(&'a dyn ExactFlow<N, 2>, &'a dyn ExactFlow<NM, 2>)>,
}

impl<K, D, const N: usize, const NM: usize> Systems<'_, K, D, N, NM>
where
    K: ControlAffine<N, 2> + ConfigurationManifold<N>,
    D: ControlAffine<NM, 2> + ConfigurationManifold<NM>,
{
    fn run<KS, KC>(
        &self,
        kinematic: &Plan<KS, KC>,
        to_vector: impl Fn(&KS) -> SVector<f64, N>,
        controls: impl Fn(&KC) -> Vector2<f64>,
        max_accel: f64,
        verify_mode: VerifyMode,
    ) -> Result<Scaling<NM>, PlanError> {
        let segments: Vec<(f64, Vector2<f64>)> = kinematic
            .segments
            .iter()
            .map(|s| (s.duration, controls(&s.controls)))
            .collect();
        let scaled = scale(&segments, max_accel)?;
        let q0 = to_vector(&kinematic.start);
        let kinematic_waypoints: Vec<SVector<f64, N>> =
            kinematic.waypoints.iter().map(&to_vector).collect();
        let waypoints = waypoints(
            self.kinematic,
            self.exact.map(|(k, _)| k),
            &q0,
            &segments,
            &kinematic_waypoints,
            &scaled,
        )?;
        let schedule: Vec<Segment<2>> = scaled
            .iter()
            .map(|s| Segment::new(s.duration, s.accel))
            .collect();
        let mut z0 = SVector::<f64, NM>::zeros();
        z0.fixed_rows_mut::<N>(0).copy_from(&q0);
        let verified = verify(
            self.dynamic,
            self.exact.map(|(_, d)| d),
            &z0,
            &schedule,
            verify_mode,
        )?;
        Ok(Scaling {
            scaled,
            waypoints,
            verified,
        })
    }
}

/// Checks that a dynamic start or goal is at rest (`max |rates|` at most `tolerance`),
/// as the time scaling needs.
pub(crate) fn at_rest(
    planner: &'static str,
    which: &'static str,
    rates: &Vector2<f64>,
    tolerance: f64,
) -> Result<(), PlanError> {
    // `amax` would drop a NaN (`f64::max` does): a NaN rate is reported as such.
    let rate = if rates.iter().any(|r| r.is_nan()) {
        f64::NAN
    } else {
        rates.amax()
    };
    if rate.is_nan() || rate > tolerance {
        return Err(PlanError::MovingEndpoint {
            planner,
            which,
            rate,
        });
    }
    Ok(())
}

/// The typed plan from its parts.
fn assemble<S, C, KS, KC, const NM: usize>(
    kinematic: Plan<KS, KC>,
    parts: Scaling<NM>,
    max_accel: f64,
    state: impl Fn(&SVector<f64, NM>) -> S,
    rest: impl Fn(&KS) -> S,
    controls: impl Fn(&Vector2<f64>) -> C,
    error: impl Fn(&S, &S) -> TerminalError,
) -> DynamicPlan<S, C, KS, KC> {
    let goal = rest(&kinematic.goal);
    let verification = parts.verified.map(|(end, method)| {
        let final_state = state(&end);
        Verification {
            error: error(&final_state, &goal),
            final_state,
            method,
        }
    });
    let labels = |k: usize| {
        kinematic
            .segments
            .get(k)
            .map_or(("", 0), |s: &PlanSegment<KC>| (s.label, s.step))
    };
    let segments = parts
        .scaled
        .iter()
        .map(|s| {
            let (label, step) = labels(s.from.segment);
            PlanSegment {
                duration: s.duration,
                controls: controls(&s.accel),
                label,
                step,
            }
        })
        .collect();
    let flags: Vec<Flag> = kinematic.flags.clone();
    DynamicPlan {
        plan: Plan {
            segments,
            waypoints: parts.waypoints.iter().map(state).collect(),
            flags,
            start: rest(&kinematic.start),
            goal,
            info: kinematic.info.clone(),
            verification,
        },
        phases: parts.scaled.iter().map(|s| s.from).collect(),
        kinematic,
        max_accel,
    }
}

fn knife_rest(s: &KnifeEdgeState) -> KnifeEdgeDynamicState {
    KnifeEdgeDynamicState {
        x: s.x,
        heading: s.heading,
        speed: 0.0,
        turn_rate: 0.0,
    }
}

fn knife_error(end: &KnifeEdgeDynamicState, goal: &KnifeEdgeDynamicState) -> TerminalError {
    TerminalError {
        position: (end.x - goal.x).norm(),
        heading: Some(crate::knife_edge::heading_error(
            &end.heading,
            &goal.heading,
        )),
        rest: Some(end.speed.abs().max(end.turn_rate.abs())),
        ..TerminalError::default()
    }
}

fn knife_plan<K, D>(
    systems: &Systems<'_, K, D, 6, 8>,
    kinematic: KnifeEdgePlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<KnifeEdgeDynamicPlan, PlanError>
where
    K: ControlAffine<6, 2> + ConfigurationManifold<6>,
    D: ControlAffine<8, 2> + ConfigurationManifold<8>,
{
    let parts = systems.run(
        &kinematic,
        KnifeEdgeState::to_vector,
        KnifeEdgeControls::to_vector,
        max_accel,
        verify,
    )?;
    Ok(assemble(
        kinematic,
        parts,
        max_accel,
        KnifeEdgeDynamicState::from_vector,
        knife_rest,
        |a| KnifeEdgeDynamicControls {
            accel: a.x,
            turn_accel: a.y,
        },
        knife_error,
    ))
}

/// The knife-edge plan `kinematic` on `surface`, time-scaled rest to rest with the
/// acceleration bound `max_accel` (finite, > 0): `|V'|, |omega'| <= max_accel`, and
/// `|V|`, `|omega|` never above the kinematic plan's. Verified as `verify` asks (`Auto`:
/// closed forms on the plane and the sphere, DOP853 at 1e-13 elsewhere).
///
/// # Errors
///
/// [`PlanError::InvalidOption`] for a bad `max_accel`; verification errors.
pub fn knife_edge(
    surface: &AnySurface,
    kinematic: KnifeEdgePlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<KnifeEdgeDynamicPlan, PlanError> {
    let knife = KnifeEdge::new(surface.clone());
    let dynamic = KnifeEdgeDynamic::new(surface.clone());
    let exact: Option<(&dyn ExactFlow<6, 2>, &dyn ExactFlow<8, 2>)> =
        chaplygin_systems::has_exact_flow(surface).then_some((&knife, &dynamic));
    let systems = Systems {
        kinematic: &knife,
        dynamic: &dynamic,
        exact,
    };
    knife_plan(&systems, kinematic, max_accel, verify)
}

/// [`knife_edge`] on any surface `M`, every flow integrated (DOP853 at 1e-13 with
/// projection, or the integrator `verify` names).
///
/// # Errors
///
/// As [`knife_edge`].
pub fn knife_edge_on_surface<M: Surface + Clone>(
    surface: &M,
    kinematic: KnifeEdgePlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<KnifeEdgeDynamicPlan, PlanError> {
    let knife = KnifeEdge::new(surface.clone());
    let dynamic = KnifeEdgeDynamic::new(surface.clone());
    let systems = Systems {
        kinematic: &knife,
        dynamic: &dynamic,
        exact: None,
    };
    knife_plan(&systems, kinematic, max_accel, verify)
}

fn ball_rest(s: &RollingSphereState) -> RollingSphereDynamicState {
    RollingSphereDynamicState {
        x: s.x,
        attitude: s.attitude,
        gamma: s.gamma,
        sigma: s.sigma,
        omega1: 0.0,
        omega2: 0.0,
    }
}

fn ball_error(end: &RollingSphereDynamicState, goal: &RollingSphereDynamicState) -> TerminalError {
    TerminalError {
        position: (end.x - goal.x).norm(),
        attitude: Some(attitude_error(&end.attitude, &goal.attitude)),
        rest: Some(end.omega1.abs().max(end.omega2.abs())),
        ..TerminalError::default()
    }
}

fn ball_plan<K, D>(
    systems: &Systems<'_, K, D, 18, 20>,
    kinematic: BallPlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<BallDynamicPlan, PlanError>
where
    K: ControlAffine<18, 2> + ConfigurationManifold<18>,
    D: ControlAffine<20, 2> + ConfigurationManifold<20>,
{
    let parts = systems.run(
        &kinematic,
        RollingSphereState::to_vector,
        BallControls::to_vector,
        max_accel,
        verify,
    )?;
    Ok(assemble(
        kinematic,
        parts,
        max_accel,
        RollingSphereDynamicState::from_vector,
        ball_rest,
        |a| BallDynamicControls { alpha: *a },
        ball_error,
    ))
}

/// The rolling-sphere plan `kinematic` of a ball of `ball_radius` on `surface`,
/// time-scaled rest to rest with the bound `max_accel` on `|alpha1|, |alpha2|`; verified
/// as [`knife_edge`]. The goal's frame is not a goal, as for the kinematic plan.
///
/// # Errors
///
/// As [`knife_edge`], and [`PlanError::System`] for a bad radius.
pub fn rolling_sphere(
    surface: &AnySurface,
    ball_radius: f64,
    kinematic: BallPlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<BallDynamicPlan, PlanError> {
    let ball = RollingSphere::new(surface.clone(), ball_radius)?;
    let dynamic = RollingSphereDynamic::new(surface.clone(), ball_radius)?;
    let exact: Option<(&dyn ExactFlow<18, 2>, &dyn ExactFlow<20, 2>)> =
        chaplygin_systems::has_exact_flow(surface).then_some((&ball, &dynamic));
    let systems = Systems {
        kinematic: &ball,
        dynamic: &dynamic,
        exact,
    };
    ball_plan(&systems, kinematic, max_accel, verify)
}

/// [`rolling_sphere`] on any surface `M`, every flow integrated.
///
/// # Errors
///
/// As [`rolling_sphere`].
pub fn rolling_sphere_on_surface<M: Surface + Clone>(
    surface: &M,
    ball_radius: f64,
    kinematic: BallPlan,
    max_accel: f64,
    verify: VerifyMode,
) -> Result<BallDynamicPlan, PlanError> {
    let ball = RollingSphere::new(surface.clone(), ball_radius)?;
    let dynamic = RollingSphereDynamic::new(surface.clone(), ball_radius)?;
    let systems = Systems {
        kinematic: &ball,
        dynamic: &dynamic,
        exact: None,
    };
    ball_plan(&systems, kinematic, max_accel, verify)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each scaled segment covers the kinematic length `L = m T` along `d` and ends at
    /// rest; the rates never exceed the kinematic `m` nor the accelerations `a`.
    #[test]
    fn scaling_covers_each_segment_and_respects_the_bounds() -> Result<(), PlanError> {
        let segments = [
            (2.0, Vector2::new(0.0, 1.2)),
            (0.0, Vector2::zeros()),
            (1.5, Vector2::new(-3.0, 0.5)),
            (0.1, Vector2::new(0.2, 0.0)),
        ];
        for a in [0.05, 1.0, 7.0, 1e6] {
            let scaled = scale(&segments, a)?;
            for (k, &(t, u)) in segments.iter().enumerate() {
                let (mut s, mut v) = (0.0, 0.0);
                for part in scaled.iter().filter(|s| s.from.segment == k) {
                    let acc = part.accel.amax() * part.accel.dot(&u).signum();
                    assert!(part.accel.amax() <= a * (1.0 + 1e-15));
                    s += v * part.duration + 0.5 * acc * part.duration * part.duration;
                    v += acc * part.duration;
                    assert!(v <= u.amax() * (1.0 + 1e-15));
                }
                let length = u.amax() * t;
                // Rounding of a handful of operations on O(1) numbers, relative.
                assert!((s - length).abs() <= 1e-12 * length.max(1.0), "a {a} k {k}");
                assert!(v.abs() <= 1e-12 * u.amax().max(1.0));
            }
        }
        Ok(())
    }

    #[test]
    fn bad_bounds_are_refused() {
        for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = scale(&[(1.0, Vector2::new(1.0, 0.0))], a).err();
            assert!(
                matches!(
                    err,
                    Some(PlanError::InvalidOption {
                        option: "max_accel",
                        ..
                    })
                ),
                "{a}: {err:?}"
            );
        }
    }
}
