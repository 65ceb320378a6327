//! How the loop ended ([`End`]) and the typed outcome it means ([`dss::outcome::Outcome`]).

use dss::outcome::{self as oc, AbortCause, Outcome, OutcomeKind};
use dss_rig::RigStatus;

use crate::safety::{self, Interlock};

/// How the loop ended.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum End {
    Completed,
    Interlock(Interlock),
    /// The engine's checks stopped the test ([`Stepper::sample`]).
    Stopped(Outcome),
    StartFailed(String),
}

/// The outcome an interlock means.
pub(crate) fn interlock_kind(i: &Interlock) -> OutcomeKind {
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
        Interlock::LinkLoss { .. }
        | Interlock::RigClosed
        | Interlock::SendFailed
        | Interlock::ClockDrift { .. } => OutcomeKind::Aborted(AbortCause::Link),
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

/// The outcome of a test whose loop thread died (a panic) at about `at_s` with `message`:
/// aborted, loop failed (no sample after it was computed or sent).
pub(crate) fn loop_failed(at_s: f64, message: &str) -> Outcome {
    Outcome::stopped(
        OutcomeKind::Aborted(AbortCause::LoopFailed),
        at_s,
        format!("the real-time loop failed: {message}"),
    )
}

/// The test's outcome from how its loop ended (`stopped_at_s`: when; `last_s`: its last sample).
pub(crate) fn end_outcome(end: &End, stopped_at_s: Option<f64>, last_s: f64) -> Outcome {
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

impl End {
    /// The interlock's code for `summary.json`, if the test ended on one.
    pub(crate) fn interlock_code(&self) -> Option<String> {
        match self {
            End::Interlock(i) => Some(i.code().to_string()),
            End::StartFailed(_) => Some("start_failed".to_string()),
            End::Completed | End::Stopped(_) => None,
        }
    }

    /// The number of the interlock in the log's `interlock` column (0: none).
    pub(crate) fn interlock_number(&self) -> u32 {
        match self {
            End::Interlock(i) => i.number(),
            _ => 0,
        }
    }
}
