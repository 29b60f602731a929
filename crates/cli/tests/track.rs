//! `chaplygin track` end to end: the shipped disk example (plant radius 1 % off, control
//! noise) with `--plot`, its applied controls replayed by `chaplygin simulate` on the
//! plant, and bad requests as one line with exit status 1.
#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

mod common;
use common::{chaplygin, example, example_text, parse_response, vec_of};
use serde_json::{Value, json};

fn state_vector(s: &Value) -> Vec<f64> {
    let mut v = vec_of(&s["x"]);
    v.extend(vec_of(&s["heading"]));
    for k in ["roll_rate", "steer_rate"] {
        if let Some(r) = s.get(k) {
            v.push(r.as_f64().unwrap());
        }
    }
    v
}

#[test]
fn the_disk_example_replays_through_simulate_and_plots() {
    let svg = std::env::temp_dir().join(format!("chaplygin-track-{}.svg", std::process::id()));
    let _ = std::fs::remove_file(&svg);
    let path = example("track_rolling_disk_sphere.json");
    let run = chaplygin(
        &[
            "track",
            path.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    let out = parse_response(&run.stdout);
    let text = std::fs::read_to_string(&svg).expect("the figure was written");
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect();
    for label in [
        "reference",
        "Tracking error",
        "Applied controls",
        "along track",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "no {label:?} in {texts:?}"
        );
    }
    let request: Value =
        serde_json::from_str(&example_text("track_rolling_disk_sphere.json")).unwrap();
    let simulate = json!({
        "system": "rolling_disk",
        "surface": request["surface"],
        "disk_radius": request["plant"]["disk_radius"],
        "start": out["start"],
        "segments": out["segments"],
    });
    let replay = chaplygin(&["simulate", "-"], &simulate.to_string());
    assert_eq!(replay.code, 0, "stderr: {}", replay.stderr);
    let replay = parse_response(&replay.stdout);
    let ends = replay["segment_ends"].as_array().unwrap();
    let states = out["states"].as_array().unwrap();
    assert_eq!(ends.len(), 1200);
    assert_eq!(ends.len() + 1, states.len());
    for (end, state) in ends.iter().zip(&states[1..]) {
        let gap = state_vector(end)
            .iter()
            .zip(state_vector(state))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The same integrator, one call against one per period: its tolerance, 1e-12.
        assert!(gap <= 1e-10, "replay differs by {gap:e}");
    }
}

#[test]
fn bad_track_requests_are_one_line() {
    let mut request: Value =
        serde_json::from_str(&example_text("track_rolling_disk_sphere.json")).unwrap();
    request["controller"] = json!({"kind": "mpc"});
    let run = chaplygin(&["track", "-"], &request.to_string());
    assert_eq!(run.code, 1, "stdout: {}", run.stdout);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    assert!(
        run.stderr
            .starts_with("error: controller.kind: unknown variant `mpc`"),
        "{}",
        run.stderr
    );
    let help = chaplygin(&["track", "--help"], "");
    assert_eq!(help.code, 0);
    assert!(
        help.stdout.contains("\"control_period\""),
        "{}",
        help.stdout
    );
}

#[test]
fn a_plot_name_track_cannot_write_is_refused_before_the_run() {
    for (name, why) in [
        (
            "run.html",
            "written as .svg or .png (it has no interactive view)",
        ),
        ("run.pdf", "the name must end in .svg, .png or .html"),
        ("-", "cannot tell the format"),
    ] {
        let run = chaplygin(&["track", "-", "--plot", name], "");
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stdout.is_empty());
        assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
        assert!(run.stderr.contains(why), "{name}: {}", run.stderr);
    }
}

#[test]
fn the_replanning_example_reaches_its_goal() {
    let path = example("track_knife_edge_replan.json");
    let run = chaplygin(&["track", path.to_str().unwrap()], "");
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let out = parse_response(&run.stdout);
    // Three plan steps of three periods of 0.1: at the goal to 1e-9 (the planner
    // verifies its plans to 1e-12) from t = 0.9 on.
    let errors = out["errors"].as_array().unwrap();
    for e in &errors[9..] {
        let norm = vec_of(e).iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(norm < 1e-9, "{norm:e}");
    }
    assert_eq!(out["replans"], json!([0.0]));
}
