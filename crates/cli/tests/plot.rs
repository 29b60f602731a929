//! `chaplygin simulate --plot` and `chaplygin plan --plot`: the file is a well-formed SVG (or a PNG) with every
//! expected series, and a bad request fails exactly as without `--plot`.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

mod common;
use common::chaplygin;
use serde_json::json;
use std::path::PathBuf;

/// A fresh output path for test `name` (unique per process, removed first).
fn out(name: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("chaplygin-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_file(&path);
    path
}

fn knife_edge_torus() -> String {
    json!({
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 5.0, "minor_radius": 2.0},
        "start": {"x": [7.0, 0.0, 0.0], "heading": [0.0, 0.6, 0.8]},
        "segments": [
            {"duration": 4.0, "controls": {"speed": 2.0, "turn_rate": 0.1}},
            {"duration": 2.0, "controls": {"speed": 0.0, "turn_rate": 0.5}},
            {"duration": 4.0, "controls": {"speed": 2.0, "turn_rate": 0.0}}
        ]
    })
    .to_string()
}

fn rolling_sphere_sphere() -> String {
    json!({
        "system": "rolling_sphere",
        "surface": {"type": "sphere", "radius": 10.0},
        "ball_radius": 2.0,
        "start": {"x": [10.0, 0.0, 0.0], "attitude": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        "segments": [
            {"duration": 2.0, "controls": {"omega1": 0.5, "omega2": 0.2}},
            {"duration": 2.0, "controls": {"omega1": -0.3, "omega2": 0.6}}
        ],
        "sample_dt": 0.05
    })
    .to_string()
}

fn rolling_disk_plane() -> String {
    json!({
        "system": "rolling_disk",
        "surface": {"type": "plane"},
        "disk_radius": 0.2,
        "start": {"x": [0.0, 0.0, 0.0], "heading": [0.0, 1.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "segments": [
            {"duration": 1.0, "controls": {"roll_accel": 0.0, "steer_accel": -0.5}},
            {"duration": 1.0, "controls": {"roll_accel": 3.0, "steer_accel": 0.0}},
            {"duration": 1.0, "controls": {"roll_accel": -3.0, "steer_accel": 0.5}}
        ]
    })
    .to_string()
}

/// Runs `simulate --plot PATH -` on `request`, asserts success, and returns the response
/// JSON (unchanged by `--plot`) and the file's bytes.
fn plot(request: &str, name: &str) -> (serde_json::Value, Vec<u8>) {
    let path = out(name);
    let p = path.to_str().unwrap();
    let run = chaplygin(&["simulate", "--plot", p, "-"], request);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    let plain = chaplygin(&["simulate", "-"], request);
    assert_eq!(run.stdout, plain.stdout, "--plot changed the response");
    let bytes = std::fs::read(&path).expect("the plot file was written");
    let _ = std::fs::remove_file(&path);
    assert!(!bytes.is_empty());
    (serde_json::from_str(&run.stdout).unwrap(), bytes)
}

/// What an SVG holds: its size, its texts, and the number of curves drawn 2 px wide
/// (every series and every legend key).
struct Svg {
    width: u32,
    height: u32,
    texts: Vec<String>,
    wide_polylines: usize,
}

fn parse_svg(bytes: &[u8]) -> Svg {
    let text = std::str::from_utf8(bytes).expect("UTF-8 SVG");
    let doc = roxmltree::Document::parse(text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let number = |a: &str| {
        root.attribute(a)
            .and_then(|v| v.parse().ok())
            .expect("size")
    };
    Svg {
        width: number("width"),
        height: number("height"),
        texts: doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_owned())
            .collect(),
        wide_polylines: doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
            .count(),
    }
}

fn assert_labels(svg: &Svg, labels: &[&str]) {
    for label in labels {
        assert!(
            svg.texts.iter().any(|t| t == label),
            "no legend entry {label:?} in {:?}",
            svg.texts
        );
    }
}

#[test]
fn knife_edge_on_the_torus() {
    let (_, bytes) = plot(&knife_edge_torus(), "knife.svg");
    let svg = parse_svg(&bytes);
    // Six panels in two columns of 640 x 420.
    assert_eq!((svg.width, svg.height), (1280, 1260));
    let series = [
        "x₁", "x₂", "x₃", "γ₁", "γ₂", "γ₃", "σ₁", "σ₂", "σ₃", "V", "ω",
    ];
    assert_labels(&svg, &series);
    assert_labels(&svg, &["path", "start", "end", "switch", "x₃"]);
    // Each time series is drawn once and once more as its legend key; the path panel
    // adds its legend key and at least one run of the path.
    assert!(
        svg.wide_polylines >= 2 * series.len() + 2,
        "{}",
        svg.wide_polylines
    );
}

#[test]
fn rolling_sphere_on_a_sphere_with_body_axes() {
    let (_, bytes) = plot(&rolling_sphere_sphere(), "ball.svg");
    let svg = parse_svg(&bytes);
    // Five panels: three rows.
    assert_eq!((svg.width, svg.height), (1280, 1260));
    let series = [
        "x₁", "x₂", "x₃", "γ₁", "γ₂", "γ₃", "σ₁", "σ₂", "σ₃", "ω₁", "ω₂",
    ];
    assert_labels(&svg, &series);
    assert_labels(&svg, &["path", "start", "end", "switch", "b₁", "b₂", "b₃"]);
    // Plus the path's and the three axes' legend keys, a run of the path, and three
    // axes at each of start, switch and end.
    assert!(
        svg.wide_polylines >= 2 * series.len() + 4 + 1 + 9,
        "{}",
        svg.wide_polylines
    );
}

#[test]
fn rolling_disk_on_the_plane_as_png() {
    let (_, bytes) = plot(&rolling_disk_plane(), "disk.png");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (_, svg) = plot(&rolling_disk_plane(), "disk.svg");
    let svg = parse_svg(&svg);
    assert_labels(&svg, &["u₁", "u₂", "ω_r", "ω_s", "x₁", "x₂", "path"]);
}

#[test]
fn the_same_request_gives_the_same_file() {
    let (_, a) = plot(&knife_edge_torus(), "same-a.svg");
    let (_, b) = plot(&knife_edge_torus(), "same-b.svg");
    assert!(a == b, "two runs of one request drew different files");
}

#[test]
fn a_bad_request_fails_as_without_plot() {
    let bad = [
        json!({"system": "bicycle"}).to_string(),
        knife_edge_torus().replace("\"duration\":4.0", "\"duration\":-1.0"),
        knife_edge_torus().replace("[7.0,0.0,0.0]", "[8.0,0.0,0.0]"),
        "{not json".to_owned(),
    ];
    for request in bad {
        let path = out("bad.svg");
        let with = chaplygin(
            &["simulate", "--plot", path.to_str().unwrap(), "-"],
            &request,
        );
        let without = chaplygin(&["simulate", "-"], &request);
        assert_eq!(with.code, 1, "{}", with.stderr);
        assert_eq!(with.stderr, without.stderr);
        assert_eq!(with.stderr.lines().count(), 1);
        assert!(with.stdout.is_empty());
        assert!(!path.exists(), "a plot was written for a bad request");
    }
}

#[test]
fn plot_usage_errors() {
    let run = chaplygin(&["simulate", "-", "--plot"], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("a value is required for '--plot"),
        "{}",
        run.stderr
    );
    let run = chaplygin(&["simulate", "--plot", "a.svg", "--plot", "b.svg", "-"], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
}

#[test]
fn an_unwritable_plot_path_is_one_line() {
    let dir = out("no-such-dir");
    let path = dir.join("x.svg");
    let run = chaplygin(
        &["simulate", "--plot", path.to_str().unwrap(), "-"],
        &knife_edge_torus(),
    );
    assert_eq!(run.code, 1);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    assert!(
        run.stderr.starts_with("error: --plot: cannot write"),
        "{}",
        run.stderr
    );
}

// ---- chaplygin plan --plot ------------------------------------------------------------

fn example_path(name: &str) -> String {
    common::example(name).to_str().unwrap().to_owned()
}

/// Runs `plan --plot PATH FILE`, asserts success and an unchanged response, and returns
/// the plot's bytes.
fn plan_plot(request_file: &str, name: &str) -> Vec<u8> {
    let path = out(name);
    let run = chaplygin(
        &["plan", "--plot", path.to_str().unwrap(), request_file],
        "",
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    let plain = chaplygin(&["plan", request_file], "");
    assert_eq!(run.stdout, plain.stdout, "--plot changed the response");
    let bytes = std::fs::read(&path).expect("the plot file was written");
    let _ = std::fs::remove_file(&path);
    assert!(!bytes.is_empty());
    bytes
}

#[test]
fn plan_plot_of_the_torus_example_marks_the_goal() {
    let svg = parse_svg(&plan_plot(
        &example_path("plan_knife_edge_torus.json"),
        "plan-torus.svg",
    ));
    // The figure of simulate --plot: six panels in two columns of 640 x 420.
    assert_eq!((svg.width, svg.height), (1280, 1260));
    let series = [
        "x₁", "x₂", "x₃", "γ₁", "γ₂", "γ₃", "σ₁", "σ₂", "σ₃", "V", "ω",
    ];
    assert_labels(&svg, &series);
    assert_labels(&svg, &["path", "start", "goal", "switch"]);
    assert!(
        !svg.texts.iter().any(|t| t == "end"),
        "the goal is marked, not the end"
    );
    assert!(
        svg.wide_polylines >= 2 * series.len() + 2,
        "{}",
        svg.wide_polylines
    );
}

#[test]
fn plan_plot_of_the_ball_on_the_sphere_has_body_axes() {
    let svg = parse_svg(&plan_plot(
        &example_path("plan_rolling_sphere_sphere.json"),
        "plan-ball.svg",
    ));
    let series = [
        "x₁", "x₂", "x₃", "γ₁", "γ₂", "γ₃", "σ₁", "σ₂", "σ₃", "ω₁", "ω₂",
    ];
    assert_labels(&svg, &series);
    assert_labels(&svg, &["path", "start", "goal", "switch", "b₁", "b₂", "b₃"]);
}

#[test]
fn plan_plot_on_an_implicit_surface_as_png() {
    let request = json!({
        "system": "rolling_disk",
        "surface": {"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"},
        "disk_radius": 0.2,
        "start": {"x": [2.0, 0.0, 0.0], "heading": [0.0, 0.0, 1.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "goal": {"x": [0.0, 0.0, 1.0], "heading": [0.0, 1.0, 0.0], "roll_rate": 0.0, "steer_rate": 0.0},
        "step_duration": 1.0
    });
    let file = out("implicit-request.json");
    std::fs::write(&file, request.to_string()).unwrap();
    let png = plan_plot(file.to_str().unwrap(), "plan-implicit.png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = parse_svg(&plan_plot(file.to_str().unwrap(), "plan-implicit.svg"));
    let _ = std::fs::remove_file(&file);
    assert_labels(&svg, &["u₁", "u₂", "ω_r", "ω_s", "path", "goal"]);
}

#[test]
fn a_bad_plan_request_fails_as_without_plot() {
    let torus = common::example_text("plan_knife_edge_torus.json");
    let bad = [
        json!({"system": "bicycle"}).to_string(),
        torus.replace("\"step_duration\": 2.0", "\"step_duration\": -2.0"),
        torus.replace("[5.0, 0.0, 2.0]", "[5.0, 0.0, 2.5]"),
        torus.replace(
            "{\"type\": \"torus\", \"major_radius\": 5.0, \"minor_radius\": 2.0}",
            "{\"type\": \"implicit\", \"phi\": \"(5 - sqrt(x1^2 + x2^2)^2 + x3^2 - 4\"}",
        ),
        json!({
            "system": "knife_edge",
            "surface": {"type": "cylinder", "radius": 1.0},
            "start": {"x": [1.0, 0.0, 0.0], "heading": [0.0, 0.0, 1.0]},
            "goal": {"x": [0.0, 1.0, 2.0], "heading": [-1.0, 0.0, 0.0]},
            "step_duration": 1.0,
            "options": {"planner": "dissertation"}
        })
        .to_string(),
        "{not json".to_owned(),
    ];
    for request in bad {
        let path = out("plan-bad.svg");
        let with = chaplygin(&["plan", "--plot", path.to_str().unwrap(), "-"], &request);
        let without = chaplygin(&["plan", "-"], &request);
        assert_eq!(with.code, 1, "{request}: {}", with.stderr);
        assert_eq!(with.stderr, without.stderr);
        assert_eq!(with.stderr.lines().count(), 1);
        assert!(with.stdout.is_empty());
        assert!(!path.exists(), "a plot was written for a bad request");
    }
}

#[test]
fn plan_plot_usage_errors() {
    let run = chaplygin(&["plan", "-", "--plot"], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("a value is required for '--plot"),
        "{}",
        run.stderr
    );
    let run = chaplygin(&["plan", "--plot", "a.svg", "--plot", "b.svg", "-"], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    let dir = out("plan-no-such-dir");
    let path = dir.join("x.svg");
    let run = chaplygin(
        &[
            "plan",
            "--plot",
            path.to_str().unwrap(),
            &example_path("plan_knife_edge_plane.json"),
        ],
        "",
    );
    assert_eq!(run.code, 1);
    assert!(run.stdout.is_empty());
    assert!(
        run.stderr.starts_with("error: --plot: cannot write"),
        "{}",
        run.stderr
    );
}

/// `--plot` takes a name ending in .svg, .png or .html (any case); anything else, `-`
/// included, is a one-line command-line error (exit 2) before anything runs or is written.
#[test]
fn unknown_plot_formats_and_dash_are_refused() {
    let request = knife_edge_torus();
    for name in ["out.pdf", "out", "-", "out.svg.txt"] {
        let path = if name == "-" {
            PathBuf::from("-")
        } else {
            out(name)
        };
        let run = chaplygin(
            &["simulate", "--plot", path.to_str().unwrap(), "-"],
            &request,
        );
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stdout.is_empty());
        assert_eq!(run.stderr.trim().lines().count(), 1, "{}", run.stderr);
        assert!(
            run.stderr
                .contains("the name must end in .svg, .png or .html"),
            "{}",
            run.stderr
        );
        assert!(!path.exists() || name == "-", "{name} was written");
    }
    let run = chaplygin(&["simulate", "--plot", "-", "-"], &request);
    assert!(
        run.stderr.contains("never to standard output"),
        "{}",
        run.stderr
    );
    assert!(!std::path::Path::new("-").exists());
}

/// `--plot-size WxH` sets the whole figure's size; bad sizes, and a size without
/// `--plot`, are command-line errors.
#[test]
fn plot_size_sets_the_figure_size_and_bad_sizes_are_refused() {
    let request = knife_edge_torus();
    let path = out("sized.svg");
    let p = path.to_str().unwrap();
    let run = chaplygin(
        &["simulate", "--plot", p, "--plot-size", "1000x900", "-"],
        &request,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let svg = parse_svg(&std::fs::read(&path).unwrap());
    let _ = std::fs::remove_file(&path);
    // Six panels in two columns: 500 x 300 each.
    assert_eq!((svg.width, svg.height), (1000, 900));
    for bad in [
        "100x900",
        "1000x0",
        "1000",
        "axb",
        "1000x900x2",
        "99999x900",
        "-1x900",
    ] {
        let run = chaplygin(
            &["simulate", "--plot", p, "--plot-size", bad, "-"],
            &request,
        );
        assert_eq!(run.code, 2, "{bad}: {}", run.stderr);
        assert_eq!(run.stderr.trim().lines().count(), 1, "{}", run.stderr);
        assert!(!path.exists());
    }
    let run = chaplygin(&["simulate", "--plot-size", "1000x900", "-"], &request);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

/// `--plot OUT.html` writes one self-contained page: three.js and its licence, the run's
/// data, no reference to anything outside the page. (That it draws is checked in
/// headless Chromium by scripts/browser_test.py.)
#[test]
fn html_view_is_one_self_contained_page() {
    for (request, name, frame) in [
        (rolling_sphere_sphere(), "ball.HTML", "b₁"),
        (knife_edge_torus(), "knife.html", "γ"),
    ] {
        let (_, bytes) = plot(&request, name);
        let page = String::from_utf8(bytes).unwrap();
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(page.contains("Copyright © 2010-2024 three.js authors"));
        assert!(page.contains("id=\"chaplygin-data\""));
        assert!(page.contains(frame));
        for outside in ["src=\"http", "href=\"http", "src=\"//", "@import"] {
            assert!(!page.contains(outside), "{outside}");
        }
        assert_eq!(page.matches("<script").count(), 3);
    }
}

/// The number of times in the data of an HTML view (its `"times"` array).
fn html_times(page: &str) -> usize {
    let start = page.find("\"times\":[").unwrap() + "\"times\":[".len();
    let end = start + page[start..].find(']').unwrap();
    page[start..end].split(',').count()
}

/// `--plot-samples N` sets how many samples the figure draws (the response is
/// unchanged); fewer than 2, more than 10^6, a non-number and the option without
/// `--plot` are command-line errors.
#[test]
fn plot_samples_sets_the_figure_resolution() {
    let request = knife_edge_torus();
    let path = out("samples.html");
    let p = path.to_str().unwrap();
    let mut responses = Vec::new();
    for (args, times) in [
        (&["--plot-samples", "50"][..], 51),
        (&[][..], 601),
        // Start, t = 5 and 10, and the segment ends t = 4 and 6 off that grid.
        (&["--plot-samples", "2"][..], 5),
    ] {
        let run = chaplygin(
            &[&["simulate", "--plot", p][..], args, &["-"]].concat(),
            &request,
        );
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        let page = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        // The samples and the start (the segment ends 4 and 6 lie on the grids of 50
        // and 600).
        assert_eq!(html_times(&page), times, "{args:?}");
        responses.push(run.stdout);
    }
    assert!(responses.windows(2).all(|w| w[0] == w[1]));
    for bad in ["1", "0", "-5", "1000001", "many", "2.5"] {
        let run = chaplygin(
            &["simulate", "--plot", p, "--plot-samples", bad, "-"],
            &request,
        );
        assert_eq!(run.code, 2, "{bad}: {}", run.stderr);
        assert_eq!(run.stderr.trim().lines().count(), 1, "{}", run.stderr);
        assert!(run.stderr.contains("--plot-samples"), "{}", run.stderr);
        assert!(!path.exists());
    }
    let run = chaplygin(&["simulate", "--plot-samples", "50", "-"], &request);
    assert_eq!(run.code, 2, "{}", run.stderr);
}
