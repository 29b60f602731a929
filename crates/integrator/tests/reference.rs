//! The shared reference problems reach their known answers.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_relative_eq;
use chaplygin_integrator::reference::{example_3_4_2, example_3_5_3};
use chaplygin_integrator::{IntegratorConfig, simulate, simulate_exact};

#[test]
fn thesis_examples_reach_their_printed_goals() {
    let plane = example_3_4_2();
    let sphere = example_3_5_3().unwrap();
    let config = IntegratorConfig::default();
    let (p_goal, s_goal) = (plane.known_final.unwrap(), sphere.known_final.unwrap());
    // Exact flows: a few rotations of O(1) numbers, so rounding only.
    let p = simulate_exact(&plane.system, &plane.start, &plane.segments, None).unwrap();
    assert_relative_eq!(p.final_state, p_goal, epsilon = 1e-14);
    let s = simulate_exact(&sphere.system, &sphere.start, &sphere.segments, None).unwrap();
    assert_relative_eq!(s.final_state, s_goal, epsilon = 1e-14);
    // DOP853 at 1e-12 over three segments of length ~3: global error well below 1e-10.
    let p = simulate(&plane.system, &plane.start, &plane.segments, &config, None).unwrap();
    assert_relative_eq!(p.final_state, p_goal, epsilon = 1e-10);
    let s = simulate(
        &sphere.system,
        &sphere.start,
        &sphere.segments,
        &config,
        None,
    )
    .unwrap();
    assert_relative_eq!(s.final_state, s_goal, epsilon = 1e-10);
}
