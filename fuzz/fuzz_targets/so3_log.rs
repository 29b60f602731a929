//! cargo-fuzz target `so3_log`: the harness `chaplygin_robust::harness::so3_log` (shared with the
//! corpus replay test `crates/robust/tests/replay.rs`); a violation is a crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::so3_log(data) {
        panic!("{v}");
    }
});
