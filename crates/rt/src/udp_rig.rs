//! [`UdpRig`]: a rig reached over the UDP link — the controller's end — behind the
//! [`dss_rig::Rig`] seam.
//!
//! [`UdpRig::connect`] opens a session (Hello → Welcome, retried until `connect_timeout`) and
//! agrees the channel map: one command channel `u_m`; measurement channels `x_p_m`, `f_p_N`,
//! `rig_status` (required) and, if asked for and the rig has them, the virtual rig's noise-free
//! `x_p_true_m`, `f_p_true_N`. [`Rig::start`] sends Start (retried, numbered) and takes the
//! instant the `Started` answer arrives as t = 0 of the test ([`UdpRig::origin_ns`]). Then, per
//! sample k, [`UdpRig::send_command`] sends u\[k\] and [`UdpRig::wait_measurement`] waits — at
//! most until t_{k+1} − `receive_guard` — for the measurement of t_{k+1}, which the rig sends at
//! t_k + φT (φ = its tick phase). [`Rig::step`] is the two together, so the offline engine can
//! drive a remote rig unchanged.
//!
//! A measurement that has not arrived in time is *missed*: the straight line through the last two
//! received stands in for it ([`Missing::Extrapolate`], or the last one held: [`Missing::Hold`]),
//! flagged [`RigStatus::LINK_FAULT`]; the run of consecutive misses is reported, and after `link_loss`
//! of them [`Rig::step`] fails with [`RigError::Timeout`]. A measurement that arrives after its
//! sample has passed is *late*: counted and dropped. Measurements are kept in a small ring by
//! sample index, so reordered ones still serve if they are in time. Nothing allocates per sample.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};

use dss_rig::{Measurement, Rig, RigError, RigStatus, RigTruth};

use crate::RtError;
use crate::clock::now_ns;
use crate::histogram::Histogram;
use crate::link::{Link, LinkStats};
use crate::protocol::{
    self, Bye, ByeReason, ChannelRequest, HeartbeatAck, Hello, Kind, MAX_CHANNELS, Reject, Welcome,
    channel,
};

/// How the controller's end of the link behaves.
#[derive(Clone, Debug, PartialEq)]
pub struct UdpRigOptions {
    /// Controller sample time T (s).
    pub sample_time: f64,
    /// How long to keep trying to open the session, and to start (s).
    pub connect_timeout: f64,
    /// Resend interval of Hello, Start and Bye (s).
    pub retry_interval: f64,
    /// A measurement must have arrived this long before the next sample instant (s).
    pub receive_guard: f64,
    /// Heartbeat interval (s) during the test.
    pub heartbeat_interval: f64,
    /// Consecutive missed measurements after which [`Rig::step`] fails.
    pub link_loss: u32,
    /// Ask for the virtual rig's noise-free channels.
    pub want_truth: bool,
    /// What stands in for a measurement that did not arrive in time.
    pub missing: Missing,
    /// Informational name sent in the Hello.
    pub client: String,
}

/// What stands in for a measurement that did not arrive in time (it is flagged `LINK_FAULT`
/// either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Missing {
    /// The straight line through the last two measurements received, continued to the sample
    /// (first-order extrapolation): `x̂[k] = x[j] + (k − j)·(x[j] − x[i])/(j − i)`. At 0.6 m/s a
    /// held measurement is 0.6 mm stale after one sample; the extrapolation is off by the
    /// curvature only (a·T²: 2 µm at 2 m/s²).
    #[default]
    Extrapolate,
    /// The last measurement received, held.
    Hold,
}

impl Missing {
    /// What stands in for sample `k`'s measurement: `last` (received for sample `last_sample`)
    /// held, or continued along the line from `prev` (sample, x_p, f_p) through it; flagged
    /// `LINK_FAULT` either way.
    pub(crate) fn stand_in(
        self,
        last: Measurement,
        last_sample: u64,
        prev: Option<(u64, f64, f64)>,
        k: u64,
    ) -> Measurement {
        let mut m = last;
        if let (Missing::Extrapolate, Some((j, x, f))) = (self, prev) {
            if last_sample > j && k > last_sample {
                let r = (k - last_sample) as f64 / (last_sample - j) as f64;
                m.x_p += r * (last.x_p - x);
                m.f_p += r * (last.f_p - f);
            }
        }
        m.status.insert(RigStatus::LINK_FAULT);
        m
    }
}

impl Default for UdpRigOptions {
    fn default() -> Self {
        Self {
            sample_time: 1e-3,
            connect_timeout: 2.0,
            retry_interval: 0.05,
            receive_guard: 50e-6,
            heartbeat_interval: 0.1,
            link_loss: 10,
            want_truth: true,
            missing: Missing::Extrapolate,
            client: format!("dss-rt {}", env!("CARGO_PKG_VERSION")),
        }
    }
}

/// Where each measurement channel is in the payload.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChannelMap {
    /// Number of measurement channels.
    pub n: usize,
    /// Index of `x_p_m`.
    pub x_p: usize,
    /// Index of `f_p_N`.
    pub f_p: usize,
    /// Index of `rig_status`.
    pub status: usize,
    /// Index of `x_p_true_m`, if sent.
    pub x_p_true: Option<usize>,
    /// Index of `f_p_true_N`, if sent.
    pub f_p_true: Option<usize>,
}

impl ChannelMap {
    /// The map of a Welcome's channel list; an error names what is missing.
    pub fn from_names(names: &[String]) -> Result<Self, String> {
        let find = |n: &str| names.iter().position(|x| x == n);
        let req = |n: &str| find(n).ok_or_else(|| format!("the rig does not send `{n}`"));
        if names.len() > MAX_CHANNELS {
            return Err(format!("{} channels (at most {MAX_CHANNELS})", names.len()));
        }
        Ok(Self {
            n: names.len(),
            x_p: req(channel::X_P)?,
            f_p: req(channel::F_P)?,
            status: req(channel::STATUS)?,
            x_p_true: find(channel::X_P_TRUE),
            f_p_true: find(channel::F_P_TRUE),
        })
    }

    /// The measurement in a payload's values.
    pub fn measurement(&self, v: &[f64]) -> Measurement {
        let s = v[self.status];
        let status = if s.is_finite() && (0.0..=u32::MAX as f64).contains(&s) {
            RigStatus(s as u32)
        } else {
            RigStatus::SENSOR_FAULT
        };
        Measurement {
            x_p: v[self.x_p],
            f_p: v[self.f_p],
            status,
        }
    }

    /// The noise-free channels, if the rig sends them.
    pub fn truth(&self, v: &[f64], t: f64) -> Option<RigTruth> {
        let (xi, fi) = (self.x_p_true?, self.f_p_true?);
        Some(RigTruth {
            t,
            x_p: v[xi],
            f_p: v[fi],
            v_p: f64::NAN,
            a_p: f64::NAN,
            f_k: f64::NAN,
            u: f64::NAN,
            u_delayed: f64::NAN,
            u_interpolated: f64::NAN,
            f_actuator: f64::NAN,
            p_load: f64::NAN,
            valve: f64::NAN,
        })
    }
}

/// The outcome of waiting for a sample's measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reception {
    /// The measurement to use: fresh, or the stand-in for a missed one (flagged `LINK_FAULT`).
    pub measurement: Measurement,
    /// It arrived in time.
    pub fresh: bool,
    /// Consecutive samples without a fresh measurement, this one included (0 when fresh).
    pub consecutive_missed: u32,
    /// Index of the sample the measurement was taken at.
    pub sample: u64,
}

/// What a controller-side link has received, as a missed sample's stand-in needs it (the dss
/// link and the raw profile alike): the latest measurement, the one before it, and the run of
/// samples missed since.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Received {
    /// The latest measurement received.
    pub last: Measurement,
    /// The sample it was taken at.
    pub last_sample: u64,
    /// The measurement received before it (sample, x_p, f_p), for extrapolation.
    pub prev: Option<(u64, f64, f64)>,
    /// Consecutive samples without a fresh measurement.
    pub consecutive_missed: u32,
}

impl Received {
    /// Nothing received yet: `rest` stands as the measurement of sample 0.
    pub fn new(rest: Measurement) -> Self {
        Received {
            last: rest,
            last_sample: 0,
            prev: None,
            consecutive_missed: 0,
        }
    }

    /// `m` arrived in time for sample `k`: it becomes the latest, the latest before it `prev`.
    pub fn fresh(&mut self, m: Measurement, k: u64) -> Reception {
        self.prev = Some((self.last_sample, self.last.x_p, self.last.f_p));
        self.last = m;
        self.last_sample = k;
        self.consecutive_missed = 0;
        Reception {
            measurement: m,
            fresh: true,
            consecutive_missed: 0,
            sample: k,
        }
    }

    /// Nothing arrived in time for sample `k`: the miss counted in `stats`, and the stand-in of
    /// `missing` (flagged `LINK_FAULT`).
    pub fn missed(&mut self, k: u64, missing: Missing, stats: &mut LinkStats) -> Reception {
        self.consecutive_missed += 1;
        stats.count_missed(self.consecutive_missed);
        Reception {
            measurement: missing.stand_in(self.last, self.last_sample, self.prev, k),
            fresh: false,
            consecutive_missed: self.consecutive_missed,
            sample: self.last_sample,
        }
    }
}

/// What a controller-side link checks before it sends the command `u` of sample `k`: the test
/// has started, and `u` is finite.
pub(crate) fn check_command(started: bool, k: u64, u: f64) -> Result<(), RigError> {
    if !started {
        return Err(RigError::NotStarted);
    }
    if !u.is_finite() {
        return Err(RigError::NonFiniteCommand {
            sample: k,
            value: u,
        });
    }
    Ok(())
}

const RING: usize = 16;

/// How often [`UdpRig::connect_until`] looks at its stop flag while it waits for the rig (s).
pub const STOP_POLL_S: f64 = 0.02;

#[derive(Clone, Copy)]
struct Slot {
    sample: u64,
    values: [f64; MAX_CHANNELS],
}

/// A rig at the other end of the UDP link.
pub struct UdpRig {
    link: Link,
    peer: SocketAddr,
    opts: UdpRigOptions,
    welcome: Welcome,
    map: ChannelMap,
    ring: [Slot; RING],
    values: [f64; MAX_CHANNELS],
    origin_ns: i64,
    period_ns: f64,
    started: bool,
    next_command: u64,
    got: Received,
    last_values: [f64; MAX_CHANNELS],
    /// Highest sample index the controller has consumed (late measurements are older).
    consumed: Option<u64>,
    last_heartbeat_ns: i64,
    rtt: Histogram,
    last_rtt_ns: Option<i64>,
    /// The rig said Bye (its reason) during the test.
    peer_bye: Option<ByeReason>,
    /// How the test ended, told to the rig by [`Rig::stop`] ([`UdpRig::end_with`]).
    outcome: Option<dss::outcome::Outcome>,
}

impl UdpRig {
    /// Open a session with the rig at `peer`.
    ///
    /// # Errors
    /// [`RtError::Timeout`] if no Welcome arrives within `connect_timeout`;
    /// [`RtError::Rejected`] if the rig refuses (sample time, channels, busy, version);
    /// [`RtError::Protocol`] if the Welcome lacks a required channel.
    pub fn connect(peer: SocketAddr, opts: UdpRigOptions) -> Result<Self, RtError> {
        let never = AtomicBool::new(false);
        Ok(Self::connect_until(peer, opts, &never)?.expect("never stopped"))
    }

    /// [`connect`](Self::connect), given up as soon as `stop` is set (Ctrl-C): `Ok(None)`. The
    /// flag is polled at least every [`STOP_POLL_S`] while the rig is awaited, so an operator's
    /// interrupt is not held up by `connect_timeout`.
    ///
    /// # Errors
    /// As [`connect`](Self::connect).
    pub fn connect_until(
        peer: SocketAddr,
        opts: UdpRigOptions,
        stop: &AtomicBool,
    ) -> Result<Option<Self>, RtError> {
        let local: SocketAddr = if peer.is_ipv4() {
            SocketAddr::from(([0, 0, 0, 0], 0))
        } else {
            SocketAddr::from(([0u16; 8], 0))
        };
        let mut link =
            Link::bind(local).map_err(|e| RtError::io(format!("bind UDP {local}"), e))?;
        link.set_peer(Some(peer));
        let mut measurements = vec![
            ChannelRequest {
                name: channel::X_P.into(),
                required: true,
            },
            ChannelRequest {
                name: channel::F_P.into(),
                required: true,
            },
            ChannelRequest {
                name: channel::STATUS.into(),
                required: true,
            },
        ];
        if opts.want_truth {
            for n in [channel::X_P_TRUE, channel::F_P_TRUE] {
                measurements.push(ChannelRequest {
                    name: n.into(),
                    required: false,
                });
            }
        }
        let hello = Hello {
            sample_time: opts.sample_time,
            commands: vec![channel::U.into()],
            measurements,
            client: opts.client.clone(),
        };
        let started = now_ns();
        let deadline = started + (opts.connect_timeout * 1e9) as i64;
        let retry = (opts.retry_interval * 1e9) as i64;
        let poll = (STOP_POLL_S * 1e9) as i64;
        let welcome = 'outer: loop {
            let now = now_ns();
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            if now >= deadline {
                return Err(RtError::Timeout {
                    what: "opening the session (Hello)".into(),
                    peer: peer.to_string(),
                    waited: opts.connect_timeout,
                });
            }
            let n = link
                .encode(Kind::Hello, 0, |b, h| hello.encode(b, h))
                .map_err(|e| RtError::Protocol(format!("hello: {e}")))?;
            link.send_encoded(n, None);
            let until = (now + retry).min(deadline);
            while now_ns() < until {
                if stop.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                link.wait_readable(until.min(now_ns() + poll));
                while link.recv().is_some() {
                    let Ok(h) = link.check() else { continue };
                    match h.kind {
                        Kind::Welcome => match Welcome::decode(link.payload()) {
                            Ok(w) => {
                                link.open_session(h.session);
                                // The Welcome is the session's first datagram from the rig.
                                break 'outer w;
                            }
                            Err(e) => return Err(RtError::Protocol(format!("welcome: {e}"))),
                        },
                        Kind::Reject => {
                            let r = Reject::decode(link.payload())
                                .map_err(|e| RtError::Protocol(format!("reject: {e}")))?;
                            return Err(RtError::Rejected {
                                code: r.code,
                                message: r.message,
                            });
                        }
                        _ => link.stats.unexpected += 1,
                    }
                }
            }
        };
        let map = ChannelMap::from_names(&welcome.measurements).map_err(RtError::Protocol)?;
        if welcome.rest.len() != map.n {
            return Err(RtError::Protocol(
                "the Welcome's rest values do not match its channels".into(),
            ));
        }
        if welcome.commands != [channel::U] {
            return Err(RtError::Protocol(format!(
                "the rig reads {:?}, expected [\"{}\"]",
                welcome.commands,
                channel::U
            )));
        }
        let mut last_values = [0.0; MAX_CHANNELS];
        last_values[..map.n].copy_from_slice(&welcome.rest);
        Ok(Some(Self {
            link,
            peer,
            period_ns: welcome.sample_time * 1e9,
            got: Received::new(map.measurement(&welcome.rest)),
            welcome,
            map,
            ring: [Slot {
                sample: u64::MAX,
                values: [0.0; MAX_CHANNELS],
            }; RING],
            values: [0.0; MAX_CHANNELS],
            origin_ns: 0,
            started: false,
            next_command: 0,
            last_values,
            consumed: None,
            last_heartbeat_ns: 0,
            rtt: Histogram::new(),
            last_rtt_ns: None,
            peer_bye: None,
            outcome: None,
            opts,
        }))
    }

    /// What the rig said in its Welcome (channels, limits, tick phase, rest values).
    pub fn welcome(&self) -> &Welcome {
        &self.welcome
    }

    /// Where each measurement channel is.
    pub fn channel_map(&self) -> &ChannelMap {
        &self.map
    }

    /// The rig's address.
    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    /// This end's address.
    pub fn local_addr(&self) -> Result<SocketAddr, RtError> {
        self.link
            .local_addr()
            .map_err(|e| RtError::io("local address", e))
    }

    /// The session id.
    pub fn session(&self) -> u64 {
        self.link.session().unwrap_or(0)
    }

    /// The monotonic instant (ns) of t = 0: when the `Started` answer arrived.
    pub fn origin_ns(&self) -> i64 {
        self.origin_ns
    }

    /// Link counters.
    pub fn stats(&self) -> &LinkStats {
        &self.link.stats
    }

    /// Round-trip times of the heartbeats answered so far.
    pub fn rtt(&self) -> &Histogram {
        &self.rtt
    }

    /// The latest heartbeat round trip (ns).
    pub fn last_rtt_ns(&self) -> Option<i64> {
        self.last_rtt_ns
    }

    /// The rig ended the session on its own (e.g. it is shutting down).
    pub fn peer_bye(&self) -> Option<ByeReason> {
        self.peer_bye
    }

    /// Measure the link: `n` heartbeats, one at a time, each waited for at most `timeout` s.
    /// Returns the number answered; their round-trip times go into [`rtt`](Self::rtt).
    pub fn ping(&mut self, n: u32, timeout: f64) -> u32 {
        let mut answered = 0;
        for _ in 0..n {
            let sent_ns = now_ns();
            let acks = self.link.stats.heartbeat_acks;
            self.send_heartbeat();
            let until = sent_ns + (timeout * 1e9) as i64;
            while self.link.stats.heartbeat_acks == acks && now_ns() < until {
                self.link.wait_readable(until);
                self.drain();
            }
            if self.link.stats.heartbeat_acks > acks {
                answered += 1;
            }
        }
        answered
    }

    fn send_heartbeat(&mut self) {
        self.last_heartbeat_ns = now_ns();
        self.link.stats.heartbeats_sent += 1;
        self.link
            .send_empty(Kind::Heartbeat, self.next_command, None);
    }

    /// Send a heartbeat if one is due (the loop calls this once per sample; cheap).
    pub fn heartbeat_if_due(&mut self, now_ns: i64) {
        if now_ns - self.last_heartbeat_ns >= (self.opts.heartbeat_interval * 1e9) as i64 {
            self.send_heartbeat();
        }
    }

    /// Read every pending datagram: measurements into the ring, heartbeat answers into the RTT
    /// histogram, the rest counted. Allocation-free.
    pub fn drain(&mut self) {
        while self.link.recv().is_some() {
            let Ok(h) = self.link.check() else { continue };
            match h.kind {
                Kind::Measurement => {
                    let n = self.map.n;
                    if protocol::decode_values(
                        Kind::Measurement,
                        self.link.payload(),
                        &mut self.values[..n],
                    )
                    .is_err()
                    {
                        self.link.stats.malformed += 1;
                        continue;
                    }
                    if self.consumed.is_some_and(|c| h.sample <= c) {
                        self.link.stats.late += 1;
                        continue;
                    }
                    let slot = &mut self.ring[(h.sample % RING as u64) as usize];
                    slot.sample = h.sample;
                    slot.values[..n].copy_from_slice(&self.values[..n]);
                }
                Kind::HeartbeatAck => {
                    if let Ok(a) = HeartbeatAck::decode(self.link.payload()) {
                        let rtt = now_ns() - a.echo_timestamp_ns as i64;
                        self.rtt.record(rtt);
                        self.last_rtt_ns = Some(rtt);
                        self.link.stats.heartbeat_acks += 1;
                    } else {
                        self.link.stats.malformed += 1;
                    }
                }
                Kind::Heartbeat => self.link.answer_heartbeat(&h, h.sample),
                Kind::Bye => {
                    self.peer_bye = Some(
                        Bye::decode(self.link.payload()).map_or(ByeReason::Shutdown, |b| b.reason),
                    );
                    self.link.send_empty(Kind::ByeAck, h.sample, None);
                }
                _ => self.link.stats.unexpected += 1,
            }
        }
    }

    /// Send the command of sample k (allocation-free).
    pub fn send_command(&mut self, k: u64, u: f64) -> Result<(), RigError> {
        check_command(self.started, k, u)?;
        self.next_command = k + 1;
        if self.link.send_values(Kind::Command, k, &[u]) {
            Ok(())
        } else {
            Err(RigError::Link(format!(
                "sending command {k} to {} failed",
                self.peer
            )))
        }
    }

    /// Take the measurement of sample `k`, waiting for it at most until the monotonic instant
    /// `until_ns`. Without it, the stand-in of [`UdpRigOptions::missing`], flagged `LINK_FAULT`.
    pub fn wait_measurement(&mut self, k: u64, until_ns: i64) -> Reception {
        loop {
            self.drain();
            let slot = &self.ring[(k % RING as u64) as usize];
            if slot.sample == k {
                let n = self.map.n;
                self.last_values[..n].copy_from_slice(&slot.values[..n]);
                self.consumed = Some(k);
                let m = self.map.measurement(&self.last_values[..n]);
                return self.got.fresh(m, k);
            }
            if now_ns() >= until_ns || !self.link.wait_readable(until_ns) {
                // One last look: a datagram may have arrived at the very end.
                self.drain();
                if self.ring[(k % RING as u64) as usize].sample == k {
                    continue;
                }
                break;
            }
        }
        self.consumed = Some(k);
        self.got.missed(k, self.opts.missing, &mut self.link.stats)
    }

    /// The noise-free channels of the latest measurement, if the rig sends them.
    pub fn last_truth(&self) -> Option<RigTruth> {
        self.map.truth(
            &self.last_values[..self.map.n],
            self.got.last_sample as f64 * self.opts.sample_time,
        )
    }

    /// The deadline (monotonic ns) by which the measurement of sample k must have arrived.
    pub fn receive_deadline_ns(&self, k: u64) -> i64 {
        self.origin_ns + (k as f64 * self.period_ns).round() as i64
            - (self.opts.receive_guard * 1e9).round() as i64
    }

    /// Say how the test ended before [`Rig::stop`]: the rig is told this typed outcome in the
    /// session's Bye ([`crate::protocol::Bye::of_outcome`]).
    pub fn end_with(&mut self, outcome: dss::outcome::Outcome) {
        self.outcome = Some(outcome);
    }

    /// End the session: Bye (resent until answered, at most `timeout` s). True if the rig answered.
    pub fn close(&mut self, reason: ByeReason, message: &str, timeout: f64) -> bool {
        if self.link.session().is_none() {
            return false;
        }
        let bye = Bye {
            reason,
            message: message.to_string(),
        };
        let deadline = now_ns() + (timeout * 1e9) as i64;
        let retry = (self.opts.retry_interval * 1e9) as i64;
        let mut acked = false;
        'outer: while now_ns() < deadline {
            if let Ok(n) = self
                .link
                .encode(Kind::Bye, self.next_command, |b, h| bye.encode(b, h))
            {
                self.link.send_encoded(n, None);
            }
            let until = (now_ns() + retry).min(deadline);
            while now_ns() < until {
                self.link.wait_readable(until);
                while self.link.recv().is_some() {
                    if let Ok(h) = self.link.check() {
                        if h.kind == Kind::ByeAck {
                            acked = true;
                            break 'outer;
                        }
                    }
                }
            }
        }
        self.started = false;
        self.link.close_session();
        acked
    }
}

impl Rig for UdpRig {
    fn sample_time(&self) -> f64 {
        self.opts.sample_time
    }

    /// Send Start (numbered, resent every `retry_interval`) and wait for `Started`; t = 0 is the
    /// instant it arrives.
    fn start(&mut self) -> Result<Measurement, RigError> {
        let deadline = now_ns() + (self.opts.connect_timeout * 1e9) as i64;
        let retry = (self.opts.retry_interval * 1e9) as i64;
        let n = self.map.n;
        let mut attempt = 0u32;
        while now_ns() < deadline {
            attempt += 1;
            match self.link.encode(Kind::Start, 0, |b, h| {
                protocol::encode_start(b, h, attempt, &[])
            }) {
                Ok(len) => {
                    self.link.send_encoded(len, None);
                }
                Err(e) => return Err(RigError::Link(format!("start: {e}"))),
            }
            let until = (now_ns() + retry).min(deadline);
            while now_ns() < until {
                self.link.wait_readable(until);
                while self.link.recv().is_some() {
                    let Ok(h) = self.link.check() else { continue };
                    if h.kind != Kind::Started {
                        if h.kind == Kind::HeartbeatAck {
                            self.link.stats.heartbeat_acks += 1;
                        } else {
                            self.link.stats.unexpected += 1;
                        }
                        continue;
                    }
                    let at = now_ns();
                    let Ok(a) = protocol::decode_start(
                        Kind::Started,
                        self.link.payload(),
                        &mut self.values[..n],
                    ) else {
                        self.link.stats.malformed += 1;
                        continue;
                    };
                    if a != attempt {
                        self.link.stats.late += 1;
                        continue;
                    }
                    self.origin_ns = at;
                    self.started = true;
                    self.next_command = 0;
                    self.consumed = Some(0);
                    self.ring = [Slot {
                        sample: u64::MAX,
                        values: [0.0; MAX_CHANNELS],
                    }; RING];
                    self.last_values[..n].copy_from_slice(&self.values[..n]);
                    self.got = Received::new(self.map.measurement(&self.last_values[..n]));
                    self.last_heartbeat_ns = at;
                    return Ok(self.got.last);
                }
            }
        }
        Err(RigError::Timeout {
            waited: self.opts.connect_timeout,
        })
    }

    /// Send u\[k\] and wait for the measurement of t_{k+1}, at most until t_{k+1} −
    /// `receive_guard`. A missed measurement is stood in for (flagged `LINK_FAULT`); after
    /// `link_loss` consecutive misses this fails with [`RigError::Timeout`].
    fn step(&mut self, u: f64) -> Result<Measurement, RigError> {
        let k = self.next_command;
        self.send_command(k, u)?;
        self.heartbeat_if_due(now_ns());
        let r = self.wait_measurement(k + 1, self.receive_deadline_ns(k + 1));
        if r.consecutive_missed >= self.opts.link_loss {
            return Err(RigError::Timeout {
                waited: f64::from(r.consecutive_missed) * self.opts.sample_time,
            });
        }
        Ok(r.measurement)
    }

    /// Ends the session: the Bye tells the outcome given by [`UdpRig::end_with`], else none
    /// (the `shutdown` reason: not a completed test).
    fn stop(&mut self) -> Result<(), RigError> {
        match self.outcome.take() {
            Some(o) => crate::links::LabLink::end(self, &o, 0.5),
            None => self.close(ByeReason::Shutdown, crate::links::as_rig::NO_OUTCOME, 0.5),
        };
        Ok(())
    }

    fn truth(&self) -> Option<RigTruth> {
        self.last_truth()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_measurement_is_held_or_continued_along_the_last_two() {
        let last = Measurement {
            x_p: 2.0e-3,
            f_p: 300.0,
            status: RigStatus::OK,
        };
        // Received at samples 4 (x 1 mm, f 100 N) and 6 (2 mm, 300 N); sample 9 is missing.
        let prev = Some((4, 1.0e-3, 100.0));
        let x = Missing::Extrapolate.stand_in(last, 6, prev, 9);
        assert!((x.x_p - 3.5e-3).abs() < 1e-15, "{x:?}");
        assert!((x.f_p - 600.0).abs() < 1e-12, "{x:?}");
        assert!(x.status.contains(RigStatus::LINK_FAULT));
        let h = Missing::Hold.stand_in(last, 6, prev, 9);
        assert_eq!((h.x_p, h.f_p), (last.x_p, last.f_p));
        assert!(h.status.contains(RigStatus::LINK_FAULT));
        // One measurement so far: nothing to continue along, so it is held.
        let one = Missing::Extrapolate.stand_in(last, 6, None, 9);
        assert_eq!((one.x_p, one.f_p), (last.x_p, last.f_p));
    }

    #[test]
    fn an_interrupt_while_the_rig_is_awaited_gives_up_the_connection() {
        // A peer that never answers, and a connect timeout far beyond the interrupt: a connect
        // that did not look at the flag would end in a Timeout error, not in `None`.
        let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let peer = silent.local_addr().unwrap();
        let opts = UdpRigOptions {
            connect_timeout: 60.0,
            retry_interval: 1.0,
            ..UdpRigOptions::default()
        };
        let stop = AtomicBool::new(false);
        let r = std::thread::scope(|s| {
            s.spawn(|| {
                std::thread::sleep(std::time::Duration::from_millis(100));
                stop.store(true, Ordering::Relaxed);
            });
            UdpRig::connect_until(peer, opts, &stop)
        });
        assert!(matches!(r, Ok(None)), "{:?}", r.err());
        // Already stopped: not even a Hello.
        let r = UdpRig::connect_until(peer, UdpRigOptions::default(), &stop);
        assert!(matches!(r, Ok(None)));
    }
}
