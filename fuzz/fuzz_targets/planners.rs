//! cargo-fuzz target `planners`: the harness `chaplygin_robust::harness::planners` (shared with the
//! corpus replay test `crates/robust/tests/replay.rs`); a violation is a crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::planners(data) {
        panic!("{v}");
    }
});
