//! The `dss` binary as a user runs it: outputs, exit codes, error messages.

use std::path::Path;
use std::process::Command;

mod support;

use support::{dss, example, free_udp_port as free_port};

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
        "drift_0_m",
        "storey_force_0_N",
        "x_n_reference_m",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "{col} missing in {header}"
        );
    }
    // NLSC in reduced form computes no σ: the column is absent, not NaN.
    assert!(!header.contains("sigma"), "{header}");
    assert_eq!(csv.lines().count(), 3001 + 1);
    let strict = strict_csv(&dir.path().join("timeseries.csv"));
    assert_eq!(strict.rows[9][0], "0.009");
    assert_eq!(strict.rows[3000][0], "3");
    let s: serde_json::Value = json_file(&dir.path().join("summary.json"));
    for key in [
        "scheme",
        "outcome",
        "linear",
        "remarks",
        "tracking",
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
    assert_eq!(s["outcome"]["kind"], "completed");
    assert_eq!(s["linear"]["stable"], true);
    assert_eq!(s["remarks"], serde_json::json!([]));
    // J4–J9 against the reference: J4 and J5 recomputed here from the CSV's measured x_p and the
    // reference's x_n (sample std, as the RTHS benchmark's F4_evaluation.m).
    let col = |name: &str| -> Vec<f64> {
        let i = strict.column(name).unwrap();
        strict.rows.iter().map(|r| r[i].parse().unwrap()).collect()
    };
    let (xp, xr) = (col("x_p_m"), col("x_n_reference_m"));
    let std = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let d: Vec<f64> = xp.iter().zip(&xr).map(|(a, b)| a - b).collect();
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let v = &s["vs_reference"];
    let close = |got: &serde_json::Value, want: f64| {
        let got = got.as_f64().unwrap();
        assert!((got - want).abs() <= 1e-9 * want.abs(), "{got} vs {want}");
    };
    close(&v["J4_percent"], 100.0 * std(&d) / std(&xr));
    close(&v["J5_percent"], 100.0 * peak(&d) / peak(&xr));
    // Two DOFs, the interface DOF 0: one floor after it (J6, J8), none for J7, J9.
    assert_eq!(v["floor_dofs"], serde_json::json!([1]));
    assert!(v["J6_percent"].as_f64().unwrap() > 0.0 && v["J8_percent"].as_f64().unwrap() > 0.0);
    assert!(
        v["J7_percent"].is_null() && v["J9_percent"].is_null(),
        "{v}"
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("J4 = ") && text.contains("J8 = ") && !text.contains("J9"),
        "{text}"
    );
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
    // The paper's Fig. 7: tracking lost, with the figure that decided it beside its threshold.
    let s: serde_json::Value = json_file(&dir.path().join("summary.json"));
    assert_eq!(s["outcome"]["kind"], "tracking-lost", "{}", s["outcome"]);
    assert!(s["outcome"]["at_s"].as_f64().unwrap() > 1.0);
    let tr = &s["tracking"];
    let worst = tr["worst_relative_error"].as_f64().unwrap();
    let limit = tr["max_relative_error"].as_f64().unwrap();
    assert_eq!(limit, 0.5);
    assert!(worst > limit, "{tr}");
    assert!(
        tr["window_end_s"].as_f64().unwrap() <= s["outcome"]["at_s"].as_f64().unwrap() + 1e-3,
        "{tr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("TRACKING LOST at"), "{stdout}");
}

/// Run `dss simulate` with `--set` overrides (`args`), no figures, into a fresh directory.
fn simulate_with(config: &str, args: &[&str]) -> (std::process::Output, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = dss();
    cmd.args(["simulate", "--quiet", "--no-plots", "--out"])
        .arg(dir.path());
    for a in args {
        cmd.arg(a);
    }
    let out = cmd.arg(example(config)).output().unwrap();
    let path = dir.path().join("summary.json");
    let s = if path.exists() {
        json_file(&path)
    } else {
        serde_json::Value::Null
    };
    (out, s)
}

#[test]
fn a_stroke_limit_stop_is_a_rig_limit_with_its_own_exit_status_not_a_divergence() {
    let (out, s) = simulate_with(
        "enokida2016.toml",
        &["--set", "rig.limits.stroke=0.02", "--set", "duration=15"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(5), "{stdout}");
    assert_eq!(s["outcome"]["kind"], "rig-limit", "{}", s["outcome"]);
    assert_eq!(s["outcome"]["cause"], "stroke");
    // NLSC still tracks well: the stop is the rig's capacity, not the loop's failure.
    assert!(s["max_abs_error_m"].as_f64().unwrap() < 1e-3, "{s}");
    assert!(stdout.contains("RIG LIMIT (stroke)"), "{stdout}");
    assert!(!stdout.contains("UNSTABLE"), "{stdout}");
}

#[test]
fn hs_at_the_papers_delay_completes_but_is_said_linearly_unstable() {
    let (out, s) = simulate_with("enokida2016.toml", &["--scheme", "hs"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(s["outcome"]["kind"], "completed", "{}", s["outcome"]);
    assert_eq!(s["linear"]["stable"], false, "{}", s["linear"]);
    assert_eq!(s["linear"]["delay_s"], 0.006);
    let remarks: Vec<&str> = s["remarks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert!(
        remarks.contains(&"linearly-unstable") && remarks.contains(&"bounded-by-hysteresis"),
        "{remarks:?}"
    );
    assert!(
        stdout.contains("completed, but the loop is linearly unstable"),
        "{stdout}"
    );
}

#[test]
fn a_clipping_sensor_stops_the_test_as_a_sensor_fault() {
    let (out, s) = simulate_with(
        "enokida2016.toml",
        &[
            "--set",
            "rig.sensors.lvdt.range=0.02",
            "--set",
            "rig.sensors.allow_clipping=true",
            "--set",
            "duration=15",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(4), "{stdout}");
    assert_eq!(s["outcome"]["kind"], "sensor-fault", "{}", s["outcome"]);
    assert_eq!(s["outcome"]["cause"], "clipped");
    // Stopped at the first clipped reading: the plate never went far beyond the range.
    assert!(s["peak_x_p_m"].as_f64().unwrap() <= 0.02 + 1e-9, "{s}");
}

#[test]
fn sensor_ranges_that_do_not_cover_the_limits_are_refused() {
    let (out, _) = simulate_with("enokida2016.toml", &["--set", "rig.limits.stroke=0.2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rig.sensors.lvdt.range")
            && err.contains("rig.limits.stroke")
            && err.contains("allow_clipping"),
        "{err}"
    );
}

/// The exit statuses `(code, text)` listed by `dss --help` and by the README's "Exit status".
#[test]
fn help_and_readme_list_the_same_exit_statuses() {
    let out = dss().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout).to_string();
    let section = help
        .split("EXIT STATUS")
        .nth(1)
        .expect("an EXIT STATUS section")
        .split("EXAMPLES")
        .next()
        .unwrap();
    let from_help: Vec<(u8, Vec<String>)> = section
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let (code, rest) = l.split_once("  ")?;
            let code = code.parse().ok()?;
            Some((code, outcome_names(rest)))
        })
        .collect();
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let section = readme
        .split("## Exit status")
        .nth(1)
        .expect("README has an \"## Exit status\" section");
    let section = section.split("\n## ").next().unwrap();
    let from_readme: Vec<(u8, Vec<String>)> = section
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("| `")?;
            let (code, rest) = rest.split_once('`')?;
            Some((code.parse().ok()?, outcome_names(rest)))
        })
        .collect();
    assert_eq!(
        from_help.iter().map(|c| c.0).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4, 5],
        "{section}"
    );
    assert_eq!(
        from_help, from_readme,
        "--help:\n{help}\nREADME:\n{section}"
    );
}

/// The outcome kinds named in a line (`completed`, `diverged`, …), in order.
fn outcome_names(line: &str) -> Vec<String> {
    const KINDS: [&str; 6] = [
        "completed",
        "diverged",
        "tracking-lost",
        "rig-limit",
        "sensor-fault",
        "aborted",
    ];
    let mut found: Vec<(usize, String)> = KINDS
        .iter()
        .filter_map(|k| {
            line.match_indices(k)
                .find(|(i, _)| {
                    // a whole word, not part of e.g. "tracking-lost"'s neighbours
                    let before = line[..*i].chars().last();
                    !before.is_some_and(|c| c.is_alphanumeric() || c == '-')
                })
                .map(|(i, _)| (i, k.to_string()))
        })
        .collect();
    found.sort();
    found.into_iter().map(|f| f.1).collect()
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
    assert_eq!(r["nlsc-poor"]["outcome"]["kind"], "completed");
    assert_eq!(r["lsc-poor"]["outcome"]["kind"], "tracking-lost");
    assert_eq!(r["hs"]["linear"]["stable"], false);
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
    // a header and 3 × 3 cells per scheme, no comment line
    assert!(csv.lines().count() > 9, "{csv}");
    assert!(csv.starts_with("scheme,delay_s,"), "{csv}");
    let strict = strict_csv(&sweep.join("sweep.csv"));
    let e = strict.column("max_abs_error_m").unwrap();
    assert!(strict.rows.iter().all(|r| r[e].parse::<f64>().is_ok()));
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
    // The record reads with no options; its sample time and interpolation are in record.json.
    let strict = strict_csv(&record);
    assert_eq!(strict.names, ["t_s", "u_m", "x_p_m", "f_p_N"]);
    assert_eq!(strict.rows[9][0], "0.009");
    let meta: serde_json::Value = json_file(&dir.path().join("record.json"));
    assert_eq!(meta["sample_time_s"].as_f64(), Some(0.001));
    assert_eq!(meta["interpolation"].as_str(), Some("quadratic"));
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
    let a = num(&v["transfer"]["a_per_s"]);
    let tau = num(&v["transfer"]["tau_s"]);
    let k = num(&v["specimen"]["stiffness_N_m"]);
    assert!((a - 75.0).abs() < 0.02 * 75.0, "a = {a}");
    assert!((tau - 0.006).abs() < 0.5e-3, "tau = {tau}");
    assert!((k - 158.4e3).abs() < 0.02 * 158.4e3, "k_p = {k}");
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

/// `dss run` against the rig server on `port`, with the relaxations of a loaded test machine.
fn run_command(port: u16, out: &Path) -> Command {
    // Interlocks that a stall of a loaded test machine would trip are relaxed (as for the 60 s
    // measurements in docs/benchmarks.md); the sensor's NaN still stops the test.
    let mut c = dss();
    c.args([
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
        // and so does its wake-up measurement
        "--set",
        "realtime.latency_probe=0.2",
        "--set",
        "realtime.max_wake_lateness=1.0",
        "--rig",
    ])
    .arg(format!("udp://127.0.0.1:{port}"))
    .arg("--out")
    .arg(out)
    .arg(example("realtime-loopback.toml"));
    c
}

fn run_against(port: u16, out: &Path) -> std::process::Output {
    run_command(port, out).output().unwrap()
}

/// A CSV file read strictly (one header line, equal widths, every field a number or a text the
/// caller checks), as `pandas.read_csv(path)` reads it with no options.
fn strict_csv(path: &Path) -> dss::table::StrictCsv {
    let bytes = std::fs::read(path).unwrap();
    dss::table::StrictCsv::parse(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn simulate_writes_npy_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--format",
            "npy",
            "--set",
            "duration=1",
            "--out",
        ])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert_ok(&out);
    let npy = std::fs::read(dir.path().join("timeseries.npy")).unwrap();
    assert_eq!(&npy[..8], b"\x93NUMPY\x01\x00");
    assert!(!dir.path().join("timeseries.csv").exists());
}

/// `--csv-digits 7`: every real of timeseries.csv has at most 7 significant digits and is the
/// 7-digit rounding of the value the default writes; times and integer channels are unchanged.
#[test]
fn simulate_rounds_the_csv_to_the_digits_asked() {
    let write = |extra: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let out = dss()
            .args(["simulate", "--quiet", "--no-plots", "--set", "duration=1"])
            .args(extra)
            .arg("--out")
            .arg(dir.path())
            .arg(example("enokida2016.toml"))
            .output()
            .unwrap();
        assert_ok(&out);
        strict_csv(&dir.path().join("timeseries.csv"))
    };
    let full = write(&[]);
    let seven = write(&["--csv-digits", "7"]);
    assert_eq!(full.names, seven.names);
    assert_eq!(full.rows.len(), seven.rows.len());
    let t = full.names.iter().position(|n| n == "t_s").unwrap();
    let status = full.names.iter().position(|n| n == "rig_status").unwrap();
    let mut shorter = 0;
    for (a, b) in full.rows.iter().zip(&seven.rows) {
        assert_eq!(a[t], b[t]);
        assert_eq!(a[status], b[status]);
        for (x, y) in a.iter().zip(b) {
            let (xv, yv): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            let want: f64 = format!("{xv:.6e}").parse().unwrap();
            assert_eq!(yv.to_bits(), want.to_bits(), "{x} -> {y}");
            shorter += usize::from(y.len() < x.len());
        }
    }
    assert!(shorter > 1000, "{shorter}");
    // Out of range: refused, naming the key.
    let out = dss()
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--csv-digits",
            "0",
            "--out",
        ])
        .arg(tempfile::tempdir().unwrap().path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("output.csv_digits"));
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

/// Ctrl-C (a real SIGINT) during the dry run of `dss run`: it ends at once with exit 4, and the
/// rig server never sees a start.
#[test]
fn ctrl_c_during_the_dry_run_exits_4_and_the_rig_never_starts() {
    let _turn = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let port = free_port();
    let mut server = dss()
        .args(["rig", "serve", "--once", "--json", "--priority", "0"])
        .args(["--set", "realtime.session_timeout=60"])
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"))
        .arg(example("realtime-loopback.toml"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let dir = tempfile::tempdir().unwrap();
    // A dry run of a million heartbeats: minutes, unless the interrupt ends it.
    let run = run_command(port, dir.path())
        .args(["--set", "realtime.ping_count=1000000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(3000));
    // SAFETY: kill(2) on the child's pid.
    assert_eq!(unsafe { libc::kill(run.id() as i32, libc::SIGINT) }, 0);
    let out = run.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(4),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("the rig was not started"), "{stdout}");
    let s = json_file(&dir.path().join("summary.json"));
    assert_eq!(s["outcome"]["kind"], "aborted");
    assert_eq!(s["interlock"], "interrupted");
    assert!(s["timing"].is_null(), "no test ran");
    assert!(!dir.path().join("timeseries.csv").exists());
    // The server's session, if the interrupt came after the handshake, was never started.
    std::thread::sleep(std::time::Duration::from_millis(1000));
    if server.try_wait().unwrap().is_none() {
        let _ = server.kill(); // interrupted before the handshake: no session at all
    }
    let served = server.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&served.stdout);
    for line in text.lines().filter(|l| l.starts_with('{')) {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(r["started"], false, "{line}");
        assert_eq!(r["commands"], 0, "{line}");
    }
}

/// An output folder holds the files of its own run only: an earlier run's figures go, a file that
/// dss did not write refuses the folder (named, exit 1) unless --force, which keeps it.
#[test]
fn an_output_folder_keeps_only_the_files_of_its_own_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    let simulate = |extra: &[&str]| {
        dss()
            .args(["simulate", "--quiet", "--set", "duration=1"])
            .args(["--set", "reference.enabled=false", "--out"])
            .arg(&out)
            .args(extra)
            .arg(example("enokida2016.toml"))
            .output()
            .unwrap()
    };
    assert_ok(&simulate(&[]));
    let figures = |d: &Path| -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
            .collect()
    };
    assert!(!figures(&out).is_empty());
    assert_ok(&simulate(&["--no-plots"]));
    assert!(
        figures(&out).is_empty(),
        "the earlier run's figures are gone: {:?}",
        figures(&out)
    );
    assert!(out.join("timeseries.csv").exists() && out.join(".dss-run.json").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let refused = simulate(&["--no-plots"]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("notes.txt") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_ok(&simulate(&["--no-plots", "--force"]));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
}
/// `dss ARGS… DESCRIPTION`: exit status and stderr.
fn run_on(args: &[&str], config: &Path) -> (Option<i32>, String, Vec<u8>) {
    let out = dss().args(args).arg(config).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        out.stdout,
    )
}

#[test]
fn non_physical_set_values_are_refused_with_their_key() {
    let cfg = example("enokida2016.toml");
    for (set, key) in [
        // NaN used to pass every comparison of the tracking check: an unstable test "stable".
        ("limits.max_relative_error=nan", "limits.max_relative_error"),
        ("limits.window=-1", "limits.window"),
        ("controller.beta=inf", "controller.beta"),
        ("rig.delay=nan", "rig.delay"),
    ] {
        let (code, err, _) = run_on(&["design", "--set", set], &cfg);
        assert_eq!(code, Some(1), "--set {set}: {err}");
        assert!(
            err.contains(key) && err.contains(&format!("--set {set}")),
            "{err}"
        );
    }
}

#[test]
fn a_test_too_long_for_memory_is_refused_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["simulate", "--no-plots", "--set", "duration=1e9", "--out"])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    // Exit 1 with the limit stated, not an allocation abort (134).
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("duration") && err.contains("10000000 samples"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn set_reaches_array_elements() {
    let cfg = example("enokida2016.toml");
    let design = |sets: &[&str]| -> serde_json::Value {
        let mut args = vec!["design", "--json"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let (code, err, out) = run_on(&args, &cfg);
        assert_eq!(code, Some(0), "{sets:?}: {err}");
        serde_json::from_slice(&out).unwrap()
    };
    let base = design(&[]);
    let indexed = design(&["design.numerical.storeys.0.damping=400"]);
    // The same storey written out whole, as the file would.
    let whole = design(&[
        "design.numerical.storeys=[{ damping = 400.0, hysteresis = { model = \"linear\", k = 160e3 } }]",
    ]);
    assert_ne!(indexed["G1"], base["G1"], "the override had no effect");
    assert_eq!(indexed["G1"], whole["G1"]);
    assert_eq!(indexed["K_dd"], whole["K_dd"]);
    // The simulated numerical substructure's storey, too (its damping is in the summary's
    // description of the test, checked here through the loaded description).
    let (code, err, _) = run_on(
        &["design", "--set", "numerical.storeys.0.damping=400"],
        &cfg,
    );
    assert_eq!(code, Some(0), "{err}");
    let (code, err, _) = run_on(
        &["design", "--set", "numerical.storeys.0.damping=-400"],
        &cfg,
    );
    assert_eq!(code, Some(1));
    assert!(err.contains("numerical.storeys[0].damping"), "{err}");
}

#[test]
fn an_error_in_the_file_after_a_set_names_the_files_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(example("enokida2016.toml"))
        .unwrap()
        .replace("delay = 0.006 ", "delay = \"six\" ");
    let line = text.lines().position(|l| l.contains("\"six\"")).unwrap() + 1;
    std::fs::write(&bad, &text).unwrap();
    let (code, err, _) = run_on(
        &[
            "design",
            "--set",
            "controller.beta=80",
            "--set",
            "reference.enabled=false",
        ],
        &bad,
    );
    assert_eq!(code, Some(1));
    assert!(
        err.contains("bad.toml") && err.contains(&format!("line {line}")),
        "line {line}: {err}"
    );
}

#[test]
fn a_malformed_set_is_a_usage_error() {
    let cfg = example("enokida2016.toml");
    for set in ["foo", "=1", "a..b=1", "numerical.storeys[x].damping=1"] {
        let (code, err, _) = run_on(&["design", "--set", set], &cfg);
        assert_eq!(code, Some(2), "--set {set}: {err}");
        assert!(err.contains("--set"), "{err}");
    }
    // Well-formed, but a key the description does not have: bad input, named.
    let (code, err, _) = run_on(&["design", "--set", "controller.betta=3"], &cfg);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("betta") && err.contains("unknown field"),
        "{err}"
    );
}

#[test]
fn design_prints_with_any_digits() {
    let cfg = example("enokida2016.toml");
    for digits in ["0", "1", "17", "400"] {
        let (code, err, out) = run_on(&["design", "--digits", digits], &cfg);
        assert_eq!(code, Some(0), "--digits {digits}: {err}");
        assert!(String::from_utf8_lossy(&out).contains("K_dd"));
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = dss()
        .arg("design")
        .arg(example("enokida2016.toml"))
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("standard output"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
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
        assert_eq!(
            s["outcome"]["kind"], "completed",
            "{extra:?}: {}",
            s["outcome"]
        );
        assert_eq!(out.status.code(), Some(0), "{extra:?}");
    }
}

#[test]
fn record_options_without_a_record_are_a_usage_error() {
    // `--scale 0` without `--ground-motion` used to be ignored silently (exit 0, the
    // description's own motion unscaled).
    let cfg = example("enokida2016.toml");
    for flags in [
        &["--scale", "0"][..],
        &["--units", "g"],
        &["--dt", "0.01"],
        &["--column", "2"],
        &["--time-column", "1"],
    ] {
        let mut args = vec!["simulate", "--no-plots"];
        args.extend_from_slice(flags);
        let (code, err, _) = run_on(&args, &cfg);
        assert_eq!(code, Some(2), "{flags:?}: {err}");
        assert!(err.contains("--ground-motion"), "{flags:?}: {err}");
    }
}

#[test]
fn a_saturated_command_is_counted_in_summary_json_and_does_not_stop_the_test() {
    let dir = tempfile::tempdir().unwrap();
    let out = dss()
        .args(["simulate", "--quiet", "--no-plots", "--set", "duration=3"])
        .args(["--set", "rig.command_converter.range=0.004"])
        .args(["--set", "rig.command_converter.bits=16", "--out"])
        .arg(dir.path())
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let s = json_file(&dir.path().join("summary.json"));
    assert_ne!(s["outcome"]["kind"], "sensor-fault", "{}", s["outcome"]);
    let csv = strict_csv(&dir.path().join("timeseries.csv"));
    let i = csv.column("rig_status").unwrap();
    let flagged = csv
        .rows
        .iter()
        .filter(|r| r[i].parse::<u32>().unwrap() & (1 << 7) != 0)
        .count();
    assert!(flagged > 0, "{stdout}");
    assert_eq!(
        s["command_saturated_samples"].as_u64(),
        Some(flagged as u64)
    );
    let fraction = s["command_saturated_fraction"].as_f64().unwrap();
    assert_eq!(fraction, flagged as f64 / csv.rows.len() as f64);
    assert!(
        stdout.contains("the D/A converter saturated the command"),
        "{stdout}"
    );
    // Without the table: none, and the one-line summary does not mention it.
    let (out, s) = simulate_with("enokida2016.toml", &["--set", "duration=1"]);
    assert_eq!(s["command_saturated_samples"].as_u64(), Some(0));
    assert_eq!(s["command_saturated_fraction"].as_f64(), Some(0.0));
    assert!(!String::from_utf8_lossy(&out.stdout).contains("D/A"));
}
