//! The test description: one TOML file, SI units throughout.
//!
//! ```toml
//! title = "Enokida, Stoten & Kajiwara (2016), accurate estimates"
//! sample_time = 0.001                 # controller sample time T (s)
//! duration = 40.0                     # s (default: the ground motion's length)
//!
//! ground_motion = { builtin = "default" }   # or { file = "...", column = 1, units = "cm/s2", scale = 0.3 }
//!
//! [numerical]                         # the simulated numerical substructure (a shear building)
//! masses = [9885.0, 10000.0]          # kg, bottom first
//! interface_dof = 0
//! interface_ground_mass = 114.3       # kg, the physical mass whose ground inertia the load cell misses
//! [[numerical.storeys]]
//! damping = 354.6
//! hysteresis = { model = "trilinear", k0 = 158.4e3, d1 = 0.015, d2 = 0.030, k2_ratio = 0.5, k3_ratio = 0.1 }
//!
//! [integrator]                        # real-time integrator of the numerical substructure
//! method = "cr"
//!
//! [rig]                               # the virtual rig (see dss_rig::RigSpec); sample_time is inherited
//! delay = 0.006
//! transfer = { model = "first-order", a = 75.0 }
//! specimen = { mass = 114.3, damping = 354.6, stiffness = 158.4e3 }
//!
//! [design]                            # the *estimated* linear models the controllers are designed from
//! physical = { mass = 114.3, damping = 364.0, stiffness = 160e3 }
//! transfer = { a = 75.0 }
//! # numerical = { ... a ShearBuildingSpec ... }   (default: the linearised [numerical])
//!
//! [controller]
//! scheme = "nlsc"                     # "lsc" | "nlsc" | "hs"
//! beta = 100.0
//! # b = 18.75                         # default a/4
//! ```
//!
//! Unknown keys are errors; so are missing or non-physical values, with the file and the key path.
//! [`TestConfig::load`] applies `--set key.path=value` overrides before anything is checked.

use std::path::{Path, PathBuf};

use dss_motion::GroundMotionSpec;
use dss_rig::RigSpec;
use dss_structure::{IntegratorSpec, ShearBuildingSpec};
use serde::{Deserialize, Serialize};

use crate::controller::HsCompensation;
use crate::design::{DesignParams, LinearModels, PhysicalModel, TransferModel};

/// Errors of loading a test description. Each names the file and, where it can, the key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax or a type/unknown-key error (the message carries line and column).
    #[error("{file}: {msg}")]
    Parse {
        /// The file.
        file: String,
        /// What the parser said.
        msg: String,
    },
    /// A value is missing or not physical.
    #[error("{file}: {key}: {msg}")]
    Invalid {
        /// The file.
        file: String,
        /// Dotted key path.
        key: String,
        /// What was expected.
        msg: String,
    },
    /// A `--set` override is malformed.
    #[error("--set {arg}: {msg}")]
    Override {
        /// The override as given.
        arg: String,
        /// What was expected.
        msg: String,
    },
}

/// The substructuring scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Hybrid simulation (the baseline).
    Hs,
    /// Linear substructuring control.
    Lsc,
    /// Nonlinear substructuring control.
    Nlsc,
}

impl Scheme {
    /// Name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Hs => "hs",
            Scheme::Lsc => "lsc",
            Scheme::Nlsc => "nlsc",
        }
    }
}

impl std::str::FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "hs" => Ok(Scheme::Hs),
            "lsc" => Ok(Scheme::Lsc),
            "nlsc" => Ok(Scheme::Nlsc),
            other => Err(format!(
                "unknown scheme `{other}`; expected hs, lsc or nlsc"
            )),
        }
    }
}

/// Which realisation of NLSC runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NlscForm {
    /// `u = Ḡ2⁻¹·[x_n + β(s+b)/s²·e]` (numerically robust; the default).
    #[default]
    Reduced,
    /// The paper's block diagram with a parallel linear model (Fig. 2).
    Block,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The scheme.
    pub scheme: Scheme,
    /// `β` of the error loop (1/s).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// `b` of the error loop (1/s); default `a/4`.
    #[serde(default)]
    pub b: Option<f64>,
    /// Corner (rad/s) of the properness low-pass for transfer systems of relative degree > 1.
    #[serde(default)]
    pub properness_corner: Option<f64>,
    /// NLSC realisation.
    #[serde(default)]
    pub nlsc_form: NlscForm,
    /// HS compensation.
    #[serde(default)]
    pub hs: HsCompensation,
}

fn default_beta() -> f64 {
    100.0
}

/// `[design]`: the estimated linear models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignConfig {
    /// Linear model of the physical substructure.
    pub physical: PhysicalModel,
    /// Linear model of the transfer system.
    pub transfer: TransferModel,
    /// Numerical model for design; default: the linearised `[numerical]`.
    #[serde(default)]
    pub numerical: Option<ShearBuildingSpec>,
}

/// `[limits]`: when a virtual test is declared unstable and stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DivergenceLimits {
    /// Largest tolerated |e| = |x_n − x_p| (m).
    #[serde(default = "default_max_error")]
    pub max_error: f64,
    /// Largest tolerated |displacement| of any numerical DOF or of the specimen (m).
    #[serde(default = "default_max_displacement")]
    pub max_displacement: f64,
    /// Stop when the rig reports its stroke or force limit.
    #[serde(default = "default_true")]
    pub stop_on_rig_limits: bool,
    /// Window (s) of the tracking check.
    #[serde(default = "default_window")]
    pub window: f64,
    /// Largest tolerated RMS error relative to the RMS numerical displacement over a window.
    #[serde(default = "default_max_relative_error")]
    pub max_relative_error: f64,
    /// RMS error (m) below which the relative and growth checks do not fire (sensor noise,
    /// quantisation).
    #[serde(default = "default_error_floor")]
    pub error_floor: f64,
    /// Largest tolerated growth rate (1/s) of the error envelope after the excitation ended.
    #[serde(default = "default_max_growth_rate")]
    pub max_growth_rate: f64,
}

fn default_window() -> f64 {
    2.0
}
fn default_max_relative_error() -> f64 {
    0.5
}
fn default_error_floor() -> f64 {
    2e-3
}
fn default_max_growth_rate() -> f64 {
    0.02
}

fn default_max_error() -> f64 {
    0.05
}
fn default_max_displacement() -> f64 {
    1.0
}
fn default_true() -> bool {
    true
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            max_error: default_max_error(),
            max_displacement: default_max_displacement(),
            stop_on_rig_limits: true,
            window: default_window(),
            max_relative_error: default_max_relative_error(),
            error_floor: default_error_floor(),
            max_growth_rate: default_max_growth_rate(),
        }
    }
}

/// `[reference]`: the monolithic emulated-system reference (implicit Newmark on the emulated
/// structure, see `dss_structure::NewmarkOptions` for the convergence test).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Compute the reference (implicit Newmark on the emulated structure).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// Newton convergence tolerance: displacement increment relative to the step's displacement
    /// scale (and, squared, the energy increment); default 1e-10, within [1e-14, 1e-2].
    #[serde(default = "default_reference_tolerance")]
    pub tolerance: f64,
    /// Newton iteration cap per step (per sub-step once halved); default 50.
    #[serde(default = "default_reference_max_iterations")]
    pub max_iterations: usize,
    /// How many times a step that does not converge may be halved; default 4, at most 20.
    #[serde(default = "default_reference_max_halvings")]
    pub max_halvings: usize,
}

fn default_reference_tolerance() -> f64 {
    dss_structure::NewmarkOptions::default().tolerance
}

fn default_reference_max_iterations() -> usize {
    dss_structure::NewmarkOptions::default().max_iterations
}

fn default_reference_max_halvings() -> usize {
    dss_structure::NewmarkOptions::default().max_halvings
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        let o = dss_structure::NewmarkOptions::default();
        Self {
            enabled: true,
            tolerance: o.tolerance,
            max_iterations: o.max_iterations,
            max_halvings: o.max_halvings,
        }
    }
}

impl ReferenceConfig {
    /// The solver options of the reference.
    pub fn newmark_options(&self) -> dss_structure::NewmarkOptions {
        dss_structure::NewmarkOptions {
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            max_halvings: self.max_halvings,
        }
    }

    /// Check the keys; the error names the key (`reference.tolerance`, ...).
    pub fn validate(&self) -> Result<(), (String, String)> {
        self.newmark_options().validate().map_err(|e| match e {
            dss_structure::StructureError::InvalidField { field, reason } => {
                (format!("reference.{field}"), reason)
            }
            other => ("reference".to_string(), other.to_string()),
        })
    }
}

/// A complete test description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestConfig {
    /// Title for reports.
    #[serde(default)]
    pub title: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Controller sample time T (s).
    pub sample_time: f64,
    /// Test duration (s); default the ground motion's.
    #[serde(default)]
    pub duration: Option<f64>,
    /// The ground motion (default: the built-in synthetic motion).
    #[serde(default)]
    pub ground_motion: GroundMotionSpec,
    /// The simulated numerical substructure.
    pub numerical: ShearBuildingSpec,
    /// Its real-time integrator (default CR).
    #[serde(default = "default_integrator")]
    pub integrator: IntegratorSpec,
    /// The virtual rig.
    pub rig: RigSpec,
    /// The estimated linear models.
    pub design: DesignConfig,
    /// The controller.
    pub controller: ControllerConfig,
    /// Divergence limits.
    #[serde(default)]
    pub limits: DivergenceLimits,
    /// Monolithic reference.
    #[serde(default)]
    pub reference: ReferenceConfig,
    /// `[realtime]`: the real-time runner's settings (read and checked by `dss-rt`; the offline
    /// commands keep them as they are).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime: Option<toml::Table>,
    /// `[safety]`: the real-time runner's interlocks (read and checked by `dss-rt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<toml::Table>,
    /// `[faults]`: fault injection of `dss rig serve` (read and checked by `dss-rt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<toml::Table>,
    /// Directory that relative paths are resolved against (the config file's).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the description came from (for messages).
    #[serde(skip)]
    pub origin: String,
}

fn default_integrator() -> IntegratorSpec {
    IntegratorSpec::Cr
}

impl TestConfig {
    /// Read, override, parse and validate a test description.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: file.clone(),
            source,
        })?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_toml(&text, &file, &base, overrides)
    }

    /// Parse a description given as text; `origin` names it in messages, relative paths are
    /// resolved against `base_dir`.
    pub fn from_toml(
        text: &str,
        origin: &str,
        base_dir: &Path,
        overrides: &[String],
    ) -> Result<Self, ConfigError> {
        let parse_err = |msg: String| ConfigError::Parse {
            file: origin.to_string(),
            msg,
        };
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        // Deserialise from the text itself so that errors carry its line numbers; after
        // overrides, from the re-serialised table.
        let (source, note) = if overrides.is_empty() {
            (text.to_string(), "")
        } else {
            (
                toml::to_string(&table).map_err(|e| parse_err(e.to_string()))?,
                " (line numbers refer to the description after --set overrides)",
            )
        };
        let mut cfg: TestConfig =
            toml::from_str(&source).map_err(|e| parse_err(format!("{e}{note}")))?;
        // `rig.sample_time` defaults to the top-level `sample_time`.
        if cfg.rig.sample_time.is_nan() {
            cfg.rig.sample_time = cfg.sample_time;
        }
        cfg.base_dir = base_dir.to_path_buf();
        cfg.origin = origin.to_string();
        cfg.validate()?;
        Ok(cfg)
    }

    fn invalid(&self, key: impl Into<String>, msg: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            file: self.origin.clone(),
            key: key.into(),
            msg: msg.into(),
        }
    }

    /// Check every value; errors name the key path.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.sample_time.is_finite() && self.sample_time > 0.0 && self.sample_time <= 0.1) {
            return Err(self.invalid(
                "sample_time",
                format!(
                    "must be a positive time in seconds (≤ 0.1), got {}",
                    self.sample_time
                ),
            ));
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(self.invalid(
                    "duration",
                    format!("must be a positive time in seconds, got {d}"),
                ));
            }
        }
        self.numerical
            .validate()
            .map_err(|e| self.invalid("numerical", e.to_string()))?;
        self.integrator
            .validate()
            .map_err(|e| self.invalid("integrator", e.to_string()))?;
        self.reference
            .validate()
            .map_err(|(key, reason)| self.invalid(&key, reason))?;
        if (self.rig.sample_time - self.sample_time).abs() > 1e-12 * self.sample_time {
            return Err(self.invalid(
                "rig.sample_time",
                format!(
                    "must equal sample_time ({} s), got {} s (leave it out to inherit it)",
                    self.sample_time, self.rig.sample_time
                ),
            ));
        }
        self.rig
            .validate()
            .map_err(|e| self.invalid("rig", e.to_string()))?;
        if let Some(n) = &self.design.numerical {
            n.validate()
                .map_err(|e| self.invalid("design.numerical", e.to_string()))?;
        }
        self.design
            .physical
            .zpk()
            .map_err(|e| self.invalid("design.physical", e.to_string()))?;
        self.design
            .transfer
            .zpk()
            .map_err(|e| self.invalid("design.transfer", e.to_string()))?;
        let c = &self.controller;
        if !(c.beta.is_finite() && c.beta > 0.0) {
            return Err(self.invalid(
                "controller.beta",
                format!("must be a positive number (1/s), got {}", c.beta),
            ));
        }
        if let Some(b) = c.b {
            if !(b.is_finite() && b > 0.0) {
                return Err(self.invalid(
                    "controller.b",
                    format!("must be a positive number (1/s), got {b}"),
                ));
            }
        }
        let l = &self.limits;
        if !(l.max_error > 0.0 && l.max_displacement > 0.0) {
            return Err(self.invalid(
                "limits",
                "max_error and max_displacement must be positive (m)",
            ));
        }
        Ok(())
    }

    /// The design's linear models: the estimates of `[design]`, the numerical model linearised.
    pub fn linear_models(&self) -> Result<LinearModels, ConfigError> {
        let spec = self.design.numerical.as_ref().unwrap_or(&self.numerical);
        let numerical = spec
            .try_linearize()
            .map_err(|e| self.invalid("design.numerical", e.to_string()))?;
        Ok(LinearModels {
            numerical,
            physical: self.design.physical.clone(),
            transfer: self.design.transfer.clone(),
        })
    }

    /// The design parameters of `[controller]`.
    pub fn design_params(&self) -> DesignParams {
        DesignParams {
            beta: self.controller.beta,
            b: self.controller.b,
            properness_corner: self.controller.properness_corner,
        }
    }
}

/// Apply one `key.path=value` override; the value is read as a TOML value (number, boolean,
/// string, array, inline table) or, failing that, as a bare string.
pub fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), ConfigError> {
    let err = |msg: &str| ConfigError::Override {
        arg: arg.to_string(),
        msg: msg.to_string(),
    };
    let (path, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key.path=value"))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(err("the key path is empty"));
    }
    let value = parse_value(raw.trim());
    let keys: Vec<&str> = path.split('.').collect();
    let mut cur = table;
    for (i, k) in keys.iter().enumerate() {
        if k.is_empty() {
            return Err(err("empty component in the key path"));
        }
        if i + 1 == keys.len() {
            cur.insert((*k).to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry((*k).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(err(&format!(
                    "`{}` is not a table, cannot set `{}` inside it",
                    keys[..=i].join("."),
                    k
                )));
            }
        };
    }
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

#[cfg(test)]
mod tests;
