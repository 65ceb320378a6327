//! A finished virtual test's output folder, as `dss simulate --out DIR` writes it: the linear
//! verdict of its loop beside the outcome, then `timeseries.csv` (or `.npy`), `summary.json`,
//! the figures and optionally `report.html`. One function for every caller (the CLI and the
//! Python package's `dss.simulate(..., out=DIR)`), so that the folders are the same.
//!
//! Claiming the folder (refusing foreign files, removing an earlier run's) and recording the
//! run's files in its manifest stay with the caller ([`dss::out_dir::OutDir`]): the CLI claims
//! the folder before the test runs.

use std::path::{Path, PathBuf};

use dss::output::Format;
use dss::{DssError, Simulation, TestConfig};

/// What goes into the folder beside the time series and the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FolderOptions {
    /// The figures (`time-history.png/svg`, `hysteresis.png/svg`).
    pub figures: bool,
    /// The time series' format.
    pub format: Format,
    /// The self-contained interactive page `report.html`.
    pub html: bool,
}

impl Default for FolderOptions {
    fn default() -> Self {
        FolderOptions {
            figures: true,
            format: Format::Csv,
            html: false,
        }
    }
}

/// Qualifies a finished test by the linear verdict of its loop (initial stiffnesses), as
/// `dss simulate` does; if the analysis cannot be made, the test keeps its outcome alone and the
/// reason comes back as a warning.
pub fn qualify(sim: &mut Simulation, cfg: &TestConfig) -> Option<String> {
    match crate::reproduce::analyse_linear(cfg) {
        Ok(l) => {
            sim.summary.set_linear(l);
            None
        }
        Err(e) => Some(format!("no linear verdict beside the outcome: {e}")),
    }
}

/// Writes the test's files into `dir` (created if missing); returns them in the order written.
///
/// # Errors
/// A file cannot be written, or a figure cannot be drawn.
pub fn write_folder(
    sim: &Simulation,
    dir: &Path,
    opts: &FolderOptions,
) -> Result<Vec<PathBuf>, DssError> {
    let mut files = dss::output::write_all_as(sim, dir, opts.figures, opts.format)?;
    if opts.html {
        let path = dir.join("report.html");
        let written = dss::output::html_report(sim)
            .write(&path)
            .map_err(|e| DssError::Other(format!("{}: {e}", path.display())))?;
        files.push(written);
    }
    Ok(files)
}
