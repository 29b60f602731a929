//! Tallies of the `general_planners` harness (for docs/reliability.md):
//! `cargo test -p chaplygin-robust --release --test general_tally -- --nocapture`.
//! `TALLY_DIR=<dir>` tallies the inputs in a directory (default: the committed corpus);
//! `TALLY_RANDOM=<n>` adds `n` pseudo-random inputs (fixed seed); `TALLY_VERBOSE=1`
//! prints every decoded request and its outcome.
//!
//! Every tally asserts that there were inputs and no violation. The tally of the
//! committed corpus also asserts its measured outcomes as bounds (below).
#![allow(clippy::panic, clippy::print_stderr)] // a test reports by printing and panicking

use chaplygin_robust::harness::general::{Outcome, general_planners_explained};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn inputs() -> Vec<(String, Vec<u8>)> {
    let dir = std::env::var("TALLY_DIR").map_or_else(
        |_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/general_planners"),
        PathBuf::from,
    );
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&dir) {
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            if let Ok(d) = std::fs::read(&f) {
                out.push((f.display().to_string(), d));
            }
        }
    }
    let n: usize = std::env::var("TALLY_RANDOM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for i in 0..n {
        let mut d = vec![0u8; 96];
        for b in &mut d {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *b = state as u8;
        }
        out.push((format!("random {i}"), d));
    }
    out
}

/// The committed corpus (157 inputs), measured: reached 112, `BallNotConverged` 14,
/// `Geodesic(NotConverged)` 5, `ZeroDurationStep` 26, no work bound hit, none skipped,
/// no violation (9 s in the test profile on a loaded machine). Asserted: at least as many
/// reached and at most as many solver failures (an input that reached its goal and no
/// longer does is a regression; one that newly reaches it is not), exactly the 26
/// empty time slots the inputs ask for, and no work bound or skipped input.
const CORPUS_REACHED: usize = 112;
const CORPUS_BALL_NOT_CONVERGED: usize = 14;
const CORPUS_GEODESIC_NOT_CONVERGED: usize = 5;
const CORPUS_ZERO_DURATION_STEP: usize = 26;

#[test]
fn general_planners_tally() {
    let mut tally: BTreeMap<Outcome, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    let begin = Instant::now();
    let all = inputs();
    let verbose = std::env::var("TALLY_VERBOSE").is_ok();
    for (name, data) in &all {
        let t = Instant::now();
        let (outcome, what) = general_planners_explained(data);
        let dt = t.elapsed();
        if verbose {
            eprintln!("{name} ({dt:.2?}): {outcome:?}: {what}");
        }
        match outcome {
            Ok(o) => *tally.entry(o).or_default() += 1,
            Err(v) => failures.push(format!("{name}: {v}")),
        }
        if dt > slowest.0 {
            slowest = (dt, name.clone());
        }
    }
    eprintln!(
        "{} inputs in {:.2?}, slowest {:.2?} ({})",
        all.len(),
        begin.elapsed(),
        slowest.0,
        slowest.1
    );
    for (o, n) in &tally {
        eprintln!("{o:?}: {n}");
    }
    eprintln!("violations: {}", failures.len());
    for f in &failures {
        eprintln!("{f}");
    }
    assert!(!all.is_empty(), "no input to tally");
    assert!(failures.is_empty(), "{} violations", failures.len());
    let custom =
        std::env::var_os("TALLY_DIR").is_some() || std::env::var_os("TALLY_RANDOM").is_some();
    if !custom {
        let count = |o: Outcome| tally.get(&o).copied().unwrap_or(0);
        let figures = format!("{tally:?}");
        assert!(count(Outcome::Reached) >= CORPUS_REACHED, "{figures}");
        assert!(
            count(Outcome::BallNotConverged) <= CORPUS_BALL_NOT_CONVERGED,
            "{figures}"
        );
        assert!(
            count(Outcome::GeodesicNotConverged) <= CORPUS_GEODESIC_NOT_CONVERGED,
            "{figures}"
        );
        assert_eq!(
            count(Outcome::ZeroDurationStep),
            CORPUS_ZERO_DURATION_STEP,
            "{figures}"
        );
        assert_eq!(count(Outcome::WorkBound), 0, "{figures}");
        assert_eq!(count(Outcome::Skipped), 0, "{figures}");
    }
}
