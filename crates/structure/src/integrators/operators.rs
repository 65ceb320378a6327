//! The seam between the time integrators and the storage of a structure's matrices:
//! [`Operators`].
//!
//! Each real-time scheme ([`super::Cr`], [`super::KrAlpha`], [`super::CentralDifference`],
//! [`super::ExplicitNewmark`]) is written once, generic over what it needs of the structure: the
//! internal-force pass over its elements, products and solves with the mass matrix, and products
//! and precomputed factorisations of combinations `μ M + c C + k K_0` (the effective matrices the
//! schemes invert). The offline implicit Newmark solver (`newmark.rs`) is written once on the
//! same seam: it adds the laws' trial (static forces and the tangent `K_t`, assembled into the
//! storage's own matrix), the effective tangent `K_t + a_1 C + a_0 M` assembled in place, and its
//! refactorisation every Newton iteration without allocating. Two storages implement it:
//!
//! | storage | type | file |
//! |---|---|---|
//! | tridiagonal (shear building, diagonal mass) | [`crate::ShearBuilding`] | `integrators/operators.rs` (this file) |
//! | banded, with a dense path for n ≤ [`crate::matrices::SMALL_MAX_DOFS`] (matrix form) | [`crate::MatrixStructure`] | `matrices/operators.rs` |
//!
//! A new storage (e.g. sparse) is one more implementation of the trait, in one file.

use crate::error::StructureError;
use crate::hysteresis::Hysteresis;
use crate::model::ShearBuilding;
use crate::tridiagonal::{Tridiagonal, TridiagonalFactor};
use std::fmt::Debug;

/// What a time integrator needs of a structure: its elements and its matrices `M`, `C` (with
/// the element dashpots) and `K_0` (initial stiffness, with the elements), in some storage.
///
/// Every method used while stepping (`element_pass` … `solve`, and the implicit solver's
/// `trial_static` … `refactor`) allocates nothing; the explicit schemes' have a fixed cost. The
/// constructors of matrices and factors (`combination`, `combine`, `factor`) run once, when a
/// scheme is built.
pub trait Operators: Clone + Send + Debug {
    /// A symmetric matrix in this storage.
    type Matrix: Clone + Send + Debug;
    /// A precomputed factorisation (or inverse) of a symmetric positive-definite [`Self::Matrix`].
    type Factor: Clone + Send + Debug;

    /// Number of DOFs.
    fn dofs(&self) -> usize;
    /// The interface DOF.
    fn interface(&self) -> usize;
    /// Number of entries of the per-element channels (drifts, forces).
    fn elements(&self) -> usize;
    /// Load per unit ground acceleration (N per m/s²).
    fn ground_load(&self) -> &[f64];

    /// Steps every law at the deformations of `x` (trial + commit) and fills the nodal internal
    /// forces `r = r(x, v)` (linear part, elements and dashpots at the rates of `v`) and the
    /// element deformations, hysteretic and total forces.
    fn element_pass(
        &mut self,
        x: &[f64],
        v: &[f64],
        r: &mut [f64],
        drift: &mut [f64],
        hforce: &mut [f64],
        sforce: &mut [f64],
    );
    /// Element forces (hysteretic + viscous) at the rates of `v`.
    fn element_forces(&self, v: &[f64], hforce: &[f64], out: &mut [f64]);
    /// Element deformations at `x`.
    fn drifts(&self, x: &[f64], out: &mut [f64]);
    /// Every law back to its virgin state.
    fn reset_laws(&mut self);

    /// `a = M⁻¹ (p - r)` with `p = ground_load d̈ + e_i f_ext` (the explicit mass solve).
    fn accelerations(&self, ground_acc: f64, interface_force: f64, r: &[f64], a: &mut [f64]);
    /// `b ← M⁻¹ b`.
    fn mass_solve(&self, b: &mut [f64]);
    /// `out = M x`.
    fn mass_product(&self, x: &[f64], out: &mut [f64]);

    /// `μ M + (c C + k K_0)`.
    fn combination(&self, mu: f64, c: f64, k: f64) -> Self::Matrix;
    /// `a·x + b·y`.
    fn combine(x: &Self::Matrix, a: f64, y: &Self::Matrix, b: f64) -> Self::Matrix;
    /// Factorise once; `None` when the matrix is not positive definite.
    fn factor(&self, m: &Self::Matrix) -> Option<Self::Factor>;
    /// `out = m x`.
    fn product(m: &Self::Matrix, x: &[f64], out: &mut [f64]);
    /// `b ← m⁻¹ b` with the factor of `m`.
    fn solve(f: &Self::Factor, b: &mut [f64]);

    /// The laws' trial at the deformations of `x` (from the committed state; nothing
    /// committed): the static internal forces `r_s = K x + Σ_e h_e(u_e)` into `fs`, the tangent
    /// stiffness `K_t = K + Σ_e k_t,e` into `kt` (overwritten in place; `kt` has the storage of
    /// `combination(0, 0, 1)`), and each element's hysteretic force.
    fn trial_static(
        &mut self,
        x: &[f64],
        fs: &mut [f64],
        kt: &mut Self::Matrix,
        hforce: &mut [f64],
    );
    /// Accept every law's trial.
    fn commit_laws(&mut self);
    /// Discard every law's trial.
    fn revert_laws(&mut self);
    /// `out = C v` (the damping with the element dashpots).
    fn damping_product(&self, v: &[f64], out: &mut [f64]);
    /// `out ← kt + a1 C + a0 M` in place (`out` has the storage of `combination(a0, a1, 1)`):
    /// the effective tangent of an implicit step.
    fn effective_tangent(&self, kt: &Self::Matrix, a0: f64, a1: f64, out: &mut Self::Matrix);
    /// Factorise `m` into `f` (a factor of a matrix of the same storage), reusing its memory;
    /// false (and `f` unspecified) when `m` is not positive definite. For a matrix solved once
    /// per factorisation (a Newton tangent), unlike [`factor`](Self::factor)'s.
    fn refactor(&self, m: &Self::Matrix, f: &mut Self::Factor) -> bool;
    /// `max_j (a0 M_jj + a1 C_jj + K0_jj)`: the scale of the effective stiffness.
    fn effective_diagonal_max(&self, a0: f64, a1: f64) -> f64;
    /// The structure's displacement scale (m) for relative convergence tests: its static
    /// displacement under a 1 g lateral load (see each storage for how it is estimated).
    fn displacement_scale(&self) -> f64;

    /// Refuse `ω_max Δt > 2` (central difference, explicit Newmark), `ω_max` of the linearised
    /// model with each law at its largest tangent.
    fn check_central_limit(&self, dt: f64, method: &'static str) -> Result<(), StructureError>;
    /// Refuse a step where CR / KR-α lose their unconditional stability (a law that stiffens
    /// beyond its initial stiffness).
    fn check_kr_limit(
        &self,
        dt: f64,
        rho_inf: f64,
        method: &'static str,
    ) -> Result<(), StructureError>;
}

/// A shear building: diagonal mass, tridiagonal damping and stiffness (Thomas factorisations).
impl Operators for ShearBuilding {
    type Matrix = Tridiagonal;
    type Factor = TridiagonalFactor;

    fn dofs(&self) -> usize {
        ShearBuilding::dofs(self)
    }
    fn interface(&self) -> usize {
        ShearBuilding::interface(self)
    }
    fn elements(&self) -> usize {
        ShearBuilding::elements(self)
    }
    fn ground_load(&self) -> &[f64] {
        &self.ground_load
    }

    /// The fused element pass of the explicit schemes: steps every law at the deformations of
    /// `x` (trial + commit), adds the viscous forces at the rates of `v`, and fills the nodal
    /// internal forces `r = r_h(x) + C v` (element dashpots, `b_K K_0` and `a_M M`), the element
    /// deformations, hysteretic forces and total forces. One pass over the elements.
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
        let n = self.n;
        let ns = self.storeys.len();
        let l0 = usize::from(self.base.is_some());
        assert!(
            x.len() == n
                && v.len() == n
                && r.len() == n
                && self.a_m_mass.len() == n
                && drift.len() >= l0 + ns
                && hforce.len() >= l0 + ns
                && sforce.len() >= l0 + ns
                && ns + 1 == n
        );
        r[0] = self.a_m_mass[0] * v[0];
        if let Some(b) = &mut self.base {
            let h = b.law.step(x[0]);
            let f = h + b.c * v[0];
            r[0] += f;
            drift[0] = x[0];
            hforce[0] = h;
            sforce[0] = f;
        }
        let (drift_s, hforce_s, sforce_s) = (
            &mut drift[l0..l0 + ns],
            &mut hforce[l0..l0 + ns],
            &mut sforce[l0..l0 + ns],
        );
        for (j, s) in self.storeys.iter_mut().enumerate() {
            let d = x[j + 1] - x[j];
            let h = s.law.step(d);
            let f = h + s.c * (v[j + 1] - v[j]);
            r[j] -= f;
            r[j + 1] = self.a_m_mass[j + 1] * v[j + 1] + f;
            drift_s[j] = d;
            hforce_s[j] = h;
            sforce_s[j] = f;
        }
        let l = l0 + ns;
        for (q, (dof, g)) in self.ground_links.iter_mut().enumerate() {
            let h = g.law.step(x[*dof]);
            let f = h + g.c * v[*dof];
            r[*dof] += f;
            drift[l + q] = x[*dof];
            hforce[l + q] = h;
            sforce[l + q] = f;
        }
    }
    /// Element forces: hysteretic + viscous (`c·` deformation rate).
    #[inline]
    fn element_forces(&self, v: &[f64], hforce: &[f64], out: &mut [f64]) {
        let mut l = 0;
        if let Some(b) = &self.base {
            out[0] = hforce[0] + b.c * v[0];
            l = 1;
        }
        for (j, s) in self.storeys.iter().enumerate() {
            out[l + j] = hforce[l + j] + s.c * (v[j + 1] - v[j]);
        }
        l += self.storeys.len();
        for (q, (dof, g)) in self.ground_links.iter().enumerate() {
            out[l + q] = hforce[l + q] + g.c * v[*dof];
        }
    }
    /// Element deformations at `x` (same order as the per-storey arrays).
    fn drifts(&self, x: &[f64], out: &mut [f64]) {
        let mut l = 0;
        if self.base.is_some() {
            out[0] = x[0];
            l = 1;
        }
        for j in 0..self.storeys.len() {
            out[l + j] = x[j + 1] - x[j];
        }
        l += self.storeys.len();
        for (q, (dof, _)) in self.ground_links.iter().enumerate() {
            out[l + q] = x[*dof];
        }
    }
    /// Back to the virgin state.
    fn reset_laws(&mut self) {
        self.for_each_law(|h| h.reset());
    }

    #[inline]
    fn accelerations(&self, ground_acc: f64, interface_force: f64, r: &[f64], a: &mut [f64]) {
        let n = a.len();
        let (r, gl, im) = (&r[..n], &self.ground_load[..n], &self.inv_mass[..n]);
        for j in 0..n {
            a[j] = (gl[j] * ground_acc - r[j]) * im[j];
        }
        let i = ShearBuilding::interface(self);
        a[i] += interface_force * im[i];
    }
    #[inline]
    fn mass_solve(&self, b: &mut [f64]) {
        for (bj, im) in b.iter_mut().zip(&self.inv_mass) {
            *bj *= im;
        }
    }
    #[inline]
    fn mass_product(&self, x: &[f64], out: &mut [f64]) {
        for ((o, xj), m) in out.iter_mut().zip(x).zip(&self.mass) {
            *o = m * xj;
        }
    }

    fn combination(&self, mu: f64, c: f64, k: f64) -> Tridiagonal {
        let mut a = self.c.combine(c, &self.k0, k);
        for (d, m) in a.diag.iter_mut().zip(&self.mass) {
            *d += mu * m;
        }
        a
    }
    fn combine(x: &Tridiagonal, a: f64, y: &Tridiagonal, b: f64) -> Tridiagonal {
        x.combine(a, y, b)
    }
    fn factor(&self, m: &Tridiagonal) -> Option<TridiagonalFactor> {
        m.factor()
    }
    #[inline]
    fn product(m: &Tridiagonal, x: &[f64], out: &mut [f64]) {
        m.matvec(x, out);
    }
    #[inline]
    fn solve(f: &TridiagonalFactor, b: &mut [f64]) {
        f.solve_in_place(b);
    }

    /// Hysteretic nodal forces and tangent stiffness matrix at `x` (trial, not committed).
    fn trial_static(
        &mut self,
        x: &[f64],
        fh: &mut [f64],
        kt: &mut Tridiagonal,
        hforce: &mut [f64],
    ) {
        fh.fill(0.0);
        kt.diag.fill(0.0);
        kt.off.fill(0.0);
        let mut l = 0;
        if let Some(b) = &mut self.base {
            let (f, k) = b.law.trial(x[0]);
            fh[0] += f;
            kt.diag[0] += k;
            hforce[0] = f;
            l = 1;
        }
        for (j, s) in self.storeys.iter_mut().enumerate() {
            let (f, k) = s.law.trial(x[j + 1] - x[j]);
            fh[j + 1] += f;
            fh[j] -= f;
            kt.add_element(j, k);
            hforce[l + j] = f;
        }
        l += self.storeys.len();
        for (q, (dof, g)) in self.ground_links.iter_mut().enumerate() {
            let (f, k) = g.law.trial(x[*dof]);
            fh[*dof] += f;
            kt.diag[*dof] += k;
            hforce[l + q] = f;
        }
    }
    /// Commit every law's trial state.
    fn commit_laws(&mut self) {
        self.for_each_law(|h| h.commit());
    }
    /// Revert every law's trial state.
    fn revert_laws(&mut self) {
        self.for_each_law(|h| h.revert());
    }
    #[inline]
    fn damping_product(&self, v: &[f64], out: &mut [f64]) {
        self.c.matvec(v, out);
    }
    fn effective_tangent(&self, kt: &Tridiagonal, a0: f64, a1: f64, out: &mut Tridiagonal) {
        out.assign_sum(kt, a1, &self.c, a0, &self.mass);
    }
    fn refactor(&self, m: &Tridiagonal, f: &mut TridiagonalFactor) -> bool {
        m.factor_into(f)
    }
    fn effective_diagonal_max(&self, a0: f64, a1: f64) -> f64 {
        (0..ShearBuilding::dofs(self))
            .map(|j| a0 * self.mass[j] + a1 * self.c.diag[j] + self.k0.diag[j])
            .fold(0.0, f64::max)
    }
    /// `‖K₀⁻¹ M 1 g‖∞` by a tridiagonal solve (1 m if `K₀` is singular).
    fn displacement_scale(&self) -> f64 {
        let mut d: Vec<f64> = self.mass.iter().map(|m| m * super::newmark::G).collect();
        match self.k0.factor() {
            Some(f) => {
                f.solve_in_place(&mut d);
                let s = super::newmark::norm_inf(&d);
                if s.is_finite() && s > 0.0 { s } else { 1.0 }
            }
            None => 1.0,
        }
    }

    fn check_central_limit(&self, dt: f64, method: &'static str) -> Result<(), StructureError> {
        super::check_central_limit(self, dt, method)
    }
    fn check_kr_limit(
        &self,
        dt: f64,
        rho_inf: f64,
        method: &'static str,
    ) -> Result<(), StructureError> {
        super::check_kr_limit(self, dt, rho_inf, method)
    }
}
