//! The Chen–Ricles (CR) explicit algorithm on a matrix-form substructure.

use super::core::{MCore, matrix_accessors};
use crate::banded::BandedCholesky;
use crate::error::StructureError;
use crate::integrators::RealTimeStructure;
use crate::matrices::spec::MatrixSpec;

/// [`crate::Cr`] on banded matrices: `v_{k+1} = v_k + Δt α a_k`,
/// `x_{k+1} = x_k + Δt v_k + Δt² α a_k`, `M a_{k+1} = p_{k+1} - r(x_{k+1}, v_{k+1})`, with
/// `α = (M + Δt/2 C + Δt²/4 K_0)⁻¹ M` applied through its banded Cholesky factor (computed
/// once). Per step: one internal-force pass (`K x + C v` and the elements), one mass solve
/// (a product for lumped masses), one product `M a` and one banded solve: O(n w) for
/// half-bandwidth `w`. Unconditionally stable for linear and softening structures; a time step
/// where a stiffening law (Bouc–Wen with `β > γ`) would make it unstable is refused.
///
/// # Reference
/// Chen C. & Ricles J. M. (2008), *Development of direct integration algorithms for structural
/// dynamics using discrete control theory*, J. Eng. Mech. ASCE 134(8), 676–683.
#[derive(Debug, Clone)]
pub(crate) struct MatrixCr {
    pub(crate) core: MCore,
    factor: BandedCholesky,
}

impl MatrixCr {
    pub fn new(spec: &MatrixSpec, dt: f64) -> Result<Self, StructureError> {
        let core = MCore::new(spec, dt)?;
        core.check_kr_limit(1.0, "CR")?;
        let b = &core.b;
        let a = b
            .mass
            .combine(1.0, &b.c_total, 0.5 * dt)
            .combine(1.0, &b.k0, 0.25 * dt * dt);
        let factor = a.cholesky().ok_or_else(|| {
            StructureError::invalid("", "M + dt/2 C + dt^2/4 K0 is not positive definite")
        })?;
        Ok(MatrixCr { core, factor })
    }

    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)
    }
}

impl RealTimeStructure for MatrixCr {
    matrix_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        c.pass(false);
        c.accelerations(ground_acc, interface_force);
        c.first = false;
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt = c.dt;
        c.b.mass.matvec(&c.a, &mut c.w);
        self.factor.solve_in_place(&mut c.w);
        for j in 0..c.x.len() {
            let w = c.w[j];
            c.x[j] += dt * (c.v[j] + dt * w);
            c.v[j] += dt * w;
        }
    }

    fn reset(&mut self) {
        self.core.reset();
    }
}
