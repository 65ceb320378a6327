//! The record of a test: every channel of every sample, preallocated, with units in the names.

use std::io::Write;
use std::sync::mpsc::sync_channel;

use super::schema::{Kind, Schema};
use crate::table::{CsvWriter, RealText};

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
    /// [`CSV_THREADS`]), each part into one of its thread's two reused buffers, and written in
    /// order by the calling thread, one call per part, while the next parts are formatted: the
    /// bytes are the same as from one thread. Each column is looked at once first: one whose
    /// values are all the same is formatted once, one that repeats an earlier column of the same
    /// kind is copied from that column's field of the row, and the time column on the grid
    /// `k as f64 * T` is written from the sample index `k`.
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
        let table = CsvColumns::plan(self, schema, &appended, more);
        let mut out = crate::table::for_schema(w, schema)?;
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, CSV_THREADS);
        if threads == 1 || rows < 2 * CSV_PART_ROWS {
            table.rows(0..rows, &mut out)?;
            return out.into_inner();
        }
        let mut w = out.into_inner()?;
        let parts = rows.div_ceil(CSV_PART_ROWS);
        let range = |p: usize| p * CSV_PART_ROWS..((p + 1) * CSV_PART_ROWS).min(rows);
        let (fields, ts, digits) = (
            schema.columns().len(),
            schema.sample_time(),
            schema.digits(),
        );
        std::thread::scope(|s| -> std::io::Result<()> {
            // Thread `i` formats parts i, i + threads, …, each into one of its two buffers, and
            // hands it over; this thread writes the parts in order (one call each) and gives each
            // buffer back: the writing of one part overlaps the formatting of the next ones.
            let lanes: Vec<_> = (0..threads)
                .map(|i| {
                    let (done_tx, done_rx) = sync_channel::<std::io::Result<Part>>(2);
                    let (back_tx, back_rx) = sync_channel::<Part>(2);
                    for _ in 0..2 {
                        let mut part = CsvWriter::in_memory(fields, Some(ts)).with_digits(digits);
                        // A part's text without growing its buffer (a field: 25 bytes at most).
                        part.reserve(CSV_PART_ROWS * fields * 25);
                        let _ = back_tx.send(part);
                    }
                    let table = &table;
                    s.spawn(move || {
                        for p in (i..parts).step_by(threads) {
                            // Closed: the writer stopped at an error.
                            let Ok(mut part) = back_rx.recv() else { return };
                            let r = table.rows(range(p), &mut part).map(|()| part);
                            let failed = r.is_err();
                            if done_tx.send(r).is_err() || failed {
                                return;
                            }
                        }
                    });
                    (done_rx, back_tx)
                })
                .collect();
            for p in 0..parts {
                let (done, back) = &lanes[p % threads];
                // A thread ends early only after sending its error (or by a panic, which the
                // scope passes on).
                let mut part = done.recv().map_err(|_| {
                    std::io::Error::other("a CSV formatting thread ended before its parts")
                })??;
                w.write_all(part.rows())?;
                part.clear_rows();
                let _ = back.send(part);
            }
            Ok(())
        })?;
        w.flush()?;
        Ok(w)
    }
}

/// One part of the rows of a [`Record::write_csv`], formatted in memory.
type Part = CsvWriter<std::io::Sink>;

/// Rows formatted per part of a [`Record::write_csv`] (about 180 KB of text for the 19 columns
/// of a test of the paper's structure: a part's buffer stays in the second-level cache between
/// its formatting and its writing, and the buffers of a table, allocated for each table, are
/// few pages to fault in; parts of 4096 rows, 1.9 MB buffers, spent 7 % of the writing's CPU time
/// in page faults).
pub const CSV_PART_ROWS: usize = 512;

/// The most threads [`Record::write_csv`] formats on.
pub const CSV_THREADS: usize = 8;

/// How one column of a CSV table is formatted, chosen once per table from its values.
#[derive(Debug, Clone, Copy)]
enum Field<'a> {
    /// The record's values, formatted one by one.
    Values(&'a [f64], Kind),
    /// Index among the appended values, formatted one by one.
    Appended(usize, Kind),
    /// Every value has the same bits: the field formatted once (its bytes in
    /// [`CsvColumns::constants`], this range).
    Constant(usize, usize),
    /// The values have the bits of the earlier column at this index (`x_0_m` and `x_n_m` of a
    /// one-storey interface): that field's bytes of the same row, copied.
    SameAs(usize),
    /// Times `k as f64 * T` to the bit, `k` the sample index: `k·T` written from `k`.
    Grid(&'a [f64]),
}

/// The columns of a CSV table, looked up once: each one's source and how it is formatted.
struct CsvColumns<'a> {
    fields: Vec<Field<'a>>,
    /// The bytes of the constant fields.
    constants: Vec<u8>,
    /// The appended values, `more` per sample.
    appended: &'a [f64],
    more: usize,
}

/// The values of `col` all have the bits of `other`'s (early out at the first that differs).
fn same_bits(col: &[f64], other: &[f64]) -> bool {
    col.len() == other.len()
        && col
            .iter()
            .zip(other)
            .all(|(a, b)| a.to_bits() == b.to_bits())
}

impl<'a> CsvColumns<'a> {
    /// The fields of `schema`'s columns of `record`, with the values appended after the record's
    /// channels (`more` per sample). A column is formatted once where every value is the same,
    /// copied where it repeats an earlier column of the same kind, and written from the sample
    /// index where it is the time grid: the bytes are those of formatting every value.
    fn plan(record: &'a Record, schema: &Schema, appended: &'a [f64], more: usize) -> Self {
        let width = record.width();
        let rows = record.len();
        let ts = schema.sample_time();
        let mut fields: Vec<Field<'a>> = Vec::with_capacity(schema.columns().len());
        let mut constants = Vec::new();
        for c in schema.columns() {
            let Some(col) = record.columns.get(c.source).map(Vec::as_slice) else {
                fields.push(Field::Appended(c.source - width, c.kind));
                continue;
            };
            let field = if rows > 1 && same_bits(&col[1..], &col[..rows - 1]) {
                let mut one = CsvWriter::in_memory(1, Some(ts)).with_digits(schema.digits());
                // Formatting into memory cannot fail.
                let _ = one.value(col[0], c.kind).and_then(|()| one.end_row());
                let text = one.rows();
                let start = constants.len();
                constants.extend_from_slice(&text[..text.len() - 1]);
                Field::Constant(start, constants.len())
            } else if let Some(i) = fields.iter().position(|f| {
                matches!(f, Field::Values(other, kind) if *kind == c.kind && same_bits(col, other))
            }) {
                Field::SameAs(i)
            } else if c.kind == Kind::Time
                && col
                    .iter()
                    .enumerate()
                    .all(|(k, t)| t.to_bits() == (k as f64 * ts).to_bits())
            {
                Field::Grid(col)
            } else {
                Field::Values(col, c.kind)
            };
            fields.push(field);
        }
        Self {
            fields,
            constants,
            appended,
            more,
        }
    }

    /// The real value of field `i` for sample `k`, for a field of the record's or the appended
    /// values of [`Kind::Real`] (`None` for any other).
    #[inline(always)]
    fn real_at(&self, i: usize, k: usize) -> Option<f64> {
        match *self.fields.get(i)? {
            Field::Values(col, Kind::Real) => Some(col[k]),
            Field::Appended(j, Kind::Real) => Some(self.appended[k * self.more + j]),
            _ => None,
        }
    }

    /// Format sample k's row; `spans` (one per column) receives each field's bytes.
    ///
    /// Consecutive reals (up to [`REAL_RUN`]) are formatted one after the other, each into its
    /// own `rooms` entry, before any is copied into the row: the copy of a text just formatted
    /// (wide loads over the formatter's many narrow stores, which the processor does not forward
    /// to them) would otherwise wait for those stores to reach the cache, once per value.
    fn row<W: Write>(
        &self,
        k: usize,
        out: &mut CsvWriter<W>,
        spans: &mut [std::ops::Range<usize>],
        rooms: &mut [RealText; REAL_RUN],
    ) -> std::io::Result<()> {
        let n = self.fields.len();
        let mut i = 0;
        while i < n {
            let mut values = [0.0; REAL_RUN];
            let mut run = 0;
            while run < REAL_RUN {
                let Some(v) = self.real_at(i + run, k) else {
                    break;
                };
                values[run] = v;
                run += 1;
            }
            if run > 0 {
                let mut texts: [&[u8]; REAL_RUN] = [&[]; REAL_RUN];
                for ((t, room), &v) in texts.iter_mut().zip(rooms.iter_mut()).zip(&values[..run]) {
                    *t = out.real_text(v, room);
                }
                for (j, t) in texts[..run].iter().enumerate() {
                    let before = out.position() + usize::from(i + j > 0);
                    out.formatted(t);
                    spans[i + j] = before..out.position();
                }
                i += run;
                continue;
            }
            let before = out.position() + usize::from(i > 0);
            match self.fields[i] {
                Field::Values(col, kind) => out.value(col[k], kind)?,
                Field::Appended(j, kind) => out.value(self.appended[k * self.more + j], kind)?,
                Field::Constant(a, b) => out.formatted(&self.constants[a..b]),
                Field::Grid(col) => out.time_index(k as u64, col[k]),
                Field::SameAs(j) => out.repeat(spans[j].clone()),
            }
            spans[i] = before..out.position();
            i += 1;
        }
        out.end_row()
    }

    /// Format the rows of the samples in `range`.
    fn rows<W: Write>(
        &self,
        range: std::ops::Range<usize>,
        out: &mut CsvWriter<W>,
    ) -> std::io::Result<()> {
        let mut spans = vec![0..0; self.fields.len()];
        let mut rooms: [RealText; REAL_RUN] = std::array::from_fn(|_| RealText::new());
        for k in range {
            self.row(k, out, &mut spans, &mut rooms)?;
        }
        Ok(())
    }
}

/// The most reals of a row formatted before they are copied into it ([`CsvColumns::row`]).
const REAL_RUN: usize = 8;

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

    /// The fields formatted once (a constant column), copied from an earlier column (a
    /// duplicate) or written from the sample index (the time grid) are the bytes of formatting
    /// every value: checked against `CsvWriter::schema_row` for a table of several parts and for
    /// one of a single part, with columns that look like those cases but are not (a time off the
    /// grid at one sample, a column equal to another but for its last value, one constant but for
    /// its first value, a duplicate of another kind).
    #[test]
    fn constant_repeated_and_grid_columns_are_the_formatted_text() {
        for rows in [3 * CSV_PART_ROWS + 17, 100] {
            let ts = 5e-4;
            let names = [
                "t", "t_off", "x", "x_dup", "x_almost", "c", "c_almost", "code", "zero",
            ];
            let mut r = Record::new(names.iter().map(|n| n.to_string()).collect(), rows);
            for k in 0..rows {
                let t = k as f64 * ts;
                let x = (k as f64 * 0.011).cos() * 3.0e-3;
                let last = k == rows - 1;
                r.push([
                    t,
                    if k == 57 { t + 1e-12 } else { t },
                    x,
                    x,
                    if last { x + 1.0 } else { x },
                    -1.25e-7,
                    if k == 0 { 1.0 } else { 2.0 / 3.0 },
                    (k % 3) as f64,
                    -0.0,
                ]);
            }
            let mut schema = Schema::new(ts);
            schema.push("t_s", Kind::Time, 0);
            schema.push("t_off_s", Kind::Time, 1);
            schema.push("x_m", Kind::Real, 2);
            schema.push("x_dup_m", Kind::Real, 3);
            schema.push("x_almost_m", Kind::Real, 4);
            schema.push("c_m", Kind::Real, 5);
            schema.push("c_almost_m", Kind::Real, 6);
            schema.push("code", Kind::Integer, 7);
            schema.push("code_real", Kind::Real, 7);
            schema.push("zero_m", Kind::Real, 8);
            schema.push("x_again_m", Kind::Real, 2);
            schema.push("ref_m", Kind::Real, 9);
            let text = r
                .write_csv(&schema, Vec::new(), &mut |k, v| v[0] = k as f64 * 0.5)
                .unwrap();
            let mut one = crate::table::for_schema(Vec::new(), &schema).unwrap();
            for k in 0..rows {
                let mut row: Vec<f64> = (0..names.len()).map(|c| r.column(c)[k]).collect();
                row.push(k as f64 * 0.5);
                one.schema_row(&schema, &row).unwrap();
            }
            let want = one.into_inner().unwrap();
            assert!(text == want, "the texts differ ({rows} rows)");
            let s = String::from_utf8(text).unwrap();
            let row = |k: usize| s.lines().nth(k + 1).unwrap().to_string();
            assert!(row(3).starts_with("0.0015,0.0015,0.00"), "{}", row(3));
            assert!(row(57).starts_with("0.0285,0.0285"), "{}", row(57));
            assert!(!row(57).starts_with("0.0285,0.0285,"), "{}", row(57));
            // The specialised fields were taken where they apply, and only there.
            let appended: Vec<f64> = (0..rows).map(|k| k as f64 * 0.5).collect();
            let plan = CsvColumns::plan(&r, &schema, &appended, 1);
            let kinds: Vec<&str> = plan
                .fields
                .iter()
                .map(|f| match f {
                    Field::Values(..) => "values",
                    Field::Appended(..) => "appended",
                    Field::Constant(..) => "constant",
                    Field::SameAs(_) => "same",
                    Field::Grid(_) => "grid",
                })
                .collect();
            assert_eq!(
                kinds,
                [
                    "grid", "values", "values", "same", "values", "constant", "values", "values",
                    "values", "constant", "same", "appended"
                ]
            );
        }
    }
}
