//! The live operator console: a small HTTP server (std `TcpListener`, one thread per
//! connection) serving a page and a Server-Sent-Events stream of the test's signals, and a STOP
//! button that triggers the controlled stop.
//!
//! * **Never slows the loop** — the loop only pushes its row into the logger's lock-free ring,
//!   as it always does; the console is fed on the **logging thread's side** ([`Tap`], given to
//!   [`crate::run_observed`] as a [`TapObserver`]): every `stride`-th row is
//!   offered to a bounded channel with `try_send`, so that a console that falls behind drops
//!   frames (counted) and never blocks the logger either.
//! * **STOP needs the token** printed at start ([`Console::token`]): `POST /stop` with header
//!   `X-DSS-Token`; without it (or with a wrong one) the answer is 403 and the page stays
//!   read-only. The stop sets the same flag as Ctrl-C: the test ends by the controlled stop
//!   (outcome *aborted*, exit status 4, the log complete).
//! * **Loopback by default, other origins refused** — a request whose `Origin` is not the
//!   console's own address, or whose `Host` is not the address it listens on (DNS rebinding),
//!   gets 403.
//! * **Offline** — the page and its script are the project's own, compiled into the binary.
//!
//! * **A rate the reader keeps up with** — each event stream paces itself ([`pace`]): from one
//!   frame every 40 ms down to one a second when its writes block (the browser or the network
//!   reads more slowly), sending then only the newest frame (decimation; the skipped ones are
//!   counted in `skipped_frames`); a reader that stops reading is disconnected after a 2 s write
//!   timeout. A slow viewer costs its own connection thread only.
//! * **Its cost measured in one run** — `dss run --console-blocks S` (diagnostic, hidden from
//!   `--help`) switches the streaming on and off in alternating blocks of `S` s of test time and
//!   keeps the loop's lateness, missed deadlines and own CPU time per block ([`blocks`],
//!   `console_blocks.json`).
//!
//! Routes: `GET /` (the page), `GET /events` (SSE: one JSON frame about every 50 ms),
//! `GET /status` (the latest frame), `POST /stop`.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::RtError;
use crate::sched;

use self::blocks::{Blocks, BlocksReport};
use self::pace::Pace;

pub mod blocks;
pub mod pace;
pub mod rig;

/// The page, compiled into the binary.
pub const PAGE: &str = include_str!("console/console.html");

/// The script both pages share, inlined into each: the strip charts (the project's own drawing),
/// the traces' buffers, the hysteresis loop, the lateness histogram and the STOP button.
const STRIP_JS: &str = include_str!("console/strip.js");

/// Channels the console shows (ring-row names), when the test has them (`compute_s`: for
/// [`blocks`] only).
pub const SIGNALS: [&str; 13] = [
    "t_s",
    "x_n_m",
    "x_p_m",
    "e_m",
    "f_p_N",
    "ground_acc_m_s2",
    "u_m",
    "phase",
    "lateness_s",
    "interlock",
    "link_missed",
    "missed_consecutive",
    "compute_s",
];

/// Lateness histogram bins: 0–1000 µs in 20 bins of 50 µs, and one above.
const BINS: usize = 21;

/// The interlocks whose margins the console shows: (name, `[safety]` key, unit).
pub const INTERLOCKS: [(&str, &str, &str); 5] = [
    ("stroke |x_p|, |u|", "safety.stroke", "m"),
    ("force |f_p|", "safety.force", "N"),
    ("tracking error |e|", "safety.tracking_error", "m"),
    ("lateness", "safety.max_lateness", "s"),
    ("link: missed in a row", "safety.link_loss", "samples"),
];

/// The limits of [`INTERLOCKS`] in `[safety]`, in that order.
pub fn limits_of(s: &crate::safety::SafetySpec) -> [f64; 5] {
    [
        s.stroke,
        s.force,
        s.tracking_error,
        s.max_lateness,
        f64::from(s.link_loss),
    ]
}

/// The values of a row the limits of [`INTERLOCKS`] are about (`r` in [`SIGNALS`] order).
fn interlock_values(r: &[f64]) -> [f64; 5] {
    let a = |i: usize| r.get(i).map_or(f64::NAN, |v| v.abs());
    [a(2).max(a(6)), a(4), a(3), r[8], r[11]]
}

/// Rows offered per second to the console (the rest are skipped by stride).
pub const RATE_HZ: f64 = 100.0;

/// Capacity of the channel from the logging thread to the console (rows).
pub const CHANNEL_ROWS: usize = 1024;

/// The logging thread's end: picks the console's channels out of every `stride`-th row and
/// offers them with `try_send` (a full channel drops the row and counts it).
pub struct Tap {
    tx: SyncSender<Vec<f64>>,
    names: Vec<String>,
    stride: u64,
    seen: AtomicU64,
    dropped: Arc<AtomicU64>,
    /// The lateness of every test sample (phase 0), counted in 50 µs bins.
    hist: [AtomicU64; BINS],
    /// The largest value (f64 bits; non-negative) of each of [`INTERLOCKS`] over every row.
    peaks: [AtomicU64; 5],
    /// Whether the console streams now (false only in the off blocks of [`blocks`]); shared
    /// with the frames' thread.
    streaming: Arc<AtomicBool>,
    /// Set once [`Console::alternate`] was asked (then `blocks` is `Some`).
    alternating: AtomicBool,
    blocks: Mutex<Option<Blocks>>,
}

impl Tap {
    /// The names of the ring row's columns, in the order of the row (set by the logger).
    pub fn wants(&self) -> &[String] {
        &self.names
    }

    fn new(
        tx: SyncSender<Vec<f64>>,
        stride: u64,
        dropped: Arc<AtomicU64>,
        streaming: Arc<AtomicBool>,
    ) -> Tap {
        Tap {
            tx,
            names: SIGNALS.iter().map(|s| s.to_string()).collect(),
            stride,
            seen: AtomicU64::new(0),
            dropped,
            hist: std::array::from_fn(|_| AtomicU64::new(0)),
            peaks: std::array::from_fn(|_| AtomicU64::new(0)),
            streaming,
            alternating: AtomicBool::new(false),
            blocks: Mutex::new(None),
        }
    }

    /// Rows offered so far.
    pub fn offered(&self) -> u64 {
        self.seen.load(Ordering::Relaxed)
    }

    /// Offer one row; `pick[i]` is the row index of `SIGNALS[i]` (`None`: absent). Every row's
    /// lateness goes into the histogram and its interlock values into the peaks (atomics: no
    /// allocation, no lock); every `stride`-th row is sent on for the traces.
    pub fn offer(&self, row: &[f64], pick: &[Option<usize>]) {
        let get = |i: usize| {
            pick.get(i)
                .copied()
                .flatten()
                .and_then(|j| row.get(j).copied())
                .unwrap_or(f64::NAN)
        };
        let (phase, late) = (get(7), get(8));
        if phase == 0.0 && late.is_finite() {
            let us = (late * 1e6).max(0.0);
            self.hist[((us / 50.0) as usize).min(BINS - 1)].fetch_add(1, Ordering::Relaxed);
        }
        let mut r = [f64::NAN; SIGNALS.len()];
        for (i, v) in r.iter_mut().enumerate() {
            *v = get(i);
        }
        for (p, v) in self.peaks.iter().zip(interlock_values(&r)) {
            if v.is_finite() && v > 0.0 {
                p.fetch_max(v.to_bits(), Ordering::Relaxed);
            }
        }
        if self.alternating.load(Ordering::Relaxed) {
            // Only the logging thread takes this lock while the test runs.
            let mut b = self.blocks.lock().unwrap_or_else(|e| e.into_inner());
            let on = b.as_mut().is_none_or(|b| b.row(r[0], phase, late, r[12]));
            self.streaming.store(on, Ordering::Relaxed);
            if !on {
                return;
            }
        }
        let k = self.seen.fetch_add(1, Ordering::Relaxed);
        if k % self.stride != 0 {
            return;
        }
        let v: Vec<f64> = pick
            .iter()
            .map(|p| p.and_then(|i| row.get(i).copied()).unwrap_or(f64::NAN))
            .collect();
        if let Err(TrySendError::Full(_)) = self.tx.try_send(v) {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The console as a [`crate::logger::RowObserver`]: what [`crate::run_observed`] shows every
/// row of a real-time test to, on the logging thread (never the loop's). It finds the console's
/// channels among the log's columns at the first row.
pub struct TapObserver {
    tap: Arc<Tap>,
    pick: Option<Vec<Option<usize>>>,
}

impl TapObserver {
    /// An observer that feeds `tap`.
    pub fn new(tap: Arc<Tap>) -> TapObserver {
        TapObserver { tap, pick: None }
    }
}

impl crate::logger::RowObserver for TapObserver {
    fn row(&mut self, row: &[f64], columns: &crate::logger::Columns) {
        let pick = self.pick.get_or_insert_with(|| {
            let mut names = vec![""; columns.width()];
            for c in columns.schema.columns() {
                if let Some(n) = names.get_mut(c.source) {
                    *n = c.name.as_str();
                }
            }
            pick(&names)
        });
        self.tap.offer(row, pick);
    }
}

/// The row indices of [`SIGNALS`] among `names`.
pub fn pick(names: &[&str]) -> Vec<Option<usize>> {
    SIGNALS
        .iter()
        .map(|s| names.iter().position(|n| n == s))
        .collect()
}

struct Shared {
    /// Frames (JSON text) with their sequence number; the last few only.
    frames: Mutex<VecDeque<(u64, String)>>,
    latest: Mutex<String>,
    outcome: Mutex<Option<String>>,
    token: String,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    stop_requested: AtomicBool,
    dropped: Arc<AtomicU64>,
    title: String,
    /// The page, its title and script filled in.
    page: String,
    /// Event streams opened so far.
    viewers: AtomicU64,
    /// The limits of [`INTERLOCKS`], when the test has a `[safety]` table.
    limits: Mutex<Option<[f64; 5]>>,
    closed: AtomicBool,
    /// Whether the console streams (false in the off blocks of [`blocks`]).
    streaming: Arc<AtomicBool>,
    /// Frames the event streams skipped to keep up with their readers ([`pace`]).
    skipped: AtomicU64,
    /// The real-time loop's CPU ([`NO_CPU`]: not known); every console thread keeps off it.
    loop_cpu: AtomicUsize,
}

/// [`Shared::loop_cpu`] of a console that was not told the loop's CPU.
const NO_CPU: usize = usize::MAX;

/// Makes the calling console thread yield to the real-time loop ([`sched::yield_to_loop`]:
/// `SCHED_IDLE`, off the loop's CPU), again whenever the loop's CPU changed since `applied`
/// (start with [`NOT_YET`]).
fn keep_yielding(s: &Shared, applied: &mut usize) {
    let cpu = s.loop_cpu.load(Ordering::Relaxed);
    if cpu != *applied {
        sched::yield_to_loop((cpu != NO_CPU).then_some(cpu));
        *applied = cpu;
    }
}

/// The `applied` of a thread that has not yielded yet ([`keep_yielding`]).
const NOT_YET: usize = usize::MAX - 1;

/// A running console.
pub struct Console {
    shared: Arc<Shared>,
    tap: Arc<Tap>,
}

impl Console {
    /// Listens on `addr` (a loopback address unless `allow_remote`), with STOP raising `stop`;
    /// `sample_time` sets the stride of the tap ([`RATE_HZ`]). `title` heads the page.
    pub fn start(
        addr: SocketAddr,
        allow_remote: bool,
        stop: Arc<AtomicBool>,
        sample_time: f64,
        title: &str,
    ) -> Result<Console, RtError> {
        let (tx, rx) = sync_channel(CHANNEL_ROWS);
        let dropped = Arc::new(AtomicU64::new(0));
        let stride = ((1.0 / RATE_HZ) / sample_time).round().max(1.0) as u64;
        let shared = listen(addr, allow_remote, stop, title, PAGE, dropped.clone())?;
        let tap = Arc::new(Tap::new(tx, stride, dropped, shared.streaming.clone()));
        let (s, t) = (shared.clone(), tap.clone());
        std::thread::Builder::new()
            .name("console-frames".into())
            .spawn(move || frames(rx, &s, &t))
            .map_err(|e| RtError::io("console: thread".to_string(), e))?;
        Ok(Console { shared, tap })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.shared.addr
    }

    /// The STOP token.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// The logging thread's end (give it to [`crate::run_observed`] as a [`TapObserver`], or feed
    /// it directly).
    pub fn tap(&self) -> Arc<Tap> {
        self.tap.clone()
    }

    /// Frames dropped because the console fell behind.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Keep the console's threads off the real-time loop's CPU `cpu` (`RtSettings::thread_setup`),
    /// where the machine has another; they run at `SCHED_IDLE` either way
    /// ([`sched::yield_to_loop`]), so that the console never takes the loop's time.
    pub fn keep_off_cpu(&self, cpu: Option<usize>) {
        self.shared
            .loop_cpu
            .store(cpu.unwrap_or(NO_CPU), Ordering::Relaxed);
    }

    /// Frames the event streams skipped to keep up with slow readers ([`pace`]).
    pub fn skipped(&self) -> u64 {
        self.shared.skipped.load(Ordering::Relaxed)
    }

    /// Switch the streaming on and off in alternating blocks of `block_s` seconds of test time
    /// (block 0 on), keeping the loop's figures per block ([`blocks`]; `dss run
    /// --console-blocks`). False (and nothing changes) for a block shorter than ten samples.
    pub fn alternate(&self, block_s: f64, sample_time: f64) -> bool {
        let Some(b) = Blocks::new(block_s, sample_time) else {
            return false;
        };
        *self.tap.blocks.lock().unwrap_or_else(|e| e.into_inner()) = Some(b);
        self.tap.alternating.store(true, Ordering::SeqCst);
        true
    }

    /// The figures of [`alternate`](Self::alternate)'s blocks, a deadline missed where
    /// `compute_s` exceeds `budget_s` (`summary.json`'s `deadline_budget_s`); `None` without
    /// blocks. Streaming is on again afterwards.
    pub fn blocks_report(&self, budget_s: f64) -> Option<BlocksReport> {
        self.tap.alternating.store(false, Ordering::SeqCst);
        self.shared.streaming.store(true, Ordering::SeqCst);
        self.tap
            .blocks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_mut()
            .map(|b| b.report(budget_s))
    }

    /// The limits of [`INTERLOCKS`] (from [`limits_of`]): the page shows each one's margin.
    pub fn set_limits(&self, limits: [f64; 5]) {
        *self.shared.limits.lock().unwrap_or_else(|e| e.into_inner()) = Some(limits);
    }

    /// Waits until a page has connected to the event stream, at most `timeout`; whether one
    /// did (`dss run --console-wait`).
    pub fn wait_for_viewer(&self, timeout: Duration) -> bool {
        wait_viewer(&self.shared, timeout)
    }

    /// Whether STOP was pressed (with the token).
    pub fn stop_requested(&self) -> bool {
        self.shared.stop_requested.load(Ordering::SeqCst)
    }

    /// Shows the outcome (a JSON value) on the page.
    pub fn finish(&self, outcome: &serde_json::Value) {
        *self
            .shared
            .outcome
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = Some(outcome.to_string());
    }

    /// Keeps serving for `linger` so that the page shows the outcome, then stops the streams.
    pub fn close(&self, linger: Duration) {
        std::thread::sleep(linger);
        self.shared.closed.store(true, Ordering::SeqCst);
    }
}

/// Binds the console's HTTP server on `addr` (loopback unless `allow_remote`) serving `page`
/// (its `{{TITLE}}` and `{{STRIP}}` filled in), with STOP raising `stop`.
fn listen(
    addr: SocketAddr,
    allow_remote: bool,
    stop: Arc<AtomicBool>,
    title: &str,
    page: &str,
    dropped: Arc<AtomicU64>,
) -> Result<Arc<Shared>, RtError> {
    if !addr.ip().is_loopback() && !allow_remote {
        return Err(RtError::Address {
            given: addr.to_string(),
            msg: "the console listens on a loopback address (127.0.0.1 or [::1]) unless \
                  --console-remote is given"
                .to_string(),
        });
    }
    let listener = TcpListener::bind(addr)
        .map_err(|e| RtError::io(format!("console: listen on {addr}"), e))?;
    let addr = listener
        .local_addr()
        .map_err(|e| RtError::io("console: local address".to_string(), e))?;
    let shared = Arc::new(Shared {
        frames: Mutex::new(VecDeque::new()),
        latest: Mutex::new("{}".to_string()),
        outcome: Mutex::new(None),
        token: token(),
        addr,
        stop,
        stop_requested: AtomicBool::new(false),
        dropped,
        title: title.to_string(),
        page: page
            .replace("{{STRIP}}", STRIP_JS)
            .replace("{{TITLE}}", &html_escape(title)),
        viewers: AtomicU64::new(0),
        limits: Mutex::new(None),
        closed: AtomicBool::new(false),
        streaming: Arc::new(AtomicBool::new(true)),
        skipped: AtomicU64::new(0),
        loop_cpu: AtomicUsize::new(NO_CPU),
    });
    let s = shared.clone();
    std::thread::Builder::new()
        .name("console-http".into())
        .spawn(move || {
            // The connections' threads inherit its scheduling and re-apply it when the loop's
            // CPU becomes known.
            let mut applied = NOT_YET;
            keep_yielding(&s, &mut applied);
            for conn in listener.incoming() {
                let Ok(conn) = conn else { continue };
                let s = s.clone();
                let _ = std::thread::Builder::new()
                    .name("console-conn".into())
                    .spawn(move || {
                        let _ = serve(conn, &s);
                    });
            }
        })
        .map_err(|e| RtError::io("console: thread".to_string(), e))?;
    Ok(shared)
}

/// Makes `frame` the latest one and queues it for the event streams (the last 64 are kept).
fn publish(s: &Shared, seq: u64, frame: String) {
    *s.latest.lock().unwrap_or_else(|e| e.into_inner()) = frame.clone();
    let mut f = s.frames.lock().unwrap_or_else(|e| e.into_inner());
    f.push_back((seq, frame));
    while f.len() > 64 {
        f.pop_front();
    }
}

/// Waits until a page has opened the event stream, at most `timeout`; whether one did.
fn wait_viewer(s: &Shared, timeout: Duration) -> bool {
    let t0 = std::time::Instant::now();
    while s.viewers.load(Ordering::SeqCst) == 0 {
        if t0.elapsed() >= timeout {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    true
}

/// A 128-bit random token from the OS.
fn token() -> String {
    let mut b = [0u8; 16];
    if let Ok(mut f) = std::fs::File::open("/dev/urandom") {
        let _ = f.read_exact(&mut b);
    }
    if b == [0u8; 16] {
        // No /dev/urandom: the clock and the process id, hashed by the std hasher.
        use std::hash::{BuildHasher, Hasher};
        for chunk in b.chunks_mut(8) {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u128(
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos()),
            );
            h.write_u32(std::process::id());
            chunk.copy_from_slice(&h.finish().to_le_bytes()[..chunk.len()]);
        }
    }
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Gathers rows into frames of about 50 ms: the signals, the lateness histogram so far and
/// the counters.
fn frames(rx: Receiver<Vec<f64>>, s: &Shared, tap: &Tap) {
    let mut seq = 0u64;
    let mut batch: Vec<Vec<f64>> = Vec::new();
    let mut max_late = 0.0f64;
    let mut seen_test = false;
    // The state of the last row seen (a frame without new rows keeps showing it).
    let mut last: Option<Vec<f64>> = None;
    let mut applied = NOT_YET;
    loop {
        keep_yielding(s, &mut applied);
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(row) => {
                batch.push(row);
                while let Ok(r) = rx.try_recv() {
                    batch.push(r);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                if s.closed.load(Ordering::SeqCst) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        if !s.streaming.load(Ordering::Relaxed) {
            // An off block of `blocks`: nothing encoded, nothing published.
            batch.clear();
            continue;
        }
        let col = |i: usize| -> Vec<serde_json::Value> {
            batch
                .iter()
                .map(|r| {
                    let v = r[i];
                    if v.is_finite() {
                        serde_json::json!(v)
                    } else {
                        serde_json::Value::Null
                    }
                })
                .collect()
        };
        let hist: [u64; BINS] = std::array::from_fn(|i| tap.hist[i].load(Ordering::Relaxed));
        let peaks: [f64; 5] =
            std::array::from_fn(|i| f64::from_bits(tap.peaks[i].load(Ordering::Relaxed)));
        max_late = max_late.max(peaks[3]);
        for r in &batch {
            if r[7] == 0.0 {
                seen_test = true;
            }
        }
        if let Some(r) = batch.last() {
            last = Some(r.clone());
        }
        let last = last.as_ref();
        let phase = match last.map(|r| r[7]) {
            Some(0.0) => "test",
            Some(p) if p.is_finite() && seen_test => "controlled stop",
            Some(p) if p.is_finite() => "ramp-in",
            _ => "waiting",
        };
        let limits = *s.limits.lock().unwrap_or_else(|e| e.into_inner());
        let now = last.map_or([f64::NAN; 5], |r| interlock_values(r));
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        let interlocks: Vec<serde_json::Value> = limits
            .iter()
            .flat_map(|l| {
                INTERLOCKS
                    .iter()
                    .enumerate()
                    .map(move |(i, (name, key, unit))| (i, name, key, unit, l[i]))
            })
            .map(|(i, name, key, unit, limit)| {
                serde_json::json!({
                    "name": name, "key": key, "unit": unit, "limit": num(limit),
                    "now": num(now[i]), "peak": num(peaks[i]),
                    "margin": num(limit - now[i]), "peak_margin": num(limit - peaks[i]),
                })
            })
            .collect();
        let frame = serde_json::json!({
            "seq": seq,
            "title": s.title,
            "t": col(0), "x_n": col(1), "x_p": col(2), "e": col(3), "f_p": col(4),
            "acc": col(5), "u": col(6),
            "phase": phase,
            "interlock": last.map(|r| r[9]).filter(|v| v.is_finite()),
            "interlocks": interlocks,
            "link_missed": last.map(|r| r[10]).filter(|v| v.is_finite()),
            "lateness_hist_50us": hist,
            "max_lateness_s": max_late,
            "missed_deadlines": hist[20],
            "dropped_frames": s.dropped.load(Ordering::Relaxed),
            "skipped_frames": s.skipped.load(Ordering::Relaxed),
            "stop_requested": s.stop_requested.load(Ordering::SeqCst),
            "outcome": s.outcome.lock().unwrap_or_else(|e| e.into_inner()).as_ref()
                .and_then(|o| serde_json::from_str::<serde_json::Value>(o).ok()),
        })
        .to_string();
        batch.clear();
        publish(s, seq, frame);
        seq += 1;
    }
}

struct Request {
    method: String,
    path: String,
    host: Option<String>,
    origin: Option<String>,
    token: Option<String>,
}

fn read_request(conn: &TcpStream) -> std::io::Result<Request> {
    let mut r = BufReader::new(conn.try_clone()?);
    let mut line = String::new();
    r.read_line(&mut line)?;
    let mut parts = line.split_whitespace();
    let method = parts.next().unwrap_or("").to_string();
    let path = parts.next().unwrap_or("").to_string();
    let mut req = Request {
        method,
        path,
        host: None,
        origin: None,
        token: None,
    };
    let mut length = 0usize;
    for _ in 0..100 {
        line.clear();
        if r.read_line(&mut line)? == 0 || line.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = line.split_once(':') {
            let v = v.trim().to_string();
            match k.trim().to_ascii_lowercase().as_str() {
                "host" => req.host = Some(v),
                "origin" => req.origin = Some(v),
                "x-dss-token" => req.token = Some(v),
                "content-length" => length = v.parse().unwrap_or(0).min(4096),
                _ => {}
            }
        }
    }
    let mut body = vec![0u8; length];
    r.read_exact(&mut body)?;
    Ok(req)
}

fn respond(conn: &mut TcpStream, status: &str, ctype: &str, body: &str) -> std::io::Result<()> {
    write!(
        conn,
        "HTTP/1.1 {status}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nContent-Security-Policy: default-src 'self'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; connect-src 'self'\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
}

/// Whether the request comes from the console's own page: `Host` names the address listened
/// on (or `localhost` at its port), and `Origin`, when present, is `http://` that host.
fn same_origin(req: &Request, addr: SocketAddr) -> bool {
    let port = addr.port();
    let ok_host = |h: &str| {
        h == addr.to_string()
            || h == format!("localhost:{port}")
            || (addr.ip().is_unspecified() && h.ends_with(&format!(":{port}")))
    };
    let Some(host) = req.host.as_deref() else {
        return false;
    };
    if !ok_host(host) {
        return false;
    }
    match req.origin.as_deref() {
        None => true,
        Some(o) => o == format!("http://{host}"),
    }
}

fn serve(mut conn: TcpStream, s: &Shared) -> std::io::Result<()> {
    let mut applied = NOT_YET;
    keep_yielding(s, &mut applied);
    conn.set_read_timeout(Some(Duration::from_secs(5)))?;
    let req = read_request(&conn)?;
    if !same_origin(&req, s.addr) {
        return respond(
            &mut conn,
            "403 Forbidden",
            "text/plain",
            "refused: the console answers its own page only (Host/Origin)\n",
        );
    }
    match (req.method.as_str(), req.path.as_str()) {
        ("GET", "/") | ("GET", "/index.html") => {
            respond(&mut conn, "200 OK", "text/html; charset=utf-8", &s.page)
        }
        ("GET", "/status") => {
            let f = s.latest.lock().unwrap_or_else(|e| e.into_inner()).clone();
            respond(&mut conn, "200 OK", "application/json", &f)
        }
        ("POST", "/stop") => {
            let good = req
                .token
                .as_deref()
                .is_some_and(|t| constant_time_eq(t.as_bytes(), s.token.as_bytes()));
            if good {
                s.stop_requested.store(true, Ordering::SeqCst);
                s.stop.store(true, Ordering::SeqCst);
                respond(
                    &mut conn,
                    "200 OK",
                    "text/plain",
                    "controlled stop requested\n",
                )
            } else {
                respond(
                    &mut conn,
                    "403 Forbidden",
                    "text/plain",
                    "refused: STOP needs the token dss printed at start\n",
                )
            }
        }
        ("GET", "/events") => events(conn, s),
        _ => respond(&mut conn, "404 Not Found", "text/plain", "not found\n"),
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The SSE stream: every new frame, oldest first, at the pace the reader keeps up with
/// ([`pace`]: decimated to the newest frame while the reader is slow; a client that falls
/// behind by more than the frames kept skips the ones it missed).
fn events(mut conn: TcpStream, s: &Shared) -> std::io::Result<()> {
    conn.set_write_timeout(Some(pace::WRITE_TIMEOUT))?;
    write!(
        conn,
        "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: keep-alive\r\n\r\n"
    )?;
    s.viewers.fetch_add(1, Ordering::SeqCst);
    let mut next = 0u64;
    let mut applied = NOT_YET;
    let mut pace = Pace::default();
    loop {
        keep_yielding(s, &mut applied);
        let pending: Vec<(u64, String)> = {
            let frames = s.frames.lock().unwrap_or_else(|e| e.into_inner());
            let new: Vec<&(u64, String)> = frames.iter().filter(|(q, _)| *q >= next).collect();
            let send = pace::to_send(&pace, &new);
            s.skipped
                .fetch_add((new.len() - send.len()) as u64, Ordering::Relaxed);
            new[send].iter().map(|&f| f.clone()).collect()
        };
        let t0 = std::time::Instant::now();
        for (q, f) in &pending {
            write!(conn, "data: {f}\n\n")?;
            next = q + 1;
        }
        conn.flush()?;
        if !pending.is_empty() {
            pace.sent(t0.elapsed());
        }
        if s.closed.load(Ordering::SeqCst) {
            return Ok(());
        }
        std::thread::sleep(pace.interval());
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Send the raw HTTP request `req` to a console at `addr`; the whole answer.
    pub(crate) fn get(addr: SocketAddr, req: &str) -> String {
        let mut c = TcpStream::connect(addr).unwrap();
        c.write_all(req.as_bytes()).unwrap();
        let mut out = String::new();
        let _ = c.read_to_string(&mut out);
        out
    }

    #[test]
    fn stop_needs_the_token_and_other_origins_are_refused() {
        let stop = Arc::new(AtomicBool::new(false));
        let c = Console::start(
            "127.0.0.1:0".parse().unwrap(),
            false,
            stop.clone(),
            1e-3,
            "t",
        )
        .unwrap();
        let a = c.addr();
        let page = get(a, &format!("GET / HTTP/1.1\r\nHost: {a}\r\n\r\n"));
        assert!(page.starts_with("HTTP/1.1 200") && page.contains("<canvas"));
        assert!(!page.contains("http://") || !page.contains("src=\"http"));
        // Another origin, and a foreign Host (DNS rebinding), are refused.
        let r = get(
            a,
            &format!("GET / HTTP/1.1\r\nHost: {a}\r\nOrigin: http://evil.example\r\n\r\n"),
        );
        assert!(r.starts_with("HTTP/1.1 403"), "{r}");
        let r = get(a, "GET / HTTP/1.1\r\nHost: evil.example:80\r\n\r\n");
        assert!(r.starts_with("HTTP/1.1 403"), "{r}");
        // STOP without and with a wrong token: refused, the flag untouched.
        let r = get(
            a,
            &format!("POST /stop HTTP/1.1\r\nHost: {a}\r\nContent-Length: 0\r\n\r\n"),
        );
        assert!(r.starts_with("HTTP/1.1 403"), "{r}");
        let r = get(
            a,
            &format!(
                "POST /stop HTTP/1.1\r\nHost: {a}\r\nX-DSS-Token: 00\r\nContent-Length: 0\r\n\r\n"
            ),
        );
        assert!(r.starts_with("HTTP/1.1 403"), "{r}");
        assert!(!stop.load(Ordering::SeqCst));
        // With the token, from another origin: still refused.
        let r = get(
            a,
            &format!(
                "POST /stop HTTP/1.1\r\nHost: {a}\r\nOrigin: http://evil.example\r\nX-DSS-Token: {}\r\nContent-Length: 0\r\n\r\n",
                c.token()
            ),
        );
        assert!(r.starts_with("HTTP/1.1 403"), "{r}");
        assert!(!stop.load(Ordering::SeqCst));
        let r = get(
            a,
            &format!(
                "POST /stop HTTP/1.1\r\nHost: {a}\r\nOrigin: http://{a}\r\nX-DSS-Token: {}\r\nContent-Length: 0\r\n\r\n",
                c.token()
            ),
        );
        assert!(r.starts_with("HTTP/1.1 200"), "{r}");
        assert!(stop.load(Ordering::SeqCst) && c.stop_requested());
        assert_eq!(c.token().len(), 32);
    }

    #[test]
    fn a_console_that_falls_behind_drops_frames_and_never_blocks() {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, _rx) = sync_channel(4);
        let dropped = Arc::new(AtomicU64::new(0));
        let tap = Tap::new(tx, 1, dropped.clone(), Arc::new(AtomicBool::new(true)));
        let pick = pick(&["t_s", "phase", "lateness_s", "x_p_m", "u_m"]);
        // Nobody reads: 4 rows fit, the other 996 are dropped at once.
        for k in 0..1000 {
            let x = if k == 500 { -0.05 } else { 0.01 };
            let late = if k % 10 == 0 { 2e-3 } else { 75e-6 };
            tap.offer(&[k as f64, 0.0, late, x, 0.02], &pick);
        }
        assert_eq!(dropped.load(Ordering::Relaxed), 996);
        // Yet every row's lateness is in the histogram and every row's stroke in the peak.
        let hist: Vec<u64> = tap.hist.iter().map(|h| h.load(Ordering::Relaxed)).collect();
        assert_eq!(hist[1], 900);
        assert_eq!(hist[BINS - 1], 100);
        assert_eq!(hist.iter().sum::<u64>(), 1000);
        assert_eq!(f64::from_bits(tap.peaks[0].load(Ordering::Relaxed)), 0.05);
        assert_eq!(f64::from_bits(tap.peaks[3].load(Ordering::Relaxed)), 2e-3);
        assert!(!stop.load(Ordering::SeqCst));
        assert!(Console::start("0.0.0.0:0".parse().unwrap(), false, stop, 1e-3, "t").is_err());
    }

    /// The columns of a small log: a one-storey test's channels, then the extra ones the
    /// console reads.
    fn log_columns() -> (crate::logger::Columns, crate::logger::Keep) {
        use dss::engine::schema::Kind;
        let layout = dss::engine::Layout {
            dofs: 1,
            storeys: 1,
        };
        let width = dss::engine::Record::for_test(layout, 0).width();
        let computed = dss::engine::Computed {
            sigma: false,
            truth: false,
        };
        let mut schema = dss::engine::Schema::for_test(layout, computed, 1e-3);
        let extra = ["phase", "lateness_s", "compute_s", "interlock"];
        for (i, n) in extra.iter().enumerate() {
            let kind = if i == 0 || i == 3 {
                Kind::Integer
            } else {
                Kind::Real
            };
            schema.push(*n, kind, width + i);
        }
        let columns = crate::logger::Columns {
            schema,
            row_width: width + extra.len(),
        };
        let keep = crate::logger::Keep {
            layout,
            capacity: 0,
            phase_column: width,
        };
        (columns, keep)
    }

    /// A console whose consumer never reads (its channel full after four rows) while the loop
    /// pushes 3000 rows into the logger's ring as fast as it can: the logger drains the ring all
    /// the same (the tap's hand-over is a `try_send`, never a wait), every row reaches the log,
    /// the rows the console could not take are counted as dropped. A tap that waited for room
    /// would stop the logger at the fifth row, and the ring would never empty.
    #[test]
    fn a_console_that_stalls_never_holds_up_the_log_or_the_loop() {
        let (columns, keep) = log_columns();
        let width = columns.width();
        let n = 3000usize;
        let (mut producer, consumer) = rtrb::RingBuffer::<f64>::new(n * width);
        let (tx, rx) = sync_channel(4);
        let dropped = Arc::new(AtomicU64::new(0));
        let tap = Arc::new(Tap::new(
            tx,
            1,
            dropped.clone(),
            Arc::new(AtomicBool::new(true)),
        ));
        let dir = tempfile::tempdir().unwrap();
        let (file, _) = crate::logger::LogFile::create(&dir.path().join("log.csv"), 0).unwrap();
        let failed = AtomicBool::new(false);
        let mut observer = TapObserver::new(tap.clone());
        std::thread::scope(|s| {
            let (columns, failed) = (&columns, &failed);
            let logger = s.spawn(move || {
                crate::logger::run_observed(consumer, columns, file, keep, failed, &mut observer)
            });
            // The loop's push: a non-blocking write into the ring, a full ring an overflow.
            let mut overflows = 0;
            let t_col = columns.schema.position("t_s").unwrap();
            let base = dss::engine::Record::for_test(keep.layout, 0).width();
            for k in 0..n {
                let mut row = vec![0.01; width];
                row[t_col] = k as f64 * 1e-3;
                row[base] = 0.0;
                row[base + 1] = 50e-6;
                row[base + 2] = 80e-6;
                match producer.write_chunk_uninit(width) {
                    Ok(chunk) => {
                        chunk.fill_from_iter(row);
                    }
                    Err(_) => overflows += 1,
                }
            }
            assert_eq!(overflows, 0);
            // The logger empties the ring although the console's consumer is stuck (a generous
            // bound for a loaded machine; a waiting tap never gets there).
            let t0 = std::time::Instant::now();
            while producer.slots() < n * width && t0.elapsed() < Duration::from_secs(120) {
                std::thread::sleep(Duration::from_millis(10));
            }
            assert_eq!(
                producer.slots(),
                n * width,
                "the logger stopped behind the console"
            );
            drop(producer);
            let out = logger.join().unwrap();
            assert_eq!(out.rows, n as u64);
            assert!(out.error.is_none());
        });
        drop(rx);
        assert_eq!(tap.offered(), n as u64);
        assert_eq!(dropped.load(Ordering::Relaxed), n as u64 - 4);
        let text = std::fs::read_to_string(dir.path().join("log.csv")).unwrap();
        assert_eq!(text.lines().count(), n + 1);
    }

    /// A viewer that opens the event stream and never reads holds up nobody: the tap's offers
    /// return, the frames go on being published, another client gets the latest one.
    #[test]
    fn a_stalled_viewer_holds_up_nobody() {
        let stop = Arc::new(AtomicBool::new(false));
        let c = Console::start("127.0.0.1:0".parse().unwrap(), false, stop, 1e-3, "t").unwrap();
        let a = c.addr();
        let mut stalled = TcpStream::connect(a).unwrap();
        write!(stalled, "GET /events HTTP/1.1\r\nHost: {a}\r\n\r\n").unwrap();
        assert!(c.wait_for_viewer(Duration::from_secs(30)));
        let tap = c.tap();
        let pick = pick(&SIGNALS);
        let seq = |c: &Console| -> u64 {
            let r = get(
                c.addr(),
                &format!("GET /status HTTP/1.1\r\nHost: {}\r\n\r\n", c.addr()),
            );
            let body = r.split("\r\n\r\n").nth(1).unwrap_or("{}");
            serde_json::from_str::<serde_json::Value>(body).unwrap()["seq"]
                .as_u64()
                .unwrap_or(0)
        };
        let mut k = 0u64;
        for _ in 0..50 {
            for _ in 0..20 {
                let mut row = [0.0; SIGNALS.len()];
                row[0] = k as f64 * 1e-3;
                row[8] = 50e-6;
                tap.offer(&row, &pick);
                k += 1;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(tap.offered(), k);
        let first = seq(&c);
        let t0 = std::time::Instant::now();
        while seq(&c) <= first && t0.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(seq(&c) > first, "frames stopped behind a stalled viewer");
        drop(stalled);
    }

    /// `--console-blocks`: the tap stops sending in the off blocks (and says so to the frames'
    /// thread), sends again in the on ones, and the blocks' figures come back.
    #[test]
    fn in_an_off_block_the_tap_sends_nothing() {
        let (tx, rx) = sync_channel(100_000);
        let streaming = Arc::new(AtomicBool::new(true));
        let tap = Tap::new(tx, 1, Arc::new(AtomicU64::new(0)), streaming.clone());
        *tap.blocks.lock().unwrap() = Blocks::new(1.0, 1e-3);
        tap.alternating.store(true, Ordering::SeqCst);
        let pick = pick(&["t_s", "phase", "lateness_s", "compute_s"]);
        let mut sent_in_off = 0;
        for k in 0..4000u64 {
            tap.offer(&[k as f64 * 1e-3, 0.0, 50e-6, 80e-6], &pick);
            let off = (k / 1000) % 2 == 1;
            assert_eq!(streaming.load(Ordering::Relaxed), !off, "row {k}");
            if off {
                sent_in_off += rx.try_iter().count();
            } else {
                let _ = rx.try_iter().count();
            }
        }
        assert_eq!(sent_in_off, 0);
        assert_eq!(tap.offered(), 2000);
        // Every row is in the histogram, in either state.
        assert_eq!(tap.hist[1].load(Ordering::Relaxed), 4000);
        let r = tap.blocks.lock().unwrap().as_mut().unwrap().report(500e-6);
        assert_eq!((r.pairs, r.on.rows, r.off.rows), (2, 2000, 2000));
    }
}
