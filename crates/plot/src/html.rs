//! Self-contained interactive HTML reports: one file holding the figures as data (JSON), the
//! project's own canvas plotting code (`html/plot.js`, embedded with `include_str!`) and the
//! tables of the text report. It opens from `file://` with no network and no other file: drag
//! a box to zoom, double-click to reset, the value under the pointer is shown below each panel
//! (the cell's value on a heat map).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::error::{PlotError, Result};
use crate::figure::{Figure, Marker, Panel, Series, SeriesKind};

/// The plotting code, served inside every report.
pub const PLOT_JS: &str = include_str!("html/plot.js");

/// Points kept per series in a report (long records are reduced, keeping every bucket's
/// minimum and maximum, so peaks survive).
pub const MAX_POINTS: usize = 4000;

/// One part of a report.
#[derive(Debug, Clone, PartialEq)]
pub enum Section {
    /// A heading.
    Heading(String),
    /// An interactive figure.
    Figure(Figure),
    /// Markdown text (headings, paragraphs, `|` tables, fenced code), as the text reports
    /// write it.
    Markdown(String),
}

/// An interactive report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// The page title.
    pub title: String,
    /// The parts, in order.
    pub sections: Vec<Section>,
}

impl Report {
    /// An empty report.
    pub fn new(title: impl Into<String>) -> Report {
        Report {
            title: title.into(),
            sections: Vec::new(),
        }
    }

    /// The number of figure panels the page draws.
    pub fn panel_count(&self) -> usize {
        self.sections
            .iter()
            .map(|s| match s {
                Section::Figure(f) => f.panels.len(),
                _ => 0,
            })
            .sum()
    }

    /// The page.
    pub fn to_html(&self) -> String {
        let mut body = String::new();
        let mut n = 0;
        for s in &self.sections {
            match s {
                Section::Heading(h) => {
                    let _ = writeln!(body, "<h2>{}</h2>", esc(h));
                }
                Section::Markdown(m) => body.push_str(&markdown(m)),
                Section::Figure(f) => {
                    n += 1;
                    let id = format!("fig{n}");
                    let data = figure_json(f).to_string().replace("</", "<\\/");
                    let _ = writeln!(
                        body,
                        "<h3>{}</h3>\n<div class=\"dss-figure\" data-figure=\"{id}\"></div>\n<script type=\"application/json\" id=\"{id}\">{data}</script>",
                        esc(&f.title)
                    );
                }
            }
        }
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'\">\n<title>{t}</title>\n<style>{CSS}</style></head>\n<body data-expected-panels=\"{p}\">\n<h1>{t}</h1>\n<p class=\"hint\">Drag a box on a panel to zoom, double-click to reset; the value under the pointer is shown below the panel.</p>\n{body}<script>{PLOT_JS}</script>\n</body></html>\n",
            t = esc(&self.title),
            p = self.panel_count(),
        )
    }

    /// Writes the page to `path`; returns it.
    pub fn write(&self, path: &Path) -> Result<PathBuf> {
        std::fs::write(path, self.to_html()).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(path.to_path_buf())
    }
}

const CSS: &str = "body{font-family:sans-serif;margin:1.5em;max-width:1500px;color:#111}\
h1{font-size:1.4em}h2{font-size:1.2em;margin-top:1.6em}h3{font-size:1em;font-weight:normal}\
.hint{color:#555;font-size:.9em}.dss-grid{display:grid;gap:8px}\
canvas.dss-panel{width:100%;border:1px solid #ddd;cursor:crosshair}\
.dss-info{font-size:.85em;color:#333;min-height:1.2em}\
table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:.9em}\
th{background:#f1f1f1}pre{background:#f6f6f6;padding:.6em;overflow-x:auto}";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Inline Markdown: `code`, **bold**, *italic*, escaped `\|`.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    let mut bold = false;
    let mut it = esc(s)
        .replace("\\|", "|")
        .chars()
        .collect::<Vec<_>>()
        .into_iter()
        .peekable();
    while let Some(c) = it.next() {
        match c {
            '`' => {
                out.push_str(if code { "</code>" } else { "<code>" });
                code = !code;
            }
            '*' if !code && it.peek() == Some(&'*') => {
                it.next();
                out.push_str(if bold { "</b>" } else { "<b>" });
                bold = !bold;
            }
            _ => out.push(c),
        }
    }
    if code {
        out.push_str("</code>");
    }
    if bold {
        out.push_str("</b>");
    }
    out
}

fn cells(line: &str) -> Vec<String> {
    let t = line.trim().trim_start_matches('|').trim_end_matches('|');
    // Split on | not preceded by a backslash.
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev = ' ';
    for c in t.chars() {
        if c == '|' && prev != '\\' {
            out.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
        prev = c;
    }
    out.push(cur);
    out.into_iter().map(|c| c.trim().to_string()).collect()
}

/// A small Markdown subset to HTML: `#` headings, `|` tables, fenced code, `-` lists,
/// paragraphs.
pub fn markdown(text: &str) -> String {
    let mut out = String::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    let mut para: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, out: &mut String| {
        if !para.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", inline(&para.join(" ")));
            para.clear();
        }
    };
    while i < lines.len() {
        let l = lines[i];
        let t = l.trim();
        if t.starts_with("```") {
            flush(&mut para, &mut out);
            i += 1;
            out.push_str("<pre>");
            while i < lines.len() && !lines[i].trim().starts_with("```") {
                out.push_str(&esc(lines[i]));
                out.push('\n');
                i += 1;
            }
            out.push_str("</pre>\n");
        } else if t.starts_with('|') {
            flush(&mut para, &mut out);
            out.push_str("<table>\n");
            let mut first = true;
            while i < lines.len() && lines[i].trim().starts_with('|') {
                let row = cells(lines[i]);
                let sep = row
                    .iter()
                    .all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':')));
                if !sep {
                    let tag = if first { "th" } else { "td" };
                    out.push_str("<tr>");
                    for c in &row {
                        let _ = write!(out, "<{tag}>{}</{tag}>", inline(c));
                    }
                    out.push_str("</tr>\n");
                    first = false;
                }
                i += 1;
            }
            out.push_str("</table>\n");
            continue;
        } else if let Some(h) = t.strip_prefix('#') {
            flush(&mut para, &mut out);
            let level = 1 + h.chars().take_while(|&c| c == '#').count();
            let h = h.trim_start_matches('#').trim();
            let level = (level + 1).min(6);
            let _ = writeln!(out, "<h{level}>{}</h{level}>", inline(h));
        } else if let Some(item) = t.strip_prefix("- ") {
            flush(&mut para, &mut out);
            let _ = writeln!(out, "<ul><li>{}</li></ul>", inline(item));
        } else if t.is_empty() {
            flush(&mut para, &mut out);
        } else {
            para.push(t);
        }
        i += 1;
    }
    flush(&mut para, &mut out);
    out
}

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn pair(p: (f64, f64)) -> Value {
    json!([num(p.0), num(p.1)])
}

/// Reduces a series to about [`MAX_POINTS`]: per bucket of consecutive points, the first, the
/// lowest, the highest and the last, in their order.
fn reduce(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(MAX_POINTS / 4);
    let mut out = Vec::with_capacity(MAX_POINTS + 4);
    for chunk in points.chunks(bucket) {
        let mut idx = vec![0, chunk.len() - 1];
        let finite = |k: &usize| chunk[*k].1.is_finite();
        if let Some(lo) = (0..chunk.len())
            .filter(finite)
            .min_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
        {
            idx.push(lo);
        }
        if let Some(hi) = (0..chunk.len())
            .filter(finite)
            .max_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
        {
            idx.push(hi);
        }
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().map(|k| chunk[k]));
    }
    out
}

fn series_json(i: usize, s: &Series) -> Value {
    // Loops (x not monotone) are thinned by stride; their shape has no spikes to keep.
    let monotone = s.points.windows(2).all(|w| w[1].0 >= w[0].0);
    let pts: Vec<(f64, f64)> = if monotone || s.points.len() <= MAX_POINTS {
        reduce(&s.points)
    } else {
        let step = s.points.len().div_ceil(MAX_POINTS);
        s.points.iter().copied().step_by(step).collect()
    };
    json!({
        "label": s.label,
        "color": s.color.unwrap_or(i),
        "dashed": s.dashed,
        "kind": match s.kind {
            SeriesKind::Line => "line",
            SeriesKind::Markers => "markers",
            SeriesKind::LineMarkers => "both",
        },
        "points": pts.into_iter().map(pair).collect::<Vec<_>>(),
    })
}

fn panel_json(p: &Panel) -> Value {
    let markers: Vec<Value> = p
        .markers
        .iter()
        .filter_map(|m| match m {
            Marker::VLine { x, label } if x.is_finite() => {
                Some(json!({"vline": x, "label": label}))
            }
            Marker::HLine { y, label } if y.is_finite() => {
                Some(json!({"hline": y, "label": label}))
            }
            Marker::Point { x, y, label } if x.is_finite() && y.is_finite() => {
                Some(json!({"x": x, "y": y, "label": label}))
            }
            _ => None,
        })
        .collect();
    let heat = p.heatmap.as_ref().map(|h| {
        let finite: Vec<f64> = h.values.iter().flatten().copied().filter(|v| v.is_finite()).collect();
        let (lo, hi) = h.color_range.unwrap_or_else(|| {
            let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) }
        });
        json!({
            "xe": h.x.edges(p.x_log),
            "ye": h.y.edges(p.y_log),
            "values": h.values.iter().map(|r| r.iter().map(|&v| num(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "flags": h.flags,
            "flag_label": h.flag_label,
            "color_label": h.color_label,
            "lo": lo,
            "hi": hi,
        })
    });
    json!({
        "title": p.title,
        "x_label": p.x_label,
        "y_label": p.y_label,
        "x_log": p.x_log,
        "y_log": p.y_log,
        "x_range": p.x_range.map(|r| json!([r.0, r.1])),
        "y_range": p.y_range.map(|r| json!([r.0, r.1])),
        "legend": p.legend,
        "series": p.series.iter().enumerate().map(|(i, s)| series_json(i, s)).collect::<Vec<_>>(),
        "markers": markers,
        "heatmap": heat,
    })
}

/// The figure as the JSON the page's plotting code reads.
pub fn figure_json(f: &Figure) -> Value {
    json!({
        "title": f.title,
        "width": f.width,
        "height": f.height,
        "layout": [f.layout.0, f.layout.1],
        "panels": f.panels.iter().map(panel_json).collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_is_one_self_contained_page() {
        let t: Vec<f64> = (0..40_000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|x| (x * 5.0).sin()).collect();
        let mut y2 = y.clone();
        y2[20_000] = 9.0;
        let fig = Figure::stacked(
            "a </script> title",
            vec![Panel::new("p", "time (s)", "y (m)").with(Series::from_xy("s", &t, &y2))],
        );
        let mut r = Report::new("Report & test");
        r.sections.push(Section::Figure(fig.clone()));
        r.sections.push(Section::Markdown(
            "# Table\n\n| a | b \\| c |\n|---|---|\n| 1 | `x` |\n\ntext **bold**".into(),
        ));
        let html = r.to_html();
        assert!(html.contains("<title>Report &amp; test</title>"));
        assert!(html.contains("<th>b | c</th>") && html.contains("<td><code>x</code></td>"));
        assert!(html.contains("<b>bold</b>"));
        // No external reference of any kind.
        for bad in ["src=\"http", "href=\"http", "<link", "src=\"//", "@import"] {
            assert!(!html.contains(bad), "{bad}");
        }
        // The embedded JSON cannot end the script early, and the spike survives the reduction.
        assert_eq!(html.matches("</script>").count(), 2);
        let v = figure_json(&fig);
        let pts = v["panels"][0]["series"][0]["points"].as_array().unwrap();
        assert!(pts.len() <= MAX_POINTS + 8, "{}", pts.len());
        assert!(pts.iter().any(|p| p[1].as_f64() == Some(9.0)));
        assert_eq!(r.panel_count(), 1);
    }
}
