//! The ways a start may be written beside the plain one: a start off `Q` projected with
//! `"project_start": true` (and the projection shown when it is refused), and a ball's
//! attitude as a unit quaternion or a rotation vector.
#![allow(clippy::indexing_slicing)] // in a test an out-of-range index is a failed test

mod common;
use common::{assert_rejected, chaplygin, simulate_ok, vec_of};
use serde_json::{Value, json};

/// The knife edge on the torus (R = 5, r = 2) from `start`, with `patch` applied.
fn torus_run(start: Value, patch: &[(&str, Value)]) -> Value {
    let mut v = json!({
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 5.0, "minor_radius": 2.0},
        "start": start,
        "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}]
    });
    for (k, value) in patch {
        v[*k] = value.clone();
    }
    v
}

/// The last sample of a response's trajectory.
fn last(response: &Value) -> Value {
    response["trajectory"]
        .as_array()
        .and_then(|t| t.last())
        .cloned()
        .unwrap_or(Value::Null)
}

#[test]
fn a_start_off_q_is_refused_with_its_projection_and_projected_on_request() {
    // 0.1 above the outer equator, heading with a normal part: far off Q.
    let off = json!({"x": [7.0, 0.0, 0.1], "heading": [0.0, 1.0, 0.2]});
    let refused = torus_run(off.clone(), &[]).to_string();
    assert_rejected(
        &refused,
        &[
            "start.x",
            "[7, 0, 0.1]",
            "projected onto Q it is {\"x\":[",
            "\"project_start\": true starts there",
        ],
    );

    // The run starts on Q, where the refusal said; given as a plain start, that point
    // runs the same (to the rounding of one more projection onto Q, a few ulps).
    let projected = simulate_ok(&torus_run(off, &[("project_start", json!(true))]).to_string());
    let first = &projected["trajectory"][0];
    let (x, heading) = (vec_of(&first["x"]), vec_of(&first["heading"]));
    // On the torus to rounding: (|x_12| - R)^2 + x3^2 = r^2.
    let rho = x[0].hypot(x[1]) - 5.0;
    assert!((rho.hypot(x[2]) - 2.0).abs() < 1e-12, "{x:?}");
    let norm = heading.iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12, "{heading:?}");
    let start = json!({"x": first["x"], "heading": first["heading"]});
    let plain = simulate_ok(&torus_run(start, &[]).to_string());
    let (a, b) = (last(&plain), last(&projected));
    for part in ["x", "heading"] {
        for (p, q) in vec_of(&a[part]).iter().zip(vec_of(&b[part])) {
            assert!((p - q).abs() < 1e-13, "{part}: {p} vs {q}");
        }
    }
}

#[test]
fn project_start_is_a_flag_and_off_by_default() {
    let on_q = json!({"x": [7.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]});
    assert_rejected(
        &torus_run(on_q.clone(), &[("project_start", json!("yes"))]).to_string(),
        &["project_start", "\"yes\""],
    );
    let off = simulate_ok(&torus_run(on_q.clone(), &[("project_start", json!(false))]).to_string());
    let default = simulate_ok(&torus_run(on_q, &[]).to_string());
    assert_eq!(off, default);
}

#[test]
fn a_plan_refuses_an_endpoint_off_q_naming_the_option_that_projects_it() {
    let request = json!({
        "system": "knife_edge",
        "surface": {"type": "sphere", "radius": 2.0},
        "start": {"x": [0.0, 0.0, 2.1], "heading": [1.0, 0.0, 0.0]},
        "goal": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0]},
        "step_duration": 1.0
    });
    let run = chaplygin(&["plan", "-"], &request.to_string());
    assert_eq!(run.code, 1, "{}", run.stderr);
    for needle in [
        "start.x",
        "projected onto Q it is {\"x\":[0.0,0.0,2.0]",
        "\"options\": {\"project_onto_manifold\": true} starts there",
    ] {
        assert!(
            run.stderr.contains(needle),
            "{needle:?} not in {}",
            run.stderr
        );
    }
}

/// The ball on a sphere of radius 2 from the north pole with attitude `attitude`.
fn ball_run(attitude: Value) -> Value {
    json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 2.0},
        "ball_radius": 0.5,
        "start": {"x": [0.0, 0.0, 2.0], "attitude": attitude},
        "segments": [{"duration": 1.5, "controls": {"omega1": 0.4, "omega2": 1.0}}]
    })
}

#[test]
fn an_attitude_as_rows_as_a_quaternion_and_as_a_rotation_vector_is_one_attitude() {
    // A rotation by 2 pi / 3 about (1, 1, 1) / sqrt 3 permutes the axes: e1 -> e2 -> e3.
    let rows = json!([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let angle = 2.0 * std::f64::consts::FRAC_PI_3;
    let v = angle / 3f64.sqrt();
    let reference = simulate_ok(&ball_run(rows).to_string());
    let end = |r: &Value| {
        let attitude = &last(r)["attitude"];
        (0..3)
            .flat_map(|i| vec_of(&attitude[i]))
            .collect::<Vec<_>>()
    };
    let expected = end(&reference);
    // w = cos(theta / 2) = 1/2, (x, y, z) = sin(theta / 2) a = (1/2, 1/2, 1/2); scaled by
    // 3, since a quaternion is normalised.
    for attitude in [
        json!({"quaternion_wxyz": [0.5, 0.5, 0.5, 0.5]}),
        json!({"quaternion_wxyz": [1.5, 1.5, 1.5, 1.5]}),
        json!({"axis_angle": [v, v, v]}),
        // No square of an entry is formed: 1e300 is as good as 1.
        json!({"quaternion_wxyz": [1e300, 1e300, 1e300, 1e300]}),
    ] {
        let got = end(&simulate_ok(&ball_run(attitude.clone()).to_string()));
        // The three forms give R to a few ulps; the run carries that difference along.
        let diff = expected
            .iter()
            .zip(&got)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-14, "{attitude}: {diff:e}");
    }
}

#[test]
fn bad_attitude_forms_are_refused_naming_the_field() {
    for (attitude, needles) in [
        (
            json!({"quaternion_wxyz": [0, 0, 0, 0]}),
            &["start.attitude", "[0, 0, 0, 0]", "norm is 0"][..],
        ),
        (
            json!({"quaternion_wxyz": [1, 0, 0]}),
            &["start.attitude.quaternion_wxyz", "3"][..],
        ),
        (
            json!({"quaternion_wxyz": [1, 0, 0, "x"]}),
            &["start.attitude.quaternion_wxyz[3]", "\"x\""][..],
        ),
        (
            json!({"axis_angle": [0, 0, 1], "quaternion_wxyz": [1, 0, 0, 0]}),
            &["start.attitude", "not both"][..],
        ),
        (json!({}), &["start.attitude", "gives no attitude"][..]),
        (
            json!({"quat": [1, 0, 0, 0]}),
            &["start.attitude", "quat"][..],
        ),
        (
            json!("identity"),
            &["start.attitude", "\"identity\"", "quaternion_wxyz"][..],
        ),
    ] {
        assert_rejected(&ball_run(attitude).to_string(), needles);
    }
}
