//! `track` for the rolling sphere: a loop tracked by LQR with control noise, whose
//! applied controls replay through `simulate` to the reported states; a plan response
//! (`{"axis", "rate"}` segments) as the reference; re-planning to a goal; and bad
//! requests as one-line errors naming the field and the value.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::{ApiError, Request, plan, simulate, track};
use serde_json::{Value, json};

/// A loop of the ball: `count` segments of `horizon / count`, rate 10 about a direction
/// turning at 2 rad/s (the control crate's `ball::loop_segments`).
fn loop_segments(horizon: f64, count: usize) -> Value {
    let h = horizon / count as f64;
    let segments: Vec<Value> = (0..count)
        .map(|k| {
            let a = 2.0 * (k as f64 + 0.5) * h;
            json!({"duration": h, "controls": {"omega1": -10.0 * a.sin(), "omega2": 10.0 * a.cos()}})
        })
        .collect();
    Value::Array(segments)
}

/// The ball of radius 0.3 on the unit sphere, the plant started 5e-3 off in contact
/// point and attitude.
fn ball_sphere(controller: Value, extra: Value) -> Value {
    let mut r = json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 1.0},
        "ball_radius": 0.3,
        "start": {"x": [0.005, -0.004, 0.999_979_499_789_870_7], "attitude": {"axis_angle": [0.004, -0.003, 0.002]}},
        "reference": {
            "start": {"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
            "segments": loop_segments(4.0, 80)
        },
        "controller": controller,
        "control_period": 0.01
    });
    if let (Some(r), Some(extra)) = (r.as_object_mut(), extra.as_object()) {
        r.extend(extra.clone());
    }
    r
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
/// plant and compares every segment end with the reported states.
fn replays(request: &Value, response: &Value) {
    let plant = request.get("plant");
    let sim = json!({
        "system": "rolling_sphere",
        "surface": plant.and_then(|p| p.get("surface")).unwrap_or(&request["surface"]),
        "ball_radius": plant.and_then(|p| p.get("ball_radius")).unwrap_or(&request["ball_radius"]),
        "start": response["start"],
        "segments": response["segments"],
    });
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
fn ball_lqr_with_control_noise_replays_through_simulate() {
    let request = ball_sphere(
        json!({"kind": "lqr"}),
        json!({"disturbance": {"seed": 2, "control_relative": 0.01}}),
    );
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let s = &out["summary"];
    let ratio = s["final_error"].as_f64().unwrap() / s["initial_error"].as_f64().unwrap();
    // 4 s of the loop at the default weights: the error falls by well over 10 (1 % noise).
    assert!(ratio < 0.1, "final / initial = {ratio:e}");
    assert_eq!(out["errors"][0].as_array().unwrap().len(), 6);
    assert_eq!(out["error_names"][5], "frame_angle");
    // The Gramian of the five tracked coordinates (the frame angle is a gauge).
    assert_eq!(out["gramian_singular_values"].as_array().unwrap().len(), 5);
    let open = run(ball_sphere(json!({"kind": "open_loop"}), json!({}))).unwrap();
    assert!(
        open["summary"]["final_error"].as_f64().unwrap()
            > 10.0 * s["final_error"].as_f64().unwrap()
    );
}

#[test]
fn a_ball_plan_response_is_a_reference_and_replanning_reaches_its_goal() {
    let goal = json!({"x": [0.4, 0.2, 0.0], "attitude": {"axis_angle": [0.0, 0.0, 0.5]}});
    let plan_request = plan::Request::from_value(json!({
        "system": "rolling_sphere",
        "surface": {"type": "plane"},
        "ball_radius": 0.3,
        "start": {"x": [0, 0, 0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "goal": goal,
        "step_duration": 0.1
    }))
    .unwrap();
    let response = serde_json::to_value(plan::run(&plan_request).unwrap()).unwrap();
    // LQR along the plan, then re-planning from its end to the goal.
    let request = json!({
        "system": "rolling_sphere",
        "surface": {"type": "plane"},
        "ball_radius": 0.3,
        "start": {"x": [0.005, -0.005, 0], "attitude": {"axis_angle": [0.004, 0.003, -0.002]}},
        "reference": response,
        "goal": goal,
        "controller": {"kind": "replan", "periods_per_step": 10, "track": {"kind": "lqr"}},
        "control_period": 0.01,
        "horizon": 2.2
    });
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let last = out["states"].as_array().unwrap().last().unwrap().clone();
    let gap = vector(&last["x"])
        .iter()
        .zip([0.4, 0.2, 0.0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-9, "contact point {gap:e} from the goal");
    assert!(!out["replans"].as_array().unwrap().is_empty());
}

/// The dissertation's 10-step plan on the unit sphere (steps of 0.2 s) as the reference
/// of the sampled-data LQR (`R = 1e-4 I`, `Q_f = 1000 I`), from a start about 1e-2 off:
/// the error at the plan's end is below 1e-2 of the initial one (the figure), and
/// the applied controls replay.
#[test]
fn the_sampled_lqr_tracks_a_ball_plan_on_the_sphere() {
    let on_sphere = |p: [f64; 3]| -> Vec<f64> {
        let n = p.iter().map(|v| v * v).sum::<f64>().sqrt();
        p.iter().map(|v| v / n).collect()
    };
    let start = json!({"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]});
    let plan_request = plan::Request::from_value(json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 1.0},
        "ball_radius": 0.3,
        "start": start,
        "goal": {"x": on_sphere([0.3, 0.2, 0.9]), "attitude": {"axis_angle": [0.3, -0.2, 0.4]}},
        "step_duration": 0.2
    }))
    .unwrap();
    let response = serde_json::to_value(plan::run(&plan_request).unwrap()).unwrap();
    let x = on_sphere([0.006, -0.005, 1.0]);
    let request = json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 1.0},
        "ball_radius": 0.3,
        "start": {"x": x, "attitude": {"axis_angle": [0.004, 0.003, -0.005]}},
        "reference": response,
        "controller": {
            "kind": "lqr",
            "design": "sampled",
            "weights": {"control": 1e-4, "terminal": 1000}
        },
        "control_period": 0.01
    });
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let s = &out["summary"];
    let ratio = s["final_error"].as_f64().unwrap() / s["initial_error"].as_f64().unwrap();
    assert!(ratio <= 1e-2, "final / initial = {ratio:e}");
}

fn rejected(request: Value, field: &str, needles: &[&str]) {
    let e = match run(request) {
        Err(e) => e,
        Ok(out) => panic!("expected an error at {field}, got {}", out["summary"]),
    };
    assert_eq!(e.field(), Some(field), "{e}");
    let line = e.one_line();
    assert!(!line.contains('\n'));
    for n in needles {
        assert!(line.contains(n), "{line:?} does not mention {n:?}");
    }
}

#[test]
fn bad_ball_requests_name_the_field_and_the_value() {
    let lqr = json!({"kind": "lqr"});
    rejected(
        ball_sphere(json!({"kind": "geometric"}), json!({})),
        "controller.kind",
        &["geometric", "rolling_sphere"],
    );
    rejected(
        ball_sphere(
            json!({"kind": "replan", "track": {"kind": "geometric"}}),
            json!({"goal": {"x": [0, 0, 1], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "horizon": 4.0}),
        ),
        "controller.track.kind",
        &["geometric"],
    );
    let mut missing = ball_sphere(lqr.clone(), json!({}));
    missing.as_object_mut().unwrap().remove("ball_radius");
    rejected(missing, "ball_radius", &["ball_radius"]);
    rejected(
        ball_sphere(lqr.clone(), json!({"plant": {"disk_radius": 0.3}})),
        "plant.disk_radius",
        &["0.3", "rolling_disk"],
    );
    rejected(
        ball_sphere(lqr.clone(), json!({"plant": {"ball_radius": -1}})),
        "plant.ball_radius",
        &["-1"],
    );
    rejected(
        ball_sphere(
            json!({"kind": "lqr", "weights": {"state": [1, 1, 1, 1, 1, 1]}}),
            json!({}),
        ),
        "controller.weights.state",
        &["5 diagonal entries"],
    );
    rejected(
        ball_sphere(
            json!({"kind": "lqr", "weights": {"control": -1}}),
            json!({}),
        ),
        "controller.weights.control",
        &["positive definite"],
    );
    rejected(
        ball_sphere(json!({"kind": "lqr", "design": "discrete"}), json!({})),
        "controller.design",
        &["discrete", "sampled"],
    );
    rejected(
        ball_sphere(
            lqr.clone(),
            json!({"disturbance": {"saturation": {"axis": [1, 0, 0], "rate": 1}}}),
        ),
        "disturbance.saturation",
        &["omega1"],
    );
    rejected(
        ball_sphere(
            lqr.clone(),
            json!({"disturbance": {"saturation": {"omega1": 0, "omega2": 1}}}),
        ),
        "disturbance.saturation.omega1",
        &["0"],
    );
    rejected(
        ball_sphere(
            lqr.clone(),
            json!({"integrator": {"method": "rkmk4", "dt": 0.01}}),
        ),
        "integrator.method",
        &["rkmk4"],
    );
    rejected(
        ball_sphere(
            lqr.clone(),
            json!({"start": {"x": [0, 0, 1.2], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}),
        ),
        "start.x",
        &["1.2", "off the configuration manifold", "projected onto Q"],
    );
    // At rest along the whole reference: not trackable, with the Gramian's rank.
    let mut rest = ball_sphere(lqr, json!({}));
    rest["reference"]["segments"] =
        json!([{"duration": 1.0, "controls": {"omega1": 0, "omega2": 0}}]);
    rejected(rest, "reference", &["rank 2", "dim Q = 5"]);
}

/// The goal of [`sphere_plan`]: a contact point and an attitude on the unit sphere.
fn sphere_goal() -> Value {
    let p = [0.3f64, 0.2, 0.9];
    let n = p.iter().map(|v| v * v).sum::<f64>().sqrt();
    json!({"x": p.map(|v| v / n), "attitude": {"axis_angle": [0.3, -0.2, 0.4]}})
}

/// The sphere's 10-step plan (steps of 0.2 s) from the identity at the north pole to
/// [`sphere_goal`], as a `plan` response.
fn sphere_plan() -> Value {
    let plan_request = plan::Request::from_value(json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 1.0},
        "ball_radius": 0.3,
        "start": {"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "goal": sphere_goal(),
        "step_duration": 0.2
    }))
    .unwrap();
    serde_json::to_value(plan::run(&plan_request).unwrap()).unwrap()
}

/// The plan tracked by a ball 1 % larger than the model (0.303) under 1 % control noise:
/// with `estimate_radius` the LQR ends closer to the plan's end than without (measured
/// 2.3 to 4.2 times in `chaplygin-control`'s tests), the applied controls replay on the
/// plant; with re-planning after the plan and no noise, the goal is reached to 1e-9
/// (the re-planner plans for the estimated radius).
#[test]
fn the_estimated_radius_tracks_a_larger_ball() {
    let request = |controller: Value, extra: Value| {
        let mut r = json!({
            "system": "rolling_sphere",
            "surface": {"type": "sphere", "radius": 1.0},
            "ball_radius": 0.3,
            "plant": {"ball_radius": 0.303},
            "start": {"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
            "reference": sphere_plan(),
            "controller": controller,
            "control_period": 0.01
        });
        if let (Some(r), Some(extra)) = (r.as_object_mut(), extra.as_object()) {
            r.extend(extra.clone());
        }
        r
    };
    let weights = json!({"control": 1e-4, "terminal": 1000});
    let noise = json!({"disturbance": {"seed": 1, "control_relative": 0.01}});
    let estimated = request(
        json!({"kind": "lqr", "weights": weights, "estimate_radius": {"window": 0.2}}),
        noise.clone(),
    );
    let out = run(estimated.clone()).unwrap();
    replays(&estimated, &out);
    let plain = run(request(
        json!({"kind": "lqr", "weights": weights, "design": "sampled"}),
        noise,
    ))
    .unwrap();
    let (with, without) = (
        out["summary"]["final_error"].as_f64().unwrap(),
        plain["summary"]["final_error"].as_f64().unwrap(),
    );
    assert!(
        with < without / 2.0,
        "estimated {with:e}, plain {without:e}"
    );
    let replanned = request(
        json!({"kind": "replan", "periods_per_step": 5, "track":
            {"kind": "lqr", "weights": weights, "estimate_radius": {"window": 0.2}}}),
        json!({"goal": sphere_goal(), "horizon": 2.6}),
    );
    let out = run(replanned.clone()).unwrap();
    replays(&replanned, &out);
    let last = out["errors"].as_array().unwrap().last().unwrap();
    let tracked = vector(last)[..5].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(tracked < 1e-9, "goal error {tracked:e}");
    assert!(!out["replans"].as_array().unwrap().is_empty());
}

#[test]
fn bad_radius_estimates_name_the_field_and_the_value() {
    let estimate = |e: Value| json!({"kind": "lqr", "estimate_radius": e});
    let plan_reference = |controller: Value| {
        let mut r = ball_sphere(controller, json!({}));
        r["reference"] = sphere_plan();
        r
    };
    rejected(
        plan_reference(estimate(json!({"window": 0}))),
        "controller.estimate_radius.window",
        &["0"],
    );
    rejected(
        plan_reference(estimate(json!({"window": 5}))),
        "controller.estimate_radius.window",
        &["5", "duration"],
    );
    rejected(
        plan_reference(estimate(json!({"window": 0.2, "period": 1}))),
        "controller.estimate_radius",
        &["period"],
    );
    rejected(
        plan_reference(
            json!({"kind": "lqr", "design": "continuous", "estimate_radius": {"window": 0.2}}),
        ),
        "controller.design",
        &["continuous", "sampled"],
    );
    // The reference rests through the window: the measured motion carries no radius.
    let mut rest = plan_reference(estimate(json!({"window": 0.2})));
    rest["start"] = json!({"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]});
    let mut segments = vec![json!({"duration": 0.3, "controls": {"omega1": 0, "omega2": 0}})];
    segments.extend(loop_segments(2.0, 40).as_array().unwrap().iter().cloned());
    rest["reference"] = json!({
        "start": {"x": [0.0, 0.0, 1.0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "segments": segments
    });
    rejected(
        rest,
        "controller.estimate_radius",
        &["ball_radius", "motion"],
    );
    let knife = json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        "reference": {"start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
            "segments": [{"duration": 1.0, "controls": {"speed": 1, "turn_rate": 0.5}}]},
        "controller": estimate(json!({"window": 0.2})),
        "control_period": 0.01
    });
    rejected(
        knife,
        "controller.estimate_radius",
        &["rolling_sphere", "knife_edge"],
    );
}
