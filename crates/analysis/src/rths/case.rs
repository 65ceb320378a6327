//! The benchmark's partitioning cases and the partition constants, read from the shared folder.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use crate::error::{AnalysisError, Result};

/// The physical substructure's mass m_e (kg).
pub const M_E: f64 = 29.13;
/// Its nominal stiffness k_e (N/m).
pub const K_E: f64 = 1190e3;
/// Its damping ratio ζ_e.
pub const ZETA_E: f64 = 0.0097;
/// Standard deviation of k_e in the perturbed trials (N/m).
pub const K_E_STD: f64 = 50e3;

/// c_e = 2 ζ_e √(k_e m_e) (N·s/m), recomputed from the (drawn) stiffness as the benchmark does.
pub fn c_e(k_e: f64) -> f64 {
    2.0 * ZETA_E * (k_e * M_E).sqrt()
}

/// One partitioning case: the reference structure's M, C, K (floor 1 first) and the modal
/// damping ratios behind C.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Case number (1–4).
    pub number: u8,
    /// Mass matrix (kg).
    pub m: DMatrix<f64>,
    /// Damping matrix (N·s/m).
    pub c: DMatrix<f64>,
    /// Stiffness matrix (N/m).
    pub k: DMatrix<f64>,
    /// Modal damping ratios.
    pub zetas: Vec<f64>,
}

/// The benchmark's folder in the shared data: `$DSS_SHARED_DIR/rths-benchmark`.
pub fn folder(shared: &Path) -> PathBuf {
    shared.join("rths-benchmark")
}

impl Case {
    /// Reads `case-N.toml` of the benchmark's folder under `shared`.
    ///
    /// # Errors
    /// [`AnalysisError::Data`] naming the file and the matrix when it is missing, ragged, not
    /// square, of different sizes, or not finite.
    pub fn load(shared: &Path, number: u8) -> Result<Case> {
        let path = folder(shared).join(format!("case-{number}.toml"));
        let p = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| AnalysisError::io(&path, e))?;
        let t: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| AnalysisError::Data {
                path: p.clone(),
                msg: e.to_string(),
            })?;
        let data = |msg: String| AnalysisError::Data {
            path: p.clone(),
            msg,
        };
        let matrix = |name: &str| -> Result<DMatrix<f64>> {
            let rows = t
                .get(name)
                .and_then(|v| v.as_array())
                .ok_or_else(|| data(format!("`{name}` is missing or not an array of rows")))?;
            let n = rows.len();
            let mut m = DMatrix::zeros(n, n);
            for (i, r) in rows.iter().enumerate() {
                let r = r
                    .as_array()
                    .filter(|r| r.len() == n)
                    .ok_or_else(|| data(format!("`{name}` row {i} must have {n} numbers")))?;
                for (j, v) in r.iter().enumerate() {
                    let x = v
                        .as_float()
                        .or_else(|| v.as_integer().map(|i| i as f64))
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            data(format!("`{name}`[{i}][{j}] is not a finite number"))
                        })?;
                    m[(i, j)] = x;
                }
            }
            Ok(m)
        };
        let (m, c, k) = (matrix("M")?, matrix("C")?, matrix("K")?);
        let n = m.nrows();
        if n < 2 || c.nrows() != n || k.nrows() != n {
            return Err(data(format!(
                "M, C and K must be square and of one size ≥ 2 (got {}, {}, {})",
                n,
                c.nrows(),
                k.nrows()
            )));
        }
        let zetas = t
            .get("zetas")
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|v| v.as_float()).collect())
            .unwrap_or_default();
        Ok(Case {
            number,
            m,
            c,
            k,
            zetas,
        })
    }

    /// Number of floors (DOFs).
    pub fn floors(&self) -> usize {
        self.m.nrows()
    }

    /// The numerical substructure's matrices M − M_E, C − C_E, K − K_E for the physical
    /// substructure (m_e, c_e, k_e) at floor 1.
    pub fn numerical(&self, m_e: f64, c_e: f64, k_e: f64) -> [DMatrix<f64>; 3] {
        let (mut m, mut c, mut k) = (self.m.clone(), self.c.clone(), self.k.clone());
        m[(0, 0)] -= m_e;
        c[(0, 0)] -= c_e;
        k[(0, 0)] -= k_e;
        [m, c, k]
    }
}
