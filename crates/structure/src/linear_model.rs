//! The linearised model used for design (`M`, `C`, `K`, ground-load vector) and its modes.

use crate::error::StructureError;
use nalgebra::{DMatrix, DVector};

/// Linearisation of a numerical substructure (shear building or matrices) about the virgin state, with the laws' initial stiffnesses:
///
/// `M ẍ + C ẋ + K x = ground·d̈ + e_interface·f_ext`, relative coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// Mass matrix (kg): diagonal for shear buildings, full or lumped for [`crate::MatrixSpec`].
    pub m: DMatrix<f64>,
    /// Damping matrix (N·s/m): dashpots + Rayleigh.
    pub c: DMatrix<f64>,
    /// Initial stiffness matrix (N/m).
    pub k: DMatrix<f64>,
    /// Load per unit ground acceleration (kg), `-(M·1 + m_g e_i)`.
    pub ground: DVector<f64>,
    /// Interface DOF (where the external force acts).
    pub interface: usize,
}

/// Natural frequencies, damping ratios and mode shapes of a [`LinearModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Modal {
    /// Undamped natural circular frequencies (rad/s), ascending; exactly 0 for rigid-body modes
    /// of free-free structures.
    pub omega: Vec<f64>,
    /// Modal damping ratios `φᵀCφ / (2ω φᵀMφ)` (exact for classically damped structures, the
    /// diagonal approximation otherwise); `NaN` for rigid-body modes, where a ratio is undefined.
    pub zeta: Vec<f64>,
    /// Mass-normalised mode shapes, one per column (`φᵀMφ = 1`), in the order of `omega`.
    pub shapes: DMatrix<f64>,
}

impl Modal {
    /// Natural frequencies in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Highest natural frequency (rad/s).
    pub fn omega_max(&self) -> f64 {
        self.omega.iter().copied().fold(0.0, f64::max)
    }
}

/// Relative threshold under which an eigenvalue `ω²` counts as a rigid-body mode.
const RIGID_TOL: f64 = 1e-10;

fn eigen(m_diag: &[f64], k: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), StructureError> {
    let n = m_diag.len();
    if k.nrows() != n || k.ncols() != n {
        return Err(StructureError::Modal(format!(
            "stiffness matrix is {}x{}, expected {n}x{n}",
            k.nrows(),
            k.ncols()
        )));
    }
    let mut inv_sqrt = Vec::with_capacity(n);
    for (j, &m) in m_diag.iter().enumerate() {
        if !(m.is_finite() && m > 0.0) {
            return Err(StructureError::Modal(format!(
                "mass {j} must be positive and finite, got {m}"
            )));
        }
        inv_sqrt.push(1.0 / m.sqrt());
    }
    // K~ = M^-1/2 K M^-1/2, symmetric.
    let kt = DMatrix::from_fn(n, n, |r, c| {
        0.5 * (k[(r, c)] + k[(c, r)]) * inv_sqrt[r] * inv_sqrt[c]
    });
    sorted_modes(kt, |y| {
        DMatrix::from_fn(n, n, |r, q| y[(r, q)] * inv_sqrt[r])
    })
}

/// The modes of the symmetric standard problem `K̃ y = ω² y` (`K̃` the mass-scaled stiffness),
/// sorted by frequency: `ω = 0` for an eigenvalue within [`RIGID_TOL`] of the largest, an error
/// for a clearly negative one; `to_physical` maps the eigenvectors (columns) back to the
/// physical DOFs (`M⁻½ Y` or `L⁻ᵀ Y`).
fn sorted_modes(
    kt: DMatrix<f64>,
    to_physical: impl FnOnce(&DMatrix<f64>) -> DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), StructureError> {
    let n = kt.nrows();
    if kt.iter().any(|v| !v.is_finite()) {
        return Err(StructureError::Modal(
            "stiffness matrix has non-finite entries".into(),
        ));
    }
    let se = nalgebra::SymmetricEigen::new(kt);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| se.eigenvalues[a].total_cmp(&se.eigenvalues[b]));
    let lam_max = se.eigenvalues.iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
    let vecs = to_physical(&se.eigenvectors);
    let mut omega = Vec::with_capacity(n);
    let mut shapes = DMatrix::zeros(n, n);
    for (col, &q) in order.iter().enumerate() {
        let lam = se.eigenvalues[q];
        if lam < -RIGID_TOL * lam_max.max(f64::MIN_POSITIVE) {
            return Err(StructureError::Modal(format!(
                "negative eigenvalue {lam}: the stiffness matrix is not positive semi-definite"
            )));
        }
        omega.push(if lam <= RIGID_TOL * lam_max {
            0.0
        } else {
            lam.sqrt()
        });
        shapes.set_column(col, &vecs.column(q));
    }
    Ok((omega, shapes))
}

/// Undamped natural frequencies (rad/s, ascending) and mass-normalised mode shapes of
/// `K φ = ω² M φ` with a full (symmetric positive definite) mass matrix: solved as the standard
/// problem of `L⁻¹ K L⁻ᵀ` with `M = L Lᵀ` (Cholesky). Lumped masses take the diagonal path.
pub(crate) fn generalized_eigen(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), StructureError> {
    let n = m.nrows();
    let diagonal = (0..n).all(|r| (0..n).all(|c| r == c || m[(r, c)] == 0.0));
    if diagonal {
        let d: Vec<f64> = (0..n).map(|j| m[(j, j)]).collect();
        return eigen(&d, k);
    }
    if k.nrows() != n || k.ncols() != n {
        return Err(StructureError::Modal(format!(
            "stiffness matrix is {}x{}, expected {n}x{n}",
            k.nrows(),
            k.ncols()
        )));
    }
    let chol = nalgebra::Cholesky::new(m.clone())
        .ok_or_else(|| StructureError::Modal("the mass matrix is not positive definite".into()))?;
    let l = chol.l();
    let l_inv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| StructureError::Modal("the mass matrix is singular".into()))?;
    let ks = 0.5 * (k + k.transpose());
    let kt = &l_inv * ks * l_inv.transpose();
    let kt = 0.5 * (&kt + kt.transpose());
    sorted_modes(kt, |y| l_inv.transpose() * y)
}

/// Undamped natural frequencies (rad/s, ascending) of `(diag(m), K)`.
pub(crate) fn undamped_frequencies(
    m_diag: &[f64],
    k: &DMatrix<f64>,
) -> Result<Vec<f64>, StructureError> {
    Ok(eigen(m_diag, k)?.0)
}

impl LinearModel {
    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.m.nrows()
    }

    /// Natural frequencies, damping ratios and mode shapes from the generalised symmetric
    /// eigenproblem `K φ = ω² M φ` (solved as the standard problem of `M^-1/2 K M^-1/2`, `M`
    /// being diagonal; `L⁻¹ K L⁻ᵀ` with `M = L Lᵀ` for a full mass matrix). Free-free structures (no link to the ground, like the paper's numerical
    /// substructure) have a zero frequency.
    ///
    /// # Reference
    /// Chopra A. K. (2012), *Dynamics of Structures*, 4th ed., Pearson, ch. 10–11.
    pub fn modal(&self) -> Result<Modal, StructureError> {
        let n = self.dofs();
        let (omega, shapes) = generalized_eigen(&self.m, &self.k)?;
        let zeta = (0..n)
            .map(|q| {
                let phi = shapes.column(q);
                let cq = (phi.transpose() * &self.c * phi)[(0, 0)];
                if omega[q] > 0.0 {
                    cq / (2.0 * omega[q])
                } else {
                    f64::NAN
                }
            })
            .collect();
        Ok(Modal {
            omega,
            zeta,
            shapes,
        })
    }
}
