//! The RTHS benchmark's evaluation criteria J1–J9, exactly as the benchmark defines them
//! (its `F4_evaluation.m`), for any test that has a reference.
//!
//! With `x_m` the measured interface displacement (noise included), `x_t` the target (the
//! numerical substructure's interface displacement), `x_r` the reference structure's response
//! (the whole structure solved under the same ground motion, no actuator), floor 1 the interface:
//!
//! | J | definition |
//! |---|---|
//! | J1 | tracking delay (ms): the lag ℓ ∈ {0, …, 49} samples that maximises the Pearson correlation of `x_m[ℓ..]` with `x_t[..n−ℓ]`, times T |
//! | J2 | 100 · std(x_m − x_t) / std(x_t) |
//! | J3 | 100 · max\|x_m − x_t\| / max\|x_t\| |
//! | J4 | 100 · std(x_m − x_r,1) / std(x_r,1) |
//! | J5 | 100 · max\|x_m − x_r,1\| / max\|x_r,1\| |
//! | J6, J7 | 100 · std(x_n,j − x_r,j) / std(x_r,j), floors j = 2, 3 (numerical against reference) |
//! | J8, J9 | 100 · max\|x_n,j − x_r,j\| / max\|x_r,j\|, floors 2, 3 |
//!
//! std is the sample standard deviation (the mean removed; the normalisation cancels in the
//! ratios). The benchmark rounds J1 to 0.1 ms and the others to 0.01 %; dss reports them
//! unrounded. These differ from dss's own J1–J3 in [`crate::engine::metrics`] (RMS instead of
//! std, a least-squares delay refined below a sample), which stay the figures of `dss simulate`.
//! For more than three floors the floor criteria continue the pattern (`floor_std_percent`,
//! `floor_peak_percent`, one per numerical floor after the interface).
//!
//! # Reference
//! C. E. Silva, D. Gomez, A. Maghareh, S. J. Dyke, B. F. Spencer Jr. (2020), "Benchmark control
//! problem for real-time hybrid simulation", Mech. Syst. Signal Process. 135, 106381, §4
//! (evaluation criteria).

use serde::Serialize;

/// The largest lag (samples) J1 searches, as the benchmark: 0 to 49.
pub const J1_MAX_LAG: usize = 49;

/// J1–J9 of one test; `NaN` where a signal is constant or too short. Floors beyond the third are
/// in [`floor_std_percent`](Self::floor_std_percent) and
/// [`floor_peak_percent`](Self::floor_peak_percent) (which start at floor 2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Criteria {
    /// J1: tracking delay (ms).
    pub j1_ms: f64,
    /// J2: normalised std of the tracking error (%).
    pub j2_percent: f64,
    /// J3: normalised peak tracking error (%).
    pub j3_percent: f64,
    /// J4: normalised std of the interface displacement's error against the reference (%).
    pub j4_percent: f64,
    /// J5: normalised peak of the same (%).
    pub j5_percent: f64,
    /// J6: floor 2, std (%).
    pub j6_percent: f64,
    /// J7: floor 3, std (%).
    pub j7_percent: f64,
    /// J8: floor 2, peak (%).
    pub j8_percent: f64,
    /// J9: floor 3, peak (%).
    pub j9_percent: f64,
    /// 100 · std(x_n,j − x_r,j)/std(x_r,j) for floors j = 2, 3, … (J6, J7, …).
    pub floor_std_percent: Vec<f64>,
    /// 100 · max|x_n,j − x_r,j|/max|x_r,j| for floors j = 2, 3, … (J8, J9, …).
    pub floor_peak_percent: Vec<f64>,
}

/// Sample standard deviation (n − 1), NaN for fewer than two values.
pub fn std(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let (mut n, mut sum) = (0usize, 0.0);
    for v in x.clone() {
        n += 1;
        sum += v;
    }
    if n < 2 {
        return f64::NAN;
    }
    let mean = sum / n as f64;
    let ss: f64 = x.map(|v| (v - mean) * (v - mean)).sum();
    (ss / (n - 1) as f64).sqrt()
}

/// 100 · std(a − b) / std(b) over the common length. Two passes (the means, then the squared
/// deviations), each summed in four interleaved lanes so that they vectorise.
pub fn std_percent(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let (mut sd, mut sb) = ([0.0; 4], [0.0; 4]);
    for (xa, xb) in ca.clone().zip(cb.clone()) {
        for i in 0..4 {
            sd[i] += xa[i] - xb[i];
            sb[i] += xb[i];
        }
    }
    let lanes = |l: [f64; 4]| (l[0] + l[1]) + (l[2] + l[3]);
    let (mut sd, mut sb) = (lanes(sd), lanes(sb));
    for (xa, xb) in ra.iter().zip(rb) {
        sd += xa - xb;
        sb += xb;
    }
    let (md, mb) = (sd / n as f64, sb / n as f64);
    let (mut qd, mut qb) = ([0.0; 4], [0.0; 4]);
    for (xa, xb) in ca.zip(cb) {
        for i in 0..4 {
            let (d, y) = (xa[i] - xb[i] - md, xb[i] - mb);
            qd[i] += d * d;
            qb[i] += y * y;
        }
    }
    let (mut qd, mut qb) = (lanes(qd), lanes(qb));
    for (xa, xb) in ra.iter().zip(rb) {
        let (d, y) = (xa - xb - md, xb - mb);
        qd += d * d;
        qb += y * y;
    }
    // std(a − b)/std(b): the normalisation n − 1 cancels.
    if qb > 0.0 {
        100.0 * (qd / qb).sqrt()
    } else {
        f64::NAN
    }
}

/// 100 · max|a − b| / max|b| over the common length (NaN values are skipped, as `f64::max`
/// does), in four lanes.
pub fn peak_percent(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let (mut ld, mut lp) = ([0.0_f64; 4], [0.0_f64; 4]);
    for (xa, xb) in ca.zip(cb) {
        for i in 0..4 {
            ld[i] = ld[i].max((xa[i] - xb[i]).abs());
            lp[i] = lp[i].max(xb[i].abs());
        }
    }
    let lanes = |l: [f64; 4]| l[0].max(l[1]).max(l[2].max(l[3]));
    let (mut d, mut p) = (lanes(ld), lanes(lp));
    for (xa, xb) in ra.iter().zip(rb) {
        d = d.max((xa - xb).abs());
        p = p.max(xb.abs());
    }
    if p > 0.0 { 100.0 * d / p } else { f64::NAN }
}

/// Sum of a slice in four interleaved lanes (vectorises; the lanes added at the end).
fn lane_sum(a: &[f64]) -> f64 {
    let mut l = [0.0; 4];
    let chunks = a.chunks_exact(4);
    let rest: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for i in 0..4 {
            l[i] += c[i];
        }
    }
    (l[0] + l[1]) + (l[2] + l[3]) + rest
}

/// Pearson correlation of two equally long slices (NaN if either is constant). The sums run in
/// four interleaved lanes, so that they vectorise (J1 computes 50 of them over a whole test).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let (a, b) = (&a[..n], &b[..n]);
    let ma = lane_sum(a) / n as f64;
    let mb = lane_sum(b) / n as f64;
    let (mut sab, mut saa, mut sbb) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (xa, xb) in ca.zip(cb) {
        for i in 0..4 {
            let (x, y) = (xa[i] - ma, xb[i] - mb);
            sab[i] += x * y;
            saa[i] += x * x;
            sbb[i] += y * y;
        }
    }
    let lanes = |l: [f64; 4]| (l[0] + l[1]) + (l[2] + l[3]);
    let (mut sab, mut saa, mut sbb) = (lanes(sab), lanes(saa), lanes(sbb));
    for (xa, xb) in ra.iter().zip(rb) {
        let (x, y) = (xa - ma, xb - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        f64::NAN
    }
}

/// J1 (ms): the lag 0…[`J1_MAX_LAG`] samples of `measured` behind `target` with the largest
/// correlation, times `ts`. The first maximum wins a tie; NaN when no lag has a correlation.
///
/// The same Pearson correlations as [`correlation`] of `measured[ℓ..n]` with `target[..n−ℓ]`, in
/// one multiply-add per sample and lag: both signals are centred once on their whole-record
/// means (a correlation does not change with a shift), the sums and sums of squares of each
/// window follow from the totals by removing the ℓ samples a lag leaves out, and only the cross
/// sums are accumulated per lag (four lags per pass over the data, four lanes each, so that it
/// vectorises). The window's own mean is then removed algebraically
/// (Σ(x−x̄)(y−ȳ) = Σxy − Σx Σy / m), which is exact up to round-off because the centred window
/// sums are small. A window whose variance is below 1e-12 of its sum of squares counts as
/// constant (no correlation), where the two-pass form would see round-off.
pub fn j1_ms(target: &[f64], measured: &[f64], ts: f64) -> f64 {
    let n = target.len().min(measured.len());
    if n < 2 {
        return f64::NAN;
    }
    let max_lag = J1_MAX_LAG.min(n - 2);
    let ma = lane_sum(&measured[..n]) / n as f64;
    let mb = lane_sum(&target[..n]) / n as f64;
    let a: Vec<f64> = measured[..n].iter().map(|x| x - ma).collect();
    let b: Vec<f64> = target[..n].iter().map(|x| x - mb).collect();
    let sq = |x: &[f64]| {
        let mut l = [0.0; 4];
        let c = x.chunks_exact(4);
        let rest: f64 = c.remainder().iter().map(|v| v * v).sum();
        for q in c {
            for i in 0..4 {
                l[i] += q[i] * q[i];
            }
        }
        (l[0] + l[1]) + (l[2] + l[3]) + rest
    };
    let cross = lagged_dots(&a, &b, max_lag);
    let (mut sa, mut saa) = (lane_sum(&a), sq(&a));
    let (mut sb, mut sbb) = (lane_sum(&b), sq(&b));
    let mut best = (f64::NAN, f64::NEG_INFINITY);
    for (lag, &sab) in cross.iter().enumerate() {
        let m = n - lag;
        if lag > 0 {
            // Window a[lag..n] loses a[lag − 1]; window b[..m] loses b[m].
            let (x, y) = (a[lag - 1], b[m]);
            sa -= x;
            saa -= x * x;
            sb -= y;
            sbb -= y * y;
        }
        let mf = m as f64;
        let va = saa - sa * sa / mf;
        let vb = sbb - sb * sb / mf;
        let cov = sab - sa * sb / mf;
        if va > 1e-12 * saa && vb > 1e-12 * sbb {
            let r = cov / (va * vb).sqrt();
            if r > best.1 {
                best = (lag as f64, r);
            }
        }
    }
    1e3 * best.0 * ts
}

/// `Σ_k a[k + ℓ]·b[k]` over k < n − ℓ for ℓ = 0…`max_lag` (n = len(a) = len(b)): four lags per
/// pass, each summed in four interleaved lanes.
fn lagged_dots(a: &[f64], b: &[f64], max_lag: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    let mut out = vec![0.0; max_lag + 1];
    let mut lag = 0;
    while lag <= max_lag {
        let lags = (max_lag + 1 - lag).min(4);
        // The common length of the `lags` windows: the shortest, that of the largest lag.
        let m = n - (lag + lags - 1);
        let mut acc = [[0.0; 4]; 4];
        let chunks = m / 4;
        for c in 0..chunks {
            let k = 4 * c;
            let bb = &b[k..k + 4];
            for (j, acc_j) in acc.iter_mut().enumerate().take(lags) {
                let aa = &a[k + lag + j..k + lag + j + 4];
                for i in 0..4 {
                    acc_j[i] += aa[i] * bb[i];
                }
            }
        }
        for (j, acc_j) in acc.iter().enumerate().take(lags) {
            let l = lag + j;
            let mut s = (acc_j[0] + acc_j[1]) + (acc_j[2] + acc_j[3]);
            // The tail: the rest of the common length, then what this lag has beyond it.
            for k in 4 * chunks..n - l {
                s += a[k + l] * b[k];
            }
            out[l] = s;
        }
        lag += lags;
    }
    out
}

impl Criteria {
    /// The criteria of one test: `measured` the interface displacement x_m, `target` the
    /// numerical interface displacement x_t, `numerical_floors[j]` the numerical displacement
    /// of floor j + 2 (floors after the interface), `reference[j]` the reference's floor j + 1
    /// (`reference[0]` the interface floor). Signals are cut to the shortest.
    pub fn evaluate(
        measured: &[f64],
        target: &[f64],
        numerical_floors: &[&[f64]],
        reference: &[&[f64]],
        ts: f64,
    ) -> Self {
        let nan = f64::NAN;
        let (j4, j5) = match reference.first() {
            Some(r1) => (std_percent(measured, r1), peak_percent(measured, r1)),
            None => (nan, nan),
        };
        let mut floor_std = Vec::new();
        let mut floor_peak = Vec::new();
        for (j, xn) in numerical_floors.iter().enumerate() {
            match reference.get(j + 1) {
                Some(r) => {
                    floor_std.push(std_percent(xn, r));
                    floor_peak.push(peak_percent(xn, r));
                }
                None => break,
            }
        }
        let at = |v: &Vec<f64>, i: usize| v.get(i).copied().unwrap_or(nan);
        Criteria {
            j1_ms: j1_ms(target, measured, ts),
            j2_percent: std_percent(measured, target),
            j3_percent: peak_percent(measured, target),
            j4_percent: j4,
            j5_percent: j5,
            j6_percent: at(&floor_std, 0),
            j7_percent: at(&floor_std, 1),
            j8_percent: at(&floor_peak, 0),
            j9_percent: at(&floor_peak, 1),
            floor_std_percent: floor_std,
            floor_peak_percent: floor_peak,
        }
    }

    /// J1…J9 in order.
    pub fn as_array(&self) -> [f64; 9] {
        [
            self.j1_ms,
            self.j2_percent,
            self.j3_percent,
            self.j4_percent,
            self.j5_percent,
            self.j6_percent,
            self.j7_percent,
            self.j8_percent,
            self.j9_percent,
        ]
    }

    /// Column names of [`as_array`](Self::as_array), with units.
    pub const NAMES: [&'static str; 9] = [
        "J1_ms", "J2_pct", "J3_pct", "J4_pct", "J5_pct", "J6_pct", "J7_pct", "J8_pct", "J9_pct",
    ];
}

/// J4–J9 of a test against its monolithic reference, as `summary.json` (`vs_reference`) and the
/// text report of `dss simulate` and `dss run` give them: J4 and J5 compare the measured
/// interface displacement with the reference's, J6–J9 the numerical substructure's other floors
/// (its DOFs but the interface, in order: `floor_dofs`) with the reference's same DOFs. A
/// criterion of a floor that the structure does not have is `null`; a reference that failed
/// counts up to its last step.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct VsReference {
    /// J4: 100 · std(x_p − x_ref) / std(x_ref) at the interface (%).
    pub J4_percent: f64,
    /// J5: 100 · max|x_p − x_ref| / max|x_ref| at the interface (%).
    pub J5_percent: f64,
    /// J6: the first floor after the interface, std (%).
    pub J6_percent: Option<f64>,
    /// J7: the second floor after the interface, std (%).
    pub J7_percent: Option<f64>,
    /// J8: the first floor after the interface, peak (%).
    pub J8_percent: Option<f64>,
    /// J9: the second floor after the interface, peak (%).
    pub J9_percent: Option<f64>,
    /// The numerical DOFs (0-based) of J6/J8, J7/J9 and the floors beyond (in
    /// `floor_std_percent`, `floor_peak_percent`).
    pub floor_dofs: Vec<usize>,
    /// 100 · std(x_j − x_ref,j) / std(x_ref,j) of every floor of `floor_dofs` (%).
    pub floor_std_percent: Vec<f64>,
    /// 100 · max|x_j − x_ref,j| / max|x_ref,j| of every floor of `floor_dofs` (%).
    pub floor_peak_percent: Vec<f64>,
}

impl VsReference {
    /// The criteria of a test: `measured` the measured interface displacement, `displacement(j)`
    /// the numerical substructure's DOF j, `reference(j)` the reference's, for `dofs` DOFs with
    /// the interface at `interface`.
    pub fn evaluate(
        measured: &[f64],
        interface: usize,
        dofs: usize,
        displacement: impl Fn(usize) -> Vec<f64>,
        reference: impl Fn(usize) -> Vec<f64>,
    ) -> Self {
        let floor_dofs: Vec<usize> = (0..dofs).filter(|&j| j != interface).collect();
        let r1 = reference(interface);
        let floors: Vec<(Vec<f64>, Vec<f64>)> = floor_dofs
            .iter()
            .map(|&j| (displacement(j), reference(j)))
            .collect();
        let floor_std: Vec<f64> = floors.iter().map(|(x, r)| std_percent(x, r)).collect();
        let floor_peak: Vec<f64> = floors.iter().map(|(x, r)| peak_percent(x, r)).collect();
        VsReference {
            J4_percent: std_percent(measured, &r1),
            J5_percent: peak_percent(measured, &r1),
            J6_percent: floor_std.first().copied(),
            J7_percent: floor_std.get(1).copied(),
            J8_percent: floor_peak.first().copied(),
            J9_percent: floor_peak.get(1).copied(),
            floor_dofs,
            floor_std_percent: floor_std,
            floor_peak_percent: floor_peak,
        }
    }

    /// `J4 = … %, J5 = … %` and J6–J9 where the floors exist, for the text report.
    pub fn text(&self) -> String {
        let mut out = format!(
            "J4 = {:.2} %, J5 = {:.2} %",
            self.J4_percent, self.J5_percent
        );
        for (name, v) in self.floors() {
            out.push_str(&format!(", {name} = {v:.2} %"));
        }
        out
    }

    /// J6–J9 by name, those the structure has.
    pub fn floors(&self) -> impl Iterator<Item = (&'static str, f64)> {
        [
            ("J6", self.J6_percent),
            ("J7", self.J7_percent),
            ("J8", self.J8_percent),
            ("J9", self.J9_percent),
        ]
        .into_iter()
        .filter_map(|(name, v)| v.map(|v| (name, v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic pair computed by hand: x_t = [0, 1, 0, −1, 0, 1, 0, −1] (mean 0, Σx² = 4,
    /// std = √(4/7)), x_m = x_t + [0.1, 0, 0, 0, 0, 0, 0, 0]: the error has mean 0.0125 and
    /// Σ(d − d̄)² = 0.1² − 8·0.0125² = 0.00875, std = √(0.00875/7); J2 = 100·√(0.00875/4) =
    /// 4.6771 %; J3 = 100·0.1/1 = 10 %.
    #[test]
    fn j2_j3_by_hand() {
        let xt = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0];
        let mut xm = xt;
        xm[0] += 0.1;
        let c = Criteria::evaluate(&xm, &xt, &[], &[], 1e-3);
        assert!((c.j2_percent - 100.0 * (0.00875_f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!((c.j3_percent - 10.0).abs() < 1e-12);
        assert!(c.j4_percent.is_nan());
    }

    /// J4–J9 by hand: r1 = 2·x_t, so x_m − r1 = [0.1, −1, 0, 1, 0, −1, 0, 1] (mean 0.0125,
    /// Σ(d − d̄)² = 4.01 − 8·0.0125² = 4.00875; std(r1)² = 16/7), J4 = 100·√(4.00875/16),
    /// J5 = 100·1/2. Floor 2: r2 = [0, 1, …, 7], x_n2 = r2 + 0.8 at the last sample (Σ(d − d̄)² =
    /// 0.64 − 8·0.1² = 0.56, Σ(r2 − 3.5)² = 42): J6 = 100·√(0.56/42), J8 = 100·0.8/7. Floor 3:
    /// r3 = r2, x_n3 = −r2: J7 = J9 = 200.
    #[test]
    fn j4_to_j9_by_hand() {
        let xt = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0];
        let mut xm = xt;
        xm[0] += 0.1;
        let r1: Vec<f64> = xt.iter().map(|v| 2.0 * v).collect();
        let r2: Vec<f64> = (0..8).map(f64::from).collect();
        let mut xn2 = r2.clone();
        xn2[7] += 0.8;
        let xn3: Vec<f64> = r2.iter().map(|v| -v).collect();
        let c = Criteria::evaluate(&xm, &xt, &[&xn2, &xn3], &[&r1, &r2, &r2], 1e-3);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-10 * b.abs().max(1.0);
        assert!(
            close(c.j4_percent, 100.0 * (4.00875_f64 / 16.0).sqrt()),
            "{c:?}"
        );
        assert!(close(c.j5_percent, 50.0));
        assert!(close(c.j6_percent, 100.0 * (0.56_f64 / 42.0).sqrt()));
        assert!(close(c.j8_percent, 100.0 * 0.8 / 7.0));
        assert!(close(c.j7_percent, 200.0));
        assert!(close(c.j9_percent, 200.0));
        assert_eq!(c.floor_std_percent.len(), 2);
    }

    /// The summary's form: the interface is DOF 1 of three, so J6/J8 are DOF 0 and J7/J9 DOF 2;
    /// the same hand values as `j4_to_j9_by_hand`. With two DOFs J7 and J9 are absent.
    #[test]
    fn vs_reference_names_the_floors_after_the_interface() {
        let xt = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0];
        let mut xm = xt;
        xm[0] += 0.1;
        let r2: Vec<f64> = (0..8).map(f64::from).collect();
        let mut xn2 = r2.clone();
        xn2[7] += 0.8;
        let xn3: Vec<f64> = r2.iter().map(|v| -v).collect();
        let numerical = |j: usize| match j {
            0 => xn2.clone(),
            2 => xn3.clone(),
            _ => xt.to_vec(),
        };
        let reference = |j: usize| match j {
            1 => xt.iter().map(|v| 2.0 * v).collect(),
            _ => r2.clone(),
        };
        let v = VsReference::evaluate(&xm, 1, 3, numerical, reference);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-10 * b.abs().max(1.0);
        assert!(close(v.J4_percent, 100.0 * (4.00875_f64 / 16.0).sqrt()));
        assert!(close(v.J5_percent, 50.0));
        assert!(close(
            v.J6_percent.unwrap(),
            100.0 * (0.56_f64 / 42.0).sqrt()
        ));
        assert!(close(v.J8_percent.unwrap(), 100.0 * 0.8 / 7.0));
        assert!(close(v.J7_percent.unwrap(), 200.0) && close(v.J9_percent.unwrap(), 200.0));
        assert_eq!(v.floor_dofs, [0, 2]);
        assert!(v.text().contains("J9 = 200.00 %"), "{}", v.text());
        let two = VsReference::evaluate(&xm, 1, 2, numerical, reference);
        assert_eq!((two.J7_percent, two.J9_percent), (None, None));
        assert!(two.J6_percent.is_some() && !two.text().contains("J7"));
    }

    /// The one-pass J1 picks the lag the two-pass correlations of [`correlation`] pick, on
    /// noisy delayed signals of several lengths (tails of every remainder mod 4, records
    /// shorter than the lag range) with offsets far from zero.
    #[test]
    fn j1_is_the_argmax_of_the_two_pass_correlations() {
        let two_pass = |xt: &[f64], xm: &[f64], ts: f64| {
            let n = xt.len().min(xm.len());
            let mut best = (f64::NAN, f64::NEG_INFINITY);
            for lag in 0..=J1_MAX_LAG.min(n.saturating_sub(2)) {
                let r = correlation(&xm[lag..n], &xt[..n - lag]);
                if r > best.1 {
                    best = (lag as f64, r);
                }
            }
            1e3 * best.0 * ts
        };
        let mut u = 0x2545_F491_4F6C_DD1D_u64;
        let mut rand = move || {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            (u >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let ts = 1.0 / 4096.0;
        for (n, delay, offset) in [
            (3usize, 0usize, 0.0),
            (17, 2, 1.0),
            (49, 5, -3.0),
            (501, 7, 0.2),
            (2002, 11, 5.0),
            (4003, 23, -0.01),
            (10_000, 40, 0.0),
        ] {
            let xt: Vec<f64> = (0..n)
                .map(|k| {
                    let t = k as f64 * ts;
                    (40.0 * t).sin() + 0.5 * (97.0 * t * t).cos() + 0.3 * rand() + offset
                })
                .collect();
            let xm: Vec<f64> = (0..n)
                .map(|k| xt[k.saturating_sub(delay)] + 0.05 * rand() + 0.01)
                .collect();
            assert_eq!(j1_ms(&xt, &xm, ts), two_pass(&xt, &xm, ts), "n = {n}");
        }
        // Constant signals have no correlation.
        assert!(j1_ms(&[0.1; 100], &[0.1; 100], ts).is_nan());
        assert!(j1_ms(&[1.0], &[1.0], ts).is_nan());
    }

    /// A pure delay of 3 samples of a signal without periodicity over the window is found.
    #[test]
    fn j1_finds_a_pure_delay() {
        let ts = 1.0 / 4096.0;
        let xt: Vec<f64> = (0..2000)
            .map(|k| {
                let t = k as f64 * ts;
                (7.0 * t * t + 3.0 * t).sin() * (1.0 + t)
            })
            .collect();
        let mut xm = vec![0.0; 3];
        xm.extend_from_slice(&xt[..xt.len() - 3]);
        let j1 = j1_ms(&xt, &xm, ts);
        assert!((j1 - 3e3 * ts).abs() < 1e-12, "{j1}");
    }
}
