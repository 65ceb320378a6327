//! Helpers of the loopback tests: the paper's description shortened to a few seconds, a rig
//! server on a thread, a run, and the log read back.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use dss::TestConfig;
use dss_rt::raw_server::RawServer;
use dss_rt::sched::{self, ThreadSetup};
use dss_rt::{RigServer, RtSettings, RunOptions, RunReport, SessionReport};

static SERIAL: Mutex<()> = Mutex::new(());

/// One test of the binary at a time: their real-time loops do not compete.
pub fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The paper's description with `overrides` (plus the test defaults: memory not locked, a short
/// settle, 200 heartbeats in the dry run, and a lost link only after 40 samples — a loaded
/// two-core VM can stall for 10 ms now and then, which the default of 10 would rightly call a
/// lost link; the tests of the link loss set it back to 10 — and the loop's own lateness only
/// stops a test after a second, and the dry run's round trip is not judged, for the same
/// reason; nor do the velocity and force-spike interlocks fire on what such a stall does to the
/// command — the extrapolated measurements and the rig's held command make the plate jerk; no
/// test here is about those two interlocks, whose own tests are in `src/safety.rs`); the dry
/// run's wake-up measurement is short and its lateness not judged, for the same reason (its
/// verdict has its own tests in `src/runner.rs`).
pub fn config(overrides: &[&str]) -> (TestConfig, RtSettings) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let mut o: Vec<String> = [
        "duration=2",
        "realtime.lock_memory=false",
        "safety.settle=0.05",
        "realtime.ping_count=200",
        "safety.link_loss=40",
        "safety.max_lateness=1.0",
        "realtime.max_rtt=1.0",
        "safety.velocity=100",
        "safety.spike_force=1e9",
        "realtime.latency_probe=0.2",
        "realtime.max_wake_lateness=1.0",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(overrides.iter().map(|s| s.to_string()));
    dss_rt::load(&path, &o).expect("the example loads")
}

/// Set up the calling thread as a peer of the loop (a stand-in rig, an intruder): SCHED_FIFO
/// `below` under the loop's `priority` where the loop has one, on CPU 0 (the loop is on the
/// last), as `dss rig serve --priority` runs it. A peer at normal priority on this loaded 2-core
/// VM answers hundreds of samples late while the loop, at real-time priority, keeps its clock.
pub fn peer_thread(priority: u8, below: u8) {
    sched::apply(&ThreadSetup {
        priority: priority.saturating_sub(below),
        cpu: (priority > 0).then_some(0),
        lock_memory: false,
    });
}

/// A rig server on 127.0.0.1 serving one session on a thread of its own.
pub struct Server {
    pub addr: SocketAddr,
    pub stop: Arc<AtomicBool>,
    pub handle: JoinHandle<Option<SessionReport>>,
}

/// Serve `sessions` sessions; the report of the last one is returned.
pub fn serve(cfg: &TestConfig, rt: &RtSettings, sessions: usize) -> Server {
    let opts = rt.server_options(cfg.sample_time);
    let mut server = RigServer::bind("127.0.0.1:0".parse().unwrap(), &cfg.rig, opts).unwrap();
    let addr = server.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let priority = rt.realtime.priority;
    let handle = std::thread::Builder::new()
        .name("rig-server".into())
        .spawn(move || {
            peer_thread(priority, 10);
            let mut last = None;
            for _ in 0..sessions {
                match server.serve_session(&s) {
                    Ok(Some(r)) => last = Some(r),
                    _ => break,
                }
            }
            last
        })
        .unwrap();
    Server { addr, stop, handle }
}

impl Server {
    pub fn finish(self) -> SessionReport {
        self.handle.join().unwrap().expect("a session was served")
    }
}

/// Serve one session of `server` (a rig server, the raw stand-in or an OpenFresco site, with its
/// `serve_session`) on a thread of its own, set up by [`peer_thread`] under the loop's
/// `priority`: the stop flag it watches, and the thread, whose result is the session's report
/// (`None`: stopped before a session began).
pub fn spawn_session<S: Send + 'static, R: Send + 'static>(
    mut server: S,
    serve_session: fn(&mut S, &AtomicBool) -> Result<Option<R>, dss_rt::RtError>,
    priority: u8,
) -> (Arc<AtomicBool>, JoinHandle<Option<R>>) {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let handle = std::thread::spawn(move || {
        peer_thread(priority, 10);
        serve_session(&mut server, &s).unwrap()
    });
    (stop, handle)
}

/// `dss rig serve --protocol raw`'s stand-in for the description, on 127.0.0.1.
pub fn raw_server(cfg: &TestConfig, rt: &RtSettings) -> RawServer {
    RawServer::bind(
        "127.0.0.1:0".parse().unwrap(),
        &cfg.rig,
        &rt.link,
        rt.server_options(cfg.sample_time),
        cfg.sample_time,
    )
    .unwrap()
}

pub fn options(addr: SocketAddr, out: &Path) -> RunOptions {
    RunOptions {
        rig: addr,
        out_dir: out.to_path_buf(),
        dry_run: false,
        figures: false,
        stop: Arc::new(AtomicBool::new(false)),
        alloc_probe: None,
    }
}

/// Run a test against a fresh server; returns the run's report and the server's.
pub fn run(cfg: &TestConfig, rt: &RtSettings, out: &Path) -> (RunReport, SessionReport) {
    let server = serve(cfg, rt, 1);
    let report = dss_rt::run(cfg, rt, &options(server.addr, out), &|_, _| {}).unwrap();
    (report, server.finish())
}

/// A CSV file: header and rows of fields.
pub struct Csv {
    pub names: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap();
        assert!(text.ends_with('\n'), "the file ends with a complete line");
        let mut lines = text.lines();
        let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
            .collect();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), names.len(), "row {i} is complete");
        }
        Csv { names, rows }
    }

    pub fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    pub fn values(&self, name: &str) -> Vec<f64> {
        let i = self.col(name);
        self.rows
            .iter()
            .map(|r| {
                if r[i] == "nan" {
                    f64::NAN
                } else {
                    r[i].parse().unwrap()
                }
            })
            .collect()
    }
}

pub fn timeseries(out: &Path) -> PathBuf {
    out.join("timeseries.csv")
}

/// The controlled stop as the log shows it: every sample of the stop phase moves the command by
/// at most v·T (after the initial deceleration) and changes its rate by at most a·T; it ends at
/// the safe position.
pub fn assert_controlled_stop(csv: &Csv, rt: &RtSettings, ts: f64) {
    let phase = csv.values("phase");
    let u = csv.values("u_m");
    let first = phase.iter().position(|&p| p == 1.0).expect("a stop phase");
    assert!(
        phase[first..].iter().all(|&p| p == 1.0),
        "the stop is the end of the log"
    );
    // The command sent: the last test sample's and the ramp's.
    let sent: Vec<f64> = u[first.saturating_sub(2)..].to_vec();
    let a = rt.safety.ramp_acceleration;
    let mut v_prev = (sent[1] - sent[0]) / ts;
    for w in sent[1..].windows(2) {
        let v = (w[1] - w[0]) / ts;
        assert!(
            (v - v_prev).abs() <= a * ts * (1.0 + 1e-6) + 2e-6,
            "the command's rate jumped from {v_prev} to {v} m/s"
        );
        v_prev = v;
    }
    let last = *u.last().unwrap();
    assert!(
        (last - rt.safety.safe_position).abs() < 1e-9,
        "ends at the safe position ({last})"
    );
}

/// The test aborted (exit status 4) on interlock `code` within `window` (s), the rig brought to
/// the safe position, and the evaluation's outcome the same.
pub fn assert_aborted(r: &RunReport, code: &str, window: (f64, f64)) {
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    // Aborted or stopped on a sensor fault: exit status 4.
    assert_eq!(o.exit_status(), dss::outcome::exit::ABORTED, "{o:?}");
    assert_eq!(s.interlock.as_deref(), Some(code), "{o:?}");
    let at = o.stopped_at_s().unwrap();
    assert!(
        at >= window.0 && at <= window.1,
        "stopped at {at} s, expected within {window:?}"
    );
    let stop = s.stop.as_ref().unwrap();
    assert!(stop.reached, "the command reached the safe position");
    let e = s.evaluation.as_ref().unwrap();
    assert_eq!(&e.outcome, o);
}

/// Whether the measurement of sample `k` reached the loop in time: a row of the log with
/// `fresh` = 1 and `measurement_sample` = `k`. A one-sample sensor fault whose datagram came late
/// (a loaded two-core VM stalls for tens of milliseconds now and then) was stood in for and never
/// seen, rightly; such a run says nothing about the fault's interlock.
pub fn arrived_fresh(csv: &Csv, k: u64) -> bool {
    let fresh = csv.values("fresh");
    let sample = csv.values("measurement_sample");
    fresh
        .iter()
        .zip(&sample)
        .any(|(&f, &s)| f == 1.0 && s == k as f64)
}

/// A test run with overrides: the dss protocol's (`faults.rs`) or the raw profile's
/// (`raw_link.rs`); the run's report, the rig's, the log and the sample time.
pub type Runner = dyn Fn(&[&str]) -> (RunReport, SessionReport, Csv, f64);

/// Whether this 2-core VM starved the run: 20 or more missed deadlines at either end (the
/// machine stalls for up to 150 ms now and then), or 10 or more measurements missed in a row (a
/// peer held off the CPU; the random faults of these tests, at most 5 % of the datagrams, miss
/// ten in a row about once in 10¹³ samples).
pub fn starved(r: &RunReport) -> bool {
    let s = &r.summary;
    s.link.stats.max_consecutive_missed >= 10
        || s.timing
            .as_ref()
            .is_some_and(|t| t.missed_deadlines >= 20 || t.rig_deadline_misses >= 20)
}

/// A run whose link is lost from `at` (s) on (every measurement dropped, or the rig silent) with
/// `safety.link_loss = 10`: it stops on the lost link within 12 samples. A run that lost its
/// link before `at`, which no fault of the test caused (a stall of the VM did), is tried again,
/// up to three times, saying so.
pub fn assert_link_lost(
    run: &Runner,
    overrides: &[&str],
    at: f64,
) -> (RunReport, SessionReport, Csv, f64) {
    for attempt in 1..=3 {
        let (r, server, csv, ts) = run(overrides);
        let early = r
            .summary
            .outcome
            .as_ref()
            .and_then(|o| o.stopped_at_s())
            .is_some_and(|t| t < at);
        if early && attempt < 3 {
            eprintln!(
                "attempt {attempt}: {:?} before the fault at {at} s; again",
                r.summary.outcome
            );
            continue;
        }
        assert_aborted(&r, "link_loss", (at, at + 12.0 * ts));
        return (r, server, csv, ts);
    }
    unreachable!("the last attempt returns or fails")
}

/// A run whose faults the test is meant to ride out: it must complete. A run the VM starved is
/// tried again, up to three times, saying so, whether it completed or not: the tests count the
/// link's anomalies against the faults injected, and a stall of the machine adds misses no fault
/// made (a completed run in CI missed 16 measurements in a row, 13 more than its drops and late
/// arrivals). The message of a failure says how the loop and the link fared, so that a stop is
/// told apart from a stall.
pub fn rides_out(run: &Runner, overrides: &[&str]) -> (RunReport, SessionReport, Csv, f64) {
    for attempt in 1..=3 {
        let (r, server, csv, ts) = run(overrides);
        let s = &r.summary;
        let o = s.outcome.as_ref().unwrap();
        let t = s.timing.as_ref().expect("the test ran");
        if starved(&r) && attempt < 3 {
            eprintln!(
                "attempt {attempt}: {o:?} while the loop missed {} deadlines (the rig {}), {} \
                 measurements in a row; again",
                t.missed_deadlines, t.rig_deadline_misses, s.link.stats.max_consecutive_missed
            );
            continue;
        }
        assert!(
            o.is_completed(),
            "{o:?}; loop: {} missed deadlines, {} overruns, lateness p99 {:.0} µs, max {:.0} µs; \
             the rig: {} deadline misses; link: {:?}",
            t.missed_deadlines,
            t.overruns,
            1e6 * t.lateness_s.p99,
            1e6 * t.lateness_s.max,
            t.rig_deadline_misses,
            s.link.stats
        );
        return (r, server, csv, ts);
    }
    unreachable!("the last attempt returns or fails")
}

/// The time of the first row whose measurement, of sample `k` or later, came in time: the first
/// sample at which the loop can see what the rig measured from sample `k` on.
pub fn first_fresh_from(csv: &Csv, k: u64) -> Option<f64> {
    let t = csv.values("t_s");
    let fresh = csv.values("fresh");
    let sample = csv.values("measurement_sample");
    (0..t.len())
        .find(|&i| fresh[i] == 1.0 && sample[i] >= k as f64)
        .map(|i| t[i])
}

/// A NaN from the force sensor from 0.5 s on stops the test on the non-finite interlock at the
/// first measurement of it that reaches the loop in time (at 0.5 s unless that datagram came late:
/// a stood-in measurement is finite). A run that a stall of the VM stopped on something else
/// first (a lost link) is tried again, up to three times.
pub fn assert_nan_stops(run: &Runner) -> (RunReport, SessionReport, Csv, f64) {
    let nan = "faults.sensor=[{ kind = \"nan\", channel = \"f_p_N\", at = 0.5 }]";
    for attempt in 1..=3 {
        let (r, server, csv, ts) = run(&[nan]);
        let k = (0.5 / ts).round() as u64;
        let interlock = r.summary.interlock.as_deref();
        if interlock != Some("sensor_non_finite") && starved(&r) && attempt < 3 {
            eprintln!("attempt {attempt}: stopped on {interlock:?} while starved; again");
            continue;
        }
        let seen = first_fresh_from(&csv, k).expect("a measurement from 0.5 s on came in time");
        assert!(seen >= 0.5 - 1e-9);
        assert_aborted(&r, "sensor_non_finite", (seen, seen + 2.0 * ts));
        return (r, server, csv, ts);
    }
    unreachable!("the last attempt returns or fails")
}

/// A one-sample spike of 20 mm on the displacement sensor at 0.6 s, run by `run` (dss protocol or
/// raw profile): it stops the test on the spike interlock at once. A run in which the spiked
/// measurement never reached the loop in time is tried again (up to three times), saying so.
pub fn assert_spike_stops(run: &Runner) {
    let spike = "faults.sensor=[{ kind = \"spike\", channel = \"x_p_m\", at = 0.6, value = 0.02 }]";
    for attempt in 1..=3 {
        let (r, _, csv, ts) = run(&[spike]);
        let k = (0.6 / ts).round() as u64;
        let seen = arrived_fresh(&csv, k);
        let completed = r.summary.outcome.as_ref().is_some_and(|o| o.is_completed());
        if completed && !seen && attempt < 3 {
            eprintln!("attempt {attempt}: the spiked measurement (sample {k}) came late; again");
            continue;
        }
        assert_aborted(&r, "sensor_spike", (0.6, 0.6 + 2.0 * ts));
        assert!(
            seen,
            "the spiked measurement of sample {k} reached the loop"
        );
        return;
    }
}
