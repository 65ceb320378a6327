//! The RTHS benchmark port: the reference structure against scipy, the design's plant against
//! python-control (fixtures made by `scripts/rths_benchmark_fixtures.py`). Needs the shared data
//! (`DSS_SHARED_DIR`, with `rths-benchmark/`); skips with a message where it is absent.

use std::path::PathBuf;

use dss_analysis::rths::{self, Case, reference};
use serde_json::Value;

fn shared() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("DSS_SHARED_DIR")?);
    if rths::case::folder(&dir).join("case-1.toml").exists() {
        Some(dir)
    } else {
        None
    }
}

#[test]
fn reference_structure_equals_scipy() {
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    let fx: Value = serde_json::from_str(include_str!("fixtures/rths_reference.json")).unwrap();
    let case = Case::load(&dir, 1).unwrap();
    let ts = fx["sample_time_s"].as_f64().unwrap();
    let n = fx["samples"].as_u64().unwrap() as usize;
    let every = fx["every"].as_u64().unwrap() as usize;
    let ag: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * ts;
            0.4 * (2.0 * std::f64::consts::PI * 0.5 * 10.0 * t * t / 5.0).sin()
        })
        .collect();
    let x = reference::response(&case.m, &case.c, &case.k, &ag, ts).unwrap();
    for (j, floor) in fx["x_m"].as_array().unwrap().iter().enumerate() {
        let want: Vec<f64> = floor
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let peak = want.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(peak > 1e-5, "floor {j}: peak {peak}");
        for (i, w) in want.iter().enumerate() {
            let got = x[j][i * every];
            assert!(
                (got - w).abs() < 1e-8 * peak,
                "floor {j}, sample {}: {got} vs {w}",
                i * every
            );
        }
    }
}

#[test]
fn design_plant_equals_python_control() {
    let fx: Value =
        serde_json::from_str(include_str!("../../rig/tests/fixtures/silva2020.json")).unwrap();
    let (num, den) = rths::plant_tf(&rths::nominal_plant(), rths::case::K_E).unwrap();
    let want_den: Vec<f64> = fx["nominal"]["den"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want_num = fx["nominal"]["num"][0].as_f64().unwrap();
    assert_eq!(den.len(), 6, "{den:?}");
    let lead = den[0];
    for (g, w) in den.iter().zip(&want_den) {
        assert!(
            (g / lead - w).abs() < 1e-9 * w.abs(),
            "{den:?} vs {want_den:?}"
        );
    }
    assert_eq!(num.len(), 1, "{num:?}");
    assert!(
        (num[0] / lead - want_num).abs() < 1e-9 * want_num,
        "{num:?} vs {want_num}"
    );
}

#[test]
fn cases_load_and_a_bad_case_is_named() {
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    for n in 1..=4 {
        let c = Case::load(&dir, n).unwrap();
        assert_eq!(c.floors(), 3);
        assert!(c.m[(0, 0)] > rths::case::M_E);
    }
    let e = Case::load(&dir, 9).unwrap_err().to_string();
    assert!(e.contains("case-9.toml"), "{e}");
}
