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
use dss::{DssError, LinearVerdict, Simulation, TestConfig};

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
    qualify_by(sim, crate::reproduce::analyse_linear(cfg))
}

/// [`qualify`] with the linear analysis already made.
fn qualify_by(sim: &mut Simulation, linear: Result<LinearVerdict, DssError>) -> Option<String> {
    match linear {
        Ok(l) => {
            sim.summary.set_linear(l);
            None
        }
        Err(e) => Some(format!("no linear verdict beside the outcome: {e}")),
    }
}

/// Runs `test` (the test of `cfg`) and, on a second thread meanwhile, the linear analysis of
/// `cfg`'s loop, which needs only the description; writes the test's time series into `dir`
/// while the analysis still runs (it does not depend on the verdict), then qualifies the test
/// by the verdict as [`qualify`] does and writes the rest of [`write_folder`]'s files (the
/// summary and the figures carry the verdict). On two cores `dss simulate --out DIR` takes the
/// longer of the analysis and the test with its time series rather than their sum (on the
/// paper's description the analysis is most of the command's time). Returns the test, the
/// warning, if any, and the files written, in [`write_folder`]'s order.
///
/// # Errors
/// The test's own error, or a file that cannot be written (the analysis's error is a warning,
/// as in [`qualify`]).
pub fn run_qualified_into(
    cfg: &TestConfig,
    test: impl FnOnce() -> Result<Simulation, DssError>,
    dir: &Path,
    opts: &FolderOptions,
) -> Result<(Simulation, Option<String>, Vec<PathBuf>), DssError> {
    std::thread::scope(|s| {
        let linear = s.spawn(|| crate::reproduce::analyse_linear(cfg));
        let early = test().and_then(|sim| {
            let series = dss::output::write_series(&sim, dir, opts.format)?;
            Ok((sim, series))
        });
        let linear = linear
            .join()
            .unwrap_or_else(|_| Err(DssError::Other("the linear analysis panicked".into())));
        let (mut sim, series) = early?;
        let warning = qualify_by(&mut sim, linear);
        let mut files = vec![series];
        files.extend(write_rest(&sim, dir, opts)?);
        Ok((sim, warning, files))
    })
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
    let mut files = vec![dss::output::write_series(sim, dir, opts.format)?];
    files.extend(write_rest(sim, dir, opts)?);
    Ok(files)
}

/// The files of [`write_folder`] after the time series: `summary.json`, the figures and
/// `report.html` as `opts` asks.
fn write_rest(
    sim: &Simulation,
    dir: &Path,
    opts: &FolderOptions,
) -> Result<Vec<PathBuf>, DssError> {
    let mut files = dss::output::write_summary_and_figures(sim, dir, opts.figures)?;
    if opts.html {
        let path = dir.join("report.html");
        let written = dss::output::html_report(sim)
            .write(&path)
            .map_err(|e| DssError::Other(format!("{}: {e}", path.display())))?;
        files.push(written);
    }
    Ok(files)
}
