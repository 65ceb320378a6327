//! `dss analyze rlocus`: root loci over the error-loop gain β.
//!
//! The paper chooses β on the root locus of the K_e design's characteristic equation (eq. 11)
//!
//! ```text
//!   1 + β (s + b)/s² = 0   ⇔   s² + β s + β b = 0,   s = (−β ± √(β² − 4βb))/2,
//! ```
//!
//! two branches leaving the double pole at the origin, meeting at the break-away point `s = −2b`
//! for `β = 4b` and splitting along the real axis towards `−b` and `−∞`; the paper's `β = 100`,
//! `b = 18.75` gives `s = −25, −75`. That locus ignores the delay and the estimation errors. The
//! full loci here redesign the controllers for every β and compute the closed-loop poles of the
//! true loop with the Padé-approximated delay ([`crate::pade`]), so they show where the delay bends
//! the branches towards the imaginary axis and the largest β that keeps the test stable.
//!
//! # Reference
//! Evans, W. R. (1948), *Graphical analysis of control systems*, Trans. AIEE 67, 547–551;
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf. Ser. 744, 012039, eq. (11).

use std::path::{Path, PathBuf};

use dss::TestConfig;
use dss::design::{Design, DesignParams, LinearModels};
use dss_plot::{Figure, Marker, Panel, Series, SeriesKind, save_all};
use num_complex::Complex64;
use serde::Serialize;

use crate::delay::count_unstable;
use crate::error::{AnalysisError, Result};
use crate::loops::{DelayLoop, SchemeKind};
use crate::models::{Linearisation, TrueSubstructures};
use crate::pade;

/// Options of the loci.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlocusOptions {
    /// Largest β (1/s).
    pub beta_max: f64,
    /// Number of β values.
    pub n: usize,
    /// Padé order of the delay in the full loops.
    pub pade_order: usize,
}

impl Default for RlocusOptions {
    fn default() -> Self {
        Self {
            beta_max: 300.0,
            n: 150,
            pade_order: 8,
        }
    }
}

/// One locus: the closed-loop poles for every β.
#[derive(Debug, Clone, Serialize)]
pub struct Locus {
    /// `ideal`, `lsc` or `nlsc`.
    pub name: String,
    /// The β values (1/s).
    #[serde(rename = "beta_per_s")]
    pub beta: Vec<f64>,
    /// `poles[i]`: the closed-loop poles at `beta[i]`, `[re, im]`, dominant first.
    pub poles: Vec<Vec<[f64; 2]>>,
    /// The closed-loop poles at the configured β.
    #[serde(serialize_with = "crate::ser::complex_list")]
    pub at_design: Vec<Complex64>,
    /// The β intervals `[from, to]` (grid values) over which the loop is stable.
    #[serde(rename = "stable_beta_per_s")]
    pub stable_beta: Vec<[f64; 2]>,
}

/// The loci of a description.
#[derive(Debug, Clone, Serialize)]
pub struct RootLoci {
    /// The configured β (1/s).
    #[serde(rename = "beta_per_s")]
    pub beta: f64,
    /// `b` (1/s).
    #[serde(rename = "b_per_s")]
    pub b: f64,
    /// The ideal locus and the full LSC and NLSC loci.
    pub loci: Vec<Locus>,
}

fn ideal(beta: &[f64], b: f64) -> Vec<Vec<Complex64>> {
    beta.iter()
        .map(|&bt| {
            let disc = Complex64::new(bt * bt - 4.0 * bt * b, 0.0).sqrt();
            vec![(-bt + disc) / 2.0, (-bt - disc) / 2.0]
        })
        .collect()
}

fn full(
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    kind: SchemeKind,
    beta: &[f64],
    order: usize,
) -> Result<Vec<Vec<Complex64>>> {
    let models = cfg.linear_models()?;
    beta.iter()
        .map(|&bt| {
            let d = design_at(cfg, &models, bt)?;
            let lp = DelayLoop::new(kind, truth, Some(&d), &cfg.controller.hs)?;
            pade::closed_loop_poles(&lp, lp.tau, order)
        })
        .collect()
}

/// The design the test runs (as [`dss::simulation::design`]: the `[controller]` parameters and
/// the `[design] reduction` of a numerical model above 8 DOFs) with the gain β replaced.
fn design_at(cfg: &TestConfig, models: &LinearModels, beta: f64) -> Result<Design> {
    let params = DesignParams {
        beta,
        ..cfg.design_params()
    };
    Ok(Design::with_reduction(
        models,
        &params,
        &cfg.reduction_params(),
    )?)
}

/// The ideal and full root loci of `cfg` over β.
pub fn root_loci(cfg: &TestConfig, opts: &RlocusOptions) -> Result<RootLoci> {
    if !(opts.beta_max.is_finite() && opts.beta_max > 0.0) {
        return Err(AnalysisError::option(
            "beta-max",
            format!("must be a positive gain (1/s), got {}", opts.beta_max),
        ));
    }
    if opts.n < 2 {
        return Err(AnalysisError::option(
            "n",
            format!("needs at least 2 values, got {}", opts.n),
        ));
    }
    let design = dss::simulation::design(cfg)?;
    let b = design.b;
    let beta_cfg = design.beta;
    // Geometric grid from β_max/1000, plus the configured β and the break-away β = 4b.
    let mut beta: Vec<f64> = (0..opts.n)
        .map(|i| opts.beta_max * 1e-3 * 1e3f64.powf(i as f64 / (opts.n - 1) as f64))
        .collect();
    beta.push(beta_cfg);
    beta.push(4.0 * b);
    beta.sort_by(f64::total_cmp);
    beta.dedup();
    let truth = TrueSubstructures::new(cfg, &Linearisation::default())?;
    let mut loci = Vec::new();
    let sets = ideal(&beta, b);
    loci.push(make_locus("ideal", &beta, &sets, beta_cfg));
    for kind in [SchemeKind::Lsc, SchemeKind::nlsc(cfg.controller.nlsc_form)] {
        let sets = full(cfg, &truth, kind, &beta, opts.pade_order)?;
        loci.push(make_locus(kind.name(), &beta, &sets, beta_cfg));
    }
    Ok(RootLoci {
        beta: beta_cfg,
        b,
        loci,
    })
}

fn make_locus(name: &str, beta: &[f64], sets: &[Vec<Complex64>], beta_cfg: f64) -> Locus {
    let at = beta
        .iter()
        .position(|&x| x == beta_cfg)
        .map(|i| sets[i].clone())
        .unwrap_or_default();
    let mut stable_beta = Vec::new();
    let mut start: Option<f64> = None;
    let mut last = 0.0;
    for (b, p) in beta.iter().zip(sets) {
        let stable = count_unstable(p) == 0;
        match (start, stable) {
            (None, true) => start = Some(*b),
            (Some(s0), false) => {
                stable_beta.push([s0, last]);
                start = None;
            }
            _ => {}
        }
        last = *b;
    }
    if let Some(s0) = start {
        stable_beta.push([s0, last]);
    }
    Locus {
        name: name.to_string(),
        beta: beta.to_vec(),
        poles: sets
            .iter()
            .map(|set| set.iter().map(|z| [z.re, z.im]).collect())
            .collect(),
        at_design: at,
        stable_beta,
    }
}

fn intervals_text(l: &Locus) -> String {
    if l.stable_beta.is_empty() {
        return "unstable for every β of the grid".to_string();
    }
    let iv: Vec<String> = l
        .stable_beta
        .iter()
        .map(|[a, b]| format!("[{a:.3}, {b:.1}]"))
        .collect();
    format!("stable for β (1/s) in {}", iv.join(" ∪ "))
}

/// Where the locus enters the right half-plane: for every grid β at which the loop is unstable
/// after a stable β, `(β, re, im)` of its right-half-plane pole nearest the imaginary axis (the
/// one with im ≥ 0 of a pair).
pub fn rhp_crossings(locus: &Locus) -> Vec<(f64, f64, f64)> {
    let unstable = |set: &[[f64; 2]]| set.iter().any(|z| z[0] > 0.0);
    let mut out = Vec::new();
    for k in 1..locus.poles.len().min(locus.beta.len()) {
        if unstable(&locus.poles[k]) && !unstable(&locus.poles[k - 1]) {
            if let Some(z) = locus.poles[k]
                .iter()
                .filter(|z| z[0] > 0.0 && z[1] >= 0.0)
                .min_by(|a, b| a[0].total_cmp(&b[0]))
            {
                out.push((locus.beta[k], z[0], z[1]));
            }
        }
    }
    out
}

impl RootLoci {
    /// The figure of one locus, zoomed on the dominant region.
    pub fn figure(&self, locus: &Locus) -> Figure {
        let ideal = locus.name == "ideal";
        // The ideal locus lives on the real axis and the circle |s + b| = b; the full loci need
        // room for the delay's pair.
        let r = if ideal { 1.5 } else { 3.0 } * self.beta.max(4.0 * self.b);
        // The window always shows where the locus enters the right half-plane.
        let crossings = rhp_crossings(locus);
        let x_hi = crossings.iter().map(|c| 1.3 * c.1).fold(0.3 * r, f64::max);
        let y_hi = crossings
            .iter()
            .map(|c| 1.15 * c.2.abs())
            .fold(0.8 * r, f64::max);
        let inside = |x: f64, y: f64| x >= -r && x <= x_hi && y.abs() <= y_hi;
        let mut p = Panel::new("", "real part (1/s)", "imaginary part (rad/s)");
        p.x_range = Some((-r, x_hi));
        p.y_range = Some((-y_hi, y_hi));
        for &(b, re, im) in &crossings {
            p.markers.push(Marker::Point {
                x: re,
                y: im,
                label: format!("enters the right half-plane at β ≈ {b:.3}"),
            });
        }
        if ideal {
            // The two analytic branches: (−β ± √(β² − 4βb))/2.
            for j in 0..2 {
                let pts: Vec<(f64, f64)> = locus
                    .poles
                    .iter()
                    .filter_map(|set| set.get(j).map(|z| (z[0], z[1])))
                    .collect();
                p.series
                    .push(Series::line(if j == 0 { "branches" } else { "" }, pts).color(0));
            }
            p.markers.push(Marker::Point {
                x: -2.0 * self.b,
                y: 0.0,
                label: format!("break-away −2b (β = 4b = {})", 4.0 * self.b),
            });
        } else {
            let mut below = Vec::new();
            let mut above = Vec::new();
            for (b, set) in locus.beta.iter().zip(&locus.poles) {
                let dst = if *b < self.beta {
                    &mut below
                } else {
                    &mut above
                };
                dst.extend(
                    set.iter()
                        .filter(|z| inside(z[0], z[1]))
                        .map(|z| (z[0], z[1])),
                );
            }
            p.series
                .push(Series::markers(format!("β < {}", self.beta), below).color(0));
            p.series
                .push(Series::markers(format!("β > {}", self.beta), above).color(1));
        }
        let design: Vec<(f64, f64)> = locus
            .at_design
            .iter()
            .filter(|z| inside(z.re, z.im))
            .map(|z| (z.re, z.im))
            .collect();
        p.series.push(Series {
            label: format!("β = {} (design)", self.beta),
            points: design,
            kind: SeriesKind::Markers,
            color: Some(3),
            dashed: false,
        });
        if let Some(d) = locus
            .at_design
            .iter()
            .find(|z| !ideal && z.im >= 0.0 && inside(z.re, z.im))
        {
            p.markers.push(Marker::Point {
                x: d.re,
                y: d.im,
                label: format!(
                    "dominant at β = {}: {}",
                    self.beta,
                    crate::stability::fmt_c(*d)
                ),
            });
        }
        p.markers.push(Marker::VLine {
            x: 0.0,
            label: String::new(),
        });
        p.notes.push(intervals_text(locus));
        let title = match locus.name.as_str() {
            "ideal" => format!("Root locus of 1 + β(s + b)/s², b = {} 1/s", self.b),
            n => format!(
                "{}: closed-loop poles over β (true substructures, Padé delay)",
                n.to_uppercase()
            ),
        };
        Figure::single(title, p)
    }

    /// Write `rlocus-<name>.png/.svg` for every locus and `rlocus.json` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
        let mut files = Vec::new();
        for l in &self.loci {
            files.extend(save_all(
                &self.figure(l),
                dir.join(format!("rlocus-{}", l.name)),
            )?);
        }
        let p = dir.join("rlocus.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| AnalysisError::Numerical(e.to_string()))?;
        std::fs::write(&p, text + "\n").map_err(|e| AnalysisError::io(&p, e))?;
        files.push(p);
        Ok(files)
    }

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        for l in &self.loci {
            let poles: Vec<String> = l
                .at_design
                .iter()
                .filter(|p| p.im >= 0.0)
                .take(4)
                .map(|p| crate::stability::fmt_c(*p))
                .collect();
            let _ = writeln!(
                s,
                "{:<6} β = {}: dominant poles {}; {}",
                l.name,
                self.beta,
                poles.join(", "),
                intervals_text(l)
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loci redesign with the description's `[design] reduction`, not the default one: on
    /// the 72-DOF frame with a 5 % tolerance (the default is 1 %) the LSC locus at the configured
    /// β has the closed-loop poles of the design the test runs, not those of the default
    /// reduction's design.
    #[test]
    fn the_loci_design_with_the_configured_reduction() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/fe-frame.toml");
        let cfg =
            TestConfig::load(&path, &["design.reduction.tolerance=0.05".to_string()]).unwrap();
        let models = cfg.linear_models().unwrap();
        let runs = dss::simulation::design(&cfg).unwrap();
        let default = Design::new(&models, &cfg.design_params()).unwrap();
        assert_ne!(
            runs.interface_model, default.interface_model,
            "the 5 % and the default 1 % reductions should differ"
        );
        let opts = RlocusOptions {
            beta_max: 2.0 * cfg.controller.beta,
            n: 2,
            pade_order: 4,
        };
        let loci = root_loci(&cfg, &opts).unwrap();
        let lsc = loci.loci.iter().find(|l| l.name == "lsc").unwrap();
        let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
        let poles = |d: &Design| {
            let lp = DelayLoop::new(SchemeKind::Lsc, &truth, Some(d), &cfg.controller.hs).unwrap();
            pade::closed_loop_poles(&lp, lp.tau, opts.pade_order).unwrap()
        };
        assert_eq!(lsc.at_design, poles(&runs));
        assert_ne!(lsc.at_design, poles(&default));
    }
}
