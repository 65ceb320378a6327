//! Numerical substructures given by their matrices ([`MatrixSpec`]): mass (full or lumped),
//! damping (a matrix, Rayleigh or modal ratios), the stiffness of the linear part, the
//! influence vector of the ground motion, the interface DOF, and nonlinear elements (any
//! hysteresis law, with a dashpot) between two DOFs or a DOF and the ground, in parallel with
//! the linear part.
//!
//! The same four real-time schemes as for shear buildings run on them behind
//! [`RealTimeStructure`], on banded matrices ([`crate::banded`]): every matrix a scheme inverts
//! is factorised once at construction, a step costs O(n w) for half-bandwidth `w` and allocates
//! nothing; implicit Newmark gives the offline reference. [`crate::NumericalSpec`] holds either
//! form, and [`crate::ShearBuildingSpec::to_matrices`] writes a shear building in this form.
//!
//! | scheme | per step | refused |
//! |---|---|---|
//! | CR | force pass, mass solve, `M a`, one banded solve | a step where a stiffening law (Bouc–Wen, `β > γ`) makes it unstable |
//! | KR-α | force pass, mass solve, three banded products, two banded solves | as CR |
//! | central difference | force pass, one banded solve | `ω_max Δt > 2`, `ω_max` of `(M, K_max)` |
//! | explicit Newmark | force pass, one banded solve | `ω_max Δt > 2` |
//!
//! `ω_max` comes from the dense generalised eigenproblem up to 400 DOFs and from 300 power
//! iterations on `M⁻¹ K_max` above (raised by 1 % as a margin: an estimate, not a bound).

mod central_difference;
mod core;
mod cr;
mod explicit_newmark;
mod files;
mod input;
mod kr_alpha;
mod model;
mod newmark;
mod spec;

pub use input::{MatrixInput, SymSparse};
pub use model::MatrixStructure;
pub use spec::{Assembled, ElementSpec, MODAL_MAX_DOFS, MatrixSpec};

use crate::error::StructureError;
use crate::integrators::{IntegratorSpec, RealTimeStructure, check_dt};
use crate::simulate::{PartialResponse, Response, SimulationMethod};
use central_difference::MatrixCentralDifference;
use cr::MatrixCr;
use explicit_newmark::MatrixExplicitNewmark;
use kr_alpha::MatrixKrAlpha;
use newmark::MatrixNewmark;

/// Build a real-time matrix-form substructure (the step is checked against the scheme's
/// stability limit).
pub(crate) fn build_realtime(
    spec: &MatrixSpec,
    integrator: &IntegratorSpec,
    dt: f64,
) -> Result<Box<dyn RealTimeStructure>, StructureError> {
    integrator.validate()?;
    Ok(match *integrator {
        IntegratorSpec::Cr => Box::new(MatrixCr::new(spec, dt)?),
        IntegratorSpec::KrAlpha { rho_inf } => Box::new(MatrixKrAlpha::new(spec, dt, rho_inf)?),
        IntegratorSpec::CentralDifference => Box::new(MatrixCentralDifference::new(spec, dt)?),
        IntegratorSpec::ExplicitNewmark => Box::new(MatrixExplicitNewmark::new(spec, dt)?),
    })
}

/// A scheme and its state, for the offline simulation's extra channels.
trait WithCore: RealTimeStructure {
    fn core(&self) -> &core::MCore;
}
macro_rules! with_core {
    ($($t:ty),*) => { $(impl WithCore for $t { fn core(&self) -> &core::MCore { &self.core } })* };
}
with_core!(
    MatrixCr,
    MatrixKrAlpha,
    MatrixCentralDifference,
    MatrixExplicitNewmark
);

/// Offline simulation of a matrix-form substructure (see [`crate::simulate_partial_from`]).
pub(crate) fn simulate_partial_from(
    spec: &MatrixSpec,
    method: SimulationMethod,
    dt: f64,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
    x0: &[f64],
    v0: &[f64],
) -> Result<PartialResponse, StructureError> {
    check_dt(dt)?;
    let steps = ground_acc.len();
    crate::simulate::check_inputs(steps, ground_acc, interface_force)?;
    let f_at = |k: usize| interface_force.map_or(0.0, |f| f[k]);
    let mut out = Response::with_capacity(dt, steps);
    let explicit = |s: &mut dyn WithCore, out: &mut Response| -> Option<StructureError> {
        for (k, &ag) in ground_acc.iter().enumerate() {
            s.complete(ag, f_at(k));
            let c = s.core();
            if c.x.iter().any(|v| !v.is_finite()) {
                return Some(StructureError::Diverged {
                    step: k,
                    time: k as f64 * dt,
                });
            }
            out.x.push(c.x.clone());
            out.v.push(c.v.clone());
            out.a.push(c.a.clone());
            out.drift.push(c.drift.clone());
            out.storey_force.push(c.sforce.clone());
            out.hysteretic_force.push(c.hforce.clone());
            out.iterations.push(0);
            s.advance();
        }
        None
    };
    let failure = match method {
        SimulationMethod::Explicit(integ) => {
            integ.validate()?;
            match integ {
                IntegratorSpec::Cr => {
                    let mut s = MatrixCr::new(spec, dt)?;
                    s.set_initial_state(x0, v0)?;
                    explicit(&mut s, &mut out)
                }
                IntegratorSpec::KrAlpha { rho_inf } => {
                    let mut s = MatrixKrAlpha::new(spec, dt, rho_inf)?;
                    s.set_initial_state(x0, v0)?;
                    explicit(&mut s, &mut out)
                }
                IntegratorSpec::CentralDifference => {
                    let mut s = MatrixCentralDifference::new(spec, dt)?;
                    s.set_initial_state(x0, v0)?;
                    explicit(&mut s, &mut out)
                }
                IntegratorSpec::ExplicitNewmark => {
                    let mut s = MatrixExplicitNewmark::new(spec, dt)?;
                    s.set_initial_state(x0, v0)?;
                    explicit(&mut s, &mut out)
                }
            }
        }
        SimulationMethod::ImplicitNewmark(opts) => {
            let b = MatrixStructure::from_spec(spec)?;
            let n = b.dofs();
            crate::integrators::check_initial_state(n, x0, v0)?;
            let mut nm = MatrixNewmark::new(b, dt, opts, x0, v0)?;
            let e = nm.b.elements();
            let mut drift = vec![0.0; e];
            let mut sf = vec![0.0; e];
            let mut failure = None;
            for (k, &ag) in ground_acc.iter().enumerate() {
                if k == 0 {
                    nm.start(ag, f_at(0));
                } else if let Err(e) = nm.step(k, ag, f_at(k)) {
                    failure = Some(e);
                    break;
                }
                if nm.x.iter().any(|v| !v.is_finite()) {
                    failure = Some(StructureError::Diverged {
                        step: k,
                        time: k as f64 * dt,
                    });
                    break;
                }
                nm.b.drifts(&nm.x, &mut drift);
                nm.b.element_forces(&nm.v, &nm.hforce, &mut sf);
                out.x.push(nm.x.clone());
                out.v.push(nm.v.clone());
                out.a.push(nm.a.clone());
                out.drift.push(drift.clone());
                out.storey_force.push(sf.clone());
                out.hysteretic_force.push(nm.hforce.clone());
                out.iterations.push(nm.iterations);
            }
            failure
        }
    };
    Ok(PartialResponse {
        response: out,
        failure,
    })
}
