//! The entry point of the fuzz target `id_csv` (`fuzz/fuzz_targets/id_csv.rs`), shared with the
//! test that replays its corpus (`crates/cli/tests/fuzz_targets.rs`, with a bounded mutation run).

use super::record::IdRecord;

/// Parses `data` as an identification record, without and with a given sample time; any error
/// is fine, a panic is a bug.
pub fn id_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = IdRecord::parse(text, "fuzz.csv");
    let _ = IdRecord::parse_with(text, "fuzz.csv", Some(1e-3));
}
