//! The design and the analyses, each as the CLI's command makes it, their results as the CLI's
//! JSON text.

use std::path::PathBuf;

use dss_analysis::identification::record::{IdRecord, interpolation_from_name};
use dss_analysis::identification::{IdentifyOptions, identify as identify_record};
use dss_analysis::models::Linearisation;
use dss_analysis::rlocus::{RlocusOptions, root_loci};
use dss_analysis::stability::{StabilityOptions, analyse};
use dss_analysis::sweep::{SweepOptions, sweep_until};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::description::Description;
use crate::errors;
use crate::run::interruptible;

/// `dss design --json`: every transfer function as num/den (descending powers) and the runtime
/// filters (second-order sections) at the sample time.
#[pyfunction]
pub fn design(py: Python<'_>, description: &Description) -> PyResult<String> {
    let cfg = &description.config;
    let v = py
        .detach(|| -> Result<_, dss::DssError> {
            let d = dss::simulation::design(cfg)?;
            let dd = d.discretise(cfg.sample_time).map_err(dss::DssError::from)?;
            Ok(dss::design::design_json(&d, &dd))
        })
        .map_err(|e| errors::dss(py, &e))?;
    errors::json(&v)
}

/// `dss analyze stability --json`.
#[pyfunction]
#[pyo3(signature = (description, pade_order = 8, numerical_stiffness = 1.0, specimen_stiffness = 1.0, sampled = true))]
pub fn analyze_stability(
    py: Python<'_>,
    description: &Description,
    pade_order: usize,
    numerical_stiffness: f64,
    specimen_stiffness: f64,
    sampled: bool,
) -> PyResult<String> {
    let cfg = &description.config;
    let opts = StabilityOptions {
        pade_order,
        linearisation: Linearisation {
            numerical_stiffness,
            specimen_stiffness,
        },
        sampled,
        ..StabilityOptions::default()
    };
    let report =
        interruptible(py, |_| analyse(cfg, &opts))?.map_err(|e| errors::analysis(py, &e))?;
    errors::json(&report)
}

/// `dss analyze rlocus` (the loci as `rlocus.json` holds them).
#[pyfunction]
#[pyo3(signature = (description, beta_max = 300.0, n = 150, pade_order = 8))]
pub fn rlocus(
    py: Python<'_>,
    description: &Description,
    beta_max: f64,
    n: usize,
    pade_order: usize,
) -> PyResult<String> {
    let cfg = &description.config;
    let opts = RlocusOptions {
        beta_max,
        n,
        pade_order,
    };
    let loci =
        interruptible(py, |_| root_loci(cfg, &opts))?.map_err(|e| errors::analysis(py, &e))?;
    errors::json(&loci)
}

/// `dss sweep` (the cells and axes as `sweep.json` holds them); Ctrl-C stops it between cells.
#[pyfunction]
#[pyo3(signature = (description, params, range, range_y, n, delays, schemes, virtual_tests, linear, pade_order, numerical_stiffness, specimen_stiffness))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    description: &Description,
    params: Vec<String>,
    range: (f64, f64),
    range_y: Option<(f64, f64)>,
    n: usize,
    delays: Vec<f64>,
    schemes: Vec<String>,
    virtual_tests: bool,
    linear: bool,
    pade_order: usize,
    numerical_stiffness: f64,
    specimen_stiffness: f64,
) -> PyResult<String> {
    let schemes = schemes
        .iter()
        .map(|s| match s.as_str() {
            "hs" => Ok(dss::Scheme::Hs),
            "lsc" => Ok(dss::Scheme::Lsc),
            "nlsc" => Ok(dss::Scheme::Nlsc),
            other => Err(errors::value(format!(
                "schemes: `{other}` is not one of hs, lsc, nlsc"
            ))),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let opts = SweepOptions {
        params,
        range,
        range_y,
        n,
        delays,
        schemes,
        virtual_tests,
        linear,
        pade_order,
        linearisation: Linearisation {
            numerical_stiffness,
            specimen_stiffness,
        },
    };
    let cfg = &description.config;
    let result = interruptible(py, |stop| sweep_until(cfg, &opts, &|_, _| {}, stop))?
        .map_err(|e| errors::analysis(py, &e))?;
    match result {
        Some(r) => errors::json(&r),
        None => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the sweep was stopped",
        )),
    }
}

/// `dss identify` from a record file (`path`) or from arrays (`u`, `x_p`, `f_p` at
/// `sample_time`); the result as `identification.json`, with the config fragment.
#[pyfunction]
#[pyo3(signature = (path = None, u = None, x_p = None, f_p = None, sample_time = None, segment = None, servo_valve = false, interpolation = None))]
#[allow(clippy::too_many_arguments)]
pub fn identify(
    py: Python<'_>,
    path: Option<PathBuf>,
    u: Option<PyReadonlyArray1<'_, f64>>,
    x_p: Option<PyReadonlyArray1<'_, f64>>,
    f_p: Option<PyReadonlyArray1<'_, f64>>,
    sample_time: Option<f64>,
    segment: Option<usize>,
    servo_valve: bool,
    interpolation: Option<String>,
) -> PyResult<(String, String)> {
    let interpolation = interpolation
        .as_deref()
        .map(interpolation_from_name)
        .transpose()
        .map_err(|e| errors::analysis(py, &e))?;
    let defaults = IdentifyOptions::default();
    let opts = IdentifyOptions {
        segment: segment.unwrap_or(defaults.segment),
        servo_valve,
        interpolation,
        ..defaults
    };
    let (rec, source) = match (path, u, x_p, f_p) {
        (Some(p), None, None, None) => {
            let rec = py
                .detach(|| IdRecord::read_with(&p, sample_time))
                .map_err(|e| errors::analysis(py, &e))?;
            (rec, p.display().to_string())
        }
        (None, Some(u), Some(x), Some(f)) => {
            let ts = sample_time
                .ok_or_else(|| errors::value("identify: arrays need sample_time (s)"))?;
            let (u, x, f) = (
                u.as_array().to_vec(),
                x.as_array().to_vec(),
                f.as_array().to_vec(),
            );
            if u.len() != x.len() || u.len() != f.len() {
                return Err(errors::value(format!(
                    "identify: u, x_p and f_p must have one length, got {}, {}, {}",
                    u.len(),
                    x.len(),
                    f.len()
                )));
            }
            let rec = IdRecord {
                ts,
                u,
                x_p: x,
                f_p: f,
                interpolation: None,
                description: "arrays from Python".to_string(),
            };
            (rec, "<arrays>".to_string())
        }
        _ => {
            return Err(errors::value(
                "identify: give either a record path or the three arrays u, x_p, f_p",
            ));
        }
    };
    let id = interruptible(py, |_| identify_record(&rec, &source, &opts))?
        .map_err(|e| errors::analysis(py, &e))?;
    Ok((errors::json(&id)?, id.fragment()))
}
