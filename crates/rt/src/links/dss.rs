//! dss's own protocol (`docs/protocol.md`) as a [`LabLink`]: [`UdpRig`], the controller's end.
//!
//! The handshake tells the controller everything the dry run reports: the rig's description,
//! its tick phase, its limits and watchdog, the channels in payload order and the measurement at
//! rest. Heartbeats measure the round trip; a Bye ends the session either way.

use dss_rig::{Measurement, Rig, RigError, RigTruth};

use super::LabLink;
use crate::config::RtSettings;
use crate::histogram::Histogram;
use crate::link::LinkStats;
use crate::protocol::ByeReason;
use crate::summary::{Check, RigSummary};
use crate::udp_rig::{Reception, UdpRig};

impl LabLink for UdpRig {
    fn protocol(&self) -> &'static str {
        "dss"
    }

    fn sample_time(&self) -> f64 {
        Rig::sample_time(self)
    }

    fn tick_phase(&self) -> f64 {
        self.welcome().tick_phase
    }

    fn rig_summary(&self) -> RigSummary {
        let w = self.welcome();
        RigSummary {
            address: self.peer().to_string(),
            session: format!("{:016x}", self.session()),
            description: w.description.clone(),
            tick_phase: w.tick_phase,
            stroke_m: w.stroke,
            force_N: w.force,
            watchdog_samples: w.watchdog_samples,
            channels: w.measurements.clone(),
            rest: w.rest.clone(),
        }
    }

    fn session_checks(&self, settings: &RtSettings) -> Vec<Check> {
        let w = self.welcome();
        let map = self.channel_map();
        let truth = map.x_p_true.is_some() && map.f_p_true.is_some();
        vec![
            Check {
                name: "link".into(),
                ok: true,
                detail: format!(
                    "session {:016x} with {}: {}",
                    self.session(),
                    self.peer(),
                    w.description
                ),
            },
            Check {
                name: "channel map".into(),
                ok: true,
                detail: format!(
                    "command [{}], measurements [{}]{}",
                    w.commands.join(", "),
                    w.measurements.join(", "),
                    if settings.realtime.truth_channels && !truth {
                        " (the rig has no noise-free channels: x_p_true_m, f_p_true_N will be NaN)"
                    } else {
                        ""
                    }
                ),
            },
        ]
    }

    fn rest(&self) -> Option<Measurement> {
        Some(self.channel_map().measurement(&self.welcome().rest))
    }

    fn peer_limits(&self) -> Option<(f64, f64)> {
        let w = self.welcome();
        Some((w.stroke, w.force))
    }

    fn has_truth(&self) -> bool {
        let map = self.channel_map();
        map.x_p_true.is_some() && map.f_p_true.is_some()
    }

    fn ping(&mut self, n: u32, timeout: f64) -> u32 {
        UdpRig::ping(self, n, timeout)
    }

    fn start(&mut self) -> Result<Measurement, RigError> {
        Rig::start(self)
    }

    fn origin_ns(&self) -> i64 {
        UdpRig::origin_ns(self)
    }

    fn send_command(&mut self, k: u64, u: f64) -> Result<(), RigError> {
        UdpRig::send_command(self, k, u)
    }

    fn wait_measurement(&mut self, k: u64, until_ns: i64) -> Reception {
        UdpRig::wait_measurement(self, k, until_ns)
    }

    fn receive_deadline_ns(&self, k: u64) -> i64 {
        UdpRig::receive_deadline_ns(self, k)
    }

    fn heartbeat_if_due(&mut self, now_ns: i64) {
        UdpRig::heartbeat_if_due(self, now_ns);
    }

    fn last_truth(&self) -> Option<RigTruth> {
        UdpRig::last_truth(self)
    }

    fn peer_closed(&self) -> bool {
        self.peer_bye().is_some()
    }

    fn stats(&self) -> &LinkStats {
        UdpRig::stats(self)
    }

    fn rtt(&self) -> &Histogram {
        UdpRig::rtt(self)
    }

    fn last_rtt_ns(&self) -> Option<i64> {
        UdpRig::last_rtt_ns(self)
    }

    fn close(&mut self, reason: ByeReason, message: &str, timeout: f64) -> bool {
        UdpRig::close(self, reason, message, timeout)
    }
}
