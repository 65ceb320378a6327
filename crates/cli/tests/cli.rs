//! The `dss` binary as a user runs it: outputs, exit codes, error messages.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn coeffs(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The command succeeded (else fail with its stderr).
fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A JSON file written by a command.
fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        // the paper prints 4 significant digits
        assert!((g - w).abs() <= 6e-4 * w.abs(), "{got:?} vs {want:?}");
    }
}

#[test]
fn design_json_reproduces_equation_18_and_19() {
    let out = dss()
        .args(["design", "--json"])
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["G0", "G1", "G2", "Gu", "K_dd", "K_sigma_dd", "K_e"] {
        let den = coeffs(&v[key]["den"]);
        assert_eq!(den[0], 1.0, "{key} has a monic denominator");
    }
    close(
        &coeffs(&v["K_dd"]["num"]),
        &[-0.01333, -1.001, -0.4995, -32.0],
    );
    close(
        &coeffs(&v["K_dd"]["den"]),
        &[1.0, 0.1092, 48.0, 1.165, 256.0],
    );
    close(
        &coeffs(&v["K_sigma_dd"]["num"]),
        &[0.01318, 0.9895, 0.4966, 31.82],
    );
    let sos = v["discrete"]["K_e"]["sos"].as_array().unwrap();
    assert!(!sos.is_empty());
    for row in sos {
        assert_eq!(row.as_array().unwrap().len(), 6);
        assert_eq!(row[3].as_f64(), Some(1.0));
    }

    let out = dss()
        .args(["design", "--json"])
        .arg(example("enokida2016-poor.toml"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    close(
        &coeffs(&v["K_dd"]["den"]),
        &[1.0, 0.4368, 192.0, 11.65, 2560.0],
    );
}

#[test]
fn design_text_prints_the_papers_form() {
    let out = dss()
        .arg("design")
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains(
            "-(0.01333s³ + 1.001s² + 0.4995s + 32)/(s⁴ + 0.1092s³ + 48s² + 1.165s + 256)"
        ),
        "{text}"
    );
    assert!(text.contains(
        "(0.01318s³ + 0.9895s² + 0.4966s + 31.82)/(s⁴ + 0.1092s³ + 48s² + 1.165s + 256)"
    ));
}

#[test]
fn set_overrides_reach_the_design() {
    let out = dss()
        .args(["design", "--json", "--set", "controller.b=10"])
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parameters"]["b_per_s"].as_f64(), Some(10.0));
}

#[test]
fn simulate_writes_csv_json_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["simulate", "--quiet", "--set", "duration=3", "--out"])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "x_n_m",
        "x_p_m",
        "f_p_N",
        "u_m",
        "e_m",
        "sigma_m",
        "drift_0_m",
        "storey_force_0_N",
        "x_n_reference_m",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "{col} missing in {header}"
        );
    }
    assert_eq!(csv.lines().count(), 3001 + 1);
    let s: serde_json::Value = json_file(&dir.path().join("summary.json"));
    for key in [
        "scheme",
        "stable",
        "unstable_at_s",
        "max_abs_error_m",
        "J1_ms",
        "J2_percent",
        "J3_percent",
        "peak_x_n_m",
        "peak_x_p_m",
        "peak_drift_m",
        "reference",
        "max_abs_error_vs_reference_m",
        "steps",
        "wall_time_s",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["scheme"], "nlsc");
    assert_eq!(s["stable"], true);
    for f in [
        "time-history.png",
        "time-history.svg",
        "hysteresis.png",
        "hysteresis.svg",
    ] {
        let meta = std::fs::metadata(dir.path().join(f)).unwrap();
        assert!(meta.len() > 1000, "{f}");
    }
}

#[test]
fn an_unstable_test_exits_with_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--scheme",
            "lsc",
            "--out",
        ])
        .arg(dir.path())
        .arg(example("enokida2016-poor.toml"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let s: serde_json::Value = json_file(&dir.path().join("summary.json"));
    assert_eq!(s["stable"], false);
    assert!(s["unstable_at_s"].as_f64().unwrap() > 1.0);
}

#[test]
fn bad_input_names_the_file_and_key_and_exits_with_1() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(example("enokida2016.toml"))
        .unwrap()
        .replace(
            "masses = [9885.0, 10000.0]       # kg",
            "masses = [-9885.0, 10000.0]       # kg",
        );
    std::fs::write(&bad, text).unwrap();
    let out = dss().arg("design").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("masses[0]"),
        "{err}"
    );

    let out = dss()
        .arg("design")
        .arg(dir.path().join("missing.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.toml"));
}

#[test]
fn usage_errors_exit_with_2_and_help_teaches() {
    let out = dss().args(["simulate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = dss().args(["--help"]).output().unwrap();
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("EXIT STATUS") && help.contains("EXAMPLES"),
        "{help}"
    );
    let out = dss().args(["simulate", "--help"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("--ground-motion"));
}

#[test]
fn reproduce_writes_results_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["reproduce", "--quiet", "--no-plots", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_ok(&out);
    let r: serde_json::Value = json_file(&dir.path().join("results.json"));
    for key in [
        "lsc-accurate",
        "nlsc-accurate",
        "lsc-poor",
        "nlsc-poor",
        "hs",
    ] {
        assert!(r[key]["max_abs_error_m"].is_number(), "{key}");
    }
    assert_eq!(r["nlsc-poor"]["stable"], true);
    assert_eq!(r["lsc-poor"]["stable"], false);
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("| test | paper |"));
}

#[test]
fn analyze_stability_json_has_the_documented_keys() {
    let out = dss()
        .args(["analyze", "stability", "--json"])
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = v.to_string();
    for key in [
        "\"scheme\"",
        "\"stable\"",
        "\"tau_cr_s\"",
        "\"poles\"",
        "\"tau_cr_approx_s\"",
    ] {
        assert!(text.contains(key), "{key} missing");
    }
}

#[test]
fn analyze_rlocus_and_a_small_sweep_write_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["analyze", "rlocus", "--out"])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let pngs = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "png")
        })
        .count();
    assert!(pngs >= 1);

    let sweep = dir.path().join("sweep");
    let out = dss()
        .args([
            "sweep",
            "--quiet",
            "--n",
            "3",
            "--set",
            "duration=5",
            "--out",
        ])
        .arg(&sweep)
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let csv = std::fs::read_to_string(sweep.join("sweep.csv")).unwrap();
    // a header and 3 × 3 cells per scheme
    assert!(csv.lines().count() > 9, "{csv}");
}

#[test]
fn identify_test_then_identify_recovers_the_rig() {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("record.csv");
    let out = dss()
        .args(["rig", "identify-test", "--duration", "30", "--out"])
        .arg(&record)
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let out = dss()
        .args(["identify", "--out"])
        .arg(dir.path().join("id"))
        .arg(&record)
        .output()
        .unwrap();
    assert_ok(&out);
    let fragment = std::fs::read_to_string(dir.path().join("id/identified.toml")).unwrap();
    assert!(fragment.contains("[design"), "{fragment}");
    let v: serde_json::Value = json_file(&dir.path().join("id/identification.json"));
    let num = |x: &serde_json::Value| {
        x.as_f64()
            .or_else(|| x["value"].as_f64())
            .unwrap_or(f64::NAN)
    };
    let a = num(&v["transfer"]["a"]);
    let tau = num(&v["transfer"]["tau_s"]);
    let k = num(&v["specimen"]["stiffness"]);
    assert!((a - 75.0).abs() < 0.02 * 75.0, "a = {a}");
    assert!((tau - 0.006).abs() < 0.5e-3, "tau = {tau}");
    assert!((k - 158.4e3).abs() < 0.02 * 158.4e3, "k_p = {k}");
}

/// A free UDP port on loopback (bound and released; the race with another process is accepted).
fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn serve(port: u16, extra: &[&str]) -> std::process::Child {
    dss()
        .args(["rig", "serve", "--once", "--priority", "0"])
        // The rig's watchdog trips after this long without a command: longer than a stall of a
        // loaded test machine.
        .args([
            "--set",
            "realtime.watchdog=1.0",
            "--set",
            "realtime.session_timeout=5.0",
        ])
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"))
        .args(extra)
        .arg(example("realtime-loopback.toml"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The real-time tests take turns: two real-time loops and their rig servers on a 2-core machine
/// beside the other tests would measure the machine, not dss.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn run_against(port: u16, out: &Path) -> std::process::Output {
    // Interlocks that a stall of a loaded test machine would trip are relaxed (as for the 60 s
    // measurements in docs/benchmarks.md); the sensor's NaN still stops the test.
    dss()
        .args([
            "run",
            "--no-plots",
            "--set",
            "duration=2",
            "--set",
            "realtime.priority=0",
            "--set",
            "safety.max_lateness=10",
            "--set",
            "safety.link_loss=1000000",
            "--set",
            "safety.spike_force=1e9",
            "--set",
            "safety.spike_displacement=1",
            "--set",
            "safety.velocity=100",
            "--set",
            "safety.tracking_error=1",
            "--set",
            "realtime.watchdog=1.0",
            // the dry run's round-trip check (400 µs at p99) measures the load of the test machine
            "--set",
            "realtime.max_rtt=1.0",
            "--rig",
        ])
        .arg(format!("udp://127.0.0.1:{port}"))
        .arg("--out")
        .arg(out)
        .arg(example("realtime-loopback.toml"))
        .output()
        .unwrap()
}

fn csv_rows(path: &Path) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut n = 0;
    for l in lines {
        assert_eq!(l.split(',').count(), header.len(), "ragged line {l}");
        n += 1;
    }
    (header, n)
}

/// The whole chain as two processes over loopback: `dss rig serve` and `dss run`.
#[test]
fn rig_serve_and_run_over_loopback() {
    let _turn = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let port = free_port();
    let mut server = serve(port, &[]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let dir = tempfile::tempdir().unwrap();
    let out = run_against(port, dir.path());
    let _ = server.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    let csv = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .expect("a CSV log");
    let (header, rows) = csv_rows(&csv);
    assert!(header.iter().any(|h| h == "x_p_m") && header.iter().any(|h| h == "u_m"));
    assert!(rows >= 2000, "{rows} rows");
}

/// A sensor fault on the rig: `dss run` stops in a controlled way, exits with 4 and keeps a
/// complete, valid log.
#[test]
fn a_sensor_fault_aborts_with_exit_4_and_a_valid_log() {
    let _turn = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let port = free_port();
    let mut server = serve(port, &["--sensor-nan", "1.0"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let dir = tempfile::tempdir().unwrap();
    let out = run_against(port, dir.path());
    let _ = server.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(4),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .expect("a CSV log");
    let (_, rows) = csv_rows(&csv);
    assert!(rows > 900, "the samples before the fault are kept ({rows})");
}

#[test]
fn a_failed_reference_keeps_the_outputs_and_the_tests_own_exit_status() {
    // An iteration cap of 1 cannot converge (the increment test needs a second iteration):
    // the reference fails at its first loaded step, the test itself runs and is written in full,
    // and the exit status is the test's own (0 for a stable test, 3 for the poor design's LSC,
    // which diverges after a few seconds).
    for (config, scheme, code) in [
        ("enokida2016.toml", "nlsc", 0),
        ("enokida2016-poor.toml", "lsc", 3),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dss()
            .args(["simulate", "--quiet", "--no-plots", "--scheme", scheme])
            .args(["--set", "reference.max_iterations=1", "--out"])
            .arg(dir.path())
            .arg(example(config))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(code), "{config}: {err}");
        assert!(stdout.contains("reference FAILED"), "{stdout}");
        assert!(err.contains("warning: the monolithic reference"), "{err}");
        let s = json_file(&dir.path().join("summary.json"));
        let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(
            csv.lines().count(),
            s["steps"].as_u64().unwrap() as usize + 1
        );
        let r = &s["reference"];
        assert_eq!(r["status"], "failed", "{r}");
        let at = r["failed_at_s"].as_f64().unwrap();
        assert!(at > 0.0 && at < 1.0, "{r}");
        let reason = r["reason"].as_str().unwrap();
        assert!(
            reason.contains("monolithic reference")
                && reason.contains("reference.max_iterations")
                && reason.contains("reference.enabled=false")
                && !reason.contains("numerical substructure"),
            "{reason}"
        );
    }
    // The advice works: with the default cap the reference completes.
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["simulate", "--quiet", "--no-plots", "--set", "duration=3"])
        .args(["--set", "reference.max_iterations=50", "--out"])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let s = json_file(&dir.path().join("summary.json"));
    assert_eq!(s["reference"]["status"], "completed");
    assert!(s["reference"]["failed_at_s"].is_null());
    assert!(s["reference"]["peak_x_n_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn reference_keys_are_validated_with_the_key_named() {
    for (set, key) in [
        ("reference.tolerance=nan", "reference.tolerance"),
        ("reference.tolerance=-1e-10", "reference.tolerance"),
        ("reference.tolerance=0", "reference.tolerance"),
        ("reference.max_iterations=0", "reference.max_iterations"),
        ("reference.max_halvings=99", "reference.max_halvings"),
    ] {
        let out = dss()
            .args(["simulate", "--quiet", "--no-plots", "--set", set])
            .arg(example("enokida2016.toml"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{set}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn erzincan_x015_completes_with_a_reference() {
    // The case: the reference used to stop on a residual test round-off cannot meet.
    let Some(shared) = std::env::var_os("DSS_SHARED_DIR") else {
        eprintln!("DSS_SHARED_DIR is not set: skipping the Erzincan ×0.15 CLI test");
        return;
    };
    let record = Path::new(&shared).join("ground-motions/erzikan.txt");
    for extra in [&[][..], &["--set", "sample_time=0.0005"][..]] {
        let dir = tempfile::tempdir().unwrap();
        let out = dss()
            .args(["simulate", "--quiet", "--no-plots", "--ground-motion"])
            .arg(&record)
            .args(["--column", "1", "--units", "cm/s2", "--scale", "0.15"])
            .args(extra)
            .arg("--out")
            .arg(dir.path())
            .arg(example("enokida2016.toml"))
            .output()
            .unwrap();
        let s = json_file(&dir.path().join("summary.json"));
        assert_eq!(s["reference"]["status"], "completed", "{extra:?}: {s}");
        let code = if s["stable"] == true { 0 } else { 3 };
        assert_eq!(out.status.code(), Some(code), "{extra:?}");
    }
}
