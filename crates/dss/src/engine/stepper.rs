//! [`Stepper`]: one sample of the substructured loop, shared by the offline engine ([`run`](super::run))
//! and the real-time runner of `dss-rt`.
//!
//! A sample k, in the order of `docs/architecture.md`: the numerical substructure *completes* step k
//! with the ground acceleration `d̈[k]` and the interface force `−f_p[k]`; the controller computes
//! `u[k]`; every channel of the sample is written into a row in the layout of
//! [`Record::for_test`](super::Record::for_test); the divergence checks run (non-finite values,
//! `|e|` and displacement limits, the rig's stroke and force flags, and the [`Monitor`]). After the
//! rig has been given `u[k]`, [`Stepper::advance`] moves the numerical substructure explicitly to
//! t_{k+1}. Who waits for the sample instant, talks to the rig and keeps the rows is the caller's
//! business: the offline engine keeps them in a [`Record`](super::Record), the real-time runner
//! pushes them through a lock-free ring buffer to its logging thread.
//!
//! [`Stepper::sample`] and [`Stepper::advance`] allocate nothing and have a fixed cost; only the
//! reason of a stop is formatted (once, when the test stops).
//!
//! The checks of a sample, in order (the first that fires is the [`Outcome`]):
//!
//! 1. a non-finite value in the loop: *diverged* (`non-finite`);
//! 2. the rig's `STROKE_LIMIT` or `FORCE_LIMIT` (with `limits.stop_on_rig_limits`): *rig limit*
//!    — the rig's capacity, not a divergence;
//! 3. the rig's `SENSOR_FAULT` (a clipped reading): *sensor fault* — the controller must not run
//!    on a clipped reading, so this stops the test always;
//! 4. `|e|` beyond `limits.max_error`, a displacement beyond `limits.max_displacement`:
//!    *diverged* (`error-limit`, `displacement-limit`);
//! 5. the [`Monitor`]: *tracking lost*, or *diverged* (`error-growth`).
//!
//! The rig's flags come before the error limits: a clipped reading or a piston at its end stop
//! makes the error large for a reason that is not the loop's.

use dss_rig::{Measurement, RigStatus, RigTruth};
use dss_structure::RealTimeStructure;

use super::EngineError;
use super::monitor::Monitor;
use super::record::{FIXED, Layout};
use crate::config::DivergenceLimits;
use crate::controller::{Controller, ControllerInput, ControllerOutput};
use crate::outcome::{
    DivergenceCause, Outcome, OutcomeKind, RigLimit, SensorFault, TrackingFigure,
};

/// What one sample produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleOutcome {
    /// What the controller saw.
    pub input: ControllerInput,
    /// What it computed (`u[k]` is the command to hand to the rig).
    pub output: ControllerOutput,
    /// `Some(outcome)` when a check fired: the test must stop at this sample.
    pub stop: Option<Outcome>,
}

/// The numerical substructure, the controller and the divergence monitor of one test, stepped one
/// sample at a time.
pub struct Stepper<'a> {
    numerical: &'a mut dyn RealTimeStructure,
    controller: &'a mut dyn Controller,
    monitor: Monitor,
    limits: DivergenceLimits,
    ts: f64,
    layout: Layout,
}

impl<'a> Stepper<'a> {
    /// A stepper for a test over `ground_acc` (one value per sample of `ts` seconds). Checks that
    /// the numerical substructure steps at `ts` and brings it and the controller to rest.
    ///
    /// # Errors
    /// [`EngineError::SampleTime`] when the numerical substructure's step differs from `ts`.
    pub fn new(
        numerical: &'a mut dyn RealTimeStructure,
        controller: &'a mut dyn Controller,
        limits: &DivergenceLimits,
        ts: f64,
        ground_acc: &[f64],
    ) -> Result<Self, EngineError> {
        if (numerical.dt() - ts).abs() > 1e-12 * ts {
            return Err(EngineError::SampleTime {
                numerical: numerical.dt(),
                rig: ts,
            });
        }
        let layout = Layout {
            dofs: numerical.dofs(),
            storeys: numerical.storey_drifts().len(),
        };
        numerical.reset();
        controller.reset();
        Ok(Self {
            numerical,
            controller,
            monitor: Monitor::new(*limits, ts, ground_acc),
            limits: *limits,
            ts,
            layout,
        })
    }

    /// The channel layout of the rows [`sample`](Self::sample) writes.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Number of values in a row: the fixed channels, then `x_j`, `a_j` per DOF, then drift and
    /// storey force per storey.
    pub fn width(&self) -> usize {
        FIXED.len() + 2 * self.layout.dofs + 2 * self.layout.storeys
    }

    /// Sample time (s).
    pub fn sample_time(&self) -> f64 {
        self.ts
    }

    /// The tracking check's figure so far ([`Monitor::tracking`]).
    pub fn tracking(&self) -> TrackingFigure {
        self.monitor.tracking()
    }

    /// The numerical substructure.
    pub fn numerical(&self) -> &dyn RealTimeStructure {
        &*self.numerical
    }

    /// Sample k: complete the numerical step with `ag` = `d̈[k]` and `meas` = the rig's
    /// measurement k, compute `u[k]`, write every channel into `row` (at least
    /// [`width`](Self::width) values; `truth` fills the `*_true` channels, NaN without one) and
    /// run the divergence checks.
    ///
    /// # Panics
    /// If `row` is shorter than [`width`](Self::width) (a programming error).
    pub fn sample(
        &mut self,
        k: usize,
        ag: f64,
        meas: &Measurement,
        truth: Option<&RigTruth>,
        row: &mut [f64],
    ) -> SampleOutcome {
        let t = k as f64 * self.ts;
        self.numerical.complete(ag, -meas.f_p);
        let kin = self.numerical.interface();
        let input = ControllerInput {
            t,
            ground_acc: ag,
            x_n: kin.x,
            v_n: kin.v,
            a_n: kin.a,
            x_p: meas.x_p,
            f_p: meas.f_p,
        };
        let out = self.controller.step(&input);
        let fixed = [
            t,
            ag,
            kin.x,
            kin.v,
            kin.a,
            meas.x_p,
            meas.f_p,
            out.u,
            out.e,
            out.sigma,
            out.sigma_dd,
            truth.map_or(f64::NAN, |r| r.x_p),
            truth.map_or(f64::NAN, |r| r.f_p),
            f64::from(meas.status.0),
        ];
        let (head, tail) = row.split_at_mut(FIXED.len());
        head.copy_from_slice(&fixed);
        // The layout, taken once from the numerical substructure: no calls for it per sample.
        let (n, s) = (self.layout.dofs, self.layout.storeys);
        tail[..n].copy_from_slice(self.numerical.displacements());
        tail[n..2 * n].copy_from_slice(self.numerical.accelerations());
        tail[2 * n..2 * n + s].copy_from_slice(self.numerical.storey_drifts());
        tail[2 * n + s..2 * n + 2 * s].copy_from_slice(self.numerical.storey_forces());
        let stop = check(
            &*self.numerical,
            &input,
            out.u,
            out.e,
            meas.status,
            &self.limits,
        )
        .map(|(kind, reason)| Outcome::stopped(kind, t, reason))
        .or_else(|| self.monitor.check(t, out.e, kin.x));
        SampleOutcome {
            input,
            output: out,
            stop,
        }
    }

    /// Explicit predictor of the numerical substructure to t_{k+1} (after the rig has `u[k]`).
    pub fn advance(&mut self) {
        self.numerical.advance();
    }
}

/// The checks of one sample but the monitor's; `Some((kind, reason))` stops the test.
fn check(
    numerical: &dyn RealTimeStructure,
    i: &ControllerInput,
    u: f64,
    e: f64,
    status: RigStatus,
    limits: &DivergenceLimits,
) -> Option<(OutcomeKind, String)> {
    let finite = [i.x_n, i.v_n, i.a_n, i.x_p, i.f_p, u, e];
    if finite.iter().any(|v| !v.is_finite())
        || numerical.displacements().iter().any(|v| !v.is_finite())
    {
        return Some((
            OutcomeKind::Diverged(DivergenceCause::NonFinite),
            "non-finite value (NaN or infinity) in the loop".to_string(),
        ));
    }
    if limits.stop_on_rig_limits {
        if status.contains(RigStatus::STROKE_LIMIT) {
            return Some((
                OutcomeKind::RigLimit(RigLimit::Stroke),
                format!(
                    "the rig reached its stroke limit (x_p = {:.2} mm, |e| = {:.3} mm)",
                    1e3 * i.x_p,
                    1e3 * e.abs()
                ),
            ));
        }
        if status.contains(RigStatus::FORCE_LIMIT) {
            return Some((
                OutcomeKind::RigLimit(RigLimit::Force),
                format!(
                    "the rig reached its force limit (f_p = {:.3} kN, |e| = {:.3} mm)",
                    1e-3 * i.f_p,
                    1e3 * e.abs()
                ),
            ));
        }
    }
    if status.contains(RigStatus::SENSOR_FAULT) {
        return Some((
            OutcomeKind::SensorFault {
                fault: SensorFault::Clipped,
                sensor: None,
            },
            format!(
                "a sensor reading was clipped at its converter's range (SENSOR_FAULT; x_p = {:.2} mm, f_p = {:.3} kN): the controller does not run on a clipped reading",
                1e3 * i.x_p,
                1e-3 * i.f_p
            ),
        ));
    }
    if e.abs() > limits.max_error {
        return Some((
            OutcomeKind::Diverged(DivergenceCause::ErrorLimit),
            format!(
                "|e| = {:.4} m exceeds limits.max_error = {} m",
                e.abs(),
                limits.max_error
            ),
        ));
    }
    let xmax = numerical
        .displacements()
        .iter()
        .fold(i.x_p.abs(), |m, x| m.max(x.abs()));
    if xmax > limits.max_displacement {
        return Some((
            OutcomeKind::Diverged(DivergenceCause::DisplacementLimit),
            format!(
                "a displacement of {xmax:.4} m exceeds limits.max_displacement = {} m",
                limits.max_displacement
            ),
        ));
    }
    None
}
