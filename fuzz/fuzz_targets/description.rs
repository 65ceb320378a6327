#![no_main]
//! Fuzz target `description`: the body is `dss::fuzzing::description`, which the corpus replay test calls too.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dss::fuzzing::description(data);
});
