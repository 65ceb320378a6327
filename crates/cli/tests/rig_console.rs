//! `dss rig serve --console ADDR`: the rig's side on the console while `dss run` drives it over
//! loopback, STOP refused without the token, and with it the rig ramped to rest and the session
//! ended (the controller's test stops: it is not completed).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::Stdio;
use std::time::{Duration, Instant};

use serde_json::Value;

mod support;

use support::{dss, example, free_udp_port};

/// One HTTP request to the console; (status code, body).
fn http(a: SocketAddr, method: &str, path: &str, token: Option<&str>) -> (u16, String) {
    let mut c = TcpStream::connect(a).unwrap();
    let tok = token.map_or(String::new(), |t| format!("X-DSS-Token: {t}\r\n"));
    write!(
        c,
        "{method} {path} HTTP/1.1\r\nHost: {a}\r\n{tok}Content-Length: 0\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    let _ = c.read_to_string(&mut out);
    let code = out
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, out.split("\r\n\r\n").nth(1).unwrap_or("").to_string())
}

fn status(a: SocketAddr) -> Value {
    serde_json::from_str(&http(a, "GET", "/status", None).1).unwrap_or_default()
}

#[test]
fn the_rig_console_shows_the_session_and_its_stop_brings_the_rig_to_rest() {
    let port = free_udp_port();
    let mut rig = dss()
        .args(["rig", "serve", "--once", "--priority", "0"])
        .args(["--set", "realtime.watchdog=1.0"])
        .args(["--set", "realtime.session_timeout=5.0"])
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"))
        .args(["--console", "127.0.0.1:0", "--console-linger", "0.5"])
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(rig.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    // "console: http://127.0.0.1:PORT/  STOP token: HEX"
    let url = first
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no console address in {first:?}"));
    let console: SocketAddr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .parse()
        .unwrap();
    let token = first
        .split("STOP token: ")
        .nth(1)
        .unwrap()
        .trim()
        .to_string();
    let t0 = Instant::now();
    while status(console)["phase"].is_null() && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(status(console)["phase"], "waiting for a controller");
    let dir = tempfile::tempdir().unwrap();
    let mut run = dss()
        .args(["run", "--no-plots", "-q"])
        .args(["--set", "duration=30", "--set", "realtime.priority=0"])
        .args(["--set", "safety.max_lateness=10"])
        .args(["--set", "safety.link_loss=1000000"])
        .args(["--set", "safety.spike_force=1e9"])
        .args(["--set", "safety.spike_displacement=1"])
        .args([
            "--set",
            "safety.velocity=100",
            "--set",
            "safety.tracking_error=1",
        ])
        .args([
            "--set",
            "realtime.watchdog=1.0",
            "--set",
            "realtime.max_rtt=1.0",
        ])
        .args(["--set", "realtime.latency_probe=0.2"])
        .args(["--set", "realtime.max_wake_lateness=1.0"])
        .arg("--rig")
        .arg(format!("udp://127.0.0.1:{port}"))
        .arg("--out")
        .arg(dir.path().join("run"))
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The commands and the rig's response arrive while the test runs.
    let t0 = Instant::now();
    let f = loop {
        let f = status(console);
        if f["phase"] == "test" && f["samples"].as_u64().unwrap_or(0) > 300 {
            break f;
        }
        assert!(t0.elapsed() < Duration::from_secs(90), "no live data: {f}");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(!f["u"].as_array().unwrap().is_empty(), "{f}");
    assert_eq!(f["watchdog"], "armed");
    assert!(f["link"]["received"].as_u64().unwrap() > 300);
    // Without the token, or with a wrong one: refused, the test goes on.
    assert_eq!(http(console, "POST", "/stop", None).0, 403);
    assert_eq!(http(console, "POST", "/stop", Some("00")).0, 403);
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        run.try_wait().unwrap().is_none(),
        "a refused STOP stopped the test"
    );
    // With it: the rig ramps to rest, then the session and the server end.
    assert_eq!(http(console, "POST", "/stop", Some(&token)).0, 200);
    let t0 = Instant::now();
    let served = loop {
        if let Some(s) = rig.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the rig did not stop"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    // The test was stopped by the rig's operator: `--once` exits with its outcome, aborted
    // (interrupted), status 4.
    assert_eq!(served.code(), Some(4));
    let mut out = String::new();
    rig.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    assert!(out.contains("ramped to rest"), "{out}");
    let t0 = Instant::now();
    let code = loop {
        if let Some(s) = run.try_wait().unwrap() {
            break s.code();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "dss run did not stop"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(
        matches!(code, Some(3..=5)),
        "the controller's test stops, not completed: {code:?}"
    );
}
