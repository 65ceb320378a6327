//! The central-difference method on a matrix-form substructure.

use super::core::{MCore, matrix_accessors};
use crate::banded::BandedCholesky;
use crate::error::StructureError;
use crate::integrators::RealTimeStructure;
use crate::matrices::spec::MatrixSpec;

/// [`crate::CentralDifference`] on banded matrices:
/// `(M + Δt/2 C) a_k = p_k - r(x_k, (x_k - x_{k-1})/Δt)`, `x_{k+1} = 2x_k - x_{k-1} + Δt² a_k`,
/// `M + Δt/2 C` (with the element dashpots) factorised once. Stable for **`ω_max Δt ≤ 2`**
/// with `ω_max` the highest natural frequency of `(M, K_max)` (each law at its largest
/// tangent); a longer step is refused at build.
///
/// # Reference
/// Bathe K.-J. (1996), *Finite Element Procedures*, Prentice Hall, §9.2.1.
#[derive(Debug, Clone)]
pub(crate) struct MatrixCentralDifference {
    pub(crate) core: MCore,
    factor: BandedCholesky,
    dx: Vec<f64>,
}

impl MatrixCentralDifference {
    pub fn new(spec: &MatrixSpec, dt: f64) -> Result<Self, StructureError> {
        let core = MCore::new(spec, dt)?;
        core.check_central_limit("central difference")?;
        let e = core.b.mass.combine(1.0, &core.b.c_total, 0.5 * dt);
        let factor = e
            .cholesky()
            .ok_or_else(|| StructureError::invalid("", "M + dt/2 C is not positive definite"))?;
        let n = core.b.dofs();
        Ok(MatrixCentralDifference {
            core,
            factor,
            dx: vec![0.0; n],
        })
    }

    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)?;
        self.dx.fill(0.0);
        Ok(())
    }
}

impl RealTimeStructure for MatrixCentralDifference {
    matrix_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        let dt = c.dt;
        let n = c.a.len();
        if c.first {
            c.pass(false);
            c.accelerations(ground_acc, interface_force);
            for j in 0..n {
                self.dx[j] = dt * c.v[j] - 0.5 * dt * dt * c.a[j];
            }
            c.first = false;
        } else {
            for j in 0..n {
                c.w2[j] = self.dx[j] / dt;
            }
            c.pass(true);
            let mut w = std::mem::take(&mut c.w);
            c.residual_into(ground_acc, interface_force, &mut w);
            self.factor.solve_in_place(&mut w);
            for j in 0..n {
                c.a[j] = w[j];
                c.v[j] = c.w2[j] + 0.5 * dt * w[j];
            }
            c.w = w;
            c.b.element_forces(&c.v, &c.hforce, &mut c.sforce);
        }
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt2 = c.dt * c.dt;
        for j in 0..c.a.len() {
            self.dx[j] += dt2 * c.a[j];
            c.x[j] += self.dx[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
        self.dx.fill(0.0);
    }
}
