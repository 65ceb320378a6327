//! PEER NGA strong-motion records (`.AT2`).
//!
//! The format (PEER Ground Motion Database, NGA-West1/West2 flatfiles' time series):
//!
//! ```text
//! PEER NGA STRONG MOTION DATABASE RECORD
//! IMPERIAL VALLEY 10/15/79 2316, EL CENTRO ARRAY #9, 180 (USGS STATION 117)
//! ACCELERATION TIME HISTORY IN UNITS OF G
//! NPTS=  5000, DT=   .0050 SEC
//!   .2335400E-02  .2530900E-02  .2583100E-02  .2410700E-02  .2187500E-02
//!   ...
//! ```
//!
//! Line 1 names the database, line 2 the event, station and component (kept as the record's
//! `source`), line 3 the quantity and its units (g unless it says otherwise), line 4 the number of
//! points and the time step, either as `NPTS=  5000, DT=   .0050 SEC` (NGA) or in the older
//! form `5000    .0050    NPTS, DT`. The values follow, several per line, separated by
//! whitespace; exactly NPTS of them are expected.
//!
//! # Reference
//! Pacific Earthquake Engineering Research Center (2005–2013), *PEER NGA strong motion
//! database*, record file format (`.AT2`), <https://ngawest2.berkeley.edu>.

use std::path::Path;

use crate::error::{MotionError, Result};
use crate::header::{find_units, parse_number};
use crate::load::LoadOptions;
use crate::reading::{
    HEADER_DT_TOLERANCE, MIN_SAMPLES, Origin, Reading, Stated, resolve_dt, resolve_units, too_short,
};
use crate::record::GroundMotion;
use crate::units::AccelUnit;

/// Reads a PEER `.AT2` record; values are converted from g (or the units named on line 3) to
/// m/s².
pub fn read_at2(path: impl AsRef<Path>) -> Result<GroundMotion> {
    let path = path.as_ref();
    let content = crate::load::read_file(path)?;
    parse_at2(path, &content, &LoadOptions::default())
}

fn fail(path: &Path, line: usize, message: String) -> MotionError {
    MotionError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

const LINE4_FORMS: &str = "expected the number of points and the time step, as \"NPTS=  5000, DT=   .0050 SEC\" or \"5000    .0050    NPTS, DT\"";

/// Reads NPTS and DT from line 4.
fn npts_dt(line: &str) -> Option<(usize, f64)> {
    let upper = line.to_uppercase();
    if let (Some(pn), Some(pd)) = (upper.find("NPTS"), find_word(&upper, "DT")) {
        let after_n = upper[pn + 4..].trim_start();
        let after_d = upper[pd + 2..].trim_start();
        if let (Some(rn), Some(rd)) = (after_n.strip_prefix('='), after_d.strip_prefix('=')) {
            // New NGA form: NPTS=  5000, DT=   .0050 SEC
            let n_tok: String = rn
                .trim_start()
                .chars()
                .take_while(|c| c.is_ascii_digit())
                .collect();
            let d_tok: String = rd
                .trim_start()
                .chars()
                .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'E' | '+' | '-'))
                .collect();
            return Some((n_tok.parse().ok()?, parse_number(&d_tok)?));
        }
        // Old form: 5000    .0050    NPTS, DT
        let toks: Vec<&str> = upper[..pn]
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .collect();
        if toks.len() == 2 {
            let n = parse_number(toks[0])?;
            if n.fract() != 0.0 || n < 0.0 {
                return None;
            }
            return Some((n as usize, parse_number(toks[1])?));
        }
    }
    None
}

fn find_word(hay: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(p) = hay[from..].find(word) {
        let s = from + p;
        let e = s + word.len();
        let before = hay[..s].chars().next_back();
        let after = hay[e..].chars().next();
        if before.is_none_or(|c| !c.is_alphanumeric()) && after.is_none_or(|c| !c.is_alphanumeric())
        {
            return Some(s);
        }
        from = e;
    }
    None
}

/// Parses the content of an `.AT2` file with the `units`, `dt`, their `force_*` flags and the
/// `scale` of `options` (its columns are not looked at).
pub(crate) fn parse_at2(path: &Path, content: &str, options: &LoadOptions) -> Result<GroundMotion> {
    let scale = options.scale;
    let lines: Vec<&str> = content.lines().collect();
    if lines.iter().all(|l| l.trim().is_empty()) {
        return Err(MotionError::File {
            path: path.to_path_buf(),
            message:
                "the file is empty; expected a PEER .AT2 record (4 header lines, then the values)"
                    .to_string(),
        });
    }
    if lines.len() < 4 {
        return Err(MotionError::File {
            path: path.to_path_buf(),
            message: format!(
                "only {} line(s); a PEER .AT2 record has 4 header lines (database, event, units, NPTS and DT) before the values",
                lines.len()
            ),
        });
    }
    let Some((npts, file_dt)) = npts_dt(lines[3]) else {
        return Err(fail(
            path,
            4,
            format!("found \"{}\"; {LINE4_FORMS}", lines[3].trim()),
        ));
    };
    if !(file_dt.is_finite() && file_dt > 0.0) {
        return Err(fail(
            path,
            4,
            format!("the time step DT = {file_dt} is not a positive number of seconds"),
        ));
    }
    if npts < MIN_SAMPLES {
        return Err(too_short(path, npts));
    }
    let (dt, dt_from) = resolve_dt(
        path,
        options.dt,
        options.force_dt,
        Some(Stated {
            value: file_dt,
            origin: Origin::Header,
            what: format!("DT = {file_dt} s on line 4 of the record"),
            tolerance: HEADER_DT_TOLERANCE,
        }),
    )?
    .unwrap_or((file_dt, Origin::Header));
    let stated_units = {
        let l3 = lines[2].to_uppercase();
        if l3.contains("UNITS OF") || l3.contains("UNITS:") || l3.contains("UNIT:") {
            match find_units(lines[2]) {
                Some(u) => Some(Stated {
                    value: u,
                    origin: Origin::Header,
                    what: format!("line 3 of the record (\"{}\")", lines[2].trim()),
                    tolerance: 0.0,
                }),
                None if options.units.is_some() => None,
                None => {
                    return Err(fail(
                        path,
                        3,
                        format!(
                            "units \"{}\" not recognised; expected \"... IN UNITS OF G\" (or cm/s2, m/s2)",
                            lines[2].trim()
                        ),
                    ));
                }
            }
        } else {
            None
        }
    };
    let (unit, units_from) = resolve_units(path, options.units, options.force_units, stated_units)?
        .unwrap_or((AccelUnit::G, Origin::Format));
    let factor = unit.to_si() * scale;
    // Every value takes at least two characters: a line 4 that announces more cannot be trusted
    // with the allocation.
    let mut acc = Vec::with_capacity(npts.min(content.len() / 2 + 1));
    for (idx, line) in lines.iter().enumerate().skip(4) {
        let line_no = idx + 1;
        for (col, tok) in line.split_whitespace().enumerate() {
            let v = match parse_number(tok) {
                Some(v) if v.is_finite() => v,
                Some(v) => {
                    return Err(fail(
                        path,
                        line_no,
                        format!(
                            "value {} (\"{tok}\") is {v}; expected a finite number",
                            col + 1
                        ),
                    ));
                }
                None => {
                    return Err(fail(
                        path,
                        line_no,
                        format!(
                            "value {} (\"{tok}\") is not a number; expected values such as .2335400E-02 separated by spaces",
                            col + 1
                        ),
                    ));
                }
            };
            if acc.len() == npts {
                return Err(fail(
                    path,
                    line_no,
                    format!("more values than the NPTS = {npts} announced on line 4"),
                ));
            }
            acc.push(v * factor);
        }
    }
    if acc.len() != npts {
        return Err(MotionError::File {
            path: path.to_path_buf(),
            message: format!(
                "line 4 announces NPTS = {npts} values but the file ends (line {}) after {}; the file may be truncated",
                lines.len(),
                acc.len()
            ),
        });
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "record".to_string());
    let mut source = format!("{} (PEER AT2, {unit}", path.display());
    if scale != 1.0 {
        source.push_str(&format!(", scaled by {scale}"));
    }
    source.push_str(&format!("): {}", lines[1].trim()));
    let mut g = GroundMotion::new(name, dt, acc, source)?;
    g.reading = Some(Reading {
        column: None,
        time_column: None,
        dt_s: dt,
        dt_from,
        units: unit,
        units_from,
    });
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    const NEW: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nTEST EVENT, STATION, 090\nACCELERATION TIME HISTORY IN UNITS OF G\nNPTS=     7, DT=   .0100 SEC\n  .1000000E+00 -.2000000E+00  .3000000E+00\n  .4000000E-01  .5000000E-01\n -.6000000E+00  .0000000E+00\n";
    const OLD: &str = "PEER STRONG MOTION DATABASE RECORD. PROCESSING BY PACIFIC ENGINEERING.\nTEST EVENT\nACCELERATION TIME HISTORY IN UNITS OF G\n    4    0.00500    NPTS, DT\n 0.1 0.2 0.3\n -0.1\n";

    #[test]
    fn new_and_old_forms() {
        let g = parse_at2(Path::new("t.AT2"), NEW, &LoadOptions::default()).unwrap();
        assert_eq!(g.len(), 7);
        assert_eq!(g.dt, 0.01);
        assert!((g.acc[2] - 0.3 * 9.80665).abs() < 1e-12);
        assert!(g.source.contains("TEST EVENT, STATION, 090"));
        let g = parse_at2(
            Path::new("t.AT2"),
            OLD,
            &LoadOptions {
                scale: 0.5,
                ..LoadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!(g.dt, 0.005);
        assert!((g.acc[1] - 0.1 * 9.80665).abs() < 1e-12);
    }

    #[test]
    fn npts_dt_forms() {
        assert_eq!(npts_dt("NPTS=  5000, DT=   .0050 SEC"), Some((5000, 0.005)));
        assert_eq!(npts_dt("NPTS=5000,DT=.005"), Some((5000, 0.005)));
        assert_eq!(npts_dt(" 5000    .0050    NPTS, DT"), Some((5000, 0.005)));
        assert_eq!(npts_dt("  .1000000E+00 -.2000000E+00"), None);
        assert_eq!(npts_dt("NPTS= abc, DT= .005"), None);
    }

    #[test]
    fn errors() {
        let p = Path::new("bad.AT2");
        let e = parse_at2(p, "", &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.AT2") && e.contains("empty"), "{e}");
        let no_header = "  .1 .2 .3\n .4 .5\n .6\n .7\n";
        let e = parse_at2(p, no_header, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("NPTS"), "{e}");
        let bad_val = NEW.replace("-.6000000E+00", "-.6000O00E+00");
        let e = parse_at2(p, &bad_val, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7") && e.contains("-.6000O00E+00"), "{e}");
        let short = NEW.replace("NPTS=     7", "NPTS=     9");
        let e = parse_at2(p, &short, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("NPTS = 9") && e.contains("truncated"), "{e}");
        let long = NEW.replace("NPTS=     7", "NPTS=     6");
        let e = parse_at2(p, &long, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7") && e.contains("more values"), "{e}");
        let nan = NEW.replace(".5000000E-01", "NaN");
        let e = parse_at2(p, &nan, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 6") && e.contains("finite"), "{e}");
        let tiny = NEW.replace("NPTS=     7", "NPTS=     2").replace(
            "  .3000000E+00\n  .4000000E-01  .5000000E-01\n -.6000000E+00  .0000000E+00\n",
            "\n",
        );
        let e = parse_at2(p, &tiny, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("only 2 samples") && e.contains("at least 4"),
            "{e}"
        );
        let units = NEW.replace("UNITS OF G", "UNITS OF FURLONGS");
        let e = parse_at2(p, &units, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3"), "{e}");
    }
}

#[cfg(test)]
mod header_tests {
    use super::*;
    use crate::reading::Origin;

    const REC: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nTEST\nACCELERATION TIME HISTORY IN UNITS OF G\nNPTS=     4, DT=   .0100 SEC\n .1 .2 -.1 0\n";

    #[test]
    fn units_and_dt_that_contradict_lines_3_and_4_are_refused_unless_forced() {
        let p = Path::new("t.AT2");
        let g = parse_at2(p, REC, &LoadOptions::default()).unwrap();
        let r = g.reading.unwrap();
        assert_eq!((r.dt_s, r.dt_from), (0.01, Origin::Header));
        assert_eq!((r.units, r.units_from), (AccelUnit::G, Origin::Header));
        let cms2 = LoadOptions {
            units: Some(AccelUnit::CentimetresPerSecond2),
            ..LoadOptions::default()
        };
        let e = parse_at2(p, REC, &cms2).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("--force-units"), "{e}");
        let g = parse_at2(
            p,
            REC,
            &LoadOptions {
                force_units: true,
                ..cms2
            },
        )
        .unwrap();
        assert!((g.acc[0] - 0.001).abs() < 1e-15);
        assert_eq!(g.reading.unwrap().units_from, Origin::Forced);
        let dt = LoadOptions {
            dt: Some(0.005),
            ..LoadOptions::default()
        };
        let e = parse_at2(p, REC, &dt).unwrap_err().to_string();
        assert!(
            e.contains("DT = 0.01 s on line 4") && e.contains("--force-dt"),
            "{e}"
        );
        let g = parse_at2(
            p,
            REC,
            &LoadOptions {
                force_dt: true,
                ..dt
            },
        )
        .unwrap();
        assert_eq!(g.dt, 0.005);
        // A line 3 without units: g by the format's convention, and a given unit is the option's.
        let bare = REC.replace(" IN UNITS OF G", "");
        let g = parse_at2(p, &bare, &LoadOptions::default()).unwrap();
        assert_eq!(g.reading.unwrap().units_from, Origin::Format);
        let g = parse_at2(
            p,
            &bare,
            &LoadOptions {
                units: Some(AccelUnit::MetresPerSecond2),
                ..LoadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(g.reading.unwrap().units_from, Origin::Option);
    }
}
