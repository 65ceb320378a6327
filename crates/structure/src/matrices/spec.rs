//! The matrix-form numerical substructure as written in a description: [`MatrixSpec`].

use serde::{Deserialize, Serialize};

use crate::banded::SymBanded;
use crate::building::{PhysicalSpec, RayleighSpec};
use crate::error::{StructureError, non_negative};
use crate::hysteresis::HysteresisSpec;
use crate::linear_model::{LinearModel, generalized_eigen};
use crate::matrices::input::{MatrixInput, SymSparse};

/// A nonlinear element in parallel with the linear part: a hysteresis law (and a dashpot)
/// between two DOFs, or between a DOF and the ground.
///
/// With `dofs = [i, j]` its deformation is `u = x_i - x_j` and its force `f = h(u) + c u̇`
/// pushes DOF `i` back (`-f`) and DOF `j` forward (`+f`); with `dofs = [i]`, `u = x_i`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    /// `[i, j]` (between DOFs `i` and `j`) or `[i]` (between DOF `i` and the ground).
    pub dofs: Vec<usize>,
    /// Viscous coefficient of a dashpot in parallel (N·s/m, or the DOFs' units).
    #[serde(default)]
    pub damping: f64,
    /// The force–deformation law.
    pub hysteresis: HysteresisSpec,
}

impl ElementSpec {
    /// `(i, Some(j))` or `(i, None)` (ground). Call on a validated spec.
    pub fn ends(&self) -> (usize, Option<usize>) {
        (self.dofs[0], self.dofs.get(1).copied())
    }
}

/// A numerical substructure given by its matrices, in relative coordinates:
///
/// `M ẍ + C ẋ + K x + Σ_e r_e(x, ẋ) = -(M ι + m_g e_i) d̈ + e_i f_ext`
///
/// * `mass` `M` (full or lumped), symmetric positive definite;
/// * `stiffness` `K` of the linear part, symmetric positive semi-definite (with the elements'
///   initial stiffnesses added: free-free structures are allowed, as for shear buildings);
/// * damping: a matrix `damping`, or `rayleigh` (`a_M M + b_K K_0`, `K_0` the initial stiffness
///   with the elements), or `modal_damping` (a ratio per mode of `(M, K_0)`, or one for all), or
///   none;
/// * `influence` `ι` (default ones: every DOF moves with the ground);
/// * the interface DOF `i`, where the force measured on the physical substructure enters, and
///   the interface ground mass `m_g` (kg), mass whose ground inertia the measured force does not
///   contain (as for [`crate::ShearBuildingSpec`]);
/// * `elements`: hysteresis laws between two DOFs or a DOF and the ground ([`ElementSpec`]).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixSpec {
    /// Mass matrix (kg).
    pub mass: MatrixInput,
    /// Stiffness matrix of the linear part (N/m).
    pub stiffness: MatrixInput,
    /// Damping matrix (N·s/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<MatrixInput>,
    /// Rayleigh damping on `M` and the initial stiffness `K_0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<RayleighSpec>,
    /// Modal damping ratios: one per mode of `(M, K_0)` (ascending frequency) or one for all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_damping: Option<Vec<f64>>,
    /// Influence vector `ι` of the ground acceleration (default ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub influence: Option<Vec<f64>>,
    /// The DOF where the physical substructure attaches.
    pub interface_dof: usize,
    /// Interface ground mass `m_g` (kg).
    #[serde(default)]
    pub interface_ground_mass: f64,
    /// Nonlinear elements in parallel with the linear part.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub elements: Vec<ElementSpec>,
}

/// The checked matrices of a [`MatrixSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    /// Mass matrix.
    pub m: SymSparse,
    /// Linear stiffness (without the elements).
    pub k: SymSparse,
    /// Initial stiffness `K_0` = `K` + the elements' initial stiffnesses.
    pub k0: SymSparse,
    /// Damping matrix (without the element dashpots).
    pub c: SymSparse,
    /// Load per unit ground acceleration, `-(M ι + m_g e_i)`.
    pub ground: Vec<f64>,
    /// `(a_M, b_K)` when the damping is Rayleigh's, `C = a_M M + b_K K_0`.
    pub rayleigh: Option<(f64, f64)>,
}

/// Largest size for which modal damping and Rayleigh damping from mode numbers are accepted
/// (they need the dense eigenvectors; modal damping gives a full damping matrix).
pub const MODAL_MAX_DOFS: usize = 2000;

impl MatrixSpec {
    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.mass.size()
    }

    /// Read every matrix given as a file (paths relative to `base`, the description's folder)
    /// into the description itself, so that it is read once; errors name the key and the file.
    pub fn resolve_files(&mut self, base: &std::path::Path) -> Result<(), StructureError> {
        self.mass.resolve_file(base, "mass")?;
        self.stiffness.resolve_file(base, "stiffness")?;
        if let Some(d) = &mut self.damping {
            d.resolve_file(base, "damping")?;
        }
        Ok(())
    }

    /// Check the description and assemble its matrices; errors name the key (`stiffness`,
    /// `elements[2].dofs`, `interface_dof`, ...).
    pub fn assemble(&self) -> Result<Assembled, StructureError> {
        let m = self.mass.to_sym("mass")?;
        let n = m.n;
        if n == 0 {
            return Err(StructureError::invalid(
                "mass",
                "must have at least one DOF",
            ));
        }
        let k = self.stiffness.to_sym("stiffness")?;
        if k.n != n {
            return Err(StructureError::invalid(
                "stiffness",
                format!("is {0}x{0}, but the mass matrix is {n}x{n}", k.n),
            ));
        }
        let mb = m.to_banded(0);
        if mb.cholesky().is_none() {
            return Err(StructureError::invalid(
                "mass",
                "must be positive definite (every DOF needs mass for the explicit schemes; \
                 condense massless DOFs out first)",
            ));
        }
        if self.interface_dof >= n {
            return Err(StructureError::invalid(
                "interface_dof",
                format!("must be a DOF index below {n}, got {}", self.interface_dof),
            ));
        }
        non_negative("interface_ground_mass", self.interface_ground_mass)?;
        let mut k0 = k.clone();
        for (q, e) in self.elements.iter().enumerate() {
            let p = format!("elements[{q}]");
            match e.dofs.as_slice() {
                [i] | [i, _] if *i >= n => {
                    return Err(StructureError::invalid(
                        format!("{p}.dofs"),
                        format!("DOF {i} is out of range (below {n} expected)"),
                    ));
                }
                [_, j] if *j >= n => {
                    return Err(StructureError::invalid(
                        format!("{p}.dofs"),
                        format!("DOF {j} is out of range (below {n} expected)"),
                    ));
                }
                [i, j] if i == j => {
                    return Err(StructureError::invalid(
                        format!("{p}.dofs"),
                        format!("the two DOFs must differ, got [{i}, {j}]"),
                    ));
                }
                [_] | [_, _] => {}
                _ => {
                    return Err(StructureError::invalid(
                        format!("{p}.dofs"),
                        "expected [i, j] (between two DOFs) or [i] (to the ground)",
                    ));
                }
            }
            non_negative(&format!("{p}.damping"), e.damping)?;
            e.hysteresis
                .validate()
                .map_err(|err| err.prefixed(&format!("{p}.hysteresis")))?;
            let kk = e.hysteresis.initial_stiffness();
            let (i, j) = e.ends();
            k0.add(i, i, kk);
            if let Some(j) = j {
                k0.add(j, j, kk);
                k0.add(i, j, -kk);
            }
        }
        check_semidefinite(&k0, &mb, "stiffness")?;
        let (c, rayleigh) = self.damping_matrix(&m, &k0)?;
        let iota = match &self.influence {
            None => vec![1.0; n],
            Some(v) => {
                if v.len() != n {
                    return Err(StructureError::invalid(
                        "influence",
                        format!("expected {n} entries (one per DOF), got {}", v.len()),
                    ));
                }
                for (j, &x) in v.iter().enumerate() {
                    dss_check::finite(&format!("influence[{j}]"), x)?;
                }
                v.clone()
            }
        };
        let mut ground = vec![0.0; n];
        mb.matvec(&iota, &mut ground);
        for g in &mut ground {
            *g = -*g;
        }
        ground[self.interface_dof] -= self.interface_ground_mass;
        Ok(Assembled {
            m,
            k,
            k0,
            c,
            ground,
            rayleigh,
        })
    }

    /// Check the description.
    pub fn validate(&self) -> Result<(), StructureError> {
        self.assemble().map(drop)
    }

    /// The damping matrix, with `(a_M, b_K)` when it is Rayleigh's.
    fn damping_matrix(
        &self,
        m: &SymSparse,
        k0: &SymSparse,
    ) -> Result<(SymSparse, Option<(f64, f64)>), StructureError> {
        let n = m.n;
        let given: Vec<&str> = [
            ("damping", self.damping.is_some()),
            ("rayleigh", self.rayleigh.is_some()),
            ("modal_damping", self.modal_damping.is_some()),
        ]
        .iter()
        .filter(|(_, g)| *g)
        .map(|(k, _)| *k)
        .collect();
        if given.len() > 1 {
            return Err(StructureError::invalid(
                given[1],
                format!("give one of damping, rayleigh and modal_damping, not {given:?}"),
            ));
        }
        if let Some(d) = &self.damping {
            let c = d.to_sym("damping")?;
            if c.n != n {
                return Err(StructureError::invalid(
                    "damping",
                    format!("is {0}x{0}, but the mass matrix is {n}x{n}", c.n),
                ));
            }
            check_semidefinite(&c, &m.to_banded(0), "damping")?;
            return Ok((c, None));
        }
        if let Some(r) = &self.rayleigh {
            let (a, b) = self.rayleigh_coefficients(r, m, k0)?;
            let mut c = SymSparse::zeros(n);
            for (&(i, j), &v) in &m.lower {
                c.add(i, j, a * v);
            }
            for (&(i, j), &v) in &k0.lower {
                c.add(i, j, b * v);
            }
            return Ok((c, Some((a, b))));
        }
        if let Some(z) = &self.modal_damping {
            if z.len() != 1 && z.len() != n {
                return Err(StructureError::invalid(
                    "modal_damping",
                    format!(
                        "expected one ratio per mode ({n}) or one for all, got {}",
                        z.len()
                    ),
                ));
            }
            for (q, &zz) in z.iter().enumerate() {
                non_negative(&format!("modal_damping[{q}]"), zz)?;
            }
            if n > MODAL_MAX_DOFS {
                return Err(StructureError::invalid(
                    "modal_damping",
                    format!(
                        "needs every mode, and gives a full damping matrix: at most \
                         {MODAL_MAX_DOFS} DOFs, got {n}; use rayleigh instead"
                    ),
                ));
            }
            let md = m.to_dense();
            let (omega, phi) = generalized_eigen(&md, &k0.to_dense())?;
            // C = M Φ diag(2 ζ ω) Φᵀ M (Φ mass-normalised).
            let mphi = &md * &phi;
            let d = nalgebra::DVector::from_fn(n, |q, _| {
                2.0 * z[if z.len() == 1 { 0 } else { q }] * omega[q]
            });
            let cd = &mphi * nalgebra::DMatrix::from_diagonal(&d) * mphi.transpose();
            let mut c = SymSparse::zeros(n);
            for j in 0..n {
                for i in j..n {
                    let v = 0.5 * (cd[(i, j)] + cd[(j, i)]);
                    if v != 0.0 {
                        c.add(i, j, v);
                    }
                }
            }
            return Ok((c, None));
        }
        Ok((SymSparse::zeros(n), None))
    }

    fn rayleigh_coefficients(
        &self,
        r: &RayleighSpec,
        m: &SymSparse,
        k0: &SymSparse,
    ) -> Result<(f64, f64), StructureError> {
        let omega = match r {
            RayleighSpec::Modes { modes, .. } => {
                let n = m.n;
                if n > MODAL_MAX_DOFS {
                    return Err(StructureError::invalid(
                        "rayleigh.modes",
                        format!(
                            "needs the modes: at most {MODAL_MAX_DOFS} DOFs, got {n}; give \
                             frequencies_hz instead"
                        ),
                    ));
                }
                let _ = modes; // checked against the DOFs by rayleigh_from_spec
                generalized_eigen(&m.to_dense(), &k0.to_dense())?.0
            }
            _ => Vec::new(),
        };
        crate::building::rayleigh_from_spec(r, m.n, &omega)
    }

    /// Linearisation for design: `M`, `C` (with the element dashpots), `K_0`, the ground-load
    /// vector and the interface DOF.
    pub fn try_linearize(&self) -> Result<LinearModel, StructureError> {
        let a = self.assemble()?;
        let mut c = a.c.to_dense();
        for e in &self.elements {
            let (i, j) = e.ends();
            let mut t = SymBanded::zeros(a.m.n, a.m.n);
            t.add_element(i, j, e.damping);
            c += t.to_dense();
        }
        Ok(LinearModel {
            m: a.m.to_dense(),
            c,
            k: a.k0.to_dense(),
            ground: nalgebra::DVector::from_vec(a.ground),
            interface: self.interface_dof,
        })
    }

    /// The emulated system: this substructure with the physical substructure put back as an
    /// element between the interface DOF and the ground (appended last to `elements`), its mass
    /// added to the interface DOF's diagonal and no interface ground mass. The damping is carried
    /// over as the numerical substructure's own matrix (Rayleigh or modal damping resolved on
    /// the numerical substructure), so the physical element brings only its own damping.
    pub fn emulated(&self, physical: &PhysicalSpec) -> Result<MatrixSpec, StructureError> {
        let a = self.assemble()?;
        let i = self.interface_dof;
        let mut m = a.m.clone();
        m.add(i, i, physical.mass);
        let mut e = self.clone();
        e.mass = m.to_input();
        e.damping = Some(a.c.to_input());
        e.rayleigh = None;
        e.modal_damping = None;
        // The ground load becomes -M' ι = -(M ι + m_p ι_i e_i): the physical mass is now an
        // ordinary mass (for ι_i = 1 and m_g = m_p, the numerical substructure's load).
        e.interface_ground_mass = 0.0;
        e.elements.push(ElementSpec {
            dofs: vec![i],
            damping: physical.damping,
            hysteresis: physical.hysteresis.clone(),
        });
        Ok(e)
    }
}

/// Refuse an indefinite matrix: the Cholesky factorisation of `A + σ M` must exist, with `σ` a
/// tiny multiple of the largest `A_jj / M_jj` (so that a semi-definite `A`, e.g. a free-free
/// stiffness, passes and an eigenvalue below `-1e-9` of the largest is refused).
fn check_semidefinite(a: &SymSparse, mb: &SymBanded, key: &str) -> Result<(), StructureError> {
    let md = mb.diagonal();
    let scale = a
        .diagonal()
        .iter()
        .zip(&md)
        .map(|(k, m)| k.abs() / m)
        .fold(0.0, f64::max);
    let sigma = 1e-9 * scale.max(f64::MIN_POSITIVE);
    let shifted = a
        .to_banded(0)
        .combine(1.0, &mb.combine(1.0, mb, 0.0), sigma);
    if shifted.cholesky().is_none() {
        return Err(StructureError::invalid(
            key,
            "must be symmetric positive semi-definite (it has a negative eigenvalue)",
        ));
    }
    Ok(())
}
