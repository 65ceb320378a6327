//! [`Outcome`]: how a test ended, in one vocabulary for the engine, the real-time runner, JSON,
//! text, figures and exit codes; and, beside it, the [`LinearVerdict`] of the loop and the
//! [`Remark`]s that qualify a completed test.
//!
//! | kind | cause | when | exit status |
//! |---|---|---|---|
//! | `completed` | — | the test ran to its end | 0 |
//! | `diverged` | `non-finite`, `error-limit`, `displacement-limit`, `error-growth` | a value in the loop is NaN or infinite; `\|e\|` beyond `limits.max_error`; a displacement beyond `limits.max_displacement`; the error grows after the excitation ended (`limits.max_growth_rate`) | 3 |
//! | `tracking-lost` | — | the RMS error over a window exceeds `limits.max_relative_error` times the RMS numerical displacement | 3 |
//! | `rig-limit` | `stroke`, `force` | the rig reported its stroke or force limit (`limits.stop_on_rig_limits`): the rig's capacity, not a divergence | 5 |
//! | `sensor-fault` | `clipped`, `non-finite`, `stuck`, `spike` | a sensor reading cannot be trusted (the rig's `SENSOR_FAULT`; the real-time sensor checks) | 4 |
//! | `aborted` | `interrupted`, `safety-interlock`, `rig-interlock`, `link`, `real-time-lost`, `rig-fault`, `start-failed` | Ctrl-C; an interlock of `[safety]`; the rig's own interlock; the link; the loop lost real time; the rig failed; the test could not start | 4 |
//!
//! Exit status 1 (bad input or error) and 2 (usage) are not outcomes: no test ran.
//!
//! In JSON (`summary.json`'s `outcome`) an outcome is one flat object:
//!
//! ```json
//! { "kind": "tracking-lost", "cause": null, "sensor": null, "at_s": 20.0,
//!   "reason": "tracking lost: RMS error 6.10 mm is 63 % of …" }
//! ```
//!
//! `cause` is `null` for the kinds without one; `sensor` (`displacement` or `force`) is given for
//! a sensor fault when the rig says which sensor, else `null`; `at_s` is the time of the sample
//! at which the test stopped, or its last sample when it completed.

use serde::{Serialize, Serializer};

/// Exit status of the `dss` binary for each outcome (and for the errors that are not outcomes).
pub mod exit {
    /// The command did its job; the test, if one ran, completed.
    pub const OK: u8 = 0;
    /// Bad input, an unreadable file or an internal error: no test ran (or it could not finish).
    pub const ERROR: u8 = 1;
    /// Wrong command-line usage.
    pub const USAGE: u8 = 2;
    /// The test diverged or lost tracking and was stopped.
    pub const DIVERGED: u8 = 3;
    /// The test was aborted (Ctrl-C, an interlock, the link, a fault) or stopped on a sensor fault.
    pub const ABORTED: u8 = 4;
    /// The test was stopped because the rig reached its stroke or force limit.
    pub const RIG_LIMIT: u8 = 5;
}

/// Why a test diverged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DivergenceCause {
    /// A value in the loop is NaN or infinite.
    NonFinite,
    /// `|e|` beyond `limits.max_error`.
    ErrorLimit,
    /// A displacement beyond `limits.max_displacement`.
    DisplacementLimit,
    /// The error grows after the excitation ended (`limits.max_growth_rate`).
    ErrorGrowth,
}

/// Which limit of the rig was reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RigLimit {
    /// The stroke (end stops).
    Stroke,
    /// The force rating.
    Force,
}

/// What is wrong with a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorFault {
    /// The signal was beyond the converter's range: the reading was clipped.
    Clipped,
    /// The reading is NaN or infinite.
    NonFinite,
    /// The reading is frozen while the command moves.
    Stuck,
    /// The reading jumped further in one sample than plausible.
    Spike,
}

/// Which sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sensor {
    /// The displacement transducer (x_p).
    Displacement,
    /// The load cell (f_p).
    Force,
}

/// Why a test was aborted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AbortCause {
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// An interlock of `[safety]` (stroke, force, velocity, tracking error).
    SafetyInterlock,
    /// The rig's own (hydraulic) interlock or watchdog.
    RigInterlock,
    /// The link to the rig: lost measurements, the rig closed the session, a send failed.
    Link,
    /// The loop reached a sample too late: it lost real time.
    RealTimeLost,
    /// The rig reported an error.
    RigFault,
    /// The test could not start.
    StartFailed,
    /// The log could not be written (disk full, I/O error): a test that cannot be recorded is
    /// stopped.
    LogFailed,
    /// dss's own real-time loop failed (a panic: a defect in dss, reported with its message);
    /// the loop stopped at the last sample it reached.
    LoopFailed,
}

/// What kind of end, with its typed cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutcomeKind {
    /// The test ran to its end.
    Completed,
    /// The test diverged and was stopped.
    Diverged(DivergenceCause),
    /// The loop lost tracking (the error comparable to the response) and was stopped.
    TrackingLost,
    /// The rig reached its stroke or force limit: the test was stopped, not diverged.
    RigLimit(RigLimit),
    /// A sensor reading could not be trusted: the test was stopped.
    SensorFault {
        /// What is wrong.
        fault: SensorFault,
        /// Which sensor, when known.
        sensor: Option<Sensor>,
    },
    /// The test was aborted.
    Aborted(AbortCause),
}

impl OutcomeKind {
    /// The kind's name in files and text (`completed`, `diverged`, `tracking-lost`, `rig-limit`,
    /// `sensor-fault`, `aborted`).
    pub fn name(&self) -> &'static str {
        match self {
            OutcomeKind::Completed => "completed",
            OutcomeKind::Diverged(_) => "diverged",
            OutcomeKind::TrackingLost => "tracking-lost",
            OutcomeKind::RigLimit(_) => "rig-limit",
            OutcomeKind::SensorFault { .. } => "sensor-fault",
            OutcomeKind::Aborted(_) => "aborted",
        }
    }

    /// The cause's name (`null` in JSON for the kinds without one).
    pub fn cause(&self) -> Option<&'static str> {
        Some(match self {
            OutcomeKind::Completed | OutcomeKind::TrackingLost => return None,
            OutcomeKind::Diverged(c) => match c {
                DivergenceCause::NonFinite => "non-finite",
                DivergenceCause::ErrorLimit => "error-limit",
                DivergenceCause::DisplacementLimit => "displacement-limit",
                DivergenceCause::ErrorGrowth => "error-growth",
            },
            OutcomeKind::RigLimit(l) => match l {
                RigLimit::Stroke => "stroke",
                RigLimit::Force => "force",
            },
            OutcomeKind::SensorFault { fault, .. } => match fault {
                SensorFault::Clipped => "clipped",
                SensorFault::NonFinite => "non-finite",
                SensorFault::Stuck => "stuck",
                SensorFault::Spike => "spike",
            },
            OutcomeKind::Aborted(a) => match a {
                AbortCause::Interrupted => "interrupted",
                AbortCause::SafetyInterlock => "safety-interlock",
                AbortCause::RigInterlock => "rig-interlock",
                AbortCause::Link => "link",
                AbortCause::RealTimeLost => "real-time-lost",
                AbortCause::RigFault => "rig-fault",
                AbortCause::StartFailed => "start-failed",
                AbortCause::LogFailed => "log-failed",
                AbortCause::LoopFailed => "loop-failed",
            },
        })
    }

    /// The kind named by [`name`](Self::name), [`cause`](Self::cause) and
    /// [`sensor`](Self::sensor)'s names (as in `summary.json`), if they name one: how an
    /// outcome told in words (the link's Bye, a file) is read back.
    pub fn from_names(kind: &str, cause: Option<&str>, sensor: Option<&str>) -> Option<Self> {
        let sensor = match sensor {
            None => None,
            Some("displacement") => Some(Sensor::Displacement),
            Some("force") => Some(Sensor::Force),
            Some(_) => return None,
        };
        let k = match (kind, cause) {
            ("completed", None) => OutcomeKind::Completed,
            ("tracking-lost", None) => OutcomeKind::TrackingLost,
            ("diverged", Some(c)) => OutcomeKind::Diverged(match c {
                "non-finite" => DivergenceCause::NonFinite,
                "error-limit" => DivergenceCause::ErrorLimit,
                "displacement-limit" => DivergenceCause::DisplacementLimit,
                "error-growth" => DivergenceCause::ErrorGrowth,
                _ => return None,
            }),
            ("rig-limit", Some(c)) => OutcomeKind::RigLimit(match c {
                "stroke" => RigLimit::Stroke,
                "force" => RigLimit::Force,
                _ => return None,
            }),
            ("sensor-fault", Some(c)) => OutcomeKind::SensorFault {
                fault: match c {
                    "clipped" => SensorFault::Clipped,
                    "non-finite" => SensorFault::NonFinite,
                    "stuck" => SensorFault::Stuck,
                    "spike" => SensorFault::Spike,
                    _ => return None,
                },
                sensor,
            },
            ("aborted", Some(c)) => OutcomeKind::Aborted(match c {
                "interrupted" => AbortCause::Interrupted,
                "safety-interlock" => AbortCause::SafetyInterlock,
                "rig-interlock" => AbortCause::RigInterlock,
                "link" => AbortCause::Link,
                "real-time-lost" => AbortCause::RealTimeLost,
                "rig-fault" => AbortCause::RigFault,
                "start-failed" => AbortCause::StartFailed,
                "log-failed" => AbortCause::LogFailed,
                "loop-failed" => AbortCause::LoopFailed,
                _ => return None,
            }),
            _ => return None,
        };
        (k.sensor() == sensor).then_some(k)
    }

    /// The sensor of a sensor fault, when known.
    pub fn sensor(&self) -> Option<Sensor> {
        match self {
            OutcomeKind::SensorFault { sensor, .. } => *sensor,
            _ => None,
        }
    }

    /// The exit status of the `dss` binary for this kind ([`exit`]).
    pub fn exit_status(&self) -> u8 {
        match self {
            OutcomeKind::Completed => exit::OK,
            OutcomeKind::Diverged(_) | OutcomeKind::TrackingLost => exit::DIVERGED,
            OutcomeKind::RigLimit(_) => exit::RIG_LIMIT,
            OutcomeKind::SensorFault { .. } | OutcomeKind::Aborted(_) => exit::ABORTED,
        }
    }
}

/// How a test ended: the kind, when, and why in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// What kind of end.
    pub kind: OutcomeKind,
    /// The time of the sample at which the test stopped, or of its last sample (s).
    pub at_s: f64,
    /// What happened, for a human.
    pub reason: String,
}

impl Outcome {
    /// A test that ran to its end at `at_s` (its last sample).
    pub fn completed(at_s: f64) -> Self {
        Outcome {
            kind: OutcomeKind::Completed,
            at_s,
            reason: format!("ran to its end ({at_s:.3} s)"),
        }
    }

    /// A test stopped at `at_s` for `reason`.
    pub fn stopped(kind: OutcomeKind, at_s: f64, reason: impl Into<String>) -> Self {
        Outcome {
            kind,
            at_s,
            reason: reason.into(),
        }
    }

    /// The test ran to its end.
    pub fn is_completed(&self) -> bool {
        self.kind == OutcomeKind::Completed
    }

    /// When it was stopped early (`None` when it completed).
    pub fn stopped_at_s(&self) -> Option<f64> {
        (!self.is_completed()).then_some(self.at_s)
    }

    /// The exit status of the `dss` binary ([`exit`]).
    pub fn exit_status(&self) -> u8 {
        self.kind.exit_status()
    }

    /// For text and figure titles: `completed`, or e.g. `RIG LIMIT (stroke) at 12.345 s`.
    pub fn headline(&self) -> String {
        if self.is_completed() {
            return "completed".to_string();
        }
        let name = self.kind.name().replace('-', " ").to_uppercase();
        match self.kind.cause() {
            Some(c) => format!("{name} ({c}) at {:.3} s", self.at_s),
            None => format!("{name} at {:.3} s", self.at_s),
        }
    }
}

impl Serialize for Outcome {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Wire<'a> {
            kind: &'static str,
            cause: Option<&'static str>,
            sensor: Option<Sensor>,
            at_s: f64,
            reason: &'a str,
        }
        Wire {
            kind: self.kind.name(),
            cause: self.kind.cause(),
            sensor: self.kind.sensor(),
            at_s: self.at_s,
            reason: &self.reason,
        }
        .serialize(s)
    }
}

/// The linear stability verdict of the loop that ran, from `dss analyze stability`
/// (`dss_analysis::stability`), beside the test's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearVerdict {
    /// The linearised loop is stable at the configured delay.
    pub stable: bool,
    /// Its critical delay (s): 0 when unstable without delay, `null` when stable for every delay
    /// searched.
    pub tau_cr_s: Option<f64>,
    /// The configured delay τ (s).
    pub delay_s: f64,
    /// What was analysed (e.g. `sampled loop, initial stiffnesses`).
    pub analysis: String,
}

/// The fraction of the reference's peak |x_n| beyond which a completed test is
/// [`Remark::FarFromReference`]: max |x_n − x_n,ref| > 0.2 · max |x_n,ref|.
pub const FAR_FROM_REFERENCE: f64 = 0.2;

/// What qualifies a completed test (`summary.json`'s `remarks`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Remark {
    /// The test completed although the linear analysis says its loop is unstable.
    LinearlyUnstable,
    /// … and a hysteretic substructure bounded the oscillation (a limit cycle).
    BoundedByHysteresis,
    /// The test completed, but max |x_n − x_n,ref| exceeds [`FAR_FROM_REFERENCE`] of the
    /// reference's peak.
    FarFromReference,
}

impl Remark {
    /// In words (`linearly unstable`, `bounded by hysteresis`, `far from the reference`).
    pub fn text(self) -> &'static str {
        match self {
            Remark::LinearlyUnstable => "linearly unstable",
            Remark::BoundedByHysteresis => "bounded by hysteresis",
            Remark::FarFromReference => "far from the reference",
        }
    }
}

/// The remarks on a test: `outcome`, its `linear` verdict, whether a substructure is
/// `hysteretic`, and max |x_n − x_n,ref| over the reference's peak (`relative_to_reference`).
pub fn remarks(
    outcome: &Outcome,
    linear: Option<&LinearVerdict>,
    hysteretic: bool,
    relative_to_reference: Option<f64>,
) -> Vec<Remark> {
    let mut out = Vec::new();
    if !outcome.is_completed() {
        return out;
    }
    if linear.is_some_and(|l| !l.stable) {
        out.push(Remark::LinearlyUnstable);
        if hysteretic {
            out.push(Remark::BoundedByHysteresis);
        }
    }
    if relative_to_reference.is_some_and(|r| r > FAR_FROM_REFERENCE) {
        out.push(Remark::FarFromReference);
    }
    out
}

/// The tracking check's figure: the worst ratio of RMS error to RMS numerical displacement over
/// the windows of `limits.window` seconds whose RMS error exceeded `limits.error_floor` (the
/// windows the check judges), and where it was.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TrackingFigure {
    /// The worst ratio (`null` when no window's RMS error exceeded the floor).
    pub worst_relative_error: Option<f64>,
    /// Its window's start (s).
    pub window_start_s: Option<f64>,
    /// Its window's end (s).
    pub window_end_s: Option<f64>,
    /// The threshold: `limits.max_relative_error`.
    pub max_relative_error: f64,
    /// Windows judged (RMS error above the floor) of all complete windows.
    pub windows_judged: usize,
    /// Complete windows.
    pub windows: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_kinds() -> Vec<OutcomeKind> {
        use OutcomeKind as K;
        vec![
            K::Completed,
            K::Diverged(DivergenceCause::NonFinite),
            K::Diverged(DivergenceCause::ErrorLimit),
            K::Diverged(DivergenceCause::DisplacementLimit),
            K::Diverged(DivergenceCause::ErrorGrowth),
            K::TrackingLost,
            K::RigLimit(RigLimit::Stroke),
            K::RigLimit(RigLimit::Force),
            K::SensorFault {
                fault: SensorFault::Clipped,
                sensor: None,
            },
            K::SensorFault {
                fault: SensorFault::NonFinite,
                sensor: Some(Sensor::Force),
            },
            K::Aborted(AbortCause::Interrupted),
            K::Aborted(AbortCause::Link),
        ]
    }

    #[test]
    fn exit_status_per_kind() {
        for k in all_kinds() {
            let want = match k.name() {
                "completed" => 0,
                "diverged" | "tracking-lost" => 3,
                "sensor-fault" | "aborted" => 4,
                "rig-limit" => 5,
                other => panic!("unknown kind {other}"),
            };
            assert_eq!(k.exit_status(), want, "{k:?}");
        }
        // A rig-limit stop is not a divergence.
        assert_ne!(
            OutcomeKind::RigLimit(RigLimit::Stroke).exit_status(),
            exit::DIVERGED
        );
    }

    #[test]
    fn kinds_are_read_back_from_their_names() {
        use OutcomeKind as K;
        let mut kinds = all_kinds();
        for c in [
            AbortCause::SafetyInterlock,
            AbortCause::RigInterlock,
            AbortCause::RealTimeLost,
            AbortCause::RigFault,
            AbortCause::StartFailed,
            AbortCause::LogFailed,
            AbortCause::LoopFailed,
        ] {
            kinds.push(K::Aborted(c));
        }
        for fault in [SensorFault::Stuck, SensorFault::Spike] {
            kinds.push(K::SensorFault {
                fault,
                sensor: Some(Sensor::Displacement),
            });
        }
        for k in kinds {
            let s = k.sensor().map(|s| match s {
                Sensor::Displacement => "displacement",
                Sensor::Force => "force",
            });
            assert_eq!(K::from_names(k.name(), k.cause(), s), Some(k), "{k:?}");
        }
        assert_eq!(K::from_names("aborted", None, None), None);
        assert_eq!(K::from_names("completed", Some("link"), None), None);
        assert_eq!(K::from_names("aborted", Some("link"), Some("force")), None);
        assert_eq!(K::from_names("exploded", None, None), None);
    }

    #[test]
    fn json_is_one_flat_object() {
        let o = Outcome::stopped(
            OutcomeKind::SensorFault {
                fault: SensorFault::Clipped,
                sensor: Some(Sensor::Displacement),
            },
            1.5,
            "the LVDT clipped",
        );
        let v = serde_json::to_value(&o).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"kind": "sensor-fault", "cause": "clipped",
                "sensor": "displacement", "at_s": 1.5, "reason": "the LVDT clipped"})
        );
        let v = serde_json::to_value(Outcome::completed(40.0)).unwrap();
        assert_eq!(v["kind"], "completed");
        assert!(v["cause"].is_null() && v["sensor"].is_null());
        assert_eq!(v["at_s"], 40.0);
        for k in all_kinds() {
            let v = serde_json::to_value(Outcome::stopped(k, 1.0, "x")).unwrap();
            assert_eq!(v["kind"], k.name());
        }
    }

    #[test]
    fn headline_names_the_kind_and_cause() {
        let o = Outcome::stopped(OutcomeKind::RigLimit(RigLimit::Stroke), 12.3456, "r");
        assert_eq!(o.headline(), "RIG LIMIT (stroke) at 12.346 s");
        assert_eq!(o.stopped_at_s(), Some(12.3456));
        let o = Outcome::stopped(OutcomeKind::TrackingLost, 20.0, "r");
        assert_eq!(o.headline(), "TRACKING LOST at 20.000 s");
        assert_eq!(Outcome::completed(3.0).headline(), "completed");
        assert_eq!(Outcome::completed(3.0).stopped_at_s(), None);
    }

    #[test]
    fn remarks_qualify_only_a_completed_test() {
        let lin = LinearVerdict {
            stable: false,
            tau_cr_s: Some(0.002),
            delay_s: 0.006,
            analysis: "test".into(),
        };
        let done = Outcome::completed(40.0);
        assert_eq!(
            remarks(&done, Some(&lin), true, Some(0.9)),
            vec![
                Remark::LinearlyUnstable,
                Remark::BoundedByHysteresis,
                Remark::FarFromReference
            ]
        );
        assert_eq!(
            remarks(&done, Some(&lin), false, Some(0.1)),
            vec![Remark::LinearlyUnstable]
        );
        assert!(remarks(&done, None, true, Some(FAR_FROM_REFERENCE)).is_empty());
        let stopped = Outcome::stopped(OutcomeKind::TrackingLost, 20.0, "r");
        assert!(remarks(&stopped, Some(&lin), true, Some(0.9)).is_empty());
    }
}
