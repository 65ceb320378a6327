//! The log of a real-time test and the summary of a run: the log's columns, the ring to the
//! logging thread, `summary.json` (with its fallback), and the summary of a run without a test.

use std::fs::File;
use std::path::{Path, PathBuf};

use dss::engine::schema::Kind;
use dss::engine::{Computed, Record, Schema};
use dss::outcome::{AbortCause, Outcome, OutcomeKind};

use super::{EXTRA, Fallback, RunOptions, RunReport};
use crate::RtError;
use crate::logger::Columns;
pub use crate::logger::RowObserver;
use crate::safety::Interlock;
use crate::summary::{Check, DryRun, LinkSummary, RigSummary, RtSummary, RunMode};

/// The ring to the logging thread, room for `rows` rows of `width` values, every page touched
/// now so that the loop never takes a first-touch page fault.
pub(crate) fn ring(rows: usize, width: usize) -> (rtrb::Producer<f64>, rtrb::Consumer<f64>) {
    let (mut producer, mut consumer) = rtrb::RingBuffer::<f64>::new(rows * width);
    if let Ok(chunk) = producer.write_chunk_uninit(rows * width) {
        chunk.fill_from_iter(std::iter::repeat(0.0));
    }
    if let Ok(chunk) = consumer.read_chunk(rows * width) {
        chunk.commit_all();
    }
    (producer, consumer)
}

/// The end of a run without a test (a dry run, a failed check, Ctrl-C during the dry run):
/// `summary.json` with the checks.
#[allow(clippy::too_many_arguments)]
pub(crate) fn without_test(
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
pub(crate) fn interrupted(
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
pub(crate) fn save_summary(
    dir: &Path,
    s: &RtSummary,
    files: &mut Vec<PathBuf>,
) -> Option<Fallback> {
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

pub(crate) fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".to_string())
}

/// Write `s` to `path` whole or not at all: into a temporary file beside it, synced, then
/// renamed (a full disk leaves no truncated JSON behind).
pub(crate) fn write_summary(path: &Path, s: &RtSummary) -> Result<PathBuf, RtError> {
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
