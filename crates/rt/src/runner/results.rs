//! The results of a test that ran: its outcome, `summary.json` (with its fallback) and the
//! figures of `dss simulate`, from the loop's figures and the log.

use std::path::PathBuf;

use dss::TestConfig;
use dss::design::Design;
use dss::engine::RunOutcome;
use dss_motion::GroundMotion;

use super::log::{save_summary, write_summary};
use super::outcome::end_outcome;
use super::state::LoopOutput;
use super::{RunOptions, RunReport};
use crate::config::RtSettings;
use crate::links::LabLink;
use crate::logger::LogOutcome;
use crate::summary::{DryRun, LinkSummary, LogSummary, RigSummary, RtSummary, RunMode, Timing};

/// What the test left behind.
pub(crate) struct Finished<'a> {
    pub cfg: &'a TestConfig,
    pub settings: &'a RtSettings,
    pub opts: &'a RunOptions,
    pub motion: GroundMotion,
    pub design: Option<Design>,
    pub out: LoopOutput,
    pub logged: LogOutcome,
    pub link: &'a dyn LabLink,
    pub rig_summary: RigSummary,
    pub dry_run: DryRun,
    pub warnings: Vec<String>,
    pub csv: PathBuf,
}

/// The outcome, the evaluation of `dss simulate` on the test phase, `summary.json`, figures.
pub(crate) fn finish(f: Finished<'_>) -> RunReport {
    let Finished {
        cfg,
        settings,
        opts,
        motion,
        design,
        out,
        logged,
        link,
        rig_summary,
        dry_run,
        mut warnings,
        csv,
    } = f;
    let log = log_summary(&csv, &logged, &out);
    let evaluated = evaluate(cfg, &motion, &out, logged.record, &mut warnings);
    let summary = RtSummary {
        mode: RunMode::Test,
        outcome: Some(evaluated.outcome.outcome.clone()),
        interlock: out.end.interlock_code(),
        rig: rig_summary,
        dry_run,
        timing: Some(timing(&out, settings)),
        link: LinkSummary {
            stats: *link.stats(),
            rtt_s: link.rtt().quantiles(),
            peer_clock: link.peer_clock(),
        },
        stop: out.stop.clone(),
        log: Some(log),
        evaluation: Some(evaluated.evaluation.clone()),
        warnings,
    };
    save(cfg, opts, motion, design, evaluated, summary, csv)
}

/// The test phase as `dss simulate` evaluates it, with its monolithic reference.
struct Evaluated {
    outcome: RunOutcome,
    evaluation: dss::Summary,
    reference: Option<dss_structure::Response>,
    reference_failure: Option<dss::simulation::ReferenceFailure>,
}

/// The typed outcome and the evaluation of the test phase (`record`: the log's). The monolithic
/// reference never fails the test: a solver failure is reported in the evaluation's `reference`
/// (status, time, reason) and among the `warnings`.
fn evaluate(
    cfg: &TestConfig,
    motion: &GroundMotion,
    out: &LoopOutput,
    record: dss::engine::Record,
    warnings: &mut Vec<String>,
) -> Evaluated {
    let last_s = out.test_samples.saturating_sub(1) as f64 * cfg.sample_time;
    let outcome = RunOutcome {
        steps: record.len(),
        record,
        outcome: end_outcome(&out.end, out.stopped_at_s, last_s),
        tracking: out.tracking,
        wall_time_s: out.wall_time_s,
    };
    let reference_run = cfg
        .reference
        .enabled
        .then(|| dss::simulation::reference(cfg, &motion.acc));
    let evaluation = dss::simulation::summarise(cfg, motion, &outcome, reference_run.as_ref());
    if let Some(f) = reference_run.as_ref().and_then(|r| r.failure.as_ref()) {
        warnings.push(f.reason.clone());
    }
    let (reference, reference_failure) = match reference_run {
        Some(r) => (Some(r.response), r.failure),
        None => (None, None),
    };
    Evaluated {
        outcome,
        evaluation,
        reference,
        reference_failure,
    }
}

/// The loop's timing for `summary.json`.
fn timing(out: &LoopOutput, settings: &RtSettings) -> Timing {
    Timing {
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
    }
}

/// The log for `summary.json`.
fn log_summary(csv: &std::path::Path, logged: &LogOutcome, out: &LoopOutput) -> LogSummary {
    LogSummary {
        path: csv.display().to_string(),
        rows: logged.rows,
        overflows: out.overflows,
        bytes: logged.bytes,
        error: logged.error.clone(),
    }
}

/// `summary.json` (or its fallback) and, if asked, the figures of `dss simulate`; a figure that
/// fails is a warning, written into the summary if it was saved where it belongs.
fn save(
    cfg: &TestConfig,
    opts: &RunOptions,
    motion: GroundMotion,
    design: Option<Design>,
    evaluated: Evaluated,
    mut summary: RtSummary,
    csv: PathBuf,
) -> RunReport {
    let mut files = vec![csv];
    let summary_fallback = save_summary(&opts.out_dir, &summary, &mut files);
    if opts.figures && evaluated.outcome.steps > 1 {
        let sim = dss::Simulation {
            config: cfg.clone(),
            motion,
            design,
            outcome: evaluated.outcome,
            reference: evaluated.reference,
            reference_failure: evaluated.reference_failure,
            emulated: dss::simulation::emulated(cfg).unwrap_or_else(|_| cfg.numerical.clone()),
            summary: evaluated.evaluation,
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
    RunReport {
        summary,
        files,
        summary_fallback,
    }
}
