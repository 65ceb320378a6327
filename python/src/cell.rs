//! Campaign cells: the description with a cell's overrides, its virtual test over a ground
//! motion, and optionally the linear verdict of its loop, through `dss_analysis::cell` (the code
//! of `dss sweep`'s cells).

use std::sync::Arc;

use dss::config::TestConfig;
use dss_analysis::cell;
use dss_analysis::models::Linearisation;
use dss_motion::GroundMotion;
use pyo3::prelude::*;

use crate::description::Description;
use crate::errors;
use crate::motion::Motion;

/// What every cell of a batch shares: the description parsed once, with the designs its cells
/// have computed (`dss_analysis::cell::Base`, as `dss sweep` shares them), or the reason it does
/// not parse (each cell's row then says it).
struct Shared<'a> {
    base: Result<cell::Base, String>,
    overrides: &'a [String],
    j1: bool,
    linear: bool,
    pade_order: usize,
}

impl<'a> Shared<'a> {
    /// What every cell of a call shares: the description's configuration, text and overrides,
    /// and the call's options.
    fn of(description: &'a Description, j1: bool, linear: bool, pade_order: usize) -> Self {
        let c: &TestConfig = &description.config;
        Shared {
            base: cell::Base::new(&description.text, &c.origin, &c.base_dir)
                .map_err(|e| e.to_string()),
            overrides: &description.overrides,
            j1,
            linear,
            pade_order,
        }
    }
}

/// One cell's row as JSON: the virtual test's figures, or `{"error": ...}` when the cell cannot
/// be run (the design refuses its estimates).
fn one(
    s: &Shared<'_>,
    overrides: &[String],
    given: Option<&Arc<GroundMotion>>,
    scale: f64,
) -> serde_json::Value {
    let mut all = s.overrides.to_vec();
    all.extend(overrides.iter().cloned());
    let configured = match &s.base {
        Ok(base) => base.configure(&all).map_err(|e| e.to_string()),
        Err(e) => Err(e.clone()),
    };
    let (c, design) = match configured {
        Ok(x) => x,
        Err(e) => return serde_json::json!({ "error": e }),
    };
    let run = || -> dss_analysis::error::Result<serde_json::Value> {
        // The description's motion is prepared once per batch and shared by the cells with the
        // same motion, sample time and duration (as `dss sweep`'s cells share it).
        let g: Arc<GroundMotion> = match (given, &s.base) {
            (Some(g), _) => Arc::new(dss::simulation::fit_motion(
                (**g).clone(),
                c.sample_time,
                c.duration,
            )?),
            (None, Ok(base)) => base.motion(&c)?,
            (None, Err(_)) => Arc::new(dss::simulation::prepare_motion(
                &c.ground_motion,
                &c.base_dir,
                c.sample_time,
                c.duration,
            )?),
        };
        let g = if scale == 1.0 {
            g
        } else {
            Arc::new(g.scaled(scale))
        };
        let mut row = serde_json::to_value(cell::virtual_test(&c, design.as_deref(), &g, s.j1)?)
            .map_err(|e| dss_analysis::error::AnalysisError::Numerical(e.to_string()))?;
        if s.linear {
            let l = cell::linear(
                &c,
                design.as_deref(),
                s.pade_order,
                &Linearisation::default(),
            )?;
            if let (Some(r), Ok(serde_json::Value::Object(l))) =
                (row.as_object_mut(), serde_json::to_value(l))
            {
                r.extend(l);
            }
        }
        Ok(row)
    };
    run().unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }))
}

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
    let s = Shared::of(description, j1, linear, pade_order);
    let given = motion.map(|m| m.motion.clone());
    let row = py.detach(|| one(&s, &overrides, given.as_ref(), scale));
    errors::json(&row)
}

/// Run a batch of cells in order with the GIL released once (a campaign task's work): cell `i`
/// has the overrides `overrides[i]`, the motion `motions[records[i]]` (`None`: the
/// description's) and the scale `scales[i]`. Returns the rows as one JSON array (each row as
/// [`run_cell`] gives it).
#[pyfunction]
#[pyo3(signature = (description, overrides, records, scales, motions, j1 = true, linear = false, pade_order = 8))]
#[allow(clippy::too_many_arguments)]
pub fn run_cells(
    py: Python<'_>,
    description: &Description,
    overrides: Vec<Vec<String>>,
    records: Vec<usize>,
    scales: Vec<f64>,
    motions: Vec<Option<PyRef<'_, Motion>>>,
    j1: bool,
    linear: bool,
    pade_order: usize,
) -> PyResult<String> {
    if records.len() != overrides.len() || scales.len() != overrides.len() {
        return Err(errors::value(format!(
            "run_cells: {} cells' overrides, {} records, {} scales: expected one of each per cell",
            overrides.len(),
            records.len(),
            scales.len()
        )));
    }
    if let Some(r) = records.iter().find(|r| **r >= motions.len()) {
        return Err(errors::value(format!(
            "run_cells: record {r} out of the {} motions given",
            motions.len()
        )));
    }
    let given: Vec<Option<Arc<GroundMotion>>> = motions
        .iter()
        .map(|m| m.as_ref().map(|m| m.motion.clone()))
        .collect();
    let s = Shared::of(description, j1, linear, pade_order);
    let rows = py.detach(|| {
        let rows: Vec<serde_json::Value> = overrides
            .iter()
            .zip(&records)
            .zip(&scales)
            .map(|((o, &r), &scale)| one(&s, o, given[r].as_ref(), scale))
            .collect();
        serde_json::Value::Array(rows)
    });
    errors::json(&rows)
}
