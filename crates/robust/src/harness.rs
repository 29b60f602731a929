//! The harnesses: one function per fuzz target, bytes in, `Ok(())` or a [`Violation`].

use crate::Violation;
use arbitrary::{Arbitrary, Unstructured};
use chaplygin_geometry::{AnySurface, Hyperboloid, Plane, Sphere, Surface, Torus, so3};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::{
    BallControls, BallDynamicControls, DiskControls, KnifeEdgeControls, KnifeEdgeDynamicControls,
    Plan, PlanError, PlanOptions, RulingFamily, Timing,
};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState, default_frame};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use std::f64::consts::PI;

pub mod general;
pub use general::general_planners;
pub mod lie;
pub use lie::lie_commands;

/// Step limit of the fuzzed `simulate` runs: every run ends quickly (a `MaxSteps` error
/// is a valid answer), so the fuzzer spends its time on inputs, not on integration.
pub const SIMULATE_MAX_STEPS: usize = 2_000;
/// Most trajectory samples a fuzzed `simulate` run may ask for (larger ones are skipped).
pub const SIMULATE_MAX_SAMPLES: f64 = 2_000.0;

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// The value of the `k`-th symbol (alphabetical) in the expression harness: distinct,
/// inside the domain of `sqrt` and `ln`, away from the integers.
fn symbol_value(k: usize) -> f64 {
    0.375 + 0.25 * k as f64
}

/// Whether two evaluations agree in kind: both finite, or both not. (Their values may
/// differ: the printer writes sums in canonical order, and reparsing reassociates them, so
/// an ill-conditioned expression such as `tan(1e9 + x - ...)` changes in the 6th digit.)
/// Values beyond `1e300` are not compared (reassociation may overflow them).
fn same_kind(a: f64, b: f64) -> bool {
    a.is_finite() == b.is_finite() || a.abs() > 1e300 || b.abs() > 1e300
}

/// The expression parser: any text parses or gives a `ParseError`; a parsed expression
/// evaluates (an `EvalError` is allowed), differentiates in each of its (first four)
/// symbols, and prints to text that parses back to an expression with no new symbol,
/// whose value is finite exactly when the original's is.
pub fn expr(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "expr";
    let Some(text) = text(data) else {
        return Ok(());
    };
    let Ok(e) = chaplygin_expr::parse::parse(text) else {
        return Ok(());
    };
    let symbols = e.symbols();
    let value = |name: &str| symbols.iter().position(|s| s == name).map(symbol_value);
    let v = e.eval(&value);
    let printed = e.to_string();
    let again = chaplygin_expr::parse::parse(&printed).map_err(|err| {
        Violation::new(
            T,
            format!("{text:?} printed as {printed:?}, which does not parse: {err}"),
        )
    })?;
    // Reparsing may simplify further (`e + e - 2*e` printed, read back as 0), so symbols
    // may disappear; a symbol that appears was made by the printer (`inf` for a constant).
    let again_symbols = again.symbols();
    if let Some(new) = again_symbols.iter().find(|s| !symbols.contains(s)) {
        return Err(Violation::new(
            T,
            format!("{text:?} printed as {printed:?}, which reads back with a new symbol `{new}`"),
        ));
    }
    if let (Ok(a), Ok(b)) = (&v, again.eval(&value))
        && !same_kind(*a, b)
    {
        return Err(Violation::new(
            T,
            format!("{text:?} = {a:e} but its printed form {printed:?} = {b:e}"),
        ));
    }
    for s in symbols.iter().take(4) {
        let d = e.diff(s);
        let _ = d.eval(&value);
    }
    Ok(())
}

/// The system-file parser (`chaplygin_api::audit::System::from_json_text`, system files and
/// built-in system requests): any text is an error or a
/// system whose fields have one component per state and whose dimension is at most the
/// number of states.
pub fn system_file(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "system_file";
    let Some(text) = text(data) else {
        return Ok(());
    };
    let Ok(chaplygin_api::audit::System { loaded, .. }) =
        chaplygin_api::audit::System::from_json_text(text, None)
    else {
        return Ok(());
    };
    let s = &loaded.built.symbolic;
    let n = s.state.len();
    let fields = s.drift.iter().chain(s.controls.iter());
    for (i, f) in fields.enumerate() {
        if f.len() != n {
            return Err(Violation::new(
                T,
                format!("field {i} has {} components for {n} states", f.len()),
            ));
        }
    }
    if s.dimension > n {
        return Err(Violation::new(
            T,
            format!("dimension {} > {n} states", s.dimension),
        ));
    }
    if let Some(eq) = &loaded.equilibrium
        && eq.len() != n
    {
        return Err(Violation::new(
            T,
            format!("equilibrium with {} values for {n} states", eq.len()),
        ));
    }
    Ok(())
}

/// Every number in `v` is finite (serde_json cannot hold NaN, but a float could be
/// written as `null`), and its path otherwise.
fn first_null(v: &Value, path: &str) -> Option<String> {
    match v {
        Value::Null => Some(path.to_owned()),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| first_null(x, &format!("{path}.{k}"))),
        _ => None,
    }
}

/// A response text is one valid JSON object with no `null` (a non-finite float).
fn check_response(target: &'static str, input: &str, out: &str) -> Result<(), Violation> {
    let value: Value = serde_json::from_str(out).map_err(|e| {
        Violation::new(
            target,
            format!("response is not JSON ({e}) for {input:?}: {out:.200}"),
        )
    })?;
    if let Some(path) = first_null(&value, "response") {
        return Err(Violation::new(
            target,
            format!("null (a non-finite number) at {path} for {input:?}"),
        ));
    }
    Ok(())
}

/// An error is one non-empty line.
fn check_error(
    target: &'static str,
    input: &str,
    e: &chaplygin_api::ApiError,
) -> Result<(), Violation> {
    let line = e.one_line();
    if line.is_empty() || line.contains(['\n', '\r']) {
        return Err(Violation::new(
            target,
            format!("bad error {line:?} for {input:?}"),
        ));
    }
    Ok(())
}

/// A typed response, serialised as the command line prints it.
fn response_text<T: serde::Serialize>(
    target: &'static str,
    input: &str,
    out: &T,
) -> Result<String, Violation> {
    serde_json::to_string(out).map_err(|e| {
        Violation::new(
            target,
            format!("response cannot be serialised ({e}) for {input:?}"),
        )
    })
}

/// `chaplygin simulate`: the request parser, then (for a valid request) the run with the
/// step limit lowered to [`SIMULATE_MAX_STEPS`]; a request asking for more than
/// [`SIMULATE_MAX_SAMPLES`] samples is only parsed.
pub fn simulate_request(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "simulate_request";
    let Some(text) = text(data) else {
        return Ok(());
    };
    let mut request = match chaplygin_api::Request::from_json_text(text) {
        Ok(r) => r,
        Err(e) => return check_error(T, text, &e),
    };
    let config = &mut request.integrator.config;
    config.max_steps = config.max_steps.min(SIMULATE_MAX_STEPS);
    if let Some(dt) = request.sample_dt {
        let total = request.system.duration();
        if total / dt > SIMULATE_MAX_SAMPLES {
            return Ok(());
        }
    }
    match chaplygin_api::simulate::run(&request) {
        Ok(out) => check_response(T, text, &response_text(T, text, &out.response)?),
        Err(e) => check_error(T, text, &e),
    }
}

/// `chaplygin plan`: the request parser, then the full plan with its verification.
pub fn plan_request(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "plan_request";
    let Some(text) = text(data) else {
        return Ok(());
    };
    let request = match chaplygin_api::plan::Request::from_json_text(text) {
        Ok(r) => r,
        Err(e) => return check_error(T, text, &e),
    };
    match chaplygin_api::plan::run(&request) {
        Ok(out) => check_response(T, text, &response_text(T, text, &out)?),
        Err(e) => check_error(T, text, &e),
    }
}

/// `so3::log` on a 3x3 matrix read from the bytes: mode byte, then 9 `f64` (missing
/// bytes are zeros). Mode `0 mod 3`: the raw entries (non-finite ones skipped): the log is
/// finite with `|w| <= pi` (the documented contract: the log of a nearby rotation).
/// Mode `1`: `R = exp(w)` for `w` from the first three numbers (if `|w| <= 1e6`): also
/// `exp(log R) = R` to `1e-13` (a few ulps of the entries, after the rounding of `exp` of a
/// long vector, which loses `|w| eps` in the angle, reduced mod `2 pi`). Mode `2`: a
/// rotation perturbed by `eps = 1e-k` in every entry.
pub fn so3_log(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "so3_log";
    let Some((&mode, rest)) = data.split_first() else {
        return Ok(());
    };
    let mut v = [0.0f64; 9];
    for (slot, c) in v.iter_mut().zip(rest.chunks(8)) {
        let mut b = [0u8; 8];
        for (byte, x) in b.iter_mut().zip(c) {
            *byte = *x;
        }
        *slot = f64::from_le_bytes(b);
    }
    let finite3 = |x: f64| if x.is_finite() { x } else { 0.0 };
    let r = match mode % 3 {
        0 => {
            if v.iter().any(|x| !x.is_finite()) {
                return Ok(());
            }
            Matrix3::from_row_slice(&v)
        }
        1 | 2 => {
            let w = Vector3::new(finite3(v[0]), finite3(v[1]), finite3(v[2]));
            if w.norm() > 1e6 {
                return Ok(());
            }
            let r = so3::exp(&w);
            if mode % 3 == 1 {
                let back = so3::exp(&so3::log(&r));
                let err = (back - r).abs().max();
                // 1e-13: see the doc comment (entries of size 1, a few ulps of rounding).
                if err.is_nan() || err > 1e-13 {
                    return Err(Violation::new(
                        T,
                        format!("|exp(log R) - R| = {err:e} for R = exp({w:?})"),
                    ));
                }
                r
            } else {
                let k = f64::from(mode / 3 % 16);
                r.map(|x| x + 10f64.powf(-k))
            }
        }
        _ => return Ok(()),
    };
    let w = so3::log(&r);
    let bound = PI * (1.0 + 4.0 * f64::EPSILON);
    if !w.iter().all(|x| x.is_finite()) || w.norm() > bound {
        return Err(Violation::new(
            T,
            format!("log(R) = {w:?} (|w| = {:e}) for finite R = {r:?}", w.norm()),
        ));
    }
    Ok(())
}

/// The structured input of [`planners`] (read by `arbitrary`; every field maps to a valid
/// value, so the planners see only requests they must plan or refuse with a typed error).
#[derive(Debug, Arbitrary)]
pub struct PlannerInput {
    system: u8,
    surface: u8,
    /// Length scale `10^(k mod 7 - 3)`: 1e-3 .. 1e3.
    scale: u8,
    params: [u16; 3],
    start: PointInput,
    goal: PointInput,
    /// Which degenerate class the goal is moved to (0: none).
    snap: u8,
    /// The offset from the class: `0, 1e-6, 1e-9, 1e-12, 1e-15`.
    offset: u8,
    duration: u16,
    explicit: bool,
    second_family: bool,
    project: bool,
}

/// One end of a planner input: two surface parameters, the heading angle and an attitude.
#[derive(Debug, Arbitrary)]
pub struct PointInput {
    a: u16,
    b: u16,
    heading: u16,
    attitude: [u16; 3],
}

fn unit_interval(v: u16) -> f64 {
    f64::from(v) / f64::from(u16::MAX)
}

/// `v` mapped to `[lo, hi]`.
/// The ball's attitude from a point's three angle parameters: `exp(w)`, or with `b3n`
/// the attitude with `b3` on the normal `n` up to a tilt `offset`:
/// `R = [e1 e2 n] exp(offset e1 + w3 e3)` (shared by both planner harnesses).
fn point_attitude(p: &PointInput, n: &Vector3<f64>, b3n: bool, offset: f64) -> Matrix3<f64> {
    let w = Vector3::new(
        range(p.attitude[0], -PI, PI),
        range(p.attitude[1], -PI, PI),
        range(p.attitude[2], -PI, PI),
    );
    if b3n {
        let (e1, e2) = default_frame(n);
        Matrix3::from_columns(&[e1, e2, *n]) * so3::exp(&Vector3::new(offset, 0.0, w.z))
    } else {
        so3::exp(&w)
    }
}

fn range(v: u16, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * unit_interval(v)
}

/// What the fuzzed planners reach: the relative bound on the terminal position error
/// (relative to the problem's length scale) and the absolute one on angles and rates.
/// `1e-8` is the planners' documented tolerance for random inputs (docs/planners.md).
pub const PLANNER_TOLERANCE: f64 = 1e-8;

/// A surface, its length scale and a point on it from two parameters in `[0, 1]`.
struct Setup {
    surface: AnySurface,
    length: f64,
}

impl Setup {
    fn new(kind: u8, scale: f64, p: [u16; 3]) -> Option<Self> {
        let (surface, length) = match kind % 4 {
            0 => {
                let nt = range(p[0], 0.0, 2.0 * PI);
                let np = range(p[1], -1.5, 1.5);
                let n = Vector3::new(np.cos() * nt.cos(), np.cos() * nt.sin(), np.sin());
                let point = Vector3::new(1.0, -2.0, 0.5) * scale * range(p[2], -1.0, 1.0);
                (AnySurface::Plane(Plane::new(point, n).ok()?), scale)
            }
            1 => {
                let r = scale * range(p[0], 0.2, 5.0);
                let c = Vector3::new(0.5, -1.0, 2.0) * scale * range(p[1], -1.0, 1.0);
                (AnySurface::Sphere(Sphere::new(c, r).ok()?), r + c.norm())
            }
            2 => {
                let a = scale * range(p[0], 0.3, 3.0);
                (AnySurface::Hyperboloid(Hyperboloid::new(a).ok()?), 4.0 * a)
            }
            _ => {
                let big = scale * range(p[0], 1.0, 6.0);
                let ratio = range(p[1], 0.05, 0.95);
                (
                    AnySurface::Torus(Torus::new(big, big * ratio).ok()?),
                    big * (1.0 + ratio),
                )
            }
        };
        Some(Self { surface, length })
    }

    /// The point at parameters `(a, b)` (plane: coordinates in `[-10, 10]` scaled;
    /// sphere: longitude and latitude; hyperboloid `(u, v)`, `v in [-3, 3]`; torus `(u, v)`).
    fn point(&self, a: f64, b: f64) -> Vector3<f64> {
        match &self.surface {
            AnySurface::Plane(m) => {
                let (e1, e2) = default_frame(m.unit_normal());
                let s = self.length * 10.0;
                m.point() + e1 * (s * (2.0 * a - 1.0)) + e2 * (s * (2.0 * b - 1.0))
            }
            AnySurface::Sphere(m) => {
                let (t, p) = (2.0 * PI * a, PI * (b - 0.5));
                m.center()
                    + Vector3::new(p.cos() * t.cos(), p.cos() * t.sin(), p.sin()) * m.radius()
            }
            AnySurface::Hyperboloid(m) => {
                let (u, v) = (2.0 * PI * a, 6.0 * b - 3.0);
                Vector3::new(u.cos() - v * u.sin(), u.sin() + v * u.cos(), v) * m.waist()
            }
            AnySurface::Torus(m) => m.point(2.0 * PI * a, 2.0 * PI * b - PI),
            _ => Vector3::zeros(),
        }
    }

    fn normal(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.surface.normal(x)
    }
}

/// The unit tangent at angle `h` in the default frame of `n`.
/// Whether every number of a segment's controls is finite.
pub(crate) trait FiniteControls: std::fmt::Debug {
    /// Every number finite.
    fn finite(&self) -> bool;
}

impl FiniteControls for KnifeEdgeControls {
    fn finite(&self) -> bool {
        self.speed.is_finite() && self.turn_rate.is_finite()
    }
}

impl FiniteControls for DiskControls {
    fn finite(&self) -> bool {
        self.roll_accel.is_finite() && self.steer_accel.is_finite()
    }
}

impl FiniteControls for BallControls {
    fn finite(&self) -> bool {
        self.rate.is_finite()
            && self.axis.iter().all(|v| v.is_finite())
            && self.omega.iter().all(|v| v.is_finite())
    }
}

impl FiniteControls for KnifeEdgeDynamicControls {
    fn finite(&self) -> bool {
        self.accel.is_finite() && self.turn_accel.is_finite()
    }
}

impl FiniteControls for BallDynamicControls {
    fn finite(&self) -> bool {
        self.alpha.iter().all(|v| v.is_finite())
    }
}

/// The first segment of `plan` with a non-finite duration or control, as text.
pub(crate) fn non_finite_segment(plan: &AnyPlan) -> Option<String> {
    fn first<S, C: FiniteControls>(plan: &Plan<S, C>) -> Option<String> {
        plan.segments
            .iter()
            .find(|s| !(s.duration.is_finite() && s.controls.finite()))
            .map(|s| format!("{s:?}"))
    }
    match plan {
        AnyPlan::KnifeEdge(p) => first(p),
        AnyPlan::RollingDisk(p) => first(p),
        AnyPlan::RollingSphere(p) => first(p),
        AnyPlan::KnifeEdgeDynamic(p) => first(&p.plan),
        AnyPlan::RollingSphereDynamic(p) => first(&p.plan),
    }
}

fn tangent(n: &Vector3<f64>, h: f64) -> Vector3<f64> {
    let (e1, e2) = default_frame(n);
    e1 * h.cos() + e2 * h.sin()
}

/// The planners (`chaplygin_planners::any::plan`, i.e. every thesis planner) on a
/// structured random valid request: a surface of scale 1e-3 .. 1e3, start and goal on
/// `Q`, the goal optionally moved to within `1e-6 .. 1e-15` of a degenerate class
/// (same point, antipodal, same heading, on the waist / equator, `b3` on the normal,
/// half a turn round the torus). Every plan must reach its goal to
/// [`PLANNER_TOLERANCE`] (position relative to the length scale); the only errors
/// accepted are the documented ones for inputs a planner cannot serve: `NoSlip` and
/// `TwistNotFound` (ball on a sphere). `OffManifold` and projection failures are
/// violations since planners-1 and planners-2 were fixed (the start and goal are on `Q`
/// to rounding, and the on-`Q` check and the projection are relative to the scale).
pub fn planners(data: &[u8]) -> Result<(), Violation> {
    const T: &str = "planners";
    let Ok(input) = PlannerInput::arbitrary(&mut Unstructured::new(data)) else {
        return Ok(());
    };
    let scale = 10f64.powi(i32::from(input.scale % 7) - 3);
    // The disk and the ball have planners on the plane and the sphere only.
    let surface_kind = if input.system % 3 == 0 {
        input.surface % 4
    } else {
        input.surface % 2
    };
    let Some(setup) = Setup::new(surface_kind, scale, input.params) else {
        return Err(Violation::new(
            T,
            format!("valid surface refused: {input:?}"),
        ));
    };
    let offset = crate::pick([0.0, 1e-6, 1e-9, 1e-12, 1e-15], usize::from(input.offset));
    let (s, g) = (&input.start, &input.goal);
    let (a0, b0) = (unit_interval(s.a), unit_interval(s.b));
    let (mut af, mut bf) = (unit_interval(g.a), unit_interval(g.b));
    let h0 = range(s.heading, -PI, PI);
    let mut hf = range(g.heading, -PI, PI);
    let is_ball = input.system % 3 == 2;
    let mut b3_normal = false;
    let mut b0_param = b0;
    match input.snap % 7 {
        1 => (af, bf) = (a0 + offset, b0 + offset),
        // antipodal on the sphere, half a turn round the torus / hyperboloid axis
        2 => (af, bf) = (a0 + 0.5 + offset, 1.0 - b0 + offset),
        3 => {
            (af, bf) = (a0 + offset, b0);
            hf = h0 + offset;
        }
        // on the waist (hyperboloid v = 0: b = 1/2), the outer equator (torus v = 0:
        // b = 1/2), the sphere's equator; the start on it too
        4 => {
            bf = 0.5 + offset;
            b0_param = 0.5 - offset;
        }
        // the inner equator of the torus (v = +-pi)
        5 => {
            bf = 1.0 - offset;
            b0_param = offset;
        }
        6 => b3_normal = true,
        _ => {}
    }
    let x0 = setup.point(a0, b0_param);
    let xf = setup.point(af, bf);
    let (n0, nf) = (setup.normal(&x0), setup.normal(&xf));
    let t = range(input.duration, 0.1, 5.0);
    let steps = match (input.system % 3, surface_kind) {
        (0, 0 | 1) => 3,
        (0, _) => 7,
        (1, _) => 3,
        _ => 10,
    };
    let timing = if input.explicit {
        Timing::SwitchTimes((1..=steps).map(|i| t * f64::from(i)).collect())
    } else {
        Timing::StepDuration(t)
    };
    let options = PlanOptions::default()
        .with_ruling_family(if input.second_family {
            RulingFamily::Second
        } else {
            RulingFamily::First
        })
        .with_project_onto_manifold(input.project);
    let radius = setup.length * range(input.params[2], 0.02, 0.5);
    let attitude = |p: &PointInput, n: &Vector3<f64>, b3n: bool| point_attitude(p, n, b3n, offset);
    let ball = |x: Vector3<f64>, attitude: Matrix3<f64>| {
        let (gamma, sigma) = default_frame(&setup.surface.normal(&x));
        RollingSphereState {
            x,
            attitude,
            gamma,
            sigma,
        }
    };
    let endpoints = match input.system % 3 {
        0 => Endpoints::KnifeEdge {
            start: KnifeEdgeState {
                x: x0,
                heading: tangent(&n0, h0),
            },
            goal: KnifeEdgeState {
                x: xf,
                heading: tangent(&nf, hf),
            },
        },
        1 => Endpoints::RollingDisk {
            disk_radius: radius,
            start: RollingDiskState {
                x: x0,
                heading: tangent(&n0, h0),
                roll_rate: 0.0,
                steer_rate: 0.0,
            },
            goal: RollingDiskState {
                x: xf,
                heading: tangent(&nf, hf),
                roll_rate: 0.0,
                steer_rate: 0.0,
            },
        },
        _ => Endpoints::RollingSphere {
            ball_radius: radius,
            start: ball(x0, attitude(s, &n0, b3_normal && input.explicit)),
            goal: ball(xf, attitude(g, &nf, b3_normal)),
        },
    };
    let describe = || {
        format!(
            "{:?} on {:?}, {timing:?}, {options:?}",
            endpoints, setup.surface
        )
    };
    match any::plan(&setup.surface, &endpoints, &timing, &options) {
        Ok(plan) => {
            if let Some(segment) = non_finite_segment(&plan) {
                return Err(Violation::new(
                    T,
                    format!("non-finite segment {segment} for {}", describe()),
                ));
            }
            let Some(err) = plan.error() else {
                return Err(Violation::new(
                    T,
                    format!("unverified plan for {}", describe()),
                ));
            };
            let position = err.position / setup.length.max(1.0);
            let angles = [err.heading, err.attitude]
                .into_iter()
                .flatten()
                .fold(0.0, f64::max);
            // the disk's rest error is a rate: relative to the largest rate it reached,
            // about (angle or roll) / T.
            let rest = err.rest.unwrap_or(0.0) * t / (1.0 + setup.length / radius);
            let worst = position.max(angles).max(rest);
            if worst.is_nan() || worst > PLANNER_TOLERANCE {
                return Err(Violation::new(
                    T,
                    format!(
                        "goal missed: {err:?} (relative {worst:e}) for {}",
                        describe()
                    ),
                ));
            }
            Ok(())
        }
        Err(PlanError::NoSlip { .. } | PlanError::TwistNotFound { .. })
            if is_ball && matches!(setup.surface, AnySurface::Sphere(_)) =>
        {
            Ok(())
        }
        Err(e) => Err(Violation::new(T, format!("{e} for {}", describe()))),
    }
}
