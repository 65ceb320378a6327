//! [`RigError`]: what can go wrong when building or driving a rig.

use crate::RigStatus;
use thiserror::Error;

/// Errors of the rig seam: invalid specifications, invalid commands and (for real rigs) link
/// failures. No rig method panics on user-dependent input; this type says what was wrong and what
/// was expected.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum RigError {
    /// A value of the rig specification is not physical or not supported. `key` is the full key
    /// path in the test description (e.g. `rig.specimen.mass`), `reason` says what was expected.
    #[error("{key}: {reason}")]
    InvalidSpec {
        /// Full key path, e.g. `rig.specimen.mass`.
        key: String,
        /// What was wrong and what is expected, e.g. `must be a positive finite number, got -1`.
        reason: String,
    },
    /// The rig specification could not be parsed (TOML syntax, unknown key, wrong type).
    #[error("rig specification could not be read: {0}")]
    Parse(String),
    /// The command was NaN or infinite. Commands are actuator displacements in metres.
    #[error(
        "command u = {value} at sample {sample} is not finite: the command must be a finite actuator displacement in metres"
    )]
    NonFiniteCommand {
        /// Index k of the sample whose command was rejected.
        sample: u64,
        /// The offending value.
        value: f64,
    },
    /// `step` was called on a rig that is not running (before `start`, or after `stop`).
    #[error("the rig is not running: call start() before step() (and again after stop())")]
    NotStarted,
    /// The link to a remote rig failed (real rigs only).
    #[error("link to the rig failed: {0}")]
    Link(String),
    /// A remote rig did not answer in time (real rigs only).
    #[error("the rig did not answer within {waited} s")]
    Timeout {
        /// How long the caller waited (s).
        waited: f64,
    },
    /// The rig tripped and cannot continue (real rigs only), with the status that tripped it.
    #[error("the rig tripped ({status}): {reason}")]
    Tripped {
        /// The status flags at the trip.
        status: RigStatus,
        /// Why the rig tripped.
        reason: String,
    },
}

impl RigError {
    /// Shorthand for [`RigError::InvalidSpec`].
    pub fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        RigError::InvalidSpec {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

impl From<dss_check::Invalid> for RigError {
    fn from(e: dss_check::Invalid) -> Self {
        RigError::InvalidSpec {
            key: e.key,
            reason: e.reason,
        }
    }
}
