//! [`Operators`] of a [`MatrixStructure`]: banded matrices ([`crate::banded`]), and for small
//! models (n ≤ [`SMALL_MAX_DOFS`]) dense fixed-size arrays with precomputed inverses
//! ([`SmallDense`]), chosen automatically by the size.
//!
//! A banded sweep over a 3 × 3 matrix spends most of its time on loop control and slicing; the
//! dense path of a small model is one fixed-size array per matrix, held in the structure (no
//! heap access beyond the state vectors), its solves are products with inverses computed once
//! from the Cholesky factor (which also checks positive definiteness), `n²` multiplications each.

use crate::banded::{BandedCholesky, SymBanded};
use crate::error::StructureError;
use crate::integrators::{Operators, central_limit, kr_limit};
use crate::matrices::model::MatrixStructure;

/// Largest number of DOFs for the dense path of the matrix form ([`SmallDense`]).
pub const SMALL_MAX_DOFS: usize = 8;

/// A dense `n × n` matrix with `n ≤` [`SMALL_MAX_DOFS`], in a fixed-size array (entries past `n`
/// are zero). A product costs `n²` multiplications and allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct SmallDense {
    n: usize,
    a: [[f64; SMALL_MAX_DOFS]; SMALL_MAX_DOFS],
}

impl SmallDense {
    /// Dense copy of a banded matrix; `None` above [`SMALL_MAX_DOFS`].
    pub fn from_banded(m: &SymBanded) -> Option<Self> {
        let n = m.len();
        if n > SMALL_MAX_DOFS {
            return None;
        }
        let mut a = [[0.0; SMALL_MAX_DOFS]; SMALL_MAX_DOFS];
        for (i, row) in a.iter_mut().enumerate().take(n) {
            for (j, v) in row.iter_mut().enumerate().take(n) {
                *v = m.get(i, j);
            }
        }
        Some(SmallDense { n, a })
    }

    /// The inverse of a symmetric positive-definite banded matrix from its Cholesky factor
    /// (column `j` solves `m x = e_j`); `None` above [`SMALL_MAX_DOFS`].
    pub fn inverse(f: &BandedCholesky) -> Option<Self> {
        let n = f.len();
        if n > SMALL_MAX_DOFS {
            return None;
        }
        let mut a = [[0.0; SMALL_MAX_DOFS]; SMALL_MAX_DOFS];
        let mut e = [0.0; SMALL_MAX_DOFS];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            f.solve_in_place(&mut e[..n]);
            for i in 0..n {
                a[i][j] = e[i];
            }
        }
        Some(SmallDense { n, a })
    }

    /// Dimension.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for the 0×0 matrix.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// `out = self · x`.
    #[inline]
    pub fn matvec(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let (x, out) = (&x[..n], &mut out[..n]);
        for (o, row) in out.iter_mut().zip(&self.a) {
            *o = dot(&row[..n], x);
        }
    }

    /// `b ← self · b` (a solve with a precomputed inverse).
    #[inline]
    pub fn apply_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        let mut t = [0.0; SMALL_MAX_DOFS];
        t[..n].copy_from_slice(&b[..n]);
        self.matvec(&t[..n], b);
    }

    /// `out = self · x + other · y` (the internal forces `K x + C v`).
    #[inline]
    pub fn matvec_pair(&self, x: &[f64], other: &SmallDense, y: &[f64], out: &mut [f64]) {
        let n = self.n;
        let (x, y, out) = (&x[..n], &y[..n], &mut out[..n]);
        for ((o, ka), ca) in out.iter_mut().zip(&self.a).zip(&other.a) {
            *o = dot(&ka[..n], x) + dot(&ca[..n], y);
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(u, v)| u * v).sum()
}

/// The dense copies of a small model's matrices ([`SMALL_MAX_DOFS`] DOFs at most).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Small {
    /// Linear stiffness `K`.
    pub k: SmallDense,
    /// Linear damping `C`.
    pub c: SmallDense,
    /// `M` and `M⁻¹` (a full mass; a lumped one is a scaling).
    pub m: Option<(SmallDense, SmallDense)>,
}

impl Small {
    /// For `n ≤` [`SMALL_MAX_DOFS`]; `None` above.
    pub fn new(
        k: &SymBanded,
        c: &SymBanded,
        mass: &SymBanded,
        mass_factor: &BandedCholesky,
        lumped: bool,
    ) -> Option<Self> {
        let m = if lumped {
            None
        } else {
            Some((
                SmallDense::from_banded(mass)?,
                SmallDense::inverse(mass_factor)?,
            ))
        };
        Some(Small {
            k: SmallDense::from_banded(k)?,
            c: SmallDense::from_banded(c)?,
            m,
        })
    }
}

/// A precomputed factorisation of an effective matrix of the matrix form: the banded Cholesky
/// factor, or for a small model ([`SMALL_MAX_DOFS`] DOFs at most) the dense inverse.
// The dense inverse is held inline (520 bytes): its solve then reads no heap memory.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixFactor {
    /// `L Lᵀ`, banded.
    Banded(BandedCholesky),
    /// The inverse, dense.
    Small(SmallDense),
}

impl Operators for MatrixStructure {
    type Matrix = SymBanded;
    type Factor = MatrixFactor;

    fn dofs(&self) -> usize {
        MatrixStructure::dofs(self)
    }
    fn interface(&self) -> usize {
        MatrixStructure::interface(self)
    }
    fn elements(&self) -> usize {
        MatrixStructure::elements(self)
    }
    fn ground_load(&self) -> &[f64] {
        &self.ground_load
    }

    #[inline]
    fn element_pass(
        &mut self,
        x: &[f64],
        v: &[f64],
        r: &mut [f64],
        drift: &mut [f64],
        hforce: &mut [f64],
        sforce: &mut [f64],
    ) {
        MatrixStructure::element_pass(self, x, v, r, drift, hforce, sforce);
    }
    #[inline]
    fn element_forces(&self, v: &[f64], hforce: &[f64], out: &mut [f64]) {
        MatrixStructure::element_forces(self, v, hforce, out);
    }
    fn drifts(&self, x: &[f64], out: &mut [f64]) {
        MatrixStructure::drifts(self, x, out);
    }
    fn reset_laws(&mut self) {
        MatrixStructure::reset(self);
    }

    #[inline]
    fn accelerations(&self, ground_acc: f64, interface_force: f64, r: &[f64], a: &mut [f64]) {
        let n = a.len();
        let (g, r) = (&self.ground_load[..n], &r[..n]);
        for j in 0..n {
            a[j] = g[j] * ground_acc - r[j];
        }
        a[MatrixStructure::interface(self)] += interface_force;
        self.mass_solve(a);
    }
    #[inline]
    fn mass_solve(&self, b: &mut [f64]) {
        MatrixStructure::mass_solve(self, b);
    }
    #[inline]
    fn mass_product(&self, x: &[f64], out: &mut [f64]) {
        match &self.small {
            Some(Small {
                m: Some((m, _)), ..
            }) => m.matvec(x, out),
            _ => self.mass.matvec(x, out),
        }
    }

    fn combination(&self, mu: f64, c: f64, k: f64) -> SymBanded {
        self.mass
            .combine(mu, &self.c_total.combine(c, &self.k0, k), 1.0)
    }
    fn combine(x: &SymBanded, a: f64, y: &SymBanded, b: f64) -> SymBanded {
        x.combine(a, y, b)
    }
    fn factor(&self, m: &SymBanded) -> Option<MatrixFactor> {
        let f = m.cholesky()?;
        Some(match SmallDense::inverse(&f) {
            Some(inv) => MatrixFactor::Small(inv),
            None => MatrixFactor::Banded(f),
        })
    }
    #[inline]
    fn product(m: &SymBanded, x: &[f64], out: &mut [f64]) {
        m.matvec(x, out);
    }
    #[inline]
    fn solve(f: &MatrixFactor, b: &mut [f64]) {
        match f {
            MatrixFactor::Banded(f) => f.solve_in_place(b),
            MatrixFactor::Small(inv) => inv.apply_in_place(b),
        }
    }

    fn check_central_limit(&self, dt: f64, method: &'static str) -> Result<(), StructureError> {
        central_limit(self.omega_max(&self.k_max)?, dt, method)
    }
    fn check_kr_limit(
        &self,
        dt: f64,
        rho_inf: f64,
        method: &'static str,
    ) -> Result<(), StructureError> {
        kr_limit(
            self.stiffening,
            || self.omega_max(&self.k0),
            dt,
            rho_inf,
            method,
        )
    }
}
