//! A virtual substructured test from a [`TestConfig`]: ground motion, design, controller,
//! numerical substructure, virtual rig, the monolithic reference, the run and its summary.

use std::path::Path;

use dss_motion::{GroundMotion, GroundMotionSpec};
use dss_rig::{Rig, VirtualRig};
use dss_structure::{
    HysteresisSpec, NumericalSpec, PhysicalSpec, Response, StructureError, build_realtime,
    simulate_partial,
};
use serde::Serialize;

use crate::DssError;
use crate::clock::VirtualClock;
use crate::config::{NlscForm, Scheme, TestConfig};
use crate::controller::{Controller, HybridSimulation, Lsc, NlscBlock, NlscReduced};
use crate::design::Design;
use crate::engine::{self, RunOutcome, ch, metrics};
use crate::outcome::{self, LinearVerdict, Outcome, Remark, TrackingFigure};

/// A finished virtual test.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The description it ran (after overrides).
    pub config: TestConfig,
    /// The ground motion at the controller rate.
    pub motion: GroundMotion,
    /// The design (none for HS).
    pub design: Option<Design>,
    /// The run.
    pub outcome: RunOutcome,
    /// The monolithic emulated system's response (if enabled; up to its failure if it failed).
    pub reference: Option<Response>,
    /// Why and when the monolithic reference stopped early, if it did.
    pub reference_failure: Option<ReferenceFailure>,
    /// The emulated structure's description.
    pub emulated: NumericalSpec,
    /// Evaluation criteria.
    pub summary: Summary,
}

/// How the monolithic reference ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceStatus {
    /// Solved over the whole test.
    Completed,
    /// Stopped early (no convergence or a non-finite response); the test itself is unaffected.
    Failed,
}

/// Why and when the monolithic reference stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceFailure {
    /// Time of the step that failed (s); the reference is known before it.
    pub failed_at_s: f64,
    /// What went wrong and what to do about it.
    pub reason: String,
}

/// The monolithic reference's run: the emulated structure, its response (up to the failure, if
/// any) and the failure.
#[derive(Debug, Clone)]
pub struct ReferenceRun {
    /// The emulated structure.
    pub emulated: NumericalSpec,
    /// Its response, one sample per controller sample up to the last one solved.
    pub response: Response,
    /// Why it stopped early, if it did.
    pub failure: Option<ReferenceFailure>,
}

/// The monolithic reference in `summary.json`: its status and its peaks (over the part solved,
/// i.e. before `failed_at_s` when it failed).
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceSummary {
    /// `completed` or `failed`.
    pub status: ReferenceStatus,
    /// When it failed (s); `null` when completed.
    pub failed_at_s: Option<f64>,
    /// Why it failed; `null` when completed.
    pub reason: Option<String>,
    /// Peak |interface displacement| (m).
    pub peak_x_n_m: f64,
    /// Peak |drift| of each storey of the numerical substructure (m).
    pub peak_drift_m: Vec<f64>,
    /// Peak |displacement| of the top DOF (m).
    pub peak_top_m: f64,
}

/// The ground motion as run.
#[derive(Debug, Clone, Serialize)]
pub struct MotionSummary {
    /// Name.
    pub name: String,
    /// Where it came from.
    pub source: String,
    /// Peak ground acceleration (m/s²).
    pub pga_m_s2: f64,
    /// Sample time of the motion as run, after resampling to the controller rate (s).
    pub dt_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// The record's own time step, as read (s).
    pub record_dt_s: f64,
    /// Where `record_dt_s` came from: `header`, `time_column`, `option`, `forced`,
    /// `builtin`, or `memory` for a record built in code.
    pub dt_from: String,
    /// The unit of the record's values (`g`, `m/s2`, `cm/s2`).
    pub units: String,
    /// Where `units` came from: `header`, `option`, `forced`, `format` (PEER:
    /// g), `builtin`, or `memory`.
    pub units_from: String,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
pub struct Summary {
    /// Scheme (`hs`, `lsc`, `nlsc`).
    pub scheme: String,
    /// NLSC realisation, if NLSC.
    pub nlsc_form: Option<String>,
    /// How the test ended ([`crate::outcome`]).
    pub outcome: Outcome,
    /// The linear stability verdict of the loop, where a command computed it (`dss simulate`,
    /// `dss reproduce`); set it with [`Summary::set_linear`].
    pub linear: Option<LinearVerdict>,
    /// What qualifies a completed test: `linearly-unstable`, `bounded-by-hysteresis`,
    /// `far-from-reference` ([`outcome::remarks`]).
    pub remarks: Vec<Remark>,
    /// The tracking check's figure beside its threshold `limits.max_relative_error`.
    pub tracking: TrackingFigure,
    /// max |x_n − x_p| (m).
    pub max_abs_error_m: f64,
    /// RTHS benchmark J1, delay of x_p behind x_n (ms).
    pub J1_ms: f64,
    /// RTHS benchmark J2, normalised RMS error (%).
    pub J2_percent: f64,
    /// RTHS benchmark J3, normalised peak error (%).
    pub J3_percent: f64,
    /// RTHS benchmark J4–J9 against the monolithic reference ([`crate::criteria::VsReference`]);
    /// `null` without a reference.
    pub vs_reference: Option<crate::criteria::VsReference>,
    /// Peak |x_n| (m).
    pub peak_x_n_m: f64,
    /// Peak |x_p| measured (m).
    pub peak_x_p_m: f64,
    /// Peak |drift| per storey of the numerical substructure (m).
    pub peak_drift_m: Vec<f64>,
    /// The monolithic emulated system.
    pub reference: Option<ReferenceSummary>,
    /// max |x_n − x_n,reference| over the test (m) (up to the reference's failure, if it failed).
    pub max_abs_error_vs_reference_m: Option<f64>,
    /// The same over the reference's peak |x_n| (above [`outcome::FAR_FROM_REFERENCE`]: the
    /// remark `far-from-reference`).
    pub relative_error_vs_reference: Option<f64>,
    /// Peak measured |f_p| (N).
    pub peak_f_p_N: f64,
    /// Peak |u| (m): the controller's command, before the rig's D/A converter.
    pub peak_u_m: f64,
    /// Samples whose command the rig's D/A converter saturated (`[rig.command_converter]`;
    /// the rig's `COMMAND_SATURATION` flag in `rig_status`): reported, not a stop. 0 without
    /// a converter.
    pub command_saturated_samples: usize,
    /// The same over the samples recorded ([`metrics::command_saturated_fraction`]).
    pub command_saturated_fraction: f64,
    /// Samples stepped.
    pub steps: usize,
    /// Samples planned.
    pub planned_steps: usize,
    /// Controller sample time (s).
    pub sample_time_s: f64,
    /// Wall time of the loop (s).
    pub wall_time_s: f64,
    /// Real-time factor (test duration / wall time).
    pub real_time_factor: f64,
    /// The ground motion.
    pub ground_motion: MotionSummary,
    /// A substructure has a hysteretic (nonlinear) law (for the remark `bounded-by-hysteresis`).
    #[serde(skip)]
    pub hysteretic: bool,
}

impl Summary {
    /// Set the linear verdict and the remarks that follow from it.
    pub fn set_linear(&mut self, linear: LinearVerdict) {
        self.linear = Some(linear);
        self.update_remarks();
    }

    /// Recompute [`Summary::remarks`] from the outcome, the linear verdict and the reference.
    pub fn update_remarks(&mut self) {
        self.remarks = outcome::remarks(
            &self.outcome,
            self.linear.as_ref(),
            self.hysteretic,
            self.relative_error_vs_reference,
        );
    }
}

/// A substructure of the description has a nonlinear (hysteretic) restoring law.
fn has_hysteresis(cfg: &TestConfig) -> bool {
    let nonlinear = |h: &HysteresisSpec| !matches!(h, HysteresisSpec::Linear { .. });
    cfg.numerical.laws().into_iter().any(nonlinear) || nonlinear(&specimen_law(cfg))
}

/// Load the ground motion of a description, resample it to the controller rate and fit it to the
/// configured duration (truncated, or padded with zeros for free vibration afterwards).
pub fn prepare_motion(
    spec: &GroundMotionSpec,
    base_dir: &Path,
    ts: f64,
    duration: Option<f64>,
) -> Result<GroundMotion, DssError> {
    fit_motion(spec.load(base_dir)?, ts, duration)
}

/// Fit a ground motion to a test: resampled to the controller rate `ts` and fitted to the
/// configured duration (truncated, or padded with zeros for free vibration afterwards), as
/// [`prepare_motion`] does with the description's own motion (for a motion given in memory).
pub fn fit_motion(
    g: GroundMotion,
    ts: f64,
    duration: Option<f64>,
) -> Result<GroundMotion, DssError> {
    // The record at the controller rate must fit in memory (an explicit duration is checked with
    // the description).
    dss_check::sample_count("ground_motion", g.duration(), ts)
        .map_err(|e| DssError::Other(format!("{e} (shorten it with `duration`)")))?;
    let g = if (g.dt - ts).abs() > 1e-12 * ts {
        g.resample(ts)?
    } else {
        g
    };
    let g = match duration {
        Some(d) if d < g.duration() - 0.5 * ts => g.truncated(d)?,
        Some(d) if d > g.duration() + 0.5 * ts => g.padded(d - g.duration())?,
        _ => g,
    };
    // A short record without a `duration` makes a short test.
    if g.acc.len() < dss_check::MIN_TEST_SAMPLES {
        return Err(DssError::Other(format!(
            "ground motion: the test would have only {} samples ({} s at a sample time of {ts} s); \
             a test needs at least {} for its criteria and its tracking check to mean anything: \
             give a longer record, or a `duration` (the record is then followed by free vibration)",
            g.acc.len(),
            g.duration(),
            dss_check::MIN_TEST_SAMPLES
        )));
    }
    Ok(g)
}

/// The physical substructure as the emulated structure sees it: the virtual rig's specimen.
pub fn physical_spec(cfg: &TestConfig) -> PhysicalSpec {
    let s = &cfg.rig.specimen;
    PhysicalSpec {
        mass: s.mass,
        damping: s.damping,
        hysteresis: specimen_law(cfg),
    }
}

fn specimen_law(cfg: &TestConfig) -> HysteresisSpec {
    // A validated rig spec has exactly one of `stiffness` and `hysteresis`.
    cfg.rig
        .specimen
        .restoring_law()
        .unwrap_or(HysteresisSpec::Linear { k: 0.0 })
}

/// Design the controllers of a description (`None` for HS).
pub fn design(cfg: &TestConfig) -> Result<Design, DssError> {
    if cfg.controller.beta_auto() {
        return Err(crate::design::DesignError::Parameter {
            key: "controller.beta",
            msg: "is \"auto\": choose it first (dss_analysis::tune::resolve; the dss commands do)"
                .into(),
        }
        .into());
    }
    Ok(Design::with_reduction(
        &cfg.linear_models()?,
        &cfg.design_params(),
        &cfg.reduction_params(),
    )?)
}

/// Build the controller a description asks for.
pub fn build_controller(
    cfg: &TestConfig,
    design: Option<&Design>,
) -> Result<Box<dyn Controller>, DssError> {
    let ts = cfg.sample_time;
    let need = || design.ok_or_else(|| DssError::Other("this scheme needs a design".to_string()));
    Ok(match cfg.controller.scheme {
        Scheme::Hs => Box::new(HybridSimulation::new(cfg.controller.hs, ts)?),
        Scheme::Lsc => Box::new(Lsc::new(&need()?.discretise(ts)?)?),
        Scheme::Nlsc => match cfg.controller.nlsc_form {
            NlscForm::Reduced => Box::new(NlscReduced::new(need()?, ts)?),
            NlscForm::Block => Box::new(NlscBlock::new(need()?, ts)?),
        },
    })
}

/// Run the monolithic emulated system under the same ground motion (implicit Newmark with the
/// options of `[reference]`). Never fails the test: a failure of the solver (no convergence, a
/// non-finite response, inputs it refuses) keeps the samples solved before it and says why and
/// when it stopped.
pub fn reference(cfg: &TestConfig, ground_acc: &[f64]) -> ReferenceRun {
    let (emulated, solved) = emulated_and_solve(cfg, ground_acc);
    let (response, failure) = match solved {
        Ok(run) => (run.response, run.failure),
        Err(e) => (
            Response {
                dt: cfg.sample_time,
                x: Vec::new(),
                v: Vec::new(),
                a: Vec::new(),
                drift: Vec::new(),
                storey_force: Vec::new(),
                hysteretic_force: Vec::new(),
                iterations: Vec::new(),
            },
            Some(e),
        ),
    };
    ReferenceRun {
        emulated,
        response,
        failure: failure.map(|e| reference_failure(cfg, &e)),
    }
}

/// The emulated structure of a description (the numerical one, unchanged, if it cannot be
/// formed: the solve then reports why) and its monolithic solution.
fn emulated_and_solve(
    cfg: &TestConfig,
    ground_acc: &[f64],
) -> (
    NumericalSpec,
    Result<dss_structure::PartialResponse, StructureError>,
) {
    match cfg.numerical.emulated(&physical_spec(cfg)) {
        Ok(emulated) => {
            let solved = simulate_partial(
                &emulated,
                cfg.reference.newmark_options(),
                cfg.sample_time,
                ground_acc,
                None,
            );
            (emulated, solved)
        }
        Err(e) => (cfg.numerical.clone(), Err(e)),
    }
}

/// The emulated structure of a description (the physical substructure put back).
pub fn emulated(cfg: &TestConfig) -> Result<NumericalSpec, DssError> {
    Ok(cfg.numerical.emulated(&physical_spec(cfg))?)
}

/// The failure of the reference, in words with advice that works.
fn reference_failure(cfg: &TestConfig, e: &StructureError) -> ReferenceFailure {
    let r = &cfg.reference;
    // Times on the sample grid, without round-off noise.
    let grid = |t: f64| (t * 1e9).round() / 1e9;
    let (at, what, advice) = match e {
        StructureError::NoConvergence {
            time,
            iterations,
            halvings,
            increment,
            tolerance,
            ..
        } => (
            grid(*time),
            format!(
                "Newton-Raphson did not converge within {iterations} iterations, even after \
                 halving the step {halvings} times (last displacement increment {increment:.1e} \
                 of the displacement scale, tolerance {tolerance:.1e})"
            ),
            format!(
                "raise reference.max_iterations (now {}) or reference.max_halvings (now {}), or \
                 relax reference.tolerance (now {:e})",
                r.max_iterations, r.max_halvings, r.tolerance
            ),
        ),
        StructureError::Diverged { time, .. } => (
            grid(*time),
            "its response became non-finite".to_string(),
            "check the ground motion's units and scale and the structure's parameters (the \
             emulated structure itself diverges under this motion)"
                .to_string(),
        ),
        other => (0.0, other.to_string(), "check the description".to_string()),
    };
    ReferenceFailure {
        failed_at_s: at,
        reason: format!(
            "the monolithic reference (implicit Newmark on the emulated structure) stopped at \
             t = {at} s: {what}. The test's own results are complete; to get a reference, \
             {advice}; or leave it out with --set reference.enabled=false"
        ),
    }
}

/// Run a virtual test as described; `progress(k, n)` reports the loop's progress.
pub fn simulate(
    cfg: &TestConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Simulation, DssError> {
    let motion = prepare_motion(
        &cfg.ground_motion,
        &cfg.base_dir,
        cfg.sample_time,
        cfg.duration,
    )?;
    let mut rig = VirtualRig::new(&cfg.rig)?;
    simulate_with(cfg, motion, &mut rig, progress)
}

/// [`simulate`] over a given ground motion (at the controller rate: [`fit_motion`]) and against
/// a given rig (the description's [`VirtualRig`], or one wrapped by the caller, as the Python
/// package wraps it to stop the test on Ctrl-C).
pub fn simulate_with(
    cfg: &TestConfig,
    motion: GroundMotion,
    rig: &mut dyn Rig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Simulation, DssError> {
    let ts = cfg.sample_time;
    let design = match cfg.controller.scheme {
        Scheme::Hs => None,
        _ => Some(design(cfg)?),
    };
    let mut controller = build_controller(cfg, design.as_ref())?;
    let mut numerical = build_realtime(&cfg.numerical, &cfg.integrator, ts)?;
    let mut clock = VirtualClock::new();
    let outcome = engine::run(
        numerical.as_mut(),
        controller.as_mut(),
        rig,
        &mut clock,
        &motion.acc,
        &cfg.limits,
        progress,
    )?;
    let reference_run = if cfg.reference.enabled {
        Some(reference(cfg, &motion.acc))
    } else {
        None
    };
    let summary = summarise(cfg, &motion, &outcome, reference_run.as_ref());
    let (emulated, reference, reference_failure) = match reference_run {
        Some(r) => (r.emulated, Some(r.response), r.failure),
        None => (emulated(cfg)?, None, None),
    };
    Ok(Simulation {
        config: cfg.clone(),
        motion,
        design,
        outcome,
        reference,
        reference_failure,
        emulated,
        summary,
    })
}

/// The evaluation criteria of a run.
pub fn summarise(
    cfg: &TestConfig,
    motion: &GroundMotion,
    outcome: &RunOutcome,
    reference: Option<&ReferenceRun>,
) -> Summary {
    let r = &outcome.record;
    let x_n = r.column(ch::X_N);
    let x_p = r.column(ch::X_P);
    let ts = cfg.sample_time;
    let storeys = cfg.numerical.storey_count();
    let peak_drift_m: Vec<f64> = (0..storeys)
        .map(|j| {
            r.get(&format!("drift_{j}_m"))
                .map_or(f64::NAN, metrics::max_abs)
        })
        .collect();
    let (ref_summary, vs_ref) = match reference {
        Some(run) => {
            let (summary, vs) = reference_summary(cfg, run, x_n);
            (Some(summary), Some(vs))
        }
        None => (None, None),
    };
    let relative_vs_ref = match (&ref_summary, vs_ref) {
        (Some(rs), Some(d)) if rs.peak_x_n_m > 0.0 => Some(d / rs.peak_x_n_m),
        _ => None,
    };
    let duration = outcome.steps as f64 * ts;
    let mut summary = Summary {
        scheme: cfg.controller.scheme.name().to_string(),
        nlsc_form: (cfg.controller.scheme == Scheme::Nlsc).then(|| {
            match cfg.controller.nlsc_form {
                NlscForm::Reduced => "reduced",
                NlscForm::Block => "block",
            }
            .to_string()
        }),
        outcome: outcome.outcome.clone(),
        linear: None,
        remarks: Vec::new(),
        tracking: outcome.tracking,
        max_abs_error_m: metrics::max_abs(r.column(ch::E)),
        J1_ms: metrics::j1_ms(x_n, x_p, ts, 0.1),
        J2_percent: metrics::j2_percent(x_n, x_p),
        J3_percent: metrics::j3_percent(x_n, x_p),
        vs_reference: reference.map(|run| {
            let numerical = cfg.numerical.dofs();
            crate::criteria::VsReference::evaluate(
                x_p,
                cfg.numerical.interface_dof(),
                numerical,
                |j| r.get(&format!("x_{j}_m")).unwrap_or_default().to_vec(),
                |j| run.response.displacement(j),
            )
        }),
        peak_x_n_m: metrics::max_abs(x_n),
        peak_x_p_m: metrics::max_abs(x_p),
        peak_drift_m,
        reference: ref_summary,
        max_abs_error_vs_reference_m: vs_ref,
        relative_error_vs_reference: relative_vs_ref,
        peak_f_p_N: metrics::max_abs(r.column(ch::F_P)),
        peak_u_m: metrics::max_abs(r.column(ch::U)),
        command_saturated_samples: metrics::command_saturated_samples(r.column(ch::STATUS)),
        command_saturated_fraction: metrics::command_saturated_fraction(r.column(ch::STATUS)),
        steps: outcome.steps,
        planned_steps: motion.acc.len(),
        sample_time_s: ts,
        wall_time_s: outcome.wall_time_s,
        real_time_factor: if outcome.wall_time_s > 0.0 {
            duration / outcome.wall_time_s
        } else {
            f64::INFINITY
        },
        ground_motion: MotionSummary {
            name: motion.name.clone(),
            source: motion.source.clone(),
            pga_m_s2: motion.pga(),
            dt_s: motion.dt,
            duration_s: motion.duration(),
            record_dt_s: motion.reading.as_ref().map_or(motion.dt, |r| r.dt_s),
            dt_from: motion
                .reading
                .as_ref()
                .map_or("memory", |r| r.dt_from.as_str())
                .to_string(),
            units: motion
                .reading
                .as_ref()
                .map_or("m/s2", |r| r.units.as_str())
                .to_string(),
            units_from: motion
                .reading
                .as_ref()
                .map_or("memory", |r| r.units_from.as_str())
                .to_string(),
        },
        hysteretic: has_hysteresis(cfg),
    };
    summary.update_remarks();
    summary
}

/// The outcome in words, with the linear verdict and the remarks: e.g. `completed`,
/// `completed, but the loop is linearly unstable (τ_cr = 2.31 ms < τ = 6.00 ms) and bounded by
/// hysteresis; far from the reference (82 % of its peak)`, or
/// `TRACKING LOST at 20.000 s — tracking lost: …`.
pub fn verdict_text(s: &Summary) -> String {
    let o = &s.outcome;
    if !o.is_completed() {
        return format!("{} — {}", o.headline(), o.reason);
    }
    let mut out = "completed".to_string();
    let linear = s.linear.as_ref();
    if s.remarks.contains(&Remark::LinearlyUnstable) {
        let tau = linear.map_or(String::new(), |l| match l.tau_cr_s {
            Some(0.0) => " (even without delay)".to_string(),
            Some(t) => format!(
                " (τ_cr = {:.2} ms < τ = {:.2} ms)",
                1e3 * t,
                1e3 * l.delay_s
            ),
            None => String::new(),
        });
        out.push_str(&format!(", but the loop is linearly unstable{tau}"));
        if s.remarks.contains(&Remark::BoundedByHysteresis) {
            out.push_str(" and bounded by hysteresis");
        }
    } else if let Some(l) = linear {
        out.push_str(&match l.tau_cr_s {
            Some(t) => format!(
                ", linearly stable (τ_cr = {:.2} ms, τ = {:.2} ms)",
                1e3 * t,
                1e3 * l.delay_s
            ),
            None => ", linearly stable".to_string(),
        });
    }
    if s.remarks.contains(&Remark::FarFromReference) {
        out.push_str(&format!(
            "; far from the reference ({:.0} % of its peak)",
            100.0 * s.relative_error_vs_reference.unwrap_or(f64::NAN)
        ));
    }
    out
}

/// The reference's status and peaks, and max |x_n − x_n,reference| over the samples both have.
fn reference_summary(cfg: &TestConfig, run: &ReferenceRun, x_n: &[f64]) -> (ReferenceSummary, f64) {
    let resp = &run.response;
    let storeys = cfg.numerical.storey_count();
    let i = cfg.numerical.interface_dof();
    let ref_x: Vec<f64> = resp.displacement(i);
    // The emulated structure has the physical element first (base storey) when the interface
    // is DOF 0 of a shear building without a base storey; the numerical elements follow.
    let offset = cfg.numerical.emulated_element_offset();
    let ref_drifts: Vec<f64> = (0..storeys)
        .map(|j| metrics::max_abs(&resp.storey_drift(j + offset)))
        .collect();
    let top = resp.displacement(cfg.numerical.dofs() - 1);
    let common = x_n.len().min(ref_x.len());
    (
        ReferenceSummary {
            status: if run.failure.is_some() {
                ReferenceStatus::Failed
            } else {
                ReferenceStatus::Completed
            },
            failed_at_s: run.failure.as_ref().map(|f| f.failed_at_s),
            reason: run.failure.as_ref().map(|f| f.reason.clone()),
            peak_x_n_m: metrics::max_abs(&ref_x),
            peak_drift_m: ref_drifts,
            peak_top_m: metrics::max_abs(&top),
        },
        metrics::max_abs_diff(&x_n[..common], &ref_x[..common]),
    )
}

/// One line for the terminal: the outcome ([`verdict_text`]) and the main criteria.
pub fn one_line(s: &Summary) -> String {
    let verdict = verdict_text(s);
    let reference = match (s.max_abs_error_vs_reference_m, &s.reference) {
        (Some(d), Some(r)) if r.status == ReferenceStatus::Failed => format!(
            ", monolithic reference FAILED at {:.3} s (|x_n − reference| ≤ {:.3} mm before it; see summary.json)",
            r.failed_at_s.unwrap_or(f64::NAN),
            1e3 * d
        ),
        (Some(d), Some(_)) => format!(", |x_n − reference| ≤ {:.3} mm", 1e3 * d),
        _ => String::new(),
    };
    let reference = match &s.vs_reference {
        Some(v) => format!("{reference}, {} against the reference", v.text()),
        None => reference,
    };
    let tracking = match s.tracking.worst_relative_error {
        Some(w) => format!(
            ", worst RMS error {:.0} % of RMS x_n (limit {:.0} %)",
            100.0 * w,
            100.0 * s.tracking.max_relative_error
        ),
        None => String::new(),
    };
    let saturated = match s.command_saturated_samples {
        0 => String::new(),
        n => format!(
            ", the D/A converter saturated the command in {n} samples ({:.1} %)",
            100.0 * s.command_saturated_fraction
        ),
    };
    format!(
        "{}: {verdict}, max |e| = {:.3} mm, J1 = {:.2} ms, J2 = {:.2} %, J3 = {:.2} %{tracking}, peak x_n = {:.1} mm{reference}{saturated}; {} steps in {:.3} s ({:.0}× real time)",
        s.scheme,
        1e3 * s.max_abs_error_m,
        s.J1_ms,
        s.J2_percent,
        s.J3_percent,
        1e3 * s.peak_x_n_m,
        s.steps,
        s.wall_time_s,
        s.real_time_factor
    )
}

#[cfg(test)]
mod short_tests {
    use super::*;

    /// A record too short for a test, without a `duration`, is refused, naming the remedy; with a
    /// `duration` it is followed by free vibration and runs.
    #[test]
    fn a_short_record_makes_no_test_unless_a_duration_is_given() {
        let g =
            || GroundMotion::new("short", 0.01, vec![0.0, 1.0, -1.0, 0.5, 0.0], "test").unwrap();
        let e = fit_motion(g(), 1e-3, None).unwrap_err().to_string();
        assert!(
            e.contains("only 41 samples") && e.contains("at least 100") && e.contains("`duration`"),
            "{e}"
        );
        let fitted = fit_motion(g(), 1e-3, Some(1.0)).unwrap();
        assert_eq!(fitted.acc.len(), 1001);
    }
}
