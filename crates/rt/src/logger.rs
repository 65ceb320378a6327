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
//!
//! **A write that fails** (disk full, I/O error) is not retried: the logger raises the lock-free
//! flag it was given (the loop polls it once per sample and stops the test the controlled way),
//! cuts the file back to the last complete row it had written ([`LogSink::finish`]: a failed
//! write may have left part of a buffer behind), and goes on draining the ring, so that the loop
//! never blocks and the test's channels are still kept in memory for the summary.
//!
//! **The space** of the whole log is reserved before the test where the filesystem can
//! ([`LogFile::create`]: `fallocate` with `FALLOC_FL_KEEP_SIZE`, which allocates the blocks
//! without changing the file's length); the reserve beyond the last row is given back at the end.
//! [`row_bytes_bound`] bounds a row's size for that estimate.
use std::fs::File;
use std::io::{self, Seek, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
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

/// Where the log goes: written in whole rows, cut back to a length on failure.
pub trait LogSink: Write + Send {
    /// End the log at `len` bytes (the end of the last complete row written), give back any
    /// space reserved beyond it, and make it durable (`fsync`).
    ///
    /// # Errors
    /// The system call that failed.
    fn finish(&mut self, len: u64) -> io::Result<()>;
}

/// Whether the log's space could be reserved before the test.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Reservation {
    /// `fallocate` reserved this many bytes.
    Reserved(u64),
    /// Nothing was asked (`realtime.preallocate = false`).
    NotAsked,
    /// The filesystem cannot (e.g. `EOPNOTSUPP`): only the free space was checked.
    Unsupported(String),
}

/// The log file: a [`File`] with its reserved space.
#[derive(Debug)]
pub struct LogFile {
    file: File,
    reserved: u64,
}

impl LogFile {
    /// Create (truncate) `path` and, if `reserve > 0`, reserve that many bytes for it without
    /// changing its length (`fallocate(FALLOC_FL_KEEP_SIZE)`).
    ///
    /// # Errors
    /// Creating the file, or the reservation when the filesystem supports it but refuses it
    /// (`ENOSPC`: not enough room for the whole log; `EDQUOT`; an I/O error).
    pub fn create(path: &Path, reserve: u64) -> io::Result<(LogFile, Reservation)> {
        let file = File::create(path)?;
        if reserve == 0 {
            return Ok((LogFile { file, reserved: 0 }, Reservation::NotAsked));
        }
        let len = libc::off_t::try_from(reserve).unwrap_or(libc::off_t::MAX);
        // SAFETY: a valid open file descriptor; offsets within off_t.
        let rc = unsafe {
            use std::os::fd::AsRawFd;
            libc::fallocate(file.as_raw_fd(), libc::FALLOC_FL_KEEP_SIZE, 0, len)
        };
        if rc == 0 {
            return Ok((
                LogFile {
                    file,
                    reserved: reserve,
                },
                Reservation::Reserved(reserve),
            ));
        }
        let e = io::Error::last_os_error();
        match e.raw_os_error() {
            Some(libc::EOPNOTSUPP) | Some(libc::ENOSYS) => Ok((
                LogFile { file, reserved: 0 },
                Reservation::Unsupported(e.to_string()),
            )),
            _ => Err(e),
        }
    }
}

impl Write for LogFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl LogSink for LogFile {
    fn finish(&mut self, len: u64) -> io::Result<()> {
        self.file.set_len(len)?;
        self.file.seek(io::SeekFrom::Start(len))?;
        if self.reserved > len {
            // Blocks allocated beyond the end stay allocated after a truncation on some
            // filesystems (tmpfs): punch them out. Failure only wastes the space.
            let (off, n) = (
                libc::off_t::try_from(len).unwrap_or(libc::off_t::MAX),
                libc::off_t::try_from(self.reserved - len).unwrap_or(libc::off_t::MAX),
            );
            // SAFETY: a valid open file descriptor; offsets within off_t.
            unsafe {
                use std::os::fd::AsRawFd;
                libc::fallocate(
                    self.file.as_raw_fd(),
                    libc::FALLOC_FL_PUNCH_HOLE | libc::FALLOC_FL_KEEP_SIZE,
                    off,
                    n,
                );
            }
            self.reserved = 0;
        }
        self.file.sync_all()
    }
}

/// An upper bound of the bytes of one row of `columns` as the logger writes it, integers up
/// to `max_int` in magnitude: the widest of a few worst-case values (long mantissas, three-digit
/// exponents, negative signs), formatted by the same function ([`format_row`]).
pub fn row_bytes_bound(columns: &Columns, max_int: u64) -> u64 {
    let floats = [
        -1.234_567_890_123_456_7e-300,
        -f64::MAX,
        -f64::MIN_POSITIVE,
        -0.123_456_789_012_345_67,
        f64::NAN,
        f64::NEG_INFINITY,
    ];
    let int = -(max_int.min(i64::MAX as u64) as f64);
    let integer: Vec<bool> = (0..columns.width())
        .map(|i| {
            columns
                .schema
                .columns()
                .iter()
                .any(|c| c.source == i && c.kind == dss::engine::schema::Kind::Integer)
        })
        .collect();
    let Ok(mut buf) = line_buffer(columns) else {
        return 0;
    };
    buf.drain(|_| {});
    let mut widest = 0;
    for f in floats {
        let row: Vec<f64> = integer.iter().map(|&i| if i { int } else { f }).collect();
        if format_row(&mut buf, &row, columns).is_ok() {
            widest = widest.max(buf.pending_len());
        }
        buf.drain(|_| {});
    }
    // A time column at the worst is as wide as the widest real.
    widest as u64
}

/// Watches every row of a real-time test as the logging thread receives it, off the loop's
/// thread: the test's channels, then `phase` (0 test, 1 controlled stop), the loop's timing, the
/// link's counters and `interlock` (its number, 0 none) — the columns of [`Columns`]. Called
/// once per row, in order, after the row is formatted; it must not block for long (the ring
/// fills behind it), and it cannot slow the loop itself.
pub trait RowObserver: Send {
    /// One row (`columns.width()` values).
    fn row(&mut self, row: &[f64], columns: &Columns);
}

/// Observes nothing.
impl RowObserver for () {
    fn row(&mut self, _: &[f64], _: &Columns) {}
}

/// Run the logger until the producer is gone and the ring is empty. Call it on its own thread.
///
/// On the first failed write `failed` is set (and stays set) and nothing more is written; the
/// file is cut back to its last complete row.
pub fn run<W: LogSink>(
    consumer: rtrb::Consumer<f64>,
    columns: &Columns,
    file: W,
    keep: Keep,
    failed: &AtomicBool,
) -> LogOutcome {
    run_observed(consumer, columns, file, keep, failed, &mut ())
}

/// [`run`], with every row also shown to `observer`.
pub fn run_observed<W: LogSink>(
    mut consumer: rtrb::Consumer<f64>,
    columns: &Columns,
    mut file: W,
    keep: Keep,
    failed: &AtomicBool,
    observer: &mut dyn RowObserver,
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
            // Written piece by piece, so that a short write before the failure keeps the
            // complete rows it carried (the file is cut back to the last of them).
            let mut written = 0;
            let result = loop {
                if written == lines.len() {
                    break Ok(());
                }
                match file.write(&lines[written..]) {
                    Ok(0) => break Err(io::Error::from(io::ErrorKind::WriteZero)),
                    Ok(n) => written += n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                    Err(e) => break Err(e),
                }
            };
            match result {
                Ok(()) => bytes += lines.len() as u64,
                Err(e) => {
                    let whole = lines[..written]
                        .iter()
                        .rposition(|&b| b == b'\n')
                        .map_or(0, |i| i + 1);
                    bytes += whole as u64;
                    failed.store(true, Ordering::Release);
                    // Cut back now: a write that failed half-way may have left part of a row.
                    let cut = match file.finish(bytes) {
                        Ok(()) => "the file was cut back to its last complete row".to_string(),
                        Err(e2) => format!(
                            "cutting the file back to its last complete row failed too: {e2}"
                        ),
                    };
                    *error = Some(format!(
                        "writing the log failed after {bytes} bytes: {e}; {cut}"
                    ));
                }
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
            observer.row(&row, columns);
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
    if let Err(e) = file.flush().and_then(|_| file.finish(bytes)) {
        failed.store(true, Ordering::Release);
        error.get_or_insert(format!("ending the log at {bytes} bytes: {e}"));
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
    use std::sync::{Arc, Mutex};

    use super::*;
    use dss::engine::schema::Kind;

    fn columns() -> (Columns, usize) {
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
        (
            Columns {
                schema,
                row_width: test_width + 2,
            },
            test_width,
        )
    }

    /// Push 1000 rows (900 of the test phase) through a small ring into `sink` on a logging
    /// thread; returns the outcome and whether the failure flag was raised.
    fn log_1000<W: LogSink + 'static>(sink: W) -> (LogOutcome, bool) {
        log_1000_observed(sink, ())
    }

    /// [`log_1000`], with every row shown to `observer`.
    fn log_1000_observed<W: LogSink + 'static, O: RowObserver + 'static>(
        sink: W,
        mut observer: O,
    ) -> (LogOutcome, bool) {
        let (columns, test_width) = columns();
        let width = columns.width();
        let (mut p, c) = rtrb::RingBuffer::new(7 * width); // small: wraps around many times
        let keep = Keep {
            layout: Layout {
                dofs: 1,
                storeys: 1,
            },
            capacity: 100,
            phase_column: test_width,
        };
        let failed = Arc::new(AtomicBool::new(false));
        let f = failed.clone();
        let h =
            std::thread::spawn(move || run_observed(c, &columns, sink, keep, &f, &mut observer));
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
            if k % 50 == 0 {
                // Let the logger write in several pieces.
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        drop(p);
        (h.join().unwrap(), failed.load(Ordering::Acquire))
    }

    #[test]
    fn the_console_is_fed_from_the_logging_thread() {
        use std::io::{Read, Write};
        let stop = Arc::new(AtomicBool::new(false));
        let console = crate::console::Console::start(
            "127.0.0.1:0".parse().unwrap(),
            false,
            stop.clone(),
            1e-3,
            "logger test",
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (file, _) = LogFile::create(&dir.path().join("log.csv"), 0).unwrap();
        let (out, _) = log_1000_observed(file, crate::console::TapObserver::new(console.tap()));
        assert_eq!(out.rows, 1000);
        // The frames gather the rows within about 50 ms.
        let mut status = serde_json::Value::Null;
        for _ in 0..40 {
            std::thread::sleep(Duration::from_millis(50));
            let a = console.addr();
            let mut c = std::net::TcpStream::connect(a).unwrap();
            write!(c, "GET /status HTTP/1.1\r\nHost: {a}\r\n\r\n").unwrap();
            let mut text = String::new();
            let _ = c.read_to_string(&mut text);
            let body = text.split_once("\r\n\r\n").map_or("", |x| x.1);
            status = serde_json::from_str(body).unwrap_or_default();
            if status["phase"] == "controlled stop" {
                break;
            }
        }
        // 900 rows of the test phase, then 100 of the stop: the console saw both.
        assert_eq!(status["phase"], "controlled stop", "{status}");
        assert!(!stop.load(Ordering::SeqCst));
    }

    #[test]
    fn every_row_pushed_is_written_and_the_test_phase_kept() {
        let (columns, _) = columns();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.csv");
        let (file, reservation) = LogFile::create(&path, 1 << 20).unwrap();
        let (out, failed) = log_1000(file);
        assert_eq!(out.rows, 1000);
        assert!(out.error.is_none() && !failed);
        assert_eq!(out.record.len(), 900);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(out.bytes, text.len() as u64);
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
        // The bound holds for every row, and the reserve beyond the end was given back.
        let bound = row_bytes_bound(&columns, 1000);
        // (a line and its newline)
        assert!(lines.iter().skip(1).all(|l| (l.len() as u64) < bound));
        if let Reservation::Reserved(n) = reservation {
            use std::os::unix::fs::MetadataExt;
            let allocated = std::fs::metadata(&path).unwrap().blocks() * 512;
            assert!(
                allocated < n,
                "{allocated} bytes still allocated of the {n} reserved"
            );
        }
    }

    /// A sink that takes `room` bytes and then fails like a full disk, after writing what fits
    /// of the failing buffer (a short write).
    struct FullDisk {
        data: Arc<Mutex<Vec<u8>>>,
        room: usize,
        finished_at: Arc<Mutex<Vec<u64>>>,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            let mut d = self.data.lock().unwrap();
            let n = buf.len().min(self.room - d.len());
            if n == 0 {
                return Err(io::Error::from_raw_os_error(libc::ENOSPC));
            }
            d.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl LogSink for FullDisk {
        fn finish(&mut self, len: u64) -> io::Result<()> {
            self.data.lock().unwrap().truncate(len as usize);
            self.finished_at.lock().unwrap().push(len);
            Ok(())
        }
    }

    #[test]
    fn a_full_disk_raises_the_flag_and_leaves_whole_rows_only() {
        let (columns, _) = columns();
        let data = Arc::new(Mutex::new(Vec::new()));
        let finished_at = Arc::new(Mutex::new(Vec::new()));
        let room = 40_000; // about a third of the log
        let sink = FullDisk {
            data: data.clone(),
            room,
            finished_at: finished_at.clone(),
        };
        let (out, failed) = log_1000(sink);
        assert!(failed, "the loop is told");
        let err = out.error.as_deref().expect("the error is reported");
        assert!(
            err.contains("No space left") && err.contains("cut back"),
            "{err}"
        );
        // Every row was still drained, and the test phase kept for the summary.
        assert_eq!(out.rows, 1000);
        assert_eq!(out.record.len(), 900);
        let text = String::from_utf8(data.lock().unwrap().clone()).unwrap();
        assert_eq!(out.bytes, text.len() as u64);
        assert!(
            text.len() < room,
            "something was cut ({} bytes)",
            text.len()
        );
        assert!(text.ends_with('\n'), "no partial line at the end");
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 10, "the rows before the failure are kept");
        assert!(lines[0].starts_with("t_s,"));
        for (i, l) in lines.iter().enumerate() {
            assert_eq!(
                l.split(',').count(),
                columns.schema.len(),
                "line {i} is complete: {l}"
            );
        }
        // The rows kept are the first ones, in order.
        let counts: Vec<i64> = lines[1..]
            .iter()
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(counts.iter().enumerate().all(|(i, &c)| c == i as i64));
        // Cut back at once, and at the end to the same length.
        let f = finished_at.lock().unwrap();
        assert!(f.len() >= 2 && f.iter().all(|&l| l == out.bytes), "{f:?}");
    }
}
