//! Minimal realisation: the part of a state-space model that its inputs reach and its outputs
//! see, and the eigenvalues of the rest (the hidden modes).
//!
//! A mode that the inputs cannot reach (uncontrollable) or that the outputs do not see
//! (unobservable) is an eigenvalue of `A` that no feedback from those outputs to those inputs
//! moves: `A + B K C` keeps it for every `K`. For a loop analysis this matters twice. The loop's
//! margins are properties of the modes the loop moves, and a hidden mode on the unit circle (a
//! controller's integrator whose output the loop never sees, a double one in a Jordan block) is
//! an eigenvalue whose computed value round-off splits by `√ε ≈ 1e-8`: judged together with the
//! moving modes against a `1e-9` tolerance it makes any margin search report the loop "growing"
//! at once. [`Ss::minreal`] separates the two: the minimal model (same transfer function, every
//! mode moved by feedback), and the hidden eigenvalues, computed from their own block.
//!
//! The method is the orthogonal staircase (block Arnoldi with rank decisions by singular values):
//! an orthonormal basis of the controllable subspace `span{B, AB, A²B, …}` is grown block by block
//! (each new block orthogonalised twice against the basis, its rank decided from its singular
//! values against `tol` times the norm of the shifted `A`); the model restricted to it is the
//! controllable part, the projection on its orthogonal complement holds the uncontrollable modes.
//! The observable part is found the same way on the dual `(Aᵀ, Cᵀ)`. The Krylov sequence uses
//! `A − x₀I` with `x₀` the timebase's zero-frequency point (`0`, or `1` in discrete time), which
//! spans the same subspaces: at high sampling rates a discrete `A` is close to `I`, and the shift
//! keeps the rank decisions relative to the dynamics instead of to the identity. The model is
//! balanced first (an exact diagonal scaling by powers of two), so that states of very different
//! scales do not decide the ranks.
//!
//! # Reference
//! Van Dooren, P. (1981), "The generalized eigenstructure problem in linear system theory", *IEEE
//! Transactions on Automatic Control* 26(1), 111–129 (the staircase form); Varga, A. (1981),
//! "Numerically stable algorithm for standard controllability form determination", *Electronics
//! Letters* 17(2), 74–75; Golub, G. H., Van Loan, C. F. (2013), *Matrix Computations*, 4th ed.,
//! §10.5 (Arnoldi, re-orthogonalisation). python-control's `minreal` (SLICOT `TB01PD`) is the
//! same operation.

use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;

use crate::roots::eigenvalues;
use crate::{LtiError, Ss, Timebase};

/// The default relative tolerance of [`Ss::minreal`]'s rank decisions.
pub const MINREAL_TOL: f64 = 1e-9;

/// A minimal realisation and the modes removed to reach it (see the [module](self) guide).
#[derive(Debug, Clone, PartialEq)]
pub struct Minreal<T: Timebase> {
    /// The controllable and observable part: the same transfer function, every mode of it
    /// moved by output feedback.
    pub sys: Ss<T>,
    /// The eigenvalues of the modes the inputs do not reach.
    pub uncontrollable: Vec<Complex64>,
    /// The eigenvalues of the (reachable) modes the outputs do not see.
    pub unobservable: Vec<Complex64>,
}

impl<T: Timebase> Minreal<T> {
    /// Every hidden eigenvalue (uncontrollable, then unobservable).
    pub fn hidden(&self) -> Vec<Complex64> {
        let mut h = self.uncontrollable.clone();
        h.extend_from_slice(&self.unobservable);
        h
    }
}

impl<T: Timebase> Ss<T> {
    /// The minimal realisation (the part the inputs reach and the outputs see) and the
    /// eigenvalues of the hidden modes, with rank decisions at the relative tolerance `tol`
    /// ([`MINREAL_TOL`] is a good default; it must lie in `(0, 1)`). See the [`minreal`
    /// module](crate::minreal) for the method. The transfer function is unchanged up to
    /// round-off; `D` is kept; the states of the result are orthogonal combinations of the
    /// balanced states of `self`.
    pub fn minreal(&self, tol: f64) -> Result<Minreal<T>, LtiError> {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(LtiError::InvalidArgument {
                what: "Ss::minreal".into(),
                message: format!("tolerance {tol}: expected a number in (0, 1), e.g. 1e-9"),
            });
        }
        let bal = self.balance();
        let x0 = self.timebase().dc_point();
        let (a, b, c) = (bal.a(), bal.b(), bal.c());
        // Controllable part.
        let qc = reachable_basis(a, b, x0, tol);
        let uncontrollable = complement_eigenvalues(a, &qc, "Ss::minreal (uncontrollable part)")?;
        let ac = qc.transpose() * a * &qc;
        let bc = qc.transpose() * b;
        let cc = c * &qc;
        // Observable part of it, on the dual.
        let act = ac.transpose();
        let qo = reachable_basis(&act, &cc.transpose(), x0, tol);
        let unobservable = complement_eigenvalues(&act, &qo, "Ss::minreal (unobservable part)")?;
        let am = qo.transpose() * &ac * &qo;
        let bm = qo.transpose() * &bc;
        let cm = &cc * &qo;
        let sys = Ss::new(am, bm, cm, bal.d().clone(), self.timebase())?;
        Ok(Minreal {
            sys,
            uncontrollable,
            unobservable,
        })
    }
}

/// An orthonormal basis (columns) of `span{B, MB, M²B, …}` with `M = A − x₀I`, grown block by
/// block; a direction counts when its singular value exceeds `tol` times the scale of its
/// block (`‖B‖` for the first, `‖M‖` for the others).
fn reachable_basis(a: &DMatrix<f64>, b: &DMatrix<f64>, x0: f64, tol: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut m = a.clone();
    for i in 0..n {
        m[(i, i)] -= x0;
    }
    let m_norm = m.norm();
    let mut basis: Vec<nalgebra::DVector<f64>> = Vec::with_capacity(n);
    let mut block = b.clone();
    let mut scale = b.norm();
    while basis.len() < n && block.ncols() > 0 && scale > 0.0 {
        // Orthogonalise the block against the basis, twice (Gram–Schmidt with re-orthogonalisation).
        for _ in 0..2 {
            for q in &basis {
                let proj = q.transpose() * &block; // 1 × k
                block -= q * proj;
            }
        }
        let svd = block.clone().svd(true, false);
        let u = svd.u.expect("SVD with U requested");
        let mut added = Vec::new();
        for (j, s) in svd.singular_values.iter().enumerate() {
            if *s > tol * scale && basis.len() + added.len() < n {
                added.push(u.column(j).into_owned());
            }
        }
        if added.is_empty() {
            break;
        }
        // Next block: M times the new directions.
        let k = added.len();
        let mut next = DMatrix::zeros(n, k);
        for (j, q) in added.iter().enumerate() {
            next.set_column(j, &(&m * q));
        }
        basis.extend(added);
        block = next;
        scale = m_norm;
    }
    let mut q = DMatrix::zeros(n, basis.len());
    for (j, v) in basis.iter().enumerate() {
        q.set_column(j, v);
    }
    q
}

/// The eigenvalues of `A` projected on the orthogonal complement of the invariant subspace
/// spanned by the orthonormal columns of `q` (the block `Q⊥ᵀ A Q⊥` of the staircase form).
fn complement_eigenvalues(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    what: &str,
) -> Result<Vec<Complex64>, LtiError> {
    let n = a.nrows();
    let r = q.ncols();
    if r == n {
        return Ok(Vec::new());
    }
    // The complement: eigenvectors of the projector I − Q Qᵀ with eigenvalue 1.
    let p = DMatrix::identity(n, n) - q * q.transpose();
    let eig = SymmetricEigen::new(p);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let mut qp = DMatrix::zeros(n, n - r);
    for (k, &i) in order.iter().take(n - r).enumerate() {
        qp.set_column(k, &eig.eigenvectors.column(i));
    }
    let block = qp.transpose() * a * &qp;
    eigenvalues(&block, what)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Continuous, Discrete};

    /// A fixed orthogonal matrix (a product of Givens rotations), to hide the structure.
    fn rotation(n: usize) -> DMatrix<f64> {
        let mut q = DMatrix::identity(n, n);
        for i in 0..n - 1 {
            let t = 0.3 + 0.7 * i as f64;
            let (s, c) = t.sin_cos();
            let mut g = DMatrix::identity(n, n);
            g[(i, i)] = c;
            g[(i + 1, i + 1)] = c;
            g[(i, i + 1)] = -s;
            g[(i + 1, i)] = s;
            q *= g;
        }
        q
    }

    fn sorted_re(v: &[Complex64]) -> Vec<f64> {
        let mut r: Vec<f64> = v.iter().map(|z| z.re).collect();
        r.sort_by(f64::total_cmp);
        r
    }

    fn rotated<T: Timebase>(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, tb: T) -> Ss<T> {
        let n = a.nrows();
        let q = rotation(n);
        Ss::new(
            q.transpose() * a * &q,
            q.transpose() * b,
            c * &q,
            DMatrix::zeros(1, 1),
            tb,
        )
        .unwrap()
    }

    #[test]
    fn an_uncontrollable_and_an_unobservable_mode_are_removed_and_named() {
        // Modes −1 (reached, seen), −2 (reached, not seen), −3 (not reached, seen).
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-1.0, -2.0, -3.0]));
        let b = DMatrix::from_column_slice(3, 1, &[1.0, 2.0, 0.0]);
        let c = DMatrix::from_row_slice(1, 3, &[4.0, 0.0, 5.0]);
        let sys = rotated(a, b, c, Continuous);
        let m = sys.minreal(MINREAL_TOL).unwrap();
        assert_eq!(m.sys.n_states(), 1);
        assert_eq!(sorted_re(&m.uncontrollable).len(), 1);
        assert!((m.uncontrollable[0].re + 3.0).abs() < 1e-12);
        assert!((m.unobservable[0].re + 2.0).abs() < 1e-12);
        // The transfer function 4·1/(s + 1) is kept.
        for w in [0.0, 0.3, 1.0, 10.0] {
            let s = Complex64::new(0.0, w);
            let g = 4.0 / (s + 1.0);
            let got = m.sys.eval(s)[(0, 0)];
            assert!((got - g).norm() < 1e-12 * g.norm(), "w = {w}: {got} vs {g}");
        }
    }

    #[test]
    fn a_minimal_model_is_kept_whole() {
        // (s + 2)/((s + 1)(s + 3)(s + 5)) in companion form: minimal.
        let a = DMatrix::from_row_slice(3, 3, &[-9.0, -23.0, -15.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let b = DMatrix::from_column_slice(3, 1, &[1.0, 0.0, 0.0]);
        let c = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 2.0]);
        let sys = rotated(a, b, c, Continuous);
        let m = sys.minreal(MINREAL_TOL).unwrap();
        assert_eq!(m.sys.n_states(), 3);
        assert!(m.hidden().is_empty());
        assert_eq!(sorted_re(&m.sys.poles().unwrap()).len(), 3);
    }

    #[test]
    fn a_hidden_double_integrator_at_z_1_comes_out_of_its_own_block() {
        // Discrete, T = 1/4096 s: a reached and seen mode z = 0.999 and a Jordan block at z = 1
        // that the input does not reach (a controller's double integrator the loop never moves).
        let ts = 1.0 / 4096.0;
        let a = DMatrix::from_row_slice(3, 3, &[0.999, 0.0, 0.0, 0.0, 1.0, ts, 0.0, 0.0, 1.0]);
        let b = DMatrix::from_column_slice(3, 1, &[1.0, 0.0, 0.0]);
        let c = DMatrix::from_row_slice(1, 3, &[1.0, 3.0, 7.0]);
        let sys = rotated(a, b, c, Discrete::new(ts).unwrap());
        let m = sys.minreal(MINREAL_TOL).unwrap();
        assert_eq!(m.sys.n_states(), 1);
        assert_eq!(m.uncontrollable.len(), 2);
        for z in &m.uncontrollable {
            assert!((z - Complex64::new(1.0, 0.0)).norm() < 1e-6, "{z}");
        }
        let p = m.sys.poles().unwrap();
        assert!((p[0].re - 0.999).abs() < 1e-12);
        // Feedback moves the minimal mode only: A + k B C of the minimal model.
        let k = -0.5;
        let closed = m.sys.a() + m.sys.b() * m.sys.c() * k;
        assert!((closed[(0, 0)] - (0.999 + k)).abs() < 1e-12);
    }

    #[test]
    fn a_bad_tolerance_is_refused() {
        let sys = Ss::new(
            DMatrix::from_element(1, 1, -1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Continuous,
        )
        .unwrap();
        for tol in [0.0, -1.0, 1.0, f64::NAN] {
            assert!(sys.minreal(tol).is_err(), "{tol}");
        }
    }
}
