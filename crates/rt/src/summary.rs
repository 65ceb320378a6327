//! `summary.json` of a real-time test: what ran (`mode`: the test or only its dry run), the test's
//! outcome ([`dss::Outcome`], the vocabulary of `dss simulate`; `null` for a dry run, which is not
//! a test), the dry run's checks, the loop's timing, the link's statistics, the controlled stop,
//! the log, and the same evaluation criteria as `dss simulate` ([`dss::Summary`]).

use serde::Serialize;

use crate::histogram::Quantiles;
use crate::link::LinkStats;
use crate::peer_clock::PeerClock;
use crate::sched::ThreadReport;

/// What a run of `dss run` was.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunMode {
    /// Only the dry run (`--dry-run`, or its checks failed and the test did not start).
    DryRun,
    /// The test itself (after a dry run that passed).
    Test,
}

/// One check of the dry run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What was checked.
    pub name: String,
    /// Passed.
    pub ok: bool,
    /// What was found.
    pub detail: String,
}

/// The dry run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DryRun {
    /// Every check passed.
    pub passed: bool,
    /// The checks, in order.
    pub checks: Vec<Check>,
}

impl DryRun {
    /// Why it failed (the failed checks), or `None` when it passed.
    pub fn failure(&self) -> Option<String> {
        let failed: Vec<String> = self
            .checks
            .iter()
            .filter(|c| !c.ok)
            .map(|c| format!("{}: {}", c.name, c.detail))
            .collect();
        (!failed.is_empty()).then(|| format!("dry-run checks failed: {}", failed.join("; ")))
    }
}

/// The rig as the handshake described it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct RigSummary {
    /// Its address.
    pub address: String,
    /// Session id (hex).
    pub session: String,
    /// Its description.
    pub description: String,
    /// When it applies a command (fraction of T after the sample instant).
    pub tick_phase: f64,
    /// Its stroke (± m).
    pub stroke_m: f64,
    /// Its force rating (± N).
    pub force_N: f64,
    /// Its watchdog (samples).
    pub watchdog_samples: u32,
    /// Measurement channels, in payload order.
    pub channels: Vec<String>,
    /// Measurement at rest (one per channel): the initial offsets.
    pub rest: Vec<f64>,
}

/// Loop timing.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Samples run (test and controlled stop).
    pub samples: u64,
    /// Samples of the test itself.
    pub test_samples: u64,
    /// Time from each deadline to the moment the loop proceeded (s).
    pub lateness_s: Quantiles,
    /// The lateness histogram: (upper edge of the bin in s, samples) for every non-empty bin
    /// (bins 1/32 of an octave wide: within 3.1 %).
    pub lateness_histogram: Vec<(f64, u32)>,
    /// How late the sleep before each deadline returned, against deadline − spin (s).
    pub sleep_latency_s: Quantiles,
    /// Time from each deadline to the command's departure (s).
    pub compute_s: Quantiles,
    /// The deadline of a command: it must leave within this of its sample instant (tick_phase·T, s).
    pub deadline_budget_s: f64,
    /// Samples whose command left after the budget (or was not computed in time).
    pub missed_deadlines: u64,
    /// Samples the loop reached more than one sample time late.
    pub overruns: u64,
    /// Measurements the rig flagged DEADLINE_MISS (it had to hold a command).
    pub rig_deadline_misses: u64,
    /// Busy-wait before each deadline (s).
    pub spin_s: f64,
    /// Scheduling granted to the loop thread.
    pub thread: ThreadReport,
    /// Wall time of the loop (s).
    pub wall_time_s: f64,
    /// Allocations on the loop thread during the test samples, when a probe was given.
    pub allocations_in_loop: Option<u64>,
}

/// The link.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LinkSummary {
    /// Counters of the controller's end.
    pub stats: LinkStats,
    /// Heartbeat round trips (dry run and test) (s).
    pub rtt_s: Quantiles,
    /// The peer's own clock against dss's, for a peer that keeps one (the raw profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peer_clock: Option<PeerClock>,
}

/// The controlled stop.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StopReport {
    /// Command when the stop began (m).
    pub from_m: f64,
    /// Its rate then (m/s).
    pub from_velocity_m_s: f64,
    /// The safe position (m).
    pub to_m: f64,
    /// When the stop began (s of test time).
    pub started_at_s: f64,
    /// How long the ramp took (s).
    pub ramp_s: f64,
    /// Largest command rate during the ramp (m/s).
    pub peak_velocity_m_s: f64,
    /// The command reached the safe position.
    pub reached: bool,
    /// The rig acknowledged the end of the session.
    pub rig_acknowledged: bool,
}

/// The log file.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LogSummary {
    /// Path.
    pub path: String,
    /// Rows written.
    pub rows: u64,
    /// Rows lost because the ring buffer was full.
    pub overflows: u64,
    /// Bytes written.
    pub bytes: u64,
    /// A write error, if any.
    pub error: Option<String>,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RtSummary {
    /// The test, or only its dry run.
    pub mode: RunMode,
    /// How the test ended (`null` for a dry run: see `dry_run`).
    pub outcome: Option<dss::Outcome>,
    /// The interlock that stopped it, by code (see `Interlock::code`).
    pub interlock: Option<String>,
    /// The rig.
    pub rig: RigSummary,
    /// The checks before the test.
    pub dry_run: DryRun,
    /// Loop timing (not for a dry run).
    pub timing: Option<Timing>,
    /// The link.
    pub link: LinkSummary,
    /// The controlled stop.
    pub stop: Option<StopReport>,
    /// The log.
    pub log: Option<LogSummary>,
    /// The evaluation criteria, as `dss simulate` reports them.
    pub evaluation: Option<dss::Summary>,
    /// Warnings (scheduling, link).
    pub warnings: Vec<String>,
}
