//! [`GroundMotionSpec`]: how a configuration file names its ground motion.
//!
//! In TOML, either a built-in
//!
//! ```toml
//! ground_motion = { builtin = "default" }
//! ground_motion = { builtin = "default", seed = 7, pga = 2.0 }
//! ```
//!
//! or a file, whose relative path is resolved against the directory of the configuration file
//! (the `base_dir` given to [`GroundMotionSpec::load`]):
//!
//! ```toml
//! ground_motion = { file = "kobe.txt", column = 1, units = "cm/s2", scale = 0.3, dt = 0.005 }
//! ```
//!
//! Keys: `builtin` *or* `file` (exactly one); with `builtin`, optionally `seed`; with `file`,
//! optionally `column` (1-based, default 1), `time_column` (default: detected), `dt` (s),
//! `units` (default: from the file's header), and `force_dt` / `force_units` (`true` to use `dt`
//! / `units` where they contradict the file; without, a contradiction is an error); for both,
//! optionally `scale` (a factor) *or* `pga` (a target peak in m/s²), and `duration` (s,
//! truncation). Unknown keys are errors.

use std::path::{Path, PathBuf};

use crate::builtin::builtin_seeded;
use crate::error::{MotionError, Result};
use crate::load::{LoadOptions, load};
use crate::record::GroundMotion;
use crate::units::AccelUnit;

/// Where the samples of a [`GroundMotionSpec`] come from.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionSource {
    /// A built-in motion (see [`crate::builtin()`]).
    Builtin {
        /// Its name.
        name: String,
        /// Another seed for a stochastic built-in.
        seed: Option<u64>,
    },
    /// A file (see [`crate::load()`]).
    File {
        /// Its path, relative to the base directory unless absolute.
        path: PathBuf,
        /// Acceleration column, 1-based.
        column: usize,
        /// Time column, 1-based.
        time_column: Option<usize>,
        /// Time step in s.
        dt: Option<f64>,
        /// Units of the values (default: from the header).
        units: Option<AccelUnit>,
        /// Use `dt` even where the file states another time step.
        force_dt: bool,
        /// Use `units` even where the file's header names another unit.
        force_units: bool,
    },
}

/// A ground motion as a configuration file describes it. Serialises to and from the flat
/// table described in the module documentation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "RawSpec", into = "RawSpec")]
pub struct GroundMotionSpec {
    /// Where the samples come from.
    pub source: MotionSource,
    /// A factor applied to the accelerations.
    pub scale: Option<f64>,
    /// A target peak ground acceleration in m/s² (exclusive with `scale`).
    pub pga: Option<f64>,
    /// Truncation to this duration in s.
    pub duration: Option<f64>,
}

impl Default for GroundMotionSpec {
    /// The built-in `"default"`.
    fn default() -> Self {
        GroundMotionSpec::builtin("default")
    }
}

impl GroundMotionSpec {
    /// A built-in, as it is.
    pub fn builtin(name: &str) -> GroundMotionSpec {
        GroundMotionSpec {
            source: MotionSource::Builtin {
                name: name.to_string(),
                seed: None,
            },
            scale: None,
            pga: None,
            duration: None,
        }
    }

    /// A file, column 1, units from its header, as it is.
    pub fn file(path: impl Into<PathBuf>) -> GroundMotionSpec {
        GroundMotionSpec {
            source: MotionSource::File {
                path: path.into(),
                column: 1,
                time_column: None,
                dt: None,
                units: None,
                force_dt: false,
                force_units: false,
            },
            scale: None,
            pga: None,
            duration: None,
        }
    }

    /// Loads the motion; a relative file path is resolved against `base_dir`.
    pub fn load(&self, base_dir: &Path) -> Result<GroundMotion> {
        self.check()?;
        let mut g = match &self.source {
            MotionSource::Builtin { name, seed } => {
                let g = builtin_seeded(name, *seed)?;
                match self.scale {
                    Some(s) => g.scaled(s),
                    None => g,
                }
            }
            MotionSource::File {
                path,
                column,
                time_column,
                dt,
                units,
                force_dt,
                force_units,
            } => {
                let full = if path.is_absolute() {
                    path.clone()
                } else {
                    base_dir.join(path)
                };
                load(
                    &full,
                    &LoadOptions {
                        column: *column,
                        time_column: *time_column,
                        dt: *dt,
                        units: *units,
                        scale: self.scale.unwrap_or(1.0),
                        force_dt: *force_dt,
                        force_units: *force_units,
                    },
                )?
            }
        };
        if let Some(d) = self.duration {
            g = g.truncated(d)?;
        }
        if let Some(p) = self.pga {
            g = g.scaled_to_pga(p)?;
        }
        Ok(g)
    }

    fn check(&self) -> Result<()> {
        if self.scale.is_some() && self.pga.is_some() {
            return Err(MotionError::Spec(
                "give either scale (a factor) or pga (a target peak in m/s²), not both".to_string(),
            ));
        }
        self.check_values()
            .map_err(|e| MotionError::Spec(e.prefixed("ground_motion").to_string()))?;
        Ok(())
    }

    /// The numbers of the spec, each checked with its key (`scale`, `pga`, `duration`, `column`,
    /// `time_column`, `dt`; relative to the `ground_motion` table of a test description).
    fn check_values(&self) -> std::result::Result<(), dss_check::Invalid> {
        if let Some(v) = self.scale {
            dss_check::finite("scale", v)?;
            if v == 0.0 {
                return Err(dss_check::Invalid::new(
                    "scale",
                    "= 0 makes the ground motion identically zero: give a non-zero factor \
                     (negative flips its sign)",
                ));
            }
        }
        if let Some(v) = self.pga {
            dss_check::positive("pga", v)?;
        }
        if let Some(v) = self.duration {
            dss_check::positive("duration", v)?;
        }
        if let MotionSource::File {
            column,
            time_column,
            dt,
            units,
            force_dt,
            force_units,
            ..
        } = &self.source
        {
            if *time_column == Some(*column) {
                return Err(dss_check::Invalid::new(
                    "time_column",
                    format!("= column = {column}: the time column cannot be the acceleration"),
                ));
            }
            if *force_dt && dt.is_none() {
                return Err(dss_check::Invalid::new(
                    "force_dt",
                    "= true needs the time step to force: give dt",
                ));
            }
            if *force_units && units.is_none() {
                return Err(dss_check::Invalid::new(
                    "force_units",
                    "= true needs the units to force: give units",
                ));
            }
            if *column == 0 {
                return Err(dss_check::Invalid::new(
                    "column",
                    "must be ≥ 1: columns are numbered from 1",
                ));
            }
            if *time_column == Some(0) {
                return Err(dss_check::Invalid::new(
                    "time_column",
                    "must be ≥ 1: columns are numbered from 1",
                ));
            }
            if let Some(dt) = dt {
                dss_check::positive("dt", *dt)?;
            }
        }
        Ok(())
    }
}

/// The flat serialised form.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    builtin: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    file: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    column: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    time_column: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dt: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    units: Option<AccelUnit>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pga: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    duration: Option<f64>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    force_dt: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    force_units: bool,
}

impl TryFrom<RawSpec> for GroundMotionSpec {
    type Error = MotionError;

    fn try_from(r: RawSpec) -> Result<GroundMotionSpec> {
        let source = match (r.builtin, r.file) {
            (Some(_), Some(_)) => {
                return Err(MotionError::Spec(
                    "give either builtin = \"...\" or file = \"...\", not both".to_string(),
                ));
            }
            (None, None) => {
                return Err(MotionError::Spec(
                    "missing the source: give builtin = \"default\" (or \"pulse\") or file = \"path\""
                        .to_string(),
                ));
            }
            (Some(name), None) => {
                let file_keys = [
                    ("column", r.column.is_some()),
                    ("time_column", r.time_column.is_some()),
                    ("dt", r.dt.is_some()),
                    ("units", r.units.is_some()),
                    ("force_dt", r.force_dt),
                    ("force_units", r.force_units),
                ];
                if let Some((k, _)) = file_keys.iter().find(|(_, set)| *set) {
                    return Err(MotionError::Spec(format!(
                        "{k} applies to a file, not to builtin = \"{name}\""
                    )));
                }
                MotionSource::Builtin { name, seed: r.seed }
            }
            (None, Some(path)) => {
                if r.seed.is_some() {
                    return Err(MotionError::Spec(
                        "seed applies to a stochastic built-in, not to a file".to_string(),
                    ));
                }
                MotionSource::File {
                    path,
                    column: r.column.unwrap_or(1),
                    time_column: r.time_column,
                    dt: r.dt,
                    units: r.units,
                    force_dt: r.force_dt,
                    force_units: r.force_units,
                }
            }
        };
        let spec = GroundMotionSpec {
            source,
            scale: r.scale,
            pga: r.pga,
            duration: r.duration,
        };
        spec.check()?;
        Ok(spec)
    }
}

impl From<GroundMotionSpec> for RawSpec {
    fn from(s: GroundMotionSpec) -> RawSpec {
        let mut r = RawSpec {
            scale: s.scale,
            pga: s.pga,
            duration: s.duration,
            ..RawSpec::default()
        };
        match s.source {
            MotionSource::Builtin { name, seed } => {
                r.builtin = Some(name);
                r.seed = seed;
            }
            MotionSource::File {
                path,
                column,
                time_column,
                dt,
                units,
                force_dt,
                force_units,
            } => {
                r.file = Some(path);
                r.column = Some(column);
                r.time_column = time_column;
                r.dt = dt;
                r.units = units;
                r.force_dt = force_dt;
                r.force_units = force_units;
            }
        }
        r
    }
}
