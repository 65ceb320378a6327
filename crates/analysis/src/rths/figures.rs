//! The benchmark's figures (dss-plot), written by `dss benchmark rths` and
//! `dss.benchmark_rths(out=...)` unless asked not to: a trial's target against its measured
//! displacement, the floors against the reference structure, and J1, J2, J4 across the trials of
//! every scheme (a strip plot).

use std::path::{Path, PathBuf};

use dss_plot::{Figure, Marker, Panel, Series};

use super::run::Kept;
use super::{SAMPLE_RATE, Trial};
use crate::error::Result;

/// One trial's kept channels, with what names it.
#[derive(Debug, Clone)]
pub struct Shown {
    /// Partitioning case.
    pub case: u8,
    /// Input.
    pub input: super::Input,
    /// Trial (0 nominal).
    pub trial: u64,
    /// Scheme name.
    pub scheme: &'static str,
    /// The run's channels.
    pub kept: Kept,
    /// The reference structure's floors (floor 1 the interface), displacements (m).
    pub reference: std::sync::Arc<Vec<Vec<f64>>>,
}

impl Shown {
    fn name(&self) -> String {
        format!(
            "case {}, {}, trial {}, {}",
            self.case,
            self.input.name(),
            self.trial,
            self.scheme.to_uppercase()
        )
    }

    fn stem(&self) -> String {
        format!(
            "case-{}-{}-trial-{}-{}",
            self.case,
            self.input.name(),
            self.trial,
            self.scheme
        )
    }
}

fn mm(x: &[f64]) -> Vec<f64> {
    x.iter().map(|v| 1e3 * v).collect()
}

fn times(n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64 / SAMPLE_RATE).collect()
}

/// The target x_t against the measured x_m of one trial, and the tracking error x_m − x_t.
pub fn tracking(s: &Shown) -> Figure {
    let (xt, xm) = (s.kept.x_t(), s.kept.x_m());
    let t = times(xt.len());
    let err: Vec<f64> = xm.iter().zip(xt).map(|(m, t)| 1e3 * (m - t)).collect();
    let disp = Panel::new("interface displacement", "time (s)", "displacement (mm)")
        .with(Series::from_xy("target x_t (numerical)", &t, &mm(xt)).color(0))
        .with(
            Series::from_xy("measured x_m", &t, &mm(xm))
                .color(1)
                .dashed(),
        );
    let e = Panel::new("tracking error", "time (s)", "x_m − x_t (mm)")
        .with(Series::from_xy("x_m − x_t", &t, &err).color(3));
    Figure::stacked(
        format!("RTHS benchmark: tracking, {}", s.name()),
        vec![disp, e],
    )
}

/// Each floor of the substructured test against the reference structure's (floor 1: the
/// measured interface displacement; floors 2, 3: the numerical substructure's).
pub fn floors(s: &Shown) -> Figure {
    let mut panels = Vec::new();
    let mut own: Vec<&[f64]> = vec![s.kept.x_m()];
    own.extend(s.kept.floors());
    for (j, (x, r)) in own.iter().zip(s.reference.iter()).enumerate() {
        let n = x.len().min(r.len());
        let t = times(n);
        let what = if j == 0 {
            "measured x_m"
        } else {
            "numerical substructure"
        };
        panels.push(
            Panel::new(format!("floor {}", j + 1), "time (s)", "displacement (mm)")
                .with(Series::from_xy("reference structure", &t, &mm(&r[..n])).color(2))
                .with(Series::from_xy(what, &t, &mm(&x[..n])).color(1).dashed()),
        );
    }
    Figure::stacked(
        format!("RTHS benchmark: floors against the reference, {}", s.name()),
        panels,
    )
}

/// J1, J2 and J4 of every trial that is not void, one strip per scheme: x is the trial's
/// number, every case and input of the scheme beside each other.
pub fn criteria(trials: &[Trial]) -> Figure {
    let which = [
        (0, "J1: tracking delay", "J1 (ms)"),
        (1, "J2: tracking error", "J2 (%)"),
        (3, "J4: interface vs reference", "J4 (%)"),
    ];
    let mut schemes: Vec<&'static str> = trials.iter().map(|t| t.scheme).collect();
    schemes.sort_by_key(|s| ["hs", "lsc", "nlsc"].iter().position(|n| n == s));
    schemes.dedup();
    let void = trials.iter().filter(|t| t.void).count();
    let panels = which
        .iter()
        .map(|&(i, title, y)| {
            let mut p = Panel::new(title, "trial (0 nominal)", y);
            for (c, s) in schemes.iter().enumerate() {
                // Each scheme a little beside the trial's number, so that the strips do not
                // hide each other.
                let dx = 0.25 * (c as f64 - 0.5 * (schemes.len() as f64 - 1.0));
                let pts: Vec<(f64, f64)> = trials
                    .iter()
                    .filter(|t| t.scheme == *s && !t.void)
                    .map(|t| (t.trial as f64 + dx, t.criteria.as_array()[i]))
                    .filter(|(_, v)| v.is_finite())
                    .collect();
                if !pts.is_empty() {
                    p = p.with(Series::markers(s.to_uppercase(), pts).color(c));
                }
            }
            if i == 1 {
                p = p.mark(Marker::HLine {
                    y: 0.5,
                    label: "goal 0.5 % (no noise)".into(),
                });
            }
            p
        })
        .collect();
    Figure::stacked(
        format!("RTHS benchmark: criteria across trials ({void} void runs not shown)"),
        panels,
    )
}

/// Writes the figures into `dir`: `rths-criteria.png` over `trials`, and for each shown trial
/// `rths-tracking-<stem>.png` and `rths-floors-<stem>.png`. Returns the files written.
///
/// # Errors
/// A figure cannot be drawn or written.
pub fn write(dir: &Path, trials: &[Trial], shown: &[Shown]) -> Result<Vec<PathBuf>> {
    let mut files = vec![criteria(trials).save(dir.join("rths-criteria.png"))?];
    for s in shown {
        files.push(tracking(s).save(dir.join(format!("rths-tracking-{}.png", s.stem())))?);
        files.push(floors(s).save(dir.join(format!("rths-floors-{}.png", s.stem())))?);
    }
    Ok(files)
}
