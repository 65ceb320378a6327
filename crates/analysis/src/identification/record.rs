//! The identification record: command, measured displacement and force at the sample instants,
//! and its CSV form, `record.csv` (written by [`dss::table`], read by `pandas.read_csv` with no
//! options) with its description in `record.json` beside it:
//!
//! ```text
//! t_s,u_m,x_p_m,f_p_N
//! 0,0,0,0
//! 0.001,1.2e-7,0,0.3
//! ```
//!
//! ```text
//! {"sample_time_s": 0.001, "interpolation": "quadratic",
//!  "description": "dss rig identify-test: band-limited white noise 0.02–100 Hz, …"}
//! ```
//!
//! Row k holds the command `u[k]` sent at `t_k` and the measurement at `t_k`, which answers the
//! commands before it (`u[0..k−1]`), as in the engine. The sample time, the rig's command
//! interpolation and a description come from the JSON file beside the CSV (`<name>.json`). Files
//! of earlier versions (and of other tools) may carry them in comment lines instead, which are
//! still read: lines starting with `#` are comments, and `# key = value` comments carry the sample
//! time and the rig's command interpolation.
//!
//! The columns are found by name: `u`, `x_p`, `f_p` and optionally `t`, each with or without a unit
//! suffix (`x_p_m`, `x_p_mm`, `x_p (mm)`, `x_p[mm]`): lengths in m, cm, mm, um/µm, forces in N, kN,
//! MN, times in s, ms, us, converted to SI as they are read; no suffix means SI. An unknown unit is
//! an error naming the column. The sample time comes from the JSON file or the header
//! (`# sample_time_s`), an option, or the `t` column's median step (those given must agree); a `t`
//! column must lie on the uniform grid `t₀ + k·T` within [`TIME_TOLERANCE`]·T (the error names the
//! first line that does not), so that a missing or repeated sample, or a header that states the
//! wrong sample time, is found.

use std::path::{Path, PathBuf};

use dss::engine::schema::Kind;
use dss_rig::Interpolation;

use crate::error::{AnalysisError, Result};

/// The command interpolation named `hold`, `linear` or `quadratic`.
pub fn interpolation_from_name(name: &str) -> Result<Interpolation> {
    match name {
        "hold" => Ok(Interpolation::Hold),
        "linear" => Ok(Interpolation::Linear),
        "quadratic" => Ok(Interpolation::Quadratic),
        other => Err(AnalysisError::option(
            "interpolation",
            format!("`{other}`: expected hold, linear or quadratic"),
        )),
    }
}

/// The description of an identification record: `record.json` beside `record.csv`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdMetadata {
    /// Sample time T (s).
    pub sample_time_s: f64,
    /// The rig's command interpolation (`hold`, `linear`, `quadratic`), when known.
    #[serde(default)]
    pub interpolation: Option<String>,
    /// Free text: how the record was made.
    #[serde(default)]
    pub description: String,
}

/// An identification record.
#[derive(Debug, Clone, PartialEq)]
pub struct IdRecord {
    /// Sample time T (s).
    pub ts: f64,
    /// Commands `u[k]` (m).
    pub u: Vec<f64>,
    /// Measured displacements `x_p[k]` (m).
    pub x_p: Vec<f64>,
    /// Measured forces `f_p[k]` (N).
    pub f_p: Vec<f64>,
    /// The rig's command interpolation, when known.
    pub interpolation: Option<Interpolation>,
    /// Free-text description (header comment).
    pub description: String,
}

impl IdRecord {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// Whether the record is empty.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// The CSV text (no comment lines: the description is [`metadata`](Self::metadata)).
    pub fn to_csv(&self) -> String {
        // Writing into memory cannot fail, and the writer writes UTF-8.
        self.csv_bytes()
            .ok()
            .and_then(|b| String::from_utf8(b).ok())
            .unwrap_or_default()
    }

    fn csv_bytes(&self) -> std::io::Result<Vec<u8>> {
        let mut w = dss::table::CsvWriter::new(
            Vec::with_capacity(40 * self.len() + 64),
            ["t_s", "u_m", "x_p_m", "f_p_N"],
            Some(self.ts),
        )?;
        for k in 0..self.len() {
            w.value(k as f64 * self.ts, Kind::Time)?;
            w.reals(&[self.u[k], self.x_p[k], self.f_p[k]])?;
        }
        w.into_inner()
    }

    /// What `record.json` holds: the sample time, the interpolation and the description.
    pub fn metadata(&self) -> IdMetadata {
        IdMetadata {
            sample_time_s: self.ts,
            interpolation: self.interpolation.map(|i| i.name().to_string()),
            description: self.description.clone(),
        }
    }

    /// The JSON file beside a CSV file (`record.csv` → `record.json`).
    pub fn metadata_path(csv: &Path) -> PathBuf {
        csv.with_extension("json")
    }

    /// Write the CSV file, and its metadata beside it ([`metadata_path`](Self::metadata_path)).
    pub fn write(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
        }
        std::fs::write(path, self.to_csv()).map_err(|e| AnalysisError::io(path, e))?;
        let meta = Self::metadata_path(path);
        let text = serde_json::to_string_pretty(&self.metadata())
            .map_err(|e| AnalysisError::Numerical(e.to_string()))?;
        std::fs::write(&meta, text + "\n").map_err(|e| AnalysisError::io(&meta, e))
    }

    /// Read a CSV file, with its metadata when the JSON file beside it exists.
    pub fn read(path: &Path) -> Result<Self> {
        Self::read_with(path, None)
    }

    /// Read a CSV file; `sample_time` (s), if given, must agree with the record's (header and
    /// `t_s` column) and is used where the record states none.
    pub fn read_with(path: &Path, sample_time: Option<f64>) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| AnalysisError::io(path, e))?;
        let origin = path.display().to_string();
        let meta_path = Self::metadata_path(path);
        let meta = if meta_path.exists() {
            let text = std::fs::read_to_string(&meta_path)
                .map_err(|e| AnalysisError::io(&meta_path, e))?;
            let m: IdMetadata = serde_json::from_str(&text).map_err(|e| AnalysisError::Data {
                path: meta_path.display().to_string(),
                msg: format!("not the metadata of an identification record: {e}"),
            })?;
            Some(m)
        } else {
            None
        };
        // The JSON's sample time stands for a header's: it must agree with the option, and the
        // parser checks the `t` column against it.
        let hint = match (meta.as_ref().map(|m| m.sample_time_s), sample_time) {
            (Some(m), Some(o)) if (m - o).abs() > 1e-9 * m.abs() => {
                return Err(AnalysisError::Data {
                    path: meta_path.display().to_string(),
                    msg: format!("sample_time_s = {m} s contradicts the given sample time {o} s"),
                });
            }
            (Some(m), _) => Some(m),
            (None, o) => o,
        };
        let mut rec = Self::parse_with(&text, &origin, hint)?;
        if let Some(m) = &meta {
            rec.apply(m, &meta_path.display().to_string())?;
        }
        Ok(rec)
    }

    /// Take the sample time, interpolation and description of `m` (read from `origin`).
    pub fn apply(&mut self, m: &IdMetadata, origin: &str) -> Result<()> {
        let err = |msg: String| AnalysisError::Data {
            path: origin.to_string(),
            msg,
        };
        if !(m.sample_time_s > 0.0 && m.sample_time_s.is_finite()) {
            return Err(err(format!(
                "sample_time_s = {}: not a positive time",
                m.sample_time_s
            )));
        }
        self.ts = m.sample_time_s;
        if let Some(i) = &m.interpolation {
            self.interpolation =
                Some(interpolation_from_name(i).map_err(|e| err(format!("interpolation: {e}")))?);
        }
        if !m.description.is_empty() {
            self.description = m.description.clone();
        }
        Ok(())
    }

    /// Parse CSV text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        Self::parse_with(text, origin, None)
    }

    /// Parse CSV text; `origin` names it in errors, `sample_time` as in [`IdRecord::read_with`].
    /// The entry point of the fuzz target `id_csv`.
    pub fn parse_with(text: &str, origin: &str, sample_time: Option<f64>) -> Result<Self> {
        let err = |line: usize, msg: String| AnalysisError::Data {
            path: origin.to_string(),
            msg: if line > 0 {
                format!("line {line}: {msg}")
            } else {
                msg
            },
        };
        let mut ts_header: Option<(f64, usize)> = None;
        let mut interpolation = None;
        let mut description = Vec::new();
        let mut cols: Option<Columns> = None;
        let mut ncols = 0;
        let (mut t, mut u, mut x, mut f) = (vec![], vec![], vec![], vec![]);
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            let no = i + 1;
            if line.is_empty() {
                continue;
            }
            if let Some(c) = line.strip_prefix('#') {
                let c = c.trim();
                match c.split_once('=') {
                    Some((k, v)) if k.trim() == "sample_time_s" => {
                        let v = v.trim();
                        let ts: f64 = v
                            .parse()
                            .map_err(|_| err(no, format!("sample_time_s = {v}: not a number")))?;
                        if !(ts > 0.0 && ts.is_finite()) {
                            return Err(err(
                                no,
                                format!("sample_time_s = {v}: expected a time in s > 0"),
                            ));
                        }
                        ts_header = Some((ts, no));
                    }
                    Some((k, v)) if k.trim() == "interpolation" => {
                        interpolation =
                            Some(interpolation_from_name(v.trim()).map_err(|e| {
                                err(no, format!("interpolation = {}: {e}", v.trim()))
                            })?);
                    }
                    _ => description.push(c.to_string()),
                }
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            match &cols {
                None => {
                    cols = Some(Columns::find(&fields).map_err(|m| err(no, m))?);
                    ncols = fields.len();
                }
                Some(c) => {
                    if fields.len() != ncols {
                        return Err(err(
                            no,
                            format!("{} fields, the header has {ncols}", fields.len()),
                        ));
                    }
                    let num = |(j, factor): (usize, f64)| -> Result<f64> {
                        let v: f64 = fields[j]
                            .parse()
                            .map_err(|_| err(no, format!("`{}` is not a number", fields[j])))?;
                        if v.is_finite() {
                            Ok(v * factor)
                        } else {
                            Err(err(no, format!("`{}` is not finite", fields[j])))
                        }
                    };
                    if let Some(tc) = c.t {
                        t.push(num(tc)?);
                    }
                    u.push(num(c.u)?);
                    x.push(num(c.x_p)?);
                    f.push(num(c.f_p)?);
                    lines.push(no);
                }
            }
        }
        if cols.is_none() {
            return Err(err(
                0,
                "no header line (expected t_s,u_m,x_p_m,f_p_N)".to_string(),
            ));
        }
        if u.len() < MIN_SAMPLES {
            return Err(err(
                0,
                format!(
                    "only {} samples; an identification needs at least {MIN_SAMPLES} (and thousands to be useful)",
                    u.len()
                ),
            ));
        }
        let ts = sample_time_of(&t, &lines, ts_header, sample_time).map_err(|(l, m)| err(l, m))?;
        Ok(IdRecord {
            ts,
            u,
            x_p: x,
            f_p: f,
            interpolation,
            description: description.join("\n"),
        })
    }
}

/// The fewest samples [`IdRecord::parse`] accepts: a Welch segment of the smallest length (16)
/// four times over.
pub const MIN_SAMPLES: usize = 64;

/// How far (as a fraction of the sample time) a `t_s` value may lie from the uniform grid
/// `t₀ + k·T`: enough for times printed with a few digits, far too little for a missing or
/// repeated sample.
pub const TIME_TOLERANCE: f64 = 0.1;

/// The sample time: the header's or the option's (which must agree), else the `t` column's mean
/// step; the `t` column, if any, must lie on the grid `t₀ + k·T`. Errors carry the line (0 for none).
fn sample_time_of(
    t: &[f64],
    lines: &[usize],
    header: Option<(f64, usize)>,
    option: Option<f64>,
) -> std::result::Result<f64, (usize, String)> {
    if let Some(o) = option {
        if !(o > 0.0 && o.is_finite()) {
            return Err((0, format!("the sample time {o} s is not positive")));
        }
    }
    if let (Some((h, line)), Some(o)) = (header, option) {
        if (h - o).abs() > 1e-9 * h {
            return Err((
                line,
                format!(
                    "the header's sample_time_s = {h} s contradicts the given sample time {o} s"
                ),
            ));
        }
    }
    let stated = header.map(|(h, l)| (h, format!("sample_time_s = {h} s on line {l}")));
    let stated = stated.or_else(|| option.map(|o| (o, format!("the given sample time {o} s"))));
    if t.is_empty() {
        return stated.map(|(ts, _)| ts).ok_or((
            0,
            "no sample time: give `# sample_time_s = …` or a `t_s` column".to_string(),
        ));
    }
    let n = t.len();
    let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
    let (ts, what) = match stated {
        Some(s) => s,
        None => {
            // The median step, not the mean: one missing or repeated sample must not move the
            // grid it is judged against.
            let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            let mid = steps.len() / 2;
            let median = *steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
            if !(mean > 0.0 && mean.is_finite() && median > 0.0 && median.is_finite()) {
                return Err((
                    lines[n - 1],
                    format!(
                        "the t_s column does not increase (first {} s, last {} s)",
                        t[0],
                        t[n - 1]
                    ),
                ));
            }
            // The grid's step: the span over the whole number of median steps it holds (the
            // mean step where no sample is missing, without the median's round-off).
            let span = t[n - 1] - t[0];
            let step = span / (span / median).round().max(1.0);
            (
                step,
                format!("the t_s column's median step {} s", short(step)),
            )
        }
    };
    for k in 1..n {
        let want = t[0] + k as f64 * ts;
        if (t[k] - want).abs() > TIME_TOLERANCE * ts {
            return Err((
                lines[k],
                format!(
                    "t_s = {} s, expected {} s (uniform samples at {what}); the step here is {} s \
                     and {} s on average: a sample is missing or repeated, or the sample time is wrong",
                    short(t[k]),
                    short(want),
                    short(t[k] - t[k - 1]),
                    short(mean)
                ),
            ));
        }
    }
    Ok(ts)
}

/// `x` to 6 significant digits, without round-off noise (`0.001`, not `0.0010000000000000002`).
fn short(x: f64) -> String {
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    format!("{rounded}")
}

/// The columns of the record: index and factor to SI of each.
struct Columns {
    t: Option<(usize, f64)>,
    u: (usize, f64),
    x_p: (usize, f64),
    f_p: (usize, f64),
}

/// Units of length accepted as column suffixes, with their factor to m.
const LENGTH_UNITS: [(&str, f64); 5] = [
    ("m", 1.0),
    ("cm", 1e-2),
    ("mm", 1e-3),
    ("um", 1e-6),
    ("µm", 1e-6),
];
/// Units of force, with their factor to N.
const FORCE_UNITS: [(&str, f64); 3] = [("N", 1.0), ("kN", 1e3), ("MN", 1e6)];
/// Units of time, with their factor to s.
const TIME_UNITS: [(&str, f64); 3] = [("s", 1.0), ("ms", 1e-3), ("us", 1e-6)];

impl Columns {
    /// Finds the columns by name in the header `fields`.
    fn find(fields: &[&str]) -> std::result::Result<Columns, String> {
        let find = |base: &str,
                    what: &str,
                    units: &[(&str, f64)],
                    si: &str|
         -> std::result::Result<Option<(usize, f64)>, String> {
            for (j, h) in fields.iter().enumerate() {
                if let Some(unit) = unit_suffix(h, base) {
                    if unit.is_empty() {
                        return Ok(Some((j, 1.0)));
                    }
                    return match units.iter().find(|(n, _)| *n == unit) {
                        Some((_, f)) => Ok(Some((j, *f))),
                        None => Err(format!(
                            "column `{h}` (column {}): unknown unit `{unit}` for {what}; expected {} (none means {si})",
                            j + 1,
                            units.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                        )),
                    };
                }
            }
            Ok(None)
        };
        let need = |c: Option<(usize, f64)>, msg: &str| c.ok_or_else(|| msg.to_string());
        Ok(Columns {
            t: find("t", "the time", &TIME_UNITS, "s")?,
            u: need(
                find("u", "the command", &LENGTH_UNITS, "m")?,
                "no column `u` (the command, m) in the header",
            )?,
            x_p: need(
                find("x_p", "the displacement", &LENGTH_UNITS, "m")?,
                "no column `x_p` (the displacement, m) in the header",
            )?,
            f_p: need(
                find("f_p", "the force", &FORCE_UNITS, "N")?,
                "no column `f_p` (the force, N) in the header",
            )?,
        })
    }
}

/// The unit suffix of a column name `h` that names `base` (`x_p`, `x_p_mm`, `x_p (mm)`,
/// `x_p[mm]`): `Some("")` without a unit, `None` if `h` names something else. The name is matched
/// case-insensitively, the unit as written.
fn unit_suffix<'a>(h: &'a str, base: &str) -> Option<&'a str> {
    let h = h.trim();
    if h.len() < base.len() || !h.is_char_boundary(base.len()) {
        return None;
    }
    let (head, rest) = h.split_at(base.len());
    if !head.eq_ignore_ascii_case(base) {
        return None;
    }
    if rest.is_empty() {
        return Some("");
    }
    let unit = if let Some(r) = rest.strip_prefix('_') {
        r
    } else {
        let r = rest.trim_start();
        let r = r
            .strip_prefix('(')
            .and_then(|r| r.strip_suffix(')'))
            .or_else(|| r.strip_prefix('[').and_then(|r| r.strip_suffix(']')))?;
        r.trim()
    };
    Some(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_and_errors() {
        let n = 100;
        let r = IdRecord {
            ts: 1e-3,
            u: (0..n).map(|k| (k as f64).sin() * 1e-3).collect(),
            x_p: (0..n).map(|k| (k as f64).cos() * 1e-3).collect(),
            f_p: (0..n).map(|k| k as f64).collect(),
            interpolation: Some(Interpolation::Quadratic),
            description: "test record".to_string(),
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("record.csv");
        r.write(&path).unwrap();
        let back = IdRecord::read(&path).unwrap();
        assert_eq!(back.interpolation, Some(Interpolation::Quadratic));
        assert_eq!(back.ts, 1e-3);
        assert_eq!(back.description, "test record");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("t_s,u_m,x_p_m,f_p_N\n0,"), "{text}");
        assert!(!text.contains('#'));
        assert!(text.lines().nth(10).unwrap().starts_with("0.009,"));
        // Without the JSON file the sample time comes from the t column.
        let plain = IdRecord::parse(&text, "mem").unwrap();
        assert!((plain.ts - 1e-3).abs() < 1e-15 && plain.interpolation.is_none());
        // The layout of earlier versions: comment lines before the header.
        let old = format!("# old record\n# sample_time_s = 0.001\n# interpolation = hold\n{text}");
        let back_old = IdRecord::parse(&old, "old").unwrap();
        assert_eq!(back_old.interpolation, Some(Interpolation::Hold));
        assert_eq!(
            (back_old.ts, back_old.description.as_str()),
            (1e-3, "old record")
        );
        for k in 0..n {
            assert!((back.u[k] - r.u[k]).abs() <= 1e-15 * r.u[k].abs().max(1e-300));
            assert_eq!(back.f_p[k], r.f_p[k]);
        }
        let bad = r
            .to_csv()
            .replace("t_s,u_m,x_p_m,f_p_N", "t_s,command,x_p_m,f_p_N");
        let e = IdRecord::parse(&bad, "mem").unwrap_err().to_string();
        assert!(e.contains("no column `u`"), "{e}");
        let text = r.to_csv();
        let mut lines: Vec<&str> = text.lines().collect();
        lines[10] = "0.1,abc,0,0";
        let e = IdRecord::parse(&lines.join("\n"), "mem")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 11") && e.contains("abc"), "{e}");
    }

    fn sample(n: usize) -> IdRecord {
        IdRecord {
            ts: 1e-3,
            u: (0..n).map(|k| (0.1 * k as f64).sin() * 1e-3).collect(),
            x_p: (0..n).map(|k| (0.1 * k as f64).cos() * 1e-3).collect(),
            f_p: (0..n).map(|k| 100.0 * k as f64).collect(),
            interpolation: None,
            description: String::new(),
        }
    }

    /// The record's CSV with the header `names` and the columns in the units it names.
    fn csv_in(r: &IdRecord, names: &str, factors: [f64; 4]) -> String {
        let mut s = format!("# sample_time_s = {}\n{names}\n", r.ts);
        for k in 0..r.len() {
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e}\n",
                k as f64 * r.ts / factors[0],
                r.u[k] / factors[1],
                r.x_p[k] / factors[2],
                r.f_p[k] / factors[3]
            ));
        }
        s
    }

    #[test]
    fn units_in_the_header_are_converted() {
        let r = sample(100);
        for (names, factors) in [
            ("t_ms,u_mm,x_p_mm,f_p_kN", [1e-3, 1e-3, 1e-3, 1e3]),
            ("t (s),u [cm],x_p(um),f_p [MN]", [1.0, 1e-2, 1e-6, 1e6]),
            ("T_s,U_m,X_P_m,F_P_N", [1.0, 1.0, 1.0, 1.0]),
            ("t,u,x_p,f_p", [1.0, 1.0, 1.0, 1.0]),
        ] {
            let back = IdRecord::parse(&csv_in(&r, names, factors), "mem").unwrap();
            for k in 0..r.len() {
                assert!((back.u[k] - r.u[k]).abs() <= 1e-12 * 1e-3, "{names}");
                assert!((back.x_p[k] - r.x_p[k]).abs() <= 1e-12 * 1e-3, "{names}");
                assert!(
                    (back.f_p[k] - r.f_p[k]).abs() <= 1e-9 * r.f_p[k].abs(),
                    "{names}"
                );
            }
        }
        for (names, needle) in [
            (
                "t_s,u_m,x_p_in,f_p_N",
                "column `x_p_in` (column 3): unknown unit `in`",
            ),
            (
                "t_s,u_m,x_p_m,f_p_lbf",
                "column `f_p_lbf` (column 4): unknown unit `lbf`",
            ),
            ("t_min,u_m,x_p_m,f_p_N", "column `t_min`"),
        ] {
            let e = IdRecord::parse(&csv_in(&r, names, [1.0; 4]), "mem")
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle) && e.contains("line 2"), "{e}");
        }
    }

    #[test]
    fn the_time_column_must_be_uniform_at_the_sample_time() {
        let r = sample(100);
        let text = r.to_csv();
        // A missing sample: the row of t = 0.05 s (line 2 + 50 + 1).
        let lines: Vec<&str> = text.lines().collect();
        let header = lines.iter().position(|l| l.starts_with("t_s")).unwrap();
        let mut gap = lines.clone();
        gap.remove(header + 1 + 50);
        let e = IdRecord::parse(&gap.join("\n"), "mem")
            .unwrap_err()
            .to_string();
        let want_line = header + 1 + 50 + 1;
        assert!(
            e.contains(&format!("line {want_line}:"))
                && e.contains("t_s = 0.051 s, expected 0.05 s"),
            "{e}"
        );
        // A header (of an older file, or another tool's) that states another sample time than
        // the column's.
        let headed = format!("# sample_time_s = 0.001\n{text}");
        let wrong = headed.replace("# sample_time_s = 0.001", "# sample_time_s = 0.002");
        let e = IdRecord::parse(&wrong, "mem").unwrap_err().to_string();
        assert!(e.contains("sample_time_s = 0.002 s on line"), "{e}");
        assert!(e.contains("0.001 s on average"), "{e}");
        // Without a header the column's step is used, and an option must agree with the header.
        let bare = text.clone();
        assert_eq!(IdRecord::parse(&bare, "mem").unwrap().ts, 1e-3);
        let e = IdRecord::parse_with(&headed, "mem", Some(0.01))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("contradicts the given sample time 0.01 s"),
            "{e}"
        );
        assert!(IdRecord::parse_with(&bare, "mem", Some(0.002)).is_err());
        // A header sample time that is not positive.
        let e = IdRecord::parse(&headed.replace("= 0.001", "= -1"), "mem")
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected a time in s > 0"), "{e}");
    }
}
