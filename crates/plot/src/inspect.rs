//! Checks of a rendered figure for the defects a reader notices first, on the drawn pixels and
//! the SVG text rather than on the description:
//!
//! * **continuous traces** — every solid line series, rendered alone in its panel to a bitmap,
//!   must be one 8-connected run of pixels of its colour (a trace drawn as scattered dots falls
//!   apart into hundreds of pieces);
//! * **nothing cut off** — a border of [`BORDER_PX`] pixels around the bitmap must be blank
//!   (a title or label wider than the canvas leaves ink at the edges);
//! * **labelled axes with units** — every panel (and colour bar) has an x and a y label ending
//!   in a unit in parentheses, e.g. `time (s)` or `coherence (-)`, and the labels appear as text
//!   in the SVG.
//!
//! Used by the tests that render every figure the toolkit makes.

use crate::colormap::palette;
use crate::error::Result;
use crate::figure::{Figure, SeriesKind};

/// Width of the border that must stay blank (px).
pub const BORDER_PX: usize = 3;

/// The defects found in `fig` (empty: none), each a sentence naming the panel and series.
pub fn defects(fig: &Figure) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let (w, h) = (fig.width as usize, fig.height as usize);
    let rgb = crate::render::rgb_pixels(fig)?;
    if let Some((x, y)) = ink_in_border(&rgb, w, h) {
        out.push(format!(
            "\"{}\": ink at pixel ({x}, {y}), within {BORDER_PX} px of the edge: something is cut off",
            fig.title
        ));
    }
    let svg = fig.to_svg_string()?;
    for (i, p) in fig.panels.iter().enumerate() {
        let name = if p.title.is_empty() {
            format!("panel {}", i + 1)
        } else {
            format!("panel \"{}\"", p.title)
        };
        let mut labels = vec![("x", p.x_label.as_str()), ("y", p.y_label.as_str())];
        if let Some(hm) = &p.heatmap {
            labels.push(("colour-bar", hm.color_label.as_str()));
        }
        for (axis, label) in labels {
            if !has_unit(label) {
                out.push(format!(
                    "\"{}\", {name}: {axis} label \"{label}\" has no unit in parentheses",
                    fig.title
                ));
            } else if !svg.contains(&xml_escape(label)) {
                out.push(format!(
                    "\"{}\", {name}: {axis} label \"{label}\" is not drawn",
                    fig.title
                ));
            }
        }
        for (k, s) in p.series.iter().enumerate() {
            let finite = s
                .points
                .iter()
                .filter(|q| q.0.is_finite() && q.1.is_finite())
                .count();
            let c = palette(s.color.unwrap_or(k));
            let grey = c.0.max(c.1).max(c.2) - c.0.min(c.1).min(c.2) < 40;
            if s.kind != SeriesKind::Line || s.dashed || finite < 2 || grey {
                continue;
            }
            let pieces = pieces_alone(fig, i, k)?;
            if pieces != 1 {
                out.push(format!(
                    "\"{}\", {name}: series \"{}\" is drawn in {pieces} separate pieces, not one continuous trace",
                    fig.title, s.label
                ));
            }
        }
    }
    Ok(out)
}

/// Whether `label` ends with a unit in parentheses, e.g. `drift (mm)`.
pub fn has_unit(label: &str) -> bool {
    let l = label.trim_end();
    match (l.rfind('('), l.ends_with(')')) {
        (Some(i), true) => i > 0 && l.len() - i > 2,
        _ => false,
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn ink_in_border(rgb: &[u8], w: usize, h: usize) -> Option<(usize, usize)> {
    for y in 0..h {
        for x in 0..w {
            let edge = x < BORDER_PX || y < BORDER_PX || x >= w - BORDER_PX || y >= h - BORDER_PX;
            if edge {
                let i = 3 * (y * w + x);
                if rgb[i..i + 3].iter().any(|&c| c < 235) {
                    return Some((x, y));
                }
            }
        }
    }
    None
}

/// Renders panel `pi` with series `si` alone (no heat map, markers, legend or other series; the
/// other panels empty) and counts the 8-connected pieces of pixels of the series' colour.
fn pieces_alone(fig: &Figure, pi: usize, si: usize) -> Result<usize> {
    let mut f = fig.clone();
    for (j, p) in f.panels.iter_mut().enumerate() {
        let keep = (j == pi).then(|| p.series[si].clone());
        p.series.clear();
        p.markers.clear();
        p.notes.clear();
        p.heatmap = None;
        p.legend = false;
        if let Some(s) = keep {
            p.series.push(s);
        }
    }
    let s = &f.panels[pi].series[0];
    let color = palette(s.color.unwrap_or(si));
    let c = [color.0, color.1, color.2];
    let (w, h) = (f.width as usize, f.height as usize);
    let rgb = crate::render::rgb_pixels(&f)?;
    let ink: Vec<bool> = rgb.chunks(3).map(|p| of_colour(p, c)).collect();
    Ok(components(&ink, w, h))
}

/// Whether pixel `p` is the colour `c` blended over white with an opacity of at least 0.5
/// (antialiased black text, whose greys lie on no palette colour's blend line, is not).
fn of_colour(p: &[u8], c: [u8; 3]) -> bool {
    // The channel where c differs most from white gives the opacity.
    let k = (0..3).max_by_key(|&k| 255 - c[k] as i32).unwrap_or(0);
    let span = 255.0 - c[k] as f64;
    if span < 30.0 {
        return false;
    }
    let a = (255.0 - p[k] as f64) / span;
    if !(0.5..=1.05).contains(&a) {
        return false;
    }
    (0..3).all(|j| {
        let want = 255.0 - a * (255.0 - c[j] as f64);
        (p[j] as f64 - want).abs() <= 10.0
    })
}

/// Number of 8-connected components of `ink` (a `w × h` mask).
fn components(ink: &[bool], w: usize, h: usize) -> usize {
    let mut seen = vec![false; ink.len()];
    let mut n = 0;
    let mut stack = Vec::new();
    for start in 0..ink.len() {
        if !ink[start] || seen[start] {
            continue;
        }
        n += 1;
        seen[start] = true;
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if ink[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure::{Panel, Series};

    #[test]
    fn units_and_components() {
        assert!(has_unit("time (s)"));
        assert!(has_unit("coherence (-)"));
        assert!(!has_unit("storey 0"));
        assert!(!has_unit("()"));
        let ink = [
            true, false, false, //
            false, true, false, //
            false, false, true,
        ];
        assert_eq!(components(&ink, 3, 3), 1);
        let ink = [true, false, true];
        assert_eq!(components(&ink, 3, 1), 2);
    }

    #[test]
    fn a_dense_noisy_trace_is_one_piece_and_a_long_title_stays_inside() {
        // 40,000 samples of noise-like data in 1000 px: the case that came out as dots.
        let t: Vec<f64> = (0..40_000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&x| (x * 37.0).sin() * (x * 3.1).cos() + 0.3 * (x * 911.0).sin())
            .collect();
        let title = "A title much longer than the canvas is wide, as a description's title joined with \
                     the scheme, its verdict, the remarks and the maximum error would make it";
        let fig = Figure::stacked(
            title,
            vec![
                Panel::new(
                    "a panel title that is also rather long for a small panel, repeated",
                    "time (s)",
                    "acceleration (m/s²)",
                )
                .with(Series::from_xy("a", &t, &y)),
            ],
        );
        let d = defects(&fig).unwrap();
        assert!(d.is_empty(), "{d:#?}");
        // And the check does see a broken trace: a line leaving the axes' range for a while
        // is two pieces.
        let step = vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (1.01, 10.0),
            (2.0, 10.0),
            (2.01, 0.0),
            (3.0, 0.0),
        ];
        let mut p = Panel::new("", "time (s)", "y (m)").with(Series::line("step", step));
        p.y_range = Some((-1.0, 1.0));
        let clipped = Figure::single("clipped", p);
        let d = defects(&clipped).unwrap();
        assert!(d.iter().any(|m| m.contains("separate pieces")), "{d:#?}");
        // A label without a unit.
        let mut bad = fig;
        bad.panels[0].y_label = "storey 0".into();
        let d = defects(&bad).unwrap();
        assert!(d.iter().any(|m| m.contains("no unit")), "{d:#?}");
    }
}
