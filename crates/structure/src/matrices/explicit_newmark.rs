//! The explicit Newmark method (β = 0, γ = ½) on a matrix-form substructure.

use super::core::{MCore, matrix_accessors};
use crate::banded::BandedCholesky;
use crate::error::StructureError;
use crate::integrators::RealTimeStructure;
use crate::matrices::spec::MatrixSpec;

/// [`crate::ExplicitNewmark`] on banded matrices: `x_{k+1} = x_k + Δt v_k + Δt²/2 a_k`,
/// `ṽ_{k+1} = v_k + Δt/2 a_k`, `(M + Δt/2 C) a_{k+1} = p_{k+1} - r(x_{k+1}, ṽ_{k+1})`,
/// `v_{k+1} = ṽ_{k+1} + Δt/2 a_{k+1}`; `M + Δt/2 C` (with the element dashpots) factorised
/// once. Stable for **`ω_max Δt ≤ 2`** (`ω_max` of `(M, K_max)`); a longer step is refused.
///
/// # Reference
/// Newmark N. M. (1959), *A method of computation for structural dynamics*, J. Eng. Mech. Div.
/// ASCE 85(EM3), 67–94.
#[derive(Debug, Clone)]
pub(crate) struct MatrixExplicitNewmark {
    pub(crate) core: MCore,
    factor: BandedCholesky,
}

impl MatrixExplicitNewmark {
    pub fn new(spec: &MatrixSpec, dt: f64) -> Result<Self, StructureError> {
        let core = MCore::new(spec, dt)?;
        core.check_central_limit("explicit Newmark")?;
        let e = core.b.mass.combine(1.0, &core.b.c_total, 0.5 * dt);
        let factor = e
            .cholesky()
            .ok_or_else(|| StructureError::invalid("", "M + dt/2 C is not positive definite"))?;
        Ok(MatrixExplicitNewmark { core, factor })
    }

    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)
    }
}

impl RealTimeStructure for MatrixExplicitNewmark {
    matrix_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        c.pass(false);
        if c.first {
            c.accelerations(ground_acc, interface_force);
            c.first = false;
        } else {
            let h = 0.5 * c.dt;
            let mut w = std::mem::take(&mut c.w);
            c.residual_into(ground_acc, interface_force, &mut w);
            self.factor.solve_in_place(&mut w);
            c.a.copy_from_slice(&w);
            for (vj, wj) in c.v.iter_mut().zip(&w) {
                *vj += h * wj;
            }
            c.w = w;
            c.b.element_forces(&c.v, &c.hforce, &mut c.sforce);
        }
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt = c.dt;
        let h = 0.5 * dt;
        for j in 0..c.a.len() {
            c.x[j] += dt * (c.v[j] + h * c.a[j]);
            c.v[j] += h * c.a[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
    }
}
