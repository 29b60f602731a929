//! cargo-fuzz target `system_file`: the harness `chaplygin_robust::harness::system_file` (shared with the
//! corpus replay test `crates/robust/tests/replay.rs`); a violation is a crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::system_file(data) {
        panic!("{v}");
    }
});
