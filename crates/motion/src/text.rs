//! Plain-text records: one sample a line, one or more columns.
//!
//! * Columns are separated by whitespace (spaces, tabs) and/or commas.
//! * Lines whose first non-blank character is `%` or `#` are comments. Blank lines are ignored.
//!   Before the first data line, one line with no number at all (a CSV header such as
//!   `time,acc`) is also skipped; it names the columns.
//! * Every data line must have the same number of columns as the first one (otherwise the error
//!   names the ragged line) and every field must be a finite number. A record needs at least
//!   [`MIN_SAMPLES`] lines.
//! * **Time column.** One is named ([`LoadOptions::time_column`]) or detected: a column whose
//!   name is `t` or `time` (optionally with a unit, `t_s`, `time (s)`, `time_ms`), else a first
//!   column, of several, that increases by a constant step. A time column must be uniform within
//!   0.1 %. It is never taken for the acceleration: asking for it as [`LoadOptions::column`] is
//!   an error, and so is a single column that increases by a constant step (by the given or
//!   stated time step, or where none is known) — a time column read as an acceleration would give
//!   a ramp, not a ground motion.
//! * **Time step.** From the header comment (`dt = 0.005`, `DT=0.005 s`, `dt: 5 ms`,
//!   `... and dt=0.005 sec.`, `sampling rate = 200 Hz`) or the time column, which must agree with
//!   each other; [`LoadOptions::dt`] where the file states none, or where it agrees with the file
//!   — a contradiction is an error unless [`LoadOptions::force_dt`]. When none is available the
//!   error says how to give it.
//! * **Units.** From a header comment naming one (`Acc. in cm/sec^2`, `units: gal`, `acc
//!   [m/s2]`) or [`LoadOptions::units`]; a given unit that contradicts the header is an error
//!   unless [`LoadOptions::force_units`]. With neither, the error lists the accepted spellings.
//! * The values of [`LoadOptions::column`] are multiplied by the unit factor and by
//!   [`LoadOptions::scale`]. The record starts at t = 0 whatever the first time value. Its
//!   [`Reading`] records the Δt and units used and where they came from.

use std::path::Path;

use crate::error::{MotionError, Result};
use crate::header::{find_dt, find_units, parse_number};
use crate::load::{LoadOptions, check_options};
use crate::reading::{
    HEADER_DT_TOLERANCE, MIN_SAMPLES, Origin, Reading, Stated, resolve_dt, resolve_units, too_short,
};
use crate::record::GroundMotion;
use crate::units::AccelUnit;

/// Options of [`read_text`]: the same as [`load`](crate::load())'s.
pub type TextOptions = LoadOptions;

/// The relative tolerance of a time column's steps (times are printed with a few digits).
const TIME_COLUMN_TOLERANCE: f64 = 1e-3;

/// Reads a plain-text record; see the module documentation for the format.
pub fn read_text(path: impl AsRef<Path>, options: &TextOptions) -> Result<GroundMotion> {
    let path = path.as_ref();
    let content = crate::load::read_file(path)?;
    check_options(path, options)?;
    parse_text(path, &content, options)
}

/// The columns and comments of a text file, before any interpretation.
pub(crate) struct Table {
    /// The comment lines (without their `%`/`#`), in order, and the column-name line.
    pub comments: Vec<String>,
    /// The column-name line (e.g. `time,acc`), if any: its line number and the names.
    pub names: Option<(usize, Vec<String>)>,
    /// The data rows.
    pub rows: Vec<Vec<f64>>,
    /// The 1-based line number of each row.
    pub lines: Vec<usize>,
}

fn fail(path: &Path, line: usize, message: String) -> MotionError {
    MotionError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

fn describe_columns(n: usize) -> String {
    if n == 1 {
        "1 column".to_string()
    } else {
        format!("{n} columns")
    }
}

/// Splits `content` into comments and numeric rows, checking every field.
pub(crate) fn tabulate(path: &Path, content: &str) -> Result<Table> {
    let mut comments = Vec::new();
    let mut names = None;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut lines = Vec::new();
    for (idx, raw) in content.lines().enumerate() {
        let line_no = idx + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(c) = line.strip_prefix('%').or_else(|| line.strip_prefix('#')) {
            comments.push(c.trim().to_string());
            continue;
        }
        let tokens: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .collect();
        let parsed: Vec<Option<f64>> = tokens.iter().map(|t| parse_number(t)).collect();
        if rows.is_empty() && names.is_none() && parsed.iter().all(Option::is_none) {
            // A column-name header such as "time, acc".
            names = Some((line_no, tokens.iter().map(|t| t.to_string()).collect()));
            comments.push(line.to_string());
            continue;
        }
        let mut row = Vec::with_capacity(tokens.len());
        for (col, (tok, val)) in tokens.iter().zip(&parsed).enumerate() {
            match val {
                Some(v) if v.is_finite() => row.push(*v),
                Some(v) => {
                    return Err(fail(
                        path,
                        line_no,
                        format!(
                            "column {}: \"{tok}\" is {v}; expected a finite number",
                            col + 1
                        ),
                    ));
                }
                None => {
                    return Err(fail(
                        path,
                        line_no,
                        format!(
                            "column {}: \"{tok}\" is not a number; expected a decimal number such as 0.25 or -1.3E-02",
                            col + 1
                        ),
                    ));
                }
            }
        }
        if let Some(first) = rows.first() {
            if row.len() != first.len() {
                return Err(fail(
                    path,
                    line_no,
                    format!(
                        "ragged columns: this line has {} but the first data line (line {}) has {}; every data line must have the same columns",
                        describe_columns(row.len()),
                        lines[0],
                        describe_columns(first.len())
                    ),
                ));
            }
        }
        rows.push(row);
        lines.push(line_no);
    }
    Ok(Table {
        comments,
        names,
        rows,
        lines,
    })
}

/// Parses the content of a text record (`path` only names it in messages).
pub(crate) fn parse_text(
    path: &Path,
    content: &str,
    options: &TextOptions,
) -> Result<GroundMotion> {
    let table = tabulate(path, content)?;
    build(path, &table, options)
}

/// A time column: its 0-based index, its step (s) and how it was found.
struct TimeColumn {
    index: usize,
    dt: f64,
    how: String,
}

fn build(path: &Path, table: &Table, options: &TextOptions) -> Result<GroundMotion> {
    let file_err = |message: String| MotionError::File {
        path: path.to_path_buf(),
        message,
    };
    let Some(first) = table.rows.first() else {
        return Err(file_err(if table.comments.is_empty() {
            "the file is empty; expected one sample a line (columns separated by spaces, tabs or commas)".to_string()
        } else {
            "the file has header lines but no data lines; expected one sample a line after the header".to_string()
        }));
    };
    let ncols = first.len();
    for (what, col) in [
        ("acceleration", Some(options.column)),
        ("time", options.time_column),
    ] {
        if let Some(c) = col {
            if c > ncols {
                return Err(fail(
                    path,
                    table.lines[0],
                    format!(
                        "the {what} column {c} was requested but the data lines have only {}",
                        describe_columns(ncols)
                    ),
                ));
            }
        }
    }
    if table.rows.len() < MIN_SAMPLES {
        return Err(too_short(path, table.rows.len()));
    }
    let comments = table.comments.join("\n");
    let header_dt = find_dt(&comments);
    let time_column = find_time_column(path, table, options)?;
    check_not_time(path, table, options, time_column.as_ref(), header_dt)?;
    let stated = stated_dt(path, options, time_column.as_ref(), header_dt)?;
    let (dt, dt_from) = resolve_dt(path, options.dt, options.force_dt, stated)?.ok_or_else(|| {
        file_err(
            "no time step: none was given, the header states none and there is no time column; \
             give it as an option (dt = 0.005, --dt 0.005), or add a header comment line such as \"% dt = 0.005\", \
             or name the time column (time_column = 1, --time-column 1)"
                .to_string(),
        )
    })?;
    let stated_units = find_units(&comments).map(|u| Stated {
        value: u,
        origin: Origin::Header,
        what: format!("the header, which names {u}"),
        tolerance: 0.0,
    });
    let (units, units_from) = resolve_units(path, options.units, options.force_units, stated_units)?
        .ok_or_else(|| {
            file_err(format!(
                "the units of the values are not given and the header names none; give them (units = \"cm/s2\", --units cm/s2; accepted: {})",
                AccelUnit::ACCEPTED
            ))
        })?;
    let factor = units.to_si() * options.scale;
    let acc: Vec<f64> = table
        .rows
        .iter()
        .map(|r| r[options.column - 1] * factor)
        .collect();
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "record".to_string());
    let mut source = format!("{} (column {}, {units}", path.display(), options.column);
    if options.scale != 1.0 {
        source.push_str(&format!(", scaled by {}", options.scale));
    }
    source.push(')');
    if let Some(h) = table.comments.first() {
        source.push_str(": ");
        source.push_str(h);
    }
    let mut g = GroundMotion::new(name, dt, acc, source)?;
    g.reading = Some(Reading {
        column: Some(options.column),
        time_column: time_column.map(|t| t.index + 1),
        dt_s: dt,
        dt_from,
        units,
        units_from,
    });
    Ok(g)
}

/// The time step the file states: its time column's, or its header's; an error where the two
/// disagree (unless a forced `dt` settles it).
fn stated_dt(
    path: &Path,
    options: &TextOptions,
    time_column: Option<&TimeColumn>,
    header_dt: Option<f64>,
) -> Result<Option<Stated<f64>>> {
    if let (Some(tc), Some(h)) = (time_column, header_dt) {
        if (tc.dt - h).abs() > TIME_COLUMN_TOLERANCE * h && !options.force_dt {
            return Err(MotionError::File {
                path: path.to_path_buf(),
                message: format!(
                    "the file contradicts itself: its header states dt = {h} s but its time column {} ({}) steps by {} s; \
                     give the right time step and force it (--dt S --force-dt, or dt = S and force_dt = true in [ground_motion])",
                    tc.index + 1,
                    tc.how,
                    tc.dt
                ),
            });
        }
    }
    Ok(match (time_column, header_dt) {
        (Some(tc), _) => Some(Stated {
            value: tc.dt,
            origin: Origin::TimeColumn,
            what: format!(
                "the step of the time column {} ({}), {} s",
                tc.index + 1,
                tc.how,
                tc.dt
            ),
            tolerance: TIME_COLUMN_TOLERANCE,
        }),
        (None, Some(h)) => Some(Stated {
            value: h,
            origin: Origin::Header,
            what: format!("the header's dt = {h} s"),
            tolerance: HEADER_DT_TOLERANCE,
        }),
        (None, None) => None,
    })
}

/// The factor to seconds of a column name that names the time (`t`, `time`, `t_s`, `time (s)`,
/// `time_ms`, `t[ms]`, ...), if it does.
fn time_name_factor(name: &str) -> Option<f64> {
    let lower = name.trim().to_lowercase();
    let base_end = lower.find(['_', ' ', '(', '[', '/']).unwrap_or(lower.len());
    if !matches!(&lower[..base_end], "t" | "time") {
        return None;
    }
    let unit: String = lower[base_end..]
        .chars()
        .filter(|c| !matches!(c, '_' | ' ' | '(' | ')' | '[' | ']' | '/'))
        .collect();
    match unit.as_str() {
        "" | "s" | "sec" | "secs" | "seconds" => Some(1.0),
        "ms" | "msec" => Some(1e-3),
        _ => None,
    }
}

/// The time column: the one named in the options, else one named `t`/`time` in the file's
/// column-name line, else a first column (of several) that increases by a constant step.
fn find_time_column(
    path: &Path,
    table: &Table,
    options: &TextOptions,
) -> Result<Option<TimeColumn>> {
    let ncols = table.rows[0].len();
    if let Some(tc) = options.time_column {
        // In seconds, unless its name says ms.
        let factor = table
            .names
            .as_ref()
            .filter(|(_, names)| names.len() == ncols)
            .and_then(|(_, names)| time_name_factor(&names[tc - 1]))
            .unwrap_or(1.0);
        return Ok(Some(TimeColumn {
            index: tc - 1,
            dt: time_column_dt(path, table, tc - 1, factor)?,
            how: "as given".to_string(),
        }));
    }
    if let Some((line, names)) = &table.names {
        if names.len() == ncols {
            for (i, n) in names.iter().enumerate() {
                if let Some(factor) = time_name_factor(n) {
                    return Ok(Some(TimeColumn {
                        index: i,
                        dt: time_column_dt(path, table, i, factor)?,
                        how: format!("named \"{n}\" on line {line}"),
                    }));
                }
            }
        }
    }
    if ncols >= 2 {
        if let Some(step) = uniform_step(table, 0) {
            return Ok(Some(TimeColumn {
                index: 0,
                dt: step,
                how: format!(
                    "detected: it increases by a constant step from {} to {}",
                    table.rows[0][0],
                    table.rows[table.rows.len() - 1][0]
                ),
            }));
        }
    }
    Ok(None)
}

/// Refuses an acceleration column that is the time column, or that increases by a constant step
/// as a time column does.
fn check_not_time(
    path: &Path,
    table: &Table,
    options: &TextOptions,
    time_column: Option<&TimeColumn>,
    header_dt: Option<f64>,
) -> Result<()> {
    let c = options.column;
    let advice = "name the time column (--time-column N, time_column = N) and choose the acceleration column \
                  (--column N, column = N)";
    if let Some(tc) = time_column {
        if tc.index + 1 == c {
            return Err(MotionError::File {
                path: path.to_path_buf(),
                message: format!(
                    "column {c} is a time column ({}), not an acceleration; {advice}",
                    tc.how
                ),
            });
        }
        return Ok(());
    }
    let Some(step) = uniform_step(table, c - 1) else {
        return Ok(());
    };
    let known = options.dt.or(header_dt);
    if known.is_none_or(|dt| (step - dt).abs() <= TIME_COLUMN_TOLERANCE * dt) {
        let n = table.rows.len();
        return Err(MotionError::File {
            path: path.to_path_buf(),
            message: format!(
                "column {c} increases by a constant step of {step} from {} to {}: it looks like a time column, \
                 not an acceleration (read as one it would be a ramp); {advice}",
                table.rows[0][c - 1],
                table.rows[n - 1][c - 1]
            ),
        });
    }
    Ok(())
}

/// The constant step of column `col` if it increases strictly by steps equal within
/// [`TIME_COLUMN_TOLERANCE`] (and has at least three values).
fn uniform_step(table: &Table, col: usize) -> Option<f64> {
    let n = table.rows.len();
    if n < 3 {
        return None;
    }
    let step = (table.rows[n - 1][col] - table.rows[0][col]) / (n - 1) as f64;
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    table
        .rows
        .windows(2)
        .all(|w| ((w[1][col] - w[0][col]) - step).abs() <= TIME_COLUMN_TOLERANCE * step)
        .then_some(step)
}

/// The step of time column `tc` (0-based), whose values times `factor` are seconds; an error,
/// naming the line, where it does not increase uniformly.
fn time_column_dt(path: &Path, table: &Table, tc: usize, factor: f64) -> Result<f64> {
    let n = table.rows.len();
    let t = |k: usize| table.rows[k][tc] * factor;
    let t0 = t(0);
    let dt = (t(n - 1) - t0) / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(fail(
            path,
            table.lines[n - 1],
            format!(
                "the time column {} does not increase (first {t0} s, last {} s)",
                tc + 1,
                t(n - 1)
            ),
        ));
    }
    for k in 1..n {
        let step = t(k) - t(k - 1);
        if (step - dt).abs() > TIME_COLUMN_TOLERANCE * dt {
            return Err(fail(
                path,
                table.lines[k],
                format!(
                    "the time column {} is not uniformly sampled: step {step} s here, {dt} s on average; \
                     resample the record to a constant time step first",
                    tc + 1
                ),
            ));
        }
    }
    Ok(dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(content: &str, o: &TextOptions) -> Result<GroundMotion> {
        parse_text(Path::new("mem.txt"), content, o)
    }

    fn cms2() -> Option<AccelUnit> {
        Some(AccelUnit::CentimetresPerSecond2)
    }

    #[test]
    fn two_columns_header_dt() {
        let c = "%Kobe-like. Acc. in cm/sec^2 and dt=0.005 sec.\n1.0\t\t-2.0\n3.0 4.0\r\n\n-5.5E+00 6\n0 0\n";
        let o = TextOptions {
            column: 2,
            units: cms2(),
            ..TextOptions::default()
        };
        let g = parse(c, &o).unwrap();
        assert_eq!(g.dt, 0.005);
        assert_eq!(g.acc, vec![-0.02, 0.04, 0.06, 0.0]);
        assert_eq!(g.name, "mem");
        assert!(g.source.contains("Kobe-like"));
        let r = g.reading.unwrap();
        assert_eq!((r.dt_from, r.units_from), (Origin::Header, Origin::Option));
        assert_eq!((r.column, r.time_column), (Some(2), None));
        // With no units given they come from the header.
        let g = parse(
            c,
            &TextOptions {
                units: None,
                ..o.clone()
            },
        )
        .unwrap();
        let r = g.reading.unwrap();
        assert_eq!(
            (r.units, r.units_from),
            (AccelUnit::CentimetresPerSecond2, Origin::Header)
        );
    }

    #[test]
    fn csv_with_time_column_and_header() {
        let c = "time,acc\n0.00,0.1\n0.01,0.2\n0.02,0.3\n0.03,0.1\n";
        let o = TextOptions {
            column: 2,
            time_column: Some(1),
            scale: 2.0,
            units: Some(AccelUnit::MetresPerSecond2),
            ..TextOptions::default()
        };
        let g = parse(c, &o).unwrap();
        assert!((g.dt - 0.01).abs() < 1e-15);
        assert_eq!(g.acc, vec![0.2, 0.4, 0.6, 0.2]);
        assert_eq!(g.reading.as_ref().unwrap().dt_from, Origin::TimeColumn);
        // The time column is found by its name as well.
        let named = parse(
            c,
            &TextOptions {
                time_column: None,
                ..o.clone()
            },
        )
        .unwrap();
        assert_eq!(named.acc, g.acc);
        assert_eq!(named.reading.unwrap().time_column, Some(1));
        // An explicit dt that contradicts the time column is refused, unless forced.
        let bad = TextOptions {
            dt: Some(0.02),
            ..o.clone()
        };
        let e = parse(c, &bad).unwrap_err().to_string();
        assert!(e.contains("contradicts") && e.contains("--force-dt"), "{e}");
        let forced = parse(
            c,
            &TextOptions {
                force_dt: true,
                ..bad.clone()
            },
        )
        .unwrap();
        assert_eq!(forced.dt, 0.02);
        assert_eq!(forced.reading.unwrap().dt_from, Origin::Forced);
        // One that agrees is the option's.
        let agrees = parse(
            c,
            &TextOptions {
                dt: Some(0.01),
                ..o.clone()
            },
        )
        .unwrap();
        assert_eq!(agrees.reading.unwrap().dt_from, Origin::Option);
        // A time column in ms, by its name, named or detected.
        for time_column in [None, Some(1)] {
            let o = TextOptions {
                time_column,
                ..o.clone()
            };
            let ms = parse("t_ms acc\n0 1\n5 2\n10 3\n15 4\n", &o).unwrap();
            assert!((ms.dt - 0.005).abs() < 1e-15, "{}", ms.dt);
        }
    }

    #[test]
    fn a_dt_or_units_that_contradict_the_header_are_refused_unless_forced() {
        let c = "% Acc. in cm/sec^2 and dt=0.005 sec.\n1\n-2\n3\n-4\n";
        let given = TextOptions {
            dt: Some(0.01),
            ..TextOptions::default()
        };
        let e = parse(c, &given).unwrap_err().to_string();
        assert!(
            e.contains("dt = 0.01 s contradicts the header's dt = 0.005 s")
                && e.contains("force_dt"),
            "{e}"
        );
        let g = parse(
            c,
            &TextOptions {
                force_dt: true,
                ..given
            },
        )
        .unwrap();
        assert_eq!(g.dt, 0.01);
        let r = g.reading.unwrap();
        assert_eq!((r.dt_s, r.dt_from), (0.01, Origin::Forced));
        let given = TextOptions {
            units: Some(AccelUnit::G),
            ..TextOptions::default()
        };
        let e = parse(c, &given).unwrap_err().to_string();
        assert!(
            e.contains("units g contradict the header, which names cm/s2")
                && e.contains("--force-units"),
            "{e}"
        );
        let g = parse(
            c,
            &TextOptions {
                force_units: true,
                ..given
            },
        )
        .unwrap();
        assert_eq!(g.acc[0], 9.80665);
        let r = g.reading.unwrap();
        assert_eq!((r.units, r.units_from), (AccelUnit::G, Origin::Forced));
        // A header and a time column that disagree: the file contradicts itself.
        let e = parse(
            "% dt = 0.01, cm/s2\n0 1\n0.005 2\n0.010 -1\n0.015 0\n",
            &TextOptions {
                column: 2,
                ..TextOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("contradicts itself") && e.contains("0.005"),
            "{e}"
        );
    }

    #[test]
    fn a_time_column_is_never_the_acceleration() {
        // Column 1 is time (constant step); asking for it as the acceleration is refused...
        let c = "% cm/s2\n0.000 1\n0.005 -2\n0.010 3\n0.015 -1\n0.020 0\n";
        let e = parse(c, &TextOptions::default()).unwrap_err().to_string();
        assert!(
            e.contains("column 1 is a time column") && e.contains("--time-column"),
            "{e}"
        );
        let e = parse(
            c,
            &TextOptions {
                dt: Some(0.005),
                ..TextOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("time column"), "{e}");
        // ...and column 2 takes its dt from it (detected).
        let g = parse(
            c,
            &TextOptions {
                column: 2,
                ..TextOptions::default()
            },
        )
        .unwrap();
        assert!((g.dt - 0.005).abs() < 1e-15);
        let r = g.reading.unwrap();
        assert_eq!((r.time_column, r.dt_from), (Some(1), Origin::TimeColumn));
        // A single column of uniformly increasing values with no dt known, or the given one.
        for o in [
            TextOptions::default(),
            TextOptions {
                dt: Some(0.01),
                ..TextOptions::default()
            },
        ] {
            let e = parse("% g\n0\n0.01\n0.02\n0.03\n0.04\n", &o)
                .unwrap_err()
                .to_string();
            assert!(e.contains("looks like a time column"), "{e}");
        }
        // A ramp whose step is not the time step is an acceleration.
        let g = parse(
            "% dt = 0.02, m/s2\n0.1\n0.2\n0.3\n0.4\n",
            &TextOptions::default(),
        )
        .unwrap();
        assert_eq!(g.len(), 4);
        // A named time column asked for as the acceleration.
        let e = parse(
            "acc,time\n1,0\n2,1\n-1,2\n0,3\n",
            &TextOptions {
                column: 2,
                units: Some(AccelUnit::G),
                ..TextOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("named \"time\" on line 1"), "{e}");
    }

    #[test]
    fn a_record_of_a_few_samples_is_refused() {
        let o = TextOptions {
            dt: Some(0.01),
            units: Some(AccelUnit::G),
            ..TextOptions::default()
        };
        let e = parse("0.1\n-0.2\n", &o).unwrap_err().to_string();
        assert!(
            e.contains("only 2 samples") && e.contains(&format!("at least {MIN_SAMPLES}")),
            "{e}"
        );
        assert!(parse("0.1\n-0.2\n0.3\n-0.1\n", &o).is_ok());
    }

    #[test]
    fn errors_name_the_line() {
        let o = TextOptions {
            dt: Some(0.01),
            units: Some(AccelUnit::G),
            ..TextOptions::default()
        };
        let e = parse("# dt = 0.01\n1\n2\nx3\n4\n", &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mem.txt, line 4") && e.contains("\"x3\""), "{e}");
        let e = parse("1 2\n3 4\n5\n", &o).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("ragged"), "{e}");
        let e = parse("1\nnan\n", &o).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = parse("", &o).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse("% only a header\n", &o).unwrap_err().to_string();
        assert!(e.contains("no data"), "{e}");
        let e = parse("1\n-2\n3\n1\n", &TextOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no time step") && e.contains("dt = 0.005"),
            "{e}"
        );
        let e = parse(
            "1\n-2\n3\n1\n",
            &TextOptions {
                dt: Some(0.01),
                ..TextOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("units") && e.contains("--units cm/s2"), "{e}");
        let e = parse(
            "1 2\n",
            &TextOptions {
                column: 3,
                ..o.clone()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 1") && e.contains("only 2 columns"), "{e}");
        let e = parse(
            "0 1\n0.01 2\n0.03 3\n0.04 1\n",
            &TextOptions {
                column: 2,
                time_column: Some(1),
                ..o.clone()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 2") && e.contains("uniformly"), "{e}");
    }
}
