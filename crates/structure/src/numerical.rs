//! [`NumericalSpec`]: the numerical substructure of a test, a shear building or a matrix-form
//! description, and [`StructureSpec`], what every form offers (building the real-time scheme,
//! the offline simulation, the linearisation for design, the emulated structure).

use serde::{Deserialize, Serialize};

use crate::building::{GroundLinkSpec, PhysicalSpec, RayleighSpec, ShearBuildingSpec, StoreySpec};
use crate::error::StructureError;
use crate::hysteresis::HysteresisSpec;
use crate::integrators::{IntegratorSpec, RealTimeStructure, build_on};
use crate::linear_model::LinearModel;
use crate::matrices::{ElementSpec, MatrixInput, MatrixSpec, MatrixStructure};
use crate::model::ShearBuilding;
use crate::simulate::{PartialResponse, SimulationMethod};

/// A numerical substructure built from its description, in the storage of its form (what
/// [`StructureSpec::build`] returns): every real-time scheme and the offline solvers run on
/// either through the [`crate::integrators::Operators`] seam.
#[derive(Debug, Clone)]
pub enum BuiltStructure {
    /// A shear building: tridiagonal matrices.
    ShearBuilding(Box<ShearBuilding>),
    /// The matrix form: banded matrices (small dense ones up to
    /// [`crate::matrices::SMALL_MAX_DOFS`] DOFs).
    Matrices(Box<MatrixStructure>),
}

/// What a description of a numerical substructure offers, whatever its form: each form only
/// says how it is built ([`build`](StructureSpec::build)); the real-time schemes and the offline
/// simulation are the same for every form.
pub trait StructureSpec {
    /// Number of DOFs.
    fn dofs(&self) -> usize;
    /// Validate the description and build the structure.
    fn build(&self) -> Result<BuiltStructure, StructureError>;
    /// Build a real-time scheme for it (refusing a step beyond the scheme's stability limit).
    fn build_realtime(
        &self,
        integrator: &IntegratorSpec,
        dt: f64,
    ) -> Result<Box<dyn RealTimeStructure>, StructureError> {
        integrator.validate()?;
        Ok(match self.build()? {
            BuiltStructure::ShearBuilding(b) => build_on(*b, integrator, dt)?,
            BuiltStructure::Matrices(b) => build_on(*b, integrator, dt)?,
        })
    }
    /// Simulate offline from `x0`, `v0`, keeping the samples before a failure.
    #[allow(clippy::too_many_arguments)]
    fn simulate_partial_from(
        &self,
        method: SimulationMethod,
        dt: f64,
        ground_acc: &[f64],
        interface_force: Option<&[f64]>,
        x0: &[f64],
        v0: &[f64],
    ) -> Result<PartialResponse, StructureError> {
        let run = crate::simulate::Run::new(method, dt, ground_acc, interface_force, x0, v0)?;
        match self.build()? {
            BuiltStructure::ShearBuilding(b) => run.on(*b),
            BuiltStructure::Matrices(b) => run.on(*b),
        }
    }
}

impl StructureSpec for ShearBuildingSpec {
    fn dofs(&self) -> usize {
        self.masses.len()
    }
    fn build(&self) -> Result<BuiltStructure, StructureError> {
        Ok(BuiltStructure::ShearBuilding(Box::new(
            ShearBuilding::from_spec(self)?,
        )))
    }
}

impl StructureSpec for MatrixSpec {
    fn dofs(&self) -> usize {
        MatrixSpec::dofs(self)
    }
    fn build(&self) -> Result<BuiltStructure, StructureError> {
        Ok(BuiltStructure::Matrices(Box::new(
            MatrixStructure::from_spec(self)?,
        )))
    }
}

/// The numerical substructure of a test description (`[numerical]`): a shear building
/// (`masses`, `storeys`, ...) or matrices (`mass`, `stiffness`, ...). Which one is decided by
/// the keys: any of `mass`, `stiffness`, `damping`, `modal_damping`, `influence`, `elements`
/// makes it a matrix description, and then a shear building's keys are errors (and the other
/// way round).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, try_from = "NumericalRepr")]
pub enum NumericalSpec {
    /// Lumped masses linked by storeys.
    ShearBuilding(ShearBuildingSpec),
    /// Matrices and nonlinear elements.
    Matrices(Box<MatrixSpec>),
}

impl From<ShearBuildingSpec> for NumericalSpec {
    fn from(s: ShearBuildingSpec) -> Self {
        NumericalSpec::ShearBuilding(s)
    }
}

impl From<MatrixSpec> for NumericalSpec {
    fn from(s: MatrixSpec) -> Self {
        NumericalSpec::Matrices(Box::new(s))
    }
}

impl StructureSpec for NumericalSpec {
    fn dofs(&self) -> usize {
        match self {
            NumericalSpec::ShearBuilding(s) => StructureSpec::dofs(s),
            NumericalSpec::Matrices(m) => StructureSpec::dofs(m.as_ref()),
        }
    }
    fn build(&self) -> Result<BuiltStructure, StructureError> {
        match self {
            NumericalSpec::ShearBuilding(s) => s.build(),
            NumericalSpec::Matrices(m) => m.build(),
        }
    }
}

impl NumericalSpec {
    /// The shear building, if it is one.
    pub fn as_shear_building(&self) -> Option<&ShearBuildingSpec> {
        match self {
            NumericalSpec::ShearBuilding(s) => Some(s),
            NumericalSpec::Matrices(_) => None,
        }
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        StructureSpec::dofs(self)
    }

    /// The interface DOF.
    pub fn interface_dof(&self) -> usize {
        match self {
            NumericalSpec::ShearBuilding(s) => s.interface_dof,
            NumericalSpec::Matrices(m) => m.interface_dof,
        }
    }

    /// Number of elements reported per sample (`drift_j`, `storey_force_j`): a shear
    /// building's base, storeys and ground links, or the matrix form's nonlinear elements.
    pub fn storey_count(&self) -> usize {
        match self {
            NumericalSpec::ShearBuilding(s) => s.storey_count(),
            NumericalSpec::Matrices(m) => m.elements.len(),
        }
    }

    /// Every hysteresis law, in element order.
    pub fn laws(&self) -> Vec<&HysteresisSpec> {
        match self {
            NumericalSpec::ShearBuilding(s) => s
                .base
                .iter()
                .chain(&s.storeys)
                .map(|st| &st.hysteresis)
                .chain(s.ground_links.iter().map(|g| &g.hysteresis))
                .collect(),
            NumericalSpec::Matrices(m) => m.elements.iter().map(|e| &e.hysteresis).collect(),
        }
    }

    /// Every hysteresis law, mutable, in element order.
    pub fn laws_mut(&mut self) -> Vec<&mut HysteresisSpec> {
        match self {
            NumericalSpec::ShearBuilding(s) => s
                .base
                .iter_mut()
                .chain(&mut s.storeys)
                .map(|st| &mut st.hysteresis)
                .chain(s.ground_links.iter_mut().map(|g| &mut g.hysteresis))
                .collect(),
            NumericalSpec::Matrices(m) => {
                m.elements.iter_mut().map(|e| &mut e.hysteresis).collect()
            }
        }
    }

    /// Read the matrices given as files (relative to `base`); a shear building has none.
    pub fn resolve_files(&mut self, base: &std::path::Path) -> Result<(), StructureError> {
        match self {
            NumericalSpec::ShearBuilding(_) => Ok(()),
            NumericalSpec::Matrices(m) => m.resolve_files(base),
        }
    }

    /// Check the description; errors name the key.
    pub fn validate(&self) -> Result<(), StructureError> {
        match self {
            NumericalSpec::ShearBuilding(s) => s.validate(),
            NumericalSpec::Matrices(m) => m.validate(),
        }
    }

    /// The linearisation for design (see [`ShearBuildingSpec::try_linearize`],
    /// [`MatrixSpec::try_linearize`]).
    pub fn try_linearize(&self) -> Result<LinearModel, StructureError> {
        match self {
            NumericalSpec::ShearBuilding(s) => s.try_linearize(),
            NumericalSpec::Matrices(m) => m.try_linearize(),
        }
    }

    /// The emulated structure (the physical substructure put back; see
    /// [`ShearBuildingSpec::emulated`], [`MatrixSpec::emulated`]).
    pub fn emulated(&self, physical: &PhysicalSpec) -> Result<NumericalSpec, StructureError> {
        Ok(match self {
            NumericalSpec::ShearBuilding(s) => s.emulated(physical).into(),
            NumericalSpec::Matrices(m) => m.emulated(physical)?.into(),
        })
    }

    /// In the emulated structure, the index of the numerical substructure's element 0 (the
    /// physical element comes first for a shear building whose interface is DOF 0 without a
    /// base storey; last otherwise).
    pub fn emulated_element_offset(&self) -> usize {
        match self {
            NumericalSpec::ShearBuilding(s) => {
                usize::from(s.base.is_none() && s.interface_dof == 0)
            }
            NumericalSpec::Matrices(_) => 0,
        }
    }
}

impl ShearBuildingSpec {
    /// The same structure in matrix form: lumped masses, no linear stiffness, each storey (and
    /// the base storey, and each ground link) an element, in the same order, with the same
    /// Rayleigh damping and interface. Both forms give the same response to round-off.
    pub fn to_matrices(&self) -> MatrixSpec {
        let mut elements = Vec::with_capacity(self.storey_count());
        let el = |dofs: Vec<usize>, s: &StoreySpec| ElementSpec {
            dofs,
            damping: s.damping,
            hysteresis: s.hysteresis.clone(),
        };
        if let Some(b) = &self.base {
            elements.push(el(vec![0], b));
        }
        for (j, s) in self.storeys.iter().enumerate() {
            elements.push(el(vec![j + 1, j], s));
        }
        for g in &self.ground_links {
            elements.push(ElementSpec {
                dofs: vec![g.dof],
                damping: g.damping,
                hysteresis: g.hysteresis.clone(),
            });
        }
        let n = self.masses.len();
        MatrixSpec {
            mass: MatrixInput::Diagonal(self.masses.clone()),
            stiffness: MatrixInput::Triplets {
                size: n,
                entries: Vec::new(),
            },
            damping: None,
            rayleigh: self.rayleigh.clone(),
            modal_damping: None,
            influence: None,
            interface_dof: self.interface_dof,
            interface_ground_mass: self.interface_ground_mass,
            elements,
        }
    }
}

/// Every key `[numerical]` may have, of either form (so that a description is parsed with its
/// line numbers), sorted into a [`NumericalSpec`] by `TryFrom`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NumericalRepr {
    // shear building
    masses: Option<Vec<f64>>,
    base: Option<StoreySpec>,
    storeys: Option<Vec<StoreySpec>>,
    ground_links: Option<Vec<GroundLinkSpec>>,
    // matrices
    mass: Option<MatrixInput>,
    stiffness: Option<MatrixInput>,
    damping: Option<MatrixInput>,
    modal_damping: Option<Vec<f64>>,
    influence: Option<Vec<f64>>,
    elements: Option<Vec<ElementSpec>>,
    // both
    rayleigh: Option<RayleighSpec>,
    interface_dof: Option<usize>,
    interface_ground_mass: Option<f64>,
}

impl TryFrom<NumericalRepr> for NumericalSpec {
    type Error = String;
    fn try_from(r: NumericalRepr) -> Result<Self, String> {
        let matrix_keys = [
            ("mass", r.mass.is_some()),
            ("stiffness", r.stiffness.is_some()),
            ("damping", r.damping.is_some()),
            ("modal_damping", r.modal_damping.is_some()),
            ("influence", r.influence.is_some()),
            ("elements", r.elements.is_some()),
        ];
        let shear_keys = [
            ("masses", r.masses.is_some()),
            ("base", r.base.is_some()),
            ("storeys", r.storeys.is_some()),
            ("ground_links", r.ground_links.is_some()),
        ];
        let first = |keys: &[(&'static str, bool)]| keys.iter().find(|(_, g)| *g).map(|(k, _)| *k);
        let missing = |k: &str| format!("missing field `{k}`");
        let interface_dof = r.interface_dof.ok_or_else(|| missing("interface_dof"))?;
        if let Some(mk) = first(&matrix_keys) {
            if let Some(sk) = first(&shear_keys) {
                return Err(format!(
                    "`{sk}` belongs to a shear building (masses, storeys, base, ground_links), \
                     but `{mk}` makes this a description by matrices (mass, stiffness, damping, \
                     rayleigh, modal_damping, influence, elements); use one form"
                ));
            }
            return Ok(MatrixSpec {
                mass: r.mass.ok_or_else(|| missing("mass"))?,
                stiffness: r.stiffness.ok_or_else(|| missing("stiffness"))?,
                damping: r.damping,
                rayleigh: r.rayleigh,
                modal_damping: r.modal_damping,
                influence: r.influence,
                interface_dof,
                interface_ground_mass: r.interface_ground_mass.unwrap_or(0.0),
                elements: r.elements.unwrap_or_default(),
            }
            .into());
        }
        Ok(ShearBuildingSpec {
            masses: r.masses.ok_or_else(|| missing("masses"))?,
            base: r.base,
            storeys: r.storeys.ok_or_else(|| missing("storeys"))?,
            rayleigh: r.rayleigh,
            interface_dof,
            interface_ground_mass: r.interface_ground_mass.unwrap_or(0.0),
            ground_links: r.ground_links.unwrap_or_default(),
        }
        .into())
    }
}
