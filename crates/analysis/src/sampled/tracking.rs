//! The tracking error the sampled loop predicts for a ground motion: the benchmark's J2 and its
//! noise floor, from the models alone.
//!
//! J2 is `100·std(x_m − x_t)/std(x_t)`, `x_m = x_p + n_x` the measured displacement (`n_x` the
//! LVDT's error), `x_t = x_n` the target; its noise floor is `100·std(n_x)/std(x_t)`. The
//! sampled loop ([`super::SampledLoop`]) is linear, and the ground acceleration and the sensors'
//! noise are independent, so
//!
//! ```text
//!   E[(x_m − x_t)²] = Σ_b P_b |G_e(ω_b)|²  +  var(x_p − x_n + n_x | noise),
//!   E[x_t²]         = Σ_b P_b |G_x(ω_b)|²,
//! ```
//!
//! `G_e`, `G_x` the closed loop's responses from `d̈` to `e = x_n − x_p` and to `x_n` at
//! `z = e^{jωT}`, `P_b` the ground acceleration's mean-square power in band `b` (its DFT, one
//! sided, lumped into [`BANDS`] logarithmic bands from [`OMEGA_LO`] to the Nyquist frequency:
//! [`GroundSpectrum`]), and the noise term an H2 norm of the loop from `[n_x, n_f]` to
//! `x_p − x_n + n_x` ([`super::noise::output_variance`]). The excess `J2 − floor` (points) is
//! what the plant mismatch and the loop's response to the noise add to the floor: the quantity
//! the benchmark's goal bounds. A band's response is taken at its geometric centre (bands are
//! 3.6 % wide; the reference structure's modes are damped by 2 % or more, and J2 is a ratio of
//! two such sums, both weighted by the same resonances).
//!
//! # Reference
//! Oppenheim, A. V., Schafer, R. W. (2010), *Discrete-Time Signal Processing*, 3rd ed., §8.5
//! (Parseval's relation for the DFT); Åström, K. J., Wittenmark, B. (1997),
//! *Computer-Controlled Systems*, 3rd ed., §10.4 (the variance of a sampled system's response to
//! white noise); Silva, C. E. et al. (2020), *Mech. Syst. Signal Process.* 135, 106381 (J2).

use std::f64::consts::PI;

use dss_lti::{Discrete, Ss};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

use super::margins::FreqResponse;
use super::noise::output_variance;
use super::{OpenLoop, SampledLoop};
use crate::error::Result;

/// Number of logarithmic bands of a [`GroundSpectrum`].
pub const BANDS: usize = 240;

/// The lowest band's lower edge (rad/s; 0.02 Hz): lower frequencies (and the mean) are lumped
/// into the lowest band.
pub const OMEGA_LO: f64 = 2.0 * PI * 0.02;

/// A ground acceleration's power in logarithmic bands: `(ω_b, P_b)`, `ω_b` the band's geometric
/// centre (rad/s), `P_b` its share of the mean square (m²/s⁴); bands without power are left out.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundSpectrum {
    /// `(ω_b, P_b)`, ascending `ω_b`.
    pub bands: Vec<(f64, f64)>,
    /// Sample time (s).
    pub ts: f64,
}

impl GroundSpectrum {
    /// The spectrum of `acc` (m/s², one value per sample `ts`): `Σ_b P_b` is the mean square of
    /// `acc` (Parseval).
    pub fn of(acc: &[f64], ts: f64) -> Self {
        let n = acc.len();
        if n == 0 {
            return GroundSpectrum { bands: vec![], ts };
        }
        let mut buf: Vec<Complex64> = acc.iter().map(|a| Complex64::new(*a, 0.0)).collect();
        rustfft::FftPlanner::new()
            .plan_fft_forward(n)
            .process(&mut buf);
        let nyq = PI / ts;
        let edges: Vec<f64> = (0..=BANDS)
            .map(|i| OMEGA_LO * (nyq / OMEGA_LO).powf(i as f64 / BANDS as f64))
            .collect();
        let mut power = vec![0.0; BANDS];
        let scale = 1.0 / (n as f64 * n as f64);
        for (m, x) in buf.iter().enumerate().take(n / 2 + 1) {
            // One-sided: every bin but the mean (and Nyquist for even n) stands for two.
            let two = if m == 0 || 2 * m == n { 1.0 } else { 2.0 };
            let w = 2.0 * PI * m as f64 / (n as f64 * ts);
            let b = edges[1..].partition_point(|e| *e < w).min(BANDS - 1);
            power[b] += two * x.norm_sqr() * scale;
        }
        let total: f64 = power.iter().sum();
        let bands = (0..BANDS)
            .filter(|&b| power[b] > 1e-12 * total)
            .map(|b| ((edges[b] * edges[b + 1]).sqrt(), power[b]))
            .collect();
        GroundSpectrum { bands, ts }
    }

    /// `Σ_b P_b |g(ω_b)|²`.
    fn weigh(&self, g: impl Fn(f64) -> Complex64) -> f64 {
        self.bands.iter().map(|(w, p)| p * g(*w).norm_sqr()).sum()
    }
}

/// The predicted J2, its noise floor and their difference for one loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingPrediction {
    /// Predicted J2 (%).
    pub j2_pct: f64,
    /// Predicted noise floor of J2 (%): `100 σ_x / std(x_t)`.
    pub floor_pct: f64,
    /// `J2 − floor` (percentage points).
    pub excess_pts: f64,
    /// RMS of the target `x_t = x_n` (m).
    pub target_rms_m: f64,
}

/// The ground's response to one output row `row` of the closed loop `l.sys` at `ω`.
fn response(l: &SampledLoop, row: usize) -> Result<impl Fn(f64) -> Complex64> {
    let sys = &l.sys;
    let fr = FreqResponse::new(&OpenLoop::new(
        sys.a().clone(),
        &sys.b().column(0).into_owned(),
        &sys.c().row(row).transpose(),
        sys.ts(),
    )?);
    let d = sys.d()[(row, 0)];
    // FreqResponse evaluates −C(zI − A)⁻¹B.
    Ok(move |w: f64| d - fr.eval(w))
}

/// J2, its floor and the excess predicted for the loop `l` under the ground motion `g` and the
/// sensors' noise of variances `var = [σ_x², σ_f²]` ([`super::noise::rig_noise_variances`]).
/// `None`: the noise's response is unbounded, or the target does not move.
///
/// # Errors
/// The noise's variance cannot be computed ([`output_variance`]).
pub fn predict(
    l: &SampledLoop,
    g: &GroundSpectrum,
    var: [f64; 2],
) -> Result<Option<TrackingPrediction>> {
    // Rows of OUTPUTS: x_n 0, x_p 1, e 3.
    let ge = response(l, 3)?;
    let gx = response(l, 0)?;
    let var_e = g.weigh(ge);
    let var_x = g.weigh(gx);
    if !(var_x > 0.0 && var_x.is_finite() && var_e.is_finite()) {
        return Ok(None);
    }
    let noise = if var.iter().any(|v| *v > 0.0) {
        // x_p − x_n + n_x from [n_x, n_f].
        let c = l.sys.c().row(1) - l.sys.c().row(0);
        let sys = Ss::new(
            l.noise.a().clone(),
            l.noise.b().clone(),
            DMatrix::from_row_slice(1, c.len(), c.as_slice()),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            Discrete::new(l.ts())?,
        )?;
        match output_variance(&sys, &var)? {
            Some(v) => v,
            None => return Ok(None),
        }
    } else {
        0.0
    };
    let sx = var_x.sqrt();
    let j2 = 100.0 * (var_e + noise).sqrt() / sx;
    let floor = 100.0 * var[0].sqrt() / sx;
    Ok(Some(TrackingPrediction {
        j2_pct: j2,
        floor_pct: floor,
        excess_pts: j2 - floor,
        target_rms_m: sx,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bands_hold_the_mean_square_and_a_sine_sits_in_its_band() {
        let ts = 1e-3;
        let n = 20_000;
        let w0 = 2.0 * PI * 2.0;
        let acc: Vec<f64> = (0..n)
            .map(|k| 0.5 + 3.0 * (w0 * k as f64 * ts).sin())
            .collect();
        let g = GroundSpectrum::of(&acc, ts);
        let ms = acc.iter().map(|a| a * a).sum::<f64>() / n as f64;
        let total: f64 = g.bands.iter().map(|b| b.1).sum();
        assert!((total / ms - 1.0).abs() < 1e-9, "{total} vs {ms}");
        // The sine's 4.5 m²/s⁴ in the band around 2 Hz, the mean's 0.25 in the lowest.
        let (w, p) = g
            .bands
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!((w / w0 - 1.0).abs() < 0.03, "{w}");
        assert!((p - 4.5).abs() < 1e-6, "{p}");
        assert!((g.bands[0].1 - 0.25).abs() < 1e-9, "{:?}", g.bands[0]);
        assert!(GroundSpectrum::of(&[], ts).bands.is_empty());
    }
}
