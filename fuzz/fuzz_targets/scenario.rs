//! Arbitrary bytes as a scenario file: parse, validate, print back, and run a few hundred
//! steps. No input may panic, hang or put a non-finite number into the outputs; the property
//! is `crates/pmabc-sim/tests/support/robustness.rs`, shared with the proptest twin
//! `crates/pmabc-sim/tests/robustness.rs`.
#![no_main]

#[allow(dead_code)]
#[path = "../../crates/pmabc-sim/tests/support/robustness.rs"]
mod robustness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = robustness::check(data);
});
