//! cargo-fuzz target `plan_request`: the harness `chaplygin_robust::harness::plan_request` (shared with the
//! corpus replay test `crates/robust/tests/replay.rs`); a violation is a crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::plan_request(data) {
        panic!("{v}");
    }
});
