//! Rolling-disk planners (Chapter 4): three rest-to-rest phases (steer, roll, steer),
//! each the bang-bang profile (4.9): acceleration `+2 w*/T` for half the phase and
//! `-2 w*/T` for the other half, which turns (or rolls) by `w* T / 2` and ends at rest.
//! Six constant-acceleration segments in all.

use crate::common::{prepare, turn_angle};
use crate::error::PlanError;
use crate::plan::{Builder, DiskControls, DiskPlan, NULL_TOLERANCE, Plan, PlanInfo, PlanOptions};
use crate::timing::Timing;
use crate::verify::{compose_exact, verify_rolling_disk};
use chaplygin_geometry::{AnySurface, Plane, Sphere, Surface};
use chaplygin_integrator::Segment;
use chaplygin_systems::{ExactFlow, RollingDisk, RollingDiskState};
use nalgebra::Vector3;

const L_PLANE: [&str; 6] = [
    "4.4.2 step 1 (first half): steer towards gamma1, u2 = +2 ws1/T",
    "4.4.2 step 1 (second half): steer towards gamma1, u2 = -2 ws1/T",
    "4.4.2 step 2 (first half): roll along the line, u1 = +2 wr2/T",
    "4.4.2 step 2 (second half): roll along the line, u1 = -2 wr2/T",
    "4.4.2 step 3 (first half): steer to gamma_f, u2 = +2 ws3/T",
    "4.4.2 step 3 (second half): steer to gamma_f, u2 = -2 ws3/T",
];

const L_SPHERE: [&str; 6] = [
    "4.5.2 step 1 (first half): steer towards gamma1 = S(sigma1) n0, u2 = +2 ws1/T",
    "4.5.2 step 1 (second half): steer towards gamma1, u2 = -2 ws1/T",
    "4.5.2 step 2 (first half): roll along the great circle, u1 = +2 wr2/T",
    "4.5.2 step 2 (second half): roll along the great circle, u1 = -2 wr2/T",
    "4.5.2 step 3 (first half): steer from gamma2 = S(sigma1) nf to gamma_f, u2 = +2 ws3/T",
    "4.5.2 step 3 (second half): steer to gamma_f, u2 = -2 ws3/T",
];

/// Plans a rest-to-rest maneuver of a disk of `disk_radius` on a plane or a sphere
/// (Sections 4.4.2, 4.5.2); `timing` has 3 phases (`Timing::SwitchTimes` gives the phase
/// ends `t1, t2, tf`; each phase switches at its midpoint).
///
/// ```
/// use chaplygin_planners::{plan_rolling_disk, PlanOptions, Timing};
/// use chaplygin_geometry::{AnySurface, Plane};
/// use chaplygin_systems::RollingDiskState;
/// use nalgebra::Vector3;
/// // Example 4.4.3: r = 0.2, T = 2.
/// let at = |x: Vector3<f64>, heading: Vector3<f64>| RollingDiskState { x, heading, roll_rate: 0.0, steer_rate: 0.0 };
/// let plan = plan_rolling_disk(
///     &AnySurface::Plane(Plane::horizontal()), 0.2,
///     &at(Vector3::zeros(), Vector3::y()),
///     &at(Vector3::new(5.0, 10.0, 0.0), Vector3::x()),
///     &Timing::StepDuration(2.0), &PlanOptions::default(),
/// ).unwrap();
/// assert_eq!(plan.segments.len(), 6);
/// assert!(plan.verification.unwrap().error.max() < 1e-12);
/// ```
pub fn plan_rolling_disk(
    surface: &AnySurface,
    disk_radius: f64,
    start: &RollingDiskState,
    goal: &RollingDiskState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<DiskPlan, PlanError> {
    match surface {
        AnySurface::Plane(m) => plane(m, disk_radius, start, goal, timing, options),
        AnySurface::Sphere(m) => sphere(m, disk_radius, start, goal, timing, options),
        other => Err(PlanError::UnsupportedSurface {
            planner: "rolling disk",
            surface: other.name(),
        }),
    }
}

/// The bang-bang phase (4.9) covering `amount` (a steering angle, or a rolling angle
/// `distance / r`) in `phase`'s slot `T`: peak rate `w* = 2 amount / T`, acceleration
/// `+-2 w* / T = +-4 amount / T^2` over the two halves. Returns `w*` (0 for a null phase).
pub(crate) fn bang_bang(
    b: &mut Builder<DiskControls>,
    phase: usize,
    labels: [&'static str; 2],
    amount: f64,
    roll: bool,
    reason: &'static str,
) -> Result<f64, PlanError> {
    let t = b.duration(phase);
    if amount == 0.0 {
        b.null(phase, reason);
        for label in labels {
            b.push_duration(phase, label, t / 2.0, DiskControls::default());
        }
        return Ok(0.0);
    }
    // rate() checks the slot is not empty; amount / T is w* / 2.
    let half_peak = b.rate(phase, labels[0], amount)?;
    let accel = 4.0 * half_peak / t;
    for (label, a) in labels.into_iter().zip([accel, -accel]) {
        let controls = if roll {
            DiskControls {
                roll_accel: a,
                steer_accel: 0.0,
            }
        } else {
            DiskControls {
                roll_accel: 0.0,
                steer_accel: a,
            }
        };
        b.push_duration(phase, label, t / 2.0, controls);
    }
    Ok(2.0 * half_peak)
}

/// Checks both states are at rest; validates or projects them.
fn setup<M: Surface + Clone>(
    surface: &M,
    radius: f64,
    name: &'static str,
    start: &RollingDiskState,
    goal: &RollingDiskState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<
    (
        RollingDisk<M>,
        RollingDiskState,
        RollingDiskState,
        Builder<DiskControls>,
    ),
    PlanError,
> {
    let durations = timing.durations(name, 3)?;
    let system = RollingDisk::new(surface.clone(), radius)?;
    let mut flags = Vec::new();
    let rest = |s: &RollingDiskState| RollingDiskState {
        roll_rate: 0.0,
        steer_rate: 0.0,
        ..*s
    };
    for (which, s) in [("start", start), ("goal", goal)] {
        let rate = s.roll_rate.abs().max(s.steer_rate.abs());
        if rate.is_nan() || rate > options.manifold_tolerance {
            return Err(PlanError::NotAtRest { which, rate });
        }
    }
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
    Ok((
        system,
        RollingDiskState::from_vector(&q0),
        RollingDiskState::from_vector(&qf),
        Builder::new(durations, flags),
    ))
}

/// The three phases from the headings and the rolling angle: steer `gamma0 -> gamma1`
/// about `n0`, roll `roll_angle`, steer `gamma2 -> gamma_f` about `nf`.
#[allow(clippy::too_many_arguments)] // internal: the shared tail of both planners
fn build<M: Surface + Clone>(
    system: &RollingDisk<M>,
    mut b: Builder<DiskControls>,
    labels: [&'static str; 6],
    (s, g): (RollingDiskState, RollingDiskState),
    (gamma1, gamma2): (Vector3<f64>, Vector3<f64>),
    (n0, nf): (Vector3<f64>, Vector3<f64>),
    roll_angle: f64,
    surface: AnySurface,
    options: &PlanOptions,
) -> Result<DiskPlan, PlanError>
where
    RollingDisk<M>: ExactFlow<8, 2>,
{
    let a1 = turn_angle(&s.heading, &gamma1, &n0);
    bang_bang(
        &mut b,
        1,
        [labels[0], labels[1]],
        a1,
        false,
        "heading already aligned",
    )?;
    bang_bang(
        &mut b,
        2,
        [labels[2], labels[3]],
        roll_angle,
        true,
        "x0 = xf",
    )?;
    // x0 = xf: gamma1 = gamma0 and nothing rolled; else the heading transported, gamma2.
    let held = if roll_angle == 0.0 { s.heading } else { gamma2 };
    let a3 = turn_angle(&held, &g.heading, &nf);
    bang_bang(
        &mut b,
        3,
        [labels[4], labels[5]],
        a3,
        false,
        "heading already aligned",
    )?;
    // Waypoints: the closed-form flow of each segment.
    let mut q = s.to_vector();
    let mut waypoints = Vec::with_capacity(6);
    for seg in &b.segments {
        let one = [Segment {
            duration: seg.duration,
            controls: seg.controls.to_vector(),
        }];
        q = compose_exact(system, &q, &one)?;
        waypoints.push(RollingDiskState::from_vector(&q));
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
    plan.verification = verify_rolling_disk(&surface, system.radius(), &plan, options.verify)?;
    Ok(plan)
}

/// The disk on a plane, Section 4.4.2 with `atan2`: `gamma^1 = (x^f - x^0)/|..|`,
/// `omega_s^1 = (2/T) atan2(n . (gamma^0 x gamma^1), gamma^0 . gamma^1)`,
/// `omega_r^2 = 2 |x^f - x^0| / (T r)`, `omega_s^3` likewise. `x^f = x^0`: phases 1-2 null,
/// phase 3 turns from `gamma^0`.
pub fn plane(
    surface: &Plane,
    radius: f64,
    start: &RollingDiskState,
    goal: &RollingDiskState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<DiskPlan, PlanError> {
    let name = "rolling disk on a plane";
    let (system, s, g, b) = setup(surface, radius, name, start, goal, timing, options)?;
    let n = *surface.unit_normal();
    let d = g.x - s.x;
    let dist = d.norm();
    let scale = s.x.norm().max(g.x.norm()).max(1.0);
    let (gamma1, roll) = if dist <= NULL_TOLERANCE * scale {
        (s.heading, 0.0)
    } else {
        (d / dist, dist / radius)
    };
    let surface_kind = AnySurface::Plane(surface.clone());
    build(
        &system,
        b,
        L_PLANE,
        (s, g),
        (gamma1, gamma1),
        (n, n),
        roll,
        surface_kind,
        options,
    )
}

/// The disk on a sphere, Section 4.5.2 with `atan2` and `sigma^1 = n^0 x n^f / |..|`
/// normalised (printed unnormalised): steer to `gamma^1 = sigma^1 x n^0`, roll
/// `omega_r^2 = 2 R atan2(|n^0 x n^f|, n^0 . n^f) / (T r)`, steer from
/// `gamma^2 = sigma^1 x n^f`. `x^f = x^0`: phases 1-2 null; `x^f = -x^0`: `sigma^1 =
/// sigma^0` (the great circle along `gamma^0`, phase 1 null).
pub fn sphere(
    surface: &Sphere,
    radius: f64,
    start: &RollingDiskState,
    goal: &RollingDiskState,
    timing: &Timing,
    options: &PlanOptions,
) -> Result<DiskPlan, PlanError> {
    let name = "rolling disk on a sphere";
    let (system, s, g, mut b) = setup(surface, radius, name, start, goal, timing, options)?;
    let (c, big_r) = (*surface.center(), surface.radius());
    let n0 = (s.x - c) / big_r;
    let nf = (g.x - c) / big_r;
    let cross = n0.cross(&nf);
    let arc = cross.norm().atan2(n0.dot(&nf));
    let (gamma1, gamma2, roll) = if arc <= NULL_TOLERANCE {
        (s.heading, s.heading, 0.0)
    } else {
        let sigma1 = if cross.norm() <= 1e-12 {
            b.choice(
                1,
                "antipodal points: sigma1 = sigma0, the great circle along gamma0",
            );
            n0.cross(&s.heading).normalize()
        } else {
            cross / cross.norm()
        };
        (
            sigma1.cross(&n0),
            sigma1.cross(&nf).normalize(),
            big_r * arc / radius,
        )
    };
    let surface_kind = AnySurface::Sphere(surface.clone());
    build(
        &system,
        b,
        L_SPHERE,
        (s, g),
        (gamma1, gamma2),
        (n0, nf),
        roll,
        surface_kind,
        options,
    )
}
