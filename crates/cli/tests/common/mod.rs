//! Runs the real `chaplygin` binary.
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// What a run printed and how it ended.
pub(crate) struct Run {
    pub(crate) code: i32,
    pub(crate) stdout: String,
    pub(crate) stderr: String,
}

/// `chaplygin ARGS...` with `stdin` on standard input.
pub(crate) fn chaplygin(args: &[&str], stdin: &str) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_chaplygin"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn chaplygin");
    // A command that fails early may close its stdin first: ignore a broken pipe.
    let _ = child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes());
    let out = child.wait_with_output().expect("wait for chaplygin");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("utf-8 stderr"),
    }
}

/// `chaplygin simulate -` with `request` on standard input.
pub(crate) fn simulate(request: &str) -> Run {
    chaplygin(&["simulate", "-"], request)
}

/// Runs `request`, asserts success and returns the parsed response.
pub(crate) fn simulate_ok(request: &str) -> serde_json::Value {
    let run = simulate(request);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    parse_response(&run.stdout)
}

/// Parses a response and checks that it holds no `null` (a NaN would print as one).
pub(crate) fn parse_response(text: &str) -> serde_json::Value {
    assert!(!text.contains("null"), "null in the response: {text}");
    serde_json::from_str(text).expect("the response is JSON")
}

/// Asserts a bad-input failure: exit 1, nothing on stdout, one line on stderr holding
/// every one of `needles`.
pub(crate) fn assert_rejected(request: &str, needles: &[&str]) {
    let run = simulate(request);
    assert_eq!(run.code, 1, "stdout: {} stderr: {}", run.stdout, run.stderr);
    assert!(run.stdout.is_empty(), "stdout: {}", run.stdout);
    assert_eq!(run.stderr.lines().count(), 1, "stderr: {:?}", run.stderr);
    assert!(run.stderr.starts_with("error: "), "stderr: {}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "stderr: {}", run.stderr);
    for needle in needles {
        assert!(
            run.stderr.contains(needle),
            "stderr {:?} does not mention {needle:?}",
            run.stderr
        );
    }
}

/// The path of a shipped example request.
pub(crate) fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// The text of a shipped example request.
pub(crate) fn example_text(name: &str) -> String {
    std::fs::read_to_string(example(name)).expect("read example")
}

/// A JSON array of numbers as a vector.
pub(crate) fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}
