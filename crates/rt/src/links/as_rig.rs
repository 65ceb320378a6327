//! Any [`LabLink`] as a [`dss_rig::Rig`]: one sample per [`Rig::step`], paced by the peer's
//! clock — used where something other than the real-time loop drives a rig through a lab link
//! (the OpenFresco site driving a real rig: `dss rig serve --protocol openfresco --rig URL`).
//!
//! [`Rig::step`]`(u)` sends command k, keeps the session alive and waits for the measurement of
//! t_{k+1} until the link's deadline for it; a missed one is the link's stand-in (flagged
//! `LINK_FAULT`), and after `link_loss` consecutive misses the step fails with
//! [`RigError::Timeout`] — as the real-time loop treats a lost link. A caller slower than the
//! peer's clock sees its commands arrive late at the peer (the peer holds the last one) and
//! the measurements served from the link's ring while they are still there.

use dss_rig::{Measurement, Rig, RigError, RigTruth};

use super::LabLink;
use crate::clock::now_ns;
use crate::protocol::ByeReason;
use dss::outcome::Outcome;

/// The Bye's text when a rig over a link is stopped without an outcome.
pub(crate) const NO_OUTCOME: &str = "the controller stopped without saying how the test ended";

/// A lab link driven one sample at a time.
pub struct LinkRig {
    link: Box<dyn LabLink>,
    link_loss: u32,
    next: u64,
    missed: u64,
    /// How the test ended, told to the peer by [`Rig::stop`] ([`end_with`](Self::end_with)).
    outcome: Option<Outcome>,
}

impl LinkRig {
    /// Drive `link`; `link_loss` consecutive missed measurements fail a step (`safety.link_loss`).
    pub fn new(link: Box<dyn LabLink>, link_loss: u32) -> Self {
        Self {
            link,
            link_loss: link_loss.max(1),
            next: 0,
            missed: 0,
            outcome: None,
        }
    }

    /// The link (its counters, round trips, summary).
    pub fn link(&self) -> &dyn LabLink {
        self.link.as_ref()
    }

    /// Say how the test ended before [`Rig::stop`]: the peer is told this typed outcome in
    /// the session's Bye. Without it `stop` tells none (a Bye of the `shutdown` reason, which
    /// the peer does not read as a completed test).
    pub fn end_with(&mut self, outcome: Outcome) {
        self.outcome = Some(outcome);
    }

    /// Measurements that did not arrive in time (stood in for).
    pub fn missed(&self) -> u64 {
        self.missed
    }
}

impl Rig for LinkRig {
    fn sample_time(&self) -> f64 {
        self.link.sample_time()
    }

    fn start(&mut self) -> Result<Measurement, RigError> {
        let m = self.link.start()?;
        self.next = 0;
        self.missed = 0;
        Ok(m)
    }

    fn step(&mut self, u: f64) -> Result<Measurement, RigError> {
        if self.link.peer_closed() {
            return Err(RigError::Link("the rig ended the session".into()));
        }
        let k = self.next;
        self.link.send_command(k, u)?;
        self.link.heartbeat_if_due(now_ns());
        let r = self
            .link
            .wait_measurement(k + 1, self.link.receive_deadline_ns(k + 1));
        self.next = k + 1;
        if !r.fresh {
            self.missed += 1;
        }
        if r.consecutive_missed >= self.link_loss {
            return Err(RigError::Timeout {
                waited: f64::from(r.consecutive_missed) * self.link.sample_time(),
            });
        }
        Ok(r.measurement)
    }

    fn stop(&mut self) -> Result<(), RigError> {
        match self.outcome.take() {
            Some(o) => self.link.end(&o, 0.5),
            None => self.link.close(ByeReason::Shutdown, NO_OUTCOME, 0.5),
        };
        Ok(())
    }

    fn truth(&self) -> Option<RigTruth> {
        self.link.last_truth()
    }
}
