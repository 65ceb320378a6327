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
use crate::hysteresis::Hysteresis;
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

    /// Internal forces `r = K x + C v + Σ_e (h_e(u_e) + c_e u̇_e)` (assembled), stepping every
    /// law at the deformations of `x` (trial + commit), with the element deformations,
    /// hysteretic and total forces.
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
        match (&self.small, &mut self.rayleigh) {
            (Some(s), _) => s.k.matvec_pair(x, &s.c, v, r),
            (None, Some(ry)) => {
                let n = r.len();
                let b_k = ry.b_k;
                {
                    let (xv, x, v) = (&mut ry.xv[..n], &x[..n], &v[..n]);
                    for j in 0..n {
                        xv[j] = x[j] + b_k * v[j];
                    }
                }
                self.k.matvec(&ry.xv, r);
                if ry.a_m_mass.len() == n {
                    for ((rj, am), vj) in r.iter_mut().zip(&ry.a_m_mass).zip(v) {
                        *rj += am * vj;
                    }
                } else {
                    self.mass.matvec(v, &mut ry.mv);
                    for (rj, mv) in r.iter_mut().zip(&ry.mv) {
                        *rj += ry.a_m * mv;
                    }
                }
            }
            (None, None) => self.k.matvec_pair(x, &self.c, v, r),
        }
        for (q, e) in self.elements.iter_mut().enumerate() {
            let u = e.deformation(x);
            let rate = e.deformation(v);
            let h = e.law.step(u);
            let f = h + e.c * rate;
            let nodal = f + e.c_rayleigh * rate;
            r[e.i] += nodal;
            if let Some(j) = e.j {
                r[j] -= nodal;
            }
            drift[q] = u;
            hforce[q] = h;
            sforce[q] = f;
        }
    }
    /// Element forces `h + c u̇` at the rates of `v`.
    #[inline]
    fn element_forces(&self, v: &[f64], hforce: &[f64], out: &mut [f64]) {
        for (q, e) in self.elements.iter().enumerate() {
            out[q] = hforce[q] + e.c * e.deformation(v);
        }
    }
    /// Element deformations at `x`.
    fn drifts(&self, x: &[f64], out: &mut [f64]) {
        for (q, e) in self.elements.iter().enumerate() {
            out[q] = e.deformation(x);
        }
    }
    fn reset_laws(&mut self) {
        for e in &mut self.elements {
            e.law.reset();
        }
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

    /// Trial (not committed) nodal internal forces without damping, `K x + Σ h_e`, and the
    /// tangent `K + Σ k_t,e` written into `kt` in place (same bandwidth as `K_0`).
    fn trial_static(&mut self, x: &[f64], fs: &mut [f64], kt: &mut SymBanded, hforce: &mut [f64]) {
        self.k.matvec(x, fs);
        kt.copy_from(&self.k);
        for (q, e) in self.elements.iter_mut().enumerate() {
            let (h, t) = e.law.trial(e.deformation(x));
            fs[e.i] += h;
            if let Some(j) = e.j {
                fs[j] -= h;
            }
            kt.add_element(e.i, e.j, t);
            hforce[q] = h;
        }
    }
    fn commit_laws(&mut self) {
        for e in &mut self.elements {
            e.law.commit();
        }
    }
    fn revert_laws(&mut self) {
        for e in &mut self.elements {
            e.law.revert();
        }
    }
    #[inline]
    fn damping_product(&self, v: &[f64], out: &mut [f64]) {
        self.c_total.matvec(v, out);
    }
    fn effective_tangent(&self, kt: &SymBanded, a0: f64, a1: f64, out: &mut SymBanded) {
        out.copy_from(kt);
        out.add_scaled(a1, &self.c_total);
        out.add_scaled(a0, &self.mass);
    }
    /// Banded Cholesky into `f`'s storage. A small model's tangent is refactored banded too
    /// (the first time, `f`'s dense inverse is replaced by a banded factor): it is solved once
    /// per factorisation, and the dense inverse would cost `n` solves to form.
    fn refactor(&self, m: &SymBanded, f: &mut MatrixFactor) -> bool {
        match f {
            MatrixFactor::Banded(b) => m.cholesky_into(b),
            MatrixFactor::Small(_) => match m.cholesky() {
                Some(b) => {
                    *f = MatrixFactor::Banded(b);
                    true
                }
                None => false,
            },
        }
    }
    fn effective_diagonal_max(&self, a0: f64, a1: f64) -> f64 {
        let (md, cd, kd) = (
            self.mass.diagonal(),
            self.c_total.diagonal(),
            self.k0.diagonal(),
        );
        (0..self.dofs())
            .map(|j| a0 * md[j] + a1 * cd[j] + kd[j])
            .fold(0.0, f64::max)
    }
    /// Estimated from the diagonals, `max_j M_jj g / K0_jj` (1 m when no diagonal stiffness is
    /// positive). Smaller than the static displacement of a chain of DOFs (whose storeys'
    /// displacements add up); the convergence test is then stricter at small amplitudes.
    fn displacement_scale(&self) -> f64 {
        let size = self
            .mass
            .diagonal()
            .iter()
            .zip(&self.k0.diagonal())
            .filter(|(_, k)| **k > 0.0)
            .map(|(m, k)| m * crate::integrators::newmark::G / k)
            .fold(0.0, f64::max);
        if size > 0.0 { size } else { 1.0 }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::building::RayleighSpec;
    use crate::hysteresis::HysteresisSpec;
    use crate::matrices::{ElementSpec, MatrixInput, MatrixSpec};

    /// A chain of `n` DOFs, each linked to its next three neighbours, with Rayleigh damping,
    /// a full or lumped mass and two bilinear elements.
    fn chain(n: usize, full_mass: bool) -> MatrixSpec {
        let mut k = Vec::new();
        let mut m = Vec::new();
        for j in 0..n {
            k.push((j, j, 8e5 + 1e4 * j as f64));
            m.push((j, j, 1000.0 + 10.0 * j as f64));
            for d in 1..=3 {
                if j + d < n {
                    k.push((j + d, j, -1e5 / d as f64));
                    if full_mass && d == 1 {
                        m.push((j + 1, j, 50.0));
                    }
                }
            }
        }
        let element = |i: usize, j: usize| ElementSpec {
            dofs: vec![i, j],
            damping: 30.0,
            hysteresis: HysteresisSpec::Bilinear {
                k0: 4e4,
                dy: 0.001,
                k2_ratio: 0.1,
            },
        };
        MatrixSpec {
            mass: MatrixInput::Triplets {
                size: n,
                entries: m,
            },
            stiffness: MatrixInput::Triplets {
                size: n,
                entries: k,
            },
            damping: None,
            rayleigh: Some(RayleighSpec::Coefficients {
                alpha: 0.2,
                beta: 2e-3,
            }),
            modal_damping: None,
            influence: None,
            interface_dof: 0,
            interface_ground_mass: 0.0,
            elements: vec![element(1, 0), element(n - 1, n - 3)],
        }
    }

    fn state(n: usize, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|j| 1e-3 * (0.7 * j as f64 + phase).sin())
            .collect()
    }

    /// The internal forces of `b` and of the same structure on the general banded path
    /// (`K x + C v` by `matvec_pair`), at a few states; largest difference over largest force.
    fn against_general_path(mut b: MatrixStructure) -> f64 {
        let mut g = b.clone();
        g.small = None;
        g.rayleigh = None;
        for e in &mut g.elements {
            e.c_rayleigh = 0.0;
        }
        let (n, ne) = (b.dofs(), b.elements());
        let (mut r1, mut r2) = (vec![0.0; n], vec![0.0; n]);
        let mut ch = vec![vec![0.0; ne]; 6];
        let mut worst: f64 = 0.0;
        for step in 0..5 {
            let (x, v) = (state(n, step as f64), state(n, 2.0 * step as f64 + 1.0));
            let (c1, c2) = ch.split_at_mut(3);
            let [d1, h1, s1] = c1 else { unreachable!() };
            let [d2, h2, s2] = c2 else { unreachable!() };
            b.element_pass(&x, &v, &mut r1, d1, h1, s1);
            g.element_pass(&x, &v, &mut r2, d2, h2, s2);
            let scale = r2.iter().fold(0.0f64, |m, r| m.max(r.abs()));
            for j in 0..n {
                worst = worst.max((r1[j] - r2[j]).abs() / scale);
            }
            assert_eq!(s1, s2, "element forces");
        }
        worst
    }

    #[test]
    fn the_rayleigh_product_is_the_two_band_product() {
        for full in [false, true] {
            let b = MatrixStructure::from_spec(&chain(20, full)).unwrap();
            assert!(b.rayleigh.is_some() && b.small.is_none());
            let d = against_general_path(b);
            assert!(d < 1e-13, "full mass {full}: {d:e}");
        }
    }

    #[test]
    fn small_models_take_the_dense_path_with_the_same_results() {
        for full in [false, true] {
            let b = MatrixStructure::from_spec(&chain(6, full)).unwrap();
            assert!(b.small.is_some() && b.rayleigh.is_none());
            assert_eq!(b.small.as_ref().unwrap().m.is_some(), full);
            let d = against_general_path(b.clone());
            assert!(d < 1e-13, "full mass {full}: {d:e}");
            // The dense inverse solves as the banded factor does.
            let a = b.combination(1.0, 5e-4, 2.5e-7);
            let f = a.cholesky().unwrap();
            let MatrixFactor::Small(inv) = b.factor(&a).unwrap() else {
                panic!("a 6-DOF model has a dense factor");
            };
            let rhs = state(6, 0.3);
            let (mut x1, mut x2) = (rhs.clone(), rhs.clone());
            f.solve_in_place(&mut x1);
            MatrixStructure::solve(&MatrixFactor::Small(inv), &mut x2);
            for (p, q) in x1.iter().zip(&x2) {
                assert!((p - q).abs() <= 1e-13 * p.abs().max(1e-9), "{p} vs {q}");
            }
            // Mass solve and product are inverse to each other on the dense path too.
            let mut y = vec![0.0; 6];
            b.mass_product(&rhs, &mut y);
            b.mass_solve(&mut y);
            for (p, q) in rhs.iter().zip(&y) {
                assert!((p - q).abs() <= 1e-15, "{p} vs {q}");
            }
        }
        assert!(
            MatrixStructure::from_spec(&chain(SMALL_MAX_DOFS + 1, false))
                .unwrap()
                .small
                .is_none()
        );
    }
}
