//! One campaign cell: the description with the cell's overrides, its virtual test over a ground
//! motion, and optionally the linear verdict of its loop, through `dss_analysis::cell` (the code
//! of `dss sweep`'s cells).

use dss_analysis::cell;
use dss_analysis::models::Linearisation;
use pyo3::prelude::*;

use crate::description::Description;
use crate::errors;
use crate::motion::Motion;

/// Run one cell (the native half of `dss.campaign`'s cells): the description with `overrides`,
/// over `motion` (default: the description's) times `scale`. Returns the row as JSON text:
/// `outcome` (kind, cause, at_s, reason), `max_abs_error_m`, `J1_ms`, `J2_percent`,
/// `J3_percent`, the peaks, `steps`, and with `linear` the fields of the linear verdict; a cell
/// that cannot be run (the design refuses its estimates) has `error` instead.
#[pyfunction]
#[pyo3(signature = (description, overrides, motion = None, scale = 1.0, j1 = true, linear = false, pade_order = 8))]
#[allow(clippy::too_many_arguments)]
pub fn run_cell(
    py: Python<'_>,
    description: &Description,
    overrides: Vec<String>,
    motion: Option<&Motion>,
    scale: f64,
    j1: bool,
    linear: bool,
    pade_order: usize,
) -> PyResult<String> {
    let base = &description.config;
    let text = &description.text;
    let mut all = description.overrides.clone();
    all.extend(overrides);
    let given = motion.map(|m| m.motion.clone());
    let row = py.detach(|| -> Result<serde_json::Value, String> {
        let (c, design) = match cell::configure(text, &base.origin, &base.base_dir, &all) {
            Ok(x) => x,
            Err(e) => return Err(e.to_string()),
        };
        let run = || -> dss_analysis::error::Result<serde_json::Value> {
            let g = match &given {
                Some(g) => dss::simulation::fit_motion((**g).clone(), c.sample_time, c.duration)?,
                None => dss::simulation::prepare_motion(
                    &c.ground_motion,
                    &c.base_dir,
                    c.sample_time,
                    c.duration,
                )?,
            };
            let g = if scale == 1.0 { g } else { g.scaled(scale) };
            let mut row = serde_json::to_value(cell::virtual_test(&c, design.as_ref(), &g, j1)?)
                .map_err(|e| dss_analysis::error::AnalysisError::Numerical(e.to_string()))?;
            if linear {
                let l = cell::linear(&c, design.as_ref(), pade_order, &Linearisation::default())?;
                if let (Some(r), Ok(serde_json::Value::Object(l))) =
                    (row.as_object_mut(), serde_json::to_value(l))
                {
                    r.extend(l);
                }
            }
            Ok(row)
        };
        run().map_err(|e| e.to_string())
    });
    let row = match row {
        Ok(v) => v,
        Err(msg) => serde_json::json!({ "error": msg }),
    };
    errors::json(&row)
}
