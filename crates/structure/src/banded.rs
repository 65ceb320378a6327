//! Symmetric banded matrices and their Cholesky factorisation, for the matrix-form numerical
//! substructures ([`crate::MatrixSpec`]).
//!
//! A finite-element model numbered along its length has a stiffness matrix whose nonzeros lie
//! within a band of half-width `w` about the diagonal; a dense matrix is the case
//! `w = n - 1`, a lumped mass matrix `w = 0`. Every matrix the explicit integrators invert
//! (`M + γΔt C + βΔt² K`, `M + Δt/2 C`) is factorised once at construction into `L Lᵀ` (same
//! band); a solve then costs `4 n w` flops and a product `4 n w`, with no allocation.
//!
//! # Reference
//! Golub G. H. & Van Loan C. F. (2013), *Matrix Computations*, 4th ed., §4.3 (banded Cholesky).

/// `Σ a_i b_i` with four partial sums (the band's inner products are short, `w` terms: one
/// chain of dependent additions would bound their speed by the adder's latency). Equal to the
/// sequential sum to round-off.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// A symmetric `n × n` matrix with half-bandwidth `w`: `A[i][j] = 0` for `|i - j| > w`.
/// Stored by columns of the lower band: `A[j + d][j]` at `data[j (w + 1) + d]`, `d = 0..=w`
/// (entries past the last row are zero).
#[derive(Debug, Clone, PartialEq)]
pub struct SymBanded {
    n: usize,
    w: usize,
    data: Vec<f64>,
}

impl SymBanded {
    /// The `n × n` zero matrix of half-bandwidth `w` (clamped to `n - 1`).
    pub fn zeros(n: usize, w: usize) -> Self {
        let w = w.min(n.saturating_sub(1));
        SymBanded {
            n,
            w,
            data: vec![0.0; n * (w + 1)],
        }
    }

    /// Dimension.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for the 0×0 matrix.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Half-bandwidth.
    pub fn bandwidth(&self) -> usize {
        self.w
    }

    /// Entry `(i, j)` (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        if r - c > self.w {
            0.0
        } else {
            self.data[c * (self.w + 1) + r - c]
        }
    }

    /// Add `v` to entry `(i, j)` and, by symmetry, `(j, i)` (once: the pair is one entry).
    ///
    /// # Panics
    /// If `|i - j|` exceeds the bandwidth (a programmer error: size the band first).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        assert!(r - c <= self.w && r < self.n, "entry outside the band");
        self.data[c * (self.w + 1) + r - c] += v;
    }

    /// Add a two-node element of coefficient `k` between DOFs `i` and `j` (`None`: the ground).
    pub fn add_element(&mut self, i: usize, j: Option<usize>, k: f64) {
        self.add(i, i, k);
        if let Some(j) = j {
            self.add(j, j, k);
            self.add(i, j, -k);
        }
    }

    /// `a·self + b·other`, with the larger bandwidth.
    pub fn combine(&self, a: f64, other: &SymBanded, b: f64) -> SymBanded {
        assert_eq!(self.n, other.n, "combine: sizes differ");
        let mut out = SymBanded::zeros(self.n, self.w.max(other.w));
        for (m, s) in [(self, a), (other, b)] {
            out.add_scaled(s, m);
        }
        out
    }

    /// `self ← other` in place (same size and bandwidth).
    pub fn copy_from(&mut self, other: &SymBanded) {
        assert!(
            self.n == other.n && self.w == other.w,
            "copy_from: shapes differ"
        );
        self.data.copy_from_slice(&other.data);
    }

    /// `self += s·other` in place, allocating nothing (`other`'s band within `self`'s; nothing
    /// is done for `s = 0`): how an effective matrix `K_t + a C + b M` is assembled into
    /// storage of its own every Newton iteration.
    pub fn add_scaled(&mut self, s: f64, other: &SymBanded) {
        assert!(
            self.n == other.n && other.w <= self.w,
            "add_scaled: sizes differ or the band does not fit"
        );
        if s == 0.0 {
            return;
        }
        let (sw, ow) = (self.w + 1, other.w + 1);
        for c in 0..other.n {
            let len = ow.min(other.n - c);
            let dst = &mut self.data[c * sw..c * sw + len];
            let src = &other.data[c * ow..c * ow + len];
            for (d, v) in dst.iter_mut().zip(src) {
                *d += s * v;
            }
        }
    }

    /// Diagonal entries.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n).map(|j| self.data[j * (self.w + 1)]).collect()
    }

    /// True when every off-diagonal entry is zero.
    pub fn is_diagonal(&self) -> bool {
        (0..self.n).all(|c| (1..=self.w).all(|d| self.data[c * (self.w + 1) + d] == 0.0))
    }

    /// `out = self · x`. One sweep over the stored band (a diagonal matrix is a scaling).
    #[inline]
    pub fn matvec(&self, x: &[f64], out: &mut [f64]) {
        assert!(x.len() == self.n && out.len() == self.n);
        if self.w == 0 {
            for ((o, &xj), &m) in out.iter_mut().zip(x).zip(&self.data) {
                *o = m * xj;
            }
            return;
        }
        out.fill(0.0);
        self.add_matvec(x, out);
    }

    /// `out += self · x` (sizes checked by the callers).
    #[inline]
    fn add_matvec(&self, x: &[f64], out: &mut [f64]) {
        let (n, w) = (self.n, self.w);
        for c in 0..n {
            let len = (w + 1).min(n - c);
            let col = &self.data[c * (w + 1)..c * (w + 1) + len];
            let xs = &x[c..c + len];
            let (oc, os) = out[c..c + len].split_first_mut().expect("len >= 1");
            let xc = xs[0];
            for (o, &a) in os.iter_mut().zip(&col[1..]) {
                *o += a * xc;
            }
            *oc += col[0] * xc + dot(&col[1..], &xs[1..]);
        }
    }

    /// `out = self · x + other · y` in one sweep over the band the two matrices share (the
    /// internal forces `K x + C v` of the explicit schemes: each band entry pair and each
    /// vector entry is loaded once instead of twice). Falls back to two products when the
    /// bandwidths differ. Equal to `matvec` of each, summed, to round-off.
    #[inline]
    pub fn matvec_pair(&self, x: &[f64], other: &SymBanded, y: &[f64], out: &mut [f64]) {
        let (n, w) = (self.n, self.w);
        assert!(other.n == n && x.len() == n && y.len() == n && out.len() == n);
        if other.w != w || w == 0 {
            self.matvec(x, out);
            other.add_matvec(y, out);
            return;
        }
        out.fill(0.0);
        for c in 0..n {
            let len = (w + 1).min(n - c);
            let ka = &self.data[c * (w + 1)..c * (w + 1) + len];
            let ca = &other.data[c * (w + 1)..c * (w + 1) + len];
            let xs = &x[c..c + len];
            let ys = &y[c..c + len];
            let (oc, os) = out[c..c + len].split_first_mut().expect("len >= 1");
            let (xc, yc) = (xs[0], ys[0]);
            for ((o, &k), &cc) in os.iter_mut().zip(&ka[1..]).zip(&ca[1..]) {
                *o += k * xc + cc * yc;
            }
            *oc += ka[0] * xc + ca[0] * yc + dot(&ka[1..], &xs[1..]) + dot(&ca[1..], &ys[1..]);
        }
    }

    /// Dense copy.
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }

    /// From a dense symmetric matrix (its lower triangle), with the smallest bandwidth that holds
    /// its nonzeros.
    pub fn from_dense(m: &nalgebra::DMatrix<f64>) -> SymBanded {
        let n = m.nrows();
        let mut w = 0;
        for c in 0..n {
            for r in c..n {
                if m[(r, c)] != 0.0 {
                    w = w.max(r - c);
                }
            }
        }
        let mut out = SymBanded::zeros(n, w);
        for c in 0..n {
            for r in c..n.min(c + w + 1) {
                out.data[c * (w + 1) + r - c] = m[(r, c)];
            }
        }
        out
    }

    /// Cholesky factorisation `L Lᵀ`; `None` when the matrix is not positive definite.
    pub fn cholesky(&self) -> Option<BandedCholesky> {
        let mut f = BandedCholesky {
            n: self.n,
            w: self.w,
            l: vec![0.0; self.data.len()],
            inv_diag: vec![0.0; self.n],
        };
        self.cholesky_into(&mut f).then_some(f)
    }

    /// [`cholesky`](Self::cholesky) into the storage of `f` (a factor of the same size and
    /// bandwidth), allocating nothing: what a solver that refactors its tangent every
    /// iteration uses. False (and `f` unspecified) when the matrix is not positive definite.
    pub fn cholesky_into(&self, f: &mut BandedCholesky) -> bool {
        let (n, w) = (self.n, self.w);
        assert!(
            f.n == n && f.w == w && f.l.len() == self.data.len(),
            "cholesky_into: shapes differ"
        );
        let s = w + 1;
        let l = &mut f.l;
        l.copy_from_slice(&self.data);
        for j in 0..n {
            // Column j: subtract the contributions of columns k < j (k ≥ j - w).
            let k0 = j.saturating_sub(w);
            for k in k0..j {
                let ljk = l[k * s + (j - k)];
                if ljk == 0.0 {
                    continue;
                }
                let last = (k + w).min(n - 1);
                for i in j..=last {
                    let lik = l[k * s + (i - k)];
                    l[j * s + (i - j)] -= lik * ljk;
                }
            }
            let d = l[j * s];
            if !(d.is_finite() && d > 0.0) {
                return false;
            }
            let d = d.sqrt();
            l[j * s] = d;
            let last = (j + w).min(n - 1);
            for i in j + 1..=last {
                l[j * s + (i - j)] /= d;
            }
            f.inv_diag[j] = 1.0 / d;
        }
        true
    }
}

/// `L Lᵀ` of a [`SymBanded`] matrix, `L` lower banded (same storage).
#[derive(Debug, Clone, PartialEq)]
pub struct BandedCholesky {
    n: usize,
    w: usize,
    l: Vec<f64>,
    /// `1 / L_jj` (the sweeps multiply: no division on their critical path).
    inv_diag: Vec<f64>,
}

impl BandedCholesky {
    /// Dimension.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for the 0×0 factor.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Solve `A x = b` in place (`b` becomes `x`): a forward sweep of column updates and a
    /// backward sweep of inner products over the band. No allocation.
    #[inline]
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, w) = (self.n, self.w);
        let s = w + 1;
        assert_eq!(b.len(), n);
        if w == 0 {
            for (bj, &d) in b.iter_mut().zip(&self.inv_diag) {
                *bj *= d * d;
            }
            return;
        }
        // L y = b (column-oriented).
        for c in 0..n {
            let len = s.min(n - c);
            let col = &self.l[c * s..c * s + len];
            let (bc, rest) = b[c..c + len].split_first_mut().expect("len >= 1");
            let y = *bc * self.inv_diag[c];
            *bc = y;
            for (r, &l) in rest.iter_mut().zip(&col[1..]) {
                *r -= l * y;
            }
        }
        // Lᵀ x = y. The term with x_{c+1}, found one column before, is added last: the rest of
        // the inner product does not wait for it, so the sweep's chain of dependent operations
        // is one multiply-add and one multiplication per column instead of the whole product.
        for c in (0..n).rev() {
            let len = s.min(n - c);
            let col = &self.l[c * s..c * s + len];
            let (bc, rest) = b[c..c + len].split_first_mut().expect("len >= 1");
            let near = match (col.get(1), rest.first()) {
                (Some(l), Some(x)) => l * x,
                _ => 0.0,
            };
            let far = if len > 2 {
                dot(&col[2..], &rest[1..])
            } else {
                0.0
            };
            *bc = ((*bc - far) - near) * self.inv_diag[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn spd(n: usize, w: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| {
            let d = i.abs_diff(j);
            if d > w {
                0.0
            } else if d == 0 {
                4.0 + i as f64
            } else {
                -1.0 / (1.0 + d as f64 + 0.1 * (i + j) as f64)
            }
        })
    }

    #[test]
    fn solve_and_product_match_dense() {
        for (n, w) in [(1, 0), (5, 0), (6, 1), (9, 3), (7, 6)] {
            let a = spd(n, w);
            let b = SymBanded::from_dense(&a);
            assert_eq!(b.bandwidth(), w.min(n - 1));
            let x: Vec<f64> = (0..n).map(|j| (j as f64 * 0.7).sin() + 0.3).collect();
            let mut y = vec![0.0; n];
            b.matvec(&x, &mut y);
            let yd = &a * DMatrix::from_column_slice(n, 1, &x);
            for j in 0..n {
                assert!((y[j] - yd[j]).abs() < 1e-12, "matvec n={n} w={w}");
            }
            let f = b.cholesky().expect("SPD");
            f.solve_in_place(&mut y);
            for j in 0..n {
                assert!((y[j] - x[j]).abs() < 1e-12, "solve n={n} w={w}");
            }
        }
    }

    #[test]
    fn the_fused_pair_product_is_the_sum_of_the_products() {
        for (n, wa, wb) in [(1, 0, 0), (6, 0, 0), (8, 2, 2), (9, 3, 1), (12, 11, 11)] {
            let a = SymBanded::from_dense(&spd(n, wa));
            let b = SymBanded::from_dense(&spd(n, wb).map(|v| -0.3 * v));
            let x: Vec<f64> = (0..n).map(|j| (j as f64 * 0.7).sin() + 0.3).collect();
            let y: Vec<f64> = (0..n).map(|j| (j as f64 * 1.3).cos() - 0.2).collect();
            let mut out = vec![f64::NAN; n];
            a.matvec_pair(&x, &b, &y, &mut out);
            let dense = spd(n, wa) * DMatrix::from_column_slice(n, 1, &x)
                - 0.3 * spd(n, wb) * DMatrix::from_column_slice(n, 1, &y);
            for j in 0..n {
                assert!(
                    (out[j] - dense[j]).abs() < 1e-12,
                    "n={n} wa={wa} wb={wb} j={j}"
                );
            }
        }
    }

    #[test]
    fn indefinite_is_refused() {
        let mut a = spd(4, 1);
        a[(2, 2)] = -1.0;
        assert!(SymBanded::from_dense(&a).cholesky().is_none());
    }

    #[test]
    fn combine_widens_the_band() {
        let a = SymBanded::from_dense(&spd(5, 0));
        let b = SymBanded::from_dense(&spd(5, 2));
        let c = a.combine(2.0, &b, -1.0);
        assert_eq!(c.bandwidth(), 2);
        let d = spd(5, 0) * 2.0 - spd(5, 2);
        assert!((c.to_dense() - d).abs().max() < 1e-15);
        // In place: the same sums, no new matrix.
        let mut e = SymBanded::zeros(5, 2);
        e.add_scaled(2.0, &a);
        e.add_scaled(-1.0, &b);
        assert_eq!(e, c);
        e.copy_from(&b);
        assert_eq!(e, b);
    }

    #[test]
    fn cholesky_into_reuses_a_factor_and_equals_cholesky() {
        let a = SymBanded::from_dense(&spd(9, 3));
        let b = SymBanded::from_dense(&spd(9, 3).map(|v| 2.0 * v));
        let mut f = a.cholesky().unwrap();
        assert!(b.cholesky_into(&mut f));
        assert_eq!(f, b.cholesky().unwrap());
        let mut bad = spd(9, 3);
        bad[(4, 4)] = -1.0;
        assert!(!SymBanded::from_dense(&bad).cholesky_into(&mut f));
    }
}
