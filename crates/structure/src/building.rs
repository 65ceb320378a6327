//! The shear-building description used by configuration files: [`ShearBuildingSpec`].

use crate::error::{StructureError, non_negative, positive};
use crate::hysteresis::HysteresisSpec;
use crate::linear_model::LinearModel;
use crate::tridiagonal::Tridiagonal;
use serde::{Deserialize, Serialize};

/// One storey (or the base storey, or a link to the ground): a hysteresis law in parallel with a
/// viscous dashpot.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StoreySpec {
    /// Viscous damping coefficient `c` of the dashpot (N·s/m).
    pub damping: f64,
    /// Force–deformation law of the storey drift.
    pub hysteresis: HysteresisSpec,
}

impl StoreySpec {
    /// Check the parameters; errors name the field (`damping`, `hysteresis.d2`, ...).
    pub fn validate(&self) -> Result<(), StructureError> {
        validate_storey(self.damping, &self.hysteresis, "").map_err(strip_leading_dot)
    }
}

/// `validate_storey` with an empty path produces `.damping`: drop the dot.
fn strip_leading_dot(e: StructureError) -> StructureError {
    match e {
        StructureError::InvalidField { field, reason } => StructureError::InvalidField {
            field: field.trim_start_matches('.').to_string(),
            reason,
        },
        other => other,
    }
}

/// An extra element between a DOF and the ground (a hysteresis law in parallel with a dashpot),
/// besides the base storey. [`ShearBuildingSpec::emulated`] uses it to put the physical
/// substructure back when it does not sit under mass 0.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GroundLinkSpec {
    /// DOF linked to the ground.
    pub dof: usize,
    /// Viscous damping coefficient (N·s/m).
    pub damping: f64,
    /// Force–deformation law of the DOF's displacement relative to the ground.
    pub hysteresis: HysteresisSpec,
}

/// Rayleigh damping `C_R = a_M M + b_K K_0` (added to the storey dashpots), with `K_0` the
/// initial stiffness matrix.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RayleighSpec {
    /// Coefficients given directly.
    Coefficients {
        /// Mass-proportional coefficient `a_M` (1/s).
        alpha: f64,
        /// Stiffness-proportional coefficient `b_K` (s).
        beta: f64,
    },
    /// Damping ratios of two modes of the undamped linearised structure.
    Modes {
        /// Mode numbers, 1 = fundamental (nonzero frequency modes counted in ascending order,
        /// rigid-body modes included in the count).
        modes: [usize; 2],
        /// Damping ratios of those modes.
        zeta: [f64; 2],
    },
    /// Damping ratios at two frequencies.
    Frequencies {
        /// The two frequencies (Hz), distinct and positive.
        frequencies_hz: [f64; 2],
        /// Damping ratios at those frequencies.
        zeta: [f64; 2],
    },
}

/// The physical substructure seen as one element between the interface DOF and the ground,
/// for [`ShearBuildingSpec::emulated`].
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalSpec {
    /// Mass of the physical substructure that moves with the interface (kg), the paper's `m_p`.
    pub mass: f64,
    /// Viscous damping (N·s/m), the paper's `c_p`.
    pub damping: f64,
    /// Force–deformation law, the paper's `k_p` (linear) or a hysteretic specimen.
    pub hysteresis: HysteresisSpec,
}

impl PhysicalSpec {
    /// The paper's rubber bearing with its steel plate: `m_p = 114.3 kg`, `c_p = 354.6 N·s/m`,
    /// `k_p = 158.4 kN/m` (identified, §2.2 of Enokida et al. 2016).
    pub fn enokida2016() -> Self {
        PhysicalSpec {
            mass: 114.3,
            damping: 354.6,
            hysteresis: HysteresisSpec::Linear { k: 158.4e3 },
        }
    }

    /// Check the parameters; errors name the field.
    pub fn validate(&self) -> Result<(), StructureError> {
        non_negative("mass", self.mass)?;
        non_negative("damping", self.damping)?;
        self.hysteresis
            .validate()
            .map_err(|e| e.prefixed("hysteresis"))
    }
}

/// A shear building: `n` lumped masses (index 0 at the bottom) linked by storeys, loaded by the
/// ground acceleration `d̈` and, at one interface DOF, by an external force.
///
/// * storey `j` (`j = 0..n-2`) links mass `j` and mass `j+1` (drift `x_{j+1} - x_j`);
/// * the optional `base` storey links the ground and mass 0 (absent in the paper, where the
///   base isolator is the physical substructure);
/// * optional `ground_links` link further DOFs to the ground;
/// * optional Rayleigh damping on the initial stiffness;
/// * the interface DOF `i` receives the external force (the controller loop applies `-f_p`);
/// * the interface ground mass `m_g` is mass that moves with the interface in the emulated
///   structure but whose ground-motion inertia the measured force does not contain (the paper's
///   `m_p`: eq. 13 loads the ground floor with `-m_0 d̈ = -(m_0n + m_p) d̈`).
///
/// Equations of motion, relative coordinates: `M ẍ + C ẋ + r(x) = p`,
/// `p_j = -(m_j + [j = i] m_g) d̈ + [j = i] f_ext`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShearBuildingSpec {
    /// Lumped masses (kg), bottom first.
    pub masses: Vec<f64>,
    /// Storey between the ground and mass 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<StoreySpec>,
    /// Storeys between consecutive masses (`masses.len() - 1` of them).
    pub storeys: Vec<StoreySpec>,
    /// Rayleigh damping on the initial stiffness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<RayleighSpec>,
    /// The DOF where the physical substructure attaches.
    pub interface_dof: usize,
    /// Interface ground mass `m_g` (kg).
    #[serde(default)]
    pub interface_ground_mass: f64,
    /// Extra elements between DOFs and the ground.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ground_links: Vec<GroundLinkSpec>,
}

impl ShearBuildingSpec {
    /// The numerical substructure of the reference paper (eq. 13).
    ///
    /// * masses `[m_0n, m_1n] = [9885, 10000]` kg: §2.2 ("m_0n = 9885 kg, m_1n = 10000 kg"),
    ///   with `m_0n = m_0 - m_p` so that the emulated ground floor weighs `m_0 = 9999.3 kg`;
    /// * no base storey: the rubber bearing under the ground floor is the physical substructure;
    /// * one storey, `c_1n = 354.6 N·s/m` (§2.2) with the trilinear law of
    ///   [`HysteresisSpec::enokida2016`] (`k_1n = 158.4 kN/m`, halved beyond 15 mm drift and one
    ///   tenth beyond 30 mm);
    /// * interface DOF 0 (the ground floor, where the actuator and the bearing attach);
    /// * interface ground mass `m_g = m_p = 114.3 kg` (identified mass of the bearing and plate),
    ///   whose inertia `-m_p d̈` eq. 13 adds to the ground floor's load.
    pub fn enokida2016() -> Self {
        ShearBuildingSpec {
            masses: vec![9885.0, 10000.0],
            base: None,
            storeys: vec![StoreySpec {
                damping: 354.6,
                hysteresis: HysteresisSpec::enokida2016(),
            }],
            rayleigh: None,
            interface_dof: 0,
            interface_ground_mass: 114.3,
            ground_links: Vec::new(),
        }
    }

    /// Number of DOFs (masses).
    pub fn dofs(&self) -> usize {
        self.masses.len()
    }

    /// Number of elements reported by the storey arrays: base (if any), storeys, ground links.
    pub fn storey_count(&self) -> usize {
        usize::from(self.base.is_some()) + self.storeys.len() + self.ground_links.len()
    }

    /// Check the whole description; errors name the offending field with its path, e.g.
    /// `storeys[0].hysteresis.d2: must exceed d1 (d1 = 0.03, d2 = 0.015)`.
    pub fn validate(&self) -> Result<(), StructureError> {
        let n = self.masses.len();
        if n == 0 {
            return Err(StructureError::invalid(
                "masses",
                "must contain at least one mass",
            ));
        }
        for (j, &m) in self.masses.iter().enumerate() {
            positive(&format!("masses[{j}]"), m)?;
        }
        if self.storeys.len() != n - 1 {
            return Err(StructureError::invalid(
                "storeys",
                format!(
                    "expected {} storeys for {n} masses (one between consecutive masses), got {}",
                    n - 1,
                    self.storeys.len()
                ),
            ));
        }
        if let Some(b) = &self.base {
            validate_storey(b.damping, &b.hysteresis, "base")?;
        }
        for (j, s) in self.storeys.iter().enumerate() {
            validate_storey(s.damping, &s.hysteresis, &format!("storeys[{j}]"))?;
        }
        for (j, g) in self.ground_links.iter().enumerate() {
            let p = format!("ground_links[{j}]");
            if g.dof >= n {
                return Err(StructureError::invalid(
                    format!("{p}.dof"),
                    format!("must be a DOF index below {n}, got {}", g.dof),
                ));
            }
            validate_storey(g.damping, &g.hysteresis, &p)?;
        }
        if self.interface_dof >= n {
            return Err(StructureError::invalid(
                "interface_dof",
                format!("must be a DOF index below {n}, got {}", self.interface_dof),
            ));
        }
        non_negative("interface_ground_mass", self.interface_ground_mass)?;
        self.rayleigh_coefficients()?;
        Ok(())
    }

    /// Diagonal of the mass matrix.
    fn mass_diag(&self) -> Vec<f64> {
        self.masses.clone()
    }

    /// Initial stiffness matrix (tridiagonal), from the laws' initial stiffnesses.
    pub(crate) fn initial_stiffness_matrix(&self) -> Tridiagonal {
        let n = self.masses.len();
        let mut k = Tridiagonal::zeros(n);
        if let Some(b) = &self.base {
            k.diag[0] += b.hysteresis.initial_stiffness();
        }
        for (j, s) in self.storeys.iter().enumerate() {
            k.add_element(j, s.hysteresis.initial_stiffness());
        }
        for g in &self.ground_links {
            k.diag[g.dof] += g.hysteresis.initial_stiffness();
        }
        k
    }

    /// Damping matrix of the dashpots alone (tridiagonal).
    fn dashpot_matrix(&self) -> Tridiagonal {
        let n = self.masses.len();
        let mut c = Tridiagonal::zeros(n);
        if let Some(b) = &self.base {
            c.diag[0] += b.damping;
        }
        for (j, s) in self.storeys.iter().enumerate() {
            c.add_element(j, s.damping);
        }
        for g in &self.ground_links {
            c.diag[g.dof] += g.damping;
        }
        c
    }

    /// Rayleigh coefficients `(a_M, b_K)` (zero without Rayleigh damping).
    pub fn rayleigh_coefficients(&self) -> Result<(f64, f64), StructureError> {
        let Some(r) = &self.rayleigh else {
            return Ok((0.0, 0.0));
        };
        let omega = match r {
            RayleighSpec::Modes { .. } => {
                let k = self.initial_stiffness_matrix().to_dense();
                crate::linear_model::undamped_frequencies(&self.masses, &k)?
            }
            _ => Vec::new(),
        };
        rayleigh_from_spec(r, self.masses.len(), &omega)
    }
}

/// Rayleigh coefficients `(a_M, b_K)` of `r` for a structure of `n` DOFs whose undamped
/// natural frequencies (rad/s, ascending) are `omega` (needed by `modes` only).
pub(crate) fn rayleigh_from_spec(
    r: &RayleighSpec,
    n: usize,
    omega: &[f64],
) -> Result<(f64, f64), StructureError> {
    {
        let from_two = |w: [f64; 2], z: [f64; 2]| -> Result<(f64, f64), StructureError> {
            for (q, &zz) in z.iter().enumerate() {
                non_negative(&format!("rayleigh.zeta[{q}]"), zz)?;
            }
            let (w1, w2) = (w[0], w[1]);
            let den = w2 * w2 - w1 * w1;
            if den.is_nan() || den.abs() <= 1e-12 * w2 * w2 {
                return Err(StructureError::invalid(
                    "rayleigh",
                    format!("the two frequencies must differ, got {w1} and {w2} rad/s"),
                ));
            }
            let a = 2.0 * w1 * w2 * (z[0] * w2 - z[1] * w1) / den;
            let b = 2.0 * (z[1] * w2 - z[0] * w1) / den;
            if a < -1e-15 || b < -1e-15 {
                return Err(StructureError::invalid(
                    "rayleigh.zeta",
                    format!(
                        "these damping ratios give negative Rayleigh coefficients \
                         (a_M = {a}, b_K = {b}); expected a non-negative damping matrix"
                    ),
                ));
            }
            Ok((a.max(0.0), b.max(0.0)))
        };
        match r {
            RayleighSpec::Coefficients { alpha, beta } => {
                non_negative("rayleigh.alpha", *alpha)?;
                non_negative("rayleigh.beta", *beta)?;
                Ok((*alpha, *beta))
            }
            RayleighSpec::Frequencies {
                frequencies_hz,
                zeta,
            } => {
                for (q, &f) in frequencies_hz.iter().enumerate() {
                    positive(&format!("rayleigh.frequencies_hz[{q}]"), f)?;
                }
                from_two(
                    [
                        2.0 * std::f64::consts::PI * frequencies_hz[0],
                        2.0 * std::f64::consts::PI * frequencies_hz[1],
                    ],
                    *zeta,
                )
            }
            RayleighSpec::Modes { modes, zeta } => {
                for (q, &m) in modes.iter().enumerate() {
                    if m == 0 || m > n {
                        return Err(StructureError::invalid(
                            format!("rayleigh.modes[{q}]"),
                            format!("must be a mode number in 1..={n}, got {m}"),
                        ));
                    }
                }
                if modes[0] == modes[1] {
                    return Err(StructureError::invalid(
                        "rayleigh.modes",
                        format!("the two modes must differ, got {modes:?}"),
                    ));
                }
                let w = [omega[modes[0] - 1], omega[modes[1] - 1]];
                for (q, &wq) in w.iter().enumerate() {
                    if wq <= 0.0 {
                        return Err(StructureError::invalid(
                            format!("rayleigh.modes[{q}]"),
                            format!(
                                "mode {} is a rigid-body mode (zero frequency); choose a mode \
                                 with a nonzero frequency",
                                modes[q]
                            ),
                        ));
                    }
                }
                from_two(w, *zeta)
            }
        }
    }
}

impl ShearBuildingSpec {
    /// Full damping matrix `C = dashpots + a_M M + b_K K_0` (tridiagonal). Call on a validated spec.
    pub(crate) fn damping_matrix(&self) -> Result<Tridiagonal, StructureError> {
        let (a, b) = self.rayleigh_coefficients()?;
        let mut c = self.dashpot_matrix();
        let k = self.initial_stiffness_matrix();
        c = c.combine(1.0, &k, b);
        for (cj, mj) in c.diag.iter_mut().zip(&self.masses) {
            *cj += a * mj;
        }
        Ok(c)
    }

    /// Load per unit ground acceleration, `-(M·1 + m_g e_i)`.
    pub(crate) fn ground_load(&self) -> Vec<f64> {
        let mut g: Vec<f64> = self.masses.iter().map(|m| -m).collect();
        if let Some(gi) = g.get_mut(self.interface_dof) {
            *gi -= self.interface_ground_mass;
        }
        g
    }

    /// Linearisation for design: `M`, `C` (dashpots + Rayleigh), `K` from the laws' initial
    /// stiffnesses, and the ground-load vector `-(M·1 + m_g e_i)`.
    ///
    /// # Panics
    /// On an invalid spec (an invalid Rayleigh specification): validate first, or use
    /// [`ShearBuildingSpec::try_linearize`].
    pub fn linearize(&self) -> LinearModel {
        match self.try_linearize() {
            Ok(l) => l,
            Err(e) => panic!("ShearBuildingSpec::linearize on an invalid spec: {e}"),
        }
    }

    /// As [`ShearBuildingSpec::linearize`], after validating the spec.
    pub fn try_linearize(&self) -> Result<LinearModel, StructureError> {
        self.validate()?;
        let n = self.masses.len();
        let m = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(self.mass_diag()));
        let c = self.damping_matrix()?.to_dense();
        let k = self.initial_stiffness_matrix().to_dense();
        let ground = nalgebra::DVector::from_vec(self.ground_load());
        debug_assert_eq!(ground.len(), n);
        Ok(LinearModel {
            m,
            c,
            k,
            ground,
            interface: self.interface_dof,
        })
    }

    /// The emulated system: this numerical substructure with the physical substructure put back
    /// as an element between the interface DOF and the ground — the reference a substructured
    /// test tries to reproduce, solved monolithically offline.
    ///
    /// The interface mass grows by `physical.mass`, the interface ground mass becomes 0 (the
    /// physical mass is now an ordinary mass), and the element becomes the base storey when the
    /// interface is DOF 0 and there is no base storey, a ground link otherwise. Rayleigh damping
    /// of the numerical substructure is carried over exactly (its coefficients resolved on the
    /// numerical substructure, the stiffness-proportional part added to each storey's dashpot,
    /// the mass-proportional part as dashpots to the ground on the original masses), so the
    /// physical element brings only its own damping.
    pub fn emulated(&self, physical: &PhysicalSpec) -> ShearBuildingSpec {
        let mut e = self.clone();
        let i = self.interface_dof;
        if let Some(Ok((a, b))) = self.rayleigh.as_ref().map(|_| self.rayleigh_coefficients()) {
            e.rayleigh = None;
            if let Some(base) = &mut e.base {
                base.damping += b * base.hysteresis.initial_stiffness();
            }
            for s in &mut e.storeys {
                s.damping += b * s.hysteresis.initial_stiffness();
            }
            for g in &mut e.ground_links {
                g.damping += b * g.hysteresis.initial_stiffness();
            }
            if a > 0.0 {
                for (j, &m) in self.masses.iter().enumerate() {
                    e.ground_links.push(GroundLinkSpec {
                        dof: j,
                        damping: a * m,
                        hysteresis: HysteresisSpec::Linear { k: 0.0 },
                    });
                }
            }
        }
        if let Some(mi) = e.masses.get_mut(i) {
            *mi += physical.mass;
        }
        e.interface_ground_mass = 0.0;
        let element = StoreySpec {
            damping: physical.damping,
            hysteresis: physical.hysteresis.clone(),
        };
        if i == 0 && e.base.is_none() {
            e.base = Some(element);
        } else {
            e.ground_links.push(GroundLinkSpec {
                dof: i,
                damping: element.damping,
                hysteresis: element.hysteresis,
            });
        }
        e
    }
}

fn validate_storey(
    damping: f64,
    hysteresis: &HysteresisSpec,
    path: &str,
) -> Result<(), StructureError> {
    non_negative(&format!("{path}.damping"), damping)?;
    hysteresis
        .validate()
        .map_err(|e| e.prefixed(&format!("{path}.hysteresis")))
}
