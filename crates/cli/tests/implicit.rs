//! `"surface": {"type": "implicit", "phi": ...}` in every subcommand (the real binary):
//! a surface from a formula runs like the built-in it equals, plans, plots, and a bad
//! formula is one line naming `surface.phi` and the position.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

mod common;
use common::{chaplygin, simulate, simulate_ok, vec_of};
use serde_json::{Value, json};

/// A knife-edge run on `surface` from a point of the ellipsoid (2, 1, 1).
fn knife_run(surface: Value) -> Value {
    json!({
        "system": "knife_edge",
        "surface": surface,
        "start": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 0.6, 0.8]},
        "segments": [
            {"duration": 1.5, "controls": {"speed": 1.0, "turn_rate": 0.3}},
            {"duration": 1.0, "controls": {"speed": -0.5, "turn_rate": 0.0}}
        ],
        "sample_dt": 0.5
    })
}

fn implicit_ellipsoid() -> Value {
    json!({"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"})
}

fn max_diff(a: &Value, b: &Value) -> f64 {
    vec_of(a)
        .iter()
        .zip(vec_of(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Asserts a one-line refusal of `args` with `stdin`, starting `error: FIELD: `.
fn assert_refused(args: &[&str], stdin: &str, field: &str, needles: &[&str]) {
    let run = chaplygin(args, stdin);
    assert_eq!(run.code, 1, "stdout: {} stderr: {}", run.stdout, run.stderr);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1, "{:?}", run.stderr);
    let prefix = format!("error: {field}: ");
    assert!(run.stderr.starts_with(&prefix), "{:?}", run.stderr);
    for needle in needles {
        assert!(
            run.stderr.contains(needle),
            "{:?} lacks {needle:?}",
            run.stderr
        );
    }
}

#[test]
fn an_implicit_ellipsoid_simulates_like_the_built_in_one() {
    let implicit = simulate_ok(&knife_run(implicit_ellipsoid()).to_string());
    let builtin = simulate_ok(
        &knife_run(json!({"type": "ellipsoid", "semi_axes": [2.0, 1.0, 1.0]})).to_string(),
    );
    // Same phi, so the same n and N to rounding; both runs are DOP853 at 1e-12, so they
    // agree to well inside 1e-9 (their step sequences may differ by rounding).
    for key in ["x", "heading"] {
        let d = max_diff(&implicit["final"][key], &builtin["final"][key]);
        assert!(d < 1e-9, "{key}: {d:e}");
    }
    assert_eq!(
        implicit["trajectory"].as_array().map(Vec::len),
        builtin["trajectory"].as_array().map(Vec::len)
    );
    // And the run stays on the surface: the residuals are reported as for a built-in.
    assert!(implicit["max_residuals"].is_object(), "{implicit}");
}

#[test]
fn the_disk_and_the_ball_run_on_a_graph_surface() {
    let graph = json!({"type": "implicit", "phi": "x3 - 0.3*sin(x1)*cos(x2)"});
    let disk = json!({
        "system": "rolling_disk",
        "surface": graph,
        "disk_radius": 0.3,
        "start": {"x": [0.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "segments": [{"duration": 2.0, "controls": {"roll_accel": 1.0, "steer_accel": 0.2}}]
    });
    let d = simulate_ok(&disk.to_string());
    let x = vec_of(&d["final"]["x"]);
    // On the graph to the integrator's projection (1e-9: the start tolerance of Q).
    assert!((x[2] - 0.3 * x[0].sin() * x[1].cos()).abs() < 1e-9, "{x:?}");
    let ball = json!({
        "system": "rolling_sphere",
        "surface": graph,
        "ball_radius": 0.5,
        "start": {"x": [0.0, 0.0, 0.0], "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        "segments": [{"duration": 1.0, "controls": {"omega1": 0.4, "omega2": -0.2}}]
    });
    let b = simulate_ok(&ball.to_string());
    let x = vec_of(&b["final"]["x"]);
    assert!((x[2] - 0.3 * x[0].sin() * x[1].cos()).abs() < 1e-9, "{x:?}");
}

#[test]
fn a_bad_formula_is_one_line_naming_surface_phi_and_the_position() {
    let cases: [(&str, &[&str]); 4] = [
        ("x1^^2 + x2^2 + x3^2 - 1", &["at position 3", "expected"]),
        (
            "x1^2 + y^2 + x3^2 - 1",
            &["at position 7", "unknown symbol `y`", "x1, x2, x3"],
        ),
        ("(x1^2 + x2^2", &["at position 12", "end of input"]),
        ("2", &["does not depend on x1, x2, x3"]),
    ];
    for (phi, needles) in cases {
        let sim = knife_run(json!({"type": "implicit", "phi": phi})).to_string();
        assert_refused(&["simulate", "-"], &sim, "surface.phi", needles);
        let plan = json!({
            "system": "knife_edge",
            "surface": {"type": "implicit", "phi": phi},
            "start": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 0.6, 0.8]},
            "goal": {"x": [0.0, 1.0, 0.0], "heading": [1.0, 0.0, 0.0]},
            "step_duration": 1.0
        })
        .to_string();
        assert_refused(&["plan", "-"], &plan, "surface.phi", needles);
    }
    let not_text = knife_run(json!({"type": "implicit", "phi": 3})).to_string();
    assert_refused(
        &["simulate", "-"],
        &not_text,
        "surface.phi",
        &["string", "3"],
    );
    let missing = knife_run(json!({"type": "implicit"})).to_string();
    assert_refused(
        &["simulate", "-"],
        &missing,
        "surface",
        &["missing field `phi`"],
    );
}

#[test]
fn sample_box_is_checked_and_otherwise_accepted() {
    let mut surface = implicit_ellipsoid();
    surface["sample_box"] = json!([[-2.5, 2.5], [-1.5, 1.5], [-1.5, 1.5]]);
    simulate_ok(&knife_run(surface.clone()).to_string());
    surface["sample_box"] = json!([[-2.5, 2.5], [1.5, -1.5], [-1.5, 1.5]]);
    let inverted = knife_run(surface.clone()).to_string();
    assert_refused(
        &["simulate", "-"],
        &inverted,
        "surface.sample_box[1]",
        &["not an interval"],
    );
    surface["sample_box"] = json!([[-2.5, 2.5], [-1.5, 1.5]]);
    let short = knife_run(surface).to_string();
    assert_refused(
        &["simulate", "-"],
        &short,
        "surface.sample_box",
        &["one interval per axis"],
    );
}

#[test]
fn off_the_surface_and_exact_are_refused() {
    let mut off = knife_run(implicit_ellipsoid());
    off["start"]["x"] = json!([2.1, 0.0, 0.0]);
    let run = simulate(&off.to_string());
    assert_eq!(run.code, 1);
    assert!(run.stderr.starts_with("error: start"), "{}", run.stderr);
    let mut exact = knife_run(implicit_ellipsoid());
    exact["integrator"] = json!({"method": "exact"});
    assert_refused(
        &["simulate", "-"],
        &exact.to_string(),
        "integrator.method",
        &["plane and the sphere only", "implicit"],
    );
}

#[test]
fn simulate_plots_on_an_implicit_surface() {
    let path = std::env::temp_dir().join(format!("chaplygin-implicit-{}.svg", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let request = knife_run(implicit_ellipsoid()).to_string();
    let run = chaplygin(
        &["simulate", "--plot", path.to_str().unwrap(), "-"],
        &request,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(&path).expect("plot written");
    let _ = std::fs::remove_file(&path);
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(text.contains("path"));
}
