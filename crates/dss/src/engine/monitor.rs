//! The stability verdict, sample by sample.
//!
//! A substructured test is stopped and declared unstable when
//!
//! 1. a value in the loop is not finite (NaN, infinity);
//! 2. `|e|` exceeds `limits.max_error`, or a displacement exceeds `limits.max_displacement`;
//! 3. the rig reports its stroke or force limit (`limits.stop_on_rig_limits`);
//! 4. **tracking is lost**: over a window of `limits.window` seconds the RMS error exceeds
//!    `limits.max_relative_error` times the RMS numerical displacement, with the RMS error above
//!    `limits.error_floor` (a loop oscillating on its own, as LSC does with poor estimates, keeps
//!    `|e|` comparable to the response while neither need reach the absolute limits);
//! 5. **the error grows after the excitation has ended**: once the ground motion has delivered
//!    99 % of its Arias intensity, a stable loop's error must decay with the structure's free
//!    vibration; the least-squares slope of `ln(peak |e|)` over one-second windows (at least
//!    six of them) above `limits.max_growth_rate` (1/s), with the last peak above the floor,
//!    means an unstable loop (HS with a delay beyond its critical delay grows this way).
//!
//! Beside its verdict the monitor keeps the figure the tracking check measured: the worst ratio
//! of RMS error to RMS numerical displacement over the windows it judged, and where
//! ([`Monitor::tracking`], `summary.json`'s `tracking`), so that a reader sees how far from
//! `limits.max_relative_error` a test was.
//!
//! All buffers are allocated before the test starts; [`Monitor::check`] allocates nothing but the
//! reason of a stop (formatted once, when the test stops).

use crate::config::DivergenceLimits;
use crate::outcome::{DivergenceCause, Outcome, OutcomeKind, TrackingFigure};

/// Running divergence checks of one test.
#[derive(Debug, Clone)]
pub struct Monitor {
    limits: DivergenceLimits,
    ts: f64,
    window_samples: usize,
    // tracking window
    n_in_window: usize,
    sum_e2: f64,
    sum_x2: f64,
    window_start: f64,
    // growth after the excitation
    quiet_from: f64,
    second_samples: usize,
    n_in_second: usize,
    peak_in_second: f64,
    peaks: Vec<(f64, f64)>,
    // the tracking figure
    tracking: TrackingFigure,
}

impl Monitor {
    /// A monitor for a test of `ground_acc` (one value per sample of `ts` seconds).
    pub fn new(limits: DivergenceLimits, ts: f64, ground_acc: &[f64]) -> Self {
        let quiet = quiet_index(ground_acc);
        let seconds = (ground_acc.len() as f64 * ts).ceil() as usize + 2;
        Self {
            limits,
            ts,
            window_samples: ((limits.window / ts).round() as usize).max(1),
            n_in_window: 0,
            sum_e2: 0.0,
            sum_x2: 0.0,
            window_start: 0.0,
            quiet_from: quiet as f64 * ts,
            second_samples: ((1.0 / ts).round() as usize).max(1),
            n_in_second: 0,
            peak_in_second: 0.0,
            peaks: Vec::with_capacity(seconds),
            tracking: TrackingFigure {
                max_relative_error: limits.max_relative_error,
                ..TrackingFigure::default()
            },
        }
    }

    /// Time (s) after which the excitation counts as over.
    pub fn quiet_from(&self) -> f64 {
        self.quiet_from
    }

    /// The tracking check's figure so far: the worst ratio it judged, and where.
    pub fn tracking(&self) -> TrackingFigure {
        self.tracking
    }

    /// Feed one sample (time `t`, error `e`, numerical interface displacement `x_n`);
    /// `Some(outcome)` (tracking lost, or diverged by error growth) if the test must stop.
    pub fn check(&mut self, t: f64, e: f64, x_n: f64) -> Option<Outcome> {
        let l = &self.limits;
        // Tracking.
        if self.n_in_window == 0 {
            self.window_start = t;
        }
        self.sum_e2 += e * e;
        self.sum_x2 += x_n * x_n;
        self.n_in_window += 1;
        if self.n_in_window == self.window_samples {
            let n = self.n_in_window as f64;
            let rms_e = (self.sum_e2 / n).sqrt();
            let rms_x = (self.sum_x2 / n).sqrt();
            self.n_in_window = 0;
            self.sum_e2 = 0.0;
            self.sum_x2 = 0.0;
            let tr = &mut self.tracking;
            tr.windows += 1;
            if rms_e > l.error_floor {
                let ratio = rms_e / rms_x.max(1e-300);
                tr.windows_judged += 1;
                if tr.worst_relative_error.is_none_or(|w| ratio > w) {
                    tr.worst_relative_error = Some(ratio);
                    tr.window_start_s = Some(self.window_start);
                    tr.window_end_s = Some(t + self.ts);
                }
                if rms_e > l.max_relative_error * rms_x {
                    return Some(Outcome::stopped(
                        OutcomeKind::TrackingLost,
                        t,
                        format!(
                            "tracking lost: RMS error {:.2} mm is {:.0} % of the RMS numerical displacement over [{:.1}, {:.1}] s (limits.max_relative_error = {})",
                            1e3 * rms_e,
                            100.0 * ratio,
                            self.window_start,
                            t + self.ts,
                            l.max_relative_error
                        ),
                    ));
                }
            }
        }
        // Growth after the excitation.
        if t >= self.quiet_from {
            self.peak_in_second = self.peak_in_second.max(e.abs());
            self.n_in_second += 1;
            if self.n_in_second == self.second_samples {
                let peak = self.peak_in_second;
                self.n_in_second = 0;
                self.peak_in_second = 0.0;
                if peak > 0.0 && self.peaks.len() < self.peaks.capacity() {
                    self.peaks.push((t, peak.ln()));
                }
                if self.peaks.len() >= 6 && peak > l.error_floor {
                    let slope = slope(&self.peaks);
                    if slope > l.max_growth_rate {
                        return Some(Outcome::stopped(
                            OutcomeKind::Diverged(DivergenceCause::ErrorGrowth),
                            t,
                            format!(
                                "the error grows at {slope:.3} 1/s after the excitation ended (t > {:.1} s; limits.max_growth_rate = {} 1/s)",
                                self.quiet_from, l.max_growth_rate
                            ),
                        ));
                    }
                }
            }
        }
        None
    }
}

/// Samples between the running sums [`quiet_index`] keeps.
const BLOCK: usize = 512;

/// The first sample k at which Σ_{j ≤ k} a_j² reaches 99 % of Σ a_j² (the Arias intensity
/// delivered), `ground_acc.len()` when the record is all zeros. One pass over the record keeps
/// the running sum at every [`BLOCK`]-th sample; the block where it crosses is then summed
/// again from its start: the same sums in the same order as two full passes, so the same k.
fn quiet_index(ground_acc: &[f64]) -> usize {
    let mut starts = Vec::with_capacity(ground_acc.len() / BLOCK + 1);
    let mut total = 0.0;
    for block in ground_acc.chunks(BLOCK) {
        starts.push(total);
        for a in block {
            total += a * a;
        }
    }
    if !(total > 0.0) {
        return ground_acc.len();
    }
    let target = 0.99 * total;
    // The running sum never decreases: the crossing is in the last block that starts below it.
    let b = starts.partition_point(|&s| s < target).saturating_sub(1);
    let mut acc = starts[b];
    for (k, a) in ground_acc.iter().enumerate().skip(b * BLOCK) {
        acc += a * a;
        if acc >= target {
            return k;
        }
    }
    ground_acc.len()
}

/// Least-squares slope of y against x.
fn slope(p: &[(f64, f64)]) -> f64 {
    let n = p.len() as f64;
    let mx = p.iter().map(|q| q.0).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1).sum::<f64>() / n;
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> DivergenceLimits {
        DivergenceLimits::default()
    }

    #[test]
    fn a_decaying_tail_passes_and_a_growing_one_stops() {
        let ts = 1e-3;
        let ground: Vec<f64> = (0..40_000)
            .map(|k| {
                if k < 10_000 {
                    (k as f64 * 0.01).sin()
                } else {
                    0.0
                }
            })
            .collect();
        for (rate, expect_stop) in [(-0.05, false), (0.08, true)] {
            let mut m = Monitor::new(limits(), ts, &ground);
            assert!((m.quiet_from() - 9.9).abs() < 0.2, "{}", m.quiet_from());
            let mut stopped = None;
            for k in 0..40_000 {
                let t = k as f64 * ts;
                let amp = 0.004 * (rate * (t - 10.0)).exp();
                let e = amp * (2.46 * t).sin();
                let x = 0.05 * (2.46 * t).sin();
                if let Some(r) = m.check(t, e, x) {
                    stopped = Some((t, r));
                    break;
                }
            }
            assert_eq!(stopped.is_some(), expect_stop, "rate {rate}: {stopped:?}");
            if let Some((t, r)) = stopped {
                assert_eq!(r.kind, OutcomeKind::Diverged(DivergenceCause::ErrorGrowth));
                assert!(r.reason.contains("grows"), "{r:?}");
                assert!(t > 15.0 && t < 20.0, "{t}");
            }
        }
    }

    /// The definition: two passes, the total, then the running sum up to 99 % of it.
    fn quiet_index_by_definition(g: &[f64]) -> usize {
        let total: f64 = g.iter().map(|a| a * a).sum();
        let mut acc = 0.0;
        if total > 0.0 {
            for (k, a) in g.iter().enumerate() {
                acc += a * a;
                if acc >= 0.99 * total {
                    return k;
                }
            }
        }
        g.len()
    }

    #[test]
    fn the_quiet_index_is_the_definitions() {
        let mut records: Vec<Vec<f64>> = vec![
            vec![],
            vec![0.0; 3000],
            vec![1.0],
            vec![1.0; BLOCK],
            vec![1.0; 100 * BLOCK],
            vec![f64::NAN, 1.0],
            vec![1.0, f64::INFINITY, 1.0],
        ];
        // The crossing just before, at and after block boundaries, and a decaying record.
        for n in [BLOCK - 1, BLOCK, BLOCK + 1, 3 * BLOCK + 7] {
            let mut g = vec![1e-3; 4 * BLOCK];
            g[n] = 30.0;
            records.push(g);
        }
        records.push(
            (0..40_001)
                .map(|k| (k as f64 * 0.013).sin() * (-(k as f64) * 1e-4).exp())
                .collect(),
        );
        for g in &records {
            assert_eq!(
                quiet_index(g),
                quiet_index_by_definition(g),
                "{:?}",
                &g[..g.len().min(3)]
            );
        }
    }

    #[test]
    fn lost_tracking_stops() {
        let ts = 1e-3;
        let ground = vec![1.0; 20_000];
        let mut m = Monitor::new(limits(), ts, &ground);
        let mut stopped = None;
        for k in 0..20_000 {
            let t = k as f64 * ts;
            let x = 0.05 * (2.0 * t).sin();
            // error 60 % of the response from t = 8 s on
            let e = if t < 8.0 { 0.02 * x } else { 0.6 * x };
            if let Some(r) = m.check(t, e, x) {
                stopped = Some((t, r));
                break;
            }
        }
        let (t, r) = stopped.expect("should stop");
        assert_eq!(r.kind, OutcomeKind::TrackingLost);
        assert!(r.reason.contains("tracking lost"), "{r:?}");
        assert!((t - 10.0).abs() < 0.01, "{t}");
        // The figure: the window [8, 10) s had an RMS error of 60 % of the response's; the
        // earlier windows (2 %) were below the error floor and not judged.
        let f = m.tracking();
        assert!(
            (f.worst_relative_error.unwrap() - 0.6).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.window_start_s.unwrap() - 8.0).abs() < 1e-9, "{f:?}");
        assert!((f.window_end_s.unwrap() - 10.0).abs() < 1e-9, "{f:?}");
        assert_eq!((f.windows, f.windows_judged), (5, 1));
        assert_eq!(f.max_relative_error, 0.5);
    }

    #[test]
    fn the_tracking_figure_is_kept_when_the_test_passes() {
        let ts = 1e-3;
        let ground = vec![1.0; 10_000];
        let mut m = Monitor::new(limits(), ts, &ground);
        for k in 0..10_000 {
            let t = k as f64 * ts;
            let x = 0.05 * (2.0 * t).sin();
            // 20 % in [4, 6) s, 10 % elsewhere
            let e = if (4.0..6.0).contains(&t) {
                0.2 * x
            } else {
                0.1 * x
            };
            assert!(m.check(t, e, x).is_none(), "t = {t}");
        }
        let f = m.tracking();
        assert!(
            (f.worst_relative_error.unwrap() - 0.2).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.window_start_s.unwrap() - 4.0).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn small_errors_never_stop() {
        let ts = 1e-3;
        let ground = vec![0.0; 30_000];
        let mut m = Monitor::new(limits(), ts, &ground);
        for k in 0..30_000 {
            let t = k as f64 * ts;
            // growing but below the floor
            let e = 1e-5 * (0.1 * t).exp() * (3.0 * t).sin();
            assert!(m.check(t, e, 1e-5).is_none(), "t = {t}");
        }
    }
}
