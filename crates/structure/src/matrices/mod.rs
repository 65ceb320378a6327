//! Numerical substructures given by their matrices ([`MatrixSpec`]): mass (full or lumped),
//! damping (a matrix, Rayleigh or modal ratios), the stiffness of the linear part, the
//! influence vector of the ground motion, the interface DOF, and nonlinear elements (any
//! hysteresis law, with a dashpot) between two DOFs or a DOF and the ground, in parallel with
//! the linear part.
//!
//! The same four real-time schemes as for shear buildings (one implementation each, in
//! [`crate::integrators`]) run on them behind [`RealTimeStructure`], through this form's
//! [`crate::integrators::Operators`] (`operators.rs`): banded matrices ([`crate::banded`]), and
//! for models of at most [`SMALL_MAX_DOFS`] DOFs dense fixed-size arrays with precomputed
//! inverses ([`SmallDense`]), chosen by the size. Every matrix a scheme inverts is factorised
//! once at construction, a step costs O(n w) for half-bandwidth `w` and allocates nothing;
//! implicit Newmark gives the offline reference. [`crate::NumericalSpec`] holds either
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

mod files;
mod input;
mod model;
mod newmark;
mod operators;
mod spec;

pub use input::{MatrixInput, SymSparse};
pub use model::MatrixStructure;
pub use operators::{MatrixFactor, SMALL_MAX_DOFS, SmallDense};
pub use spec::{Assembled, ElementSpec, MODAL_MAX_DOFS, MatrixSpec};

use crate::error::StructureError;
use crate::integrators::{
    IntegratorSpec, RealTimeStructure, build_on, check_dt, simulate_explicit,
};
use crate::simulate::{PartialResponse, Response, SimulationMethod};
use newmark::MatrixNewmark;

/// Build a real-time matrix-form substructure (the step is checked against the scheme's
/// stability limit).
pub(crate) fn build_realtime(
    spec: &MatrixSpec,
    integrator: &IntegratorSpec,
    dt: f64,
) -> Result<Box<dyn RealTimeStructure>, StructureError> {
    integrator.validate()?;
    Ok(build_on(MatrixStructure::from_spec(spec)?, integrator, dt)?)
}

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
    let failure = match method {
        SimulationMethod::Explicit(integ) => {
            integ.validate()?;
            return simulate_explicit(
                MatrixStructure::from_spec(spec)?,
                &integ,
                dt,
                ground_acc,
                interface_force,
                x0,
                v0,
            );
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
