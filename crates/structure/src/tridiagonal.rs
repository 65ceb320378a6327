//! Symmetric tridiagonal matrices and their precomputed factorisation (Thomas algorithm).
//!
//! The mass, damping and stiffness matrices of a shear building are (at most) tridiagonal, so
//! every matrix the integrators need to invert — `M + γΔt C + βΔt² K` and friends — is too.
//! The α-matrices of the CR and KR-α schemes are *dense* inverses of such matrices; they are
//! never formed: [`TridiagonalFactor::solve_in_place`] applies them in O(n).

/// A symmetric tridiagonal matrix: `diag[j]` on the diagonal, `off[j]` at `(j, j+1)` and `(j+1, j)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tridiagonal {
    /// Diagonal, length n.
    pub diag: Vec<f64>,
    /// Off-diagonal, length n-1 (empty for n = 1).
    pub off: Vec<f64>,
}

impl Tridiagonal {
    /// The n×n zero matrix.
    pub fn zeros(n: usize) -> Self {
        Tridiagonal {
            diag: vec![0.0; n],
            off: vec![0.0; n.saturating_sub(1)],
        }
    }

    /// Dimension.
    pub fn len(&self) -> usize {
        self.diag.len()
    }

    /// True for the 0×0 matrix.
    pub fn is_empty(&self) -> bool {
        self.diag.is_empty()
    }

    /// Add a two-node element of coefficient `k` between DOFs `a` and `a+1`.
    pub fn add_element(&mut self, a: usize, k: f64) {
        self.diag[a] += k;
        self.diag[a + 1] += k;
        self.off[a] -= k;
    }

    /// `a·self + b·other`.
    pub fn combine(&self, a: f64, other: &Tridiagonal, b: f64) -> Tridiagonal {
        Tridiagonal {
            diag: self
                .diag
                .iter()
                .zip(&other.diag)
                .map(|(x, y)| a * x + b * y)
                .collect(),
            off: self
                .off
                .iter()
                .zip(&other.off)
                .map(|(x, y)| a * x + b * y)
                .collect(),
        }
    }

    /// `out = self · x`.
    #[inline]
    pub fn matvec(&self, x: &[f64], out: &mut [f64]) {
        let n = self.diag.len();
        for j in 0..n {
            out[j] = self.diag[j] * x[j];
        }
        for j in 0..n.saturating_sub(1) {
            out[j] += self.off[j] * x[j + 1];
            out[j + 1] += self.off[j] * x[j];
        }
    }

    /// Dense copy.
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.diag.len();
        let mut m = nalgebra::DMatrix::zeros(n, n);
        for j in 0..n {
            m[(j, j)] = self.diag[j];
        }
        for j in 0..n.saturating_sub(1) {
            m[(j, j + 1)] = self.off[j];
            m[(j + 1, j)] = self.off[j];
        }
        m
    }

    /// LDLᵀ (Thomas) factorisation without pivoting; `None` if a pivot is not positive and
    /// finite (the matrix is not positive definite — never the case for the matrices built from
    /// positive masses and non-negative damping and stiffness).
    pub fn factor(&self) -> Option<TridiagonalFactor> {
        let n = self.diag.len();
        let mut f = TridiagonalFactor {
            l: vec![0.0; n],
            inv_pivot: vec![0.0; n],
            off: vec![0.0; n.saturating_sub(1)],
        };
        self.factor_into(&mut f).then_some(f)
    }

    /// [`factor`](Self::factor) into the storage of `f` (a factor of a matrix of the same size),
    /// allocating nothing: what a solver that refactors its tangent every iteration uses. False
    /// (and `f` unspecified) when the matrix is not positive definite.
    pub fn factor_into(&self, f: &mut TridiagonalFactor) -> bool {
        let n = self.diag.len();
        assert!(f.inv_pivot.len() == n && f.l.len() == n && f.off.len() == self.off.len());
        f.off.copy_from_slice(&self.off);
        let mut prev = 0.0;
        for j in 0..n {
            let mut p = self.diag[j];
            if j > 0 {
                f.l[j] = self.off[j - 1] * prev;
                p -= f.l[j] * self.off[j - 1];
            }
            if !(p.is_finite() && p > 0.0) {
                return false;
            }
            prev = 1.0 / p;
            f.inv_pivot[j] = prev;
        }
        true
    }

    /// `self ← x + a·y + b·diag(d)` in place (all of the same size): an effective matrix
    /// `K_t + a C + b M` of a diagonal mass `d`, assembled without allocating.
    pub fn assign_sum(&mut self, x: &Tridiagonal, a: f64, y: &Tridiagonal, b: f64, d: &[f64]) {
        let n = self.diag.len();
        assert!(x.len() == n && y.len() == n && d.len() == n);
        for j in 0..n {
            self.diag[j] = (x.diag[j] + a * y.diag[j]) + b * d[j];
        }
        for ((o, xo), yo) in self.off.iter_mut().zip(&x.off).zip(&y.off) {
            *o = xo + a * yo;
        }
    }
}

/// A precomputed factorisation of a symmetric positive-definite tridiagonal matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct TridiagonalFactor {
    /// Multipliers of the forward elimination (`l[0]` unused).
    l: Vec<f64>,
    /// Reciprocals of the pivots.
    inv_pivot: Vec<f64>,
    /// Off-diagonal of the original matrix.
    off: Vec<f64>,
}

impl TridiagonalFactor {
    /// Solve `A x = b` in place (`b` becomes `x`): 5n flops, no allocation.
    #[inline]
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.inv_pivot.len();
        for j in 1..n {
            b[j] -= self.l[j] * b[j - 1];
        }
        if n == 0 {
            return;
        }
        b[n - 1] *= self.inv_pivot[n - 1];
        for j in (0..n - 1).rev() {
            b[j] = (b[j] - self.off[j] * b[j + 1]) * self.inv_pivot[j];
        }
    }
}

impl TridiagonalFactor {
    /// Solve `A w = b` with `b_j = rhs(j)`, handing each `w_j` to `sink(j, w_j)` during the back
    /// substitution (from the last index down); `y` is scratch of length n. Lets an integrator
    /// fuse forming the right-hand side, the solve and the use of the solution into two passes.
    #[inline(always)]
    pub fn solve_fused(
        &self,
        y: &mut [f64],
        rhs: impl Fn(usize) -> f64,
        mut sink: impl FnMut(usize, f64),
    ) {
        let n = self.inv_pivot.len();
        if n == 0 {
            return;
        }
        assert!(y.len() == n && self.l.len() == n && self.off.len() + 1 == n);
        let mut prev = rhs(0);
        y[0] = prev;
        for j in 1..n {
            prev = rhs(j) - self.l[j] * prev;
            y[j] = prev;
        }
        let mut w = y[n - 1] * self.inv_pivot[n - 1];
        sink(n - 1, w);
        for j in (0..n - 1).rev() {
            w = (y[j] - self.off[j] * w) * self.inv_pivot[j];
            sink(j, w);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_dense_inverse() {
        let t = Tridiagonal {
            diag: vec![4.0, 5.0, 6.0, 3.0],
            off: vec![-1.0, -2.0, 0.5],
        };
        let f = t.factor().expect("SPD");
        let b = [1.0, -2.0, 3.0, 0.25];
        let mut x = b;
        f.solve_in_place(&mut x);
        let mut back = [0.0; 4];
        t.matvec(&x, &mut back);
        for (u, v) in back.iter().zip(&b) {
            assert!((u - v).abs() < 1e-13, "{back:?} vs {b:?}");
        }
        let mut y = [0.0; 4];
        let mut xf = [0.0; 4];
        f.solve_fused(&mut y, |j| b[j], |j, w| xf[j] = w);
        for (u, v) in x.iter().zip(&xf) {
            assert!((u - v).abs() < 1e-15 * u.abs().max(1.0));
        }
        let dense = t.to_dense().try_inverse().expect("invertible");
        let xd = dense * nalgebra::DVector::from_column_slice(&b);
        for (u, v) in x.iter().zip(xd.iter()) {
            assert!((u - v).abs() < 1e-13);
        }
    }

    #[test]
    fn indefinite_matrix_is_refused() {
        let t = Tridiagonal {
            diag: vec![1.0, 1.0],
            off: vec![-2.0],
        };
        assert!(t.factor().is_none());
    }

    #[test]
    fn factor_into_reuses_a_factor_and_equals_factor() {
        let a = Tridiagonal {
            diag: vec![4.0, 5.0, 6.0, 3.0],
            off: vec![-1.0, -2.0, 0.5],
        };
        let b = Tridiagonal {
            diag: vec![2.0, 7.0, 1.5, 9.0],
            off: vec![0.3, -0.7, 0.1],
        };
        let mut f = a.factor().unwrap();
        assert!(b.factor_into(&mut f));
        assert_eq!(f, b.factor().unwrap());
        let mut sum = Tridiagonal::zeros(4);
        sum.assign_sum(&a, 0.5, &b, 2.0, &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            sum.diag,
            vec![
                4.0 + 1.0 + 2.0,
                5.0 + 3.5 + 4.0,
                6.0 + 0.75 + 6.0,
                3.0 + 4.5 + 8.0
            ]
        );
        assert_eq!(sum.off, vec![-1.0 + 0.15, -2.0 - 0.35, 0.5 + 0.05]);
        let bad = Tridiagonal {
            diag: vec![1.0, 1.0, 1.0, 1.0],
            off: vec![-2.0, 0.0, 0.0],
        };
        assert!(!bad.factor_into(&mut f));
    }
}
