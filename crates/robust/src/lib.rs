//! # chaplygin-robust
//!
//! The fuzz harnesses of chaplygin, one `pub fn target(data: &[u8]) -> Result<(), Violation>`
//! per cargo-fuzz target. They are called by the libFuzzer targets in `fuzz/` (outside
//! the workspace; a [`Violation`] there is turned into a crash) and by the replay test
//! `tests/replay.rs`, which runs every committed corpus entry under `fuzz/corpus/` so
//! CI catches a regression without fuzzing. One copy of each harness, shared by both.
//!
//! A harness never panics by itself: a panic can only come from the code under test.
//! What a harness checks (the bar of issue 7: no crash, panic, hang or NaN output):
//!
//! - [`harness::expr`]: the expression parser; a parsed expression prints to text that
//!   parses back to the same value, and differentiates.
//! - [`harness::system_file`]: `chaplygin_api::audit::System` (system files and built-in
//!   requests): an error or a consistent system.
//! - [`harness::simulate_request`], [`harness::plan_request`]: the `chaplygin simulate`
//!   and `chaplygin plan` requests, parsed and run (with a small step limit): the response
//!   is valid JSON without non-finite numbers, an error is one line.
//! - [`harness::so3_log`]: `so3::log` on any finite 3x3 matrix is finite, has norm at most
//!   `pi`, and inverts `exp` on rotations.
//! - [`harness::planners`]: the dissertation's planners on structured random valid inputs
//!   (via `arbitrary`), near-degenerate ones included: the goal is reached or a documented
//!   typed error is returned.
//! - [`harness::general_planners`]: the planners on any surface (geodesic three-step plans,
//!   the solved 11-roll ball plan) on the ellipsoid, torus, hyperboloid and a formula
//!   surface: the goal is reached (rechecked from the final state) or a documented typed
//!   error is returned.
//! - [`harness::lie_commands`]: `brackets`, `stlc`, `growth` and the audit with any
//!   command line (read by the binary's clap definitions) and any spec: a one-line
//!   error, or a report that is not empty and prints no non-finite number.

pub mod harness;

/// A property a harness checks that failed, with what was seen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{target}: {what}")]
pub struct Violation {
    /// The harness.
    pub target: &'static str,
    /// What went wrong, with the numbers.
    pub what: String,
}

impl Violation {
    pub(crate) fn new(target: &'static str, what: impl Into<String>) -> Self {
        Self {
            target,
            what: what.into(),
        }
    }
}

/// A harness: the bytes of one input, `Ok` or what failed.
pub type Harness = fn(&[u8]) -> Result<(), Violation>;

/// The fuzz targets by name (the directory names under `fuzz/corpus/`) and their harness.
pub const TARGETS: &[(&str, Harness)] = &[
    ("expr", harness::expr),
    ("system_file", harness::system_file),
    ("simulate_request", harness::simulate_request),
    ("plan_request", harness::plan_request),
    ("so3_log", harness::so3_log),
    ("planners", harness::planners),
    ("general_planners", harness::general_planners),
    ("lie_commands", harness::lie_commands),
];

/// `options[k mod N]`: one of a fixed list of options chosen by a fuzzed number.
pub(crate) fn pick<T: Copy, const N: usize>(options: [T; N], k: usize) -> T {
    const { assert!(N > 0, "pick from a non-empty list") };
    #[allow(
        clippy::indexing_slicing,
        reason = "k % N < N, and N > 0 at compile time"
    )]
    options[k % N]
}
