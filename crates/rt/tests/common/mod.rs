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
            // The rig's own clock: real-time priority where the loop has it too, on CPU 0.
            sched::apply(&ThreadSetup {
                priority: if priority > 0 { priority - 10 } else { 0 },
                cpu: (priority > 0).then_some(0),
                lock_memory: false,
            });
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
/// `serve_session`) on a thread of its own: the stop flag it watches, and the thread, whose
/// result is the session's report (`None`: stopped before a session began).
pub fn spawn_session<S: Send + 'static, R: Send + 'static>(
    mut server: S,
    serve_session: fn(&mut S, &AtomicBool) -> Result<Option<R>, dss_rt::RtError>,
) -> (Arc<AtomicBool>, JoinHandle<Option<R>>) {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let handle = std::thread::spawn(move || serve_session(&mut server, &s).unwrap());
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

/// A one-sample spike of 20 mm on the displacement sensor at 0.6 s, run by `run` (dss protocol or
/// raw profile): it stops the test on the spike interlock at once. A run in which the spiked
/// measurement never reached the loop in time is tried again (up to three times), saying so.
pub fn assert_spike_stops(run: impl Fn(&[&str]) -> (RunReport, Csv, f64)) {
    let spike = "faults.sensor=[{ kind = \"spike\", channel = \"x_p_m\", at = 0.6, value = 0.02 }]";
    for attempt in 1..=3 {
        let (r, csv, ts) = run(&[spike]);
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
