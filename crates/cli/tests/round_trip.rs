//! End-to-end runs of the real binary: the shipped examples, closed forms, the state
//! format fed back as a start, sampling, methods and the integrator's own errors.

// Helpers outside `#[test]` functions are test code too: failing loudly is their job.
#![allow(clippy::indexing_slicing, clippy::expect_used, clippy::panic)]
mod common;
use common::{chaplygin, example, example_text, parse_response, simulate, simulate_ok, vec_of};
use serde_json::{Value, json};

const EXAMPLES: [&str; 5] = [
    "knife_edge_plane.json",
    "knife_edge_torus.json",
    "rolling_disk_plane.json",
    "rolling_sphere_sphere.json",
    "rolling_sphere_ellipsoid.json",
];

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn cross(a: &[f64], b: &[f64]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `phi(x)` and `grad phi(x)` of the surfaces the examples use, written here
/// independently of chaplygin-geometry.
fn phi_and_gradient(surface: &Value, x: &[f64]) -> (f64, [f64; 3]) {
    let num = |k: &str| surface[k].as_f64().expect("number");
    match surface["type"].as_str().expect("type") {
        "plane" => (x[2], [0.0, 0.0, 1.0]),
        "sphere" => {
            let r = num("radius");
            (dot(x, x) - r * r, [2.0 * x[0], 2.0 * x[1], 2.0 * x[2]])
        }
        "torus" => {
            let (big_r, r) = (num("major_radius"), num("minor_radius"));
            let rho = x[0].hypot(x[1]);
            let k = 2.0 * (rho - big_r) / rho;
            (
                (big_r - rho).powi(2) + x[2] * x[2] - r * r,
                [k * x[0], k * x[1], 2.0 * x[2]],
            )
        }
        "ellipsoid" => {
            let a = vec_of(&surface["semi_axes"]);
            (
                (0..3).map(|i| (x[i] / a[i]).powi(2)).sum::<f64>() - 1.0,
                [0, 1, 2].map(|i| 2.0 * x[i] / (a[i] * a[i])),
            )
        }
        other => panic!("no phi for {other} in this test"),
    }
}

/// The largest residual of a printed state, recomputed from its JSON: `|phi|`,
/// `||v| - 1|`, `|n . v|` for the heading or frame, `|gamma . sigma|`,
/// `|gamma x sigma - n|` and `||R^T R - I||_max`.
fn state_residual(surface: &Value, state: &Value) -> f64 {
    let x = vec_of(&state["x"]);
    let (phi, g) = phi_and_gradient(surface, &x);
    let n: Vec<f64> = g.iter().map(|c| c / norm(&g)).collect();
    let mut worst = phi.abs();
    let mut direction = |v: &[f64]| {
        worst = worst.max((norm(v) - 1.0).abs()).max(dot(&n, v).abs());
    };
    if state.get("heading").is_some() {
        direction(&vec_of(&state["heading"]));
    }
    if let Some(frame) = state.get("frame") {
        let (gamma, sigma) = (vec_of(&frame["gamma"]), vec_of(&frame["sigma"]));
        direction(&gamma);
        direction(&sigma);
        let c = cross(&gamma, &sigma);
        let handedness = norm(&[c[0] - n[0], c[1] - n[1], c[2] - n[2]]);
        worst = worst.max(dot(&gamma, &sigma).abs()).max(handedness);
        let rows: Vec<Vec<f64>> = state["attitude"]
            .as_array()
            .expect("rows")
            .iter()
            .map(vec_of)
            .collect();
        for i in 0..3 {
            for j in 0..3 {
                // (R^T R)_ij = sum_k R_ki R_kj
                let rtr: f64 = (0..3).map(|k| rows[k][i] * rows[k][j]).sum();
                let delta = if i == j { 1.0 } else { 0.0 };
                worst = worst.max((rtr - delta).abs());
            }
        }
    }
    worst
}

fn max_difference(a: &Value, b: &Value) -> f64 {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            (x.as_f64().expect("f64") - y.as_f64().expect("f64")).abs()
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter()
                .zip(y)
                .map(|(p, q)| max_difference(p, q))
                .fold(0.0, f64::max)
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{a} vs {b}");
            x.iter()
                .map(|(k, v)| max_difference(v, &y[k]))
                .fold(0.0, f64::max)
        }
        _ => panic!("shape mismatch: {a} vs {b}"),
    }
}

#[test]
fn every_example_runs_and_ends_on_q() {
    for name in EXAMPLES {
        let path = example(name);
        let run = chaplygin(&["simulate", path.to_str().expect("path")], "");
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let response = parse_response(&run.stdout);
        let request: Value = serde_json::from_str(&example_text(name)).expect("example JSON");
        let surface = &request["surface"];
        // With projection after every step each residual is at rounding level
        // (~1e-15); 1e-12 leaves room for the size of the coordinates (up to 7).
        let tolerance = 1e-12;
        for (k, r) in response["residuals"].as_object().expect("residuals") {
            assert!(r.as_f64().expect("f64") <= tolerance, "{name}: {k} = {r}");
        }
        for (k, r) in response["max_residuals"].as_object().expect("residuals") {
            assert!(
                r.as_f64().expect("f64") <= tolerance,
                "{name}: max {k} = {r}"
            );
        }
        let r = state_residual(surface, &response["final"]);
        assert!(r <= tolerance, "{name}: final residual {r}");
        for point in response["trajectory"].as_array().expect("trajectory") {
            let r = state_residual(surface, point);
            assert!(r <= tolerance, "{name}: residual {r} at t = {}", point["t"]);
        }
        let segments = request["segments"].as_array().expect("segments").len();
        assert_eq!(
            response["segment_ends"].as_array().expect("ends").len(),
            segments
        );
        assert_eq!(
            response["segment_ends"][segments - 1],
            response["final"],
            "{name}"
        );
        assert!(response["steps"].as_u64().expect("steps") > 0);
    }
}

/// The knife edge on the plane `x3 = 0` from `(x, gamma)`: after `t` at speed `v` and
/// turn rate `w`, `gamma(t) = cos(wt) gamma + sin(wt) sigma` and
/// `x(t) = x + v/w (sin(wt) gamma + (1 - cos(wt)) sigma)`, `sigma = e3 x gamma`.
fn plane_knife_edge(x: [f64; 3], gamma: [f64; 3], v: f64, w: f64, t: f64) -> ([f64; 3], [f64; 3]) {
    let sigma = cross(&[0.0, 0.0, 1.0], &gamma);
    let (s, c) = (w * t).sin_cos();
    // (sin(wt)/w, (1 - cos(wt))/w), with their limits t and 0 at w = 0.
    let (a, b) = if w == 0.0 {
        (t, 0.0)
    } else {
        (s / w, (1.0 - c) / w)
    };
    (
        [0, 1, 2].map(|i| x[i] + v * (a * gamma[i] + b * sigma[i])),
        [0, 1, 2].map(|i| c * gamma[i] + s * sigma[i]),
    )
}

/// The closed-form state of the `knife_edge_plane.json` schedule at time `t`.
fn plane_schedule(request: &Value, t: f64) -> ([f64; 3], [f64; 3]) {
    let as3 = |v: &Value| {
        let v = vec_of(v);
        [v[0], v[1], v[2]]
    };
    let (mut x, mut gamma) = (
        as3(&request["start"]["x"]),
        as3(&request["start"]["heading"]),
    );
    let mut t0 = 0.0;
    for segment in request["segments"].as_array().expect("segments") {
        let d = segment["duration"].as_f64().expect("duration");
        let v = segment["controls"]["speed"].as_f64().expect("speed");
        let w = segment["controls"]["turn_rate"]
            .as_f64()
            .expect("turn_rate");
        let dt = (t - t0).min(d);
        (x, gamma) = plane_knife_edge(x, gamma, v, w, dt);
        if t <= t0 + d {
            break;
        }
        t0 += d;
    }
    (x, gamma)
}

#[test]
fn plane_knife_edge_matches_the_closed_form() {
    let text = example_text("knife_edge_plane.json");
    let request: Value = serde_json::from_str(&text).expect("JSON");
    let response = simulate_ok(&text);
    let points = response["trajectory"].as_array().expect("trajectory");
    // t = 0, 0.25, ..., 5: the segment ends 2, 3, 5 lie on the grid.
    assert_eq!(points.len(), 21);
    // DOP853 at rtol = atol = 1e-12 over T = 5 with coordinates of size ~5: a global
    // error of a few 1e-12; 1e-10 is a safe bound that still catches any real error.
    let tolerance = 1e-10;
    for point in points {
        let t = point["t"].as_f64().expect("t");
        let (x, gamma) = plane_schedule(&request, t);
        let dx = max_difference(&point["x"], &json!(x));
        let dg = max_difference(&point["heading"], &json!(gamma));
        assert!(dx <= tolerance && dg <= tolerance, "t = {t}: {dx:e} {dg:e}");
    }
    let (x, gamma) = plane_schedule(&request, 5.0);
    let expected = json!({"x": x, "heading": gamma});
    assert!(max_difference(&response["final"], &expected) <= tolerance);
}

#[test]
fn exact_method_agrees_with_dop853() {
    for name in ["knife_edge_plane.json", "rolling_sphere_sphere.json"] {
        let text = example_text(name);
        let numeric = simulate_ok(&text);
        let mut request: Value = serde_json::from_str(&text).expect("JSON");
        request["integrator"] = json!({"method": "exact"});
        let exact = simulate_ok(&request.to_string());
        // Exact flows are rotations (error ~1e-15); DOP853 at 1e-12 over T ~ 5 is
        // within a few 1e-12 of them.
        let d = max_difference(&numeric["final"], &exact["final"]);
        assert!(d <= 1e-10, "{name}: {d:e}");
        let d = max_difference(&numeric["trajectory"], &exact["trajectory"]);
        assert!(d <= 1e-10, "{name}: trajectory {d:e}");
    }
}

/// Splits `request`'s first segment in two halves and runs it as two requests, the
/// second starting from the first's printed `final`: the state format read and written
/// must be the same (attitude row by row, frame included).
fn split_run_agrees(mut request: Value, tolerance: f64) {
    let whole = simulate_ok(&request.to_string());
    let segment = request["segments"][0].clone();
    let half = segment["duration"].as_f64().expect("duration") / 2.0;
    let mut first_half = segment;
    first_half["duration"] = json!(half);
    request["segments"] = json!([first_half.clone(), first_half.clone()]);
    request.as_object_mut().expect("object").remove("sample_dt");
    let two_halves = simulate_ok(&request.to_string());
    request["segments"] = json!([first_half]);
    let first = simulate_ok(&request.to_string());
    request["start"] = first["final"].clone();
    let second = simulate_ok(&request.to_string());
    let d = max_difference(&second["final"], &two_halves["final"]);
    assert!(d <= tolerance, "restart from the printed final: {d:e}");
    let whole_end = &whole["segment_ends"][0];
    let d = max_difference(&second["final"], whole_end);
    assert!(d <= tolerance, "against one segment: {d:e}");
}

#[test]
fn printed_final_state_reads_back_as_a_start() {
    // DOP853 at 1e-12: splitting a segment changes the step sequence, so the two runs
    // agree to the integration error (a few 1e-12 over T = 5..10), not bitwise.
    let torus: Value = serde_json::from_str(&example_text("knife_edge_torus.json")).expect("JSON");
    split_run_agrees(torus, 1e-10);
    let disk: Value = serde_json::from_str(&example_text("rolling_disk_plane.json")).expect("JSON");
    split_run_agrees(disk, 1e-10);
    // The ellipsoid example with DOP853 rather than RKMK4 (RK with dt = 1e-3 would
    // differ at its own truncation error, ~1e-13, so either works; DOP853 is cheaper).
    let mut ball: Value =
        serde_json::from_str(&example_text("rolling_sphere_ellipsoid.json")).expect("JSON");
    ball["integrator"] = json!({"method": "dop853"});
    split_run_agrees(ball, 1e-10);
}

#[test]
fn stdin_and_file_give_the_same_response() {
    let path = example("knife_edge_torus.json");
    let from_file = chaplygin(&["simulate", path.to_str().expect("path")], "");
    let from_stdin = simulate(&example_text("knife_edge_torus.json"));
    assert_eq!(from_file.code, 0);
    assert_eq!(from_file.stdout, from_stdin.stdout);
    let pretty = chaplygin(&["simulate", "--pretty", path.to_str().expect("path")], "");
    assert_eq!(pretty.code, 0);
    assert!(pretty.stdout.lines().count() > 10);
    assert_eq!(
        serde_json::from_str::<Value>(&pretty.stdout).expect("JSON"),
        serde_json::from_str::<Value>(&from_file.stdout).expect("JSON")
    );
}

#[test]
fn samples_lie_on_the_grid_plus_segment_ends() {
    let response = simulate_ok(&example_text("rolling_sphere_sphere.json"));
    let times: Vec<f64> = response["trajectory"]
        .as_array()
        .expect("trajectory")
        .iter()
        .map(|p| p["t"].as_f64().expect("t"))
        .collect();
    let pi = std::f64::consts::PI;
    // Grid 0, 0.25, ..., 4 plus the segment ends pi and pi + 1 (the axis segment does
    // not restart the grid).
    let mut expected: Vec<f64> = (0..=16).map(|k| f64::from(k) * 0.25).collect();
    expected.extend([pi, pi + 1.0]);
    expected.sort_by(f64::total_cmp);
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (t, e) in times.iter().zip(&expected) {
        // Grid times are computed as k * sample_dt or by summing durations: rounding.
        assert!((t - e).abs() <= 1e-12, "{times:?}");
    }
}

#[test]
fn without_sample_dt_the_trajectory_is_start_and_segment_ends() {
    let mut request: Value =
        serde_json::from_str(&example_text("knife_edge_plane.json")).expect("JSON");
    request.as_object_mut().expect("object").remove("sample_dt");
    let response = simulate_ok(&request.to_string());
    let points = response["trajectory"].as_array().expect("trajectory");
    let times: Vec<f64> = points.iter().map(|p| p["t"].as_f64().expect("t")).collect();
    assert_eq!(times, vec![0.0, 2.0, 3.0, 5.0]);
    assert_eq!(points[0]["x"], request["start"]["x"]);
}

#[test]
fn axis_controls_equal_the_rates_they_stand_for() {
    // In the sphere example the second segment's axis (0, 1, 0) is sigma at x = (2, 0, 0),
    // so it is (omega1, omega2) = 0.5 (0, 1).
    let text = example_text("rolling_sphere_sphere.json");
    let with_axis = simulate_ok(&text);
    let mut request: Value = serde_json::from_str(&text).expect("JSON");
    request["segments"][1]["controls"] = json!({"omega1": 0.0, "omega2": 0.5});
    let with_rates = simulate_ok(&request.to_string());
    // The frame at the segment start is sigma = e2 up to the integration error (~1e-13),
    // which is all the two runs can differ by.
    let d = max_difference(&with_axis["final"], &with_rates["final"]);
    assert!(d <= 1e-10, "{d:e}");
    // And the closed form: the contact point turns by r_s / R_s * 0.5 = 0.25 rad about e2.
    let x = vec_of(&with_axis["final"]["x"]);
    let expected = [2.0 * 0.25_f64.cos(), 0.0, -2.0 * 0.25_f64.sin()];
    let d = x
        .iter()
        .zip(expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d <= 1e-10, "{x:?}");
}

#[test]
fn default_frame_is_used_when_none_is_given() {
    let mut request: Value =
        serde_json::from_str(&example_text("rolling_sphere_sphere.json")).expect("JSON");
    request["start"]
        .as_object_mut()
        .expect("start")
        .remove("frame");
    request["segments"] = json!([{"duration": 1.0, "controls": {"omega1": 0.2, "omega2": 0.1}}]);
    let response = simulate_ok(&request.to_string());
    let r = state_residual(&request["surface"], &response["final"]);
    // Projection keeps every residual at rounding level; see `every_example_runs_...`.
    assert!(r <= 1e-12, "{r:e}");
}

#[test]
fn rk4_and_rkmk4_and_no_projection_run() {
    let torus = example_text("knife_edge_torus.json");
    let mut request: Value = serde_json::from_str(&torus).expect("JSON");
    let reference = simulate_ok(&torus);
    request["integrator"] = json!({"method": "rk4", "dt": 1e-3, "project": false});
    let rk4 = simulate_ok(&request.to_string());
    // RK4 at dt = 1e-3 over T = 10: global error ~ C dt^4 ~ 1e-12..1e-11.
    let d = max_difference(&rk4["final"], &reference["final"]);
    assert!(d <= 1e-9, "{d:e}");
    // Without projection the residuals drift, but only to the truncation error.
    assert!(rk4["residuals"]["phi"].as_f64().expect("phi") <= 1e-9);
    request["integrator"] = json!({"method": "dopri5", "rtol": 1e-10, "atol": 1e-10});
    let dopri5 = simulate_ok(&request.to_string());
    // Tolerance 1e-10 per step, accumulated over T = 10.
    assert!(max_difference(&dopri5["final"], &reference["final"]) <= 1e-7);

    let ball = example_text("rolling_sphere_ellipsoid.json");
    let rkmk = simulate_ok(&ball);
    let mut request: Value = serde_json::from_str(&ball).expect("JSON");
    request["integrator"] = json!({"method": "dop853"});
    let dop = simulate_ok(&request.to_string());
    // RKMK4 at dt = 1e-3 over T = 4: error ~1e-12.
    let d = max_difference(&rkmk["final"], &dop["final"]);
    assert!(d <= 1e-9, "{d:e}");
}

#[test]
fn zero_duration_segment_is_a_no_op() {
    let mut request: Value =
        serde_json::from_str(&example_text("knife_edge_plane.json")).expect("JSON");
    request.as_object_mut().expect("object").remove("sample_dt");
    let before = simulate_ok(&request.to_string());
    let segments = request["segments"].as_array_mut().expect("segments");
    segments.insert(
        1,
        json!({"duration": 0.0, "controls": {"speed": 5.0, "turn_rate": 5.0}}),
    );
    let after = simulate_ok(&request.to_string());
    // The same segments are integrated the same way: identical to rounding.
    assert!(max_difference(&before["final"], &after["final"]) <= 1e-14);
    assert_eq!(after["segment_ends"].as_array().expect("ends").len(), 4);
}

#[test]
fn integrator_limits_are_one_line_errors() {
    let mut request: Value =
        serde_json::from_str(&example_text("knife_edge_torus.json")).expect("JSON");
    request["integrator"] = json!({"max_steps": 5});
    common::assert_rejected(&request.to_string(), &["integration failed", "max_steps"]);
}

#[test]
fn overflow_is_an_error_not_a_nan() {
    // x leaves the range of f64: refused with the component named, never printed.
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0]},
        "segments": [{"duration": 1e10, "controls": {"speed": 1e300, "turn_rate": 0.0}}]
    });
    common::assert_rejected(&request.to_string(), &["non-finite", "x1"]);
}

#[test]
fn exact_rolling_disk_without_closed_form_is_refused() {
    // Rolling and steering at once with non-zero accelerations: no closed form.
    let mut request: Value =
        serde_json::from_str(&example_text("rolling_disk_plane.json")).expect("JSON");
    request["integrator"] = json!({"method": "exact"});
    common::assert_rejected(&request.to_string(), &["integration failed", "exact"]);
}

#[test]
fn axis_of_a_later_segment_is_checked_at_its_start() {
    // At x = (2, 0, 0), after the first segment, e1 is the normal, not a tangent.
    let mut request: Value =
        serde_json::from_str(&example_text("rolling_sphere_sphere.json")).expect("JSON");
    request["segments"][1]["controls"]["axis"] = json!([1.0, 0.0, 0.0]);
    common::assert_rejected(
        &request.to_string(),
        &["segments[1].controls.axis", "[1, 0, 0]", "tangent"],
    );
}

#[test]
fn every_system_runs_on_every_surface() {
    // (surface, a point on it, a unit tangent there); 1 s of motion each.
    let cases = [
        (json!({"type": "plane"}), [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        (
            json!({"type": "sphere", "radius": 2.0}),
            [0.0, 0.0, 2.0],
            [1.0, 0.0, 0.0],
        ),
        (
            json!({"type": "hyperboloid"}),
            [1.0, 0.0, 0.0],
            [0.0, 0.6, 0.8],
        ),
        (
            json!({"type": "torus", "major_radius": 5.0, "minor_radius": 2.0}),
            [7.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ),
        (
            json!({"type": "ellipsoid", "semi_axes": [3.0, 2.0, 1.5]}),
            [0.0, 0.0, 1.5],
            [1.0, 0.0, 0.0],
        ),
        (
            json!({"type": "cylinder", "radius": 1.0}),
            [1.0, 0.0, 0.0],
            [0.0, 0.6, 0.8],
        ),
    ];
    for (surface, x, heading) in cases {
        let requests = [
            json!({
                "system": "knife_edge", "surface": surface,
                "start": {"x": x, "heading": heading},
                "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}]
            }),
            json!({
                "system": "rolling_disk", "surface": surface, "disk_radius": 0.2,
                "start": {"x": x, "heading": heading, "roll_rate": 1.0, "steer_rate": 0.0},
                "segments": [{"duration": 1.0, "controls": {"roll_accel": 1.0, "steer_accel": 0.5}}]
            }),
            json!({
                "system": "rolling_sphere", "surface": surface, "ball_radius": 0.2,
                "start": {"x": x, "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
                // The axis must be tangent where its segment starts: here, at the start.
                "segments": [
                    {"duration": 0.5, "controls": {"axis": heading, "rate": 1.0}},
                    {"duration": 0.5, "controls": {"omega1": 0.5, "omega2": 1.0}}
                ]
            }),
        ];
        for request in requests {
            let response = simulate_ok(&request.to_string());
            // Projection after every step: residuals at rounding level (see above).
            for (k, r) in response["residuals"].as_object().expect("residuals") {
                assert!(r.as_f64().expect("f64") <= 1e-12, "{request}: {k} = {r}");
            }
            if let Some(phi) = ["plane", "sphere", "torus", "ellipsoid"]
                .contains(&surface["type"].as_str().expect("type"))
                .then(|| state_residual(&surface, &response["final"]))
            {
                assert!(phi <= 1e-12, "{request}: {phi:e}");
            }
        }
    }
}

#[test]
fn several_axis_segments_on_the_plane() {
    // On the plane the frame never turns, so with gamma = e1, sigma = e2 an axis e1 is
    // omega1 and an axis e2 is omega2, wherever the segment starts.
    let start = json!({
        "x": [0.0, 0.0, 0.0],
        "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "frame": {"gamma": [1.0, 0.0, 0.0], "sigma": [0.0, 1.0, 0.0]}
    });
    let request = |segments: Value| {
        json!({
            "system": "rolling_sphere", "surface": {"type": "plane"}, "ball_radius": 0.5,
            "start": start, "segments": segments, "sample_dt": 0.5
        })
        .to_string()
    };
    let with_axes = simulate_ok(&request(json!([
        {"duration": 1.0, "controls": {"axis": [1.0, 0.0, 0.0], "rate": 1.0}},
        {"duration": 1.0, "controls": {"omega1": 0.0, "omega2": 1.0}},
        {"duration": 1.0, "controls": {"axis": [0.0, 1.0, 0.0], "rate": 0.5}}
    ])));
    let with_rates = simulate_ok(&request(json!([
        {"duration": 1.0, "controls": {"omega1": 1.0, "omega2": 0.0}},
        {"duration": 1.0, "controls": {"omega1": 0.0, "omega2": 1.0}},
        {"duration": 1.0, "controls": {"omega1": 0.0, "omega2": 0.5}}
    ])));
    // The frame stays (e1, e2) to rounding, so the resolved rates are the same numbers
    // to ~1e-16 and the two runs agree to rounding.
    let d = max_difference(&with_axes["trajectory"], &with_rates["trajectory"]);
    assert!(d <= 1e-13, "{d:e}");
    // xdot = r_s (omega2 gamma - omega1 sigma): x = 0.5 (1 + 0.5, -1, 0) after 3 s.
    let x = vec_of(&with_axes["final"]["x"]);
    let expected = [0.75, -0.5, 0.0];
    let d = x
        .iter()
        .zip(expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // DOP853 on a constant velocity is exact up to rounding.
    assert!(d <= 1e-13, "{x:?}");
}
