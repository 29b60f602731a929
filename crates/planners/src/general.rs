//! Planners on any smooth surface `M = {phi = 0}` (generic over [`Surface`]: the
//! built-ins or a surface given by a formula), beyond the four surfaces of the thesis.
//!
//! - [`knife_edge`]: the three-step structure of Section 3.3 (turn, geodesic, turn) with
//!   the geodesic from [`solve_geodesic`];
//! - [`rolling_disk`]: the same path, each step done rest to rest by the bang-bang
//!   profile (4.9) (Section 4.3): six constant-acceleration segments;
//! - [`rolling_sphere`]: eleven constant-control rolls whose rates are solved for by
//!   Levenberg-Marquardt on the end-state error, started from the geodesic roll plus the
//!   plane construction of 5.3.1 in the tangent plane.
//!
//! Every plan is verified (unless switched off) by integrating its controls with the
//! integrator's DOP853 (`rtol = atol = 1e-13`, with projection) on the actual surface.
//! Methods and measured limits: `docs/planners.md`, "Planning on any surface".

use crate::common::{prepare, turn_angle};
use crate::error::PlanError;
use crate::geodesic::{Geodesic, GeodesicOptions, geodesic_flow, solve_geodesic};
use crate::knife_edge::heading_error;
use crate::lm::{self, LmOptions, Stop};
use crate::plan::{
    BallControls, Builder, DiskControls, FlagKind, KnifeEdgeControls, KnifeEdgePlan, Plan,
    PlanInfo, PlanOptions, TerminalError, Verification, VerifiedBy, VerifyMode, default_integrator,
};
use crate::rolling_disk::bang_bang;
use crate::timing::Timing;
use chaplygin_geometry::{Plane, Surface, so3};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate, simulate_rolling_sphere};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::{DMatrix, DVector, Matrix3, SVector, Vector2, Vector3};

/// Options of the planners on any surface.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct GeneralOptions {
    /// The geodesic solver's tolerances and limits.
    pub geodesic: GeodesicOptions,
    /// Rolling sphere: the rate solve has converged when `|x - x^f| / r_s` and
    /// `|log(R^T R^f)|` are both at most this (default `1e-10`: two orders under the
    /// `1e-8` goal tolerance, three above the integration error of the model).
    pub ball_tolerance: f64,
    /// Rolling sphere: Levenberg-Marquardt iterations per initial guess (default 60).
    pub ball_max_iterations: usize,
    /// Rolling sphere: the tolerance of the model's geodesic integrations (default
    /// `1e-14`). Tighter than `geodesic.integration_tolerance`: a plan may roll tens of
    /// radians, and the model's local errors add up along it (general-3: 42 rad on a fat
    /// torus missed the goal's attitude by `1.26e-8` at `1e-13`, `1.25e-9` at `1e-14`).
    pub ball_model_tolerance: f64,
    /// Knife edge and rolling disk: travel the geodesic backwards where its initial
    /// heading is more than `pi / 2` from the start's heading, so that the first turn is
    /// at most `pi / 2` (default `false`: always forwards, as the dissertation's plans).
    /// Near the goal this halves the turns: a displacement `eps` behind the heading is
    /// then a reverse of `eps`, not a turn by `pi` and back.
    pub reverse: bool,
}

impl GeneralOptions {
    /// Sets [`reverse`](Self::reverse).
    #[must_use]
    pub fn with_reverse(mut self, reverse: bool) -> Self {
        self.reverse = reverse;
        self
    }

    /// Sets [`geodesic`](Self::geodesic).
    #[must_use]
    pub fn with_geodesic(mut self, geodesic: GeodesicOptions) -> Self {
        self.geodesic = geodesic;
        self
    }

    /// Sets [`ball_tolerance`](Self::ball_tolerance).
    #[must_use]
    pub fn with_ball_tolerance(mut self, ball_tolerance: f64) -> Self {
        self.ball_tolerance = ball_tolerance;
        self
    }

    /// Sets [`ball_max_iterations`](Self::ball_max_iterations).
    #[must_use]
    pub fn with_ball_max_iterations(mut self, ball_max_iterations: usize) -> Self {
        self.ball_max_iterations = ball_max_iterations;
        self
    }

    /// Sets [`ball_model_tolerance`](Self::ball_model_tolerance).
    #[must_use]
    pub fn with_ball_model_tolerance(mut self, ball_model_tolerance: f64) -> Self {
        self.ball_model_tolerance = ball_model_tolerance;
        self
    }
}

impl Default for GeneralOptions {
    fn default() -> Self {
        Self {
            geodesic: GeodesicOptions::default(),
            ball_tolerance: 1e-10,
            ball_max_iterations: 60,
            ball_model_tolerance: 1e-14,
            reverse: false,
        }
    }
}

/// What the rate solve of [`rolling_sphere`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallSolve {
    /// Which initial guess converged: `"roll first"` (geodesic roll, then the plane
    /// construction at `x^f`) or `"attitude first"` (the plane construction at `x^0`,
    /// then the geodesic roll).
    pub guess: &'static str,
    /// The residual of the initial guess (`max(|x - x^f| / r_s, |log(R^T R^f)|)` of the
    /// model).
    pub initial_residual: f64,
    /// The residual reached.
    pub residual: f64,
    /// Iterations, over all guesses tried.
    pub iterations: usize,
}

/// A plan on any surface, with the geodesic it follows and (rolling sphere) the solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfacePlan<S, C> {
    /// The plan (segments, waypoints, flags, verification), as for the thesis's planners.
    pub plan: Plan<S, C>,
    /// The geodesic from `x^0` to `x^f` used.
    pub geodesic: Geodesic,
    /// Rolling sphere only: the rate solve.
    pub solve: Option<BallSolve>,
}

/// The integrator configuration a mode asks for (`None`: do not verify).
fn config_of(mode: VerifyMode) -> Option<IntegratorConfig> {
    match mode {
        VerifyMode::None => None,
        VerifyMode::Auto => Some(default_integrator()),
        VerifyMode::Integrate(c) => Some(c),
    }
}

fn schedule<C>(
    plan: &[crate::plan::PlanSegment<C>],
    f: impl Fn(&C) -> Vector2<f64>,
) -> Vec<Segment<2>> {
    plan.iter()
        .map(|s| Segment::new(s.duration, f(&s.controls)))
        .collect()
}

const L_KNIFE: [&str; 3] = [
    "any surface, step 1: turn to the geodesic's initial heading",
    "any surface, step 2: travel the geodesic to xf",
    "any surface, step 3: turn from the geodesic's end heading to gamma_f",
];

const L_KNIFE_REVERSE: [&str; 3] = [
    "any surface, step 1: turn to face away from the geodesic's initial heading",
    "any surface, step 2: reverse along the geodesic to xf",
    "any surface, step 3: turn from the reversed end heading to gamma_f",
];

/// The direction the geodesic is travelled in: `1` forwards, `-1` backwards where
/// `reverse` is set and the geodesic's initial heading is more than `pi / 2` from
/// `heading` (then the turn to `-heading_start` is at most `pi / 2`).
fn travel_direction(reverse: bool, heading: &Vector3<f64>, geodesic: &Geodesic) -> f64 {
    if reverse && heading.dot(&geodesic.heading_start) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The knife edge on any surface: turn on the spot to the heading of the shortest
/// geodesic found from `x^0` to `x^f`, travel it (`V = L / (t2 - t1)`, `omega = 0`: by
/// (3.2) the knife edge then follows the geodesic and its heading is the geodesic's
/// tangent), turn to `gamma^f`. `x^0 = x^f`: steps 1-2 null, step 3 turns from
/// `gamma^0`. Three steps (`Timing`). With [`GeneralOptions::reverse`] the geodesic is
/// travelled backwards (`V = -L / (t2 - t1)`, heading `-` the geodesic's tangent) where
/// its initial heading is more than `pi / 2` from `gamma^0`: the first turn is then at
/// most `pi / 2`.
///
/// ```
/// use chaplygin_planners::general::{knife_edge, GeneralOptions};
/// use chaplygin_planners::{PlanOptions, Timing};
/// use chaplygin_geometry::Ellipsoid;
/// use chaplygin_systems::KnifeEdgeState;
/// use nalgebra::Vector3;
/// let e = Ellipsoid::new([2.0, 1.5, 1.0]).unwrap();
/// let start = KnifeEdgeState { x: Vector3::new(2.0, 0.0, 0.0), heading: Vector3::z() };
/// let goal = KnifeEdgeState { x: Vector3::new(0.0, 0.0, 1.0), heading: Vector3::y() };
/// let p = knife_edge(&e, &start, &goal, &Timing::StepDuration(1.0),
///     &PlanOptions::default(), &GeneralOptions::default()).unwrap();
/// assert_eq!(p.plan.segments.len(), 3);
/// // A quarter of the ellipse x1^2/4 + x3^2 = 1.
/// assert!((p.geodesic.length - 2.4221).abs() < 1e-4);
/// assert!(p.plan.verification.unwrap().error.max() < 1e-8);
/// ```
///
/// # Errors
///
/// As the thesis's planners (`OffManifold`, `InvalidTiming`, `ZeroDurationStep`, ...),
/// and [`PlanError::Geodesic`] when the geodesic solver does not converge.
pub fn knife_edge<M: Surface + Clone>(
    surface: &M,
    start: &KnifeEdgeState,
    goal: &KnifeEdgeState,
    timing: &Timing,
    options: &PlanOptions,
    general: &GeneralOptions,
) -> Result<SurfacePlan<KnifeEdgeState, KnifeEdgeControls>, PlanError> {
    let durations = timing.durations("knife edge on any surface", 3)?;
    let system = KnifeEdge::new(surface.clone());
    let mut flags = Vec::new();
    let q0 = prepare(&system, &start.to_vector(), "start", options, &mut flags)?;
    let qf = prepare(&system, &goal.to_vector(), "goal", options, &mut flags)?;
    let (s, g) = (
        KnifeEdgeState::from_vector(&q0),
        KnifeEdgeState::from_vector(&qf),
    );
    let geodesic = solve_geodesic(surface, &s.x, &g.x, &general.geodesic)?;
    let mut b = Builder::new(durations, flags);
    let state = |x: Vector3<f64>, heading: Vector3<f64>| KnifeEdgeState { x, heading };
    let mut waypoints = Vec::with_capacity(3);
    let direction = if geodesic.length == 0.0 {
        1.0
    } else {
        travel_direction(general.reverse, &s.heading, &geodesic)
    };
    let labels = if direction < 0.0 {
        L_KNIFE_REVERSE
    } else {
        L_KNIFE
    };
    let held = if geodesic.length == 0.0 {
        for (step, label) in [1, 2].into_iter().zip(L_KNIFE) {
            b.null(step, "x0 = xf");
            b.push(step, label, KnifeEdgeControls::default());
            waypoints.push(s);
        }
        s.heading
    } else {
        if direction < 0.0 {
            b.choice(
                2,
                "reverse: the geodesic's initial heading is more than pi/2 from gamma0",
            );
        }
        let (heading_start, heading_end) = (
            geodesic.heading_start * direction,
            geodesic.heading_end * direction,
        );
        let n0 = surface.normal(&s.x);
        let angle = turn_angle(&s.heading, &heading_start, &n0);
        if angle == 0.0 {
            b.null(1, "heading already aligned");
        }
        let turn_rate = b.rate(1, labels[0], angle)?;
        b.push(
            1,
            labels[0],
            KnifeEdgeControls {
                speed: 0.0,
                turn_rate,
            },
        );
        waypoints.push(state(s.x, heading_start));
        let speed = b.rate(2, labels[1], geodesic.length * direction)?;
        b.push(
            2,
            labels[1],
            KnifeEdgeControls {
                speed,
                turn_rate: 0.0,
            },
        );
        waypoints.push(state(g.x, heading_end));
        heading_end
    };
    let nf = surface.normal(&g.x);
    let angle = turn_angle(&held, &g.heading, &nf);
    if angle == 0.0 {
        b.null(3, "heading already aligned");
    }
    let turn_rate = b.rate(3, labels[2], angle)?;
    b.push(
        3,
        labels[2],
        KnifeEdgeControls {
            speed: 0.0,
            turn_rate,
        },
    );
    waypoints.push(g);
    let mut plan = Plan {
        segments: b.segments,
        waypoints,
        flags: b.flags,
        start: s,
        goal: g,
        info: PlanInfo::default(),
        verification: None,
    };
    if let Some(config) = config_of(options.verify) {
        let segs = schedule(&plan.segments, |c| c.to_vector());
        let end = simulate(&system, &q0, &segs, &config, None)?.final_state;
        let f = KnifeEdgeState::from_vector(&end);
        plan.verification = Some(Verification {
            error: TerminalError {
                position: (f.x - g.x).norm(),
                heading: Some(heading_error(&f.heading, &g.heading)),
                ..TerminalError::default()
            },
            final_state: f,
            method: VerifiedBy::Integrator(config),
        });
    }
    Ok(SurfacePlan {
        plan,
        geodesic,
        solve: None,
    })
}

/// Path length of a knife-edge plan: `sum |V| duration`.
pub fn path_length(plan: &KnifeEdgePlan) -> f64 {
    plan.segments
        .iter()
        .map(|s| s.controls.speed.abs() * s.duration)
        .sum()
}

const L_DISK: [&str; 6] = [
    "any surface, phase 1 (first half): steer to the geodesic's heading, u2 = +2 ws1/T",
    "any surface, phase 1 (second half): u2 = -2 ws1/T",
    "any surface, phase 2 (first half): roll along the geodesic, u1 = +2 wr2/T",
    "any surface, phase 2 (second half): u1 = -2 wr2/T",
    "any surface, phase 3 (first half): steer to gamma_f, u2 = +2 ws3/T",
    "any surface, phase 3 (second half): u2 = -2 ws3/T",
];

/// The rolling disk of `disk_radius` on any surface, rest to rest: the knife-edge path of
/// [`knife_edge`] with each step the bang-bang phase (4.9) (acceleration `+-4 amount /
/// T^2` over the two halves of the phase slot `T`; rolling angle `L / r`). Three phases
/// (`Timing`), six segments. Waypoints: the exact turns on the spot and the geodesic at
/// its midpoint. With [`GeneralOptions::reverse`] the disk rolls backwards (rolling angle
/// `-L / r`, heading `-` the geodesic's tangent) where the geodesic's initial heading is
/// more than `pi / 2` from `gamma^0`, as the knife edge does.
///
/// # Errors
///
/// As [`knife_edge`], and `NotAtRest` for a moving start or goal.
pub fn rolling_disk<M: Surface + Clone>(
    surface: &M,
    disk_radius: f64,
    start: &RollingDiskState,
    goal: &RollingDiskState,
    timing: &Timing,
    options: &PlanOptions,
    general: &GeneralOptions,
) -> Result<SurfacePlan<RollingDiskState, DiskControls>, PlanError> {
    let durations = timing.durations("rolling disk on any surface", 3)?;
    let system = RollingDisk::new(surface.clone(), disk_radius)?;
    for (which, st) in [("start", start), ("goal", goal)] {
        let rate = st.roll_rate.abs().max(st.steer_rate.abs());
        if rate.is_nan() || rate > options.manifold_tolerance {
            return Err(PlanError::NotAtRest { which, rate });
        }
    }
    let rest = |st: &RollingDiskState| RollingDiskState {
        roll_rate: 0.0,
        steer_rate: 0.0,
        ..*st
    };
    let mut flags = Vec::new();
    let q0 = prepare(
        &system,
        &rest(start).to_vector(),
        "start",
        options,
        &mut flags,
    )?;
    let qf = prepare(
        &system,
        &rest(goal).to_vector(),
        "goal",
        options,
        &mut flags,
    )?;
    let (s, g) = (
        RollingDiskState::from_vector(&q0),
        RollingDiskState::from_vector(&qf),
    );
    let geodesic = solve_geodesic(surface, &s.x, &g.x, &general.geodesic)?;
    let mut b = Builder::new(durations, flags);
    let n0 = surface.normal(&s.x);
    let nf = surface.normal(&g.x);
    let moves = geodesic.length > 0.0;
    let direction = if moves {
        travel_direction(general.reverse, &s.heading, &geodesic)
    } else {
        1.0
    };
    if direction < 0.0 {
        b.choice(
            2,
            "reverse: the geodesic's initial heading is more than pi/2 from gamma0",
        );
    }
    let (gamma1, gamma2) = if moves {
        (
            geodesic.heading_start * direction,
            geodesic.heading_end * direction,
        )
    } else {
        (s.heading, s.heading)
    };
    let a1 = turn_angle(&s.heading, &gamma1, &n0);
    let roll = geodesic.length * direction / disk_radius;
    let a3 = turn_angle(&gamma2, &g.heading, &nf);
    let mut waypoints = Vec::with_capacity(6);
    let at = |x: Vector3<f64>, heading: Vector3<f64>, roll_rate: f64, steer_rate: f64| {
        RollingDiskState {
            x,
            heading,
            roll_rate,
            steer_rate,
        }
    };
    // Phase 1: steer on the spot.
    let peak = bang_bang(
        &mut b,
        1,
        [L_DISK[0], L_DISK[1]],
        a1,
        false,
        "heading already aligned",
    )?;
    waypoints.push(at(s.x, so3::exp(&(n0 * (a1 / 2.0))) * s.heading, 0.0, peak));
    waypoints.push(at(s.x, gamma1, 0.0, 0.0));
    // Phase 2: roll the geodesic.
    let peak = bang_bang(&mut b, 2, [L_DISK[2], L_DISK[3]], roll, true, "x0 = xf")?;
    let (x_mid, h_mid) = geodesic_flow(
        surface,
        &s.x,
        &(gamma1 * direction),
        geodesic.length / 2.0,
        general.geodesic.integration_tolerance,
        general.geodesic.max_steps,
    )?;
    waypoints.push(at(x_mid, h_mid * direction, peak, 0.0));
    waypoints.push(at(g.x, gamma2, 0.0, 0.0));
    // Phase 3: steer on the spot.
    let peak = bang_bang(
        &mut b,
        3,
        [L_DISK[4], L_DISK[5]],
        a3,
        false,
        "heading already aligned",
    )?;
    waypoints.push(at(g.x, so3::exp(&(nf * (a3 / 2.0))) * gamma2, 0.0, peak));
    waypoints.push(g);
    let mut plan = Plan {
        segments: b.segments,
        waypoints,
        flags: b.flags,
        start: s,
        goal: g,
        info: PlanInfo::default(),
        verification: None,
    };
    if let Some(config) = config_of(options.verify) {
        let segs = schedule(&plan.segments, |c| c.to_vector());
        let end = simulate(&system, &q0, &segs, &config, None)?.final_state;
        let f = RollingDiskState::from_vector(&end);
        plan.verification = Some(Verification {
            error: TerminalError {
                position: (f.x - g.x).norm(),
                heading: Some(heading_error(&f.heading, &g.heading)),
                rest: Some(f.roll_rate.abs().max(f.steer_rate.abs())),
                ..TerminalError::default()
            },
            final_state: f,
            method: VerifiedBy::Integrator(config),
        });
    }
    Ok(SurfacePlan {
        plan,
        geodesic,
        solve: None,
    })
}

/// The state of the ball model: contact point, transported frame, and the attitude
/// relative to the frame `Q = F^T R`, `F = [gamma, sigma, n]`.
#[derive(Debug, Clone, Copy)]
struct Node {
    x: Vector3<f64>,
    gamma: Vector3<f64>,
    sigma: Vector3<f64>,
    q: Matrix3<f64>,
}

impl Node {
    fn frame<M: Surface>(&self, surface: &M) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.gamma, self.sigma, surface.normal(&self.x)])
    }

    fn attitude<M: Surface>(&self, surface: &M) -> Matrix3<f64> {
        self.frame(surface) * self.q
    }
}

/// The exact structure of a constant-control roll on any surface (docs/planners.md):
/// with `(omega1, omega2)` constant in the transported frame, the contact moves along the
/// geodesic with initial direction `d = (omega2 gamma - omega1 sigma) / |omega|` for the
/// length `r_s |omega| tau`, the frame is parallel transported (it keeps its angle to the
/// geodesic's tangent), and `Q -> exp(tau (omega1, omega2, 0)) Q`. So a roll costs one
/// geodesic integration (6 states) instead of the 18-state system.
struct BallModel<'a, M> {
    surface: &'a M,
    radius: f64,
    durations: Vec<f64>,
    tolerance: f64,
    max_steps: usize,
}

impl<M: Surface> BallModel<'_, M> {
    fn advance(&self, node: &Node, omega: &Vector2<f64>, tau: f64) -> Result<Node, PlanError> {
        let w = omega.norm();
        if w == 0.0 || tau == 0.0 {
            return Ok(*node);
        }
        let (a, b) = (omega[1] / w, -omega[0] / w);
        let d = node.gamma * a + node.sigma * b;
        let (x, d1) = geodesic_flow(
            self.surface,
            &node.x,
            &d,
            self.radius * w * tau,
            self.tolerance,
            self.max_steps,
        )?;
        let n = self.surface.normal(&x);
        let d1 = (d1 - n * n.dot(&d1)).normalize();
        let s1 = n.cross(&d1);
        Ok(Node {
            x,
            gamma: d1 * a - s1 * b,
            sigma: d1 * b + s1 * a,
            q: so3::exp(&(Vector3::new(omega[0], omega[1], 0.0) * tau)) * node.q,
        })
    }

    /// Recomputes `nodes[from + 1..]` (nodes[k] is the state before segment k).
    fn rollout(
        &self,
        rates: &[Vector2<f64>],
        from: usize,
        nodes: &mut [Node],
    ) -> Result<(), PlanError> {
        for k in from..rates.len() {
            let (Some(node), Some(rate), Some(tau)) =
                (nodes.get(k).copied(), rates.get(k), self.durations.get(k))
            else {
                break;
            };
            let next = self.advance(&node, rate, *tau)?;
            if let Some(slot) = nodes.get_mut(k + 1) {
                *slot = next;
            }
        }
        Ok(())
    }
}

/// The 5 residuals at the end: tangential position error / `r_s` (2) and the attitude
/// error `log(R^T R^f)` (3).
fn ball_residual<M: Surface>(
    surface: &M,
    radius: f64,
    end: &Node,
    goal_x: &Vector3<f64>,
    goal_r: &Matrix3<f64>,
    basis: &(Vector3<f64>, Vector3<f64>),
) -> SVector<f64, 5> {
    let dx = (end.x - goal_x) / radius;
    let att = so3::log(&(end.attitude(surface).transpose() * goal_r));
    SVector::from([basis.0.dot(&dx), basis.1.dot(&dx), att.x, att.y, att.z])
}

/// `max(|x - x^f| / r_s, |log(R^T R^f)|)`, the convergence measure.
fn ball_error<M: Surface>(
    surface: &M,
    radius: f64,
    end: &Node,
    goal_x: &Vector3<f64>,
    goal_r: &Matrix3<f64>,
) -> f64 {
    let att = so3::log(&(end.attitude(surface).transpose() * goal_r)).norm();
    ((end.x - goal_x).norm() / radius).max(att)
}

/// The ball's rate solve: the model, the ends and the limits of [`RateSolve::run`].
struct RateSolve<'a, 'm, M> {
    model: &'a BallModel<'m, M>,
    start: Node,
    goal_x: Vector3<f64>,
    goal_r: Matrix3<f64>,
    basis: (Vector3<f64>, Vector3<f64>),
    tolerance: f64,
    max_iterations: usize,
}

impl<M: Surface> RateSolve<'_, '_, M> {
    fn nodes(&self, rates: &[Vector2<f64>]) -> Result<Vec<Node>, PlanError> {
        let mut nodes = vec![self.start; rates.len() + 1];
        self.model.rollout(rates, 0, &mut nodes)?;
        Ok(nodes)
    }

    fn end(nodes: &[Node]) -> Result<&Node, PlanError> {
        nodes.last().ok_or(PlanError::NonFinite {
            what: "empty ball schedule",
        })
    }

    /// The residual (for the solver) and the error `max(|x - x^f| / r_s, |log(R^T
    /// R^f)|)` (for the tolerance) at the end of `nodes`.
    fn residual_of(&self, nodes: &[Node]) -> Result<(SVector<f64, 5>, f64), PlanError> {
        let (surface, radius) = (self.model.surface, self.model.radius);
        let end = Self::end(nodes)?;
        Ok((
            ball_residual(
                surface,
                radius,
                end,
                &self.goal_x,
                &self.goal_r,
                &self.basis,
            ),
            ball_error(surface, radius, end, &self.goal_x, &self.goal_r),
        ))
    }

    /// Levenberg-Marquardt (`crate::lm`) on the rates of the segments with positive
    /// duration: the converged rates (or the best error) and the iterations used.
    fn run(&self, rates: Vec<Vector2<f64>>) -> (Solved, usize) {
        let active: Vec<usize> = (0..rates.len())
            .filter(|&k| self.model.durations.get(k).is_some_and(|t| *t > 0.0))
            .collect();
        let p0 = DVector::from_iterator(
            2 * active.len(),
            active
                .iter()
                .filter_map(|&k| rates.get(k))
                .flat_map(|v| [v.x, v.y]),
        );
        let problem = RateProblem {
            solve: self,
            template: rates,
            active,
        };
        let options = LmOptions::with_max_iterations(self.max_iterations);
        let Some(report) = lm::minimize(&problem, p0, &options) else {
            return (Err(f64::INFINITY), 0);
        };
        let (_, err) = report.eval;
        if report.stop == Stop::Converged {
            (Ok((problem.rates(&report.p), err)), report.iterations)
        } else {
            (Err(err), report.iterations)
        }
    }
}

/// The rate solve as an [`lm::Problem`]: `p` holds the rates of the `active` segments
/// (the others keep those of `template`); the Jacobian is by forward differences on the
/// model (`h = 1e-7 max(1, |p_i|)`, a change of roll `k` re-integrates rolls `k..` only).
struct RateProblem<'s, 'a, 'm, M> {
    solve: &'s RateSolve<'a, 'm, M>,
    template: Vec<Vector2<f64>>,
    active: Vec<usize>,
}

impl<M: Surface> RateProblem<'_, '_, '_, M> {
    fn rates(&self, p: &DVector<f64>) -> Vec<Vector2<f64>> {
        let mut rates = self.template.clone();
        for (pair, &k) in p.as_slice().chunks_exact(2).zip(&self.active) {
            if let (Some(v), &[a, b]) = (rates.get_mut(k), pair) {
                *v = Vector2::new(a, b);
            }
        }
        rates
    }
}

impl<M: Surface> lm::Problem for RateProblem<'_, '_, '_, M> {
    /// The model's nodes and the error at their end.
    type Eval = (Vec<Node>, f64);

    fn evaluate(&self, p: &DVector<f64>) -> Option<(DVector<f64>, Self::Eval)> {
        let nodes = self.solve.nodes(&self.rates(p)).ok()?;
        let (r, err) = self.solve.residual_of(&nodes).ok()?;
        Some((DVector::from_column_slice(r.as_slice()), (nodes, err)))
    }

    fn jacobian(
        &self,
        p: &DVector<f64>,
        r: &DVector<f64>,
        (nodes, _): &Self::Eval,
    ) -> Option<DMatrix<f64>> {
        let rates = self.rates(p);
        let mut jac = DMatrix::<f64>::zeros(5, 2 * self.active.len());
        let mut scratch = nodes.clone();
        for (col, &k) in self.active.iter().enumerate() {
            for c in 0..2 {
                let mut trial = rates.clone();
                let Some(v) = trial.get_mut(k) else { continue };
                // ~sqrt(eps) relative, against model noise ~1e-13.
                let h = 1e-7 * v[c].abs().max(1.0);
                v[c] += h;
                for (s, n) in scratch.iter_mut().zip(nodes).take(k + 1) {
                    *s = *n;
                }
                let (rk, _) = self
                    .solve
                    .model
                    .rollout(&trial, k, &mut scratch)
                    .and_then(|()| self.solve.residual_of(&scratch))
                    .ok()?;
                let d = (DVector::from_column_slice(rk.as_slice()) - r) / h;
                jac.column_mut(2 * col + c).copy_from(&d);
            }
        }
        Some(jac)
    }

    fn converged(&self, _: &DVector<f64>, (_, err): &Self::Eval) -> bool {
        *err <= self.solve.tolerance
    }
}

type Solved = Result<(Vec<Vector2<f64>>, f64), f64>;
/// Rolls as (rates, label).
type Rolls = Vec<(Vector2<f64>, &'static str)>;

/// The rolls of a 5.3.1 plane plan in the tangent plane at `x` from `(x, r0)` with frame
/// `(gamma, sigma)` to the attitude `r1` (at the same point): rates and labels of its 10
/// segments.
#[allow(clippy::too_many_arguments)] // internal: the plane construction's inputs
fn plane_rolls<M: Surface>(
    surface: &M,
    radius: f64,
    x: &Vector3<f64>,
    frame: (&Vector3<f64>, &Vector3<f64>),
    r0: &Matrix3<f64>,
    r1: &Matrix3<f64>,
    durations: &[f64],
) -> Result<Rolls, PlanError> {
    let n = surface.normal(x);
    let plane = Plane::new(*x, n).map_err(|_| PlanError::NonFinite {
        what: "tangent plane",
    })?;
    let state = |attitude: Matrix3<f64>| RollingSphereState {
        x: *x,
        attitude,
        gamma: *frame.0,
        sigma: *frame.1,
    };
    let mut times = Vec::with_capacity(durations.len());
    let mut t = 0.0;
    for d in durations {
        t += d;
        times.push(t);
    }
    let options = PlanOptions {
        verify: VerifyMode::None,
        ..PlanOptions::default()
    };
    let plan = crate::rolling_sphere::plane(
        &plane,
        radius,
        &state(*r0),
        &state(*r1),
        &Timing::SwitchTimes(times),
        &options,
    )?;
    Ok(plan
        .segments
        .iter()
        .map(|s| (s.controls.omega, s.label))
        .collect())
}

const L_GEODESIC_ROLL: &str = "any surface: roll along the geodesic from x0 to xf (rates solved)";

/// The rolling sphere of `ball_radius` on any surface: eleven constant-control rolls
/// (`Timing` with 11 steps) whose rates `(omega1, omega2)` are solved for by
/// Levenberg-Marquardt (minimum-norm steps, forward-difference Jacobian) on the
/// end-state error `(x - x^f, log(R^T R^f))`, computed with the exact structure of a
/// roll (a geodesic of the contact point, parallel transport of the frame, and
/// `Q = F^T R -> exp(tau (omega1, omega2, 0)) Q`). Initial guesses: (1) the roll along
/// the geodesic to `x^f`, then the plane construction 5.3.1 in the tangent plane at
/// `x^f`; (2) the plane construction at `x^0`, then the geodesic roll. On a plane the
/// first guess is exact. The goal's frame is ignored (only `x^f` and `R^f` are goals).
///
/// # Errors
///
/// [`PlanError::BallNotConverged`] (best residual) when neither guess converges;
/// [`PlanError::Geodesic`]; the usual input errors.
pub fn rolling_sphere<M: Surface + Clone>(
    surface: &M,
    ball_radius: f64,
    start: &RollingSphereState,
    goal: &RollingSphereState,
    timing: &Timing,
    options: &PlanOptions,
    general: &GeneralOptions,
) -> Result<SurfacePlan<RollingSphereState, BallControls>, PlanError> {
    const STEPS: usize = 11;
    let durations = timing.durations("rolling sphere on any surface", STEPS)?;
    let system = RollingSphere::new(surface.clone(), ball_radius)?;
    let mut flags = Vec::new();
    let q0 = prepare(&system, &start.to_vector(), "start", options, &mut flags)?;
    let qf = prepare(&system, &goal.to_vector(), "goal", options, &mut flags)?;
    let (s, g) = (
        RollingSphereState::from_vector(&q0),
        RollingSphereState::from_vector(&qf),
    );
    let geodesic = solve_geodesic(surface, &s.x, &g.x, &general.geodesic)?;
    let model = BallModel {
        surface,
        radius: ball_radius,
        durations: durations.clone(),
        tolerance: general.ball_model_tolerance,
        max_steps: general.geodesic.max_steps,
    };
    let frame0 = Matrix3::from_columns(&[s.gamma, s.sigma, surface.normal(&s.x)]);
    let start_node = Node {
        x: s.x,
        gamma: s.gamma,
        sigma: s.sigma,
        q: frame0.transpose() * s.attitude,
    };
    let nf = surface.normal(&g.x);
    let (t1, t2) = chaplygin_systems::default_frame(&nf);
    let solver = RateSolve {
        model: &model,
        start: start_node,
        goal_x: g.x,
        goal_r: g.attitude,
        basis: (t1, t2),
        tolerance: general.ball_tolerance,
        max_iterations: general.ball_max_iterations,
    };
    // The geodesic roll's rates in the frame at its start `(gamma, sigma)`, duration tau.
    let roll_rates = |gamma: &Vector3<f64>, sigma: &Vector3<f64>, tau: f64| {
        if geodesic.length == 0.0 || tau == 0.0 {
            return Vector2::zeros();
        }
        let d = geodesic.heading_start;
        let w = geodesic.length / (ball_radius * tau);
        // d = a gamma + b sigma = (omega2 gamma - omega1 sigma) / |omega|.
        let (a, b) = (d.dot(gamma), d.dot(sigma));
        Vector2::new(-b * w, a * w)
    };
    let tau = |k: usize| durations.get(k).copied().unwrap_or(0.0);
    let mut guesses: Vec<(&'static str, Rolls)> = Vec::new();
    // Guess 1: roll first, then the plane construction at the end point.
    let first = roll_rates(&s.gamma, &s.sigma, tau(0));
    let after = model.advance(&start_node, &first, tau(0))?;
    if let Ok(rolls) = plane_rolls(
        surface,
        ball_radius,
        &after.x,
        (&after.gamma, &after.sigma),
        &after.attitude(surface),
        &g.attitude,
        durations.get(1..).unwrap_or(&[]),
    ) {
        let mut all = vec![(first, L_GEODESIC_ROLL)];
        all.extend(rolls);
        guesses.push(("roll first", all));
    }
    // Guess 2: the plane construction at x0 to the attitude from which the geodesic roll
    // ends at R^f (computed with the roll's transported frame), then the roll.
    let last_tau = tau(STEPS - 1);
    let roll = roll_rates(&s.gamma, &s.sigma, last_tau);
    let rolled = model.advance(&start_node, &roll, last_tau)?;
    // Q before the roll so that F_end Q_end = R^f: Q_pre = exp(-tau (omega, 0)) Q_end.
    let q_end = rolled.frame(surface).transpose() * g.attitude;
    let q_pre = so3::exp(&(Vector3::new(roll.x, roll.y, 0.0) * -last_tau)) * q_end;
    if let Ok(rolls) = plane_rolls(
        surface,
        ball_radius,
        &s.x,
        (&s.gamma, &s.sigma),
        &s.attitude,
        &(frame0 * q_pre),
        durations.get(..STEPS - 1).unwrap_or(&[]),
    ) {
        let mut all = rolls;
        all.push((roll, L_GEODESIC_ROLL));
        guesses.push(("attitude first", all));
    }
    let mut best = f64::INFINITY;
    let mut iterations = 0;
    let tried = guesses.len();
    let mut found = None;
    for (name, guess) in guesses {
        let rates: Vec<Vector2<f64>> = guess.iter().map(|(r, _)| *r).collect();
        let initial = solver
            .nodes(&rates)
            .ok()
            .and_then(|n| {
                n.last()
                    .map(|e| ball_error(surface, ball_radius, e, &g.x, &g.attitude))
            })
            .unwrap_or(f64::INFINITY);
        let (outcome, used) = solver.run(rates);
        iterations += used;
        match outcome {
            Ok((rates, residual)) => {
                found = Some((name, guess, rates, initial, residual));
                break;
            }
            Err(res) => best = best.min(res),
        }
    }
    let Some((name, guess, rates, initial_residual, residual)) = found else {
        return Err(PlanError::BallNotConverged {
            best_residual: best,
            tolerance: general.ball_tolerance,
            iterations,
            guesses: tried,
        });
    };
    let nodes = solver.nodes(&rates)?;
    let mut b = Builder::new(durations.clone(), flags);
    b.flags.push(crate::plan::Flag {
        step: None,
        kind: FlagKind::Choice {
            reason: if name == "roll first" {
                "initial guess: geodesic roll, then the plane construction at xf"
            } else {
                "initial guess: the plane construction at x0, then the geodesic roll"
            },
        },
    });
    let mut waypoints = Vec::with_capacity(STEPS);
    for (k, ((rate, (_, label)), node)) in rates.iter().zip(&guess).zip(&nodes).enumerate() {
        let w = rate.norm();
        let controls = if w == 0.0 || tau(k) == 0.0 {
            b.null(k + 1, "zero rate");
            BallControls::zero()
        } else {
            BallControls {
                axis: (node.gamma * rate[0] + node.sigma * rate[1]) / w,
                rate: w,
                omega: *rate,
            }
        };
        b.push(k + 1, label, controls);
        if let Some(next) = nodes.get(k + 1) {
            waypoints.push(RollingSphereState {
                x: next.x,
                attitude: next.attitude(surface),
                gamma: next.gamma,
                sigma: next.sigma,
            });
        }
    }
    let mut plan = Plan {
        segments: b.segments,
        waypoints,
        flags: b.flags,
        start: s,
        goal: g,
        info: PlanInfo::default(),
        verification: None,
    };
    if let Some(config) = config_of(options.verify) {
        let segs = schedule(&plan.segments, |c| c.omega);
        let end = simulate_rolling_sphere(&system, &q0, &segs, &config, None)?.final_state;
        let f = RollingSphereState::from_vector(&end);
        plan.verification = Some(Verification {
            error: TerminalError {
                position: (f.x - g.x).norm(),
                attitude: Some(crate::verify::attitude_error(&f.attitude, &g.attitude)),
                ..TerminalError::default()
            },
            final_state: f,
            method: VerifiedBy::Integrator(config),
        });
    }
    Ok(SurfacePlan {
        plan,
        geodesic,
        solve: Some(BallSolve {
            guess: name,
            initial_residual,
            residual,
            iterations,
        }),
    })
}

/// The ball's plan type on any surface.
pub type SurfaceBallPlan = SurfacePlan<RollingSphereState, BallControls>;
/// The knife edge's plan type on any surface.
pub type SurfaceKnifeEdgePlan = SurfacePlan<KnifeEdgeState, KnifeEdgeControls>;
/// The disk's plan type on any surface.
pub type SurfaceDiskPlan = SurfacePlan<RollingDiskState, DiskControls>;
