//! `dss analyze stability`: every scheme's closed loop, its poles, critical delay and margins.
//!
//! For each scheme the loop is built from the true substructures ([`TrueSubstructures`]) and the
//! controller designed from the description's estimates ([`crate::loops::DelayLoop`]), then analysed three
//! ways that must agree where they overlap. The headline — `stable`, `tau_cr_s`, the margins and
//! the text — is the **sampled** loop's, the loop that runs ([`LoopVerdict::sampled`]); the
//! continuous idealisation's stands beside it as `continuous` (and is the headline, said so, when
//! the sampled loop is not analysed):
//!
//! 1. **exact delay** ([`delay`]): gain crossovers of the delay-free loop, the critical delays at
//!    which roots reach the imaginary axis, the count of unstable roots for every delay — stability
//!    at the configured delay, `τ_cr`, the delay margin, gain and phase margins;
//! 2. **Padé** ([`pade`]): the closed-loop poles with the delay replaced by its `[n/n]` Padé
//!    approximant (the verdict and the Padé `τ_cr`, by bisection, are compared with 1);
//! 3. **sampled** ([`sampled`]): the z-domain poles of the loop as it runs at T, the delays at which
//!    its spectral radius exceeds 1 (scan and bisection: the sampled critical delay, the delay
//!    margin), its gain margin (the factor on the command into the rig at which it grows) and
//!    phase margin (the discrete loop gain's crossovers) ([`margins`]).
//!
//! For HS the report adds the classical approximation `τ_cr ≈ 2ζ_p/ω_p = c_p/k_p` and the exact
//! `τ_cr` with the transfer system replaced by a pure delay (`a → ∞`), the situation that
//! approximation describes.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2015), *Stability analysis and comparative
//! experimentation for two substructuring schemes, with a pure time delay in the actuation system*,
//! J. Sound Vib. 346, 1–16; Walton, K., Marshall, J. E. (1987), *Direct method for TDS stability
//! analysis*, IEE Proc. D 134(2), 101–107.

use dss::TestConfig;
use dss::config::Scheme;
use dss::design::Design;
use dss_lti::{Continuous, Zpk};
use num_complex::Complex64;
use serde::Serialize;

use crate::delay::{self, DelayAnalysis, SearchOptions, count_unstable};
use crate::error::{AnalysisError, Result};
use crate::loops::{DelayLoop, OutsideFilter, SchemeKind};
use crate::models::{Linearisation, TrueSubstructures};
use crate::pade;
use crate::sampled::margins::{self, DelayScan, SampledCrossover};
use crate::sampled::{self, SampledLoop, z_to_s};

/// Options of the stability analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityOptions {
    /// Order `n` of the `[n/n]` Padé approximant for the closed-loop poles.
    pub pade_order: usize,
    /// Linearisation of the true substructures.
    pub linearisation: Linearisation,
    /// Analyse the sampled loop.
    pub sampled: bool,
    /// Search the critical delay of the Padé loop (a cross-check of the exact-delay analysis; the
    /// sampled loop's, which is the headline, is always searched).
    pub critical_delays: bool,
    /// The frequency search.
    pub search: SearchOptions,
    /// Only these schemes (`None`: HS, HS with its compensation if configured, LSC, NLSC).
    pub schemes: Option<Vec<SchemeKind>>,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        Self {
            pade_order: 8,
            linearisation: Linearisation::default(),
            sampled: true,
            critical_delays: true,
            search: SearchOptions::default(),
            schemes: None,
        }
    }
}

/// A pole of `p₀` nearly cancelled by a root of `p₁`: a mode the loop hardly sees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HiddenMode {
    /// The open-loop pole.
    #[serde(serialize_with = "crate::ser::complex")]
    pub pole: Complex64,
    /// Where it comes from.
    pub pole_of: String,
    /// The zero next to it.
    #[serde(serialize_with = "crate::ser::complex")]
    pub zero: Complex64,
    /// Where that comes from.
    pub zero_of: String,
    /// `|pole − zero| / |pole|`.
    pub separation: f64,
    /// The closed-loop (Padé) pole nearest to it.
    #[serde(serialize_with = "crate::ser::complex_opt")]
    pub closed_loop_pole: Option<Complex64>,
    /// That pole is in the open left half-plane.
    pub stable: bool,
}

/// The Padé check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PadeSummary {
    /// Order `n`.
    pub order: usize,
    /// Stable at the configured delay.
    pub stable: bool,
    /// Poles in the right half-plane.
    pub unstable_poles: usize,
    /// The smallest delay at which the Padé loop is unstable (bisection; `None`: not searched or
    /// stable up to the search limit).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// Verdict and `τ_cr` agree with the exact-delay analysis.
    pub agrees: bool,
}

/// The sampled loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampledSummary {
    /// Every eigenvalue strictly inside the unit circle.
    pub stable: bool,
    /// No eigenvalue outside the unit circle (eigenvalues on it are bounded, not decaying): the
    /// loop does not grow. The headline verdict.
    pub bounded: bool,
    /// The largest `|z|` of all eigenvalues of `Φ_cl`.
    pub spectral_radius: f64,
    /// The largest `|z|` of the modes the loop moves (the minimal part of the loop broken at the
    /// command, see [`sampled::LoopModes`]; a mode counts among them unless it lies on the
    /// circle and is found cancelled); the verdict and
    /// margins are theirs, with the hidden modes judged from their own block.
    pub loop_spectral_radius: f64,
    /// Eigenvalues of the hidden modes: those the command into the rig does not reach or the
    /// controller's command does not see (the loop cannot move them; typically controller
    /// integrators cancelled by the design).
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub hidden_modes_z: Vec<Complex64>,
    /// z-domain poles, largest modulus first.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles_z: Vec<Complex64>,
    /// `s = ln(z)/T` of the same poles.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles_s: Vec<Complex64>,
    /// Eigenvalues on the unit circle (within 1e-9; hidden modes within 1e-6).
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub on_unit_circle: Vec<Complex64>,
    /// The smallest rig delay at which the sampled loop grows (s), when it is bounded at the
    /// rig's smallest delay `tau_min_s`; `None` if it grows there (`unstable_at_every_delay`, or
    /// bounded only at larger delays) or is bounded up to the search limit.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// It grows at every delay from `tau_min_s` to `tau_limit_s`.
    pub unstable_at_every_delay: bool,
    /// It is bounded at every delay from `tau_min_s` to `tau_limit_s`.
    pub stable_at_every_delay: bool,
    /// Delay intervals `[from, to]` in which it is bounded (`to` = null: up to the limit) (s),
    /// from a scan of 200 steps bisected at every change (narrower intervals may be missed).
    pub stable_intervals_s: Vec<(f64, Option<f64>)>,
    /// The smallest delay the rig's interpolation allows (s).
    pub tau_min_s: f64,
    /// The largest delay searched (s).
    pub tau_limit_s: f64,
    /// Extra delay the sampled loop takes at the configured delay before it grows (s; `null`:
    /// it grows already, or not up to the limit).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub delay_margin_s: Option<f64>,
    /// The factor on the command into the rig at which the sampled loop grows (`null`: it grows
    /// already, or not up to ×1000).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin: Option<f64>,
    /// The lower gain margin: the largest factor below 1 on the command at which the sampled
    /// loop grows (a conditionally stable loop; `null`: it grows already, or not down to
    /// ×1/1000) ([`sampled::LoopModes::gain_margin_lower`]).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower: Option<f64>,
    /// Phase margin at the discrete loop gain's crossovers, smallest in magnitude (degrees).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub phase_margin_deg: Option<f64>,
    /// The gain crossovers of `L(e^{jωT})`.
    pub crossovers: Vec<SampledCrossover>,
    /// State sizes: rig, command history, integrator, controller.
    pub states: [usize; 4],
}

/// The verdict and margins of one loop (sampled or continuous), in the form of the headline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopVerdict {
    /// Does not grow at the configured delay.
    pub stable: bool,
    /// The smallest delay at which the loop grows (s), when it is stable at the smallest delay
    /// (0 for the continuous loop, `tau_min_s` sampled); `null` otherwise: see the two flags.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// Unstable at every delay from the smallest to the search limit, even the smallest.
    pub unstable_at_every_delay: bool,
    /// Stable at every delay from the smallest to the search limit.
    pub stable_at_every_delay: bool,
    /// The smallest delay analysed (s).
    pub tau_min_s: f64,
    /// The largest delay searched (s).
    pub tau_limit_s: f64,
    /// Gain margin (factor; `null` where unstable or without a limit).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin: Option<f64>,
    /// The same in dB.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_db: Option<f64>,
    /// The lower gain margin (factor below 1 at which the loop grows; `null` where unstable or
    /// without one: down to ×1/1000 for the sampled loop, over the phase crossovers for the
    /// continuous one).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower: Option<f64>,
    /// The same in dB (negative).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower_db: Option<f64>,
    /// Phase margin (degrees, signed).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub phase_margin_deg: Option<f64>,
    /// Delay margin at the configured delay (s).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub delay_margin_s: Option<f64>,
}

impl LoopVerdict {
    /// The continuous loop's verdict from its exact-delay analysis (its delays from 0).
    pub fn continuous(exact: &DelayAnalysis, tau_limit: f64) -> Self {
        let scan = DelayScan {
            intervals: exact.stable_intervals_s.clone(),
            lo: 0.0,
            limit: tau_limit,
        };
        Self::of_scan(
            exact.stable,
            &scan,
            exact.tau_cr_s,
            [
                exact.gain_margin,
                exact.gain_margin_lower,
                exact.phase_margin_deg,
                exact.delay_margin_s,
            ],
        )
    }

    /// The sampled loop's verdict (its delays from the smallest the rig allows).
    pub fn sampled(s: &SampledSummary) -> Self {
        let scan = DelayScan {
            intervals: s.stable_intervals_s.clone(),
            lo: s.tau_min_s,
            limit: s.tau_limit_s,
        };
        Self::of_scan(
            s.bounded,
            &scan,
            s.tau_cr_s,
            [
                s.gain_margin,
                s.gain_margin_lower,
                s.phase_margin_deg,
                s.delay_margin_s,
            ],
        )
    }

    /// The one construction of both: the loop's stable delay intervals read the same way for
    /// either loop (`tau_cr` counts only where the loop is stable at the smallest delay);
    /// `margins` = gain margin, lower gain margin, phase margin (degrees), delay margin (s).
    fn of_scan(
        stable: bool,
        scan: &DelayScan,
        tau_cr: Option<f64>,
        [
            gain_margin,
            gain_margin_lower,
            phase_margin_deg,
            delay_margin_s,
        ]: [Option<f64>; 4],
    ) -> Self {
        LoopVerdict {
            stable,
            tau_cr_s: tau_cr.filter(|_| scan.stable_at_lo()),
            unstable_at_every_delay: scan.unstable_everywhere(),
            stable_at_every_delay: scan.stable_everywhere(),
            tau_min_s: scan.lo,
            tau_limit_s: scan.limit,
            gain_margin,
            gain_margin_db: gain_margin.map(|g| 20.0 * g.log10()),
            gain_margin_lower,
            gain_margin_lower_db: gain_margin_lower.map(|g| 20.0 * g.log10()),
            phase_margin_deg,
            delay_margin_s,
        }
    }

    /// The critical delay in words: `τ_cr = 13.178 ms`, `unstable at every delay up to …, even
    /// τ = 0`, `stable for all τ ≤ 120.000 ms`, or `unstable at τ = 0, stable only at larger
    /// delays`.
    pub fn tau_cr_text(&self) -> String {
        let ms = |t: f64| format!("{:.3} ms", 1e3 * t);
        let least = if self.tau_min_s == 0.0 {
            "τ = 0".to_string()
        } else {
            format!("τ = {} (the smallest the rig allows)", ms(self.tau_min_s))
        };
        match self.tau_cr_s {
            Some(t) => format!("τ_cr = {}", ms(t)),
            None if self.unstable_at_every_delay => format!(
                "unstable at every delay up to {}, even {least}",
                ms(self.tau_limit_s)
            ),
            None if self.stable_at_every_delay => {
                format!("stable for all τ ≤ {}", ms(self.tau_limit_s))
            }
            None => format!("unstable at {least}, stable only at larger delays"),
        }
    }
}

/// One scheme's analysis.
#[derive(Debug, Clone, Serialize)]
pub struct SchemeStability {
    /// `hs`, `hs-compensated`, `lsc` or `nlsc`.
    pub scheme: String,
    /// The NLSC form (`reduced`, `block`).
    pub form: Option<String>,
    /// Which loop the headline (`stable`, `tau_cr_s`, the two flags and the margins) is of:
    /// `sampled` (the loop that runs at T; the default) or `continuous` (the sampled loop was not
    /// analysed, `--no-sampled`).
    pub verdict_of: String,
    /// Stable at the configured delay: the sampled loop does not grow (no eigenvalue outside the
    /// unit circle; `sampled.stable` tells whether every one is strictly inside).
    pub stable: bool,
    /// The critical delay: the smallest delay at which the loop grows (s); `null` when it grows
    /// at every delay (`unstable_at_every_delay`), is stable at every delay up to the search limit
    /// (`stable_at_every_delay`), or grows at the smallest delay but not at some larger ones.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// Unstable at every delay up to the search limit, even the smallest.
    pub unstable_at_every_delay: bool,
    /// Stable at every delay up to the search limit `tau_limit_s`.
    pub stable_at_every_delay: bool,
    /// The largest delay searched (s).
    pub tau_limit_s: f64,
    /// HS: the approximation `2ζ_p/ω_p` (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_cr_approx_s: Option<f64>,
    /// HS: the exact `τ_cr` of the continuous loop with the transfer system replaced by a pure
    /// delay (s).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "crate::ser::opt_finite"
    )]
    pub tau_cr_pure_delay_s: Option<f64>,
    /// Closed-loop poles of the continuous loop at the configured delay (Padé), dominant first,
    /// `[re, im]`.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles: Vec<Complex64>,
    /// Gain margin: the factor on the command into the rig at which the loop grows (`null`:
    /// unstable, or no limit).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin: Option<f64>,
    /// The same in dB.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_db: Option<f64>,
    /// The lower gain margin: the largest factor below 1 on the command at which the loop grows
    /// (`null`: unstable, or none down to ×1/1000). A loop with one is conditionally stable: a
    /// rig whose gain falls below it (a softer specimen, a weaker servo-valve) destabilises it.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower: Option<f64>,
    /// The same in dB (negative).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower_db: Option<f64>,
    /// Phase margin (degrees, signed).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub phase_margin_deg: Option<f64>,
    /// Delay margin at the configured delay (s).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub delay_margin_s: Option<f64>,
    /// The continuous loop's verdict and margins (exact delay), beside the headline.
    pub continuous: LoopVerdict,
    /// The exact-delay analysis in full.
    pub exact: DelayAnalysis,
    /// The Padé check.
    pub pade: PadeSummary,
    /// Nearly cancelled modes.
    pub hidden_modes: Vec<HiddenMode>,
    /// Filters outside the loop.
    pub outside_loop: Vec<OutsideFilter>,
    /// The sampled loop.
    pub sampled: Option<SampledSummary>,
    /// Plain-language remarks.
    pub notes: Vec<String>,
}

/// What the analysis assumed about the true substructures.
#[derive(Debug, Clone, Serialize)]
pub struct TruthSummary {
    /// `G_ts` poles.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub transfer_poles: Vec<Complex64>,
    /// Rig delay τ (s).
    pub delay_s: f64,
    /// The specimen.
    pub specimen: crate::plant::LinearSpecimen,
    /// `ω_p` (rad/s).
    pub omega_p_rad_s: f64,
    /// `ζ_p`.
    pub zeta_p: f64,
    /// Numerical substructure poles `G_n`.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub numerical_poles: Vec<Complex64>,
    /// The linearisation.
    pub linearisation: Linearisation,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityReport {
    /// The description analysed.
    pub config: String,
    /// Sample time T (s).
    pub sample_time_s: f64,
    /// Padé order.
    pub pade_order: usize,
    /// The true substructures.
    pub truth: TruthSummary,
    /// `β`, `b`, `a` of the design (when designed).
    pub design: Option<DesignSummary>,
    /// The scheme the description runs (`hs`, `hs-compensated`, `lsc`, `nlsc`).
    pub configured_scheme: String,
    /// One entry per scheme.
    pub schemes: Vec<SchemeStability>,
}

/// The design parameters.
#[derive(Debug, Clone, Serialize)]
pub struct DesignSummary {
    /// `β` (1/s).
    #[serde(rename = "beta_per_s")]
    pub beta: f64,
    /// `b` (1/s).
    #[serde(rename = "b_per_s")]
    pub b: f64,
    /// `a` of the design's transfer-system model (1/s).
    #[serde(rename = "a_per_s")]
    pub a: f64,
}

impl SchemeStability {
    /// The headline (the loop `verdict_of` names) as a [`LoopVerdict`].
    pub fn verdict(&self) -> LoopVerdict {
        match (&self.sampled, self.verdict_of.as_str()) {
            (Some(x), "sampled") => LoopVerdict::sampled(x),
            _ => self.continuous.clone(),
        }
    }
}

impl StabilityReport {
    /// The entry of the scheme the description runs (`controller.scheme`; HS with its
    /// compensation where one is configured), if it was analysed.
    pub fn configured(&self) -> Option<&SchemeStability> {
        self.scheme(&self.configured_scheme)
    }

    /// The entry of a scheme by name.
    pub fn scheme(&self, name: &str) -> Option<&SchemeStability> {
        self.schemes.iter().find(|s| s.scheme == name)
    }
}

/// The schemes analysed by default: HS, HS with its compensation (if configured), LSC and NLSC in
/// the configured form.
pub fn default_schemes(cfg: &TestConfig) -> Vec<SchemeKind> {
    let mut v = vec![SchemeKind::Hs];
    let hs = &cfg.controller.hs;
    if hs.order > 0 || hs.inverse_actuator.is_some() {
        v.push(SchemeKind::HsCompensated);
    }
    v.push(SchemeKind::Lsc);
    v.push(SchemeKind::nlsc(cfg.controller.nlsc_form));
    v
}

/// Analyse every scheme of `cfg`.
pub fn analyse(cfg: &TestConfig, opts: &StabilityOptions) -> Result<StabilityReport> {
    if opts.pade_order == 0 || opts.pade_order > 20 {
        return Err(AnalysisError::option(
            "pade-order",
            format!("must be 1…20, got {}", opts.pade_order),
        ));
    }
    let truth = TrueSubstructures::new(cfg, &opts.linearisation)?;
    let kinds = opts.schemes.clone().unwrap_or_else(|| default_schemes(cfg));
    let design = if kinds.iter().any(|k| k.needs_design()) {
        Some(dss::simulation::design(cfg)?)
    } else {
        None
    };
    let schemes = kinds
        .iter()
        .map(|k| analyse_scheme(*k, cfg, &truth, design.as_ref(), opts))
        .collect::<Result<Vec<_>>>()?;
    Ok(StabilityReport {
        config: cfg.origin.clone(),
        sample_time_s: cfg.sample_time,
        pade_order: opts.pade_order,
        truth: TruthSummary {
            transfer_poles: truth.g_ts.poles().to_vec(),
            delay_s: truth.delay,
            specimen: truth.specimen,
            omega_p_rad_s: truth.specimen.omega(),
            zeta_p: truth.specimen.zeta(),
            numerical_poles: truth.g_n.poles().to_vec(),
            linearisation: truth.linearisation,
        },
        design: design.as_ref().map(|d| DesignSummary {
            beta: d.beta,
            b: d.b,
            a: d.a,
        }),
        configured_scheme: configured_kind(cfg).name().to_string(),
        schemes,
    })
}

/// The loop the description runs: its `controller.scheme`, HS with its compensation where one is
/// configured, NLSC in its configured form.
pub fn configured_kind(cfg: &TestConfig) -> SchemeKind {
    let hs = &cfg.controller.hs;
    match cfg.controller.scheme {
        Scheme::Hs if hs.order > 0 || hs.inverse_actuator.is_some() => SchemeKind::HsCompensated,
        Scheme::Hs => SchemeKind::Hs,
        Scheme::Lsc => SchemeKind::Lsc,
        Scheme::Nlsc => SchemeKind::nlsc(cfg.controller.nlsc_form),
    }
}

/// Near cancellations between the roots of `p₀` and `p₁` (relative separation below `tol`).
pub fn hidden_modes(lp: &DelayLoop, closed: &[Complex64], tol: f64) -> Vec<HiddenMode> {
    let mut used = vec![false; lp.p1.roots.len()];
    let mut out = Vec::new();
    for (p, pl) in lp.p0.roots.iter().zip(&lp.p0.labels) {
        if p.im < 0.0 {
            continue;
        }
        let scale = p.norm().max(1e-9);
        let best = lp
            .p1
            .roots
            .iter()
            .enumerate()
            .filter(|(j, z)| !used[*j] && z.im >= 0.0)
            .map(|(j, z)| (j, (z - p).norm() / scale))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((j, sep)) = best {
            if sep <= tol {
                used[j] = true;
                let cl = closed
                    .iter()
                    .filter(|c| c.im >= 0.0)
                    .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
                    .copied();
                out.push(HiddenMode {
                    pole: *p,
                    pole_of: pl.clone(),
                    zero: lp.p1.roots[j],
                    zero_of: lp.p1.labels[j].clone(),
                    separation: sep,
                    closed_loop_pole: cl,
                    stable: cl.is_some_and(|c| c.re < 0.0),
                });
            }
        }
    }
    out
}

/// The smallest delay in `[0, limit]` at which `unstable(τ)` holds, by a scan with `n` points and
/// bisection to `tol` (s) ([`margins::scan_changes`]); `None` if it never holds on the scan.
pub fn first_unstable_delay(
    lo: f64,
    limit: f64,
    n: usize,
    tol: f64,
    unstable: &mut dyn FnMut(f64) -> Result<bool>,
) -> Result<Option<f64>> {
    let mut first = None;
    margins::scan_changes(lo, limit, n, tol, unstable, &mut |t, now_unstable| {
        if now_unstable {
            first = Some(t);
        }
        !now_unstable
    })?;
    Ok(first)
}

fn analyse_scheme(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    design: Option<&Design>,
    opts: &StabilityOptions,
) -> Result<SchemeStability> {
    let hs = &cfg.controller.hs;
    let lp = DelayLoop::new(kind, truth, design, hs)?;
    let n = opts.pade_order;
    let exact = delay::analyse(&lp, n, &opts.search)?;
    let poles = pade::closed_loop_poles(&lp, lp.tau, n)?;
    let unstable_poles = count_unstable(&poles);
    let limit = opts.search.tau_limit(lp.tau);
    let pade_tau_cr = if opts.critical_delays {
        let hi = exact.tau_cr_s.map_or(limit, |t| {
            (2.0 * t).max(2.0 * lp.tau).clamp(1e-3, limit.max(2.0 * t))
        });
        first_unstable_delay(0.0, hi, 80, 1e-9, &mut |t| {
            Ok(count_unstable(&pade::closed_loop_poles(&lp, t, n)?) > 0)
        })?
    } else {
        None
    };
    let agrees = (unstable_poles == 0) == exact.stable
        && match (exact.tau_cr_s, pade_tau_cr) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-3 * a.max(1e-3) + 1e-8,
            (None, None) => true,
            _ => !opts.critical_delays,
        };
    let hidden = hidden_modes(&lp, &poles, 0.02);
    let mut notes = Vec::new();
    if let Some(f) = &lp.fir {
        notes.push(format!(
            "the HS extrapolator is a sampled-data element (FIR over {} samples): its delays are exact in \
             the frequency domain up to the Nyquist frequency {:.0} rad/s and Padé-approximated for the \
             poles; the sampled loop is the authoritative result",
            f.weights.len(),
            std::f64::consts::PI / f.ts
        ));
    }
    if exact.high_frequency_gain > 0.0 && lp.l0.relative_degree() == 0 {
        let hf = exact.high_frequency_gain;
        let re = hf.ln() / lp.tau.max(f64::MIN_POSITIVE);
        notes.push(if hf < 1.0 {
            format!(
                "neutral loop (direct feed-through, |L(∞)| = {hf:.4} < 1): the delay's infinitely many \
                 roots stay near Re s = ln|L(∞)|/τ = {re:.0} 1/s"
            )
        } else {
            format!(
                "neutral loop with |L(∞)| = {hf:.4} ≥ 1: the delay's infinitely many roots approach \
                 Re s = ln|L(∞)|/τ = {re:+.0} 1/s, unstable for every delay; a Padé approximant shows \
                 this only once the delay is long enough for its high-frequency roots"
            )
        });
    }
    for h in &hidden {
        notes.push(format!(
            "{}: pole {} is {} by a loop zero {} (a factor from: {}); closed-loop pole {} ({})",
            h.pole_of,
            fmt_c(h.pole),
            if h.separation == 0.0 {
                "cancelled exactly".to_string()
            } else {
                format!("nearly cancelled ({:.2} %)", 100.0 * h.separation)
            },
            fmt_c(h.zero),
            h.zero_of,
            h.closed_loop_pole.map_or("—".to_string(), fmt_c),
            if h.stable {
                "a stable hidden mode: the error loop hardly sees it, it decays on its own"
            } else {
                "NOT stable"
            }
        ));
    }
    let tau_cr_approx = (kind.scheme() == Scheme::Hs).then(|| {
        let s = truth.specimen;
        2.0 * s.zeta() / s.omega()
    });
    // The situation 2ζ_p/ω_p describes: plain HS with the transfer system a pure delay.
    let tau_cr_pure = if kind == SchemeKind::Hs {
        let mut pure = truth.clone();
        pure.g_ts = Zpk::constant(1.0, Continuous)?;
        let lp_pure = DelayLoop::new(kind, &pure, design, hs)?;
        delay::analyse(&lp_pure, n, &opts.search)?.tau_cr_s
    } else {
        None
    };
    let sampled = if opts.sampled {
        Some(sampled_summary(
            kind,
            cfg,
            truth,
            design,
            sampled_limit(&exact, lp.tau, cfg.sample_time, limit),
        )?)
    } else {
        None
    };
    if let Some(s) = &sampled {
        if !s.on_unit_circle.is_empty() && s.bounded {
            notes.push(format!(
                "the sampled loop has {} eigenvalue(s) on the unit circle ({}): bounded but not decaying",
                s.on_unit_circle.len(),
                s.on_unit_circle
                    .iter()
                    .map(|z| fmt_c(*z))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let hidden_on: Vec<String> = s
            .hidden_modes_z
            .iter()
            .zip(sampled::judged_moduli(&s.hidden_modes_z))
            .filter(|(_, m)| (m - 1.0).abs() <= sampled::UNIT_CIRCLE_TOL)
            .map(|(z, _)| fmt_c(*z))
            .collect();
        if !hidden_on.is_empty() {
            notes.push(format!(
                "{} of the sampled loop's modes on the unit circle ({}) are hidden: the command into \
                 the rig does not reach them or the controller's command does not see them, so no \
                 loop gain or delay moves them; the margins are those of the modes the loop moves \
                 (spectral radius {:.9})",
                hidden_on.len(),
                hidden_on.join(", "),
                s.loop_spectral_radius
            ));
        }
    }
    let continuous = LoopVerdict::continuous(&exact, limit);
    let (verdict_of, head) = match &sampled {
        Some(x) => ("sampled", LoopVerdict::sampled(x)),
        None => ("continuous", continuous.clone()),
    };
    if let Some(x) = &sampled {
        if x.bounded != exact.stable {
            notes.push(format!(
                "the sampled loop (as it runs at T = {} ms) is {} at τ = {:.3} ms while the continuous \
                 idealisation is {}: the verdict is the sampled loop's ({}, continuous {})",
                1e3 * cfg.sample_time,
                if x.bounded { "stable" } else { "UNSTABLE" },
                1e3 * lp.tau,
                if exact.stable { "stable" } else { "unstable" },
                head.tau_cr_text(),
                continuous.tau_cr_text()
            ));
        }
    }
    Ok(SchemeStability {
        scheme: kind.name().to_string(),
        form: match kind {
            SchemeKind::NlscReduced => Some("reduced".to_string()),
            SchemeKind::NlscBlock => Some("block".to_string()),
            _ => None,
        },
        verdict_of: verdict_of.to_string(),
        stable: head.stable,
        tau_cr_s: head.tau_cr_s,
        unstable_at_every_delay: head.unstable_at_every_delay,
        stable_at_every_delay: head.stable_at_every_delay,
        tau_limit_s: head.tau_limit_s,
        tau_cr_approx_s: tau_cr_approx,
        tau_cr_pure_delay_s: tau_cr_pure,
        poles,
        gain_margin: head.gain_margin,
        gain_margin_db: head.gain_margin_db,
        gain_margin_lower: head.gain_margin_lower,
        gain_margin_lower_db: head.gain_margin_lower_db,
        phase_margin_deg: head.phase_margin_deg,
        delay_margin_s: head.delay_margin_s,
        continuous,
        pade: PadeSummary {
            order: n,
            stable: unstable_poles == 0,
            unstable_poles,
            tau_cr_s: pade_tau_cr,
            agrees,
        },
        exact,
        hidden_modes: hidden,
        outside_loop: lp.outside.clone(),
        sampled,
        notes,
    })
}

/// How far the sampled loop's delays are searched: to twice the larger of the configured delay and
/// the continuous loop's last stability boundary below `limit` (the continuous analysis counts the
/// roots exactly at every delay, and the sampled boundaries lie within about a sample of the
/// continuous ones), at least ten samples beyond the configured delay, at most `limit`; to
/// `limit` where the continuous loop is stable up to it; beyond it where the continuous loop's
/// critical delay is (a slow loop).
fn sampled_limit(exact: &DelayAnalysis, tau: f64, ts: f64, limit: f64) -> f64 {
    let iv = &exact.stable_intervals_s;
    if let Some(t) = exact.tau_cr_s.filter(|t| *t > limit) {
        return 1.5 * t;
    }
    if iv.last().is_some_and(|(_, b)| b.is_none()) {
        return limit;
    }
    let last = iv
        .iter()
        .flat_map(|(a, b)| [Some(*a), *b])
        .flatten()
        .filter(|t| *t <= limit)
        .fold(0.0_f64, f64::max);
    (2.0 * last.max(tau)).max(tau + 10.0 * ts).min(limit)
}

/// Scan steps of the sampled loop's delay search.
const SAMPLED_DELAY_STEPS: usize = 200;
/// Bisection tolerance of the sampled loop's critical delays (s): far below what the spectral
/// radius (to 1e-9) resolves for these loops, so the result is the crossing itself.
const SAMPLED_DELAY_TOL: f64 = 1e-10;

fn sampled_summary(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    design: Option<&Design>,
    limit: f64,
) -> Result<SampledSummary> {
    let hs = &cfg.controller.hs;
    let sl = SampledLoop::new(kind, truth, design, hs, &cfg.integrator)?;
    let pz = sl.poles_z()?;
    let rho = sampled::spectral_radius(&pz);
    let modes = sampled::LoopModes::of(&sl.open)?;
    let on = modes.on_unit_circle()?;
    let (stable, bounded, loop_rho) = modes.verdict()?;
    let ts = cfg.sample_time;
    let tau_min = truth.interpolation.delay(ts);
    let scan = margins::delay_intervals_par(
        tau_min,
        limit,
        SAMPLED_DELAY_STEPS,
        SAMPLED_DELAY_TOL,
        &|t| {
            let l = SampledLoop::with_delay(kind, truth, design, hs, &cfg.integrator, t)?;
            sampled::LoopModes::of(&l.open)?.grows(1.0)
        },
    )?;
    let crossovers = margins::phase_crossovers(&sl.open)?;
    Ok(SampledSummary {
        stable,
        bounded,
        spectral_radius: rho,
        loop_spectral_radius: loop_rho,
        hidden_modes_z: modes.hidden.clone(),
        poles_s: pz.iter().map(|z| z_to_s(*z, ts)).collect(),
        poles_z: pz,
        on_unit_circle: on,
        tau_cr_s: scan.tau_cr(),
        unstable_at_every_delay: scan.unstable_everywhere(),
        stable_at_every_delay: scan.stable_everywhere(),
        stable_intervals_s: scan.intervals.clone(),
        tau_min_s: tau_min,
        tau_limit_s: scan.limit,
        delay_margin_s: if bounded {
            scan.margin_at(truth.delay)
        } else {
            None
        },
        gain_margin: modes.gain_margin()?,
        gain_margin_lower: modes.gain_margin_lower()?,
        phase_margin_deg: margins::phase_margin(&crossovers),
        crossovers,
        states: sl.layout,
    })
}

/// Delay intervals in ms, `open` for an unbounded end.
fn intervals_ms(iv: &[(f64, Option<f64>)], open: &str) -> String {
    iv.iter()
        .map(|(a, b)| {
            format!(
                "[{:.3}, {}]",
                1e3 * a,
                b.map_or(open.to_string(), |b| format!("{:.3}", 1e3 * b))
            )
        })
        .collect::<Vec<_>>()
        .join(" ∪ ")
}

/// `a ± bj` with four significant digits.
pub fn fmt_c(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{:.4}", z.re)
    } else {
        format!("{:.4} ± {:.4}j", z.re, z.im.abs())
    }
}

/// The report as text for the terminal.
pub fn report_text(r: &StabilityReport, all_poles: bool) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let t = &r.truth;
    let _ = writeln!(
        s,
        "Stability of {} (T = {} s, Padé order {})",
        r.config, r.sample_time_s, r.pade_order
    );
    let _ = writeln!(
        s,
        "true substructures: transfer-system poles {}, delay τ = {:.3} ms; specimen m_p = {} kg, \
         c_p = {} N·s/m, k_p = {} N/m (ω_p = {:.3} rad/s, ζ_p = {:.4}); numerical poles {}{}",
        t.transfer_poles
            .iter()
            .filter(|p| p.im >= 0.0)
            .map(|p| fmt_c(*p))
            .collect::<Vec<_>>()
            .join(", "),
        1e3 * t.delay_s,
        t.specimen.mass,
        t.specimen.damping,
        t.specimen.stiffness,
        t.omega_p_rad_s,
        t.zeta_p,
        t.numerical_poles
            .iter()
            .filter(|p| p.im >= 0.0)
            .map(|p| fmt_c(*p))
            .collect::<Vec<_>>()
            .join(", "),
        if t.linearisation != Linearisation::default() {
            format!(
                " (stiffness × {} numerical, × {} specimen)",
                t.linearisation.numerical_stiffness, t.linearisation.specimen_stiffness
            )
        } else {
            String::new()
        }
    );
    if let Some(d) = &r.design {
        let _ = writeln!(
            s,
            "design: β = {} 1/s, b = {} 1/s, a = {} 1/s",
            d.beta, d.b, d.a
        );
    }
    let ms = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{:.3}", 1e3 * x));
    let sampled_head = r.schemes.iter().any(|sc| sc.verdict_of == "sampled");
    let _ = writeln!(
        s,
        "\n{}",
        if sampled_head {
            format!(
                "Verdict, τ_cr and margins of the sampled loop (the loop that runs, at T = {} ms); \
                 the continuous idealisation beside it.",
                1e3 * r.sample_time_s
            )
        } else {
            "Verdict, τ_cr and margins of the CONTINUOUS loop: the sampled loop was not analysed \
             (--no-sampled), and it is the one that runs."
                .to_string()
        }
    );
    // τ_cr in a table cell: the value, `every τ` (unstable at every delay), `> limit`.
    let tau_cell = |v: &LoopVerdict| match v.tau_cr_s {
        Some(t) => format!("{:.3}", 1e3 * t),
        None if v.unstable_at_every_delay => "every τ".to_string(),
        None if v.stable_at_every_delay => format!("> {:.0}", 1e3 * v.tau_limit_s),
        None => "τ_min".to_string(),
    };
    let yes = |b: bool| if b { "yes" } else { "NO" };
    let pm = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1}"));
    let gm = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
    // A conditionally stable loop: both gain margins, the lower first.
    let gm2 = |low: Option<f64>, up: Option<f64>| match low {
        Some(l) => format!("{l:.2}/{}", gm(up)),
        None => gm(up),
    };
    let _ = writeln!(
        s,
        "\n{:<15} {:<8} {:>10} {:>7} {:>13} {:>8}  | {:<10} {:>10} {:>7} {:>13} {:>8} {:>10}",
        "scheme",
        "stable",
        "τ_cr (ms)",
        "PM (°)",
        "GM (dB)",
        "DM (ms)",
        "continuous",
        "τ_cr (ms)",
        "PM (°)",
        "GM (dB)",
        "DM (ms)",
        "Padé τ_cr"
    );
    for sc in &r.schemes {
        let name = match &sc.form {
            Some(f) => format!("{} ({f})", sc.scheme),
            None => sc.scheme.clone(),
        };
        let marginal = sc.sampled.as_ref().is_some_and(|x| x.bounded && !x.stable);
        let c = &sc.continuous;
        let head = &sc.verdict();
        let _ = writeln!(
            s,
            "{:<15} {:<8} {:>10} {:>7} {:>13} {:>8}  | {:<10} {:>10} {:>7} {:>13} {:>8} {:>10}",
            name,
            if marginal { "marginal" } else { yes(sc.stable) },
            tau_cell(head),
            pm(sc.phase_margin_deg),
            gm2(sc.gain_margin_lower_db, sc.gain_margin_db),
            ms(sc.delay_margin_s),
            if sc.verdict_of == "sampled" {
                yes(c.stable)
            } else {
                "(headline)"
            },
            tau_cell(c),
            pm(c.phase_margin_deg),
            gm2(c.gain_margin_lower_db, c.gain_margin_db),
            ms(c.delay_margin_s),
            match sc.pade.tau_cr_s {
                Some(0.0) => "at τ = 0".to_string(),
                t => ms(t),
            },
        );
    }
    if let Some(sc) = r.configured() {
        let v = sc.verdict();
        let _ = writeln!(
            s,
            "\nThe description runs {}: {} at τ = {:.3} ms ({} loop: {}; continuous: {}).",
            sc.scheme,
            if sc.stable { "stable" } else { "UNSTABLE" },
            1e3 * r.truth.delay_s,
            sc.verdict_of,
            v.tau_cr_text(),
            sc.continuous.tau_cr_text()
        );
    }
    for sc in &r.schemes {
        let _ = writeln!(s, "\n{}:", sc.scheme);
        let shown: Vec<String> = sc
            .poles
            .iter()
            .filter(|p| p.im >= 0.0)
            .take(if all_poles { usize::MAX } else { 4 })
            .map(|p| fmt_c(*p))
            .collect();
        let _ = writeln!(
            s,
            "  dominant closed-loop poles (Padé): {}",
            shown.join(", ")
        );
        if let (Some(a), Some(p)) = (sc.tau_cr_approx_s, sc.tau_cr_pure_delay_s) {
            let _ = writeln!(
                s,
                "  τ_cr with a pure delay only: {:.3} ms (the approximation 2ζ_p/ω_p = {:.3} ms)",
                1e3 * p,
                1e3 * a
            );
        }
        if let Some(x) = &sc.sampled {
            let shown: Vec<String> = x
                .poles_s
                .iter()
                .filter(|p| p.im >= 0.0)
                .take(if all_poles { usize::MAX } else { 4 })
                .map(|p| fmt_c(*p))
                .collect();
            let _ = writeln!(
                s,
                "  sampled: spectral radius {:.9}, dominant poles as ln(z)/T: {}",
                x.spectral_radius,
                shown.join(", ")
            );
            let v = LoopVerdict::sampled(x);
            let _ = writeln!(
                s,
                "  sampled loop: {}{}",
                v.tau_cr_text(),
                if x.stable_intervals_s.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; stable for delays (ms): {}",
                        intervals_ms(&x.stable_intervals_s, "limit")
                    )
                }
            );
            if let Some(low) = x.gain_margin_lower {
                let _ = writeln!(
                    s,
                    "  conditionally stable: the sampled loop grows if the gain on the command \
                     falls below ×{low:.3} ({:.2} dB), e.g. a softer specimen or a weaker \
                     servo-valve than modelled (GM (dB) in the table: lower/upper)",
                    20.0 * low.log10()
                );
            }
        }
        let _ = writeln!(s, "  continuous loop: {}", sc.continuous.tau_cr_text());
        if !sc.exact.stable_intervals_s.is_empty() {
            let _ = writeln!(
                s,
                "  continuous loop stable for delays (ms): {}",
                intervals_ms(&sc.exact.stable_intervals_s, "∞")
            );
        } else {
            let _ = writeln!(
                s,
                "  continuous loop stable for no delay up to the search limit"
            );
        }
        if !sc.pade.agrees {
            let _ = writeln!(
                s,
                "  WARNING: the Padé approximation (order {}) does not agree with the exact-delay result",
                sc.pade.order
            );
        }
        for n in &sc.notes {
            let _ = writeln!(s, "  note: {n}");
        }
    }
    s
}
