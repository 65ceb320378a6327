//! `dss rig serve --protocol openfresco` against a real OpenSees: openseespy's `genericClient`
//! element, driven by `scripts/openfresco_2dof.py` (the paper's 2-DOF structure with the bearing
//! as the experimental element). Skips with a message where `python3 -c "import
//! openseespy.opensees"` fails (`pip install openseespy`; it needs `libblas3 liblapack3`).
//! The malformed-message tests need no Python.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn opensees() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import openseespy.opensees"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("skipped: openseespy is not importable (pip install openseespy)");
    }
    ok
}

fn site(port: u16, extra: &[&str]) -> Child {
    let c = dss()
        .args(["rig", "serve", "--protocol", "openfresco", "--json"])
        .args(extra)
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"))
        .arg(root().join("examples/openfresco.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    c
}

fn script(args: &[&str], out: &Path) -> Command {
    let mut c = Command::new("python3");
    c.arg(root().join("scripts/openfresco_2dof.py"))
        .args(args)
        .arg(out);
    c
}

struct Response {
    status: String,
    x0: Vec<f64>,
    x1: Vec<f64>,
}

fn read(out: &Path) -> Response {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    let col = |k: &str| -> Vec<f64> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    Response {
        status: v["status"].as_str().unwrap().to_string(),
        x0: col("x_0_m"),
        x1: col("x_1_m"),
    }
}

/// The site's session report (the last JSON line of its stdout).
fn report(c: Child) -> (Option<i32>, serde_json::Value) {
    let out = c.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().rfind(|l| l.starts_with('{')).unwrap_or("{}");
    (out.status.code(), serde_json::from_str(line).unwrap())
}

/// Peak and RMS errors normalised by the reference's peak and RMS (the paper's J₁, J₂ read on
/// a displacement).
fn j(reference: &[f64], test: &[f64]) -> (f64, f64) {
    let peak = reference.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let e: Vec<f64> = reference.iter().zip(test).map(|(a, b)| b - a).collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let epeak = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    (epeak / peak, rms(&e) / rms(reference))
}

/// With an ideal actuator, OpenSees solves the same equations with the bearing served by dss
/// as with the bearing in its own model: the responses agree to the solution's tolerance
/// (NormDispIncr 1e-13; observed some 1e-11 m on 76 mm).
#[test]
fn an_ideal_site_reproduces_opensees_monolithic_response() {
    if !opensees() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (mono, hyb) = (dir.path().join("mono.json"), dir.path().join("hyb.json"));
    let st = script(&["monolithic", "--duration", "5"], &mono)
        .status()
        .unwrap();
    assert!(st.success());
    let port = free_port();
    let s = site(port, &["--once", "--ideal"]);
    let p = port.to_string();
    let st = script(&["hybrid", "--duration", "5", "--port", &p], &hyb)
        .status()
        .unwrap();
    let (code, r) = report(s);
    assert!(st.success(), "{r}");
    assert_eq!(code, Some(0));
    let (m, h) = (read(&mono), read(&hyb));
    assert_eq!(h.status, "completed");
    assert_eq!(m.x0.len(), h.x0.len());
    let peak = m.x0.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    assert!(peak > 0.01, "the bearing moves: {peak}");
    for (a, b) in [(&m.x0, &h.x0), (&m.x1, &h.x1)] {
        let e = a
            .iter()
            .zip(b.iter())
            .fold(0.0_f64, |acc, (x, y)| acc.max((x - y).abs()));
        assert!(e < 1e-9 * peak.max(1.0), "max difference {e} m");
    }
    assert!(r["end"].as_str().unwrap().contains("DIE"), "{r}");
    assert_eq!(r["commits"], 1000);
}

/// With the paper's actuator (6 ms delay, first-order servo, control-structure interaction) and
/// no compensation (HS), the hybrid simulation's error against the monolithic response is
/// reported.
#[test]
fn the_papers_actuator_without_compensation_has_an_error_that_is_reported() {
    if !opensees() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (mono, hyb) = (dir.path().join("mono.json"), dir.path().join("hyb.json"));
    let common = ["--duration", "4", "--dt", "0.001", "--explicit"];
    let mut a = vec!["monolithic"];
    a.extend(common);
    assert!(script(&a, &mono).status().unwrap().success());
    let port = free_port();
    let s = site(port, &["--once"]);
    let p = port.to_string();
    let mut a = vec!["hybrid", "--port", &p];
    a.extend(common);
    let st = script(&a, &hyb).status().unwrap();
    let (code, r) = report(s);
    assert!(st.success() && code == Some(0), "{r}");
    let (m, h) = (read(&mono), read(&hyb));
    assert_eq!(h.status, "completed");
    let (j1, j2) = j(&m.x0, &h.x0);
    let (j1s, j2s) = j(&m.x1, &h.x1);
    eprintln!(
        "HS with the paper's actuator over genericClient: bearing J1 = {j1:.4}, J2 = {j2:.4}; storey J1 = {j1s:.4}, J2 = {j2s:.4}; {} rig samples",
        r["rig_samples"]
    );
    // The actuator's lag shows (the ideal site agrees to 1e-9), and the test stays bounded.
    assert!(j1 > 1e-3 && j1 < 1.0, "J1 = {j1}");
    assert!(j2 > 1e-3 && j2 < 1.0, "J2 = {j2}");
    assert_eq!(r["rig_samples"], 4000);
    assert!(r["end"].as_str().unwrap().contains("ramped to rest"), "{r}");
}

#[test]
fn killing_opensees_ends_the_session_and_brings_the_rig_to_rest() {
    if !opensees() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let s = site(port, &["--once"]);
    let p = port.to_string();
    let mut py = script(
        &[
            "hybrid",
            "--duration",
            "60",
            "--dt",
            "0.001",
            "--explicit",
            "--port",
            &p,
        ],
        &dir.path().join("h.json"),
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    py.kill().unwrap();
    let _ = py.wait();
    let (code, r) = report(s);
    assert_eq!(code, Some(0), "{r}");
    let end = r["end"].as_str().unwrap();
    assert!(
        end.contains("went away") && end.contains("ramped to rest"),
        "{end}"
    );
    assert!(r["rig_samples"].as_u64().unwrap() > 0);
}

#[test]
fn stopping_the_site_ends_opensees_cleanly() {
    if !opensees() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let s = site(port, &["--once"]);
    let p = port.to_string();
    let out = dir.path().join("h.json");
    let mut py = script(
        &[
            "hybrid",
            "--duration",
            "60",
            "--dt",
            "0.001",
            "--explicit",
            "--port",
            &p,
        ],
        &out,
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: kill(2) on the child's pid.
    assert_eq!(unsafe { libc::kill(s.id() as i32, libc::SIGINT) }, 0);
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = py.try_wait().unwrap() {
            break st;
        }
        if t0.elapsed() > Duration::from_secs(20) {
            let _ = py.kill();
            panic!("OpenSees did not end after the site stopped");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (code, r) = report(s);
    assert_eq!(code, Some(0), "{r}");
    assert!(r["end"].as_str().unwrap().contains("NaN"), "{r}");
    assert_eq!(
        status.code(),
        Some(3),
        "the script reports the stopped site"
    );
    assert!(read(&out).status.contains("site stopped"));
}

/// Sizes that are not one actuator's, and an unknown action code: refused, the session ended,
/// the site alive and exiting normally.
#[test]
fn malformed_messages_are_refused_without_crashing() {
    let port = free_port();
    let s = site(port, &["--once"]);
    let mut c = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    let sizes: [i32; 11] = [2, 2, 2, 0, 1, 0, 0, 0, 2, 0, 256];
    let bytes: Vec<u8> = sizes.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.write_all(&bytes).unwrap();
    let mut buf = [0u8; 8];
    // The site closes the connection: EOF, no answer.
    assert_eq!(c.read(&mut buf).unwrap_or(0), 0);
    let (code, r) = report(s);
    assert_eq!(code, Some(0));
    assert_eq!(r["refused"], true);
    assert!(r["end"].as_str().unwrap().contains("one actuator"), "{r}");

    let port = free_port();
    let s = site(port, &["--once"]);
    let mut c = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    let sizes: [i32; 11] = [1, 1, 1, 0, 1, 0, 0, 0, 1, 0, 8];
    let bytes: Vec<u8> = sizes.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.write_all(&bytes).unwrap();
    let mut msg = [0.0f64; 8];
    msg[0] = 42.0;
    let bytes: Vec<u8> = msg.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.write_all(&bytes).unwrap();
    let (code, r) = report(s);
    assert_eq!(code, Some(0));
    assert!(
        r["end"]
            .as_str()
            .unwrap()
            .contains("unknown action code 42"),
        "{r}"
    );
}
