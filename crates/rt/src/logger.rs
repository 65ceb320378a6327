//! Logging off the real-time thread: the loop pushes one row of f64 per sample into a lock-free
//! single-producer single-consumer ring buffer ([`rtrb`]) and never waits; a logging thread pops
//! the rows, writes them as CSV and keeps the test's channels in a [`dss::engine::Record`] for the
//! evaluation at the end.
//!
//! The file is always a valid CSV in the format of every CSV dss writes ([`dss::table`]: one
//! header line, `pandas.read_csv` reads it with no options; the columns of a [`Schema`], so the
//! channels a test does not compute are absent): rows are formatted into a buffer of complete
//! lines ([`format_row`]), and only whole lines are written (every 100 ms, or when 256 kB have
//! gathered), so a crash leaves a file that ends at a line boundary. When the loop ends (its producer is dropped, even by a panic),
//! the logger drains the ring, writes the rest and `fsync`s the file. A full ring (the disk
//! stalled for longer than the ring holds) does not block the loop: the row is counted as an
//! overflow and lost — the summary says how many.

use std::fs::File;
use std::io::Write;
use std::time::{Duration, Instant};

use dss::engine::{Layout, Record, Schema};
use dss::table::{CsvWriter, Spool};

/// What to keep beside the CSV.
#[derive(Clone, Copy, Debug)]
pub struct Keep {
    /// The test's channel layout (the first values of every row are its channels).
    pub layout: Layout,
    /// Samples to reserve.
    pub capacity: usize,
    /// Index of the `phase` column: rows with phase 0 are kept.
    pub phase_column: usize,
}

/// What the logger did.
#[derive(Debug)]
pub struct LogOutcome {
    /// Rows written.
    pub rows: u64,
    /// Bytes written.
    pub bytes: u64,
    /// The kept channels of the test phase.
    pub record: Record,
    /// The first write error, if any (the logger keeps draining the ring after it).
    pub error: Option<String>,
}

/// Columns of a log file.
#[derive(Clone, Debug)]
pub struct Columns {
    /// What the file holds (names with units, kinds), each column taken from its place in the
    /// ring's row.
    pub schema: Schema,
    /// Values per row in the ring (the test's channels, then the extra ones).
    pub row_width: usize,
}

impl Columns {
    /// Number of values per row in the ring.
    pub fn width(&self) -> usize {
        self.row_width
    }
}

/// The buffer of whole CSV lines the logger writes from.
pub type LineBuffer = CsvWriter<Spool>;

/// A line buffer for `columns`, holding the header line.
pub fn line_buffer(columns: &Columns) -> std::io::Result<LineBuffer> {
    dss::table::for_schema(Spool::with_capacity(1 << 19), &columns.schema)
}

/// Format one row of the ring (`columns.width()` values) as a CSV line into `out`.
pub fn format_row(out: &mut LineBuffer, row: &[f64], columns: &Columns) -> std::io::Result<()> {
    out.schema_row(&columns.schema, row)
}

/// Run the logger until the producer is gone and the ring is empty. Call it on its own thread.
pub fn run(
    mut consumer: rtrb::Consumer<f64>,
    columns: &Columns,
    mut file: File,
    keep: Keep,
) -> LogOutcome {
    let width = columns.width();
    let mut record = Record::for_test(keep.layout, keep.capacity);
    let record_width = record.width();
    let mut row = vec![0.0; width];
    let mut rows = 0u64;
    let mut bytes = 0u64;
    let mut error: Option<String> = None;
    // Formatting into memory cannot fail.
    let mut out = line_buffer(columns).ok();
    let mut last_write = Instant::now();
    let mut write = |out: &mut Option<LineBuffer>, error: &mut Option<String>| {
        let Some(out) = out else { return };
        out.drain(|lines| {
            if lines.is_empty() || error.is_some() {
                return;
            }
            match file.write_all(lines) {
                Ok(()) => bytes += lines.len() as u64,
                Err(e) => *error = Some(format!("writing the log: {e}")),
            }
        });
    };
    loop {
        let available = consumer.slots() / width;
        if available == 0 {
            if consumer.is_abandoned() {
                if consumer.slots() / width == 0 {
                    break;
                }
                continue;
            }
            if last_write.elapsed() >= Duration::from_millis(100) {
                write(&mut out, &mut error);
                last_write = Instant::now();
            }
            std::thread::sleep(Duration::from_millis(2));
            continue;
        }
        let Ok(chunk) = consumer.read_chunk(available * width) else {
            continue;
        };
        let (a, b) = chunk.as_slices();
        let mut it = a.iter().chain(b.iter()).copied();
        for _ in 0..available {
            for v in row.iter_mut() {
                *v = it.next().unwrap_or(f64::NAN);
            }
            if let Some(out) = &mut out {
                let _ = format_row(out, &row, columns);
            }
            rows += 1;
            if row[keep.phase_column] == 0.0 {
                record.push_row(&row[..record_width]);
            }
        }
        chunk.commit_all();
        let gathered = out.as_mut().map_or(0, LineBuffer::pending_len);
        if gathered >= 1 << 18 || last_write.elapsed() >= Duration::from_millis(100) {
            write(&mut out, &mut error);
            last_write = Instant::now();
        }
    }
    write(&mut out, &mut error);
    if let Err(e) = file.flush().and_then(|_| file.sync_all()) {
        error.get_or_insert(format!("syncing the log: {e}"));
    }
    LogOutcome {
        rows,
        bytes,
        record,
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dss::engine::schema::Kind;

    #[test]
    fn every_row_pushed_is_written_and_the_test_phase_kept() {
        let layout = Layout {
            dofs: 1,
            storeys: 1,
        };
        let test_width = Record::for_test(layout, 0).width();
        // The LSC channels (no σ, no truth), then two extra columns.
        let mut schema = Schema::for_test(
            layout,
            dss::engine::Computed {
                sigma: false,
                truth: false,
            },
            1e-3,
        );
        schema.push("phase", Kind::Integer, test_width);
        schema.push("count", Kind::Integer, test_width + 1);
        let columns = Columns {
            schema,
            row_width: test_width + 2,
        };
        let width = columns.width();
        let (mut p, c) = rtrb::RingBuffer::new(7 * width); // small: wraps around many times
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.csv");
        let file = File::create(&path).unwrap();
        let keep = Keep {
            layout,
            capacity: 100,
            phase_column: test_width,
        };
        let cols = columns.clone();
        let h = std::thread::spawn(move || run(c, &cols, file, keep));
        for k in 0..1000 {
            let mut row = vec![k as f64 * 1e-3; width];
            row[test_width] = if k < 900 { 0.0 } else { 1.0 };
            row[test_width + 1] = k as f64;
            loop {
                match p.write_chunk_uninit(width) {
                    Ok(ch) => {
                        ch.fill_from_iter(row.iter().copied());
                        break;
                    }
                    Err(_) => std::thread::yield_now(),
                }
            }
        }
        drop(p);
        let out = h.join().unwrap();
        assert_eq!(out.rows, 1000);
        assert!(out.error.is_none());
        assert_eq!(out.record.len(), 900);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1001);
        assert!(text.ends_with('\n'));
        assert!(lines[0].starts_with("t_s,"));
        assert!(!lines[0].contains("sigma") && !lines[0].contains("_true"));
        assert!(lines[1000].starts_with("0.999,"), "{}", lines[1000]);
        assert!(lines[1000].ends_with(",0.999,1,999"), "{}", lines[1000]);
        for l in &lines {
            assert_eq!(l.split(',').count(), columns.schema.len());
        }
    }
}
