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
        link: rig,
        rig_summary,
        dry_run,
        mut warnings,
        csv,
    } = f;
    let ts = cfg.sample_time;
    let interlock = out.end.interlock_code();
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
    RunReport {
        summary,
        files,
        summary_fallback,
    }
}
