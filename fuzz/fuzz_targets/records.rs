#![no_main]
//! Fuzz target `records`: the body is `dss_motion::fuzzing::records`, which the corpus replay test calls too.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dss_motion::fuzzing::records(data);
});
