//! Choosing the error loop's parameters: β, b and the properness corner, from the sampled loop.
//!
//! The paper picked β from a root locus by hand for its first-order actuator. Here dss chooses β,
//! b (and the corner of the properness low-pass where the transfer system needs one) for any
//! plant: among candidates on a grid, the one with the **smallest worst-case predicted tracking
//! error** (J2 − its noise floor, see *Objective*) whose sampled loop (the loop that runs: [`crate::sampled`]) keeps a stated **delay margin** and
//! **gain margin** for the nominal plant and for every perturbed plant of the description's
//! `[uncertainty]` ([`crate::uncertainty`]).
//!
//! * **Candidates**: β on a geometric grid `beta_min … beta_max` (`points` values; default 10 1/s
//!   to `π/(4T)`), `b = r_b β` for each ratio of `b_ratios` (default 1/8, 1/4, 1/2) and, when the
//!   design needs a properness stage, `ω_f = r_f β` for each ratio of `corner_ratios` (default 5,
//!   10, 20), at most π/(2T) (half the Nyquist frequency: above it the digital low-pass hardly
//!   filters the sensors' noise). A `b` or `properness_corner` given in the description is kept fixed.
//! * **Predicted tracking bandwidth** `ω_B`: the lowest frequency at which the sensitivity of the
//!   sampled loop, `S = 1/(1 + L(e^{jωT}))` with `L` the loop gain broken at the command into the
//!   rig ([`crate::sampled::OpenLoop`]), reaches `1/√2` (Skogestad & Postlethwaite, §2.4.5): below
//!   it the error loop suppresses a tracking error by at least 3 dB.
//! * **Margins** (for every plant): the sampled loop is bounded at the configured delay τ; for
//!   every gain factor `k` on the command in `[1/g, g]` (checked at `k = g^{±j/4}`, j = 1…4;
//!   `g = gain_margin`, default 2, i.e. 6 dB); and for every delay in `[τ, τ + Δ]` (checked at
//!   `τ + jΔ/4`; `Δ = delay_margin`, default 1 ms).
//! * **Bounded**: the verdict of the stability analysis ([`LoopModes::grows`]): the loop's modes
//!   split into the ones the command moves and the hidden ones, each judged by its cluster's
//!   mean modulus ([`crate::sampled::judged_moduli`]), growing beyond
//!   `1 +` [`UNIT_CIRCLE_TOL`](crate::sampled::UNIT_CIRCLE_TOL). Structural eigenvalues on the
//!   unit circle (the block-form NLSC's Tustin differentiator pole at z = −1, the error loop's
//!   integrators) come out of the eigenvalue solver a few 1e-7 off as a split cluster; their
//!   mean is on the circle to round-off, so `dss tune` and `dss analyze stability` say the same.
//!   A cluster near the circle whose residue in the loop is of round-off (the block-form NLSC's
//!   double eigenvalue at z = 1, split into `1 ± 1e-5` at small β) is a cancelled mode
//!   ([`LoopModes::cancelled`]), not growth.
//! * **Command noise** (for every plant, checked first after boundedness): the predicted RMS of
//!   the command's response to the sensors' noise ([`crate::sampled::noise`]: the LVDT's and the
//!   load cell's noise and quantisation, white per sample, through the sampled loop to `u`, an
//!   H2 norm) at most `command_noise_fraction` (default 0.1) of the range of
//!   `rig.command_converter` ([`noise_limit`]); active where the description has a command
//!   converter and noisy sensors. An error loop that inverts a plant of high relative degree
//!   amplifies the sensors' noise by its high-frequency gain: without this constraint the
//!   benchmark's case 1 chose β = 555 1/s, whose command noise (metres RMS from 16 µm of LVDT
//!   noise) saturated 99 % of the D/A converter's samples. The prediction is reported for
//!   every candidate bounded on the nominal plant, active or not.
//! * **Objective** (`objective`, default `"tracking"`): the **smallest worst-case predicted
//!   `J2 − floor`** over the nominal and every perturbed plant — the sampled loop's response
//!   from the description's ground motion to the tracking error `e = x_n − x_p` and from the
//!   sensors' noise to `x_m − x_t`, against the target's RMS ([`crate::sampled::tracking`]):
//!   what plant mismatch and noise add to J2 beyond its noise floor. On a perturbed plant the
//!   controller is the one a run of that plant's description builds.
//!   Candidates whose worst
//!   case is within `tie_tolerance` (default 0.05, a fraction) of the best tie, and the least
//!   predicted command noise wins. `"bandwidth"` is the earlier rule: the largest nominal
//!   `ω_B`, which does not see the tracking error a perturbed plant leaves.
//! * **Search**: every candidate on the nominal plant (in parallel). Tracking: in order of
//!   increasing nominal predicted excess, every perturbed plant of each (in parallel), until
//!   the nominal excess of the next exceeds the best worst case found (widened by the tie
//!   tolerance; a worst case is never below the nominal one); then a **refinement** around the
//!   choice, `β·r^{±1/4, ±1/2, ±3/4}` (`r` the grid's ratio) on the same ratios, and the choice
//!   again over all (the command-noise limit binds between grid points). Bandwidth: in order of decreasing
//!   `ω_B` (ties: the smaller β), the perturbed plants, until a candidate passes them all. The
//!   report says why (tracking: the worst case, the best, the tie) and the **binding
//!   constraint**, the first failure of the candidate with the next larger β on the same ratios
//!   (what stops a faster loop).
//!
//! The description's `[tune]` table sets the targets (every key optional):
//!
//! ```toml
//! [tune]
//! delay_margin = 1e-3      # s
//! gain_margin = 2.0        # factor > 1
//! trials = 20              # perturbed plants drawn from [uncertainty] (0: nominal only)
//! beta_min = 10.0          # 1/s
//! beta_max = 785.0         # 1/s (default π/(4T))
//! points = 24
//! b_ratios = [0.125, 0.25, 0.5]
//! corner_ratios = [5.0, 10.0, 20.0]
//! command_noise_fraction = 0.1   # of rig.command_converter's range
//! objective = "tracking"         # or "bandwidth"
//! tie_tolerance = 0.05           # fraction of the best worst-case J2 − floor
//! ```
//!
//! # Reference
//! Skogestad, S., Postlethwaite, I. (2005), *Multivariable Feedback Control*, 2nd ed., Wiley,
//! §2.4.5 (bandwidth from the sensitivity), §2.4.3 (gain and delay margins); Franklin, G. F.,
//! Powell, J. D., Workman, M. L. (1998), *Digital Control of Dynamic Systems*, 3rd ed., §6.2;
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf. Ser. 744, 012039 (the error loop
//! `β(s+b)/s²`).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use dss::TestConfig;
use dss::config::Scheme;
use dss::design::{Design, DesignParams};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{AnalysisError, Result};
use crate::loops::SchemeKind;
use crate::models::{Linearisation, TrueSubstructures};
use crate::sampled::margins::{self, FreqResponse};
use crate::sampled::noise::{command_noise, rig_noise_variances};
use crate::sampled::tracking::{self, GroundSpectrum};
use crate::sampled::{LoopModes, SampledLoop};
use crate::uncertainty::Uncertainty;

/// The targets and the candidate grid (`[tune]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Targets {
    /// Δ: the loop must stay bounded for every delay in `[τ, τ + Δ]` (s).
    pub delay_margin_s: f64,
    /// g: the loop must stay bounded for every gain factor in `[1/g, g]`.
    pub gain_margin: f64,
    /// Perturbed plants drawn from `[uncertainty]` (0: the nominal plant only).
    pub trials: u64,
    /// Smallest β of the grid (1/s).
    pub beta_min_per_s: f64,
    /// Largest β of the grid (1/s).
    pub beta_max_per_s: f64,
    /// Number of β values.
    pub points: usize,
    /// `b/β` candidates.
    pub b_ratios: Vec<f64>,
    /// `ω_f/β` candidates (used where the design needs a properness stage).
    pub corner_ratios: Vec<f64>,
    /// The largest predicted RMS of the command's response to the sensors' noise, as a fraction
    /// of the command converter's range ([`noise_limit`]).
    pub command_noise_fraction: f64,
    /// What the choice minimises or maximises among the candidates that meet the targets.
    pub objective: Objective,
    /// With [`Objective::Tracking`]: a candidate whose worst predicted excess is within this
    /// fraction of the best one's ties with it, and the tie goes to the least predicted command
    /// noise.
    pub tie_tolerance: f64,
}

/// What the tuner chooses by (`[tune] objective`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The smallest worst-case predicted `J2 − floor` over every plant (the description's ground
    /// motion and sensors' noise through the sampled loop: [`crate::sampled::tracking`]).
    Tracking,
    /// The largest predicted tracking bandwidth `ω_B` on the nominal plant (the earlier rule).
    Bandwidth,
}

impl Objective {
    /// The name in `[tune] objective`.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Tracking => "tracking",
            Objective::Bandwidth => "bandwidth",
        }
    }
}

/// The sampled loop `l` (at its own delay) closed with the loop gain times `k` grows: the
/// stability analysis's verdict ([`LoopModes::grows`]).
///
/// # Errors
/// The minimal realisation or the eigenvalue solver fails.
pub fn grows(l: &SampledLoop, k: f64) -> Result<bool> {
    LoopModes::of(&l.open)?.grows(k)
}

/// Default Δ (s).
pub const DEFAULT_DELAY_MARGIN_S: f64 = 1e-3;
/// Default g.
pub const DEFAULT_GAIN_MARGIN: f64 = 2.0;
/// Default number of perturbed plants.
pub const DEFAULT_TRIALS: u64 = 20;
/// Default largest RMS command noise, as a fraction of the command converter's range.
pub const DEFAULT_COMMAND_NOISE_FRACTION: f64 = 0.1;
/// Default tie tolerance of the tracking objective (a fraction of the best worst case).
pub const DEFAULT_TIE_TOLERANCE: f64 = 0.05;

impl Targets {
    /// The defaults for sample time `ts`.
    pub fn defaults(ts: f64) -> Self {
        Targets {
            delay_margin_s: DEFAULT_DELAY_MARGIN_S,
            gain_margin: DEFAULT_GAIN_MARGIN,
            trials: DEFAULT_TRIALS,
            beta_min_per_s: 10.0,
            beta_max_per_s: PI / (4.0 * ts),
            points: 24,
            b_ratios: vec![0.125, 0.25, 0.5],
            corner_ratios: vec![5.0, 10.0, 20.0],
            command_noise_fraction: DEFAULT_COMMAND_NOISE_FRACTION,
            objective: Objective::Tracking,
            tie_tolerance: DEFAULT_TIE_TOLERANCE,
        }
    }

    /// The defaults overridden by a `[tune]` table.
    ///
    /// # Errors
    /// An unknown key, or a value out of range, naming `tune.KEY`.
    pub fn from_table(table: Option<&toml::Table>, ts: f64) -> Result<Self> {
        let mut t = Targets::defaults(ts);
        let Some(table) = table else {
            return Ok(t);
        };
        let num = |k: &str, v: &toml::Value| {
            v.as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| AnalysisError::option(format!("tune.{k}"), "must be a number"))
        };
        let list = |k: &str, v: &toml::Value| -> Result<Vec<f64>> {
            v.as_array()
                .ok_or_else(|| {
                    AnalysisError::option(format!("tune.{k}"), "must be an array of numbers")
                })?
                .iter()
                .map(|x| num(k, x))
                .collect()
        };
        for (k, v) in table {
            match k.as_str() {
                "delay_margin" => t.delay_margin_s = num(k, v)?,
                "gain_margin" => t.gain_margin = num(k, v)?,
                "trials" => {
                    t.trials = v.as_integer().filter(|i| *i >= 0).ok_or_else(|| {
                        AnalysisError::option("tune.trials", "must be an integer ≥ 0")
                    })? as u64
                }
                "beta_min" => t.beta_min_per_s = num(k, v)?,
                "beta_max" => t.beta_max_per_s = num(k, v)?,
                "points" => {
                    t.points = v.as_integer().filter(|i| *i >= 1).ok_or_else(|| {
                        AnalysisError::option("tune.points", "must be an integer ≥ 1")
                    })? as usize
                }
                "b_ratios" => t.b_ratios = list(k, v)?,
                "corner_ratios" => t.corner_ratios = list(k, v)?,
                "command_noise_fraction" => t.command_noise_fraction = num(k, v)?,
                "tie_tolerance" => t.tie_tolerance = num(k, v)?,
                "objective" => {
                    t.objective = match v.as_str() {
                        Some("tracking") => Objective::Tracking,
                        Some("bandwidth") => Objective::Bandwidth,
                        _ => {
                            return Err(AnalysisError::option(
                                "tune.objective",
                                format!("expected \"tracking\" or \"bandwidth\", got {v}"),
                            ));
                        }
                    }
                }
                other => {
                    return Err(AnalysisError::option(
                        format!("tune.{other}"),
                        "unknown key; expected delay_margin, gain_margin, trials, beta_min, \
                         beta_max, points, b_ratios, corner_ratios, command_noise_fraction, \
                         objective or tie_tolerance",
                    ));
                }
            }
        }
        t.validate()?;
        Ok(t)
    }

    /// Every target in range.
    ///
    /// # Errors
    /// The first value out of range, naming `tune.KEY` and what was expected.
    pub fn validate(&self) -> Result<()> {
        let bad = |k: &str, m: String| Err(AnalysisError::option(format!("tune.{k}"), m));
        if !(self.delay_margin_s.is_finite() && self.delay_margin_s >= 0.0) {
            return bad(
                "delay_margin",
                format!("must be a delay ≥ 0 s, got {}", self.delay_margin_s),
            );
        }
        if !(self.gain_margin.is_finite() && self.gain_margin > 1.0) {
            return bad(
                "gain_margin",
                format!("must be a factor > 1, got {}", self.gain_margin),
            );
        }
        if !(self.beta_min_per_s.is_finite() && self.beta_min_per_s > 0.0) {
            return bad(
                "beta_min",
                format!("must be positive (1/s), got {}", self.beta_min_per_s),
            );
        }
        if !(self.beta_max_per_s.is_finite() && self.beta_max_per_s >= self.beta_min_per_s) {
            return bad(
                "beta_max",
                format!(
                    "must be at least beta_min = {} (1/s), got {}",
                    self.beta_min_per_s, self.beta_max_per_s
                ),
            );
        }
        if !(self.command_noise_fraction.is_finite() && self.command_noise_fraction > 0.0) {
            return bad(
                "command_noise_fraction",
                format!(
                    "must be a positive fraction of the command converter's range, got {}",
                    self.command_noise_fraction
                ),
            );
        }
        if !(self.tie_tolerance.is_finite() && self.tie_tolerance >= 0.0) {
            return bad(
                "tie_tolerance",
                format!(
                    "must be a fraction ≥ 0 of the best worst case, got {}",
                    self.tie_tolerance
                ),
            );
        }
        for (k, l) in [
            ("b_ratios", &self.b_ratios),
            ("corner_ratios", &self.corner_ratios),
        ] {
            if l.is_empty() || l.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
                return bad(
                    k,
                    format!("must be a non-empty list of positive ratios, got {l:?}"),
                );
            }
        }
        Ok(())
    }

    /// The β grid.
    pub fn betas(&self) -> Vec<f64> {
        let n = self.points.max(1);
        if n == 1 {
            return vec![self.beta_max_per_s];
        }
        let r = self.beta_max_per_s / self.beta_min_per_s;
        (0..n)
            .map(|i| self.beta_min_per_s * r.powf(i as f64 / (n - 1) as f64))
            .collect()
    }
}

/// Why a candidate fails on a plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Failure {
    /// The design itself fails (an unrealisable controller).
    Design {
        /// The design's message.
        msg: String,
    },
    /// The sampled loop grows at the configured delay.
    Unstable {
        /// Its spectral radius.
        spectral_radius: f64,
    },
    /// The loop grows at the gain factor `k` on the command (`k < g` or `k > 1/g`).
    GainMargin {
        /// The factor at which it grows.
        factor: f64,
    },
    /// The loop grows at the extra delay `extra_s` beyond the configured one (`< Δ`).
    DelayMargin {
        /// The extra delay (s).
        extra_s: f64,
    },
    /// The command's predicted response to the sensors' noise exceeds the limit
    /// ([`noise_limit`]).
    CommandNoise {
        /// Its predicted RMS (m; `None`: unbounded, a mode the noise drives does not decay).
        rms_m: Option<f64>,
        /// The limit (m): `command_noise_fraction` × the command converter's range.
        limit_m: f64,
    },
}

impl Failure {
    /// One line.
    pub fn text(&self) -> String {
        match self {
            Failure::Design { msg } => format!("design fails: {msg}"),
            Failure::Unstable { spectral_radius } => {
                format!("grows at the configured delay (spectral radius {spectral_radius:.6})")
            }
            Failure::GainMargin { factor } => {
                format!("gain margin: grows at gain factor {factor:.3}")
            }
            Failure::DelayMargin { extra_s } => {
                format!(
                    "delay margin: grows at {:.3} ms beyond the delay",
                    1e3 * extra_s
                )
            }
            Failure::CommandNoise { rms_m, limit_m } => format!(
                "command noise: predicted RMS {} over the limit {:.4} mm",
                rms_m.map_or("unbounded".into(), |r| format!("{:.4} mm", 1e3 * r)),
                1e3 * limit_m
            ),
        }
    }
}

/// One candidate and what the analysis found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// β (1/s).
    pub beta_per_s: f64,
    /// b (1/s).
    pub b_per_s: f64,
    /// The properness corner (rad/s), if the design uses one.
    pub corner_rad_s: Option<f64>,
    /// `ω_B` on the nominal plant (rad/s; `None`: the loop is not bounded on it).
    pub bandwidth_rad_s: Option<f64>,
    /// The predicted RMS of the command's response to the sensors' noise on the nominal plant
    /// (m; [`crate::sampled::noise`]): `None` where it is not predicted (the design fails, the
    /// loop grows) or unbounded.
    pub command_noise_rms_m: Option<f64>,
    /// The predicted `J2 − floor` (points) on the nominal plant ([`crate::sampled::tracking`];
    /// `None`: not predicted — another objective, the candidate fails on the nominal plant, or
    /// the prediction is unbounded).
    pub excess_pts: Option<f64>,
    /// The largest predicted `J2 − floor` (points) over every plant (nominal and perturbed;
    /// `None`: the perturbed plants were not all checked or one fails a target).
    pub worst_excess_pts: Option<f64>,
    /// The plant of [`Candidate::worst_excess_pts`] (0: the nominal one).
    pub worst_plant: Option<u64>,
    /// The nominal plant's failure (`None`: it meets the targets).
    pub nominal: Option<Failure>,
    /// The perturbed plants: `None` not checked; `Some(None)` every one meets the targets;
    /// `Some(Some((trial, failure)))` the first that does not.
    pub perturbed: Option<Option<(u64, Failure)>>,
    /// Index of the candidate's (b, corner) ratios in the grid (same for every β).
    pub family: usize,
}

impl Candidate {
    /// Meets the targets on every plant checked (the nominal one and every perturbed one).
    pub fn feasible(&self) -> bool {
        self.nominal.is_none() && matches!(self.perturbed, Some(None))
    }

    /// The first failure (nominal, then perturbed), as text.
    pub fn failure_text(&self) -> Option<String> {
        if let Some(f) = &self.nominal {
            return Some(format!("nominal: {}", f.text()));
        }
        match &self.perturbed {
            Some(Some((t, f))) => Some(format!("perturbed plant {t}: {}", f.text())),
            _ => None,
        }
    }
}

/// The sampled margins of the chosen candidate on the nominal plant (for the report).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChosenMargins {
    /// The smallest gain factor > 1 at which the loop grows (`None`: not up to 1000).
    pub gain_margin: Option<f64>,
    /// How much more delay the loop takes (s), searched to `τ + 20Δ` (`None`: none found there).
    pub delay_margin_s: Option<f64>,
    /// Judged spectral radius at the configured delay (the moved and the hidden modes, each
    /// cluster by its mean modulus: [`LoopModes::verdict`]).
    pub spectral_radius: f64,
}

/// What `dss tune` chose, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneReport {
    /// The description.
    pub config: String,
    /// The scheme tuned.
    pub scheme: String,
    /// The targets.
    pub targets: Targets,
    /// Number of plants (nominal + perturbed).
    pub plants: usize,
    /// Every candidate, in grid order.
    pub candidates: Vec<Candidate>,
    /// Index of the chosen candidate.
    pub chosen: Option<usize>,
    /// The constraint that stops a faster loop (text).
    pub binding: Option<String>,
    /// The chosen loop's sampled margins on the nominal plant.
    pub margins: Option<ChosenMargins>,
    /// The limit on the predicted RMS command noise (m; [`noise_limit`]): `None` where it is not
    /// active (no command converter, or ideal sensors).
    pub command_noise_limit_m: Option<f64>,
}

impl TuneReport {
    /// The chosen candidate.
    pub fn choice(&self) -> Option<&Candidate> {
        self.chosen.map(|i| &self.candidates[i])
    }
}

/// The nominal plant of `cfg` and `trials` perturbed ones from its `[uncertainty]` (none if it has
/// none), as descriptions.
///
/// # Errors
/// `[uncertainty]` is malformed or names no number of the description, or a perturbed
/// description is refused.
pub fn plants(cfg: &TestConfig, trials: u64) -> Result<Vec<TestConfig>> {
    let mut out = vec![cfg.clone()];
    let Some(u) = &cfg.uncertainty else {
        return Ok(out);
    };
    let u = Uncertainty::from_table(u)?;
    if u.std.is_empty() || trials == 0 {
        return Ok(out);
    }
    let table = toml::Table::try_from(cfg).map_err(|e| {
        AnalysisError::Numerical(format!("cannot write the description as a table: {e}"))
    })?;
    for trial in 1..=trials {
        let t = u.perturbed(&table, trial)?;
        let text = toml::to_string(&t).map_err(|e| AnalysisError::Numerical(e.to_string()))?;
        let origin = format!("{} (perturbed plant {trial})", cfg.origin);
        out.push(TestConfig::from_toml(&text, &origin, &cfg.base_dir, &[])?);
    }
    Ok(out)
}

/// The scheme to tune for `cfg`: its own scheme, LSC for HS (which has no error loop).
pub fn kind_for(cfg: &TestConfig, scheme: Option<Scheme>) -> SchemeKind {
    match scheme.unwrap_or(cfg.controller.scheme) {
        Scheme::Nlsc => SchemeKind::nlsc(cfg.controller.nlsc_form),
        _ => SchemeKind::Lsc,
    }
}

/// Gain factors checked: `g^{±j/4}`, j = 1…4.
fn gain_factors(g: f64) -> Vec<f64> {
    (1..=4)
        .flat_map(|j| {
            let k = g.powf(j as f64 / 4.0);
            [k, 1.0 / k]
        })
        .collect()
}

/// The limit on the predicted RMS of the command's response to the sensors' noise (m):
/// `command_noise_fraction` × the range of `rig.command_converter`, where the description has a
/// command converter and its sensors are not ideal; `None` otherwise (the constraint is not
/// active: without a D/A converter nothing saturates the command, and the rig's stroke and force
/// limits stop a test whose command runs away).
pub fn noise_limit(cfg: &TestConfig, t: &Targets) -> Option<f64> {
    let c = cfg.rig.command_converter.as_ref()?;
    rig_noise_variances(&cfg.rig)
        .iter()
        .any(|v| *v > 0.0)
        .then_some(t.command_noise_fraction * c.range)
}

/// The targets on perturbed plant `p` with the controller a run of that plant's description
/// builds: designed from its own design models with the candidate's parameters (where the
/// perturbation does not touch the design models, the nominal design; in the RTHS benchmark the
/// numerical substructure's `K_N = K − K_E` follows the drawn `k_e`, and so does the
/// feed-forward designed from it). `None` as [`check`]'s failure when they hold; the loop (`None`:
/// the design fails on that plant).
fn check_plant(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    g: &Grid,
    t: &Targets,
) -> Result<(Option<Failure>, Option<SampledLoop>)> {
    let d = match Design::new(&cfg.linear_models()?, &g.params) {
        Ok(d) => d,
        Err(e) => return Ok((Some(Failure::Design { msg: e.to_string() }), None)),
    };
    let (f, l, _) = check(kind, cfg, truth, &d, t)?;
    Ok((f, Some(l)))
}

/// The targets on one plant: `None` when they hold; the loop; the predicted RMS command noise (m;
/// `None`: the loop grows, or the noise's response is unbounded).
fn check(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    design: &Design,
    t: &Targets,
) -> Result<(Option<Failure>, SampledLoop, Option<f64>)> {
    let hs = &cfg.controller.hs;
    let l0 = SampledLoop::new(kind, truth, Some(design), hs, &cfg.integrator)?;
    let modes = LoopModes::of(&l0.open)?;
    let (_, bounded, rho) = modes.verdict()?;
    if !bounded {
        return Ok((
            Some(Failure::Unstable {
                spectral_radius: rho.max(modes.hidden_radius()),
            }),
            l0,
            None,
        ));
    }
    let var = rig_noise_variances(&cfg.rig);
    let rms = if var.iter().any(|v| *v > 0.0) {
        command_noise(&l0, var)?
    } else {
        Some(0.0)
    };
    if let Some(limit_m) = noise_limit(cfg, t)
        && !rms.is_some_and(|r| r <= limit_m)
    {
        return Ok((
            Some(Failure::CommandNoise {
                rms_m: rms,
                limit_m,
            }),
            l0,
            rms,
        ));
    }
    for k in gain_factors(t.gain_margin) {
        if modes.grows(k)? {
            return Ok((Some(Failure::GainMargin { factor: k }), l0, rms));
        }
    }
    if t.delay_margin_s > 0.0 {
        for j in 1..=4 {
            let extra = t.delay_margin_s * j as f64 / 4.0;
            let l = SampledLoop::with_delay(
                kind,
                truth,
                Some(design),
                hs,
                &cfg.integrator,
                truth.delay + extra,
            )?;
            if grows(&l, 1.0)? {
                return Ok((Some(Failure::DelayMargin { extra_s: extra }), l0, rms));
            }
        }
    }
    Ok((None, l0, rms))
}

/// `ω_B`: the lowest frequency at which `|S| = |1/(1 + L)|` reaches `1/√2` (rad/s), searched on a
/// logarithmic grid from 0.01 rad/s to the Nyquist frequency and bisected; the Nyquist frequency
/// if it is not reached below it, 0 if it is reached at 0.01 rad/s.
pub fn bandwidth(l: &SampledLoop) -> f64 {
    let fr = FreqResponse::new(&l.open);
    let above = |w: f64| {
        let s = 1.0 / (1.0 + fr.eval(w));
        !s.norm().is_finite() || s.norm() >= FRAC_1_SQRT_2
    };
    let nyq = PI / l.ts() * (1.0 - 1e-6);
    let lo = 1e-2_f64;
    if above(lo) {
        return 0.0;
    }
    let per_decade = 40.0;
    let n = ((nyq / lo).log10() * per_decade).ceil() as usize;
    let mut prev = lo;
    for i in 1..=n {
        let w = (lo * (nyq / lo).powf(i as f64 / n as f64)).min(nyq);
        if above(w) {
            let (mut a, mut b) = (prev, w);
            for _ in 0..40 {
                let m = (a * b).sqrt();
                if above(m) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return (a * b).sqrt();
        }
        prev = w;
    }
    PI / l.ts()
}

struct Grid {
    design: std::result::Result<Design, String>,
    params: DesignParams,
    family: usize,
    beta: f64,
    b: f64,
    corner: Option<f64>,
}

/// The candidates of `cfg` under `t`: β × b ratios × corner ratios (the corner only where the
/// design uses one; a `b` or corner given in the description is kept).
fn grid(cfg: &TestConfig, t: &Targets) -> Result<Vec<Grid>> {
    let models = cfg.linear_models()?;
    let c = &cfg.controller;
    let b_r: Vec<Option<f64>> = match c.b {
        Some(_) => vec![None],
        None => t.b_ratios.iter().map(|r| Some(*r)).collect(),
    };
    // Whether a properness stage is used: design once at the grid's middle.
    let probe = Design::new(
        &models,
        &DesignParams {
            beta: t.beta_min_per_s,
            b: Some(c.b.unwrap_or(t.beta_min_per_s / 4.0)),
            properness_corner: Some(c.properness_corner.unwrap_or(10.0 * t.beta_min_per_s)),
        },
    )?;
    let uses_corner = probe.properness_stages > 0;
    let f_r: Vec<Option<f64>> = if uses_corner && c.properness_corner.is_none() {
        t.corner_ratios.iter().map(|r| Some(*r)).collect()
    } else {
        vec![None]
    };
    let mut out = Vec::new();
    let mut family = 0;
    for rb in &b_r {
        for rf in &f_r {
            family += 1;
            for beta in t.betas() {
                let b = rb.map_or(c.b.unwrap_or(f64::NAN), |r| r * beta);
                let corner = if uses_corner {
                    Some(rf.map_or(c.properness_corner.unwrap_or(f64::NAN), |r| r * beta))
                } else {
                    None
                };
                // A chosen corner stays at or below half the Nyquist frequency, π/(2T): above it
                // the digital low-pass hardly filters, and the sensors' noise reaches the
                // command at the error loop's high-frequency gain (on the benchmark plant with
                // its sensor noise a corner of 18,000 rad/s at 4096 Hz drove the actuator past
                // its 8,900 N capacity).
                if rf.is_some() && corner.is_some_and(|w| w > PI / (2.0 * cfg.sample_time)) {
                    continue;
                }
                let params = DesignParams {
                    beta,
                    b: Some(b),
                    properness_corner: corner.or(c.properness_corner),
                };
                out.push(Grid {
                    design: Design::new(&models, &params).map_err(|e| e.to_string()),
                    params,
                    family,
                    beta,
                    b,
                    corner,
                });
            }
        }
    }
    Ok(out)
}

/// Choose β, b and the corner for `kind` over the plants `plants` (the first the nominal one; see
/// [`plants`]) under the targets `t`.
///
/// # Errors
/// Targets out of range; a plant the sampled analysis cannot model.
pub fn tune(plants: &[TestConfig], kind: SchemeKind, t: &Targets) -> Result<TuneReport> {
    t.validate()?;
    let cfg = plants
        .first()
        .ok_or_else(|| AnalysisError::option("plants", "needs at least the nominal plant"))?;
    if !kind.needs_design() {
        return Err(AnalysisError::option(
            "scheme",
            "HS has no error loop to tune; tune lsc or nlsc",
        ));
    }
    let lin = Linearisation::default();
    let truths = plants
        .iter()
        .map(|p| TrueSubstructures::new(p, &lin))
        .collect::<Result<Vec<_>>>()?;
    let grid = grid(cfg, t)?;
    let spectrum = match t.objective {
        Objective::Tracking => {
            let acc = dss::simulation::prepare_motion(
                &cfg.ground_motion,
                &cfg.base_dir,
                cfg.sample_time,
                cfg.duration,
            )?
            .acc;
            Some(GroundSpectrum::of(&acc, cfg.sample_time))
        }
        Objective::Bandwidth => None,
    };
    let excess = |p: &TestConfig, l: &SampledLoop| -> Result<Option<f64>> {
        match &spectrum {
            None => Ok(None),
            Some(g) => Ok(tracking::predict(l, g, rig_noise_variances(&p.rig))?
                .map(|x| x.excess_pts)
                .filter(|x| x.is_finite())),
        }
    };
    let nominal_of = |g: &Grid| -> Result<Candidate> {
        let (nominal, bw, noise, ex) = match &g.design {
            Err(msg) => (Some(Failure::Design { msg: msg.clone() }), None, None, None),
            Ok(d) => {
                let (f, l0, noise) = check(kind, cfg, &truths[0], d, t)?;
                let bw = match &f {
                    Some(Failure::Unstable { .. }) => None,
                    _ => Some(bandwidth(&l0)),
                };
                let ex = if f.is_none() { excess(cfg, &l0)? } else { None };
                (f, bw, noise, ex)
            }
        };
        Ok(Candidate {
            beta_per_s: g.beta,
            b_per_s: g.b,
            corner_rad_s: g.corner,
            bandwidth_rad_s: bw,
            command_noise_rms_m: noise,
            excess_pts: ex,
            worst_excess_pts: None,
            worst_plant: None,
            nominal,
            perturbed: None,
            family: g.family,
        })
    };
    let mut candidates = grid
        .par_iter()
        .map(nominal_of)
        .collect::<Result<Vec<_>>>()?;
    if t.objective == Objective::Tracking {
        let mut grid = grid;
        let mut chosen =
            choose_by_tracking(&mut candidates, &grid, plants, &truths, kind, t, &excess)?;
        if let Some(i) = chosen {
            // Refinement around the choice: the command-noise limit usually binds between two
            // grid points (one β step multiplies the predicted noise by ≈ 3.4 on the benchmark).
            let extra = refine(cfg, t, &candidates[i])?;
            let more = extra
                .par_iter()
                .map(nominal_of)
                .collect::<Result<Vec<_>>>()?;
            grid.extend(extra);
            candidates.extend(more);
            chosen = choose_by_tracking(&mut candidates, &grid, plants, &truths, kind, t, &excess)?;
        }
        return finish(cfg, kind, t, plants, &truths, &grid, candidates, chosen);
    }
    let mut order: Vec<usize> = (0..candidates.len())
        .filter(|i| candidates[*i].nominal.is_none())
        .collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&candidates[i], &candidates[j]);
        b.bandwidth_rad_s
            .unwrap_or(0.0)
            .total_cmp(&a.bandwidth_rad_s.unwrap_or(0.0))
            .then(a.beta_per_s.total_cmp(&b.beta_per_s))
    });
    let mut chosen = None;
    for i in order {
        if grid[i].design.is_err() {
            continue;
        }
        let fails = (1..plants.len())
            .into_par_iter()
            .map(|p| -> Result<Option<(u64, Failure)>> {
                Ok(check_plant(kind, &plants[p], &truths[p], &grid[i], t)?
                    .0
                    .map(|f| (p as u64, f)))
            })
            .collect::<Result<Vec<_>>>()?;
        let first = fails.into_iter().flatten().next();
        let ok = first.is_none();
        candidates[i].perturbed = Some(first);
        if ok {
            chosen = Some(i);
            break;
        }
    }
    finish(cfg, kind, t, plants, &truths, &grid, candidates, chosen)
}

/// The report of a choice: the binding constraint and the chosen loop's margins.
#[allow(clippy::too_many_arguments)]
fn finish(
    cfg: &TestConfig,
    kind: SchemeKind,
    t: &Targets,
    plants: &[TestConfig],
    truths: &[TrueSubstructures],
    grid: &[Grid],
    candidates: Vec<Candidate>,
    chosen: Option<usize>,
) -> Result<TuneReport> {
    let (binding, margins) = match chosen {
        Some(i) => (
            Some(match t.objective {
                Objective::Bandwidth => binding(&candidates, i),
                Objective::Tracking => tracking_binding(&candidates, i, t),
            }),
            Some(chosen_margins(kind, cfg, &truths[0], &grid[i], t)?),
        ),
        None => (None, None),
    };
    Ok(TuneReport {
        config: cfg.origin.clone(),
        scheme: kind.name().to_string(),
        targets: t.clone(),
        plants: plants.len(),
        candidates,
        chosen,
        binding,
        margins,
        command_noise_limit_m: noise_limit(cfg, t),
    })
}

/// The tracking objective's choice ([`Objective::Tracking`]): the candidates that meet the
/// nominal targets in order of their nominal predicted excess; for each, every perturbed plant
/// (in parallel): the targets and the predicted excess; the worst case over the plants. A
/// candidate whose nominal excess is already above the best worst case found, widened by the tie
/// tolerance, cannot win (its worst case is at least its nominal one): it and every later one
/// are not checked. Of the candidates that meet every target, those whose worst case is within
/// the tie tolerance of the best tie, and the least nominal predicted command noise wins (then
/// the smaller worst case): a prediction that differs by a few per cent between neighbours does
/// not decide for a rougher command.
fn choose_by_tracking(
    candidates: &mut [Candidate],
    grid: &[Grid],
    plants: &[TestConfig],
    truths: &[TrueSubstructures],
    kind: SchemeKind,
    t: &Targets,
    excess: &(dyn Fn(&TestConfig, &SampledLoop) -> Result<Option<f64>> + Sync),
) -> Result<Option<usize>> {
    let mut order: Vec<usize> = (0..candidates.len())
        .filter(|i| candidates[*i].nominal.is_none() && candidates[*i].excess_pts.is_some())
        .collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&candidates[i], &candidates[j]);
        a.excess_pts
            .unwrap_or(f64::INFINITY)
            .total_cmp(&b.excess_pts.unwrap_or(f64::INFINITY))
            .then(a.beta_per_s.total_cmp(&b.beta_per_s))
    });
    let widen = 1.0 + t.tie_tolerance;
    let mut best = f64::INFINITY;
    for i in order {
        let nominal = candidates[i].excess_pts.unwrap_or(f64::INFINITY);
        if nominal > best * widen {
            break;
        }
        if candidates[i].perturbed.is_some() {
            // Checked already (before a refinement).
            if let Some(w) = candidates[i].worst_excess_pts {
                best = best.min(w);
            }
            continue;
        }
        if grid[i].design.is_err() {
            continue;
        }
        let per_plant = (1..plants.len())
            .into_par_iter()
            .map(|p| -> Result<(u64, Option<Failure>, Option<f64>)> {
                let (f, l) = check_plant(kind, &plants[p], &truths[p], &grid[i], t)?;
                let ex = match (&f, &l) {
                    (None, Some(l)) => excess(&plants[p], l)?,
                    _ => None,
                };
                Ok((p as u64, f, ex))
            })
            .collect::<Result<Vec<_>>>()?;
        let first = per_plant
            .iter()
            .find_map(|(p, f, _)| f.clone().map(|f| (*p, f)));
        let ok = first.is_none();
        candidates[i].perturbed = Some(first);
        if !ok {
            continue;
        }
        let mut worst = (nominal, 0u64);
        for (p, _, ex) in &per_plant {
            let e = ex.unwrap_or(f64::INFINITY);
            if e > worst.0 {
                worst = (e, *p);
            }
        }
        if worst.0.is_finite() {
            candidates[i].worst_excess_pts = Some(worst.0);
            candidates[i].worst_plant = Some(worst.1);
            best = best.min(worst.0);
        }
    }
    let tied = (0..candidates.len()).filter(|&i| {
        candidates[i].feasible()
            && candidates[i]
                .worst_excess_pts
                .is_some_and(|w| w <= best * widen)
    });
    Ok(tied.min_by(|&i, &j| {
        let (a, b) = (&candidates[i], &candidates[j]);
        a.command_noise_rms_m
            .unwrap_or(0.0)
            .total_cmp(&b.command_noise_rms_m.unwrap_or(0.0))
            .then(
                a.worst_excess_pts
                    .unwrap_or(f64::INFINITY)
                    .total_cmp(&b.worst_excess_pts.unwrap_or(f64::INFINITY)),
            )
    }))
}

/// The refinement points around candidate `c` ([`Objective::Tracking`]): `β·r^f` for
/// `f = ±1/4, ±1/2, ±3/4` (`r` the β grid's ratio) on the same `b/β` and corner/β (a `b` or
/// corner given in the description kept), within `[beta_min, beta_max]` and the corner at most
/// π/(2T), in `c`'s family.
fn refine(cfg: &TestConfig, t: &Targets, c: &Candidate) -> Result<Vec<Grid>> {
    if t.points < 2 {
        return Ok(Vec::new());
    }
    let models = cfg.linear_models()?;
    let r = (t.beta_max_per_s / t.beta_min_per_s).powf(1.0 / (t.points - 1) as f64);
    let ctl = &cfg.controller;
    let mut out = Vec::new();
    for f in [-0.75, -0.5, -0.25, 0.25, 0.5, 0.75] {
        let beta = c.beta_per_s * r.powf(f);
        if beta < t.beta_min_per_s || beta > t.beta_max_per_s {
            continue;
        }
        let scale = beta / c.beta_per_s;
        let b = if ctl.b.is_some() {
            c.b_per_s
        } else {
            c.b_per_s * scale
        };
        let corner = c.corner_rad_s.map(|w| {
            if ctl.properness_corner.is_some() {
                w
            } else {
                w * scale
            }
        });
        if ctl.properness_corner.is_none()
            && corner.is_some_and(|w| w > PI / (2.0 * cfg.sample_time))
        {
            continue;
        }
        let params = DesignParams {
            beta,
            b: Some(b),
            properness_corner: corner.or(ctl.properness_corner),
        };
        out.push(Grid {
            design: Design::new(&models, &params).map_err(|e| e.to_string()),
            params,
            family: c.family,
            beta,
            b,
            corner,
        });
    }
    Ok(out)
}

/// Why candidate `i` was chosen by the tracking objective: its worst case, the best, the tie.
fn tracking_binding(c: &[Candidate], i: usize, t: &Targets) -> String {
    let me = &c[i];
    let evaluated = c.iter().filter(|x| x.worst_excess_pts.is_some()).count();
    let best = c
        .iter()
        .filter_map(|x| x.worst_excess_pts)
        .fold(f64::INFINITY, f64::min);
    let tied = c
        .iter()
        .filter(|x| {
            x.feasible()
                && x.worst_excess_pts
                    .is_some_and(|w| w <= best * (1.0 + t.tie_tolerance))
        })
        .count();
    format!(
        "the smallest worst-case predicted J2 − floor: {:.3} points (plant {}) against the best {:.3} \
         of {} candidate(s) meeting every target on every plant; {} within the tie tolerance {} of it, \
         the least command noise chosen; the next larger β on the same ratios: {}",
        me.worst_excess_pts.unwrap_or(f64::NAN),
        me.worst_plant.unwrap_or(0),
        best,
        evaluated,
        tied,
        t.tie_tolerance,
        next_in_family(c, i)
    )
}

/// The candidate with the next larger β on the same ratios as candidate `i`, for the tracking
/// objective's report: its failure, or why it was not taken.
fn next_in_family(c: &[Candidate], i: usize) -> String {
    let me = &c[i];
    let next = c
        .iter()
        .filter(|x| x.family == me.family && x.beta_per_s > me.beta_per_s)
        .min_by(|a, b| a.beta_per_s.total_cmp(&b.beta_per_s));
    let Some(x) = next else {
        return binding(c, i);
    };
    if let Some(f) = x.failure_text() {
        return format!("β = {:.4} 1/s: {f}", x.beta_per_s);
    }
    match (x.perturbed.is_some(), x.worst_excess_pts, x.excess_pts) {
        (true, Some(w), _) => format!(
            "β = {:.4} 1/s meets every target, worst predicted J2 − floor {w:.3}",
            x.beta_per_s
        ),
        (_, _, Some(e)) => format!(
            "β = {:.4} 1/s meets the nominal targets; not checked on the perturbed plants \
             (its nominal prediction {e:.3} is above the best worst case widened by the tie \
             tolerance)",
            x.beta_per_s
        ),
        _ => format!("β = {:.4} 1/s: no prediction", x.beta_per_s),
    }
}

/// What stops a faster loop than candidate `i`: the failure of the candidate with the next larger
/// β on the same (b, corner) ratios, else the end of the grid.
fn binding(c: &[Candidate], i: usize) -> String {
    let me = &c[i];
    let same = |x: &Candidate| x.family == me.family;
    let next = c
        .iter()
        .filter(|x| same(x) && x.beta_per_s > me.beta_per_s)
        .min_by(|a, b| a.beta_per_s.total_cmp(&b.beta_per_s));
    match next {
        None => format!(
            "the end of the grid (beta_max = {:.4} 1/s); raise tune.beta_max",
            me.beta_per_s
        ),
        Some(x) => match x.failure_text() {
            Some(f) => format!("β = {:.4} 1/s: {f}", x.beta_per_s),
            None if x.perturbed.is_none() => format!(
                "β = {:.4} 1/s meets the nominal targets but predicts a lower bandwidth ({:.1} rad/s)",
                x.beta_per_s,
                x.bandwidth_rad_s.unwrap_or(0.0)
            ),
            None => format!("β = {:.4} 1/s also meets the targets", x.beta_per_s),
        },
    }
}

fn chosen_margins(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    g: &Grid,
    t: &Targets,
) -> Result<ChosenMargins> {
    let Ok(d) = &g.design else {
        return Err(AnalysisError::Numerical("the chosen design failed".into()));
    };
    let hs = &cfg.controller.hs;
    let l0 = SampledLoop::new(kind, truth, Some(d), hs, &cfg.integrator)?;
    let modes = LoopModes::of(&l0.open)?;
    let (_, _, moved) = modes.verdict()?;
    let rho = moved.max(modes.hidden_radius());
    let span = 20.0 * t.delay_margin_s.max(cfg.sample_time);
    let scan = margins::delay_intervals(truth.delay, truth.delay + span, 40, 1e-7, &mut |tau| {
        let l = SampledLoop::with_delay(kind, truth, Some(d), hs, &cfg.integrator, tau)?;
        grows(&l, 1.0)
    })?;
    Ok(ChosenMargins {
        gain_margin: modes.gain_margin()?,
        delay_margin_s: scan.margin_at(truth.delay),
        spectral_radius: rho,
    })
}

/// Resolve `beta = "auto"`: tune `cfg`'s scheme over its plants with its `[tune]` targets and
/// write the choice into `cfg.controller` (`None`: β was given, nothing to do).
///
/// # Errors
/// As [`tune`]; no candidate meets the targets (naming the best one's failure).
pub fn resolve(cfg: &mut TestConfig) -> Result<Option<TuneReport>> {
    if !cfg.controller.beta_auto() {
        return Ok(None);
    }
    let t = Targets::from_table(cfg.tune.as_ref(), cfg.sample_time)?;
    let ps = plants(cfg, t.trials)?;
    let r = tune(&ps, kind_for(cfg, None), &t)?;
    apply(cfg, &r)?;
    Ok(Some(r))
}

/// Write the report's choice into `cfg.controller`.
///
/// # Errors
/// The report has no choice: no candidate met the targets.
pub fn apply(cfg: &mut TestConfig, r: &TuneReport) -> Result<()> {
    let c = r.choice().ok_or_else(|| no_choice(r))?;
    cfg.controller.beta = c.beta_per_s;
    cfg.controller.b = Some(c.b_per_s);
    if let Some(w) = c.corner_rad_s {
        cfg.controller.properness_corner = Some(w);
    }
    Ok(())
}

fn no_choice(r: &TuneReport) -> AnalysisError {
    let best = r
        .candidates
        .iter()
        .filter(|c| c.nominal.is_none())
        .max_by(|a, b| {
            a.bandwidth_rad_s
                .unwrap_or(0.0)
                .total_cmp(&b.bandwidth_rad_s.unwrap_or(0.0))
        })
        .or_else(|| r.candidates.first());
    AnalysisError::option(
        "controller.beta",
        format!(
            "\"auto\": no candidate of {} meets the targets (delay margin {} ms, gain margin {}{}) \
             on all {} plant(s){}; relax [tune] or widen the grid",
            r.candidates.len(),
            1e3 * r.targets.delay_margin_s,
            r.targets.gain_margin,
            r.command_noise_limit_m
                .map(|l| format!(", command noise RMS ≤ {:.4} mm", 1e3 * l))
                .unwrap_or_default(),
            r.plants,
            best.and_then(Candidate::failure_text)
                .map(|f| format!(" (e.g. {f})"))
                .unwrap_or_default()
        ),
    )
}

/// The report as text: the choice, why, and the table of candidates.
pub fn report_text(r: &TuneReport) -> String {
    use std::fmt::Write;
    let t = &r.targets;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: tuning {} over {} plant(s)",
        r.config, r.scheme, r.plants
    );
    let _ = writeln!(
        s,
        "targets: delay margin ≥ {} ms, gain margin ≥ {} ({:.1} dB) on every plant; β grid {}…{} 1/s ({} points)",
        1e3 * t.delay_margin_s,
        t.gain_margin,
        20.0 * t.gain_margin.log10(),
        t.beta_min_per_s,
        t.beta_max_per_s,
        t.points
    );
    match r.choice() {
        Some(c) => {
            let _ = writeln!(
                s,
                "chosen: beta = {:.4} 1/s, b = {:.4} 1/s{}; predicted tracking bandwidth {:.1} rad/s",
                c.beta_per_s,
                c.b_per_s,
                c.corner_rad_s
                    .map(|w| format!(", properness_corner = {w:.4} rad/s"))
                    .unwrap_or_default(),
                c.bandwidth_rad_s.unwrap_or(0.0)
            );
            if let Some(m) = &r.margins {
                let _ = writeln!(
                    s,
                    "  nominal sampled loop: spectral radius {:.6}, gain margin {}, delay margin {}",
                    m.spectral_radius,
                    m.gain_margin.map_or("> 1000".into(), |g| format!("{g:.3}")),
                    m.delay_margin_s
                        .map_or("beyond the search".into(), |d| format!("{:.3} ms", 1e3 * d))
                );
            }
            let _ = writeln!(
                s,
                "  predicted command noise: RMS {} ({})",
                c.command_noise_rms_m
                    .map_or("unbounded".into(), |u| format!("{:.4} mm", 1e3 * u)),
                r.command_noise_limit_m.map_or(
                    "no limit: no command converter or ideal sensors".into(),
                    |l| format!(
                        "limit {:.4} mm = {} of the command converter's range",
                        1e3 * l,
                        t.command_noise_fraction
                    )
                )
            );
            if let Some(w) = c.worst_excess_pts {
                let _ = writeln!(
                    s,
                    "  predicted J2 − floor (the description's ground motion and sensors' noise): \
                     {:.3} points nominal, {:.3} worst (plant {}) over {} plant(s)",
                    c.excess_pts.unwrap_or(f64::NAN),
                    w,
                    c.worst_plant.unwrap_or(0),
                    r.plants
                );
            }
            if let Some(b) = &r.binding {
                let _ = writeln!(
                    s,
                    "  {}: {b}",
                    match t.objective {
                        Objective::Tracking => "why",
                        Objective::Bandwidth => "binding",
                    }
                );
            }
        }
        None => {
            let _ = writeln!(s, "chosen: none ({})", no_choice(r));
        }
    }
    let _ = writeln!(
        s,
        "objective: {} (tie tolerance {})",
        match t.objective {
            Objective::Tracking =>
                "the smallest worst-case predicted J2 − floor over every plant, among the candidates meeting every target",
            Objective::Bandwidth =>
                "the largest predicted tracking bandwidth on the nominal plant, among the candidates meeting every target",
        },
        t.tie_tolerance
    );
    let _ = writeln!(
        s,
        "\n{:>10} {:>10} {:>12} {:>12} {:>12} {:>10} {:>12}  result",
        "beta_1/s",
        "b_1/s",
        "corner_rad/s",
        "omega_B_rad/s",
        "u_noise_mm",
        "J2-fl_nom",
        "J2-fl_worst"
    );
    for (i, c) in r.candidates.iter().enumerate() {
        let res = match (&c.nominal, &c.perturbed) {
            (Some(f), _) => format!("nominal: {}", f.text()),
            (None, None) => "nominal ok; perturbed not checked".into(),
            (None, Some(None)) => "ok on every plant".into(),
            (None, Some(Some((p, f)))) => format!("plant {p}: {}", f.text()),
        };
        let _ = writeln!(
            s,
            "{:>10.4} {:>10.4} {:>12} {:>12} {:>12} {:>10} {:>12}  {}{}",
            c.beta_per_s,
            c.b_per_s,
            c.corner_rad_s.map_or("—".into(), |w| format!("{w:.4}")),
            c.bandwidth_rad_s.map_or("—".into(), |w| format!("{w:.1}")),
            c.command_noise_rms_m
                .map_or("—".into(), |u| format!("{:.4}", 1e3 * u)),
            c.excess_pts.map_or("—".into(), |x| format!("{x:.3}")),
            c.worst_excess_pts.map_or("—".into(), |x| format!(
                "{x:.3} (p{})",
                c.worst_plant.unwrap_or(0)
            )),
            res,
            if r.chosen == Some(i) {
                "  ← chosen"
            } else {
                ""
            }
        );
    }
    s
}
