//! The entry point of the fuzz target `records` (`fuzz/fuzz_targets/records.rs`), shared with
//! the test that replays its corpus (`crates/cli/tests/fuzz_targets.rs`, with a bounded mutation run) so that CI, without a nightly
//! toolchain, runs every input the fuzzer kept.

use std::path::Path;

use crate::load::{LoadOptions, parse};
use crate::units::AccelUnit;

/// Parses `data` as a record file with the text and the PEER readers and several sets of
/// options; any error is fine, a panic (or a hang, or an allocation beyond the input's size) is
/// a bug. The first byte picks the options' column and the rest is the file's content.
pub fn records(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(content) = std::str::from_utf8(rest) else {
        return;
    };
    let column = 1 + usize::from(pick % 3);
    let variants = [
        LoadOptions::default(),
        LoadOptions {
            column,
            dt: Some(0.01),
            units: Some(AccelUnit::CentimetresPerSecond2),
            ..LoadOptions::default()
        },
        LoadOptions {
            column,
            time_column: (pick & 4 != 0).then_some(1 + usize::from(pick / 8 % 3)),
            dt: Some(0.005),
            units: Some(AccelUnit::G),
            force_dt: pick & 64 != 0,
            force_units: pick & 128 != 0,
            scale: 0.3,
        },
    ];
    for path in ["fuzz.txt", "fuzz.AT2", "fuzz"] {
        for o in &variants {
            if let Ok(g) = parse(Path::new(path), content, o) {
                // What a command does next with a record.
                let _ = (g.pga(), g.duration(), g.truncated(1.0));
            }
        }
    }
}
