//! # dss-rt — real-time tests against a rig over a network link
//!
//! The paper's tests ran on a dSPACE board at 1 kHz talking to the actuator's controller. This
//! crate does the same job on a Linux PC: it runs the substructured test in real time against a
//! rig reached over UDP, and stops it safely when anything goes wrong. The virtual rig of
//! `dss-rig` serves as the far end, in its own process, so the whole chain can be tested for real
//! over loopback.
//!
//! ```text
//!   dss run (controller PC)                                    dss rig serve (rig)
//!  ┌──────────────────────────────────────────┐   UDP    ┌──────────────────────────────┐
//!  │ loop thread (SCHED_FIFO, pinned)         │ Command  │ tick at t_k + φT:             │
//!  │  sleep to t_k, spin ── RealTimeClock     │ ───────► │  apply u[k] (or hold, flag)   │
//!  │  measurement k ── Safety                 │          │  VirtualRig::step             │
//!  │  Stepper (numerical + controller + check)│ ◄─────── │  faults ── FaultInjector      │
//!  │  send u[k] ── UdpRig ── Link             │ Measure- │  send measurement k+1         │
//!  │  row ──► rtrb ring ──► logger thread     │  ment    │ watchdog: ramp to rest        │
//!  │  wait for measurement k+1                │          └──────────────────────────────┘
//!  │ on stop: Ramp to the safe position       │
//!  └──────────────────────────────────────────┘
//! ```
//!
//! * [`protocol`]: the datagrams (`docs/protocol.md`): versioned header, named f64 channels agreed
//!   in a handshake, CRC-32; [`sequence`]: duplicates and reordering by sequence number;
//!   [`link`]: one end of the link with its acceptance rules and counters.
//! * [`udp_rig::UdpRig`]: the rig over the link, behind the [`dss_rig::Rig`] seam.
//! * [`links::LabLink`]: the controller's end of a lab link as the loop uses it, one file per
//!   protocol under [`links`] (dss's own: [`links::dss`]).
//! * [`server::RigServer`]: `dss rig serve`, the virtual rig stepping on its own clock, with
//!   [`faults`] injection (drop, delay, duplicate, reorder, corrupt, sensor NaN / stuck / spike,
//!   stop answering).
//! * [`clock::RealTimeClock`]: the [`dss::clock::Clock`] of real time (absolute deadlines, final
//!   spin); [`sched`]: real-time priority, CPU pinning, locked memory; [`histogram`]: lateness
//!   and round-trip quantiles.
//! * [`runner`]: `dss run` — the dry run, the loop on its own thread (a state machine: test,
//!   controlled stop, done), [`logger`] through a lock-free ring buffer (where a
//!   [`logger::RowObserver`] can watch every row), [`safety`] interlocks, the controlled stop
//!   ([`ramp`]), [`summary`].
//! * [`config`]: the `[realtime]`, `[safety]`, `[faults]` tables of a test description.
//!
//! A rig server and a controller's end of the link on one machine:
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use dss_rig::{Rig, RigSpec};
//! use dss_rt::{RigServer, ServerOptions, UdpRig, UdpRigOptions};
//!
//! let spec = RigSpec::enokida2016();
//! let mut server = RigServer::bind("127.0.0.1:0".parse()?, &spec, ServerOptions::default())?;
//! let addr = server.local_addr()?;
//! let stop = AtomicBool::new(false);
//! std::thread::scope(|s| -> Result<(), dss_rt::RtError> {
//!     let served = s.spawn(|| server.serve_session(&stop));
//!     let opts = UdpRigOptions { link_loss: 1000, ..UdpRigOptions::default() };
//!     let mut rig = UdpRig::connect(addr, opts)?;                       // Hello → Welcome
//!     assert_eq!(rig.welcome().measurements[..3], ["x_p_m", "f_p_N", "rig_status"]);
//!     assert_eq!(rig.ping(10, 0.1), 10);                                // heartbeats
//!     let m0 = rig.start()?;                                            // t = 0
//!     let mut m = m0;
//!     for _ in 0..200 {
//!         m = rig.step(0.002)?;   // u[k] out, the measurement of t_k+1 back, in real time
//!     }
//!     assert!((m.x_p - 0.002).abs() < 2e-4, "following the command: {}", m.x_p);
//!     rig.stop()?;                                                      // Bye → ByeAck
//!     let report = served.join().unwrap()?.unwrap();
//!     assert!(report.commands >= 200 && report.end.contains("bye"));
//!     Ok(())
//! })?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The sample itself is the offline engine's ([`dss::engine::Stepper`]): a real-time test and
//! `dss simulate` run the same numerical substructure, controller and divergence checks, and over
//! a clean link they produce the same record.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), *Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744, 012039
//! (the rig and its 1 kHz dSPACE loop: §2.2).

// `!(x > 0.0)` is how this crate rejects NaN together with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod clock;
pub mod config;
pub mod console;
mod error;
pub mod faults;
pub mod fuzzing;
pub mod histogram;
pub mod interrupt;
pub mod link;
pub mod links;
pub mod logger;
pub mod openfresco;
pub mod peer_clock;
mod preflight;
pub mod protocol;
pub mod ramp;
pub mod raw;
pub mod raw_server;
pub mod runner;
pub mod rx_time;
pub mod safety;
pub mod sched;
pub mod sequence;
pub mod server;
pub mod summary;
pub mod udp_rig;

pub use clock::RealTimeClock;
pub use config::{RtSettings, load};
pub use error::RtError;
pub use runner::{RunOptions, RunReport, parse_rig_url, run, run_observed};
pub use server::{RigServer, ServerOptions, SessionReport};
pub use summary::{RtSummary, RunMode};
pub use udp_rig::{Missing, UdpRig, UdpRigOptions};
