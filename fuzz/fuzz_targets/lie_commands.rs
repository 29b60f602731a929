//! cargo-fuzz target `lie_commands`: the harness `chaplygin_robust::harness::lie_commands`
//! (shared with the corpus replay test `crates/robust/tests/replay.rs`); a violation is a
//! crash.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(v) = chaplygin_robust::harness::lie_commands(data) {
        panic!("{v}");
    }
});
