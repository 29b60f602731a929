//! End-to-end runs of `chaplygin plan` (the real binary): every shipped plan example
//! (the thesis's worked examples) plans and reaches its goal; the plan's segments, fed
//! to `chaplygin simulate` unchanged from the plan's start, end at the goal; and every
//! class of bad request is refused with one line naming the field.

// Helpers outside `#[test]` functions are test code too: failing loudly is their job.
#![allow(clippy::indexing_slicing, clippy::expect_used, clippy::panic)]
mod common;
use common::{chaplygin, example, example_text, simulate, vec_of};
use serde_json::{Value, json};
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};

/// Every shipped plan example, with its number of segments.
const EXAMPLES: [(&str, usize); 8] = [
    ("plan_knife_edge_plane.json", 3),       // Example 3.4.2
    ("plan_knife_edge_sphere.json", 3),      // Example 3.5.3
    ("plan_knife_edge_hyperboloid.json", 7), // Example 3.6.2 (printed x0, projected)
    ("plan_knife_edge_torus.json", 7),       // Example 3.7.2
    ("plan_rolling_disk_plane.json", 6),     // Example 4.4.3
    ("plan_rolling_disk_sphere.json", 6),    // Example 4.5.3
    ("plan_rolling_sphere_plane.json", 10),  // Example 5.3.2
    ("plan_rolling_sphere_sphere.json", 10), // Example 5.4.2
];

/// The heading of Example 3.7.2 as printed (four digits: unit only to 1e-5).
#[allow(clippy::approx_constant)] // the printed digits, on purpose
const PRINTED_TORUS_HEADING: [f64; 3] = [0.7071, -0.7071, 0.0];

/// The goal tolerance of issue 4: the plan, integrated, reaches the goal to 1e-9.
const GOAL_TOL: f64 = 1e-9;

/// Fails if a JSON value holds a `null` anywhere (a NaN or an infinity prints as one).
fn assert_no_null(value: &Value, path: &str) {
    match value {
        Value::Null => panic!("null at {path}"),
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                assert_no_null(v, &format!("{path}[{i}]"));
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                assert_no_null(v, &format!("{path}.{k}"));
            }
        }
        _ => {}
    }
}

/// `chaplygin plan -` with `request` on standard input: exit 0, nothing on standard
/// error, JSON without null.
fn plan_ok(request: &str) -> Value {
    let run = chaplygin(&["plan", "-"], request);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    let value: Value = serde_json::from_str(&run.stdout).expect("the response is JSON");
    assert_no_null(&value, "response");
    value
}

/// Asserts a bad request: exit 1, nothing on standard output, one line on standard
/// error starting with `error: FIELD:` and holding every one of `needles`.
fn assert_refused(request: &Value, field: &str, needles: &[&str]) {
    let run = chaplygin(&["plan", "-"], &request.to_string());
    assert_eq!(run.code, 1, "stdout: {} stderr: {}", run.stdout, run.stderr);
    assert!(run.stdout.is_empty(), "stdout: {}", run.stdout);
    assert_eq!(run.stderr.lines().count(), 1, "stderr: {:?}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "stderr: {}", run.stderr);
    assert!(!run.stderr.contains("NaN"), "stderr: {}", run.stderr);
    let prefix = format!("error: {field}: ");
    assert!(
        run.stderr.starts_with(&prefix),
        "stderr {:?} does not start with {prefix:?}",
        run.stderr
    );
    for needle in needles {
        assert!(
            run.stderr.contains(needle),
            "stderr {:?} does not mention {needle:?}",
            run.stderr
        );
    }
}

fn request_of(name: &str) -> Value {
    serde_json::from_str(&example_text(name)).expect("example is JSON")
}

/// `request` with `key` set to `value` (or removed for `Value::Null`).
fn with(mut request: Value, key: &str, value: Value) -> Value {
    let map = request.as_object_mut().expect("object");
    if value.is_null() {
        map.remove(key);
    } else {
        map.insert(key.to_owned(), value);
    }
    request
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn rows_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("rows")
        .iter()
        .flat_map(vec_of)
        .collect()
}

/// The largest difference between two states in the same format: `x`, `heading` or
/// `attitude` (entries of R), and the disk's rates. The ball's frame is left out: the
/// goal's frame is not a goal (docs/planners.md).
fn state_distance(a: &Value, b: &Value) -> f64 {
    let mut d = max_abs_diff(&vec_of(&a["x"]), &vec_of(&b["x"]));
    if a.get("heading").is_some() {
        d = d.max(max_abs_diff(&vec_of(&a["heading"]), &vec_of(&b["heading"])));
    }
    if a.get("attitude").is_some() {
        d = d.max(max_abs_diff(
            &rows_of(&a["attitude"]),
            &rows_of(&b["attitude"]),
        ));
    }
    for rate in ["roll_rate", "steer_rate"] {
        if let (Some(x), Some(y)) = (a.get(rate), b.get(rate)) {
            d = d.max((x.as_f64().expect("rate") - y.as_f64().expect("rate")).abs());
        }
    }
    d
}

fn error_max(error: &Value) -> f64 {
    error
        .as_object()
        .expect("error object")
        .values()
        .map(|v| v.as_f64().expect("number"))
        .fold(0.0, f64::max)
}

#[test]
fn every_example_plans_to_its_goal() {
    for (name, segments) in EXAMPLES {
        let run = chaplygin(&["plan", example(name).to_str().expect("utf-8 path")], "");
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let plan: Value = serde_json::from_str(&run.stdout).expect("JSON");
        assert_no_null(&plan, name);
        assert_eq!(
            plan["segments"].as_array().map(Vec::len),
            Some(segments),
            "{name}"
        );
        assert_eq!(
            plan["waypoints"].as_array().map(Vec::len),
            Some(segments),
            "{name}"
        );
        let error = &plan["error"];
        assert!(error["position"].is_number(), "{name}: {error}");
        assert!(error_max(error) < GOAL_TOL, "{name}: {error}");
        // "final" (integrated) against "goal" (after projection): the same error, checked
        // here from the printed numbers. 1e-9: the goal tolerance; the printed error is
        // far below it (at most 5e-12 in these examples).
        assert!(
            state_distance(&plan["final"], &plan["goal"]) < GOAL_TOL,
            "{name}"
        );
        for segment in plan["segments"].as_array().expect("segments") {
            assert!(segment["label"].is_string(), "{name}: {segment}");
            assert!(segment["duration"].as_f64().expect("duration") >= 0.0);
        }
    }
}

#[test]
fn example_controls_as_in_the_thesis() {
    // 3.4.2: 3 pi/8, sqrt 2, 3 pi/8 (printed 1.178, 1.414, 1.178); ulp-level tolerance
    // (each is one atan2 or one norm over 2 s).
    let p = plan_ok(&example_text("plan_knife_edge_plane.json"));
    let c = |i: usize, k: &str| p["segments"][i]["controls"][k].as_f64().expect("control");
    assert!((c(0, "turn_rate") - 3.0 * PI / 8.0).abs() < 1e-15);
    assert!((c(1, "speed") - SQRT_2).abs() < 1e-15);
    assert!((c(2, "turn_rate") - 3.0 * PI / 8.0).abs() < 1e-15);
    assert_eq!(c(0, "speed"), 0.0);
    // 3.7.2: meridian quarter circles r pi/2 = pi in 2 s; the outer equator from
    // u0 = atan2(4, -3) to 0, (R + r) u0 over 2 s.
    let p = plan_ok(&example_text("plan_knife_edge_torus.json"));
    let v = |i: usize| {
        p["segments"][i]["controls"]["speed"]
            .as_f64()
            .expect("speed")
    };
    assert!((v(1) - PI / 2.0).abs() < 1e-14);
    assert!((v(3).abs() - 7.0 * 4f64.atan2(-3.0) / 2.0).abs() < 1e-13);
    // 4.4.3: omega_s1 = atan2(-1, 2), omega_r* = 2 sqrt(125) / (T r) = 55.90.
    let p = plan_ok(&example_text("plan_rolling_disk_plane.json"));
    let u = |i: usize, k: &str| p["segments"][i]["controls"][k].as_f64().expect("control");
    assert!((u(0, "steer_accel") - (-1f64).atan2(2.0)).abs() < 1e-14);
    assert!((u(2, "roll_accel") - 2.0 * 125f64.sqrt() / 0.4).abs() < 1e-12);
    assert_eq!(p["error"]["rest"].as_f64(), Some(0.0));
    // 5.4.2: one slip turn, the holonomy-corrected twist 1.16302 (docs/planners.md; five
    // digits as recorded there).
    let p = plan_ok(&example_text("plan_rolling_sphere_sphere.json"));
    assert_eq!(p["info"]["slip_turns"].as_u64(), Some(1));
    let phi = p["info"]["twist_angle"].as_f64().expect("twist angle");
    assert!((phi - 1.16302).abs() < 5e-6, "{phi}");
    for segment in p["segments"].as_array().expect("segments") {
        let keys: Vec<&String> = segment["controls"]
            .as_object()
            .expect("controls")
            .keys()
            .collect();
        assert_eq!(keys, ["axis", "rate"]);
    }
    // 3.6.2 as printed is 2e-4 off the hyperboloid: the example asks for projection, and
    // both distances are reported.
    let p = plan_ok(&example_text("plan_knife_edge_hyperboloid.json"));
    let flags: Vec<&str> = p["flags"]
        .as_array()
        .expect("flags")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert_eq!(flags.len(), 2, "{flags:?}");
    assert!(flags[0].starts_with("start projected") && flags[1].starts_with("goal projected"));
    assert_eq!(p["info"]["ruling_family"].as_u64(), Some(1));
}

/// The plan's segments, unchanged (labels included), with the plan's start, as a
/// `simulate` request.
fn simulate_request(request: &Value, plan: &Value, integrator: Option<Value>) -> Value {
    let mut sim = json!({
        "system": request["system"],
        "surface": request["surface"],
        "start": plan["start"],
        "segments": plan["segments"],
    });
    for radius in ["disk_radius", "ball_radius"] {
        if let Some(r) = request.get(radius) {
            sim[radius] = r.clone();
        }
    }
    if let Some(i) = integrator {
        sim["integrator"] = i;
    }
    sim
}

#[test]
fn round_trip_through_simulate() {
    for (name, _) in EXAMPLES {
        let request = request_of(name);
        let plan = plan_ok(&request.to_string());
        let closed_form = matches!(
            request["surface"]["type"].as_str(),
            Some("plane" | "sphere")
        );
        // The default integrator (DOP853, rtol = atol = 1e-12, projection), and the
        // closed-form flows where they exist.
        let mut integrators = vec![None];
        if closed_form {
            integrators.push(Some(json!({"method": "exact"})));
        }
        for integrator in integrators {
            let sim = simulate_request(&request, &plan, integrator.clone());
            let run = simulate(&sim.to_string());
            assert_eq!(run.code, 0, "{name} {integrator:?}: {}", run.stderr);
            let response: Value = serde_json::from_str(&run.stdout).expect("JSON");
            // Where simulate ends is the plan's goal, to the goal tolerance 1e-9 (the
            // worst seen: 3.4e-11, DOP853 on the hyperboloid; the closed forms: 1e-14).
            let d = state_distance(&response["final"], &plan["goal"]);
            assert!(d < GOAL_TOL, "{name} {integrator:?}: {d:e}");
            // And the segment ends are the plan's waypoints (same tolerance).
            let ends = response["segment_ends"].as_array().expect("segment ends");
            let waypoints = plan["waypoints"].as_array().expect("waypoints");
            assert_eq!(ends.len(), waypoints.len(), "{name}");
            for (i, (e, w)) in ends.iter().zip(waypoints).enumerate() {
                let d = state_distance(e, w);
                assert!(d < GOAL_TOL, "{name} {integrator:?} waypoint {i}: {d:e}");
            }
        }
    }
}

#[test]
fn simulate_request_is_the_replay_and_simulate_takes_it() {
    for (name, _) in EXAMPLES {
        let path = example(name);
        let path = path.to_str().expect("utf-8 path");
        let run = chaplygin(&["plan", path, "--simulate-request"], "");
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let replay: Value = serde_json::from_str(&run.stdout).expect("JSON");
        let request = request_of(name);
        let plan = plan_ok(&request.to_string());
        // Exactly the request built by hand from the plan request and its response.
        assert_eq!(replay, simulate_request(&request, &plan, None), "{name}");
        // Taken as it is by simulate, which ends at the plan's goal (1e-9, as above).
        let run = simulate(&run.stdout);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let response: Value = serde_json::from_str(&run.stdout).expect("JSON");
        let d = state_distance(&response["final"], &plan["goal"]);
        assert!(d < GOAL_TOL, "{name}: {d:e}");
    }
}

#[test]
fn degenerate_input_plans_with_null_steps_that_feed_simulate() {
    // x0 = xf for the ball on the plane: step 1 is null (zero rate, an axis simulate
    // accepts), and the round trip still closes.
    let request = json!({
        "system": "rolling_sphere",
        "surface": {"type": "plane"},
        "ball_radius": 1.0,
        "start": {"x": [1.0, 2.0, 0.0], "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        "goal": {"x": [1.0, 2.0, 0.0], "attitude": [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]},
        "step_duration": 1.0
    });
    let plan = plan_ok(&request.to_string());
    let flags = plan["flags"].as_array().expect("flags");
    assert!(
        flags
            .iter()
            .any(|f| f.as_str().is_some_and(|f| f.contains("null step"))),
        "{flags:?}"
    );
    assert!(error_max(&plan["error"]) < GOAL_TOL);
    let run = simulate(&simulate_request(&request, &plan, None).to_string());
    assert_eq!(run.code, 0, "{}", run.stderr);
    let response: Value = serde_json::from_str(&run.stdout).expect("JSON");
    // 1e-9: the goal tolerance.
    assert!(state_distance(&response["final"], &plan["goal"]) < GOAL_TOL);
}

#[test]
fn pretty_and_help() {
    let pretty = chaplygin(
        &[
            "plan",
            "--pretty",
            example("plan_knife_edge_plane.json")
                .to_str()
                .expect("path"),
        ],
        "",
    );
    assert_eq!(pretty.code, 0, "{}", pretty.stderr);
    assert!(pretty.stdout.lines().count() > 10);
    for args in [&["help", "plan"][..], &["plan", "--help"][..]] {
        let run = chaplygin(args, "");
        assert_eq!(run.code, 0, "{args:?}");
        for word in [
            "switch_times",
            "step_duration",
            "project_onto_manifold",
            "goal",
        ] {
            assert!(run.stdout.contains(word), "{args:?} lacks {word}");
        }
    }
    let usage = chaplygin(&["plan"], "");
    assert_eq!(usage.code, 2);
    let usage = chaplygin(&["plan", "--plott", "x"], "");
    assert_eq!(usage.code, 2);
}

// ---- one test per error class -------------------------------------------------------

#[test]
fn off_manifold_start_is_refused_naming_the_field() {
    // 0.1 above the plane.
    let r = request_of("plan_knife_edge_plane.json");
    let r = with(
        r,
        "start",
        json!({"x": [2.0, 2.0, 0.1], "heading": [0.0, 1.0, 0.0]}),
    );
    // The distance 0.1 relative to |x| = sqrt(8.01): 0.03533.
    assert_refused(&r, "start.x", &["relative distance", "0.03533", "1e-9"]);
    // The thesis's printed hyperboloid x0 without projection: |phi| = 0.0024, relative
    // distance |phi| / (|grad phi| |x|) = 3.66e-5.
    let h = request_of("plan_knife_edge_hyperboloid.json");
    let h = with(h, "options", json!({"ruling_family": 1}));
    assert_refused(&h, "start.x", &["relative distance", "3.66087"]);
}

#[test]
fn off_manifold_goal_is_refused_naming_the_field() {
    // The printed torus heading (0.7071, -0.7071, 0) is unit only to 1e-5.
    let r = request_of("plan_knife_edge_torus.json");
    let r = with(
        r,
        "goal",
        json!({"x": [5.0, 0.0, 2.0], "heading": PRINTED_TORUS_HEADING}),
    );
    assert_refused(&r, "goal.heading", &["||v| - 1|", "1e-9"]);
    // A ball goal attitude that is not a rotation.
    let b = request_of("plan_rolling_sphere_plane.json");
    let b = with(
        b,
        "goal",
        json!({"x": [5.0, 8.0, 0.0], "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.01]]}),
    );
    assert_refused(&b, "goal.attitude", &["R^T R - I"]);
    // ...and the same goal is planned once projection is asked for.
    let projected = with(
        request_of("plan_knife_edge_torus.json"),
        "goal",
        json!({"x": [5.0, 0.0, 2.0], "heading": PRINTED_TORUS_HEADING}),
    );
    let projected = with(projected, "options", json!({"project_onto_manifold": true}));
    let plan = plan_ok(&projected.to_string());
    let flags = plan["flags"].as_array().expect("flags");
    assert!(
        flags
            .iter()
            .any(|f| f.as_str().is_some_and(|f| f.starts_with("goal projected")))
    );
    assert!(error_max(&plan["error"]) < GOAL_TOL);
}

#[test]
fn timing_both_or_neither_is_refused() {
    let r = request_of("plan_knife_edge_sphere.json");
    let both = with(r.clone(), "switch_times", json!([2.0, 4.0, 6.0]));
    assert_refused(&both, "step_duration", &["switch_times", "exactly one"]);
    let neither = with(r.clone(), "step_duration", Value::Null);
    assert_refused(&neither, "step_duration", &["missing", "switch_times"]);
    // And the timing's own numbers.
    let count = with(neither.clone(), "switch_times", json!([2.0, 4.0]));
    assert_refused(&count, "switch_times", &["2 switching times", "3 steps"]);
    let decreasing = with(neither, "switch_times", json!([2.0, 1.0, 6.0]));
    assert_refused(&decreasing, "switch_times[1]", &["non-decreasing"]);
    let negative = with(r, "step_duration", json!(-2.0));
    assert_refused(&negative, "step_duration", &["-2", "> 0"]);
}

#[test]
fn bad_ruling_family_is_refused() {
    let r = request_of("plan_knife_edge_hyperboloid.json");
    for bad in [json!(3), json!(0), json!(1.5), json!("1")] {
        let r = with(
            r.clone(),
            "options",
            json!({"ruling_family": bad, "project_onto_manifold": true}),
        );
        assert_refused(&r, "options.ruling_family", &["must be 1 or 2"]);
    }
    // Family 2 plans too.
    let second = with(
        r,
        "options",
        json!({"ruling_family": 2, "project_onto_manifold": true}),
    );
    let plan = plan_ok(&second.to_string());
    assert_eq!(plan["info"]["ruling_family"].as_u64(), Some(2));
    assert!(error_max(&plan["error"]) < GOAL_TOL);
    // On a surface without rulings the option is refused, not ignored.
    let plane = with(
        request_of("plan_knife_edge_plane.json"),
        "options",
        json!({"ruling_family": 1}),
    );
    assert_refused(&plane, "options.ruling_family", &["hyperboloid only"]);
    // Unknown options are refused.
    let typo = with(
        request_of("plan_knife_edge_plane.json"),
        "options",
        json!({"project": true}),
    );
    assert_refused(&typo, "options", &["unknown field `project`"]);
}

/// The requests of the surfaces the dissertation has no planner on (they were refused
/// before the geodesic planner): the ball and the knife edge on the ellipsoid (1, 2, 3),
/// the disk on the torus of Example 3.7.2, and the knife edge on a cylinder and on an
/// implicit ellipsoid.
fn requests_without_a_dissertation_planner() -> Vec<(&'static str, Value)> {
    let identity = json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let quarter = json!([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    let ball = json!({
        "system": "rolling_sphere",
        "surface": {"type": "ellipsoid", "semi_axes": [1.0, 2.0, 3.0]},
        "ball_radius": 0.5,
        "start": {"x": [1.0, 0.0, 0.0], "attitude": identity},
        "goal": {"x": [0.0, 2.0, 0.0], "attitude": quarter},
        "step_duration": 1.0
    });
    let knife = json!({
        "system": "knife_edge",
        "surface": {"type": "ellipsoid", "semi_axes": [1.0, 2.0, 3.0]},
        "start": {"x": [1.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]},
        "goal": {"x": [0.0, 2.0, 0.0], "heading": [1.0, 0.0, 0.0]},
        "step_duration": 1.0
    });
    let d = request_of("plan_knife_edge_torus.json");
    let d = with(d, "system", json!("rolling_disk"));
    let d = with(d, "disk_radius", json!(0.2));
    let rest = |x: [f64; 3], h: [f64; 3]| json!({"x": x, "heading": h, "roll_rate": 0.0, "steer_rate": 0.0});
    let d = with(
        d,
        "start",
        rest([-3.0, 4.0, 2.0], [FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0]),
    );
    let disk = with(
        d,
        "goal",
        rest([5.0, 0.0, 2.0], [FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0]),
    );
    let cylinder = json!({
        "system": "knife_edge",
        "surface": {"type": "cylinder", "radius": 1.0},
        "start": {"x": [1.0, 0.0, 0.0], "heading": [0.0, 0.0, 1.0]},
        "goal": {"x": [0.0, 1.0, 2.0], "heading": [-1.0, 0.0, 0.0]},
        "step_duration": 1.0
    });
    let implicit = json!({
        "system": "knife_edge",
        "surface": {"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"},
        "start": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 0.0, 1.0]},
        "goal": {"x": [0.0, 0.6, 0.8], "heading": [1.0, 0.0, 0.0]},
        "step_duration": 1.0
    });
    vec![
        ("ball on the ellipsoid", ball),
        ("knife edge on the ellipsoid", knife),
        ("disk on the torus", disk),
        ("knife edge on the cylinder", cylinder),
        ("knife edge on an implicit ellipsoid", implicit),
    ]
}

#[test]
fn surfaces_without_a_dissertation_planner_plan_and_round_trip() {
    for (name, request) in requests_without_a_dissertation_planner() {
        let plan = plan_ok(&request.to_string());
        assert_eq!(plan["info"]["planner"], "geodesic", "{name}");
        // The goal tolerance, 1e-9 (worst seen: 2e-11, the geodesic's end).
        let e = error_max(&plan["error"]);
        assert!(e < GOAL_TOL, "{name}: error {e:e}");
        // Three steps (six bang-bang segments for the disk), eleven rolls for the ball.
        let segments = plan["segments"].as_array().expect("segments").len();
        let expected = match request["system"].as_str() {
            Some("rolling_sphere") => 11,
            Some("rolling_disk") => 6,
            _ => 3,
        };
        assert_eq!(segments, expected, "{name}");
        let length = plan["info"]["path_length"].as_f64().expect("path length");
        assert!(length > 0.0, "{name}: {length}");
        assert!(plan["info"].get("compared").is_none(), "{name}");
        // Fed to simulate (DOP853, rtol = atol = 1e-12, projection): ends at the goal
        // and passes the waypoints, to the goal tolerance 1e-9.
        let sim = simulate_request(&request, &plan, None);
        let run = simulate(&sim.to_string());
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let response: Value = serde_json::from_str(&run.stdout).expect("JSON");
        let d = state_distance(&response["final"], &plan["goal"]);
        assert!(d < GOAL_TOL, "{name}: {d:e}");
        let ends = response["segment_ends"].as_array().expect("segment ends");
        let waypoints = plan["waypoints"].as_array().expect("waypoints");
        assert_eq!(ends.len(), waypoints.len(), "{name}");
        for (i, (e, w)) in ends.iter().zip(waypoints).enumerate() {
            let d = state_distance(e, w);
            assert!(d < GOAL_TOL, "{name} waypoint {i}: {d:e}");
        }
    }
}

#[test]
fn the_dissertation_planner_where_it_has_none_is_refused() {
    // What remains unsupported: asking for the dissertation's planner where it has none.
    for (name, request) in requests_without_a_dissertation_planner() {
        let system = request["system"].as_str().expect("system").to_owned();
        let surface = match request["surface"]["type"].as_str() {
            Some("implicit") => "implicit".to_owned(),
            other => other.expect("type").to_owned(),
        };
        let forced = with(request, "options", json!({"planner": "dissertation"}));
        let run = chaplygin(&["plan", "-"], &forced.to_string());
        assert_eq!(run.code, 1, "{name}: {}", run.stdout);
        assert_refused(
            &forced,
            "options.planner",
            &[&system, &surface, "dissertation", "geodesic"],
        );
    }
    let bad = with(
        request_of("plan_knife_edge_torus.json"),
        "options",
        json!({"planner": "thesis"}),
    );
    assert_refused(
        &bad,
        "options.planner",
        &["\"thesis\"", "dissertation", "geodesic"],
    );
}

#[test]
fn torus_and_hyperboloid_report_both_path_lengths() {
    for name in [
        "plan_knife_edge_torus.json",
        "plan_knife_edge_hyperboloid.json",
    ] {
        let request = request_of(name);
        let thesis = plan_ok(&request.to_string());
        assert_eq!(thesis["info"]["planner"], "dissertation", "{name}");
        let thesis_length = thesis["info"]["path_length"].as_f64().expect("length");
        let compared = &thesis["info"]["compared"];
        assert_eq!(compared["planner"], "geodesic", "{name}");
        let geodesic_length = compared["path_length"].as_f64().expect("length");
        // The geodesic route is the shorter (here by more than half on the torus).
        assert!(geodesic_length < thesis_length, "{name}");
        // Forcing the geodesic planner: three steps (so one step duration, not the
        // seven switching times of the hyperboloid example, which are refused).
        let mut options = request.get("options").cloned().unwrap_or_else(|| json!({}));
        options["planner"] = json!("geodesic");
        let forced = with(request.clone(), "options", options);
        if forced.get("switch_times").is_some() {
            assert_refused(&forced, "switch_times", &["7 switching times", "3 steps"]);
        }
        let forced = with(forced, "switch_times", Value::Null);
        let forced = with(forced, "step_duration", json!(2.0));
        let geodesic = plan_ok(&forced.to_string());
        assert_eq!(geodesic["info"]["planner"], "geodesic", "{name}");
        assert_eq!(geodesic["segments"].as_array().map(Vec::len), Some(3));
        let e = error_max(&geodesic["error"]);
        assert!(e < GOAL_TOL, "{name}: {e:e}");
        // The same two routes, compared the other way round: the lengths are geometric
        // (independent of the timing); 1e-9 covers the geodesic solver's convergence
        // tolerance (1e-11 relative) on lengths of order 10.
        let length = geodesic["info"]["path_length"].as_f64().expect("length");
        assert!((length - geodesic_length).abs() < 1e-9, "{name}");
        let back = &geodesic["info"]["compared"];
        assert_eq!(back["planner"], "dissertation", "{name}");
        let back = back["path_length"].as_f64().expect("length");
        assert!((back - thesis_length).abs() < 1e-9, "{name}");
        // And the geodesic plan feeds simulate like the others.
        let sim = simulate_request(&forced, &geodesic, None);
        let run = simulate(&sim.to_string());
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let response: Value = serde_json::from_str(&run.stdout).expect("JSON");
        let d = state_distance(&response["final"], &geodesic["goal"]);
        assert!(d < GOAL_TOL, "{name}: {d:e}");
    }
}

#[test]
fn disk_not_at_rest_is_refused() {
    let r = request_of("plan_rolling_disk_plane.json");
    let moving = json!({"x": [5.0, 10.0, 0.0], "heading": [1.0, 0.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.5});
    let goal = with(r.clone(), "goal", moving);
    assert_refused(&goal, "goal.steer_rate", &["rest to rest", "0.5"]);
    let rolling = json!({"x": [0.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "roll_rate": -3.0, "steer_rate": 0.0});
    let start = with(r, "start", rolling);
    assert_refused(&start, "start.roll_rate", &["rest to rest", "-3"]);
}

#[test]
fn ball_on_sphere_with_no_slip_is_refused() {
    // R_s / r_s = 2: every slip leg turns the contact by a multiple of pi.
    let identity = json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let quarter = json!([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    let r = json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 4.0},
        "ball_radius": 2.0,
        "start": {"x": [4.0, 0.0, 0.0], "attitude": identity},
        "goal": {"x": [0.0, 4.0, 0.0], "attitude": quarter},
        "step_duration": 1.0
    });
    assert_refused(
        &r,
        "ball_radius",
        &["no slip", "R_s/r_s = 2", "multiple of pi"],
    );
}

#[test]
fn wrong_state_format_is_refused() {
    // A ball state for the knife edge.
    let k = request_of("plan_knife_edge_plane.json");
    let k = with(
        k,
        "goal",
        json!({"x": [0.0, 0.0, 0.0], "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}),
    );
    assert_refused(&k, "goal", &["unknown field `attitude`"]);
    // A knife-edge state for the disk (no rates).
    let d = request_of("plan_rolling_disk_plane.json");
    let d = with(
        d,
        "start",
        json!({"x": [0.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]}),
    );
    assert_refused(&d, "start", &["missing field `roll_rate`"]);
    // A disk state for the ball.
    let b = request_of("plan_rolling_sphere_plane.json");
    let b = with(
        b,
        "start",
        json!({"x": [0.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0}),
    );
    assert_refused(&b, "start", &["unknown field `heading`"]);
    // A simulate field in a plan request.
    let s = with(
        request_of("plan_knife_edge_plane.json"),
        "segments",
        json!([]),
    );
    assert_refused(&s, "request", &["unknown field `segments`"]);
}

#[test]
fn simulate_takes_labels_and_refuses_other_label_types() {
    let plan = plan_ok(&example_text("plan_knife_edge_plane.json"));
    let request = request_of("plan_knife_edge_plane.json");
    let mut sim = simulate_request(&request, &plan, None);
    assert_eq!(simulate(&sim.to_string()).code, 0);
    sim["segments"][1]["label"] = json!(2);
    let run = simulate(&sim.to_string());
    assert_eq!(run.code, 1);
    assert!(
        run.stderr
            .starts_with("error: segments[1].label: expected a string"),
        "{}",
        run.stderr
    );
}
