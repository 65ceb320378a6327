//! How a matrix is written in a description: [`MatrixInput`] (rows, a diagonal, or triplets),
//! and its checked symmetric form [`SymSparse`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::banded::SymBanded;
use crate::error::StructureError;

/// A square matrix as written in a description.
///
/// * `[[m11, m12], [m21, m22]]`: the full matrix, row by row;
/// * `[m1, m2, m3]`: a diagonal matrix (lumped masses);
/// * `{ size = 3, entries = [[0, 0, 2.0], [1, 0, -1.0], ...] }`: the nonzero entries
///   `[row, column, value]` (0-based) of a `size × size` symmetric matrix; an off-diagonal entry
///   given once stands for both `(i, j)` and `(j, i)` (symmetric storage, as Matrix Market's
///   `symmetric` files), given twice both values must agree; repeated entries are summed.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum MatrixInput {
    /// The full matrix, row by row.
    Rows(Vec<Vec<f64>>),
    /// A diagonal matrix.
    Diagonal(Vec<f64>),
    /// Nonzero entries `(row, column, value)`, 0-based.
    Triplets {
        /// Number of rows (= columns).
        size: usize,
        /// `[row, column, value]` entries.
        entries: Vec<(usize, usize, f64)>,
    },
    /// A matrix file.
    File {
        /// The file (`.mtx`, `.npy`, `.npz`, `.mat`).
        file: PathBuf,
        /// The array's name in a `.npz` or `.mat` file (needed when it holds several).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
}

/// A checked symmetric matrix: its lower-triangle nonzeros `(row ≥ column)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SymSparse {
    /// Dimension.
    pub n: usize,
    /// `(row, column) → value`, `row ≥ column`.
    pub lower: BTreeMap<(usize, usize), f64>,
}

/// Relative tolerance of the symmetry check (to the largest entry).
const SYMMETRY_TOL: f64 = 1e-9;

impl SymSparse {
    /// The `n × n` zero matrix.
    pub fn zeros(n: usize) -> Self {
        SymSparse {
            n,
            lower: BTreeMap::new(),
        }
    }

    /// Add `v` at `(i, j)` (and `(j, i)`).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let key = if i >= j { (i, j) } else { (j, i) };
        *self.lower.entry(key).or_insert(0.0) += v;
    }

    /// Half-bandwidth of the nonzeros.
    pub fn bandwidth(&self) -> usize {
        self.lower
            .iter()
            .filter(|(_, v)| **v != 0.0)
            .map(|((r, c), _)| r - c)
            .max()
            .unwrap_or(0)
    }

    /// Banded copy with half-bandwidth at least `w`.
    pub fn to_banded(&self, w: usize) -> SymBanded {
        let mut b = SymBanded::zeros(self.n, w.max(self.bandwidth()));
        for (&(r, c), &v) in &self.lower {
            if v != 0.0 {
                b.add(r, c, v);
            }
        }
        b
    }

    /// Dense copy.
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let mut m = nalgebra::DMatrix::zeros(self.n, self.n);
        for (&(r, c), &v) in &self.lower {
            m[(r, c)] = v;
            m[(c, r)] = v;
        }
        m
    }

    /// The triplet form of this matrix (lower triangle).
    pub fn to_input(&self) -> MatrixInput {
        MatrixInput::Triplets {
            size: self.n,
            entries: self
                .lower
                .iter()
                .filter(|(_, v)| **v != 0.0)
                .map(|(&(r, c), &v)| (r, c, v))
                .collect(),
        }
    }

    /// Diagonal entries.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| self.lower.get(&(j, j)).copied().unwrap_or(0.0))
            .collect()
    }
}

impl MatrixInput {
    /// Number of rows as written.
    pub fn size(&self) -> usize {
        match self {
            MatrixInput::Rows(r) => r.len(),
            MatrixInput::Diagonal(d) => d.len(),
            MatrixInput::Triplets { size, .. } => *size,
            MatrixInput::File { .. } => self.to_sym("").map_or(0, |s| s.n),
        }
    }

    /// Read a [`MatrixInput::File`] (relative to `base`) into triplets; other forms are kept.
    pub fn resolve_file(&mut self, base: &Path, key: &str) -> Result<(), StructureError> {
        if let MatrixInput::File { file, name } = self {
            let path = crate::matrices::files::resolve(base, file);
            let m = crate::matrices::files::read_matrix(&path, name.as_deref(), key)?;
            *self = m.to_input();
        }
        Ok(())
    }

    /// Check (finite, square, symmetric) and convert; errors name `key`.
    pub fn to_sym(&self, key: &str) -> Result<SymSparse, StructureError> {
        let bad = |what: String| StructureError::invalid(key, what);
        let finite = |v: f64, at: String| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(bad(format!("entry {at} is not finite ({v})")))
            }
        };
        match self {
            MatrixInput::Diagonal(d) => {
                let mut s = SymSparse::zeros(d.len());
                for (j, &v) in d.iter().enumerate() {
                    finite(v, format!("[{j}]"))?;
                    s.add(j, j, v);
                }
                Ok(s)
            }
            MatrixInput::Rows(rows) => {
                let n = rows.len();
                let mut amax: f64 = 0.0;
                for (i, r) in rows.iter().enumerate() {
                    if r.len() != n {
                        return Err(bad(format!(
                            "must be square: {n} rows, but row {i} has {} entries",
                            r.len()
                        )));
                    }
                    for (j, &v) in r.iter().enumerate() {
                        finite(v, format!("[{i}][{j}]"))?;
                        amax = amax.max(v.abs());
                    }
                }
                let mut s = SymSparse::zeros(n);
                for i in 0..n {
                    for j in 0..=i {
                        let (a, b) = (rows[i][j], rows[j][i]);
                        if (a - b).abs() > SYMMETRY_TOL * amax {
                            return Err(bad(format!(
                                "must be symmetric: entry [{i}][{j}] = {a} but [{j}][{i}] = {b}"
                            )));
                        }
                        let v = 0.5 * (a + b);
                        if v != 0.0 {
                            s.add(i, j, v);
                        }
                    }
                }
                Ok(s)
            }
            MatrixInput::Triplets { size, entries } => {
                triplets_to_sym(*size, entries.iter().copied(), key)
            }
            MatrixInput::File { file, name } => {
                crate::matrices::files::read_matrix(file, name.as_deref(), key)
            }
        }
    }
}

/// Symmetric matrix from `(row, column, value)` entries (see [`MatrixInput::Triplets`]).
pub(crate) fn triplets_to_sym(
    n: usize,
    entries: impl IntoIterator<Item = (usize, usize, f64)>,
    key: &str,
) -> Result<SymSparse, StructureError> {
    let bad = |what: String| StructureError::invalid(key, what);
    let mut full: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut amax: f64 = 0.0;
    for (q, (i, j, v)) in entries.into_iter().enumerate() {
        if i >= n || j >= n {
            return Err(bad(format!(
                "entry {q} at ({i}, {j}) is outside the {n}x{n} matrix"
            )));
        }
        if !v.is_finite() {
            return Err(bad(format!("entry {q} at ({i}, {j}) is not finite ({v})")));
        }
        *full.entry((i, j)).or_insert(0.0) += v;
        amax = amax.max(v.abs());
    }
    let mut s = SymSparse::zeros(n);
    for (&(i, j), &v) in &full {
        if i == j {
            s.add(i, i, v);
        } else if i > j {
            match full.get(&(j, i)) {
                Some(&u) => {
                    if (u - v).abs() > SYMMETRY_TOL * amax {
                        return Err(bad(format!(
                            "must be symmetric: entry ({i}, {j}) = {v} but ({j}, {i}) = {u}"
                        )));
                    }
                    s.add(i, j, 0.5 * (u + v));
                }
                None => s.add(i, j, v),
            }
        } else if !full.contains_key(&(j, i)) {
            s.add(i, j, v);
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_must_be_square_and_symmetric() {
        let e = MatrixInput::Rows(vec![vec![1.0, 2.0], vec![3.0]])
            .to_sym("stiffness")
            .unwrap_err();
        assert!(
            e.to_string().starts_with("stiffness: must be square"),
            "{e}"
        );
        let e = MatrixInput::Rows(vec![vec![1.0, 2.0], vec![2.5, 1.0]])
            .to_sym("stiffness")
            .unwrap_err();
        assert!(e.to_string().contains("must be symmetric"), "{e}");
    }

    #[test]
    fn triplets_mirror_once_given_entries() {
        let t = MatrixInput::Triplets {
            size: 3,
            entries: vec![
                (0, 0, 2.0),
                (1, 0, -1.0),
                (1, 1, 2.0),
                (2, 1, -1.0),
                (1, 2, -1.0),
            ],
        };
        let d = t.to_sym("k").unwrap().to_dense();
        assert_eq!(d[(0, 1)], -1.0);
        assert_eq!(d[(1, 2)], -1.0);
        assert_eq!(d[(2, 2)], 0.0);
        let bad = MatrixInput::Triplets {
            size: 2,
            entries: vec![(0, 3, 1.0)],
        };
        assert!(bad.to_sym("k").unwrap_err().to_string().contains("outside"));
    }
}
