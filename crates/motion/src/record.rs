//! The [`GroundMotion`] record and its elementary operations.

use crate::error::{MotionError, Result, non_negative, positive};
use crate::integrate::{self, Baseline};
use crate::reading::Reading;
use crate::resample;
use crate::spectrum::{self, SpectralOrdinate};
use crate::units::STANDARD_GRAVITY;

/// A uniformly sampled ground-acceleration history d̈(t).
///
/// Sample `k` is the acceleration at t_k = k·`dt` (the first sample is at t = 0). The record knows
/// nothing of structures; it is the excitation of a test.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroundMotion {
    /// A short human-readable name (e.g. the file stem or the built-in's name).
    pub name: String,
    /// Sampling interval Δt in s.
    pub dt: f64,
    /// Ground acceleration d̈ in m/s², one value every `dt`.
    pub acc: Vec<f64>,
    /// Where the record comes from (file path and header, or the model and seed).
    pub source: String,
    /// How a record read from a file (or a built-in) was read: its own Δt and units and where
    /// they came from; `None` for a record built in memory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<Reading>,
}

impl GroundMotion {
    /// Builds a record after checking that `dt` is finite and positive and that every sample is
    /// finite.
    pub fn new(
        name: impl Into<String>,
        dt: f64,
        acc: Vec<f64>,
        source: impl Into<String>,
    ) -> Result<GroundMotion> {
        positive("time step dt (s)", dt)?;
        if let Some((k, &a)) = acc.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            return Err(MotionError::NonFiniteSample { index: k, value: a });
        }
        Ok(GroundMotion {
            name: name.into(),
            dt,
            acc,
            source: source.into(),
            reading: None,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.acc.len()
    }

    /// Whether the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.acc.is_empty()
    }

    /// Sampling rate 1/Δt in Hz.
    pub fn sample_rate(&self) -> f64 {
        1.0 / self.dt
    }

    /// Time of the last sample, (N − 1)·Δt in s (0 for a record of fewer than two samples).
    pub fn duration(&self) -> f64 {
        self.acc.len().saturating_sub(1) as f64 * self.dt
    }

    /// Time t_k = k·Δt of sample `k` in s.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// The sample times t_k = k·Δt.
    pub fn times(&self) -> Vec<f64> {
        (0..self.acc.len()).map(|k| self.time(k)).collect()
    }

    /// The peak ground acceleration: `(t, |d̈|max)`, the time in s of the first sample where the
    /// absolute acceleration is largest, and that value in m/s². `(0, 0)` for an empty record.
    pub fn peak(&self) -> (f64, f64) {
        peak_of(&self.acc, self.dt)
    }

    /// The peak ground acceleration |d̈|max in m/s².
    pub fn pga(&self) -> f64 {
        self.peak().1
    }

    /// The ground acceleration interpolated linearly at time `t` (zero outside the record).
    pub fn acc_at(&self, t: f64) -> f64 {
        if t.is_nan() || t < 0.0 || self.acc.is_empty() {
            return 0.0;
        }
        let x = t / self.dt;
        let k = x.floor() as usize;
        if k + 1 >= self.acc.len() {
            return if k + 1 == self.acc.len() && (x - k as f64) == 0.0 {
                self.acc[k]
            } else {
                0.0
            };
        }
        let f = x - k as f64;
        self.acc[k] * (1.0 - f) + self.acc[k + 1] * f
    }

    /// A copy with every acceleration multiplied by `factor` (e.g. 0.3 for the paper's 30 % Kobe).
    pub fn scaled(&self, factor: f64) -> GroundMotion {
        GroundMotion {
            name: self.name.clone(),
            dt: self.dt,
            acc: self.acc.iter().map(|a| a * factor).collect(),
            source: format!("{}, scaled by {factor}", self.source),
            reading: self.reading.clone(),
        }
    }

    /// A copy scaled so that its peak ground acceleration is `pga` m/s².
    ///
    /// Errors where `pga` is negative or not finite, or where the record is identically zero.
    pub fn scaled_to_pga(&self, pga: f64) -> Result<GroundMotion> {
        non_negative("target peak ground acceleration (m/s²)", pga)?;
        let peak = self.pga();
        if peak == 0.0 {
            return Err(MotionError::InvalidArgument {
                what: "record peak acceleration (m/s²)",
                value: peak,
                expected: "a record that is not identically zero, to scale it to a PGA",
            });
        }
        Ok(self.scaled(pga / peak))
    }

    /// A copy that keeps the samples with t_k ≤ `duration` (all of them if the record is shorter).
    pub fn truncated(&self, duration: f64) -> Result<GroundMotion> {
        non_negative("truncation duration (s)", duration)?;
        // Tolerate round-off: 39.999999 / 0.005 must keep sample 8000.
        let n_keep = ((duration / self.dt) * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
        let n_keep = n_keep.min(self.acc.len());
        Ok(GroundMotion {
            name: self.name.clone(),
            dt: self.dt,
            acc: self.acc[..n_keep].to_vec(),
            source: format!("{}, truncated to {duration} s", self.source),
            reading: self.reading.clone(),
        })
    }

    /// A copy with `zeros_s` seconds of zero acceleration appended (rounded to whole samples), so
    /// that a structure can come to rest after the excitation ends.
    pub fn padded(&self, zeros_s: f64) -> Result<GroundMotion> {
        non_negative("padding duration (s)", zeros_s)?;
        let n = (zeros_s / self.dt).round() as usize;
        let mut acc = self.acc.clone();
        acc.resize(self.acc.len() + n, 0.0);
        Ok(GroundMotion {
            name: self.name.clone(),
            dt: self.dt,
            acc,
            source: format!("{}, padded with {zeros_s} s of zeros", self.source),
            reading: self.reading.clone(),
        })
    }

    /// A copy resampled to the interval `dt_new`; see [`crate::resample`] for the method
    /// (natural cubic spline, with a zero-phase Kaiser-windowed-sinc anti-alias filter first where
    /// `dt_new > dt`).
    pub fn resample(&self, dt_new: f64) -> Result<GroundMotion> {
        positive("new time step dt (s)", dt_new)?;
        let acc = resample::resample(&self.acc, self.dt, dt_new)?;
        Ok(GroundMotion {
            name: self.name.clone(),
            dt: dt_new,
            acc,
            source: format!("{}, resampled to dt = {dt_new} s", self.source),
            reading: self.reading.clone(),
        })
    }

    /// Ground velocity ḋ in m/s by trapezoidal integration from rest, after the given baseline
    /// correction; see [`crate::integrate`].
    pub fn velocity(&self, baseline: Baseline) -> Result<Vec<f64>> {
        let acc = integrate::correct(&self.acc, self.dt, baseline)?;
        Ok(integrate::cumulative_trapezoid(&acc, self.dt))
    }

    /// Ground displacement d in m by twofold trapezoidal integration from rest, after the given
    /// baseline correction; see [`crate::integrate`].
    pub fn displacement(&self, baseline: Baseline) -> Result<Vec<f64>> {
        let v = self.velocity(baseline)?;
        Ok(integrate::cumulative_trapezoid(&v, self.dt))
    }

    /// A copy whose acceleration has the given baseline correction applied.
    pub fn baseline_corrected(&self, baseline: Baseline) -> Result<GroundMotion> {
        let acc = integrate::correct(&self.acc, self.dt, baseline)?;
        Ok(GroundMotion {
            name: self.name.clone(),
            dt: self.dt,
            acc,
            source: format!("{}, baseline-corrected ({baseline})", self.source),
            reading: self.reading.clone(),
        })
    }

    /// Arias intensity I_a = π/(2g) ∫ d̈² dt in m/s (trapezoidal rule, g = 9.80665 m/s²).
    ///
    /// # Reference
    /// Arias A (1970), *A measure of earthquake intensity*, in Hansen RJ (ed.) Seismic Design for
    /// Nuclear Power Plants, MIT Press, pp. 438–483.
    pub fn arias_intensity(&self) -> f64 {
        let sq: Vec<f64> = self.acc.iter().map(|a| a * a).collect();
        std::f64::consts::PI / (2.0 * STANDARD_GRAVITY) * integrate::trapezoid(&sq, self.dt)
    }

    /// The normalised Husid curve H(t_k) = I_a(t_k)/I_a(end) ∈ [0, 1] (all zeros for a zero
    /// record).
    pub fn husid(&self) -> Vec<f64> {
        let sq: Vec<f64> = self.acc.iter().map(|a| a * a).collect();
        let mut h = integrate::cumulative_trapezoid(&sq, self.dt);
        let total = h.last().copied().unwrap_or(0.0);
        if total > 0.0 {
            h.iter_mut().for_each(|x| *x /= total);
        }
        h
    }

    /// Significant duration in s: the time between the instants where the Husid curve reaches
    /// `from` and `to` (e.g. 0.05 and 0.95 for D5-95), linearly interpolated between samples.
    ///
    /// # Reference
    /// Trifunac MD, Brady AG (1975), *A study on the duration of strong earthquake ground motion*,
    /// Bull. Seismol. Soc. Am. 65(3), 581–626.
    pub fn significant_duration(&self, from: f64, to: f64) -> Result<f64> {
        if !(0.0..=1.0).contains(&from) || !(0.0..=1.0).contains(&to) || from >= to {
            return Err(MotionError::InvalidArgument {
                what: "significant-duration fractions (from, to)",
                value: if (0.0..=1.0).contains(&from) {
                    to
                } else {
                    from
                },
                expected: "0 <= from < to <= 1",
            });
        }
        let h = self.husid();
        let crossing = |level: f64| -> f64 {
            for k in 1..h.len() {
                if h[k] >= level {
                    let (h0, h1) = (h[k - 1], h[k]);
                    let f = if h1 > h0 {
                        (level - h0) / (h1 - h0)
                    } else {
                        0.0
                    };
                    return (k as f64 - 1.0 + f) * self.dt;
                }
            }
            self.duration()
        };
        Ok(crossing(to) - crossing(from))
    }

    /// Elastic response spectrum: `(T, Sd, Sa)` for each period `T` (s), with `Sd` the peak
    /// relative displacement (m) of a linear oscillator of damping ratio `zeta` and `Sa = ω²·Sd`
    /// the pseudo-spectral acceleration (m/s²). Exact for the piecewise-linear record
    /// (Nigam–Jennings); see [`crate::spectrum`] for details and [`Self::response_spectrum_detailed`]
    /// for the other ordinates.
    pub fn response_spectrum(&self, periods: &[f64], zeta: f64) -> Result<Vec<(f64, f64, f64)>> {
        Ok(self
            .response_spectrum_detailed(periods, zeta)?
            .into_iter()
            .map(|o| (o.period, o.sd, o.psa))
            .collect())
    }

    /// Response spectrum with all ordinates; see [`crate::spectrum`].
    pub fn response_spectrum_detailed(
        &self,
        periods: &[f64],
        zeta: f64,
    ) -> Result<Vec<SpectralOrdinate>> {
        spectrum::response_spectrum(&self.acc, self.dt, periods, zeta)
    }
}

/// `(t, |x|max)` of a sampled signal: the first index of the largest absolute value.
pub(crate) fn peak_of(x: &[f64], dt: f64) -> (f64, f64) {
    let mut best = (0usize, 0.0f64);
    for (k, &a) in x.iter().enumerate() {
        if a.abs() > best.1 {
            best = (k, a.abs());
        }
    }
    (best.0 as f64 * dt, best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ramp() -> GroundMotion {
        GroundMotion::new("r", 0.01, vec![0.0, 1.0, -3.0, 2.0, 0.5], "test").unwrap()
    }

    #[test]
    fn basics() {
        let g = ramp();
        assert_eq!(g.len(), 5);
        assert_relative_eq!(g.duration(), 0.04);
        assert_eq!(g.peak(), (0.02, 3.0));
        assert_eq!(g.scaled(2.0).acc, vec![0.0, 2.0, -6.0, 4.0, 1.0]);
        assert_relative_eq!(g.scaled_to_pga(1.5).unwrap().pga(), 1.5);
        assert_relative_eq!(g.acc_at(0.015), -1.0);
        assert_eq!(g.acc_at(-1.0), 0.0);
        assert_eq!(g.acc_at(0.04), 0.5);
        assert_eq!(g.acc_at(1.0), 0.0);
    }

    #[test]
    fn truncate_and_pad() {
        let g = ramp();
        assert_eq!(g.truncated(0.02).unwrap().acc, vec![0.0, 1.0, -3.0]);
        assert_eq!(g.truncated(0.0).unwrap().acc, vec![0.0]);
        assert_eq!(g.truncated(10.0).unwrap().len(), 5);
        let p = g.padded(0.03).unwrap();
        assert_eq!(p.len(), 8);
        assert_eq!(&p.acc[5..], &[0.0, 0.0, 0.0]);
        assert!(g.truncated(-1.0).is_err());
        assert!(g.padded(f64::NAN).is_err());
    }

    #[test]
    fn derived_sources_are_a_comma_separated_history() {
        let g = ramp()
            .scaled(2.0)
            .truncated(0.03)
            .unwrap()
            .padded(0.02)
            .unwrap()
            .resample(0.005)
            .unwrap();
        assert_eq!(
            g.source,
            "test, scaled by 2, truncated to 0.03 s, padded with 0.02 s of zeros, resampled to dt = 0.005 s"
        );
    }

    #[test]
    fn rejects_bad_values() {
        assert!(GroundMotion::new("x", 0.0, vec![1.0], "").is_err());
        assert!(GroundMotion::new("x", 0.01, vec![1.0, f64::NAN], "").is_err());
        let z = GroundMotion::new("z", 0.01, vec![0.0; 4], "").unwrap();
        assert!(z.scaled_to_pga(1.0).is_err());
        assert!(z.significant_duration(0.95, 0.05).is_err());
    }

    #[test]
    fn arias_of_sine_is_closed_form() {
        // a = A sin(2π f t) over whole periods: Ia = π/(2g) · A² · T/2.
        let (amp, f, dt) = (3.0, 2.0, 0.001);
        let n = 5000; // 5 s, 10 periods
        let acc: Vec<f64> = (0..=n)
            .map(|k| amp * (2.0 * std::f64::consts::PI * f * k as f64 * dt).sin())
            .collect();
        let g = GroundMotion::new("s", dt, acc, "").unwrap();
        let expected = std::f64::consts::PI / (2.0 * STANDARD_GRAVITY) * amp * amp * 5.0 / 2.0;
        assert_relative_eq!(g.arias_intensity(), expected, max_relative = 1e-9);
        // Uniform energy rate: D5-95 of a stationary sine is 90 % of its length.
        assert_relative_eq!(
            g.significant_duration(0.05, 0.95).unwrap(),
            4.5,
            epsilon = 2e-3
        );
        let h = g.husid();
        assert_eq!(h[0], 0.0);
        assert_relative_eq!(*h.last().unwrap(), 1.0);
    }
}
