//! The test's two threads: the real-time loop ([`super::state`]) on its own thread, the logger
//! beside it, and the calling thread reporting progress until the loop ends.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use dss::TestConfig;
use dss::controller::Controller;
use dss_structure::RealTimeStructure;

use super::log::{self, RowObserver, panic_message};
use super::state::{LoopInput, LoopOutput, realtime_loop};
use crate::config::RtSettings;
use crate::links::LabLink;
use crate::logger::{self, Columns, Keep, LogFile, LogOutcome};
use crate::sched;

/// What the two threads of a test need.
pub(super) struct Threads<'a> {
    pub cfg: &'a TestConfig,
    pub settings: &'a RtSettings,
    pub numerical: &'a mut dyn RealTimeStructure,
    pub controller: &'a mut dyn Controller,
    pub link: &'a mut dyn LabLink,
    pub ground: &'a [f64],
    pub stop: &'a AtomicBool,
    pub alloc_probe: Option<fn() -> u64>,
    /// The log's columns, its file, and what the record keeps.
    pub columns: &'a Columns,
    pub file: LogFile,
    pub keep: Keep,
}

/// The loop thread died (a panic) or could not be started.
#[derive(Debug)]
pub(super) struct LoopFailed {
    /// The panic's message.
    pub message: String,
    /// The last sample the loop reported reaching.
    pub sample: usize,
}

/// Run the loop and the logger to the end of the test; `progress(k, n)` about ten times a
/// second meanwhile. The loop's figures, or how it failed; the log's.
pub(super) fn run(
    t: Threads<'_>,
    progress: &(dyn Fn(usize, usize) + Sync),
    observer: &mut dyn RowObserver,
) -> (Result<LoopOutput, LoopFailed>, Result<LogOutcome, String>) {
    let Threads {
        cfg,
        settings,
        numerical,
        controller,
        link,
        ground,
        stop,
        alloc_probe,
        columns,
        file,
        keep,
    } = t;
    let ts = cfg.sample_time;
    let n = ground.len();
    let width = columns.width();
    let rows = (settings.realtime.log_buffer / ts).ceil() as usize + 16;
    let (producer, consumer) = log::ring(rows, width);
    let position = AtomicUsize::new(0);
    // Raised by the logger when a write fails; the loop then stops the test.
    let log_failed = AtomicBool::new(false);
    // This thread (progress, then the results) keeps off the loop's CPU while the loop runs.
    let saved = sched::SavedAffinity::save();
    if let Some(c) = settings.thread_setup().cpu {
        sched::avoid_cpu(c);
    }
    let ended = std::thread::scope(|s| {
        let log_failed = &log_failed;
        let loop_cpu = settings.thread_setup().cpu;
        let logger = s.spawn(move || {
            if let Some(c) = loop_cpu {
                sched::avoid_cpu(c);
            }
            logger::run_observed(consumer, columns, file, keep, log_failed, observer)
        });
        let input = LoopInput {
            numerical,
            controller,
            link,
            ground,
            limits: &cfg.limits,
            settings,
            producer,
            width,
            stop,
            log_failed,
            progress: &position,
            alloc_probe,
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
                h.join().map_err(|p| LoopFailed {
                    message: panic_message(&p),
                    sample: position.load(Ordering::Relaxed),
                })
            }
            Err(e) => Err(LoopFailed {
                message: format!("the loop thread could not be started: {e}"),
                sample: 0,
            }),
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
    ended
}
