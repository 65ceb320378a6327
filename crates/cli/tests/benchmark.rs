//! `dss benchmark rths` from the command line. The runs need the shared data
//! (`DSS_SHARED_DIR` with `rths-benchmark/`) and skip with a message where it is absent.

use std::path::PathBuf;
use std::process::Command;

fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

fn shared() -> Option<PathBuf> {
    let d = PathBuf::from(std::env::var_os("DSS_SHARED_DIR")?);
    d.join("rths-benchmark/case-1.toml").exists().then_some(d)
}

#[test]
fn bad_arguments_are_usage_errors() {
    for args in [
        &["benchmark", "rths", "--cases", "5"][..],
        &["benchmark", "rths", "--inputs", "northridge"],
        &["benchmark", "rths", "--schemes", "pid"],
        &["benchmark", "rths", "--beta", "fast"],
        &["benchmark", "rths", "--beta", "auto", "--b", "30"],
        &["benchmark", "rths", "--tune-objective", "fastest"],
        &["benchmark", "rths", "--tune-points", "many"],
        &["benchmark", "rths", "--tune-corner-ratios", "5,x"],
    ] {
        let out = dss().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    }
}

/// Tuner targets out of range are refused before any run, naming the key.
#[test]
fn bad_tuner_targets_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args([
            "benchmark",
            "rths",
            "--tune-corner-ratios",
            "5,-1",
            "--shared",
        ])
        .arg(dir.path())
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{out:?}");
    assert!(err.contains("tune.corner_ratios"), "{err}");
}

#[test]
fn without_the_shared_data_the_message_says_where_to_find_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["benchmark", "rths", "--out"])
        .arg(dir.path().join("o"))
        .env_remove("DSS_SHARED_DIR")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--shared") && err.contains("DSS_SHARED_DIR"),
        "{err}"
    );
}

/// One nominal LSC run of case 1 under the chirp (about 80,000 samples at 4096 Hz) with dss's
/// choice of β, which keeps the command's predicted response to the sensors' noise within a
/// tenth of the D/A converter's range: completed, no command saturated, J2 within 0.3 percentage
/// points of its noise floor (the noise-blind choice, β = 555 1/s, saturated 99 % of the commands
/// and was void); then with β = 100 1/s, b = 25 1/s, corner 1000 rad/s: completed, within the
/// capacity, no command saturated, J2 within 0.5 points of its floor (< 1 s each).
#[test]
fn one_nominal_run_writes_trials_and_summary() {
    let Some(shared) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("o");
    let out = dss()
        .args([
            "benchmark",
            "rths",
            "--cases",
            "1",
            "--inputs",
            "chirp",
            "--trials",
            "0",
            "--tune-trials",
            "2",
        ])
        .args(["--schemes", "lsc", "--shared"])
        .arg(&shared)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let csv = std::fs::read_to_string(out_dir.join("trials.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| row[head.iter().position(|h| *h == n).unwrap()];
    // The tuner refuses the loops whose command would carry more than 3.8 mm RMS of the sensors'
    // noise (an error loop inverting the fifth-order plant amplifies the LVDT's 16 µm by its
    // high-frequency gain): the loop it chooses completes within the D/A converter's ±38 mm
    // (docs/validation.md, section 7).
    assert_eq!(col("outcome"), "completed");
    assert_eq!(col("void"), "false");
    let saturated: f64 = col("command_saturated_fraction").parse().unwrap();
    assert!(saturated < 1e-3, "{saturated}");
    let j2: f64 = col("J2_pct").parse().unwrap();
    let floor: f64 = col("J2_noise_floor_pct").parse().unwrap();
    assert!(j2 >= floor && j2 < floor + 0.3, "J2 {j2} floor {floor}");
    // The command's roughness (dimensionless) and peak (m), beside the criteria.
    let roughness: f64 = col("command_roughness_ratio").parse().unwrap();
    let peak_u: f64 = col("peak_command_m").parse().unwrap();
    assert!(
        roughness > 1.0 && peak_u > 0.0 && peak_u < 0.038,
        "{roughness} {peak_u}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["groups"].as_array().unwrap().len(), 1);
    assert!(out_dir.join("case-1-lsc.toml").exists());
    // β, b and the corner were chosen by dss and are reported with the run.
    assert_eq!(summary["loop_chosen_by_dss"], true);
    let beta: f64 = col("beta_per_s").parse().unwrap();
    assert!(beta > 0.0 && beta != 300.0, "{beta}");
    let report = std::fs::read_to_string(out_dir.join("tune-case-1-lsc.txt")).unwrap();
    assert!(report.contains("← chosen"), "{report}");
    // The choice's predicted command noise is within the limit, and a faster loop was refused
    // for it.
    assert!(
        report.contains("predicted command noise: RMS")
            && report.contains("limit 3.8000 mm = 0.1 of the command converter's range")
            && report.contains("command noise: predicted RMS"),
        "{report}"
    );
    // The tracking objective: the report says what it predicts, and the engine's J2 − floor of
    // the nominal run (the tuner's own input, the chirp) is that prediction to 0.05 points.
    assert!(
        report.contains("objective: the smallest worst-case predicted J2 − floor"),
        "{report}"
    );
    let predicted: f64 = report
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix(
                    "predicted J2 − floor (the description's ground motion and sensors' noise): ",
                )
                .and_then(|r| r.split(' ').next())
                .and_then(|x| x.parse().ok())
        })
        .unwrap_or_else(|| panic!("no prediction in {report}"));
    assert!(
        (j2 - floor - predicted).abs() < 0.05,
        "J2 − floor {} predicted {predicted}",
        j2 - floor
    );
    // The figures, and the folder's manifest naming every file written.
    for f in [
        "rths-criteria.png",
        "rths-tracking-case-1-chirp-trial-0-lsc.png",
        "rths-floors-case-1-chirp-trial-0-lsc.png",
    ] {
        assert!(out_dir.join(f).exists(), "{f}");
    }
    let manifest = std::fs::read_to_string(out_dir.join(".dss-run.json")).unwrap();
    for f in ["trials.csv", "summary.json", "rths-criteria.png"] {
        assert!(manifest.contains(f), "{f}: {manifest}");
    }
    // --no-plots: the same run without the figures, into the same folder (dss's own files).
    let again = dss()
        .args(["benchmark", "rths", "--cases", "1", "--inputs", "chirp"])
        .args(["--trials", "0", "--schemes", "lsc", "--no-plots", "-q"])
        .args(["--beta", "100", "--b", "25", "--corner", "1000", "--shared"])
        .arg(&shared)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(0), "{again:?}");
    assert!(!out_dir.join("rths-criteria.png").exists());
    let csv = std::fs::read_to_string(out_dir.join("trials.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| row[head.iter().position(|h| *h == n).unwrap()];
    assert_eq!(col("outcome"), "completed");
    assert_eq!(col("void"), "false");
    assert_eq!(col("command_saturated_fraction"), "0");
    let j2: f64 = col("J2_pct").parse().unwrap();
    let floor: f64 = col("J2_noise_floor_pct").parse().unwrap();
    assert!(j2 >= floor && j2 < floor + 0.5, "J2 {j2} floor {floor}");
    let peak_u: f64 = col("peak_command_m").parse().unwrap();
    assert!(peak_u > 0.0 && peak_u < 0.038, "{peak_u}");
}
