//! Schedules: steps land on every switching time, samples and segment ends are
//! consistent, counters add up.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_geometry::Plane;
use chaplygin_integrator::{IntegratorConfig, Method, Segment, simulate, simulate_exact};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
use nalgebra::{Vector2, Vector3};

fn knife() -> KnifeEdge<Plane> {
    KnifeEdge::new(Plane::horizontal())
}

fn q0() -> nalgebra::SVector<f64, 6> {
    KnifeEdgeState {
        x: Vector3::new(1.0, 0.0, 0.0),
        heading: Vector3::y(),
    }
    .to_vector()
}

/// Switching times off every step grid: 0.3333, 1.0123, 1.0123 (empty), 2.7, 3.1.
fn segments() -> Vec<Segment<2>> {
    vec![
        Segment::new(0.3333, Vector2::new(1.0, 2.0)),
        Segment::new(0.679, Vector2::new(-2.0, 0.5)),
        Segment::new(0.0, Vector2::new(9.0, 9.0)),
        Segment::new(1.6877, Vector2::new(0.5, -3.0)),
        Segment::new(0.4, Vector2::new(2.0, 0.0)),
    ]
}

fn switching_times() -> Vec<f64> {
    segments()
        .iter()
        .scan(0.0, |t, s| {
            *t += s.duration;
            Some(*t)
        })
        .collect()
}

#[test]
fn every_method_lands_on_the_switching_times() {
    let exact = simulate_exact(&knife(), &q0(), &segments(), None).unwrap();
    for method in [Method::Rk4 { dt: 0.05 }, Method::Dopri5, Method::Dop853] {
        let config = IntegratorConfig::default()
            .with_method(method)
            .with_project(false);
        let traj = simulate(&knife(), &q0(), &segments(), &config, None).unwrap();
        assert_eq!(traj.segment_ends.len(), 5);
        assert_eq!(traj.segment_ends.last(), Some(&traj.final_state));
        // A step across a switch would integrate the wrong controls over part of it: an
        // O(dt |du|) error (~0.1 for RK4 at dt = 0.05). Landing on the switches leaves
        // RK4's own error, (3 dt)^5/120 per step at turn rates up to 3 rad/s, ~4e-5 over
        // 62 steps (1e-3 allowed), and the adaptive methods' ~1e-12 (1e-10 allowed).
        let tol = if matches!(method, Method::Rk4 { .. }) {
            1e-3
        } else {
            1e-10
        };
        for (a, b) in traj.segment_ends.iter().zip(&exact.segment_ends) {
            assert_relative_eq!(a, b, epsilon = tol);
        }
    }
}

#[test]
fn samples_cover_the_grid_and_every_segment_end() {
    for method in [Method::Rk4 { dt: 0.01 }, Method::Dopri5, Method::Dop853] {
        let config = IntegratorConfig::default().with_method(method);
        let traj = simulate(&knife(), &q0(), &segments(), &config, Some(0.1)).unwrap();
        let times: Vec<f64> = traj.samples.iter().map(|s| s.t).collect();
        assert_eq!(times.first(), Some(&0.0));
        assert!(
            times.windows(2).all(|w| w[0] < w[1]),
            "strictly increasing: {times:?}"
        );
        // Every switching time is a sample, with the segment end's state.
        let ends = switching_times();
        for (t, end) in ends.iter().zip(&traj.segment_ends) {
            let s = traj.samples.iter().find(|s| s.t == *t).unwrap();
            assert_eq!(&s.state, end);
        }
        // Grid times 0.1 k for k = 0..=31 (3.1 is also the last switching time, to
        // rounding, and is represented by it; likewise 2.7 = 0.3333 + 0.679 + 1.6877):
        // 32 grid-point samples, plus the two switching times off the grid, 0.3333 and
        // 1.0123 (the empty segment adds no time): 34.
        let grid = times
            .iter()
            .filter(|t| ((*t / 0.1).round() * 0.1 - *t).abs() < 1e-12)
            .count();
        assert_eq!(grid, 32, "{times:?}"); // 0, 0.1, ..., 3.1
        assert_eq!(times.len(), 34, "{times:?}");
        assert_eq!(*times.last().unwrap(), *ends.last().unwrap());
    }
}

#[test]
fn counters_add_up() {
    let config = IntegratorConfig::default().with_project(false);
    let traj = simulate(&knife(), &q0(), &segments(), &config, None).unwrap();
    // DOP853: 12 evaluations per accepted or rejected trial step (11 new stages + FSAL on
    // acceptance), plus per non-empty segment 1 initial evaluation and 1 for hinit.
    assert!(traj.steps >= 4);
    let lower = 11 * (traj.steps + traj.rejected_steps) + traj.steps + 2 * 4;
    assert_eq!(traj.evaluations, lower);
    let rk4 = config.with_method(Method::Rk4 { dt: 0.25 });
    let traj = simulate(&knife(), &q0(), &segments(), &rk4, None).unwrap();
    // ceil(0.3333/0.25) + ceil(0.679/0.25) + 0 + ceil(1.6877/0.25) + ceil(0.4/0.25)
    assert_eq!(traj.steps, 2 + 3 + 7 + 2);
    assert_eq!(traj.evaluations, 4 * traj.steps);
    assert_eq!(traj.rejected_steps, 0);
}

#[test]
fn empty_schedule_returns_the_initial_state() {
    let traj = simulate(
        &knife(),
        &q0(),
        &[],
        &IntegratorConfig::default(),
        Some(0.1),
    )
    .unwrap();
    assert_eq!(traj.final_state, q0());
    assert!(traj.segment_ends.is_empty());
    assert_eq!(traj.samples.len(), 1);
    assert_eq!(traj.steps, 0);
}
