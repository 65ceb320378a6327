//! Loading a record from a file whatever its format.
//!
//! [`load`] chooses the parser by the extension (`.at2`, any case → PEER; `.txt`, `.dat`,
//! `.csv`, `.acc`, `.asc`, `.tsv` → plain text) and otherwise by the content (a 4th line that
//! mentions `NPTS` → PEER, else plain text).

use std::path::Path;

use crate::at2::parse_at2;
use crate::error::{MotionError, Result};
use crate::record::GroundMotion;
use crate::text::parse_text;
use crate::units::AccelUnit;

/// Options of [`load`] (and of [`read_text`](crate::read_text), whose
/// [`TextOptions`](crate::TextOptions) they are). The defaults read column 1, take `dt` from the
/// file and the units from the file (PEER: g unless line 3 says otherwise; text: a unit named in
/// the header comments), scale 1.
///
/// A `dt` or `units` that contradicts what the file states is refused unless `force_dt` /
/// `force_units` is set; the record's [`Reading`](crate::Reading) says which values were used and
/// where they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    /// Acceleration column of a text file, 1-based (PEER files have one; it must be 1).
    pub column: usize,
    /// Time column of a text file, 1-based; `None` detects one (a column named `t`/`time`, or a
    /// first column that increases by a constant step).
    pub time_column: Option<usize>,
    /// Time step in s, if the file does not state it (where it does, it must agree).
    pub dt: Option<f64>,
    /// Units of the values; `None` takes them from the file's header (an error for a text file
    /// whose header names none). Where the header names another unit, it must agree.
    pub units: Option<AccelUnit>,
    /// Extra factor applied after the unit conversion.
    pub scale: f64,
    /// Use `dt` even where the file's header or time column states another time step.
    pub force_dt: bool,
    /// Use `units` even where the file's header names another unit.
    pub force_units: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            column: 1,
            time_column: None,
            dt: None,
            units: None,
            scale: 1.0,
            force_dt: false,
            force_units: false,
        }
    }
}

/// The formats [`load`] knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// PEER NGA `.AT2`.
    PeerAt2,
    /// Plain text columns.
    Text,
}

/// Reads a whole file as UTF-8 text.
pub(crate) fn read_file(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The format [`load`] would use for `path` with this content.
pub fn detect_format(path: &Path, content: &str) -> Format {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "at2" => Format::PeerAt2,
        "txt" | "dat" | "csv" | "acc" | "asc" | "tsv" => Format::Text,
        _ => {
            let fourth = content.lines().nth(3).unwrap_or("").to_uppercase();
            if fourth.contains("NPTS") {
                Format::PeerAt2
            } else {
                Format::Text
            }
        }
    }
}

/// Loads a record, choosing the parser as described in the module documentation.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<GroundMotion> {
    let path = path.as_ref();
    let content = read_file(path)?;
    parse(path, &content, options)
}

/// Parses the content of a record file (`path` names it in messages and chooses the format, as
/// [`load`] does). The entry point of the fuzz target `records`.
pub fn parse(path: &Path, content: &str, options: &LoadOptions) -> Result<GroundMotion> {
    check_options(path, options)?;
    match detect_format(path, content) {
        Format::PeerAt2 => {
            if options.column != 1 || options.time_column.is_some() {
                return Err(MotionError::File {
                    path: path.to_path_buf(),
                    message:
                        "a PEER .AT2 record has a single series: leave column = 1 and no time column"
                            .to_string(),
                });
            }
            parse_at2(path, content, options)
        }
        Format::Text => parse_text(path, content, options),
    }
}

/// The checks of the options that need no file.
pub(crate) fn check_options(path: &Path, options: &LoadOptions) -> Result<()> {
    let err = |message: String| MotionError::File {
        path: path.to_path_buf(),
        message,
    };
    if !options.scale.is_finite() {
        return Err(err(format!(
            "scale factor {} is not a finite number",
            options.scale
        )));
    }
    if options.column == 0 || options.time_column == Some(0) {
        return Err(err(
            "columns are numbered from 1; column 0 does not exist".to_string()
        ));
    }
    if options.time_column == Some(options.column) {
        return Err(err(format!(
            "column {} cannot be both the acceleration and the time column",
            options.column
        )));
    }
    if let Some(dt) = options.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err(format!(
                "the given dt = {dt} s is not a positive number"
            )));
        }
    }
    if options.force_dt && options.dt.is_none() {
        return Err(err(
            "force_dt (--force-dt) needs the time step to force: give dt (--dt S)".to_string(),
        ));
    }
    if options.force_units && options.units.is_none() {
        return Err(err(
            "force_units (--force-units) needs the units to force: give units (--units UNIT)"
                .to_string(),
        ));
    }
    Ok(())
}
