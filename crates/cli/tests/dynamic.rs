//! The dynamic models through the binary: `plan` of the knife edge and the rolling sphere
//! with dynamic extension (the shipped examples) reaches the goal at rest and its
//! `--simulate-request` runs unchanged in `simulate` to the same goal; `simulate` of the
//! three new systems (the shipped examples, a closed form of the knife edge at constant
//! acceleration, the ball under gravity keeping its velocity on a plane); `--plot` draws
//! them; every bad input is one line naming the field and the value.

#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic
)]
mod common;
use common::{assert_rejected, chaplygin, example, example_text, simulate_ok, vec_of};
use serde_json::{Value, json};

fn plan_ok(request: &str, extra: &[&str]) -> Value {
    let mut args = vec!["plan", "-"];
    args.extend(extra);
    let run = chaplygin(&args, request);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    common::parse_response(&run.stdout)
}

fn plan_rejected(request: &str, needles: &[&str]) {
    let run = chaplygin(&["plan", "-"], request);
    assert_eq!(run.code, 1, "stdout: {} stderr: {}", run.stdout, run.stderr);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    for needle in needles {
        assert!(
            run.stderr.contains(needle),
            "{:?} lacks {needle:?}",
            run.stderr
        );
    }
}

fn distance(a: &Value, b: &Value) -> f64 {
    vec_of(a)
        .iter()
        .zip(vec_of(b))
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn dynamic_plans_reach_the_goal_and_replay_in_simulate() {
    for (name, rates) in [
        ("plan_knife_edge_dynamic.json", ["speed", "turn_rate"]),
        ("plan_rolling_sphere_dynamic.json", ["omega1", "omega2"]),
    ] {
        let text = example_text(name);
        let out = plan_ok(&text, &[]);
        // The plan's verification (closed forms on the plane): 1e-9, the goal bound.
        assert!(out["error"]["position"].as_f64().unwrap() < 1e-9, "{name}");
        assert!(out["error"]["rest"].as_f64().unwrap() < 1e-9, "{name}");
        for rate in rates {
            assert_eq!(out["start"][rate], json!(0.0), "{name}");
            assert_eq!(out["goal"][rate], json!(0.0), "{name}");
        }
        // `plan --simulate-request | simulate -` integrates the plan (DOP853).
        let replay = plan_ok(&text, &["--simulate-request"]);
        assert_eq!(replay["system"], out_system(&text));
        let run = simulate_ok(&replay.to_string());
        let gap = distance(&run["final"]["x"], &out["goal"]["x"]);
        assert!(gap < 1e-9, "{name}: {gap:e}");
        for rate in rates {
            let r = run["final"][rate].as_f64().unwrap();
            assert!(r.abs() < 1e-9, "{name}: {rate} = {r:e}");
        }
    }
}

fn out_system(text: &str) -> Value {
    serde_json::from_str::<Value>(text).unwrap()["system"].clone()
}

#[test]
fn the_new_simulate_examples_run() {
    for (name, fields) in [
        (
            "knife_edge_dynamic_sphere.json",
            &["heading", "speed", "turn_rate", "x"][..],
        ),
        (
            "rolling_sphere_dynamic_plane.json",
            &["attitude", "frame", "omega1", "omega2", "x"][..],
        ),
        (
            "ball_gravity_bowl.json",
            &["angular_velocity", "attitude", "x"][..],
        ),
    ] {
        let run = simulate_ok(&example_text(name));
        // (serde_json's maps are sorted.)
        let keys: Vec<&str> = run["final"]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        assert_eq!(keys, fields, "{name}");
        // Its final state starts a run of its own (the response's state is a start).
        let mut again: Value = serde_json::from_str(&example_text(name)).unwrap();
        again["start"] = run["final"].clone();
        simulate_ok(&again.to_string());
    }
}

#[test]
fn the_knife_edge_at_constant_acceleration_follows_the_closed_form() {
    // From rest on the plane, V' = a for T: x = a T^2 / 2 along the heading, V = a T.
    let (a, t) = (0.8, 2.5);
    for method in ["dop853", "exact"] {
        let request = json!({
            "system": "knife_edge_dynamic",
            "surface": {"type": "plane"},
            "start": {"x": [1.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "speed": 0.0, "turn_rate": 0.0},
            "segments": [{"duration": t, "controls": {"accel": a, "turn_accel": 0.0}}],
            "integrator": {"method": method}
        });
        let run = simulate_ok(&request.to_string());
        let x = vec_of(&run["final"]["x"]);
        // DOP853 at 1e-12 on a quadratic; the closed form to rounding.
        assert!((x[1] - 0.5 * a * t * t).abs() < 1e-11, "{method}: {x:?}");
        assert!((x[0] - 1.0).abs() < 1e-12 && x[2].abs() < 1e-12, "{method}");
        let v = run["final"]["speed"].as_f64().unwrap();
        assert!((v - a * t).abs() < 1e-12, "{method}: {v}");
    }
}

#[test]
fn on_a_plane_the_ball_under_gravity_keeps_its_velocity() {
    let request = json!({
        "system": "ball_gravity",
        "surface": {"type": "plane"},
        "ball_radius": 0.5,
        "gravity": [0.0, 0.0, -3.0],
        "mass": 2.0,
        "start": {"x": [0.0, 0.0, 0.0], "attitude": {"axis_angle": [0.0, 0.0, 0.0]}, "velocity": [0.6, -0.8, 0.0], "spin": 1.0},
        "segments": [{"duration": 5.0}]
    });
    let run = simulate_ok(&request.to_string());
    let x = vec_of(&run["final"]["x"]);
    // Omega is constant (zero derivative): the contact point moves at the start velocity.
    assert!(
        (x[0] - 3.0).abs() < 1e-10 && (x[1] + 4.0).abs() < 1e-10,
        "{x:?}"
    );
    // Omega = S(n) v / r + spin n = (1.6, 1.2, 1).
    let w = vec_of(&run["final"]["angular_velocity"]);
    for (got, want) in w.iter().zip([1.6, 1.2, 1.0]) {
        assert!((got - want).abs() < 1e-12, "{w:?}");
    }
}

#[test]
fn plots_of_the_new_systems_are_drawn() {
    let dir = std::env::temp_dir().join(format!("chaplygin-dynamic-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = |stem: &str| dir.join(format!("{stem}.svg")).display().to_string();
    for name in [
        "knife_edge_dynamic_sphere.json",
        "rolling_sphere_dynamic_plane.json",
        "ball_gravity_bowl.json",
    ] {
        let path = svg(name);
        let file = example(name).display().to_string();
        let run = chaplygin(&["simulate", &file, "--plot", &path], "");
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("<svg") || text.starts_with("<?xml"),
            "{name}"
        );
    }
    let path = svg("plan_knife_edge_dynamic");
    let file = example("plan_knife_edge_dynamic.json")
        .display()
        .to_string();
    let run = chaplygin(&["plan", &file, "--plot", &path], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    std::fs::remove_dir_all(&dir).ok();
}

fn knife_plan(edit: impl FnOnce(&mut Value)) -> String {
    let mut r: Value = serde_json::from_str(&example_text("plan_knife_edge_dynamic.json")).unwrap();
    edit(&mut r);
    r.to_string()
}

#[test]
fn bad_plan_requests_are_refused_naming_the_field() {
    for bad in [json!(0.0), json!(-1.5), json!("fast"), json!(null)] {
        let text = knife_plan(|r| r["options"]["max_accel"] = bad.clone());
        plan_rejected(&text, &["options.max_accel"]);
    }
    plan_rejected(
        &knife_plan(|r| r["options"]["max_accel"] = json!(0)),
        &["options.max_accel: 0 must be > 0"],
    );
    plan_rejected(
        &knife_plan(|r| {
            r["options"].as_object_mut().unwrap().remove("max_accel");
        }),
        &["options.max_accel: missing (required for knife_edge_dynamic"],
    );
    plan_rejected(
        &knife_plan(|r| {
            r["start"].as_object_mut().unwrap().remove("speed");
        }),
        &["start: missing field `speed`"],
    );
    plan_rejected(
        &knife_plan(|r| r["goal"]["turn_rate"] = json!(0.25)),
        &["goal.turn_rate", "0.25", "rest to rest"],
    );
    plan_rejected(
        &knife_plan(|r| r["start"]["x"] = json!([2.0, 2.0, 0.001])),
        &[
            "start.x: [2, 2, 0.001] is off the configuration manifold",
            "projected onto Q it is {\"x\":[2.0,2.0,0.0],\"heading\":[0.0,1.0,0.0],\"speed\":0.0,\"turn_rate\":0.0}",
            "\"options\": {\"project_onto_manifold\": true} starts there",
        ],
    );
    plan_rejected(
        &knife_plan(|r| r["start"]["spin"] = json!(1.0)),
        &["start: unknown field `spin`"],
    );
    plan_rejected(
        &knife_plan(|r| r["system"] = json!("knife_edge")),
        &["unknown field `speed`, expected `x` or `heading`"],
    );
    // The kinematic knife edge has no acceleration bound.
    let kinematic = json!({
        "system": "knife_edge", "surface": {"type": "plane"},
        "start": {"x": [2, 2, 0], "heading": [0, 1, 0]}, "goal": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        "step_duration": 2, "options": {"max_accel": 1}
    });
    plan_rejected(
        &kinematic.to_string(),
        &["options.max_accel: 1 given, but it applies to"],
    );
    let gravity = json!({"system": "ball_gravity", "surface": {"type": "plane"}, "ball_radius": 1});
    plan_rejected(
        &gravity.to_string(),
        &["system: \"ball_gravity\" has no planner"],
    );
    // The ball with dynamic extension: off-Q attitude, with its projection.
    let mut ball: Value =
        serde_json::from_str(&example_text("plan_rolling_sphere_dynamic.json")).unwrap();
    ball["goal"]["attitude"] = json!([[1, 0, 0], [0, 1, 0], [0, 0, 1.01]]);
    plan_rejected(
        &ball.to_string(),
        &[
            "goal.attitude",
            "off the configuration manifold",
            "\"omega1\":0.0,\"omega2\":0.0",
            "project_onto_manifold",
        ],
    );
}

fn gravity_request(edit: impl FnOnce(&mut Value)) -> String {
    let mut r = json!({
        "system": "ball_gravity",
        "surface": {"type": "plane"},
        "ball_radius": 0.5,
        "start": {"x": [0, 0, 0], "attitude": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "velocity": [1, 0, 0]},
        "segments": [{"duration": 1}]
    });
    edit(&mut r);
    r.to_string()
}

#[test]
fn bad_simulate_requests_are_refused_naming_the_field() {
    let knife = |edit: &dyn Fn(&mut Value)| {
        let mut r: Value =
            serde_json::from_str(&example_text("knife_edge_dynamic_sphere.json")).unwrap();
        edit(&mut r);
        r.to_string()
    };
    assert_rejected(
        &knife(&|r| {
            r["start"].as_object_mut().unwrap().remove("speed");
        }),
        &["start: missing field `speed`"],
    );
    assert_rejected(
        &knife(&|r| r["segments"][1]["controls"] = json!({"speed": 1, "turn_rate": 0})),
        &["segments[1].controls: unknown field `speed`", "accel"],
    );
    assert_rejected(
        &knife(&|r| r["start"]["x"] = json!([0.0, 0.0, 2.1])),
        &[
            "start.x: [0, 0, 2.1] is off the configuration manifold",
            "projected onto Q it is",
            "\"project_start\": true starts there",
        ],
    );
    assert_rejected(
        &knife(&|r| r["start"]["speed"] = json!("1")),
        &["start.speed: expected a finite number, got \"1\""],
    );
    assert_rejected(
        &knife(&|r| r["integrator"] = json!({"method": "rkmk4"})),
        &[
            "integrator.method",
            "rolling_sphere only, not knife_edge_dynamic",
        ],
    );
    assert_rejected(
        &gravity_request(|r| r["start"]["velocity"] = json!([1, 0, 0.5])),
        &[
            "start.velocity: [1, 0, 0.5] is not tangent",
            "projected onto T_x M it is [1, 0, 0]",
            "\"project_start\": true starts there",
        ],
    );
    assert_rejected(
        &gravity_request(|r| r["start"]["velosity"] = json!([1, 0, 0])),
        &["start: unknown field `velosity`"],
    );
    assert_rejected(
        &gravity_request(|r| {
            r["start"].as_object_mut().unwrap().remove("velocity");
            r["start"]["spin"] = json!(1);
        }),
        &["start: `spin` given without `velocity`"],
    );
    assert_rejected(
        &gravity_request(|r| r["start"]["attitude"] = json!({"quaternion_wxyz": [0, 0, 0, 0]})),
        &["start.attitude", "not a rotation"],
    );
    assert_rejected(
        &gravity_request(|r| r["mass"] = json!(-1)),
        &["mass: -1 must be > 0"],
    );
    assert_rejected(
        &gravity_request(|r| r["gravity"] = json!([0, 0])),
        &["gravity"],
    );
    assert_rejected(
        &gravity_request(|r| r["segments"][0]["controls"] = json!({"torque1": 1, "torque2": 0})),
        &["segments[0].controls: missing field `torque3`"],
    );
    assert_rejected(
        &gravity_request(|r| r["integrator"] = json!({"method": "exact"})),
        &["integrator.method: \"exact\": ball_gravity has no closed-form flow"],
    );
    assert_rejected(
        &gravity_request(|r| {
            r.as_object_mut().unwrap().remove("ball_radius");
        }),
        &["ball_radius: missing (required for ball_gravity)"],
    );
    let knife_with_gravity = json!({
        "system": "knife_edge", "surface": {"type": "plane"}, "gravity": [0, 0, -1],
        "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
        "segments": [{"duration": 1, "controls": {"speed": 1, "turn_rate": 0}}]
    });
    assert_rejected(
        &knife_with_gravity.to_string(),
        &["gravity: [0,0,-1] given, but it applies to ball_gravity only, not knife_edge"],
    );
    // Projected, the same velocity starts (on T_x M).
    let run = simulate_ok(&gravity_request(|r| {
        r["start"]["velocity"] = json!([1, 0, 0.5]);
        r["project_start"] = json!(true);
    }));
    let x = vec_of(&run["final"]["x"]);
    assert!((x[0] - 1.0).abs() < 1e-12 && x[2].abs() < 1e-12, "{x:?}");
}

#[test]
fn the_new_systems_have_no_tracker() {
    let mut r: Value = serde_json::from_str(&example_text("track_knife_edge_torus.json")).unwrap();
    r["system"] = json!("rolling_sphere_dynamic");
    r["ball_radius"] = json!(0.3);
    let run = chaplygin(&["track", "-"], &r.to_string());
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("system: \"rolling_sphere_dynamic\" has no tracker yet"),
        "{}",
        run.stderr
    );
}
