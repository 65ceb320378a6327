//! The RTHS benchmark problem (Silva et al. 2020), ported: `dss benchmark rths`.
//!
//! A 3-storey frame; its first-storey column (m_e, c_e, k_e) is the physical substructure on the
//! benchmark's servo-hydraulic actuator with control–structure interaction
//! (`model = "silva2020"` in dss-rig); the rest, M − M_E, C − C_E, K − K_E, is the numerical
//! substructure, loaded by the whole structure's ground inertia −M ι a_g (its interface ground
//! mass is m_e). The numbers are read from `$DSS_SHARED_DIR/rths-benchmark/` (never copied):
//! the four partitioning cases ([`case`]) and the three records ([`inputs`]).
//!
//! Every run is an ordinary dss test description, assembled here as a table ([`description`])
//! and run by the engine's loop with the controller, numerical substructure and rig that
//! `dss simulate` builds from it ([`run`]: only the evaluated channels kept, the motion
//! prepared once per input). What the benchmark adds:
//!
//! * the inputs: the records at 0.4 of their amplitude, and a chirp 0 → 10 Hz
//!   ([`inputs::chirp`]), at 4096 Hz;
//! * the sensors: the benchmark's noise (16 µm and 2.2 N RMS per sample) and 18-bit converters;
//! * the command's D/A converter: ±3.8 V at 10 mm/V, 18 bits ([`COMMAND_RANGE_M`]): the command is
//!   saturated at ±38 mm and quantised where it enters the rig; the fraction of saturated
//!   samples is reported (`command_saturated_fraction`), the test is not stopped by it;
//! * the uncertainty ([`crate::uncertainty`]): a3 σ 1.3, β1 σ 3.3, β2 σ 3.3e3, k_e σ 50e3 N/m;
//!   c_e and the numerical substructure's K_N = K − K_E, C_N = C − C_E follow the drawn k_e, so
//!   the reference structure is the same in every trial, as in the benchmark;
//! * the design from the nominal models: the physical substructure m_e, c_e(k_e), k_e nominal,
//!   the transfer system the nominal 5th-order plant `G_plant` as a transfer function;
//! * the evaluation: J1–J9 ([`dss::criteria`]) against the reference structure
//!   ([`reference::response`]), the 8,900 N actuator capacity, J2's noise floor
//!   (100·std(x_m − x_p,true)/std(x_t): the measurement noise's own share, below which no
//!   controller goes), the command's roughness ([`run::command_roughness_ratio`]: the RMS of u's
//!   increments over those of x_t, dimensionless; not a figure of the benchmark) and the
//!   command's peak |u| (m, the controller's, before the D/A converter) and the fraction of
//!   samples the D/A converter saturated.
//!
//! # Reference
//! C. E. Silva, D. Gomez, A. Maghareh, S. J. Dyke, B. F. Spencer Jr. (2020), "Benchmark control
//! problem for real-time hybrid simulation", Mech. Syst. Signal Process. 135, 106381.

pub mod case;
pub mod figures;
pub mod inputs;
pub mod reference;
pub mod run;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use dss::config::{Scheme, TestConfig};
use dss::criteria::Criteria;
use serde::Serialize;

use crate::error::{AnalysisError, Result};
use crate::uncertainty::Uncertainty;
pub use case::Case;
pub use inputs::Input;

/// The benchmark's sample rate (Hz).
pub const SAMPLE_RATE: f64 = 4096.0;
/// The actuator's force capacity (N): a test above it is void.
pub const CAPACITY_N: f64 = 8900.0;
/// Displacement sensor noise: power 6.25e-14 in Simulink's sense, σ = √(P/T) (m).
pub fn lvdt_noise_std() -> f64 {
    (6.25e-14 * SAMPLE_RATE).sqrt()
}
/// Force sensor noise: power 1.16e-3, σ = √(P/T) (N).
pub fn load_cell_noise_std() -> f64 {
    (1.16e-3 * SAMPLE_RATE).sqrt()
}
/// The converters' resolution: 18 bits.
pub const CONVERTER_BITS: u32 = 18;
/// Range of the displacement channel (m): ±3.8 V at 10 mm/V (the benchmark states the volts,
/// not the calibration; this one covers the stroke with 0.29 µm steps).
pub const LVDT_RANGE_M: f64 = 0.038;
/// Range of the force channel (N): ±3.8 V at 2.632 kN/V, i.e. ±10 kN over the 8.9 kN capacity.
pub const LOAD_CELL_RANGE_N: f64 = 10e3;
/// Range of the command's D/A converter (m): the benchmark's "A/D and D/A converters saturate at
/// ±3.8 V with 18-bit quantisation", at the LVDT's 10 mm/V (the command is a displacement
/// command in the same calibration), i.e. [`LVDT_RANGE_M`]; with [`CONVERTER_BITS`] bits
/// (`rig.command_converter = { range = 0.038, bits = 18 }`).
pub const COMMAND_RANGE_M: f64 = LVDT_RANGE_M;

/// The error loop's parameters of LSC and NLSC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopParams {
    /// β (1/s).
    pub beta_per_s: f64,
    /// b (1/s).
    pub b_per_s: f64,
    /// Corner of the properness low-pass (rad/s).
    pub corner_rad_s: f64,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// The shared data folder (holds `rths-benchmark/`).
    pub shared: PathBuf,
    /// Partitioning cases (1–4).
    pub cases: Vec<u8>,
    /// Inputs.
    pub inputs: Vec<Input>,
    /// Number of perturbed trials after the nominal one.
    pub trials: u64,
    /// Schemes.
    pub schemes: Vec<Scheme>,
    /// The benchmark's sensor noise (off: ideal sensors, converters kept).
    pub noise: bool,
    /// Seed of the perturbations and of the sensor noise.
    pub seed: u64,
    /// β, b, corner for LSC and NLSC (`None`: chosen by dss for each case and scheme,
    /// [`tune_case`]).
    pub params: Option<LoopParams>,
    /// The targets of the choice (`params = None`).
    pub targets: crate::tune::Targets,
    /// HS compensation (polynomial extrapolation order and horizon, s).
    pub hs: dss::controller::HsCompensation,
    /// Where the chirp's samples are written (a file the descriptions name).
    pub work_dir: PathBuf,
}

/// The nominal specimen and plant: the design's models.
pub fn nominal_plant() -> dss_rig::Silva2020Spec {
    dss_rig::Silva2020Spec::nominal()
}

/// The benchmark's standard deviations on the description's keys.
pub fn uncertainty(seed: u64) -> Uncertainty {
    let mut u = Uncertainty {
        seed,
        ..Default::default()
    };
    for (k, s) in [
        ("rig.transfer.a3", 1.3),
        ("rig.transfer.beta1", 3.3),
        ("rig.transfer.beta2", 3.3e3),
        ("rig.specimen.stiffness", case::K_E_STD),
    ] {
        u.std.insert(k.to_string(), s);
    }
    u
}

/// The plant `G_plant(s)` from command to displacement (descending coefficients), as the
/// design's `transfer = { num, den }`: with D_s = s² + β1 s + β2 and
/// D_0 = (s + a3)(m_e s² + c_e s + k_e) + a2 s, the block algebra gives
/// G_plant = gain·a1β0 / (D_s D_0 + a1β0), fifth order, no finite zero.
///
/// # Errors
/// None today (kept fallible for other plants).
pub fn plant_tf(p: &dss_rig::Silva2020Spec, k_e: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    fn conv(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }
    let d_s = [1.0, p.beta1, p.beta2];
    let mut d_0 = conv(&[1.0, p.a3], &[case::M_E, case::c_e(k_e), k_e]);
    d_0[2] += p.a2;
    let mut den = conv(&d_s, &d_0);
    let last = den.len() - 1;
    den[last] += p.a1_beta0;
    Ok((vec![p.gain * p.a1_beta0], den))
}

fn matrix_value(m: &nalgebra::DMatrix<f64>) -> toml::Value {
    toml::Value::Array(
        (0..m.nrows())
            .map(|i| toml::Value::Array((0..m.ncols()).map(|j| m[(i, j)].into()).collect()))
            .collect(),
    )
}

/// The ground motion of an input as a description's `ground_motion` table (the chirp's samples
/// are written to `work_dir/chirp-4096hz.txt`, once).
///
/// # Errors
/// The chirp file cannot be written.
pub fn ground_motion(input: Input, shared: &Path, work_dir: &Path) -> Result<toml::Table> {
    let mut t = toml::Table::new();
    match input.file(shared) {
        Some(f) => {
            t.insert("file".into(), f.display().to_string().into());
            t.insert("scale".into(), inputs::SCALE.into());
        }
        None => {
            let path = work_dir.join("chirp-4096hz.txt");
            if !path.exists() {
                let ts = 1.0 / SAMPLE_RATE;
                let mut text = format!(
                    "% dss RTHS benchmark chirp 0 -> {} Hz over {} s, amplitude {} m/s2\n\
                     % units: m/s2\n% dt = {ts:e} s\n",
                    inputs::CHIRP_END_HZ,
                    inputs::CHIRP_DURATION,
                    inputs::CHIRP_AMPLITUDE
                );
                for a in inputs::chirp(ts) {
                    text.push_str(&format!("{a:e}\n"));
                }
                std::fs::write(&path, text).map_err(|e| AnalysisError::io(&path, e))?;
            }
            t.insert("file".into(), path.display().to_string().into());
        }
    }
    Ok(t)
}

/// The description of one run (before the trial's draws): the nominal plant, the case's
/// partition, the scheme.
///
/// # Errors
/// The nominal plant's conversion fails.
pub fn description(
    case: &Case,
    motion: &toml::Table,
    scheme: Scheme,
    opts: &Options,
    params: Option<&LoopParams>,
    trial: u64,
) -> Result<toml::Table> {
    let p = nominal_plant();
    let (num, den) = plant_tf(&p, case::K_E)?;
    let ts = 1.0 / SAMPLE_RATE;
    let sensor = |range: f64, noise: f64| {
        toml::Value::Table(toml::toml! {
            range = range
            bits = (CONVERTER_BITS as i64)
            noise_std = noise
        })
    };
    let (nx, nf) = if opts.noise {
        (lvdt_noise_std(), load_cell_noise_std())
    } else {
        (0.0, 0.0)
    };
    let mut rig = toml::Table::new();
    rig.insert("delay".into(), 0.0.into());
    rig.insert("interpolation".into(), "hold".into());
    rig.insert("substeps".into(), 1.into());
    rig.insert(
        "seed".into(),
        ((opts.seed.wrapping_add(trial)) as i64).into(),
    );
    rig.insert(
        "transfer".into(),
        toml::Value::Table(toml::toml! {
            model = "silva2020"
            gain = (p.gain)
            a1_beta0 = (p.a1_beta0)
            a2 = (p.a2)
            a3 = (p.a3)
            beta1 = (p.beta1)
            beta2 = (p.beta2)
        }),
    );
    rig.insert(
        "specimen".into(),
        toml::Value::Table(toml::toml! {
            mass = (case::M_E)
            damping = (case::c_e(case::K_E))
            stiffness = (case::K_E)
        }),
    );
    rig.insert(
        "limits".into(),
        toml::Value::Table(toml::toml! { stroke = LVDT_RANGE_M force = CAPACITY_N }),
    );
    let mut sensors = toml::Table::new();
    sensors.insert("lvdt".into(), sensor(LVDT_RANGE_M, nx));
    sensors.insert("load_cell".into(), sensor(LOAD_CELL_RANGE_N, nf));
    rig.insert("sensors".into(), toml::Value::Table(sensors));
    rig.insert(
        "command_converter".into(),
        toml::Value::Table(toml::toml! {
            range = COMMAND_RANGE_M
            bits = (CONVERTER_BITS as i64)
        }),
    );

    let mut t = toml::Table::new();
    t.insert(
        "title".into(),
        format!("RTHS benchmark, case {}, {}", case.number, scheme.name()).into(),
    );
    t.insert("sample_time".into(), ts.into());
    t.insert("ground_motion".into(), toml::Value::Table(motion.clone()));
    t.insert("rig".into(), toml::Value::Table(rig));
    let design = toml::toml! {
        physical = { mass = (case::M_E), damping = (case::c_e(case::K_E)), stiffness = (case::K_E) }
    };
    let mut design = design;
    let mut tr = toml::Table::new();
    tr.insert("num".into(), num.into());
    tr.insert("den".into(), den.into());
    design.insert("transfer".into(), toml::Value::Table(tr));
    t.insert("design".into(), toml::Value::Table(design));
    let mut ctrl = toml::Table::new();
    ctrl.insert("scheme".into(), scheme.name().into());
    match params {
        Some(p) => {
            ctrl.insert("beta".into(), p.beta_per_s.into());
            ctrl.insert("b".into(), p.b_per_s.into());
            if p.corner_rad_s.is_finite() {
                ctrl.insert("properness_corner".into(), p.corner_rad_s.into());
            }
        }
        None => {
            ctrl.insert("beta".into(), "auto".into());
        }
    }
    // The reduced NLSC form has an unstable internal mode with this fifth-order plant (it grows
    // from round-off, 1e-136 m to 1e-10 m in 5 s, and then dominates): the block form is used.
    ctrl.insert("nlsc_form".into(), "block".into());
    ctrl.insert(
        "hs".into(),
        toml::Value::Table(toml::toml! {
            order = (opts.hs.order as i64)
            horizon = (opts.hs.horizon)
        }),
    );
    t.insert("controller".into(), toml::Value::Table(ctrl));
    t.insert(
        "reference".into(),
        toml::Value::Table(toml::toml! { enabled = false }),
    );
    t.insert(
        "limits".into(),
        toml::Value::Table(toml::toml! { stop_on_rig_limits = true }),
    );
    Ok(t)
}

/// Writes the numerical substructure for the physical substructure's (drawn) stiffness into
/// the description, and the specimen's damping c_e(k_e); returns the stiffness. (The campaign
/// calls it on every trial's drawn description.)
///
/// # Errors
/// The description has no numeric `rig.specimen.stiffness`.
pub fn partition(t: &mut toml::Table, case: &Case) -> Result<f64> {
    let k_e = crate::uncertainty::number_at(t, "rig.specimen.stiffness")?;
    let c_e = case::c_e(k_e);
    if let Some(toml::Value::Table(rig)) = t.get_mut("rig")
        && let Some(toml::Value::Table(sp)) = rig.get_mut("specimen")
    {
        sp.insert("damping".into(), c_e.into());
    }
    let [m, c, k] = case.numerical(case::M_E, c_e, k_e);
    let mut n = toml::Table::new();
    n.insert("mass".into(), matrix_value(&m));
    n.insert("damping".into(), matrix_value(&c));
    n.insert("stiffness".into(), matrix_value(&k));
    n.insert("interface_dof".into(), 0.into());
    n.insert("interface_ground_mass".into(), case::M_E.into());
    t.insert("numerical".into(), toml::Value::Table(n));
    Ok(k_e)
}

/// One run's evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    /// Partitioning case.
    pub case: u8,
    /// Input.
    pub input: Input,
    /// Trial (0 nominal).
    pub trial: u64,
    /// Scheme name.
    pub scheme: &'static str,
    /// The drawn values (key path, value).
    pub drawn: Vec<(String, f64)>,
    /// How the test ended (`completed`, `rig-limit`, `diverged`, ...).
    pub outcome: String,
    /// The test is void: the actuator force exceeded the capacity, or it did not complete.
    pub void: bool,
    /// Largest actuator force (N).
    pub peak_force_n: f64,
    /// J1–J9.
    pub criteria: Criteria,
    /// J2's noise floor (%): 100·std(x_m − x_p,true)/std(x_t).
    pub j2_noise_floor_pct: f64,
    /// The command's roughness, dimensionless ([`run::command_roughness_ratio`]).
    pub command_roughness_ratio: f64,
    /// Largest |u| (m): the controller's command, before the D/A converter.
    pub peak_command_m: f64,
    /// Fraction of the samples whose command the D/A converter saturated (at ±38 mm).
    pub command_saturated_fraction: f64,
    /// The error loop's β, b, corner of the run (`None`: HS).
    pub params: Option<LoopParams>,
}

/// Runs one description over `ground_acc` (its motion at the benchmark's rate, prepared once
/// per input) and evaluates it against `reference` (floors × samples): [`run::run`].
///
/// # Errors
/// The description is refused, or the test cannot start.
pub fn run_one(
    table: &toml::Table,
    reference: &[Vec<f64>],
    ground_acc: &[f64],
    base: &Path,
) -> Result<(run::Evaluation, run::Kept)> {
    let text = toml::to_string(table).map_err(|e| AnalysisError::Numerical(e.to_string()))?;
    let cfg = TestConfig::from_toml(&text, "<rths benchmark>", base, &[])?;
    run::run(&cfg, ground_acc, reference)
}

/// Every run of a campaign, in parallel (rayon): cases × inputs × (1 + trials) × schemes.
///
/// # Errors
/// A case or record that cannot be read, or a description that is refused.
pub fn campaign(opts: &Options) -> Result<Vec<Trial>> {
    campaign_until(opts, &AtomicBool::new(false))?
        .map(|c| c.trials)
        .ok_or_else(|| AnalysisError::Numerical("the campaign was stopped".to_string()))
}

/// What a campaign gives: its trials, and the channels of the trials its figures show.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Every run, in the order cases × inputs × trials × schemes.
    pub trials: Vec<Trial>,
    /// The nominal trial of the first case and input, of every scheme but HS (HS too when it
    /// is the only one): [`mod@figures`].
    pub shown: Vec<figures::Shown>,
}

/// [`campaign`], stopped (`Ok(None)`) as soon as `stop` is set: it is checked before every
/// choice of the loop parameters and every run, and the runs not yet started are not run (the
/// Python package stops a campaign so on Ctrl-C).
///
/// # Errors
/// As [`campaign`].
pub fn campaign_until(opts: &Options, stop: &AtomicBool) -> Result<Option<Campaign>> {
    use rayon::prelude::*;
    let stopped = || stop.load(Ordering::Relaxed);
    let ts = 1.0 / SAMPLE_RATE;
    let mut jobs = Vec::new();
    for &c in &opts.cases {
        let case = Case::load(&opts.shared, c)?;
        for &input in &opts.inputs {
            let motion = ground_motion(input, &opts.shared, &opts.work_dir)?;
            let ag = {
                let spec: dss_motion::GroundMotionSpec = toml::Value::Table(motion.clone())
                    .try_into()
                    .map_err(|e: toml::de::Error| AnalysisError::Numerical(e.to_string()))?;
                dss::simulation::prepare_motion(&spec, &opts.work_dir, ts, None)?.acc
            };
            let r = reference::response(&case.m, &case.c, &case.k, &ag, ts)?;
            let r = std::sync::Arc::new((r, ag));
            for trial in 0..=opts.trials {
                for &scheme in &opts.schemes {
                    jobs.push((
                        case.clone(),
                        input,
                        motion.clone(),
                        r.clone(),
                        trial,
                        scheme,
                    ));
                }
            }
        }
    }
    let u = uncertainty(opts.seed);
    // β, b, corner of each case and scheme: given, or chosen by dss (in parallel).
    let mut wanted = Vec::new();
    for (case, input, motion, _, trial, scheme) in &jobs {
        if *trial == 0 && *input == opts.inputs[0] && *scheme != Scheme::Hs {
            wanted.push((case, motion, *scheme));
        }
    }
    let chosen: Vec<((u8, Scheme), LoopParams)> = match opts.params {
        Some(p) => wanted.iter().map(|(c, _, s)| ((c.number, *s), p)).collect(),
        None => match wanted
            .par_iter()
            .map(|(case, motion, scheme)| {
                if stopped() {
                    return Ok(None);
                }
                let (p, r) = tune_case(case, motion, *scheme, opts)?;
                let path =
                    opts.work_dir
                        .join(format!("tune-case-{}-{}.txt", case.number, scheme.name()));
                std::fs::write(&path, crate::tune::report_text(&r))
                    .map_err(|e| AnalysisError::io(&path, e))?;
                Ok(Some(((case.number, *scheme), p)))
            })
            .collect::<Result<Option<Vec<_>>>>()?
        {
            Some(c) => c,
            None => return Ok(None),
        },
    };
    let params_of = |case: u8, scheme: Scheme| {
        chosen
            .iter()
            .find(|(k, _)| *k == (case, scheme))
            .map(|(_, p)| *p)
    };
    // The nominal description of each case and scheme (first input), for `dss simulate` and
    // `dss analyze` to run on their own.
    for (case, input, motion, _, trial, scheme) in &jobs {
        if *trial == 0 && *input == opts.inputs[0] {
            let p = params_of(case.number, *scheme).unwrap_or(HS_PARAMS);
            let mut t = description(case, motion, *scheme, opts, Some(&p), 0)?;
            partition(&mut t, case)?;
            let path = opts
                .work_dir
                .join(format!("case-{}-{}.toml", case.number, scheme.name()));
            let text = toml::to_string(&t).map_err(|e| AnalysisError::Numerical(e.to_string()))?;
            std::fs::write(&path, text).map_err(|e| AnalysisError::io(&path, e))?;
        }
    }
    let only_hs = opts.schemes.iter().all(|s| *s == Scheme::Hs);
    let (first_case, first_input) = (opts.cases[0], opts.inputs[0]);
    let done = jobs
        .par_iter()
        .map(|(case, input, motion, r, trial, scheme)| {
            if stopped() {
                return Ok(None);
            }
            let params = params_of(case.number, *scheme);
            let base = description(
                case,
                motion,
                *scheme,
                opts,
                Some(&params.unwrap_or(HS_PARAMS)),
                *trial,
            )?;
            let drawn = u.draw(&base, *trial)?;
            let mut t = u.perturbed(&base, *trial)?;
            partition(&mut t, case)?;
            let (e, kept) = run_one(&t, &r.0, &r.1, &opts.work_dir)?;
            let show = *trial == 0
                && case.number == first_case
                && *input == first_input
                && (only_hs || *scheme != Scheme::Hs);
            let shown = show.then(|| figures::Shown {
                case: case.number,
                input: *input,
                trial: *trial,
                scheme: scheme.name(),
                kept,
                reference: std::sync::Arc::new(r.0.clone()),
            });
            Ok(Some((
                Trial {
                    case: case.number,
                    input: *input,
                    trial: *trial,
                    scheme: scheme.name(),
                    drawn,
                    void: e.outcome != "completed" || e.peak_force_n > CAPACITY_N,
                    outcome: e.outcome,
                    peak_force_n: e.peak_force_n,
                    criteria: e.criteria,
                    j2_noise_floor_pct: e.j2_noise_floor_pct,
                    command_roughness_ratio: e.command_roughness_ratio,
                    peak_command_m: e.peak_command_m,
                    command_saturated_fraction: e.command_saturated_fraction,
                    params,
                },
                shown,
            )))
        })
        .collect::<Result<Option<Vec<_>>>>()?;
    Ok(done.map(|runs| {
        let (trials, shown): (Vec<Trial>, Vec<Option<figures::Shown>>) = runs.into_iter().unzip();
        Campaign {
            trials,
            shown: shown.into_iter().flatten().collect(),
        }
    }))
}

/// The (unused) loop parameters written into an HS description.
const HS_PARAMS: LoopParams = LoopParams {
    beta_per_s: 100.0,
    b_per_s: 25.0,
    corner_rad_s: 1000.0,
};

/// The descriptions of `case` and `scheme` for the nominal plant and the perturbed plants
/// 1…`trials` (the campaign's draws), with the loop parameters `params` (`None`: `"auto"`).
///
/// # Errors
/// A description is refused.
pub fn plants(
    case: &Case,
    motion: &toml::Table,
    scheme: Scheme,
    opts: &Options,
    params: Option<&LoopParams>,
    trials: u64,
) -> Result<Vec<TestConfig>> {
    let u = uncertainty(opts.seed);
    (0..=trials)
        .map(|trial| {
            let base = description(case, motion, scheme, opts, params, trial)?;
            let mut t = u.perturbed(&base, trial)?;
            partition(&mut t, case)?;
            let text = toml::to_string(&t).map_err(|e| AnalysisError::Numerical(e.to_string()))?;
            let origin = format!("RTHS benchmark case {}, plant {trial}", case.number);
            Ok(TestConfig::from_toml(&text, &origin, &opts.work_dir, &[])?)
        })
        .collect()
}

/// β, b and the properness corner of `scheme` for `case`, chosen by [`crate::tune`] over the
/// nominal plant and the perturbed plants 1…`opts.targets.trials` (the campaign's own draws of
/// the same seed) with the targets `opts.targets`; and the report of the choice.
///
/// # Errors
/// A description is refused; no candidate meets the targets (naming the failure).
pub fn tune_case(
    case: &Case,
    motion: &toml::Table,
    scheme: Scheme,
    opts: &Options,
) -> Result<(LoopParams, crate::tune::TuneReport)> {
    let plants = plants(case, motion, scheme, opts, None, opts.targets.trials)?;
    let kind = crate::tune::kind_for(&plants[0], Some(scheme));
    let r = crate::tune::tune(&plants, kind, &opts.targets)?;
    let mut check = plants[0].clone();
    crate::tune::apply(&mut check, &r)?;
    let c = &check.controller;
    Ok((
        LoopParams {
            beta_per_s: c.beta,
            b_per_s: c.b.unwrap_or(f64::NAN),
            corner_rad_s: c.properness_corner.unwrap_or(f64::NAN),
        },
        r,
    ))
}

/// Median, 95th percentile and worst (largest) of `v` (NaN dropped; NaN if none).
pub fn percentiles(v: &[f64]) -> [f64; 3] {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    if s.is_empty() {
        return [f64::NAN; 3];
    }
    s.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        let x = p * (s.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x.fract());
        if i + 1 < s.len() {
            s[i] * (1.0 - f) + s[i + 1] * f
        } else {
            s[i]
        }
    };
    [q(0.5), q(0.95), s[s.len() - 1]]
}

/// Percentiles of J1–J9 (and the noise floor, the roughness, the peak command, the saturated
/// fraction and the peak force) over the trials
/// of one case, input and scheme that are not void.
#[derive(Debug, Clone, Serialize)]
pub struct Group {
    /// Partitioning case.
    pub case: u8,
    /// Input.
    pub input: Input,
    /// Scheme.
    pub scheme: &'static str,
    /// Trials run.
    pub trials: usize,
    /// Void trials (capacity exceeded or not completed).
    pub void: usize,
    /// Names of the rows of `median`, `p95` and `worst`.
    pub names: Vec<&'static str>,
    /// Medians.
    pub median: Vec<f64>,
    /// 95th percentiles.
    pub p95: Vec<f64>,
    /// Largest values.
    pub worst: Vec<f64>,
}

/// Names of the per-trial figures summarised in a [`Group`], in order.
pub const GROUP_NAMES: [&str; 14] = [
    "J1_ms",
    "J2_pct",
    "J3_pct",
    "J4_pct",
    "J5_pct",
    "J6_pct",
    "J7_pct",
    "J8_pct",
    "J9_pct",
    "J2_noise_floor_pct",
    "command_roughness_ratio",
    "peak_command_m",
    "command_saturated_fraction",
    "peak_force_N",
];

/// The per-trial figures of [`GROUP_NAMES`], in order (a row of `trials.csv`).
pub fn figures(t: &Trial) -> [f64; GROUP_NAMES.len()] {
    let j = t.criteria.as_array();
    [
        j[0],
        j[1],
        j[2],
        j[3],
        j[4],
        j[5],
        j[6],
        j[7],
        j[8],
        t.j2_noise_floor_pct,
        t.command_roughness_ratio,
        t.peak_command_m,
        t.command_saturated_fraction,
        t.peak_force_n,
    ]
}

/// Groups the trials by case, input and scheme, with percentiles over the trials that are not
/// void.
pub fn groups(trials: &[Trial]) -> Vec<Group> {
    let mut keys: Vec<(u8, Input, &'static str)> =
        trials.iter().map(|t| (t.case, t.input, t.scheme)).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|(case, input, scheme)| {
            let all: Vec<&Trial> = trials
                .iter()
                .filter(|t| t.case == case && t.input == input && t.scheme == scheme)
                .collect();
            let ok: Vec<[f64; GROUP_NAMES.len()]> =
                all.iter().filter(|t| !t.void).map(|t| figures(t)).collect();
            let mut median = Vec::new();
            let mut p95 = Vec::new();
            let mut worst = Vec::new();
            for i in 0..GROUP_NAMES.len() {
                let col: Vec<f64> = ok.iter().map(|f| f[i]).collect();
                let [m, p, w] = percentiles(&col);
                median.push(m);
                p95.push(p);
                worst.push(w);
            }
            Group {
                case,
                input,
                scheme,
                trials: all.len(),
                void: all.len() - ok.len(),
                names: GROUP_NAMES.to_vec(),
                median,
                p95,
                worst,
            }
        })
        .collect()
}

/// The loop parameters of each case and scheme of `trials`.
fn loops(trials: &[Trial]) -> Vec<serde_json::Value> {
    let mut seen: Vec<(u8, &str)> = Vec::new();
    let mut out = Vec::new();
    for t in trials {
        if let Some(p) = t.params
            && !seen.contains(&(t.case, t.scheme))
        {
            seen.push((t.case, t.scheme));
            out.push(serde_json::json!({ "case": t.case, "scheme": t.scheme, "params": p }));
        }
    }
    out
}

/// Writes `trials.csv` (one row per run) and `summary.json` (the options' loop parameters and
/// the groups) into `dir`; returns the files written.
///
/// # Errors
/// A file cannot be written.
pub fn write(dir: &Path, opts: &Options, trials: &[Trial]) -> Result<Vec<PathBuf>> {
    use dss::engine::schema::Kind::Real;
    use dss::table::CsvWriter;
    let csv = dir.join("trials.csv");
    let mut names: Vec<String> = ["case", "input", "trial", "scheme", "outcome", "void"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.extend(GROUP_NAMES.iter().map(|s| s.to_string()));
    names.extend(["beta_per_s", "b_per_s", "corner_rad_s"].map(String::from));
    let keys: Vec<String> = uncertainty(0).std.keys().cloned().collect();
    names.extend(keys.iter().cloned());
    let file = std::fs::File::create(&csv).map_err(|e| AnalysisError::io(&csv, e))?;
    let io = |e: std::io::Error| AnalysisError::io(&csv, e);
    let mut w = CsvWriter::new(std::io::BufWriter::new(file), &names, None).map_err(io)?;
    for t in trials {
        w.value(t.case as f64, dss::engine::schema::Kind::Integer)
            .map_err(io)?;
        w.text(t.input.name()).map_err(io)?;
        w.value(t.trial as f64, dss::engine::schema::Kind::Integer)
            .map_err(io)?;
        w.text(t.scheme).map_err(io)?;
        w.text(&t.outcome).map_err(io)?;
        w.text(if t.void { "true" } else { "false" }).map_err(io)?;
        for v in figures(t) {
            w.value(v, Real).map_err(io)?;
        }
        match t.params {
            Some(p) => {
                for v in [p.beta_per_s, p.b_per_s, p.corner_rad_s] {
                    w.value(v, Real).map_err(io)?;
                }
            }
            None => {
                for _ in 0..3 {
                    w.empty().map_err(io)?;
                }
            }
        }
        for k in &keys {
            match t.drawn.iter().find(|(n, _)| n == k) {
                Some((_, v)) => w.value(*v, Real).map_err(io)?,
                None => w.empty().map_err(io)?,
            }
        }
        w.end_row().map_err(io)?;
    }
    w.flush().map_err(io)?;
    let json = dir.join("summary.json");
    let body = serde_json::json!({
        "benchmark": "RTHS benchmark (Silva et al. 2020)",
        "sample_rate_Hz": SAMPLE_RATE,
        "capacity_N": CAPACITY_N,
        "noise": opts.noise,
        "seed": opts.seed,
        "perturbed_trials": opts.trials,
        "loop": opts.params,
        "loop_chosen_by_dss": opts.params.is_none(),
        "targets": opts.targets,
        "loops": loops(trials),
        "hs": { "order": opts.hs.order, "horizon_s": opts.hs.horizon },
        "groups": groups(trials),
    });
    let text =
        serde_json::to_string_pretty(&body).map_err(|e| AnalysisError::Numerical(e.to_string()))?;
    std::fs::write(&json, text + "\n").map_err(|e| AnalysisError::io(&json, e))?;
    Ok(vec![csv, json])
}

/// What [`into_folder`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// Every run.
    pub trials: Vec<Trial>,
    /// The files written: `trials.csv`, `summary.json`, the figures.
    pub files: Vec<PathBuf>,
    /// Notes for the user (foreign files kept by `force`, a manifest that could not be written).
    pub notes: Vec<String>,
}

/// The whole of `dss benchmark rths` and of `dss.benchmark_rths(out=...)`: claims
/// `opts.work_dir` as an output folder ([`dss::out_dir`]: refused if it holds files dss did not
/// write there, unless `force`), runs the campaign ([`campaign_until`]: `Ok(None)` once `stop`
/// is set), writes `trials.csv` and `summary.json` ([`write()`]) and, with `plots`, the figures
/// ([`figures::write`]), and records the files in the folder's manifest (whatever the result).
///
/// # Errors
/// The folder cannot be claimed; as [`campaign`] and [`write()`].
pub fn into_folder(
    opts: &Options,
    force: bool,
    plots: bool,
    stop: &AtomicBool,
) -> Result<Option<Written>> {
    let dir = &opts.work_dir;
    let (out, mut notes) = dss::out_dir::OutDir::claim(dir, "benchmark rths", &[], force)?;
    let result = (|| -> Result<Option<(Vec<Trial>, Vec<PathBuf>)>> {
        let Some(c) = campaign_until(opts, stop)? else {
            return Ok(None);
        };
        let mut files = write(dir, opts, &c.trials)?;
        if plots {
            files.extend(figures::write(dir, &c.trials, &c.shown)?);
        }
        Ok(Some((c.trials, files)))
    })();
    if let Err(e) = out.finish(false) {
        notes.push(format!(
            "the files of this run could not be recorded in {}/{}: {e}",
            dir.display(),
            dss::out_dir::MANIFEST
        ));
    }
    Ok(result?.map(|(trials, files)| Written {
        trials,
        files,
        notes,
    }))
}
