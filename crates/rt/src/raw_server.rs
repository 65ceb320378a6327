//! `dss rig serve --protocol raw`: the description's virtual rig as the stand-in for a
//! Simulink Real-Time/dSPACE/LabVIEW target that speaks the raw profile ([`crate::raw`]).
//!
//! The stand-in is driven by the controller's datagrams, as a target model triggered by the
//! arrival of a datagram is: each command k (counter k) is applied at once, the rig steps one
//! sample, and the measurement of t_{k+1} goes back with counter k + 1 (the `[faults]` of the
//! description act on it, as they do in `dss rig serve`). Before the test (the dry run's
//! exchanges, counters from 2³¹ on) it answers with its measurement at rest and does not move;
//! the start exchange (counter 2³² − 1) starts the rig, answered with counter 0. A command that
//! is older than the last one applied is counted and ignored; a gap (lost commands) is stepped
//! holding the last command. When commands stop for `realtime.watchdog` during the test, the rig
//! trips and ramps itself to `safety.safe_position` with the ramp's limits (brought to rest);
//! `realtime.session_timeout` of silence before the start ends the session too. A datagram of
//! another length, a failed checksum or a non-finite command is counted and refused, never
//! applied.
//!
//! **Free-running** ([`RawServer::set_free_run`], `dss rig serve --protocol raw --free-run-ppm
//! P`): the stand-in of a target that keeps its own clock (`[link] clock = "target"`,
//! docs/lab-links.md, arrangement 2). From the start exchange's answer on it ticks on its own
//! clock every T·(1 + P·10⁻⁶) (an absolute sleep, [`crate::clock::sleep_until_ns`]); at each
//! tick it reads every command that came since, steps the rig with the latest one (holding the
//! last when none came, counted as held) and sends its measurement with the latest counter + 1,
//! whether or not a command came. A tick it woke a period late for or more is skipped, as a
//! real-time target's overrun drops it (counted as held too).

use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};

use dss_rig::{Measurement, Rig, RigSpec, RigStatus, RigTruth, VirtualRig};

use crate::RtError;
use crate::clock::now_ns;
use crate::console::rig::{RigPhase, RigSample, RigTap};
use crate::faults::FaultInjector;
use crate::link::{LinkStats, wait_readable};
use crate::protocol::channel;
use crate::ramp::Ramp;
use crate::raw::{MAX_RAW, RawError, RawLayout, RawSpec};
use crate::server::{ServerOptions, SessionReport};

/// The stand-in peer of the raw profile.
pub struct RawServer {
    socket: UdpSocket,
    spec: RigSpec,
    link: RawSpec,
    opts: ServerOptions,
    ts: f64,
    cmd: RawLayout,
    meas: RawLayout,
    /// The console's end, when `dss rig serve --console` shows the rig's side.
    tap: Option<RigTap>,
    /// Free-running at T·(1 + ppm·10⁻⁶) (None: driven by the commands).
    free_run_ppm: Option<f64>,
}

/// Where a session stands.
struct Session {
    peer: SocketAddr,
    rig: VirtualRig,
    injector: FaultInjector,
    rest: [f64; MAX_RAW],
    started: bool,
    /// The next command's sample index.
    next: u64,
    last_u: f64,
    prev_u: f64,
    last_rx_ns: i64,
    stats: LinkStats,
    report: SessionReport,
}

impl RawServer {
    /// Bind `addr` for the rig `spec`, the layout `link` and the sample time `ts`.
    ///
    /// # Errors
    /// A `[link]` the profile cannot serve, a rig that cannot be built, a socket that cannot be
    /// bound.
    pub fn bind(
        addr: SocketAddr,
        spec: &RigSpec,
        link: &RawSpec,
        opts: ServerOptions,
        ts: f64,
    ) -> Result<Self, RtError> {
        link.validate()
            .map_err(|e| RtError::config("[link]", e.key, e.reason))?;
        VirtualRig::new(spec)?;
        let socket =
            UdpSocket::bind(addr).map_err(|e| RtError::io(format!("bind UDP {addr}"), e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| RtError::io("non-blocking socket", e))?;
        Ok(Self {
            socket,
            spec: spec.clone(),
            cmd: link.command_layout(),
            meas: link.measurement_layout(),
            link: link.clone(),
            opts,
            ts,
            tap: None,
            free_run_ppm: None,
        })
    }

    /// Free-run once started: tick every T·(1 + `ppm`·10⁻⁶) on the server's own clock, sending a
    /// measurement at each tick whether or not a command came (the module's guide).
    ///
    /// # Errors
    /// `ppm` not finite or beyond ± 10⁵.
    pub fn set_free_run(&mut self, ppm: f64) -> Result<(), RtError> {
        if !(ppm.is_finite() && ppm.abs() < 1e5) {
            return Err(RtError::config(
                "--free-run-ppm",
                "free_run_ppm",
                format!("must be a finite drift within ±100000 ppm, got {ppm}"),
            ));
        }
        self.free_run_ppm = Some(ppm);
        Ok(())
    }

    /// Show every step on a rig console ([`crate::console::rig`]): one allocation-free push per
    /// step into its preallocated ring.
    pub fn set_console(&mut self, tap: RigTap) {
        self.tap = Some(tap);
    }

    /// The address bound.
    pub fn local_addr(&self) -> Result<SocketAddr, RtError> {
        self.socket
            .local_addr()
            .map_err(|e| RtError::io("local address", e))
    }

    /// What it serves, in one line.
    pub fn description(&self) -> String {
        format!(
            "virtual rig over raw UDP: {} bytes in [{}], {} bytes out [{}], {:?} {:?}-endian{}{}",
            self.cmd.len(),
            self.link.send.join(", "),
            self.meas.len(),
            self.link.receive.join(", "),
            self.link.value_type,
            self.link.byte_order,
            if self.link.sequence { ", counter" } else { "" },
            if self.meas.checksum == crate::raw::Checksum::Crc32 {
                ", CRC-32"
            } else {
                ""
            }
        )
    }

    /// Serve sessions until `stop` is set; `sessions` = how many (None: forever).
    ///
    /// # Errors
    /// The socket fails.
    pub fn serve(
        &mut self,
        stop: &AtomicBool,
        sessions: Option<usize>,
        on_session: &mut dyn FnMut(&SessionReport),
    ) -> Result<usize, RtError> {
        crate::server::serve_sessions(stop, sessions, |stop| self.serve_session(stop), on_session)
    }

    /// Wait for a controller's first datagram and serve it until the session ends; `None` when
    /// `stop` was set first.
    ///
    /// # Errors
    /// The rig or the fault injector cannot be built.
    pub fn serve_session(&mut self, stop: &AtomicBool) -> Result<Option<SessionReport>, RtError> {
        let mut buf = [0u8; 512];
        let mut values = [0.0; MAX_RAW];
        let mut before = LinkStats::default();
        // The first datagram of the layout opens the session.
        let (peer, first) = loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            if !wait_readable(self.socket.as_raw_fd(), now_ns() + 50_000_000) {
                continue;
            }
            let Ok((len, from)) = self.socket.recv_from(&mut buf) else {
                continue;
            };
            before.received += 1;
            match self.cmd.decode(&buf[..len], &mut values) {
                Ok(c) => break (from, (c, values[0])),
                Err(RawError::Checksum) => before.corrupt += 1,
                Err(RawError::Length(..)) => before.malformed += 1,
            }
        };
        let mut s = self.open(peer, before)?;
        self.show(&s, RigPhase::Session, &Measurement::default(), 0);
        let end = self.run(&mut s, first, stop);
        s.report.end = end;
        s.report.ticks = s.next;
        s.report.link = s.stats;
        s.report.faults = s.injector.counts;
        Ok(Some(s.report))
    }

    fn open(&self, peer: SocketAddr, before: LinkStats) -> Result<Session, RtError> {
        let mut rig = VirtualRig::new(&self.spec)?;
        let m0 = rig.start()?;
        let mut rest = [0.0; MAX_RAW];
        fill(&self.link.receive, &m0, rig.truth().as_ref(), &mut rest);
        let injector = FaultInjector::new(&self.opts.faults, &self.link.receive, self.ts)?;
        Ok(Session {
            peer,
            rig,
            injector,
            rest,
            started: false,
            next: 0,
            last_u: 0.0,
            prev_u: 0.0,
            last_rx_ns: now_ns(),
            stats: LinkStats::default(),
            report: SessionReport {
                peer: peer.to_string(),
                session: "raw".into(),
                before_session: before,
                ..SessionReport::default()
            },
        })
    }

    /// The session's datagrams until it ends; how it ended.
    fn run(&mut self, s: &mut Session, first: (u32, f64), stop: &AtomicBool) -> String {
        let mut buf = [0u8; 512];
        let mut values = [0.0; MAX_RAW];
        let mut pending = Some(first);
        let watchdog = self.opts.watchdog_samples as f64 * self.ts;
        loop {
            if stop.load(Ordering::Relaxed) {
                return self.to_rest(s, "stopped (Ctrl-C)");
            }
            if let Some((c, u)) = pending.take() {
                s.last_rx_ns = now_ns();
                if let Some(end) = self.on_command(s, c, u) {
                    return end;
                }
                if let (true, Some(ppm)) = (s.started, self.free_run_ppm) {
                    return self.free_run(s, ppm, stop);
                }
            }
            let now = now_ns();
            let wait = if s.started {
                watchdog
            } else {
                self.opts.session_timeout
            };
            let limit = s.last_rx_ns + (wait * 1e9) as i64;
            if now >= limit {
                return if s.started {
                    s.report.watchdog_tripped_at_s = Some(s.next as f64 * self.ts);
                    self.to_rest(s, "watchdog: no command; ramped to rest")
                } else {
                    "session timeout before the start".to_string()
                };
            }
            let until = s.injector.next_due_ns().map_or(limit, |d| d.min(limit));
            let sock = &self.socket;
            let peer = s.peer;
            s.injector.release_due(now, &mut |b| {
                let _ = sock.send_to(b, peer);
            });
            if !wait_readable(self.socket.as_raw_fd(), until) {
                continue;
            }
            if let Some(c) = self.next_command(s, &mut buf, &mut values) {
                pending = Some((c, values[0]));
            }
        }
    }

    /// Free-running from the start's answer (just sent, tick 0) until the session ends.
    fn free_run(&mut self, s: &mut Session, ppm: f64, stop: &AtomicBool) -> String {
        let period = self.ts * 1e9 * (1.0 + ppm * 1e-6);
        let s0 = now_ns();
        let watchdog = (self.opts.watchdog_samples as f64 * self.ts * 1e9) as i64;
        let mut buf = [0u8; 512];
        let mut values = [0.0; MAX_RAW];
        // The latest command: counter and value (none yet: the start's, counter 0 answered).
        let mut latest: Option<(u32, f64)> = None;
        let mut j = 0u64;
        loop {
            if stop.load(Ordering::Relaxed) {
                return self.to_rest(s, "stopped (Ctrl-C)");
            }
            j += 1;
            crate::clock::sleep_until_ns(s0 + (j as f64 * period).round() as i64);
            let now = now_ns();
            let behind = ((now - s0) as f64 / period) as u64;
            if behind > j {
                // Overrun: the ticks missed are dropped, the last command held over them.
                for _ in j..behind {
                    s.report.held += 1;
                    s.stats.missed_samples += 1;
                    let hold = s.last_u;
                    if self.step(s, hold).is_err() {
                        return self.to_rest(s, "rig fault");
                    }
                }
                j = behind;
            }
            let sock = &self.socket;
            let peer = s.peer;
            s.injector.release_due(now, &mut |b| {
                let _ = sock.send_to(b, peer);
            });
            let mut fresh = false;
            while let Some(c) = self.next_command(s, &mut buf, &mut values) {
                if c >= 1 << 31 {
                    s.stats.late += 1;
                } else if !values[0].is_finite() {
                    s.report.non_finite_commands += 1;
                } else {
                    s.stats.accepted += 1;
                    s.report.commands += 1;
                    s.last_rx_ns = now;
                    latest = Some((c, values[0]));
                    fresh = true;
                }
            }
            if now - s.last_rx_ns > watchdog {
                s.report.watchdog_tripped_at_s = Some(s.next as f64 * self.ts);
                return self.to_rest(s, "watchdog: no command; ramped to rest");
            }
            if !fresh {
                s.report.held += 1;
                s.stats.missed_samples += 1;
            }
            let (c, u) = latest.unwrap_or((u32::MAX, s.last_u));
            let m = match self.step(s, u) {
                Ok(m) => m,
                Err(e) => return self.to_rest(s, &format!("rig fault: {e}")),
            };
            let t = s.next as f64 * self.ts;
            if s.injector.silent(t) {
                s.injector.silenced();
                return self.to_rest(s, "stopped answering (fault injection)");
            }
            let mut v = [0.0; MAX_RAW];
            fill(&self.link.receive, &m, s.rig.truth().as_ref(), &mut v);
            s.injector
                .sensors(s.next, &mut v[..self.link.receive.len()]);
            let counter = if self.link.sequence {
                c.wrapping_add(1)
            } else {
                s.next as u32
            };
            self.answer(s, counter, &v);
        }
    }

    /// One command (counter `c`, value `u`): answered, or the session's end.
    /// The next command datagram from the session's peer waiting on the socket, decoded into
    /// `values` (its counter), or `None` when none is waiting. Every datagram read is counted;
    /// those from another address, with a bad checksum or a wrong length are counted and skipped.
    fn next_command(&self, s: &mut Session, buf: &mut [u8], values: &mut [f64]) -> Option<u32> {
        while let Ok((len, from)) = self.socket.recv_from(buf) {
            s.stats.received += 1;
            if from != s.peer {
                s.stats.wrong_peer += 1;
                continue;
            }
            match self.cmd.decode(&buf[..len], values) {
                Ok(c) => return Some(c),
                Err(RawError::Checksum) => s.stats.corrupt += 1,
                Err(RawError::Length(..)) => s.stats.malformed += 1,
            }
        }
        None
    }

    fn on_command(&mut self, s: &mut Session, c: u32, u: f64) -> Option<String> {
        s.stats.accepted += 1;
        if c == u32::MAX || (!s.started && !self.link.sequence) {
            // The start: the rig at rest, answered with counter 0.
            s.started = true;
            s.report.started = true;
            s.next = 0;
            let rest = s.rest;
            self.answer(s, 0, &rest);
            return None;
        }
        if !s.started {
            // The dry run's exchanges: the measurement at rest, the rig not moved.
            let rest = s.rest;
            self.answer(s, c.wrapping_add(1), &rest);
            return None;
        }
        let k = if self.link.sequence {
            u64::from(c)
        } else {
            s.next
        };
        if k < s.next {
            s.report.commands_late += 1;
            s.stats.late += 1;
            return None;
        }
        if !u.is_finite() {
            s.report.non_finite_commands += 1;
            return None;
        }
        s.report.commands += 1;
        // Lost commands in between: the last one held.
        while s.next < k {
            s.report.held += 1;
            s.stats.missed_samples += 1;
            let hold = s.last_u;
            if self.step(s, hold).is_err() {
                return Some(self.to_rest(s, "rig fault"));
            }
        }
        let m = match self.step(s, u) {
            Ok(m) => m,
            Err(e) => return Some(self.to_rest(s, &format!("rig fault: {e}"))),
        };
        let t = s.next as f64 * self.ts;
        if s.injector.silent(t) {
            s.injector.silenced();
            return Some(self.to_rest(s, "stopped answering (fault injection)"));
        }
        let mut v = [0.0; MAX_RAW];
        fill(&self.link.receive, &m, s.rig.truth().as_ref(), &mut v);
        s.injector
            .sensors(s.next, &mut v[..self.link.receive.len()]);
        let counter = s.next as u32;
        self.answer(s, counter, &v);
        None
    }

    /// Step the rig with `u`: the measurement of the next sample.
    fn step(&mut self, s: &mut Session, u: f64) -> Result<Measurement, dss_rig::RigError> {
        s.prev_u = s.last_u;
        s.last_u = u;
        s.next += 1;
        let m = s.rig.step(u)?;
        self.show(s, RigPhase::Test, &m, 0);
        Ok(m)
    }

    /// One step on the console, if there is one (allocation-free, lock-free); `after` = steps
    /// of the ramp to rest after the last command.
    fn show(&mut self, s: &Session, phase: RigPhase, m: &Measurement, after: u64) {
        crate::console::rig::offer(
            &mut self.tap,
            &RigSample {
                phase,
                t_s: (s.next + after) as f64 * self.ts,
                u_m: s.last_u,
                x_p_m: m.x_p,
                f_p_N: m.f_p,
                status: m.status.0,
                held: false,
                watchdog_tripped: s.report.watchdog_tripped_at_s.is_some(),
                lateness_s: f64::NAN,
                link: s.stats,
                faults: s.injector.counts,
            },
        );
    }

    /// Send a measurement with `counter` (through the fault injector once the test runs).
    fn answer(&self, s: &mut Session, counter: u32, values: &[f64]) {
        let mut out = [0u8; 512];
        let n = self.meas.encode(counter, values, &mut out);
        let sock = &self.socket;
        let peer = s.peer;
        let mut sent = 0u64;
        let mut send = |b: &[u8]| {
            if sock.send_to(b, peer).is_ok() {
                sent += 1;
            }
        };
        if s.started {
            let t = s.next as f64 * self.ts;
            s.injector.outgoing(t, now_ns(), &out[..n], &mut send);
        } else {
            send(&out[..n]);
        }
        s.stats.sent += sent;
    }

    /// The rig ramped from its last command to the safe position (with the ramp's velocity
    /// and acceleration limits), then the session ends with `why`.
    // `&mut self`: the console's tap is the server's; "to rest" is not a conversion.
    #[allow(clippy::wrong_self_convention)]
    fn to_rest(&mut self, s: &mut Session, why: &str) -> String {
        if !s.started {
            return why.to_string();
        }
        let o = &self.opts;
        let v0 = (s.last_u - s.prev_u) / self.ts;
        let mut ramp = Ramp::new(
            s.last_u,
            v0,
            o.safe_position,
            o.ramp_velocity,
            o.ramp_acceleration,
            self.ts,
        );
        let bound = Ramp::bound_samples(
            s.last_u,
            v0,
            o.safe_position,
            o.ramp_velocity,
            o.ramp_acceleration,
            self.ts,
        );
        let mut ramped = 0;
        for _ in 0..=bound {
            let u = ramp.step();
            let m = s.rig.step(u).unwrap_or_default();
            s.last_u = u;
            ramped += 1;
            self.show(s, RigPhase::ToRest, &m, ramped);
            if ramp.done() {
                break;
            }
        }
        format!("{why} (at {:.4} m)", s.last_u)
    }
}

/// The measurement channels `names` of a sample into `out`.
fn fill(names: &[String], m: &Measurement, truth: Option<&RigTruth>, out: &mut [f64]) {
    for (o, n) in out.iter_mut().zip(names) {
        *o = match n.as_str() {
            channel::X_P => m.x_p,
            channel::F_P => m.f_p,
            channel::STATUS => f64::from(m.status.0 & !RigStatus::DEADLINE_MISS.0),
            channel::X_P_TRUE => truth.map_or(f64::NAN, |t| t.x_p),
            channel::F_P_TRUE => truth.map_or(f64::NAN, |t| t.f_p),
            _ => f64::NAN,
        };
    }
}
