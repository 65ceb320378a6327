//! Margins of the sampled loop: the delays at which it grows, its gain margin and its phase margin.
//!
//! All three are properties of the loop that runs, defined without reference to the continuous
//! idealisation:
//!
//! * **stable delays** ([`delay_intervals`]): the rig delays in `[τ_min, limit]` at which the
//!   spectral radius of `Φ_cl(τ)` does not exceed 1, found on a scan and bisected at every change
//!   (the sampled model handles any delay, not only multiples of T); the critical delay is the end
//!   of the first interval, the delay margin the end of the interval holding the configured delay
//!   minus that delay;
//! * **gain margin** ([`gain_margin`]): the smallest factor `k > 1` on the command into the rig (the
//!   point where the continuous analysis's loop gain acts) at which `A + k B C` grows — the
//!   definition of a gain margin, not read off a frequency response;
//! * **phase margin** ([`phase_crossovers`]): at the gain crossovers of the discrete loop gain
//!   `L(e^{jωT}) = −C (e^{jωT} I − A)⁻¹ B` on `0 < ω < π/T`, `arg L + 180°` wrapped to
//!   (−180°, 180°] (Franklin, Powell & Workman, ch. 6); evaluated on the Hessenberg form of `A`
//!   (one reduction, then `O(n²)` per frequency).
//!
//! # Reference
//! Franklin, G. F., Powell, J. D., Workman, M. L. (1998), *Digital Control of Dynamic Systems*,
//! 3rd ed., §6.2 (discrete Nyquist, gain and phase margins); Golub, G. H., Van Loan, C. F. (2013),
//! *Matrix Computations*, 4th ed., §7.4 (Hessenberg reduction), §3.4 (elimination with pivoting).

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use super::{LoopModes, OpenLoop, UNIT_CIRCLE_TOL, judged_radius, z_to_s};
use crate::delay::wrap;
use crate::error::Result;

/// The loop grows: its judged spectral radius ([`judged_radius`]: clusters of eigenvalues by their
/// mean) exceeds `1 + UNIT_CIRCLE_TOL`.
pub fn grows(phi: &DMatrix<f64>) -> Result<bool> {
    Ok(judged_radius(&crate::pade::eigenvalues(phi)?) > 1.0 + UNIT_CIRCLE_TOL)
}

/// Delay intervals `[from, to]` in which a loop does not grow (`to = None`: up to the limit).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayScan {
    /// The intervals, ascending.
    pub intervals: Vec<(f64, Option<f64>)>,
    /// The smallest delay scanned (s).
    pub lo: f64,
    /// The largest delay scanned (s).
    pub limit: f64,
}

impl DelayScan {
    /// Bounded at the smallest delay.
    pub fn stable_at_lo(&self) -> bool {
        self.intervals.first().is_some_and(|(a, _)| *a == self.lo)
    }

    /// The smallest delay at which the loop grows, if it is bounded at the smallest delay and
    /// grows somewhere below the limit.
    pub fn tau_cr(&self) -> Option<f64> {
        if self.stable_at_lo() {
            self.intervals.first().and_then(|(_, b)| *b)
        } else {
            None
        }
    }

    /// Grows at every delay scanned.
    pub fn unstable_everywhere(&self) -> bool {
        self.intervals.is_empty()
    }

    /// Bounded at every delay scanned.
    pub fn stable_everywhere(&self) -> bool {
        self.intervals == [(self.lo, None)]
    }

    /// How much more delay than `tau` the loop takes before it grows (`None`: it grows at `tau`,
    /// or it is bounded up to the limit).
    pub fn margin_at(&self, tau: f64) -> Option<f64> {
        self.intervals
            .iter()
            .find(|(a, b)| *a <= tau && b.is_none_or(|b| b > tau))
            .and_then(|(_, b)| b.map(|b| b - tau))
    }
}

/// Scan `[lo, limit]` with `n` steps for the delays at which `grows(τ)` holds, and bisect every
/// change to `tol` (s). Intervals narrower than a scan step may be missed.
pub fn delay_intervals(
    lo: f64,
    limit: f64,
    n: usize,
    tol: f64,
    grows: &mut dyn FnMut(f64) -> Result<bool>,
) -> Result<DelayScan> {
    let limit = limit.max(lo);
    let mut intervals = Vec::new();
    let mut start = None;
    scan_changes(lo, limit, n, tol, grows, &mut |edge, now_grows| {
        if !now_grows {
            start = Some(edge);
        } else if let Some(s) = start.take() {
            intervals.push((s, Some(edge)));
        }
        true
    })?;
    if let Some(s) = start {
        intervals.push((s, None));
    }
    Ok(DelayScan {
        intervals,
        lo,
        limit,
    })
}

/// [`delay_intervals`] with the scan's grid evaluated in parallel (rayon) before the scan, whose
/// bisections then run as there: the same intervals for a `grows` that depends on `τ` alone. The
/// delay scans of the stability analysis take about 200 steps and 20 bisection steps a change, so
/// on two cores this halves their time.
///
/// # Errors
/// The first error of `grows`, in the order of the scan.
pub fn delay_intervals_par(
    lo: f64,
    limit: f64,
    n: usize,
    tol: f64,
    grows: &(dyn Fn(f64) -> Result<bool> + Sync),
) -> Result<DelayScan> {
    use rayon::prelude::*;
    let limit = limit.max(lo);
    let steps = n.max(1);
    let grid: Vec<f64> = std::iter::once(lo)
        .chain((1..=steps).map(|i| scan_point(lo, limit, steps, i)))
        .collect();
    let known: Vec<Result<bool>> = grid.par_iter().map(|&t| grows(t)).collect();
    let mut at = std::collections::HashMap::new();
    for (t, g) in grid.iter().zip(known) {
        at.entry(t.to_bits()).or_insert(g);
    }
    delay_intervals(lo, limit, n, tol, &mut |t| match at.remove(&t.to_bits()) {
        Some(g) => g,
        None => grows(t),
    })
}

/// Point `i` of `n` steps from `lo` to `limit` of [`scan_changes`]'s grid (the same bits wherever
/// it is computed: [`delay_intervals_par`] finds its precomputed values by them).
fn scan_point(lo: f64, limit: f64, n: usize, i: usize) -> f64 {
    lo + (limit - lo) * i as f64 / n as f64
}

/// The scan of [`delay_intervals`] and of the Padé critical delay: `grows(τ)` at `lo`, handed to
/// `change(lo, grows(lo))`, then at `n` steps to `limit`, every change bisected to `tol` (s) and
/// handed to `change(τ, grows after τ)`, until `change` returns `false`.
pub fn scan_changes(
    lo: f64,
    limit: f64,
    n: usize,
    tol: f64,
    grows: &mut dyn FnMut(f64) -> Result<bool>,
    change: &mut dyn FnMut(f64, bool) -> bool,
) -> Result<()> {
    let n = n.max(1);
    let mut prev = grows(lo)?;
    if !change(lo, prev) {
        return Ok(());
    }
    let mut prev_t = lo;
    for i in 1..=n {
        let t = scan_point(lo, limit, n, i);
        let g = grows(t)?;
        if g != prev {
            // Bisect for the change in (prev_t, t].
            let (mut a, mut b) = (prev_t, t);
            while b - a > tol {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if grows(m)? == prev {
                    a = m;
                } else {
                    b = m;
                }
            }
            if !change(0.5 * (a + b), g) {
                break;
            }
            prev = g;
        }
        prev_t = t;
    }
    Ok(())
}

/// The largest gain factor searched by [`gain_margin`].
pub const GAIN_MARGIN_MAX: f64 = 1e3;

/// The smallest factor `k > 1` on the command into the rig at which the loop grows (bisected to a
/// relative 1e-9), `None` if it grows already at `k = 1` or not up to [`GAIN_MARGIN_MAX`]. Searched
/// on the modes the loop moves ([`LoopModes`]): the hidden ones do not depend on `k`.
pub fn gain_margin(open: &OpenLoop) -> Result<Option<f64>> {
    LoopModes::of(open)?.gain_margin()
}

/// The factor `k` nearest 1 on one side at which `grows` finds the closed loop `open.closed(k)`
/// growing: upward, the smallest `k` in `(1, GAIN_MARGIN_MAX]` (the gain margin); downward, the
/// largest `k` in `[1/GAIN_MARGIN_MAX, 1)` (the lower gain margin of a conditionally stable
/// loop, which a gain falling below it destabilises). Scanned logarithmically, 20 steps a
/// decade, then bisected to `tol` in `ln k`; `None` if it does not grow there. The caller checks
/// `k = 1` itself (and chooses the unit-circle tolerance through `grows`).
pub fn gain_margin_by(
    open: &OpenLoop,
    tol: f64,
    upward: bool,
    grows: impl Fn(&DMatrix<f64>) -> Result<bool>,
) -> Result<Option<f64>> {
    let per_decade = 20;
    let n = (GAIN_MARGIN_MAX.log10() * per_decade as f64).round() as usize;
    let side = if upward { 1.0 } else { -1.0 };
    let mut prev = 0.0_f64; // ln k
    for i in 1..=n {
        let lk = side * GAIN_MARGIN_MAX.ln() * i as f64 / n as f64;
        if grows(&open.closed(lk.exp()))? {
            let (mut a, mut b) = (prev, lk);
            while (b - a).abs() > tol {
                let m = 0.5 * (a + b);
                if grows(&open.closed(m.exp()))? {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Ok(Some((0.5 * (a + b)).exp()));
        }
        prev = lk;
    }
    Ok(None)
}

/// One gain crossover `|L(e^{jωT})| = 1` of the sampled loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampledCrossover {
    /// `ω_c` (rad/s).
    pub omega_rad_s: f64,
    /// `arg L + 180°` wrapped to (−180°, 180°].
    pub phase_margin_deg: f64,
}

/// `L(e^{jωT})` on the Hessenberg form `D⁻¹ A D = Q H Qᵀ` of the balanced loop.
///
/// `A` is first balanced by a diagonal similarity of powers of two (Parlett–Reinsch,
/// [`dss_lti::balance_matrix`]; exact), and `B`, `C` scaled with it. Without it the Hessenberg
/// reduction's backward error is relative to `‖A‖`, and a closed loop whose states differ in scale
/// by many orders (the RTHS benchmark's NLSC: `‖A‖ ≈ 1e14`, 63 states, scales from 1e-6 to 1e10)
/// loses every digit of its low-frequency response: `|x_n/d̈|` came out 10 % off and the tracking
/// error 30 times too large between 1 and 10 Hz, where a simulation of the same matrices agreed
/// with the engine (`crates/analysis/tests/sampled.rs`). Balanced, `‖A‖ ≈ 12` there.
pub struct FreqResponse {
    h: DMatrix<f64>,
    qb: DVector<f64>,
    cq: DVector<f64>,
    ts: f64,
}

impl FreqResponse {
    /// One balancing and Hessenberg reduction of `open.a`.
    pub fn new(open: &OpenLoop) -> Self {
        let (a, b, c) = super::balanced(open.a().clone(), &open.b(), &open.c());
        let (q, h) = nalgebra::linalg::Hessenberg::new(a).unpack();
        FreqResponse {
            qb: q.transpose() * b,
            cq: q.transpose() * c,
            h,
            ts: open.ts(),
        }
    }

    /// `L = −Cᵀ Q (zI − H)⁻¹ Qᵀ B` at `z = e^{jωT}` (non-finite at a pole).
    pub fn eval(&self, omega: f64) -> Complex64 {
        let y = self.solve(omega);
        -y.iter()
            .zip(self.cq.iter())
            .map(|(yi, ci)| yi * *ci)
            .sum::<Complex64>()
    }

    /// `(zI − H)⁻¹ Qᵀ B` at `z = e^{jωT}`.
    fn solve(&self, omega: f64) -> Vec<Complex64> {
        let n = self.h.nrows();
        if n == 0 {
            return Vec::new();
        }
        let z = Complex64::from_polar(1.0, omega * self.ts);
        // Dense copy of zI − H (upper Hessenberg) and the right-hand side.
        let mut m = vec![Complex64::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                m[i * n + j] = Complex64::new(-self.h[(i, j)], 0.0);
            }
            m[i * n + i] += z;
        }
        let mut r: Vec<Complex64> = self.qb.iter().map(|v| Complex64::new(*v, 0.0)).collect();
        // Elimination of the subdiagonal with partial pivoting between adjacent rows.
        for k in 0..n - 1 {
            if m[(k + 1) * n + k].norm() > m[k * n + k].norm() {
                for j in k..n {
                    m.swap(k * n + j, (k + 1) * n + j);
                }
                r.swap(k, k + 1);
            }
            let p = m[k * n + k];
            if p.norm() == 0.0 {
                continue;
            }
            let f = m[(k + 1) * n + k] / p;
            if f.norm() != 0.0 {
                for j in k..n {
                    let v = m[k * n + j];
                    m[(k + 1) * n + j] -= f * v;
                }
                let v = r[k];
                r[k + 1] -= f * v;
            }
        }
        let mut y = vec![Complex64::new(0.0, 0.0); n];
        for i in (0..n).rev() {
            let mut acc = r[i];
            for j in i + 1..n {
                acc -= m[i * n + j] * y[j];
            }
            y[i] = acc / m[i * n + i];
        }
        y
    }
}

/// The frequency grid on `(0, π/T)`: logarithmic from a hundredth of the slowest open-loop pole,
/// refined around lightly damped poles (as `ln z / T`).
fn grid(open: &OpenLoop, poles_z: &[Complex64], per_decade: usize) -> Vec<f64> {
    let nyq = PI / open.ts();
    let hi = nyq * (1.0 - 1e-4);
    let s: Vec<Complex64> = poles_z
        .iter()
        .filter(|z| z.norm() > 0.0)
        .map(|z| z_to_s(*z, open.ts()))
        .collect();
    let slowest = s
        .iter()
        .map(|p| p.norm())
        .filter(|m| *m > 1e-6 && m.is_finite())
        .fold(f64::INFINITY, f64::min);
    let lo = if slowest.is_finite() {
        (1e-2 * slowest).clamp(1e-4, 1e-2 * hi)
    } else {
        1e-3
    };
    crate::delay::refined_log_grid(lo, hi, per_decade, s)
}

/// The gain crossovers of the sampled loop gain with their phase margins.
pub fn phase_crossovers(open: &OpenLoop) -> Result<Vec<SampledCrossover>> {
    let poles = crate::pade::eigenvalues(open.a())?;
    let fr = FreqResponse::new(open);
    let w = grid(open, &poles, 200);
    let crossings = crate::delay::unit_gain_crossings(&w, |x| fr.eval(x).norm().ln());
    Ok(crossings
        .into_iter()
        .map(|(wc, _)| SampledCrossover {
            omega_rad_s: wc,
            phase_margin_deg: wrap(fr.eval(wc).arg() + PI).to_degrees(),
        })
        .collect())
}

/// The phase margin of smallest magnitude over the crossovers, signed.
pub fn phase_margin(cross: &[SampledCrossover]) -> Option<f64> {
    cross
        .iter()
        .map(|c| c.phase_margin_deg)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two lightly damped modes (2 and 5 Hz, ζ = 2 %) sampled at 4096 Hz, coupled, in a
    /// realisation whose states are scaled by 1e-6 … 1e9 (as a closed loop of a plant with
    /// coefficients near 1e13 is) after a dense change of basis: the response equals the
    /// well-scaled realisation's, evaluated by a dense complex LU, to 1e-9. Without balancing the
    /// Hessenberg evaluation misses this by 13 times at 0.05 Hz (its backward error is relative
    /// to ‖A‖); on the RTHS benchmark's 63-state NLSC loop it missed by 10 % (`tests/tune.rs`).
    #[test]
    fn a_badly_scaled_realisation_responds_as_the_well_scaled_one() {
        let ts = 1.0 / 4096.0;
        let mut a = DMatrix::zeros(4, 4);
        for (k, f) in [2.0_f64, 5.0].iter().enumerate() {
            let (w, z) = (2.0 * PI * f, 0.02);
            let (r, th) = ((-z * w * ts).exp(), w * ts * (1.0 - z * z).sqrt());
            let i = 2 * k;
            a[(i, i)] = r * th.cos();
            a[(i, i + 1)] = -r * th.sin();
            a[(i + 1, i)] = r * th.sin();
            a[(i + 1, i + 1)] = r * th.cos();
        }
        a[(2, 1)] = 1e-4;
        a[(0, 3)] = -2e-4;
        let b = DVector::from_row_slice(&[0.0, 1e-3, 0.0, 2e-3]);
        let c = DVector::from_row_slice(&[1.0, 0.0, 0.5, 0.0]);
        let reference = |w: f64| -> Complex64 {
            let z = Complex64::from_polar(1.0, w * ts);
            let m = DMatrix::<Complex64>::identity(4, 4) * z - a.map(|v| Complex64::new(v, 0.0));
            let y = m.lu().solve(&b.map(|v| Complex64::new(v, 0.0))).unwrap();
            -y.iter()
                .zip(c.iter())
                .map(|(y, c)| y * *c)
                .sum::<Complex64>()
        };
        // A dense well-conditioned change of basis V, then the scaling D: x = V·D·x̃.
        let v = DMatrix::from_fn(4, 4, |i, j| {
            f64::from(i == j) + 0.3 * ((3 * i + 7 * j) as f64 * 0.7).sin()
        });
        let vi = v.clone().try_inverse().unwrap();
        let d = [1e-6, 1e4, 1e9, 1e-3];
        let (av, bv, cv) = (&vi * &a * &v, &vi * &b, v.transpose() * &c);
        let scaled = DMatrix::from_fn(4, 4, |i, j| av[(i, j)] * d[j] / d[i]);
        let bs = DVector::from_fn(4, |i, _| bv[i] / d[i]);
        let cs = DVector::from_fn(4, |i, _| cv[i] * d[i]);
        let fr = FreqResponse::new(&OpenLoop::new(scaled, &bs, &cs, ts).unwrap());
        for f in [0.05, 0.5, 1.0, 2.0, 3.3, 5.0, 20.0, 300.0] {
            let w = 2.0 * PI * f;
            let (got, want) = (fr.eval(w), reference(w));
            assert!(
                (got - want).norm() <= 1e-9 * want.norm(),
                "{f} Hz: {got} against {want}"
            );
        }
    }

    /// A first-order plant `x[k+1] = p x[k] + v[k]` with the controller `u = −g x`: the closed
    /// loop `p − g` grows for `g > p + 1`, so the gain margin is `(p + 1)/g`; the loop gain
    /// `L(z) = g/(z − p)` crosses `|L| = 1` at `cos ωT = (1 + p² − g²)/(2p)`.
    #[test]
    fn first_order_loop_margins_are_the_closed_forms() {
        let (p, g, ts) = (0.9, 0.5, 1e-3);
        let open = OpenLoop::new(
            DMatrix::from_element(1, 1, p),
            &DVector::from_element(1, 1.0),
            &DVector::from_element(1, -g),
            ts,
        )
        .unwrap();
        let gm = gain_margin(&open).unwrap().unwrap();
        assert!((gm - (p + 1.0) / g).abs() < 1e-7 * gm, "{gm}");
        let cross = phase_crossovers(&open).unwrap();
        assert_eq!(cross.len(), 1, "{cross:?}");
        let wt: f64 = ((1.0 + p * p - g * g) / (2.0 * p)).acos();
        assert!((cross[0].omega_rad_s * ts - wt).abs() < 1e-9, "{cross:?}");
        let z = Complex64::from_polar(1.0, wt);
        let l = Complex64::new(g, 0.0) / (z - p);
        let pm = wrap(l.arg() + PI).to_degrees();
        assert!((cross[0].phase_margin_deg - pm).abs() < 1e-6);
    }

    #[test]
    fn delay_intervals_find_every_change() {
        // Bounded on [0, 0.3) ∪ [0.5, 0.7), growing elsewhere.
        let mut f = |t: f64| Ok(!((0.0..0.3).contains(&t) || (0.5..0.7).contains(&t)));
        let s = delay_intervals(0.0, 1.0, 40, 1e-12, &mut f).unwrap();
        assert_eq!(s.intervals.len(), 2);
        assert!((s.intervals[0].1.unwrap() - 0.3).abs() < 1e-11);
        assert!((s.intervals[1].0 - 0.5).abs() < 1e-11);
        assert!((s.tau_cr().unwrap() - 0.3).abs() < 1e-11);
        assert!((s.margin_at(0.55).unwrap() - 0.15).abs() < 1e-11);
        assert!(s.margin_at(0.4).is_none());
        let s = delay_intervals(0.0, 1.0, 40, 1e-12, &mut |_| Ok(true)).unwrap();
        assert!(s.unstable_everywhere() && s.tau_cr().is_none());
        let s = delay_intervals(0.0, 1.0, 40, 1e-12, &mut |_| Ok(false)).unwrap();
        assert!(s.stable_everywhere() && s.tau_cr().is_none());
    }

    #[test]
    fn the_parallel_scan_gives_the_same_intervals_and_the_first_error() {
        // Changes on the grid, between grid points, and one at the scan's last point.
        let f = |t: f64| Ok(!((0.1..0.3).contains(&t) || (0.512..0.71).contains(&t) || t >= 1.0));
        for n in [1, 7, 40, 200] {
            let seq = delay_intervals(0.05, 1.0, n, 1e-12, &mut |t| f(t)).unwrap();
            let par = delay_intervals_par(0.05, 1.0, n, 1e-12, &f).unwrap();
            assert_eq!(seq.intervals, par.intervals, "{n} steps");
        }
        let bad = |t: f64| {
            if t > 0.6 {
                Err(crate::error::AnalysisError::Numerical(format!("at {t}")))
            } else {
                Ok(t > 0.3)
            }
        };
        let e = delay_intervals_par(0.0, 1.0, 10, 1e-12, &bad).unwrap_err();
        assert!(e.to_string().contains("at 0.7"), "{e}");
    }
}
