#![no_main]
//! Fuzz target `protocol`: the body is `dss_rt::fuzzing::protocol`, which the corpus replay test calls too.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dss_rt::fuzzing::protocol(data);
});
