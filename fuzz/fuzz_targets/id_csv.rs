#![no_main]
//! Fuzz target `id_csv`: the body is `dss_analysis::identification::fuzzing::id_csv`, which the corpus replay test calls too.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dss_analysis::identification::fuzzing::id_csv(data);
});
