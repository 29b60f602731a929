//! Turn-geodesic-turn near the goal with `GeneralOptions::reverse`: from starts 1e-5 to
//! 1e-9 off the goal (behind, across and diagonally behind the heading) on the plane,
//! the sphere, the torus, the ellipsoid and a formula surface, the knife edge's and the
//! rolling disk's turns stay within `pi / 2`, a displacement behind the heading is a
//! reverse, and the controls, integrated, reach the goal.

use chaplygin_geometry::{
    AnySurface, Ellipsoid, FormulaSurface, Plane, Sphere, Surface, Torus, s2,
};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_planners::general::{GeneralOptions, knife_edge, rolling_disk};
use chaplygin_planners::{PlanOptions, Timing};
use chaplygin_systems::{
    ConfigurationManifold, KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState,
};
use nalgebra::{SVector, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// The goal tolerance of the re-planning controller these plans serve (1e-9); the plans
/// are integrated at 1e-12, three orders below.
const GOAL_TOL: f64 = 1e-9;

/// A turn may exceed `pi / 2` by the heading difference between start and goal (the
/// goal's heading carried to the start: `O(eps)`) and the geodesic solver's heading
/// error, its residual (1e-11 relative) over the length (down to 1e-9): up to 3e-2.
const TURN_SLACK: f64 = 5e-2;

/// A surface by name, with a goal's contact point on it.
type Case = (&'static str, AnySurface, Vector3<f64>);

fn surfaces() -> Result<Vec<Case>, Box<dyn std::error::Error>> {
    Ok(vec![
        (
            "plane",
            Plane::horizontal().into(),
            Vector3::new(0.3, -0.2, 0.0),
        ),
        (
            "sphere",
            Sphere::centered(1.0)?.into(),
            Vector3::new(0.6, 0.3, 0.6),
        ),
        (
            "torus",
            Torus::new(2.0, 0.7)?.into(),
            Vector3::new(2.5, 0.3, 0.3),
        ),
        (
            "ellipsoid",
            Ellipsoid::new([2.0, 1.5, 1.0])?.into(),
            Vector3::new(0.6, 0.3, 0.6),
        ),
        (
            "formula",
            FormulaSurface::new("x1^2 + 2*x2^2 + x3^2 + 0.2*x1^2*x3^2 - 1")?.into(),
            Vector3::new(0.6, 0.3, 0.6),
        ),
    ])
}

fn state(x: &Vector3<f64>, heading: &Vector3<f64>) -> SVector<f64, 6> {
    KnifeEdgeState {
        x: *x,
        heading: *heading,
    }
    .to_vector()
}

/// The goal on `surface` near `guess`, and starts `eps` off it: the start's contact
/// point is the goal's moved by `eps d` (projected), its heading the goal's carried
/// there; `d` is ahead of the heading (so the goal is behind), across it, and
/// diagonally ahead. Returns (goal, [(what, start)]).
#[allow(clippy::type_complexity)]
fn cases(
    surface: &AnySurface,
    guess: &Vector3<f64>,
    eps: f64,
) -> Result<(KnifeEdgeState, Vec<(&'static str, KnifeEdgeState)>), Box<dyn std::error::Error>> {
    let knife = KnifeEdge::new(surface.clone());
    let n = surface.normal(guess);
    let heading =
        (Vector3::new(0.2, 1.0, 0.1) - n * n.dot(&Vector3::new(0.2, 1.0, 0.1))).normalize();
    let goal = KnifeEdgeState::from_vector(&knife.project(&state(guess, &heading))?);
    let sigma = surface.normal(&goal.x).cross(&goal.heading);
    let mut starts = Vec::new();
    for (what, d) in [
        ("goal behind the heading", goal.heading),
        ("goal across the heading", sigma),
        ("goal diagonally behind", (goal.heading + sigma).normalize()),
    ] {
        let moved = knife.project(&state(&(goal.x + d * eps), &goal.heading))?;
        starts.push((what, KnifeEdgeState::from_vector(&moved)));
    }
    Ok((goal, starts))
}

fn heading_error(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a - b).norm()
}

#[test]
fn knife_edge_turns_stay_within_a_quarter_turn_near_the_goal() -> TestResult {
    let reverse = GeneralOptions::default().with_reverse(true);
    let timing = Timing::StepDuration(0.1);
    let config = IntegratorConfig::default();
    let mut checked = 0;
    for (name, surface, guess) in surfaces()? {
        let knife = KnifeEdge::new(surface.clone());
        for eps in [1e-5, 1e-7, 1e-9] {
            let (goal, starts) = cases(&surface, &guess, eps)?;
            for (what, start) in starts {
                let plan = knife_edge(
                    &surface,
                    &start,
                    &goal,
                    &timing,
                    &PlanOptions::default(),
                    &reverse,
                )?
                .plan;
                let segments: Vec<Segment<2>> = plan
                    .segments
                    .iter()
                    .map(|s| Segment::new(s.duration, s.controls.to_vector()))
                    .collect();
                let end = simulate(&knife, &start.to_vector(), &segments, &config, None)?;
                let end = KnifeEdgeState::from_vector(&end.final_state);
                let miss = (end.x - goal.x)
                    .norm()
                    .max(heading_error(&end.heading, &goal.heading));
                let turns: Vec<f64> = plan
                    .segments
                    .iter()
                    .filter(|s| s.controls.speed == 0.0)
                    .map(|s| (s.controls.turn_rate * s.duration).abs())
                    .collect();
                let largest = turns.iter().copied().fold(0.0, f64::max);
                let speed = plan.segments.get(1).map_or(0.0, |s| s.controls.speed);
                let label = format!("{name}, eps {eps:e}, {what}");
                assert!(miss <= GOAL_TOL, "{label}: missed by {miss:e}");
                assert!(
                    largest <= FRAC_PI_2 + TURN_SLACK,
                    "{label}: turn of {largest} rad"
                );
                if what == "goal behind the heading" {
                    assert!(speed < 0.0, "{label}: speed {speed}");
                    assert!(largest <= TURN_SLACK, "{label}: turn of {largest} rad");
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 45);
    Ok(())
}

/// Without the option the same plan from behind turns by `pi` and back (the dissertation's
/// forward travel), which is what the option removes.
#[test]
fn forward_only_turns_by_pi_behind_the_goal() -> TestResult {
    for (name, surface, guess) in surfaces()? {
        let (goal, starts) = cases(&surface, &guess, 1e-7)?;
        let (_, start) = starts.first().ok_or("no start")?;
        let plan = knife_edge(
            &surface,
            start,
            &goal,
            &Timing::StepDuration(0.1),
            &PlanOptions::default(),
            &GeneralOptions::default(),
        )?
        .plan;
        let first = plan.segments.first().ok_or("empty plan")?;
        let turn = (first.controls.turn_rate * first.duration).abs();
        assert!((turn - PI).abs() <= TURN_SLACK, "{name}: first turn {turn}");
    }
    Ok(())
}

#[test]
fn rolling_disk_turns_stay_within_a_quarter_turn_near_the_goal() -> TestResult {
    let reverse = GeneralOptions::default().with_reverse(true);
    let timing = Timing::StepDuration(0.2);
    let config = IntegratorConfig::default();
    let radius = 0.3;
    let mut checked = 0;
    for (name, surface, guess) in surfaces()? {
        let disk = RollingDisk::new(surface.clone(), radius)?;
        let at_rest = |k: &KnifeEdgeState| RollingDiskState {
            x: k.x,
            heading: k.heading,
            roll_rate: 0.0,
            steer_rate: 0.0,
        };
        for eps in [1e-5, 1e-7, 1e-9] {
            let (goal, starts) = cases(&surface, &guess, eps)?;
            let goal = at_rest(&goal);
            for (what, start) in starts {
                let start = at_rest(&start);
                let plan = rolling_disk(
                    &surface,
                    radius,
                    &start,
                    &goal,
                    &timing,
                    &PlanOptions::default(),
                    &reverse,
                )?
                .plan;
                let segments: Vec<Segment<2>> = plan
                    .segments
                    .iter()
                    .map(|s| Segment::new(s.duration, s.controls.to_vector()))
                    .collect();
                let end = simulate(&disk, &start.to_vector(), &segments, &config, None)?;
                let end = RollingDiskState::from_vector(&end.final_state);
                let miss = (end.x - goal.x)
                    .norm()
                    .max(heading_error(&end.heading, &goal.heading))
                    .max(end.roll_rate.abs())
                    .max(end.steer_rate.abs());
                // The headings after the first turn and before the last one (waypoints 1
                // and 3: the exact turns on the spot).
                let n0 = surface.normal(&start.x);
                let nf = surface.normal(&goal.x);
                let w = &plan.waypoints;
                let (h1, h3) = (
                    w.get(1).ok_or("waypoint")?.heading,
                    w.get(3).ok_or("waypoint")?.heading,
                );
                let first = s2::signed_angle(&start.heading, &h1, &n0).abs();
                let last = s2::signed_angle(&h3, &goal.heading, &nf).abs();
                let label = format!("{name}, eps {eps:e}, {what}");
                assert!(miss <= GOAL_TOL, "{label}: missed by {miss:e}");
                assert!(
                    first.max(last) <= FRAC_PI_2 + TURN_SLACK,
                    "{label}: turns of {first} and {last} rad"
                );
                if what == "goal behind the heading" {
                    let rolls: Vec<f64> = plan
                        .segments
                        .iter()
                        .map(|s| s.controls.roll_accel)
                        .filter(|a| *a != 0.0)
                        .collect();
                    // Rolling backwards: the first rolling acceleration is negative.
                    assert!(
                        rolls.first().is_some_and(|a| *a < 0.0),
                        "{label}: rolling accelerations {rolls:?}"
                    );
                    assert!(
                        first.max(last) <= TURN_SLACK,
                        "{label}: turns of {first} and {last}"
                    );
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 45);
    Ok(())
}
