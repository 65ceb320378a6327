//! Resampling of a uniformly sampled record to another interval.
//!
//! The typical case is a record at Δt = 0.005 s fed to a controller running at 1 kHz
//! (Δt' = 0.001 s). The new samples are at t'_k = k·Δt' for every t'_k within the original
//! duration (so the first sample stays at t = 0 and the duration never grows).
//!
//! * **Upsampling** (Δt' < Δt, and equal): the record is interpolated by a **natural cubic spline**
//!   through the original samples (C², passes through every original sample, error
//!   O(Δt⁴·max|d̈⁗|), second derivative zero at both ends — records start and end near rest).
//!   [`Interpolation::Linear`] is available for comparison.
//! * **Downsampling** (Δt' > Δt): the record is first low-pass filtered, **zero-phase**, by a
//!   linear-phase FIR anti-alias filter — a Kaiser-windowed sinc designed for 80 dB stop-band
//!   attenuation at the new Nyquist frequency f'_N = 1/(2Δt'), pass band up to 0.8·f'_N (cut-off
//!   0.9·f'_N, transition 0.2·f'_N), applied centred so it introduces no delay, with zeros assumed
//!   outside the record — and then interpolated at the new times by the same spline. Content above
//!   the new Nyquist frequency therefore does not alias into the pass band.
//!
//! # Reference
//! * de Boor C (1978), *A Practical Guide to Splines*, Springer (natural cubic spline).
//! * Kaiser JF (1974), *Nonrecursive digital filter design using the I0-sinh window function*,
//!   Proc. IEEE Int. Symp. Circuits and Systems, 20–23 (window and its design formulas).

use crate::error::{Result, positive};

/// Interpolation used between samples when resampling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Piecewise-linear interpolation.
    Linear,
    /// Natural cubic spline (the default).
    #[default]
    CubicSpline,
}

/// Stop-band attenuation of the anti-alias filter in dB.
pub const ANTI_ALIAS_ATTENUATION_DB: f64 = 80.0;
/// Pass-band edge of the anti-alias filter as a fraction of the new Nyquist frequency.
pub const ANTI_ALIAS_PASS_FRACTION: f64 = 0.8;

/// Resamples `x` (interval `dt`) to the interval `dt_new` with the natural cubic spline and, when
/// downsampling, the anti-alias filter described in the module documentation.
pub fn resample(x: &[f64], dt: f64, dt_new: f64) -> Result<Vec<f64>> {
    resample_with(x, dt, dt_new, Interpolation::CubicSpline)
}

/// As [`resample`], with the interpolation chosen.
pub fn resample_with(x: &[f64], dt: f64, dt_new: f64, interp: Interpolation) -> Result<Vec<f64>> {
    positive("time step dt (s)", dt)?;
    positive("new time step dt (s)", dt_new)?;
    if x.len() < 2 {
        return Ok(x.to_vec());
    }
    let ratio = dt_new / dt;
    if (ratio - 1.0).abs() < 1e-12 {
        return Ok(x.to_vec());
    }
    let filtered;
    let src: &[f64] = if ratio > 1.0 {
        filtered = anti_alias(x, ratio);
        &filtered
    } else {
        x
    };
    let duration = (x.len() - 1) as f64 * dt;
    let n_new = ((duration / dt_new) * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
    let pos = |k: usize| k as f64 * dt_new / dt;
    Ok(match interp {
        Interpolation::Linear => (0..n_new).map(|k| linear_at(src, pos(k))).collect(),
        Interpolation::CubicSpline => {
            let spline = NaturalSpline::new(src);
            (0..n_new).map(|k| spline.eval(pos(k))).collect()
        }
    })
}

fn linear_at(y: &[f64], s: f64) -> f64 {
    let last = y.len() - 1;
    let i = (s.floor().max(0.0) as usize).min(last - 1);
    let u = (s - i as f64).clamp(0.0, 1.0);
    y[i] * (1.0 - u) + y[i + 1] * u
}

/// A natural cubic spline through uniformly spaced samples, evaluated in sample units.
pub(crate) struct NaturalSpline<'a> {
    y: &'a [f64],
    /// Second derivatives with respect to the sample index.
    m: Vec<f64>,
}

impl<'a> NaturalSpline<'a> {
    /// Builds the spline through `y` (at least 2 samples).
    pub(crate) fn new(y: &'a [f64]) -> NaturalSpline<'a> {
        let n = y.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // M_{i-1} + 4 M_i + M_{i+1} = 6 (y_{i+1} − 2 y_i + y_{i−1}), M_0 = M_{n−1} = 0:
            // Thomas algorithm on the interior unknowns.
            let k = n - 2;
            let mut c = vec![0.0; k];
            let mut d = vec![0.0; k];
            for i in 0..k {
                let rhs = 6.0 * (y[i + 2] - 2.0 * y[i + 1] + y[i]);
                let (cp, dp) = if i == 0 {
                    (0.0, 0.0)
                } else {
                    (c[i - 1], d[i - 1])
                };
                let den = 4.0 - cp;
                c[i] = 1.0 / den;
                d[i] = (rhs - dp) / den;
            }
            m[k] = d[k - 1];
            for i in (1..k).rev() {
                m[i] = d[i - 1] - c[i - 1] * m[i + 1];
            }
        }
        NaturalSpline { y, m }
    }

    /// Value at the fractional sample position `s` (clamped to the samples' range).
    #[inline]
    pub(crate) fn eval(&self, s: f64) -> f64 {
        let last = self.y.len() - 1;
        // The interval ⌊s⌋, clamped: the cast truncates towards zero (⌊s⌋ for s ≥ 0) and gives 0
        // for a negative s or NaN, as ⌊s⌋.max(0) would, without a call to `floor`.
        let i = (s as usize).min(last - 1);
        let u = (s - i as f64).clamp(0.0, 1.0);
        let w = 1.0 - u;
        w * self.y[i]
            + u * self.y[i + 1]
            + ((w * w * w - w) * self.m[i] + (u * u * u - u) * self.m[i + 1]) / 6.0
    }
}

/// Zero-order modified Bessel function of the first kind, by its power series.
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// The taps of the anti-alias filter for a downsampling ratio `ratio` = Δt'/Δt > 1 (odd length,
/// symmetric, unit DC gain).
pub fn anti_alias_taps(ratio: f64) -> Vec<f64> {
    let nyq_new = 0.5 / ratio; // cycles per original sample
    let cutoff = 0.5 * (1.0 + ANTI_ALIAS_PASS_FRACTION) * nyq_new;
    let width = (1.0 - ANTI_ALIAS_PASS_FRACTION) * nyq_new;
    let a = ANTI_ALIAS_ATTENUATION_DB;
    let beta = 0.1102 * (a - 8.7);
    let n = ((a - 7.95) / (2.285 * 2.0 * std::f64::consts::PI * width)).ceil() as usize + 1;
    let n = n | 1; // odd → integer delay, removed by centring
    let half = (n / 2) as f64;
    let i0b = bessel_i0(beta);
    let mut taps: Vec<f64> = (0..n)
        .map(|i| {
            let k = i as f64 - half;
            let sinc = if k == 0.0 {
                2.0 * cutoff
            } else {
                (2.0 * std::f64::consts::PI * cutoff * k).sin() / (std::f64::consts::PI * k)
            };
            let r = k / half;
            sinc * bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0b
        })
        .collect();
    let sum: f64 = taps.iter().sum();
    taps.iter_mut().for_each(|t| *t /= sum);
    taps
}

/// Zero-phase application of the anti-alias filter (zeros outside the record).
fn anti_alias(x: &[f64], ratio: f64) -> Vec<f64> {
    let taps = anti_alias_taps(ratio);
    let half = taps.len() / 2;
    let n = x.len();
    (0..n)
        .map(|k| {
            let lo = k.saturating_sub(half);
            let hi = (k + half).min(n - 1);
            let mut s = 0.0;
            for j in lo..=hi {
                s += taps[j + half - k] * x[j];
            }
            s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn spline_passes_through_samples_and_reproduces_lines() {
        let y = [0.0, 1.0, 3.0, 2.0, -1.0, 0.5];
        let s = NaturalSpline::new(&y);
        for (i, &yi) in y.iter().enumerate() {
            assert_relative_eq!(s.eval(i as f64), yi, epsilon = 1e-14);
        }
        let line: Vec<f64> = (0..7).map(|i| 2.0 - 0.5 * i as f64).collect();
        let s = NaturalSpline::new(&line);
        assert_relative_eq!(s.eval(2.3), 2.0 - 0.5 * 2.3, epsilon = 1e-13);
    }

    #[test]
    fn kaiser_filter_meets_its_specification() {
        for ratio in [2.0, 5.0, 2.5] {
            let taps = anti_alias_taps(ratio);
            let h = |f: f64| -> f64 {
                let c = taps.len() / 2;
                taps.iter()
                    .enumerate()
                    .map(|(i, t)| t * (2.0 * PI * f * (i as f64 - c as f64)).cos())
                    .sum::<f64>()
            };
            let nyq = 0.5 / ratio;
            for j in 0..=50 {
                let f = ANTI_ALIAS_PASS_FRACTION * nyq * j as f64 / 50.0;
                assert!(
                    (h(f) - 1.0).abs() < 1e-3,
                    "ratio {ratio} pass f {f}: {}",
                    h(f)
                );
            }
            for j in 0..=200 {
                let f = nyq + (0.5 - nyq) * j as f64 / 200.0;
                assert!(h(f).abs() < 1.2e-4, "ratio {ratio} stop f {f}: {}", h(f));
            }
        }
    }

    #[test]
    fn identity_and_tiny_inputs() {
        let x = vec![1.0, 2.0, 3.0];
        assert_eq!(resample(&x, 0.01, 0.01).unwrap(), x);
        assert_eq!(resample(&[4.0], 0.01, 0.001).unwrap(), vec![4.0]);
        assert!(resample(&x, 0.01, 0.0).is_err());
        assert!(resample(&x, -0.01, 0.001).is_err());
        // Linear interpolation of a line is exact.
        let l = resample_with(&x, 0.01, 0.0025, Interpolation::Linear).unwrap();
        assert_eq!(l.len(), 9);
        assert_relative_eq!(l[3], 1.75, epsilon = 1e-14);
    }
}
