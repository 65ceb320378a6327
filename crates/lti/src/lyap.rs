//! The discrete Lyapunov equation `P = A P Aᵀ + Q`: the stationary state covariance of
//! `x[k+1] = A x[k] + w[k]` driven by white noise of covariance `Q`, and the Gramians of a
//! discrete system.
//!
//! [`dlyap`] solves it by Smith's doubling, `P = Σ_{j≥0} A^j Q (A^j)ᵀ` summed in blocks of
//! doubling length: `P₂ₖ = Pₖ + A^{2^k} Pₖ (A^{2^k})ᵀ`, `A^{2^{k+1}} = (A^{2^k})²`. Each
//! doubling costs two matrix products, so the sum to a mode of modulus `ρ` converges in about
//! `log₂(log ε / log ρ)` doublings; 64 doublings reach `ρ` within about `1e-17` of 1. It needs
//! no eigenvalue or Schur decomposition, and every partial sum is symmetric and positive
//! semi-definite for a positive semi-definite `Q`.
//!
//! # Reference
//! Smith, R. A. (1968), "Matrix equation XA + BX = C", *SIAM J. Appl. Math.* 16(1), 198–201 (the
//! doubling iteration); Åström, K. J., Wittenmark, B. (1997), *Computer-Controlled Systems*,
//! 3rd ed., §10.4 (the covariance of a discrete system driven by white noise).

use nalgebra::DMatrix;

/// The solution `P` of the discrete Lyapunov equation `P = A P Aᵀ + Q` by Smith's doubling, for
/// a stable `A` (every eigenvalue inside the unit circle); `None` if it does not converge within
/// 64 doublings (a mode of modulus within about `1e-17` of 1, or outside), if a sum overflows,
/// or if `A` and `Q` are not square of the same size.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return None;
    }
    let mut p = q.clone();
    let mut ak = a.clone();
    for _ in 0..64 {
        let add = &ak * &p * ak.transpose();
        p += &add;
        let (dn, pn) = (add.norm(), p.norm());
        if !pn.is_finite() {
            return None;
        }
        ak = &ak * &ak;
        if dn <= 1e-16 * pn && ak.norm() <= 1e-8 {
            // Symmetrise away the round-off.
            return Some((&p + p.transpose()) * 0.5);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scalar_has_the_geometric_sum() {
        // p = a² p + q: p = q/(1 − a²).
        for a in [0.0, 0.5, -0.9, 0.999] {
            let p = dlyap(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, 2.0),
            )
            .unwrap()[(0, 0)];
            let want = 2.0 / (1.0 - a * a);
            assert!((p - want).abs() <= 1e-12 * want, "{a}: {p} vs {want}");
        }
    }

    #[test]
    fn a_rotation_with_decay_has_the_closed_form() {
        // A = r·R(θ) (R a rotation), Q = I: A^j (A^j)ᵀ = r^{2j} I, so P = I/(1 − r²).
        let (r, th) = (0.95_f64, 0.7_f64);
        let a = DMatrix::from_row_slice(
            2,
            2,
            &[r * th.cos(), -r * th.sin(), r * th.sin(), r * th.cos()],
        );
        let p = dlyap(&a, &DMatrix::identity(2, 2)).unwrap();
        let want = DMatrix::identity(2, 2) / (1.0 - r * r);
        assert!((&p - &want).norm() <= 1e-12 * want.norm(), "{p}");
    }

    #[test]
    fn the_residual_vanishes_and_unstable_or_misshapen_input_is_refused() {
        let a = DMatrix::from_row_slice(3, 3, &[0.9, 0.2, 0.0, -0.1, 0.8, 0.3, 0.0, 0.0, -0.95]);
        let q = DMatrix::from_row_slice(3, 3, &[1.0, 0.1, 0.0, 0.1, 2.0, 0.0, 0.0, 0.0, 0.5]);
        let p = dlyap(&a, &q).unwrap();
        let r = &a * &p * a.transpose() + &q - &p;
        assert!(r.norm() <= 1e-12 * p.norm(), "residual {}", r.norm());
        assert_eq!(p, p.transpose());
        assert!(
            dlyap(
                &DMatrix::from_element(1, 1, 1.01),
                &DMatrix::from_element(1, 1, 1.0)
            )
            .is_none()
        );
        assert!(
            dlyap(
                &DMatrix::from_element(1, 1, 1.0),
                &DMatrix::from_element(1, 1, 1.0)
            )
            .is_none()
        );
        assert!(dlyap(&a, &DMatrix::identity(2, 2)).is_none());
    }
}
