//! One run of the benchmark, lean: the engine's loop ([`dss::engine::run_into`]) over the
//! input's ground motion prepared once per input, into a sink that keeps only the channels the
//! evaluation reads ([`Kept`]), then J1–J9, J2's noise floor, the command's roughness, its peak,
//! the fraction of it saturated by the D/A converter and the peak force from them.
//!
//! `dss simulate` ([`dss::simulation::simulate`]) runs the same loop with the same controller,
//! numerical substructure and rig built by the same functions; what it adds and the benchmark
//! does not use is skipped here: reading and resampling the record file for every run, a
//! [`dss::engine::Record`] of every channel (≈ 25 × 8 B per sample), and dss's own summary,
//! whose J1 (a least-squares delay over ±0.1 s, 819 lags at 4096 Hz) was half of a run's time.
//! The criteria are computed from the same samples by the same functions, so the figures are
//! the ones the full path gives (`crates/analysis/tests/rths.rs` checks it).

use dss::config::{Scheme, TestConfig};
use dss::criteria::Criteria;
use dss::engine::{Layout, RowSink, ch, schema};
use dss_rig::VirtualRig;

use crate::error::{AnalysisError, Result};

/// The channels of a run that the benchmark's evaluation needs, kept from each row.
#[derive(Debug, Clone)]
pub struct Kept {
    /// Row indices of the kept channels, in the order of [`Kept::NAMES`] then the floors.
    at: Vec<usize>,
    /// The kept channels' samples.
    cols: Vec<Vec<f64>>,
}

impl Kept {
    /// The fixed channels kept: x_p (measured), x_n (target), x_p true, u, f_p true, the rig's
    /// status flags.
    pub const FIXED: [usize; 6] = [
        ch::X_P,
        ch::X_N,
        ch::X_P_TRUE,
        ch::U,
        ch::F_P_TRUE,
        ch::STATUS,
    ];

    /// A sink for a test of `layout` that keeps the fixed channels and the numerical
    /// displacements `x_<j>_m` of DOFs 1…`floors − 1`, with room for `capacity` samples.
    pub fn new(layout: Layout, floors: usize, capacity: usize) -> Self {
        let names = schema::row_names(layout);
        let mut at: Vec<usize> = Self::FIXED.to_vec();
        at.extend((1..floors).filter_map(|j| names.iter().position(|n| *n == format!("x_{j}_m"))));
        let cols = at.iter().map(|_| Vec::with_capacity(capacity)).collect();
        Self { at, cols }
    }

    /// Samples kept.
    pub fn len(&self) -> usize {
        self.cols.first().map_or(0, Vec::len)
    }

    /// Nothing kept yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Measured interface displacement x_m (m).
    pub fn x_m(&self) -> &[f64] {
        &self.cols[0]
    }

    /// Target: the numerical interface displacement x_t (m).
    pub fn x_t(&self) -> &[f64] {
        &self.cols[1]
    }

    /// The rig's true (noise-free) interface displacement (m).
    pub fn x_true(&self) -> &[f64] {
        &self.cols[2]
    }

    /// The command u (m).
    pub fn u(&self) -> &[f64] {
        &self.cols[3]
    }

    /// The true actuator force (N).
    pub fn f_true(&self) -> &[f64] {
        &self.cols[4]
    }

    /// The rig's status flags (`rig_status`, as numbers).
    pub fn status(&self) -> &[f64] {
        &self.cols[5]
    }

    /// The numerical floors after the interface (floor 2, 3, …), displacements (m).
    pub fn floors(&self) -> Vec<&[f64]> {
        self.cols[Self::FIXED.len()..]
            .iter()
            .map(Vec::as_slice)
            .collect()
    }
}

impl RowSink for Kept {
    fn push_row(&mut self, row: &[f64]) {
        for (c, &i) in self.cols.iter_mut().zip(&self.at) {
            c.push(row[i]);
        }
    }
}

/// The evaluation of one run.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// How the test ended (`completed`, `rig-limit`, `diverged`, …).
    pub outcome: String,
    /// J1–J9.
    pub criteria: Criteria,
    /// J2's noise floor (%): 100·std(x_m − x_p,true)/std(x_t).
    pub j2_noise_floor_pct: f64,
    /// The command's roughness, dimensionless (m/m): the RMS of the command's increments
    /// `u[k+1] − u[k]` over the RMS of the target's increments `x_t[k+1] − x_t[k]`, both in m per
    /// sample (see [`command_roughness_ratio`]).
    pub command_roughness_ratio: f64,
    /// Largest |u| (m): the controller's command's peak, before the D/A converter, to hold
    /// against the converter's range and the actuator's stroke.
    pub peak_command_m: f64,
    /// The fraction of samples whose command the rig's D/A converter saturated
    /// ([`dss::engine::metrics::command_saturated_fraction`]).
    pub command_saturated_fraction: f64,
    /// Largest |true actuator force| (N).
    pub peak_force_n: f64,
}

/// Runs the description `cfg` over `ground_acc` (the description's motion at its sample rate,
/// prepared once by the caller) and evaluates it against `reference` (floors × samples).
/// Returns the evaluation and the kept channels.
///
/// # Errors
/// The design, the controller, the numerical substructure or the rig cannot be built.
pub fn run(
    cfg: &TestConfig,
    ground_acc: &[f64],
    reference: &[Vec<f64>],
) -> Result<(Evaluation, Kept)> {
    let ts = cfg.sample_time;
    let design = match cfg.controller.scheme {
        Scheme::Hs => None,
        _ => Some(dss::simulation::design(cfg)?),
    };
    let mut controller = dss::simulation::build_controller(cfg, design.as_ref())?;
    // The evaluation does not read σ.
    controller.record_sigma(false);
    let mut numerical = dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, ts)
        .map_err(|e| {
            AnalysisError::Dss(dss::DssError::Other(format!(
                "the numerical substructure: {e}"
            )))
        })?;
    let mut rig = VirtualRig::new(&cfg.rig)?;
    let mut clock = dss::clock::VirtualClock::new();
    let floors = reference.len();
    let out = dss::engine::run_into(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut clock,
        ground_acc,
        &cfg.limits,
        &mut |_, _| {},
        |layout, n| Kept::new(layout, floors, n),
    )
    .map_err(dss::DssError::from)?;
    let kept = out.record;
    Ok((
        evaluate(&kept, reference, ts, out.outcome.kind.name()),
        kept,
    ))
}

/// J1–J9 and the other figures of a run's kept channels against `reference`.
pub fn evaluate(kept: &Kept, reference: &[Vec<f64>], ts: f64, outcome: &str) -> Evaluation {
    let (xm, xt) = (kept.x_m(), kept.x_t());
    let floors = kept.floors();
    let refs: Vec<&[f64]> = reference.iter().map(|r| &r[..]).collect();
    let criteria = Criteria::evaluate(xm, xt, &floors, &refs, ts);
    let xtrue = kept.x_true();
    let noise = dss::criteria::std((0..xm.len()).map(|k| xm[k] - xtrue[k]));
    let floor = 100.0 * noise / dss::criteria::std(xt.iter().copied());
    Evaluation {
        outcome: outcome.to_string(),
        criteria,
        j2_noise_floor_pct: floor,
        command_roughness_ratio: command_roughness_ratio(kept.u(), xt),
        peak_command_m: dss::engine::metrics::max_abs(kept.u()),
        command_saturated_fraction: dss::engine::metrics::command_saturated_fraction(kept.status()),
        peak_force_n: dss::engine::metrics::max_abs(kept.f_true()),
    }
}

/// RMS of the increments `x[k+1] − x[k]` (in `x`'s unit per sample; 0 for fewer than two
/// samples).
pub fn rms_increment(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let sum: f64 = x.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    (sum / (x.len() - 1) as f64).sqrt()
}

/// The command's roughness: [`rms_increment`] of the command `u` over that of the target `x_t`,
/// both displacements in m, so the ratio is dimensionless. The benchmark (Silva et al. 2020)
/// does not define it; dss reports it to show how much of the command is high-frequency content
/// that the target does not have: 1 for a command that moves like the target (`u = x_t`), about
/// the ratio of their RMS velocities for a smooth command, and far above 1 where measurement
/// noise goes through the error loop and the inverse of the plant into `u` (the increments of
/// white noise do not shrink with the sample time, those of a smooth target do: the figure of a
/// noisy command grows with the sample rate). NaN when the target does not move.
pub fn command_roughness_ratio(u: &[f64], x_t: &[f64]) -> f64 {
    let den = rms_increment(x_t);
    if den > 0.0 {
        rms_increment(u) / den
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roughness_is_one_for_the_target_itself_and_grows_with_added_noise() {
        let x: Vec<f64> = (0..4096).map(|k| 1e-3 * (k as f64 * 2e-3).sin()).collect();
        assert!((command_roughness_ratio(&x, &x) - 1.0).abs() < 1e-15);
        // Twice the target, in the same unit: twice as rough.
        let twice: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        assert!((command_roughness_ratio(&twice, &x) - 2.0).abs() < 1e-12);
        // An alternating ±1 µm on top: increments of about 2 µm against the target's 2 µm/sample.
        let noisy: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, v)| v + if k % 2 == 0 { 1e-6 } else { -1e-6 })
            .collect();
        let r = command_roughness_ratio(&noisy, &x);
        assert!(r > 1.0 && r < 2.0, "{r}");
        assert!(command_roughness_ratio(&x, &[0.0; 4096]).is_nan());
        assert_eq!(rms_increment(&[1.0]), 0.0);
        // The mean over the n − 1 increments: one step of 3 between two samples is an RMS of 3.
        assert_eq!(rms_increment(&[0.0, 3.0]), 3.0);
    }
}
