//! The raw UDP profile ([`crate::raw`]) as a [`LabLink`]: fixed-layout datagrams without a
//! header, to a Simulink Real-Time/Speedgoat, dSPACE or NI target (or `dss rig serve
//! --protocol raw`, its stand-in).
//!
//! There is no handshake: the peer is the address of `--rig`, the layout is the `[link]` table.
//! dss keeps the clock. The dry run measures the round trip with exchanges that command
//! `safety.safe_position` (where the rig rests between tests) with counters from 2³¹ on, and
//! takes the last answer as the measurement at rest; [`LabLink::start`] sends the safe position
//! once more with counter 2³² − 1, and t = 0 is the instant its answer (counter 0) arrives.
//! Then command k goes out with counter k and the measurement of t_{k+1} is the datagram with
//! counter k + 1 (without a counter: the first datagram after command k). An older counter is
//! *late* (counted, dropped), one seen before a *duplicate*, a wrong length or checksum
//! *malformed*/*corrupt*; a measurement missing at its deadline is stood in for as with dss's
//! protocol ([`Missing`](crate::udp_rig::Missing)), flagged `LINK_FAULT`. The peer cannot say Bye, report its limits or
//! its interlock: dss's own interlocks (`[safety]`) are what protects the rig from dss's side.

use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;

use dss_rig::{Measurement, RigError, RigStatus, RigTruth};

use super::LabLink;
use crate::RtError;
use crate::clock::now_ns;
use crate::config::RtSettings;
use crate::histogram::Histogram;
use crate::link::{LinkStats, wait_readable};
use crate::peer_clock::{Arrival, ClockFollower, FollowerSpec, PeerClock};
use crate::protocol::ByeReason;
use crate::raw::{MAX_RAW, PeerClockMode, RawError, RawLayout, RawSpec};
use crate::rx_time::RxSocket;
use crate::summary::{Check, RigSummary};
use crate::udp_rig::{ChannelMap, Received, Reception, check_command};

/// Counters of the dry run's exchanges start here (the test's are the sample indices).
const PING_BASE: u32 = 1 << 31;
/// The counter of the start exchange: its answer carries 0, the sample t = 0.
const START: u32 = u32::MAX;

/// The controller's end of a raw link.
pub struct RawLink {
    socket: RxSocket,
    peer: SocketAddr,
    spec: RawSpec,
    cmd: RawLayout,
    meas: RawLayout,
    map: ChannelMap,
    ts: f64,
    receive_guard: f64,
    safe_position: f64,
    timeout: f64,
    tx: [u8; 256],
    rx: [u8; 512],
    /// The values of the latest datagram decoded (one slot more: a status of 0 when none is sent).
    values: [f64; MAX_RAW + 1],
    last_values: [f64; MAX_RAW + 1],
    got: Received,
    /// Highest measurement counter taken.
    consumed: Option<u32>,
    /// The counters received lately, by counter mod 64: a second copy is a duplicate.
    seen: [u32; 64],
    rest: Option<Measurement>,
    origin_ns: i64,
    started: bool,
    /// When the last command went out (for the round trip of its answer).
    sent_ns: i64,
    /// When the latest accepted datagram arrived (the kernel's receive time where it gives
    /// one, [`crate::rx_time`]).
    arrived_ns: i64,
    /// Whether that time is the read time (no kernel stamp).
    arrived_read_time: bool,
    /// When the latest datagram read arrived (accepted or not).
    rx_at: (i64, bool),
    /// Whether the last command went out past a quarter of a period after its instant.
    command_late: bool,
    /// Whether the previous sample's measurement came fresh.
    prev_fresh: bool,
    /// The peer's clock against dss's grid (followed with `link.clock = "target"`).
    clock: ClockFollower,
    stats: LinkStats,
    rtt: Histogram,
    last_rtt_ns: Option<i64>,
}

impl RawLink {
    /// Open the link to `peer` as the `[link]` table says (binds `link.local_port`).
    ///
    /// # Errors
    /// The socket cannot be bound or connected.
    pub fn connect(peer: SocketAddr, settings: &RtSettings, ts: f64) -> Result<Self, RtError> {
        let spec = settings.link.clone();
        let clock = ClockFollower::new(FollowerSpec::target(
            ts,
            spec.clock == PeerClockMode::Target,
            spec.max_drift_ppm,
        ));
        let ip: std::net::IpAddr = if peer.is_ipv4() {
            [0, 0, 0, 0].into()
        } else {
            [0u16; 8].into()
        };
        let local = SocketAddr::new(ip, spec.local_port);
        let socket =
            UdpSocket::bind(local).map_err(|e| RtError::io(format!("bind UDP {local}"), e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| RtError::io("non-blocking socket", e))?;
        Ok(Self {
            socket: RxSocket::new(socket),
            peer,
            cmd: spec.command_layout(),
            meas: spec.measurement_layout(),
            map: spec.channel_map(),
            spec,
            ts,
            receive_guard: settings.realtime.receive_guard,
            safe_position: settings.safety.safe_position,
            timeout: settings.realtime.connect_timeout,
            tx: [0; 256],
            rx: [0; 512],
            values: [0.0; MAX_RAW + 1],
            last_values: [0.0; MAX_RAW + 1],
            got: Received::new(Measurement {
                x_p: 0.0,
                f_p: 0.0,
                status: RigStatus::OK,
            }),
            consumed: None,
            seen: [u32::MAX - 1; 64],
            rest: None,
            origin_ns: 0,
            started: false,
            sent_ns: 0,
            arrived_ns: 0,
            arrived_read_time: false,
            rx_at: (0, false),
            command_late: false,
            prev_fresh: true,
            clock,
            stats: LinkStats::default(),
            rtt: Histogram::new(),
            last_rtt_ns: None,
        })
    }

    fn send(&mut self, counter: u32, u: f64) -> bool {
        let n = self.cmd.encode(counter, &[u], &mut self.tx);
        self.sent_ns = now_ns();
        let ok = self
            .socket
            .socket()
            .send_to(&self.tx[..n], self.peer)
            .is_ok();
        self.stats.count_sent(ok)
    }

    /// Read one pending datagram from the peer and decode it into `values`: its counter.
    fn recv(&mut self) -> Option<Result<u32, ()>> {
        let r = self.socket.recv_from(&mut self.rx).ok()?;
        let (len, from) = (r.len, r.from);
        self.rx_at = (r.at_ns, !r.kernel);
        self.stats.received += 1;
        if from != self.peer {
            self.stats.wrong_peer += 1;
            return Some(Err(()));
        }
        match self.meas.decode(&self.rx[..len], &mut self.values) {
            Ok(c) => Some(Ok(c)),
            Err(RawError::Checksum) => {
                self.stats.corrupt += 1;
                Some(Err(()))
            }
            Err(RawError::Length(..)) => {
                self.stats.malformed += 1;
                Some(Err(()))
            }
        }
    }

    /// Wait until `until_ns` for the answer with counter `want` (any answer without counters);
    /// drops what is older. True if it came: its values are in `values`.
    fn wait_for(&mut self, want: u32, until_ns: i64) -> bool {
        loop {
            while let Some(r) = self.recv() {
                let Ok(c) = r else { continue };
                let slot = &mut self.seen[(c % 64) as usize];
                if self.spec.sequence && *slot == c {
                    self.stats.duplicates += 1;
                    continue;
                }
                *slot = c;
                if !self.spec.sequence || c == want {
                    self.stats.accepted += 1;
                    let (at, read_time) = self.rx_at;
                    self.arrived_ns = at;
                    self.arrived_read_time = read_time;
                    // The round trip as the loop sees it (read time), as dss's protocol's.
                    self.last_rtt_ns = Some(now_ns() - self.sent_ns);
                    return true;
                }
                self.stats.late += 1;
            }
            if now_ns() >= until_ns || !wait_readable(self.socket.socket().as_raw_fd(), until_ns) {
                return false;
            }
        }
    }

    /// Drop every pending datagram (before a command whose answer is awaited without counters).
    fn drain_stale(&mut self) {
        while let Some(r) = self.recv() {
            if r.is_ok() {
                self.stats.late += 1;
            }
        }
    }

    /// dss's instant of sample k on its grid, not moved.
    fn nominal_instant_ns(&self, k: u64) -> i64 {
        self.origin_ns + (k as f64 * self.ts * 1e9).round() as i64
    }

    /// dss's instant of sample k: on its grid, moved with a followed peer's clock.
    fn sample_instant_ns(&self, k: u64) -> i64 {
        self.nominal_instant_ns(k) + self.clock.shift_ns()
    }

    /// How long after the start exchange's answer t = 0 is: half a period with a free-running
    /// target (`link.clock = "target"`), none with one triggered by the command.
    fn start_delay_ns(&self) -> i64 {
        if self.spec.clock == PeerClockMode::Target {
            (0.5 * self.ts * 1e9).round() as i64
        } else {
            0
        }
    }

    /// The values just decoded, taken as the fresh measurement of `sample`.
    fn take(&mut self, sample: u64) -> Reception {
        let n = self.map.n;
        self.values[n] = 0.0;
        self.last_values[..=n].copy_from_slice(&self.values[..=n]);
        let m = self.map.measurement(&self.last_values[..=n]);
        self.got.fresh(m, sample)
    }
}

impl LabLink for RawLink {
    fn protocol(&self) -> &'static str {
        "raw"
    }

    fn sample_time(&self) -> f64 {
        self.ts
    }

    /// With a target triggered by the command (`link.clock = "dss"`) the peer answers a command
    /// as soon as it has applied it: the loop's budget is the whole sample less the receive
    /// guard.
    /// A free-running target (`link.clock = "target"`) ticks half a period after dss's instant.
    fn tick_phase(&self) -> f64 {
        if self.spec.clock == PeerClockMode::Target {
            0.5
        } else {
            1.0 - self.receive_guard / self.ts
        }
    }

    fn rig_summary(&self) -> RigSummary {
        let mut rest = vec![f64::NAN; self.map.n];
        if self.rest.is_some() {
            rest.copy_from_slice(&self.last_values[..self.map.n]);
        }
        RigSummary {
            address: self.peer.to_string(),
            session: String::new(),
            description: format!(
                "raw UDP peer: {} bytes out [{}], {} bytes in [{}], {:?} {:?}-endian{}{}",
                self.cmd.len(),
                self.spec.send.join(", "),
                self.meas.len(),
                self.spec.receive.join(", "),
                self.spec.value_type,
                self.spec.byte_order,
                if self.spec.sequence { ", counter" } else { "" },
                if self.meas.checksum == crate::raw::Checksum::Crc32 {
                    ", CRC-32"
                } else {
                    ""
                }
            ),
            tick_phase: self.tick_phase(),
            stroke_m: f64::NAN,
            force_N: f64::NAN,
            watchdog_samples: 0,
            channels: self.spec.receive.clone(),
            rest,
        }
    }

    fn session_checks(&self, _: &RtSettings) -> Vec<Check> {
        let answered = self.stats.accepted > 0;
        vec![
            Check {
                name: "link".into(),
                ok: answered,
                detail: if answered {
                    format!(
                        "raw UDP with {} (dss on port {}): the peer answers",
                        self.peer,
                        self.socket.socket().local_addr().map_or(0, |a| a.port())
                    )
                } else {
                    format!(
                        "raw UDP with {}: no answer of the [link] layout ({} bytes) within the round-trip exchanges ({} datagrams received, {} of another length, {} failing the checksum, {} from another address)",
                        self.peer,
                        self.meas.len(),
                        self.stats.received,
                        self.stats.malformed,
                        self.stats.corrupt,
                        self.stats.wrong_peer
                    )
                },
            },
            Check {
                name: "channel map".into(),
                ok: true,
                detail: format!(
                    "command [{}] ({} bytes), measurements [{}] ({} bytes){}",
                    self.spec.send.join(", "),
                    self.cmd.len(),
                    self.spec.receive.join(", "),
                    self.meas.len(),
                    if self.spec.sequence {
                        ""
                    } else {
                        " (no counter: late and duplicated datagrams cannot be told apart)"
                    }
                ),
            },
        ]
    }

    fn rest(&self) -> Option<Measurement> {
        self.rest
    }

    fn peer_limits(&self) -> Option<(f64, f64)> {
        None
    }

    fn has_truth(&self) -> bool {
        self.map.x_p_true.is_some() && self.map.f_p_true.is_some()
    }

    fn ping(&mut self, n: u32, timeout: f64) -> u32 {
        let mut answered = 0;
        for i in 0..n {
            let c = PING_BASE
                .wrapping_add(self.stats.sent as u32)
                .wrapping_add(i);
            if !self.spec.sequence {
                self.drain_stale();
            }
            let sent_at = now_ns();
            if !self.send(c, self.safe_position) {
                continue;
            }
            if self.wait_for(c.wrapping_add(1), sent_at + (timeout * 1e9) as i64) {
                answered += 1;
                self.consumed = Some(c.wrapping_add(1));
                self.rtt.record(now_ns() - sent_at);
                self.stats.heartbeat_acks += 1;
                self.rest = Some(self.take(0).measurement);
            }
            self.stats.heartbeats_sent += 1;
        }
        answered
    }

    fn start(&mut self) -> Result<Measurement, RigError> {
        let deadline = now_ns() + (self.timeout * 1e9) as i64;
        while now_ns() < deadline {
            if !self.spec.sequence {
                self.drain_stale();
            }
            self.send(START, self.safe_position);
            let until = (now_ns() + 50_000_000).min(deadline);
            if self.wait_for(0, until) {
                // A free-running target ticked just before its answer: dss's sample instants
                // go half a period after it, so that its tick falls between dss's command
                // and its receive deadline (docs/lab-links.md, timing).
                self.origin_ns = self.arrived_ns + self.start_delay_ns();
                self.started = true;
                self.consumed = Some(0);
                self.prev_fresh = true;
                return Ok(self.take(0).measurement);
            }
        }
        Err(RigError::Timeout {
            waited: self.timeout,
        })
    }

    fn origin_ns(&self) -> i64 {
        self.origin_ns
    }

    fn send_command(&mut self, k: u64, u: f64) -> Result<(), RigError> {
        check_command(self.started, k, u)?;
        if !self.spec.sequence {
            self.drain_stale();
        }
        if self.send(k as u32, u) {
            // Past a quarter of a period the target may have ticked before the command came.
            self.command_late =
                (self.sent_ns - self.sample_instant_ns(k)) as f64 > 0.25 * self.ts * 1e9;
            Ok(())
        } else {
            Err(RigError::Link(format!(
                "sending command {k} to {} failed",
                self.peer
            )))
        }
    }

    fn wait_measurement(&mut self, k: u64, until_ns: i64) -> Reception {
        let fresh = self.wait_for(k as u32, until_ns);
        if fresh {
            // The answer to command k − 1, against its instant on dss's grid (not moved).
            let nominal = self.nominal_instant_ns(k.saturating_sub(1));
            self.clock.arrival(Arrival {
                offset_ns: self.arrived_ns - nominal,
                at_ns: self.arrived_ns,
                loop_late: self.command_late,
                after_gap: !self.prev_fresh,
                read_time: self.arrived_read_time,
            });
        } else if self.command_late {
            self.clock.loop_late();
        }
        self.prev_fresh = fresh;
        self.clock.sample(k);
        if fresh {
            self.consumed = Some(k as u32);
            if let Some(r) = self.last_rtt_ns {
                self.rtt.record(r);
            }
            return self.take(k);
        }
        self.consumed = Some(k as u32);
        self.got.missed(k, self.spec.missing, &mut self.stats)
    }

    fn receive_deadline_ns(&self, k: u64) -> i64 {
        self.sample_instant_ns(k) - (self.receive_guard * 1e9).round() as i64
    }

    fn clock_offset_ns(&self) -> i64 {
        self.clock.shift_ns()
    }

    fn peer_clock(&self) -> Option<PeerClock> {
        Some(self.clock.report())
    }

    /// A free-running target's exchange waits for its next tick: up to T more.
    fn rtt_allowance(&self) -> f64 {
        if self.spec.clock == PeerClockMode::Target {
            self.ts
        } else {
            0.0
        }
    }

    /// Every command is the peer's keep-alive: nothing else to send.
    fn heartbeat_if_due(&mut self, _: i64) {}

    fn last_truth(&self) -> Option<RigTruth> {
        self.map.truth(
            &self.last_values[..self.map.n],
            self.got.last_sample as f64 * self.ts,
        )
    }

    /// A raw peer cannot end the session: silence is the lost link.
    fn peer_closed(&self) -> bool {
        false
    }

    fn stats(&self) -> &LinkStats {
        &self.stats
    }

    fn rtt(&self) -> &Histogram {
        &self.rtt
    }

    fn last_rtt_ns(&self) -> Option<i64> {
        self.last_rtt_ns
    }

    /// Nothing to say to a raw peer: the last command (the controlled stop's safe position)
    /// stays; the peer's own watchdog takes over when the datagrams stop.
    fn close(&mut self, _: ByeReason, _: &str, _: f64) -> bool {
        self.started = false;
        false
    }
}
