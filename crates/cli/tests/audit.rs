//! `chaplygin audit`: the table, the JSON report, `--fail-on-deficient`, and the help of
//! every option with its default.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn chaplygin(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_chaplygin"))
        .args(args)
        .output()
        .expect("runs")
}

fn spec(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("chaplygin-audit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_full_rank_system_passes_and_the_equal_radius_ball_fails_on_demand() {
    let knife = spec(
        "knife.json",
        r#"{"system": "knife_edge", "surface": {"type": "torus"}}"#,
    );
    let ball = spec(
        "ball.json",
        r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 1}"#,
    );
    let out = chaplygin(&["audit", "--samples", "300", "--fail-on-deficient", &knife]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("| torus(R=2, r=1) | - | 3 | 1 | 300 | 3..3 |"),
        "{table}"
    );
    // Deficient, reported but exit 0 without the flag.
    let out = chaplygin(&["audit", "--samples", "200", &ball]);
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout).unwrap().contains("NOT FULL"));
    // With it: exit 1, one line naming the row.
    let json = std::env::temp_dir().join(format!("chaplygin-audit-{}.json", std::process::id()));
    let out = chaplygin(&[
        "audit",
        "--samples",
        "200",
        "--fail-on-deficient",
        "--json",
        json.to_str().unwrap(),
        &knife,
        &ball,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--fail-on-deficient")
            && err.contains("rolling_sphere on sphere(R=1) (ball_radius=1)"),
        "{err}"
    );
    assert!(!err.contains("knife_edge"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["rows"].as_array().map(Vec::len), Some(2));
}

#[test]
fn bad_options_are_command_line_errors_naming_the_valid_range() {
    for (args, says) in [
        (
            &["audit", "--shard", "2/2"][..],
            "I is 0-based, from 0 to 1",
        ),
        (&["audit", "--tolerance", "2"], "(0, 1)"),
        (&["audit", "--samples", "x"], "--samples"),
    ] {
        let out = chaplygin(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(says),
            "{args:?}"
        );
    }
    let out = chaplygin(&["audit", "--samples", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        err.contains("samples: 0: the audit needs at least 1 sample"),
        "{err}"
    );
}

#[test]
fn the_help_describes_every_option_with_its_default() {
    let out = chaplygin(&["audit", "--help"]);
    let help = String::from_utf8(out.stdout).unwrap();
    for shown in [
        "--samples <N>",
        "[default: 100000]",
        "--tolerance <TOL>",
        "[default: 1e-8]",
        "--shard <I/N>",
        "0-based",
        "[default: 0/1]",
        "--keep-margins",
        "--threads <T>",
        "[default: 0]",
        "--fail-on-deficient",
        "--depth <K>",
        "--seed <S>",
        "--json <OUT>",
    ] {
        assert!(help.contains(shown), "the help lacks {shown}: {help}");
    }
}

/// The table without its timing column (the last).
fn untimed(stdout: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| l.rsplitn(3, '|').nth(2).unwrap_or(l).to_owned())
        .collect()
}

#[test]
fn an_implicit_surface_box_in_the_system_file_shape_is_the_same_box() {
    let surface = |sample_box: &str| {
        format!(
            r#"{{"system": "knife_edge", "surface": {{"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1", "sample_box": {sample_box}}}}}"#
        )
    };
    // One file name for both: the row names its spec file.
    let run = |sample_box: &str| {
        let path = spec("box.json", &surface(sample_box));
        chaplygin(&["audit", &path, "--samples", "200", "--threads", "1"])
    };
    let a = run("[[-2, 2], [-1, 1], [-1, 1]]");
    let b = run(r#"{"x1": [-2, 2], "x2": [-1, 1], "x3": [-1, 1]}"#);
    assert!(a.status.success() && b.status.success());
    assert_eq!(untimed(&a.stdout), untimed(&b.stdout));
    let missing = spec(
        "missing.json",
        &surface(r#"{"x1": [-2, 2], "x2": [-1, 1]}"#),
    );
    let refused = chaplygin(&["audit", &missing]);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("surface.sample_box") && stderr.contains("x3"),
        "{stderr}"
    );
}

#[test]
fn a_depth_over_the_bracket_limit_is_refused_before_anything_is_built() {
    let heisenberg = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/systems/heisenberg.json"
    );
    let refused = chaplygin(&["audit", heisenberg, "--depth", "30", "--samples", "10"]);
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("--depth") && stderr.contains("Witt"),
        "{stderr}"
    );
    let raised = chaplygin(&[
        "audit",
        heisenberg,
        "--depth",
        "4",
        "--max-brackets",
        "5",
        "--samples",
        "10",
    ]);
    assert_eq!(
        raised.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&raised.stderr)
    );
    let within = chaplygin(&["audit", heisenberg, "--depth", "4", "--samples", "10"]);
    assert!(
        within.status.success(),
        "{}",
        String::from_utf8_lossy(&within.stderr)
    );
}
