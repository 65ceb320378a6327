//! Diagonal balancing by powers of two (Parlett–Reinsch), for eigenvalue problems and for
//! state-space realisations.
//!
//! # Reference
//! B. N. Parlett and C. Reinsch (1969), "Balancing a matrix for calculation of eigenvalues and
//! eigenvectors", *Numerische Mathematik* 13, 293–304; the scaling loop follows LAPACK's
//! `DGEBAL` (version 3.5 and later, 2-norms), without the permutation step.

use nalgebra::DMatrix;

const SCLFAC: f64 = 2.0;
const FACTOR: f64 = 0.95;

/// Scaling loop shared by [`balance_matrix`] and [`balance_state_space`].
///
/// `col_norm(i)` / `row_norm(i)` return the 2-norm and the largest magnitude of column/row `i`
/// of the (augmented) matrix; `apply(i, f)` multiplies column `i` by `f` and divides row `i` by
/// `f`. Returns the accumulated scaling `d` (the similarity is `D^{-1}·A·D`).
fn balance_loop(
    n: usize,
    mut col_norm: impl FnMut(usize) -> (f64, f64),
    mut row_norm: impl FnMut(usize) -> (f64, f64),
    mut apply: impl FnMut(usize, f64),
) -> Vec<f64> {
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * SCLFAC;
    let sfmax2 = 1.0 / sfmin2;
    let mut scale = vec![1.0; n];
    // Bounded number of sweeps: the loop converges in a few sweeps; the bound only protects
    // against pathological inputs (NaN is excluded below).
    for _sweep in 0..100 {
        let mut noconv = false;
        for i in 0..n {
            let (mut c, mut ca) = col_norm(i);
            let (mut r, mut ra) = row_norm(i);
            if c == 0.0 || r == 0.0 {
                continue;
            }
            if !(c + ca + r + ra).is_finite() {
                return scale;
            }
            let mut g = r / SCLFAC;
            let mut f: f64 = 1.0;
            let s = c + r;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= SCLFAC;
                c *= SCLFAC;
                ca *= SCLFAC;
                r /= SCLFAC;
                g /= SCLFAC;
                ra /= SCLFAC;
            }
            g = c / SCLFAC;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= SCLFAC;
                c /= SCLFAC;
                g /= SCLFAC;
                ca /= SCLFAC;
                r *= SCLFAC;
                ra *= SCLFAC;
            }
            if c + r >= FACTOR * s {
                continue;
            }
            if f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1 {
                continue;
            }
            if f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f {
                continue;
            }
            scale[i] *= f;
            noconv = true;
            apply(i, f);
        }
        if !noconv {
            break;
        }
    }
    scale
}

fn norm_and_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut ss = 0.0f64;
    let mut mx = 0.0f64;
    // Scaled accumulation (like DNRM2) to avoid overflow.
    let mut scale = 0.0f64;
    for x in it {
        let ax = x.abs();
        mx = mx.max(ax);
        if ax > 0.0 {
            if scale < ax {
                ss = 1.0 + ss * (scale / ax) * (scale / ax);
                scale = ax;
            } else {
                ss += (ax / scale) * (ax / scale);
            }
        }
    }
    (scale * ss.sqrt(), mx)
}

/// Balances a square matrix in place by a diagonal similarity `D^{-1}·A·D` with powers of two
/// (exact: no rounding). Returns the diagonal of `D`.
pub fn balance_matrix(a: &mut DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    // The three closures need shared and mutable access to `a` in turn (never at the same
    // time), so route them through one cell.
    let cell = std::cell::RefCell::new(a);
    balance_loop(
        n,
        |i| {
            let m = cell.borrow();
            norm_and_max(m.column(i).iter().copied())
        },
        |i| {
            let m = cell.borrow();
            norm_and_max(m.row(i).iter().copied())
        },
        |i, f| {
            let mut m = cell.borrow_mut();
            let g = 1.0 / f;
            for x in m.row_mut(i).iter_mut() {
                *x *= g;
            }
            for x in m.column_mut(i).iter_mut() {
                *x *= f;
            }
        },
    )
}

/// Balances a state-space realisation `(A, B, C)` in place with a diagonal state scaling
/// `x = D·x̃` (powers of two): `A ← D^{-1}·A·D`, `B ← D^{-1}·B`, `C ← C·D`, so that the rows of
/// `[A B]` and the columns of `[A; C]` have comparable norms (as MATLAB's `ssbal`). The
/// transfer function is unchanged. Returns the diagonal of `D`.
pub(crate) fn balance_state_space(
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
    c: &mut DMatrix<f64>,
) -> Vec<f64> {
    let n = a.nrows();
    let cell = std::cell::RefCell::new((a, b, c));
    balance_loop(
        n,
        |i| {
            let g = cell.borrow();
            let (a, _, c) = &*g;
            norm_and_max(a.column(i).iter().chain(c.column(i).iter()).copied())
        },
        |i| {
            let g = cell.borrow();
            let (a, b, _) = &*g;
            norm_and_max(a.row(i).iter().chain(b.row(i).iter()).copied())
        },
        |i, f| {
            let mut g = cell.borrow_mut();
            let (a, b, c) = &mut *g;
            let inv = 1.0 / f;
            for x in a.row_mut(i).iter_mut() {
                *x *= inv;
            }
            for x in b.row_mut(i).iter_mut() {
                *x *= inv;
            }
            for x in a.column_mut(i).iter_mut() {
                *x *= f;
            }
            for x in c.column_mut(i).iter_mut() {
                *x *= f;
            }
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balancing_is_an_exact_similarity() {
        let a0 = DMatrix::from_row_slice(3, 3, &[1.0, 1e6, 0.0, 1e-6, 2.0, 1e4, 0.0, 1e-4, 3.0]);
        let mut a = a0.clone();
        let d = balance_matrix(&mut a);
        for i in 0..3 {
            for j in 0..3 {
                // A_bal = D^-1 A D  (powers of two: exact)
                assert_eq!(a[(i, j)], a0[(i, j)] * d[j] / d[i]);
            }
        }
        // Balanced: off-diagonal magnitudes much more even.
        assert!(a.amax() < 1e3);
        assert!(d.iter().all(|x| x.log2().fract() == 0.0));
    }

    #[test]
    fn state_space_balancing_keeps_products() {
        let mut a = DMatrix::from_row_slice(2, 2, &[0.0, 1e5, -1e-5, -1.0]);
        let mut b = DMatrix::from_row_slice(2, 1, &[0.0, 1e-3]);
        let mut c = DMatrix::from_row_slice(1, 2, &[1e3, 0.0]);
        let cb0 = &c * &b;
        let cab0 = &c * &a * &b;
        let _ = balance_state_space(&mut a, &mut b, &mut c);
        assert!(((&c * &b) - cb0).amax() <= 1e-15);
        assert!(((&c * &a * &b) - cab0).amax() <= 1e-15);
        assert!(a.amax() < 1e3);
    }
}
