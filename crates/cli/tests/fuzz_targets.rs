//! The four fuzz targets of `fuzz/` (`description`, `records`, `id_csv`, `protocol`), run in CI on
//! the stable toolchain for a bounded time:
//!
//! 1. every input the fuzzer kept (`fuzz/corpus/<target>/`) and every crash regression
//!    (`fuzz/artifacts/<target>/`) is fed to the function the target calls;
//! 2. a seeded, bounded mutation run: [`MUTANTS`] inputs per target, each a corpus input with a few
//!    random byte-level edits (flips, insertions, deletions, splices, truncation, duplicated
//!    chunks), like libFuzzer's own mutators but without its coverage guidance.
//!
//! Every input must give a value or an error, never a panic (a panic fails the test and prints
//! the input, to be kept under `fuzz/artifacts/<target>/`). The coverage-guided fuzzer itself
//! needs `cargo fuzz` (see `fuzz/README.md`); this test is what CI can run without it.

use std::path::{Path, PathBuf};

/// Mutated inputs per target and CI run.
const MUTANTS: usize = 20_000;

type Target = fn(&[u8]);

const TARGETS: [(&str, Target); 4] = [
    ("description", dss::fuzzing::description),
    ("records", dss_motion::fuzzing::records),
    ("id_csv", dss_analysis::identification::fuzzing::id_csv),
    ("protocol", dss_rt::fuzzing::protocol),
];

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The kept inputs of a target: its corpus and its crash regressions (hidden files skipped).
fn kept(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for dir in ["corpus", "artifacts"] {
        let Ok(entries) = std::fs::read_dir(fuzz_dir().join(dir).join(target)) else {
            continue;
        };
        let mut paths: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        paths.sort();
        for path in paths {
            let hidden = path
                .file_name()
                .is_some_and(|f| f.to_string_lossy().starts_with('.'));
            if !hidden && path.is_file() {
                let data = std::fs::read(&path).unwrap();
                out.push((path, data));
            }
        }
    }
    out
}

/// xorshift64*: a small seeded generator (the run must be the same on every machine).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Bytes that matter to the parsers: separators, signs, digits, quotes, brackets, exponents.
const INTERESTING: &[u8] = b"\n\r\t ,;=.#%-+eE0123456789[]{}\"'";

/// One to four random edits of `input`, with `other` for splices.
fn mutate(rng: &mut Rng, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(7) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.below(8);
            }
            1 => v.insert(at, INTERESTING[rng.below(INTERESTING.len())]),
            2 if !v.is_empty() => {
                let n = 1 + rng.below(8);
                let i = at.min(v.len() - 1);
                v.drain(i..(i + n).min(v.len()));
            }
            3 => {
                // Splice: the tail of another input from here on.
                let from = rng.below(other.len() + 1);
                v.truncate(at);
                v.extend_from_slice(&other[from..]);
            }
            4 => v.truncate(at),
            5 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                let n = 1 + rng.below(64);
                let chunk: Vec<u8> = v[i..(i + n).min(v.len())].to_vec();
                v.splice(i..i, chunk);
            }
            _ => {
                // A large or odd number where a digit was.
                if let Some(i) = (at..v.len()).find(|&i| v[i].is_ascii_digit()) {
                    let repl: &[u8] = match rng.below(4) {
                        0 => b"1e308",
                        1 => b"-0",
                        2 => b"NaN",
                        _ => b"99999999999999999999",
                    };
                    v.splice(i..i + 1, repl.iter().copied());
                }
            }
        }
    }
    v
}

/// Run `f` on `data`; a panic names the target and the input (as an escaped string).
fn run(target: &str, what: &str, f: Target, data: &[u8]) {
    if std::panic::catch_unwind(|| f(data)).is_err() {
        panic!(
            "fuzz target `{target}` panicked on {what}: {:?}",
            String::from_utf8_lossy(data)
        );
    }
}

#[test]
fn every_kept_input_of_every_fuzz_target_runs_without_panicking() {
    for (target, f) in TARGETS {
        let inputs = kept(target);
        assert!(!inputs.is_empty(), "no corpus for `{target}` under fuzz/");
        for (path, data) in &inputs {
            run(target, &path.display().to_string(), f, data);
        }
    }
}

#[test]
fn a_bounded_mutation_run_of_every_fuzz_target_finds_no_panic() {
    for (t, (target, f)) in TARGETS.into_iter().enumerate() {
        let inputs = kept(target);
        assert!(!inputs.is_empty(), "no corpus for `{target}` under fuzz/");
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ (t as u64 + 1));
        for k in 0..MUTANTS {
            let (_, seed) = &inputs[k % inputs.len()];
            let (_, other) = &inputs[rng.below(inputs.len())];
            let data = mutate(&mut rng, seed, other);
            run(target, &format!("mutant {k}"), f, &data);
        }
    }
}
