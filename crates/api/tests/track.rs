//! `track`: the applied controls of a run with control noise, integrated by `simulate`
//! on the plant's surface and radius from the reported start, reproduce the reported
//! states; a plan response is accepted as the reference unchanged; bad requests are
//! one-line errors naming the field and the value.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::{ApiError, Request, plan, simulate, track};
use serde_json::{Value, json};

/// A knife edge on the torus (2, 0.7): a circle of the model from the outer equator,
/// the plant started 0.054 along track and 0.1 rad off in heading.
fn knife_torus(controller: Value, extra: Value) -> Value {
    let (th, a) = (0.02f64, 0.1f64);
    let mut r = json!({
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 2.0, "minor_radius": 0.7},
        "start": {
            "x": [2.7 * th.cos(), 2.7 * th.sin(), 0.0],
            "heading": [-th.sin() * a.cos(), th.cos() * a.cos(), a.sin()]
        },
        "reference": {
            "start": {"x": [2.7, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]},
            "segments": [{"duration": 3.0, "controls": {"speed": 1.0, "turn_rate": 0.5}}]
        },
        "controller": controller,
        "control_period": 0.01,
        "reference_dt": 0.01
    });
    merge(&mut r, extra);
    r
}

/// A disk of radius 0.3 on the unit sphere rolling at constant rates; the plant's
/// radius is 0.303 and its sphere has radius 1.01.
fn disk_sphere(controller: Value, extra: Value) -> Value {
    let x = [0.0, 0.0, 1.0];
    let mut r = json!({
        "system": "rolling_disk",
        "surface": {"type": "sphere", "radius": 1.0},
        "disk_radius": 0.3,
        "plant": {"surface": {"type": "sphere", "radius": 1.01}, "disk_radius": 0.303},
        "start": {"x": [0.0, 0.0, 1.01], "heading": [1.0, 0.0, 0.0], "roll_rate": 3.0, "steer_rate": 0.5},
        "reference": {
            "start": {"x": x, "heading": [1.0, 0.0, 0.0], "roll_rate": 3.0, "steer_rate": 0.5},
            "segments": [{"duration": 3.0, "controls": {"roll_accel": 0.0, "steer_accel": 0.0}}]
        },
        "controller": controller,
        "control_period": 0.02,
        "reference_dt": 0.01
    });
    merge(&mut r, extra);
    r
}

fn merge(r: &mut Value, extra: Value) {
    if let (Some(r), Some(extra)) = (r.as_object_mut(), extra.as_object()) {
        r.extend(extra.clone());
    }
}

fn run(request: Value) -> Result<Value, ApiError> {
    let request = track::Request::from_value(request)?;
    let tracking = track::run(&request)?;
    Ok(serde_json::to_value(&tracking.response).unwrap())
}

fn vector(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(vector).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        Value::Object(map) => map.values().flat_map(vector).collect(),
        _ => Vec::new(),
    }
}

/// Integrates the reported segments with `simulate` from the reported start on the
/// plant (`surface`, `radius`) and compares every segment end with the reported states.
fn replays(request: &Value, response: &Value) {
    let plant = request.get("plant");
    let surface = plant
        .and_then(|p| p.get("surface"))
        .unwrap_or(&request["surface"]);
    let mut sim = json!({
        "system": request["system"],
        "surface": surface,
        "start": response["start"],
        "segments": response["segments"],
    });
    if request["system"] == "rolling_disk" {
        sim["disk_radius"] = plant
            .and_then(|p| p.get("disk_radius"))
            .unwrap_or(&request["disk_radius"])
            .clone();
    }
    let run = simulate::run(&Request::from_value(sim).unwrap()).unwrap();
    let replay = serde_json::to_value(&run.response).unwrap();
    let ends = replay["segment_ends"].as_array().unwrap();
    let states = response["states"].as_array().unwrap();
    assert!(ends.len() > 10, "a run of {} periods", ends.len());
    assert_eq!(ends.len() + 1, states.len());
    let worst = ends
        .iter()
        .zip(&states[1..])
        .map(|(a, b)| {
            vector(a)
                .iter()
                .zip(vector(b))
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    // The same integrator over the same segments (one call against one per period):
    // equal to the integrator's tolerance (1e-12), not to rounding.
    assert!(worst <= 1e-10, "replay differs by {worst:e}");
}

#[test]
fn noisy_controls_replay_through_simulate_on_the_plant() {
    let noise =
        json!({"disturbance": {"seed": 3, "control_relative": 0.01, "control_additive": 1e-3}});
    let knife = knife_torus(json!({"kind": "geometric"}), noise.clone());
    let out = run(knife.clone()).unwrap();
    replays(&knife, &out);
    let s = &out["summary"];
    assert!(s["final_error"].as_f64().unwrap() < 0.1 * s["initial_error"].as_f64().unwrap());
    let disk = disk_sphere(json!({"kind": "geometric"}), noise);
    let out = run(disk.clone()).unwrap();
    replays(&disk, &out);
    // The same seed, the same run; another seed, other controls.
    assert_eq!(run(disk.clone()).unwrap(), out);
    let mut other = disk;
    other["disturbance"]["seed"] = json!(4);
    assert_ne!(run(other).unwrap()["segments"], out["segments"]);
}

#[test]
fn lqr_tracks_and_reports_its_gramian() {
    let request = knife_torus(json!({"kind": "lqr"}), json!({}));
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let s = &out["summary"];
    let ratio = s["final_error"].as_f64().unwrap() / s["initial_error"].as_f64().unwrap();
    assert!(ratio < 0.05, "final / initial = {ratio:e}");
    assert_eq!(out["gramian_singular_values"].as_array().unwrap().len(), 3);
    assert_eq!(out["errors"][0].as_array().unwrap().len(), 3);
    assert_eq!(out["controller"], "lqr");
    // The open-loop replay under the same start does worse.
    let open = run(knife_torus(json!({"kind": "open_loop"}), json!({}))).unwrap();
    assert!(
        open["summary"]["final_error"].as_f64().unwrap()
            > 10.0 * s["final_error"].as_f64().unwrap()
    );
}

#[test]
fn a_plan_response_is_a_reference_unchanged() {
    let plan_request = plan::Request::from_value(json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        "goal": {"x": [1, 1, 0], "heading": [0, 1, 0]},
        "step_duration": 1.0
    }))
    .unwrap();
    let response = serde_json::to_value(plan::run(&plan_request).unwrap()).unwrap();
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0.01, -0.01, 0], "heading": [1, 0, 0]},
        "reference": response,
        "controller": {"kind": "lqr", "weights": {"state": [1, 1, 1], "control": [[0.05, 0], [0, 0.05]], "terminal": 10}},
        "control_period": 0.01,
        "reference_dt": 0.01
    });
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let s = &out["summary"];
    assert!(s["final_error"].as_f64().unwrap() < s["initial_error"].as_f64().unwrap());
}

fn rejected(request: Value, field: &str, needles: &[&str]) {
    let e = match run(request) {
        Err(e) => e,
        Ok(out) => panic!("expected an error at {field}, got {}", out["summary"]),
    };
    assert_eq!(e.field(), Some(field), "{e}");
    let line = e.one_line();
    for n in needles {
        assert!(line.contains(n), "{line:?} does not mention {n:?}");
    }
}

#[test]
fn bad_requests_name_the_field_and_the_value() {
    let geometric = || json!({"kind": "geometric"});
    let mut off = knife_torus(geometric(), json!({}));
    off["reference"]["start"]["heading"] = json!([0.0, 1.0, 0.1]);
    rejected(
        off,
        "reference.start.heading",
        &["[0, 1, 0.1]", "off the configuration manifold"],
    );
    let mut off = knife_torus(geometric(), json!({}));
    off["start"]["x"] = json!([2.8, 0.0, 0.0]);
    rejected(off, "start.x", &["[2.8, 0, 0]"]);
    rejected(
        knife_torus(
            json!({"kind": "lqr", "weights": {"control": [[1, 0], [0, -1]]}}),
            json!({}),
        ),
        "controller.weights.control",
        &["-1", "positive definite"],
    );
    rejected(
        knife_torus(
            json!({"kind": "lqr", "weights": {"state": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}}),
            json!({}),
        ),
        "controller.weights.state",
        &["symmetric"],
    );
    rejected(
        knife_torus(
            json!({"kind": "lqr", "weights": {"state": [1, 1]}}),
            json!({}),
        ),
        "controller.weights.state",
        &["3 x 3", "[1,1]"],
    );
    rejected(
        knife_torus(geometric(), json!({"control_period": 5.0})),
        "control_period",
        &["5", "longer than the horizon 3"],
    );
    rejected(
        knife_torus(geometric(), json!({"horizon": 4.0})),
        "horizon",
        &["4", "longer than the reference (3)"],
    );
    rejected(
        knife_torus(json!({"kind": "pid"}), json!({})),
        "controller.kind",
        &["pid", "lqr", "geometric", "open_loop"],
    );
    rejected(
        knife_torus(
            json!({"kind": "geometric", "gains": {"rate": 5}}),
            json!({}),
        ),
        "controller.gains.rate",
        &["rolling_disk and knife_edge_dynamic only"],
    );
    rejected(
        knife_torus(
            json!({"kind": "geometric", "gains": {"cross": -1}}),
            json!({}),
        ),
        "controller.gains.cross",
        &["-1"],
    );
    rejected(
        knife_torus(
            json!({"kind": "geometric", "gains": {"integral": -0.5}}),
            json!({}),
        ),
        "controller.gains.integral",
        &["-0.5"],
    );
    rejected(
        knife_torus(
            json!({"kind": "geometric", "gains": {"cross_integral": -2}}),
            json!({}),
        ),
        "controller.gains.cross_integral",
        &["-2"],
    );
    rejected(
        knife_torus(json!({"kind": "geometric", "speed": 1}), json!({})),
        "controller",
        &["unknown field `speed`"],
    );
    rejected(
        knife_torus(
            geometric(),
            json!({"disturbance": {"control_relative": -0.1}}),
        ),
        "disturbance.control_relative",
        &["-0.1"],
    );
    rejected(
        knife_torus(
            geometric(),
            json!({"disturbance": {"saturation": {"speed": 1, "turn_rate": 0}}}),
        ),
        "disturbance.saturation.turn_rate",
        &["0", "> 0"],
    );
    rejected(
        knife_torus(geometric(), json!({"plant": {"disk_radius": 0.3}})),
        "plant.disk_radius",
        &["rolling_disk only"],
    );
    rejected(
        knife_torus(geometric(), json!({"integrator": {"method": "exact"}})),
        "integrator.method",
        &["exact"],
    );
    rejected(
        knife_torus(geometric(), json!({"control_period": 1e-9})),
        "control_period",
        &["1e-9", "limit"],
    );
    rejected(
        knife_torus(geometric(), json!({"horizont": 1})),
        "request",
        &["horizont"],
    );
    let mut dynamic = knife_torus(geometric(), json!({}));
    dynamic["system"] = json!("rolling_sphere_dynamic");
    dynamic["ball_radius"] = json!(0.3);
    rejected(dynamic, "system", &["rolling_sphere_dynamic", "no tracker"]);
    // The knife edge at rest: the linearisation is not controllable (rank 2 of 3).
    let mut rest = knife_torus(json!({"kind": "lqr"}), json!({}));
    rest["reference"]["segments"][0]["controls"] = json!({"speed": 0.0, "turn_rate": 0.0});
    rejected(rest, "reference", &["rank 2", "dim Q = 3"]);
    let mut rest = knife_torus(geometric(), json!({}));
    rest["reference"]["segments"][0]["controls"] = json!({"speed": 0.0, "turn_rate": 0.3});
    rejected(rest, "controller.kind", &["geometric", "speed"]);
}

/// A knife edge on the plane from `(0.3, -0.2)` heading `(1, 0.4)` to the goal
/// `(1.2, 0.7)` heading `(0, 1)` by re-planning alone.
fn knife_replan(controller: Value, extra: Value) -> Value {
    let mut r = json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0.3, -0.2, 0.0], "heading": [0.9284766908852593, 0.3713906763541037, 0.0]},
        "goal": {"x": [1.2, 0.7, 0.0], "heading": [0.0, 1.0, 0.0]},
        "controller": controller,
        "control_period": 0.1,
        "horizon": 2.0
    });
    merge(&mut r, extra);
    r
}

#[test]
fn replanning_reaches_the_goal_within_ten_periods() {
    let request = knife_replan(json!({"kind": "replan", "periods_per_step": 3}), json!({}));
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let norms: Vec<f64> = out["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| vector(e).iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    assert!(norms[0] > 0.5, "a real maneuver: {}", norms[0]);
    // Three steps of three periods; the planner verifies to 1e-12, 1e-9 is the figure.
    assert!(norms[9..].iter().all(|&e| e < 1e-9), "{norms:?}");
    assert_eq!(out["controller"], "replan");
    assert_eq!(out["replans"], json!([0.0]));
    // The reference rests at the goal.
    assert_eq!(out["reference_states"][0], out["reference_states"][20]);
}

#[test]
fn replanning_after_a_tracked_plan_reaches_its_goal() {
    let goal = json!({"x": [1.2, 0.7, 0], "heading": [0, 1, 0]});
    let plan_request = plan::Request::from_value(json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        "goal": goal,
        "step_duration": 1.0
    }))
    .unwrap();
    let response = serde_json::to_value(plan::run(&plan_request).unwrap()).unwrap();
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0.006, -0.004, 0], "heading": [0.9999, 0.0141417821, 0]},
        "reference": response,
        "goal": goal,
        "controller": {
            "kind": "replan",
            "track": {"kind": "lqr", "weights": {"terminal": 100}}
        },
        "control_period": 0.01,
        "horizon": 4.5
    });
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let norm = |k: usize| {
        vector(&out["errors"][k])
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
    };
    // The LQR at the plan's end (t = 3): at most 1e-2 of the initial error.
    assert!(
        norm(300) < 1e-2 * norm(0),
        "{:e} of {:e}",
        norm(300),
        norm(0)
    );
    assert!(
        norm(300) > 1e-8,
        "the re-planner has work to do: {:e}",
        norm(300)
    );
    // One plan of three steps of ten periods (the default) from the measured state.
    assert_eq!(
        out["replans"].as_array().unwrap().len(),
        1,
        "{}",
        out["replans"]
    );
    assert!((out["replans"][0].as_f64().unwrap() - 3.0).abs() < 1e-9);
    assert!((330..=450).all(|k| norm(k) < 1e-9), "{:e}", norm(330));
    assert!(out["gramian_singular_values"].is_array());
}

#[test]
fn bad_replanning_requests_name_the_field_and_the_value() {
    let replan = || json!({"kind": "replan"});
    rejected(
        knife_torus(
            json!({"kind": "lqr"}),
            json!({"goal": {"x": [2.7, 0, 0], "heading": [0, 1, 0]}}),
        ),
        "goal",
        &["only the \"replan\" controller", "lqr"],
    );
    let mut no_goal = knife_replan(replan(), json!({}));
    no_goal.as_object_mut().unwrap().remove("goal");
    rejected(no_goal, "request", &["missing field `goal`"]);
    let mut no_horizon = knife_replan(replan(), json!({}));
    no_horizon.as_object_mut().unwrap().remove("horizon");
    rejected(no_horizon, "request", &["missing field `horizon`"]);
    let with_reference = knife_replan(
        replan(),
        json!({"reference": {"start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
            "segments": [{"duration": 1, "controls": {"speed": 1, "turn_rate": 0}}]}}),
    );
    rejected(with_reference, "reference", &["controller.track"]);
    rejected(
        knife_replan(
            json!({"kind": "replan", "track": {"kind": "lqr"}}),
            json!({}),
        ),
        "request",
        &["missing field `reference`"],
    );
    rejected(
        knife_replan(
            json!({"kind": "replan", "track": {"kind": "replan"}}),
            json!({}),
        ),
        "controller.track.kind",
        &["does not track"],
    );
    rejected(
        knife_replan(json!({"kind": "replan", "periods_per_step": 0}), json!({})),
        "controller.periods_per_step",
        &["0", "integer >= 1"],
    );
    rejected(
        knife_replan(json!({"kind": "replan", "hold_tolerance": -1}), json!({})),
        "controller.hold_tolerance",
        &["-1"],
    );
    rejected(
        knife_replan(json!({"kind": "replan", "every": 2}), json!({})),
        "controller",
        &["unknown field `every`"],
    );
    let mut off = knife_replan(replan(), json!({}));
    off["goal"]["heading"] = json!([0.0, 1.0, 0.5]);
    rejected(
        off,
        "goal.heading",
        &["[0, 1, 0.5]", "off the configuration manifold"],
    );
    let mut tracked = knife_torus(
        json!({"kind": "replan", "track": {"kind": "lqr", "weights": {"control": -1}}}),
        json!({"goal": {"x": [2.7, 0, 0], "heading": [0, 1, 0]}, "horizon": 4}),
    );
    rejected(tracked.clone(), "controller.track.weights.control", &["-1"]);
    tracked["controller"]["track"] = json!({"kind": "geometric", "gains": {"rate": 1}});
    rejected(
        tracked,
        "controller.track.gains.rate",
        &["rolling_disk and knife_edge_dynamic only"],
    );
    // The disk's steps have two phases: an odd number of periods per step is refused.
    let mut disk = disk_sphere(
        json!({"kind": "replan", "periods_per_step": 3}),
        json!({"goal": {"x": [0, 0, 1], "heading": [0, 1, 0], "roll_rate": 0, "steer_rate": 0},
               "horizon": 2}),
    );
    disk.as_object_mut().unwrap().remove("reference");
    rejected(disk, "controller.periods_per_step", &["3", "multiple"]);
}
