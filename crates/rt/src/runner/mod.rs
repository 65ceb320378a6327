//! The real-time test: `dss run CONFIG --rig udp://HOST:PORT`.
//!
//! 1. **Preparation** (before anything is timed): the ground motion at the controller rate, the
//!    design, the controller and the numerical substructure, exactly as `dss simulate` builds them
//!    (`dss::simulation`).
//! 2. **Dry run** (always; `--dry-run` stops after it): the output directory's room for the whole
//!    log (created, written to, enough free space; for a test the log's space reserved); an
//!    offline rehearsal on the description's virtual rig, its peaks against `[safety]`; this
//!    machine's wake-up lateness, measured as the loop will wait ([`crate::clock::probe`]); the
//!    session with the rig (handshake, channel map); the link's round trip (heartbeats); the
//!    initial offsets (the rig's measurement at rest); the limits (ours within the rig's); the
//!    scheduling the system grants. A failed check refuses the test. Ctrl-C ends the dry run at once, before
//!    the rig is started.
//! 3. **The loop**, on its own thread with real-time priority and pinned where permitted. Per
//!    sample k: sleep to the absolute deadline t_k with a final spin ([`crate::RealTimeClock`]); the
//!    measurement of t_k (received during the previous sample) through the safety checks; the
//!    sample itself — the engine's [`dss::engine::Stepper`], the same code as `engine::run` — and the command's
//!    checks; send u\[k\]; push the row (every channel, the loop's timing, the link's counters)
//!    into the lock-free ring to the logging thread; advance the numerical substructure; wait for
//!    the measurement of t_{k+1} until t_{k+1} − `receive_guard`. Nothing allocates or locks.
//! 4. **Controlled stop** — at the end of the test, or at once on an interlock, a divergence, a
//!    lost link, a sensor fault, the rig's interlock, a log that cannot be written or Ctrl-C: the
//!    command ramps from where it was to `safety.safe_position` with limited velocity and
//!    acceleration ([`crate::ramp::Ramp`]) and is held there for `safety.settle`; then the session is closed.
//!    The samples of the stop are logged (phase 1).
//! 5. **Results**: the log is drained, flushed and fsynced (after a failed write: cut back to its
//!    last complete row, see [`crate::logger`]); `summary.json` (or, when the directory cannot take
//!    it, a fallback file in the temporary directory: [`RunReport::summary_fallback`]) gets the
//!    outcome (kind, time, reason), the timing (lateness quantiles, missed deadlines), the link's
//!    statistics and the same evaluation as `dss simulate` (`dss::simulation::summarise` on the
//!    test phase).
//!
//! Outcomes, in the vocabulary of `dss simulate` ([`dss::outcome`]): *completed*; *diverged* or
//! *tracking lost* (the engine's checks: non-finite values, `[limits]`, the monitor); *rig limit*
//! (the rig reported its stroke or force limit); *sensor fault* (a clipped, non-finite, stuck or
//! spiking reading); *aborted* (an interlock of `[safety]`, the rig's interlock, the link, lost
//! real time, a log that cannot be written, Ctrl-C — also during the dry run, before the rig is
//! started). A dry run has no outcome: `summary.json` says `mode = "dry-run"` and the checks.
//!
//! In parts: the model (`Model` here), the dry run (`dry_run.rs`), the log and the summary
//! ([`log`]), the loop's and the logger's threads (`threads.rs`), the loop as a state machine
//! (`state.rs`: test → controlled stop → done), how it ended (`outcome.rs`), the results
//! (`results.rs`); the rig is reached through [`crate::links::LabLink`], whichever protocol it
//! speaks (one file per protocol in [`crate::links`]).

mod dry_run;
pub mod log;
mod outcome;
mod results;
mod state;
mod threads;

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use dss::engine::Computed;
use dss::{DssError, Scheme, TestConfig};

use self::dry_run::{DryRunEnd, Passed};
use self::log::RowObserver;
pub(crate) use self::log::log_columns;
use crate::RtError;
use crate::config::RtSettings;
use crate::logger::{Keep, LogFile};
use crate::summary::RtSummary;

/// Extra channels of the real-time log, after the test's channels (name, printed as integer).
pub const EXTRA: [(&str, bool); 14] = [
    ("phase", true),
    ("lateness_s", false),
    ("sleep_latency_s", false),
    ("compute_s", false),
    ("fresh", true),
    ("measurement_sample", true),
    ("missed_consecutive", true),
    ("link_missed", true),
    ("link_late", true),
    ("link_duplicates", true),
    ("link_out_of_order", true),
    ("link_rejected", true),
    ("rtt_s", false),
    ("interlock", true),
];

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The rig server.
    pub rig: SocketAddr,
    /// Output directory (`timeseries.csv`, `summary.json`, figures).
    pub out_dir: PathBuf,
    /// Stop after the checks.
    pub dry_run: bool,
    /// Draw the figures of `dss simulate`.
    pub figures: bool,
    /// Set (by a Ctrl-C handler, or anybody) to stop the test the controlled way.
    pub stop: Arc<AtomicBool>,
    /// A per-thread allocation counter (tests): the loop reads it at its first and last test
    /// sample and reports the difference.
    pub alloc_probe: Option<fn() -> u64>,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// What went into `summary.json`.
    pub summary: RtSummary,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// `summary.json` could not be written into the output directory: where it went instead.
    pub summary_fallback: Option<Fallback>,
}

/// Where `summary.json` went when the output directory could not take it (disk full, I/O
/// error).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fallback {
    /// Why the output directory's copy failed.
    pub error: String,
    /// Where it was written instead (the system's temporary directory, else `$HOME`); `None`:
    /// nowhere — the caller must show it.
    pub path: Option<PathBuf>,
}

/// Parse `udp://HOST:PORT` (the host may be a name, an IPv4 or a bracketed IPv6 address).
pub fn parse_rig_url(s: &str) -> Result<SocketAddr, RtError> {
    let err = |msg: &str| RtError::Address {
        given: s.to_string(),
        msg: msg.to_string(),
    };
    let rest = s
        .strip_prefix("udp://")
        .ok_or_else(|| err("the scheme must be udp://"))?;
    if rest.is_empty() || !rest.contains(':') {
        return Err(err("HOST:PORT is missing"));
    }
    let mut addrs = rest
        .to_socket_addrs()
        .map_err(|e| err(&format!("cannot resolve: {e}")))?;
    addrs
        .next()
        .ok_or_else(|| err("the host resolves to no address"))
}

/// Run a real-time test (or its dry run) as described.
///
/// `progress(k, n)` is called from the calling thread about ten times a second while the loop
/// runs.
///
/// `opts.stop` (Ctrl-C) is honoured at every stage: during the dry run it ends the run at once,
/// before the rig is started (verdict *aborted*, interlock `interrupted`).
///
/// # Errors
/// What prevents the test from running at all: the description, the rig's address, the session
/// (timeout, rejection). Faults during the test are verdicts; an output directory that cannot
/// hold the log fails the dry run; a `summary.json` that cannot be written there goes to a
/// fallback location ([`RunReport::summary_fallback`]).
pub fn run(
    cfg: &TestConfig,
    settings: &RtSettings,
    opts: &RunOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<RunReport, RtError> {
    run_observed(cfg, settings, opts, progress, &mut ())
}

/// [`run`], with every row of the test shown to `observer` on the logging thread (off the
/// loop's thread: it cannot slow the loop) — e.g. a live view of the test.
///
/// # Errors
/// As [`run`].
pub fn run_observed(
    cfg: &TestConfig,
    settings: &RtSettings,
    opts: &RunOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    observer: &mut dyn RowObserver,
) -> Result<RunReport, RtError> {
    let ts = cfg.sample_time;
    settings.validate(&cfg.origin, ts)?;
    let Model {
        motion,
        design,
        mut controller,
        mut numerical,
        layout,
    } = Model::build(cfg)?;
    let n = motion.acc.len();
    // Every channel, for the bound of the log's size; the log's own columns follow once the rig
    // has said whether it reports the truth.
    let every = Computed {
        sigma: true,
        truth: true,
    };
    let (columns, record_width) = log_columns(layout, every, ts);
    let csv = opts.out_dir.join("timeseries.csv");
    let passed = match dry_run::dry_run(cfg, settings, opts, &columns, n, &csv)? {
        DryRunEnd::Report(r) => return Ok(r),
        DryRunEnd::Passed(p) => p,
    };
    let Passed {
        mut link,
        rig_summary,
        dry_run,
        mut warnings,
        log_file,
    } = passed;
    let rig = link.as_mut();

    // The test.
    // The columns of the log, now that the rig has said whether it reports the truth (the
    // storage check bounded the log with every channel).
    let computed = Computed::of(
        cfg.controller.scheme,
        cfg.controller.nlsc_form,
        rig.has_truth(),
    );
    let (columns, _) = log_columns(layout, computed, ts);
    let file = match log_file {
        Some(f) => f,
        None => {
            LogFile::create(&csv, 0)
                .map_err(|e| RtError::io(format!("create {}", csv.display()), e))?
                .0
        }
    };
    let (out, logged) = threads::run(
        threads::Threads {
            cfg,
            settings,
            numerical: numerical.as_mut(),
            controller: controller.as_mut(),
            link: &mut *rig,
            ground: &motion.acc,
            stop: &opts.stop,
            alloc_probe: opts.alloc_probe,
            columns: &columns,
            file,
            keep: Keep {
                layout,
                capacity: n,
                phase_column: record_width,
            },
        },
        progress,
        observer,
    );
    let out = match out {
        Ok(o) => o,
        Err(failed) => {
            // The loop panicked: the rig's watchdog ramps it down; the rig is told the typed
            // outcome (aborted, loop failed: the loop is gone) with the panic's message.
            let outcome = outcome::loop_failed(failed.sample as f64 * ts, &failed.message);
            rig.end(&outcome, 0.5);
            return Err(RtError::Protocol(outcome.reason));
        }
    };
    let logged = logged.map_err(RtError::Protocol)?;
    warnings.extend(out.thread.warnings.iter().cloned());

    Ok(results::finish(results::Finished {
        cfg,
        settings,
        opts,
        motion,
        design,
        out,
        logged,
        link: rig,
        rig_summary,
        dry_run,
        warnings,
        csv,
    }))
}

/// The test's model, built before anything is timed, exactly as `dss simulate` builds it: the
/// ground motion at the controller rate, the design, the controller, the numerical substructure.
struct Model {
    motion: dss_motion::GroundMotion,
    design: Option<dss::design::Design>,
    controller: Box<dyn dss::controller::Controller>,
    numerical: Box<dyn dss_structure::RealTimeStructure>,
    layout: dss::engine::Layout,
}

impl Model {
    fn build(cfg: &TestConfig) -> Result<Self, RtError> {
        let ts = cfg.sample_time;
        let motion =
            dss::simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration)?;
        let design = match cfg.controller.scheme {
            Scheme::Hs => None,
            _ => Some(dss::simulation::design(cfg)?),
        };
        let controller = dss::simulation::build_controller(cfg, design.as_ref())?;
        let numerical = dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, ts)
            .map_err(DssError::from)?;
        let layout = dss::engine::Layout {
            dofs: numerical.dofs(),
            storeys: numerical.storey_drifts().len(),
        };
        Ok(Self {
            motion,
            design,
            controller,
            numerical,
            layout,
        })
    }
}

#[cfg(test)]
mod tests {
    use dss::outcome::{AbortCause, Outcome, OutcomeKind};

    use super::log::save_summary;
    use super::*;
    use crate::summary::{DryRun, LinkSummary, RigSummary, RunMode};

    #[test]
    fn a_summary_that_cannot_go_into_the_folder_goes_to_the_fallback() {
        let tmp = tempfile::tempdir().unwrap();
        let missing = tmp.path().join("gone");
        let s = RtSummary {
            mode: RunMode::Test,
            outcome: Some(Outcome::stopped(
                OutcomeKind::Aborted(AbortCause::LogFailed),
                1.0,
                "test",
            )),
            interlock: None,
            rig: RigSummary::default(),
            dry_run: DryRun::default(),
            timing: None,
            link: LinkSummary::default(),
            stop: None,
            log: None,
            evaluation: None,
            warnings: Vec::new(),
        };
        let mut files = Vec::new();
        let fb = save_summary(&missing, &s, &mut files).expect("a fallback");
        assert!(fb.error.contains("gone"), "{}", fb.error);
        let p = fb.path.expect("written somewhere");
        assert_eq!(files, std::slice::from_ref(&p));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(v["outcome"]["kind"], "aborted");
        std::fs::remove_file(&p).unwrap();
        // Into the folder when it can.
        let mut files = Vec::new();
        assert!(save_summary(tmp.path(), &s, &mut files).is_none());
        assert_eq!(files, [tmp.path().join("summary.json")]);
        assert!(!tmp.path().join("summary.json.partial").exists());
    }
}
