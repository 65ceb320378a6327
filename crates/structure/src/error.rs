//! Typed errors of `dss-structure`.

use thiserror::Error;

/// Everything that can go wrong when describing, building or solving a numerical substructure.
///
/// Each variant says what was wrong and what was expected; configuration errors name the
/// offending field with its path inside the spec (e.g. `storeys[0].hysteresis.d2`).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StructureError {
    /// A configuration value is out of range or inconsistent with another one.
    #[error("{field}: {reason}")]
    InvalidField {
        /// Path of the field inside the spec, e.g. `storeys[0].hysteresis.d2`.
        field: String,
        /// What was wrong and what was expected.
        reason: String,
    },
    /// The time step exceeds the stability limit of the explicit integrator for the linearised
    /// model.
    #[error(
        "time step {dt} s is beyond the stability limit of {method}: {condition} \
         (highest natural frequency {omega_max:.6} rad/s gives a limit of dt <= {dt_max:.6e} s)"
    )]
    UnstableTimeStep {
        /// Integrator name.
        method: &'static str,
        /// The requested time step (s).
        dt: f64,
        /// The largest stable time step (s).
        dt_max: f64,
        /// Highest natural frequency of the linearised model (rad/s).
        omega_max: f64,
        /// The stability condition, in words.
        condition: &'static str,
    },
    /// A time step that is not a positive finite number.
    #[error("time step must be a positive finite number of seconds, got {0}")]
    InvalidTimeStep(f64),
    /// Input series of inconsistent lengths.
    #[error("{what}: expected {expected} samples, got {got}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// Expected number of samples.
        expected: usize,
        /// Received number of samples.
        got: usize,
    },
    /// A non-finite input sample.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFiniteInput {
        /// Which input.
        what: &'static str,
        /// Sample index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The Newton–Raphson iterations of the implicit Newmark scheme did not converge, even on
    /// the smallest sub-step.
    #[error(
        "implicit Newmark: Newton-Raphson did not converge at step {step} (t = {time} s) within \
         {iterations} iterations, even after halving the step {halvings} times (last displacement \
         increment {increment:.3e} of the displacement scale, tolerance {tolerance:.3e}); raise \
         the iteration cap or the tolerance"
    )]
    NoConvergence {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// The iteration cap (per sub-step).
        iterations: usize,
        /// Halvings of the step tried.
        halvings: usize,
        /// Last displacement increment, relative to the step's displacement scale.
        increment: f64,
        /// Tolerance that was asked for (relative).
        tolerance: f64,
    },
    /// The response became non-finite (an unstable or diverging simulation).
    #[error("the response became non-finite at step {step} (t = {time} s)")]
    Diverged {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
    },
    /// The eigenvalue problem of the linearised model could not be solved.
    #[error("modal analysis failed: {0}")]
    Modal(String),
}

impl StructureError {
    /// A new [`StructureError::InvalidField`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        StructureError::InvalidField {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Prefix the field path of an [`StructureError::InvalidField`] (e.g. with `storeys[0].hysteresis`).
    /// Other variants are returned unchanged.
    #[must_use]
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            StructureError::InvalidField { field, reason } => StructureError::InvalidField {
                field: if field.is_empty() {
                    prefix.to_string()
                } else {
                    format!("{prefix}.{field}")
                },
                reason,
            },
            other => other,
        }
    }
}

impl From<dss_check::Invalid> for StructureError {
    fn from(e: dss_check::Invalid) -> Self {
        StructureError::InvalidField {
            field: e.key,
            reason: e.reason,
        }
    }
}

/// Check that `value` is finite and strictly positive ([`dss_check::positive`]).
pub(crate) fn positive(field: &str, value: f64) -> Result<(), StructureError> {
    dss_check::positive(field, value)?;
    Ok(())
}

/// Check that `value` is finite and non-negative ([`dss_check::non_negative`]).
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), StructureError> {
    dss_check::non_negative(field, value)?;
    Ok(())
}

/// Check that `lo <= value <= hi` (and finite) ([`dss_check::in_range`]).
pub(crate) fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), StructureError> {
    dss_check::in_range(field, value, lo, hi)?;
    Ok(())
}
