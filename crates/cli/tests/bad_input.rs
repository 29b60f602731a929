//! One test per class of bad input: each gets exit code 1, nothing on standard output,
//! and one line on standard error that names the field and the value. None of these
//! needs the integrator: every check runs before integration starts.
#![allow(clippy::indexing_slicing)] // in a test an out-of-range index is a failed test

mod common;
use common::{assert_rejected, chaplygin, parse_response, simulate};

/// A valid knife-edge request on the plane with `patch` applied to its JSON object.
fn knife_edge(patch: &[(&str, serde_json::Value)]) -> String {
    let mut v = serde_json::json!({
        "system": "knife_edge",
        "surface": {"type": "plane"},
        "start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0]},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.5}}]
    });
    for (k, value) in patch {
        v[*k] = value.clone();
    }
    v.to_string()
}

/// A valid rolling-sphere request on a sphere of radius 2, with `patch` applied.
fn rolling_sphere(patch: &[(&str, serde_json::Value)]) -> String {
    let mut v = serde_json::json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 2.0},
        "ball_radius": 1.0,
        "start": {
            "x": [0.0, 0.0, 2.0],
            "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        },
        "segments": [{"duration": 1.0, "controls": {"omega1": 0.0, "omega2": 1.0}}]
    });
    for (k, value) in patch {
        v[*k] = value.clone();
    }
    v.to_string()
}

use serde_json::json;

#[test]
fn unknown_system() {
    assert_rejected(
        &knife_edge(&[("system", json!("bicycle"))]),
        &["system", "bicycle"],
    );
}

#[test]
fn unknown_top_level_field() {
    assert_rejected(
        &knife_edge(&[("colour", json!("red"))]),
        &["request", "colour"],
    );
}

#[test]
fn unknown_field_in_start() {
    let start = json!({"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0], "speed": 1.0});
    assert_rejected(&knife_edge(&[("start", start)]), &["start", "speed"]);
}

#[test]
fn unknown_field_in_integrator() {
    let integrator = json!({"method": "rk4", "step": 0.1});
    assert_rejected(
        &knife_edge(&[("integrator", integrator)]),
        &["integrator", "step"],
    );
}

#[test]
fn unknown_method() {
    let integrator = json!({"method": "euler"});
    assert_rejected(
        &knife_edge(&[("integrator", integrator)]),
        &["integrator.method", "euler"],
    );
}

#[test]
fn unknown_surface_type() {
    assert_rejected(
        &knife_edge(&[("surface", json!({"type": "cone"}))]),
        &["surface", "cone"],
    );
}

#[test]
fn unknown_surface_parameter() {
    let surface = json!({"type": "sphere", "radius": 2.0, "centre": [0.0, 0.0, 0.0]});
    assert_rejected(&knife_edge(&[("surface", surface)]), &["surface", "centre"]);
}

#[test]
fn torus_minor_radius_not_below_major() {
    let surface = json!({"type": "torus", "major_radius": 5.0, "minor_radius": 6.0});
    assert_rejected(
        &knife_edge(&[("surface", surface)]),
        &["surface.minor_radius", "6", "major_radius"],
    );
}

#[test]
fn sphere_radius_negative() {
    let surface = json!({"type": "sphere", "radius": -2.0});
    assert_rejected(
        &knife_edge(&[("surface", surface)]),
        &["surface.radius", "-2"],
    );
}

#[test]
fn ellipsoid_semi_axis_zero() {
    let surface = json!({"type": "ellipsoid", "semi_axes": [1.0, 0.0, 2.0]});
    assert_rejected(
        &knife_edge(&[("surface", surface)]),
        &["surface.semi_axes[1]", "0"],
    );
}

#[test]
fn plane_normal_zero() {
    let surface = json!({"type": "plane", "normal": [0.0, 0.0, 0.0]});
    assert_rejected(
        &knife_edge(&[("surface", surface)]),
        &["surface.normal", "[0, 0, 0]"],
    );
}

#[test]
fn hyperboloid_waist_not_a_number() {
    let surface = json!({"type": "hyperboloid", "waist": "wide"});
    assert_rejected(
        &knife_edge(&[("surface", surface)]),
        &["surface.waist", "\"wide\""],
    );
}

#[test]
fn start_off_the_surface() {
    // 0.1 above the outer equator of the torus: |phi| = 0.01, far above 1e-9.
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 5.0, "minor_radius": 2.0},
        "start": {"x": [7.0, 0.0, 0.1], "heading": [0.0, 1.0, 0.0]},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}]
    });
    assert_rejected(&request.to_string(), &["start.x", "[7, 0, 0.1]", "phi"]);
}

#[test]
fn start_off_the_surface_by_slightly_more_than_the_tolerance() {
    // |phi| = 1e-8 > 1e-9 on the plane x3 = 0.
    let start = json!({"x": [0.0, 0.0, 1e-8], "heading": [1.0, 0.0, 0.0]});
    assert_rejected(&knife_edge(&[("start", start)]), &["start.x", "1e-8"]);
}

#[test]
fn non_unit_heading() {
    let start = json!({"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.1, 0.0]});
    assert_rejected(
        &knife_edge(&[("start", start)]),
        &["start.heading", "[1, 0.1, 0]", "|v| - 1"],
    );
}

#[test]
fn heading_not_tangent() {
    let start = json!({"x": [0.0, 0.0, 0.0], "heading": [0.0, 0.6, 0.8]});
    assert_rejected(
        &knife_edge(&[("start", start)]),
        &["start.heading", "[0, 0.6, 0.8]", "n(x) . v"],
    );
}

#[test]
fn attitude_not_orthogonal() {
    let start = json!({
        "x": [0.0, 0.0, 2.0],
        "attitude": [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    });
    assert_rejected(
        &rolling_sphere(&[("start", start)]),
        &[
            "start.attitude",
            "[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]",
            "R^T R - I",
        ],
    );
}

#[test]
fn attitude_a_reflection() {
    // Orthogonal but det R = -1: not in SO(3).
    let start = json!({
        "x": [0.0, 0.0, 2.0],
        "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
    });
    assert_rejected(
        &rolling_sphere(&[("start", start)]),
        &["start.attitude", "[0, 0, -1]"],
    );
}

#[test]
fn attitude_wrong_shape() {
    let start = json!({
        "x": [0.0, 0.0, 2.0],
        "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0]]
    });
    assert_rejected(&rolling_sphere(&[("start", start)]), &["start.attitude"]);
}

#[test]
fn frame_not_orthogonal() {
    let start = json!({
        "x": [0.0, 0.0, 2.0],
        "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "frame": {"gamma": [1.0, 0.0, 0.0], "sigma": [0.6, 0.8, 0.0]}
    });
    assert_rejected(
        &rolling_sphere(&[("start", start)]),
        &["start.frame", "[0.6, 0.8, 0]"],
    );
}

#[test]
fn frame_left_handed() {
    // sigma = -(n x gamma): passes the unit/tangent/orthogonal checks, not handedness.
    let start = json!({
        "x": [0.0, 0.0, 2.0],
        "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "frame": {"gamma": [1.0, 0.0, 0.0], "sigma": [0.0, -1.0, 0.0]}
    });
    assert_rejected(
        &rolling_sphere(&[("start", start)]),
        &["start.frame", "right-handed", "[0, -1, 0]"],
    );
}

#[test]
fn number_too_large_for_f64() {
    // JSON has no NaN or infinity; 1e400 is the nearest thing a request can hold.
    let request = knife_edge(&[]).replace("\"speed\":1.0", "\"speed\":1e400");
    assert!(request.contains("1e400"));
    assert_rejected(&request, &["request", "out of range", "speed", "1e400"]);
}

#[test]
fn nan_literal() {
    let request = knife_edge(&[]).replace("\"speed\":1.0", "\"speed\":NaN");
    assert_rejected(&request, &["request", "speed", "NaN"]);
}

#[test]
fn huge_finite_numbers_overflowing_the_residuals() {
    // radius^2 would overflow to infinity: the radius itself is refused, by name.
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "sphere", "radius": 1e300},
        "start": {"x": [0.0, 0.0, 1e300], "heading": [1.0, 0.0, 0.0]},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}}]
    });
    assert_rejected(
        &request.to_string(),
        &["surface.radius", "1e300", "[1e-100, 1e100]"],
    );
    // A start far off a unit sphere: |x|^2 overflows in phi; the start check refuses it.
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "sphere", "radius": 1.0},
        "start": {"x": [0.0, 0.0, 1e300], "heading": [1.0, 0.0, 0.0]},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}}]
    });
    assert_rejected(&request.to_string(), &["start.x"]);
}

#[test]
fn vector_of_wrong_length() {
    let start = json!({"x": [0.0, 0.0], "heading": [1.0, 0.0, 0.0]});
    assert_rejected(&knife_edge(&[("start", start)]), &["start.x", "[0.0,0.0]"]);
}

#[test]
fn vector_with_a_string() {
    let start = json!({"x": [0.0, "zero", 0.0], "heading": [1.0, 0.0, 0.0]});
    assert_rejected(
        &knife_edge(&[("start", start)]),
        &["start.x[1]", "\"zero\""],
    );
}

#[test]
fn negative_duration() {
    let segments = json!([
        {"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}},
        {"duration": -0.5, "controls": {"speed": 1.0, "turn_rate": 0.0}}
    ]);
    assert_rejected(
        &knife_edge(&[("segments", segments)]),
        &["segments[1].duration", "-0.5"],
    );
}

#[test]
fn empty_schedule() {
    assert_rejected(&knife_edge(&[("segments", json!([]))]), &["segments", "[]"]);
}

#[test]
fn knife_edge_with_rolling_disk_controls() {
    let segments = json!([{"duration": 1.0, "controls": {"roll_accel": 1.0, "steer_accel": 0.0}}]);
    assert_rejected(
        &knife_edge(&[("segments", segments)]),
        &["segments[0].controls", "roll_accel", "speed"],
    );
}

#[test]
fn rolling_disk_with_knife_edge_controls() {
    let request = json!({
        "system": "rolling_disk",
        "surface": {"type": "plane"},
        "disk_radius": 0.2,
        "start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}}]
    });
    assert_rejected(
        &request.to_string(),
        &["segments[0].controls", "speed", "roll_accel"],
    );
}

#[test]
fn rolling_sphere_with_mixed_controls() {
    let segments = json!([{"duration": 1.0, "controls": {"axis": [1.0, 0.0, 0.0], "omega1": 1.0}}]);
    assert_rejected(
        &rolling_sphere(&[("segments", segments)]),
        &["segments[0].controls", "omega1"],
    );
}

#[test]
fn missing_control() {
    let segments = json!([{"duration": 1.0, "controls": {"speed": 1.0}}]);
    assert_rejected(
        &knife_edge(&[("segments", segments)]),
        &["segments[0].controls", "turn_rate"],
    );
}

#[test]
fn axis_not_unit() {
    let segments = json!([{"duration": 1.0, "controls": {"axis": [2.0, 0.0, 0.0], "rate": 1.0}}]);
    assert_rejected(
        &rolling_sphere(&[("segments", segments)]),
        &["segments[0].controls.axis", "[2, 0, 0]", "unit"],
    );
}

#[test]
fn axis_not_tangent() {
    // At x = (0, 0, 2) the normal is e3.
    let segments = json!([{"duration": 1.0, "controls": {"axis": [0.0, 0.6, 0.8], "rate": 1.0}}]);
    assert_rejected(
        &rolling_sphere(&[("segments", segments)]),
        &["segments[0].controls.axis", "[0, 0.6, 0.8]", "tangent"],
    );
}

#[test]
fn exact_on_a_surface_without_closed_form() {
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 5.0, "minor_radius": 2.0},
        "start": {"x": [7.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]},
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}],
        "integrator": {"method": "exact"}
    });
    assert_rejected(
        &request.to_string(),
        &["integrator.method", "exact", "torus"],
    );
}

#[test]
fn rkmk4_for_the_knife_edge() {
    assert_rejected(
        &knife_edge(&[("integrator", json!({"method": "rkmk4"}))]),
        &["integrator.method", "rkmk4", "knife_edge"],
    );
}

#[test]
fn integrator_tolerance_not_positive() {
    assert_rejected(
        &knife_edge(&[("integrator", json!({"rtol": 0.0}))]),
        &["integrator.rtol", "0"],
    );
}

#[test]
fn integrator_step_not_positive() {
    assert_rejected(
        &knife_edge(&[("integrator", json!({"method": "rk4", "dt": -1e-3}))]),
        &["integrator.dt", "-0.001"],
    );
}

#[test]
fn max_steps_not_an_integer() {
    assert_rejected(
        &knife_edge(&[("integrator", json!({"max_steps": 1.5}))]),
        &["integrator.max_steps", "1.5"],
    );
}

#[test]
fn project_not_a_boolean() {
    assert_rejected(
        &knife_edge(&[("integrator", json!({"project": "yes"}))]),
        &["integrator.project", "\"yes\""],
    );
}

#[test]
fn sample_dt_not_positive() {
    assert_rejected(
        &knife_edge(&[("sample_dt", json!(0.0))]),
        &["sample_dt", "0"],
    );
}

#[test]
fn sample_dt_asking_for_too_many_samples() {
    assert_rejected(
        &knife_edge(&[("sample_dt", json!(1e-12))]),
        &["sample_dt", "1e-12", "limit"],
    );
}

#[test]
fn disk_radius_missing() {
    let request = json!({
        "system": "rolling_disk",
        "surface": {"type": "plane"},
        "start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "segments": [{"duration": 1.0, "controls": {"roll_accel": 1.0, "steer_accel": 0.0}}]
    });
    assert_rejected(&request.to_string(), &["disk_radius", "missing"]);
}

#[test]
fn ball_radius_not_positive() {
    assert_rejected(
        &rolling_sphere(&[("ball_radius", json!(-1.0))]),
        &["ball_radius", "-1"],
    );
}

#[test]
fn parameter_of_another_system() {
    assert_rejected(
        &knife_edge(&[("ball_radius", json!(2.0))]),
        &["ball_radius", "rolling_sphere", "knife_edge"],
    );
}

#[test]
fn not_json() {
    assert_rejected("{\"system\": \"knife_edge\",", &["request"]);
}

#[test]
fn not_an_object() {
    assert_rejected("[1, 2, 3]", &["request", "[1,2,3]"]);
}

#[test]
fn missing_file() {
    let run = chaplygin(&["simulate", "/nonexistent/request.json"], "");
    assert_eq!(run.code, 1);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1);
    assert!(
        run.stderr.contains("/nonexistent/request.json"),
        "{}",
        run.stderr
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["frobnicate"],
        vec!["simulate"],
        vec!["simulate", "a.json", "b.json"],
        vec!["simulate", "--fast", "a.json"],
    ] {
        let run = chaplygin(&args, "");
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert_eq!(run.stderr.lines().count(), 1, "{args:?}: {}", run.stderr);
        assert!(run.stdout.is_empty());
    }
}

#[test]
fn help_and_version() {
    for args in [vec!["--help"], vec!["help"], vec![]] {
        let run = chaplygin(&args, "");
        assert_eq!(run.code, 0);
        assert!(run.stdout.contains("chaplygin simulate"), "{}", run.stdout);
    }
    for args in [vec!["simulate", "--help"], vec!["help", "simulate"]] {
        let run = chaplygin(&args, "");
        assert_eq!(run.code, 0);
        assert!(run.stdout.contains("\"segments\""), "{}", run.stdout);
    }
    let run = chaplygin(&["--version"], "");
    assert_eq!(run.code, 0);
    assert!(run.stdout.starts_with("chaplygin "));
}

#[test]
fn every_error_is_one_line_without_panic() {
    // A grab bag of malformed requests: whatever happens, no panic and one line.
    for request in [
        "",
        "null",
        "{}",
        "{\"system\": 3}",
        "{\"system\": \"knife_edge\", \"surface\": 5, \"start\": 1, \"segments\": 2}",
        "{\"system\": \"rolling_sphere\", \"surface\": {\"type\": \"plane\"}, \"ball_radius\": 1, \"start\": {\"x\": [0,0,0], \"attitude\": 7}, \"segments\": []}",
    ] {
        let run = simulate(request);
        assert_eq!(run.code, 1, "{request}: {}", run.stderr);
        assert_eq!(run.stderr.lines().count(), 1, "{request}: {}", run.stderr);
        assert!(!run.stderr.contains("panicked"));
    }
}

#[test]
fn a_field_named_twice() {
    // A plain JSON parse keeps the last of two; the request is refused instead.
    let text = knife_edge(&[]).replacen(
        "\"system\":\"knife_edge\"",
        "\"system\":\"knife_edge\",\"system\":\"rolling_disk\"",
        1,
    );
    assert!(text.contains("rolling_disk"), "{text}");
    assert_rejected(&text, &["request", "duplicate field `system`"]);
    let start = "\"start\":{\"heading\":[1.0,0.0,0.0],\"x\":[0.0,0.0,0.0]}";
    let text = knife_edge(&[]).replacen(
        start,
        "\"start\":{\"heading\":[1.0,0.0,0.0],\"x\":[0.0,0.0,0.0],\"x\":[1.0,0.0,0.0]}",
        1,
    );
    assert!(text.contains("\"x\":[1.0"), "{text}");
    assert_rejected(&text, &["start", "duplicate field `x`"]);
}

#[test]
fn a_non_finite_integration_names_its_segment() {
    // The second segment's speed overflows the state: the error names it, not a state
    // component alone, and its time is short.
    let segments = json!([
        {"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}},
        {"duration": 1.0, "controls": {"speed": 1e308, "turn_rate": 0.0}}
    ]);
    assert_rejected(
        &knife_edge(&[("segments", segments)]),
        &[
            "segments[1]: ",
            "non-finite value in state component x1",
            "this segment runs over t = 1 .. 2",
            "too large",
        ],
    );
}

#[test]
fn a_byte_order_mark_is_not_json_but_is_accepted() {
    let run = simulate(&format!("\u{feff}{}", knife_edge(&[])));
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(
        parse_response(&run.stdout),
        parse_response(&simulate(&knife_edge(&[])).stdout)
    );
}

#[test]
fn a_real_power_other_than_one_half_is_refused() {
    let surface = |phi: &str| json!({"type": "implicit", "phi": phi});
    assert_rejected(
        &knife_edge(&[("surface", surface("x3 - x1^1.5"))]),
        &[
            "surface.phi",
            "integer constant exponent (or 0.5, the square root)",
            "1.5",
        ],
    );
}
