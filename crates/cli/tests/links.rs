//! The lab links from the command line: `dss rig serve --protocol raw` as the stand-in target of
//! the raw UDP profile, and `dss run` against it with `examples/realtime-raw.toml`.

use std::process::Command;

mod support;

use support::{dss, example, free_udp_port as free_port};

/// The relaxations of a loaded test machine, as `tests/cli.rs`'s `run_command` has them.
const RELAXED: [&str; 14] = [
    "duration=2",
    "realtime.priority=0",
    "safety.max_lateness=10",
    "safety.link_loss=1000000",
    "safety.spike_force=1e9",
    "safety.velocity=100",
    "realtime.max_rtt=1.0",
    "realtime.latency_probe=0.2",
    "realtime.max_wake_lateness=1.0",
    "realtime.watchdog=1.0",
    "realtime.session_timeout=5.0",
    "safety.tracking_error=1",
    "safety.spike_displacement=1",
    "realtime.lock_memory=false",
];

fn with_sets(c: &mut Command, sets: &[&str]) {
    for s in sets {
        c.arg("--set").arg(s);
    }
}

/// `dss rig serve --once --json` (with `serve_args`) of `example` and `dss run` against it, both
/// with [`RELAXED`]; (run's output, the server's output, the run's output folder).
fn serve_and_run(
    example_name: &str,
    serve_args: &[&str],
) -> (
    std::process::Output,
    std::process::Output,
    tempfile::TempDir,
) {
    serve_and_run_with(example_name, serve_args, &[])
}

/// [`serve_and_run`], `dss run` with the overrides `run_sets` too.
fn serve_and_run_with(
    example_name: &str,
    serve_args: &[&str],
    run_sets: &[&str],
) -> (
    std::process::Output,
    std::process::Output,
    tempfile::TempDir,
) {
    let port = free_port();
    let mut serve = dss();
    serve
        .args(["rig", "serve", "--once", "--priority", "0", "--json"])
        .args(serve_args)
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"));
    with_sets(&mut serve, &RELAXED);
    let server = serve
        .arg(example(example_name))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let dir = tempfile::tempdir().unwrap();
    let mut run = dss();
    run.args(["run", "--no-plots", "--quiet"]);
    with_sets(&mut run, &RELAXED);
    with_sets(&mut run, run_sets);
    let out = run
        .arg("--rig")
        .arg(format!("udp://127.0.0.1:{port}"))
        .arg("--out")
        .arg(dir.path())
        .arg(example(example_name))
        .output()
        .unwrap();
    let served = server.wait_with_output().unwrap();
    (out, served, dir)
}

#[test]
fn rig_serve_raw_and_run_over_loopback() {
    let (out, served, dir) = serve_and_run("realtime-raw.toml", &["--protocol", "raw"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("raw UDP"), "{stdout}");
    assert!(stdout.contains("COMPLETED"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["outcome"]["kind"], "completed");
    assert_eq!(summary["timing"]["test_samples"], 2001);
    // The stand-in's session: every command applied, then brought to rest when they stopped.
    assert_eq!(served.status.code(), Some(0));
    let line = String::from_utf8_lossy(&served.stdout);
    let report: serde_json::Value = serde_json::from_str(line.lines().last().unwrap()).unwrap();
    assert!(report["commands"].as_u64().unwrap() >= 2001, "{report}");
    assert!(report["end"].as_str().unwrap().contains("rest"), "{report}");
}

/// `dss rig serve --protocol raw --free-run-ppm 300`, a stand-in target that keeps its own
/// clock 300 ppm slow, and `dss run` with `link.clock = "target"`: the test completes, dss
/// follows the target's tick and `summary.json` reports its drift.
#[test]
fn a_free_running_stand_in_is_followed_by_dss_run() {
    let (out, served, dir) = serve_and_run_with(
        "realtime-raw.toml",
        &["--protocol", "raw", "--free-run-ppm", "300"],
        // Relaxed as RELAXED relaxes the rest: with dss's loop at normal priority on this
        // loaded machine it stalls for milliseconds; the free-running target meanwhile holds the
        // last command and then jumps to the newest, and the controller's answer to that step
        // (1.5-2 m/s for a sample) trips the stroke check's braking distance at the default
        // ramp acceleration: an interlock of the stall, not of the clock under test.
        &["link.clock=\"target\"", "safety.ramp_acceleration=1000"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["outcome"]["kind"], "completed", "{summary}");
    let c = &summary["link"]["peer_clock"];
    eprintln!("{c}");
    assert_eq!(c["followed"], true, "{c}");
    assert_eq!(c["timestamps"], "kernel", "{c}");
    let drift = c["drift_ppm"].as_f64().unwrap();
    assert!((drift - 300.0).abs() < 50.0, "{c}");
    // Followed over the whole run (about 2 s): dss's instants moved later by about 600 µs.
    assert!(c["measured_s"].as_f64().unwrap() > 1.0, "{c}");
    let shift = c["shift_us"].as_f64().unwrap();
    let run_s = summary["timing"]["samples"].as_f64().unwrap() * 1e-3;
    assert!(
        (shift - 300.0 * run_s).abs() < 0.5 * 300.0 * run_s + 60.0,
        "{c}, over {run_s} s"
    );
    assert_eq!(served.status.code(), Some(0));
    let line = String::from_utf8_lossy(&served.stdout);
    let report: serde_json::Value = serde_json::from_str(line.lines().last().unwrap()).unwrap();
    assert!(report["commands"].as_u64().unwrap() > 1000, "{report}");
    // The stand-in ticked on its own clock: about as many steps as the test's samples.
    assert!(report["ticks"].as_u64().unwrap() > 1900, "{report}");
}

/// `--free-run-ppm` is refused for dss's protocol, naming the flag.
#[test]
fn free_run_is_for_the_raw_profile() {
    let out = dss()
        .args([
            "rig",
            "serve",
            "--once",
            "--protocol",
            "dss",
            "--free-run-ppm",
            "300",
        ])
        .arg(example("realtime-raw.toml"))
        .output()
        .unwrap();
    assert_ne!(out.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--free-run-ppm"), "{stderr}");
}

#[test]
fn a_bad_link_table_is_refused_with_its_key() {
    let out = dss()
        .args(["rig", "serve", "--once", "--protocol", "raw"])
        .args(["--set", "link.type=\"float16\""])
        .arg(example("realtime-raw.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("float16") && e.contains("type"), "{e}");
}

/// A rig fault injected mid-test through `[faults]` (the rig's displacement sensor reads NaN
/// from 1 s on): `dss run` stops on its sensor interlock, and both sides report that typed
/// outcome and exit with its status (4) — the rig learns it from the controller's Bye, and its
/// report does not read as a completed test.
#[test]
fn a_rig_fault_mid_test_is_reported_by_both_sides() {
    let (out, served, dir) = serve_and_run(
        "realtime-loopback.toml",
        &["--sensor-nan", "1.0", "--sensor-channel", "x_p_m"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stdout}\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let o = &summary["outcome"];
    assert_eq!(o["kind"], "sensor-fault", "{o}");
    assert_eq!(o["cause"], "non-finite", "{o}");
    let at = o["at_s"].as_f64().unwrap();
    assert!((1.0..1.5).contains(&at), "{o}");
    // The rig's side: the same typed outcome, told in the Bye, and its exit status.
    let text = String::from_utf8_lossy(&served.stdout);
    let line = text.lines().rfind(|l| l.starts_with('{')).unwrap();
    let report: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(served.status.code(), Some(4), "{report}");
    let r = &report["outcome"];
    assert_eq!(r["kind"], "sensor-fault", "{report}");
    assert_eq!(r["cause"], "non-finite", "{report}");
    assert_eq!(r["sensor"], o["sensor"], "{report}");
    assert_eq!(r["at_s"], o["at_s"], "{report}");
    let end = report["end"].as_str().unwrap();
    assert!(end.contains("bye from the controller"), "{end}");
    assert!(!end.contains("Completed"), "{end}");
}
