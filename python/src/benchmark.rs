//! The RTHS benchmark problem (Silva et al. 2020) from Python: `dss_analysis::rths::into_folder`
//! and `campaign_until`, the functions `dss benchmark rths` calls, with the same options, its trials as columns (those
//! of `trials.csv`) and its groups (those of `summary.json`).

use std::path::PathBuf;

use dss::config::Scheme;
use dss_analysis::rths::{self, Input, LoopParams, Options};
use pyo3::prelude::*;

use crate::errors;
use crate::run::interruptible;

/// The trials as the columns of `trials.csv`: names, numeric columns (NaN where empty) and the
/// text columns (`input`, `scheme`, `outcome`).
type TrialColumns = (Vec<String>, Vec<Vec<f64>>, Vec<(String, Vec<String>)>);

fn trial_columns(trials: &[rths::Trial]) -> TrialColumns {
    let keys: Vec<String> = rths::uncertainty(0).std.keys().cloned().collect();
    let mut names: Vec<String> = vec!["case".into(), "trial".into(), "void".into()];
    names.extend(rths::GROUP_NAMES.iter().map(|s| s.to_string()));
    // As `trials.csv` (`rths::write`): the run's loop parameters (NaN for HS), then the draws.
    names.extend(["beta_per_s", "b_per_s", "corner_rad_s"].map(String::from));
    names.extend(keys.iter().cloned());
    let mut cols = vec![Vec::with_capacity(trials.len()); names.len()];
    let mut text = vec![
        ("input".to_string(), Vec::new()),
        ("scheme".to_string(), Vec::new()),
        ("outcome".to_string(), Vec::new()),
    ];
    for t in trials {
        let mut row = vec![
            t.case as f64,
            t.trial as f64,
            if t.void { 1.0 } else { 0.0 },
        ];
        row.extend(rths::figures(t));
        row.extend(
            t.params
                .map_or([f64::NAN; 3], |p| [p.beta_per_s, p.b_per_s, p.corner_rad_s]),
        );
        row.extend(keys.iter().map(|k| {
            t.drawn
                .iter()
                .find(|(n, _)| n == k)
                .map_or(f64::NAN, |(_, v)| *v)
        }));
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
        text[0].1.push(t.input.name().to_string());
        text[1].1.push(t.scheme.to_string());
        text[2].1.push(t.outcome.clone());
    }
    (names, cols, text)
}

/// Run the RTHS benchmark (the native half of `dss.benchmark_rths`): the options of
/// `dss benchmark rths`; the chirp's samples and the nominal descriptions are written into
/// `work_dir`; with `write`, `work_dir` is claimed as an output folder and gets what the CLI's
/// `--out` gets, by the same function (`rths::into_folder`: `trials.csv`, `summary.json`, the
/// figures unless `plots` is false, the manifest; `force` as `--force`). Returns the trial
/// columns, the groups as JSON text and the files written. The GIL is released while it runs;
/// Ctrl-C stops the campaign before its next run (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (shared, work_dir, cases, inputs, trials, schemes, noise, seed, beta, b, corner, hs_order, hs_horizon, write, plots = true, force = false))]
#[allow(clippy::too_many_arguments)]
pub fn benchmark_rths(
    py: Python<'_>,
    shared: PathBuf,
    work_dir: PathBuf,
    cases: Vec<u8>,
    inputs: Vec<String>,
    trials: u64,
    schemes: Vec<String>,
    noise: bool,
    seed: u64,
    beta: Option<f64>,
    b: Option<f64>,
    corner: Option<f64>,
    hs_order: usize,
    hs_horizon: f64,
    write: bool,
    plots: bool,
    force: bool,
) -> PyResult<(TrialColumns, String, Vec<String>)> {
    if let Some(c) = cases.iter().find(|c| !(1..=4).contains(*c)) {
        return Err(errors::value(format!(
            "benchmark_rths: cases: {c} is not a partitioning case (1 to 4)"
        )));
    }
    let inputs = inputs
        .iter()
        .map(|s| Input::parse(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| errors::analysis(py, &e))?;
    let schemes = schemes
        .iter()
        .map(|s| {
            s.parse::<Scheme>()
                .map_err(|e| errors::value(format!("benchmark_rths: schemes: {e}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    // None: dss chooses β, b and the corner per case and scheme (`dss benchmark rths`'s
    // default `--beta auto`); b and the corner go with a given β.
    let params = match beta {
        None if b.is_some() || corner.is_some() => {
            return Err(errors::value(
                "benchmark_rths: b and corner go with a numeric beta (with beta=\"auto\" dss chooses them)",
            ));
        }
        None => None,
        Some(beta) if !(beta.is_finite() && beta > 0.0) => {
            return Err(errors::value(format!(
                "benchmark_rths: beta: expected a positive number (1/s) or \"auto\", got {beta}"
            )));
        }
        Some(beta) => Some(LoopParams {
            beta_per_s: beta,
            b_per_s: b.unwrap_or(beta / 4.0),
            corner_rad_s: corner.unwrap_or(10.0 * beta),
        }),
    };
    let opts = Options {
        shared,
        cases,
        inputs,
        trials,
        schemes,
        noise,
        seed,
        params,
        targets: dss_analysis::tune::Targets::defaults(1.0 / rths::SAMPLE_RATE),
        hs: dss::controller::HsCompensation {
            order: hs_order,
            horizon: hs_horizon,
            inverse_actuator: None,
        },
        work_dir,
    };
    let result = interruptible(py, |stop| -> dss_analysis::Result<_> {
        let done = if write {
            rths::into_folder(&opts, force, plots, stop)?.map(|w| (w.trials, w.files, w.notes))
        } else {
            std::fs::create_dir_all(&opts.work_dir)
                .map_err(|e| dss_analysis::AnalysisError::io(&opts.work_dir, e))?;
            rths::campaign_until(&opts, stop)?.map(|c| (c.trials, Vec::new(), Vec::new()))
        };
        let Some((t, files, notes)) = done else {
            return Ok(None);
        };
        let groups = serde_json::to_string(&rths::groups(&t))
            .map_err(|e| dss_analysis::AnalysisError::Numerical(e.to_string()))?;
        Ok(Some((trial_columns(&t), groups, files, notes)))
    })?;
    let Some((columns, groups, files, notes)) = result.map_err(|e| errors::analysis(py, &e))?
    else {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the campaign was stopped",
        ));
    };
    for n in notes {
        let warnings = py.import("warnings")?;
        warnings.call_method1("warn", (n,))?;
    }
    let files = files.iter().map(|f| f.display().to_string()).collect();
    Ok((columns, groups, files))
}
