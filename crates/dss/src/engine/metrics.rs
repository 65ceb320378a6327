//! Evaluation criteria of a substructured test.
//!
//! * `max |e|`, the largest synchronisation error between the numerical and physical interface
//!   displacements (the paper's figure of merit: 0.5 mm for NLSC, 1.2 mm for LSC);
//! * the RTHS benchmark's criteria (Silva et al. 2020), with the numerical displacement `x_n` as the
//!   target and the measured `x_p` as the achieved displacement:
//!   `J1`, the delay of `x_p` behind `x_n` (ms): the least-squares shift between them (the
//!   cross-correlation peak, unbiased by the records' ends), refined to a fraction of a sample;
//!   `J2 = 100·sqrt(Σ(x_p − x_n)² / Σ x_n²)`, the normalised RMS tracking error (%);
//!   `J3 = 100·max|x_p − x_n| / max|x_n|`, the normalised peak tracking error (%);
//! * the error of the substructured response against the monolithic emulated system;
//! * the share of samples whose command the rig's D/A converter saturated
//!   ([`command_saturated_samples`], [`command_saturated_fraction`]).
//!
//! # Reference
//! Silva, C. E., Gomez, D., Maghareh, A., Dyke, S. J., Spencer, B. F. (2020), *Benchmark control
//! problem for real-time hybrid simulation*, Mech. Syst. Signal Process. 135, 106381.

/// Samples of a `rig_status` column (the rig's flags as numbers) that carry the rig's
/// `COMMAND_SATURATION`: the command the rig was given before that measurement was saturated by
/// its D/A converter.
pub fn command_saturated_samples(status: &[f64]) -> usize {
    let bit = f64::from(dss_rig::RigStatus::COMMAND_SATURATION.0);
    status
        .iter()
        // The flags are exact integers below 2^32: bit 7 is set when ⌊s / 128⌋ is odd.
        .filter(|s| s.is_finite() && (s.div_euclid(bit) as u64) % 2 == 1)
        .count()
}

/// [`command_saturated_samples`] over the samples of `status` (0 for none).
pub fn command_saturated_fraction(status: &[f64]) -> f64 {
    if status.is_empty() {
        0.0
    } else {
        command_saturated_samples(status) as f64 / status.len() as f64
    }
}

/// Largest absolute value, ignoring NaN (0 for an empty slice).
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter()
        .filter(|v| !v.is_nan())
        .fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// `J2` (%): normalised RMS of `measured − target`.
pub fn j2_percent(target: &[f64], measured: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (t, m) in target.iter().zip(measured) {
        num += (m - t) * (m - t);
        den += t * t;
    }
    if den > 0.0 {
        100.0 * (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// `J3` (%): peak of `measured − target` over the peak of `target`.
pub fn j3_percent(target: &[f64], measured: &[f64]) -> f64 {
    let peak = max_abs(target);
    let err = target
        .iter()
        .zip(measured)
        .fold(0.0_f64, |m, (t, x)| m.max((x - t).abs()));
    if peak > 0.0 {
        100.0 * err / peak
    } else {
        f64::NAN
    }
}

/// `J1` (ms): the delay of `measured` behind `target` (positive when it lags), searched within
/// `±max_lag_s`: the shift `l` that minimises `Σ_k (measured[k+l] − target[k])²` over a fixed window
/// of `k` (the least-squares form of the cross-correlation peak, which is not biased by the
/// records' changing energy near their ends), refined to a fraction of a sample by a parabola
/// through the minimum.
pub fn j1_ms(target: &[f64], measured: &[f64], ts: f64, max_lag_s: f64) -> f64 {
    let n = target.len().min(measured.len());
    let max_lag = (max_lag_s / ts).round() as usize;
    if n < 2 * max_lag + 3 {
        return f64::NAN;
    }
    let window = max_lag..n - max_lag;
    let cost = |lag: isize| -> f64 {
        window
            .clone()
            .map(|k| {
                let d = measured[(k as isize + lag) as usize] - target[k];
                d * d
            })
            .sum()
    };
    let values: Vec<f64> = (-(max_lag as isize)..=max_lag as isize).map(cost).collect();
    j1_from_costs(&values, ts)
}

/// The delay (ms) at the least of `values[i]` = cost of the lag `i − max_lag` samples, refined by
/// a parabola through the minimum (NaN if a cost is not finite).
fn j1_from_costs(values: &[f64], ts: f64) -> f64 {
    if values.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    let max_lag = (values.len() / 2) as f64;
    let (imin, _) =
        values.iter().enumerate().fold(
            (0, f64::INFINITY),
            |(bi, bv), (i, &v)| if v < bv { (i, v) } else { (bi, bv) },
        );
    let mut lag = imin as f64 - max_lag;
    if imin > 0 && imin + 1 < values.len() {
        let (y0, y1, y2) = (values[imin - 1], values[imin], values[imin + 1]);
        let den = y0 - 2.0 * y1 + y2;
        if den > 0.0 {
            lag += 0.5 * (y0 - y2) / den;
        }
    }
    1e3 * lag * ts
}

/// Largest `|a − b|` over the common length (NaN-aware).
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .filter(|v| !v.is_nan())
        .fold(0.0_f64, f64::max)
}

/// [`j1_ms`] one sample at a time: the costs of every lag, summed in the same order over the
/// same window as the record-based function, from a ring of the last `2·max_lag + 1` measured
/// and `max_lag + 1` target values. Each sample costs `2·max_lag + 1` multiply-adds; the buffers
/// are allocated once.
#[derive(Debug, Clone)]
pub struct StreamingJ1 {
    max_lag: usize,
    ts: f64,
    /// The measured values, each stored twice (at `j mod N` and `j mod N + N`), so that the
    /// last N are one contiguous slice.
    measured: Vec<f64>,
    target: Vec<f64>,
    costs: Vec<f64>,
    n: usize,
}

impl StreamingJ1 {
    /// Search within `±max_lag_s` at the sample time `ts`.
    pub fn new(ts: f64, max_lag_s: f64) -> Self {
        let max_lag = (max_lag_s / ts).round() as usize;
        let width = 2 * max_lag + 1;
        Self {
            max_lag,
            ts,
            measured: vec![0.0; 2 * width],
            target: vec![0.0; max_lag + 1],
            costs: vec![0.0; width],
            n: 0,
        }
    }

    /// Feed sample j (`target[j]`, `measured[j]`).
    pub fn push(&mut self, target: f64, measured: f64) {
        let (l, j) = (self.max_lag, self.n);
        let width = 2 * l + 1;
        self.measured[j % width] = measured;
        self.measured[j % width + width] = measured;
        self.target[j % (l + 1)] = target;
        self.n += 1;
        if j >= 2 * l {
            // The term k = j − l: measured[k + lag] for lag = −l..=l is measured[j − 2l..=j].
            let k = j - l;
            let tk = self.target[k % (l + 1)];
            let start = (j - 2 * l) % width;
            for (c, &m) in self
                .costs
                .iter_mut()
                .zip(&self.measured[start..start + width])
            {
                let d = m - tk;
                *c += d * d;
            }
        }
    }

    /// J1 (ms) of the samples fed so far (NaN for fewer than `2·max_lag + 3`).
    pub fn value(&self) -> f64 {
        if self.n < 2 * self.max_lag + 3 {
            return f64::NAN;
        }
        j1_from_costs(&self.costs, self.ts)
    }
}

/// The evaluation criteria of a test, accumulated one row at a time (a
/// [`RowSink`](super::RowSink) for [`run_into`](super::run_into)): max |e|, J2, J3, the peaks of
/// x_n, x_p, f_p, u and the storey drifts, and J1 when asked for. The same values as the
/// record-based functions of this module on the full record, without keeping it.
#[derive(Debug, Clone)]
pub struct Streaming {
    drift_at: usize,
    steps: usize,
    max_abs_e: f64,
    j2_num: f64,
    j2_den: f64,
    max_abs_diff: f64,
    peak_x_n: f64,
    peak_x_p: f64,
    peak_f_p: f64,
    peak_u: f64,
    peak_drift: Vec<f64>,
    j1: Option<StreamingJ1>,
}

fn peak(m: &mut f64, v: f64) {
    if !v.is_nan() {
        *m = m.max(v.abs());
    }
}

impl Streaming {
    /// An accumulator for the rows of a test of `layout`; `j1 = Some((ts, max_lag_s))` also
    /// accumulates J1 (costs `2·max_lag + 1` multiply-adds per sample).
    pub fn new(layout: super::Layout, j1: Option<(f64, f64)>) -> Self {
        Self {
            drift_at: super::record::FIXED.len() + 2 * layout.dofs,
            steps: 0,
            max_abs_e: 0.0,
            j2_num: 0.0,
            j2_den: 0.0,
            max_abs_diff: 0.0,
            peak_x_n: 0.0,
            peak_x_p: 0.0,
            peak_f_p: 0.0,
            peak_u: 0.0,
            peak_drift: vec![0.0; layout.storeys],
            j1: j1.map(|(ts, lag)| StreamingJ1::new(ts, lag)),
        }
    }

    /// Rows taken.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// max |e| (m), as [`max_abs`] of the `e_m` channel.
    pub fn max_abs_error_m(&self) -> f64 {
        self.max_abs_e
    }

    /// [`j1_ms`] of x_p behind x_n (NaN without J1).
    pub fn j1_ms(&self) -> f64 {
        self.j1.as_ref().map_or(f64::NAN, StreamingJ1::value)
    }

    /// [`j2_percent`] of x_p against x_n.
    pub fn j2_percent(&self) -> f64 {
        if self.j2_den > 0.0 {
            100.0 * (self.j2_num / self.j2_den).sqrt()
        } else {
            f64::NAN
        }
    }

    /// [`j3_percent`] of x_p against x_n.
    pub fn j3_percent(&self) -> f64 {
        if self.peak_x_n > 0.0 {
            100.0 * self.max_abs_diff / self.peak_x_n
        } else {
            f64::NAN
        }
    }

    /// Peaks |x_n|, |x_p| (m), |f_p| (N), |u| (m).
    pub fn peaks(&self) -> [f64; 4] {
        [self.peak_x_n, self.peak_x_p, self.peak_f_p, self.peak_u]
    }

    /// Peak |drift| of each storey (m).
    pub fn peak_drift_m(&self) -> &[f64] {
        &self.peak_drift
    }
}

impl super::RowSink for Streaming {
    fn push_row(&mut self, row: &[f64]) {
        use super::ch;
        let (x_n, x_p) = (row[ch::X_N], row[ch::X_P]);
        self.steps += 1;
        peak(&mut self.max_abs_e, row[ch::E]);
        self.j2_num += (x_p - x_n) * (x_p - x_n);
        self.j2_den += x_n * x_n;
        self.max_abs_diff = self.max_abs_diff.max((x_p - x_n).abs());
        peak(&mut self.peak_x_n, x_n);
        peak(&mut self.peak_x_p, x_p);
        peak(&mut self.peak_f_p, row[ch::F_P]);
        peak(&mut self.peak_u, row[ch::U]);
        for (p, &d) in self.peak_drift.iter_mut().zip(&row[self.drift_at..]) {
            peak(p, d);
        }
        if let Some(j1) = &mut self.j1 {
            j1.push(x_n, x_p);
        }
    }
}

/// Only max |e| of a test, one row at a time (a [`RowSink`](super::RowSink) for
/// [`run_into`](super::run_into)): what a row of `dss sweep` needs of its virtual test, with
/// nothing else accumulated. The same value as [`Streaming::max_abs_error_m`] and as
/// [`max_abs`] of the `e_m` channel of the full record.
#[derive(Debug, Clone, Copy, Default)]
pub struct MaxAbsError {
    max: f64,
    steps: usize,
}

impl MaxAbsError {
    /// Nothing taken yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// max |e| (m) of the rows taken (NaN ignored; 0 for none).
    pub fn max_abs_error_m(&self) -> f64 {
        self.max
    }

    /// Rows taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
}

impl super::RowSink for MaxAbsError {
    #[inline]
    fn push_row(&mut self, row: &[f64]) {
        self.steps += 1;
        peak(&mut self.max, row[super::ch::E]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturated_commands_are_counted_from_the_flag_alone() {
        let sat = f64::from(dss_rig::RigStatus::COMMAND_SATURATION.0);
        let valve = f64::from(dss_rig::RigStatus::VALVE_SATURATION.0);
        let link = f64::from(dss_rig::RigStatus::LINK_FAULT.0);
        let col = [
            0.0,
            sat,
            sat + valve,
            valve,
            link,
            256.0,
            256.0 + sat,
            f64::NAN,
        ];
        assert_eq!(command_saturated_samples(&col), 3);
        assert_eq!(command_saturated_fraction(&col), 3.0 / 8.0);
        assert_eq!(command_saturated_fraction(&[]), 0.0);
        assert_eq!(command_saturated_samples(&[0.0; 5]), 0);
    }

    #[test]
    fn j1_recovers_a_known_delay() {
        let ts = 1e-3;
        let n = 8000;
        // A broadband-ish target: sum of incommensurate sines.
        let f = |t: f64| (2.0 * t).sin() + 0.5 * (7.3 * t).sin() + 0.2 * (23.0 * t + 1.0).sin();
        let target: Vec<f64> = (0..n).map(|k| f(k as f64 * ts)).collect();
        for delay in [0.0, 0.006, 0.0125] {
            let measured: Vec<f64> = (0..n).map(|k| f(k as f64 * ts - delay)).collect();
            let j1 = j1_ms(&target, &measured, ts, 0.1);
            assert!(
                (j1 - 1e3 * delay).abs() < 0.05,
                "delay {delay}: J1 = {j1} ms"
            );
        }
    }

    #[test]
    fn j2_j3_closed_forms() {
        let target = [1.0, -2.0, 3.0, -4.0];
        let measured = [1.1, -2.0, 2.7, -4.0];
        let j2 = j2_percent(&target, &measured);
        let want = 100.0 * ((0.01 + 0.09) / 30.0_f64).sqrt();
        assert!((j2 - want).abs() < 1e-12);
        assert!((j3_percent(&target, &measured) - 100.0 * 0.3 / 4.0).abs() < 1e-12);
        assert!(j2_percent(&[0.0; 3], &[1.0; 3]).is_nan());
    }

    #[test]
    fn streaming_j1_sums_the_same_costs() {
        let ts = 1e-3;
        let f = |t: f64| (2.0 * t).sin() + 0.3 * (11.0 * t).sin();
        for n in [150, 203, 204, 5000] {
            let target: Vec<f64> = (0..n).map(|k| f(k as f64 * ts)).collect();
            let measured: Vec<f64> = (0..n).map(|k| f(k as f64 * ts - 0.0042)).collect();
            let mut s = StreamingJ1::new(ts, 0.1);
            for (t, m) in target.iter().zip(&measured) {
                s.push(*t, *m);
            }
            let full = j1_ms(&target, &measured, ts, 0.1);
            assert!(
                full.to_bits() == s.value().to_bits() || (full.is_nan() && s.value().is_nan()),
                "n = {n}: {full} vs {}",
                s.value()
            );
        }
    }

    #[test]
    fn max_abs_error_is_the_streaming_and_the_record_figure() {
        use super::super::{Layout, RowSink, ch};
        let layout = Layout {
            dofs: 1,
            storeys: 1,
        };
        let width = super::super::record::FIXED.len() + 4;
        let mut full = Streaming::new(layout, None);
        let mut only = MaxAbsError::new();
        let mut e = Vec::new();
        for k in 0..500 {
            let mut row = vec![0.0; width];
            row[ch::E] = match k {
                17 => f64::NAN,
                // The largest, negative.
                301 => -2.5e-3,
                _ => 1e-3 * (k as f64 * 0.05).sin(),
            };
            e.push(row[ch::E]);
            full.push_row(&row);
            only.push_row(&row);
        }
        assert_eq!(only.steps(), 500);
        assert_eq!(only.max_abs_error_m(), 2.5e-3);
        assert_eq!(only.max_abs_error_m(), full.max_abs_error_m());
        assert_eq!(only.max_abs_error_m(), max_abs(&e));
        assert_eq!(MaxAbsError::new().max_abs_error_m(), 0.0);
    }

    #[test]
    fn max_abs_ignores_nan() {
        assert_eq!(max_abs(&[1.0, f64::NAN, -3.0]), 3.0);
        assert_eq!(max_abs_diff(&[1.0, 2.0], &[1.5, f64::NAN]), 0.5);
    }
}
