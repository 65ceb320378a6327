//! The crate's error type.

use num_complex::Complex64;
use thiserror::Error;

/// Everything that can go wrong when building, combining, converting or discretising a linear
/// system. Each message says what was wrong and what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LtiError {
    /// A transfer function was given a zero denominator polynomial.
    #[error(
        "{what}: the denominator polynomial is zero; expected at least one nonzero coefficient"
    )]
    ZeroDenominator {
        /// What was being built (e.g. "Tf::new").
        what: String,
    },

    /// The inverse of (or a division by) the zero transfer function was requested.
    #[error("{what}: the transfer function is identically zero and cannot be inverted")]
    ZeroTransferFunction {
        /// The operation that needed a nonzero transfer function.
        what: String,
    },

    /// A coefficient, root, gain or matrix entry was NaN or infinite.
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// Which value was not finite.
        what: String,
        /// The offending value (formatted).
        value: String,
    },

    /// A proper system (numerator degree ≤ denominator degree) was required.
    #[error(
        "{what} must be proper (numerator degree <= denominator degree), got numerator degree \
         {num_degree} over denominator degree {den_degree} (relative degree {})",
        *den_degree as i64 - *num_degree as i64
    )]
    Improper {
        /// What needed to be proper.
        what: String,
        /// Degree of the numerator (number of finite zeros).
        num_degree: usize,
        /// Degree of the denominator (number of poles).
        den_degree: usize,
    },

    /// Two discrete-time systems with different sample times were combined.
    #[error(
        "{what}: discrete-time systems with different sample times ({left} s and {right} s) \
         cannot be combined; expected equal sample times"
    )]
    TimebaseMismatch {
        /// The operation.
        what: String,
        /// Sample time of the left operand, s.
        left: f64,
        /// Sample time of the right operand, s.
        right: f64,
    },

    /// A sample time that is not finite and strictly positive.
    #[error("invalid sample time {ts} s: expected a finite value > 0")]
    InvalidSampleTime {
        /// The rejected sample time, s.
        ts: f64,
    },

    /// A frequency outside its valid range (e.g. a Tustin pre-warping frequency at or above the
    /// Nyquist frequency).
    #[error("{what}: invalid frequency {w} rad/s; expected a finite value in {range}")]
    InvalidFrequency {
        /// What the frequency was for.
        what: String,
        /// The rejected frequency, rad/s.
        w: f64,
        /// The valid range (formatted).
        range: String,
    },

    /// A set of roots that should be closed under complex conjugation is not.
    #[error(
        "{what}: root {root} has no complex-conjugate partner; a real polynomial needs \
         conjugate-closed roots (every complex root paired with its conjugate)"
    )]
    NonConjugateRoots {
        /// Which root set ("zeros", "poles", "roots").
        what: String,
        /// A root without a partner.
        root: Complex64,
    },

    /// Matrix dimensions do not fit together.
    #[error("{what}: dimension mismatch, expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being checked.
        what: String,
        /// The expected shape (formatted).
        expected: String,
        /// The shape that was given (formatted).
        got: String,
    },

    /// A single-input single-output system was required.
    #[error(
        "{what}: expected a single-input single-output system, got {inputs} inputs and {outputs} outputs"
    )]
    NotSiso {
        /// The operation.
        what: String,
        /// Number of inputs.
        inputs: usize,
        /// Number of outputs.
        outputs: usize,
    },

    /// A pole or zero sits exactly where the bilinear (Tustin) map is singular, s = 2/T (or the
    /// pre-warped equivalent); its image would be z = infinity.
    #[error(
        "{what}: {kind} {root} lies at s = {c} where the Tustin map z = (1 + s/c)/(1 - s/c) is \
         singular; expected no pole or zero at s = c"
    )]
    TustinSingular {
        /// The operation.
        what: String,
        /// "pole" or "zero".
        kind: String,
        /// The root.
        root: Complex64,
        /// The Tustin constant c = 2/T (or w/tan(wT/2) with pre-warping), 1/s.
        c: f64,
    },

    /// A linear system of equations was singular.
    #[error("{what}: the matrix is singular; {hint}")]
    Singular {
        /// The operation.
        what: String,
        /// What this means for the caller.
        hint: String,
    },

    /// The eigenvalue iteration did not converge (extremely rare; reported rather than hidden).
    #[error("{what}: the eigenvalue iteration did not converge for a matrix of order {order}")]
    NoConvergence {
        /// The operation.
        what: String,
        /// Order of the matrix.
        order: usize,
    },

    /// Any other invalid argument.
    #[error("{what}: {message}")]
    InvalidArgument {
        /// The operation.
        what: String,
        /// What was wrong and what was expected.
        message: String,
    },
}

impl LtiError {
    /// Helper: `Ok` when `num_degree <= den_degree`, otherwise [`LtiError::Improper`] naming
    /// `what` and the degrees (for every form: polynomial degrees, or counts of zeros and poles).
    pub(crate) fn check_proper(
        what: &str,
        num_degree: usize,
        den_degree: usize,
    ) -> Result<(), LtiError> {
        if num_degree <= den_degree {
            Ok(())
        } else {
            Err(LtiError::Improper {
                what: what.to_string(),
                num_degree,
                den_degree,
            })
        }
    }

    /// Helper: checks that `x` is finite.
    pub(crate) fn check_finite(what: &str, x: f64) -> Result<(), LtiError> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(LtiError::NonFinite {
                what: what.to_string(),
                value: format!("{x}"),
            })
        }
    }

    /// Helper: checks that a complex value is finite.
    pub(crate) fn check_finite_c(what: &str, x: Complex64) -> Result<(), LtiError> {
        if x.re.is_finite() && x.im.is_finite() {
            Ok(())
        } else {
            Err(LtiError::NonFinite {
                what: what.to_string(),
                value: format!("{x}"),
            })
        }
    }
}
