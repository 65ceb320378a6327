//! The pure delay handled exactly: critical delays, stability intervals and margins from the
//! frequency response.
//!
//! For `Δ(s) = 1 + F(s) e^{−sτ}` (with `F = L₀ W` rational times an FIR) a root can reach the
//! imaginary axis at `s = jω_c` only where `|F(jω_c)| = 1` (a *gain crossover*), and it does so at
//! the delays
//!
//! ```text
//!   τ_k = (arg F(jω_c) + π + 2πk) / ω_c,   k = 0, 1, …   (the phase of L brought to −180°),
//! ```
//!
//! crossing to the right if `|F|` decreases through 1 at `ω_c` and to the left if it increases, the
//! same direction for every `k` (implicit differentiation of `Δ = 0`:
//! `sign Re(ds/dτ) = −sign d|F|/dω`). Counting the crossings from the number of right-half-plane
//! roots at `τ = 0` gives the number of unstable roots for every delay, hence the stability
//! intervals, the critical delay `τ_cr` (the smallest delay at which the loop is unstable) and
//! the delay margin at the configured delay (how much more delay the loop tolerates). The gain
//! crossovers are found on a logarithmic frequency grid, refined around lightly damped poles and
//! zeros, and polished by bisection on `ln|F|`.
//!
//! A loop with a direct feed-through (neutral type, e.g. NLSC's `Ḡ2⁻¹`, `|F(∞)| = m_p/m_0n`)
//! keeps its infinitely many delay roots far in the left half-plane when `|F(∞)| < 1`
//! (`Re s → ln|F(∞)|/τ`); with `|F(∞)| ≥ 1` it is unstable for every delay.
//!
//! # Reference
//! Walton, K., Marshall, J. E. (1987), *Direct method for TDS stability analysis*, IEE Proc. D
//! 134(2), 101–107; Cooke, K. L., van den Driessche, P. (1986), *On zeroes of some transcendental
//! equations*, Funkcialaj Ekvacioj 29, 77–90; Hale, J. K., Verduyn Lunel, S. M. (1993),
//! *Introduction to Functional Differential Equations*, Springer, §9 (neutral equations).

use std::f64::consts::PI;

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::loops::DelayLoop;
use crate::pade;

/// One gain crossover `|F(jω_c)| = 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossover {
    /// `ω_c` (rad/s).
    pub omega_rad_s: f64,
    /// Phase margin at the configured delay, `arg L(jω_c) + 180°` wrapped to (−180°, 180°].
    pub phase_margin_deg: f64,
    /// The smallest delay `τ_0 ≥ 0` that puts a root at `jω_c` (s).
    pub tau_0_s: f64,
    /// The period `2π/ω_c` of the further critical delays `τ_k = τ_0 + k·2π/ω_c` (s).
    pub period_s: f64,
    /// Roots cross to the right half-plane at these delays (`|F|` decreases through 1).
    pub destabilising: bool,
}

/// A phase crossover of `L(jω)` (phase −180°) at the configured delay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseCrossover {
    /// Frequency (rad/s).
    pub omega_rad_s: f64,
    /// Gain margin `1/|L|` there.
    pub gain_margin: f64,
}

/// The exact-delay analysis of one loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayAnalysis {
    /// Gain crossovers.
    pub crossovers: Vec<Crossover>,
    /// Phase crossovers at the configured delay.
    pub phase_crossovers: Vec<PhaseCrossover>,
    /// Unstable roots without the delay (τ = 0).
    pub unstable_roots_at_zero_delay: usize,
    /// Unstable roots at the configured delay, from the crossing count.
    pub unstable_roots: usize,
    /// Stable at the configured delay.
    pub stable: bool,
    /// The smallest delay at which the loop is unstable (0 if unstable without delay, `None` if
    /// stable for every delay) (s).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub tau_cr_s: Option<f64>,
    /// Delay intervals `[from, to]` of stability (`to` = null: unbounded), up to the search limit.
    pub stable_intervals_s: Vec<(f64, Option<f64>)>,
    /// Extra delay the loop tolerates at the configured delay (s); `None` if unstable there or
    /// stable for any larger delay.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub delay_margin_s: Option<f64>,
    /// The phase margin of smallest magnitude over the gain crossovers at the configured delay,
    /// signed (degrees; negative where the loop is unstable through that crossover).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub phase_margin_deg: Option<f64>,
    /// The factor by which the loop gain can grow before instability (the smallest `1/|L|` > 1
    /// over the phase crossovers; `None` for a loop unstable at the configured delay).
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin: Option<f64>,
    /// The factor by which it can shrink (the largest `1/|L|` < 1), for conditionally stable loops.
    #[serde(serialize_with = "crate::ser::opt_finite")]
    pub gain_margin_lower: Option<f64>,
    /// `|F(∞)|` (0 for a strictly proper loop).
    pub high_frequency_gain: f64,
    /// Upper end of the frequency search (rad/s).
    pub omega_max_rad_s: f64,
}

/// Options of the frequency search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Grid points per decade.
    pub points_per_decade: usize,
    /// Largest delay for the stability intervals, as a multiple of the configured delay (and at
    /// least 0.1 s).
    pub tau_limit_factor: f64,
    /// Largest delay for the stability intervals (s), overriding `tau_limit_factor`.
    pub tau_max_s: Option<f64>,
}

impl SearchOptions {
    /// The largest delay searched for a loop with delay `tau` (s).
    pub fn tau_limit(&self, tau: f64) -> f64 {
        self.tau_max_s
            .unwrap_or_else(|| (self.tau_limit_factor * tau).max(0.1))
    }
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            points_per_decade: 400,
            tau_limit_factor: 20.0,
            tau_max_s: None,
        }
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap(phi: f64) -> f64 {
    let mut p = phi % (2.0 * PI);
    if p <= -PI {
        p += 2.0 * PI;
    } else if p > PI {
        p -= 2.0 * PI;
    }
    p
}

/// The frequency grid: logarithmic over the roots' range, refined near lightly damped roots.
fn grid(lp: &DelayLoop, ppd: usize) -> (Vec<f64>, f64) {
    let mut mags: Vec<f64> = lp
        .l0
        .zeros()
        .iter()
        .chain(lp.l0.poles())
        .map(|r| r.norm())
        .filter(|m| *m > 0.0 && m.is_finite())
        .collect();
    if lp.tau > 0.0 {
        mags.push(1.0 / lp.tau);
    }
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = mags.iter().copied().fold(0.0_f64, f64::max);
    let (lo, mut hi) = if lo.is_finite() && hi > 0.0 {
        (lo * 1e-3, hi * 1e3)
    } else {
        (1e-3, 1e5)
    };
    if let Some(f) = &lp.fir {
        // A sampled-data element is only described up to the Nyquist frequency.
        hi = hi.min(PI / f.ts);
    }
    let roots = lp.l0.zeros().iter().chain(lp.l0.poles()).copied();
    (refined_log_grid(lo, hi, ppd, roots), hi)
}

/// A frequency grid (rad/s) logarithmic over `(lo, hi)` with `per_decade` points a decade (at
/// least 10), refined around every lightly damped root of `roots` (upper half-plane, damping
/// below about 0.2) at ±16 … ±¼ of its half-width: the grid of both the exact-delay and the
/// sampled loop's crossover searches.
pub(crate) fn refined_log_grid(
    lo: f64,
    hi: f64,
    per_decade: usize,
    roots: impl IntoIterator<Item = Complex64>,
) -> Vec<f64> {
    let decades = (hi / lo).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(10);
    let mut w: Vec<f64> = (0..=n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .collect();
    for r in roots {
        if r.im <= 0.0 || !r.re.is_finite() {
            continue;
        }
        let m = r.norm();
        let width = r.re.abs().max(1e-9 * m);
        if width < 0.2 * m {
            for k in [
                -16.0, -8.0, -4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0,
                16.0,
            ] {
                let x = r.im + k * width;
                if x > lo && x < hi {
                    w.push(x);
                }
            }
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup();
    w
}

fn ln_abs_f(lp: &DelayLoop, w: f64) -> f64 {
    lp.f(Complex64::new(0.0, w)).norm().ln()
}

/// Bisection for a sign change of `g` in `[a, b]` (`g(a)`, `g(b)` of opposite signs), to the
/// resolution of `f64`.
fn bisect(mut a: f64, mut b: f64, mut ga: f64, g: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b || (b - a) <= 4.0 * f64::EPSILON * b {
            break;
        }
        let gm = g(m);
        if gm == 0.0 {
            return m;
        }
        if (gm > 0.0) == (ga > 0.0) {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The frequencies at which `ln|gain|` = `ln_gain(ω)` changes sign between neighbours of the grid
/// `w`, bisected, each with whether the gain falls through 1 there: the crossover search of both
/// the exact-delay and the sampled loop.
pub(crate) fn unit_gain_crossings(w: &[f64], ln_gain: impl Fn(f64) -> f64) -> Vec<(f64, bool)> {
    let g: Vec<f64> = w.iter().map(|&x| ln_gain(x)).collect();
    let mut out = Vec::new();
    for i in 0..w.len().saturating_sub(1) {
        let (g0, g1) = (g[i], g[i + 1]);
        if !(g0.is_finite() && g1.is_finite()) || (g0 > 0.0) == (g1 > 0.0) {
            continue;
        }
        out.push((bisect(w[i], w[i + 1], g0, &ln_gain), g1 < g0));
    }
    out
}

/// The gain crossovers of `F`, each with its first critical delay and direction.
pub fn crossovers(lp: &DelayLoop, opts: &SearchOptions) -> (Vec<Crossover>, f64) {
    let (w, hi) = grid(lp, opts.points_per_decade);
    let mut out = Vec::new();
    for (wc, falling) in unit_gain_crossings(&w, |x| ln_abs_f(lp, x)) {
        let f = lp.f(Complex64::new(0.0, wc));
        let theta = f.arg();
        let mut tau0 = (theta + PI).rem_euclid(2.0 * PI) / wc;
        // A root exactly on the axis at zero delay belongs to τ = 0, not τ = 2π/ω.
        if (2.0 * PI / wc - tau0).abs() <= 1e-12 * (2.0 * PI / wc) {
            tau0 = 0.0;
        }
        let pm = wrap(theta - wc * lp.tau + PI).to_degrees();
        out.push(Crossover {
            omega_rad_s: wc,
            phase_margin_deg: pm,
            tau_0_s: tau0,
            period_s: 2.0 * PI / wc,
            destabilising: falling,
        });
    }
    (out, hi)
}

/// Phase crossovers of `L(jω) = F(jω)e^{−jωτ}` at the loop's delay (sign changes of Im L with
/// Re L < 0).
pub fn phase_crossovers(lp: &DelayLoop, opts: &SearchOptions) -> Vec<PhaseCrossover> {
    let (w, _) = grid(lp, opts.points_per_decade);
    let im = |x: f64| lp.l(x).im;
    let mut out = Vec::new();
    let mut prev = lp.l(w[0]);
    for i in 0..w.len() - 1 {
        let next = lp.l(w[i + 1]);
        if prev.im.is_finite() && next.im.is_finite() && (prev.im > 0.0) != (next.im > 0.0) {
            let x = bisect(w[i], w[i + 1], prev.im, im);
            let l = lp.l(x);
            if l.re < 0.0 && l.norm() > 0.0 {
                out.push(PhaseCrossover {
                    omega_rad_s: x,
                    gain_margin: 1.0 / l.norm(),
                });
            }
        }
        prev = next;
    }
    out
}

/// The exact-delay analysis: crossovers, counts, intervals, τ_cr and margins. `unstable_at_zero`
/// is the number of right-half-plane roots of the loop without the delay (from
/// [`pade::closed_loop_poles`] at `τ = 0`).
pub fn analyse_with(
    lp: &DelayLoop,
    unstable_at_zero: usize,
    opts: &SearchOptions,
) -> DelayAnalysis {
    let (cross, hi) = crossovers(lp, opts);
    let phase = phase_crossovers(lp, opts);
    let hf = lp.f(Complex64::new(0.0, hi)).norm();
    let tau = lp.tau;
    // The first destabilising crossing is searched whatever the limit: a slow loop (a structure
    // of a few rad/s) can lose stability only at delays far beyond the configured one.
    let first_destabilising = cross
        .iter()
        .filter(|c| c.destabilising && c.tau_0_s > 0.0)
        .map(|c| c.tau_0_s)
        .fold(f64::INFINITY, f64::min);
    let limit = if first_destabilising.is_finite() {
        opts.tau_limit(tau).max(first_destabilising * (1.0 + 1e-9))
    } else {
        opts.tau_limit(tau)
    };
    // Events: (delay, change in the number of unstable roots).
    let mut events: Vec<(f64, i64)> = Vec::new();
    for c in &cross {
        let mut t = c.tau_0_s;
        while t <= limit {
            if t > 0.0 {
                events.push((t, if c.destabilising { 2 } else { -2 }));
            }
            t += c.period_s;
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let neutral_unstable = hf >= 1.0 && lp.l0.relative_degree() == 0;
    let count_at = |t: f64| -> i64 {
        unstable_at_zero as i64
            + events
                .iter()
                .filter(|(e, _)| *e <= t)
                .map(|(_, d)| d)
                .sum::<i64>()
    };
    let mut intervals: Vec<(f64, Option<f64>)> = Vec::new();
    let mut n = unstable_at_zero as i64;
    let mut start = if n == 0 && !neutral_unstable {
        Some(0.0)
    } else {
        None
    };
    for (t, d) in &events {
        n += d;
        match (start, n == 0 && !neutral_unstable) {
            (Some(s), false) => {
                intervals.push((s, Some(*t)));
                start = None;
            }
            (None, true) => start = Some(*t),
            _ => {}
        }
    }
    if let Some(s) = start {
        intervals.push((s, None));
    }
    let unstable_here = count_at(tau).max(0) as usize + usize::from(neutral_unstable);
    let stable = unstable_here == 0;
    let tau_cr = if neutral_unstable || unstable_at_zero > 0 {
        Some(0.0)
    } else {
        intervals.first().and_then(|(_, end)| *end)
    };
    let delay_margin = if stable {
        intervals
            .iter()
            .find(|(s, e)| *s <= tau && e.is_none_or(|e| e > tau))
            .and_then(|(_, e)| e.map(|e| e - tau))
    } else {
        None
    };
    let pm = cross
        .iter()
        .map(|c| c.phase_margin_deg)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Gain margins only mean something for a stable loop.
    let gm = phase
        .iter()
        .map(|p| p.gain_margin)
        .filter(|g| stable && *g > 1.0)
        .min_by(f64::total_cmp);
    let gml = phase
        .iter()
        .map(|p| p.gain_margin)
        .filter(|g| stable && *g < 1.0)
        .max_by(f64::total_cmp);
    DelayAnalysis {
        crossovers: cross,
        phase_crossovers: phase,
        unstable_roots_at_zero_delay: unstable_at_zero,
        unstable_roots: unstable_here,
        stable,
        tau_cr_s: tau_cr,
        stable_intervals_s: intervals,
        delay_margin_s: delay_margin,
        phase_margin_deg: pm,
        gain_margin: gm,
        gain_margin_lower: gml,
        high_frequency_gain: hf,
        omega_max_rad_s: hi,
    }
}

/// Count of roots with a positive real part (beyond a relative tolerance).
pub fn count_unstable(poles: &[Complex64]) -> usize {
    poles
        .iter()
        .filter(|p| p.re > 1e-9 * p.norm().max(1.0))
        .count()
}

/// [`analyse_with`] with the delay-free count from the state-space realisation (Padé order for
/// the FIR's delays, if any).
pub fn analyse(lp: &DelayLoop, pade_order: usize, opts: &SearchOptions) -> Result<DelayAnalysis> {
    let p0 = pade::closed_loop_poles(lp, 0.0, pade_order)?;
    Ok(analyse_with(lp, count_unstable(&p0), opts))
}
