//! Replays every committed fuzz corpus entry (`fuzz/corpus/<target>/*`) through the
//! harness of its target, so that CI catches a regression without running the fuzzer.
//! Also the regression inputs of past findings (`fuzz/regressions/<target>/*`).
#![allow(clippy::panic)] // a test reports its failures by panicking

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

fn replay(dir: &str) -> usize {
    let mut count = 0;
    let mut failures = Vec::new();
    for (target, harness) in chaplygin_robust::TARGETS {
        let path = root().join(dir).join(target);
        let Ok(entries) = std::fs::read_dir(&path) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for file in files {
            let Ok(data) = std::fs::read(&file) else {
                continue;
            };
            count += 1;
            if let Err(v) = harness(&data) {
                failures.push(format!("{}: {v}", file.display()));
            }
        }
    }
    if !failures.is_empty() {
        panic!(
            "{} of {count} inputs fail:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }
    count
}

#[test]
fn corpora_replay_clean() {
    let n = replay("corpus");
    eprintln!("replayed {n} corpus entries");
}

#[test]
fn regressions_replay_clean() {
    let n = replay("regressions");
    eprintln!("replayed {n} regression inputs");
}
