//! [`RigServer`]: the virtual rig as the far end of the link — `dss rig serve` — stepping on its own
//! clock at the sample rate, as a real rig's controller does, with fault injection.
//!
//! A session: a controller's [`Hello`] is checked (version, sample time, channels) and answered by
//! a [`Welcome`] (session id, channel map, the rig's limits, its measurement at rest) or a
//! [`Reject`]. On `Start` the rig is brought to rest, its clock starts (s₀ = the instant the Start
//! arrived) and it answers `Started` with the measurement of sample 0. Then, every sample, at its
//! **tick** s₀ + (k + φ)·T (φ = `tick_phase`, default ½), the rig applies command k — which the
//! controller sent just after its own instant t_k — holds it over one sample, and sends the
//! measurement of t_{k+1}. The controller has it long before t_{k+1}: the exchange reproduces the
//! offline engine's timing exactly (measurement k+1 is the response to u\[0..k\]). A command that
//! has not arrived by its tick is missing: the rig holds the previous one (or applies a late one
//! that arrived since) and flags the measurement [`RigStatus::DEADLINE_MISS`]. After
//! `watchdog_samples` ticks without any command arriving the rig trips: it ramps its command to the
//! safe position itself (velocity and acceleration limited, [`Ramp`]) and reports
//! [`RigStatus::INTERLOCK`] until the session ends (Bye, or `session_timeout` of silence).
//!
//! The tick phase follows the controller's clock with the one clock follower of both ends
//! ([`crate::peer_clock`], [`FollowerSpec::rig`]): the earliest kernel receive time of the
//! commands in each clean window of 0.1 s against the first one's, the drift fitted through them,
//! the ticks slewed (at most 100 ppm) to keep the phase, so that two machines' crystals drifting
//! apart do not slide the commands past the ticks. On one machine the correction stays within
//! the deadband (20 µs).
//!
//! Everything not from the session's peer with its id is counted and dropped; a Hello from
//! another controller during a session is rejected as busy. Nothing received can make the server
//! fail or panic.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};

use dss_rig::{Measurement, Rig, RigSpec, RigStatus, VirtualRig};
use serde::Serialize;

use crate::RtError;
use crate::clock::now_ns;
use crate::console::rig::{RigPhase, RigSample, RigTap};
use crate::faults::{FaultCounts, FaultInjector, FaultSpec};
use crate::histogram::Histogram;
use crate::link::{Dropped, Link, LinkStats};
use crate::peer_clock::{Arrival, ClockFollower, FollowerSpec, PeerClock};
use crate::protocol::{
    self, Bye, ByeReason, DecodeError, Hello, Kind, MAX_CHANNELS, Reject, RejectCode, Welcome,
    channel,
};
use crate::ramp::Ramp;

/// How the server runs its sessions.
#[derive(Clone, Debug, PartialEq)]
pub struct ServerOptions {
    /// Fraction of T after a sample instant at which the rig applies that sample's command.
    pub tick_phase: f64,
    /// Samples without a command after which the rig trips and ramps itself to rest.
    pub watchdog_samples: u32,
    /// Seconds of silence from the controller after which a session is given up.
    pub session_timeout: f64,
    /// Safe position of the rig's own ramp (m).
    pub safe_position: f64,
    /// Velocity limit of the rig's own ramp (m/s).
    pub ramp_velocity: f64,
    /// Acceleration limit of the rig's own ramp (m/s²).
    pub ramp_acceleration: f64,
    /// Faults to inject.
    pub faults: FaultSpec,
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            tick_phase: 0.5,
            watchdog_samples: 50,
            session_timeout: 2.0,
            safe_position: 0.0,
            ramp_velocity: 0.05,
            ramp_acceleration: 10.0,
            faults: FaultSpec::default(),
        }
    }
}

impl ServerOptions {
    /// Check the values.
    pub fn validate(&self, origin: &str) -> Result<(), RtError> {
        if !(self.tick_phase > 0.0 && self.tick_phase < 1.0) {
            return Err(RtError::config(
                origin,
                "realtime.tick_phase",
                format!("must be in (0, 1), got {}", self.tick_phase),
            ));
        }
        if self.watchdog_samples == 0 {
            return Err(RtError::config(
                origin,
                "realtime.watchdog",
                "must be at least one sample",
            ));
        }
        for (key, v) in [
            ("realtime.session_timeout", self.session_timeout),
            ("safety.ramp_velocity", self.ramp_velocity),
            ("safety.ramp_acceleration", self.ramp_acceleration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RtError::config(
                    origin,
                    key,
                    format!("must be positive, got {v}"),
                ));
            }
        }
        if !self.safe_position.is_finite() {
            return Err(RtError::config(
                origin,
                "safety.safe_position",
                "must be finite",
            ));
        }
        self.faults.validate(origin)
    }
}

/// What one session did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SessionReport {
    /// The controller's address.
    pub peer: String,
    /// Session id (hex).
    pub session: String,
    /// The test was started.
    pub started: bool,
    /// Samples stepped.
    pub ticks: u64,
    /// Commands received (accepted).
    pub commands: u64,
    /// Commands that arrived after their tick.
    pub commands_late: u64,
    /// Ticks at which the previous command had to be held (or a late one applied).
    pub held: u64,
    /// Commands refused as not finite.
    pub non_finite_commands: u64,
    /// When the watchdog tripped (s of test time).
    pub watchdog_tripped_at_s: Option<f64>,
    /// Total slew of the ticks to follow the controller's clock (µs).
    pub tick_slew_us: f64,
    /// The controller's clock as the ticks followed it ([`crate::peer_clock`]).
    pub controller_clock: PeerClock,
    /// Hellos rejected while waiting for this session (bad version, sample time, channels).
    pub rejected_hellos: u64,
    /// Hellos from other controllers rejected as busy during the session.
    pub busy_rejections: u64,
    /// How late each tick ran after its scheduled instant (s).
    pub tick_lateness_s: crate::histogram::Quantiles,
    /// How it ended.
    pub end: String,
    /// How the test ended, typed (`null` when no test ran — a dry run — or the controller's
    /// Bye told none): the outcome the controller told in its Bye (`docs/protocol.md`, "End"),
    /// or, when the session ended on the rig's side mid-test, `aborted` (`link`: the
    /// controller fell silent; `interrupted`: the server was stopped). `dss rig serve --once`
    /// exits with its status.
    pub outcome: Option<dss::outcome::Outcome>,
    /// Link counters while waiting for the session (garbage, other protocols, bad Hellos).
    pub before_session: LinkStats,
    /// Link counters of the session.
    pub link: LinkStats,
    /// Faults injected.
    pub faults: FaultCounts,
}

/// A measurement channel of the virtual rig.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Meas {
    XP,
    FP,
    Status,
    XPTrue,
    FPTrue,
}

const KNOWN: [(&str, Meas); 5] = [
    (channel::X_P, Meas::XP),
    (channel::F_P, Meas::FP),
    (channel::STATUS, Meas::Status),
    (channel::X_P_TRUE, Meas::XPTrue),
    (channel::F_P_TRUE, Meas::FPTrue),
];

const SLOTS: usize = 32;

/// The virtual rig behind a UDP socket.
pub struct RigServer {
    link: Link,
    spec: RigSpec,
    opts: ServerOptions,
    rejected_hellos: u64,
    /// The console's end, when `dss rig serve --console` shows the rig's side.
    tap: Option<RigTap>,
}

/// The state of a session.
struct Session {
    peer: SocketAddr,
    welcome: Welcome,
    map: Vec<Meas>,
    rig: VirtualRig,
    injector: FaultInjector,
    started: bool,
    attempt: u32,
    any_command: bool,
    s0_ns: i64,
    period_ns: f64,
    k: u64,
    slots: [(u64, f64); SLOTS],
    last_applied: Option<u64>,
    u: f64,
    u_prev: f64,
    missing_run: u32,
    trip: Option<Ramp>,
    last_rx_ns: i64,
    silent_since: Option<i64>,
    values: [f64; MAX_CHANNELS],
    /// The controller's clock, followed by the ticks.
    drift: ClockFollower,
    /// The sample of the latest on-time command (to tell one after a gap).
    last_command: Option<u64>,
    tick_lateness: Histogram,
    /// The server was asked to stop: the rig ramps to rest, then the session ends.
    stopping: bool,
    report: SessionReport,
}

impl RigServer {
    /// Bind the server to `addr` (e.g. `127.0.0.1:9000`; port 0 picks a free one) for a virtual rig
    /// of `spec`.
    pub fn bind(addr: SocketAddr, spec: &RigSpec, opts: ServerOptions) -> Result<Self, RtError> {
        VirtualRig::new(spec)?;
        opts.validate("rig server options")?;
        let link = Link::bind(addr).map_err(|e| RtError::io(format!("bind UDP {addr}"), e))?;
        Ok(Self {
            link,
            spec: spec.clone(),
            opts,
            rejected_hellos: 0,
            tap: None,
        })
    }

    /// Show every step on a rig console ([`crate::console::rig`]): one allocation-free push per
    /// step into its preallocated ring.
    pub fn set_console(&mut self, tap: RigTap) {
        self.tap = Some(tap);
    }

    /// The address the server listens on.
    pub fn local_addr(&self) -> Result<SocketAddr, RtError> {
        self.link
            .local_addr()
            .map_err(|e| RtError::io("local address", e))
    }

    /// One line describing the rig (sent in the Welcome).
    pub fn description(&self) -> String {
        let transfer = match &self.spec.transfer {
            dss_rig::TransferSpec::FirstOrder(f) => match &f.servo_valve {
                None => format!("first-order a = {} 1/s", f.a),
                Some(v) => format!(
                    "first-order a = {} 1/s with a {} Hz servo-valve",
                    f.a, v.frequency
                ),
            },
            dss_rig::TransferSpec::ServoHydraulic(_) => "servo-hydraulic (CSI)".to_string(),
            dss_rig::TransferSpec::Silva2020(_) => {
                "RTHS-benchmark servo-hydraulic (CSI)".to_string()
            }
            dss_rig::TransferSpec::Linear(l) => match l.output {
                dss_rig::LinearOutput::Force => "linear, force output (CSI)".to_string(),
                dss_rig::LinearOutput::Displacement => {
                    "linear, displacement output (specimen force fed back)".to_string()
                }
            },
        };
        format!(
            "dss virtual rig {}: {transfer}, delay {} ms, stroke ±{} mm, force ±{} kN",
            env!("CARGO_PKG_VERSION"),
            1e3 * self.spec.delay,
            1e3 * self.spec.limits.stroke,
            1e-3 * self.spec.limits.force
        )
    }

    /// Serve sessions until `stop` is set; `sessions` = how many (None: forever). Each finished
    /// session is handed to `on_session`.
    pub fn serve(
        &mut self,
        stop: &AtomicBool,
        sessions: Option<usize>,
        on_session: &mut dyn FnMut(&SessionReport),
    ) -> Result<usize, RtError> {
        crate::server::serve_sessions(stop, sessions, |stop| self.serve_session(stop), on_session)
    }

    /// Wait for a controller and serve its session to the end. `None` when `stop` was set before a
    /// session began.
    pub fn serve_session(&mut self, stop: &AtomicBool) -> Result<Option<SessionReport>, RtError> {
        let Some(mut s) = self.await_hello(stop)? else {
            return Ok(None);
        };
        let end = self.run_session(&mut s, stop);
        if s.started && s.report.outcome.is_none() && !end.starts_with("bye from") {
            // The session ended on this side mid-test: the link, or the server's stop.
            let cause = if stop.load(Ordering::Relaxed) {
                dss::outcome::AbortCause::Interrupted
            } else {
                dss::outcome::AbortCause::Link
            };
            s.report.outcome = Some(dss::outcome::Outcome::stopped(
                dss::outcome::OutcomeKind::Aborted(cause),
                s.k as f64 * s.period_ns * 1e-9,
                end.clone(),
            ));
        }
        s.report.end = end;
        s.report.ticks = s.k;
        s.report.link = self.link.stats;
        s.report.faults = s.injector.counts;
        s.report.tick_slew_us = s.drift.report().shift_us;
        s.report.controller_clock = s.drift.report();
        s.report.tick_lateness_s = s.tick_lateness.quantiles();
        let _ = s.rig.stop();
        self.link.close_session();
        self.link.set_peer(None);
        Ok(Some(s.report))
    }

    fn reject(&mut self, to: SocketAddr, code: RejectCode, message: String) {
        let r = Reject { code, message };
        if let Ok(n) = self.link.encode(Kind::Reject, 0, |b, h| r.encode(b, h)) {
            self.link.send_encoded(n, Some(to));
        }
    }

    /// Idle: wait for a valid Hello; answer bad ones with a Reject.
    fn await_hello(&mut self, stop: &AtomicBool) -> Result<Option<Session>, RtError> {
        self.link.set_peer(None);
        self.link.close_session();
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            self.link.wait_readable(now_ns() + 50_000_000);
            while let Some(from) = self.link.recv() {
                let h = match self.link.check() {
                    Ok(h) => h,
                    Err(Dropped::Decode(DecodeError::Version { found })) => {
                        self.rejected_hellos += 1;
                        self.reject(
                            from,
                            RejectCode::Version,
                            format!(
                                "this rig speaks protocol version {}, not {found}",
                                protocol::VERSION
                            ),
                        );
                        continue;
                    }
                    Err(_) => continue,
                };
                if h.kind != Kind::Hello {
                    self.link.stats.unexpected += 1;
                    continue;
                }
                let hello = match Hello::decode(self.link.payload()) {
                    Ok(x) => x,
                    Err(e) => {
                        self.rejected_hellos += 1;
                        self.reject(from, RejectCode::Malformed, e.to_string());
                        continue;
                    }
                };
                match self.accept(from, &hello) {
                    Ok(s) => return Ok(Some(s)),
                    Err((code, msg)) => {
                        self.rejected_hellos += 1;
                        self.reject(from, code, msg);
                    }
                }
            }
        }
    }

    /// Check a Hello; build the session and send the Welcome.
    fn accept(&mut self, from: SocketAddr, hello: &Hello) -> Result<Session, (RejectCode, String)> {
        let ts = self.spec.sample_time;
        if !((hello.sample_time - ts).abs() <= 1e-9 * ts) {
            return Err((
                RejectCode::SampleTime,
                format!(
                    "the rig runs at T = {ts} s; the controller asked for {} s",
                    hello.sample_time
                ),
            ));
        }
        if hello.commands != [channel::U] {
            return Err((
                RejectCode::Channel,
                format!(
                    "the rig reads one command channel, `{}`; the controller offered {:?}",
                    channel::U,
                    hello.commands
                ),
            ));
        }
        let mut map = Vec::new();
        let mut names = Vec::new();
        for req in &hello.measurements {
            match KNOWN.iter().find(|(n, _)| *n == req.name) {
                Some(&(n, m)) if !map.contains(&m) => {
                    map.push(m);
                    names.push(n.to_string());
                }
                Some(_) => {}
                None if req.required => {
                    return Err((
                        RejectCode::Channel,
                        format!(
                            "the rig has no measurement channel `{}`; it has {}",
                            req.name,
                            KNOWN.map(|k| k.0).join(", ")
                        ),
                    ));
                }
                None => {}
            }
        }
        let rig = VirtualRig::new(&self.spec)
            .map_err(|e| (RejectCode::Malformed, format!("rig: {e}")))?;
        let injector = FaultInjector::new(&self.opts.faults, &names, ts)
            .map_err(|e| (RejectCode::Channel, e.to_string()))?;
        let mut rest_rig = rig.clone();
        let m0 = rest_rig
            .start()
            .map_err(|e| (RejectCode::Malformed, format!("rig: {e}")))?;
        let truth = rest_rig.truth();
        let mut rest = vec![0.0; map.len()];
        fill(&map, &m0, truth.as_ref(), RigStatus::OK, &mut rest);
        let welcome = Welcome {
            sample_time: ts,
            tick_phase: self.opts.tick_phase,
            stroke: self.spec.limits.stroke,
            force: self.spec.limits.force,
            watchdog_samples: self.opts.watchdog_samples,
            commands: vec![channel::U.to_string()],
            measurements: names,
            rest,
            description: self.description(),
        };
        let id = loop {
            let id: u64 = rand::random();
            if id != 0 {
                break id;
            }
        };
        let before_session = self.link.stats;
        self.link.set_peer(Some(from));
        self.link.open_session(id);
        let mut s = Session {
            peer: from,
            welcome,
            map,
            rig,
            injector,
            started: false,
            attempt: 0,
            any_command: false,
            s0_ns: 0,
            period_ns: ts * 1e9,
            k: 0,
            slots: [(u64::MAX, 0.0); SLOTS],
            last_applied: None,
            u: 0.0,
            u_prev: 0.0,
            missing_run: 0,
            trip: None,
            last_rx_ns: now_ns(),
            silent_since: None,
            values: [0.0; MAX_CHANNELS],
            drift: ClockFollower::new(FollowerSpec::rig(ts)),
            last_command: None,
            tick_lateness: Histogram::new(),
            stopping: false,
            report: SessionReport {
                peer: from.to_string(),
                session: format!("{id:016x}"),
                rejected_hellos: std::mem::take(&mut self.rejected_hellos),
                before_session,
                ..SessionReport::default()
            },
        };
        self.send_welcome(&mut s);
        self.show(
            &s,
            RigPhase::Session,
            &Measurement::default(),
            RigStatus::OK,
            f64::NAN,
        );
        Ok(s)
    }

    fn send_welcome(&mut self, s: &mut Session) {
        let w = &s.welcome;
        if let Ok(n) = self.link.encode(Kind::Welcome, 0, |b, h| w.encode(b, h)) {
            self.link.send_encoded(n, None);
        }
    }

    fn tick_ns(&self, s: &Session, k: u64) -> i64 {
        s.s0_ns
            + ((k as f64 + self.opts.tick_phase) * s.period_ns).round() as i64
            + s.drift.shift_ns()
    }

    /// Run a session to its end; returns how it ended.
    fn run_session(&mut self, s: &mut Session, stop: &AtomicBool) -> String {
        let timeout_ns = (self.opts.session_timeout * 1e9) as i64;
        loop {
            if stop.load(Ordering::Relaxed) && s.started && !s.stopping {
                // Brought to rest first: the rig's own ramp, ticking on (INTERLOCK reported).
                s.stopping = true;
                self.trip(s);
            }
            let at_rest = s.trip.as_ref().is_none_or(Ramp::done);
            if stop.load(Ordering::Relaxed) && (at_rest || !s.started) {
                let bye = Bye {
                    reason: ByeReason::Shutdown,
                    message: "the rig server is shutting down".into(),
                };
                if let Ok(n) = self.link.encode(Kind::Bye, s.k, |b, h| bye.encode(b, h)) {
                    self.link.send_encoded(n, None);
                }
                return if s.stopping {
                    format!(
                        "stopped: the server was asked to stop; the rig ramped to rest at {:.4} m",
                        s.u
                    )
                } else {
                    "stopped: the server was asked to stop".to_string()
                };
            }
            let now = now_ns();
            let next_tick = if s.started {
                self.tick_ns(s, s.k)
            } else {
                now + 20_000_000
            };
            let next = s
                .injector
                .next_due_ns()
                .map_or(next_tick, |d| d.min(next_tick));
            if now < next {
                self.link.wait_readable(next);
            }
            while self.link.recv().is_some() {
                if let Some(end) = self.handle(s) {
                    return end;
                }
            }
            let link = &mut self.link;
            s.injector.release_due(now_ns(), &mut |b: &[u8]| {
                link.send_bytes(b);
            });
            let due = self.tick_ns(s, s.k);
            let now = now_ns();
            if s.started && now >= due {
                s.tick_lateness.record(now - due);
                self.tick(s, (now - due) as f64 * 1e-9);
            }
            let now = now_ns();
            let since = s.silent_since.unwrap_or(s.last_rx_ns);
            if now - since > timeout_ns {
                return if s.silent_since.is_some() {
                    "ended: the rig had stopped answering (fault injection)".to_string()
                } else {
                    format!(
                        "ended: no datagram from the controller for {} s",
                        self.opts.session_timeout
                    )
                };
            }
        }
    }

    /// Handle the datagram just received; `Some(end)` ends the session.
    fn handle(&mut self, s: &mut Session) -> Option<String> {
        if s.silent_since.is_some() {
            return None; // a rig that stopped answering reads nothing either
        }
        let h = match self.link.check() {
            Ok(h) => h,
            Err(Dropped::WrongPeer(from)) => {
                // Another controller's Hello: tell it the rig is busy.
                if let Ok((h, p)) = protocol::decode(self.link.datagram()) {
                    if h.kind == Kind::Hello && Hello::decode(p).is_ok() {
                        s.report.busy_rejections += 1;
                        self.reject(
                            from,
                            RejectCode::Busy,
                            format!("the rig is in a session with {}", s.peer),
                        );
                    }
                }
                return None;
            }
            Err(_) => return None,
        };
        let now = now_ns();
        s.last_rx_ns = now;
        match h.kind {
            Kind::Hello => self.send_welcome(s),
            Kind::Heartbeat => self.link.answer_heartbeat(&h, s.k),
            Kind::Start => {
                let mut none: [f64; 0] = [];
                let Ok(attempt) =
                    protocol::decode_start(Kind::Start, self.link.payload(), &mut none)
                else {
                    self.link.stats.malformed += 1;
                    return None;
                };
                if s.any_command || (s.started && attempt <= s.attempt) {
                    self.link.stats.unexpected += 1;
                    return None;
                }
                self.start(s, attempt, now);
            }
            Kind::Command => {
                let mut u = [0.0; 1];
                if protocol::decode_values(Kind::Command, self.link.payload(), &mut u).is_err() {
                    self.link.stats.malformed += 1;
                    return None;
                }
                if !s.started || h.sample >= s.k + SLOTS as u64 {
                    self.link.stats.unexpected += 1;
                    return None;
                }
                if !u[0].is_finite() {
                    s.report.non_finite_commands += 1;
                    return None;
                }
                s.any_command = true;
                s.report.commands += 1;
                // The controller is alive (even if this command is late): the watchdog restarts.
                s.missing_run = 0;
                if h.sample < s.k {
                    s.report.commands_late += 1;
                    self.link.stats.late += 1;
                } else {
                    let nominal = s.s0_ns + (h.sample as f64 * s.period_ns).round() as i64;
                    let at = self.link.arrived_ns();
                    s.drift.arrival(Arrival {
                        offset_ns: at - nominal,
                        at_ns: at,
                        loop_late: false,
                        after_gap: s.last_command.is_some_and(|c| c + 1 != h.sample),
                        read_time: self.link.arrived_at_read_time(),
                    });
                    s.last_command = Some(h.sample);
                }
                s.slots[(h.sample % SLOTS as u64) as usize] = (h.sample, u[0]);
            }
            Kind::Bye => {
                let bye = Bye::decode(self.link.payload()).ok();
                let why = bye.as_ref().map_or_else(
                    || "(unreadable reason)".into(),
                    |b| format!("{:?}: {}", b.reason, b.message),
                );
                s.report.outcome = bye.as_ref().and_then(Bye::outcome);
                self.link.send_empty(Kind::ByeAck, s.k, None);
                return Some(format!("bye from the controller ({why})"));
            }
            _ => self.link.stats.unexpected += 1,
        }
        None
    }

    fn start(&mut self, s: &mut Session, attempt: u32, now: i64) {
        let m0 = match s.rig.start() {
            Ok(m) => m,
            Err(_) => return,
        };
        s.started = true;
        s.report.started = true;
        s.attempt = attempt;
        s.s0_ns = now;
        s.k = 0;
        s.u = 0.0;
        s.u_prev = 0.0;
        s.last_applied = None;
        s.slots = [(u64::MAX, 0.0); SLOTS];
        let truth = s.rig.truth();
        let n = s.map.len();
        fill(
            &s.map,
            &m0,
            truth.as_ref(),
            RigStatus::OK,
            &mut s.values[..n],
        );
        s.injector.sensors(0, &mut s.values[..n]);
        let values = s.values;
        if let Ok(len) = self.link.encode(Kind::Started, 0, |b, h| {
            protocol::encode_start(b, h, attempt, &values[..n])
        }) {
            self.link.send_encoded(len, None);
        }
    }

    /// Step the rig with the command of sample k and send the measurement of k + 1.
    fn tick(&mut self, s: &mut Session, lateness_s: f64) {
        let k = s.k;
        let ts = self.spec.sample_time;
        let mut status = RigStatus::OK;
        let u = if let Some(r) = s.trip.as_mut() {
            status.insert(RigStatus::INTERLOCK);
            r.step()
        } else {
            let slot = s.slots[(k % SLOTS as u64) as usize];
            if slot.0 == k {
                s.last_applied = Some(k);
                s.missing_run = 0;
                slot.1
            } else {
                // Missing: the newest late command since the last applied one, or hold.
                let newest = s
                    .slots
                    .iter()
                    .filter(|(i, _)| *i < k && s.last_applied.is_none_or(|a| *i > a))
                    .max_by_key(|(i, _)| *i)
                    .copied();
                s.report.held += 1;
                s.missing_run += 1;
                self.link.stats.count_missed(s.missing_run);
                status.insert(RigStatus::DEADLINE_MISS);
                match newest {
                    Some((i, u)) => {
                        s.last_applied = Some(i);
                        u
                    }
                    None => s.u,
                }
            }
        };
        if s.trip.is_none() && s.missing_run >= self.opts.watchdog_samples {
            self.trip(s);
            s.report.watchdog_tripped_at_s = Some(k as f64 * ts);
            status.insert(RigStatus::INTERLOCK);
        }
        s.u_prev = s.u;
        s.u = u;
        let m = match s.rig.step(u) {
            Ok(m) => m,
            Err(_) => Measurement {
                x_p: f64::NAN,
                f_p: f64::NAN,
                status: RigStatus::INTERLOCK,
            },
        };
        s.drift.sample(k);
        s.k += 1;
        let truth = s.rig.truth();
        let n = s.map.len();
        fill(&s.map, &m, truth.as_ref(), status, &mut s.values[..n]);
        s.injector.sensors(k + 1, &mut s.values[..n]);
        let phase = if s.trip.is_some() {
            RigPhase::ToRest
        } else {
            RigPhase::Test
        };
        self.show(s, phase, &m, status, lateness_s);
        let t = (k + 1) as f64 * ts;
        if s.injector.silent(t) {
            s.silent_since.get_or_insert(now_ns());
            s.injector.silenced();
            return;
        }
        let values = s.values;
        let Ok(len) = self.link.encode(Kind::Measurement, k + 1, |b, h| {
            protocol::encode_values(b, h, &values[..n])
        }) else {
            return;
        };
        let (link, injector) = (&mut self.link, &mut s.injector);
        let mut bytes = [0u8; protocol::MAX_DATAGRAM];
        bytes[..len].copy_from_slice(link.encoded(len));
        injector.outgoing(t, now_ns(), &bytes[..len], &mut |b: &[u8]| {
            link.send_bytes(b);
        });
    }
}

impl RigServer {
    /// The rig's own ramp from its last command to the safe position (the watchdog, STOP).
    fn trip(&self, s: &mut Session) {
        let v0 = (s.u - s.u_prev) / self.spec.sample_time;
        s.trip = Some(Ramp::new(
            s.u,
            v0,
            self.opts.safe_position,
            self.opts.ramp_velocity,
            self.opts.ramp_acceleration,
            self.spec.sample_time,
        ));
    }

    /// One step on the console, if there is one (allocation-free, lock-free).
    fn show(&mut self, s: &Session, phase: RigPhase, m: &Measurement, extra: RigStatus, late: f64) {
        if let Some(tap) = self.tap.as_mut() {
            tap.offer(&RigSample {
                phase,
                t_s: s.k as f64 * self.spec.sample_time,
                u_m: s.u,
                x_p_m: m.x_p,
                f_p_N: m.f_p,
                status: (m.status | extra).0,
                held: extra.contains(RigStatus::DEADLINE_MISS),
                watchdog_tripped: s.report.watchdog_tripped_at_s.is_some(),
                lateness_s: late,
                link: self.link.stats,
                faults: s.injector.counts,
            });
        }
    }
}

/// Write a measurement's channels in session order.
fn fill(
    map: &[Meas],
    m: &Measurement,
    truth: Option<&dss_rig::RigTruth>,
    extra: RigStatus,
    out: &mut [f64],
) {
    for (o, c) in out.iter_mut().zip(map) {
        *o = match c {
            Meas::XP => m.x_p,
            Meas::FP => m.f_p,
            Meas::Status => f64::from((m.status | extra).0),
            Meas::XPTrue => truth.map_or(f64::NAN, |t| t.x_p),
            Meas::FPTrue => truth.map_or(f64::NAN, |t| t.f_p),
        };
    }
}

/// The session loop every rig-side server shares (dss's protocol, the raw profile, the OpenFresco
/// site): serve sessions with `serve_session` until `stop` is set or `sessions` are done (None:
/// forever), handing each finished one to `on_session`; returns how many were served.
pub(crate) fn serve_sessions<R>(
    stop: &AtomicBool,
    sessions: Option<usize>,
    mut serve_session: impl FnMut(&AtomicBool) -> Result<Option<R>, RtError>,
    on_session: &mut dyn FnMut(&R),
) -> Result<usize, RtError> {
    let mut done = 0;
    while sessions.is_none_or(|n| done < n) {
        match serve_session(stop)? {
            Some(r) => {
                done += 1;
                on_session(&r);
            }
            None => break,
        }
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use crate::peer_clock::{Arrival, ClockFollower, FollowerSpec};

    /// Commands `offset(k)` ns after their nominal instant, kernel-stamped, into the rig's
    /// follower for `samples` ticks of 1 ms.
    fn follow(samples: u64, offset: impl Fn(u64) -> i64) -> ClockFollower {
        let mut d = ClockFollower::new(FollowerSpec::rig(1e-3));
        for k in 0..samples {
            let off = offset(k);
            d.arrival(Arrival {
                offset_ns: off,
                at_ns: k as i64 * 1_000_000 + off,
                ..Arrival::default()
            });
            d.sample(k);
        }
        d
    }

    /// Commands arriving 50 µs later every second (the controller's clock 50 ppm slow), with
    /// jitter on top (later arrivals only: a late controller, one command in seven 300 µs
    /// late): the ticks follow, their shift within a window's drift and the deadband of the
    /// controller's, and the drift is measured to a ppm.
    #[test]
    fn the_ticks_follow_a_drifting_controller_clock() {
        let d = follow(10_000, |k| {
            let jitter = if k % 7 == 0 {
                300_000
            } else {
                (k as i64 * 37) % 20_000
            };
            30_000 + k as i64 * 50 + jitter
        });
        let r = d.report();
        assert!((r.drift_ppm - 50.0).abs() < 1.0, "{r:?}");
        // 10 s at 50 ppm: 500 µs, less at most the deadband and one window's drift (5 µs).
        assert!((d.shift_ns() - 500_000).abs() < 30_000, "{r:?}");
        assert_eq!(r.windows_rejected, 0, "{r:?}");
        assert!((r.shift_us - r.drift_ppm * 10.0).abs() < 30.0, "{r:?}");
    }

    /// A fast jump (1 ms) is followed at 100 µs per second only; on one machine (no drift, the
    /// controller's own lateness as jitter) the ticks stay where they are.
    #[test]
    fn a_jump_is_followed_at_100_ppm_and_no_drift_is_not_followed() {
        let d = follow(4000, |k| if k < 1000 { 0 } else { 1_000_000 });
        // Slewed from the first window after the jump on: about 3 s at 100 ppm.
        let shift = d.shift_ns();
        assert!((280_000..=300_000).contains(&shift), "{shift} ns");
        let d = follow(10_000, |k| 40_000 + ((k * 7919) % 97) as i64 * 1000);
        assert!(d.shift_ns().abs() < 20_000, "{:?}", d.report());
        assert!(d.report().drift_ppm.abs() < 5.0, "{:?}", d.report());
    }
}
