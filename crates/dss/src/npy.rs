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

/// Write a `.npy` file of `rows` records named `names`: `row(k, buf)` fills record k's values.
pub fn write<W: Write, S: AsRef<str>>(
    mut w: W,
    names: impl IntoIterator<Item = S> + Clone,
    rows: usize,
    row: &mut dyn FnMut(usize, &mut [f64]),
) -> std::io::Result<W> {
    let width = names.clone().into_iter().count();
    w.write_all(&header(names, rows))?;
    let mut values = vec![0.0; width];
    let mut bytes = Vec::with_capacity(8 * width);
    for k in 0..rows {
        row(k, &mut values);
        bytes.clear();
        for v in &values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&bytes)?;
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
        let data = write(Vec::new(), ["a", "b"], 2, &mut |k, v| {
            v[0] = k as f64;
            v[1] = -0.5;
        })
        .unwrap();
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
}
