//! The one CSV writer of dss: every CSV file dss writes (`timeseries.csv` of `dss simulate` and
//! `dss run`, the tests of `dss reproduce`, `sweep.csv`, the identification record) goes through
//! [`CsvWriter`], on the [`csv`] crate, so that `pandas.read_csv(path)` reads each with no
//! options:
//!
//! * the first line is the header, one name per column with the unit as suffix (`f_p_N`); there
//!   are no comment lines — what describes the file (sample time, interpolation, the command that
//!   made it) is in the JSON file beside it;
//! * every row has as many fields as the header;
//! * numbers are the shortest decimal that reads back to the same `f64` (`zmij`, the algorithm of
//!   Rust's own `Display`), `-0` is written `0`, NaN `NaN`, infinities `inf` and `-inf` (pandas and
//!   Rust's `str::parse::<f64>` read all three); integers (flags, counters) are written as
//!   integers;
//! * times `k·T` are the exact decimal of the integer sample index `k` times the decimal sample
//!   time `T` ([`DecimalTime`]): `0.009`, never `0.009000000000000001`;
//! * text fields are quoted where they need it (RFC 4180);
//! * optionally (`[output] csv_digits = N`, `--csv-digits N`: [`CsvWriter::with_digits`],
//!   [`Schema::with_digits`]) reals are rounded to N significant digits instead
//!   ([`crate::digits`], in the same layout; times and integers as above).
//!
//! Formatting allocates nothing per value; the writer is buffered.

use std::io::Write;

use crate::engine::schema::{Kind, Schema};

/// Format `v` as the shortest round-trip decimal into `buf`; `-0` is `0`, NaN `NaN`, infinities
/// `inf`/`-inf`.
pub fn format_f64(buf: &mut zmij::Buffer, v: f64) -> &str {
    if v == 0.0 {
        // Both zeros; "0" reads back as +0.
        "0"
    } else {
        buf.format(v)
    }
}

/// Append `s` to `buf`; for the few bytes of a formatted number (at most 32) with two
/// fixed-size, possibly overlapping moves rather than a call to `memmove`, which took as long
/// as the formatting of the numbers themselves.
#[inline(always)]
fn put_short(buf: &mut Vec<u8>, s: &[u8]) {
    let n = s.len();
    if n > 32 {
        buf.extend_from_slice(s);
        return;
    }
    buf.reserve(32);
    let len = buf.len();
    // SAFETY: `buf` has room for 32 ≥ n more bytes (reserved above), which `s` (another
    // borrow) cannot overlap; all `n` are written before the length grows by `n`.
    unsafe {
        copy_short(s.as_ptr(), buf.as_mut_ptr().add(len), n);
        buf.set_len(len + n);
    }
}

/// Append again the bytes `span` of `buf` (at most 32 with fixed-size moves, as [`put_short`]).
///
/// # Panics
/// If `span` is not within `buf`.
#[inline(always)]
fn put_again(buf: &mut Vec<u8>, span: std::ops::Range<usize>) {
    let n = span.len();
    assert!(span.start <= span.end && span.end <= buf.len());
    if n > 32 {
        buf.extend_from_within(span);
        return;
    }
    buf.reserve(32);
    let len = buf.len();
    // SAFETY: the source lies within the initialised bytes (asserted above), the destination in
    // the reserved room after them: they do not overlap; all `n` ≤ 32 are written before the
    // length grows by `n`.
    unsafe {
        let p = buf.as_mut_ptr();
        copy_short(p.add(span.start), p.add(len), n);
        buf.set_len(len + n);
    }
}

/// Copy `n` ≤ 32 bytes from `src` to `dst` with at most two fixed-size moves (overlapping each
/// other when `n` is not a power of two).
///
/// # Safety
/// `src` readable and `dst` writable for `n` bytes, not overlapping; `n` ≤ 32.
#[inline(always)]
unsafe fn copy_short(src: *const u8, dst: *mut u8, n: usize) {
    // SAFETY (of each move): a move of w ≤ n bytes at offset 0 or n − w stays within the `n`
    // bytes the caller vouches for.
    unsafe {
        if n >= 16 {
            let a = src.cast::<[u8; 16]>().read_unaligned();
            let b = src.add(n - 16).cast::<[u8; 16]>().read_unaligned();
            dst.cast::<[u8; 16]>().write_unaligned(a);
            dst.add(n - 16).cast::<[u8; 16]>().write_unaligned(b);
        } else if n >= 8 {
            let a = src.cast::<[u8; 8]>().read_unaligned();
            let b = src.add(n - 8).cast::<[u8; 8]>().read_unaligned();
            dst.cast::<[u8; 8]>().write_unaligned(a);
            dst.add(n - 8).cast::<[u8; 8]>().write_unaligned(b);
        } else if n >= 4 {
            let a = src.cast::<[u8; 4]>().read_unaligned();
            let b = src.add(n - 4).cast::<[u8; 4]>().read_unaligned();
            dst.cast::<[u8; 4]>().write_unaligned(a);
            dst.add(n - 4).cast::<[u8; 4]>().write_unaligned(b);
        } else {
            for i in 0..n {
                dst.add(i).write(src.add(i).read());
            }
        }
    }
}

/// Times `k·T` written as exact decimals: `T` is taken as the decimal it prints as (`0.001`,
/// `0.0005`, `0.0009765625`), and `k·T` is that decimal times the integer `k`, printed without
/// trailing zeros.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecimalTime {
    ts: f64,
    /// `T = step · 10^-digits`.
    step: u128,
    digits: u32,
}

impl DecimalTime {
    /// The time format of a sample time `ts` (s); `None` for a non-positive or non-finite one, or
    /// one that does not fit (more than 30 decimals).
    pub fn new(ts: f64) -> Option<Self> {
        if !(ts > 0.0 && ts.is_finite()) {
            return None;
        }
        // `Display` of f64 is the shortest round-trip decimal, in positional notation.
        let s = ts.to_string();
        let (int, frac) = s.split_once('.').unwrap_or((&s, ""));
        let digits = u32::try_from(frac.len()).ok().filter(|&d| d <= 30)?;
        let step: u128 = format!("{int}{frac}").parse().ok()?;
        Some(Self { ts, step, digits })
    }

    /// The sample time.
    pub fn sample_time(&self) -> f64 {
        self.ts
    }

    /// Write `k·T` into `out`.
    pub fn write_index(&self, k: u64, out: &mut Vec<u8>) {
        let Some(v) = self.step.checked_mul(u128::from(k)) else {
            // Beyond 3·10^38 steps: not a time dss records; fall back to the float.
            let mut b = zmij::Buffer::new();
            out.extend_from_slice(format_f64(&mut b, k as f64 * self.ts).as_bytes());
            return;
        };
        let mut b = itoa::Buffer::new();
        // The 64-bit formatter where the product fits (every time of a test): a third of the
        // cost of the 128-bit one.
        let s = match u64::try_from(v) {
            Ok(v) => b.format(v).as_bytes(),
            Err(_) => b.format(v).as_bytes(),
        };
        let d = self.digits as usize;
        if d == 0 {
            put_short(out, s);
            return;
        }
        // v = int · 10^d + frac, frac having `lead` leading zeros before its digits.
        let (int, lead, frac): (&[u8], usize, &[u8]) = if s.len() > d {
            (&s[..s.len() - d], 0, &s[s.len() - d..])
        } else {
            (b"0", d - s.len(), s)
        };
        put_short(out, int);
        if let Some(last) = frac.iter().rposition(|&c| c != b'0') {
            out.push(b'.');
            out.extend(std::iter::repeat_n(b'0', lead));
            put_short(out, &frac[..=last]);
        }
    }

    /// The time `t` as a reader of the file gets it: the f64 nearest to the decimal that
    /// [`write`](Self::write) writes (`0.009` for `9.0 * 0.001 = 0.009000000000000001`), so
    /// that values handed on in memory equal the file's (the Python package's time column).
    pub fn value(&self, t: f64) -> f64 {
        let k = (t / self.ts).round();
        if !((0.0..1e15).contains(&k) && k * self.ts == t) {
            return t;
        }
        match self.step.checked_mul(k as u128) {
            // Both exact in an f64: their quotient is correctly rounded, as parsing the decimal is.
            Some(v) if v < (1 << 53) && self.digits <= 22 => {
                v as f64 / 10f64.powi(self.digits as i32)
            }
            _ => {
                let mut out = Vec::new();
                self.write_index(k as u64, &mut out);
                std::str::from_utf8(&out)
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(t)
            }
        }
    }

    /// Write the time `t` into `out`: the exact decimal when `t` is `k·T` as the engine computes
    /// it (`k as f64 * T`), otherwise the shortest round-trip decimal of `t`.
    pub fn write(&self, t: f64, out: &mut Vec<u8>) {
        let k = (t / self.ts).round();
        if (0.0..1e15).contains(&k) && k * self.ts == t {
            self.write_index(k as u64, out);
        } else {
            let mut b = zmij::Buffer::new();
            out.extend_from_slice(format_f64(&mut b, t).as_bytes());
        }
    }
}

/// Room for the text of one real in either format of a [`CsvWriter`] ([`CsvWriter::real_text`]).
pub(crate) struct RealText {
    float: zmij::Buffer,
    digits: [u8; crate::digits::TEXT_MAX],
}

impl RealText {
    pub(crate) fn new() -> Self {
        Self {
            float: zmij::Buffer::new(),
            digits: [0; crate::digits::TEXT_MAX],
        }
    }
}

/// A CSV file: a header of names, then rows of numbers (or text) in the format of the module
/// documentation.
///
/// Numbers are formatted straight into the writer's buffer (they never need quoting: digits,
/// `.`, `-`, `e`, `NaN`, `inf`); names and text fields are quoted by the [`csv`] crate's core
/// ([`csv_core::Writer::should_quote`], [`csv_core::quote`]: RFC 4180, as `csv::Writer` writes
/// them). Every row must be as wide as the header (or as the first row of a headerless writer);
/// a row of another width is an error ([`std::io::ErrorKind::InvalidData`]), as `csv::Writer`'s.
/// The buffer is flushed into the inner writer every 64 KiB and when the writer is flushed,
/// taken apart or dropped.
pub struct CsvWriter<W: Write> {
    /// `None` only after [`into_inner`](Self::into_inner).
    out: Option<W>,
    buf: Vec<u8>,
    /// Where the current row starts in `buf`.
    row_start: usize,
    /// Fields written into the current row.
    fields: usize,
    width: usize,
    quoter: csv_core::Writer,
    float: zmij::Buffer,
    time: Option<DecimalTime>,
    /// Significant digits of reals ([`crate::digits`]); `None`: shortest round-trip.
    digits: Option<u8>,
    /// Buffered bytes at which finished rows go to the inner writer.
    flush_at: usize,
}

/// Buffered bytes at which a finished row is handed to the inner writer.
const FLUSH_AT: usize = 1 << 16;

impl<W: Write> CsvWriter<W> {
    /// A writer of the columns `names` into `w` (buffered); writes the header. `sample_time`
    /// gives the format of [`Kind::Time`] values (`None`: plain numbers).
    pub fn new<S: AsRef<str>>(
        w: W,
        names: impl IntoIterator<Item = S>,
        sample_time: Option<f64>,
    ) -> std::io::Result<Self> {
        let mut me = Self::headerless(w, 0, sample_time);
        for n in names {
            me.text(n.as_ref())?;
        }
        me.width = me.fields;
        me.end_row()?;
        Ok(me)
    }

    /// A writer of rows of `width` fields, without a header (appending to a file that has one;
    /// `width` 0: the first row's width).
    pub fn headerless(w: W, width: usize, sample_time: Option<f64>) -> Self {
        Self {
            out: Some(w),
            buf: Vec::with_capacity(FLUSH_AT + 4096),
            row_start: 0,
            fields: 0,
            width,
            quoter: csv_core::Writer::new(),
            float: zmij::Buffer::new(),
            time: sample_time.and_then(DecimalTime::new),
            digits: None,
            flush_at: FLUSH_AT,
        }
    }

    /// The same writer, writing reals with `digits` significant digits ([`crate::digits`];
    /// `None`: the shortest round-trip decimal, the default). Times on the sample grid and
    /// integers are written as before.
    pub fn with_digits(mut self, digits: Option<u8>) -> Self {
        self.digits = digits.map(|n| n.clamp(1, crate::digits::MAX));
        self
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The separator before a field that is not the row's first.
    #[inline]
    fn next_field(&mut self) {
        if self.fields > 0 {
            self.buf.push(b',');
        }
        self.fields += 1;
    }

    /// Write one field of the current row.
    #[inline(always)]
    pub fn value(&mut self, v: f64, kind: Kind) -> std::io::Result<()> {
        self.next_field();
        match kind {
            Kind::Time if self.time.is_some() => {
                if let Some(t) = &self.time {
                    t.write(v, &mut self.buf);
                }
            }
            Kind::Integer if v.is_finite() && v.fract() == 0.0 && v.abs() < 9.0e15 => {
                let mut b = itoa::Buffer::new();
                put_short(&mut self.buf, b.format(v as i64).as_bytes());
            }
            _ => match self.digits {
                None => put_short(&mut self.buf, format_f64(&mut self.float, v).as_bytes()),
                Some(n) => {
                    let mut text = [0u8; crate::digits::TEXT_MAX];
                    put_short(&mut self.buf, crate::digits::format(v, n, &mut text));
                }
            },
        }
        Ok(())
    }

    /// The text [`value`](Self::value) writes for the real `v` ([`Kind::Real`]), formatted into
    /// `room` (without a separator; for [`formatted`](Self::formatted)).
    #[inline(always)]
    pub(crate) fn real_text<'b>(&self, v: f64, room: &'b mut RealText) -> &'b [u8] {
        match self.digits {
            None => format_f64(&mut room.float, v).as_bytes(),
            Some(n) => crate::digits::format(v, n, &mut room.digits),
        }
    }

    /// Where the next byte of the current row goes (a field's bytes span from before its value
    /// to after it; complete rows leave the buffer only at the end of a row).
    #[inline]
    pub(crate) fn position(&self) -> usize {
        self.buf.len()
    }

    /// Write one field that is already formatted as [`value`](Self::value) formats it (a column
    /// whose every value is the same, formatted once).
    #[inline]
    pub(crate) fn formatted(&mut self, field: &[u8]) {
        self.next_field();
        put_short(&mut self.buf, field);
    }

    /// Write again, as the next field, the bytes `span` of the current row (a column whose values
    /// are those of an earlier column of the row).
    #[inline]
    pub(crate) fn repeat(&mut self, span: std::ops::Range<usize>) {
        self.next_field();
        put_again(&mut self.buf, span);
    }

    /// Write the time `t` of sample `k`, where the caller knows that `t` is `k as f64 * T` to the
    /// bit, `T` the writer's sample time: the field [`value`](Self::value) writes for `t` as a
    /// [`Kind::Time`], without dividing `t` back into `k`.
    #[inline]
    pub(crate) fn time_index(&mut self, k: u64, t: f64) {
        self.next_field();
        match &self.time {
            Some(f) => f.write_index(k, &mut self.buf),
            None => self
                .buf
                .extend_from_slice(format_f64(&mut self.float, t).as_bytes()),
        }
    }

    /// Write one text field of the current row (quoted where it needs it).
    pub fn text(&mut self, s: &str) -> std::io::Result<()> {
        self.next_field();
        let input = s.as_bytes();
        if !self.quoter.should_quote(input) {
            self.buf.extend_from_slice(input);
            return Ok(());
        }
        // Quoted, every quote doubled: at most 2·len + 2 bytes.
        let at = self.buf.len();
        self.buf.resize(at + 2 * input.len() + 2, 0);
        self.buf[at] = b'"';
        let (_, _, n) = csv_core::quote(input, &mut self.buf[at + 1..], b'"', b'"', true);
        self.buf[at + 1 + n] = b'"';
        self.buf.truncate(at + n + 2);
        Ok(())
    }

    /// An empty field (an absent value).
    pub fn empty(&mut self) -> std::io::Result<()> {
        self.next_field();
        Ok(())
    }

    /// End the current row.
    pub fn end_row(&mut self) -> std::io::Result<()> {
        if self.fields == 1 && self.buf.len() == self.row_start {
            // A row of one empty field would be a blank line, which readers skip.
            self.buf.extend_from_slice(b"\"\"");
        }
        if self.width == 0 {
            self.width = self.fields;
        } else if self.fields != self.width {
            let fields = self.fields;
            self.buf.truncate(self.row_start);
            self.fields = 0;
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "CSV row of {fields} fields, but the file has {} columns",
                    self.width
                ),
            ));
        }
        self.buf.push(b'\n');
        self.fields = 0;
        self.row_start = self.buf.len();
        if self.buf.len() >= self.flush_at {
            self.write_buffer()?;
        }
        Ok(())
    }

    /// Hand the complete rows buffered so far to the inner writer.
    fn write_buffer(&mut self) -> std::io::Result<()> {
        let end = self.row_start;
        if end == 0 {
            return Ok(());
        }
        if let Some(out) = self.out.as_mut() {
            out.write_all(&self.buf[..end])?;
        }
        self.buf.drain(..end);
        self.row_start = 0;
        Ok(())
    }

    /// Write a row of reals.
    pub fn reals(&mut self, values: &[f64]) -> std::io::Result<()> {
        for &v in values {
            self.value(v, Kind::Real)?;
        }
        self.end_row()
    }

    /// Write the columns of `schema` taken from `row` (the engine's row and any appended values).
    ///
    /// # Panics
    /// If `row` is shorter than [`Schema::row_width`] (a programming error).
    pub fn schema_row(&mut self, schema: &Schema, row: &[f64]) -> std::io::Result<()> {
        for c in schema.columns() {
            self.value(row[c.source], c.kind)?;
        }
        self.end_row()
    }

    /// Flush the buffered rows into the inner writer, and flush it.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.write_buffer()?;
        match self.out.as_mut() {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }

    /// The inner writer (rows still buffered are not in it yet: see [`flush`](Self::flush)).
    pub fn get_ref(&self) -> &W {
        self.out
            .as_ref()
            .expect("the inner writer is only taken by into_inner")
    }

    /// Flush and return the inner writer.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.flush()?;
        Ok(self
            .out
            .take()
            .expect("the inner writer is only taken by into_inner"))
    }
}

impl<W: Write> Drop for CsvWriter<W> {
    fn drop(&mut self) {
        // As `csv::Writer`: what was written is not lost when the writer goes out of scope.
        let _ = self.flush();
    }
}

impl CsvWriter<std::io::Sink> {
    /// A headerless writer of rows of `width` fields that keeps every row in its own buffer until
    /// they are taken ([`rows`](Self::rows), [`clear_rows`](Self::clear_rows)): one part of a
    /// table formatted apart from the others (on another thread), then written in order.
    pub fn in_memory(width: usize, sample_time: Option<f64>) -> Self {
        let mut me = Self::headerless(std::io::sink(), width, sample_time);
        me.flush_at = usize::MAX;
        me
    }

    /// Room for `bytes` more bytes of rows without growing the buffer (which copies what it
    /// holds).
    pub fn reserve(&mut self, bytes: usize) {
        self.buf.reserve(bytes);
    }

    /// The complete rows formatted since the last [`clear_rows`](Self::clear_rows).
    pub fn rows(&self) -> &[u8] {
        &self.buf[..self.row_start]
    }

    /// Forget the complete rows (the buffer's memory is kept for the next ones).
    pub fn clear_rows(&mut self) {
        self.buf.drain(..self.row_start);
        self.row_start = 0;
    }
}

/// An in-memory sink for a [`CsvWriter`] whose complete lines can be taken out without giving up
/// the writer ([`CsvWriter::drain`]): the real-time logger formats into one and writes whole
/// lines to its file.
#[derive(Debug, Default)]
pub struct Spool(std::cell::RefCell<Vec<u8>>);

impl Spool {
    /// An empty spool of `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Self(std::cell::RefCell::new(Vec::with_capacity(capacity)))
    }
}

impl Write for Spool {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.get_mut().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl CsvWriter<Spool> {
    /// Bytes of complete lines formatted and not yet drained.
    pub fn pending_len(&mut self) -> usize {
        // Writing into memory cannot fail.
        let _ = self.write_buffer();
        self.get_ref().0.borrow().len()
    }

    /// Hand the complete lines formatted so far to `f`, then forget them.
    pub fn drain(&mut self, f: impl FnOnce(&[u8])) {
        let _ = self.write_buffer();
        let mut lines = self.get_ref().0.borrow_mut();
        f(&lines);
        lines.clear();
    }
}

/// A writer for the columns of `schema`, its header written.
pub fn for_schema<W: Write>(w: W, schema: &Schema) -> std::io::Result<CsvWriter<W>> {
    Ok(CsvWriter::new(w, schema.names(), Some(schema.sample_time()))?.with_digits(schema.digits()))
}

/// A CSV file read strictly, as `pandas.read_csv(path)` with no options reads it: one header
/// line of names, every row as wide as the header (the [`csv`] crate's reader, not this module's
/// writer).
#[derive(Debug, Clone, PartialEq)]
pub struct StrictCsv {
    /// The header.
    pub names: Vec<String>,
    /// The fields of every row.
    pub rows: Vec<Vec<String>>,
}

impl StrictCsv {
    /// Read `text`; an error says which row is not a CSV row of the header's width.
    pub fn parse(text: &[u8]) -> Result<Self, String> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .from_reader(text);
        let names = r
            .headers()
            .map_err(|e| format!("header: {e}"))?
            .iter()
            .map(String::from)
            .collect();
        let mut rows = Vec::new();
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| format!("row {}: {e}", i + 1))?;
            rows.push(rec.iter().map(String::from).collect());
        }
        Ok(Self { names, rows })
    }

    /// Index of the column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Every field as a number; an error names the first that is not one.
    pub fn numbers(&self) -> Result<Vec<Vec<f64>>, String> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                r.iter()
                    .zip(&self.names)
                    .map(|(f, n)| {
                        f.parse::<f64>()
                            .map_err(|_| format!("row {}, {n}: `{f}` is not a number", i + 1))
                    })
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time(ts: f64, k: u64) -> String {
        let mut out = Vec::new();
        DecimalTime::new(ts).unwrap().write(k as f64 * ts, &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn a_time_in_memory_is_the_number_its_decimal_reads_as() {
        for ts in [1e-3, 5e-4, 0.0009765625, 0.002, 1.0 / 3.0] {
            let f = DecimalTime::new(ts).unwrap();
            for k in [0u64, 1, 3, 9, 999, 1001, 12_345, 40_000, 2_000_000] {
                let t = k as f64 * ts;
                let read: f64 = time(ts, k).parse().unwrap();
                assert_eq!(f.value(t).to_bits(), read.to_bits(), "ts {ts}, k {k}");
            }
        }
        let f = DecimalTime::new(1e-3).unwrap();
        assert_eq!(f.value(9.0 * 1e-3), 0.009);
        // Not a multiple of T: as it is.
        assert_eq!(f.value(0.0015), 0.0015);
    }

    #[test]
    fn times_are_exact_decimals() {
        assert_eq!(time(1e-3, 9), "0.009");
        assert_eq!(9.0 * 1e-3, 0.009000000000000001);
        assert_eq!(time(1e-3, 0), "0");
        assert_eq!(time(1e-3, 1000), "1");
        assert_eq!(time(1e-3, 40_000), "40");
        assert_eq!(time(5e-4, 3), "0.0015");
        assert_eq!(time(0.01, 123_456), "1234.56");
        assert_eq!(time(1.0 / 1024.0, 3), "0.0029296875");
        assert_eq!(time(2.5, 3), "7.5");
        // Every index of a long test at two sample times reads back as the decimal k·T.
        for ts in [1e-3, 5e-4, 2e-4] {
            let f = DecimalTime::new(ts).unwrap();
            let digits = f.digits as i32;
            for k in (0..200_000u64).step_by(7) {
                let mut out = Vec::new();
                f.write_index(k, &mut out);
                let s = String::from_utf8(out).unwrap();
                let back: f64 = s.parse().unwrap();
                let want = k as f64 / 10f64.powi(digits) * (ts * 10f64.powi(digits)).round();
                assert!((back - want).abs() <= 1e-12 * want.max(1.0), "{s}");
                assert!(!s.ends_with('0') || !s.contains('.'), "{s}");
            }
        }
        // A time that is not a sample instant is written as it is.
        let mut out = Vec::new();
        DecimalTime::new(1e-3).unwrap().write(0.0015, &mut out);
        assert_eq!(out, b"0.0015");
        assert!(DecimalTime::new(0.0).is_none() && DecimalTime::new(f64::NAN).is_none());
    }

    #[test]
    fn short_appends_are_the_bytes_of_every_length() {
        let src: Vec<u8> = (0..40u8).map(|b| b'a' + b % 26).collect();
        for n in 0..=40 {
            for pre in [0usize, 1, 7, 30] {
                let mut buf = vec![b'#'; pre];
                put_short(&mut buf, &src[..n]);
                put_short(&mut buf, &src[..n / 2]);
                put_again(&mut buf, pre..pre + n);
                let mut want = vec![b'#'; pre];
                want.extend_from_slice(&src[..n]);
                want.extend_from_slice(&src[..n / 2]);
                want.extend_from_slice(&src[..n]);
                assert_eq!(buf, want, "n {n}, after {pre} bytes");
            }
        }
    }

    #[test]
    fn numbers_in_one_format() {
        let mut b = zmij::Buffer::new();
        assert_eq!(format_f64(&mut b, -0.0), "0");
        assert_eq!(format_f64(&mut b, 0.0), "0");
        assert_eq!(format_f64(&mut b, f64::NAN), "NaN");
        assert_eq!(format_f64(&mut b, f64::INFINITY), "inf");
        assert_eq!(format_f64(&mut b, f64::NEG_INFINITY), "-inf");
        for v in [0.1, -1.5e-7, 158.4e3, 1e300, f64::MIN_POSITIVE, 1.0 / 3.0] {
            let s = format_f64(&mut b, v).to_string();
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        for s in ["NaN", "inf", "-inf"] {
            assert!(s.parse::<f64>().is_ok());
        }
    }

    #[test]
    fn rows_text_and_integers() {
        let mut w =
            CsvWriter::new(Vec::new(), ["t_s", "x_m", "flags", "note"], Some(1e-3)).unwrap();
        w.value(3.0 * 1e-3, Kind::Time).unwrap();
        w.value(-0.0, Kind::Real).unwrap();
        w.value(5.0, Kind::Integer).unwrap();
        w.text("a, \"quoted\" reason").unwrap();
        w.end_row().unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "t_s,x_m,flags,note\n0.003,0,5,\"a, \"\"quoted\"\" reason\"\n"
        );
    }
}
