//! The virtual test: the GIL released while it runs, Ctrl-C (KeyboardInterrupt) stops it at the
//! next sample, and its channels become numpy arrays that own the engine's buffers.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use dss::engine::schema::Kind;
use dss::table::DecimalTime;
use dss_analysis::test_outputs::{self, FolderOptions};
use dss_rig::{Measurement, Rig, RigError, RigTruth, VirtualRig};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::description::Description;
use crate::errors;
use crate::motion::Motion;

/// How often a call that runs without the GIL looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Run `f` on a worker thread with the GIL released; the calling thread waits for it, looking
/// for signals every [`SIGNAL_POLL`]. On Ctrl-C (or any signal handler that raises) `stop` is
/// set, the worker is awaited (it stops at its next check of `stop`) and the handler's exception
/// (KeyboardInterrupt) is returned.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let stop = &stop;
        let worker = s.spawn(move || {
            let r = f(stop);
            let _ = tx.send(());
            r
        });
        // A receiver is not `Sync`: the waits borrow it through a mutex.
        let rx = std::sync::Mutex::new(rx);
        loop {
            let finished = py.detach(|| match rx.lock() {
                Ok(rx) => !matches!(
                    rx.recv_timeout(SIGNAL_POLL),
                    Err(mpsc::RecvTimeoutError::Timeout)
                ),
                Err(_) => true,
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
        py.detach(|| worker.join()).map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "dss: the computation panicked (a bug: please report it)",
            )
        })
    })
}

/// The virtual rig, refusing to step once `stop` is set (the engine then ends the test as
/// aborted).
struct StoppableRig<'a> {
    rig: VirtualRig,
    stop: &'a AtomicBool,
}

impl Rig for StoppableRig<'_> {
    fn sample_time(&self) -> f64 {
        self.rig.sample_time()
    }
    fn start(&mut self) -> Result<Measurement, RigError> {
        self.rig.start()
    }
    fn step(&mut self, u: f64) -> Result<Measurement, RigError> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(RigError::Link(
                "interrupted from Python (KeyboardInterrupt)".to_string(),
            ));
        }
        self.rig.step(u)
    }
    fn stop(&mut self) -> Result<(), RigError> {
        self.rig.stop()
    }
    fn truth(&self) -> Option<RigTruth> {
        self.rig.truth()
    }
}

/// The columns of `timeseries.csv` (names) and their values, moved out of the record.
type Columns = (Vec<String>, Vec<Vec<f64>>);

fn columns(sim: dss::Simulation) -> Columns {
    let schema = dss::output::timeseries_schema(&sim);
    let reference = sim
        .reference
        .as_ref()
        .map(|r| r.displacement(sim.config.numerical.interface_dof()));
    let n = sim.outcome.record.len();
    let width = sim.outcome.record.width();
    let mut record: Vec<Option<Vec<f64>>> = sim
        .outcome
        .record
        .into_columns()
        .into_iter()
        .map(Some)
        .collect();
    let time = DecimalTime::new(sim.config.sample_time);
    let mut names = Vec::new();
    let mut values: Vec<Vec<f64>> = Vec::new();
    let mut given_to: Vec<Option<usize>> = vec![None; width];
    for c in schema.columns() {
        names.push(c.name.clone());
        let v = if c.source < width {
            // Each channel is given away once; a channel that two columns show is copied.
            match (record[c.source].take(), given_to[c.source]) {
                (Some(v), _) => {
                    given_to[c.source] = Some(values.len());
                    v
                }
                (None, Some(i)) => values[i].clone(),
                (None, None) => vec![f64::NAN; n],
            }
        } else {
            let mut x = reference.clone().unwrap_or_default();
            x.resize(n, f64::NAN);
            x
        };
        let v = match (c.kind, time) {
            // Times as the file writes them (exact decimals of k·T).
            (Kind::Time, Some(f)) => v.into_iter().map(|t| f.value(t)).collect(),
            _ => v,
        };
        values.push(v);
    }
    (names, values)
}

/// The output folder of `dss.simulate(..., out=DIR)`: the folder, claimed as `dss simulate`
/// claims it, and what goes into it.
struct Folder {
    out: dss::out_dir::OutDir,
    opts: FolderOptions,
}

/// Claim `out` as `dss simulate --out` does (the notes on kept foreign files come back as
/// warnings); `format` is `csv` or `npy`.
fn claim(
    py: Python<'_>,
    out: Option<PathBuf>,
    figures: bool,
    html: bool,
    format: &str,
    force: bool,
    warnings: &mut Vec<String>,
) -> PyResult<Option<Folder>> {
    let Some(dir) = out else {
        return Ok(None);
    };
    let format = match format {
        "csv" => dss::output::Format::Csv,
        "npy" => dss::output::Format::Npy,
        other => {
            return Err(errors::value(format!(
                "simulate: format: `{other}` is not a time-series format (expected csv or npy)"
            )));
        }
    };
    let (out, notes) = dss::out_dir::OutDir::claim(&dir, "simulate", &[], force)
        .map_err(|e| errors::dss(py, &e))?;
    warnings.extend(notes);
    Ok(Some(Folder {
        out,
        opts: FolderOptions {
            figures,
            format,
            html,
        },
    }))
}

/// What `simulate` hands back to Python: the column names, the columns (numpy arrays owning the
/// engine's buffers), `summary.json` as text, the warnings and the files written.
type Simulated<'py> = (
    Vec<String>,
    Vec<Bound<'py, PyArray1<f64>>>,
    String,
    Vec<String>,
    Vec<String>,
);

/// Run a virtual test (the native half of `dss.simulate`). Returns the column names, the columns
/// (numpy arrays owning the engine's buffers), `summary.json` as text, the warnings (the
/// monolithic reference stopped early, no linear verdict, foreign files kept in `out`) and,
/// with `out`, the files written there by `dss_analysis::test_outputs::write_folder` (the
/// function `dss simulate --out` calls).
#[pyfunction]
#[pyo3(signature = (description, motion = None, linear = true, out = None, figures = true, html = false, format = "csv", force = false))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    description: &Description,
    motion: Option<&Motion>,
    linear: bool,
    out: Option<PathBuf>,
    figures: bool,
    html: bool,
    format: &str,
    force: bool,
) -> PyResult<Simulated<'py>> {
    let cfg = &description.config;
    let given = motion.map(|m| m.motion.clone());
    let mut warnings = Vec::new();
    let folder = claim(py, out, figures, html, format, force, &mut warnings)?;
    let result = interruptible(py, |stop| -> Result<_, dss::DssError> {
        let motion = match given {
            Some(g) => dss::simulation::fit_motion((*g).clone(), cfg.sample_time, cfg.duration)?,
            None => dss::simulation::prepare_motion(
                &cfg.ground_motion,
                &cfg.base_dir,
                cfg.sample_time,
                cfg.duration,
            )?,
        };
        let mut rig = StoppableRig {
            rig: VirtualRig::new(&cfg.rig)?,
            stop,
        };
        let mut sim = dss::simulation::simulate_with(cfg, motion, &mut rig, &mut |_, _| {})?;
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let mut warnings = Vec::new();
        // As `dss simulate` qualifies the outcome (a folder always has the verdict).
        if linear || folder.is_some() {
            warnings.extend(test_outputs::qualify(&mut sim, cfg));
        }
        warnings.extend(sim.reference_failure.as_ref().map(|f| f.reason.clone()));
        let files = match &folder {
            Some(f) => test_outputs::write_folder(&sim, f.out.path(), &f.opts)?,
            None => Vec::new(),
        };
        let summary = serde_json::to_string(&sim.summary)
            .map_err(|e| dss::DssError::Other(format!("summary: {e}")))?;
        Ok(Some((columns(sim), summary, warnings, files)))
    })?;
    if let Some(f) = &folder {
        // Whatever the result, as the CLI does: the files of this run go into the manifest.
        if let Err(e) = f.out.finish(false) {
            warnings.push(format!(
                "the files of this run could not be recorded in {}/{}: {e}",
                f.out.path().display(),
                dss::out_dir::MANIFEST
            ));
        }
    }
    let Some(((names, values), summary, more, files)) = result.map_err(|e| errors::dss(py, &e))?
    else {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the virtual test was stopped",
        ));
    };
    warnings.extend(more);
    let arrays = values
        .into_iter()
        .map(|v| PyArray1::from_vec(py, v))
        .collect();
    let files = files.iter().map(|f| f.display().to_string()).collect();
    Ok((names, arrays, summary, warnings, files))
}
