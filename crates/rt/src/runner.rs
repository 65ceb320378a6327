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
//!    sample k: sleep to the absolute deadline t_k with a final spin ([`RealTimeClock`]); the
//!    measurement of t_k (received during the previous sample) through the safety checks; the
//!    sample itself — the engine's [`Stepper`], the same code as `engine::run` — and the command's
//!    checks; send u\[k\]; push the row (every channel, the loop's timing, the link's counters)
//!    into the lock-free ring to the logging thread; advance the numerical substructure; wait for
//!    the measurement of t_{k+1} until t_{k+1} − `receive_guard`. Nothing allocates or locks.
//! 4. **Controlled stop** — at the end of the test, or at once on an interlock, a divergence, a
//!    lost link, a sensor fault, the rig's interlock, a log that cannot be written or Ctrl-C: the
//!    command ramps from where it was to `safety.safe_position` with limited velocity and
//!    acceleration ([`Ramp`]) and is held there for `safety.settle`; then the session is closed.
//!    The samples of the stop are logged (phase 1).
//! 5. **Results**: the log is drained, flushed and fsynced (after a failed write: cut back to its
//!    last complete row, see [`logger`]); `summary.json` (or, when the directory cannot take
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

use std::fs::File;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use dss::config::DivergenceLimits;
use dss::controller::Controller;
use dss::engine::schema::Kind;
use dss::engine::{Computed, Record, RunOutcome, Schema, Stepper, ch, metrics};
use dss::outcome::{self as oc, AbortCause, Outcome, OutcomeKind, TrackingFigure};
use dss::{DssError, Scheme, TestConfig};
use dss_rig::{Measurement, Rig, RigStatus};
use dss_structure::RealTimeStructure;

use crate::RtError;
use crate::clock::{RealTimeClock, now_ns};
use crate::config::RtSettings;
use crate::histogram::Histogram;
use crate::logger::{self, Columns, Keep, LogFile};
use crate::preflight::{storage_check, wake_check};
use crate::protocol::ByeReason;
use crate::ramp::Ramp;
use crate::safety::{self, Interlock, Safety};
use crate::sched::{self, ThreadReport};
use crate::summary::{
    Check, DryRun, LinkSummary, LogSummary, RigSummary, RtSummary, RunMode, StopReport, Timing,
};
use crate::udp_rig::UdpRig;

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

/// How the loop ended.
#[derive(Clone, Debug, PartialEq)]
enum End {
    Completed,
    Interlock(Interlock),
    /// The engine's checks stopped the test ([`Stepper::sample`]).
    Stopped(Outcome),
    StartFailed(String),
}

/// The outcome an interlock means.
fn interlock_kind(i: &Interlock) -> OutcomeKind {
    let sensor = |s: &safety::Sensor| match s {
        safety::Sensor::Displacement => oc::Sensor::Displacement,
        safety::Sensor::Force => oc::Sensor::Force,
    };
    let fault = |fault, s: &safety::Sensor| OutcomeKind::SensorFault {
        fault,
        sensor: Some(sensor(s)),
    };
    match i {
        Interlock::Interrupted => OutcomeKind::Aborted(AbortCause::Interrupted),
        Interlock::Stroke { .. }
        | Interlock::CommandStroke { .. }
        | Interlock::Force { .. }
        | Interlock::Velocity { .. }
        | Interlock::CommandVelocity { .. }
        | Interlock::TrackingError { .. } => OutcomeKind::Aborted(AbortCause::SafetyInterlock),
        Interlock::Overrun { .. } => OutcomeKind::Aborted(AbortCause::RealTimeLost),
        Interlock::LinkLoss { .. } | Interlock::RigClosed | Interlock::SendFailed => {
            OutcomeKind::Aborted(AbortCause::Link)
        }
        Interlock::SensorNonFinite { sensor: s } => fault(oc::SensorFault::NonFinite, s),
        Interlock::SensorStuck { sensor: s, .. } => fault(oc::SensorFault::Stuck, s),
        Interlock::SensorSpike { sensor: s, .. } => fault(oc::SensorFault::Spike, s),
        Interlock::RigInterlock => OutcomeKind::Aborted(AbortCause::RigInterlock),
        Interlock::LogFailed => OutcomeKind::Aborted(AbortCause::LogFailed),
        Interlock::RigLimit { status } => {
            OutcomeKind::RigLimit(if status.contains(RigStatus::STROKE_LIMIT) {
                oc::RigLimit::Stroke
            } else {
                oc::RigLimit::Force
            })
        }
    }
}

/// The test's outcome from how its loop ended (`stopped_at_s`: when; `last_s`: its last sample).
fn end_outcome(end: &End, stopped_at_s: Option<f64>, last_s: f64) -> Outcome {
    let at = stopped_at_s.unwrap_or(last_s);
    match end {
        End::Completed => Outcome::completed(last_s),
        End::Interlock(i) => Outcome::stopped(interlock_kind(i), at, i.to_string()),
        End::Stopped(o) => o.clone(),
        End::StartFailed(r) => Outcome::stopped(
            OutcomeKind::Aborted(AbortCause::StartFailed),
            at,
            format!("the test could not start: {r}"),
        ),
    }
}

/// What the loop hands back.
struct LoopOutput {
    thread: ThreadReport,
    end: End,
    stopped_at_s: Option<f64>,
    test_samples: u64,
    samples: u64,
    lateness: Histogram,
    sleep: Histogram,
    compute: Histogram,
    budget_s: f64,
    missed_deadlines: u64,
    overruns: u64,
    rig_deadline_misses: u64,
    overflows: u64,
    stop: Option<StopReport>,
    allocations: Option<u64>,
    wall_time_s: f64,
    tracking: TrackingFigure,
}

struct LoopInput<'a> {
    numerical: &'a mut dyn RealTimeStructure,
    controller: &'a mut dyn Controller,
    rig: &'a mut UdpRig,
    ground: &'a [f64],
    limits: &'a DivergenceLimits,
    settings: &'a RtSettings,
    producer: rtrb::Producer<f64>,
    width: usize,
    stop: &'a AtomicBool,
    log_failed: &'a AtomicBool,
    progress: &'a AtomicUsize,
    alloc_probe: Option<fn() -> u64>,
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
    let ts = cfg.sample_time;
    settings.validate(&cfg.origin, ts)?;
    let motion =
        dss::simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration)?;
    let design = match cfg.controller.scheme {
        Scheme::Hs => None,
        _ => Some(dss::simulation::design(cfg)?),
    };
    let mut controller = dss::simulation::build_controller(cfg, design.as_ref())?;
    let mut numerical = dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, ts)
        .map_err(DssError::from)?;
    let n = motion.acc.len();
    let layout = dss::engine::Layout {
        dofs: numerical.dofs(),
        storeys: numerical.storey_drifts().len(),
    };
    // Every channel, for the bound of the log's size; the log's own columns follow once the rig
    // has said whether it reports the truth.
    let every = Computed {
        sigma: true,
        truth: true,
    };
    let (columns, record_width) = log_columns(layout, every, ts);
    let csv = opts.out_dir.join("timeseries.csv");

    let mut checks = Vec::new();
    let mut warnings = Vec::new();
    // The log's room first: a test that cannot be recorded is not run.
    let (storage, log_file) = storage_check(opts, settings, &columns, n, ts, &csv);
    checks.push(storage);
    if settings.realtime.rehearse {
        checks.push(rehearse(cfg, settings));
    }
    let stop: &AtomicBool = &opts.stop;
    if settings.realtime.latency_probe > 0.0 && !stop.load(Ordering::Relaxed) {
        checks.push(wake_check(settings, ts, stop, &mut warnings));
    }
    let no_rig = RigSummary {
        address: opts.rig.to_string(),
        ..RigSummary::default()
    };
    // The log file created for the reservation is not left behind by a run that ends here.
    let drop_log = |log_file: &Option<LogFile>| {
        if log_file.is_some() {
            let _ = std::fs::remove_file(&csv);
        }
    };
    if stop.load(Ordering::Relaxed) {
        drop_log(&log_file);
        return interrupted(opts, no_rig, checks, LinkSummary::default(), warnings);
    }
    let mut rig = match UdpRig::connect(opts.rig, settings.link_options(ts)) {
        Ok(r) => r,
        Err(e) => {
            drop_log(&log_file);
            return Err(e);
        }
    };
    let w = rig.welcome().clone();
    let rig_summary = RigSummary {
        address: opts.rig.to_string(),
        session: format!("{:016x}", rig.session()),
        description: w.description.clone(),
        tick_phase: w.tick_phase,
        stroke_m: w.stroke,
        force_N: w.force,
        watchdog_samples: w.watchdog_samples,
        channels: w.measurements.clone(),
        rest: w.rest.clone(),
    };
    // The round trip is measured from a thread scheduled as the loop will be, one heartbeat at a
    // time so that Ctrl-C is seen at once.
    let mut setup = settings.thread_setup();
    setup.lock_memory = false;
    let count = settings.realtime.ping_count.max(1);
    let (granted, answered) = std::thread::scope(|s| {
        s.spawn(|| {
            let r = sched::apply(&setup);
            let mut answered = 0;
            for _ in 0..count {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                answered += rig.ping(1, 0.05);
            }
            (r, answered)
        })
        .join()
        .unwrap_or_default()
    });
    if stop.load(Ordering::Relaxed) {
        rig.close(ByeReason::Aborted, "interrupted during the dry run", 0.5);
        drop_log(&log_file);
        let link = LinkSummary {
            stats: *rig.stats(),
            rtt_s: rig.rtt().quantiles(),
        };
        return interrupted(opts, rig_summary, checks, link, warnings);
    }
    checks.extend(link_checks(&mut rig, settings, ts, answered));
    checks.push(scheduling_check(granted, &mut warnings));
    let dry_run = DryRun {
        passed: checks.iter().all(|c| c.ok),
        checks,
    };

    if opts.dry_run || !dry_run.passed {
        rig.close(ByeReason::DryRun, "dry run ended", 0.5);
        let link = LinkSummary {
            stats: *rig.stats(),
            rtt_s: rig.rtt().quantiles(),
        };
        drop_log(&log_file);
        return Ok(without_test(
            opts,
            None,
            None,
            rig_summary,
            dry_run,
            link,
            warnings,
        ));
    }

    // The test.
    // The columns of the log, now that the rig has said whether it reports the truth (the
    // storage check bounded the log with every channel).
    let map = rig.channel_map();
    let computed = Computed::of(
        cfg.controller.scheme,
        cfg.controller.nlsc_form,
        map.x_p_true.is_some() && map.f_p_true.is_some(),
    );
    let (columns, _) = log_columns(layout, computed, ts);
    let width = columns.width();
    let file = match log_file {
        Some(f) => f,
        None => {
            LogFile::create(&csv, 0)
                .map_err(|e| RtError::io(format!("create {}", csv.display()), e))?
                .0
        }
    };
    let rows = (settings.realtime.log_buffer / ts).ceil() as usize + 16;
    let (mut producer, mut consumer) = rtrb::RingBuffer::<f64>::new(rows * width);
    // Touch every page of the ring now, so that the loop never takes a first-touch page fault.
    if let Ok(chunk) = producer.write_chunk_uninit(rows * width) {
        chunk.fill_from_iter(std::iter::repeat(0.0));
    }
    if let Ok(chunk) = consumer.read_chunk(rows * width) {
        chunk.commit_all();
    }
    let keep = Keep {
        layout,
        capacity: n,
        phase_column: record_width,
    };
    let position = AtomicUsize::new(0);
    // Raised by the logger when a write fails; the loop then stops the test.
    let log_failed = AtomicBool::new(false);
    // This thread (progress, then the results) keeps off the loop's CPU while the loop runs.
    let saved = sched::SavedAffinity::save();
    if let Some(c) = settings.thread_setup().cpu {
        sched::avoid_cpu(c);
    }
    let (out, logged) = std::thread::scope(|s| {
        let columns = &columns;
        let log_failed = &log_failed;
        let loop_cpu = settings.thread_setup().cpu;
        let logger = s.spawn(move || {
            if let Some(c) = loop_cpu {
                sched::avoid_cpu(c);
            }
            logger::run(consumer, columns, file, keep, log_failed)
        });
        let input = LoopInput {
            numerical: numerical.as_mut(),
            controller: controller.as_mut(),
            rig: &mut rig,
            ground: &motion.acc,
            limits: &cfg.limits,
            settings,
            producer,
            width,
            stop: &opts.stop,
            log_failed,
            progress: &position,
            alloc_probe: opts.alloc_probe,
        };
        let handle = std::thread::Builder::new()
            .name("dss-rt-loop".into())
            .spawn_scoped(s, move || realtime_loop(input));
        let out = match handle {
            Ok(h) => {
                while !h.is_finished() {
                    progress(position.load(Ordering::Relaxed), n);
                    std::thread::sleep(Duration::from_millis(100));
                }
                h.join().map_err(|p| panic_message(&p))
            }
            Err(e) => Err(format!("the loop thread could not be started: {e}")),
        };
        progress(position.load(Ordering::Relaxed).min(n), n);
        let logged = logger
            .join()
            .map_err(|p| format!("the logging thread failed: {}", panic_message(&p)));
        (out, logged)
    });
    if let Some(a) = saved {
        a.restore();
    }
    let out = match out {
        Ok(o) => o,
        Err(msg) => {
            // The loop panicked: the rig's watchdog ramps it down; say goodbye.
            rig.close(ByeReason::Aborted, "controller failure", 0.5);
            return Err(RtError::Protocol(format!(
                "the real-time loop failed: {msg}"
            )));
        }
    };
    let logged = logged.map_err(RtError::Protocol)?;
    warnings.extend(out.thread.warnings.iter().cloned());

    let interlock = match &out.end {
        End::Interlock(i) => Some(i.code().to_string()),
        End::StartFailed(_) => Some("start_failed".to_string()),
        End::Completed | End::Stopped(_) => None,
    };
    let last_s = out.test_samples.saturating_sub(1) as f64 * ts;
    let test_outcome = end_outcome(&out.end, out.stopped_at_s, last_s);
    let outcome = RunOutcome {
        steps: logged.record.len(),
        record: logged.record,
        outcome: test_outcome.clone(),
        tracking: out.tracking,
        wall_time_s: out.wall_time_s,
    };
    // The monolithic reference never fails the test: a solver failure is reported in the
    // evaluation's `reference` (status, time, reason) and among the warnings.
    let reference_run = cfg
        .reference
        .enabled
        .then(|| dss::simulation::reference(cfg, &motion.acc));
    let evaluation = dss::simulation::summarise(cfg, &motion, &outcome, reference_run.as_ref());
    if let Some(f) = reference_run.as_ref().and_then(|r| r.failure.as_ref()) {
        warnings.push(f.reason.clone());
    }
    let (reference, reference_failure) = match reference_run {
        Some(r) => (Some(r.response), r.failure),
        None => (None, None),
    };
    let summary = RtSummary {
        mode: RunMode::Test,
        outcome: Some(test_outcome),
        interlock,
        rig: rig_summary,
        dry_run,
        timing: Some(Timing {
            samples: out.samples,
            test_samples: out.test_samples,
            lateness_s: out.lateness.quantiles(),
            lateness_histogram: out.lateness.bins(),
            sleep_latency_s: out.sleep.quantiles(),
            compute_s: out.compute.quantiles(),
            deadline_budget_s: out.budget_s,
            missed_deadlines: out.missed_deadlines,
            overruns: out.overruns,
            rig_deadline_misses: out.rig_deadline_misses,
            spin_s: settings.realtime.spin,
            thread: out.thread.clone(),
            wall_time_s: out.wall_time_s,
            allocations_in_loop: out.allocations,
        }),
        link: LinkSummary {
            stats: *rig.stats(),
            rtt_s: rig.rtt().quantiles(),
        },
        stop: out.stop.clone(),
        log: Some(LogSummary {
            path: csv.display().to_string(),
            rows: logged.rows,
            overflows: out.overflows,
            bytes: logged.bytes,
            error: logged.error.clone(),
        }),
        evaluation: Some(evaluation.clone()),
        warnings,
    };
    let mut summary = summary;
    let mut files = vec![csv];
    let summary_fallback = save_summary(&opts.out_dir, &summary, &mut files);
    if opts.figures && outcome.steps > 1 {
        let sim = dss::Simulation {
            config: cfg.clone(),
            motion,
            design,
            outcome,
            reference,
            reference_failure,
            emulated: dss::simulation::emulated(cfg).unwrap_or_else(|_| cfg.numerical.clone()),
            summary: evaluation,
        };
        match dss::output::write_figures(&sim, &opts.out_dir, "") {
            Ok(f) => files.extend(f),
            Err(e) => {
                summary.warnings.push(format!("figures: {e}"));
                if summary_fallback.is_none() {
                    // Only a better copy replaces the one written: on failure it stays as it was.
                    let _ = write_summary(&opts.out_dir, &summary);
                }
            }
        }
    }
    Ok(RunReport {
        summary,
        files,
        summary_fallback,
    })
}

/// The end of a run without a test (a dry run, a failed check, Ctrl-C during the dry run):
/// `summary.json` with the checks.
#[allow(clippy::too_many_arguments)]
fn without_test(
    opts: &RunOptions,
    outcome: Option<dss::Outcome>,
    interlock: Option<String>,
    rig: RigSummary,
    dry_run: DryRun,
    link: LinkSummary,
    warnings: Vec<String>,
) -> RunReport {
    let summary = RtSummary {
        mode: RunMode::DryRun,
        outcome,
        interlock,
        rig,
        dry_run,
        timing: None,
        link,
        stop: None,
        log: None,
        evaluation: None,
        warnings,
    };
    let mut files = Vec::new();
    let summary_fallback = save_summary(&opts.out_dir, &summary, &mut files);
    RunReport {
        summary,
        files,
        summary_fallback,
    }
}

/// Ctrl-C during the dry run: the run ends at once, the rig never started.
fn interrupted(
    opts: &RunOptions,
    rig: RigSummary,
    checks: Vec<Check>,
    link: LinkSummary,
    warnings: Vec<String>,
) -> Result<RunReport, RtError> {
    let dry_run = DryRun {
        passed: false,
        checks,
    };
    Ok(without_test(
        opts,
        Some(Outcome::stopped(
            OutcomeKind::Aborted(AbortCause::Interrupted),
            0.0,
            format!(
                "{} during the dry run: the rig was not started",
                Interlock::Interrupted
            ),
        )),
        Some(Interlock::Interrupted.code().to_string()),
        rig,
        dry_run,
        link,
        warnings,
    ))
}

/// The columns of the log: the test's channels that `computed` says are computed, then
/// [`EXTRA`]; and the width of the test's part of a row.
pub(crate) fn log_columns(
    layout: dss::engine::Layout,
    computed: Computed,
    ts: f64,
) -> (Columns, usize) {
    let record_width = Record::for_test(layout, 0).width();
    let mut schema = Schema::for_test(layout, computed, ts);
    for (i, (name, int)) in EXTRA.into_iter().enumerate() {
        let kind = if int { Kind::Integer } else { Kind::Real };
        schema.push(name, kind, record_width + i);
    }
    (
        Columns {
            schema,
            row_width: record_width + EXTRA.len(),
        },
        record_width,
    )
}

/// Write `summary.json` into `dir`; if that fails, into the system's temporary directory or
/// `$HOME` (named `dss-run-summary-SECONDS-PID.json`). The path written is pushed onto `files`;
/// `Some` says where it went instead, and why.
fn save_summary(dir: &Path, s: &RtSummary, files: &mut Vec<PathBuf>) -> Option<Fallback> {
    let error = match write_summary(&dir.join("summary.json"), s) {
        Ok(p) => {
            files.push(p);
            return None;
        }
        Err(e) => e.to_string(),
    };
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let name = format!("dss-run-summary-{secs}-{}.json", std::process::id());
    let mut places = vec![std::env::temp_dir()];
    if let Some(home) = std::env::var_os("HOME") {
        places.push(PathBuf::from(home));
    }
    for place in places {
        if let Ok(p) = write_summary(&place.join(&name), s) {
            files.push(p.clone());
            return Some(Fallback {
                error,
                path: Some(p),
            });
        }
    }
    Some(Fallback { error, path: None })
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".to_string())
}

/// Write `s` to `path` whole or not at all: into a temporary file beside it, synced, then
/// renamed (a full disk leaves no truncated JSON behind).
fn write_summary(path: &Path, s: &RtSummary) -> Result<PathBuf, RtError> {
    use std::io::Write;
    let text = serde_json::to_string_pretty(s)
        .map_err(|e| RtError::Protocol(format!("summary.json: {e}")))?;
    let tmp = path.with_extension("json.partial");
    let written = File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(text.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(RtError::io(format!("write {}", path.display()), e));
    }
    Ok(path.to_path_buf())
}

/// The offline rehearsal: `dss simulate` on the description's virtual rig; its peaks against the
/// safety limits.
fn rehearse(cfg: &TestConfig, settings: &RtSettings) -> Check {
    let mut c = cfg.clone();
    c.reference.enabled = false;
    let name = "rehearsal".to_string();
    let sim = match dss::simulate(&c, &mut |_, _| {}) {
        Ok(s) => s,
        Err(e) => {
            return Check {
                name,
                ok: false,
                detail: format!("the offline rehearsal failed: {e}"),
            };
        }
    };
    let s = &sim.summary;
    let r = &sim.outcome.record;
    let u = r.column(ch::U);
    let ts = cfg.sample_time;
    let v_u = u
        .windows(5)
        .map(|w| ((w[4] - w[0]) / (4.0 * ts)).abs())
        .fold(0.0_f64, f64::max);
    let x = r.column(ch::X_P);
    let v_x = x
        .windows(5)
        .map(|w| ((w[4] - w[0]) / (4.0 * ts)).abs())
        .fold(0.0_f64, f64::max);
    let sp = &settings.safety;
    let mut problems = Vec::new();
    if !s.outcome.is_completed() {
        problems.push(format!(
            "it stopped: {} ({})",
            s.outcome.headline(),
            s.outcome.reason
        ));
    }
    let peak_u = metrics::max_abs(u);
    // The stroke with the braking distance, as the command interlock sees it.
    let reach = u
        .windows(2)
        .map(|w| {
            let v = (w[1] - w[0]) / ts;
            let out = if w[1] * v > 0.0 { v.abs() } else { 0.0 };
            w[1].abs() + out * out / (2.0 * settings.safety.ramp_acceleration) + out * ts
        })
        .fold(0.0_f64, f64::max);
    for (what, value, limit, unit, scale) in [
        ("|x_p|", s.peak_x_p_m, sp.stroke, "mm", 1e3),
        ("|u| with its braking distance", reach, sp.stroke, "mm", 1e3),
        ("|f_p|", s.peak_f_p_N, sp.force, "kN", 1e-3),
        ("|u̇|", v_u, sp.velocity, "m/s", 1.0),
        ("|ẋ_p|", v_x, sp.velocity, "m/s", 1.0),
        ("|e|", s.max_abs_error_m, sp.tracking_error, "mm", 1e3),
    ] {
        if value > limit {
            problems.push(format!(
                "peak {what} = {:.3} {unit} would trip the limit {:.3} {unit}",
                value * scale,
                limit * scale
            ));
        }
    }
    let detail = format!(
        "offline on the described rig ({} samples): peak |x_p| {:.1} mm, |u| {:.1} mm ({:.1} with braking; limit {:.1}), |f_p| {:.2} kN (limit {:.2}), |u̇| {:.3} m/s, |ẋ_p| {:.3} m/s (limit {}), max |e| {:.2} mm (limit {:.1}){}",
        s.steps,
        1e3 * s.peak_x_p_m,
        1e3 * peak_u,
        1e3 * reach,
        1e3 * sp.stroke,
        1e-3 * s.peak_f_p_N,
        1e-3 * sp.force,
        v_u,
        v_x,
        sp.velocity,
        1e3 * s.max_abs_error_m,
        1e3 * sp.tracking_error,
        if problems.is_empty() {
            String::new()
        } else {
            format!(": {}", problems.join("; "))
        }
    );
    Check {
        name,
        ok: problems.is_empty(),
        detail,
    }
}

/// The link, the channel map, the round trip, the initial offsets and the limits.
fn link_checks(rig: &mut UdpRig, settings: &RtSettings, ts: f64, answered: u32) -> Vec<Check> {
    let w = rig.welcome().clone();
    let map = *rig.channel_map();
    let sp = &settings.safety;
    let rt = &settings.realtime;
    let mut out = vec![Check {
        name: "link".into(),
        ok: true,
        detail: format!(
            "session {:016x} with {}: {}",
            rig.session(),
            rig.peer(),
            w.description
        ),
    }];
    let truth = map.x_p_true.is_some() && map.f_p_true.is_some();
    out.push(Check {
        name: "channel map".into(),
        ok: true,
        detail: format!(
            "command [{}], measurements [{}]{}",
            w.commands.join(", "),
            w.measurements.join(", "),
            if rt.truth_channels && !truth {
                " (the rig has no noise-free channels: x_p_true_m, f_p_true_N will be NaN)"
            } else {
                ""
            }
        ),
    });
    let count = rt.ping_count.max(1);
    let q = rig.rtt().quantiles();
    let budget = w.tick_phase * ts - rt.receive_guard;
    let ok = answered == count && q.p99 <= rt.max_rtt;
    out.push(Check {
        name: "round trip".into(),
        ok,
        detail: format!(
            "{answered}/{count} heartbeats answered; round trip p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (limit realtime.max_rtt = {:.0} µs; the rig's tick leaves {:.0} µs{})",
            1e6 * q.p50,
            1e6 * q.p99,
            1e6 * q.max,
            1e6 * rt.max_rtt,
            1e6 * budget,
            if q.p99 >= budget {
                ": commands will reach the rig after its tick"
            } else {
                ""
            }
        ),
    });
    let m = map.measurement(&w.rest);
    let ok = m.x_p.abs() <= sp.max_offset_displacement
        && m.f_p.abs() <= sp.max_offset_force
        && m.status.is_ok();
    out.push(Check {
        name: "initial offsets".into(),
        ok,
        detail: format!(
            "at rest x_p = {:.4} mm (limit ±{:.3}), f_p = {:.2} N (limit ±{:.1}), status {}",
            1e3 * m.x_p,
            1e3 * sp.max_offset_displacement,
            m.f_p,
            sp.max_offset_force,
            m.status
        ),
    });
    let ok = sp.stroke <= w.stroke && sp.force <= w.force && sp.safe_position.abs() < w.stroke;
    out.push(Check {
        name: "limits".into(),
        ok,
        detail: format!(
            "safety.stroke ±{:.1} mm within the rig's ±{:.1} mm, safety.force ±{:.2} kN within its ±{:.2} kN, safe position {:.1} mm; the rig trips after {} samples without a command",
            1e3 * sp.stroke,
            1e3 * w.stroke,
            1e-3 * sp.force,
            1e-3 * w.force,
            1e3 * sp.safe_position,
            w.watchdog_samples
        ),
    });
    out
}

/// What the system granted the thread that measured the round trip (as the loop will ask:
/// memory is not locked there).
fn scheduling_check(r: ThreadReport, warnings: &mut Vec<String>) -> Check {
    warnings.extend(r.warnings.iter().cloned());
    Check {
        name: "scheduling".into(),
        ok: true,
        detail: format!(
            "SCHED_FIFO {}, CPU {}{}",
            r.priority.map_or("not granted".into(), |p| p.to_string()),
            r.cpu.map_or("not pinned".into(), |c| c.to_string()),
            if r.warnings.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.warnings.join("; "))
            }
        ),
    }
}

/// Fill the test channels of a sample that was not computed: NaN but for t, x_p, f_p, u, status.
fn measurement_only(row: &mut [f64], t: f64, m: &Measurement, u: f64) {
    row.fill(f64::NAN);
    row[ch::T] = t;
    row[ch::X_P] = m.x_p;
    row[ch::F_P] = m.f_p;
    row[ch::U] = u;
    row[ch::STATUS] = f64::from(m.status.0);
}

/// The real-time loop (its own thread).
fn realtime_loop(inp: LoopInput<'_>) -> LoopOutput {
    let LoopInput {
        numerical,
        controller,
        rig,
        ground,
        limits,
        settings,
        mut producer,
        width,
        stop,
        log_failed,
        progress,
        alloc_probe,
    } = inp;
    let thread = sched::apply(&settings.thread_setup());
    let ts = rig.sample_time();
    let sp = &settings.safety;
    let mut out = LoopOutput {
        thread,
        end: End::Completed,
        stopped_at_s: None,
        test_samples: 0,
        samples: 0,
        lateness: Histogram::new(),
        sleep: Histogram::new(),
        compute: Histogram::new(),
        budget_s: rig.welcome().tick_phase * ts,
        missed_deadlines: 0,
        overruns: 0,
        rig_deadline_misses: 0,
        overflows: 0,
        stop: None,
        allocations: None,
        wall_time_s: 0.0,
        tracking: TrackingFigure::default(),
    };
    let mut stepper = match Stepper::new(numerical, controller, limits, ts, ground) {
        Ok(s) => s,
        Err(e) => {
            out.end = End::StartFailed(e.to_string());
            rig.close(ByeReason::Aborted, "the test could not start", 0.5);
            return out;
        }
    };
    let wr = stepper.width();
    let mut row = vec![0.0; width];
    let mut safety = Safety::new(sp, ts);
    let started = Instant::now();
    if stop.load(Ordering::Relaxed) {
        // Ctrl-C after the dry run but before the start: the rig is never started.
        out.end = End::Interlock(Interlock::Interrupted);
        out.stopped_at_s = Some(0.0);
        rig.close(ByeReason::Aborted, "interrupted before the start", 0.5);
        return out;
    }
    let m0 = match rig.start() {
        Ok(m) => m,
        Err(e) => {
            out.end = End::StartFailed(e.to_string());
            rig.close(ByeReason::Aborted, "the test could not start", 0.5);
            return out;
        }
    };
    let origin = rig.origin_ns();
    let clock = RealTimeClock::starting_at(origin, settings.realtime.spin);
    let period = ts * 1e9;
    let budget_ns = (out.budget_s * 1e9) as i64;
    let n = ground.len() as u64;
    let settle = (sp.settle / ts).round() as u64;
    let (mut meas, mut fresh, mut missed, mut meas_sample) = (m0, true, 0u32, 0u64);
    let (mut last_u, mut prev_u) = (0.0_f64, 0.0_f64);
    let mut ramp: Option<Ramp> = None;
    let mut ramp_started_k = 0u64;
    let mut ramp_bound = u64::MAX;
    let mut settled = 0u64;
    let mut stop_report = StopReport::default();
    let mut alloc_first: Option<u64> = None;
    let mut alloc_last: Option<u64> = None;
    let mut k: u64 = 0;
    loop {
        let deadline = origin + (k as f64 * period).round() as i64;
        let wake = clock.wait_until_ns(deadline);
        out.lateness.record(wake.lateness_ns);
        if wake.slept {
            out.sleep.record(wake.sleep_latency_ns);
        }
        if wake.lateness_ns > period as i64 {
            out.overruns += 1;
        }
        let t = k as f64 * ts;
        let mut phase = 1.0;
        let mut interlock_no = 0u32;
        let mut sent_this_sample = false;
        let mut row_filled = false;
        if ramp.is_none() {
            if let Some(p) = alloc_probe {
                if k == 1 {
                    alloc_first = Some(p());
                } else if k > 1 {
                    alloc_last = Some(p());
                }
            }
            let mut stop_now: Option<End> = None;
            if stop.load(Ordering::Relaxed) {
                stop_now = Some(End::Interlock(Interlock::Interrupted));
            } else if log_failed.load(Ordering::Relaxed) {
                stop_now = Some(End::Interlock(Interlock::LogFailed));
            } else if let Some(i) = safety.check_lateness(wake.lateness_ns as f64 * 1e-9) {
                stop_now = Some(End::Interlock(i));
            } else if rig.peer_bye().is_some() {
                stop_now = Some(End::Interlock(Interlock::RigClosed));
            } else if let Some(i) = safety.check_measurement(&meas, fresh, missed) {
                stop_now = Some(End::Interlock(i));
            }
            let mut computed = false;
            if stop_now.is_none() {
                let truth = rig.last_truth();
                let ki = k as usize;
                let s = stepper.sample(ki, ground[ki], &meas, truth.as_ref(), &mut row[..wr]);
                computed = true;
                if let Some(o) = s.stop {
                    stop_now = Some(End::Stopped(o));
                } else if let Some(i) = safety.check_command(s.output.u, s.output.e) {
                    stop_now = Some(End::Interlock(i));
                } else if rig.send_command(k, s.output.u).is_err() {
                    stop_now = Some(End::Interlock(Interlock::SendFailed));
                } else {
                    prev_u = last_u;
                    last_u = s.output.u;
                    sent_this_sample = true;
                    phase = 0.0;
                }
            }
            row_filled = true;
            let begin = match stop_now {
                Some(end) => {
                    if !computed {
                        measurement_only(&mut row[..wr], t, &meas, f64::NAN);
                    }
                    if let End::Interlock(i) = &end {
                        interlock_no = i.number();
                    }
                    out.end = end;
                    out.stopped_at_s = Some(t);
                    out.test_samples = k;
                    Some(k)
                }
                None if k + 1 == n => {
                    out.end = End::Completed;
                    out.test_samples = k + 1;
                    Some(k + 1)
                }
                None => {
                    stepper.advance();
                    None
                }
            };
            if let Some(from_k) = begin {
                let v0 = (last_u - prev_u) / ts;
                let r = Ramp::new(
                    last_u,
                    v0,
                    sp.safe_position,
                    sp.ramp_velocity,
                    sp.ramp_acceleration,
                    ts,
                );
                ramp_bound = Ramp::bound_samples(
                    last_u,
                    v0,
                    sp.safe_position,
                    sp.ramp_velocity,
                    sp.ramp_acceleration,
                    ts,
                ) + settle
                    + 10;
                stop_report = StopReport {
                    from_m: last_u,
                    from_velocity_m_s: v0,
                    to_m: sp.safe_position,
                    started_at_s: from_k as f64 * ts,
                    ..StopReport::default()
                };
                ramp = Some(r);
                ramp_started_k = from_k;
                if let (Some(a), Some(b)) = (alloc_first, alloc_last) {
                    out.allocations = Some(b - a);
                }
            }
        }
        let mut finished = false;
        if let Some(r) = ramp.as_mut() {
            if !sent_this_sample && k >= ramp_started_k {
                let u = r.step();
                let _ = rig.send_command(k, u);
                let v = ((u - last_u) / ts).abs();
                stop_report.peak_velocity_m_s = stop_report.peak_velocity_m_s.max(v);
                prev_u = last_u;
                last_u = u;
                if row_filled {
                    // The sample at which the stop began: the command sent is the ramp's first.
                    row[ch::U] = u;
                } else {
                    measurement_only(&mut row[..wr], t, &meas, u);
                }
                if r.done() {
                    if stop_report.ramp_s == 0.0 {
                        stop_report.ramp_s = (k + 1 - ramp_started_k) as f64 * ts;
                        stop_report.reached = true;
                    }
                    settled += 1;
                    finished = settled > settle;
                }
                if k >= ramp_started_k + ramp_bound {
                    finished = true;
                }
            }
        }
        let now = now_ns();
        let compute_ns = now - deadline;
        out.compute.record(compute_ns);
        if phase == 0.0 && compute_ns > budget_ns {
            out.missed_deadlines += 1;
        }
        let st = rig.stats();
        let extra = [
            phase,
            wake.lateness_ns as f64 * 1e-9,
            if wake.slept {
                wake.sleep_latency_ns as f64 * 1e-9
            } else {
                f64::NAN
            },
            compute_ns as f64 * 1e-9,
            f64::from(u8::from(fresh)),
            meas_sample as f64,
            f64::from(missed),
            st.missed_samples as f64,
            st.late as f64,
            st.duplicates as f64,
            st.out_of_order as f64,
            st.rejected() as f64,
            rig.last_rtt_ns().map_or(f64::NAN, |r| r as f64 * 1e-9),
            f64::from(interlock_no),
        ];
        row[wr..wr + EXTRA.len()].copy_from_slice(&extra);
        match producer.write_chunk_uninit(width) {
            Ok(chunk) => {
                chunk.fill_from_iter(row.iter().copied());
            }
            Err(_) => out.overflows += 1,
        }
        progress.store(k.min(n) as usize, Ordering::Relaxed);
        if finished {
            break;
        }
        rig.heartbeat_if_due(now_ns());
        let r = rig.wait_measurement(k + 1, rig.receive_deadline_ns(k + 1));
        meas = r.measurement;
        fresh = r.fresh;
        missed = r.consecutive_missed;
        meas_sample = r.sample;
        if fresh && meas.status.contains(RigStatus::DEADLINE_MISS) {
            out.rig_deadline_misses += 1;
        }
        k += 1;
    }
    out.samples = k + 1;
    out.wall_time_s = started.elapsed().as_secs_f64();
    out.tracking = stepper.tracking();
    let (reason, msg) = match &out.end {
        End::Completed => (ByeReason::Completed, "test completed".to_string()),
        End::Interlock(i) => (ByeReason::Aborted, i.to_string()),
        End::Stopped(o) => (
            match o.kind {
                OutcomeKind::Diverged(_) | OutcomeKind::TrackingLost => ByeReason::Unstable,
                _ => ByeReason::Aborted,
            },
            o.reason.clone(),
        ),
        End::StartFailed(r) => (ByeReason::Aborted, r.clone()),
    };
    stop_report.rig_acknowledged = rig.close(reason, &msg, 0.5);
    out.stop = Some(stop_report);
    drop(producer);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
