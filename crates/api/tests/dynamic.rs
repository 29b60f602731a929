//! The dynamic models through the api: a plan of each dynamic extension, written as a
//! `simulate` request (`plan --simulate-request`) and run by `simulate`, reaches the plan's
//! goal at rest; the ball under gravity without torques conserves its energy through
//! `simulate` (its states read back from the response JSON); a figure's samples carry the
//! same energy.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing,
    clippy::print_stdout
)]

use chaplygin_api::simulate::{PlotSamples, RunSamples};
use chaplygin_api::{Request, plan, simulate};
use chaplygin_geometry::FormulaSurface;
use chaplygin_systems::ball_gravity::DEFAULT_GRAVITY;
use chaplygin_systems::{BallGravity, BallGravityState};
use nalgebra::{Matrix3, RowVector3, Vector3};
use serde_json::{Value, json};

fn example(name: &str) -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::from_iterator((0..3).map(|i| v[i].as_f64().unwrap()))
}

/// The plan, its `simulate` request, and the response of that request.
fn plan_and_replay(request: &Value) -> (Value, Value) {
    let parsed = plan::Request::from_value(request.clone()).unwrap();
    let out = plan::run(&parsed).unwrap();
    let replay = plan::simulate_request(request, &out).unwrap();
    let run = simulate::run(&Request::from_value(replay).unwrap()).unwrap();
    (
        serde_json::to_value(&out).unwrap(),
        serde_json::to_value(&run.response).unwrap(),
    )
}

/// The largest rate of a dynamic state.
fn largest_rate(state: &Value, names: [&str; 2]) -> f64 {
    names
        .iter()
        .map(|n| state[n].as_f64().unwrap().abs())
        .fold(0.0, f64::max)
}

#[test]
fn dynamic_plans_replayed_by_simulate_reach_the_goal_at_rest() {
    let ellipsoid = json!({
        "system": "knife_edge_dynamic",
        "surface": {"type": "ellipsoid", "semi_axes": [2.0, 1.5, 1.0]},
        "start": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 0.0, 1.0], "speed": 0.0, "turn_rate": 0.0},
        "goal": {"x": [0.0, 0.0, 1.0], "heading": [0.0, 1.0, 0.0], "speed": 0.0, "turn_rate": 0.0},
        "step_duration": 1.0,
        "options": {"max_accel": 2.0}
    });
    let cases = [
        (
            example("plan_knife_edge_dynamic.json"),
            ["speed", "turn_rate"],
            9,
        ),
        (ellipsoid, ["speed", "turn_rate"], 9),
        (
            example("plan_rolling_sphere_dynamic.json"),
            ["omega1", "omega2"],
            30,
        ),
    ];
    for (request, rates, at_most_segments) in &cases {
        let (out, run) = plan_and_replay(request);
        let segments = out["segments"].as_array().unwrap().len();
        assert!(segments > 0 && segments <= *at_most_segments, "{segments}");
        assert_eq!(out["info"]["max_accel"], request["options"]["max_accel"]);
        // Every control within the bound (rounding of the scaling: relative 1e-15).
        let bound = request["options"]["max_accel"].as_f64().unwrap();
        for s in out["segments"].as_array().unwrap() {
            for (_, c) in s["controls"].as_object().unwrap() {
                assert!(c.as_f64().unwrap().abs() <= bound * (1.0 + 1e-15), "{s}");
            }
        }
        let goal = vec3(&out["goal"]["x"]);
        let reached = vec3(&run["final"]["x"]);
        let gap = (reached - goal).norm();
        let rest = largest_rate(&run["final"], *rates);
        println!(
            "{}: {segments} segments, replay ends {gap:e} from the goal, rates {rest:e}",
            request["system"]
        );
        // The plan's own verification is 1e-12-level; the replay integrates the same
        // controls by DOP853 at 1e-12 with projection: 1e-9 is the planners' goal bound.
        assert!(gap < 1e-9, "{gap:e}");
        assert!(rest < 1e-9, "{rest:e}");
        assert!(out["error"]["position"].as_f64().unwrap() < 1e-9);
        assert!(out["error"]["rest"].as_f64().unwrap() < 1e-9);
    }
}

/// The ball in the bowl `|x| = 2` seen from inside (the start of `examples/ball_gravity_bowl.json`).
fn bowl_request(duration: f64) -> Value {
    let mut r = example("ball_gravity_bowl.json");
    r["segments"] = json!([{"duration": duration}]);
    r["sample_dt"] = json!(0.1);
    r
}

fn state_of(v: &Value) -> BallGravityState {
    let rows: Vec<RowVector3<f64>> = (0..3)
        .map(|i| vec3(&v["attitude"][i]).transpose())
        .collect();
    BallGravityState {
        x: vec3(&v["x"]),
        attitude: Matrix3::from_rows(&rows),
        angular_velocity: vec3(&v["angular_velocity"]),
    }
}

#[test]
fn the_ball_under_gravity_conserves_its_energy_through_simulate() {
    let request = Request::from_value(bowl_request(100.0)).unwrap();
    let run = simulate::run(&request).unwrap();
    let response = serde_json::to_value(&run.response).unwrap();
    let bowl = FormulaSurface::new("4 - x1^2 - x2^2 - x3^2").unwrap();
    let ball = BallGravity::new(bowl, 0.5, 1.0, Vector3::from(DEFAULT_GRAVITY)).unwrap();
    let trajectory = response["trajectory"].as_array().unwrap();
    assert_eq!(trajectory.len(), 1001);
    let energies: Vec<f64> = trajectory
        .iter()
        .map(|p| ball.energy(&state_of(p).to_vector()))
        .collect();
    let e0 = energies[0];
    let worst = energies
        .iter()
        .map(|e| ((e - e0) / e0).abs())
        .fold(0.0, f64::max);
    // It moves: the contact point travels around the bowl.
    let x_range = trajectory
        .iter()
        .map(|p| p["x"][1].as_f64().unwrap())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    println!(
        "ball under gravity in the bowl, T = 100: max relative energy drift {worst:e} (E0 = {e0}), x2 in {x_range:?}, {} steps",
        response["steps"]
    );
    // The bound: DOP853 at 1e-12 with projection.
    assert!(worst < 1e-10, "{worst:e}");
    assert!(x_range.1 - x_range.0 > 0.5, "{x_range:?}");

    // The response's own energy summary is the same energy: start and final equal the
    // states' energies (the JSON numbers round-trip, so to a few ulps of E), and its
    // largest change covers the samples' drift (it also sees the segment ends).
    let summary = &response["energy"];
    let (start, last, change) = (
        summary["start"].as_f64().unwrap(),
        summary["final"].as_f64().unwrap(),
        summary["max_change"].as_f64().unwrap(),
    );
    assert!(
        (start - e0).abs() <= 4.0 * f64::EPSILON * e0.abs(),
        "{start} vs {e0}"
    );
    let e_last = *energies.last().unwrap();
    assert!(
        (last - e_last).abs() <= 4.0 * f64::EPSILON * e0.abs(),
        "{last} vs {e_last}"
    );
    assert!(change >= 0.0 && change / e0.abs() < 1e-10, "{change:e}");
    assert!(
        change >= worst * e0.abs() * (1.0 - 1e-6),
        "{change:e} below the samples' {:e}",
        worst * e0.abs()
    );

    // A figure's samples carry the system's energy, the same at the start.
    let (_, samples) =
        simulate::run_with_samples(&request, PlotSamples::new(200).unwrap()).unwrap();
    let RunSamples::BallGravity {
        samples, energy, ..
    } = samples
    else {
        panic!("not the ball under gravity's samples");
    };
    assert_eq!(samples.len(), energy.len());
    assert!(((energy[0] - e0) / e0).abs() < 1e-15);
    assert!(
        energy.iter().all(|e| ((e - e0) / e0).abs() < 1e-10),
        "{energy:?}"
    );
}

#[test]
fn a_torque_changes_the_energy_of_the_ball() {
    let mut r = bowl_request(2.0);
    r["segments"] =
        json!([{"duration": 2.0, "controls": {"torque1": 0.0, "torque2": 0.5, "torque3": 0.0}}]);
    let request = Request::from_value(r).unwrap();
    let response = serde_json::to_value(simulate::run(&request).unwrap().response).unwrap();
    let bowl = FormulaSurface::new("4 - x1^2 - x2^2 - x3^2").unwrap();
    let ball = BallGravity::new(bowl, 0.5, 1.0, Vector3::from(DEFAULT_GRAVITY)).unwrap();
    let trajectory = response["trajectory"].as_array().unwrap();
    let e = |p: &Value| ball.energy(&state_of(p).to_vector());
    let change = e(trajectory.last().unwrap()) - e(&trajectory[0]);
    // Work done by the torque: well above the drift of an unforced run.
    assert!(change.abs() > 1e-3, "{change:e}");
    let summary = &response["energy"];
    let reported = summary["final"].as_f64().unwrap() - summary["start"].as_f64().unwrap();
    // The same change, up to the rounding of two JSON round trips of the states.
    assert!(
        (reported - change).abs() < 1e-12,
        "{reported:e} vs {change:e}"
    );
    assert!(summary["max_change"].as_f64().unwrap() >= reported.abs());
}
