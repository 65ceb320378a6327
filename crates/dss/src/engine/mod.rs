//! The engine: steps numerical substructure, controller and rig once per sample and records
//! everything.
//!
//! The loop follows the sample timing of `docs/architecture.md`: at sample k the rig's measurement
//! is available; the numerical substructure *completes* step k with the ground acceleration and
//! `−f_p[k]`; the controller computes `u[k]`; the sample is recorded and checked; the rig holds
//! `u[k]` to the next instant and the numerical substructure *advances* explicitly. Nothing in the
//! loop allocates: the record's columns are reserved for the whole test beforehand.
//!
//! A test that diverges — a non-finite value anywhere, `|e|` or a displacement beyond the
//! configured limits, the rig reporting its stroke or force limit, lost tracking, an error that
//! grows after the excitation ([`monitor`]) — is stopped at once and marked unstable with the
//! time and the reason; every sample recorded so far is kept.
//!
//! The work of one sample (complete, control, record a row, check, advance) is [`Stepper`]'s, so
//! that the real-time runner of `dss-rt` runs exactly the same sample as [`run`] does, with its
//! own clock, rig link, safety interlocks and logging around it.

pub mod metrics;
pub mod monitor;
pub mod record;
pub mod schema;
pub mod stepper;

pub use record::{Layout, Record, RowSink, ch};
pub use schema::{Computed, Schema};
pub use stepper::{SampleOutcome, Stepper};

use dss_rig::{Rig, RigError};
use dss_structure::RealTimeStructure;

use crate::clock::Clock;
use crate::config::DivergenceLimits;
use crate::controller::Controller;

/// Why a test stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The test ran to the end without diverging.
    pub stable: bool,
    /// Time of the sample at which it was stopped (s).
    pub stopped_at_s: Option<f64>,
    /// What happened.
    pub reason: Option<String>,
}

/// The result of running a test.
#[derive(Debug, Clone)]
pub struct RunOutcome<R = Record> {
    /// Every sample recorded (up to and including the one that stopped the test), or what the
    /// sink of [`run_into`] kept of them.
    pub record: R,
    /// Stable or not, when, why.
    pub verdict: Verdict,
    /// Samples stepped.
    pub steps: usize,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
}

/// Errors that prevent a test from running at all (faults *during* a test are verdicts).
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The rig refused to start.
    #[error("the rig could not start: {0}")]
    RigStart(#[source] RigError),
    /// Mismatched sample times.
    #[error("sample times differ: numerical substructure {numerical} s, rig {rig} s")]
    SampleTime {
        /// Numerical substructure's step (s).
        numerical: f64,
        /// Rig's sample time (s).
        rig: f64,
    },
}

/// Run one substructured test over `ground_acc` (m/s², one value per sample), recording every
/// channel of every sample.
///
/// `progress(k, n)` is called every 1000 samples and at the end.
pub fn run(
    numerical: &mut dyn RealTimeStructure,
    controller: &mut dyn Controller,
    rig: &mut dyn Rig,
    clock: &mut dyn Clock,
    ground_acc: &[f64],
    limits: &DivergenceLimits,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunOutcome, EngineError> {
    run_into(
        numerical,
        controller,
        rig,
        clock,
        ground_acc,
        limits,
        progress,
        Record::for_test,
    )
}

/// [`run`], with the rows going into the sink `make_sink(layout, samples)` makes (a [`Record`],
/// or a streaming accumulator that keeps only what its caller needs, as `dss sweep`'s cells do).
#[allow(clippy::too_many_arguments)]
pub fn run_into<S: RowSink>(
    numerical: &mut dyn RealTimeStructure,
    controller: &mut dyn Controller,
    rig: &mut dyn Rig,
    clock: &mut dyn Clock,
    ground_acc: &[f64],
    limits: &DivergenceLimits,
    progress: &mut dyn FnMut(usize, usize),
    make_sink: impl FnOnce(Layout, usize) -> S,
) -> Result<RunOutcome<S>, EngineError> {
    let ts = rig.sample_time();
    let started = std::time::Instant::now();
    let mut stepper = Stepper::new(numerical, controller, limits, ts, ground_acc)?;
    let n = ground_acc.len();
    let mut record = make_sink(stepper.layout(), n);
    let mut row = vec![0.0; stepper.width()];
    let mut meas = rig.start().map_err(EngineError::RigStart)?;
    let mut verdict = Verdict {
        stable: true,
        stopped_at_s: None,
        reason: None,
    };
    let mut steps = 0;
    for (k, &ag) in ground_acc.iter().enumerate() {
        let t = k as f64 * ts;
        clock.wait_until(t);
        let truth = rig.truth();
        let sample = stepper.sample(k, ag, &meas, truth.as_ref(), &mut row);
        record.push_row(&row);
        steps = k + 1;
        if let Some(reason) = sample.stop {
            verdict = Verdict {
                stable: false,
                stopped_at_s: Some(t),
                reason: Some(reason),
            };
            break;
        }
        if k + 1 < n {
            match rig.step(sample.output.u) {
                Ok(m) => meas = m,
                Err(e) => {
                    verdict = Verdict {
                        stable: false,
                        stopped_at_s: Some(t),
                        reason: Some(format!("rig fault: {e}")),
                    };
                    break;
                }
            }
            stepper.advance();
        }
        if k % 1000 == 999 {
            progress(k + 1, n);
        }
    }
    let _ = rig.stop();
    progress(steps, n);
    Ok(RunOutcome {
        record,
        verdict,
        steps,
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}
