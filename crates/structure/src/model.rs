//! [`ShearBuilding`]: a built shear building with the state of its hysteresis laws, shared by
//! all integrators.

use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::hysteresis::{HysteresisLaw, HysteresisSpec};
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
    pub(crate) n: usize,
    interface: usize,
    pub(crate) mass: Vec<f64>,
    pub(crate) inv_mass: Vec<f64>,
    /// Load per unit ground acceleration, `-(m_j + [j = i] m_g)`.
    pub(crate) ground_load: Vec<f64>,
    pub(crate) base: Option<Element>,
    pub(crate) storeys: Vec<Element>,
    pub(crate) ground_links: Vec<(usize, Element)>,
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

    pub(crate) fn for_each_law(&mut self, mut f: impl FnMut(&mut HysteresisLaw)) {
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
}
