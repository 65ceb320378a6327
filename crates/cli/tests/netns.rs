//! Faults on a real network path: `dss run` and `dss rig serve` in two network namespaces, joined
//! through the kernel by veth pairs, with an impairment relay (`scripts/udp_impair.py`: delay,
//! jitter, loss, duplication, reordering) in a third namespace between them — this kernel has no
//! `netem` qdisc (`tc qdisc add … netem` answers "Specified qdisc kind is unknown"), so the
//! impairment is a separate process on the path, not dss's code. For dss's protocol and for the
//! raw profile. The test creates and removes its namespaces; it skips with a message where that
//! is not permitted (not root, no `ip netns`) or python3 is missing.
//!
//! ```text
//!  netns C (dss run)          netns X (udp_impair.py)              netns R (dss rig serve)
//!  10.77.1.1 ── veth ── 10.77.1.2 | 10.77.2.2 ── veth ── 10.77.2.1
//! ```

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

mod support;

use support::{openseespy, root};

fn ip(args: &[&str]) -> bool {
    Command::new("ip")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

static NEXT: AtomicU32 = AtomicU32::new(0);

/// The tests run one at a time: each is two 1 kHz loops and a relay on 2 cores, and two of them
/// side by side starve each other's loops (a 64-sample run of missed measurements, then the
/// stroke interlock, in one CI run).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Three namespaces and two veth pairs; removed on drop.
struct Path3 {
    c: String,
    x: String,
    r: String,
}

impl Path3 {
    fn new() -> Option<Path3> {
        let id = format!(
            "{}{}",
            std::process::id() % 100_000,
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let p = Path3 {
            c: format!("dssc{id}"),
            x: format!("dssx{id}"),
            r: format!("dssr{id}"),
        };
        for n in [&p.c, &p.x, &p.r] {
            if !ip(&["netns", "add", n]) {
                eprintln!("skipped: cannot create network namespaces (ip netns add: root needed)");
                return None;
            }
        }
        let (v1, v2, v3, v4) = (
            format!("dc{id}"),
            format!("dx{id}"),
            format!("dy{id}"),
            format!("dr{id}"),
        );
        let ok = ip(&["link", "add", &v1, "type", "veth", "peer", "name", &v2])
            && ip(&["link", "add", &v3, "type", "veth", "peer", "name", &v4])
            && ip(&["link", "set", &v1, "netns", &p.c])
            && ip(&["link", "set", &v2, "netns", &p.x])
            && ip(&["link", "set", &v3, "netns", &p.x])
            && ip(&["link", "set", &v4, "netns", &p.r])
            && ip(&["-n", &p.c, "addr", "add", "10.77.1.1/24", "dev", &v1])
            && ip(&["-n", &p.x, "addr", "add", "10.77.1.2/24", "dev", &v2])
            && ip(&["-n", &p.x, "addr", "add", "10.77.2.2/24", "dev", &v3])
            && ip(&["-n", &p.r, "addr", "add", "10.77.2.1/24", "dev", &v4])
            && [(&p.c, &v1), (&p.x, &v2), (&p.x, &v3), (&p.r, &v4)]
                .iter()
                .all(|(n, v)| ip(&["-n", n, "link", "set", v, "up"]))
            && [&p.c, &p.x, &p.r]
                .iter()
                .all(|n| ip(&["-n", n, "link", "set", "lo", "up"]));
        if !ok {
            eprintln!("skipped: cannot set up the veth pairs");
            return None;
        }
        Some(p)
    }

    fn exec(&self, ns: &str, program: &str) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns, program]);
        c
    }
}

impl Drop for Path3 {
    fn drop(&mut self) {
        for n in [&self.c, &self.x, &self.r] {
            ip(&["netns", "del", n]);
        }
    }
}

fn python() -> bool {
    let ok = Command::new("python3")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("skipped: python3 (the impairment relay) is missing");
    }
    ok
}

/// The relaxations of a loaded test machine (as `tests/cli.rs`), for both ends.
const RELAXED: [&str; 14] = [
    "duration=2",
    // a Python relay on a loaded 2-core machine answers some heartbeats after the dry run's
    // 50 ms: fewer of them, so that the round-trip check (every one answered) passes
    "realtime.ping_count=10",
    "realtime.priority=0",
    "realtime.lock_memory=false",
    "safety.max_lateness=10",
    "safety.link_loss=1000000",
    "safety.spike_force=1e9",
    "safety.spike_displacement=1",
    "safety.velocity=100",
    "safety.tracking_error=1",
    "realtime.max_rtt=1.0",
    "realtime.latency_probe=0.2",
    "realtime.max_wake_lateness=1.0",
    "realtime.watchdog=1.0",
];

fn sets(c: &mut Command, extra: &[&str]) {
    for s in RELAXED.iter().chain(extra) {
        c.arg("--set").arg(s);
    }
}

/// Serve in R, relay in X, run in C; (run's summary.json, the relay's counts). A dry run that
/// failed only on its round-trip check (a heartbeat the Python relay held beyond 50 ms on this
/// loaded machine), or a test aborted while its loop missed 20 or more deadlines, is tried
/// again, up to three times.
fn across(
    example: &str,
    extra: &[&str],
    relay: &[&str],
) -> Option<(serde_json::Value, serde_json::Value)> {
    if !python() {
        return None;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = Path3::new()?;
    for attempt in 1..=3 {
        let (code, summary, counts, text) = attempt_across(&p, example, extra, relay);
        let slow_ping = summary["dry_run"]["checks"].as_array().is_some_and(|c| {
            c.iter()
                .filter(|c| c["ok"] == false)
                .all(|c| c["name"] == "round trip")
        });
        if code == Some(1) && slow_ping && attempt < 3 {
            eprintln!("attempt {attempt}: the dry run's round trip lost a heartbeat; again");
            continue;
        }
        // The path is under test, not this VM's scheduler: a run stopped (aborted, or on a rig
        // limit that the starved rig reached) while the loop itself was starved (tens of missed
        // deadlines: the 2-core machine stalled, as it does for up to 150 ms; these tests run
        // without real-time priority) is tried again.
        let starved = summary["timing"]["missed_deadlines"]
            .as_u64()
            .is_some_and(|m| m >= 20);
        if matches!(code, Some(3..=5)) && starved && attempt < 3 {
            eprintln!(
                "attempt {attempt}: stopped (exit {code:?}) while the loop missed {} deadlines; \
                 again",
                summary["timing"]["missed_deadlines"]
            );
            continue;
        }
        assert_eq!(code, Some(0), "{text}");
        return Some((summary, counts));
    }
    None
}

fn attempt_across(
    p: &Path3,
    example: &str,
    extra: &[&str],
    relay: &[&str],
) -> (Option<i32>, serde_json::Value, serde_json::Value, String) {
    let dss = env!("CARGO_BIN_EXE_dss");
    let dir = tempfile::tempdir().unwrap();
    let mut serve = p.exec(&p.r, dss);
    serve.args([
        "rig",
        "serve",
        "--once",
        "--priority",
        "0",
        "--listen",
        "10.77.2.1:9000",
    ]);
    sets(&mut serve, extra);
    let server: Child = serve
        .arg(root().join("examples").join(example))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stats = dir.path().join("relay.json");
    let mut relay_cmd = p.exec(&p.x, "python3");
    let mut relay_proc = relay_cmd
        .arg(root().join("scripts/udp_impair.py"))
        .args([
            "--listen",
            "10.77.1.2:9000",
            "--forward",
            "10.77.2.1:9000",
            "--bind",
            "10.77.2.2:0",
            "--stats",
        ])
        .arg(&stats)
        .args(relay)
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let out = dir.path().join("run");
    let mut run = p.exec(&p.c, dss);
    run.args([
        "run",
        "--no-plots",
        "--quiet",
        "--rig",
        "udp://10.77.1.2:9000",
    ]);
    sets(&mut run, extra);
    let o = run
        .arg("--out")
        .arg(&out)
        .arg(root().join("examples").join(example))
        .output()
        .unwrap();
    let _ = server.wait_with_output();
    // SAFETY: kill(2) on our child's pid (ip netns exec execs python in place).
    unsafe { libc::kill(relay_proc.id() as i32, libc::SIGTERM) };
    let _ = relay_proc.wait();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let json = |path: &Path| -> serde_json::Value {
        std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default()
    };
    (
        o.status.code(),
        json(&out.join("summary.json")),
        json(&stats),
        text,
    )
}

const IMPAIR: [&str; 10] = [
    "--delay",
    "0.0002",
    "--jitter",
    "0.0002",
    "--loss",
    "0.01",
    "--duplicate",
    "0.01",
    "--reorder",
    "0.01",
];

fn report(what: &str, s: &serde_json::Value, relay: &serde_json::Value) {
    let q = &s["link"]["rtt_s"];
    let l = &s["link"]["stats"];
    eprintln!(
        "{what} across veth + relay: round trip p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs (jitter p99−p50 {:.0} µs); missed {}, late {}, duplicates {}, out of order {}; relay {relay}",
        1e6 * q["p50"].as_f64().unwrap(),
        1e6 * q["p99"].as_f64().unwrap(),
        1e6 * q["max"].as_f64().unwrap(),
        1e6 * (q["p99"].as_f64().unwrap() - q["p50"].as_f64().unwrap()),
        l["missed_samples"],
        l["late"],
        l["duplicates"],
        l["out_of_order"],
    );
}

#[test]
fn the_dss_protocol_across_an_impaired_veth_path() {
    // The relay's round trip (400-800 µs of delay, Python's own on top) is about a 1 ms sample;
    // at 2 ms the measurement's one-way trip is well inside the sample on a loaded machine too.
    let Some((s, relay)) = across(
        "realtime-loopback.toml",
        &["sample_time=0.002", "duration=4"],
        &IMPAIR,
    ) else {
        return;
    };
    report("dss protocol", &s, &relay);
    assert_eq!(s["outcome"]["kind"], "completed", "{}", s["outcome"]);
    assert!(relay["dropped"].as_u64().unwrap() > 10, "{relay}");
    assert!(relay["duplicated"].as_u64().unwrap() > 10, "{relay}");
    let l = &s["link"]["stats"];
    // Losses in either direction miss samples; duplicates are dropped by sequence number.
    assert!(l["missed_samples"].as_u64().unwrap() > 0, "{l}");
    assert!(l["duplicates"].as_u64().unwrap() > 0, "{l}");
    // The relay's delay is in the round trip: two passes of at least 200 µs.
    assert!(
        s["link"]["rtt_s"]["p50"].as_f64().unwrap() > 400e-6,
        "{}",
        s["link"]
    );
}

#[test]
fn the_raw_profile_across_an_impaired_veth_path() {
    // A raw target answers each command (it keeps no clock of its own here), so the whole round
    // trip must fit in the sample: the relay's 400-800 µs plus Python's own on a loaded machine
    // took most of a 1 ms sample (p50 950 µs in one CI run: 465 of 605 measurements missed, the
    // extrapolated plant ran away). At 2 ms the round trip takes under half the sample, as a lab
    // would choose for a path this slow; 4 s keep some 4000 datagrams through the relay.
    let Some((s, relay)) = across(
        "realtime-raw.toml",
        &["sample_time=0.002", "duration=4"],
        &IMPAIR,
    ) else {
        return;
    };
    report("raw profile", &s, &relay);
    assert_eq!(s["outcome"]["kind"], "completed", "{}", s["outcome"]);
    assert!(relay["dropped"].as_u64().unwrap() > 10, "{relay}");
    let l = &s["link"]["stats"];
    assert!(l["missed_samples"].as_u64().unwrap() > 0, "{l}");
    assert!(
        l["duplicates"].as_u64().unwrap() + l["late"].as_u64().unwrap() > 0,
        "{l}"
    );
    assert!(
        s["link"]["rtt_s"]["p50"].as_f64().unwrap() > 400e-6,
        "{}",
        s["link"]
    );
}

/// Two namespaces joined by one veth pair (OpenSees's TCP or UDP needs no relay); removed on
/// drop.
struct Pair {
    a: String,
    b: String,
}

impl Pair {
    fn new() -> Option<Pair> {
        let id = format!(
            "{}{}",
            std::process::id() % 100_000,
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let p = Pair {
            a: format!("dssa{id}"),
            b: format!("dssb{id}"),
        };
        for n in [&p.a, &p.b] {
            if !ip(&["netns", "add", n]) {
                eprintln!("skipped: cannot create network namespaces (ip netns add: root needed)");
                return None;
            }
        }
        let (va, vb) = (format!("da{id}"), format!("db{id}"));
        let ok = ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb])
            && ip(&["link", "set", &va, "netns", &p.a])
            && ip(&["link", "set", &vb, "netns", &p.b])
            && ip(&["-n", &p.a, "addr", "add", "10.77.3.1/24", "dev", &va])
            && ip(&["-n", &p.b, "addr", "add", "10.77.3.2/24", "dev", &vb])
            && [(&p.a, &va), (&p.b, &vb)]
                .iter()
                .all(|(n, v)| ip(&["-n", n, "link", "set", v, "up"]))
            && [&p.a, &p.b]
                .iter()
                .all(|n| ip(&["-n", n, "link", "set", "lo", "up"]));
        if !ok {
            eprintln!("skipped: cannot set up the veth pair");
            return None;
        }
        Some(p)
    }

    fn exec(&self, ns: &str, program: &str) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns, program]);
        c
    }
}

impl Drop for Pair {
    fn drop(&mut self) {
        for n in [&self.a, &self.b] {
            ip(&["netns", "del", n]);
        }
    }
}

/// One hybrid analysis of `steps` explicit steps at dt = 1 ms: the site (`--ideal`) in
/// namespace B at `host`, OpenSees (`scripts/openfresco_2dof.py`) in `client_ns`; the site's
/// report and the script's wall time per step (s).
fn openfresco_once(
    p: &Pair,
    client_ns: &str,
    host: &str,
    udp: bool,
    steps: u32,
) -> (serde_json::Value, serde_json::Value, f64) {
    let dss = env!("CARGO_BIN_EXE_dss");
    let dir = tempfile::tempdir().unwrap();
    let mut site = p.exec(&p.b, dss);
    site.args([
        "rig",
        "serve",
        "--protocol",
        "openfresco",
        "--once",
        "--ideal",
    ])
    .args(["--json", "--listen", &format!("{host}:9100")]);
    if udp {
        site.args(["--transport", "udp"]);
    }
    let site = site
        .arg(root().join("examples/openfresco.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let out = dir.path().join("h.json");
    let duration = format!("{}", f64::from(steps) * 1e-3);
    let mut script = p.exec(client_ns, "python3");
    script
        .arg(root().join("scripts/openfresco_2dof.py"))
        .args(["hybrid"])
        .arg(&out)
        .args([
            "--port",
            "9100",
            "--host",
            host,
            "--explicit",
            "--dt",
            "0.001",
        ])
        .args(["--duration", &duration]);
    if udp {
        script.arg("--udp");
    }
    let st = script.stderr(Stdio::null()).status().unwrap();
    let o = site.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text.lines().rfind(|l| l.starts_with('{')).unwrap_or("{}");
    let report: serde_json::Value = serde_json::from_str(line).unwrap();
    assert!(st.success(), "{report}");
    assert_eq!(o.status.code(), Some(0), "{report}");
    let h: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let wall = h["wall_s"].as_f64().unwrap();
    (report, h, wall / f64::from(steps))
}

/// OpenSees's genericClient in namespace A and `dss rig serve --protocol openfresco` in B,
/// joined by a veth pair, over TCP and over UDP, each beside the same run over loopback (both
/// in B), interleaved: the analysis completes over the kernel path and its wall time per step —
/// a setTrialResponse, a getForce answered, a commit: the round trip of a step, OpenSees's own
/// work included — is reported side by side.
#[test]
fn openfresco_across_a_veth_pair() {
    if !openseespy() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(p) = Pair::new() else {
        return;
    };
    let steps = 2000;
    for udp in [false, true] {
        let mut per_step = Vec::new();
        for (path, ns, host) in [
            ("loopback", p.b.as_str(), "127.0.0.1"),
            ("veth", p.a.as_str(), "10.77.3.2"),
        ] {
            let (r, h, step) = openfresco_once(&p, ns, host, udp, steps);
            assert_eq!(h["status"], "completed", "{r}");
            assert_eq!(r["commits"], steps, "{r}");
            assert!(r["end"].as_str().unwrap().contains("DIE"), "{r}");
            assert_eq!(r["transport"], if udp { "udp" } else { "tcp" });
            per_step.push((path, step));
        }
        eprintln!(
            "OpenFresco over {}: {steps} explicit steps, wall time per step {}",
            if udp { "UDP" } else { "TCP" },
            per_step
                .iter()
                .map(|(p, s)| format!("{p} {:.0} µs", 1e6 * s))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}
