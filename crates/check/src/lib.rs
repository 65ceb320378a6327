//! Checks of numeric input values that name their key.
//!
//! Every table of a test description (`dss::TestConfig`, the rig, the structure, the ground
//! motion, the real-time tables) checks its numbers with these functions, so that a bad value
//! is refused the same way everywhere, with the key path it came from:
//!
//! ```
//! use dss_check::{Invalid, Keys, positive, in_range};
//!
//! assert_eq!(positive("limits.window", 2.0), Ok(2.0));
//! let e = positive("limits.window", -1.0).unwrap_err();
//! assert_eq!(e.to_string(), "limits.window: must be a positive finite number, got -1");
//! assert!(in_range("limits.max_relative_error", f64::NAN, 0.0, 1e6).is_err());
//!
//! // Keys under a prefix: `rig.transfer.a`.
//! let k = Keys::new("rig.transfer");
//! let e: Invalid = k.positive("a", 0.0).unwrap_err();
//! assert_eq!(e.key, "rig.transfer.a");
//! ```
//!
//! Each crate converts [`Invalid`] into its own error type (`From<Invalid>`), so `?` works in its
//! `validate` methods. The messages say what was expected and what was given; NaN and infinities
//! fail every check.

use std::fmt::Display;

/// The largest number of samples of one test or record: 10⁷ (10 000 s at a 1 ms sample time,
/// 2.8 h). A virtual test keeps a few dozen channels of `f64` per sample (≈ 0.3 kB), so this
/// bounds its memory to a few GB, which a laboratory PC holds; longer requests are refused
/// before anything is allocated.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The fewest samples of one test: 100. The criteria need a response to measure (J1 searches
/// lags of up to 49 samples) and so does the tracking check; on fewer, their figures mean
/// nothing (a test of two samples reported J2 = 3·10⁸ %).
pub const MIN_TEST_SAMPLES: usize = 100;

/// The number of samples of a test of `duration` seconds at `sample_time` seconds: as
/// [`sample_count`], and refused below [`MIN_TEST_SAMPLES`] (the error names `key`).
pub fn test_sample_count(key: &str, duration: f64, sample_time: f64) -> Result<usize> {
    let n = sample_count(key, duration, sample_time)?;
    if n >= MIN_TEST_SAMPLES {
        Ok(n)
    } else {
        Err(Invalid::new(
            key,
            format!(
                "{duration} s at a sample time of {sample_time} s is {n} sample{}; a test needs at \
                 least {MIN_TEST_SAMPLES} ({} s at this sample time) for its criteria and its \
                 tracking check to mean anything",
                if n == 1 { "" } else { "s" },
                MIN_TEST_SAMPLES as f64 * sample_time
            ),
        ))
    }
}

/// A value that failed a check: its key path and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct Invalid {
    /// Full key path, e.g. `limits.window` or `numerical.storeys[0].damping`.
    pub key: String,
    /// What was expected and what was given, e.g. `must be a positive finite number, got -1`.
    pub reason: String,
}

impl Invalid {
    /// A new error for `key`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Invalid {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// The same error with its key under `prefix` (`prefix.key`, or `prefix` for an empty key).
    #[must_use]
    pub fn prefixed(self, prefix: &str) -> Self {
        let key = match (prefix.is_empty(), self.key.is_empty()) {
            (true, _) => self.key,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{}", self.key),
        };
        Invalid { key, ..self }
    }
}

/// The result of a check: the value itself when it passes.
pub type Result<T> = std::result::Result<T, Invalid>;

/// A finite number (not NaN, not ±∞).
pub fn finite(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must be a finite number, got {v}"),
        ))
    }
}

/// A finite number > 0.
pub fn positive(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

/// A finite number ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must be a non-negative finite number, got {v}"),
        ))
    }
}

/// A finite number in the closed interval `[lo, hi]`.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must lie in [{lo}, {hi}], got {v}"),
        ))
    }
}

/// A finite number in `(lo, hi]`: above `lo`, at most `hi`.
pub fn above_at_most(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must lie in ({lo}, {hi}], got {v}"),
        ))
    }
}

/// A finite number in `[lo, hi)`: at least `lo`, below `hi`.
pub fn at_least_below(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v.is_finite() && v >= lo && v < hi {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must lie in [{lo}, {hi}), got {v}"),
        ))
    }
}

/// An integer in the closed interval `[lo, hi]`.
pub fn int_in_range<T>(key: &str, v: T, lo: T, hi: T) -> Result<T>
where
    T: PartialOrd + Display + Copy,
{
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(Invalid::new(
            key,
            format!("must be an integer in {lo}..={hi}, got {v}"),
        ))
    }
}

/// The number of samples of `duration` seconds at `sample_time` seconds, refused when it is not
/// finite or exceeds [`MAX_SAMPLES`] (the error names `key`, the duration's key).
pub fn sample_count(key: &str, duration: f64, sample_time: f64) -> Result<usize> {
    let n = (duration / sample_time).ceil();
    if n.is_finite() && n >= 0.0 && n <= MAX_SAMPLES as f64 {
        Ok(n as usize)
    } else {
        Err(Invalid::new(
            key,
            format!(
                "{duration} s at a sample time of {sample_time} s is {n:.3e} samples; at most \
                 {MAX_SAMPLES} samples ({:.0} s at this sample time) fit in memory",
                MAX_SAMPLES as f64 * sample_time
            ),
        ))
    }
}

/// Checks of the keys under one prefix: `Keys::new("rig.transfer").positive("a", v)` checks
/// `rig.transfer.a`.
#[derive(Debug, Clone, Copy)]
pub struct Keys<'a> {
    prefix: &'a str,
}

impl<'a> Keys<'a> {
    /// Keys under `prefix` (empty: top level).
    pub fn new(prefix: &'a str) -> Self {
        Keys { prefix }
    }

    /// The full path of `key`.
    pub fn key(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.prefix.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// [`finite`] of `prefix.key`.
    pub fn finite(&self, key: &str, v: f64) -> Result<f64> {
        finite(&self.key(key), v)
    }

    /// [`positive`] of `prefix.key`.
    pub fn positive(&self, key: &str, v: f64) -> Result<f64> {
        positive(&self.key(key), v)
    }

    /// [`non_negative`] of `prefix.key`.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        non_negative(&self.key(key), v)
    }

    /// [`in_range`] of `prefix.key`.
    pub fn in_range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
        in_range(&self.key(key), v, lo, hi)
    }

    /// [`above_at_most`] of `prefix.key`.
    pub fn above_at_most(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
        above_at_most(&self.key(key), v, lo, hi)
    }

    /// [`at_least_below`] of `prefix.key`.
    pub fn at_least_below(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
        at_least_below(&self.key(key), v, lo, hi)
    }

    /// [`int_in_range`] of `prefix.key`.
    pub fn int_in_range<T: PartialOrd + Display + Copy>(
        &self,
        key: &str,
        v: T,
        lo: T,
        hi: T,
    ) -> Result<T> {
        int_in_range(&self.key(key), v, lo, hi)
    }

    /// An error of `prefix.key`.
    pub fn invalid(&self, key: &str, reason: impl Into<String>) -> Invalid {
        Invalid::new(self.key(key), reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_infinities_fail_every_check() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(finite("k", v).is_err());
            assert!(positive("k", v).is_err());
            assert!(non_negative("k", v).is_err());
            assert!(in_range("k", v, f64::MIN, f64::MAX).is_err());
            assert!(above_at_most("k", v, f64::MIN, f64::MAX).is_err());
            assert!(at_least_below("k", v, f64::MIN, f64::MAX).is_err());
        }
    }

    #[test]
    fn bounds_are_as_named() {
        assert!(positive("k", 0.0).is_err());
        assert_eq!(non_negative("k", 0.0), Ok(0.0));
        assert!(non_negative("k", -1e-300).is_err());
        assert_eq!(in_range("k", 1.0, 0.0, 1.0), Ok(1.0));
        assert!(in_range("k", 1.0 + 1e-15, 0.0, 1.0).is_err());
        assert!(above_at_most("k", 0.0, 0.0, 1.0).is_err());
        assert_eq!(above_at_most("k", 1.0, 0.0, 1.0), Ok(1.0));
        assert_eq!(at_least_below("k", 0.0, 0.0, 1.0), Ok(0.0));
        assert!(at_least_below("k", 1.0, 0.0, 1.0).is_err());
        assert_eq!(int_in_range("k", 99u8, 0, 99), Ok(99));
        assert!(int_in_range("k", 0usize, 1, 1000).is_err());
    }

    #[test]
    fn errors_name_the_key_and_the_value() {
        let e = Keys::new("rig.transfer").positive("a", -3.0).unwrap_err();
        assert_eq!(e.key, "rig.transfer.a");
        assert!(e.reason.contains("-3"), "{e}");
        assert_eq!(Keys::new("").key("duration"), "duration");
        assert_eq!(
            Invalid::new("d2", "x")
                .prefixed("storeys[0].hysteresis")
                .key,
            "storeys[0].hysteresis.d2"
        );
        assert_eq!(Invalid::new("", "x").prefixed("rig").key, "rig");
    }

    #[test]
    fn sample_counts_are_bounded() {
        assert_eq!(sample_count("duration", 40.0, 1e-3), Ok(40_000));
        assert_eq!(test_sample_count("duration", 0.1, 1e-3), Ok(100));
        let e = test_sample_count("duration", 0.001, 1e-3).unwrap_err();
        assert!(
            e.to_string().contains("is 1 sample;") && e.to_string().contains("at least 100"),
            "{e}"
        );
        assert_eq!(sample_count("duration", 10_000.0, 1e-3), Ok(MAX_SAMPLES));
        let e = sample_count("duration", 1e9, 1e-3).unwrap_err();
        assert_eq!(e.key, "duration");
        assert!(e.reason.contains("10000000"), "{e}");
        assert!(sample_count("duration", f64::INFINITY, 1e-3).is_err());
    }
}
