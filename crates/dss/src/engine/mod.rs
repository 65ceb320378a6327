//! The engine: steps numerical substructure, controller and rig once per sample and records
//! everything.
//!
//! The loop follows the sample timing of `docs/architecture.md`: at sample k the rig's measurement
//! is available; the numerical substructure *completes* step k with the ground acceleration and
//! `−f_p[k]`; the controller computes `u[k]`; the sample is recorded and checked; the rig holds
//! `u[k]` to the next instant and the numerical substructure *advances* explicitly. Nothing in the
//! loop allocates: the record's columns are reserved for the whole test beforehand.
//!
//! A test is stopped at once, with a typed [`Outcome`] (its kind, time and reason), when it
//! diverges (a non-finite value anywhere, `|e|` or a displacement beyond the configured limits,
//! an error that grows after the excitation), loses tracking ([`monitor`]), reaches the rig's
//! stroke or force limit, or a sensor reading is clipped; the order of the checks is
//! [`stepper`]'s. Every sample recorded so far is kept, the one that stopped the test included —
//! except a sample with a non-finite value: the record then ends at the last finite sample, so
//! that the outputs and figures of a test that diverged to infinity are complete and finite.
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
use crate::outcome::{AbortCause, DivergenceCause, Outcome, OutcomeKind, TrackingFigure};

/// The result of running a test.
#[derive(Debug, Clone)]
pub struct RunOutcome<R = Record> {
    /// Every sample recorded (up to and including the one that stopped the test, unless that
    /// one had a non-finite value), or what the sink of [`run_into`] kept of them.
    pub record: R,
    /// How it ended: kind, when, why.
    pub outcome: Outcome,
    /// The tracking check's figure (the worst window it judged).
    pub tracking: TrackingFigure,
    /// Samples stepped.
    pub steps: usize,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
}

/// Errors that prevent a test from running at all (faults *during* a test are outcomes).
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
    let mut outcome = Outcome::completed((n.max(1) - 1) as f64 * ts);
    let mut steps = 0;
    for (k, &ag) in ground_acc.iter().enumerate() {
        let t = k as f64 * ts;
        clock.wait_until(t);
        let truth = rig.truth();
        let sample = stepper.sample(k, ag, &meas, truth.as_ref(), &mut row);
        if let Some(stop) = sample.stop {
            if stop.kind != OutcomeKind::Diverged(DivergenceCause::NonFinite) {
                record.push_row(&row);
            }
            steps = k + 1;
            outcome = stop;
            break;
        }
        record.push_row(&row);
        steps = k + 1;
        if k + 1 < n {
            match rig.step(sample.output.u) {
                Ok(m) => meas = m,
                Err(e) => {
                    outcome = Outcome::stopped(
                        OutcomeKind::Aborted(AbortCause::RigFault),
                        t,
                        format!("rig fault: {e}"),
                    );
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
        outcome,
        tracking: stepper.tracking(),
        steps,
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dss_rig::{Measurement, RigTruth, VirtualRig};

    /// The virtual rig, whose load cell reads +∞ from sample `at` on.
    struct InfiniteAfter {
        inner: VirtualRig,
        k: usize,
        at: usize,
    }

    impl Rig for InfiniteAfter {
        fn sample_time(&self) -> f64 {
            self.inner.sample_time()
        }
        fn start(&mut self) -> Result<Measurement, RigError> {
            self.k = 0;
            self.inner.start()
        }
        fn step(&mut self, u: f64) -> Result<Measurement, RigError> {
            self.k += 1;
            let mut m = self.inner.step(u)?;
            if self.k >= self.at {
                m.f_p = f64::INFINITY;
            }
            Ok(m)
        }
        fn truth(&self) -> Option<RigTruth> {
            self.inner.truth()
        }
    }

    #[test]
    fn a_divergence_to_infinity_keeps_every_finite_sample_and_writes_the_outputs() {
        let text = include_str!("../../../../examples/enokida2016.toml");
        let cfg = crate::TestConfig::from_toml(
            text,
            "examples/enokida2016.toml",
            std::path::Path::new("."),
            &[
                "duration=0.5".to_string(),
                "reference.enabled=false".to_string(),
            ],
        )
        .unwrap();
        let mut sim = crate::simulate(&cfg, &mut |_, _| {}).unwrap();
        let ts = cfg.sample_time;
        let mut controller =
            crate::simulation::build_controller(&cfg, sim.design.as_ref()).unwrap();
        let mut numerical =
            dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, ts).unwrap();
        let mut rig = InfiniteAfter {
            inner: VirtualRig::new(&cfg.rig).unwrap(),
            k: 0,
            at: 200,
        };
        let out = run(
            numerical.as_mut(),
            controller.as_mut(),
            &mut rig,
            &mut crate::clock::VirtualClock::new(),
            &sim.motion.acc,
            &cfg.limits,
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(
            out.outcome.kind,
            OutcomeKind::Diverged(DivergenceCause::NonFinite)
        );
        assert!(
            (out.outcome.at_s - 200.0 * ts).abs() < 1e-12,
            "{:?}",
            out.outcome
        );
        // The non-finite sample is dropped: the record ends at the last finite one.
        assert_eq!(out.steps, 201);
        assert_eq!(out.record.len(), 200);
        for i in [ch::T, ch::X_N, ch::X_P, ch::F_P, ch::U, ch::E] {
            assert!(out.record.column(i).iter().all(|v| v.is_finite()), "{i}");
        }
        // Every output is written, figures too.
        sim.summary = crate::simulation::summarise(&cfg, &sim.motion, &out, None);
        sim.outcome = out;
        assert!(sim.summary.peak_f_p_N.is_finite());
        let dir = tempfile::tempdir().unwrap();
        let files = crate::output::write_all(&sim, dir.path(), true).unwrap();
        assert!(files.len() >= 6, "{files:?}");
        let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 200);
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["outcome"]["kind"], "diverged");
        assert_eq!(json["outcome"]["cause"], "non-finite");
    }
}
