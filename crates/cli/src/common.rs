//! Options shared by several subcommands, and progress reporting.

use std::path::PathBuf;

use anyhow::Context;
use dss::TestConfig;
use dss_motion::{AccelUnit, GroundMotionSpec, MotionSource};
use indicatif::{ProgressBar, ProgressStyle};

/// `--set key.path=value`, repeatable.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Overrides {
    /// Override any value of the description by its dotted key path, e.g.
    /// `--set controller.beta=80 --set rig.delay=0.004`. The value is read as TOML
    /// (number, boolean, "string", [array], { inline table }) or else as a bare string.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `--ground-motion FILE` and its reading options.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MotionArgs {
    /// Replace the description's ground motion by a record: PEER NGA .AT2, or plain text with one or
    /// more columns (`%`/`#` comments; dt from the header, a time column, or --dt). A --dt or --units
    /// that contradicts the file is refused unless forced; summary.json records the dt and units
    /// used and where they came from.
    #[arg(long = "ground-motion", value_name = "FILE")]
    pub ground_motion: Option<PathBuf>,
    /// Column of the acceleration in a text record (1-based). A time column is never taken for it.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub column: usize,
    /// Column of the time in a text record (1-based). Default: a column named t/time, or a first
    /// column that increases by a constant step.
    #[arg(long, value_name = "N")]
    pub time_column: Option<usize>,
    /// Units of the record's values: g, m/s2, cm/s2 (gal). Default: from the file's header.
    #[arg(long, value_name = "UNIT")]
    pub units: Option<String>,
    /// Factor applied to the record (e.g. 0.3 for the paper's Kobe ×0.3).
    #[arg(long, value_name = "X")]
    pub scale: Option<f64>,
    /// Time step of the record (s), when the file does not say (where it does, it must agree).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Use --dt even where the file's header or time column states another time step.
    #[arg(long, requires = "dt")]
    pub force_dt: bool,
    /// Use --units even where the file's header names other units.
    #[arg(long, requires = "units")]
    pub force_units: bool,
}

impl MotionArgs {
    /// The ground-motion spec these options ask for, if any.
    pub fn spec(&self) -> anyhow::Result<Option<GroundMotionSpec>> {
        let Some(path) = &self.ground_motion else {
            return Ok(None);
        };
        let units = match &self.units {
            Some(u) => Some(
                u.parse::<AccelUnit>()
                    .map_err(|e| anyhow::anyhow!("--units {u}: {e}"))?,
            ),
            None => None,
        };
        let path = std::path::absolute(path)
            .with_context(|| format!("--ground-motion {}", path.display()))?;
        Ok(Some(GroundMotionSpec {
            source: MotionSource::File {
                path,
                column: self.column,
                time_column: self.time_column,
                dt: self.dt,
                units,
                force_dt: self.force_dt,
                force_units: self.force_units,
            },
            scale: self.scale,
            pga: None,
            duration: None,
        }))
    }
}

/// Load a description with overrides.
pub fn load_config(path: &std::path::Path, overrides: &Overrides) -> anyhow::Result<TestConfig> {
    Ok(TestConfig::load(path, &overrides.set)?)
}

/// A progress bar on stderr (hidden when stderr is not a terminal or `quiet`).
pub fn progress_bar(quiet: bool, len: u64, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}
