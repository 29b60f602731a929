//! `chaplygin brackets` and `chaplygin stlc` (the real binary): brackets printed and
//! evaluated with their rank, Sussmann's two cases of issue 3, and one-line errors that
//! name the field and the position.
#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic
)]

mod common;
use common::chaplygin;
use serde_json::{Value, json};

const HEISENBERG: &str = r#"{ "name": "heisenberg",
  "state": ["x", "y", "z"],
  "parameters": {"a": 1.0},
  "drift": ["0", "0", "0"],
  "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]],
  "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
  "equilibrium": {"x": 0, "y": 0, "z": 0} }"#;

fn ok(args: &[&str], stdin: &str) -> String {
    let run = chaplygin(args, stdin);
    assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    run.stdout
}

fn json_of(args: &[&str], stdin: &str) -> Value {
    serde_json::from_str(&ok(args, stdin)).expect("JSON")
}

fn refused(args: &[&str], stdin: &str, code: i32, needles: &[&str]) {
    let run = chaplygin(args, stdin);
    assert_eq!(run.code, code, "{args:?}: {} {}", run.stdout, run.stderr);
    assert!(run.stdout.is_empty(), "{}", run.stdout);
    assert_eq!(run.stderr.lines().count(), 1, "{:?}", run.stderr);
    assert!(!run.stderr.contains("panicked"));
    for needle in needles {
        assert!(
            run.stderr.contains(needle),
            "{:?} lacks {needle:?}",
            run.stderr
        );
    }
}

/// The rank reported by `brackets --json --at ..`.
fn rank(spec: &str, depth: &str, at: &str) -> u64 {
    let v = json_of(
        &["brackets", "-", "--depth", depth, "--at", at, "--json"],
        spec,
    );
    v["rank"]["summary"]["rank"].as_u64().expect("rank")
}

#[test]
fn heisenberg_brackets_their_values_and_rank() {
    let text = ok(
        &["brackets", "-", "--depth", "1", "--at", "x=0.3,y=-0.1"],
        HEISENBERG,
    );
    assert!(
        text.starts_with("heisenberg (state x, y, z), depth 1"),
        "{text}"
    );
    // [g1, g2] = (0, 0, a), the parameter kept symbolic in the printed formula.
    assert!(
        text.lines()
            .any(|l| l.starts_with("[g1,g2]") && l.ends_with("= (0, 0, a)")),
        "{text}"
    );
    assert!(text.contains("rank 3 of 3"), "{text}");
    let v = json_of(
        &[
            "brackets",
            "-",
            "--depth",
            "1",
            "--at",
            "x=0.3,y=-0.1",
            "--json",
        ],
        HEISENBERG,
    );
    assert_eq!(v["system"], "heisenberg");
    let brackets = v["brackets"].as_array().expect("brackets");
    let g1g2 = brackets
        .iter()
        .find(|b| b["bracket"] == "[g1,g2]")
        .expect("[g1,g2] listed");
    assert_eq!(g1g2["control_degrees"], json!([1, 1]));
    // Its value at q is (0, 0, a) = (0, 0, 1) exactly (constants only).
    assert_eq!(g1g2["value"], json!([0.0, 0.0, 1.0]));
    // g1 at (0.3, -0.1, 0) = (1, 0, -a y / 2) = (1, 0, 0.05) to rounding (1e-15).
    let g1 = brackets.iter().find(|b| b["bracket"] == "g1").expect("g1");
    let z = g1["value"][2].as_f64().expect("number");
    assert!((z - 0.05).abs() < 1e-15, "{z}");
    assert_eq!(v["rank"]["summary"]["rank"], 3);
    assert_eq!(v["at"], json!([0.3, -0.1, 0.0]));
    // Without --at: symbolic only.
    let v = json_of(&["brackets", "-", "--depth", "1", "--json"], HEISENBERG);
    assert!(v["rank"].is_null() && v["at"].is_null());
}

#[test]
fn a_system_that_is_not_controllable_and_one_that_needs_depth_two() {
    let flat = r#"{"name": "flat", "state": ["x", "y", "z"],
        "controls": [["1", "0", "0"], ["0", "1", "0"]]}"#;
    for depth in ["1", "2", "3"] {
        assert_eq!(rank(flat, depth, "x=0.2,y=0.1,z=0"), 2, "depth {depth}");
    }
    let deep = r#"{"name": "deep", "state": ["x", "y", "z"],
        "controls": [["1", "0", "0"], ["0", "1", "x^2"]]}"#;
    assert_eq!(rank(deep, "1", "x=0,y=0,z=0"), 2);
    assert_eq!(rank(deep, "2", "x=0,y=0,z=0"), 3);
}

#[test]
fn built_in_systems_by_request() {
    let knife = r#"{"system": "knife_edge", "surface": {"type": "torus", "major_radius": 5, "minor_radius": 2}}"#;
    // `--at ""`: the first seeded sample of Q itself (a point off Q is refused below).
    let v = json_of(
        &["brackets", "-", "--depth", "1", "--at", "", "--json"],
        knife,
    );
    assert_eq!(v["rank"]["summary"]["rank"], 3, "{v}");
    let implicit = r#"{"system": "knife_edge", "surface": {"type": "implicit",
        "phi": "x1^2/4 + x2^2 + x3^2 - 1", "sample_box": [[-2,2],[-1,1],[-1,1]]}}"#;
    let v = json_of(
        &["brackets", "-", "--depth", "1", "--at", "", "--json"],
        implicit,
    );
    assert_eq!(v["rank"]["summary"]["rank"], 3, "{v}");
}

#[test]
fn sussmann_not_shown_and_holds() {
    let bad = r#"{"name": "x2' = x1^2", "state": ["x1", "x2"], "drift": ["0", "x1^2"],
        "controls": [["1", "0"]], "equilibrium": {"x1": 0, "x2": 0}}"#;
    let text = ok(&["stlc", "-", "--depth", "3"], bad);
    assert!(text.contains("verdict: not shown"), "{text}");
    assert!(text.contains("[g1,[g1,f]]"), "{text}");
    let v = json_of(&["stlc", "-", "--depth", "3", "--json"], bad);
    assert_eq!(v["verdict"], "not shown", "{v}");
    for surface in [
        json!({"type": "plane"}),
        json!({"type": "sphere", "radius": 2.0}),
    ] {
        let disk = json!({"system": "rolling_disk", "surface": surface, "disk_radius": 0.2});
        let text = ok(
            &[
                "stlc",
                "-",
                "--depth",
                "3",
                "--at",
                "roll_rate=0,steer_rate=0",
            ],
            &disk.to_string(),
        );
        assert!(
            text.contains("verdict: sufficient condition holds"),
            "{text}"
        );
    }
    let text = ok(&["stlc", "-", "--depth", "2"], HEISENBERG);
    assert!(text.contains("holds"), "{text}");
}

#[test]
fn errors_name_the_field_and_the_position() {
    let typo = HEISENBERG.replace("a*x/2", "a*w/2");
    refused(
        &["brackets", "-", "--depth", "1"],
        &typo,
        1,
        &[
            "standard input: ",
            "controls[1][2]",
            "at position 2",
            "unknown symbol `w`",
        ],
    );
    let phi = r#"{"system": "knife_edge", "surface": {"type": "implicit",
        "phi": "x1^2/4 + x2^2 + x4^2 - 1", "sample_box": [[-2,2],[-1,1],[-1,1]]}}"#;
    refused(
        &["brackets", "-"],
        phi,
        1,
        &["surface.phi", "at position 16", "x4"],
    );
    refused(
        &["brackets", "-", "--at", "q=1"],
        HEISENBERG,
        2,
        &["`q` is not a state", "x, y, z"],
    );
    refused(
        &["brackets", "-", "--at", "x=one"],
        HEISENBERG,
        2,
        &["--at x", "one"],
    );
    refused(
        &["brackets", "-", "--depth", "two"],
        HEISENBERG,
        2,
        &["--depth", "two"],
    );
    refused(
        &["brackets", "-", "--deep", "2"],
        HEISENBERG,
        2,
        &["unexpected argument '--deep'", "--depth"],
    );
    refused(&["stlc"], "", 2, &["required", "SPEC.json"]);
    for tolerance in ["0", "-1", "1", "2", "nan", "1e400"] {
        refused(
            &["brackets", "-", "--tolerance", tolerance],
            HEISENBERG,
            2,
            &["--tolerance", "in (0, 1)", tolerance],
        );
    }
    refused(
        &["brackets", "-", "--at", "=1"],
        HEISENBERG,
        2,
        &["expected name=value", "`=1`"],
    );
    refused(
        &["brackets", "-", "--at", "x=1", "--at", "y=2"],
        HEISENBERG,
        2,
        &["--at", "cannot be used multiple times"],
    );
    refused(
        &["brackets", "-", "--depth", "-1"],
        HEISENBERG,
        2,
        &["--depth", "-1"],
    );
    let no_eq = r#"{"name": "flat", "state": ["x", "y"], "controls": [["1", "0"]]}"#;
    refused(&["stlc", "-"], no_eq, 1, &["no equilibrium", "--at"]);
    let knife = r#"{"system": "knife_edge", "surface": {"type": "torus", "major_radius": 5, "minor_radius": 2}}"#;
    refused(
        &["brackets", "-", "--at", "x1=9"],
        knife,
        1,
        &["--at", "off Q"],
    );
    refused(
        &["brackets", "/no/such/spec.json"],
        "",
        1,
        &["cannot read", "/no/such/spec.json"],
    );
}

#[test]
fn help() {
    for args in [
        &["help", "brackets"][..],
        &["brackets", "--help"],
        &["stlc", "-h"],
    ] {
        let text = ok(args, "");
        for word in ["--depth", "--at", "--json", "equilibrium", "implicit"] {
            assert!(text.contains(word), "{args:?} lacks {word}");
        }
    }
    let top = ok(&["--help"], "");
    assert!(top.contains("chaplygin brackets") && top.contains("chaplygin stlc"));
}

/// A depth whose basis is too large is refused before anything is built, naming the
/// count; `--max-brackets` raises the limit, and 0 is not a limit.
#[test]
fn a_depth_beyond_the_bracket_limit_is_refused_up_front() {
    let spec = r#"{"system": "knife_edge", "surface": {"type": "plane"}}"#;
    let run = chaplygin(&["brackets", "-", "--depth", "100000"], spec);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    assert!(run.stderr.contains("--depth"), "{}", run.stderr);
    assert!(
        run.stderr.contains("more than 1e308 brackets"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("--max-brackets"), "{}", run.stderr);
    // Two fields, words up to length 12: 747 brackets; a limit of 300 refuses them.
    let run = chaplygin(
        &["brackets", "-", "--depth", "11", "--max-brackets", "300"],
        spec,
    );
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("11 gives 747 brackets"),
        "{}",
        run.stderr
    );
    let run = chaplygin(&["stlc", "-", "--depth", "100000"], spec);
    assert_eq!(run.code, 2, "{}", run.stderr);
    let run = chaplygin(&["brackets", "-", "--max-brackets", "0"], spec);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("--max-brackets"), "{}", run.stderr);
}

#[test]
fn a_bracket_singular_at_the_point_is_refused_by_both_commands() {
    // f = (1/x, 0) at x = 0: infinite there; no rank and no verdict can be given.
    let singular = r#"{"name": "inv", "state": ["x", "y"], "drift": ["1/x", "0"],
        "controls": [["0", "1"]], "equilibrium": {"x": 0, "y": 0}}"#;
    refused(
        &["stlc", "-"],
        singular,
        1,
        &["the bracket f is not finite at this point"],
    );
    refused(
        &["brackets", "-", "--at", ""],
        singular,
        1,
        &["--at", "the bracket f is not finite at this point"],
    );
    refused(
        &["brackets", "-"],
        r#"{"name": "e", "state": [], "controls": []}"#,
        1,
        &["state: [] is empty"],
    );
}

#[test]
fn stlc_without_equilibrium_tells_a_built_in_request_to_use_at() {
    // A built-in request refuses an "equilibrium" field: the hint must not ask for one.
    refused(
        &["stlc", "-"],
        r#"{"system": "rolling_disk", "surface": {"type": "sphere"}, "disk_radius": 0.25}"#,
        1,
        &[
            "no equilibrium: a built-in system has none of its own",
            "--at",
            "roll_rate",
        ],
    );
    let run = chaplygin(
        &["stlc", "-", "--at", "roll_rate=0,steer_rate=0"],
        r#"{"system": "rolling_disk", "surface": {"type": "sphere"}, "disk_radius": 0.25}"#,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    refused(
        &["stlc", "-"],
        r#"{"name": "u", "state": ["x"], "controls": [["1"]]}"#,
        1,
        &["give \"equilibrium\" in the file or --at"],
    );
}
