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
//! commands before it (`u[0..k−1]`), as in the engine. The columns are found by name (`u`, `x_p`,
//! `f_p`, with or without a unit suffix); the sample time comes from the JSON file, or the `t`
//! column. Files of earlier versions (and of other tools) may carry the description in comment
//! lines instead, which are still read: lines starting with `#` are comments, and `# key = value`
//! comments carry the sample time and the rig's command interpolation.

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
        let text = std::fs::read_to_string(path).map_err(|e| AnalysisError::io(path, e))?;
        let mut rec = Self::parse(&text, &path.display().to_string())?;
        let meta = Self::metadata_path(path);
        if meta.exists() {
            let text = std::fs::read_to_string(&meta).map_err(|e| AnalysisError::io(&meta, e))?;
            let m: IdMetadata = serde_json::from_str(&text).map_err(|e| AnalysisError::Data {
                path: meta.display().to_string(),
                msg: format!("not the metadata of an identification record: {e}"),
            })?;
            rec.apply(&m, &meta.display().to_string())?;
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
        let err = |line: usize, msg: String| AnalysisError::Data {
            path: origin.to_string(),
            msg: if line > 0 {
                format!("line {line}: {msg}")
            } else {
                msg
            },
        };
        let mut ts_header: Option<f64> = None;
        let mut interpolation = None;
        let mut description = Vec::new();
        let mut cols: Option<[usize; 4]> = None;
        let mut ncols = 0;
        let (mut t, mut u, mut x, mut f) = (vec![], vec![], vec![], vec![]);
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
                        ts_header = Some(v.trim().parse().map_err(|_| {
                            err(no, format!("sample_time_s = {}: not a number", v.trim()))
                        })?);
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
            match cols {
                None => {
                    let find = |names: &[&str]| {
                        fields.iter().position(|h| {
                            let h = h.to_ascii_lowercase();
                            names.iter().any(|n| {
                                h == *n
                                    || [format!("{n}_"), format!("{n} "), format!("{n}(")]
                                        .iter()
                                        .any(|p| h.starts_with(p.as_str()))
                            })
                        })
                    };
                    let iu = find(&["u"]).ok_or_else(|| {
                        err(
                            no,
                            "no column `u` (the command, m) in the header".to_string(),
                        )
                    })?;
                    let ix = find(&["x_p"]).ok_or_else(|| {
                        err(
                            no,
                            "no column `x_p` (the displacement, m) in the header".to_string(),
                        )
                    })?;
                    let iff = find(&["f_p"]).ok_or_else(|| {
                        err(
                            no,
                            "no column `f_p` (the force, N) in the header".to_string(),
                        )
                    })?;
                    let it = find(&["t"]).unwrap_or(usize::MAX);
                    cols = Some([it, iu, ix, iff]);
                    ncols = fields.len();
                }
                Some([it, iu, ix, iff]) => {
                    if fields.len() != ncols {
                        return Err(err(
                            no,
                            format!("{} fields, the header has {ncols}", fields.len()),
                        ));
                    }
                    let num = |j: usize| -> Result<f64> {
                        let v: f64 = fields[j]
                            .parse()
                            .map_err(|_| err(no, format!("`{}` is not a number", fields[j])))?;
                        if v.is_finite() {
                            Ok(v)
                        } else {
                            Err(err(no, format!("`{}` is not finite", fields[j])))
                        }
                    };
                    if it != usize::MAX {
                        t.push(num(it)?);
                    }
                    u.push(num(iu)?);
                    x.push(num(ix)?);
                    f.push(num(iff)?);
                }
            }
        }
        if cols.is_none() {
            return Err(err(
                0,
                "no header line (expected t_s,u_m,x_p_m,f_p_N)".to_string(),
            ));
        }
        if u.len() < 64 {
            return Err(err(
                0,
                format!(
                    "only {} samples; an identification needs thousands",
                    u.len()
                ),
            ));
        }
        let ts = match (ts_header, t.len() >= 2) {
            (Some(v), _) => v,
            (None, true) => (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64,
            (None, false) => {
                return Err(err(
                    0,
                    "no sample time: give `# sample_time_s = …` or a `t_s` column".to_string(),
                ));
            }
        };
        if !(ts > 0.0 && ts.is_finite()) {
            return Err(err(0, format!("sample time {ts} s is not positive")));
        }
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
}
