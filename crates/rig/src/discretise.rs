//! Exact discretisation of a linear time-invariant stage driven by a polynomial input.
//!
//! For ż = A z + B w with w(s) = w₀ + ẇ₀ s + ẅ₀ s²/2 over a piece of length L (the
//! interpolated command is such a polynomial on every piece, see [`crate::command`]):
//!
//! z(L) = Φ z(0) + Γ [w₀, ẇ₀, ẅ₀]ᵀ,
//!
//! where Φ and Γ are blocks of the exponential of the augmented matrix
//!
//! ```text
//!       | A  B  0  0 |                  | Φ  Γ |
//! M = L·| 0  0  1  0 |,    exp(M)  =    | 0  * |
//!       | 0  0  0  1 |
//!       | 0  0  0  0 |
//! ```
//!
//! (the augmented state is [z, w, ẇ, ẅ] with a chain of integrators generating the polynomial).
//! The result is exact up to round-off for any L: no stability limit on the sub-step.
//! The exponential is computed by nalgebra (scaling and squaring with Padé approximants) after a
//! diagonal balancing, because the states of a servo-hydraulic model span many orders of magnitude
//! (pressures of 10⁷ Pa beside displacements of 10⁻³ m).
//!
//! # Reference
//! C. Van Loan (1978), "Computing integrals involving the matrix exponential", IEEE Trans.
//! Automatic Control 23(3), 395–404 (the block-matrix construction); N. J. Higham (2005), "The
//! scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl.
//! 26(4), 1179–1193 (the exponential); B. N. Parlett, C. Reinsch (1969), "Balancing a matrix for
//! calculation of eigenvalues and eigenvectors", Numer. Math. 13, 293–304 (the balancing).

use crate::command::PieceLength;
use nalgebra::{DMatrix, DVector, SMatrix};

/// exp(M) computed on the balanced matrix.
pub(crate) fn expm_balanced(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut b = m.clone();
    let d = dss_lti::balance_matrix(&mut b);
    let e = b.exp();
    let n = m.nrows();
    DMatrix::from_fn(n, n, |i, j| d[i] * e[(i, j)] / d[j])
}

/// (Φ, Γ) of ż = A z + B w over a piece of length `len` with the polynomial input of jet
/// [w₀, ẇ₀, ẅ₀] at the start of the piece. Γ is n × 3.
pub(crate) fn polynomial_input(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    len: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 3, n + 3);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = a[(i, j)] * len;
        }
        m[(i, n)] = b[i] * len;
    }
    m[(n, n + 1)] = len;
    m[(n + 1, n + 2)] = len;
    let e = expm_balanced(&m);
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gam = e.view((0, n), (n, 3)).into_owned();
    (phi, gam)
}

/// Precomputed exact transition of an N-state linear stage for the three piece lengths of a
/// [`CommandPath`](crate::command::CommandPath).
#[derive(Clone, Debug)]
pub(crate) struct ExactPieces<const N: usize> {
    phi: [SMatrix<f64, N, N>; 3],
    gam: [SMatrix<f64, N, 3>; 3],
}

impl<const N: usize> ExactPieces<N> {
    /// Precomputes Φ and Γ for `lengths` = [h, δ, h − δ]; zero lengths give the identity.
    ///
    /// # Panics
    /// If `a` is not N × N or `b` not of length N (programmer error).
    pub fn new(a: &DMatrix<f64>, b: &DVector<f64>, lengths: [f64; 3]) -> Self {
        assert!(a.nrows() == N && a.ncols() == N && b.len() == N);
        let mut phi = [SMatrix::<f64, N, N>::identity(); 3];
        let mut gam = [SMatrix::<f64, N, 3>::zeros(); 3];
        for (k, &len) in lengths.iter().enumerate() {
            if len > 0.0 {
                let (p, g) = polynomial_input(a, b, len);
                phi[k] = SMatrix::from_fn(|i, j| p[(i, j)]);
                gam[k] = SMatrix::from_fn(|i, j| g[(i, j)]);
            }
        }
        ExactPieces { phi, gam }
    }

    /// (Φ, Γ) of a piece of class `length`: the state at the end of the piece is Φ z + Γ jet
    /// for the state z and the input jet at its start.
    pub fn matrices(&self, length: PieceLength) -> (SMatrix<f64, N, N>, SMatrix<f64, N, 3>) {
        let k = length as usize;
        (self.phi[k], self.gam[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_closed_form() {
        // ẋ = a(w − x), w = w0 + w1 s + w2 s²/2 over L.
        let a = 75.0;
        let len = 1e-4;
        let am = DMatrix::from_element(1, 1, -a);
        let bm = DVector::from_element(1, a);
        let (p, g) = polynomial_input(&am, &bm, len);
        let e = (-a * len).exp();
        assert!((p[(0, 0)] - e).abs() < 1e-15);
        // Γ0 = 1 − e, Γ1 = L − (1 − e)/a, Γ2 = (L²/2 − L/a + (1 − e)/a²)
        let g0 = 1.0 - e;
        let g1 = len - (1.0 - e) / a;
        // Γ2 = L²/2 − L/a + (1 − e)/a², summed as its series a L³/3! − a² L⁴/4! + … to avoid
        // the cancellation of the closed form.
        let mut g2 = 0.0;
        let mut term = a * len.powi(3) / 6.0;
        for n in 4..30 {
            g2 += term;
            term *= -a * len / n as f64;
        }
        assert!((g[(0, 0)] - g0).abs() < 1e-15);
        assert!(
            (g[(0, 1)] / g1 - 1.0).abs() < 1e-12,
            "{} vs {g1}",
            g[(0, 1)]
        );
        assert!(
            (g[(0, 2)] / g2 - 1.0).abs() < 1e-12,
            "{} vs {g2}",
            g[(0, 2)]
        );
    }

    #[test]
    fn balancing_keeps_badly_scaled_exponential_exact() {
        // Harmonic oscillator with states of wildly different scale: z1 in m, z2 in µm/s.
        let w: f64 = 400.0;
        let s = 1e6;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0 / s, -w * w * s, 0.0]);
        let t = 1e-3;
        let e = expm_balanced(&(a * t));
        let (c, sn) = ((w * t).cos(), (w * t).sin());
        assert!((e[(0, 0)] - c).abs() < 1e-14);
        assert!((e[(0, 1)] - sn / (w * s)).abs() < 1e-20);
        assert!((e[(1, 0)] + w * s * sn).abs() < 1e-7);
        assert!((e[(1, 1)] - c).abs() < 1e-14);
    }
}
