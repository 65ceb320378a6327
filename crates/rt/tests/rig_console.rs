//! The rig's side of the console (`dss rig serve --console`): the tap allocates nothing, every
//! step of a session reaches the console (dss protocol and raw profile), and STOP on the rig's
//! side brings the rig to rest before the session ends.

mod common;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::*;
use dss_rt::RigServer;
use dss_rt::console::rig::{RING_SAMPLES, RigConsole, RigPhase, RigSample};
use dss_rt::raw_server::RawServer;
use serde_json::Value;

fn allocations() -> u64 {
    counting_alloc::allocations_on_this_thread()
}

fn console() -> RigConsole {
    RigConsole::start(
        "127.0.0.1:0".parse().unwrap(),
        false,
        Arc::new(AtomicBool::new(false)),
        1e-3,
        "rig",
    )
    .unwrap()
}

fn status(a: SocketAddr) -> Value {
    let mut c = TcpStream::connect(a).unwrap();
    write!(c, "GET /status HTTP/1.1\r\nHost: {a}\r\n\r\n").unwrap();
    let mut out = String::new();
    let _ = c.read_to_string(&mut out);
    serde_json::from_str(out.split("\r\n\r\n").nth(1).unwrap_or("{}")).unwrap_or_default()
}

/// The latest frame once `done` holds (at most 10 s).
fn until(a: SocketAddr, done: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let f = status(a);
        if done(&f) {
            return f;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "{f}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn offering_a_sample_allocates_nothing_and_never_waits() {
    let mut c = console();
    let mut tap = c.take_tap().unwrap();
    let s = RigSample {
        phase: RigPhase::Test,
        t_s: 1.0,
        ..RigSample::default()
    };
    tap.offer(&s);
    let before = allocations();
    let t0 = Instant::now();
    // Far more than the ring holds, faster than the console drains: the rest is dropped.
    for _ in 0..(4 * RING_SAMPLES) {
        tap.offer(&s);
    }
    let took = t0.elapsed();
    assert_eq!(allocations(), before, "the tap allocated");
    assert!(c.dropped() > 0);
    // Never waited for the console (which drains every 50 ms): a generous bound.
    assert!(took < Duration::from_secs(5), "{took:?}");
}

#[test]
fn every_step_of_a_dss_protocol_session_reaches_the_console() {
    let (cfg, rt) = config(&["duration=1"]);
    let opts = rt.server_options(cfg.sample_time);
    let mut server = RigServer::bind("127.0.0.1:0".parse().unwrap(), &cfg.rig, opts).unwrap();
    let mut c = console();
    server.set_console(c.take_tap().unwrap());
    let addr = server.local_addr().unwrap();
    let (_stop, h) = spawn_session(server, RigServer::serve_session, rt.realtime.priority);
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(addr, dir.path()), &|_, _| {}).unwrap();
    let served = h.join().unwrap().expect("a session");
    assert!(report.summary.outcome.as_ref().unwrap().is_completed());
    assert_eq!(
        c.dropped(),
        0,
        "4096 samples of ring at 1 kHz: nothing dropped"
    );
    // One sample at the Welcome, one a tick: the tick lateness of each in the histogram.
    let f = until(c.addr(), |f| f["samples"] == served.ticks + 1);
    let hist: Vec<u64> = serde_json::from_value(f["lateness_hist_50us"].clone()).unwrap();
    assert_eq!(hist.iter().sum::<u64>(), served.ticks);
    assert_eq!(f["held"], served.held);
    assert_eq!(f["phase"], "test");
    assert_eq!(f["watchdog"], "armed");
    // The link's counters as of the last tick (the Bye came after it).
    let received = f["link"]["received"].as_u64().unwrap();
    assert!(
        received >= served.ticks && received <= served.link.received,
        "{f}"
    );
}

#[test]
fn the_raw_profile_shows_its_steps_too() {
    let (cfg, rt) = config(&["link.protocol=\"raw\"", "duration=1"]);
    let mut server = raw_server(&cfg, &rt);
    let mut c = console();
    server.set_console(c.take_tap().unwrap());
    let addr = server.local_addr().unwrap();
    let (_stop, h) = spawn_session(server, RawServer::serve_session, rt.realtime.priority);
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(addr, dir.path()), &|_, _| {}).unwrap();
    let served = h.join().unwrap().expect("a session");
    assert!(report.summary.dry_run.passed);
    // The session sample, every step, and the ramp to rest when the commands stopped.
    let f = until(c.addr(), |f| {
        f["samples"].as_u64().unwrap_or(0) > served.ticks && f["phase"] == "ramp to rest"
    });
    assert_eq!(f["held"], 0);
    assert_eq!(f["watchdog"], "tripped", "{}", served.end);
    let t = f["t"].as_array().unwrap();
    assert!(t.iter().all(|v| v.is_number()), "{f}");
}

#[test]
fn stop_on_the_rig_side_ramps_the_rig_to_rest_before_the_session_ends() {
    let (cfg, rt) = config(&["duration=30"]);
    let opts = rt.server_options(cfg.sample_time);
    let mut server = RigServer::bind("127.0.0.1:0".parse().unwrap(), &cfg.rig, opts).unwrap();
    let mut c = console();
    server.set_console(c.take_tap().unwrap());
    let addr = server.local_addr().unwrap();
    let (stop, h) = spawn_session(server, RigServer::serve_session, rt.realtime.priority);
    let dir = tempfile::tempdir().unwrap();
    let run = std::thread::spawn({
        let (cfg, rt, out) = (cfg.clone(), rt.clone(), dir.path().to_path_buf());
        move || dss_rt::run(&cfg, &rt, &options(addr, &out), &|_, _| {})
    });
    until(c.addr(), |f| {
        f["phase"] == "test" && f["samples"].as_u64().unwrap_or(0) > 500
    });
    stop.store(true, Ordering::SeqCst);
    let served = h.join().unwrap().expect("a session");
    let report = run.join().unwrap().unwrap();
    assert!(served.end.contains("ramped to rest"), "{}", served.end);
    assert!(served.ticks < 25_000, "{}", served.ticks);
    let outcome = report.summary.outcome.unwrap();
    assert!(!outcome.is_completed(), "{outcome:?}");
    let f = until(c.addr(), |f| f["phase"] == "ramp to rest");
    assert!(f["status"]["set"].to_string().contains("INTERLOCK"), "{f}");
}

/// OpenFresco's ideal actuator steps no rig: each trial is still a sample on the rig console
/// (the specimen is at the trial: command and measurement), so that its traces show the test.
/// Before, the console of an ideal site showed only the session's first sample.
#[test]
fn an_ideal_openfresco_site_shows_each_trial_on_the_console() {
    use dss_rt::openfresco::{Actuator, OpenFrescoSite, TransportKind};
    let (cfg, rt) = config(&[]);
    let opts = rt.server_options(cfg.sample_time);
    let mut site = OpenFrescoSite::bind(
        "127.0.0.1:0".parse().unwrap(),
        TransportKind::Tcp,
        &cfg.rig,
        opts,
        Actuator::Ideal,
    )
    .unwrap();
    let mut c = console();
    site.set_console(c.take_tap().unwrap());
    let addr = site.local_addr().unwrap();
    let (_stop, h) = spawn_session(site, OpenFrescoSite::serve_session, rt.realtime.priority);
    let mut os = TcpStream::connect(addr).unwrap();
    // One actuator with displacement, velocity, acceleration and time; 8 values a message.
    let sizes: [i32; 11] = [1, 1, 1, 0, 1, 0, 0, 0, 1, 0, 8];
    os.write_all(
        &sizes
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let send = |os: &mut TcpStream, vals: [f64; 8]| {
        os.write_all(
            &vals
                .iter()
                .flat_map(|x| x.to_le_bytes())
                .collect::<Vec<u8>>(),
        )
        .unwrap();
    };
    let trials = 200;
    let mut last = (0.0, 0.0, 0.0);
    for k in 1..=trials {
        let t = k as f64 * 1e-3;
        let (d, v, a) = (
            0.01 * (5.0 * t).sin(),
            0.05 * (5.0 * t).cos(),
            -0.25 * (5.0 * t).sin(),
        );
        send(&mut os, [3.0, d, v, a, t, 0.0, 0.0, 0.0]);
        send(&mut os, [5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        last = (d, v, a);
    }
    // The force at the last trial: the linear specimen's.
    send(&mut os, [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut answer = [0u8; 64];
    os.read_exact(&mut answer).unwrap();
    let f = f64::from_le_bytes(answer[..8].try_into().unwrap());
    let sp = &cfg.rig.specimen;
    let want = sp.stiffness.unwrap() * last.0 + sp.damping * last.1 + sp.mass * last.2;
    assert!(
        (f - want).abs() <= 1e-9 * want.abs().max(1.0),
        "{f} vs {want}"
    );
    send(&mut os, [99.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let report = h.join().unwrap().expect("a session");
    assert_eq!(report.trials, trials);
    // The session's first sample and one per trial.
    let frame = until(c.addr(), |f| f["samples"] == trials + 1);
    assert_eq!(frame["dropped_frames"], 0, "{frame}");
}
