//! `dss tune` and `beta = "auto"` from the command line.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml")
}

#[test]
fn tune_prints_the_choice_and_the_table_as_json() {
    let out = dss()
        .arg("tune")
        .arg(paper())
        .args(["--json", "--set", "tune.points=8", "--set", "tune.trials=0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let i = v["chosen"].as_u64().expect("a choice") as usize;
    let c = &v["candidates"][i];
    assert!(c["beta_per_s"].as_f64().unwrap() > 0.0);
    assert!(c["bandwidth_rad_s"].as_f64().unwrap() > 0.0);
    // The grid (8 β × 3 b ratios), then the tracking objective's refinement around its first
    // choice: up to six β on the same ratios, in that choice's family.
    let all = v["candidates"].as_array().unwrap();
    let refined = &all[8 * 3..];
    assert!((1..=6).contains(&refined.len()), "{} candidates", all.len());
    let families: Vec<_> = refined.iter().map(|x| x["family"].clone()).collect();
    assert!(families.iter().all(|f| *f == families[0]), "{families:?}");
    assert_eq!(v["targets"]["objective"], "tracking");
    assert!(c["worst_excess_pts"].as_f64().is_some_and(|w| w >= 0.0));
    assert!(v["binding"].as_str().is_some());
    assert!(v["margins"]["gain_margin"].as_f64().unwrap() >= 2.0);
}

#[test]
fn bad_targets_and_unreachable_targets_exit_1_naming_the_key() {
    for (set, key) in [
        ("tune.gain_margin=0.5", "tune.gain_margin"),
        ("tune.speed=3", "tune.speed"),
        ("tune.gain_margin=1000", "controller.beta"),
    ] {
        let out = dss()
            .arg("tune")
            .arg(paper())
            .args([
                "--set",
                set,
                "--set",
                "tune.points=4",
                "--set",
                "tune.trials=0",
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{set}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn beta_auto_runs_a_simulation_with_the_choice() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .arg("simulate")
        .arg(paper())
        .args([
            "--set",
            "controller.beta=auto",
            "--set",
            "tune.points=8",
            "--set",
            "tune.trials=0",
            "--set",
            "duration=2.0",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("beta = \"auto\": beta = "), "{err}");
}
