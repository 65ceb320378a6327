//! `dss rig serve --protocol openfresco`: the description's rig as the experimental site of
//! OpenSees's `genericClient` element (OpenFresco's remote-test messages over TCP, or over UDP
//! with `--transport udp` for `genericClient … -udp`: [`transport`]).
//!
//! What OpenSees sends, as its `GenericClient` and `TCP_Socket`/`UDP_Socket` do it (native byte
//! order: little endian on the x86 and ARM machines OpenSees runs on; no header; over UDP one
//! datagram per message after a one-byte handshake, see [`transport`]):
//!
//! 1. On connecting, the **sizes**: 11 `int32` — the sizes of the control (trial) displacement,
//!    velocity, acceleration, force and time, then of the data-acquisition displacement, velocity,
//!    acceleration, force and time, then `dataSize`. The element sends `[n, n, n, 0, 1, 0, 0, 0,
//!    n, 0, dataSize]` for `n` basic degrees of freedom with `dataSize ≥ max(1 + 3n + 1, n²)`
//!    (256 by default in openseespy).
//! 2. Then messages of `dataSize` `float64`, the first an **action code**:
//!    `3` setTrialResponse (then the trial displacement, velocity, acceleration, time; no
//!    answer), `5` commitState (no answer), `10` getForce (answered: `dataSize` values, the
//!    measured forces first), `12`/`13` getInitialStiff/getTangentStiff (answered: the n×n
//!    matrix, column-major), `14` getDamp and `15` getMass (answered: zeros — the measured force
//!    contains the specimen's damping and inertia, as in a test), `6` getDaqResponse (answered:
//!    the forces), `99` DIE (the element is destroyed: the end of the analysis; no answer).
//!
//! The site serves one actuator (n = 1) and drives:
//! * **the ideal actuator** (`--ideal`): the specimen is exactly at the trial displacement,
//!   velocity and acceleration; the force is the specimen's `k·d + c·v + m·a` of `[rig]
//!   specimen` (a linear specimen) — OpenSees then solves the same equations as with the
//!   specimen in its own model, and the two responses agree to the solution's tolerance;
//! * **the rig** (default): each trial whose time has advanced drives the description's virtual
//!   rig (its actuator, delay and control-structure interaction) from the last trial to this one
//!   over the elapsed time at the rig's sample time (the trial interpolated linearly: the HS
//!   scheme, with the description's `[controller.hs]` compensation when one is set — polynomial
//!   extrapolation over the actuator's delay and the inverse first-order actuator, the same
//!   [`dss::controller::HybridSimulation`] as `dss run` —, see [`OpenFrescoSite::with_compensation`]),
//!   and the force is the rig's measurement at the end. A trial at
//!   the same time (an implicit integrator's iteration) cannot move a real rig back: the
//!   measurement stands (use an explicit integrator in OpenSees, as hybrid tests do).
//!
//! Refused without crashing, the session ended and the rig brought to rest (ramped to
//! `safety.safe_position`): an element with more than one degree of freedom at the site
//! (`genericClient … -dof 1 2`: its requests are answered with NaN forces until OpenSees ends
//! it, so that its analysis fails at once instead of waiting on a closed connection), other
//! sizes that are not one actuator's, a `dataSize` out of range, an
//! unknown action code, a non-finite trial, a connection that closes or falls silent for
//! `realtime.session_timeout` in the middle of a message, a datagram of the wrong length (UDP).
//!
//! # Reference
//! Schellenberg, A., Kim, H. K., Takahashi, Y., Fenves, G. L., Mahin, S. A. (2009),
//! *OpenFresco command language manual* (the `genericClient` element and the remote-test
//! actions); OpenSees, `SRC/element/generic/GenericClient.cpp`, `SRC/actor/channel/TCP_Socket.cpp`, `SRC/actor/channel/UDP_Socket.cpp`.

pub mod transport;

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pub use transport::TransportKind;
use transport::{Arrival, Listener, Transport};

use dss::controller::{Controller, ControllerInput, HsCompensation, HybridSimulation};
use dss::outcome::{AbortCause, DivergenceCause, Outcome, OutcomeKind};
use dss_rig::{Rig, RigError, RigSpec, VirtualRig};
use serde::Serialize;

use crate::RtError;
use crate::config::RtSettings;
use crate::console::rig::{RigPhase, RigSample, RigTap};
use crate::links::as_rig::LinkRig;
use crate::ramp::Ramp;
use crate::server::ServerOptions;

/// The action codes of OpenFresco's remote test (`RemoteTest_*` in OpenSees's `GenericClient.h`).
pub mod action {
    /// Trial response follows; no answer.
    pub const SET_TRIAL_RESPONSE: i64 = 3;
    /// Commit; no answer.
    pub const COMMIT_STATE: i64 = 5;
    /// Data-acquisition response (answered: the forces).
    pub const GET_DAQ_RESPONSE: i64 = 6;
    /// Measured forces (answered).
    pub const GET_FORCE: i64 = 10;
    /// Initial stiffness (answered).
    pub const GET_INITIAL_STIFF: i64 = 12;
    /// Tangent stiffness (answered).
    pub const GET_TANGENT_STIFF: i64 = 13;
    /// Damping matrix (answered).
    pub const GET_DAMP: i64 = 14;
    /// Mass matrix (answered).
    pub const GET_MASS: i64 = 15;
    /// The element is gone: end of the test; no answer.
    pub const DIE: i64 = 99;
}

/// The largest `dataSize` accepted (doubles per message).
pub const MAX_DATA_SIZE: i32 = 1 << 16;

/// What drives the specimen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Actuator {
    /// Exactly at the trial response: the linear specimen's force.
    Ideal,
    /// The description's virtual rig.
    Rig,
}

/// What one OpenSees session did.
#[derive(Clone, Debug, Default, Serialize)]
#[allow(non_snake_case)]
pub struct SiteReport {
    /// OpenSees's address.
    pub peer: String,
    /// `tcp` or `udp`.
    pub transport: String,
    /// The sizes it sent.
    pub sizes: Vec<i32>,
    /// Messages by kind.
    pub trials: u64,
    /// Force requests answered.
    pub forces: u64,
    /// Other requests answered (stiffness, damping, mass, daq).
    pub other: u64,
    /// Commits.
    pub commits: u64,
    /// Rig samples stepped.
    pub rig_samples: u64,
    /// The last trial time (s).
    pub last_time_s: f64,
    /// Largest |trial displacement| (m).
    pub peak_displacement_m: f64,
    /// Largest |force| returned (N).
    pub peak_force_N: f64,
    /// How it ended.
    pub end: String,
    /// How the hybrid test ended, typed (`null` when no test ran: the session was refused
    /// before the rig moved, or stopped before it answered): `completed` when OpenSees ended the
    /// element (DIE); `aborted` (`link`: OpenSees went away or sent what the site refuses;
    /// `rig-fault`/`link`: the rig failed; `interrupted`: the site was stopped); `diverged`
    /// (`non-finite`): a non-finite trial. `dss rig serve --once` exits with its status, and a
    /// real rig behind `--rig` is told it in the session's Bye.
    pub outcome: Option<Outcome>,
    /// It ended on a refused message or a broken connection.
    pub refused: bool,
    /// The link to the real rig (`--rig`), if the site drove one.
    pub rig_link: Option<RigLinkReport>,
}

/// What the link to a real rig did in one session.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RigLinkReport {
    /// The rig's address.
    pub address: String,
    /// `dss` or `raw`.
    pub protocol: String,
    /// Measurements that did not arrive in time (stood in for).
    pub missed: u64,
    /// Measurements that arrived after their sample (dropped).
    pub late: u64,
    /// Round trips measured (s).
    pub rtt: crate::histogram::Quantiles,
}

/// The rig a session drives.
enum SiteRig {
    Virtual(Box<VirtualRig>),
    Linked(LinkRig),
}

impl SiteRig {
    fn rig(&mut self) -> &mut dyn Rig {
        match self {
            Self::Virtual(r) => r.as_mut(),
            Self::Linked(r) => r,
        }
    }

    fn report(&self) -> Option<RigLinkReport> {
        let Self::Linked(r) = self else { return None };
        let l = r.link();
        Some(RigLinkReport {
            address: l.rig_summary().address,
            protocol: l.protocol().to_string(),
            missed: r.missed(),
            late: l.stats().late,
            rtt: l.rtt().quantiles(),
        })
    }
}

/// The experimental site.
pub struct OpenFrescoSite {
    listener: Listener,
    kind: TransportKind,
    /// A real rig behind a lab link (its address, and the description's link settings).
    remote: Option<(SocketAddr, RtSettings)>,
    spec: RigSpec,
    opts: ServerOptions,
    actuator: Actuator,
    /// The HS compensation of the command into the rig (`[controller.hs]`; none by default).
    hs: HsCompensation,
    /// The console's end, when `dss rig serve --console` shows the rig's side.
    tap: Option<RigTap>,
}

/// Why the handshake refused the element, and the `dataSize` of the messages that will follow
/// when the element is one OpenSees has built (it is then answered until it ends).
struct Refusal {
    why: String,
    data_size: Option<usize>,
}

/// One session's message buffers and the element's sizes.
struct Frame {
    sizes: Vec<i32>,
    msg: Vec<u8>,
    vals: Vec<f64>,
    out: Vec<u8>,
}

/// One session's state.
struct Site {
    rig: SiteRig,
    ts: f64,
    d: f64,
    v: f64,
    a: f64,
    t: f64,
    last_u: f64,
    prev_u: f64,
    force: f64,
    /// The last measured displacement (m).
    x_p: f64,
    /// The command's HS compensation, stepped once per rig sample (allocation-free).
    hs: HybridSimulation,
    /// The console's end for the session (the site's, given back at its end).
    tap: Option<RigTap>,
    /// Rig samples stepped, for the console's time axis.
    samples: u64,
    /// The rig's measurement when it started, shown on the console when the session begins.
    start: dss_rig::Measurement,
}

impl Site {
    /// One rig step on the console, if there is one (allocation-free, lock-free).
    fn show(&mut self, phase: RigPhase, m: &dss_rig::Measurement) {
        let t_s = self.samples as f64 * self.ts;
        crate::console::rig::offer(
            &mut self.tap,
            &RigSample {
                phase,
                t_s,
                u_m: self.last_u,
                x_p_m: m.x_p,
                f_p_N: m.f_p,
                status: m.status.0,
                lateness_s: f64::NAN,
                ..RigSample::default()
            },
        );
    }
}

impl OpenFrescoSite {
    /// Listen on `addr` (TCP or UDP, as `kind`) for OpenSees's `genericClient` elements.
    ///
    /// # Errors
    /// The rig cannot be built; the ideal actuator needs a linear specimen; the port cannot be
    /// bound.
    pub fn bind(
        addr: SocketAddr,
        kind: TransportKind,
        spec: &RigSpec,
        opts: ServerOptions,
        actuator: Actuator,
    ) -> Result<Self, RtError> {
        VirtualRig::new(spec)?;
        if actuator == Actuator::Ideal && spec.specimen.stiffness.is_none() {
            return Err(RtError::config(
                "[rig]",
                "rig.specimen.stiffness",
                "the ideal actuator of the OpenFresco site needs a linear specimen (stiffness)",
            ));
        }
        let listener = Listener::bind(addr, kind)?;
        Ok(Self {
            listener,
            kind,
            remote: None,
            spec: spec.clone(),
            opts,
            actuator,
            hs: HsCompensation::default(),
            tap: None,
        })
    }

    /// Compensate the command into the rig as `dss run`'s HS does (`[controller.hs]`: polynomial
    /// extrapolation of order `order` over `horizon`, usually the actuator's delay, and the
    /// inverse first-order actuator `u = x̂ + ẋ̂/a`), from the trial displacements and velocities
    /// interpolated at the rig's T. The default (none) sends the interpolated trial itself.
    ///
    /// # Errors
    /// The settings are out of range (the key is named).
    pub fn with_compensation(mut self, hs: HsCompensation) -> Result<Self, RtError> {
        HybridSimulation::new(hs, self.spec.sample_time)
            .map_err(|e| RtError::config("[controller.hs]", "controller.hs", e.to_string()))?;
        self.hs = hs;
        Ok(self)
    }

    /// Show every rig step on a rig console ([`crate::console::rig`]): one allocation-free push
    /// per step into its preallocated ring.
    pub fn set_console(&mut self, tap: RigTap) {
        self.tap = Some(tap);
    }

    /// Drive the rig at `peer` through the lab link of `settings` (`[link]`: dss's protocol,
    /// or the raw profile) instead of the virtual rig — a session of the link per OpenSees
    /// session, paced by the rig's clock (one sample of T per command; OpenSees must keep up
    /// with real time, or commands arrive late and measurements are stood in for, and after
    /// `safety.link_loss` missed ones the session ends as a rig fault).
    pub fn with_rig_link(mut self, peer: SocketAddr, settings: RtSettings) -> Self {
        self.remote = Some((peer, settings));
        self
    }

    /// The address bound.
    pub fn local_addr(&self) -> Result<SocketAddr, RtError> {
        self.listener.local_addr()
    }

    /// What it serves, in one line.
    pub fn description(&self) -> String {
        let s = &self.spec.specimen;
        format!(
            "OpenFresco experimental site (genericClient over {}), {}: specimen m = {} kg, c = {} N·s/m, k = {}",
            self.kind.name().to_uppercase(),
            match self.actuator {
                Actuator::Ideal => "ideal actuator".to_string(),
                Actuator::Rig => match &self.remote {
                    None => format!(
                        "the virtual rig at T = {} s ({})",
                        self.spec.sample_time,
                        self.hs_name()
                    ),
                    Some((peer, st)) => format!(
                        "the rig at udp://{peer} through the {} link ({})",
                        match st.link.protocol {
                            crate::raw::Protocol::Dss => "dss",
                            crate::raw::Protocol::Raw => "raw",
                        },
                        self.hs_name()
                    ),
                },
            },
            s.mass,
            s.damping,
            s.stiffness
                .map_or("hysteretic".to_string(), |k| format!("{k} N/m")),
        )
    }

    /// The scheme and its compensation, in words.
    fn hs_name(&self) -> String {
        let h = &self.hs;
        let mut parts = Vec::new();
        if h.order > 0 {
            parts.push(format!(
                "extrapolation of order {} over {} ms",
                h.order,
                1e3 * h.horizon
            ));
        }
        if let Some(a) = h.inverse_actuator {
            parts.push(format!("inverse actuator a = {a} 1/s"));
        }
        if parts.is_empty() {
            "HS, no compensation".to_string()
        } else {
            format!("HS, {}", parts.join(", "))
        }
    }

    /// Serve sessions until `stop` is set; `sessions` = how many (None: forever).
    ///
    /// # Errors
    /// The listener fails.
    pub fn serve(
        &mut self,
        stop: &AtomicBool,
        sessions: Option<usize>,
        on_session: &mut dyn FnMut(&SiteReport),
    ) -> Result<usize, RtError> {
        crate::server::serve_sessions(stop, sessions, |stop| self.serve_session(stop), on_session)
    }

    /// Wait for OpenSees to connect and serve it to the end; `None` if `stop` came first.
    ///
    /// # Errors
    /// The listener fails, or the rig cannot be built.
    pub fn serve_session(&mut self, stop: &AtomicBool) -> Result<Option<SiteReport>, RtError> {
        let (stream, peer) = match self.listener.accept(stop)? {
            None => return Ok(None),
            Some(Arrival::Session(t, peer)) => (t, peer),
            Some(Arrival::Refused(peer, why)) => {
                return Ok(Some(SiteReport {
                    peer: peer.to_string(),
                    transport: self.kind.name().into(),
                    end: format!("{why}; the rig did not move"),
                    refused: true,
                    ..SiteReport::default()
                }));
            }
        };
        let mut report = SiteReport {
            peer: peer.to_string(),
            transport: self.kind.name().into(),
            ..SiteReport::default()
        };
        let mut s = stream;
        let timeout = Duration::from_secs_f64(self.opts.session_timeout.max(0.01));
        report.end = match self.handshake(s.as_mut(), timeout, stop) {
            Err(Refusal { why, data_size }) => {
                report.refused = true;
                match data_size {
                    // OpenSees's element is built and will ask for forces: it is told NaN, so
                    // that its analysis fails and it ends instead of waiting for ever.
                    Some(n) => {
                        let (mut msg, mut out) = (vec![0u8; 8 * n], vec![0u8; 8 * n]);
                        let told = tell_stopped(s.as_mut(), &mut msg, &mut out);
                        format!("{why}; the rig did not move; {told}")
                    }
                    None => {
                        s.close();
                        format!("{why}; the rig did not move")
                    }
                }
            }
            Ok(mut frame) => {
                report.sizes.clone_from(&frame.sizes);
                match self.new_site(stop) {
                    Ok(Some(mut site)) => {
                        site.tap = self.tap.take();
                        let m0 = site.start;
                        site.show(RigPhase::Session, &m0);
                        let (kind, end) =
                            self.exchange(s.as_mut(), &mut frame, &mut site, &mut report, stop);
                        let end = self.to_rest(&mut site, &end);
                        let outcome = match kind {
                            OutcomeKind::Completed => Outcome::completed(site.t),
                            k => Outcome::stopped(k, site.t, end.clone()),
                        };
                        if let SiteRig::Linked(r) = &mut site.rig {
                            r.end_with(outcome.clone());
                        }
                        let _ = site.rig.rig().stop();
                        report.outcome = Some(outcome);
                        report.rig_link = site.rig.report();
                        self.tap = site.tap.take();
                        end
                    }
                    Ok(None) => aborted_before_start(
                        s.as_mut(),
                        &mut frame,
                        &mut report,
                        AbortCause::Interrupted,
                        "stopped (Ctrl-C) before the rig answered",
                    ),
                    Err(e) => {
                        report.refused = true;
                        aborted_before_start(
                            s.as_mut(),
                            &mut frame,
                            &mut report,
                            AbortCause::StartFailed,
                            &format!("the rig could not be started: {e}"),
                        )
                    }
                }
            }
        };
        Ok(Some(report))
    }

    /// The rig of one session, started: the virtual rig, or the rig at the end of a lab link
    /// ([`with_rig_link`](Self::with_rig_link)); `None` if `stop` came while it was awaited.
    fn new_site(&self, stop: &AtomicBool) -> Result<Option<Site>, RtError> {
        let (mut rig, ts) = match &self.remote {
            None => (
                SiteRig::Virtual(Box::new(VirtualRig::new(&self.spec)?)),
                self.spec.sample_time,
            ),
            Some((peer, settings)) => {
                let ts = self.spec.sample_time;
                let Some(link) = crate::links::connect_until(*peer, settings, ts, stop)? else {
                    return Ok(None);
                };
                let ts = link.sample_time();
                (
                    SiteRig::Linked(LinkRig::new(link, settings.safety.link_loss)),
                    ts,
                )
            }
        };
        let m0 = rig.rig().start()?;
        let hs = HybridSimulation::new(self.hs, ts)
            .map_err(|e| RtError::config("[controller.hs]", "controller.hs", e.to_string()))?;
        let site = Site {
            rig,
            ts,
            d: 0.0,
            v: 0.0,
            a: 0.0,
            t: 0.0,
            last_u: 0.0,
            prev_u: 0.0,
            force: m0.f_p,
            x_p: m0.x_p,
            hs,
            tap: None,
            samples: 0,
            start: m0,
        };
        Ok(Some(site))
    }

    /// The element's sizes: one actuator's, and a `dataSize` in range; the message buffers.
    fn handshake(
        &self,
        s: &mut dyn Transport,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<Frame, Refusal> {
        let mut head = [0u8; 44];
        s.recv(&mut head, timeout, stop).map_err(|e| Refusal {
            why: format!("no sizes from OpenSees: {e}"),
            data_size: None,
        })?;
        let sizes: Vec<i32> = head
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let n = sizes[0];
        let data_size = sizes[10];
        let in_range = (1..=MAX_DATA_SIZE)
            .contains(&data_size)
            .then_some(data_size as usize);
        if n > 1 && sizes[8] == n && sizes[1..3].iter().all(|&x| x == 0 || x == n) {
            // genericClient … -dof 1 2 (…): a trial vector of n > 1 values.
            return Err(Refusal {
                why: format!(
                    "refused: the element has {n} degrees of freedom at the site (genericClient -dof with {n} DOFs; sizes {sizes:?}), the site drives one actuator: use one genericClient element with one -dof per actuator"
                ),
                data_size: in_range,
            });
        }
        if n != 1
            || sizes[8] != 1
            || sizes[1..4]
                .iter()
                .chain(&sizes[5..8])
                .any(|&x| x != 0 && x != 1)
        {
            return Err(Refusal {
                why: format!(
                    "refused: the site has one actuator, the element asked for sizes {sizes:?}"
                ),
                data_size: None,
            });
        }
        let need = 1 + sizes[..5].iter().sum::<i32>();
        if !(need..=MAX_DATA_SIZE).contains(&data_size) {
            return Err(Refusal {
                why: format!("refused: dataSize {data_size} (expected {need} to {MAX_DATA_SIZE})"),
                data_size: None,
            });
        }
        let len = data_size as usize;
        Ok(Frame {
            sizes,
            msg: vec![0u8; 8 * len],
            vals: vec![0.0f64; len],
            out: vec![0u8; 8 * len],
        })
    }

    /// OpenSees's messages answered until the end of the session; how it ended (the kind of
    /// outcome, and in words).
    fn exchange(
        &self,
        s: &mut dyn Transport,
        frame: &mut Frame,
        site: &mut Site,
        report: &mut SiteReport,
        stop: &AtomicBool,
    ) -> (OutcomeKind, String) {
        let timeout = Duration::from_secs_f64(self.opts.session_timeout.max(0.01));
        let link = OutcomeKind::Aborted(AbortCause::Link);
        let refuse = |why: String, report: &mut SiteReport| {
            report.refused = true;
            (link, why)
        };
        let Frame {
            sizes,
            msg,
            vals,
            out,
        } = frame;
        let (iv, ia, it) = (
            1 + sizes[0] as usize,
            1 + (sizes[0] + sizes[1]) as usize,
            1 + (sizes[0] + sizes[1] + sizes[2] + sizes[3]) as usize,
        );
        loop {
            match s.recv(msg, timeout, stop) {
                Ok(()) => {}
                Err(e) if stop.load(Ordering::Relaxed) => {
                    let told = tell_stopped(s, msg, out);
                    return (
                        OutcomeKind::Aborted(AbortCause::Interrupted),
                        format!("{e}; {told}"),
                    );
                }
                Err(e) => return refuse(format!("OpenSees went away: {e}"), report),
            }
            for (v, c) in vals.iter_mut().zip(msg.chunks_exact(8)) {
                *v = f64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
            }
            let code = vals[0];
            let answer = match code as i64 {
                _ if code.fract() != 0.0 || !code.is_finite() => {
                    return refuse(format!("refused: action code {code}"), report);
                }
                action::SET_TRIAL_RESPONSE => {
                    let d = vals[1];
                    let v = if sizes[1] == 1 { vals[iv] } else { 0.0 };
                    let a = if sizes[2] == 1 { vals[ia] } else { 0.0 };
                    let t = if sizes[4] == 1 { vals[it] } else { site.t };
                    if !(d.is_finite() && v.is_finite() && a.is_finite() && t.is_finite()) {
                        let (_, why) = refuse(
                            format!("refused: a non-finite trial {d}, {v}, {a} at {t} s"),
                            report,
                        );
                        return (OutcomeKind::Diverged(DivergenceCause::NonFinite), why);
                    }
                    report.trials += 1;
                    report.peak_displacement_m = report.peak_displacement_m.max(d.abs());
                    if let Err(e) = self.trial(site, d, v, a, t, report) {
                        // OpenSees would wait for ever for its next answer: told, as on Ctrl-C.
                        let told = tell_stopped(s, msg, out);
                        let kind = match e {
                            RigError::Link(_) | RigError::Timeout { .. } => link,
                            _ => OutcomeKind::Aborted(AbortCause::RigFault),
                        };
                        let (_, why) = refuse(format!("rig fault: {e}; {told}"), report);
                        return (kind, why);
                    }
                    None
                }
                action::COMMIT_STATE => {
                    report.commits += 1;
                    None
                }
                action::GET_FORCE | action::GET_DAQ_RESPONSE => {
                    if code as i64 == action::GET_FORCE {
                        report.forces += 1;
                    } else {
                        report.other += 1;
                    }
                    report.peak_force_N = report.peak_force_N.max(site.force.abs());
                    Some(site.force)
                }
                action::GET_INITIAL_STIFF | action::GET_TANGENT_STIFF => {
                    report.other += 1;
                    Some(self.stiffness())
                }
                action::GET_DAMP | action::GET_MASS => {
                    report.other += 1;
                    Some(0.0)
                }
                action::DIE => {
                    return (
                        OutcomeKind::Completed,
                        "OpenSees ended the test (DIE)".to_string(),
                    );
                }
                other => return refuse(format!("refused: unknown action code {other}"), report),
            };
            if let Some(first) = answer {
                out.fill(0);
                out[..8].copy_from_slice(&first.to_le_bytes());
                if let Err(e) = s.send(out) {
                    return refuse(format!("OpenSees went away: {e}"), report);
                }
            }
        }
    }

    fn stiffness(&self) -> f64 {
        let s = &self.spec.specimen;
        s.stiffness.unwrap_or_else(|| {
            s.hysteresis
                .as_ref()
                .map_or(0.0, dss_structure::HysteresisSpec::initial_stiffness)
        })
    }

    /// A trial response: the specimen driven to it; `site.force` is what it measures.
    fn trial(
        &self,
        site: &mut Site,
        d: f64,
        v: f64,
        a: f64,
        t: f64,
        report: &mut SiteReport,
    ) -> Result<(), dss_rig::RigError> {
        match self.actuator {
            Actuator::Ideal => {
                let s = &self.spec.specimen;
                site.force = s.stiffness.unwrap_or(0.0) * d + s.damping * v + s.mass * a;
                // No rig steps: the specimen is at the trial, which the console shows as the
                // command and the measurement, one sample per trial, timed by the trial's time
                // (OpenSees sends it; where it does not move on, one sample time further).
                let steps = ((t - site.t) / site.ts).round();
                site.samples += if steps >= 1.0 {
                    steps.min(1e6) as u64
                } else {
                    1
                };
                site.prev_u = site.last_u;
                site.last_u = d;
                let m = dss_rig::Measurement {
                    x_p: d,
                    f_p: site.force,
                    status: site.start.status,
                };
                site.show(RigPhase::Test, &m);
            }
            Actuator::Rig => {
                let steps = ((t - site.t) / site.ts).round();
                if steps >= 1.0 {
                    let steps = steps.min(1e6) as u64;
                    for i in 1..=steps {
                        let r = i as f64 / steps as f64;
                        let input = ControllerInput {
                            t: site.t + r * (t - site.t),
                            ground_acc: 0.0,
                            x_n: site.d + (d - site.d) * r,
                            v_n: site.v + (v - site.v) * r,
                            a_n: site.a + (a - site.a) * r,
                            x_p: site.x_p,
                            f_p: site.force,
                        };
                        let u = site.hs.step(&input).u;
                        let m = site.rig.rig().step(u)?;
                        site.x_p = m.x_p;
                        site.prev_u = site.last_u;
                        site.last_u = u;
                        site.force = m.f_p;
                        report.rig_samples += 1;
                        site.samples += 1;
                        site.show(RigPhase::Test, &m);
                    }
                }
            }
        }
        site.d = d;
        site.v = v;
        site.a = a;
        site.t = site.t.max(t);
        report.last_time_s = site.t;
        Ok(())
    }

    /// Ramp the rig to the safe position; `end` with where it came to rest.
    fn to_rest(&self, site: &mut Site, end: &str) -> String {
        if self.actuator == Actuator::Ideal {
            return format!("{end}; ideal actuator at rest");
        }
        let o = &self.opts;
        let v0 = (site.last_u - site.prev_u) / site.ts;
        let mut ramp = Ramp::new(
            site.last_u,
            v0,
            o.safe_position,
            o.ramp_velocity,
            o.ramp_acceleration,
            site.ts,
        );
        let bound = Ramp::bound_samples(
            site.last_u,
            v0,
            o.safe_position,
            o.ramp_velocity,
            o.ramp_acceleration,
            site.ts,
        );
        for _ in 0..=bound {
            let u = ramp.step();
            let Ok(m) = site.rig.rig().step(u) else {
                break;
            };
            site.last_u = u;
            site.samples += 1;
            site.show(RigPhase::ToRest, &m);
            if ramp.done() {
                break;
            }
        }
        format!("{end}; rig ramped to rest at {:.4} m", site.last_u)
    }
}

/// The site could not start its rig (`cause`, `why`): OpenSees is told so ([`tell_stopped`]) and
/// the session's outcome is an abort at 0 s; the session's end.
fn aborted_before_start(
    s: &mut dyn Transport,
    frame: &mut Frame,
    report: &mut SiteReport,
    cause: AbortCause,
    why: &str,
) -> String {
    let told = tell_stopped(s, &mut frame.msg, &mut frame.out);
    let end = format!("{why}; {told}");
    report.outcome = Some(Outcome::stopped(
        OutcomeKind::Aborted(cause),
        0.0,
        end.clone(),
    ));
    end
}

/// The site stops (Ctrl-C) while OpenSees is in its analysis: OpenSees would wait for its next
/// answer for ever on a closed connection, so its requests are answered with NaN forces for up
/// to two seconds — until it ends the element (DIE) — and then the connection is closed.
fn tell_stopped(s: &mut dyn Transport, msg: &mut [u8], out: &mut [u8]) -> String {
    let never = AtomicBool::new(false);
    let until = std::time::Instant::now() + Duration::from_secs(2);
    let mut told = 0;
    while std::time::Instant::now() < until {
        if s.recv(msg, Duration::from_millis(500), &never).is_err() {
            break;
        }
        let code = f64::from_le_bytes(msg[..8].try_into().unwrap_or([0; 8]));
        match code as i64 {
            action::DIE => {
                return format!(
                    "OpenSees was answered with NaN forces {told} times and ended (DIE)"
                );
            }
            action::GET_DAQ_RESPONSE | action::GET_FORCE..=action::GET_MASS => {
                for c in out.chunks_exact_mut(8) {
                    c.copy_from_slice(&f64::NAN.to_le_bytes());
                }
                if s.send(out).is_err() {
                    break;
                }
                told += 1;
            }
            _ => {}
        }
    }
    s.close();
    format!("OpenSees was answered with NaN forces {told} times; connection closed")
}
