//! A virtual substructured test from a [`TestConfig`]: ground motion, design, controller,
//! numerical substructure, virtual rig, the monolithic reference, the run and its summary.

use std::path::Path;

use dss_motion::{GroundMotion, GroundMotionSpec};
use dss_rig::VirtualRig;
use dss_structure::{
    HysteresisSpec, NewmarkOptions, PhysicalSpec, Response, ShearBuildingSpec, build_realtime,
    simulate as simulate_structure,
};
use serde::Serialize;

use crate::DssError;
use crate::clock::VirtualClock;
use crate::config::{NlscForm, Scheme, TestConfig};
use crate::controller::{Controller, HybridSimulation, Lsc, NlscBlock, NlscReduced};
use crate::design::Design;
use crate::engine::{self, RunOutcome, ch, metrics};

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
    /// The monolithic emulated system's response (if enabled).
    pub reference: Option<Response>,
    /// The emulated structure's description.
    pub emulated: ShearBuildingSpec,
    /// Evaluation criteria.
    pub summary: Summary,
}

/// Peaks of the monolithic reference.
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceSummary {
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
    /// Ran to the end without diverging.
    pub stable: bool,
    /// When it was stopped (s), if it was.
    pub unstable_at_s: Option<f64>,
    /// Why it was stopped.
    pub reason: Option<String>,
    /// max |x_n − x_p| (m).
    pub max_abs_error_m: f64,
    /// RTHS benchmark J1, delay of x_p behind x_n (ms).
    pub J1_ms: f64,
    /// RTHS benchmark J2, normalised RMS error (%).
    pub J2_percent: f64,
    /// RTHS benchmark J3, normalised peak error (%).
    pub J3_percent: f64,
    /// Peak |x_n| (m).
    pub peak_x_n_m: f64,
    /// Peak |x_p| measured (m).
    pub peak_x_p_m: f64,
    /// Peak |drift| per storey of the numerical substructure (m).
    pub peak_drift_m: Vec<f64>,
    /// The monolithic emulated system.
    pub reference: Option<ReferenceSummary>,
    /// max |x_n − x_n,reference| over the test (m).
    pub max_abs_error_vs_reference_m: Option<f64>,
    /// Peak measured |f_p| (N).
    pub peak_f_p_N: f64,
    /// Peak |u| (m).
    pub peak_u_m: f64,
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
}

/// Load the ground motion of a description, resample it to the controller rate and fit it to the
/// configured duration (truncated, or padded with zeros for free vibration afterwards).
pub fn prepare_motion(
    spec: &GroundMotionSpec,
    base_dir: &Path,
    ts: f64,
    duration: Option<f64>,
) -> Result<GroundMotion, DssError> {
    let g = spec.load(base_dir)?;
    let g = if (g.dt - ts).abs() > 1e-12 * ts {
        g.resample(ts)?
    } else {
        g
    };
    Ok(match duration {
        Some(d) if d < g.duration() - 0.5 * ts => g.truncated(d)?,
        Some(d) if d > g.duration() + 0.5 * ts => g.padded(d - g.duration())?,
        _ => g,
    })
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
    Ok(Design::new(&cfg.linear_models()?, &cfg.design_params())?)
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

/// Run the monolithic emulated system under the same ground motion (implicit Newmark).
pub fn reference(
    cfg: &TestConfig,
    ground_acc: &[f64],
) -> Result<(ShearBuildingSpec, Response), DssError> {
    let emulated = cfg.numerical.emulated(&physical_spec(cfg));
    let r = simulate_structure(
        &emulated,
        NewmarkOptions::default(),
        cfg.sample_time,
        ground_acc,
        None,
    )?;
    Ok((emulated, r))
}

/// Run a virtual test as described; `progress(k, n)` reports the loop's progress.
pub fn simulate(
    cfg: &TestConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Simulation, DssError> {
    let ts = cfg.sample_time;
    let motion = prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration)?;
    let design = match cfg.controller.scheme {
        Scheme::Hs => None,
        _ => Some(design(cfg)?),
    };
    let mut controller = build_controller(cfg, design.as_ref())?;
    let mut numerical = build_realtime(&cfg.numerical, &cfg.integrator, ts)?;
    let mut rig = VirtualRig::new(&cfg.rig)?;
    let mut clock = VirtualClock::new();
    let outcome = engine::run(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut clock,
        &motion.acc,
        &cfg.limits,
        progress,
    )?;
    let (emulated, reference) = if cfg.reference.enabled {
        let (e, r) = reference(cfg, &motion.acc)?;
        (e, Some(r))
    } else {
        (cfg.numerical.emulated(&physical_spec(cfg)), None)
    };
    let summary = summarise(cfg, &motion, &outcome, reference.as_ref());
    Ok(Simulation {
        config: cfg.clone(),
        motion,
        design,
        outcome,
        reference,
        emulated,
        summary,
    })
}

/// The evaluation criteria of a run.
pub fn summarise(
    cfg: &TestConfig,
    motion: &GroundMotion,
    outcome: &RunOutcome,
    reference: Option<&Response>,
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
        Some(resp) => {
            let i = cfg.numerical.interface_dof;
            let ref_x: Vec<f64> = resp.displacement(i);
            // The emulated structure has the physical element first (base storey) when the
            // interface is DOF 0 without a base storey; the numerical storeys follow.
            let offset = usize::from(cfg.numerical.base.is_none() && i == 0);
            let ref_drifts: Vec<f64> = (0..storeys)
                .map(|j| metrics::max_abs(&resp.storey_drift(j + offset)))
                .collect();
            let top = resp.displacement(cfg.numerical.masses.len() - 1);
            (
                Some(ReferenceSummary {
                    peak_x_n_m: metrics::max_abs(&ref_x),
                    peak_drift_m: ref_drifts,
                    peak_top_m: metrics::max_abs(&top),
                }),
                Some(metrics::max_abs_diff(
                    x_n,
                    &ref_x[..x_n.len().min(ref_x.len())],
                )),
            )
        }
        None => (None, None),
    };
    let duration = outcome.steps as f64 * ts;
    Summary {
        scheme: cfg.controller.scheme.name().to_string(),
        nlsc_form: (cfg.controller.scheme == Scheme::Nlsc).then(|| {
            match cfg.controller.nlsc_form {
                NlscForm::Reduced => "reduced",
                NlscForm::Block => "block",
            }
            .to_string()
        }),
        stable: outcome.verdict.stable,
        unstable_at_s: outcome.verdict.stopped_at_s,
        reason: outcome.verdict.reason.clone(),
        max_abs_error_m: metrics::max_abs(r.column(ch::E)),
        J1_ms: metrics::j1_ms(x_n, x_p, ts, 0.1),
        J2_percent: metrics::j2_percent(x_n, x_p),
        J3_percent: metrics::j3_percent(x_n, x_p),
        peak_x_n_m: metrics::max_abs(x_n),
        peak_x_p_m: metrics::max_abs(x_p),
        peak_drift_m,
        reference: ref_summary,
        max_abs_error_vs_reference_m: vs_ref,
        peak_f_p_N: metrics::max_abs(r.column(ch::F_P)),
        peak_u_m: metrics::max_abs(r.column(ch::U)),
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
    }
}

/// One line for the terminal: verdict and the main criteria.
pub fn one_line(s: &Summary) -> String {
    let verdict = if s.stable {
        "stable".to_string()
    } else {
        format!(
            "UNSTABLE at {:.3} s ({})",
            s.unstable_at_s.unwrap_or(f64::NAN),
            s.reason.as_deref().unwrap_or("diverged")
        )
    };
    let reference = match (s.max_abs_error_vs_reference_m, &s.reference) {
        (Some(d), Some(_)) => format!(", |x_n − reference| ≤ {:.3} mm", 1e3 * d),
        _ => String::new(),
    };
    format!(
        "{}: {verdict}, max |e| = {:.3} mm, J1 = {:.2} ms, J2 = {:.2} %, J3 = {:.2} %, peak x_n = {:.1} mm{reference}; {} steps in {:.3} s ({:.0}× real time)",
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
