//! A test description: TOML text (from a file or given), its `--set` overrides, and the parsed,
//! validated [`TestConfig`].

use std::path::PathBuf;

use dss::TestConfig;
use pyo3::prelude::*;

use crate::errors;

/// A validated test description (see `dss.load`).
#[pyclass(module = "dss", frozen)]
pub struct Description {
    pub(crate) config: TestConfig,
    /// The TOML text before the overrides.
    pub(crate) text: String,
    pub(crate) overrides: Vec<String>,
}

impl Description {
    fn parse(
        py: Python<'_>,
        text: String,
        origin: &str,
        base_dir: PathBuf,
        overrides: Vec<String>,
    ) -> PyResult<Self> {
        let mut config = TestConfig::from_toml(&text, origin, &base_dir, &overrides)
            .map_err(|e| errors::config(py, &e))?;
        // `beta = "auto"`: chosen here, as the CLI's commands do (`dss tune` shows why).
        py.detach(|| dss_analysis::tune::resolve(&mut config))
            .map_err(|e| errors::analysis(py, &e))?;
        Ok(Self {
            config,
            text,
            overrides,
        })
    }

    /// This description with more overrides (after its own).
    pub(crate) fn derive(&self, py: Python<'_>, more: &[String]) -> PyResult<Self> {
        let mut overrides = self.overrides.clone();
        overrides.extend_from_slice(more);
        Self::parse(
            py,
            self.text.clone(),
            &self.config.origin,
            self.config.base_dir.clone(),
            overrides,
        )
    }
}

#[pymethods]
impl Description {
    /// Read a description file; `overrides` as `--set` takes them (`"key.path=value"`).
    #[staticmethod]
    #[pyo3(signature = (path, overrides = Vec::new()))]
    fn from_path(py: Python<'_>, path: PathBuf, overrides: Vec<String>) -> PyResult<Self> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|source| {
            errors::config(
                py,
                &dss::config::ConfigError::Io {
                    file: origin.clone(),
                    source,
                },
            )
        })?;
        let base = path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_else(|| PathBuf::from("."));
        Self::parse(py, text, &origin, base, overrides)
    }

    /// Parse a description given as TOML text; `origin` names it in messages, relative paths are
    /// resolved against `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>".to_string(), base_dir = PathBuf::from("."), overrides = Vec::new()))]
    fn from_text(
        py: Python<'_>,
        text: String,
        origin: String,
        base_dir: PathBuf,
        overrides: Vec<String>,
    ) -> PyResult<Self> {
        Self::parse(py, text, &origin, base_dir, overrides)
    }

    /// A new description: this one with more overrides applied after its own.
    fn with_overrides(&self, py: Python<'_>, overrides: Vec<String>) -> PyResult<Self> {
        self.derive(py, &overrides)
    }

    /// The description as run (overrides applied), as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        dss_analysis::sweep::config_text(&self.config).map_err(|e| errors::value(e.to_string()))
    }

    /// The description as run, as JSON text (what `dss.Description.to_dict` parses).
    fn to_json(&self) -> PyResult<String> {
        errors::json(&self.config)
    }

    /// The description as run (overrides applied), as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (errors::json(&self.config)?,))
    }

    /// The TOML text before the overrides.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// The overrides, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// Where the description came from (a path, or `<string>`/`<dict>`).
    #[getter]
    fn origin(&self) -> &str {
        &self.config.origin
    }

    /// The folder that relative paths (ground-motion files) are resolved against.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.config.base_dir.clone()
    }

    /// Controller sample time T (s).
    #[getter]
    fn sample_time(&self) -> f64 {
        self.config.sample_time
    }

    /// The test's duration (s), if the description sets one (else the ground motion's).
    #[getter]
    fn duration(&self) -> Option<f64> {
        self.config.duration
    }

    /// The scheme: `"hs"`, `"lsc"` or `"nlsc"`.
    #[getter]
    fn scheme(&self) -> &'static str {
        self.config.controller.scheme.name()
    }

    /// The rig's delay τ (s).
    #[getter]
    fn delay(&self) -> f64 {
        self.config.rig.delay
    }

    /// The title, if any.
    #[getter]
    fn title(&self) -> Option<String> {
        self.config.title.clone()
    }

    fn __repr__(&self) -> String {
        let mut s = format!(
            "Description({:?}, scheme={:?}",
            self.config.origin,
            self.config.controller.scheme.name()
        );
        if !self.overrides.is_empty() {
            s.push_str(&format!(", overrides={:?}", self.overrides));
        }
        s + ")"
    }
}

/// Convert JSON text (a description given as a dict) into TOML text.
#[pyfunction]
pub fn json_to_toml(py: Python<'_>, text: &str) -> PyResult<String> {
    let bad = |msg: String| {
        errors::config(
            py,
            &dss::config::ConfigError::Parse {
                file: "<dict>".to_string(),
                msg,
            },
        )
    };
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    let t: toml::Value = serde_json::from_value(v).map_err(|e| bad(e.to_string()))?;
    let table = t
        .as_table()
        .ok_or_else(|| bad("a description is a table (a dict)".to_string()))?;
    toml::to_string(table).map_err(|e| bad(e.to_string()))
}
