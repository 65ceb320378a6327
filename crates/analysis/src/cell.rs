//! One cell of a sweep or a campaign: a description (its TOML text) with overrides, its design,
//! the linear verdict of its loop and the full nonlinear virtual test against the virtual rig,
//! streamed into the evaluation criteria (no record is kept).
//!
//! `dss sweep` ([`crate::sweep`]) and the Python package's campaigns (`dss.campaign`) run their
//! cells through these functions, so that a cell of either gives the same numbers for the same
//! description and overrides.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf. Ser. 744, 012039 (max |e|);
//! Silva, C. E. et al. (2020), *Benchmark control problem for real-time hybrid simulation*, MSSP
//! 135, 106381 (the criteria J1–J3).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use dss::TestConfig;
use dss::clock::VirtualClock;
use dss::config::{Description, Scheme};
use dss::design::Design;
use dss::engine::{self, Layout, RowSink, RunOutcome, metrics};
use dss::outcome::Outcome;
use dss_motion::GroundMotion;
use dss_rig::VirtualRig;
use serde::Serialize;

use crate::delay::{self, SearchOptions};
use crate::error::Result;
use crate::loops::{DelayLoop, SchemeKind};
use crate::models::{Linearisation, TrueSubstructures};
use crate::pade;
use crate::sampled::{self, SampledLoop};
use crate::stability::LoopVerdict;

/// Maximum lag of J1's cross-correlation (s), as `dss simulate`'s summary computes it.
pub const J1_MAX_LAG_S: f64 = 0.1;

/// A cell's description: the base description's text with the cell's overrides applied,
/// validated, and its design (none for HS). A set of cells of one description is cheaper through
/// [`Base`], which parses the text once and shares designs; the result is the same.
pub fn configure(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<(TestConfig, Option<Design>)> {
    let (c, design) = Base::new(text, origin, base_dir)?.configure(overrides)?;
    Ok((c, design.map(Arc::unwrap_or_clone)))
}

/// How many designs a [`Base`] keeps (the most recently computed).
const DESIGNS_KEPT: usize = 64;

/// How many prepared motions a [`Base`] keeps (the most recently prepared; 40 s at 1 kHz is
/// 320 kB).
const MOTIONS_KEPT: usize = 8;

/// The base description of a set of cells (a sweep's), parsed once, and the designs and ground
/// motions its cells needed, by what each reads: each cell's overrides are applied to a copy of
/// the parsed document ([`Description::overridden`]); a cell whose design inputs equal those of
/// an earlier cell (a sweep that perturbs only the rig or the specimen, or the LSC and NLSC cells
/// of one point) shares that cell's design, and a cell whose motion inputs (the motion, the
/// sample time, the duration) equal an earlier cell's shares its prepared motion
/// ([`Base::motion`]). Safe to use from the threads of a sweep.
#[derive(Debug)]
pub struct Base {
    doc: Description,
    base_dir: PathBuf,
    /// The designs computed so far, by [`design_key`].
    designs: Kept<Design>,
    /// The motions prepared so far, by [`motion_key`].
    motions: Kept<GroundMotion>,
}

/// Values computed from a cell's description, by the text of what they read (a key), the most
/// recent `capacity` of them, oldest first.
#[derive(Debug)]
struct Kept<T> {
    capacity: usize,
    values: Mutex<Vec<(String, Arc<T>)>>,
}

impl<T> Kept<T> {
    fn new(capacity: usize) -> Self {
        Kept {
            capacity,
            values: Mutex::new(Vec::new()),
        }
    }

    /// The value kept under `key`, or the one `make` computes (then kept).
    fn get_or(&self, key: String, make: impl FnOnce() -> Result<T>) -> Result<Arc<T>> {
        let lock = || self.values.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, v)) = lock().iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(v));
        }
        // Computed outside the lock: two threads may both compute a value (the same), never
        // wait on each other.
        let v = Arc::new(make()?);
        let mut values = lock();
        if !values.iter().any(|(k, _)| *k == key) {
            if values.len() == self.capacity {
                values.remove(0);
            }
            values.push((key, Arc::clone(&v)));
        }
        Ok(v)
    }
}

impl Base {
    /// The description `text` (named `origin` in messages; relative paths against `base_dir`).
    ///
    /// # Errors
    /// A TOML syntax error of `text`, naming `origin`.
    pub fn new(text: &str, origin: &str, base_dir: &Path) -> Result<Self> {
        Ok(Base {
            doc: Description::parse(text, origin, &[])?,
            base_dir: base_dir.to_path_buf(),
            designs: Kept::new(DESIGNS_KEPT),
            motions: Kept::new(MOTIONS_KEPT),
        })
    }

    /// A cell's description: the base with `overrides` applied, validated, and its design (none
    /// for HS), shared with the earlier cells whose design inputs are the same. The same as
    /// [`configure`] of the base's text with `overrides`.
    ///
    /// # Errors
    /// A malformed override or one that does not fit the description, an invalid value (naming
    /// the `--set` that wrote it), or a design that refuses the estimates.
    pub fn configure(&self, overrides: &[String]) -> Result<(TestConfig, Option<Arc<Design>>)> {
        let doc = self.doc.overridden(overrides)?;
        let c = TestConfig::from_description(&doc, &self.base_dir)?;
        let design = match c.controller.scheme {
            Scheme::Hs => None,
            _ => Some(self.design(&c)?),
        };
        Ok((c, design))
    }

    /// The design of `c`, computed or the one of an earlier cell with the same inputs.
    fn design(&self, c: &TestConfig) -> Result<Arc<Design>> {
        self.designs
            .get_or(design_key(c)?, || Ok(dss::simulation::design(c)?))
    }

    /// The ground motion of a cell's description `c` (one of [`Base::configure`]'s), prepared
    /// as [`dss::simulation::prepare_motion`] does (at the sample time, fitted to the duration),
    /// or the one prepared for an earlier cell with the same motion, sample time and duration.
    ///
    /// # Errors
    /// The motion cannot be read or prepared (as `prepare_motion`).
    pub fn motion(&self, c: &TestConfig) -> Result<Arc<GroundMotion>> {
        self.motions.get_or(motion_key(c)?, || {
            Ok(dss::simulation::prepare_motion(
                &c.ground_motion,
                &c.base_dir,
                c.sample_time,
                c.duration,
            )?)
        })
    }
}

/// What [`dss::simulation::prepare_motion`] reads of a description: the motion, the sample time
/// and the duration (and the directory a motion file is relative to, the same for every cell of
/// a [`Base`]).
#[derive(Serialize)]
struct MotionInputs<'a> {
    ground_motion: &'a dss_motion::GroundMotionSpec,
    sample_time: f64,
    duration: Option<f64>,
}

/// [`MotionInputs`] of `c` as TOML text (equal texts, equal motions; as [`design_key`]).
fn motion_key(c: &TestConfig) -> Result<String> {
    toml::to_string(&MotionInputs {
        ground_motion: &c.ground_motion,
        sample_time: c.sample_time,
        duration: c.duration,
    })
    .map_err(|e| crate::error::AnalysisError::Numerical(format!("the motion's inputs: {e}")))
}

/// What [`dss::simulation::design`] reads of a description: `[design]` (the estimates, the
/// reduction, its numerical model), the numerical substructure where `[design]` has none (the
/// design linearises it), and the controller's `beta`, `b` and `properness_corner`; not the rig,
/// the specimen, the scheme, the limits or the sample time.
#[derive(Serialize)]
struct DesignInputs<'a> {
    design: &'a dss::config::DesignConfig,
    numerical: Option<&'a dss_structure::NumericalSpec>,
    beta: f64,
    b: Option<f64>,
    properness_corner: Option<f64>,
}

/// [`DesignInputs`] of `c` as TOML text: equal texts, equal designs (the numbers are written as
/// their shortest round-trip decimals, so two keys are equal only where the values are).
fn design_key(c: &TestConfig) -> Result<String> {
    let k = &c.controller;
    toml::to_string(&DesignInputs {
        design: &c.design,
        numerical: c.design.numerical.is_none().then_some(&c.numerical),
        beta: k.beta,
        b: k.b,
        properness_corner: k.properness_corner,
    })
    .map_err(|e| crate::error::AnalysisError::Numerical(format!("the design's inputs: {e}")))
}

/// The linear verdict of a cell's loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearCell {
    /// The sampled loop (the loop that runs at T) does not grow: no |z| > 1 (the verdict of
    /// `dss analyze stability`).
    pub linear_stable: bool,
    /// The continuous loop with the exact delay is stable.
    pub continuous_stable: bool,
    /// Largest real part of the continuous loop's Padé closed-loop poles (1/s).
    pub spectral_abscissa_per_s: Option<f64>,
    /// Every |z| of the sampled loop strictly below 1.
    pub sampled_stable: bool,
    /// Spectral radius of the sampled loop.
    pub sampled_spectral_radius: f64,
    /// Critical delay of the continuous loop (s), where there is one.
    pub continuous_tau_cr_s: Option<f64>,
}

/// The linear analysis of a cell: the continuous loop with the exact delay (and its Padé poles)
/// and the sampled loop, with the true substructures linearised as `linearisation` says.
pub fn linear(
    c: &TestConfig,
    design: Option<&Design>,
    pade_order: usize,
    linearisation: &Linearisation,
) -> Result<LinearCell> {
    let truth = TrueSubstructures::new(c, linearisation)?;
    let kind = match c.controller.scheme {
        Scheme::Hs => SchemeKind::Hs,
        Scheme::Lsc => SchemeKind::Lsc,
        Scheme::Nlsc => SchemeKind::nlsc(c.controller.nlsc_form),
    };
    let lp = DelayLoop::new(kind, &truth, design, &c.controller.hs)?;
    let search = SearchOptions {
        points_per_decade: 150,
        ..SearchOptions::default()
    };
    let exact = delay::analyse(&lp, pade_order, &search)?;
    let continuous = LoopVerdict::continuous(&exact, search.tau_limit(lp.tau));
    let poles = pade::closed_loop_poles(&lp, lp.tau, pade_order)?;
    let sl = SampledLoop::new(kind, &truth, design, &c.controller.hs, &c.integrator)?;
    let rho = sampled::spectral_radius(&sl.poles_z()?);
    let (stable, bounded, _) = sampled::LoopModes::of(&sl.open)?.verdict()?;
    Ok(LinearCell {
        linear_stable: bounded,
        continuous_stable: continuous.stable,
        spectral_abscissa_per_s: poles.first().map(|p| p.re),
        sampled_stable: stable,
        sampled_spectral_radius: rho,
        continuous_tau_cr_s: continuous.tau_cr_s,
    })
}

/// The evaluation criteria of a cell's virtual test.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct VirtualTest {
    /// How the test ended.
    pub outcome: Outcome,
    /// max |x_n − x_p| (m).
    pub max_abs_error_m: f64,
    /// J1, delay of x_p behind x_n (ms); NaN unless asked for.
    pub J1_ms: f64,
    /// J2, normalised RMS error (%).
    pub J2_percent: f64,
    /// J3, normalised peak error (%).
    pub J3_percent: f64,
    /// Peak |x_n| (m).
    pub peak_x_n_m: f64,
    /// Peak |x_p| measured (m).
    pub peak_x_p_m: f64,
    /// Peak measured |f_p| (N).
    pub peak_f_p_N: f64,
    /// Peak |u| (m).
    pub peak_u_m: f64,
    /// Peak |drift| per storey of the numerical substructure (m).
    pub peak_drift_m: Vec<f64>,
    /// Samples stepped.
    pub steps: usize,
}

/// The full nonlinear virtual test of a cell over `motion` (at the controller rate), against the
/// description's virtual rig, its rows into the sink `make_sink` makes (σ not recorded: no sink
/// of a cell reads it).
fn run_virtual<S: RowSink>(
    c: &TestConfig,
    design: Option<&Design>,
    motion: &GroundMotion,
    make_sink: impl FnOnce(Layout, usize) -> S,
) -> Result<RunOutcome<S>> {
    let mut controller = dss::simulation::build_controller(c, design)?;
    controller.record_sigma(false);
    let mut numerical = dss_structure::build_realtime(&c.numerical, &c.integrator, c.sample_time)
        .map_err(dss::DssError::from)?;
    let mut rig = VirtualRig::new(&c.rig).map_err(dss::DssError::from)?;
    let mut clock = VirtualClock::new();
    Ok(engine::run_into(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut clock,
        &motion.acc,
        &c.limits,
        &mut |_, _| {},
        make_sink,
    )
    .map_err(dss::DssError::from)?)
}

/// What a row of `dss sweep` needs of a cell's virtual test: how it ended and max |e| (m), the
/// rows streamed into [`metrics::MaxAbsError`] (nothing else accumulated). The same figures as
/// [`virtual_test`]'s `outcome` and `max_abs_error_m`.
pub fn virtual_verdict(
    c: &TestConfig,
    design: Option<&Design>,
    motion: &GroundMotion,
) -> Result<(Outcome, f64)> {
    let out = run_virtual(c, design, motion, |_, _| metrics::MaxAbsError::new())?;
    Ok((out.outcome, out.record.max_abs_error_m()))
}

/// The full nonlinear virtual test of a cell over `motion` (at the controller rate), against the
/// description's virtual rig, into the streaming metrics; `j1` also accumulates J1 (its
/// cross-correlation costs about 200 multiply-adds a sample).
pub fn virtual_test(
    c: &TestConfig,
    design: Option<&Design>,
    motion: &GroundMotion,
    j1: bool,
) -> Result<VirtualTest> {
    let j1 = j1.then_some((c.sample_time, J1_MAX_LAG_S));
    let out = run_virtual(c, design, motion, |layout, _| {
        metrics::Streaming::new(layout, j1)
    })?;
    let m = &out.record;
    let [peak_x_n_m, peak_x_p_m, peak_f_p, peak_u_m] = m.peaks();
    Ok(VirtualTest {
        max_abs_error_m: m.max_abs_error_m(),
        J1_ms: m.j1_ms(),
        J2_percent: m.j2_percent(),
        J3_percent: m.j3_percent(),
        peak_x_n_m,
        peak_x_p_m,
        peak_f_p_N: peak_f_p,
        peak_u_m,
        peak_drift_m: m.peak_drift_m().to_vec(),
        steps: out.steps,
        outcome: out.outcome,
    })
}
