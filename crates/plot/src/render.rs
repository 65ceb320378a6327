//! Drawing a [`Figure`] with plotters, to PNG (bitmap backend) or SVG.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::colormap::palette;
use crate::decimate::decimate;
use crate::error::{PlotError, Result};
use crate::figure::{Figure, HeatMap, Marker, Panel, SeriesKind};
use crate::font::{FAMILY, ensure_registered};
use crate::logaxis::LogAxis;

/// Width in pixels of the colour bar area of a heat-map panel.
const COLORBAR_PX: u32 = 115;
/// Colour of heat-map cells without data.
const NO_DATA: RGBColor = RGBColor(225, 225, 225);

/// The output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics (bitmap).
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl Format {
    /// The format named by the extension of `path` (case-insensitive).
    pub fn of(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            _ => Err(PlotError::UnknownFormat {
                path: path.to_path_buf(),
                extension: ext,
            }),
        }
    }
}

/// Writes `figure` to `path` in the format of its extension; creates the parent directory.
pub fn save(figure: &Figure, path: &Path) -> Result<PathBuf> {
    let format = Format::of(path)?;
    validate(figure)?;
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        }
    }
    let backend_err = |message: String| PlotError::Backend {
        path: path.to_path_buf(),
        message,
    };
    if !ensure_registered() {
        return Err(backend_err(
            "the embedded DejaVu font could not be loaded".into(),
        ));
    }
    let size = (figure.width, figure.height);
    match format {
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw_figure(&root, figure, true)?.map_err(backend_err)?;
            root.present().map_err(|e| backend_err(e.to_string()))?;
        }
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw_figure(&root, figure, false)?.map_err(backend_err)?;
            root.present().map_err(|e| backend_err(e.to_string()))?;
        }
    }
    Ok(path.to_path_buf())
}

/// Writes `figure` as `stem.png` and `stem.svg`; returns both paths.
pub fn save_all(figure: &Figure, stem: impl AsRef<Path>) -> Result<Vec<PathBuf>> {
    let stem = stem.as_ref();
    let mut out = Vec::with_capacity(2);
    for ext in ["png", "svg"] {
        let mut name = stem.as_os_str().to_owned();
        name.push(".");
        name.push(ext);
        out.push(save(figure, Path::new(&name))?);
    }
    Ok(out)
}

/// The figure as an SVG document.
pub fn svg_string(figure: &Figure) -> Result<String> {
    validate(figure)?;
    let path = PathBuf::from("<memory>.svg");
    let backend_err = |message: String| PlotError::Backend {
        path: path.clone(),
        message,
    };
    if !ensure_registered() {
        return Err(backend_err(
            "the embedded DejaVu font could not be loaded".into(),
        ));
    }
    let mut s = String::new();
    {
        let root =
            SVGBackend::with_string(&mut s, (figure.width, figure.height)).into_drawing_area();
        draw_figure(&root, figure, false)?.map_err(backend_err)?;
        root.present().map_err(|e| backend_err(e.to_string()))?;
    }
    Ok(s)
}

/// The figure rendered to an RGB bitmap (`width × height × 3` bytes, row by row), exactly as
/// [`save`] writes it to PNG: for checks on the drawn pixels ([`crate::inspect`]).
pub fn rgb_pixels(figure: &Figure) -> Result<Vec<u8>> {
    validate(figure)?;
    let path = PathBuf::from("<memory>.png");
    let backend_err = |message: String| PlotError::Backend {
        path: path.clone(),
        message,
    };
    if !ensure_registered() {
        return Err(backend_err(
            "the embedded DejaVu font could not be loaded".into(),
        ));
    }
    let mut buf = vec![0u8; 3 * figure.width as usize * figure.height as usize];
    {
        let root =
            BitMapBackend::with_buffer(&mut buf, (figure.width, figure.height)).into_drawing_area();
        draw_figure(&root, figure, true)?.map_err(backend_err)?;
        root.present().map_err(|e| backend_err(e.to_string()))?;
    }
    Ok(buf)
}

fn invalid(figure: &Figure, message: String) -> PlotError {
    PlotError::InvalidFigure {
        figure: figure.title.clone(),
        message,
    }
}

fn validate(f: &Figure) -> Result<()> {
    if f.width < 100 || f.height < 100 || f.width > 20_000 || f.height > 20_000 {
        return Err(invalid(
            f,
            format!(
                "size {} × {} px; expected 100 to 20000 px each way",
                f.width, f.height
            ),
        ));
    }
    let (r, c) = f.layout;
    if r == 0 || c == 0 || r * c < f.panels.len() {
        return Err(invalid(
            f,
            format!(
                "layout {r} × {c} cannot hold {} panel(s); expected rows × cols ≥ number of panels",
                f.panels.len()
            ),
        ));
    }
    Ok(())
}

/// Range of one axis in data units, and whether it is logarithmic.
#[derive(Debug, Clone, Copy)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    fn t(&self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }
    fn inv(&self, t: f64) -> f64 {
        if self.log { 10f64.powf(t) } else { t }
    }
    fn contains(&self, v: f64) -> bool {
        v >= self.lo && v <= self.hi
    }
}

struct PreparedSeries {
    /// Index in the panel (for the default colour).
    index: usize,
    /// Polylines inside the axes' box.
    runs: Vec<Vec<(f64, f64)>>,
}

struct PreparedHeat<'a> {
    map: &'a HeatMap,
    xe: Vec<f64>,
    ye: Vec<f64>,
    lo: f64,
    hi: f64,
}

struct Prepared<'a> {
    panel: &'a Panel,
    series: Vec<PreparedSeries>,
    notes: Vec<String>,
    x: Axis,
    y: Axis,
    heat: Option<PreparedHeat<'a>>,
}

fn check_range(fig: &Figure, what: &str, r: (f64, f64), log: bool) -> Result<()> {
    if !(r.0.is_finite() && r.1.is_finite() && r.0 < r.1) || (log && r.0 <= 0.0) {
        return Err(invalid(
            fig,
            format!(
                "{what} range ({}, {}) is not valid; expected finite lo < hi{}",
                r.0,
                r.1,
                if log { " with lo > 0 (log axis)" } else { "" }
            ),
        ));
    }
    Ok(())
}

fn check_edges(fig: &Figure, what: &str, e: &[f64], log: bool) -> Result<()> {
    let ok = e.len() >= 2
        && e.iter().all(|v| v.is_finite() && (!log || *v > 0.0))
        && e.windows(2).all(|w| w[1] > w[0]);
    if ok {
        Ok(())
    } else {
        Err(invalid(
            fig,
            format!(
                "heat map {what} cells: expected at least one cell with finite, strictly increasing edges{}",
                if log { " > 0 (log axis)" } else { "" }
            ),
        ))
    }
}

/// Fits a range around `values` (already filtered for the axis type).
fn fit_range(values: &[f64], log: bool, pad: bool) -> Option<(f64, f64)> {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    Some(if log {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if b - a < 1e-9 {
            (a - 0.5, b + 0.5)
        } else if pad {
            (a - 0.03 * (b - a), b + 0.03 * (b - a))
        } else {
            (a, b)
        };
        (10f64.powf(a), 10f64.powf(b))
    } else if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
        let h = (0.1 * lo.abs()).max(0.5);
        (lo - h, hi + h)
    } else if pad {
        let h = 0.04 * (hi - lo);
        (lo - h, hi + h)
    } else {
        (lo, hi)
    })
}

fn prepare<'a>(fig: &Figure, panel: &'a Panel) -> Result<Prepared<'a>> {
    let mut notes = panel.notes.clone();
    // Heat map first: it fixes the extent.
    let heat = match &panel.heatmap {
        None => None,
        Some(h) => {
            let xe = h.x.edges(panel.x_log);
            let ye = h.y.edges(panel.y_log);
            check_edges(fig, "x", &xe, panel.x_log)?;
            check_edges(fig, "y", &ye, panel.y_log)?;
            let (nx, ny) = (xe.len() - 1, ye.len() - 1);
            if h.values.len() != ny || h.values.iter().any(|r| r.len() != nx) {
                return Err(invalid(
                    fig,
                    format!(
                        "heat map \"{}\": values must have {ny} rows (y cells) of {nx} values (x cells)",
                        h.title
                    ),
                ));
            }
            if let Some(fl) = &h.flags {
                if fl.len() != ny || fl.iter().any(|r| r.len() != nx) {
                    return Err(invalid(
                        fig,
                        format!(
                            "heat map \"{}\": flags must have the shape of values ({ny} × {nx})",
                            h.title
                        ),
                    ));
                }
            }
            let finite: Vec<f64> = h
                .values
                .iter()
                .flatten()
                .copied()
                .filter(|v| v.is_finite())
                .collect();
            let (lo, hi) = match h.color_range {
                Some(r) => {
                    check_range(fig, "colour", r, false)?;
                    r
                }
                None => fit_range(&finite, false, false).unwrap_or((0.0, 1.0)),
            };
            let missing = nx * ny - finite.len();
            if finite.is_empty() {
                notes.push("no data in the heat map".to_string());
            } else if missing > 0 {
                notes.push(format!("grey: {missing} cell(s) without data"));
            }
            Some(PreparedHeat {
                map: h,
                xe,
                ye,
                lo,
                hi,
            })
        }
    };

    // Finite points, filtered for log axes.
    let mut clean: Vec<Vec<(f64, f64)>> = Vec::with_capacity(panel.series.len());
    for s in &panel.series {
        let n0 = s.points.len();
        let finite: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let n_nan = n0 - finite.len();
        let kept: Vec<(f64, f64)> = finite
            .iter()
            .copied()
            .filter(|p| (!panel.x_log || p.0 > 0.0) && (!panel.y_log || p.1 > 0.0))
            .collect();
        let n_log = finite.len() - kept.len();
        let name = if s.label.is_empty() {
            "series".to_string()
        } else {
            format!("\"{}\"", s.label)
        };
        if n_nan > 0 {
            notes.push(format!("{name}: {n_nan} non-finite point(s) skipped"));
        }
        if n_log > 0 {
            notes.push(format!(
                "{name}: {n_log} point(s) ≤ 0 not shown on the log axis"
            ));
        }
        clean.push(kept);
    }

    let data_x: Vec<f64> = clean
        .iter()
        .flatten()
        .map(|p| p.0)
        .chain(panel.markers.iter().filter_map(|m| match m {
            Marker::VLine { x, .. } | Marker::Point { x, .. } => Some(*x),
            Marker::HLine { .. } => None,
        }))
        .filter(|v| v.is_finite() && (!panel.x_log || *v > 0.0))
        .collect();
    let data_y: Vec<f64> = clean
        .iter()
        .flatten()
        .map(|p| p.1)
        .chain(panel.markers.iter().filter_map(|m| match m {
            Marker::HLine { y, .. } | Marker::Point { y, .. } => Some(*y),
            Marker::VLine { .. } => None,
        }))
        .filter(|v| v.is_finite() && (!panel.y_log || *v > 0.0))
        .collect();
    let no_series_data = clean.iter().all(Vec::is_empty);
    if no_series_data && heat.is_none() {
        notes.insert(0, "no data".to_string());
    }
    let default = |log: bool| if log { (1.0, 10.0) } else { (0.0, 1.0) };
    let x = match panel.x_range {
        Some(r) => {
            check_range(fig, "x", r, panel.x_log)?;
            r
        }
        None => match &heat {
            Some(h) => (h.xe[0], h.xe[h.xe.len() - 1]),
            None => {
                // Curves that are functions of x (time histories, spectra) fill the width;
                // markers, loops and loci get a margin.
                let pad = panel.series.iter().any(|s| s.kind != SeriesKind::Line)
                    || clean.iter().any(|c| c.windows(2).any(|w| w[1].0 < w[0].0))
                    || panel
                        .markers
                        .iter()
                        .any(|m| matches!(m, Marker::Point { .. }));
                fit_range(&data_x, panel.x_log, pad).unwrap_or(default(panel.x_log))
            }
        },
    };
    let y = match panel.y_range {
        Some(r) => {
            check_range(fig, "y", r, panel.y_log)?;
            r
        }
        None => match &heat {
            Some(h) => (h.ye[0], h.ye[h.ye.len() - 1]),
            None => fit_range(&data_y, panel.y_log, true).unwrap_or(default(panel.y_log)),
        },
    };
    let xa = Axis {
        lo: x.0,
        hi: x.1,
        log: panel.x_log,
    };
    let ya = Axis {
        lo: y.0,
        hi: y.1,
        log: panel.y_log,
    };
    let series = clean
        .into_iter()
        .enumerate()
        .map(|(index, pts)| {
            let runs = if panel.series[index].kind == SeriesKind::Markers {
                vec![
                    pts.into_iter()
                        .filter(|p| xa.contains(p.0) && ya.contains(p.1))
                        .collect(),
                ]
            } else {
                clip_polyline(&pts, &xa, &ya)
            };
            PreparedSeries { index, runs }
        })
        .collect();
    Ok(Prepared {
        panel,
        series,
        notes,
        x: xa,
        y: ya,
        heat,
    })
}

/// Clips a polyline to the axes' box (Liang–Barsky on each segment, in axis space, so log axes
/// clip along the drawn straight lines); returns the visible runs.
fn clip_polyline(pts: &[(f64, f64)], xa: &Axis, ya: &Axis) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| xa.contains(p.0) && ya.contains(p.1);
    if pts.iter().all(|&p| inside(p)) {
        return vec![pts.to_vec()];
    }
    let (x0, x1, y0, y1) = (xa.t(xa.lo), xa.t(xa.hi), ya.t(ya.lo), ya.t(ya.hi));
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if pts.len() == 1 && inside(pts[0]) {
        return vec![pts.to_vec()];
    }
    for w in pts.windows(2) {
        let (ax, ay) = (xa.t(w[0].0), ya.t(w[0].1));
        let (bx, by) = (xa.t(w[1].0), ya.t(w[1].1));
        let (dx, dy) = (bx - ax, by - ay);
        let mut t0 = 0.0f64;
        let mut t1 = 1.0f64;
        let mut visible = true;
        for (p, q) in [(-dx, ax - x0), (dx, x1 - ax), (-dy, ay - y0), (dy, y1 - ay)] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    visible = false;
                    break;
                }
            }
        }
        if !visible {
            if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let start = if t0 == 0.0 {
            w[0]
        } else {
            (xa.inv(ax + t0 * dx), ya.inv(ay + t0 * dy))
        };
        let end = if t1 == 1.0 {
            w[1]
        } else {
            (xa.inv(ax + t1 * dx), ya.inv(ay + t1 * dy))
        };
        if cur.is_empty() || t0 > 0.0 {
            if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            cur.push(start);
        }
        cur.push(end);
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Tick label on an axis: on a linear axis, values within 1e-9 of the span from zero are "0".
fn axis_tick(v: f64, axis: &Axis) -> String {
    if !axis.log && v.abs() < 1e-9 * (axis.hi - axis.lo) {
        return "0".to_string();
    }
    tick(&v)
}

/// Compact tick labels: up to 4 significant digits, scientific notation outside [1e-3, 1e5).
fn tick(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.00e3 -> 1e3, 2.50e-4 -> 2.5e-4
        if let Some((m, e)) = s.split_once('e') {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            return format!("{m}e{e}");
        }
        return s;
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

type DrawResult = std::result::Result<(), String>;

/// `raster`: the backend is a bitmap, whose thick polylines must be drawn as strokes of one
/// pixel ([`draw_polyline_px`]).
fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    raster: bool,
) -> Result<DrawResult> {
    let prepared: Vec<Prepared> = fig
        .panels
        .iter()
        .map(|p| prepare(fig, p))
        .collect::<Result<_>>()?;
    Ok(draw_prepared_figure(root, fig, &prepared, raster))
}

/// Largest font size from `max` down to `min` at which `text` fits in `width` pixels.
fn fitted_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: FontStyle,
    max: u32,
    min: u32,
    width: u32,
) -> (u32, bool) {
    for size in (min..=max).rev() {
        let font = TextStyle::from((FAMILY, size).into_font().style(style));
        match area.estimate_text_size(text, &font) {
            Ok((w, _)) if w <= width => return (size, true),
            Err(_) => return (size, false),
            _ => {}
        }
    }
    (min, false)
}

/// Splits `text` at spaces into lines that fit `width` pixels at `size` (a word longer than the
/// width is cut with an ellipsis: nothing is drawn past the edge).
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &FontDesc,
    width: u32,
) -> Vec<String> {
    let style = TextStyle::from(font.clone());
    let fits = |s: &str| {
        area.estimate_text_size(s, &style)
            .map(|(w, _)| w <= width)
            .unwrap_or(true)
    };
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let candidate = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if fits(&candidate) || cur.is_empty() {
            cur = candidate;
        } else {
            lines.push(std::mem::take(&mut cur));
            cur = word.to_string();
        }
    }
    lines.push(cur);
    for l in &mut lines {
        while !fits(l) && l.chars().count() > 1 {
            let mut c: Vec<char> = l.chars().collect();
            c.pop();
            if c.last() == Some(&'…') {
                c.pop();
            }
            *l = c.into_iter().collect::<String>() + "…";
        }
    }
    lines
}

/// Draws the figure title centred at the top, shrunk (22 px down to 14 px) and wrapped to fit
/// the width with a margin; returns the area below it.
fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let (w, _) = root.dim_in_pixel();
    let room = w.saturating_sub(2 * TITLE_MARGIN_PX).max(10);
    let (size, _) = fitted_size(root, title, FontStyle::Bold, 22, 14, room);
    let font = (FAMILY, size).into_font().style(FontStyle::Bold);
    let lines = wrap(root, title, &font, room);
    let line_h = size as i32 + 6;
    let top = 8;
    let style = font
        .into_text_style(root)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, l) in lines.iter().enumerate() {
        root.draw_text(l, &style, (w as i32 / 2, top + i as i32 * line_h))
            .map_err(e)?;
    }
    let used = top + lines.len() as i32 * line_h + 4;
    Ok(root.split_vertically(used).1)
}

/// Side margin kept free of any title text (px).
const TITLE_MARGIN_PX: u32 = 12;

fn draw_prepared_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    prepared: &[Prepared],
    raster: bool,
) -> DrawResult {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let area = if fig.title.is_empty() {
        root.clone()
    } else {
        draw_title(root, &fig.title)?
    };
    if prepared.is_empty() {
        area.draw_text("no panels", &(FAMILY, 16).into_text_style(&area), (20, 20))
            .map_err(e)?;
        return Ok(());
    }
    let cells = area.split_evenly(fig.layout);
    for (p, cell) in prepared.iter().zip(cells.iter()) {
        draw_panel_area(cell, p, raster)?;
    }
    Ok(())
}

fn draw_panel_area<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Prepared,
    raster: bool,
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = if p.heat.is_some() && w > 2 * COLORBAR_PX {
        let (m, b) = area.split_horizontally((w - COLORBAR_PX) as i32);
        (m, Some(b))
    } else {
        (area.clone(), None)
    };
    let (x, y) = (p.x, p.y);
    match (x.log, y.log) {
        (false, false) => draw_panel(
            &main,
            p,
            raster,
            RangedCoordf64::from(x.lo..x.hi),
            RangedCoordf64::from(y.lo..y.hi),
        )?,
        (true, false) => draw_panel(
            &main,
            p,
            raster,
            LogAxis::new(x.lo, x.hi),
            RangedCoordf64::from(y.lo..y.hi),
        )?,
        (false, true) => draw_panel(
            &main,
            p,
            raster,
            RangedCoordf64::from(x.lo..x.hi),
            LogAxis::new(y.lo, y.hi),
        )?,
        (true, true) => draw_panel(
            &main,
            p,
            raster,
            LogAxis::new(x.lo, x.hi),
            LogAxis::new(y.lo, y.hi),
        )?,
    }
    if let (Some(bar), Some(h)) = (bar, &p.heat) {
        draw_colorbar(&bar, h)?;
    }
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &PreparedHeat,
) -> DrawResult {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(55)
        .margin_right(12)
        .set_label_area_size(LabelAreaPosition::Right, 70)
        .build_cartesian_2d(0.0..1.0, h.lo..h.hi)
        .map_err(e)?;
    let scale = Axis {
        lo: h.lo,
        hi: h.hi,
        log: false,
    };
    let fmt = move |v: &f64| axis_tick(*v, &scale);
    let steps = 128;
    let dv = (h.hi - h.lo) / steps as f64;
    chart
        .draw_series((0..steps).map(|i| {
            let v0 = h.lo + i as f64 * dv;
            let c = h.map.colormap.at((i as f64 + 0.5) / steps as f64);
            Rectangle::new([(0.0, v0), (1.0, v0 + dv)], c.filled())
        }))
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(h.map.color_label.as_str())
        .y_label_formatter(&fmt)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(e)?;
    Ok(())
}

fn draw_panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    p: &Prepared,
    raster: bool,
    x: X,
    y: Y,
) -> DrawResult
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let panel = p.panel;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72);
    let caption;
    if !panel.title.is_empty() {
        let room = area
            .dim_in_pixel()
            .0
            .saturating_sub(2 * TITLE_MARGIN_PX)
            .max(10);
        let (size, _) = fitted_size(area, &panel.title, FontStyle::Normal, 17, 11, room);
        let font = (FAMILY, size).into_font();
        caption = wrap(area, &panel.title, &font, room).join(" ");
        builder.caption(&caption, font);
    }
    let mut chart = builder.build_cartesian_2d(x, y).map_err(e)?;
    let (xa, ya) = (p.x, p.y);
    let fx = move |v: &f64| axis_tick(*v, &xa);
    let fy = move |v: &f64| axis_tick(*v, &ya);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.14))
        .draw()
        .map_err(e)?;

    let mut legend_entries = 0usize;
    if let Some(h) = &p.heat {
        let nx = h.xe.len() - 1;
        chart
            .draw_series(h.map.values.iter().enumerate().flat_map(|(iy, row)| {
                row.iter().enumerate().map(move |(ix, &v)| {
                    let c = if v.is_finite() {
                        h.map.colormap.at((v - h.lo) / (h.hi - h.lo))
                    } else {
                        NO_DATA
                    };
                    Rectangle::new(
                        [(h.xe[ix], h.ye[iy]), (h.xe[ix + 1], h.ye[iy + 1])],
                        c.filled(),
                    )
                })
            }))
            .map_err(e)?;
        if let Some(flags) = &h.map.flags {
            let hatch = ShapeStyle {
                color: BLACK.mix(0.75),
                filled: false,
                stroke_width: 1,
            };
            let cells: Vec<(usize, usize)> = flags
                .iter()
                .enumerate()
                .flat_map(|(iy, r)| {
                    r.iter()
                        .enumerate()
                        .filter(|(_, f)| **f)
                        .map(move |(ix, _)| (ix, iy))
                })
                .collect();
            debug_assert!(cells.iter().all(|(ix, _)| *ix < nx));
            let anno = chart
                .draw_series(cells.iter().map(|&(ix, iy)| {
                    PathElement::new(
                        vec![(h.xe[ix], h.ye[iy]), (h.xe[ix + 1], h.ye[iy + 1])],
                        hatch,
                    )
                }))
                .map_err(e)?;
            if !h.map.flag_label.is_empty() && !cells.is_empty() {
                anno.label(h.map.flag_label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y + 6), (x + 12, y - 6)], hatch)
                });
                legend_entries += 1;
            }
            chart
                .draw_series(cells.iter().map(|&(ix, iy)| {
                    PathElement::new(
                        vec![(h.xe[ix], h.ye[iy + 1]), (h.xe[ix + 1], h.ye[iy])],
                        hatch,
                    )
                }))
                .map_err(e)?;
        }
    }

    let plot_w = chart.plotting_area().dim_in_pixel().0 as usize;
    for s in &p.series {
        let spec = &panel.series[s.index];
        let color = palette(spec.color.unwrap_or(s.index));
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let mut labelled = spec.label.is_empty();
        for run in &s.runs {
            let pts = {
                let to_px = |q: (f64, f64)| {
                    let b = chart.backend_coord(&q);
                    (b.0 as f64, b.1 as f64)
                };
                decimate(run, plot_w, to_px)
            };
            if pts.is_empty() {
                continue;
            }
            if matches!(spec.kind, SeriesKind::Line | SeriesKind::LineMarkers) {
                let anno = if spec.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(pts.iter().copied(), 9, 5, style))
                        .map_err(e)?
                } else if raster {
                    let px: Vec<(i32, i32)> = pts.iter().map(|q| chart.backend_coord(q)).collect();
                    draw_polyline_px(chart.plotting_area(), &px, color).map_err(e)?;
                    chart
                        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                        .map_err(e)?
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), style))
                        .map_err(e)?
                };
                if !labelled {
                    anno.label(spec.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                    labelled = true;
                    legend_entries += 1;
                }
            }
            if matches!(spec.kind, SeriesKind::Markers | SeriesKind::LineMarkers) {
                let anno = chart
                    .draw_series(pts.iter().map(|&q| Circle::new(q, 3, color.filled())))
                    .map_err(e)?;
                if !labelled {
                    anno.label(spec.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + 11, y), 3, color.filled()));
                    labelled = true;
                    legend_entries += 1;
                }
            }
        }
    }

    // Reference lines and annotated points.
    let guide = ShapeStyle {
        color: RGBColor(60, 60, 60).mix(0.8),
        filled: false,
        stroke_width: 1,
    };
    let text_style = (FAMILY, 12).into_font().color(&RGBColor(40, 40, 40));
    // Label boxes of the annotated points drawn so far (pixels), so that a label never covers
    // another one.
    let mut placed: Vec<LabelBox> = Vec::new();
    for m in &panel.markers {
        match m {
            Marker::VLine { x, label } if x.is_finite() && xa.contains(*x) => {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(*x, ya.lo), (*x, ya.hi)],
                        6,
                        4,
                        guide,
                    ))
                    .map_err(e)?;
                if !label.is_empty() {
                    // Labels of lines in the right quarter go to their left.
                    let right = xa.t(*x) > xa.t(xa.lo) + 0.75 * (xa.t(xa.hi) - xa.t(xa.lo));
                    let dx = if right {
                        let w = area
                            .estimate_text_size(label, &text_style)
                            .map_or(7 * label.chars().count() as u32, |s| s.0);
                        -4 - w as i32
                    } else {
                        4
                    };
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((*x, ya.hi))
                                + Text::new(label.clone(), (dx, 2), text_style.clone()),
                        ))
                        .map_err(e)?;
                }
            }
            Marker::HLine { y, label } if y.is_finite() && ya.contains(*y) => {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(xa.lo, *y), (xa.hi, *y)],
                        6,
                        4,
                        guide,
                    ))
                    .map_err(e)?;
                if !label.is_empty() {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((xa.lo, *y))
                                + Text::new(label.clone(), (4, -16), text_style.clone()),
                        ))
                        .map_err(e)?;
                }
            }
            Marker::Point { x, y, label }
                if x.is_finite() && y.is_finite() && xa.contains(*x) && ya.contains(*y) =>
            {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (*x, *y),
                        6,
                        ShapeStyle {
                            color: BLACK.to_rgba(),
                            filled: false,
                            stroke_width: 2,
                        },
                    )))
                    .map_err(e)?;
                if !label.is_empty() {
                    // Labels of points in the right quarter go to their left.
                    let right = xa.t(*x) > xa.t(xa.lo) + 0.75 * (xa.t(xa.hi) - xa.t(xa.lo));
                    let width = 7 * label.chars().count() as i32;
                    let dx = if right { -8 - width } else { 8 };
                    let at = chart.backend_coord(&(*x, *y));
                    let dy = place_label(&mut placed, at, dx, width);
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((*x, *y))
                                + Text::new(label.clone(), (dx, dy), text_style.clone()),
                        ))
                        .map_err(e)?;
                }
            }
            _ => {}
        }
    }

    if panel.legend && legend_entries > 0 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FAMILY, 13))
            .draw()
            .map_err(e)?;
    }

    // Notes, top-left inside the plotting area.
    let pa = chart.plotting_area().strip_coord_spec();
    let note_style = (FAMILY, 12)
        .into_font()
        .style(FontStyle::Italic)
        .color(&RGBColor(150, 30, 30))
        .into_text_style(&pa);
    for (i, n) in p.notes.iter().enumerate() {
        pa.draw_text(n, &note_style, (6, 4 + 15 * i as i32))
            .map_err(e)?;
    }
    Ok(())
}

/// Draws a 2-px polyline given in absolute pixels, segment by segment (Bresenham), each pixel
/// of the segment as a 2 × 2 block of the solid colour.
///
/// A bitmap backend fills a thick polyline as one polygon around the whole path; for a dense
/// trace (every pixel column going down to its minimum and up to its maximum, as the
/// decimation leaves it) that polygon crosses itself and its even–odd fill leaves only scattered
/// dots; its antialiased thin lines leave gaps on short shallow segments. Pixels set one by one
/// stay continuous.
fn draw_polyline_px<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    px: &[(i32, i32)],
    color: RGBColor,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pa = area.strip_coord_spec();
    let (bx, by) = pa.get_base_pixel();
    let (w, h) = pa.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let put = |x: i32, y: i32| -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (u, v) = (x + dx, y + dy);
            if u >= 0 && v >= 0 && u < w && v < h {
                pa.draw_pixel((u, v), &color)?;
            }
        }
        Ok(())
    };
    let rel: Vec<(i32, i32)> = px.iter().map(|&(x, y)| (x - bx, y - by)).collect();
    if rel.len() == 1 {
        put(rel[0].0, rel[0].1)?;
    }
    for s in rel.windows(2) {
        let ((mut x0, mut y0), (x1, y1)) = (s[0], s[1]);
        let dx = (x1 - x0).abs();
        let dy = -(y1 - y0).abs();
        let sx = if x0 < x1 { 1 } else { -1 };
        let sy = if y0 < y1 { 1 } else { -1 };
        let mut err = dx + dy;
        loop {
            put(x0, y0)?;
            if x0 == x1 && y0 == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x0 += sx;
            }
            if e2 <= dx {
                err += dx;
                y0 += sy;
            }
        }
    }
    Ok(())
}

/// A label's box in pixels: left, top, right, bottom.
type LabelBox = (i32, i32, i32, i32);

/// Height of a point label's line, pixels (13 px text and a gap).
const LABEL_LINE_PX: i32 = 17;

/// The vertical offset of a point label drawn `dx` pixels right of the point at pixel `at`,
/// `width` pixels wide: 16 px above the point, or moved down a line at a time (at most five)
/// until it covers no label in `placed`; its box is added to `placed`.
fn place_label(placed: &mut Vec<LabelBox>, at: (i32, i32), dx: i32, width: i32) -> i32 {
    let overlaps = |a: &LabelBox, b: &LabelBox| a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3;
    let boxed = |dy: i32| {
        let (x0, y0) = (at.0 + dx, at.1 + dy);
        (x0, y0, x0 + width, y0 + LABEL_LINE_PX)
    };
    let mut dy = -16;
    for _ in 0..5 {
        if !placed.iter().any(|b| overlaps(b, &boxed(dy))) {
            break;
        }
        dy += LABEL_LINE_PX;
    }
    placed.push(boxed(dy));
    dy
}

#[cfg(test)]
mod tests {

    #[test]
    fn point_labels_near_each_other_do_not_overlap() {
        // Two points 3 px apart (the root locus' crossing and its dominant pole near the
        // origin): the second label moves down a line; a label far away stays where it was.
        let mut placed = Vec::new();
        assert_eq!(super::place_label(&mut placed, (100, 100), 8, 200), -16);
        let dy = super::place_label(&mut placed, (103, 102), 8, 150);
        assert_eq!(dy, -16 + super::LABEL_LINE_PX);
        let (a, b) = (placed[0], placed[1]);
        assert!(b.1 >= a.3, "{a:?} {b:?}");
        assert_eq!(super::place_label(&mut placed, (400, 300), 8, 100), -16);
    }
    use super::*;

    #[test]
    fn ticks() {
        assert_eq!(tick(&0.0), "0");
        assert_eq!(tick(&1.0), "1");
        assert_eq!(tick(&2.5), "2.5");
        assert_eq!(tick(&-0.125), "-0.125");
        assert_eq!(tick(&1000.0), "1000");
        assert_eq!(tick(&1e6), "1e6");
        assert_eq!(tick(&2.5e-4), "2.5e-4");
        assert_eq!(tick(&(0.1 + 0.2)), "0.3");
        let lin = Axis {
            lo: -0.1,
            hi: 0.1,
            log: false,
        };
        assert_eq!(axis_tick(1.39e-17, &lin), "0");
        assert_eq!(axis_tick(0.02, &lin), "0.02");
        let log = Axis {
            lo: 1e-3,
            hi: 1.0,
            log: true,
        };
        assert_eq!(axis_tick(0.002, &log), "0.002");
        assert_eq!(axis_tick(1e-9, &log), "1e-9");
    }

    #[test]
    fn clipping() {
        let xa = Axis {
            lo: 0.0,
            hi: 1.0,
            log: false,
        };
        let ya = xa;
        let runs = clip_polyline(&[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5)], &xa, &ya);
        assert_eq!(runs, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
        // Leaves and re-enters: two runs.
        let runs = clip_polyline(&[(0.1, 0.5), (0.2, 2.0), (0.3, 0.5), (0.4, 0.5)], &xa, &ya);
        assert_eq!(runs.len(), 2);
        assert!(runs.iter().flatten().all(|p| p.1 <= 1.0 + 1e-12));
        // Entirely outside.
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], &xa, &ya).is_empty());
    }
}
