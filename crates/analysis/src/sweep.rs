//! `dss sweep`: robustness maps over the estimates and the delay.
//!
//! How far off may the estimates be? A grid over multipliers of one or two values of the
//! description (by default the estimated `c_p` and `k_p`, `design.physical.damping` and
//! `design.physical.stiffness`, log-spaced from 0.1× to 10×) and over the rig's delay. For every
//! cell and scheme:
//!
//! * the **linear verdict**: the sampled loop's (the loop that runs at T: its spectral radius does
//!   not exceed 1), as in `dss analyze stability`; beside it the exact-delay stability and critical
//!   delay of the continuous idealisation ([`crate::stability`], without the sampled loop's delay
//!   search);
//! * the **virtual test**: the full nonlinear test against the virtual rig (the trilinear storey,
//!   sensor noise, the rig's limits and the divergence monitor), its verdict and max |e|. The
//!   monolithic reference is not computed per cell, and the ground motion is prepared once (once
//!   per distinct motion, sample time and duration, where the cells override them).
//!
//! Cells run in parallel (rayon). The result is a CSV of every cell and one heat map per scheme:
//! colour = log₁₀ of max |e| in mm, hatched = the virtual test diverged, dots = the linear verdict
//! (the sampled loop's) is unstable.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf. Ser. 744, 012039 (the poor-
//! estimate tests, eq. 19, Figs. 7–8, are the cell at 10×, 10×).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use dss::TestConfig;
use dss::config::Scheme;
use dss::engine::schema::Kind;
use dss_plot::{Cells, Colormap, Figure, HeatMap, Marker, Panel, Series, save_all};
use rayon::prelude::*;
use serde::Serialize;

use crate::cell;
use crate::error::{AnalysisError, Result};
use crate::models::Linearisation;

/// The axis label of a key's multipliers (dimensionless).
fn multiplier_label(a: &Axis) -> String {
    format!("{} ÷ {} (-)", a.key, a.base)
}

/// Options of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// One or two dotted keys of the description whose values are multiplied.
    pub params: Vec<String>,
    /// Multiplier range of the first key (log-spaced).
    pub range: (f64, f64),
    /// Multiplier range of the second key (default: `range`).
    pub range_y: Option<(f64, f64)>,
    /// Grid points per key.
    pub n: usize,
    /// The rig delays (s); empty: the description's.
    pub delays: Vec<f64>,
    /// The schemes.
    pub schemes: Vec<Scheme>,
    /// Run the nonlinear virtual tests.
    pub virtual_tests: bool,
    /// Run the linear analysis.
    pub linear: bool,
    /// Padé order of the linear analysis.
    pub pade_order: usize,
    /// Linearisation of the true substructures for the linear verdict (e.g. the trilinear
    /// storey's second-branch tangent, `numerical_stiffness = 0.5`).
    pub linearisation: Linearisation,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            params: vec![
                "design.physical.damping".to_string(),
                "design.physical.stiffness".to_string(),
            ],
            range: (0.1, 10.0),
            range_y: None,
            n: 40,
            delays: vec![],
            schemes: vec![Scheme::Lsc, Scheme::Nlsc],
            virtual_tests: true,
            linear: true,
            pade_order: 8,
            linearisation: Linearisation::default(),
        }
    }
}

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    /// The dotted key.
    pub key: String,
    /// Its value in the description.
    pub base: f64,
    /// The multipliers.
    pub multipliers: Vec<f64>,
}

/// One cell of one scheme at one delay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// `hs`, `lsc`, `nlsc`.
    pub scheme: String,
    /// Rig delay (s).
    pub delay_s: f64,
    /// Index along x.
    pub ix: usize,
    /// Index along y (0 for a one-key sweep).
    pub iy: usize,
    /// Multiplier of the first key.
    pub x_multiplier: f64,
    /// Value of the first key.
    pub x_value: f64,
    /// Multiplier of the second key (1 for a one-key sweep).
    pub y_multiplier: f64,
    /// Value of the second key (NaN for a one-key sweep).
    pub y_value: f64,
    /// The linear verdict, that of `dss analyze stability`: the sampled loop (the loop that runs)
    /// does not grow, no |z| > 1.
    pub linear_stable: Option<bool>,
    /// The continuous loop with the exact delay is stable.
    pub continuous_stable: Option<bool>,
    /// Largest real part of the continuous loop's Padé closed-loop poles (1/s).
    #[serde(rename = "spectral_abscissa_per_s")]
    pub spectral_abscissa_1_s: Option<f64>,
    /// Every |z| of the sampled loop strictly below 1 (`false` with `linear_stable` true: marginal).
    pub sampled_stable: Option<bool>,
    /// Spectral radius of the sampled loop.
    pub sampled_spectral_radius: Option<f64>,
    /// Critical delay of the continuous loop (s; empty where it is unstable at τ = 0 or stable up to
    /// the search limit).
    pub continuous_tau_cr_s: Option<f64>,
    /// The virtual test ran to the end.
    pub virtual_stable: Option<bool>,
    /// Its max |x_n − x_p| (m).
    pub max_abs_error_m: Option<f64>,
    /// When it was stopped (s).
    pub unstable_at_s: Option<f64>,
    /// Why.
    pub reason: Option<String>,
    /// The cell could not be analysed (e.g. the design refused the estimates).
    pub error: Option<String>,
}

/// A finished sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// The description.
    pub config: String,
    /// The axes (one or two).
    pub axes: Vec<Axis>,
    /// The delays (s).
    #[serde(rename = "delays_s")]
    pub delays: Vec<f64>,
    /// The schemes.
    pub schemes: Vec<String>,
    /// Every cell.
    pub cells: Vec<Cell>,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Virtual tests run.
    pub virtual_tests: usize,
}

/// Log-spaced values from `lo` to `hi` (`n ≥ 1`; `n = 1` gives `lo`). The ends are exact, and a
/// value within rounding of 1 is exactly 1 (the description's own cell).
pub fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|i| match i {
            0 => lo,
            i if i == n - 1 => hi,
            _ => {
                let v = (a + (b - a) * i as f64 / (n - 1) as f64).exp();
                if (v - 1.0).abs() < 1e-12 { 1.0 } else { v }
            }
        })
        .collect()
}

/// The numeric value at a dotted key of a TOML table.
pub fn value_at(table: &toml::Table, key: &str) -> Option<f64> {
    let mut parts = key.split('.');
    let first = parts.next()?;
    let mut cur = table.get(first)?;
    for p in parts {
        cur = cur.as_table()?.get(p)?;
    }
    cur.as_float()
        .or_else(|| cur.as_integer().map(|i| i as f64))
}

/// The description as TOML text (what the cells override).
pub fn config_text(cfg: &TestConfig) -> Result<String> {
    toml::to_string(cfg).map_err(|e| {
        AnalysisError::Unsupported(format!(
            "the description cannot be written back as TOML: {e}"
        ))
    })
}

fn validate(opts: &SweepOptions) -> Result<()> {
    if opts.params.is_empty() || opts.params.len() > 2 {
        return Err(AnalysisError::option(
            "param",
            format!("give one or two keys, got {}", opts.params.len()),
        ));
    }
    for (key, (lo, hi)) in [
        ("range", opts.range),
        ("range-y", opts.range_y.unwrap_or(opts.range)),
    ] {
        if !(lo > 0.0 && hi > 0.0 && lo.is_finite() && hi.is_finite()) {
            return Err(AnalysisError::option(
                key,
                format!("must be two positive multipliers lo:hi, got {lo}:{hi}"),
            ));
        }
    }
    if opts.n == 0 || opts.n > 1000 {
        return Err(AnalysisError::option(
            "n",
            format!("must be 1…1000 grid points, got {}", opts.n),
        ));
    }
    if opts.schemes.is_empty() {
        return Err(AnalysisError::option("schemes", "give at least one scheme"));
    }
    if let Some(d) = opts.delays.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
        return Err(AnalysisError::option(
            "delays",
            format!("must be non-negative times (s), got {d}"),
        ));
    }
    if !opts.virtual_tests && !opts.linear {
        return Err(AnalysisError::option(
            "sweep",
            "neither the linear analysis nor the virtual tests are enabled",
        ));
    }
    Ok(())
}

struct Job {
    scheme: Scheme,
    delay: f64,
    ix: usize,
    iy: usize,
}

/// Run the sweep; `progress(done, total)` after every cell.
pub fn sweep(
    cfg: &TestConfig,
    opts: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepResult> {
    sweep_until(cfg, opts, progress, &AtomicBool::new(false))?
        .ok_or_else(|| AnalysisError::Numerical("the sweep was stopped".to_string()))
}

/// [`sweep`], stopped (`Ok(None)`) as soon as `stop` is set: the cells not yet started are not
/// run (the Python package stops a sweep so on Ctrl-C).
pub fn sweep_until(
    cfg: &TestConfig,
    opts: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<Option<SweepResult>> {
    validate(opts)?;
    let started = std::time::Instant::now();
    let text = config_text(cfg)?;
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| AnalysisError::Unsupported(e.to_string()))?;
    let mut axes = Vec::new();
    for (i, key) in opts.params.iter().enumerate() {
        let base = value_at(&table, key).ok_or_else(|| {
            AnalysisError::option(
                "param",
                format!("`{key}` is not a number in the description (give a dotted key to a numeric value)"),
            )
        })?;
        let (lo, hi) = if i == 0 {
            opts.range
        } else {
            opts.range_y.unwrap_or(opts.range)
        };
        axes.push(Axis {
            key: key.clone(),
            base,
            multipliers: log_space(lo, hi, opts.n),
        });
    }
    let delays = if opts.delays.is_empty() {
        vec![cfg.rig.delay]
    } else {
        opts.delays.clone()
    };
    let ny = axes.get(1).map_or(1, |a| a.multipliers.len());
    let mut jobs = Vec::new();
    for &scheme in &opts.schemes {
        for &delay in &delays {
            for iy in 0..ny {
                for ix in 0..axes[0].multipliers.len() {
                    jobs.push(Job {
                        scheme,
                        delay,
                        ix,
                        iy,
                    });
                }
            }
        }
    }
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    // Parsed once; the cells share it, their designs and their motions.
    let base = cell::Base::new(&text, &cfg.origin, &cfg.base_dir)?;
    if opts.virtual_tests {
        // The description's motion, prepared before any cell runs (a motion that cannot be read
        // stops the sweep here); the cells that do not override it share it.
        base.motion(cfg)?;
    }
    let cells: Option<Vec<Cell>> = jobs
        .par_iter()
        .map(|j| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let c = run_cell(&base, &axes, j, opts);
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(k, total);
            Some(c)
        })
        .collect();
    let Some(cells) = cells else {
        return Ok(None);
    };
    let virtual_tests = cells.iter().filter(|c| c.virtual_stable.is_some()).count();
    Ok(Some(SweepResult {
        config: cfg.origin.clone(),
        axes,
        delays,
        schemes: opts.schemes.iter().map(|s| s.name().to_string()).collect(),
        cells,
        wall_time_s: started.elapsed().as_secs_f64(),
        virtual_tests,
    }))
}

fn run_cell(base: &cell::Base, axes: &[Axis], j: &Job, opts: &SweepOptions) -> Cell {
    let xm = axes[0].multipliers[j.ix];
    let xv = axes[0].base * xm;
    let (ym, yv) = axes.get(1).map_or((1.0, f64::NAN), |a| {
        (a.multipliers[j.iy], a.base * a.multipliers[j.iy])
    });
    let mut cell = Cell {
        scheme: j.scheme.name().to_string(),
        delay_s: j.delay,
        ix: j.ix,
        iy: j.iy,
        x_multiplier: xm,
        x_value: xv,
        y_multiplier: ym,
        y_value: yv,
        linear_stable: None,
        continuous_stable: None,
        spectral_abscissa_1_s: None,
        sampled_stable: None,
        sampled_spectral_radius: None,
        continuous_tau_cr_s: None,
        virtual_stable: None,
        max_abs_error_m: None,
        unstable_at_s: None,
        reason: None,
        error: None,
    };
    let mut overrides = vec![
        format!("{}={:e}", axes[0].key, xv),
        format!("rig.delay={:e}", j.delay),
        format!("controller.scheme={}", j.scheme.name()),
        "reference.enabled=false".to_string(),
    ];
    if let Some(a) = axes.get(1) {
        overrides.push(format!("{}={:e}", a.key, yv));
    }
    let result = (|| -> Result<()> {
        let (c, design) = base.configure(&overrides)?;
        let design = design.as_deref();
        if opts.linear {
            let l = cell::linear(&c, design, opts.pade_order, &opts.linearisation)?;
            cell.continuous_stable = Some(l.continuous_stable);
            cell.continuous_tau_cr_s = l.continuous_tau_cr_s;
            cell.spectral_abscissa_1_s = l.spectral_abscissa_per_s;
            cell.sampled_spectral_radius = Some(l.sampled_spectral_radius);
            cell.sampled_stable = Some(l.sampled_stable);
            cell.linear_stable = Some(l.linear_stable);
        }
        if opts.virtual_tests {
            // The row needs the outcome and max |e| only: nothing else is accumulated.
            let motion = base.motion(&c)?;
            let (outcome, max_abs_error_m) = cell::virtual_verdict(&c, design, &motion)?;
            cell.virtual_stable = Some(outcome.is_completed());
            cell.max_abs_error_m = Some(max_abs_error_m);
            cell.unstable_at_s = outcome.stopped_at_s();
            cell.reason = (!outcome.is_completed()).then_some(outcome.reason);
        }
        Ok(())
    })();
    if let Err(e) = result {
        cell.error = Some(e.to_string());
    }
    cell
}

/// The columns of `sweep.csv`.
pub const CSV_COLUMNS: [&str; 19] = [
    "scheme",
    "delay_s",
    "ix",
    "iy",
    "x_multiplier",
    "x_value",
    "y_multiplier",
    "y_value",
    "linear_stable",
    "continuous_stable",
    "spectral_abscissa_per_s",
    "sampled_stable",
    "sampled_spectral_radius",
    "continuous_tau_cr_s",
    "virtual_stable",
    "max_abs_error_m",
    "unstable_at_s",
    "reason",
    "error",
];

impl SweepResult {
    /// The CSV of every cell ([`CSV_COLUMNS`], units in the names; what the sweep was is in
    /// `sweep.json`). Absent values (not computed, a one-key sweep's `y_value`) are empty
    /// fields, which pandas reads as NaN; booleans are `true`/`false`.
    pub fn csv(&self) -> String {
        self.csv_bytes()
            .ok()
            .and_then(|b| String::from_utf8(b).ok())
            .unwrap_or_default()
    }

    fn csv_bytes(&self) -> std::io::Result<Vec<u8>> {
        let mut w = dss::table::CsvWriter::new(Vec::new(), CSV_COLUMNS, None)?;
        let real = |w: &mut dss::table::CsvWriter<Vec<u8>>, v: Option<f64>| match v {
            Some(v) if !v.is_nan() => w.value(v, Kind::Real),
            _ => w.empty(),
        };
        let flag = |w: &mut dss::table::CsvWriter<Vec<u8>>, v: Option<bool>| match v {
            Some(b) => w.text(if b { "true" } else { "false" }),
            None => w.empty(),
        };
        for c in &self.cells {
            w.text(&c.scheme)?;
            real(&mut w, Some(c.delay_s))?;
            w.value(c.ix as f64, Kind::Integer)?;
            w.value(c.iy as f64, Kind::Integer)?;
            real(&mut w, Some(c.x_multiplier))?;
            real(&mut w, Some(c.x_value))?;
            real(&mut w, Some(c.y_multiplier))?;
            real(&mut w, Some(c.y_value))?;
            flag(&mut w, c.linear_stable)?;
            flag(&mut w, c.continuous_stable)?;
            real(&mut w, c.spectral_abscissa_1_s)?;
            flag(&mut w, c.sampled_stable)?;
            real(&mut w, c.sampled_spectral_radius)?;
            real(&mut w, c.continuous_tau_cr_s)?;
            flag(&mut w, c.virtual_stable)?;
            real(&mut w, c.max_abs_error_m)?;
            real(&mut w, c.unstable_at_s)?;
            w.text(c.reason.as_deref().unwrap_or(""))?;
            w.text(c.error.as_deref().unwrap_or(""))?;
            w.end_row()?;
        }
        w.into_inner()
    }

    fn cell(&self, scheme: &str, delay: f64, ix: usize, iy: usize) -> Option<&Cell> {
        self.cells
            .iter()
            .find(|c| c.scheme == scheme && c.delay_s == delay && c.ix == ix && c.iy == iy)
    }

    /// The heat-map figure of one scheme: one panel per delay (two keys), or multiplier against
    /// delay (one key).
    pub fn figure(&self, scheme: &str) -> Result<Figure> {
        let ax = &self.axes[0];
        let nx = ax.multipliers.len();
        let mut panels = Vec::new();
        let value = |c: Option<&Cell>| -> f64 {
            c.and_then(|c| c.max_abs_error_m)
                .map_or(f64::NAN, |e| (1e3 * e).max(1e-6).log10())
        };
        let flag = |c: Option<&Cell>| c.is_none_or(|c| c.virtual_stable != Some(true));
        let lin_unstable = |c: &Cell| c.linear_stable == Some(false);
        let finite: Vec<f64> = self
            .cells
            .iter()
            .filter(|c| c.scheme == scheme)
            .filter_map(|c| c.max_abs_error_m)
            .map(|e| (1e3 * e).max(1e-6).log10())
            .filter(|v| v.is_finite())
            .collect();
        let range = if finite.is_empty() {
            None
        } else {
            let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some((lo, if hi > lo { hi } else { lo + 1.0 }))
        };
        let make = |title: String,
                    y: Cells,
                    y_label: String,
                    y_log: bool,
                    values: Vec<Vec<f64>>,
                    flags: Vec<Vec<bool>>,
                    dots: Vec<(f64, f64)>,
                    mark: Option<(f64, f64)>| {
            let mut h = HeatMap::new(
                title,
                multiplier_label(ax),
                y_label,
                Cells::Centres(ax.multipliers.clone()),
                y,
                values,
            );
            h.x_log = true;
            h.y_log = y_log;
            h.colormap = Colormap::default();
            h.color_label = "log₁₀ max |e| (mm)".to_string();
            h.color_range = range;
            h.flags = Some(flags);
            h.flag_label = "virtual test diverged".to_string();
            let mut p = Panel::from_heatmap(h);
            if !dots.is_empty() {
                p.series
                    .push(Series::markers("linear analysis: unstable", dots).color(7));
            }
            if let Some((x, y)) = mark {
                p.markers.push(Marker::Point {
                    x,
                    y,
                    label: "description".to_string(),
                });
            }
            p
        };
        if let Some(ay) = self.axes.get(1) {
            let ny = ay.multipliers.len();
            for &d in &self.delays {
                let mut values = vec![vec![f64::NAN; nx]; ny];
                let mut flags = vec![vec![false; nx]; ny];
                let mut dots = Vec::new();
                for iy in 0..ny {
                    for ix in 0..nx {
                        let c = self.cell(scheme, d, ix, iy);
                        values[iy][ix] = value(c);
                        flags[iy][ix] = flag(c);
                        if c.is_some_and(lin_unstable) {
                            dots.push((ax.multipliers[ix], ay.multipliers[iy]));
                        }
                    }
                }
                panels.push(make(
                    format!("{} at τ = {} ms", scheme.to_uppercase(), 1e3 * d),
                    Cells::Centres(ay.multipliers.clone()),
                    multiplier_label(ay),
                    true,
                    values,
                    flags,
                    dots,
                    Some((1.0, 1.0)),
                ));
            }
        } else if self.delays.len() == 1 {
            // One key at one delay: a curve, not a map of one row.
            panels.push(self.curve_panel(scheme, self.delays[0]));
        } else {
            let nd = self.delays.len();
            let mut values = vec![vec![f64::NAN; nx]; nd];
            let mut flags = vec![vec![false; nx]; nd];
            let mut dots = Vec::new();
            for (iy, &d) in self.delays.iter().enumerate() {
                for ix in 0..nx {
                    let c = self.cell(scheme, d, ix, 0);
                    values[iy][ix] = value(c);
                    flags[iy][ix] = flag(c);
                    if c.is_some_and(lin_unstable) {
                        dots.push((ax.multipliers[ix], 1e3 * d));
                    }
                }
            }
            let ms: Vec<f64> = self.delays.iter().map(|d| 1e3 * d).collect();
            panels.push(make(
                scheme.to_uppercase(),
                Cells::Centres(ms),
                "rig delay τ (ms)".to_string(),
                false,
                values,
                flags,
                dots,
                None,
            ));
        }
        let n = panels.len();
        let cols = if n == 1 { 1 } else { 2 };
        let rows = n.div_ceil(cols);
        Ok(Figure {
            title: format!(
                "Robustness of {} ({}): max |e| of the virtual tests",
                scheme.to_uppercase(),
                self.config
            ),
            width: 900 * cols as u32,
            height: 60 + 650 * rows as u32,
            panels,
            layout: (rows, cols),
        })
    }

    /// A one-key sweep at one delay: max |e| against the multiplier (log–log), the cells whose
    /// virtual test diverged and those the linear analysis finds unstable marked on the curve.
    fn curve_panel(&self, scheme: &str, delay: f64) -> Panel {
        let ax = &self.axes[0];
        let mut p = Panel::new(
            format!("{} at τ = {} ms", scheme.to_uppercase(), 1e3 * delay),
            multiplier_label(ax),
            "max |e| (mm)",
        );
        p.x_log = true;
        p.y_log = true;
        let mut curve = Vec::new();
        let mut diverged = Vec::new();
        let mut lin = Vec::new();
        for (ix, &m) in ax.multipliers.iter().enumerate() {
            let Some(c) = self.cell(scheme, delay, ix, 0) else {
                continue;
            };
            let Some(e) = c.max_abs_error_m.map(|e| (1e3 * e).max(1e-6)) else {
                continue;
            };
            curve.push((m, e));
            if c.virtual_stable != Some(true) {
                diverged.push((m, e));
            }
            if c.linear_stable == Some(false) {
                lin.push((m, e));
            }
        }
        let mut s = Series::line("max |e| of the virtual test", curve).color(0);
        s.kind = dss_plot::SeriesKind::LineMarkers;
        p.series.push(s);
        if !diverged.is_empty() {
            p.series
                .push(Series::markers("virtual test diverged", diverged).color(3));
        }
        if !lin.is_empty() {
            p.series
                .push(Series::markers("linear analysis: unstable", lin).color(7));
        }
        p.markers.push(Marker::VLine {
            x: 1.0,
            label: "description".to_string(),
        });
        p
    }

    /// The interactive report (`sweep.html`, [`dss_plot::html`]): the terminal summary and the
    /// robustness map (or curve) of every scheme, with the value of the cell under the pointer.
    pub fn html_report(&self) -> Result<dss_plot::html::Report> {
        use dss_plot::html::{Report, Section};
        let mut r = Report::new(format!("Robustness sweep of {}", self.config));
        r.sections
            .push(Section::Markdown(format!("```\n{}```\n", self.summary())));
        for s in &self.schemes {
            r.sections.push(Section::Figure(self.figure(s)?));
        }
        Ok(r)
    }

    /// Write `sweep.csv`, `sweep.json` and `sweep-<scheme>.png/.svg` into `dir`.
    pub fn write(&self, dir: &Path, figures: bool) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
        let mut files = Vec::new();
        let p = dir.join("sweep.csv");
        std::fs::write(&p, self.csv()).map_err(|e| AnalysisError::io(&p, e))?;
        files.push(p);
        let p = dir.join("sweep.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| AnalysisError::Numerical(e.to_string()))?;
        std::fs::write(&p, text + "\n").map_err(|e| AnalysisError::io(&p, e))?;
        files.push(p);
        if figures {
            for s in &self.schemes {
                files.extend(save_all(&self.figure(s)?, dir.join(format!("sweep-{s}")))?);
            }
        }
        Ok(files)
    }

    /// A few lines for the terminal: per scheme and delay, how many cells are stable.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for sc in &self.schemes {
            for &d in &self.delays {
                let cells: Vec<&Cell> = self
                    .cells
                    .iter()
                    .filter(|c| &c.scheme == sc && c.delay_s == d)
                    .collect();
                let count = |f: &dyn Fn(&Cell) -> bool| cells.iter().filter(|c| f(c)).count();
                let _ = writeln!(
                    s,
                    "{sc:<5} τ = {:.3} ms: {} cells; linear stable {} (the sampled loop; continuous idealisation {}), virtual test stable {}, errors {}",
                    1e3 * d,
                    cells.len(),
                    count(&|c| c.linear_stable == Some(true)),
                    count(&|c| c.continuous_stable == Some(true)),
                    count(&|c| c.virtual_stable == Some(true)),
                    count(&|c| c.error.is_some()),
                );
            }
        }
        let _ = writeln!(
            s,
            "{} virtual tests in {:.1} s",
            self.virtual_tests, self.wall_time_s
        );
        s
    }
}
