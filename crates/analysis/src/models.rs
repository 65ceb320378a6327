//! The *true* substructures of a test description, linearised: what the controllers actually face.
//!
//! The controllers are designed from the estimates in `[design]`; the loop they close runs through
//! the simulated numerical substructure `[numerical]` and the virtual rig `[rig]` (its transfer
//! system, its specimen and its delay). For the linear analyses both are linearised:
//!
//! * the numerical substructure by [`dss_structure::ShearBuildingSpec::try_linearize`] (initial
//!   stiffnesses), its stiffness matrix optionally scaled to a *frozen tangent*
//!   ([`Linearisation::numerical_stiffness`]: 0.5 is the paper's trilinear storey on its second
//!   branch, beyond 15 mm of drift);
//! * the specimen as `m_p s² + c_p s + k_p` with the spring's (or the hysteresis law's initial)
//!   stiffness, optionally scaled ([`Linearisation::specimen_stiffness`]);
//! * the transfer system as the rig's own linear plant ([`RigPlant`]), behind the pure delay τ.

use dss::TestConfig;
use dss::design::algebra;
use dss_lti::{Continuous, Zpk};
use dss_rig::Interpolation;
use dss_structure::LinearModel;
use nalgebra::DVector;
use serde::Serialize;

use crate::error::{AnalysisError, Result};
use crate::plant::{LinearSpecimen, RigPlant};

/// How the true (simulated) substructures are linearised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Linearisation {
    /// Factor on the numerical substructure's stiffness matrix: 1 is the initial (elastic)
    /// stiffness; 0.5 freezes the paper's trilinear storey on its second branch.
    pub numerical_stiffness: f64,
    /// Factor on the specimen's stiffness (1: the spring, or the law's initial stiffness).
    pub specimen_stiffness: f64,
}

impl Default for Linearisation {
    fn default() -> Self {
        Self {
            numerical_stiffness: 1.0,
            specimen_stiffness: 1.0,
        }
    }
}

impl Linearisation {
    fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("numerical_stiffness", self.numerical_stiffness),
            ("specimen_stiffness", self.specimen_stiffness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(AnalysisError::option(
                    key,
                    format!("must be a positive factor on the stiffness, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// The linearised true substructures of a description.
#[derive(Debug, Clone)]
pub struct TrueSubstructures {
    /// The numerical substructure's matrices (stiffness scaled by the linearisation).
    pub numerical: LinearModel,
    /// `G_n(s)`: interface force → interface displacement of the true numerical substructure.
    pub g_n: Zpk<Continuous>,
    /// The specimen.
    pub specimen: LinearSpecimen,
    /// `G_p(s) = m_p s² + c_p s + k_p`.
    pub g_p: Zpk<Continuous>,
    /// The transfer system as the rig's linear plant.
    pub plant: RigPlant,
    /// `G_ts(s)`: command → plate displacement, without the delay.
    pub g_ts: Zpk<Continuous>,
    /// The pure delay τ of the command path (s).
    pub delay: f64,
    /// The controller's (and rig's) sample time T (s).
    pub sample_time: f64,
    /// The rig's command interpolation (for the sampled loop).
    pub interpolation: Interpolation,
    /// The linearisation used.
    pub linearisation: Linearisation,
}

impl TrueSubstructures {
    /// Linearise the simulated substructures of `cfg`.
    pub fn new(cfg: &TestConfig, lin: &Linearisation) -> Result<Self> {
        lin.validate()?;
        let mut numerical = cfg.numerical.try_linearize()?;
        numerical.k *= lin.numerical_stiffness;
        let g_n = interface_compliance(&numerical)?;
        let s = &cfg.rig.specimen;
        let k0 = s.initial_stiffness();
        if !k0.is_finite() {
            return Err(AnalysisError::Unsupported(
                "rig.specimen has neither a stiffness nor a hysteresis law".to_string(),
            ));
        }
        let specimen = LinearSpecimen {
            mass: s.mass,
            damping: s.damping,
            stiffness: k0 * lin.specimen_stiffness,
        };
        let g_p = specimen.zpk()?;
        let plant = RigPlant::new(&cfg.rig.transfer, specimen)?;
        let g_ts = plant.g_ts()?;
        Ok(Self {
            numerical,
            g_n,
            specimen,
            g_p,
            plant,
            g_ts,
            delay: cfg.rig.delay,
            sample_time: cfg.sample_time,
            interpolation: cfg.rig.interpolation,
            linearisation: *lin,
        })
    }

    /// `G_n G_p`: specimen displacement → numerical interface displacement (with the sign of the
    /// loop left out: `x_n = −G_n G_p x_p` at zero ground motion). Biproper for an SDOF specimen.
    pub fn gn_gp(&self) -> Result<Zpk<Continuous>> {
        Ok(self.g_n.checked_mul(&self.g_p)?)
    }
}

/// `e_iᵀ (M s² + C s + K)⁻¹ e_i` of a linear model, with the interface DOF `i`: exact up to
/// [`dss::design::reduction::DIRECT_MAX_DOFS`] DOFs, above from the design's reduced interface
/// model (1 % up to 1 kHz; docs/design.md §4b).
pub fn interface_compliance(lm: &LinearModel) -> Result<Zpk<Continuous>> {
    let n = lm.m.nrows();
    if n > dss::design::reduction::DIRECT_MAX_DOFS {
        let p = dss::design::ReductionParams {
            max_frequency_hz: Some(1000.0),
            ..Default::default()
        };
        let (g_n, _, _, _) = dss::design::reduction::reduce(lm, &p, Err(String::new()))?;
        return Ok(g_n);
    }
    let e_i = DVector::from_fn(n, |r, _| if r == lm.interface { 1.0 } else { 0.0 });
    let (num, den) = dss::design::mck::mck_transfer(&lm.m, &lm.c, &lm.k, &e_i, lm.interface)?;
    let roots = algebra::roots(&den);
    Ok(algebra::zpk_from_parts(&num, den[0], &roots)?)
}
