//! Replays the corpus and the crash regressions of the fuzz target `protocol` (`fuzz/corpus/protocol/`,
//! `fuzz/artifacts/protocol/`) through the function the target calls, `dss_rt::fuzzing::protocol`: every input must
//! give a value or an error, never a panic. Runs on the stable toolchain, in CI; the fuzzer itself
//! needs nightly (see `fuzz/README.md`).

use std::path::Path;

#[test]
fn every_kept_input_of_the_protocol_fuzz_target_runs_without_panicking() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut n = 0;
    for dir in ["corpus", "artifacts"] {
        let Ok(entries) = std::fs::read_dir(fuzz.join(dir).join("protocol")) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path
                .file_name()
                .is_some_and(|f| f.to_string_lossy().starts_with('.'))
            {
                continue;
            }
            let data = std::fs::read(&path).unwrap();
            eprintln!("{}", path.display());
            dss_rt::fuzzing::protocol(&data);
            n += 1;
        }
    }
    assert!(n > 0, "no corpus found under {}", fuzz.display());
}
