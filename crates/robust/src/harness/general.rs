//! The `general_planners` harness: the planners on any surface
//! (`chaplygin_planners::any::plan_on_surface`, i.e. `general::knife_edge`,
//! `general::rolling_disk`, `general::rolling_sphere` with the geodesic solver) on
//! structured random valid inputs.

use super::{
    FiniteControls, PLANNER_TOLERANCE, PointInput, non_finite_segment, point_attitude, range,
    tangent, unit_interval,
};
use crate::Violation;
use arbitrary::{Arbitrary, Unstructured};
use chaplygin_geometry::project::project_to_tangent;
use chaplygin_geometry::{Ellipsoid, FormulaSurface, Hyperboloid, Surface, Torus, s2, so3};
use chaplygin_integrator::IntegratorError;
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::{
    GeneralOptions, GeodesicError, Plan, PlanError, PlanOptions, Timing, VerifyMode,
    default_integrator,
};
use chaplygin_systems::{
    KnifeEdgeState, RollingDiskState, RollingSphereState, SystemKind, default_frame,
};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

const T: &str = "general_planners";

/// The work bound of one input, part 1: the most DOP853 steps of one geodesic
/// integration (the solver's default is 200 000; the geodesics of these surfaces take
/// at most a few thousand steps at `1e-13`, so the bound only cuts runaway shots).
pub const GEODESIC_MAX_STEPS: usize = 20_000;
/// The work bound, part 2: the most steps of the verification (DOP853 at `1e-13` with
/// projection; the default is `10^7`).
pub const VERIFY_MAX_STEPS: usize = 200_000;

/// The work bound, part 3: Levenberg-Marquardt iterations per initial guess of the ball's
/// rate solve (the default is 60). Each iteration re-rolls the 11 rolls for a 22-column
/// Jacobian; with a ball larger than the radii of curvature of a wiggly graph, 2 x 60
/// iterations took 6 s (release), 2 x 30 take 4 s, under libFuzzer's 10 s timeout.
pub const BALL_MAX_ITERATIONS: usize = 30;

/// The structured input of [`general_planners`] (read by `arbitrary`; every field maps
/// to a valid value: the planners see only requests they must plan or refuse with a
/// documented typed error).
#[derive(Debug, Arbitrary)]
pub struct GeneralInput {
    /// `% 3`: knife edge, rolling disk, rolling sphere.
    system: u8,
    /// `% 4`: ellipsoid, torus, hyperboloid, graph `x3 = a sin(b x1) cos(c x2)`.
    surface: u8,
    /// Ellipsoid `% 4`: three axes, spheroid (`a = b`), sphere, near-sphere (axes
    /// `1, 1 + offset, 1 + 2 offset`).
    shape: u8,
    /// Length scale `10^(k mod 7 - 3)`: 1e-3 .. 1e3.
    scale: u8,
    /// Surface parameters; the last one is the disk / ball radius.
    params: [u16; 4],
    start: PointInput,
    goal: PointInput,
    /// Which degenerate class the goal is moved to (`% 7`, 0: none).
    snap: u8,
    /// The offset from the class: `0, 1e-6, 1e-9, 1e-12, 1e-15`.
    offset: u8,
    /// The step duration `T` in `[0.1, 5]`.
    duration: u16,
    /// Explicit switching times: slot `i` lasts `T (0.25 + k_i / 128)`, or 0 for `k_i = 0`.
    slots: Option<[u8; 11]>,
    /// `project_onto_manifold`.
    project: bool,
    /// Geodesic solver options: fan rays `[16, 8, 24, 4][k % 4]`, starts
    /// `[8, 4, 2, 8][k / 4 % 4]`.
    solver: u8,
}

/// The surface of an input, with its size and the parametrisation that puts points on it.
#[derive(Debug, Clone)]
enum Shape {
    /// `(a sin(pi v) cos(2 pi u), b sin(pi v) sin(2 pi u), c cos(pi v))`.
    Ellipsoid(Ellipsoid),
    /// `u, v` in `2 pi [0, 1]`, `v` from `-pi`.
    Torus(Torus),
    /// The ruled parametrisation, `v in [-3, 3]`.
    Hyperboloid(Hyperboloid),
    /// `x3 = a sin(b x1) cos(c x2)`, `(x1, x2) in s [-3, 3]^2`.
    Graph {
        surface: FormulaSurface,
        abc: [f64; 3],
        scale: f64,
    },
}

impl Shape {
    fn new(input: &GeneralInput, scale: f64, offset: f64) -> Result<(Self, f64), Violation> {
        let p = input.params;
        let refused = |e: &dyn std::fmt::Display| {
            Violation::new(T, format!("valid surface refused ({e}): {input:?}"))
        };
        Ok(match input.surface % 4 {
            0 => {
                // Axis ratios 2^[-2, 2] (up to 16 between two axes): mildly degenerate.
                let axis = |v: u16| scale * 2f64.powf(range(v, -2.0, 2.0));
                let a = axis(p[0]);
                let axes = match input.shape % 4 {
                    0 => [a, axis(p[1]), axis(p[2])],
                    1 => [a, a, axis(p[2])],
                    2 => [a, a, a],
                    _ => [a, a * (1.0 + offset), a * (1.0 + 2.0 * offset)],
                };
                let length = axes.iter().copied().fold(0.0, f64::max);
                let e = Ellipsoid::new(axes).map_err(|e| refused(&e))?;
                (Self::Ellipsoid(e), length)
            }
            1 => {
                let big = scale * range(p[0], 1.0, 6.0);
                let ratio = range(p[1], 0.05, 0.95);
                let t = Torus::new(big, big * ratio).map_err(|e| refused(&e))?;
                (Self::Torus(t), big * (1.0 + ratio))
            }
            2 => {
                let a = scale * range(p[0], 0.3, 3.0);
                let h = Hyperboloid::new(a).map_err(|e| refused(&e))?;
                (Self::Hyperboloid(h), 4.0 * a)
            }
            _ => {
                let abc = [
                    scale * range(p[0], 0.0, 0.5),
                    range(p[1], 0.2, 2.0) / scale,
                    range(p[2], 0.2, 2.0) / scale,
                ];
                let formula = format!(
                    "x3 - {:e}*sin({:e}*x1)*cos({:e}*x2)",
                    abc[0], abc[1], abc[2]
                );
                let surface = FormulaSurface::new(&formula).map_err(|e| refused(&e))?;
                (
                    Self::Graph {
                        surface,
                        abc,
                        scale,
                    },
                    3.0 * scale,
                )
            }
        })
    }

    /// The point at parameters `(u, v)` (in `[0, 1]`, a little beyond after a snap).
    fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        match self {
            Self::Ellipsoid(m) => {
                let ax = m.semi_axes();
                let (t, p) = (PI * v, 2.0 * PI * u);
                Vector3::new(
                    ax[0] * t.sin() * p.cos(),
                    ax[1] * t.sin() * p.sin(),
                    ax[2] * t.cos(),
                )
            }
            Self::Torus(m) => m.point(2.0 * PI * u, 2.0 * PI * v - PI),
            Self::Hyperboloid(m) => {
                let (u, v) = (2.0 * PI * u, 6.0 * v - 3.0);
                Vector3::new(u.cos() - v * u.sin(), u.sin() + v * u.cos(), v) * m.waist()
            }
            Self::Graph { abc, scale, .. } => {
                let (x1, x2) = (scale * (6.0 * u - 3.0), scale * (6.0 * v - 3.0));
                Vector3::new(x1, x2, abc[0] * (abc[1] * x1).sin() * (abc[2] * x2).cos())
            }
        }
    }

    /// The parameters of `-x` (every one of these surfaces is symmetric about 0).
    fn antipode(&self, u: f64, v: f64) -> (f64, f64) {
        match self {
            Self::Graph { .. } => (1.0 - u, 1.0 - v),
            _ => (u + 0.5, 1.0 - v),
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Self::Ellipsoid(_) => "ellipsoid",
            Self::Torus(_) => "torus",
            Self::Hyperboloid(_) => "hyperboloid",
            Self::Graph { .. } => "graph",
        }
    }
}

/// Everything of one case but the surface type.
struct Case<'a> {
    input: &'a GeneralInput,
    length: f64,
    system: SystemKind,
    /// Ball or disk radius (0 for the knife edge).
    radius: f64,
    x0: Vector3<f64>,
    xf: Vector3<f64>,
    h0: f64,
    hf: f64,
    /// Goal heading along the chord (snap class 6, knife edge and disk).
    aligned: bool,
    /// Goal `b3` on the normal (snap class 6, ball).
    b3_normal: bool,
    offset: f64,
    timing: Timing,
    /// The total time of the plan.
    total: f64,
    zero_slot: bool,
    options: PlanOptions,
    general: GeneralOptions,
}

/// The outcome of one input that passed: what the planners did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// A plan that reaches its goal.
    Reached,
    /// `PlanError::Geodesic(NotConverged)`.
    GeodesicNotConverged,
    /// `PlanError::BallNotConverged`.
    BallNotConverged,
    /// `PlanError::ZeroDurationStep` (explicit switching times with an empty slot).
    ZeroDurationStep,
    /// A step limit of the work bound ([`GEODESIC_MAX_STEPS`], [`VERIFY_MAX_STEPS`]).
    WorkBound,
    /// The bytes are not an input.
    Skipped,
}

/// The planners on any surface (`chaplygin_planners::any::plan_on_surface`) on a
/// structured random valid request: an ellipsoid (axis ratios up to 16, spheroids,
/// spheres, near-spheres), a torus, a hyperboloid or the graph
/// `x3 = a sin(b x1) cos(c x2)` (a [`FormulaSurface`], `a` small, `a = 0` the plane) at
/// scale 1e-3 .. 1e3; start and goal on `Q` from the parametrisations (headings tangent
/// in the default frame, ball frames `default_frame(n)`), the goal optionally moved to
/// within `1e-6 .. 1e-15` of a degenerate class (the same point, `-x`, the same point
/// and heading, both on the equator / waist, pole to pole / both on the inner equator,
/// heading along the chord or `b3` on the normal); random timing (step duration or
/// switching times with empty slots), projection on or off, fan and start counts.
///
/// Property: a plan's segments and waypoints are finite, it is verified, and the final
/// state (recomputed here from `final_state`) is within [`PLANNER_TOLERANCE`] of the
/// goal asked for and of the goal planned to (position relative to the surface's size,
/// angles absolute, the disk's rest rates relative to its largest rates), as the plan
/// reports. Otherwise the error must be one of the documented typed ones ([`Outcome`]):
/// a geodesic or ball solve that did not converge (with a finite or infinite best
/// residual, never NaN), an empty time slot for a step that must move, a step limit of
/// the work bound. Anything else is a [`Violation`] (`OffManifold`, an `OffSurface` of the
/// geodesic solver and a projection failure included: planners-1, planners-2 and
/// general-1 are fixed).
pub fn general_planners(data: &[u8]) -> Result<(), Violation> {
    general_planners_outcome(data).map(|_| ())
}

/// [`general_planners`] with what happened (for the tallies of docs/reliability.md).
pub fn general_planners_outcome(data: &[u8]) -> Result<Outcome, Violation> {
    general_planners_explained(data).0
}

/// [`general_planners_outcome`] and the decoded request (surface, system, start, goal,
/// timing, options), for reports.
pub fn general_planners_explained(data: &[u8]) -> (Result<Outcome, Violation>, String) {
    let Ok(input) = GeneralInput::arbitrary(&mut Unstructured::new(data)) else {
        return (Ok(Outcome::Skipped), "not an input".into());
    };
    match decoded(&input) {
        Ok(r) => r,
        Err(v) => (Err(v), format!("{input:?}")),
    }
}

fn decoded(input: &GeneralInput) -> Result<(Result<Outcome, Violation>, String), Violation> {
    let scale = 10f64.powi(i32::from(input.scale % 7) - 3);
    let offset = crate::pick([0.0, 1e-6, 1e-9, 1e-12, 1e-15], usize::from(input.offset));
    let (shape, length) = Shape::new(input, scale, offset)?;
    let (s, g) = (&input.start, &input.goal);
    let (mut u0, mut v0) = (unit_interval(s.a), unit_interval(s.b));
    let (mut uf, mut vf) = (unit_interval(g.a), unit_interval(g.b));
    let h0 = range(s.heading, -PI, PI);
    let mut hf = range(g.heading, -PI, PI);
    let mut aligned = false;
    let mut b3_normal = false;
    match input.snap % 7 {
        1 => (uf, vf) = (u0 + offset, v0 + offset),
        2 => {
            let (u, v) = shape.antipode(u0, v0);
            (uf, vf) = (u + offset, v + offset);
        }
        3 => {
            (uf, vf) = (u0 + offset, v0);
            hf = h0 + offset;
        }
        // the equator (ellipsoid), outer equator (torus), waist (hyperboloid), x2 = 0
        4 => (v0, vf) = (0.5 - offset, 0.5 + offset),
        // pole to pole, the inner equator, the ends of the hyperboloid / graph patch
        5 => (v0, vf) = (offset, 1.0 - offset),
        6 => {
            aligned = true;
            b3_normal = true;
        }
        _ => {}
    }
    if input.snap % 7 == 5 && matches!(shape, Shape::Ellipsoid(_)) {
        // pole to pole along (nearly) the same meridian
        uf = u0 + offset;
    }
    u0 = u0.clamp(-1.0, 2.0);
    uf = uf.clamp(-1.0, 2.0);
    let (x0, xf) = (shape.point(u0, v0), shape.point(uf, vf));
    let radius = length * range(input.params[3], 0.02, 0.5);
    let (system, steps) = match input.system % 3 {
        0 => (SystemKind::KnifeEdge, 3),
        1 => (SystemKind::RollingDisk, 3),
        _ => (SystemKind::RollingSphere, 11),
    };
    let t = range(input.duration, 0.1, 5.0);
    let (timing, total, zero_slot) = match &input.slots {
        None => (Timing::StepDuration(t), t * steps as f64, false),
        Some(k) => {
            let mut times = Vec::with_capacity(steps);
            let mut at = 0.0;
            let mut zero = false;
            for &ki in k.iter().take(steps) {
                if ki == 0 {
                    zero = true;
                } else {
                    at += t * (0.25 + f64::from(ki) / 128.0);
                }
                times.push(at);
            }
            (Timing::SwitchTimes(times), at, zero)
        }
    };
    let options = PlanOptions::default()
        .with_project_onto_manifold(input.project)
        .with_verify(VerifyMode::Integrate(
            default_integrator().with_max_steps(VERIFY_MAX_STEPS),
        ));
    let mut general = GeneralOptions::default();
    general.geodesic.max_steps = GEODESIC_MAX_STEPS;
    general.geodesic.fan_headings = crate::pick([16, 8, 24, 4], usize::from(input.solver));
    general.geodesic.max_starts = crate::pick([8, 4, 2, 8], usize::from(input.solver / 4));
    general.ball_max_iterations = BALL_MAX_ITERATIONS;
    let case = Case {
        input,
        length,
        system,
        radius,
        x0,
        xf,
        h0,
        hf,
        aligned,
        b3_normal,
        offset,
        timing,
        total,
        zero_slot,
        options,
        general,
    };
    Ok(match &shape {
        Shape::Ellipsoid(m) => run(m, &shape, &case),
        Shape::Torus(m) => run(m, &shape, &case),
        Shape::Hyperboloid(m) => run(m, &shape, &case),
        Shape::Graph { surface, .. } => run(surface, &shape, &case),
    })
}

/// The unit tangent along the chord `to - x` at `x` (normal `n`), turned by `angle`;
/// `None` when the chord has no tangent part.
fn chord_heading(
    n: &Vector3<f64>,
    x: &Vector3<f64>,
    to: &Vector3<f64>,
    angle: f64,
) -> Option<Vector3<f64>> {
    let d = project_to_tangent(n, &(to - x));
    let norm = d.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let d = d / norm;
    Some(so3::exp(&(n * angle)) * d)
}

fn run<M: Surface + Clone>(
    surface: &M,
    shape: &Shape,
    case: &Case<'_>,
) -> (Result<Outcome, Violation>, String) {
    let (x0, xf) = (case.x0, case.xf);
    let (n0, nf) = (surface.normal(&x0), surface.normal(&xf));
    let mut heading0 = tangent(&n0, case.h0);
    let mut headingf = tangent(&nf, case.hf);
    if case.aligned {
        // Along the chord at both ends (the geodesic's headings to first order): the
        // turns on the spot are nearly null.
        if let Some(h) = chord_heading(&n0, &x0, &xf, case.offset) {
            heading0 = h;
        }
        if let Some(h) = chord_heading(&nf, &xf, &(2.0 * xf - x0), case.offset) {
            headingf = h;
        }
    }
    let attitude =
        |p: &PointInput, n: &Vector3<f64>, b3n: bool| point_attitude(p, n, b3n, case.offset);
    let ball = |x: Vector3<f64>, attitude: Matrix3<f64>| {
        let (gamma, sigma) = default_frame(&surface.normal(&x));
        RollingSphereState {
            x,
            attitude,
            gamma,
            sigma,
        }
    };
    let disk = |x: Vector3<f64>, heading: Vector3<f64>| RollingDiskState {
        x,
        heading,
        roll_rate: 0.0,
        steer_rate: 0.0,
    };
    let endpoints = match case.system {
        SystemKind::KnifeEdge => Endpoints::KnifeEdge {
            start: KnifeEdgeState {
                x: x0,
                heading: heading0,
            },
            goal: KnifeEdgeState {
                x: xf,
                heading: headingf,
            },
        },
        SystemKind::RollingDisk => Endpoints::RollingDisk {
            disk_radius: case.radius,
            start: disk(x0, heading0),
            goal: disk(xf, headingf),
        },
        _ => Endpoints::RollingSphere {
            ball_radius: case.radius,
            start: ball(x0, attitude(&case.input.start, &n0, false)),
            goal: ball(xf, attitude(&case.input.goal, &nf, case.b3_normal)),
        },
    };
    let describe = || {
        format!(
            "{} (length {:e}) {:?}, {endpoints:?}, {:?}, project {}, fan {} starts {}",
            shape.name(),
            case.length,
            shape,
            case.timing,
            case.options.project_onto_manifold,
            case.general.geodesic.fan_headings,
            case.general.geodesic.max_starts,
        )
    };
    let result = any::plan_on_surface(
        surface,
        &endpoints,
        &case.timing,
        &case.options,
        &case.general,
    );
    let outcome = match &result {
        Ok(plan) => check_any(case, plan, &endpoints, &describe).map(|()| Outcome::Reached),
        Err(e) => classify(case, e)
            .ok_or_else(|| Violation::new(T, format!("{e} ({e:?}) for {}", describe()))),
    };
    let what = match &result {
        Ok(plan) => format!("{}; reported error {:?}", describe(), plan.error()),
        Err(e) => format!("{}; error {e:?}", describe()),
    };
    (outcome, what)
}

/// What the checks need of a planned state: finiteness, and its errors against a goal.
trait Planned: std::fmt::Debug {
    /// Every number finite.
    fn finite(&self) -> bool;
    /// Position (absolute), heading or attitude angle, rest rate against `goal`.
    fn errors(&self, goal: &Self) -> (f64, f64, f64);
}

impl Planned for KnifeEdgeState {
    fn finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
    fn errors(&self, goal: &Self) -> (f64, f64, f64) {
        (
            (self.x - goal.x).norm(),
            s2::angle_between(&self.heading, &goal.heading),
            0.0,
        )
    }
}

impl Planned for RollingDiskState {
    fn finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
    fn errors(&self, goal: &Self) -> (f64, f64, f64) {
        (
            (self.x - goal.x).norm(),
            s2::angle_between(&self.heading, &goal.heading),
            self.roll_rate.abs().max(self.steer_rate.abs()),
        )
    }
}

impl Planned for RollingSphereState {
    fn finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
    fn errors(&self, goal: &Self) -> (f64, f64, f64) {
        let attitude = so3::log(&(self.attitude.transpose() * goal.attitude)).norm();
        ((self.x - goal.x).norm(), attitude, 0.0)
    }
}

/// [`check_plan`] on the plan of the endpoints' system, against the goal asked.
fn check_any(
    case: &Case<'_>,
    plan: &AnyPlan,
    endpoints: &Endpoints,
    describe: &dyn Fn() -> String,
) -> Result<(), Violation> {
    if let Some(segment) = non_finite_segment(plan) {
        return Err(Violation::new(
            T,
            format!("non-finite segment {segment} for {}", describe()),
        ));
    }
    match (plan, endpoints) {
        (AnyPlan::KnifeEdge(p), Endpoints::KnifeEdge { goal, .. }) => {
            check_plan(case, p, goal, describe)
        }
        (AnyPlan::RollingDisk(p), Endpoints::RollingDisk { goal, .. }) => {
            check_plan(case, p, goal, describe)
        }
        (AnyPlan::RollingSphere(p), Endpoints::RollingSphere { goal, .. }) => {
            check_plan(case, p, goal, describe)
        }
        _ => Err(Violation::new(
            T,
            format!("a plan of another system for {}", describe()),
        )),
    }
}

fn check_plan<S: Planned, C: FiniteControls>(
    case: &Case<'_>,
    plan: &Plan<S, C>,
    asked: &S,
    describe: &dyn Fn() -> String,
) -> Result<(), Violation> {
    let fail = |what: String| Err(Violation::new(T, format!("{what} for {}", describe())));
    let sum: f64 = plan.segments.iter().map(|s| s.duration).sum();
    if (sum - case.total).abs() > 1e-12 * case.total.max(1.0) {
        return fail(format!("segments last {sum} but the timing {}", case.total));
    }
    if let Some(w) = plan.waypoints.iter().find(|w| !w.finite()) {
        return fail(format!("non-finite waypoint {w:?}"));
    }
    let Some(verified) = &plan.verification else {
        return fail("unverified plan".into());
    };
    let (reported, last) = (verified.error, &verified.final_state);
    if !last.finite() {
        return fail(format!("non-finite final state {last:?}"));
    }
    // Relative errors: position over the surface's size, angles absolute, the disk's
    // rest rate relative to the rates it reached (about (angle or L / r) / T).
    let slot = case.total / 3.0;
    let rest_scale = slot / (1.0 + case.length / case.radius.max(f64::MIN_POSITIVE));
    let relative = |(p, a, r): (f64, f64, f64)| (p / case.length).max(a).max(r * rest_scale);
    let (to_planned, to_asked) = (last.errors(&plan.goal), last.errors(asked));
    let worst = relative(to_planned).max(relative(to_asked));
    if worst.is_nan() || worst > PLANNER_TOLERANCE {
        return fail(format!(
            "goal missed: relative {worst:e} (to the goal planned to {to_planned:?}, to the goal asked {to_asked:?}; reported {reported:?})"
        ));
    }
    // The reported error is the same measure against the goal planned to.
    let rep = relative((
        reported.position,
        reported.heading.or(reported.attitude).unwrap_or(0.0),
        reported.rest.unwrap_or(0.0),
    ));
    if rep.is_nan() || (rep - relative(to_planned)).abs() > 1e-3 * PLANNER_TOLERANCE {
        return fail(format!(
            "reported error {reported:?} (relative {rep:e}) but the final state is at {to_planned:?}"
        ));
    }
    Ok(())
}

/// The typed errors accepted (see [`general_planners`]), or `None`.
fn classify(case: &Case<'_>, e: &PlanError) -> Option<Outcome> {
    match e {
        PlanError::Geodesic(GeodesicError::NotConverged { best_residual, .. })
            if !best_residual.is_nan() =>
        {
            Some(Outcome::GeodesicNotConverged)
        }
        PlanError::BallNotConverged { best_residual, .. } if !best_residual.is_nan() => {
            Some(Outcome::BallNotConverged)
        }
        PlanError::ZeroDurationStep { .. } if case.zero_slot => Some(Outcome::ZeroDurationStep),
        PlanError::Geodesic(GeodesicError::Integration(IntegratorError::MaxSteps {
            max_steps,
            ..
        })) if *max_steps == GEODESIC_MAX_STEPS => Some(Outcome::WorkBound),
        PlanError::Verification(IntegratorError::MaxSteps { max_steps, .. })
            if *max_steps == VERIFY_MAX_STEPS =>
        {
            Some(Outcome::WorkBound)
        }
        _ => None,
    }
}
