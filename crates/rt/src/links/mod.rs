//! The controller's end of a lab link, behind one small trait: [`LabLink`].
//!
//! The real-time loop ([`crate::runner`]) and its dry run talk to the rig only through this
//! trait, so a new lab link is one file here that implements it, plus its arm in [`connect`]:
//!
//! | protocol | file | peer |
//! |---|---|---|
//! | dss's own (`docs/protocol.md`) | [`dss`] ([`crate::UdpRig`]) | `dss rig serve`, a rig controller that speaks it |
//! | raw UDP (`[link] protocol = "raw"`, [`crate::raw`]) | [`raw`] ([`raw::RawLink`]) | Simulink Real-Time/Speedgoat, dSPACE, LabVIEW targets; `dss rig serve --protocol raw` |
//!
//! What every link provides is what the loop needs per sample — send command k, wait for the
//! measurement of t_{k+1} until a deadline, the stand-in for a missed one, the counters — and
//! what the dry run reports about the session. Nothing in a sample allocates or locks; the loop
//! calls the trait through `&mut dyn LabLink`, at a fixed cost.

pub mod as_rig;
pub mod dss;
pub mod raw;

use std::net::SocketAddr;

use ::dss::outcome::Outcome;
use dss_rig::{Measurement, RigError, RigTruth};

use crate::RtError;
use crate::config::RtSettings;
use crate::histogram::Histogram;
use crate::link::LinkStats;
use crate::peer_clock::PeerClock;
use crate::protocol::ByeReason;
use crate::summary::{Check, RigSummary};
use crate::udp_rig::Reception;

/// The controller's end of a link to a rig, as the real-time loop uses it.
pub trait LabLink: Send {
    /// The protocol's name (`dss`, …), for the summary and the messages.
    fn protocol(&self) -> &'static str;
    /// The sample time T (s) agreed with the peer.
    fn sample_time(&self) -> f64;
    /// When, after t_k, the peer applies command k (fraction of T): the loop's deadline budget.
    fn tick_phase(&self) -> f64;
    /// The session as `summary.json` reports it.
    fn rig_summary(&self) -> RigSummary;
    /// The dry run's checks of the session itself (who the peer is, the channels agreed).
    fn session_checks(&self, settings: &RtSettings) -> Vec<Check>;
    /// The peer's measurement at rest before the test (the initial offsets), if it reports one.
    fn rest(&self) -> Option<Measurement>;
    /// The peer's own stroke and force limits (± m, ± N), if it reports them.
    fn peer_limits(&self) -> Option<(f64, f64)>;
    /// Whether the peer sends the virtual rig's noise-free channels.
    fn has_truth(&self) -> bool;
    /// Measure the round trip: `n` exchanges, each waited for at most `timeout` s; the number
    /// answered (their times go into [`rtt`](Self::rtt)).
    fn ping(&mut self, n: u32, timeout: f64) -> u32;
    /// Start the test: t = 0 is [`origin_ns`](Self::origin_ns); the measurement at t = 0.
    fn start(&mut self) -> Result<Measurement, RigError>;
    /// The monotonic instant (ns) of t = 0.
    fn origin_ns(&self) -> i64;
    /// Send the command of sample k.
    fn send_command(&mut self, k: u64, u: f64) -> Result<(), RigError>;
    /// The measurement of sample k, waited for at most until `until_ns`; without it the
    /// link's stand-in, flagged `LINK_FAULT`.
    fn wait_measurement(&mut self, k: u64, until_ns: i64) -> Reception;
    /// The instant (monotonic ns) by which the measurement of sample k must have arrived.
    fn receive_deadline_ns(&self, k: u64) -> i64;
    /// Keep the session alive (called once per sample; cheap when nothing is due).
    fn heartbeat_if_due(&mut self, now_ns: i64);
    /// The noise-free channels of the latest measurement, if sent.
    fn last_truth(&self) -> Option<RigTruth>;
    /// The peer ended the session on its own.
    fn peer_closed(&self) -> bool;
    /// The link's counters.
    fn stats(&self) -> &LinkStats;
    /// Round trips measured so far.
    fn rtt(&self) -> &Histogram;
    /// The latest round trip (ns).
    fn last_rtt_ns(&self) -> Option<i64>;
    /// How far dss has moved its sample instants to follow the peer's clock (ns; 0 for a peer
    /// that follows dss's).
    fn clock_offset_ns(&self) -> i64 {
        0
    }
    /// The peer's clock as measured against dss's, for a peer that keeps its own.
    fn peer_clock(&self) -> Option<PeerClock> {
        None
    }
    /// How much longer than a round trip the dry run's exchange may take (s): a free-running
    /// peer answers at its next tick.
    fn rtt_allowance(&self) -> f64 {
        0.0
    }
    /// End the session (`timeout` s at most to have it acknowledged); true if the peer did.
    fn close(&mut self, reason: ByeReason, message: &str, timeout: f64) -> bool;
    /// End the session telling the peer how the test ended ([`crate::protocol::Bye::of_outcome`]:
    /// the typed outcome in the Bye; a link without a Bye, as the raw profile, just stops
    /// sending); true if the peer acknowledged.
    fn end(&mut self, outcome: &Outcome, timeout: f64) -> bool {
        let bye = crate::protocol::Bye::of_outcome(outcome);
        self.close(bye.reason, &bye.message, timeout)
    }
}

/// Open the link the description asks for to the rig at `peer`, at sample time `ts`.
///
/// # Errors
/// The protocol's own: no answer within `realtime.connect_timeout`, a refusal, a session the
/// test cannot use.
pub fn connect(
    peer: SocketAddr,
    settings: &RtSettings,
    ts: f64,
) -> Result<Box<dyn LabLink>, RtError> {
    let never = std::sync::atomic::AtomicBool::new(false);
    connect_until(peer, settings, ts, &never).map(|l| l.expect("never stopped"))
}

/// [`connect`], giving up as soon as `stop` is set (Ctrl-C while the rig does not answer yet):
/// `Ok(None)`.
///
/// # Errors
/// As [`connect`].
pub fn connect_until(
    peer: SocketAddr,
    settings: &RtSettings,
    ts: f64,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Option<Box<dyn LabLink>>, RtError> {
    Ok(match settings.link.protocol {
        crate::raw::Protocol::Dss => {
            match crate::UdpRig::connect_until(peer, settings.link_options(ts), stop)? {
                Some(rig) => Some(Box::new(rig)),
                None => None,
            }
        }
        crate::raw::Protocol::Raw => Some(Box::new(raw::RawLink::connect(peer, settings, ts)?)),
    })
}
