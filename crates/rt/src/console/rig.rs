//! The rig's side of the live console (`dss rig serve --console ADDR`): the commands the rig
//! received against its measured response, the watchdog, the faults injected, the link
//! statistics and the session phase, for every protocol the rig server speaks (dss, raw,
//! OpenFresco).
//!
//! * **Never slows the rig's loop** — the server hands one [`RigSample`] (plain `Copy` data) per
//!   step to a [`RigTap`]: a push into a preallocated bounded single-producer ring (`rtrb`),
//!   allocation-free and lock-free; when the ring is full (the console fell behind) the sample
//!   is dropped and counted, never waited for.
//! * The console's own thread drains the ring about every 50 ms, counts the tick lateness of
//!   **every** sample it received into the histogram, keeps every `stride`-th sample for the
//!   traces (about 100 per second) and publishes one JSON frame on the same HTTP server, with
//!   the same STOP-token, loopback and origin rules as the run's console ([`super`]).
//! * **STOP brings the rig to rest** — it raises the server's stop flag (the one Ctrl-C raises):
//!   each server then ramps its rig to `safety.safe_position` with the ramp's limits before the
//!   session ends (docs/console.md).

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde_json::{Value, json};

use super::{NOT_YET, RATE_HZ, Shared, keep_yielding, listen, publish, wait_viewer};
use crate::RtError;
use crate::faults::FaultCounts;
use crate::link::LinkStats;

/// The rig page, compiled into the binary.
pub const RIG_PAGE: &str = include_str!("rig.html");

/// Capacity of the ring from the rig's loop to the console (samples: 4 s at 1 kHz).
pub const RING_SAMPLES: usize = 4096;

/// Where the rig's session stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RigPhase {
    /// No controller (between sessions).
    #[default]
    Waiting,
    /// A controller is connected; the test has not started (dry run, Hello/Welcome).
    Session,
    /// The test runs: the rig applies the controller's commands.
    Test,
    /// The rig ramps itself to its safe position (watchdog, STOP, the end of a session).
    ToRest,
}

impl RigPhase {
    /// The phase as the page names it.
    pub fn name(self) -> &'static str {
        match self {
            RigPhase::Waiting => "waiting for a controller",
            RigPhase::Session => "session (before the start)",
            RigPhase::Test => "test",
            RigPhase::ToRest => "ramp to rest",
        }
    }
}

/// One step of the rig as the console shows it (plain data: copied into the ring).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[allow(non_snake_case)]
pub struct RigSample {
    /// The session's phase.
    pub phase: RigPhase,
    /// Test time of the measurement (s).
    pub t_s: f64,
    /// The command applied at this step (m).
    pub u_m: f64,
    /// The rig's measured displacement (m).
    pub x_p_m: f64,
    /// The rig's measured force (N).
    pub f_p_N: f64,
    /// The status bits sent with the measurement ([`dss_rig::RigStatus`]).
    pub status: u32,
    /// The command was missing at its tick (held).
    pub held: bool,
    /// The watchdog has tripped (the rig ramps itself to rest).
    pub watchdog_tripped: bool,
    /// How late the step ran after its scheduled instant (s); NaN when the rig is not
    /// clock-driven (OpenFresco's trials, the raw profile's datagram-triggered steps).
    pub lateness_s: f64,
    /// The link's counters so far in the session.
    pub link: LinkStats,
    /// The faults injected so far in the session.
    pub faults: FaultCounts,
}

/// The rig loop's end of the console: [`RigTap::offer`] copies a sample into the ring or drops
/// it (counted) when the ring is full. Allocation-free and lock-free.
pub struct RigTap {
    tx: rtrb::Producer<RigSample>,
    dropped: Arc<AtomicU64>,
}

impl RigTap {
    /// Offer one sample; never blocks, never allocates.
    pub fn offer(&mut self, s: &RigSample) {
        if self.tx.push(*s).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

impl std::fmt::Debug for RigTap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigTap")
            .field("dropped", &self.dropped.load(Ordering::Relaxed))
            .finish()
    }
}

/// Offer `s` to `tap` when there is one (the servers' one call per step).
pub fn offer(tap: &mut Option<RigTap>, s: &RigSample) {
    if let Some(t) = tap.as_mut() {
        t.offer(s);
    }
}

/// A running rig console.
pub struct RigConsole {
    shared: Arc<Shared>,
    tap: Option<RigTap>,
    sessions: Arc<Mutex<Vec<Value>>>,
}

impl RigConsole {
    /// Listens on `addr` (loopback unless `allow_remote`), with STOP raising `stop`;
    /// `sample_time` sets the stride of the traces ([`RATE_HZ`]); `title` heads the page.
    pub fn start(
        addr: SocketAddr,
        allow_remote: bool,
        stop: Arc<AtomicBool>,
        sample_time: f64,
        title: &str,
    ) -> Result<RigConsole, RtError> {
        let (tx, rx) = rtrb::RingBuffer::new(RING_SAMPLES);
        let dropped = Arc::new(AtomicU64::new(0));
        let shared = listen(addr, allow_remote, stop, title, RIG_PAGE, dropped.clone())?;
        let sessions = Arc::new(Mutex::new(Vec::new()));
        let stride = ((1.0 / RATE_HZ) / sample_time).round().max(1.0) as u64;
        let (s, ended) = (shared.clone(), sessions.clone());
        std::thread::Builder::new()
            .name("rig-console".into())
            .spawn(move || frames(rx, &s, &ended, stride))
            .map_err(|e| RtError::io("console: thread".to_string(), e))?;
        Ok(RigConsole {
            shared,
            tap: Some(RigTap { tx, dropped }),
            sessions,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.shared.addr
    }

    /// The STOP token.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// The rig loop's end (once: the ring has one producer).
    pub fn take_tap(&mut self) -> Option<RigTap> {
        self.tap.take()
    }

    /// A session ended: its report (JSON) goes into the page's list and the phase returns to
    /// waiting. Called between sessions, off the rig's loop.
    pub fn session_ended(&self, report: Value) {
        self.sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(report);
    }

    /// Samples dropped because the console fell behind.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Whether STOP was pressed (with the token).
    pub fn stop_requested(&self) -> bool {
        self.shared.stop_requested.load(Ordering::SeqCst)
    }

    /// Waits until a page has connected, at most `timeout`; whether one did.
    pub fn wait_for_viewer(&self, timeout: Duration) -> bool {
        wait_viewer(&self.shared, timeout)
    }

    /// Keeps serving for `linger`, then stops the streams.
    pub fn close(&self, linger: Duration) {
        std::thread::sleep(linger);
        self.shared.closed.store(true, Ordering::SeqCst);
    }
}

/// Lateness histogram bins: 0–1000 µs in 20 bins of 50 µs, and one above.
const BINS: usize = 21;

/// What the console's thread accumulates between frames.
struct Gather {
    stride: u64,
    seen: u64,
    t: Vec<f64>,
    u: Vec<f64>,
    x_p: Vec<f64>,
    f_p: Vec<f64>,
    hist: [u64; BINS],
    max_late: f64,
    samples: u64,
    held: u64,
    last: Option<RigSample>,
}

impl Gather {
    fn add(&mut self, r: &RigSample) {
        self.samples += 1;
        if r.held {
            self.held += 1;
        }
        if r.lateness_s.is_finite() {
            let us = (r.lateness_s * 1e6).max(0.0);
            self.hist[((us / 50.0) as usize).min(BINS - 1)] += 1;
            self.max_late = self.max_late.max(r.lateness_s);
        }
        if matches!(r.phase, RigPhase::Test | RigPhase::ToRest) {
            if self.seen % self.stride == 0 {
                self.t.push(r.t_s);
                self.u.push(r.u_m);
                self.x_p.push(r.x_p_m);
                self.f_p.push(r.f_p_N);
            }
            self.seen += 1;
        } else {
            // A new session starts its traces' decimation afresh.
            self.seen = 0;
        }
        self.last = Some(*r);
    }

    fn frame(&mut self, seq: u64, s: &Shared, sessions: &[Value]) -> String {
        let col = |v: &[f64]| -> Vec<Value> {
            v.iter()
                .map(|x| if x.is_finite() { json!(x) } else { Value::Null })
                .collect()
        };
        let last = self.last.unwrap_or_default();
        let status = dss_rig::RigStatus(last.status);
        let frame = json!({
            "seq": seq,
            "title": s.title,
            "t": col(&self.t), "u": col(&self.u), "x_p": col(&self.x_p), "f_p": col(&self.f_p),
            "phase": last.phase.name(),
            "status": {
                "bits": last.status,
                "set": dss_rig::RigStatus::NAMED
                    .iter()
                    .filter(|(b, _)| status.contains(*b))
                    .map(|(_, n)| *n)
                    .collect::<Vec<_>>(),
            },
            "watchdog": if last.watchdog_tripped { "tripped" } else { "armed" },
            "link": last.link,
            "faults": last.faults,
            "samples": self.samples,
            "held": self.held,
            "lateness_hist_50us": self.hist,
            "max_lateness_s": self.max_late,
            "late_ticks": self.hist[BINS - 1],
            "dropped_frames": s.dropped.load(Ordering::Relaxed),
            "stop_requested": s.stop_requested.load(Ordering::SeqCst),
            "sessions": sessions,
        })
        .to_string();
        self.t.clear();
        self.u.clear();
        self.x_p.clear();
        self.f_p.clear();
        frame
    }
}

/// The console's thread: drains the ring, gathers, publishes a frame about every 50 ms.
fn frames(
    mut rx: rtrb::Consumer<RigSample>,
    s: &Shared,
    sessions: &Mutex<Vec<Value>>,
    stride: u64,
) {
    let mut g = Gather {
        stride,
        seen: 0,
        t: Vec::new(),
        u: Vec::new(),
        x_p: Vec::new(),
        f_p: Vec::new(),
        hist: [0; BINS],
        max_late: 0.0,
        samples: 0,
        held: 0,
        last: None,
    };
    let mut ended = 0usize;
    let mut seq = 0u64;
    let mut applied = NOT_YET;
    while !s.closed.load(Ordering::SeqCst) {
        keep_yielding(s, &mut applied);
        std::thread::sleep(Duration::from_millis(50));
        while let Ok(r) = rx.pop() {
            g.add(&r);
        }
        let list = sessions.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if list.len() > ended {
            // A session ended after its last sample: back to waiting.
            ended = list.len();
            if let Some(l) = g.last.as_mut() {
                l.phase = RigPhase::Waiting;
            }
        }
        let frame = g.frame(seq, s, &list);
        publish(s, seq, frame);
        seq += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::console::tests::get;

    fn body(r: &str) -> Value {
        serde_json::from_str(r.split("\r\n\r\n").nth(1).unwrap_or("{}")).unwrap()
    }

    #[test]
    fn the_rig_console_shows_the_samples_drops_when_full_and_keeps_the_stop_rules() {
        let stop = Arc::new(AtomicBool::new(false));
        let mut c = RigConsole::start(
            "127.0.0.1:0".parse().unwrap(),
            false,
            stop.clone(),
            1e-3,
            "rig",
        )
        .unwrap();
        let a = c.addr();
        let mut tap = c.take_tap().unwrap();
        assert!(c.take_tap().is_none(), "one producer only");
        // A full ring drops (counted) instead of waiting: nobody drains faster than this.
        for k in 0..(3 * RING_SAMPLES) {
            tap.offer(&RigSample {
                phase: RigPhase::Test,
                t_s: k as f64 * 1e-3,
                u_m: 1e-3,
                x_p_m: 0.9e-3,
                lateness_s: if k % 2 == 0 { 20e-6 } else { 2e-3 },
                held: k % 4 == 0,
                ..RigSample::default()
            });
        }
        let dropped = c.dropped();
        assert!(dropped >= RING_SAMPLES as u64, "{dropped}");
        // The console drains what it got: every received sample in the histogram.
        let t0 = std::time::Instant::now();
        let f = loop {
            let f = body(&get(
                a,
                &format!("GET /status HTTP/1.1\r\nHost: {a}\r\n\r\n"),
            ));
            if f["samples"].as_u64().unwrap_or(0) + dropped == 3 * RING_SAMPLES as u64 {
                break f;
            }
            assert!(t0.elapsed().as_secs() < 10, "{f}");
            std::thread::sleep(Duration::from_millis(20));
        };
        let n = f["samples"].as_u64().unwrap();
        let hist: Vec<u64> = serde_json::from_value(f["lateness_hist_50us"].clone()).unwrap();
        assert_eq!(hist.iter().sum::<u64>(), n);
        assert_eq!(hist[0], n / 2 + n % 2);
        assert_eq!(hist[BINS - 1], n / 2);
        assert_eq!(f["phase"], "test");
        assert_eq!(f["watchdog"], "armed");
        // A session ended: the list shows it and the phase is waiting again.
        c.session_ended(json!({"end": "bye"}));
        let t0 = std::time::Instant::now();
        loop {
            let f = body(&get(
                a,
                &format!("GET /status HTTP/1.1\r\nHost: {a}\r\n\r\n"),
            ));
            if f["phase"] == "waiting for a controller" {
                assert_eq!(f["sessions"][0]["end"], "bye");
                break;
            }
            assert!(t0.elapsed().as_secs() < 10, "{f}");
            std::thread::sleep(Duration::from_millis(20));
        }
        // The page is the rig's; STOP needs the token, then raises the flag.
        let page = get(a, &format!("GET / HTTP/1.1\r\nHost: {a}\r\n\r\n"));
        assert!(page.contains("watchdog") && page.contains("function range("));
        let r = get(
            a,
            &format!(
                "POST /stop HTTP/1.1\r\nHost: {a}\r\nX-DSS-Token: 0\r\nContent-Length: 0\r\n\r\n"
            ),
        );
        assert!(r.starts_with("HTTP/1.1 403") && !stop.load(Ordering::SeqCst));
        let r = get(
            a,
            &format!(
                "POST /stop HTTP/1.1\r\nHost: {a}\r\nX-DSS-Token: {}\r\nContent-Length: 0\r\n\r\n",
                c.token()
            ),
        );
        assert!(r.starts_with("HTTP/1.1 200") && stop.load(Ordering::SeqCst));
        assert!(c.stop_requested());
    }
}
