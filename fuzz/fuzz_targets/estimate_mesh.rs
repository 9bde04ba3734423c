//! Estimation on a parsed mesh: the bytes are read as an OFF file (the densest text format
//! for a fuzzer to mutate), and a mesh that loads is oriented and estimated with the one-ring
//! fit and the default M-estimation. Every vertex gets a status, every value is finite, and
//! a value is missing only where the status says so.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    curvest_fuzz::check_estimate(data);
});
