//! `dss analyze stability`: every scheme's closed loop, its poles, critical delay and margins.
//!
//! For each scheme the loop is built from the true substructures ([`TrueSubstructures`]) and the
//! controller designed from the description's estimates ([`crate::loops::DelayLoop`]), then analysed three
//! ways that must agree where they overlap:
//!
//! 1. **exact delay** ([`delay`]): gain crossovers of the delay-free loop, the critical delays at
//!    which roots reach the imaginary axis, the count of unstable roots for every delay — stability
//!    at the configured delay, `τ_cr`, the delay margin, gain and phase margins;
//! 2. **Padé** ([`pade`]): the closed-loop poles with the delay replaced by its `[n/n]` Padé
//!    approximant (the verdict and the Padé `τ_cr`, by bisection, are compared with 1);
//! 3. **sampled** ([`sampled`]): the z-domain poles of the loop as it runs at T, and the sampled
//!    critical delay.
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
use crate::sampled::{self, SampledLoop, UNIT_CIRCLE_TOL, z_to_s};

/// Options of the stability analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityOptions {
    /// Order `n` of the `[n/n]` Padé approximant for the closed-loop poles.
    pub pade_order: usize,
    /// Linearisation of the true substructures.
    pub linearisation: Linearisation,
    /// Analyse the sampled loop.
    pub sampled: bool,
    /// Search the critical delays of the Padé and sampled loops (a few ms each).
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
    /// No eigenvalue outside the unit circle (eigenvalues on it are bounded, not decaying).
    pub bounded: bool,
    /// The largest `|z|`.
    pub spectral_radius: f64,
    /// z-domain poles, largest modulus first.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles_z: Vec<Complex64>,
    /// `s = ln(z)/T` of the same poles.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles_s: Vec<Complex64>,
    /// Eigenvalues on the unit circle (within 1e-9).
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub on_unit_circle: Vec<Complex64>,
    /// The smallest rig delay at which the sampled loop grows (s); the rig's smallest delay if
    /// it grows there; `None` if not searched or bounded up to the search limit.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// The smallest delay the rig's interpolation allows (s).
    pub tau_min_s: f64,
    /// State sizes: rig, command history, integrator, controller.
    pub states: [usize; 4],
}

/// One scheme's analysis.
#[derive(Debug, Clone, Serialize)]
pub struct SchemeStability {
    /// `hs`, `hs-compensated`, `lsc` or `nlsc`.
    pub scheme: String,
    /// The NLSC form (`reduced`, `block`).
    pub form: Option<String>,
    /// Stable at the configured delay (exact delay, continuous loop).
    pub stable: bool,
    /// The critical delay: the smallest delay at which the loop is unstable (0: unstable without
    /// delay; `null`: stable for every delay up to the search limit) (s).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// HS: the approximation `2ζ_p/ω_p` (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_cr_approx_s: Option<f64>,
    /// HS: the exact `τ_cr` with the transfer system replaced by a pure delay (s).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "crate::ser::opt_finite"
    )]
    pub tau_cr_pure_delay_s: Option<f64>,
    /// Closed-loop poles at the configured delay (Padé), dominant first, `[re, im]`.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub poles: Vec<Complex64>,
    /// Gain margin (factor; `null` without a phase crossover above 1).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin: Option<f64>,
    /// The same in dB.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_db: Option<f64>,
    /// Phase margin (degrees).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub phase_margin_deg: Option<f64>,
    /// Delay margin at the configured delay (s).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub delay_margin_s: Option<f64>,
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

impl StabilityReport {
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
        schemes,
    })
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
/// bisection to `tol` (s); `None` if it never holds on the scan.
pub fn first_unstable_delay(
    lo: f64,
    limit: f64,
    n: usize,
    tol: f64,
    unstable: &mut dyn FnMut(f64) -> Result<bool>,
) -> Result<Option<f64>> {
    if unstable(lo)? {
        return Ok(Some(lo));
    }
    let mut prev = lo;
    for i in 1..=n {
        let t = lo + (limit - lo) * i as f64 / n as f64;
        if unstable(t)? {
            let (mut a, mut b) = (prev, t);
            while b - a > tol {
                let m = 0.5 * (a + b);
                if unstable(m)? {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Ok(Some(0.5 * (a + b)));
        }
        prev = t;
    }
    Ok(None)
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
        Some(sampled_summary(kind, cfg, truth, design, opts, limit)?)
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
    }
    let gm_db = exact.gain_margin.map(|g| 20.0 * g.log10());
    Ok(SchemeStability {
        scheme: kind.name().to_string(),
        form: match kind {
            SchemeKind::NlscReduced => Some("reduced".to_string()),
            SchemeKind::NlscBlock => Some("block".to_string()),
            _ => None,
        },
        stable: exact.stable,
        tau_cr_s: exact.tau_cr_s,
        tau_cr_approx_s: tau_cr_approx,
        tau_cr_pure_delay_s: tau_cr_pure,
        poles,
        gain_margin: exact.gain_margin,
        gain_margin_db: gm_db,
        phase_margin_deg: exact.phase_margin_deg,
        delay_margin_s: exact.delay_margin_s,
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

fn sampled_summary(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    design: Option<&Design>,
    opts: &StabilityOptions,
    limit: f64,
) -> Result<SampledSummary> {
    let hs = &cfg.controller.hs;
    let sl = SampledLoop::new(kind, truth, design, hs, &cfg.integrator)?;
    let pz = sl.poles_z()?;
    let rho = sampled::spectral_radius(&pz);
    let on: Vec<Complex64> = pz
        .iter()
        .filter(|z| (z.norm() - 1.0).abs() <= UNIT_CIRCLE_TOL)
        .copied()
        .collect();
    let ts = cfg.sample_time;
    let tau_min = truth.interpolation.delay(ts);
    let tau_cr = if opts.critical_delays {
        first_unstable_delay(tau_min, limit, 200, 1e-8, &mut |t| {
            let l = SampledLoop::with_delay(kind, truth, design, hs, &cfg.integrator, t)?;
            Ok(sampled::spectral_radius(&l.poles_z()?) > 1.0 + UNIT_CIRCLE_TOL)
        })?
    } else {
        None
    };
    Ok(SampledSummary {
        stable: rho < 1.0 - UNIT_CIRCLE_TOL,
        bounded: rho <= 1.0 + UNIT_CIRCLE_TOL,
        spectral_radius: rho,
        poles_s: pz.iter().map(|z| z_to_s(*z, ts)).collect(),
        poles_z: pz,
        on_unit_circle: on,
        tau_cr_s: tau_cr,
        tau_min_s: tau_min,
        states: sl.layout,
    })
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
    let _ = writeln!(
        s,
        "\n{:<15} {:<8} {:>10} {:>9} {:>9} {:>9} {:>10}  {:<8} {:>10}",
        "scheme",
        "stable",
        "τ_cr (ms)",
        "PM (°)",
        "GM (dB)",
        "DM (ms)",
        "Padé τ_cr",
        "sampled",
        "τ_cr,s (ms)"
    );
    for sc in &r.schemes {
        let name = match &sc.form {
            Some(f) => format!("{} ({f})", sc.scheme),
            None => sc.scheme.clone(),
        };
        let sampled = sc.sampled.as_ref();
        let _ = writeln!(
            s,
            "{:<15} {:<8} {:>10} {:>9} {:>9} {:>9} {:>10}  {:<8} {:>10}",
            name,
            if sc.stable { "yes" } else { "NO" },
            ms(sc.tau_cr_s),
            sc.phase_margin_deg
                .map_or("—".to_string(), |v| format!("{v:.1}")),
            sc.gain_margin_db
                .map_or("—".to_string(), |v| format!("{v:.2}")),
            ms(sc.delay_margin_s),
            ms(sc.pade.tau_cr_s),
            sampled.map_or("—", |x| if x.stable {
                "yes"
            } else if x.bounded {
                "marginal"
            } else {
                "NO"
            }),
            ms(sampled.and_then(|x| x.tau_cr_s)),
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
        }
        if !sc.exact.stable_intervals_s.is_empty() {
            let iv: Vec<String> = sc
                .exact
                .stable_intervals_s
                .iter()
                .map(|(a, b)| {
                    format!(
                        "[{:.3}, {}]",
                        1e3 * a,
                        b.map_or("∞".to_string(), |b| format!("{:.3}", 1e3 * b))
                    )
                })
                .collect();
            let _ = writeln!(s, "  stable for delays (ms): {}", iv.join(" ∪ "));
        } else {
            let _ = writeln!(s, "  stable for no delay up to the search limit");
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
