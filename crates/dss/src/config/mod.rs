//! The test description: one TOML file, SI units throughout.
//!
//! ```toml
//! title = "Enokida, Stoten & Kajiwara (2016), accurate estimates"
//! sample_time = 0.001                 # controller sample time T (s)
//! duration = 40.0                     # s (default: the ground motion's length)
//!
//! ground_motion = { builtin = "default" }   # or { file = "...", column = 1, units = "cm/s2", scale = 0.3 }
//!
//! [numerical]                         # the simulated numerical substructure (a shear building;
//!                                     # or mass = [...], stiffness = [[...]], ...: see MatrixSpec)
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
//! # numerical = { ... a shear building or matrices ... }   (default: the linearised [numerical])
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
use dss_structure::{IntegratorSpec, NumericalSpec};
use serde::{Deserialize, Serialize};

pub use document::{Description, KeyPath, Origin, Override, Step};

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
    /// A value is missing or not physical. `at` says where the value came from: `, line 57` of
    /// the file, ` (--set limits.window=-1)`, or nothing for a default.
    #[error("{file}{at}: {key}: {msg}")]
    Invalid {
        /// The file.
        file: String,
        /// Where in it (or which `--set`), empty when unknown.
        at: String,
        /// Dotted key path, e.g. `limits.window` or `numerical.storeys[0].damping`.
        key: String,
        /// What was expected.
        msg: String,
    },
    /// A `--set` override is malformed (no `=`, an empty key, not a key path): a usage error,
    /// exit status 2.
    #[error("--set {arg}: {msg}")]
    Override {
        /// The override as given.
        arg: String,
        /// What was expected.
        msg: String,
    },
    /// A `--set` override does not fit the description (a key inside a number, an index past
    /// the end of an array).
    #[error("--set {arg}: {msg}")]
    OverridePath {
        /// The override as given.
        arg: String,
        /// What was wrong.
        msg: String,
    },
}

impl ConfigError {
    /// Whether this is a command-line usage error (a malformed `--set`), exit status 2.
    pub fn is_usage(&self) -> bool {
        matches!(self, ConfigError::Override { .. })
    }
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
    /// `β` of the error loop (1/s). `beta = "auto"` in the description is held as NaN (see
    /// [`ControllerConfig::beta_auto`]): `dss_analysis::tune` chooses β (and b, the properness
    /// corner where not given) before the test is built; written back as `"auto"`.
    #[serde(
        default = "default_beta",
        deserialize_with = "beta_or_auto",
        serialize_with = "write_beta"
    )]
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

impl ControllerConfig {
    /// `beta = "auto"`: β (and b, the corner, where not given) are to be chosen by
    /// `dss_analysis::tune` from the sampled loop's margins.
    pub fn beta_auto(&self) -> bool {
        self.beta.is_nan()
    }
}

/// `beta`: a number, or `"auto"` (held as NaN).
fn beta_or_auto<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Beta {
        Value(f64),
        Word(String),
    }
    match Beta::deserialize(d)? {
        // NaN is how "auto" is held: a NaN (or infinite) number is refused, never taken for it.
        Beta::Value(v) if !v.is_finite() => Err(serde::de::Error::custom(format!(
            "expected a finite number (1/s) or \"auto\", got {v}"
        ))),
        Beta::Value(v) => Ok(v),
        Beta::Word(w) if w == "auto" => Ok(f64::NAN),
        Beta::Word(w) => Err(serde::de::Error::custom(format!(
            "expected a number (1/s) or \"auto\", got \"{w}\""
        ))),
    }
}

fn write_beta<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_nan() {
        s.serialize_str("auto")
    } else {
        s.serialize_f64(*v)
    }
}

/// `[design]`: the estimated linear models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignConfig {
    /// Linear model of the physical substructure.
    pub physical: PhysicalModel,
    /// Linear model of the transfer system.
    pub transfer: TransferModel,
    /// Numerical model for design (either form); default: the linearised `[numerical]`.
    #[serde(default)]
    pub numerical: Option<NumericalSpec>,
    /// `reduction = { max_frequency_hz, tolerance }`: the reduced interface model of a numerical
    /// model above [`crate::design::reduction::DIRECT_MAX_DOFS`] DOFs (see docs/configuration.md).
    #[serde(default)]
    pub reduction: Option<ReductionConfig>,
}

/// `[design] reduction`: the frequency range and error of the reduced interface model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReductionConfig {
    /// Highest frequency (Hz) checked; default the transfer system's bandwidth `a/(2π)`.
    #[serde(default)]
    pub max_frequency_hz: Option<f64>,
    /// Largest relative frequency-response error (default 0.01).
    #[serde(default)]
    pub tolerance: Option<f64>,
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

/// `[output]`: how the outputs are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Significant digits of the reals in the CSV files (`timeseries.csv`), 1 to 17
    /// ([`crate::digits`]); absent (the default): the shortest decimal that reads back to the
    /// same `f64`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csv_digits: Option<u8>,
}

impl OutputConfig {
    /// Nothing set.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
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
    /// The simulated numerical substructure: a shear building or matrices.
    pub numerical: NumericalSpec,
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
    /// `[output]`: how the outputs are written.
    #[serde(default, skip_serializing_if = "OutputConfig::is_default")]
    pub output: OutputConfig,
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
    /// `[link]`: the protocol of the link to the rig (read and checked by `dss-rt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<toml::Table>,
    /// `[uncertainty]`: standard deviations of parameters for perturbed plants (read and checked
    /// by `dss_analysis::uncertainty`; `dss tune` and `beta = "auto"` use them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<toml::Table>,
    /// `[tune]`: the targets of `beta = "auto"` / `dss tune` (read and checked by
    /// `dss_analysis::tune`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<toml::Table>,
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
        let doc = Description::parse(text, origin, overrides)?;
        Self::from_description(&doc, base_dir)
    }

    /// Deserialise and validate a description whose overrides are applied; errors name the
    /// file's line or the `--set` the offending value came from.
    pub fn from_description(doc: &Description, base_dir: &Path) -> Result<Self, ConfigError> {
        let mut cfg: TestConfig = doc.deserialize()?;
        // `rig.sample_time` defaults to the top-level `sample_time`.
        if cfg.rig.sample_time.is_nan() {
            cfg.rig.sample_time = cfg.sample_time;
        }
        cfg.base_dir = base_dir.to_path_buf();
        cfg.origin = doc.origin().to_string();
        // Matrices given as files are read once, here (relative to the description's folder).
        let resolved = cfg
            .numerical
            .resolve_files(base_dir)
            .map_err(|e| cfg.structure_error("numerical", e))
            .and_then(|()| match &mut cfg.design.numerical {
                Some(n) => n
                    .resolve_files(base_dir)
                    .map_err(|e| cfg.structure_error("design.numerical", e)),
                None => Ok(()),
            });
        resolved
            .and_then(|()| cfg.validate())
            .map_err(|e| match e {
                ConfigError::Invalid { file, at, key, msg } => ConfigError::Invalid {
                    at: if at.is_empty() { doc.at(&key) } else { at },
                    file,
                    key,
                    msg,
                },
                other => other,
            })?;
        Ok(cfg)
    }

    fn invalid(&self, key: impl Into<String>, msg: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            file: self.origin.clone(),
            at: String::new(),
            key: key.into(),
            msg: msg.into(),
        }
    }

    /// Check every value; errors name the key path.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let ts = self.sample_time;
        dss_check::above_at_most("sample_time", ts, 0.0, 0.1).map_err(|e| self.checked(e))?;
        if let Some(d) = self.duration {
            dss_check::positive("duration", d).map_err(|e| self.checked(e))?;
            dss_check::test_sample_count("duration", d, ts).map_err(|e| self.checked(e))?;
        }
        if let Some(d) = self.ground_motion.duration {
            dss_check::sample_count("ground_motion.duration", d, ts)
                .map_err(|e| self.checked(e))?;
        }
        self.numerical
            .validate()
            .map_err(|e| self.structure_error("numerical", e))?;
        self.integrator
            .validate()
            .map_err(|e| self.structure_error("integrator", e))?;
        self.reference
            .validate()
            .map_err(|(key, reason)| self.invalid(&key, reason))?;
        if (self.rig.sample_time - ts).abs() > 1e-12 * ts {
            return Err(self.invalid(
                "rig.sample_time",
                format!(
                    "must equal sample_time ({ts} s), got {} s (leave it out to inherit it)",
                    self.rig.sample_time
                ),
            ));
        }
        self.rig.validate().map_err(|e| match e {
            dss_rig::RigError::InvalidSpec { key, reason } => self.invalid(key, reason),
            other => self.invalid("rig", other.to_string()),
        })?;
        if let Some(n) = &self.design.numerical {
            n.validate()
                .map_err(|e| self.structure_error("design.numerical", e))?;
        }
        self.design
            .physical
            .zpk()
            .map_err(|e| self.design_error("design.physical", e))?;
        self.design
            .transfer
            .zpk()
            .map_err(|e| self.design_error("design.transfer", e))?;
        if let Some(n) = self.output.csv_digits
            && !(1..=crate::digits::MAX).contains(&n)
        {
            return Err(self.invalid(
                "output.csv_digits",
                format!(
                    "must be 1 to {} significant digits, got {n} (leave it out for the shortest round-trip decimal)",
                    crate::digits::MAX
                ),
            ));
        }
        self.validate_controller()?;
        self.validate_limits()
    }

    fn validate_controller(&self) -> Result<(), ConfigError> {
        let c = &self.controller;
        let k = dss_check::Keys::new("controller");
        let check = |r: dss_check::Result<f64>| r.map(drop).map_err(|e| self.checked(e));
        if !c.beta_auto() {
            check(k.positive("beta", c.beta))?;
        }
        if let Some(b) = c.b {
            check(k.positive("b", b))?;
        }
        if let Some(w) = c.properness_corner {
            check(k.positive("properness_corner", w))?;
        }
        crate::controller::HybridSimulation::new(c.hs, self.sample_time)
            .map_err(|e| self.design_error("", e))?;
        Ok(())
    }

    /// `[limits]`: every threshold finite and of its sign; the tracking window at least one
    /// sample.
    fn validate_limits(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        let k = dss_check::Keys::new("limits");
        let check = |r: dss_check::Result<f64>| r.map(drop).map_err(|e| self.checked(e));
        check(k.positive("max_error", l.max_error))?;
        check(k.positive("max_displacement", l.max_displacement))?;
        check(k.positive("max_relative_error", l.max_relative_error))?;
        check(k.non_negative("error_floor", l.error_floor))?;
        check(k.non_negative("max_growth_rate", l.max_growth_rate))?;
        check(k.positive("window", l.window))?;
        if l.window < self.sample_time {
            return Err(self.invalid(
                "limits.window",
                format!(
                    "must be at least one sample ({} s), got {} s",
                    self.sample_time, l.window
                ),
            ));
        }
        Ok(())
    }

    /// A failed [`dss_check`] check as a [`ConfigError::Invalid`].
    fn checked(&self, e: dss_check::Invalid) -> ConfigError {
        self.invalid(e.key, e.reason)
    }

    /// A structure error under `prefix` (`numerical.storeys[0].damping`).
    fn structure_error(&self, prefix: &str, e: dss_structure::StructureError) -> ConfigError {
        match e {
            dss_structure::StructureError::InvalidField { field, reason } if !field.is_empty() => {
                self.invalid(format!("{prefix}.{field}"), reason)
            }
            other => self.invalid(prefix, other.to_string()),
        }
    }

    /// A design-model error: its key (`physical.mass`, `controller.hs.order`) under `design.`
    /// where it is relative to `[design]`.
    fn design_error(&self, prefix: &str, e: crate::design::DesignError) -> ConfigError {
        match e {
            crate::design::DesignError::Parameter { key, msg } => {
                let key = if key.starts_with("controller.") || prefix.is_empty() {
                    key.to_string()
                } else {
                    format!("design.{key}")
                };
                self.invalid(key, msg)
            }
            other => self.invalid(prefix, other.to_string()),
        }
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

    /// The reduced interface model's parameters of `[design] reduction`.
    pub fn reduction_params(&self) -> crate::design::ReductionParams {
        let d = crate::design::ReductionParams::default();
        match self.design.reduction {
            Some(r) => crate::design::ReductionParams {
                max_frequency_hz: r.max_frequency_hz,
                tolerance: r.tolerance.unwrap_or(d.tolerance),
            },
            None => d,
        }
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

/// Apply one `key.path=value` override to a parsed table (for callers that build a description
/// as a table; [`TestConfig::load`] edits the text itself and keeps its line numbers). The value
/// is read as a TOML value (number, boolean, string, array, inline table) or, failing that, as a
/// bare string; array elements are reached by index (`numerical.storeys.0.damping`).
pub fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), ConfigError> {
    let o = Override::parse(arg)?;
    let fail = |msg: String| ConfigError::OverridePath {
        arg: arg.to_string(),
        msg,
    };
    let value = parse_value(&o.raw);
    let steps = &o.path.0;
    let mut cur: &mut toml::Value = table
        .entry(match &steps[0] {
            Step::Key(k) => k.clone(),
            Step::Index(_) => return Err(fail("the path must start with a key".into())),
        })
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for (i, step) in steps.iter().enumerate().skip(1) {
        let here = KeyPath(steps[..i].to_vec());
        cur = match (step, cur) {
            (Step::Key(k), toml::Value::Table(t)) => t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Step::Index(j), toml::Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*j)
                    .ok_or_else(|| fail(format!("`{here}` has {len} element(s), not {j}")))?
            }
            (Step::Key(k), _) => {
                return Err(fail(format!(
                    "`{here}` is not a table, cannot set `{k}` inside it"
                )));
            }
            (Step::Index(j), _) => {
                return Err(fail(format!(
                    "`{here}` is not an array, it has no element {j}"
                )));
            }
        };
    }
    *cur = value;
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

mod document;

#[cfg(test)]
mod tests;
