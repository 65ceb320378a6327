//! Matrices from files, in the formats users have: Matrix Market (`.mtx`, coordinate format, as
//! `scipy.io.mmwrite` writes a sparse matrix; read by `sprs`), NumPy (`.npy`, `.npz`; `npyz`)
//! and MATLAB (`.mat`, level 5, full double arrays; `matfile`). A 2-D array is the matrix, a 1-D
//! array its diagonal. Every error names the file, the matrix and the key.

use std::path::{Path, PathBuf};

use crate::error::StructureError;
use crate::matrices::input::{MatrixInput, SymSparse, triplets_to_sym};

/// Read the matrix `name` (needed for `.npz` and `.mat` files with more than one array) of
/// `file`; `key` names the description's key in errors.
pub(crate) fn read_matrix(
    file: &Path,
    name: Option<&str>,
    key: &str,
) -> Result<SymSparse, StructureError> {
    let shown = file.display().to_string();
    let bad = |what: String| StructureError::invalid(key, format!("{shown}: {what}"));
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let located = |e: StructureError| match e {
        StructureError::InvalidField { reason, .. } => bad(reason),
        other => other,
    };
    match ext.as_str() {
        "mtx" => {
            if name.is_some() {
                return Err(bad(
                    "a Matrix Market file holds one matrix: leave out `name`".into(),
                ));
            }
            let tri = sprs::io::read_matrix_market::<f64, usize, _>(file).map_err(|e| {
                bad(format!(
                    "cannot read as a Matrix Market coordinate file ({e}); dense `array` \
                     files are not read: write a sparse matrix (scipy.io.mmwrite of a \
                     scipy.sparse matrix)"
                ))
            })?;
            if tri.rows() != tri.cols() {
                return Err(bad(format!(
                    "the matrix is {}x{}, expected a square matrix",
                    tri.rows(),
                    tri.cols()
                )));
            }
            triplets_to_sym(
                tri.rows(),
                tri.triplet_iter().map(|(v, (r, c))| (r, c, *v)),
                key,
            )
            .map_err(located)
        }
        "npy" => {
            if name.is_some() {
                return Err(bad("a .npy file holds one array: leave out `name`".into()));
            }
            let bytes = std::fs::read(file).map_err(|e| bad(format!("cannot read: {e}")))?;
            let npy = npyz::NpyFile::new(&bytes[..])
                .map_err(|e| bad(format!("not a NumPy .npy file: {e}")))?;
            from_npy(npy, key).map_err(located)
        }
        "npz" => {
            let mut z = npyz::npz::NpzArchive::open(file)
                .map_err(|e| bad(format!("not a NumPy .npz archive: {e}")))?;
            let names: Vec<String> = z.array_names().map(str::to_string).collect();
            let pick = pick_name(name, &names).map_err(bad)?;
            let npy = z
                .by_name(&pick)
                .map_err(|e| bad(format!("cannot read array `{pick}`: {e}")))?
                .ok_or_else(|| bad(format!("no array `{pick}`")))?;
            from_npy(npy, key).map_err(|e| match e {
                StructureError::InvalidField { reason, .. } => bad(format!("`{pick}`: {reason}")),
                other => other,
            })
        }
        "mat" => {
            let f = std::fs::File::open(file).map_err(|e| bad(format!("cannot read: {e}")))?;
            let mat = matfile::MatFile::parse(std::io::BufReader::new(f)).map_err(|e| {
                bad(format!(
                    "not a MATLAB level-5 .mat file ({e:?}); save with `save(..., '-v7')` \
                     (v7.3/HDF5 files are not read) and full, not sparse, matrices"
                ))
            })?;
            let names: Vec<String> = mat.arrays().iter().map(|a| a.name().to_string()).collect();
            let pick = pick_name(name, &names).map_err(bad)?;
            let arr = mat
                .find_by_name(&pick)
                .ok_or_else(|| bad(format!("no matrix `{pick}`")))?;
            let values: Vec<f64> = match arr.data() {
                matfile::NumericData::Double { real, imag: None } => real.clone(),
                matfile::NumericData::Single { real, imag: None } => {
                    real.iter().map(|&v| f64::from(v)).collect()
                }
                _ => {
                    return Err(bad(format!(
                        "`{pick}` must be a real double (or single) array"
                    )));
                }
            };
            // Column-major.
            let shape = arr.size().clone();
            from_array(&shape, &values, false, key).map_err(|e| match e {
                StructureError::InvalidField { reason, .. } => bad(format!("`{pick}`: {reason}")),
                other => other,
            })
        }
        _ => Err(bad(
            "unknown matrix file type: expected .mtx (Matrix Market), .npy or .npz (NumPy) or \
             .mat (MATLAB level 5)"
                .into(),
        )),
    }
}

fn pick_name(name: Option<&str>, names: &[String]) -> Result<String, String> {
    match name {
        Some(n) => {
            if names.iter().any(|x| x == n) {
                Ok(n.to_string())
            } else {
                Err(format!("no matrix `{n}` (the file has {names:?})"))
            }
        }
        None if names.len() == 1 => Ok(names[0].clone()),
        None => Err(format!(
            "holds {} arrays {names:?}: say which with `name`",
            names.len()
        )),
    }
}

fn from_npy<R: std::io::Read>(
    npy: npyz::NpyFile<R>,
    key: &str,
) -> Result<SymSparse, StructureError> {
    let shape: Vec<usize> = npy.shape().iter().map(|&s| s as usize).collect();
    let row_major = npy.order() == npyz::Order::C;
    let values: Vec<f64> = npy
        .into_vec::<f64>()
        .map_err(|e| StructureError::invalid(key, format!("expected an array of float64: {e}")))?;
    from_array(&shape, &values, row_major, key)
}

/// A 2-D array (row- or column-major) as a matrix, a 1-D array as a diagonal.
fn from_array(
    shape: &[usize],
    values: &[f64],
    row_major: bool,
    key: &str,
) -> Result<SymSparse, StructureError> {
    match *shape {
        [n] | [n, 1] | [1, n] if n != 1 || shape.len() == 1 => {
            MatrixInput::Diagonal(values.to_vec()).to_sym(key)
        }
        [r, c] => {
            if r != c {
                return Err(StructureError::invalid(
                    key,
                    format!("the matrix is {r}x{c}, expected a square matrix"),
                ));
            }
            let at = |i: usize, j: usize| {
                if row_major {
                    values[i * c + j]
                } else {
                    values[j * r + i]
                }
            };
            let rows: Vec<Vec<f64>> = (0..r).map(|i| (0..c).map(|j| at(i, j)).collect()).collect();
            MatrixInput::Rows(rows).to_sym(key)
        }
        _ => Err(StructureError::invalid(
            key,
            format!("expected a 2-D array (or a 1-D diagonal), got shape {shape:?}"),
        )),
    }
}

/// `path` against `base` (absolute paths are kept).
pub(crate) fn resolve(base: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    }
}
