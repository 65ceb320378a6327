//! [`ShearBuilding`]: a built shear building with the state of its hysteresis laws, shared by
//! all integrators.

use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::hysteresis::{Hysteresis, HysteresisLaw, HysteresisSpec};
use crate::tridiagonal::Tridiagonal;

/// One element: a law in parallel with a viscous coefficient (dashpot + Rayleigh `b_K k0`).
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub law: HysteresisLaw,
    pub c: f64,
}

/// A shear building ready to be stepped: masses, elements with their hysteresis state, the
/// tridiagonal initial stiffness and damping matrices and the load vectors.
///
/// Element order in every per-storey array: base storey (if present), storeys `0..n-1`
/// (storey `j` between masses `j` and `j+1`), ground links (in spec order).
/// The viscous part of an element force is its dashpot plus the stiffness-proportional Rayleigh
/// term `b_K k0`; the mass-proportional Rayleigh term `a_M m_j ẋ_j` acts on each mass and belongs
/// to no storey.
#[derive(Debug, Clone)]
pub struct ShearBuilding {
    n: usize,
    interface: usize,
    pub(crate) mass: Vec<f64>,
    pub(crate) inv_mass: Vec<f64>,
    /// Load per unit ground acceleration, `-(m_j + [j = i] m_g)`.
    pub(crate) ground_load: Vec<f64>,
    base: Option<Element>,
    storeys: Vec<Element>,
    ground_links: Vec<(usize, Element)>,
    /// Initial stiffness matrix.
    pub(crate) k0: Tridiagonal,
    /// Largest-tangent stiffness matrix (for stability checks).
    pub(crate) k_max: Tridiagonal,
    /// Damping matrix (dashpots + Rayleigh).
    pub(crate) c: Tridiagonal,
    /// `a_M m_j` (mass-proportional Rayleigh damping).
    pub(crate) a_m_mass: Vec<f64>,
}

/// Largest tangent stiffness a law can show (N/m): the initial stiffness, except for Bouc–Wen
/// with `β > γ`, which stiffens on unloading up to `k0 (α + (1-α) 2βA/(β+γ))`.
pub(crate) fn max_tangent(spec: &HysteresisSpec) -> f64 {
    match *spec {
        HysteresisSpec::BoucWen {
            k0,
            alpha,
            beta,
            gamma,
            a,
            ..
        } => {
            let unload = 2.0 * beta * a / (beta + gamma);
            k0 * (alpha + (1.0 - alpha) * unload.max(a))
        }
        _ => spec.initial_stiffness(),
    }
}

impl ShearBuilding {
    /// Build from a spec (validated here).
    pub fn from_spec(spec: &ShearBuildingSpec) -> Result<Self, StructureError> {
        spec.validate()?;
        let n = spec.masses.len();
        let (a_m, b_k) = spec.rayleigh_coefficients()?;
        let element = |s: &HysteresisSpec, c: f64| -> Result<Element, StructureError> {
            Ok(Element {
                law: s.try_build_law()?,
                c: c + b_k * s.initial_stiffness(),
            })
        };
        let base = match &spec.base {
            Some(b) => Some(element(&b.hysteresis, b.damping)?),
            None => None,
        };
        let storeys = spec
            .storeys
            .iter()
            .map(|s| element(&s.hysteresis, s.damping))
            .collect::<Result<Vec<_>, _>>()?;
        let ground_links = spec
            .ground_links
            .iter()
            .map(|g| Ok((g.dof, element(&g.hysteresis, g.damping)?)))
            .collect::<Result<Vec<_>, StructureError>>()?;
        let mut k_max = Tridiagonal::zeros(n);
        if let Some(b) = &spec.base {
            k_max.diag[0] += max_tangent(&b.hysteresis);
        }
        for (j, s) in spec.storeys.iter().enumerate() {
            k_max.add_element(j, max_tangent(&s.hysteresis));
        }
        for g in &spec.ground_links {
            k_max.diag[g.dof] += max_tangent(&g.hysteresis);
        }
        Ok(ShearBuilding {
            n,
            interface: spec.interface_dof,
            mass: spec.masses.clone(),
            inv_mass: spec.masses.iter().map(|m| 1.0 / m).collect(),
            ground_load: spec.ground_load(),
            base,
            storeys,
            ground_links,
            k0: spec.initial_stiffness_matrix(),
            k_max,
            c: spec.damping_matrix()?,
            a_m_mass: spec.masses.iter().map(|m| a_m * m).collect(),
        })
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.n
    }

    /// Interface DOF.
    pub fn interface(&self) -> usize {
        self.interface
    }

    /// Number of elements in the per-storey arrays.
    pub fn elements(&self) -> usize {
        usize::from(self.base.is_some()) + self.storeys.len() + self.ground_links.len()
    }

    /// Load vector `p = ground_load·d̈ + e_i f_ext`.
    #[inline]
    pub(crate) fn load(&self, ground_acc: f64, f_ext: f64, p: &mut [f64]) {
        for (pj, gj) in p.iter_mut().zip(&self.ground_load) {
            *pj = gj * ground_acc;
        }
        p[self.interface] += f_ext;
    }

    /// The fused element pass of the explicit schemes: steps every law at the deformations of
    /// `x` (trial + commit), adds the viscous forces at the rates of `v`, and fills the nodal
    /// internal forces `r = r_h(x) + C v` (element dashpots, `b_K K_0` and `a_M M`), the element
    /// deformations, hysteretic forces and total forces. One pass over the elements.
    #[inline]
    pub(crate) fn element_pass(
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

    /// Hysteretic nodal forces and tangent stiffness matrix at `x` (trial, not committed).
    pub(crate) fn trial_hysteresis(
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
    pub(crate) fn commit(&mut self) {
        self.for_each_law(|h| h.commit());
    }

    /// Revert every law's trial state.
    pub(crate) fn revert(&mut self) {
        self.for_each_law(|h| h.revert());
    }

    /// Back to the virgin state.
    pub(crate) fn reset(&mut self) {
        self.for_each_law(|h| h.reset());
    }

    fn for_each_law(&mut self, mut f: impl FnMut(&mut HysteresisLaw)) {
        if let Some(b) = &mut self.base {
            f(&mut b.law);
        }
        for s in &mut self.storeys {
            f(&mut s.law);
        }
        for (_, g) in &mut self.ground_links {
            f(&mut g.law);
        }
    }

    /// Element deformations at `x` (same order as the per-storey arrays).
    pub(crate) fn drifts(&self, x: &[f64], out: &mut [f64]) {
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

    /// Element forces: hysteretic + viscous (`c·` deformation rate).
    #[inline]
    pub(crate) fn element_forces(&self, v: &[f64], hforce: &[f64], out: &mut [f64]) {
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
}
