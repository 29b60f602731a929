//! `track` for the knife edge with dynamic extension (`knife_edge_dynamic`: state
//! `{"x", "heading", "speed", "turn_rate"}`, controls `{"accel", "turn_accel"}`): a circle
//! on the torus tracked by LQR and by Kanayama's law with the rate loop under control
//! noise, the applied controls replayed through `simulate`; re-planning to a goal; bad
//! requests as one-line errors naming the field and the value.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::{ApiError, Request, simulate, track};
use serde_json::{Value, json};

/// The dynamic knife edge on the torus (2, 0.7): a circle at `V = 1`, `omega = 0.5`
/// (zero accelerations) from the outer equator, the plant started 0.054 along track,
/// 0.1 rad off in heading and 0.05 off in speed.
fn dynamic_torus(controller: Value, extra: Value) -> Value {
    let (th, a) = (0.02f64, 0.1f64);
    let mut r = json!({
        "system": "knife_edge_dynamic",
        "surface": {"type": "torus", "major_radius": 2.0, "minor_radius": 0.7},
        "start": {
            "x": [2.7 * th.cos(), 2.7 * th.sin(), 0.0],
            "heading": [-th.sin() * a.cos(), th.cos() * a.cos(), a.sin()],
            "speed": 1.05,
            "turn_rate": 0.5
        },
        "reference": {
            "start": {"x": [2.7, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "speed": 1.0, "turn_rate": 0.5},
            "segments": [{"duration": 6.0, "controls": {"accel": 0.0, "turn_accel": 0.0}}]
        },
        "controller": controller,
        "control_period": 0.01,
        "reference_dt": 0.01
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

/// The reported segments integrated by `simulate` from the reported start on the
/// request's surface give the reported states.
fn replays(request: &Value, response: &Value) {
    let sim = json!({
        "system": "knife_edge_dynamic",
        "surface": request["surface"],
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
    // The same integrator over the same segments: equal to its tolerance (1e-12).
    assert!(worst <= 1e-10, "replay differs by {worst:e}");
}

#[test]
fn lqr_and_geometric_track_the_dynamic_knife_edge_with_noise() {
    let noise = json!({"disturbance": {"seed": 4, "control_additive": 0.01}});
    for controller in [
        json!({"kind": "lqr"}),
        json!({"kind": "geometric", "gains": {"rate": 10}}),
    ] {
        let request = dynamic_torus(controller.clone(), noise.clone());
        let out = run(request.clone()).unwrap();
        replays(&request, &out);
        let s = &out["summary"];
        let ratio = s["final_error"].as_f64().unwrap() / s["initial_error"].as_f64().unwrap();
        eprintln!("{controller}: final / initial = {ratio:e}");
        // From |e| = 0.12 over 6 s, with additive noise 0.01 on the accelerations.
        assert!(ratio < 0.05, "{controller}: final / initial = {ratio:e}");
        assert_eq!(
            out["error_names"],
            json!([
                "along_track",
                "cross_track",
                "heading",
                "speed",
                "turn_rate"
            ])
        );
        assert_eq!(out["segments"][0]["controls"].as_object().unwrap().len(), 2);
        assert!(out["segments"][0]["controls"].get("accel").is_some());
    }
    let lqr = run(dynamic_torus(json!({"kind": "lqr"}), json!({}))).unwrap();
    assert_eq!(lqr["gramian_singular_values"].as_array().unwrap().len(), 5);
    let open = run(dynamic_torus(json!({"kind": "open_loop"}), json!({}))).unwrap();
    assert!(
        open["summary"]["final_error"].as_f64().unwrap()
            > 10.0 * lqr["summary"]["final_error"].as_f64().unwrap()
    );
}

/// Re-planning alone on the plane, steps of two periods of 0.1.
fn plane_replan() -> Value {
    json!({
        "system": "knife_edge_dynamic",
        "surface": {"type": "plane"},
        "start": {"x": [0.3, -0.2, 0.0], "heading": [0.0, 1.0, 0.0], "speed": 0.0, "turn_rate": 0.0},
        "goal": {"x": [1.2, 0.7, 0.0], "heading": [1.0, 0.0, 0.0], "speed": 0.0, "turn_rate": 0.0},
        "controller": {"kind": "replan", "periods_per_step": 2},
        "control_period": 0.1,
        "horizon": 1.2
    })
}

/// Each kinematic step of the dissertation's plan flown as two triangle phases: the goal
/// to 1e-9 after the plan's 6 periods.
#[test]
fn replanning_reaches_the_dynamic_goal() {
    let request = plane_replan();
    let out = run(request.clone()).unwrap();
    replays(&request, &out);
    let errors = out["errors"].as_array().unwrap();
    let norm = |e: &Value| vector(e).iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(
        norm(&errors[6]) < 1e-9,
        "{:e} after 6 periods",
        norm(&errors[6])
    );
    assert_eq!(out["replans"].as_array().unwrap().len(), 1);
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
fn bad_dynamic_requests_name_the_field_and_the_value() {
    let lqr = json!({"kind": "lqr"});
    rejected(
        dynamic_torus(lqr.clone(), json!({"plant": {"disk_radius": 0.3}})),
        "plant.disk_radius",
        &["0.3", "rolling_disk"],
    );
    rejected(
        dynamic_torus(
            json!({"kind": "lqr", "weights": {"state": [1, 1, 1]}}),
            json!({}),
        ),
        "controller.weights.state",
        &["5 diagonal entries"],
    );
    rejected(
        dynamic_torus(
            lqr.clone(),
            json!({"disturbance": {"saturation": {"accel": 0, "turn_accel": 1}}}),
        ),
        "disturbance.saturation.accel",
        &["0"],
    );
    let mut odd = plane_replan();
    odd["controller"]["periods_per_step"] = json!(3);
    rejected(
        odd,
        "controller.periods_per_step",
        &["3", "dynamic knife edge"],
    );
    let mut unknown = dynamic_torus(lqr, json!({}));
    unknown["start"]["roll_rate"] = json!(1.0);
    rejected(unknown, "start", &["roll_rate"]);
    let mut other = dynamic_torus(json!({"kind": "lqr"}), json!({}));
    other["system"] = json!("rolling_sphere_dynamic");
    other["ball_radius"] = json!(0.3);
    rejected(
        other,
        "system",
        &["rolling_sphere_dynamic", "knife_edge_dynamic"],
    );
}
