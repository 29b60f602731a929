//! Rolling-sphere planners (Chapter 5): the 10-roll plan (geodesic roll, pre-slip,
//! two-leg slip, twist rectangle, final roll) on a plane (5.3.1) and on a stationary
//! sphere (5.4.1), the latter with the twist corrected for the holonomy of the sphere.
//!
//! Every roll is about a unit tangent axis `chi` at a reduced rate `w`
//! (`xdot = r_s w (chi x n)`), held constant over its time slot; its controls are
//! `(omega1, omega2) = w (chi . gamma, chi . sigma)` in the transported frame at the
//! segment start. The plan is composed with the closed-form flows of
//! `chaplygin-systems` ([`ExactFlow`]), so the waypoints are the states the controls
//! really produce.
//!
//! The key fact used throughout (derived in `docs/planners.md`): relative to the
//! transported frame `F = [gamma, sigma, n]`, the attitude `Q = F^T R` obeys
//! `Qdot = S(w c) Q` with `c = F^T chi` constant, on the plane *and* on the sphere. So a
//! roll by reduced angle `psi` turns `b3` relative to the normal by exactly `psi`, a roll
//! by `2 pi l` leaves `Q` unchanged, and the twist rectangle turns `Q` about `e3` by its
//! twist angle exactly; only the position (and on the sphere the frame) differs.

use crate::common::{prepare, turn_angle};
use crate::error::PlanError;
use crate::plan::{BallControls, BallPlan, Builder, NULL_TOLERANCE, Plan, PlanInfo, PlanOptions};
use crate::timing::Timing;
use crate::verify::verify_rolling_sphere;
use chaplygin_geometry::{AnySurface, Plane, Sphere, Surface, s2, so3};
use chaplygin_systems::{ExactFlow, RollingSphere, RollingSphereState};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use std::collections::BTreeSet;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The most full ball turns per slip leg searched for on the sphere.
pub const MAX_SLIP_TURNS: u32 = 1000;

/// The twist solve's grid: the angles `k GRID_STEP`, searched in the windows
/// `|k| <= n` for `n` in `TWIST_WINDOWS` (`|phi| <= 2 pi, 4 pi, 8 pi`), a wider one only
/// when the last has no root.
const GRID_STEP: f64 = PI / 32.0;
const WIDEST: usize = 256;
const TWIST_WINDOWS: [usize; 3] = [WIDEST / 4, WIDEST / 2, WIDEST];

/// Slip contact angles (rad) closer than this are the same slip to the twist search.
const ALPHA_QUANTUM: f64 = 1e-12;

/// The residual twist (rad) the sphere-on-sphere twist solve must reach: ~100 ulps of
/// an angle, leaving the attitude 1e-13 from the goal, four orders under 1e-9.
const TWIST_TOLERANCE: f64 = 1e-13;

/// Plans the 10-roll maneuver of a ball of `ball_radius` on a plane (5.3.1) or a sphere
/// (5.4.1, holonomy-corrected). The goal's transported frame is ignored (only `x^f`
/// and `R^f` are goals); the start's frame is the one the controls are expressed in.
///
/// ```
/// use chaplygin_planners::{plan_rolling_sphere, PlanOptions, Timing};
/// use chaplygin_geometry::{AnySurface, Plane};
/// use chaplygin_systems::RollingSphereState;
/// use nalgebra::{Matrix3, Vector3};
/// let plane = Plane::horizontal();
/// let start = RollingSphereState::with_default_frame(&plane, Vector3::zeros(), Matrix3::identity());
/// let goal = RollingSphereState::with_default_frame(
///     &plane, Vector3::new(3.0, 1.0, 0.0),
///     chaplygin_geometry::so3::exp(&Vector3::new(0.3, -1.0, 2.0)));
/// let plan = plan_rolling_sphere(&AnySurface::Plane(plane), 0.5, &start, &goal,
///     &Timing::StepDuration(1.0), &PlanOptions::default()).unwrap();
/// assert_eq!(plan.segments.len(), 10);
/// assert!(plan.verification.unwrap().error.max() < 1e-10);
/// ```
pub fn plan_rolling_sphere(
    surface: &AnySurface,
    ball_radius: f64,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<BallPlan, PlanError> {
    match surface {
        AnySurface::Plane(m) => plane(m, ball_radius, start, goal, timing, options),
        AnySurface::Sphere(m) => sphere(m, ball_radius, start, goal, timing, options),
        other => Err(PlanError::UnsupportedSurface {
            planner: "rolling sphere",
            surface: other.name(),
        }),
    }
}

/// The roll aligning `b` with the normal `n`: axis `b x n / |b x n|` and reduced angle
/// `atan2(|b x n|, b . n)` (Steps 2 and 10 and the auxiliary roll of 5.3.1/5.4.1).
/// Aligned: angle 0. Opposite: angle `pi` about any tangent axis (`true` returned).
fn align(b: &Vector3<f64>, n: &Vector3<f64>) -> (Vector3<f64>, f64, bool) {
    let cross = b.cross(n);
    let s = cross.norm();
    let angle = s.atan2(b.dot(n));
    if angle <= NULL_TOLERANCE {
        (Vector3::zeros(), 0.0, false)
    } else if s <= NULL_TOLERANCE {
        (s2::any_perpendicular(n), angle, true)
    } else {
        // Nearly opposite (`angle` near pi), `b x n` is small and its rounding, relative
        // size `eps / |b x n|`, tilts the axis out of the tangent plane; the half turn
        // then misses `n` by that much (4.9e-6 at 1e-12 from opposite). The axis is
        // tangent by construction: its normal component is rounding, removed.
        let axis = cross - n * n.dot(&cross);
        (axis / axis.norm(), angle, false)
    }
}

/// The current state, the steps and the waypoints of a plan being built.
struct Roller<'a, M> {
    system: &'a RollingSphere<M>,
    b: Builder<BallControls>,
    q: SVector<f64, 18>,
    waypoints: Vec<RollingSphereState>,
}

impl<M: Surface> Roller<'_, M>
where
    RollingSphere<M>: ExactFlow<18, 2>,
{
    fn state(&self) -> RollingSphereState {
        RollingSphereState::from_vector(&self.q)
    }

    /// Rolls about the unit tangent `axis` by the reduced angle `psi` in `step`'s slot
    /// (`psi = 0`: a null step with `reason`).
    fn roll(
        &mut self,
        step: usize,
        label: &'static str,
        axis: &Vector3<f64>,
        psi: f64,
        reason: &'static str,
    ) -> Result<(), PlanError> {
        if psi == 0.0 {
            self.b.null(step, reason);
            self.b.push(step, label, BallControls::zero());
            self.waypoints.push(self.state());
            return Ok(());
        }
        let rate = self.b.rate(step, label, psi)?;
        let s = self.state();
        let omega = Vector2::new(axis.dot(&s.gamma), axis.dot(&s.sigma)) * rate;
        let controls = BallControls {
            axis: *axis,
            rate,
            omega,
        };
        self.q = self
            .system
            .exact_flow(&self.q, &omega, self.b.duration(step))
            .ok_or(PlanError::NonFinite { what: label })?;
        if self.q.iter().any(|c| !c.is_finite()) {
            return Err(PlanError::NonFinite { what: label });
        }
        self.b.push(step, label, controls);
        self.waypoints.push(self.state());
        Ok(())
    }

    /// Rolls about the frame direction `c` (`chi = c1 gamma + c2 sigma`) by `psi`.
    fn roll_frame(
        &mut self,
        step: usize,
        label: &'static str,
        c: Vector2<f64>,
        psi: f64,
        reason: &'static str,
    ) -> Result<(), PlanError> {
        let s = self.state();
        let axis = s.gamma * c.x + s.sigma * c.y;
        self.roll(step, label, &axis, psi, reason)
    }

    /// The twist rectangle (Steps 5-9 of 5.3.1): rolls about `sigma, gamma, -sigma,
    /// -gamma, sigma` by `pi/2, phi/2, pi, phi/2, pi/2`; `Q -> exp(phi e3) Q`.
    fn twist(
        &mut self,
        first_step: usize,
        labels: [&'static str; 5],
        phi: f64,
    ) -> Result<(), PlanError> {
        let legs = twist_legs(phi);
        for (i, ((c, psi), label)) in legs.into_iter().zip(labels).enumerate() {
            let psi = if phi == 0.0 { 0.0 } else { psi };
            self.roll_frame(first_step + i, label, c, psi, "twist angle 0")?;
        }
        Ok(())
    }

    fn finish(
        self,
        start: RollingSphereState,
        goal: RollingSphereState,
        info: PlanInfo,
        surface: AnySurface,
        options: &PlanOptions,
    ) -> Result<BallPlan, PlanError> {
        let mut plan = Plan {
            segments: self.b.segments,
            waypoints: self.waypoints,
            flags: self.b.flags,
            start,
            goal,
            info,
            verification: None,
        };
        plan.verification =
            verify_rolling_sphere(&surface, self.system.radius(), &plan, options.verify)?;
        Ok(plan)
    }
}

/// The five legs of the twist rectangle as (frame direction, reduced angle).
fn twist_legs(phi: f64) -> [(Vector2<f64>, f64); 5] {
    [
        (Vector2::new(0.0, 1.0), FRAC_PI_2),
        (Vector2::new(1.0, 0.0), phi / 2.0),
        (Vector2::new(0.0, -1.0), PI),
        (Vector2::new(-1.0, 0.0), phi / 2.0),
        (Vector2::new(0.0, 1.0), FRAC_PI_2),
    ]
}

/// Validates start and goal (the goal's frame replaced by the default frame at `x^f`).
#[allow(clippy::type_complexity)] // internal
fn setup<'a, M: Surface + Clone>(
    system: &'a RollingSphere<M>,
    name: &'static str,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<(RollingSphereState, RollingSphereState, Roller<'a, M>), PlanError> {
    let durations = timing.durations(name, 10)?;
    let mut flags = Vec::new();
    let q0 = prepare(system, &start.to_vector(), "start", options, &mut flags)?;
    let goal = RollingSphereState::with_default_frame(system.surface(), goal.x, goal.attitude);
    let qf = prepare(system, &goal.to_vector(), "goal", options, &mut flags)?;
    let roller = Roller {
        system,
        b: Builder::new(durations, flags),
        q: q0,
        waypoints: Vec::with_capacity(10),
    };
    Ok((
        RollingSphereState::from_vector(&q0),
        RollingSphereState::from_vector(&qf),
        roller,
    ))
}

const L_PLANE: [&str; 10] = [
    "5.3.1 step 1: roll along the line to xf, chi1 = S(n)(xf - x0)/|..|",
    "5.3.1 step 2: pre-slip, roll b3 onto the normal, chi2 = S(b3) n/|..|",
    "5.3.1 step 3: slip leg 1, l full turns to x3",
    "5.3.1 step 4: slip leg 2, l full turns to x4",
    "5.3.1 step 5: twist, roll about sigma by pi/2",
    "5.3.1 step 6: twist, roll about gamma by Phi/2",
    "5.3.1 step 7: twist, roll about -sigma by pi",
    "5.3.1 step 8: twist, roll about -gamma by Phi/2",
    "5.3.1 step 9: twist, roll about sigma by pi/2",
    "5.3.1 step 10: final roll to (xf, Rf), chi10 = S(n) b3f/|..|",
];

/// The ball on a plane, Section 5.3.1 with `atan2` and the slip point in closed form:
/// roll to `x^f`; roll `b3` onto `n`; slip `x^2 -> x^3 -> x^4` by two legs of `l` full
/// turns each (`l` the smallest integer `> |x^4 - x^2| / (2 pi r_s)`, (5.10)), with
/// `x^3 = (x^2 + x^4)/2 + h S(n) u`, `h = sqrt(L^2 - d^2/4)`, `L = 2 pi r_s l`; twist by
/// `Phi = atan2(n . (b2^4 x b2^a), b2^4 . b2^a)`; final roll. On the plane the twist
/// rectangle closes, so this is the printed plan.
pub fn plane(
    surface: &Plane,
    ball_radius: f64,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<BallPlan, PlanError> {
    let system = RollingSphere::new(surface.clone(), ball_radius)?;
    let (s, g, mut k) = setup(
        &system,
        "rolling sphere on a plane",
        start,
        goal,
        timing,
        options,
    )?;
    let n = *surface.unit_normal();
    let r_s = ball_radius;
    let scale = s.x.norm().max(g.x.norm()).max(1.0);
    // Step 1: the straight line.
    let d = g.x - s.x;
    let dist = d.norm();
    if dist <= NULL_TOLERANCE * scale {
        k.roll(1, L_PLANE[0], &Vector3::zeros(), 0.0, "x0 = xf")?;
    } else {
        k.roll(1, L_PLANE[0], &n.cross(&(d / dist)), dist / r_s, "x0 = xf")?;
    }
    // Step 2: pre-slip.
    let (chi2, a2, opposite) = align(&k.state().attitude.column(2).into_owned(), &n);
    if opposite {
        k.b.choice(2, "b3 = -n: any tangent axis");
    }
    k.roll(2, L_PLANE[1], &chi2, a2, "b3 already on the normal")?;
    // The auxiliary roll from the goal: (x4, R^a) with b3^a = n.
    let (chi_a, alpha_a, opposite_a) = align(&g.attitude.column(2).into_owned(), &n);
    if opposite_a {
        k.b.choice(10, "b3f = -n: any tangent axis");
    }
    let x4 = g.x + chi_a.cross(&n) * (r_s * alpha_a);
    let r_a = so3::exp(&(chi_a * alpha_a)) * g.attitude;
    // Steps 3-4: the slip.
    let x2 = k.state().x;
    let d = x4 - x2;
    let dist = d.norm();
    let turns = if dist <= NULL_TOLERANCE * scale {
        k.roll(
            3,
            L_PLANE[2],
            &Vector3::zeros(),
            0.0,
            "x2 = x4: no slip needed",
        )?;
        k.roll(
            4,
            L_PLANE[3],
            &Vector3::zeros(),
            0.0,
            "x2 = x4: no slip needed",
        )?;
        0
    } else {
        let l = (dist / (TAU * r_s)).floor() + 1.0;
        let leg = TAU * r_s * l;
        let h = (leg * leg - dist * dist / 4.0).sqrt();
        let u = d / dist;
        let x3 = x2 + d / 2.0 + n.cross(&u) * h;
        let to3 = (x3 - x2).normalize();
        k.roll(3, L_PLANE[2], &n.cross(&to3), TAU * l, "")?;
        let to4 = (x4 - k.state().x).normalize();
        k.roll(4, L_PLANE[3], &n.cross(&to4), TAU * l, "")?;
        // l = floor(d / (2 pi r_s)) + 1 >= 1, finite (d is finite).
        l as u32
    };
    // Steps 5-9: the twist about n at x4.
    let r4 = k.state().attitude;
    let phi = turn_angle(&r4.column(1).into_owned(), &r_a.column(1).into_owned(), &n);
    k.twist(
        5,
        [L_PLANE[4], L_PLANE[5], L_PLANE[6], L_PLANE[7], L_PLANE[8]],
        phi,
    )?;
    // Step 10.
    k.roll(
        10,
        L_PLANE[9],
        &-chi_a,
        alpha_a,
        "b3f already on the normal",
    )?;
    let info = PlanInfo {
        slip_turns: Some(turns),
        twist_angle: Some(phi),
        ..PlanInfo::default()
    };
    k.finish(s, g, info, AnySurface::Plane(surface.clone()), options)
}

const L_SPHERE: [&str; 10] = [
    "5.4.1 step 1: roll along the great circle to xf, chi1 = S(n0) nf/|..|",
    "5.4.1 step 2: pre-slip, roll b3 onto the normal, chi2 = S(b3) nf/|..|",
    "5.4.1 twist (steps 5-9 moved before the slip) 1: about sigma by pi/2",
    "5.4.1 twist 2: about gamma by phi/2",
    "5.4.1 twist 3: about -sigma by pi",
    "5.4.1 twist 4: about -gamma by phi/2",
    "5.4.1 twist 5: about sigma by pi/2",
    "5.4.1 slip leg 1 (step 3): l full turns to x3",
    "5.4.1 slip leg 2 (step 4): l full turns to x4",
    "5.4.1 step 10: final roll to (xf, Rf), chi10 = S(nf) b3f/|..|",
];

/// Which of the two slip midpoints `n3 = a m +- sqrt(1 - a^2) p` (see [`slip_axes`]):
/// both are at the leg's contact angle from either end, and they give the two different
/// attitudes a slip with `l` turns can reach at `x^4` (the `+` root is the one printed).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Midpoint {
    Plus,
    Minus,
}

/// Both midpoints, the printed one first.
const SIDES: [Midpoint; 2] = [Midpoint::Plus, Midpoint::Minus];

/// The two slip legs from the unit normal `na` to `nb` with `l` full ball turns each
/// (contact angle `alpha = 2 pi l r_s / R_s` per leg) through the midpoint `side`: the
/// spatial axes of the two legs, or `None` when no midpoint exists (`|a| > 1` below: the
/// corrected (5.19)).
fn slip_axes(
    na: &Vector3<f64>,
    nb: &Vector3<f64>,
    l: u32,
    ratio: f64,
    side: Midpoint,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let alpha = TAU * (f64::from(l) * ratio).fract();
    let (sin_a, cos_a) = alpha.sin_cos();
    let m = na + nb;
    let half_cos = m.norm() / 2.0; // cos(delta / 2)
    if half_cos <= NULL_TOLERANCE {
        return None;
    }
    // n3 . na = n3 . nb = cos(alpha): n3 = a m/|m| +- sqrt(1 - a^2) p.
    let a = cos_a / half_cos;
    if a.is_nan() || a.abs() > 1.0 {
        return None;
    }
    let p = na.cross(nb);
    let p = if p.norm() > NULL_TOLERANCE {
        p.normalize()
    } else {
        s2::any_perpendicular(na)
    };
    let h = match side {
        Midpoint::Plus => (1.0 - a * a).sqrt(),
        Midpoint::Minus => -(1.0 - a * a).sqrt(),
    };
    let n3 = m.normalize() * a + p * h;
    let sign = if sin_a >= 0.0 { 1.0 } else { -1.0 };
    let leg = |from: &Vector3<f64>, to: &Vector3<f64>| {
        let c = from.cross(to);
        let len = c.norm();
        (len > 0.0).then(|| c * (sign / len))
    };
    Some((leg(na, &n3)?, leg(&n3, nb)?))
}

/// One flow of the ball by reduced angle `psi` about the spatial tangent `axis`.
fn flow(
    system: &RollingSphere<Sphere>,
    q: &SVector<f64, 18>,
    axis: &Vector3<f64>,
    psi: f64,
) -> Option<SVector<f64, 18>> {
    let s = RollingSphereState::from_vector(q);
    let u = Vector2::new(axis.dot(&s.gamma), axis.dot(&s.sigma)) * psi;
    system.exact_flow(q, &u, 1.0)
}

/// The state the rectangle ends in at a grid angle, with the angle from its contact to
/// `x^4` and the rotation angle of `R^a R'^T`, the attitude change the slip must make.
#[derive(Clone, Copy)]
struct Sample {
    q: SVector<f64, 18>,
    delta: f64,
    theta: f64,
}

/// The end of "twist by `phi` at the state `q2`, then slip with `l` turns to `n4`":
/// the residual twist about `n4` between the attitude reached and `R^a` (None: no
/// slip with this `l`).
struct TwistProblem<'a> {
    system: &'a RollingSphere<Sphere>,
    q2: SVector<f64, 18>,
    n4: Vector3<f64>,
    r_a: Matrix3<f64>,
    ratio: f64,
}

impl TwistProblem<'_> {
    fn normal(&self, q: &SVector<f64, 18>) -> Vector3<f64> {
        let sphere = self.system.surface();
        (RollingSphereState::from_vector(q).x - sphere.center()) / sphere.radius()
    }

    /// The state after the twist rectangle.
    fn after_twist(&self, phi: f64) -> Option<SVector<f64, 18>> {
        let mut q = self.q2;
        if phi != 0.0 {
            for (c, psi) in twist_legs(phi) {
                let s = RollingSphereState::from_vector(&q);
                q = flow(self.system, &q, &(s.gamma * c.x + s.sigma * c.y), psi)?;
            }
        }
        Some(q)
    }

    /// The [`Sample`] after twisting by `phi`.
    fn sample(&self, phi: f64) -> Option<Sample> {
        let q = self.after_twist(phi)?;
        let attitude = RollingSphereState::from_vector(&q).attitude;
        Some(Sample {
            q,
            delta: s2::angle_between(&self.normal(&q), &self.n4),
            theta: so3::log(&(self.r_a * attitude.transpose())).norm(),
        })
    }

    /// Whether a slip with `l` turns exists after twisting by `phi` (for either
    /// midpoint: they exist together).
    fn has_slip(&self, phi: f64, l: u32) -> bool {
        self.after_twist(phi).is_some_and(|q| {
            slip_axes(&self.normal(&q), &self.n4, l, self.ratio, Midpoint::Plus).is_some()
        })
    }

    /// The last twist angle from `inside` (a slip with `l` turns exists) towards
    /// `outside` (none does) that still has a slip, by bisection: where the two
    /// midpoints meet.
    fn slip_edge(&self, mut inside: f64, mut outside: f64, l: u32) -> f64 {
        loop {
            let mid = 0.5 * (inside + outside);
            if mid == inside || mid == outside {
                return inside;
            }
            if self.has_slip(mid, l) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
    }

    /// The residual twist after twisting by `phi` and slipping with `l` turns through
    /// the midpoint `side` (ignored for `l = 0`, no slip).
    fn residual(&self, phi: f64, l: u32, side: Midpoint) -> Option<f64> {
        self.residual_after(self.after_twist(phi)?, l, side)
    }

    /// The residual twist of the slip with `l` turns through `side` from the state `q`
    /// the rectangle ended in.
    fn residual_after(&self, mut q: SVector<f64, 18>, l: u32, side: Midpoint) -> Option<f64> {
        let n2 = self.normal(&q);
        if l > 0 {
            let (chi3, chi4) = slip_axes(&n2, &self.n4, l, self.ratio, side)?;
            let psi = TAU * f64::from(l);
            q = flow(self.system, &q, &chi3, psi)?;
            q = flow(self.system, &q, &chi4, psi)?;
        } else if s2::angle_between(&n2, &self.n4) > NULL_TOLERANCE {
            return None;
        }
        let r = RollingSphereState::from_vector(&q).attitude;
        let e = s2::signed_angle(
            &r.column(0).into_owned(),
            &self.r_a.column(0).into_owned(),
            &self.n4,
        );
        e.is_finite().then_some(e)
    }

    /// The brackets `(from, to, midpoint)` of roots in the grid interval from `a` to `b`,
    /// given the residuals through both midpoints at its ends (`None`: no slip with `l`
    /// turns there). Where both ends have a slip: a sign change without a wrap. Where
    /// only one has, the slip ends inside, at an edge where the two midpoints meet with
    /// equal residuals: a sign change between that end and the edge.
    fn brackets_in(
        &self,
        (a, va): (f64, [Option<f64>; 2]),
        (b, vb): (f64, [Option<f64>; 2]),
        l: u32,
    ) -> Vec<(f64, f64, Midpoint)> {
        let mut found = Vec::new();
        match (va[0].is_some(), vb[0].is_some()) {
            (true, true) => {
                for ((side, ea), eb) in SIDES.into_iter().zip(va).zip(vb) {
                    if let (Some(ea), Some(eb)) = (ea, eb) {
                        if brackets(ea, eb) {
                            found.push((a, b, side));
                        }
                    }
                }
            }
            (true, false) | (false, true) => {
                let (inside, outside, v) = if va[0].is_some() {
                    (a, b, va)
                } else {
                    (b, a, vb)
                };
                let edge = self.slip_edge(inside, outside, l);
                for (side, ei) in SIDES.into_iter().zip(v) {
                    if let (Some(ei), Some(ee)) = (ei, self.residual(edge, l, side)) {
                        if brackets(ei, ee) {
                            found.push((inside.min(edge), inside.max(edge), side));
                        }
                    }
                }
            }
            (false, false) => {}
        }
        found
    }

    /// Why no twist closes the plan: [`PlanError::NoSlip`] when no grid angle had a slip
    /// for any `l <= MAX_SLIP_TURNS`, else [`PlanError::TwistNotFound`] with the smallest
    /// residual twist seen.
    fn no_root(&self, any_slip: bool, best_residual: f64) -> PlanError {
        let (r_s, big_r) = (self.system.radius(), self.system.surface().radius());
        if any_slip {
            PlanError::TwistNotFound {
                ratio: big_r / r_s,
                best_residual,
            }
        } else {
            PlanError::NoSlip {
                ball_radius: r_s,
                surface_radius: big_r,
                ratio: big_r / r_s,
                delta: s2::angle_between(&self.normal(&self.q2), &self.n4),
                max_turns: MAX_SLIP_TURNS,
                reason: "from no point the twist rectangle reaches does an l give a slip \
                         midpoint: every contact angle 2 pi l r_s / R_s (mod 2 pi) is within \
                         delta/2 of 0 or of pi, delta the angle left to x4",
            }
        }
    }
}

/// Brent's method for a root of `f` in `[a, b]` with `f(a) f(b) <= 0`; `None` when `f`
/// fails to evaluate.
fn brent<F: Fn(f64) -> Option<f64>>(f: F, mut a: f64, mut b: f64, tol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    if fa == 0.0 {
        return Some(a);
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b)?;
    }
    Some(b)
}

/// The twist angle and the slip that close the plan.
#[derive(Clone, Copy, Debug)]
struct TwistSolution {
    phi: f64,
    turns: u32,
    side: Midpoint,
}

/// The grid angle of index `i` (index `WIDEST` is `phi = 0`).
fn grid_angle(i: usize) -> f64 {
    (i as f64 - WIDEST as f64) * GRID_STEP
}

/// A sign change of the residual twist between two values that is a root, not a wrap
/// through `+-pi` (the two values less than `pi` apart).
fn brackets(ea: f64, eb: f64) -> bool {
    (ea > 0.0) != (eb > 0.0) && (ea - eb).abs() < PI
}

/// Solves "residual twist at x4 = 0" for the twist angle, the slip turns and the slip
/// midpoint, the free choices of the corrected 5.4.1. The rectangle's end states are
/// sampled once per grid angle of a window; for each `l` in `1..=MAX_SLIP_TURNS` the
/// residual twist through each midpoint is sampled from them, and every grid interval
/// where one brackets a root ([`brackets`]) is refined by Brent. Where the slip stops
/// existing inside an interval the two midpoints meet (equal residuals at the edge,
/// found by bisection), so each is bracketed between the grid angle and the edge.
/// Intervals that no slip with this `l` can close are skipped (the two bounds below).
/// The first window with a root decides; in it the smallest `l`, the printed midpoint
/// ([`Midpoint::Plus`]) before the other, and the smallest `|phi|`. Why both midpoints,
/// every `l` and the wider windows are needed: docs/planners.md, "The sphere's twist
/// search".
fn solve_twist(problem: &TwistProblem<'_>) -> Result<TwistSolution, PlanError> {
    // x2 = x4 and R2 = R^a already: no twist, no slip.
    if problem
        .residual(0.0, 0, Midpoint::Plus)
        .is_some_and(|e| e.abs() <= TWIST_TOLERANCE)
    {
        return Ok(TwistSolution {
            phi: 0.0,
            turns: 0,
            side: Midpoint::Plus,
        });
    }
    let centre = WIDEST;
    let mut samples: Vec<Option<Sample>> = vec![None; 2 * centre + 1];
    // The residuals through both midpoints at a grid angle, and the `l` they are for.
    let mut values: Vec<(u32, [Option<f64>; 2])> = vec![(0, [None; 2]); 2 * centre + 1];
    // Between grid angles theta moves by at most (1 + r_s/R_s) per radian of phi
    // (docs/planners.md), so by `drift` from the nearer end.
    let drift = (1.0 + problem.ratio) * GRID_STEP / 2.0 + 1e-9;
    let (mut any_slip, mut best_residual) = (false, f64::INFINITY);
    // `(theta - 2 beta, grid index, l)` of the reached end nearest to closing among the
    // intervals skipped, for the residual the error reports.
    let mut closest: Option<(f64, usize, u32)> = None;
    let mut searched: Option<usize> = None;
    for window in TWIST_WINDOWS {
        // Only the grid points and intervals outside the last window are new.
        let is_new = |i: usize| searched.is_none_or(|n| i.abs_diff(centre) > n);
        for (i, slot) in samples.iter_mut().enumerate() {
            if i.abs_diff(centre) <= window && is_new(i) {
                *slot = problem.sample(grid_angle(i));
            }
        }
        let intervals: Vec<(usize, Sample, Sample)> = samples
            .windows(2)
            .enumerate()
            .filter(|&(i, _)| {
                (centre - window..centre + window).contains(&i) && (is_new(i) || is_new(i + 1))
            })
            .filter_map(|(i, ends)| match ends {
                [Some(sa), Some(sb)] => Some((i, *sa, *sb)),
                _ => None,
            })
            .collect();
        let nearest = intervals.iter().fold(f64::INFINITY, |d, (_, sa, sb)| {
            d.min(sa.delta).min(sb.delta)
        });
        // The contact angles (in units of ALPHA_QUANTUM) already searched in this window:
        // a slip depends on l only through alpha (a leg moves the ball by Rot(chi, alpha)),
        // so an l with the same alpha as a smaller one (l + q for R_s / r_s = q / p) has
        // the same residuals, and no root either.
        let mut searched_alpha = BTreeSet::new();
        for l in 1..=MAX_SLIP_TURNS {
            let alpha = TAU * (f64::from(l) * problem.ratio).fract();
            let key = (alpha / ALPHA_QUANTUM).round() as i64;
            if (key - 1..=key + 1).any(|k| searched_alpha.contains(&k)) {
                continue;
            }
            searched_alpha.insert(key);
            // A leg turns the contact and the ball by alpha, `beta = acos(cos alpha)` in
            // [0, pi]: the slip spans at most 2 acos|cos alpha| between its ends (the
            // corrected (5.19)) and turns the ball by at most 2 beta. Intervals out of
            // reach at both ends (by more than the drift) cannot hold a root.
            let cos_a = alpha.cos();
            let (span, turn) = (2.0 * cos_a.abs().acos(), 2.0 * cos_a.acos());
            if nearest > span + 1e-9 {
                continue;
            }
            any_slip = true;
            let mut best: Option<TwistSolution> = None;
            for &(i, sa, sb) in &intervals {
                if sa.delta.min(sb.delta) > span + 1e-9 {
                    continue;
                }
                if sa.theta.min(sb.theta) - drift > turn {
                    // Kept for the error: the end a slip reaches that is nearest to closing.
                    for (j, s) in [(i, sa), (i + 1, sb)] {
                        let gap = s.theta - turn;
                        if s.delta <= span + 1e-9 && closest.is_none_or(|c| gap < c.0) {
                            closest = Some((gap, j, l));
                        }
                    }
                    continue;
                }
                for (j, s) in [(i, sa), (i + 1, sb)] {
                    if let Some(v) = values.get_mut(j).filter(|v| v.0 != l) {
                        *v = (l, SIDES.map(|side| problem.residual_after(s.q, l, side)));
                    }
                }
                let (Some(&(_, va)), Some(&(_, vb))) = (values.get(i), values.get(i + 1)) else {
                    continue;
                };
                let found = problem.brackets_in((grid_angle(i), va), (grid_angle(i + 1), vb), l);
                for e in va.iter().chain(&vb).flatten() {
                    best_residual = best_residual.min(e.abs());
                }
                for (from, to, side) in found {
                    let f = |p: f64| problem.residual(p, l, side);
                    let Some(phi) = brent(f, from, to, 1e-15) else {
                        continue;
                    };
                    let Some(e) = f(phi) else {
                        continue;
                    };
                    best_residual = best_residual.min(e.abs());
                    let preferred = |s: TwistSolution| (side, phi.abs()) < (s.side, s.phi.abs());
                    if e.abs() <= TWIST_TOLERANCE && best.is_none_or(preferred) {
                        best = Some(TwistSolution {
                            phi,
                            turns: l,
                            side,
                        });
                    }
                }
            }
            if let Some(b) = best {
                return Ok(b);
            }
        }
        searched = Some(window);
    }
    if let Some((_, j, l)) = closest {
        let q = samples.get(j).copied().flatten().map(|s| s.q);
        for side in SIDES {
            if let Some(e) = q.and_then(|q| problem.residual_after(q, l, side)) {
                best_residual = best_residual.min(e.abs());
            }
        }
    }
    Err(problem.no_root(any_slip, best_residual))
}

/// The ball on a stationary sphere, Section 5.4.1 corrected: roll along the great circle
/// to `x^f`; roll `b3` onto the normal (reduced angle = the angle between them); then
/// the twist rectangle *at x^2* with an unknown angle `phi`; the two-leg slip (each leg
/// `l` full ball turns, contact angle `alpha = 2 pi l r_s / R_s`) from wherever the
/// rectangle ended to `x^4`, through either slip midpoint; `phi`, `l` and the midpoint
/// solved so that the residual twist about `n(x^4)` is zero; then the
/// final roll. Errors: [`PlanError::NoSlip`] (`2 r_s / R_s` an integer, e.g.
/// `R_s / r_s` in `{1, 2}`; or every contact angle `alpha` of `l <= MAX_SLIP_TURNS` too
/// near 0 or `pi` for the points the rectangle reaches, as within ~1e-4 of those
/// ratios), [`PlanError::TwistNotFound`] (slips exist but none closes, seen only within
/// ~1e-3 of `R_s / r_s = 1` or `2`; docs/planners.md, "Limits and open items").
pub fn sphere(
    surface: &Sphere,
    ball_radius: f64,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<BallPlan, PlanError> {
    let system = RollingSphere::new(surface.clone(), ball_radius)?;
    let (s, g, mut k) = setup(
        &system,
        "rolling sphere on a sphere",
        start,
        goal,
        timing,
        options,
    )?;
    let (c, big_r) = (*surface.center(), surface.radius());
    let ratio = ball_radius / big_r;
    let normal = |x: &Vector3<f64>| (x - c) / big_r;
    let (n0, nf) = (normal(&s.x), normal(&g.x));
    // Step 1: the great circle (reduced angle = arc / ratio).
    let cross = n0.cross(&nf);
    let arc = cross.norm().atan2(n0.dot(&nf));
    if arc <= NULL_TOLERANCE {
        k.roll(1, L_SPHERE[0], &Vector3::zeros(), 0.0, "x0 = xf")?;
    } else {
        let axis = if cross.norm() <= 1e-12 {
            k.b.choice(1, "antipodal points: great circle about the start gamma");
            s.gamma
        } else {
            cross.normalize()
        };
        k.roll(1, L_SPHERE[0], &axis, arc / ratio, "x0 = xf")?;
    }
    // Step 2: pre-slip at the current contact point.
    let st = k.state();
    let (chi2, a2, opposite) = align(&st.attitude.column(2).into_owned(), &normal(&st.x));
    if opposite {
        k.b.choice(2, "b3 = -n: any tangent axis");
    }
    k.roll(2, L_SPHERE[1], &chi2, a2, "b3 already on the normal")?;
    // The auxiliary roll from the goal.
    let (chi_a, alpha_a, opposite_a) = align(&g.attitude.column(2).into_owned(), &nf);
    if opposite_a {
        k.b.choice(10, "b3f = -n: any tangent axis");
    }
    let x4 = c + so3::exp(&(chi_a * (ratio * alpha_a))) * (g.x - c);
    let r_a = so3::exp(&(chi_a * ((1.0 + ratio) * alpha_a))) * g.attitude;
    let n4 = normal(&x4);
    // A slip leg turns the contact by a multiple of pi when 2 ratio is an integer
    // (R_s / r_s in {1, 2, 2/3, ...}): no midpoint exists then for any l.
    let problem = TwistProblem {
        system: &system,
        q2: k.q,
        n4,
        r_a,
        ratio,
    };
    if (2.0 * ratio).fract() == 0.0 {
        let delta = s2::angle_between(&normal(&k.state().x), &n4);
        if delta > NULL_TOLERANCE
            || problem
                .residual(0.0, 0, Midpoint::Plus)
                .is_none_or(|e| e.abs() > TWIST_TOLERANCE)
        {
            return Err(PlanError::NoSlip {
                ball_radius,
                surface_radius: big_r,
                ratio: 1.0 / ratio,
                delta,
                max_turns: MAX_SLIP_TURNS,
                reason: "2 r_s / R_s is an integer: every slip leg turns the contact by a multiple of pi",
            });
        }
    }
    let TwistSolution { phi, turns, side } = solve_twist(&problem)?;
    // Steps: the twist (slots 3-7), the slip (slots 8-9), the final roll (slot 10).
    k.twist(
        3,
        [
            L_SPHERE[2],
            L_SPHERE[3],
            L_SPHERE[4],
            L_SPHERE[5],
            L_SPHERE[6],
        ],
        phi,
    )?;
    let n2 = normal(&k.state().x);
    if turns == 0 {
        k.roll(
            8,
            L_SPHERE[7],
            &Vector3::zeros(),
            0.0,
            "x2 = x4: no slip needed",
        )?;
        k.roll(
            9,
            L_SPHERE[8],
            &Vector3::zeros(),
            0.0,
            "x2 = x4: no slip needed",
        )?;
    } else {
        let (chi3, chi4) =
            slip_axes(&n2, &n4, turns, ratio, side).ok_or(PlanError::NonFinite { what: "slip" })?;
        k.roll(8, L_SPHERE[7], &chi3, TAU * f64::from(turns), "")?;
        k.roll(9, L_SPHERE[8], &chi4, TAU * f64::from(turns), "")?;
    }
    k.roll(
        10,
        L_SPHERE[9],
        &-chi_a,
        alpha_a,
        "b3f already on the normal",
    )?;
    let info = PlanInfo {
        slip_turns: Some(turns),
        twist_angle: Some(phi),
        ..PlanInfo::default()
    };
    k.finish(s, g, info, AnySurface::Sphere(surface.clone()), options)
}

/// A rolling-sphere state with the default transported frame at `x` (see
/// [`default_frame`](chaplygin_systems::default_frame)), for building starts and goals.
pub fn ball_state<M: Surface>(
    surface: &M,
    x: Vector3<f64>,
    attitude: Matrix3<f64>,
) -> RollingSphereState {
    RollingSphereState::with_default_frame(surface, x, attitude)
}
