//! Replays every committed fuzz corpus entry (`fuzz/corpus/<target>/*`) through the
//! harness of its target, so that CI catches a regression without running the fuzzer.
//! Also the regression inputs of past findings (`fuzz/regressions/<target>/*`).
//!
//! A replay that finds nothing to replay fails: every target has a non-empty corpus, the
//! targets with past findings have non-empty regression folders, and a folder named after
//! no target (which no harness would replay) is an error.
#![allow(clippy::panic)] // a test reports its failures by panicking

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The targets with inputs of past findings in `fuzz/regressions/`.
const REGRESSION_TARGETS: &[&str] = &["expr", "general_planners", "planners", "so3_log"];

/// The names of the sub-folders of `dir`.
fn folders(dir: &Path) -> Vec<String> {
    let entries =
        std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    let mut names: Vec<String> = entries
        .map(|e| e.unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display())))
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Replays `fuzz/<dir>/<target>/*` for each of `expected` (each must exist and hold at
/// least one input); returns the number of inputs replayed per target.
fn replay(dir: &str, expected: &[&str]) -> BTreeMap<String, usize> {
    let base = root().join(dir);
    let unknown: Vec<String> = folders(&base)
        .into_iter()
        .filter(|f| !chaplygin_robust::TARGETS.iter().any(|(t, _)| t == f))
        .collect();
    assert!(
        unknown.is_empty(),
        "fuzz/{dir} has folders of no target (never replayed): {unknown:?}"
    );
    let mut counts = BTreeMap::new();
    let mut failures = Vec::new();
    for (target, harness) in chaplygin_robust::TARGETS {
        let path = base.join(target);
        if !expected.contains(target) && !path.exists() {
            continue;
        }
        let entries = std::fs::read_dir(&path)
            .unwrap_or_else(|e| panic!("fuzz/{dir}/{target} is expected: {e}"));
        let mut files: Vec<PathBuf> = entries
            .map(|e| e.unwrap_or_else(|e| panic!("cannot list {}: {e}", path.display())))
            .map(|e| e.path())
            .collect();
        files.sort();
        for file in &files {
            let data = std::fs::read(file)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
            if let Err(v) = harness(&data) {
                failures.push(format!("{}: {v}", file.display()));
            }
        }
        assert!(!files.is_empty(), "fuzz/{dir}/{target} holds no input");
        counts.insert((*target).to_string(), files.len());
    }
    if !failures.is_empty() {
        let total: usize = counts.values().sum();
        panic!(
            "{} of {total} inputs fail:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }
    counts
}

#[test]
fn corpora_replay_clean() {
    let targets: Vec<&str> = chaplygin_robust::TARGETS.iter().map(|(t, _)| *t).collect();
    let counts = replay("corpus", &targets);
    assert_eq!(counts.len(), targets.len(), "{counts:?}");
    eprintln!("replayed corpus entries: {counts:?}");
}

#[test]
fn regressions_replay_clean() {
    let counts = replay("regressions", REGRESSION_TARGETS);
    eprintln!("replayed regression inputs: {counts:?}");
}
