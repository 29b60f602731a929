//! Knife-edge planners (Chapter 3): turn on the spot, travel a geodesic with zero turn
//! rate, turn on the spot, repeated along a path made of geodesics.
//!
//! - [`plane`] (3.4.1): turn, straight line, turn (3 steps);
//! - [`sphere`] (3.5.2): turn, great circle, turn (3 steps);
//! - [`hyperboloid`] (3.6.1): ruling to the waist, arc of the waist, ruling (7 steps);
//! - [`torus`] (3.7.1): meridian to the outer equator, arc of it, meridian (7 steps).
//!
//! Every turn is `atan2(n . (a x b), a . b)`; the hyperboloid and torus paths are
//! computed in surface parameters (exact on the waist and the equators, where the
//! printed vector formulas are 0/0). See `docs/planners.md` for every correction.

use crate::common::{prepare, sign, turn_angle};
use crate::error::PlanError;
use crate::plan::{
    Builder, KnifeEdgeControls, KnifeEdgePlan, NULL_TOLERANCE, Plan, PlanInfo, PlanOptions,
    RulingFamily,
};
use crate::timing::Timing;
use crate::verify::verify_knife_edge;
use chaplygin_geometry::{AnySurface, Hyperboloid, Plane, Sphere, Surface, Torus, s2};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
use nalgebra::Vector3;

type Steps = Builder<KnifeEdgeControls>;

/// Plans a knife-edge maneuver on any supported surface (dispatches to [`plane`],
/// [`sphere`], [`hyperboloid`], [`torus`]).
///
/// ```
/// use chaplygin_planners::{plan_knife_edge, PlanOptions, Timing};
/// use chaplygin_geometry::{AnySurface, Plane};
/// use chaplygin_systems::KnifeEdgeState;
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// // Example 3.4.2.
/// let plan = plan_knife_edge(
///     &AnySurface::Plane(Plane::horizontal()),
///     &KnifeEdgeState { x: Vector3::new(2.0, 2.0, 0.0), heading: Vector3::y() },
///     &KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() },
///     &Timing::StepDuration(2.0),
///     &PlanOptions::default(),
/// ).unwrap();
/// assert_relative_eq!(plan.segments[0].controls.turn_rate, 3.0 * std::f64::consts::PI / 8.0, epsilon = 1e-15);
/// assert_relative_eq!(plan.segments[1].controls.speed, 2f64.sqrt(), epsilon = 1e-15);
/// assert!(plan.verification.unwrap().error.max() < 1e-12);
/// ```
pub fn plan_knife_edge(
    surface: &AnySurface,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    match surface {
        AnySurface::Plane(m) => plane(m, start, goal, timing, options),
        AnySurface::Sphere(m) => sphere(m, start, goal, timing, options),
        AnySurface::Hyperboloid(m) => hyperboloid(m, start, goal, timing, options),
        AnySurface::Torus(m) => torus(m, start, goal, timing, options),
        other => Err(PlanError::UnsupportedSurface {
            planner: "knife edge",
            surface: other.name(),
        }),
    }
}

/// Validates (or projects) start and goal and sets up the step builder.
fn setup<M: Surface + Clone>(
    surface: &M,
    name: &'static str,
    steps: usize,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<(KnifeEdgeState, KnifeEdgeState, Steps), PlanError> {
    let durations = timing.durations(name, steps)?;
    let system = KnifeEdge::new(surface.clone());
    let mut flags = Vec::new();
    let q0 = prepare(&system, &start.to_vector(), "start", options, &mut flags)?;
    let qf = prepare(&system, &goal.to_vector(), "goal", options, &mut flags)?;
    Ok((
        KnifeEdgeState::from_vector(&q0),
        KnifeEdgeState::from_vector(&qf),
        Builder::new(durations, flags),
    ))
}

/// A turn on the spot from heading `from` to `to` about the normal `n`: `V = 0`,
/// `omega = angle / (t_i - t_{i-1})`. Returns the heading reached (`to`).
fn turn(
    b: &mut Steps,
    step: usize,
    label: &'static str,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    n: &Vector3<f64>,
) -> Result<Vector3<f64>, PlanError> {
    let angle = turn_angle(from, to, n);
    if angle == 0.0 {
        b.null(step, "heading already aligned");
        b.push(step, label, KnifeEdgeControls::default());
        return Ok(*from);
    }
    let turn_rate = b.rate(step, label, angle)?;
    b.push(
        step,
        label,
        KnifeEdgeControls {
            speed: 0.0,
            turn_rate,
        },
    );
    Ok(*to)
}

/// A geodesic of signed length `distance` with zero turn rate (`distance = 0`: a null
/// step with `reason`).
fn travel(
    b: &mut Steps,
    step: usize,
    label: &'static str,
    distance: f64,
    reason: &'static str,
) -> Result<(), PlanError> {
    if distance == 0.0 {
        b.null(step, reason);
        b.push(step, label, KnifeEdgeControls::default());
        return Ok(());
    }
    let speed = b.rate(step, label, distance)?;
    b.push(
        step,
        label,
        KnifeEdgeControls {
            speed,
            turn_rate: 0.0,
        },
    );
    Ok(())
}

fn finish(
    b: Steps,
    start: KnifeEdgeState,
    goal: KnifeEdgeState,
    waypoints: Vec<KnifeEdgeState>,
    info: PlanInfo,
    surface: AnySurface,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    let mut plan = Plan {
        segments: b.segments,
        waypoints,
        flags: b.flags,
        start,
        goal,
        info,
        verification: None,
    };
    plan.verification = verify_knife_edge(&surface, &plan, options.verify)?;
    Ok(plan)
}

fn state(x: Vector3<f64>, heading: Vector3<f64>) -> KnifeEdgeState {
    KnifeEdgeState { x, heading }
}

/// Is `d` negligible against the scale of the points involved?
fn negligible(d: f64, scale: f64) -> bool {
    d <= NULL_TOLERANCE * scale.max(1.0)
}

/// The knife edge on a plane, Section 3.4.1: turn to `gamma^1 = (x^f - x^0) / |x^f - x^0|`,
/// travel `|x^f - x^0|`, turn to `gamma^f`. With `atan2` the turns of Example 3.4.2 are
/// `3 pi / 8` as printed. `x^0 = x^f`: steps 1-2 are null and step 3 turns from `gamma^0`.
pub fn plane(
    surface: &Plane,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    let (s, g, mut b) = setup(
        surface,
        "knife edge on a plane",
        3,
        start,
        goal,
        timing,
        options,
    )?;
    let n = *surface.unit_normal();
    let d = g.x - s.x;
    let dist = d.norm();
    let mut waypoints = Vec::with_capacity(3);
    let heading = if negligible(dist, s.x.norm().max(g.x.norm())) {
        b.null(1, "x0 = xf");
        b.push(1, L_PLANE[0], KnifeEdgeControls::default());
        waypoints.push(s);
        travel(&mut b, 2, L_PLANE[1], 0.0, "x0 = xf")?;
        waypoints.push(state(g.x, s.heading));
        s.heading
    } else {
        let gamma1 = d / dist;
        let h = turn(&mut b, 1, L_PLANE[0], &s.heading, &gamma1, &n)?;
        waypoints.push(state(s.x, h));
        travel(&mut b, 2, L_PLANE[1], dist, "x0 = xf")?;
        waypoints.push(state(g.x, h));
        h
    };
    let h = turn(&mut b, 3, L_PLANE[2], &heading, &g.heading, &n)?;
    waypoints.push(state(g.x, h));
    let surface_kind = AnySurface::Plane(surface.clone());
    finish(
        b,
        s,
        g,
        waypoints,
        PlanInfo::default(),
        surface_kind,
        options,
    )
}

const L_PLANE: [&str; 3] = [
    "3.4.1 step 1: turn to gamma1 = (xf - x0)/|xf - x0|",
    "3.4.1 step 2: translate along the straight line",
    "3.4.1 step 3: turn to gamma_f",
];

const L_SPHERE: [&str; 3] = [
    "3.5.2 step 1: turn to gamma1 = S(sigma1) x0 / R",
    "3.5.2 step 2: travel the great circle",
    "3.5.2 step 3: turn from gamma2 = S(sigma1) xf / R to gamma_f",
];

/// The knife edge on a sphere, Section 3.5.2 as corrected: `sigma^1 = n^0 x n^f / |..|`,
/// turn to `gamma^1 = sigma^1 x n^0`, travel `V_2 = R atan2(|n^0 x n^f|, n^0 . n^f) /
/// (t_2 - t_1)`, turn from `gamma^2 = sigma^1 x n^f` to `gamma^f`. Example 3.5.3 gives
/// `pi/8, pi/2, pi/4`. `x^0 = x^f`: steps 1-2 null; antipodal `x^f = -x^0`: every great
/// circle works, the one along `gamma^0` is taken (step 1 null).
pub fn sphere(
    surface: &Sphere,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    let (s, g, mut b) = setup(
        surface,
        "knife edge on a sphere",
        3,
        start,
        goal,
        timing,
        options,
    )?;
    let (c, radius) = (*surface.center(), surface.radius());
    let n0 = (s.x - c) / radius;
    let nf = (g.x - c) / radius;
    let cross = n0.cross(&nf);
    let arc = cross.norm().atan2(n0.dot(&nf));
    let mut waypoints = Vec::with_capacity(3);
    let heading = if arc <= NULL_TOLERANCE {
        b.null(1, "x0 = xf");
        b.push(1, L_SPHERE[0], KnifeEdgeControls::default());
        waypoints.push(s);
        travel(&mut b, 2, L_SPHERE[1], 0.0, "x0 = xf")?;
        waypoints.push(state(g.x, s.heading));
        s.heading
    } else {
        // Antipodal (to 1e-12: then any great circle through x0 ends within 1e-12 R of
        // xf): the great circle along the current heading.
        let sigma1 = if cross.norm() <= 1e-12 {
            b.choice(
                1,
                "antipodal points: great circle along the current heading",
            );
            n0.cross(&s.heading).normalize()
        } else {
            cross / cross.norm()
        };
        let gamma1 = sigma1.cross(&n0);
        let h = turn(&mut b, 1, L_SPHERE[0], &s.heading, &gamma1, &n0)?;
        waypoints.push(state(s.x, h));
        travel(&mut b, 2, L_SPHERE[1], radius * arc, "x0 = xf")?;
        // The heading transported along the arc: the arc's rotation about sigma1.
        let gamma2 = sigma1.cross(&nf).normalize();
        waypoints.push(state(g.x, gamma2));
        gamma2
    };
    let h = turn(&mut b, 3, L_SPHERE[2], &heading, &g.heading, &nf)?;
    waypoints.push(state(g.x, h));
    let surface_kind = AnySurface::Sphere(surface.clone());
    finish(
        b,
        s,
        g,
        waypoints,
        PlanInfo::default(),
        surface_kind,
        options,
    )
}

const L_HYP: [&str; 7] = [
    "3.6.1 step 1: turn to the ruling towards the waist, gamma1",
    "3.6.1 step 2: travel the ruling to the waist point x1",
    "3.6.1 step 3: turn to the waist direction gamma2 = S(e3) n(x1)",
    "3.6.1 step 4: travel the waist circle to x2",
    "3.6.1 step 5: turn from S(e3) n(x2) to the ruling towards xf, gamma3",
    "3.6.1 step 6: travel the ruling to xf",
    "3.6.1 step 7: turn to gamma_f",
];

/// The waist point's direction `(cos u, sin u)` of the ruling of `family` through `x`
/// (scaled by the waist `a`), and the ruling's unit direction `d` with `x = x_waist +
/// (sqrt 2 x3) d` (corrected (3.20)-(3.22), `x3 = a v`).
fn ruling(x: &Vector3<f64>, a: f64, family: RulingFamily) -> (Vector3<f64>, Vector3<f64>) {
    let y = x / a;
    let (c, s) = match family {
        RulingFamily::First => (y.x + y.y * y.z, y.y - y.x * y.z),
        RulingFamily::Second => (y.x - y.y * y.z, y.y + y.x * y.z),
    };
    // |(c, s)| = 1 + y3^2 on the surface; normalise (never 0: it is >= 1 there).
    let len = c.hypot(s);
    let (c, s) = (c / len, s / len);
    let d = match family {
        RulingFamily::First => Vector3::new(-s, c, 1.0),
        RulingFamily::Second => Vector3::new(s, -c, 1.0),
    } / std::f64::consts::SQRT_2;
    (Vector3::new(c, s, 0.0), d)
}

/// The knife edge on the hyperboloid `x1^2 + x2^2 - x3^2 = a^2` (3.17 for `a = 1`),
/// Section 3.6.1 as corrected: turn to the ruling (of `options.ruling_family`) towards the
/// waist, travel it (`sqrt 2 |x3^0|`), turn to the waist direction `S(e3) n(x^1)`, travel
/// the waist (`a atan2(e3 . (x^1 x x^2), x^1 . x^2)`, signed), turn from the heading held,
/// `S(e3) n(x^2)`, to the ruling towards `x^f`, travel it, turn to `gamma^f`.
/// Start or goal on the waist: the ruling steps are null; `x^1 = x^2`: steps 3-4 null.
pub fn hyperboloid(
    surface: &Hyperboloid,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    let name = "knife edge on a hyperboloid";
    let (s, g, mut b) = setup(surface, name, 7, start, goal, timing, options)?;
    let a = surface.waist();
    let family = options.ruling_family;
    let (w1, d0) = ruling(&s.x, a, family);
    let (w2, df) = ruling(&g.x, a, family);
    let (x1, x2) = (w1 * a, w2 * a);
    let mut waypoints = Vec::with_capacity(7);
    let mut heading = s.heading;
    // Steps 1-2: the ruling from x0 down (or up) to the waist.
    if negligible(s.x.z.abs(), a) {
        for (step, label) in [(1, L_HYP[0]), (2, L_HYP[1])] {
            b.null(step, "start on the waist");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(s.x, heading));
        }
    } else {
        let gamma1 = d0 * -sign(s.x.z);
        heading = turn(
            &mut b,
            1,
            L_HYP[0],
            &heading,
            &gamma1,
            &surface.normal(&s.x),
        )?;
        waypoints.push(state(s.x, heading));
        let dist = std::f64::consts::SQRT_2 * s.x.z.abs();
        travel(&mut b, 2, L_HYP[1], dist, "start on the waist")?;
        waypoints.push(state(x1, heading));
    }
    // Steps 3-4: the waist circle from x1 to x2.
    let arc = turn_angle(&w1, &w2, &Vector3::z());
    if arc == 0.0 {
        for (step, label) in [(3, L_HYP[2]), (4, L_HYP[3])] {
            b.null(step, "x1 = x2: same waist point");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(x1, heading));
        }
    } else {
        let gamma2 = Vector3::z().cross(&w1);
        heading = turn(&mut b, 3, L_HYP[2], &heading, &gamma2, &w1)?;
        waypoints.push(state(x1, heading));
        travel(&mut b, 4, L_HYP[3], a * arc, "x1 = x2")?;
        // The waist is a geodesic: the heading held is S(e3) n(x2) for either sign of V4.
        heading = Vector3::z().cross(&w2);
        waypoints.push(state(x2, heading));
    }
    // Steps 5-6: the ruling from the waist up (or down) to xf.
    if negligible(g.x.z.abs(), a) {
        for (step, label) in [(5, L_HYP[4]), (6, L_HYP[5])] {
            b.null(step, "goal on the waist");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(g.x, heading));
        }
    } else {
        let gamma3 = df * sign(g.x.z);
        heading = turn(&mut b, 5, L_HYP[4], &heading, &gamma3, &w2)?;
        waypoints.push(state(x2, heading));
        let dist = std::f64::consts::SQRT_2 * g.x.z.abs();
        travel(&mut b, 6, L_HYP[5], dist, "goal on the waist")?;
        waypoints.push(state(g.x, heading));
    }
    let h = turn(
        &mut b,
        7,
        L_HYP[6],
        &heading,
        &g.heading,
        &surface.normal(&g.x),
    )?;
    waypoints.push(state(g.x, h));
    let info = PlanInfo {
        ruling_family: Some(family),
        ..PlanInfo::default()
    };
    let surface_kind = AnySurface::Hyperboloid(surface.clone());
    finish(b, s, g, waypoints, info, surface_kind, options)
}

const L_TORUS: [&str; 7] = [
    "3.7.1 step 1: turn to the meridian towards the outer equator, gamma1",
    "3.7.1 step 2: travel the meridian to x1 on the outer equator",
    "3.7.1 step 3: turn to the outer equator towards x2, gamma3",
    "3.7.1 step 4: travel the outer equator to x2",
    "3.7.1 step 5: turn to the meridian towards xf, gamma5",
    "3.7.1 step 6: travel the meridian to xf",
    "3.7.1 step 7: turn to gamma_f",
];

/// Surface parameters `(u, v)` of (3.27)-(3.29), both by `atan2`: `v in (-pi, pi]`,
/// `v = 0` the outer and `v = pi` the inner equator.
fn torus_parameters(x: &Vector3<f64>, major: f64) -> (f64, f64) {
    let rho = x.x.hypot(x.y);
    (x.y.atan2(x.x), x.z.atan2(rho - major))
}

/// The unit meridian tangent `d x / d v / r` at `(u, v)`.
fn meridian_tangent(u: f64, v: f64) -> Vector3<f64> {
    Vector3::new(-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos())
}

/// The knife edge on the torus (3.23), Section 3.7.1 in surface parameters `(u, v)`:
/// the meridian from `v^0` to the outer equator `v = 0` (length `r |v^0|`), the outer
/// equator from `u^0` to `u^f` the short way (length `(R + r) |u^f - u^0|`, wrapped to
/// `(-pi, pi]`), the meridian up to `v^f`; turns in between. This is the printed
/// construction with (3.30)-(3.40) evaluated exactly (atan2, normalised `sigma`s);
/// start or goal on the outer equator, or `u^0 = u^f`, make the matching steps null; on
/// the inner equator (`v = pi`) either way round the meridian is a geodesic of length
/// `r pi`: decreasing `v` is taken.
pub fn torus(
    surface: &Torus,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<KnifeEdgePlan, PlanError> {
    let (s, g, mut b) = setup(
        surface,
        "knife edge on a torus",
        7,
        start,
        goal,
        timing,
        options,
    )?;
    let (big_r, r) = (surface.major_radius(), surface.minor_radius());
    let (u0, v0) = torus_parameters(&s.x, big_r);
    let (uf, vf) = torus_parameters(&g.x, big_r);
    let outer = |u: f64| Vector3::new(u.cos(), u.sin(), 0.0);
    let (x1, x2) = (outer(u0) * (big_r + r), outer(uf) * (big_r + r));
    let mut waypoints = Vec::with_capacity(7);
    let mut heading = s.heading;
    // Steps 1-2: meridian from v0 to 0.
    if v0.abs() <= NULL_TOLERANCE {
        for (step, label) in [(1, L_TORUS[0]), (2, L_TORUS[1])] {
            b.null(step, "start on the outer equator");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(s.x, heading));
        }
    } else {
        if (std::f64::consts::PI - v0.abs()) <= NULL_TOLERANCE {
            b.choice(
                1,
                "start on the inner equator: meridian towards decreasing v",
            );
        }
        let gamma1 = meridian_tangent(u0, v0) * -sign(v0);
        heading = turn(
            &mut b,
            1,
            L_TORUS[0],
            &heading,
            &gamma1,
            &surface.normal(&s.x),
        )?;
        waypoints.push(state(s.x, heading));
        travel(
            &mut b,
            2,
            L_TORUS[1],
            r * v0.abs(),
            "start on the outer equator",
        )?;
        heading = Vector3::z() * -sign(v0);
        waypoints.push(state(x1, heading));
    }
    // Steps 3-4: outer equator from u0 to uf.
    let du = turn_angle(&outer(u0), &outer(uf), &Vector3::z());
    if du == 0.0 {
        for (step, label) in [(3, L_TORUS[2]), (4, L_TORUS[3])] {
            b.null(step, "u0 = uf: same meridian");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(x1, heading));
        }
    } else {
        let tangent = |u: f64| Vector3::new(-u.sin(), u.cos(), 0.0);
        let gamma3 = tangent(u0) * sign(du);
        heading = turn(&mut b, 3, L_TORUS[2], &heading, &gamma3, &outer(u0))?;
        waypoints.push(state(x1, heading));
        travel(&mut b, 4, L_TORUS[3], (big_r + r) * du.abs(), "u0 = uf")?;
        heading = tangent(uf) * sign(du);
        waypoints.push(state(x2, heading));
    }
    // Steps 5-6: meridian from 0 to vf.
    if vf.abs() <= NULL_TOLERANCE {
        for (step, label) in [(5, L_TORUS[4]), (6, L_TORUS[5])] {
            b.null(step, "goal on the outer equator");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(state(g.x, heading));
        }
    } else {
        if (std::f64::consts::PI - vf.abs()) <= NULL_TOLERANCE {
            b.choice(
                5,
                "goal on the inner equator: meridian towards increasing v",
            );
        }
        let gamma5 = Vector3::z() * sign(vf);
        heading = turn(&mut b, 5, L_TORUS[4], &heading, &gamma5, &outer(uf))?;
        waypoints.push(state(x2, heading));
        travel(
            &mut b,
            6,
            L_TORUS[5],
            r * vf.abs(),
            "goal on the outer equator",
        )?;
        heading = meridian_tangent(uf, vf) * sign(vf);
        waypoints.push(state(g.x, heading));
    }
    let h = turn(
        &mut b,
        7,
        L_TORUS[6],
        &heading,
        &g.heading,
        &surface.normal(&g.x),
    )?;
    waypoints.push(state(g.x, h));
    let surface_kind = AnySurface::Torus(surface.clone());
    finish(
        b,
        s,
        g,
        waypoints,
        PlanInfo::default(),
        surface_kind,
        options,
    )
}

/// The angle between two headings, `atan2(|a x b|, a . b)`.
pub(crate) fn heading_error(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    s2::angle_between(a, b)
}
