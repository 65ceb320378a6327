//! Ground motions: read from files as the CLI's `--ground-motion` options read them, built-ins,
//! or given as arrays.

use std::path::PathBuf;
use std::sync::Arc;

use dss_motion::{AccelUnit, GroundMotion, GroundMotionSpec, MotionSource};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::errors;

/// A ground-motion record: accelerations (m/s²) at a constant time step (see `dss.load_motion`,
/// `dss.motion`).
#[pyclass(module = "dss", frozen)]
pub struct Motion {
    pub(crate) motion: Arc<GroundMotion>,
}

fn load_spec(py: Python<'_>, spec: &GroundMotionSpec) -> PyResult<Motion> {
    let base = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    let g = py
        .detach(|| spec.load(&base))
        .map_err(|e| errors::motion(py, &e))?;
    Ok(Motion {
        motion: Arc::new(g),
    })
}

#[pymethods]
impl Motion {
    /// A record from an array of accelerations `acc` (m/s², or `units`) at time step `dt` (s).
    #[new]
    #[pyo3(signature = (acc, dt, name = "memory".to_string(), units = None))]
    fn new(
        py: Python<'_>,
        acc: PyReadonlyArray1<'_, f64>,
        dt: f64,
        name: String,
        units: Option<String>,
    ) -> PyResult<Self> {
        let mut acc = acc.as_array().to_vec();
        if let Some(u) = units {
            let u: AccelUnit = u
                .parse()
                .map_err(|e| errors::value(format!("units {u}: {e}")))?;
            let f = u.to_si();
            acc.iter_mut().for_each(|a| *a *= f);
        }
        let g = GroundMotion::new(name, dt, acc, "memory").map_err(|e| errors::motion(py, &e))?;
        Ok(Self {
            motion: Arc::new(g),
        })
    }

    /// Read a record: PEER NGA `.AT2`, or plain text with one or more columns (options as the
    /// CLI's `--ground-motion`, `--column`, `--time-column`, `--units`, `--scale`, `--dt`,
    /// `--force-dt`, `--force-units`).
    #[staticmethod]
    #[pyo3(signature = (path, column = 1, time_column = None, units = None, scale = None, dt = None, force_dt = false, force_units = false))]
    #[allow(clippy::too_many_arguments)]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        column: usize,
        time_column: Option<usize>,
        units: Option<String>,
        scale: Option<f64>,
        dt: Option<f64>,
        force_dt: bool,
        force_units: bool,
    ) -> PyResult<Self> {
        let units = units
            .map(|u| {
                u.parse::<AccelUnit>()
                    .map_err(|e| errors::value(format!("units {u}: {e}")))
            })
            .transpose()?;
        let spec = GroundMotionSpec {
            source: MotionSource::File {
                path,
                column,
                time_column,
                dt,
                units,
                force_dt,
                force_units,
            },
            scale,
            pga: None,
            duration: None,
        };
        load_spec(py, &spec)
    }

    /// A built-in motion (`"default"`: the seeded synthetic motion of the paper's tests).
    #[staticmethod]
    #[pyo3(signature = (name = "default".to_string(), seed = None))]
    fn builtin(py: Python<'_>, name: String, seed: Option<u64>) -> PyResult<Self> {
        let mut spec = GroundMotionSpec::builtin(&name);
        if let MotionSource::Builtin { seed: s, .. } = &mut spec.source {
            *s = seed;
        }
        load_spec(py, &spec)
    }

    /// This record times `factor`.
    fn scaled(&self, factor: f64) -> Self {
        Self {
            motion: Arc::new(self.motion.scaled(factor)),
        }
    }

    /// The accelerations (m/s²) (a copy: a record is small beside a test's channels).
    #[getter]
    fn acc<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.motion.acc)
    }

    /// The sample times (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.motion.times())
    }

    /// Time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.motion.dt
    }

    /// Name.
    #[getter]
    fn name(&self) -> &str {
        &self.motion.name
    }

    /// Where it came from.
    #[getter]
    fn source(&self) -> &str {
        &self.motion.source
    }

    /// Peak ground acceleration (m/s²).
    #[getter]
    fn pga(&self) -> f64 {
        self.motion.pga()
    }

    /// Duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.motion.duration()
    }

    fn __len__(&self) -> usize {
        self.motion.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Motion({:?}, dt={}, samples={}, pga={:.4} m/s2)",
            self.motion.name,
            self.motion.dt,
            self.motion.len(),
            self.motion.pga()
        )
    }
}
