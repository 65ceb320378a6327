//! `dss rig serve --protocol openfresco` against a real OpenSees: openseespy's `genericClient`
//! element, driven by `scripts/openfresco_2dof.py` (the paper's 2-DOF structure with the bearing
//! as the experimental element). Skips with a message where `python3 -c "import
//! openseespy.opensees"` fails (`pip install openseespy`; it needs `libblas3 liblapack3`).
//! The malformed-message tests need no Python.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::{dss, free_tcp_port as free_port, free_udp_port, openseespy, root};

/// One OpenSees test at a time: they run processes in real time, and a loaded machine running
/// them all at once makes their timing (and the real rig's pacing) the machine's.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn opensees() -> Option<std::sync::MutexGuard<'static, ()>> {
    if !openseespy() {
        return None;
    }
    Some(ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner()))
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
    ideal_site_reproduces_monolithic(false);
}

/// The same over UDP (`genericClient … -udp`, `dss rig serve --transport udp`): the same
/// messages, one datagram each.
#[test]
fn an_ideal_site_over_udp_reproduces_opensees_monolithic_response() {
    ideal_site_reproduces_monolithic(true);
}

/// `--transport udp` for the site, `--udp` for the script.
fn over(udp: bool) -> (&'static [&'static str], &'static [&'static str]) {
    if udp {
        (&["--transport", "udp"], &["--udp"])
    } else {
        (&[], &[])
    }
}

fn ideal_site_reproduces_monolithic(udp: bool) {
    let Some(_one) = opensees() else {
        return;
    };
    let (site_t, script_t) = over(udp);
    let dir = tempfile::tempdir().unwrap();
    let (mono, hyb) = (dir.path().join("mono.json"), dir.path().join("hyb.json"));
    let st = script(&["monolithic", "--duration", "5"], &mono)
        .status()
        .unwrap();
    assert!(st.success());
    let port = free_port();
    let s = site(port, &[&["--once", "--ideal"], site_t].concat());
    let p = port.to_string();
    let st = script(
        &[&["hybrid", "--duration", "5", "--port", &p], script_t].concat(),
        &hyb,
    )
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
    assert_eq!(r["transport"], if udp { "udp" } else { "tcp" });
}

/// With the paper's actuator (6 ms delay, first-order servo, control-structure interaction) and
/// no compensation (HS), the hybrid simulation's error against the monolithic response is
/// reported.
/// OpenSees's monolithic response and the hybrid one with the site's extra arguments `site_args`
/// (4 s, explicit, dt = T = 1 ms): the bearing's and the storey's (J1, J2) and the site's report.
fn hybrid_errors(dir: &Path, site_args: &[&str]) -> ((f64, f64), (f64, f64), serde_json::Value) {
    let (mono, hyb) = (dir.join("mono.json"), dir.join("hyb.json"));
    let common = ["--duration", "4", "--dt", "0.001", "--explicit"];
    if !mono.exists() {
        let mut a = vec!["monolithic"];
        a.extend(common);
        assert!(script(&a, &mono).status().unwrap().success());
    }
    let port = free_port();
    let mut args = vec!["--once"];
    args.extend(site_args);
    let s = site(port, &args);
    let p = port.to_string();
    let mut a = vec!["hybrid", "--port", &p];
    a.extend(common);
    let st = script(&a, &hyb).status().unwrap();
    let (code, r) = report(s);
    assert!(st.success() && code == Some(0), "{r}");
    let (m, h) = (read(&mono), read(&hyb));
    assert_eq!(h.status, "completed");
    assert_eq!(r["rig_samples"], 4000);
    assert!(r["end"].as_str().unwrap().contains("ramped to rest"), "{r}");
    (j(&m.x0, &h.x0), j(&m.x1, &h.x1), r)
}

#[test]
fn the_papers_actuator_without_compensation_has_an_error_that_is_reported() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let ((j1, j2), (j1s, j2s), r) = hybrid_errors(dir.path(), &[]);
    eprintln!(
        "HS with the paper's actuator over genericClient: bearing J1 = {j1:.4}, J2 = {j2:.4}; storey J1 = {j1s:.4}, J2 = {j2s:.4}; {} rig samples",
        r["rig_samples"]
    );
    // The actuator's lag shows (the ideal site agrees to 1e-9), and the test stays bounded.
    assert!(j1 > 1e-3 && j1 < 1.0, "J1 = {j1}");
    assert!(j2 > 1e-3 && j2 < 1.0, "J2 = {j2}");
}

/// The description's `[controller.hs]` compensation (as `dss run`'s HS: extrapolation over the
/// rig's 6 ms delay, or the inverse of its a = 75 1/s lag) is applied to the command into the
/// rig: the hybrid response comes closer to OpenSees's monolithic one than without it. (Both at
/// once over-compensate this rig: J2 ≈ 1.4; `dss simulate` with HS and the same keys reaches
/// the rig's force limit at 0.05 s.)
#[test]
fn the_sites_hs_compensation_brings_the_hybrid_response_closer() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let ((_, plain), _, _) = hybrid_errors(dir.path(), &[]);
    let extrapolated = [
        "--set",
        "controller.hs.order=3",
        "--set",
        "controller.hs.horizon=0.006",
    ];
    let ((_, j2x), _, r) = hybrid_errors(dir.path(), &extrapolated);
    let inverse = ["--set", "controller.hs.inverse_actuator=75"];
    let ((j1, j2), (j1s, j2s), _) = hybrid_errors(dir.path(), &inverse);
    eprintln!(
        "HS over genericClient, bearing J2: {plain:.4} without compensation, {j2x:.4} with extrapolation (order 3 over 6 ms); with the inverse actuator (a = 75 1/s): bearing J1 = {j1:.4}, J2 = {j2:.4}; storey J1 = {j1s:.4}, J2 = {j2s:.4}"
    );
    assert!(
        j2x < 0.9 * plain,
        "J2 {j2x} extrapolated vs {plain} without"
    );
    assert!(
        j2 < 0.5 * plain,
        "J2 {j2} with the inverse actuator vs {plain} without"
    );
    assert_eq!(r["outcome"]["kind"], "completed", "{r}");
    // A bad setting is refused with its key, before any session.
    let out = dss()
        .args(["rig", "serve", "--protocol", "openfresco", "--once"])
        .args(["--set", "controller.hs.order=9", "--listen", "127.0.0.1:0"])
        .arg(root().join("examples/openfresco.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("controller.hs"), "{err}");
}

#[test]
fn killing_opensees_ends_the_session_and_brings_the_rig_to_rest() {
    killing_opensees_brings_the_rig_to_rest(false);
}

/// Over UDP there is no connection to close: the site takes `realtime.session_timeout` of
/// silence as OpenSees gone.
#[test]
fn killing_opensees_over_udp_ends_the_session_and_brings_the_rig_to_rest() {
    killing_opensees_brings_the_rig_to_rest(true);
}

fn killing_opensees_brings_the_rig_to_rest(udp: bool) {
    let Some(_one) = opensees() else {
        return;
    };
    let (site_t, script_t) = over(udp);
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let s = site(port, &[&["--once"], site_t].concat());
    let p = port.to_string();
    let mut py = script(&long_run(&p, "0.001", script_t), &dir.path().join("h.json"))
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    py.kill().unwrap();
    let _ = py.wait();
    let (code, r) = report(s);
    // The test did not complete: aborted (the link to OpenSees), exit status 4.
    assert_eq!(code, Some(4), "{r}");
    assert_eq!(r["outcome"]["kind"], "aborted", "{r}");
    assert_eq!(r["outcome"]["cause"], "link", "{r}");
    let end = r["end"].as_str().unwrap();
    assert!(
        end.contains("went away") && end.contains("ramped to rest"),
        "{end}"
    );
    if udp {
        assert!(end.contains("silent for"), "{end}");
    }
    assert!(r["rig_samples"].as_u64().unwrap() > 0);
}

#[test]
fn stopping_the_site_ends_opensees_cleanly() {
    stopping_the_site_ends_opensees(false);
}

#[test]
fn stopping_the_site_over_udp_ends_opensees_cleanly() {
    stopping_the_site_ends_opensees(true);
}

fn stopping_the_site_ends_opensees(udp: bool) {
    let Some(_one) = opensees() else {
        return;
    };
    let (site_t, script_t) = over(udp);
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let s = site(port, &[&["--once"], site_t].concat());
    let p = port.to_string();
    let out = dir.path().join("h.json");
    let mut py = script(&long_run(&p, "0.001", script_t), &out)
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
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
    assert_eq!(code, Some(4), "{r}");
    assert_eq!(r["outcome"]["cause"], "interrupted", "{r}");
    assert!(r["end"].as_str().unwrap().contains("NaN"), "{r}");
    assert_eq!(
        status.code(),
        Some(3),
        "the script reports the stopped site"
    );
    assert!(read(&out).status.contains("site stopped"));
}

/// OpenSees's genericClient with 2 or 3 degrees of freedom at the site (`-dof 1 2`, `-dof 1 2 3`;
/// scripts/openfresco_multidof.py): the site, which drives one actuator, refuses the element
/// with an error that says so and what to do, answers its requests with NaN forces so that its
/// analysis fails at once, and OpenSees ends (no hang on a closed connection); the rig never
/// moves, the site exits 0.
#[test]
fn a_multi_dof_element_is_refused_and_opensees_ends() {
    let Some(_one) = opensees() else {
        return;
    };
    for dofs in ["2", "3"] {
        let dir = tempfile::tempdir().unwrap();
        let port = free_port();
        let s = site(port, &["--once"]);
        let out = dir.path().join("md.json");
        let mut py = Command::new("python3")
            .arg(root().join("scripts/openfresco_multidof.py"))
            .arg(&out)
            .args(["--port", &port.to_string(), "--dofs", dofs])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let status = wait_or_kill(&mut py, 20, "OpenSees did not end after the refusal");
        let (code, r) = report(s);
        assert_eq!(code, Some(0), "{r}");
        assert_eq!(r["refused"], true, "{r}");
        assert_eq!(r["outcome"], serde_json::Value::Null, "{r}");
        assert_eq!(r["rig_samples"], 0, "{r}");
        let end = r["end"].as_str().unwrap();
        assert!(
            end.contains(&format!("{dofs} degrees of freedom at the site"))
                && end.contains("one -dof per actuator"),
            "{r}"
        );
        assert!(end.contains("NaN"), "{r}");
        assert!(status.success(), "the script ends normally: {status:?}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(v["status"], "failed", "{v}");
        assert_eq!(v["steps"], 0, "{v}");
    }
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
    // Refused before the rig moved: no test ran, no outcome, exit 0.
    assert_eq!(code, Some(0));
    assert_eq!(r["outcome"], serde_json::Value::Null, "{r}");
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
    // The rig had started: the session's test is aborted (exit 4), not completed.
    assert_eq!(code, Some(4), "{r}");
    assert_eq!(r["outcome"]["kind"], "aborted", "{r}");
    assert!(
        r["end"]
            .as_str()
            .unwrap()
            .contains("unknown action code 42"),
        "{r}"
    );
}

/// Over UDP: a first datagram that is not OpenSees's one-byte hello, a sizes datagram of the
/// wrong length, and an unknown action code are refused; the site stays alive and exits
/// normally. Datagrams from another address during a session are not the session's.
#[test]
fn malformed_datagrams_are_refused_without_crashing() {
    use std::net::UdpSocket;
    let at = |port: u16| -> UdpSocket {
        let c = UdpSocket::bind("127.0.0.1:0").unwrap();
        c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        c.connect(("127.0.0.1", port)).unwrap();
        c
    };
    let udp = ["--once", "--transport", "udp"];

    let port = free_udp_port();
    let s = site(port, &udp);
    at(port).send(b"hello").unwrap();
    let (code, r) = report(s);
    // Refused before the rig moved: no test ran, no outcome, exit 0.
    assert_eq!(code, Some(0));
    assert_eq!(r["outcome"], serde_json::Value::Null, "{r}");
    assert_eq!(r["refused"], true);
    assert!(r["end"].as_str().unwrap().contains("1-byte hello"), "{r}");

    let port = free_udp_port();
    let s = site(port, &udp);
    let c = at(port);
    c.send(b"a").unwrap();
    let mut b = [0u8; 16];
    assert_eq!(
        c.recv(&mut b).unwrap(),
        1,
        "the handshake answer is one byte"
    );
    let sizes: [i32; 10] = [1, 1, 1, 0, 1, 0, 0, 0, 1, 0];
    let bytes: Vec<u8> = sizes.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.send(&bytes).unwrap();
    let (code, r) = report(s);
    // Refused before the rig moved: no test ran, no outcome, exit 0.
    assert_eq!(code, Some(0));
    assert_eq!(r["outcome"], serde_json::Value::Null, "{r}");
    assert_eq!(r["refused"], true);
    assert!(
        r["end"]
            .as_str()
            .unwrap()
            .contains("40-byte datagram where 44"),
        "{r}"
    );

    let port = free_udp_port();
    let s = site(port, &udp);
    let c = at(port);
    c.send(b"a").unwrap();
    assert_eq!(c.recv(&mut b).unwrap(), 1);
    let sizes: [i32; 11] = [1, 1, 1, 0, 1, 0, 0, 0, 1, 0, 8];
    let bytes: Vec<u8> = sizes.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.send(&bytes).unwrap();
    // Another sender's well-formed request is not answered (the site serves its peer only).
    let other = at(port);
    let mut msg = [0.0f64; 8];
    msg[0] = 10.0;
    let get_force: Vec<u8> = msg.iter().flat_map(|x| x.to_le_bytes()).collect();
    other.send(&get_force).unwrap();
    other
        .set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    assert!(other.recv(&mut b).is_err(), "a stranger was answered");
    // The peer's is.
    c.send(&get_force).unwrap();
    let mut ans = [0u8; 64];
    assert_eq!(c.recv(&mut ans).unwrap(), 64, "dataSize doubles");
    msg[0] = 42.0;
    let bytes: Vec<u8> = msg.iter().flat_map(|x| x.to_le_bytes()).collect();
    c.send(&bytes).unwrap();
    let (code, r) = report(s);
    // The rig had started: the session's test is aborted (exit 4), not completed.
    assert_eq!(code, Some(4), "{r}");
    assert_eq!(r["outcome"]["kind"], "aborted", "{r}");
    assert!(
        r["end"]
            .as_str()
            .unwrap()
            .contains("unknown action code 42"),
        "{r}"
    );
    assert_eq!(r["forces"], 1);
}

/// A second `dss rig serve --protocol dss` process standing in for the lab's rig.
fn real_rig(port: u16) -> Child {
    real_rig_with(port, &[])
}

/// [`real_rig`] with more arguments (`--set faults.…`).
fn real_rig_with(port: u16, extra: &[&str]) -> Child {
    let c = dss()
        .args(["rig", "serve", "--protocol", "dss", "--json", "--once"])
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

/// The site as the controller side of dss's protocol to a "real rig" (another process over
/// loopback): OpenSees's trials drive it in real time, its measured forces come back, and the
/// hybrid response is the one the site gets with the same virtual rig in its own process, to
/// within what real-time pacing changes (a late command, a stood-in measurement).
#[test]
fn the_site_drives_a_real_rig_through_dss_link() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let common = ["--duration", "3", "--dt", "0.002", "--explicit"];
    let (mono, hyb) = (dir.path().join("mono.json"), dir.path().join("hyb.json"));
    let mut a = vec!["monolithic"];
    a.extend(common);
    assert!(script(&a, &mono).status().unwrap().success());

    let rig_port = free_udp_port();
    let rig = real_rig(rig_port);
    let port = free_port();
    let url = format!("udp://127.0.0.1:{rig_port}");
    // OpenSees is not a real-time program: under load a step can take longer than a sample.
    let s = site(
        port,
        &["--once", "--rig", &url, "--set", "safety.link_loss=500"],
    );
    let p = port.to_string();
    let mut a = vec!["hybrid", "--port", &p];
    a.extend(common);
    let st = script(&a, &hyb).status().unwrap();
    let (code, r) = report(s);
    assert!(st.success() && code == Some(0), "{r}");
    let (rcode, rr) = report(rig);
    assert_eq!(rcode, Some(0), "{rr}");
    assert_eq!(r["outcome"]["kind"], "completed", "{r}");
    assert_eq!(rr["outcome"]["kind"], "completed", "{rr}");
    let (m, h) = (read(&mono), read(&hyb));
    assert_eq!(h.status, "completed");
    // 3 s at T = 1 ms, plus the ramp to rest; the real rig applied the commands.
    assert!(r["rig_samples"].as_u64().unwrap() >= 3000, "{r}");
    let link = &r["rig_link"];
    assert_eq!(link["protocol"], "dss", "{r}");
    assert!(rr["commands"].as_u64().unwrap() >= 3000, "{rr}");
    assert!(rr["started"].as_bool().unwrap(), "{rr}");
    let (j1, j2) = j(&m.x0, &h.x0);
    eprintln!(
        "HS through dss's link to a rig process: bearing J1 = {j1:.4}, J2 = {j2:.4}; {} missed, {} late, rtt p50 {:.0} µs; rig: {} commands late, {} held",
        link["missed"],
        link["late"],
        1e6 * link["rtt"]["p50"].as_f64().unwrap_or(f64::NAN),
        rr["commands_late"],
        rr["held"]
    );
    // The actuator's lag shows as with the in-process rig (J1 0.099 there); how much more the
    // late commands add is the machine's load (observed J1 0.056 to 0.143), so only finite.
    assert!(j1 > 1e-3 && j1.is_finite(), "J1 = {j1}");
    assert!(j2 > 1e-3 && j2.is_finite(), "J2 = {j2}");
    assert!(r["end"].as_str().unwrap().contains("ramped to rest"), "{r}");
}

/// Killing the real rig mid-test: the site's link is lost (`safety.link_loss` missed
/// measurements), the session ends as a rig fault, and OpenSees is told (NaN forces) and ends.
/// (`link_loss` is raised so that OpenSees's own slowness under load does not end it first.)
#[test]
fn killing_the_real_rig_ends_the_site_and_opensees() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rig_port = free_udp_port();
    let mut rig = real_rig(rig_port);
    let port = free_port();
    let url = format!("udp://127.0.0.1:{rig_port}");
    let s = site(
        port,
        &["--once", "--rig", &url, "--set", "safety.link_loss=500"],
    );
    let p = port.to_string();
    let out = dir.path().join("h.json");
    let mut py = script(&long_run(&p, "0.002", &[]), &out).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    rig.kill().unwrap();
    let _ = rig.wait();
    let status = wait_or_kill(&mut py, 20, "OpenSees did not end after the rig was killed");
    let (code, r) = report(s);
    assert_eq!(code, Some(4), "{r}");
    assert_eq!(r["outcome"]["cause"], "link", "{r}");
    let end = r["end"].as_str().unwrap();
    assert!(end.contains("rig fault") && end.contains("NaN"), "{end}");
    // The link was lost after the kill, not before.
    assert!(r["last_time_s"].as_f64().unwrap() > 0.3, "{r}");
    assert_eq!(r["refused"], true);
    assert_eq!(
        status.code(),
        Some(3),
        "the script reports the stopped site"
    );
}

/// A rig fault injected mid-test through the real rig's `[faults]` (every measurement dropped
/// from 1 s on): the site loses its link to the rig, ends the hybrid test as aborted (`link`),
/// tells OpenSees (NaN forces) and the rig (the typed outcome in its Bye): both sides report
/// that fault and exit with status 4 — the rig's report does not read as a completed test.
#[test]
fn a_rig_fault_mid_test_is_reported_by_the_site_and_the_rig() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rig_port = free_udp_port();
    let rig = real_rig_with(
        rig_port,
        &["--set", "faults.drop=1.0", "--set", "faults.after=1.0"],
    );
    let port = free_port();
    let url = format!("udp://127.0.0.1:{rig_port}");
    let s = site(
        port,
        &["--once", "--rig", &url, "--set", "safety.link_loss=200"],
    );
    let p = port.to_string();
    let out = dir.path().join("h.json");
    let mut py = script(&long_run(&p, "0.002", &[]), &out).spawn().unwrap();
    let status = wait_or_kill(&mut py, 30, "OpenSees did not end after the rig fault");
    let (code, r) = report(s);
    let (rcode, rr) = report(rig);
    assert_eq!(code, Some(4), "{r}");
    let o = &r["outcome"];
    assert_eq!(o["kind"], "aborted", "{r}");
    assert_eq!(o["cause"], "link", "{r}");
    assert!(o["reason"].as_str().unwrap().contains("rig fault"), "{r}");
    // Not before the fault (t = 1 s of the rig's clock).
    let at = o["at_s"].as_f64().unwrap();
    assert!(at > 0.5, "{r}");
    assert_eq!(
        status.code(),
        Some(3),
        "the script reports the stopped site"
    );
    // The rig: told by the site's Bye, the same outcome; exit 4.
    assert_eq!(rcode, Some(4), "{rr}");
    assert_eq!(rr["outcome"]["kind"], "aborted", "{rr}");
    assert_eq!(rr["outcome"]["cause"], "link", "{rr}");
    assert_eq!(rr["outcome"]["at_s"], o["at_s"], "{rr}");
    let end = rr["end"].as_str().unwrap();
    assert!(end.contains("bye from the controller (Aborted"), "{end}");
    assert!(!end.contains("Completed"), "{end}");
    assert!(rr["faults"]["dropped"].as_u64().unwrap() > 0, "{rr}");
}

/// Killing the site mid-test: the real rig's session times out on the silence and ends with its
/// rig at rest (its watchdog); the rig process exits normally.
#[test]
fn killing_the_site_ends_the_real_rigs_session() {
    let Some(_one) = opensees() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rig_port = free_udp_port();
    let rig = real_rig(rig_port);
    let port = free_port();
    let url = format!("udp://127.0.0.1:{rig_port}");
    let mut s = site(
        port,
        &["--once", "--rig", &url, "--set", "safety.link_loss=500"],
    );
    let p = port.to_string();
    let mut py = script(&long_run(&p, "0.002", &[]), &dir.path().join("h.json"))
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    s.kill().unwrap();
    let _ = s.wait();
    let (rcode, rr) = report(rig);
    // OpenSees's TCP_Socket does not notice the closed connection (see the module docs).
    let _ = py.kill();
    let _ = py.wait();
    // The rig's test was aborted on the lost link (exit 4), not completed.
    assert_eq!(rcode, Some(4), "{rr}");
    assert_eq!(rr["outcome"]["cause"], "link", "{rr}");
    assert!(rr["started"].as_bool().unwrap(), "{rr}");
    assert!(
        rr["end"]
            .as_str()
            .unwrap()
            .contains("no datagram from the controller"),
        "{rr}"
    );
}

fn wait_or_kill(c: &mut Child, secs: u64, why: &str) -> std::process::ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(st) = c.try_wait().unwrap() {
            return st;
        }
        if t0.elapsed() > Duration::from_secs(secs) {
            let _ = c.kill();
            panic!("{why}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A 60 s explicit analysis at `dt` against the site at port `p` (ended by the tests long before).
fn long_run<'a>(p: &'a str, dt: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "hybrid",
        "--duration",
        "60",
        "--dt",
        dt,
        "--explicit",
        "--port",
        p,
    ];
    a.extend_from_slice(extra);
    a
}
