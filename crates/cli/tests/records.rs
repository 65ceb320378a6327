//! `--ground-motion` records as a user brings them: a `--dt` or `--units` that contradicts the
//! file's header, a time column, a record of two samples; and the dt and units that summary.json
//! says were used. The records are small synthetic files written into a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// A 2 s record: a decaying 2 Hz sine of 50 cm/s² peak, with the header `header` and, if
/// `time`, a time column first.
fn record(dir: &Path, name: &str, header: &str, dt: f64, time: bool) -> PathBuf {
    let mut s = String::from(header);
    let n = (2.0 / dt).round() as usize + 1;
    for k in 0..n {
        let t = k as f64 * dt;
        let a = 50.0 * (-t).exp() * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        if time {
            s.push_str(&format!("{t:.4}\t{a:.6e}\n"));
        } else {
            s.push_str(&format!("{a:.6e}\n"));
        }
    }
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p
}

/// `dss simulate` of the paper's description, 2 s, no reference, no figures, on `gm` with `extra`.
fn simulate(out: &Path, gm: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dss"))
        .arg("simulate")
        .arg(example("enokida2016.toml"))
        .args(["--set", "duration=2", "--set", "reference.enabled=false"])
        .args(["--no-plots", "--quiet", "--out"])
        .arg(out)
        .arg("--ground-motion")
        .arg(gm)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn motion_summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["ground_motion"].clone()
}

const HEADER: &str = "% synthetic test record. Acc. in cm/sec^2 and dt=0.01 sec.\n";

#[test]
fn a_dt_that_contradicts_the_header_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let gm = record(dir.path(), "rec.txt", HEADER, 0.01, false);
    let out = dir.path().join("out");
    let o = simulate(&out, &gm, &["--dt", "0.02"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("rec.txt")
            && e.contains("dt = 0.02 s contradicts the header's dt = 0.01 s")
            && e.contains("--force-dt"),
        "{e}"
    );
    assert!(!out.join("summary.json").exists());
    let o = simulate(&out, &gm, &["--dt", "0.02", "--force-dt"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = motion_summary(&out);
    assert_eq!(m["record_dt_s"], 0.02);
    assert_eq!(m["dt_from"], "forced");
    assert_eq!(m["units"], "cm/s2");
    assert_eq!(m["units_from"], "header");
    // --force-dt without --dt is a usage error.
    let o = simulate(&out, &gm, &["--force-dt"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn units_that_contradict_the_header_are_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let gm = record(dir.path(), "rec.txt", HEADER, 0.01, false);
    let out = dir.path().join("out");
    let o = simulate(&out, &gm, &["--units", "m/s2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("units m/s2 contradict the header, which names cm/s2")
            && e.contains("--force-units"),
        "{e}"
    );
    // The same units as the header's are fine, and so is forcing others (here: 0.5 m/s² peak × 100
    // is too much for the rig, so scale it back).
    let o = simulate(&out, &gm, &["--units", "gal"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = motion_summary(&out);
    assert_eq!(
        (m["units"].as_str(), m["units_from"].as_str()),
        (Some("cm/s2"), Some("option"))
    );
    assert_eq!(
        (m["record_dt_s"].as_f64(), m["dt_from"].as_str()),
        (Some(0.01), Some("header"))
    );
    let o = simulate(
        &out,
        &gm,
        &["--units", "m/s2", "--force-units", "--scale", "0.01"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = motion_summary(&out);
    assert_eq!(
        (m["units"].as_str(), m["units_from"].as_str()),
        (Some("m/s2"), Some("forced"))
    );
    let pga = m["pga_m_s2"].as_f64().unwrap();
    // 50 cm/s² read as m/s² and scaled by 0.01: 0.5 m/s² at most (the sine's peak is a little less).
    assert!(pga > 0.3 && pga <= 0.5 + 1e-9, "{pga}");
}

#[test]
fn a_time_column_is_never_taken_for_the_acceleration() {
    let dir = tempfile::tempdir().unwrap();
    let gm = record(
        dir.path(),
        "timed.txt",
        "% time (s) and acceleration (cm/s2), no dt in the header\n",
        0.01,
        true,
    );
    let out = dir.path().join("out");
    let o = simulate(&out, &gm, &["--column", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("column 1 is a time column") && e.contains("--time-column"),
        "{e}"
    );
    // Also when a --dt is given.
    let o = simulate(&out, &gm, &["--column", "1", "--dt", "0.01"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    // Column 2 is the acceleration; the time column is detected and gives dt.
    let o = simulate(&out, &gm, &["--column", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = motion_summary(&out);
    assert_eq!(m["dt_from"], "time_column");
    assert!(
        (m["record_dt_s"].as_f64().unwrap() - 0.01).abs() < 1e-12,
        "{m}"
    );
    // Named: the same, and a --dt that contradicts it is refused.
    let o = simulate(&out, &gm, &["--column", "2", "--time-column", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = simulate(
        &out,
        &gm,
        &["--column", "2", "--time-column", "1", "--dt", "0.005"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("time column 1"), "{}", stderr(&o));
}

#[test]
fn a_record_of_two_samples_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let gm = dir.path().join("short.txt");
    std::fs::write(&gm, HEADER.to_string() + "1.0\n-2.0\n").unwrap();
    let out = dir.path().join("out");
    let o = simulate(&out, &gm, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("short.txt") && e.contains("only 2 samples") && e.contains("at least 4"),
        "{e}"
    );
}

#[test]
fn a_peer_record_says_where_its_dt_and_units_came_from() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = String::from(
        "PEER NGA STRONG MOTION DATABASE RECORD\nSYNTHETIC, NOT A REAL RECORD\nACCELERATION TIME HISTORY IN UNITS OF G\nNPTS=   201, DT=   .0100 SEC\n",
    );
    for k in 0..201 {
        let t = k as f64 * 0.01;
        s.push_str(&format!(" {:.7E}\n", 0.05 * (6.0 * t).sin()));
    }
    let gm = dir.path().join("rec.AT2");
    std::fs::write(&gm, s).unwrap();
    let out = dir.path().join("out");
    let o = simulate(&out, &gm, &["--units", "cm/s2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
    let o = simulate(&out, &gm, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = motion_summary(&out);
    assert_eq!(m["units"], "g");
    assert_eq!(m["units_from"], "header");
    assert_eq!(m["dt_from"], "header");
    assert_eq!(m["record_dt_s"], 0.01);
    assert_eq!(m["dt_s"], 0.001);
}
