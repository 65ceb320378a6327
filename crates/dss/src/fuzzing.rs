//! The entry point of the fuzz target `description` (`fuzz/fuzz_targets/description.rs`), shared
//! with the test that replays its corpus (`crates/cli/tests/fuzz_targets.rs`, with a bounded mutation run).

use std::path::Path;

use crate::config::TestConfig;

/// Parses `data` as a test description ([`TestConfig::from_toml`], which reads no files), with
/// no overrides and, when the first line starts with `--set `, with that line as one override
/// (`--set key=value`). Any error is fine, a panic is a bug.
pub fn description(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let base = Path::new(".");
    let _ = TestConfig::from_toml(text, "fuzz.toml", base, &[]);
    if let Some((first, rest)) = text.split_once('\n') {
        if let Some(o) = first.strip_prefix("--set ") {
            let _ = TestConfig::from_toml(rest, "fuzz.toml", base, &[o.to_string()]);
        }
    }
}
