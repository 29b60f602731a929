//! cargo-fuzz target `general_planners`: the harness
//! `chaplygin_robust::harness::general_planners` (the planners on any surface; shared with
//! the corpus replay test `crates/robust/tests/replay.rs`); a violation is a crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::general_planners(data) {
        panic!("{v}");
    }
});
