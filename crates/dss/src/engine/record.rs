//! The record of a test: every channel of every sample, preallocated, with units in the names.

use std::io::Write;

use super::schema::{Kind, Schema};
use crate::table::CsvWriter;

/// Column-oriented record of a test. Columns are allocated for the whole test before it starts,
/// so recording a sample never allocates.
#[derive(Debug, Clone, Default)]
pub struct Record {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    layout: Option<Layout>,
}

/// Indices of the fixed channels in a [`Record`] made by [`Record::for_test`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Number of numerical DOFs.
    pub dofs: usize,
    /// Number of storeys (elements) reported by the numerical substructure.
    pub storeys: usize,
}

pub use super::schema::FIXED;

/// Channel indices of the fixed channels.
pub mod ch {
    /// t (s)
    pub const T: usize = 0;
    /// ground acceleration (m/s²)
    pub const GROUND_ACC: usize = 1;
    /// interface displacement x_n (m)
    pub const X_N: usize = 2;
    /// interface velocity (m/s)
    pub const V_N: usize = 3;
    /// interface acceleration (m/s²)
    pub const A_N: usize = 4;
    /// measured x_p (m)
    pub const X_P: usize = 5;
    /// measured f_p (N)
    pub const F_P: usize = 6;
    /// command u (m)
    pub const U: usize = 7;
    /// error e = x_n − x_p (m)
    pub const E: usize = 8;
    /// nonlinear signal σ (m)
    pub const SIGMA: usize = 9;
    /// σ̈ (m/s²)
    pub const SIGMA_DD: usize = 10;
    /// true x_p (m)
    pub const X_P_TRUE: usize = 11;
    /// true f_p (N)
    pub const F_P_TRUE: usize = 12;
    /// rig status flags
    pub const STATUS: usize = 13;
}

impl Record {
    /// Empty record with the given channel names.
    pub fn new(names: Vec<String>, capacity: usize) -> Self {
        let columns = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
        Self {
            names,
            columns,
            layout: None,
        }
    }

    /// The channels of a substructured test, in the order of the engine's row
    /// ([`schema::row_names`](super::schema::row_names)): the fixed ones, then `x_<j>_m` and
    /// `a_<j>_m_s2` for every numerical DOF, then `drift_<j>_m` and `storey_force_<j>_N` for every
    /// storey.
    pub fn for_test(layout: Layout, capacity: usize) -> Self {
        Self {
            layout: Some(layout),
            ..Self::new(super::schema::row_names(layout), capacity)
        }
    }

    /// The test's layout, for a record made by [`for_test`](Self::for_test).
    pub fn layout(&self) -> Option<Layout> {
        self.layout
    }

    /// Channel names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// No samples yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A channel by index.
    pub fn column(&self, i: usize) -> &[f64] {
        &self.columns[i]
    }

    /// A channel by name.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The channels, in the order of [`names`](Self::names), given away without a copy (for
    /// callers that hand the samples on, such as the Python package's numpy arrays).
    pub fn into_columns(self) -> Vec<Vec<f64>> {
        self.columns
    }

    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Append one sample; `values` in channel order (missing trailing values are NaN).
    pub fn push(&mut self, values: impl IntoIterator<Item = f64>) {
        let mut it = values.into_iter();
        for col in &mut self.columns {
            col.push(it.next().unwrap_or(f64::NAN));
        }
    }

    /// Number of channels.
    pub fn width(&self) -> usize {
        self.names.len()
    }

    /// Append one sample given as a row in channel order (missing trailing values are NaN, extra
    /// ones ignored). Allocation-free while the record holds fewer samples than the capacity it
    /// was made with.
    pub fn push_row(&mut self, row: &[f64]) {
        for (i, col) in self.columns.iter_mut().enumerate() {
            col.push(row.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Write the columns of `schema` as CSV ([`crate::table`]: header = names with units, one
    /// row per sample), with `extra(k)` appended to sample k's row (the values of the columns
    /// whose source is at or beyond [`width`](Self::width), in order; empty: none).
    ///
    /// `extra` is called for every sample in order first; the rows are then formatted in parts
    /// of [`CSV_PART_ROWS`] rows on as many threads as the machine has cores (at most
    /// [`CSV_THREADS`]), each part into its own reused buffer, and written in order: the bytes are
    /// the same as from one thread.
    pub fn write_csv<W: Write>(
        &self,
        schema: &Schema,
        w: W,
        extra: &mut dyn FnMut(usize, &mut [f64]),
    ) -> std::io::Result<W> {
        let width = self.width();
        let rows = self.len();
        let more = schema.row_width().saturating_sub(width);
        let mut appended = vec![0.0; more * rows];
        if more > 0 {
            for (k, v) in appended.chunks_exact_mut(more).enumerate() {
                extra(k, v);
            }
        }
        let table = CsvColumns {
            columns: schema
                .columns()
                .iter()
                .map(|c| match self.columns.get(c.source) {
                    Some(col) => (Some(col.as_slice()), 0, c.kind),
                    None => (None, c.source - width, c.kind),
                })
                .collect(),
            appended: &appended,
            more,
        };
        let mut out = crate::table::for_schema(w, schema)?;
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, CSV_THREADS);
        if threads == 1 || rows < 2 * CSV_PART_ROWS {
            table.rows(0..rows, &mut out)?;
            return out.into_inner();
        }
        let mut w = out.into_inner()?;
        let mut parts: Vec<_> = (0..threads)
            .map(|_| CsvWriter::in_memory(schema.columns().len(), Some(schema.sample_time())))
            .collect();
        for batch in (0..rows).step_by(threads * CSV_PART_ROWS) {
            let range = |i: usize| {
                let start = (batch + i * CSV_PART_ROWS).min(rows);
                start..(start + CSV_PART_ROWS).min(rows)
            };
            std::thread::scope(|s| {
                let (first, rest) = parts.split_first_mut().expect("at least one part");
                let table = &table;
                let others: Vec<_> = rest
                    .iter_mut()
                    .enumerate()
                    .map(|(i, part)| {
                        let r = range(i + 1);
                        s.spawn(move || table.rows(r, part))
                    })
                    .collect();
                table.rows(range(0), first)?;
                others.into_iter().try_for_each(|h| {
                    h.join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                })
            })?;
            for part in &mut parts {
                w.write_all(part.rows())?;
                part.clear_rows();
            }
        }
        w.flush()?;
        Ok(w)
    }
}

/// Rows formatted per part of a [`Record::write_csv`] (about 1.5 MB of text for the 19 columns
/// of a test of the paper's structure).
pub const CSV_PART_ROWS: usize = 4096;

/// The most threads [`Record::write_csv`] formats on.
pub const CSV_THREADS: usize = 8;

/// The columns of a CSV table, looked up once: each one's values in the record (or its index
/// among the appended values) and kind.
struct CsvColumns<'a> {
    columns: Vec<(Option<&'a [f64]>, usize, Kind)>,
    /// The appended values, `more` per sample.
    appended: &'a [f64],
    more: usize,
}

impl CsvColumns<'_> {
    /// Format sample k's row.
    fn row<W: Write>(&self, k: usize, out: &mut CsvWriter<W>) -> std::io::Result<()> {
        for &(col, j, kind) in &self.columns {
            let v = match col {
                Some(col) => col[k],
                None => self.appended[k * self.more + j],
            };
            out.value(v, kind)?;
        }
        out.end_row()
    }

    /// Format the rows of the samples in `range`.
    fn rows<W: Write>(
        &self,
        range: std::ops::Range<usize>,
        out: &mut CsvWriter<W>,
    ) -> std::io::Result<()> {
        for k in range {
            self.row(k, out)?;
        }
        Ok(())
    }
}

/// Where the engine puts the rows of a test ([`run_into`](super::run_into)): a [`Record`] keeps
/// every channel, a [`metrics::Streaming`](super::metrics::Streaming) accumulator only the
/// evaluation criteria.
pub trait RowSink {
    /// Take one sample's row (the engine's row layout, [`Record::for_test`]). Must not allocate
    /// while the test runs within the capacity it was made for.
    fn push_row(&mut self, row: &[f64]);
}

impl RowSink for Record {
    fn push_row(&mut self, row: &[f64]) {
        Record::push_row(self, row);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows formatted in parts on several threads are the bytes of one writer formatting
    /// them one by one (`CsvWriter::schema_row`), for a record of several parts and a last part
    /// that is short, with an appended column, integers, times and non-finite values. (On a
    /// one-core machine both paths are the one-thread path.)
    #[test]
    fn csv_in_parts_is_the_one_thread_text() {
        let rows = 3 * CSV_PART_ROWS + 5;
        let ts = 1e-3;
        let mut r = Record::new(vec!["t".into(), "x".into(), "flags".into()], rows);
        for k in 0..rows {
            let x = match k {
                7 => f64::NAN,
                8 => f64::NEG_INFINITY,
                9 => -0.0,
                _ => (k as f64 * 0.37).sin() * 1e-3 / (1.0 + k as f64),
            };
            r.push([k as f64 * ts, x, (k % 5) as f64]);
        }
        let mut schema = Schema::new(ts);
        schema.push("t_s", Kind::Time, 0);
        schema.push("x_m", Kind::Real, 1);
        schema.push("flags", Kind::Integer, 2);
        schema.push("ref_m", Kind::Real, 3);
        let reference = |k: usize| 2.5 * k as f64 + 0.1;
        let text = r
            .write_csv(&schema, Vec::new(), &mut |k, v| v[0] = reference(k))
            .unwrap();
        let mut one = crate::table::for_schema(Vec::new(), &schema).unwrap();
        for k in 0..rows {
            let row = [r.column(0)[k], r.column(1)[k], r.column(2)[k], reference(k)];
            one.schema_row(&schema, &row).unwrap();
        }
        let want = one.into_inner().unwrap();
        assert_eq!(text.len(), want.len());
        assert!(text == want, "the texts differ");
        let s = String::from_utf8(text).unwrap();
        assert_eq!(s.lines().count(), rows + 1);
        assert!(
            s.lines().nth(8).unwrap().starts_with("0.007,NaN,2,"),
            "{s:.200}"
        );
        assert!(s.ends_with(&format!(",{}\n", reference(rows - 1))));
    }
}
