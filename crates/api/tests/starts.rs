//! A start off the surface is refused as off `Q`, with its projection and the option that
//! starts there, for every system, including the balls, whose frame or velocity is built
//! from the normal at the start (a closed-form normal is unit only on the surface); a
//! start where the surface has no normal is refused as such.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::{Request, simulate};
use serde_json::{Value, json};

/// A request of `system` on the unit sphere from a start at `x`.
fn on_unit_sphere(system: &str, x: [f64; 3]) -> Value {
    let attitude = json!({"axis_angle": [0.0, 0.0, 0.0]});
    let (start, controls) = match system {
        "knife_edge" => (
            json!({"x": x, "heading": [1.0, 0.0, 0.0]}),
            json!({"speed": 1.0, "turn_rate": 0.0}),
        ),
        "rolling_sphere" => (
            json!({"x": x, "attitude": attitude}),
            json!({"omega1": 1.0, "omega2": 0.0}),
        ),
        "rolling_sphere_dynamic" => (
            json!({"x": x, "attitude": attitude, "omega1": 0.0, "omega2": 0.0}),
            json!({"alpha1": 1.0, "alpha2": 0.0}),
        ),
        "ball_gravity" => (
            json!({"x": x, "attitude": attitude, "velocity": [0.1, 0.0, 0.0]}),
            json!({"torque1": 0.0, "torque2": 0.0, "torque3": 0.0}),
        ),
        other => panic!("no request for {other}"),
    };
    let mut r = json!({
        "system": system,
        "surface": {"type": "sphere", "radius": 1.0},
        "start": start,
        "segments": [{"duration": 0.5, "controls": controls}],
    });
    if system != "knife_edge" {
        r["ball_radius"] = json!(0.3);
    }
    r
}

const SYSTEMS: [&str; 4] = [
    "knife_edge",
    "rolling_sphere",
    "rolling_sphere_dynamic",
    "ball_gravity",
];

#[test]
fn a_start_off_the_sphere_is_refused_with_its_projection() {
    for system in SYSTEMS {
        let request = Request::from_value(on_unit_sphere(system, [0.0, 0.0, 1.2])).unwrap();
        let e = simulate::run(&request).expect_err(system);
        assert_eq!(e.field(), Some("start.x"), "{system}: {e}");
        let line = e.one_line();
        for needle in [
            "[0, 0, 1.2]",
            "off the configuration manifold",
            "projected onto Q",
            "\"project_start\": true",
        ] {
            assert!(line.contains(needle), "{system}: {line:?} lacks {needle:?}");
        }
        // The option the message names starts from the projection, on the sphere.
        let mut projected = on_unit_sphere(system, [0.0, 0.0, 1.2]);
        projected["project_start"] = json!(true);
        let run = simulate::run(&Request::from_value(projected).unwrap()).expect(system);
        let response = serde_json::to_value(&run.response).unwrap();
        let x0: Vec<f64> = response["trajectory"][0]["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .collect();
        // The projection of (0, 0, 1.2) onto the unit sphere, to rounding.
        assert!(
            (x0[2] - 1.0).abs() < 1e-12 && x0[0].abs() < 1e-12 && x0[1].abs() < 1e-12,
            "{system}: {x0:?}"
        );
    }
}

#[test]
fn a_start_where_the_surface_has_no_normal_is_refused_as_such() {
    for system in SYSTEMS {
        let request = Request::from_value(on_unit_sphere(system, [0.0, 0.0, 0.0])).unwrap();
        let e = simulate::run(&request).expect_err(system);
        assert_eq!(e.field(), Some("start.x"), "{system}: {e}");
        let line = e.one_line();
        assert!(
            line.contains("[0, 0, 0]") && (line.contains("no normal") || line.contains("off")),
            "{system}: {line:?}"
        );
    }
}
