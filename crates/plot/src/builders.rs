//! Ready-made figures used by the domain crates.

use num_complex::Complex64;

use crate::figure::{Figure, Marker, Panel, Series, SeriesKind};

/// Unwraps a phase sequence in degrees so that consecutive values differ by less than 180°.
pub fn unwrap_phase_deg(phase_deg: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(phase_deg.len());
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for &p in phase_deg {
        if !p.is_finite() {
            out.push(p);
            continue;
        }
        if let Some(q) = prev {
            let d = p + offset - q;
            offset -= 360.0 * (d / 360.0).round();
        }
        let v = p + offset;
        out.push(v);
        prev = Some(v);
    }
    out
}

/// A Bode plot: magnitude (dB) and unwrapped phase (degrees) against frequency (Hz, log axis),
/// one series per response, and a coherence panel (0 to 1) when `coherence` is given.
///
/// Frequencies ≤ 0 and responses of zero magnitude are skipped with a note. Responses longer or
/// shorter than `freq_hz` use the common length.
pub fn bode(
    freq_hz: &[f64],
    responses: &[(&str, Vec<Complex64>)],
    coherence: Option<&[(&str, Vec<f64>)]>,
) -> Figure {
    bode_with(freq_hz, responses, coherence, None)
}

/// A Bode plot whose magnitude is drawn in its own `unit` on a logarithmic axis rather than in
/// decibels: for responses with a physical dimension (a specimen's dynamic stiffness in N/m),
/// where "dB of N/m" means nothing to a reader. Otherwise as [`bode`].
pub fn bode_absolute(
    freq_hz: &[f64],
    responses: &[(&str, Vec<Complex64>)],
    coherence: Option<&[(&str, Vec<f64>)]>,
    unit: &str,
) -> Figure {
    bode_with(freq_hz, responses, coherence, Some(unit))
}

fn bode_with(
    freq_hz: &[f64],
    responses: &[(&str, Vec<Complex64>)],
    coherence: Option<&[(&str, Vec<f64>)]>,
    unit: Option<&str>,
) -> Figure {
    let mut mag = match unit {
        None => Panel::new("Magnitude", "frequency (Hz)", "magnitude (dB)"),
        Some(u) => Panel::new("Magnitude", "frequency (Hz)", format!("|G| ({u})")),
    };
    mag.y_log = unit.is_some();
    let mut phase = Panel::new("Phase", "frequency (Hz)", "phase (deg)");
    mag.x_log = true;
    phase.x_log = true;
    phase.legend = false;
    for (i, (label, h)) in responses.iter().enumerate() {
        let db: Vec<(f64, f64)> = freq_hz
            .iter()
            .zip(h)
            .map(|(&f, z)| {
                (
                    f,
                    if unit.is_some() {
                        z.norm()
                    } else {
                        20.0 * z.norm().log10()
                    },
                )
            })
            .collect();
        let ph: Vec<f64> = h.iter().map(|z| z.arg().to_degrees()).collect();
        let ph = unwrap_phase_deg(&ph);
        mag.series.push(Series::line(*label, db).color(i));
        phase
            .series
            .push(Series::line(*label, freq_hz.iter().copied().zip(ph).collect()).color(i));
    }
    let mut panels = vec![mag, phase];
    if let Some(coh) = coherence {
        let mut c = Panel::new("Coherence", "frequency (Hz)", "coherence (-)");
        c.x_log = true;
        c.y_range = Some((0.0, 1.05));
        for (i, (label, g)) in coh.iter().enumerate() {
            c.series.push(
                Series::line(
                    *label,
                    freq_hz.iter().copied().zip(g.iter().copied()).collect(),
                )
                .color(i),
            );
        }
        panels.push(c);
    }
    Figure::stacked("Bode plot", panels)
}

/// One panel of [`time_histories`]: the y-axis label and the `(label, values)` series.
pub type Group<'a> = (&'a str, Vec<(&'a str, &'a [f64])>);

/// Time histories: one panel per group `(y label, [(series label, values)])`, all against the
/// common time vector `t` (s). Values are paired with `t` up to the shorter length.
pub fn time_histories(title: &str, t: &[f64], groups: &[Group]) -> Figure {
    let panels = groups
        .iter()
        .map(|(y_label, series)| {
            let mut p = Panel::new("", "time (s)", *y_label);
            for (i, (label, y)) in series.iter().enumerate() {
                p.series.push(Series::from_xy(*label, t, y).color(i));
            }
            p
        })
        .collect();
    Figure::stacked(title, panels)
}

/// x–y loops (e.g. force–displacement hysteresis): one curve per `(label, x, y)`.
pub fn xy_loops(
    title: &str,
    x_label: &str,
    y_label: &str,
    loops: &[(&str, &[f64], &[f64])],
) -> Figure {
    let mut p = Panel::new("", x_label, y_label);
    for (i, (label, x, y)) in loops.iter().enumerate() {
        p.series.push(Series::from_xy(*label, x, y).color(i));
    }
    Figure::single(title, p)
}

/// A root locus: each branch `[(re, im), …]` as a line (its first point, usually the open-loop
/// pole, marked with a dot), the imaginary axis dashed, and the `marked` points `(re, im, label)`
/// as labelled crosses (e.g. the closed-loop poles of the design).
pub fn root_locus(branches: &[Vec<(f64, f64)>], marked: &[(f64, f64, &str)]) -> Figure {
    let mut p = Panel::new("", "real part (1/s)", "imaginary part (rad/s)");
    p.legend = true;
    for (i, b) in branches.iter().enumerate() {
        let mut s = Series::line("", b.clone()).color(i);
        if i == 0 {
            s.label = "branches".to_string();
        }
        p.series.push(s);
    }
    let starts: Vec<(f64, f64)> = branches.iter().filter_map(|b| b.first().copied()).collect();
    if !starts.is_empty() {
        p.series.push(Series {
            label: "start of branch".to_string(),
            points: starts,
            kind: SeriesKind::Markers,
            color: Some(7),
            dashed: false,
        });
    }
    p.markers.push(Marker::VLine {
        x: 0.0,
        label: String::new(),
    });
    for &(re, im, label) in marked {
        p.markers.push(Marker::Point {
            x: re,
            y: im,
            label: label.to_string(),
        });
    }
    Figure::single("Root locus", p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_unwrapping() {
        let u = unwrap_phase_deg(&[170.0, -170.0, -150.0, 170.0, f64::NAN, 10.0]);
        assert_eq!(u[..4], [170.0, 190.0, 210.0, 170.0]);
        assert!(u[4].is_nan());
        assert_eq!(u[5], 10.0);
    }

    #[test]
    fn builders_shape() {
        let f: Vec<f64> = (1..=100).map(|i| 0.1 * i as f64).collect();
        let h: Vec<Complex64> = f
            .iter()
            .map(|&x| Complex64::new(1.0, 0.0) / Complex64::new(1.0, x))
            .collect();
        let fig = bode(&f, &[("H", h)], Some(&[("coh", vec![0.9; 100])]));
        assert_eq!(fig.panels.len(), 3);
        assert!(fig.panels.iter().all(|p| p.x_log));
        let r = root_locus(&[vec![(-1.0, 0.0), (-1.0, 1.0)]], &[(-1.0, 0.5, "design")]);
        assert_eq!(r.panels[0].markers.len(), 2);
    }
}
