//! How a record was read: the time step and units actually used, and where each came from.
//!
//! A record's file, the options of the command line and the description's `[ground_motion]` keys
//! can each state the time step and the units. The readers take them in a fixed order and refuse
//! a contradiction unless it is forced ([`crate::LoadOptions::force_dt`],
//! [`crate::LoadOptions::force_units`]); the outcome is kept with the record as a [`Reading`] and
//! written into `summary.json` (`record_dt_s`, `dt_from`, `units`, `units_from`), so that a result
//! always says which Δt and which unit produced it.

use std::fmt;
use std::path::Path;

use crate::error::{MotionError, Result};
use crate::units::AccelUnit;

/// The fewest samples a record read from a file may have: three time steps, so that a time
/// column can be checked for a constant step and the cubic-spline resampler has a cubic to fit.
/// A real accelerogram has thousands; a file with fewer is almost surely not what was meant.
pub const MIN_SAMPLES: usize = 4;

/// Where a value used to read a record came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// Stated by the file: a header comment of a text record, or line 3/4 of a PEER `.AT2` file.
    Header,
    /// The constant step of the file's time column (named, or detected).
    TimeColumn,
    /// Given as an option (`--dt`, `--units`, or the description's `dt`, `units`) and not
    /// contradicted by the file.
    Option,
    /// Given as an option that contradicts the file, and forced (`--force-dt`, `--force-units`,
    /// `force_dt`, `force_units`).
    Forced,
    /// The format's convention: a PEER `.AT2` record whose line 3 names no unit is in g.
    Format,
    /// A built-in motion (its own time step, m/s²).
    Builtin,
}

impl Origin {
    /// The name used in JSON and messages (`header`, `time_column`, `option`, `forced`, `format`,
    /// `builtin`).
    pub fn as_str(self) -> &'static str {
        match self {
            Origin::Header => "header",
            Origin::TimeColumn => "time_column",
            Origin::Option => "option",
            Origin::Forced => "forced",
            Origin::Format => "format",
            Origin::Builtin => "builtin",
        }
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The time step and units a record was read with, and their origins.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reading {
    /// The acceleration column of a text file (1-based); `None` for PEER files and built-ins.
    pub column: Option<usize>,
    /// The time column of a text file (1-based), named or detected, if any.
    pub time_column: Option<usize>,
    /// The record's own time step Δt (s), before any resampling.
    pub dt_s: f64,
    /// Where `dt_s` came from.
    pub dt_from: Origin,
    /// The unit of the file's values.
    pub units: AccelUnit,
    /// Where `units` came from.
    pub units_from: Origin,
}

impl Reading {
    /// The reading of a built-in motion of time step `dt` (m/s²).
    pub fn builtin(dt: f64) -> Reading {
        Reading {
            column: None,
            time_column: None,
            dt_s: dt,
            dt_from: Origin::Builtin,
            units: AccelUnit::MetresPerSecond2,
            units_from: Origin::Builtin,
        }
    }
}

/// What a file states about a value: the value, where (header or time column), the words that
/// name it in messages (e.g. `the header's dt = 0.005 s`) and the relative tolerance within which
/// a given value agrees with it.
pub(crate) struct Stated<T> {
    pub value: T,
    pub origin: Origin,
    pub what: String,
    pub tolerance: f64,
}

/// The relative tolerance within which a given `dt` agrees with a header's (which is printed with
/// a few digits, exactly as meant).
pub(crate) const HEADER_DT_TOLERANCE: f64 = 1e-6;

/// The time step to use: the given one where the file states none or agrees (or it is forced),
/// else the file's; an error where a given one contradicts the file unforced.
pub(crate) fn resolve_dt(
    path: &Path,
    given: Option<f64>,
    force: bool,
    stated: Option<Stated<f64>>,
) -> Result<Option<(f64, Origin)>> {
    Ok(match (given, stated) {
        (Some(dt), Some(s)) => {
            if (dt - s.value).abs() <= s.tolerance * s.value.abs() {
                Some((dt, Origin::Option))
            } else if force {
                Some((dt, Origin::Forced))
            } else {
                return Err(MotionError::File {
                    path: path.to_path_buf(),
                    message: format!(
                        "the given dt = {dt} s contradicts {}; leave dt out to use the file's, or, if the file is wrong, \
                         force the given one (--force-dt on the command line, force_dt = true in [ground_motion])",
                        s.what
                    ),
                });
            }
        }
        (Some(dt), None) => Some((dt, Origin::Option)),
        (None, Some(s)) => Some((s.value, s.origin)),
        (None, None) => None,
    })
}

/// The unit to use: the given one where the file names none or the same (or it is forced), else
/// the file's; an error where a given one contradicts the file unforced.
pub(crate) fn resolve_units(
    path: &Path,
    given: Option<AccelUnit>,
    force: bool,
    stated: Option<Stated<AccelUnit>>,
) -> Result<Option<(AccelUnit, Origin)>> {
    Ok(match (given, stated) {
        (Some(u), Some(s)) => {
            if u == s.value {
                Some((u, Origin::Option))
            } else if force {
                Some((u, Origin::Forced))
            } else {
                return Err(MotionError::File {
                    path: path.to_path_buf(),
                    message: format!(
                        "the given units {u} contradict {}; leave units out to use the file's, or, if the file is wrong, \
                         force the given ones (--force-units on the command line, force_units = true in [ground_motion])",
                        s.what
                    ),
                });
            }
        }
        (Some(u), None) => Some((u, Origin::Option)),
        (None, Some(s)) => Some((s.value, s.origin)),
        (None, None) => None,
    })
}

/// The error for a file with fewer than [`MIN_SAMPLES`] samples.
pub(crate) fn too_short(path: &Path, n: usize) -> MotionError {
    MotionError::File {
        path: path.to_path_buf(),
        message: format!(
            "the record has only {n} sample{}; a ground-motion record needs at least {MIN_SAMPLES} \
             (three time steps) — is this the right file?",
            if n == 1 { "" } else { "s" }
        ),
    }
}
