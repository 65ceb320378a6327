//! Least-squares fits of the transfer system and the specimen to the measured frequency responses.
//!
//! **Transfer system.** The model is the *sampled* response of `K·a/(s+a)·e^{−sτ}` (optionally
//! times a servo-valve stage `ω_v²/(s² + 2ζ_vω_v s + ω_v²)`) to commands held over a sample and
//! interpolated as the rig does ([`crate::sampled::rig`]): `τ` is the delay after the hold, as the
//! rig defines it. Fitting a continuous `a/(s+a)e^{−sτ}` to `u[k] → x_p[k]` without the hold would
//! find `τ + T/2`. The parameters `(ln K, ln a, τ[, ln ω_v, ln ζ_v])` minimise
//! `Σ_k w_k |H1_k − H(e^{jω_kT})|²` over the band with the weights `w_k = 1/var(H1_k)`,
//! `var(H1) = |H1|²(1 − γ²)/(2 n_d γ²)` (Bendat & Piersol), by Levenberg–Marquardt with a
//! finite-difference Jacobian, started from the low-frequency group delay and the −3 dB point.
//!
//! **Specimen.** Its FRF `G_p(jω) = k_p − m_p ω² + j c_p ω` is linear in the parameters: the real
//! part gives `k_p` and `m_p`, the imaginary part `c_p`, each by weighted linear least squares with
//! `w = 1/var(G_p)` from the coherences of the two cross-spectra. The damping is small (ζ_p ≈ 4 %):
//! `Im G_p` is a few per cent of `|G_p|` away from the resonance and dominates near it, where
//! `|G_p|` has its notch and the weights are largest.
//!
//! **Uncertainty.** Delete-one-block jackknife over the Welch segments: the segments are split into
//! `B` consecutive blocks, the fit repeated without each block, and the standard error is
//! `√((B−1)/B · Σ(θ_b − θ̄)²)` — no assumption on the correlation of neighbouring bins.
//!
//! # Reference
//! Marquardt, D. W. (1963), *An algorithm for least-squares estimation of nonlinear parameters*,
//! J. SIAM 11(2), 431–441; Pintelon, R., Schoukens, J. (2012), *System Identification: A Frequency
//! Domain Approach*, 2nd ed., Wiley-IEEE Press, ch. 7–9; Efron, B., Stein, C. (1981), *The jackknife
//! estimate of variance*, Ann. Stat. 9(3), 586–596; Bendat, J. S., Piersol, A. G. (2010), *Random
//! Data*, 4th ed., Wiley, §9.2.

use dss_rig::{FirstOrderSpec, Interpolation, ServoValveSpec, TransferSpec};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use super::welch::{Spectra, Welch};
use crate::error::{AnalysisError, Result};
use crate::plant::{LinearSpecimen, RigPlant};
use crate::sampled::rig::RigDiscrete;

/// The transfer-system model's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransferParams {
    /// Static gain K.
    pub gain: f64,
    /// `a` (1/s).
    pub a: f64,
    /// `τ`, the delay after the hold (s).
    pub tau: f64,
    /// Servo-valve natural frequency (Hz), if fitted.
    pub valve_hz: Option<f64>,
    /// Servo-valve damping ratio, if fitted.
    pub valve_zeta: Option<f64>,
}

/// The sampled frequency response of the transfer-system model at `freq_hz`.
pub fn transfer_frf(
    p: &TransferParams,
    ts: f64,
    interp: Interpolation,
    freq_hz: &[f64],
) -> Result<Vec<Complex64>> {
    let valve = match (p.valve_hz, p.valve_zeta) {
        (Some(f), Some(z)) => Some(ServoValveSpec {
            frequency: f,
            damping: z,
        }),
        _ => None,
    };
    let plant = RigPlant::new(
        &TransferSpec::FirstOrder(FirstOrderSpec {
            a: p.a,
            servo_valve: valve,
        }),
        LinearSpecimen {
            mass: 1.0,
            damping: 0.0,
            stiffness: 0.0,
        },
    )?;
    let own = interp.delay(ts);
    let rig = RigDiscrete::new(&plant, ts, p.tau.max(own), interp)?;
    let out = freq_hz
        .iter()
        .map(|&f| {
            let z = Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * f * ts);
            let h = rig.transfer(z);
            p.gain * h
        })
        .collect();
    Ok(out)
}

/// Iterations over which [`levenberg_marquardt`] measures its progress.
const STALL_WINDOW: usize = 10;
/// The relative decrease of the cost over `STALL_WINDOW` iterations below which
/// [`levenberg_marquardt`] stops: near a minimum the cost is quadratic, so the parameters are then
/// within about √(10⁻⁸) = 10⁻⁴ of their (noise-limited) optimum in units of their spread.
const STALL_TOLERANCE: f64 = 1e-8;

/// Levenberg–Marquardt on residuals `r(θ)` with a central-difference Jacobian (one-sided where
/// `r` errs, at a bound). Stops on a relative step below 10⁻¹², on no progress over
/// `STALL_WINDOW` iterations, or after `max_iter`. Returns θ and the final cost `Σ r²`.
pub fn levenberg_marquardt(
    theta0: &[f64],
    residuals: &dyn Fn(&[f64]) -> Result<Vec<f64>>,
    max_iter: usize,
) -> Result<(Vec<f64>, f64)> {
    let mut theta = theta0.to_vec();
    let np = theta.len();
    let mut r = residuals(&theta)?;
    let mut cost: f64 = r.iter().map(|v| v * v).sum();
    if !cost.is_finite() {
        return Err(AnalysisError::Numerical(
            "the fit's starting point gives a non-finite residual".to_string(),
        ));
    }
    let mut lambda = 1e-3;
    let mut history = Vec::with_capacity(max_iter);
    for _ in 0..max_iter {
        // Stalled: less than STALL_TOLERANCE of relative progress over the last STALL_WINDOW
        // iterations (a fit creeping along a valley of data that do not determine it).
        history.push(cost);
        if history.len() > STALL_WINDOW
            && history[history.len() - 1 - STALL_WINDOW] - cost <= STALL_TOLERANCE * cost
        {
            break;
        }
        let m = r.len();
        let mut jac = DMatrix::zeros(m, np);
        for j in 0..np {
            let h = 1e-6 * theta[j].abs().max(1e-3);
            let mut tp = theta.clone();
            tp[j] += h;
            let mut tm = theta.clone();
            tm[j] -= h;
            // At a bound of the parameters (where `residuals` errs) a one-sided difference.
            let (rp, rm, span) = match (residuals(&tp), residuals(&tm)) {
                (Ok(rp), Ok(rm)) => (rp, rm, 2.0 * h),
                (Ok(rp), Err(_)) => (rp, r.clone(), h),
                (Err(_), Ok(rm)) => (r.clone(), rm, h),
                (Err(e), Err(_)) => return Err(e),
            };
            for i in 0..m {
                jac[(i, j)] = (rp[i] - rm[i]) / span;
            }
        }
        let rv = DVector::from_column_slice(&r);
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &rv;
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for i in 0..np {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-30);
            }
            let Some(step) = a.lu().solve(&(-&jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = theta.iter().zip(step.iter()).map(|(t, s)| t + s).collect();
            let rt = match residuals(&trial) {
                Ok(v) => v,
                Err(_) => {
                    lambda *= 10.0;
                    continue;
                }
            };
            let ct: f64 = rt.iter().map(|v| v * v).sum();
            if ct.is_finite() && ct < cost {
                let rel = (cost - ct) / cost.max(f64::MIN_POSITIVE);
                theta = trial;
                r = rt;
                cost = ct;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if rel < 1e-12 {
                    return Ok((theta, cost));
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Ok((theta, cost))
}

/// Options of the transfer-system fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferFitOptions {
    /// Band (Hz).
    pub band: (f64, f64),
    /// Fit a servo-valve stage too.
    pub servo_valve: bool,
    /// The command interpolation of the model.
    pub interpolation: Interpolation,
}

/// Weight of a bin: `1/var(H)` with `var(H) = |H|²(1 − γ²)/(2 n_d γ²)`.
fn weight(h: Complex64, coh: f64, nd: usize) -> f64 {
    let g = coh.clamp(1e-6, 1.0 - 1e-12);
    let var = h.norm_sqr().max(f64::MIN_POSITIVE) * (1.0 - g) / (2.0 * nd as f64 * g);
    1.0 / var
}

/// The region the transfer-system fit searches: outside it the model's response is a pure gain, a
/// pure integrator or a delay longer than the data can show, and each evaluation of a long delay
/// costs more (the sampled model's depth is τ/T). Without these bounds a fit on a band the data
/// do not support wandered off (`a` → 10¹⁸ 1/s) for minutes at full CPU. The bounds are wider
/// than what [`super::checks`] accepts, so that a fit that ends on one is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitBounds {
    /// `a` (1/s): `[lo, hi]`.
    pub a: (f64, f64),
    /// Static gain: `[lo, hi]`.
    pub gain: (f64, f64),
    /// Longest `τ` (s).
    pub tau_max: f64,
    /// Highest servo-valve frequency (Hz).
    pub valve_hz_max: f64,
}

/// Decades beyond the band that `a`'s corner may reach during the fit.
const FIT_DECADES: f64 = 3.0;
/// The longest delay the fit considers (s): no hydraulic rig of a real-time test is this slow.
pub const TAU_MAX_S: f64 = 0.5;

impl FitBounds {
    /// The bounds for a fit over `band` (Hz) of a record sampled at `ts` (s).
    pub fn new(band: (f64, f64), ts: f64) -> FitBounds {
        let span = 10f64.powf(FIT_DECADES);
        let two_pi = 2.0 * std::f64::consts::PI;
        FitBounds {
            a: (two_pi * band.0.max(1e-3) / span, two_pi * band.1 * span),
            gain: (1e-6, 1e6),
            tau_max: TAU_MAX_S,
            valve_hz_max: 10.0 * 0.5 / ts,
        }
    }

    fn contains(&self, p: &TransferParams) -> bool {
        let within = |v: f64, (lo, hi): (f64, f64)| v >= lo && v <= hi;
        within(p.a, self.a)
            && within(p.gain, self.gain)
            && within(p.tau, (0.0, self.tau_max))
            && p.valve_hz
                .is_none_or(|f| within(f, (1e-3, self.valve_hz_max)))
            && p.valve_zeta.is_none_or(|z| within(z, (1e-3, 10.0)))
    }

    fn clamp(&self, theta: &mut [f64]) {
        theta[0] = theta[0].clamp(self.gain.0.ln(), self.gain.1.ln());
        theta[1] = theta[1].clamp(self.a.0.ln(), self.a.1.ln());
        theta[2] = theta[2].clamp(0.0, 1e3 * self.tau_max);
        if theta.len() == 5 {
            theta[3] = theta[3].clamp(1e-3f64.ln(), self.valve_hz_max.ln());
            theta[4] = theta[4].clamp(1e-3f64.ln(), 10f64.ln());
        }
    }
}

fn unpack(theta: &[f64], valve: bool) -> TransferParams {
    TransferParams {
        gain: theta[0].exp(),
        a: theta[1].exp(),
        tau: theta[2] * 1e-3,
        valve_hz: valve.then(|| theta[3].exp()),
        valve_zeta: valve.then(|| theta[4].exp()),
    }
}

/// The fit of one average: `(params, weighted residual cost, bins used)`.
pub fn fit_transfer_spectra(
    sp: &Spectra,
    freq_hz: &[f64],
    bins: &[usize],
    nd: usize,
    ts: f64,
    opts: &TransferFitOptions,
    start: Option<&TransferParams>,
) -> Result<(TransferParams, f64)> {
    if bins.len() < 4 {
        return Err(AnalysisError::option(
            "band-transfer",
            format!("contains only {} frequency bins (needs ≥ 4)", bins.len()),
        ));
    }
    let f: Vec<f64> = bins.iter().map(|&k| freq_hz[k]).collect();
    let h: Vec<Complex64> = bins.iter().map(|&k| sp.h_ux(k)).collect();
    let w: Vec<f64> = bins
        .iter()
        .zip(&h)
        .map(|(&k, hk)| weight(*hk, sp.coh_ux(k), nd).sqrt())
        .collect();
    let theta0 = match start {
        Some(p) => {
            let mut t = vec![p.gain.ln(), p.a.ln(), p.tau * 1e3];
            if opts.servo_valve {
                t.push(p.valve_hz.unwrap_or(100.0).ln());
                t.push(p.valve_zeta.unwrap_or(0.7).ln());
            }
            t
        }
        None => initial_guess(&f, &h, ts, opts),
    };
    let bounds = FitBounds::new(opts.band, ts);
    let mut theta0 = theta0;
    bounds.clamp(&mut theta0);
    let interp = opts.interpolation;
    let valve = opts.servo_valve;
    let res = |theta: &[f64]| -> Result<Vec<f64>> {
        let p = unpack(theta, valve);
        if !bounds.contains(&p) {
            return Err(AnalysisError::Numerical(format!(
                "the transfer-system fit left its bounds ({p:?})"
            )));
        }
        let m = transfer_frf(&p, ts, interp, &f)?;
        let mut r = Vec::with_capacity(2 * f.len());
        for i in 0..f.len() {
            let d = h[i] - m[i];
            r.push(w[i] * d.re);
            r.push(w[i] * d.im);
        }
        Ok(r)
    };
    let (theta, cost) = levenberg_marquardt(&theta0, &res, 200)?;
    Ok((unpack(&theta, valve), cost))
}

/// Starting point: the gain at the lowest bin, `a` from the magnitude roll-off, `τ` from the
/// low-frequency group delay `τ + 1/a + T/2` (the hold's half sample), measured below half the
/// corner `a/2π` and in the lower third of the band.
fn initial_guess(f: &[f64], h: &[Complex64], ts: f64, opts: &TransferFitOptions) -> Vec<f64> {
    let k0 = h[0].norm().max(1e-6);
    let mut est: Vec<f64> = f
        .iter()
        .zip(h)
        .filter_map(|(fi, hi)| {
            let m = hi.norm() / k0;
            (m > 0.3 && m < 0.97)
                .then(|| 2.0 * std::f64::consts::PI * fi / (1.0 / (m * m) - 1.0).sqrt())
        })
        .collect();
    est.sort_by(f64::total_cmp);
    let a0 = est.get(est.len() / 2).copied().unwrap_or(50.0);
    // Unwrapped phase slope over the lower part of the band.
    let mut phase = Vec::new();
    let mut prev = 0.0;
    let mut off = 0.0;
    for hi in h {
        let p = hi.arg();
        if !phase.is_empty() {
            let d = p + off - prev;
            off -= 2.0 * std::f64::consts::PI * (d / (2.0 * std::f64::consts::PI)).round();
        }
        prev = p + off;
        phase.push(prev);
    }
    // Below half the corner the lag's phase is nearly linear in ω; a wide band's upper bins (noise,
    // or the valve's roll-off) would make the slope, and the starting τ, arbitrary.
    let f_cut = 0.5 * a0 / (2.0 * std::f64::consts::PI);
    let cut = f
        .iter()
        .take(h.len() / 3)
        .take_while(|&&fi| fi <= f_cut)
        .count()
        .max(3)
        .min(h.len());
    let (mut sw2, mut swp) = (0.0, 0.0);
    for i in 0..cut {
        let w = 2.0 * std::f64::consts::PI * f[i];
        sw2 += w * w;
        swp += w * phase[i];
    }
    let group = if sw2 > 0.0 { -swp / sw2 } else { 0.0 };
    let tau0 = (group - 1.0 / a0 - 0.5 * ts).max(opts.interpolation.delay(ts));
    let mut t = vec![k0.ln(), a0.ln(), tau0 * 1e3];
    if opts.servo_valve {
        t.push(100.0f64.ln());
        t.push(0.7f64.ln());
    }
    t
}

/// Weighted linear least squares of `k − m ω² + j c ω` on `G_p`: `(m, c, k)`.
pub fn fit_specimen_spectra(
    sp: &Spectra,
    freq_hz: &[f64],
    bins: &[usize],
    nd: usize,
) -> Result<LinearSpecimen> {
    if bins.len() < 3 {
        return Err(AnalysisError::option(
            "band-specimen",
            format!("contains only {} frequency bins (needs ≥ 3)", bins.len()),
        ));
    }
    // Normal equations of Re: [1, −ω²]·[k, m] and Im: ω·c.
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sc, mut bc) = (0.0, 0.0);
    for &k in bins {
        let g = sp.g_p(k);
        let e = |c: f64| (1.0 - c.clamp(1e-6, 1.0 - 1e-12)) / c.clamp(1e-6, 1.0 - 1e-12);
        let var = g.norm_sqr().max(f64::MIN_POSITIVE) * (e(sp.coh_uf(k)) + e(sp.coh_ux(k)))
            / (2.0 * nd as f64);
        let w = 1.0 / var;
        let om = 2.0 * std::f64::consts::PI * freq_hz[k];
        let o2 = om * om;
        s11 += w;
        s12 -= w * o2;
        s22 += w * o2 * o2;
        b1 += w * g.re;
        b2 -= w * o2 * g.re;
        sc += w * o2;
        bc += w * om * g.im;
    }
    let det = s11 * s22 - s12 * s12;
    if !(det.abs() > 0.0) || !(sc > 0.0) {
        return Err(AnalysisError::Numerical(
            "the specimen fit is singular (the band needs several frequencies)".to_string(),
        ));
    }
    let k = (s22 * b1 - s12 * b2) / det;
    let m = (s11 * b2 - s12 * b1) / det;
    Ok(LinearSpecimen {
        mass: m,
        damping: bc / sc,
        stiffness: k,
    })
}

/// A fit on a subset of the Welch segments: `fit(keep, kept)` with `keep(i)` whether segment `i`
/// is used and `kept` their number; returns the parameter vector.
pub type SubsetFit<'a> = dyn Fn(&dyn Fn(usize) -> bool, usize) -> Result<Vec<f64>> + 'a;

/// Delete-one-block jackknife: standard errors of the parameter vectors from `fit(keep)`.
pub fn jackknife(welch: &Welch, blocks: usize, fit: &SubsetFit) -> Result<Vec<f64>> {
    let ns = welch.count();
    let b = blocks.min(ns).max(2);
    let block_of = |i: usize| i * b / ns;
    let mut est = Vec::with_capacity(b);
    for j in 0..b {
        let keep = move |i: usize| block_of(i) != j;
        let kept = (0..ns).filter(|&i| block_of(i) != j).count();
        est.push(fit(&keep, kept)?);
    }
    let np = est[0].len();
    Ok((0..np)
        .map(|p| {
            let mean = est.iter().map(|e| e[p]).sum::<f64>() / b as f64;
            let ss: f64 = est.iter().map(|e| (e[p] - mean).powi(2)).sum();
            ((b as f64 - 1.0) / b as f64 * ss).sqrt()
        })
        .collect())
}
