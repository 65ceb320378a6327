//! The binary form of a time series: a NumPy `.npy` file (format version 1.0, or 2.0 when the
//! header does not fit in 64 KiB), one record per sample with one little-endian `f64` field per
//! column, named as the CSV's columns. `numpy.load(path)` returns a structured array
//! (`a["x_n_m"]`), and `pandas.DataFrame(numpy.load(path))` the same table as
//! `pandas.read_csv` of the CSV. Times and integer channels are stored as `f64` too (exactly: a
//! time is `k·T` as the engine computed it).
//!
//! # Reference
//! NumPy, *The .npy format* (`numpy.lib.format`), <https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html>.

use std::io::Write;

/// The magic string that starts every `.npy` file.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// The header of a structured array of `rows` records with one `<f8` field per name: magic,
/// version, header length, and the dictionary padded with spaces and ended by a newline so that
/// the data start at a multiple of 64 bytes.
pub fn header<S: AsRef<str>>(names: impl IntoIterator<Item = S>, rows: usize) -> Vec<u8> {
    let mut descr = String::from("[");
    for n in names {
        // Python string literal: the names are ASCII identifiers with units; escape anyway.
        let n = n.as_ref().replace('\\', "\\\\").replace('\'', "\\'");
        descr.push_str(&format!("('{n}', '<f8'), "));
    }
    descr.push(']');
    let dict = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': ({rows},), }}");
    // Version 1.0 has a 2-byte header length (preamble 10 bytes), 2.0 a 4-byte one (12 bytes).
    let padded = |preamble: usize| (preamble + dict.len() + 1).div_ceil(64) * 64;
    let (version, preamble) = if padded(10) - 10 <= usize::from(u16::MAX) {
        (1u8, 10)
    } else {
        (2u8, 12)
    };
    let total = padded(preamble);
    let len = total - preamble;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    out.push(version);
    out.push(0);
    if version == 1 {
        out.extend_from_slice(&(len as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(len as u32).to_le_bytes());
    }
    out.extend_from_slice(dict.as_bytes());
    out.resize(total - 1, b' ');
    out.push(b'\n');
    out
}

/// Samples gathered per write: 4096 records of a 20-column table are 640 KiB, written with one
/// call, into one buffer reused for the whole file (no per-record call, no page faults of a
/// buffer as large as the file).
const CHUNK_ROWS: usize = 4096;

/// Samples gathered column by column at a time within a chunk: 128 records of a 20-column table
/// are 20 KiB, which stay in the first-level cache while every column is put into them (a whole
/// chunk, gathered column by column, went through the caches once per column).
const BLOCK_ROWS: usize = 128;

/// Write a `.npy` file of `rows` records named `names`, record k's field j being `columns[j][k]`
/// (NaN where a column is shorter than `rows`). The records are gathered from the columns in
/// chunks into one reused buffer and handed to `w` with one `write_all` per chunk, so `w` needs
/// no buffering of its own (a `File` is fine).
///
/// # Panics
/// If `columns` is not as long as `names` (a programming error).
pub fn write_columns<W: Write, S: AsRef<str>>(
    mut w: W,
    names: impl IntoIterator<Item = S>,
    columns: &[&[f64]],
    rows: usize,
) -> std::io::Result<W> {
    let names: Vec<S> = names.into_iter().collect();
    assert_eq!(names.len(), columns.len(), "one column per name");
    w.write_all(&header(&names, rows))?;
    let record = 8 * columns.len();
    if record == 0 {
        w.flush()?;
        return Ok(w);
    }
    // Zeroed once: every chunk overwrites all of its bytes.
    let mut bytes = vec![0u8; record * CHUNK_ROWS.min(rows)];
    let mut start = 0;
    while start < rows {
        let end = (start + CHUNK_ROWS).min(rows);
        let chunk = &mut bytes[..record * (end - start)];
        for (b, block) in chunk.chunks_mut(record * BLOCK_ROWS).enumerate() {
            let first = start + b * BLOCK_ROWS;
            // Column by column into the block's records: each column is read sequentially.
            for (j, col) in columns.iter().enumerate() {
                let values = col.get(first..).unwrap_or(&[]);
                let mut records = block.chunks_exact_mut(record);
                // The values first: `zip` stops at their end without taking a record.
                for (&v, rec) in values.iter().zip(records.by_ref()) {
                    rec[8 * j..8 * j + 8].copy_from_slice(&v.to_le_bytes());
                }
                for rec in records {
                    rec[8 * j..8 * j + 8].copy_from_slice(&f64::NAN.to_le_bytes());
                }
            }
        }
        w.write_all(chunk)?;
        start = end;
    }
    w.flush()?;
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_follows_the_format_spec() {
        let h = header(["t_s", "x_n_m"], 3);
        assert_eq!(&h[..6], MAGIC);
        assert_eq!((h[6], h[7]), (1, 0), "version 1.0");
        let len = u16::from_le_bytes([h[8], h[9]]) as usize;
        assert_eq!(10 + len, h.len());
        assert_eq!(h.len() % 64, 0, "data aligned to 64 bytes");
        assert_eq!(*h.last().unwrap(), b'\n');
        let dict = std::str::from_utf8(&h[10..]).unwrap().trim_end();
        assert_eq!(
            dict,
            "{'descr': [('t_s', '<f8'), ('x_n_m', '<f8'), ], 'fortran_order': False, 'shape': (3,), }"
        );
        let data = write_columns(Vec::new(), ["a", "b"], &[&[0.0, 1.0], &[-0.5, -0.5]], 2).unwrap();
        let body = &data[header(["a", "b"], 2).len()..];
        assert_eq!(body.len(), 2 * 2 * 8);
        assert_eq!(f64::from_le_bytes(body[16..24].try_into().unwrap()), 1.0);
        assert_eq!(f64::from_le_bytes(body[24..32].try_into().unwrap()), -0.5);
        // A header beyond 64 KiB is version 2.0 with a 4-byte length.
        let many: Vec<String> = (0..5000).map(|i| format!("channel_{i}_m")).collect();
        let h = header(&many, 1);
        assert_eq!((h[6], h[7]), (2, 0));
        let len = u32::from_le_bytes([h[8], h[9], h[10], h[11]]) as usize;
        assert_eq!(12 + len, h.len());
        assert_eq!(h.len() % 64, 0);
    }

    #[test]
    fn records_span_chunks_and_short_columns_end_in_nan() {
        // More rows than one chunk, with a column that ends early: every record's fields are
        // the columns' values at that index, in the order of the names.
        let rows = 2 * CHUNK_ROWS + 7;
        let a: Vec<f64> = (0..rows).map(|k| k as f64).collect();
        let b: Vec<f64> = (0..rows).map(|k| -(k as f64) * 0.5).collect();
        let c: Vec<f64> = (0..CHUNK_ROWS + 3).map(|k| 1e-3 * k as f64).collect();
        // One that ends with a block of records, and one within the first block.
        let d: Vec<f64> = (0..2 * BLOCK_ROWS).map(|k| k as f64 + 0.25).collect();
        let e = [7.0; 5];
        let cols: [&[f64]; 5] = [&a, &b, &c, &d, &e];
        let names = ["a", "b", "c", "d", "e"];
        let data = write_columns(Vec::new(), names, &cols, rows).unwrap();
        let body = &data[header(names, rows).len()..];
        assert_eq!(body.len(), rows * 5 * 8);
        let at = |k: usize, j: usize| {
            let i = 8 * (5 * k + j);
            f64::from_le_bytes(body[i..i + 8].try_into().unwrap())
        };
        // Every field of every record, against the columns.
        for k in 0..rows {
            for (j, col) in cols.iter().enumerate() {
                let want = col.get(k).copied().unwrap_or(f64::NAN);
                assert_eq!(at(k, j).to_bits(), want.to_bits(), "record {k}, field {j}");
            }
        }
        for k in [0, 1, CHUNK_ROWS - 1, CHUNK_ROWS, CHUNK_ROWS + 2, rows - 1] {
            assert_eq!(at(k, 0), k as f64, "a[{k}]");
            assert_eq!(at(k, 1), -(k as f64) * 0.5, "b[{k}]");
        }
        assert_eq!(at(CHUNK_ROWS + 2, 2), 1e-3 * (CHUNK_ROWS + 2) as f64);
        assert!(at(CHUNK_ROWS + 3, 2).is_nan() && at(rows - 1, 2).is_nan());
    }
}
