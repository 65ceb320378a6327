//! Outputs of a virtual test: `timeseries.csv` (units in the header; or `timeseries.npy`),
//! `summary.json`, and figures
//! (PNG and SVG): time histories of `x_n`, `x_p` and the error, and hysteresis loops (storey force
//! against drift; `f_p` against `x_p`), with the monolithic reference where there is one.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use dss_plot::{Figure, Marker, Panel, Series, save_all};

use crate::DssError;
use crate::engine::schema::Kind;
use crate::engine::{Computed, Layout, Schema, ch};
use crate::simulation::Simulation;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> DssError + '_ {
    move |source| DssError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Create `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<(), DssError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))
}

/// Create the output file `path` for writing, as a new file: an existing regular file of that
/// name (a former run's output) is removed first rather than truncated, so the new file has the
/// default permissions and other hard links to the former one keep its bytes; a symbolic link is
/// written through, as `File::create` does.
///
/// Truncating a file that has data costs far more than writing it anew on Linux's ext4 (the
/// usual file system): with its default `auto_da_alloc`, closing a file that was truncated to
/// zero starts writing its new data back to the disk at once, and the next truncation of the
/// same file waits for that writeback to end and frees its blocks. Rewriting the 6 MB
/// `timeseries.npy` in place took 7–9 ms of waiting in `open` and 0.3–0.5 ms in `close`, beside
/// 2–3 ms to write it (docs/benchmarks.md); a removed file's pages are dropped, and a new file
/// goes to the disk with the kernel's ordinary writeback. Outputs are not synced either way
/// (offline results, written again by running the test again; the real-time log of `dss run`
/// has its own writer).
pub fn create_file(path: &Path) -> Result<File, DssError> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file() && m.len() > 0) {
        // Where it cannot be removed (read-only directory, a file held open elsewhere on
        // Windows), `File::create` below truncates it or says why it cannot.
        let _ = std::fs::remove_file(path);
    }
    File::create(path).map_err(io_err(path))
}

/// The format of the time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    /// `timeseries.csv` ([`crate::table`]; `pandas.read_csv(path)` reads it with no options).
    #[default]
    Csv,
    /// `timeseries.npy` ([`crate::npy`]; `numpy.load(path)`, a structured array with the CSV's
    /// column names): smaller and faster for long records.
    Npy,
}

/// Write `timeseries.csv`, `summary.json` and the figures into `dir`; returns the files written.
pub fn write_all(sim: &Simulation, dir: &Path, figures: bool) -> Result<Vec<PathBuf>, DssError> {
    write_all_as(sim, dir, figures, Format::Csv)
}

/// [`write_all`] with the time series in `format`.
pub fn write_all_as(
    sim: &Simulation,
    dir: &Path,
    figures: bool,
    format: Format,
) -> Result<Vec<PathBuf>, DssError> {
    let mut files = vec![write_series(sim, dir, format)?];
    files.extend(write_summary_and_figures(sim, dir, figures)?);
    Ok(files)
}

/// The time series of [`write_all_as`] alone (`timeseries.csv` or `.npy`) into `dir` (created
/// if missing): what does not depend on the summary, so that a caller can write it while the
/// linear verdict is still being analysed.
pub fn write_series(sim: &Simulation, dir: &Path, format: Format) -> Result<PathBuf, DssError> {
    ensure_dir(dir)?;
    match format {
        Format::Csv => write_timeseries(sim, dir),
        Format::Npy => write_timeseries_npy(sim, dir),
    }
}

/// The rest of [`write_all_as`]: `summary.json` and, with `figures`, the figures (whose titles
/// carry the verdict); returns the files written.
pub fn write_summary_and_figures(
    sim: &Simulation,
    dir: &Path,
    figures: bool,
) -> Result<Vec<PathBuf>, DssError> {
    ensure_dir(dir)?;
    let mut files = vec![write_summary(sim, dir)?];
    if figures {
        files.extend(write_figures(sim, dir, "")?);
    }
    Ok(files)
}

/// The columns of a virtual test's time series: the channels its scheme computes (the virtual
/// rig reports the truth), then the monolithic reference's interface displacement
/// (`x_n_reference_m`) where there is one; the CSV's reals with `[output] csv_digits`
/// significant digits where the description sets it.
pub fn timeseries_schema(sim: &Simulation) -> Schema {
    let record = &sim.outcome.record;
    let layout = record.layout().unwrap_or(Layout {
        dofs: sim.config.numerical.dofs(),
        storeys: sim.config.numerical.storey_count(),
    });
    let c = &sim.config.controller;
    let mut schema = Schema::for_test(
        layout,
        Computed::of(c.scheme, c.nlsc_form, true),
        sim.config.sample_time,
    )
    .with_digits(sim.config.output.csv_digits);
    if sim.reference.is_some() {
        schema.push("x_n_reference_m", Kind::Real, record.width());
    }
    schema
}

/// The reference's interface displacement, NaN past its end.
fn reference_column(sim: &Simulation) -> Option<Vec<f64>> {
    sim.reference
        .as_ref()
        .map(|r| r.displacement(sim.config.numerical.interface_dof()))
}

/// `timeseries.csv`: the columns of [`timeseries_schema`].
pub fn write_timeseries(sim: &Simulation, dir: &Path) -> Result<PathBuf, DssError> {
    let path = dir.join("timeseries.csv");
    let f = create_file(&path)?;
    let schema = timeseries_schema(sim);
    let reference = reference_column(sim);
    sim.outcome
        .record
        .write_csv(&schema, f, &mut |k, extra| {
            if let (Some(x), Some(v)) = (&reference, extra.first_mut()) {
                *v = x.get(k).copied().unwrap_or(f64::NAN);
            }
        })
        .map_err(io_err(&path))?;
    Ok(path)
}

/// `timeseries.npy`: the columns of [`timeseries_schema`] as a structured array ([`crate::npy`]).
pub fn write_timeseries_npy(sim: &Simulation, dir: &Path) -> Result<PathBuf, DssError> {
    let path = dir.join("timeseries.npy");
    let f = create_file(&path)?;
    let schema = timeseries_schema(sim);
    let reference = reference_column(sim);
    let record = &sim.outcome.record;
    let names: Vec<&str> = schema.names().collect();
    // Each column's values, looked up once; the reference is NaN past its end.
    let columns: Vec<&[f64]> = schema
        .columns()
        .iter()
        .map(|c| {
            if c.source < record.width() {
                record.column(c.source)
            } else {
                reference.as_deref().unwrap_or(&[])
            }
        })
        .collect();
    crate::npy::write_columns(f, &names, &columns, record.len()).map_err(io_err(&path))?;
    Ok(path)
}

/// `summary.json`.
pub fn write_summary(sim: &Simulation, dir: &Path) -> Result<PathBuf, DssError> {
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&sim.summary)
        .map_err(|e| DssError::Other(format!("summary.json: {e}")))?;
    let mut f = create_file(&path)?;
    f.write_all((text + "\n").as_bytes())
        .map_err(io_err(&path))?;
    Ok(path)
}

fn plot_err(e: dss_plot::PlotError) -> DssError {
    DssError::Other(format!("figure: {e}"))
}

/// The figures of one test, file names prefixed by `prefix` (e.g. `"lsc-poor-"`).
pub fn write_figures(sim: &Simulation, dir: &Path, prefix: &str) -> Result<Vec<PathBuf>, DssError> {
    let mut files = Vec::new();
    for (stem, fig) in [
        ("time-history", time_history_figure(sim)),
        ("hysteresis", hysteresis_figure(sim)),
    ] {
        files.extend(save_all(&fig, dir.join(format!("{prefix}{stem}"))).map_err(plot_err)?);
    }
    Ok(files)
}

fn title_of(sim: &Simulation) -> String {
    let s = &sim.summary;
    let verdict = if s.remarks.is_empty() {
        s.outcome.headline()
    } else {
        let r: Vec<&str> = s.remarks.iter().map(|r| r.text()).collect();
        format!("{} ({})", s.outcome.headline(), r.join(", "))
    };
    let scheme = match s.nlsc_form.as_deref() {
        Some("block") => "NLSC (block form)".to_string(),
        _ => s.scheme.to_uppercase(),
    };
    match &sim.config.title {
        Some(t) => format!(
            "{t} — {scheme}: {verdict}, max |e| = {:.2} mm",
            1e3 * s.max_abs_error_m
        ),
        None => format!(
            "{scheme}: {verdict}, max |e| = {:.2} mm",
            1e3 * s.max_abs_error_m
        ),
    }
}

fn mm(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| 1e3 * x).collect()
}

/// Time histories of x_n and x_p (with the reference), the error, and the command.
pub fn time_history_figure(sim: &Simulation) -> Figure {
    let r = &sim.outcome.record;
    let t = r.column(ch::T);
    let mut disp = Panel::new("interface displacements", "time (s)", "displacement (mm)")
        .with(Series::from_xy("x_n (numerical)", t, &mm(r.column(ch::X_N))).color(0))
        .with(Series::from_xy("x_p (physical, measured)", t, &mm(r.column(ch::X_P))).color(1));
    if let Some(resp) = &sim.reference {
        let x = resp.displacement(sim.config.numerical.interface_dof());
        let n = t.len().min(x.len());
        disp = disp.with(
            Series::from_xy("emulated system (monolithic)", &t[..n], &mm(&x[..n]))
                .color(2)
                .dashed(),
        );
    }
    if let Some(f) = &sim.reference_failure {
        // The reference is known only before the step that failed: say where it ends.
        disp = disp.mark(Marker::VLine {
            x: f.failed_at_s,
            label: "monolithic reference failed".to_string(),
        });
    }
    let mut err = Panel::new("synchronisation error", "time (s)", "e = x_n − x_p (mm)")
        .with(Series::from_xy("e", t, &mm(r.column(ch::E))).color(3));
    if let Some(ts) = sim.summary.outcome.stopped_at_s() {
        err = err.mark(Marker::VLine {
            x: ts,
            label: sim.summary.outcome.kind.name().replace('-', " "),
        });
    }
    let ground = Panel::new("ground motion", "time (s)", "acceleration (m/s²)")
        .with(Series::from_xy("d̈", t, r.column(ch::GROUND_ACC)).color(4));
    Figure::stacked(title_of(sim), vec![disp, err, ground])
}

/// Hysteresis loops: each numerical storey's force against its drift, and f_p against x_p, the
/// substructured test beside the monolithic reference (the emulated structure's same element)
/// where there is one. Storeys are numbered from the ground up, 1-based, as in the emulated
/// structure (the physical substructure is storey 1 when it is the base storey).
pub fn hysteresis_figure(sim: &Simulation) -> Figure {
    let r = &sim.outcome.record;
    let mut panels = Vec::new();
    let num = &sim.config.numerical;
    let storeys = num.storey_count();
    // Element order of the emulated structure: base, storeys, ground links; the physical
    // element is its base when the interface is DOF 0 without a base storey (as in the paper),
    // else its last ground link.
    let offset = num.emulated_element_offset();
    let physical_is_base = offset == 1;
    let reference = sim.reference.as_ref();
    let kn = |f: &[f64]| f.iter().map(|v| v / 1e3).collect::<Vec<f64>>();
    for j in 0..storeys {
        let (Some(d), Some(f)) = (
            r.get(&format!("drift_{j}_m")),
            r.get(&format!("storey_force_{j}_N")),
        ) else {
            continue;
        };
        let mut p = Panel::new(
            format!("storey {} (numerical)", j + offset + 1),
            "drift (mm)",
            "storey force (kN)",
        );
        if let Some(resp) = reference {
            let l = j + offset;
            if resp.drift.first().is_some_and(|row| l < row.len()) {
                p = p.with(
                    Series::from_xy(
                        "monolithic reference",
                        &mm(&resp.storey_drift(l)),
                        &kn(&resp.storey_force_history(l)),
                    )
                    .color(2),
                );
            }
        }
        panels.push(p.with(Series::from_xy("substructured test", &mm(d), &kn(f)).color(0)));
    }
    let title = if physical_is_base {
        "storey 1 (physical substructure)".to_string()
    } else {
        "physical substructure".to_string()
    };
    let mut p = Panel::new(title, "x_p (mm)", "f_p (kN)");
    if let Some(resp) = reference {
        let width = resp.drift.first().map_or(0, Vec::len);
        let l = if physical_is_base {
            0
        } else {
            width.wrapping_sub(1)
        };
        if l < width {
            p = p.with(
                Series::from_xy(
                    "monolithic reference",
                    &mm(&resp.storey_drift(l)),
                    &kn(&resp.storey_force_history(l)),
                )
                .color(2),
            );
        }
    }
    panels.push(
        p.with(
            Series::from_xy(
                "substructured test",
                &mm(r.column(ch::X_P)),
                &kn(r.column(ch::F_P)),
            )
            .color(1),
        ),
    );
    let cols = panels.len().min(3);
    let rows = panels.len().div_ceil(cols);
    Figure {
        title: title_of(sim),
        width: 520 * cols as u32,
        height: 60 + 460 * rows as u32,
        panels,
        layout: (rows, cols),
    }
}

/// The interactive report of one test (`report.html`, [`dss_plot::html`]): the summary's
/// criteria as a table, the time histories and the hysteresis loops beside the monolithic
/// reference.
pub fn html_report(sim: &Simulation) -> dss_plot::html::Report {
    use dss_plot::html::{Report, Section};
    let s = &sim.summary;
    let mut md = String::from("| criterion | value |\n|---|---|\n");
    let mut row = |k: &str, v: String| md.push_str(&format!("| {k} | {v} |\n"));
    row("scheme", s.scheme.clone());
    row("outcome", crate::simulation::verdict_text(s));
    row(
        "max \\|e\\| (mm)",
        format!("{:.3}", 1e3 * s.max_abs_error_m),
    );
    row("J1 (ms)", format!("{:.2}", s.J1_ms));
    row("J2 (%)", format!("{:.2}", s.J2_percent));
    row("J3 (%)", format!("{:.2}", s.J3_percent));
    row("peak x_n (mm)", format!("{:.2}", 1e3 * s.peak_x_n_m));
    if let Some(d) = s.max_abs_error_vs_reference_m {
        row("max \\|x_n − reference\\| (mm)", format!("{:.3}", 1e3 * d));
    }
    if let Some(v) = &s.vs_reference {
        row(
            "J4, J5 against the reference (%)",
            format!("{:.2}, {:.2}", v.J4_percent, v.J5_percent),
        );
        for (name, v) in v.floors() {
            row(
                &format!("{name} against the reference (%)"),
                format!("{v:.2}"),
            );
        }
    }
    row("steps", s.steps.to_string());
    let mut r = Report::new(title_of(sim));
    r.sections.push(Section::Markdown(md));
    r.sections.push(Section::Figure(time_history_figure(sim)));
    r.sections.push(Section::Figure(hysteresis_figure(sim)));
    r
}

#[cfg(test)]
mod tests {
    use dss_plot::Marker;

    /// An output written over a former run's file is the bytes of the same output written into
    /// a new directory (and the same test's time series written once more is the same CSV), a
    /// file the former run left there is replaced rather than written into (another name for it
    /// keeps the former bytes), and a symbolic link is written through.
    #[test]
    fn outputs_written_over_former_ones_are_the_bytes_of_new_ones() {
        let text = include_str!("../../../examples/enokida2016.toml");
        let cfg = crate::TestConfig::from_toml(
            text,
            "examples/enokida2016.toml",
            std::path::Path::new("."),
            &["duration=2".to_string()],
        )
        .unwrap();
        let sim = crate::simulate(&cfg, &mut |_, _| {}).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let (fresh, over) = (tmp.path().join("fresh"), tmp.path().join("over"));
        let names = ["timeseries.csv", "timeseries.npy", "summary.json"];
        let write = |dir: &std::path::Path| {
            super::write_all_as(&sim, dir, false, super::Format::Csv).unwrap();
            super::write_all_as(&sim, dir, false, super::Format::Npy).unwrap();
        };
        write(&fresh);
        // A longer former file of each name, and a hard link to one of them.
        super::ensure_dir(&over).unwrap();
        for n in names {
            std::fs::write(over.join(n), vec![b'#'; 3 << 20]).unwrap();
        }
        std::fs::hard_link(over.join("timeseries.csv"), tmp.path().join("kept.csv")).unwrap();
        write(&over);
        for n in names {
            let (a, b) = (
                std::fs::read(fresh.join(n)).unwrap(),
                std::fs::read(over.join(n)).unwrap(),
            );
            assert!(
                a == b,
                "{n}: {} bytes new, {} over a former file",
                a.len(),
                b.len()
            );
        }
        assert_eq!(
            std::fs::read(tmp.path().join("kept.csv")).unwrap(),
            vec![b'#'; 3 << 20]
        );
        // The CSV read back has the record's values (shortest round trip: the same f64).
        let csv = std::fs::read(fresh.join("timeseries.csv")).unwrap();
        let table = crate::table::StrictCsv::parse(&csv).unwrap();
        let numbers = table.numbers().unwrap();
        let r = &sim.outcome.record;
        assert_eq!(numbers.len(), r.len());
        let x_p = table.column("x_p_m").unwrap();
        for (k, row) in numbers.iter().enumerate() {
            // `-0` is written `0`.
            let want = r.column(crate::engine::ch::X_P)[k];
            assert!(
                row[x_p] == want || (row[x_p].is_nan() && want.is_nan()),
                "row {k}"
            );
        }
        #[cfg(unix)]
        {
            let link = tmp.path().join("link");
            super::ensure_dir(&link).unwrap();
            let target = tmp.path().join("target.csv");
            std::fs::write(&target, b"former").unwrap();
            std::os::unix::fs::symlink(&target, link.join("timeseries.csv")).unwrap();
            super::write_timeseries(&sim, &link).unwrap();
            assert!(
                std::fs::symlink_metadata(link.join("timeseries.csv"))
                    .unwrap()
                    .is_symlink()
            );
            assert!(std::fs::read(&target).unwrap() == csv);
        }
    }

    #[test]
    fn a_failed_reference_is_marked_where_it_stopped() {
        let sim = |extra: &str| {
            let text = include_str!("../../../examples/enokida2016.toml");
            let mut o = vec!["duration=1".to_string()];
            o.extend((!extra.is_empty()).then(|| extra.to_string()));
            let cfg = crate::TestConfig::from_toml(
                text,
                "examples/enokida2016.toml",
                std::path::Path::new("."),
                &o,
            )
            .unwrap();
            crate::simulate(&cfg, &mut |_, _| {}).unwrap()
        };
        let marks = |sim: &crate::simulation::Simulation| -> Vec<f64> {
            super::time_history_figure(sim).panels[0]
                .markers
                .iter()
                .filter_map(|m| match m {
                    Marker::VLine { x, label } if label.contains("reference failed") => Some(*x),
                    _ => None,
                })
                .collect()
        };
        let ok = sim("");
        assert!(ok.reference_failure.is_none());
        assert!(marks(&ok).is_empty());
        // An iteration cap of 1 cannot converge: the reference fails at its first loaded step.
        let failed = sim("reference.max_iterations=1");
        let at = failed.reference_failure.as_ref().unwrap().failed_at_s;
        assert!(at > 0.0 && at < 1.0, "{at}");
        assert_eq!(marks(&failed), [at]);
    }
}
