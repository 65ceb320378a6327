//! The central-difference method.

use super::{Core, Operators, RealTimeStructure, common_accessors};
use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::model::ShearBuilding;

/// The central-difference method in its two-step form:
///
/// `x_{k+1} = 2x_k - x_{k-1} + Δt² a_k`, `v_k = (x_{k+1} - x_{k-1}) / (2Δt)`,
/// `(M + Δt/2 C) a_k = p_k - r(x_k) - C (x_k - x_{k-1})/Δt`,
///
/// started with `x_{-1} = x_0 - Δt v_0 + Δt²/2 a_0` (`M a_0 = p_0 - C v_0 - r(x_0)`). Explicit in
/// displacement, second-order accurate, no numerical damping, stable for
/// **`ω_max Δt ≤ 2`** (independent of the damping, which is treated implicitly through
/// `M + Δt/2 C`, with the element dashpots, factorised once); `ω_max` is the highest natural
/// frequency of the linearised model with each law's largest tangent stiffness. A time step
/// beyond the limit is refused at build. Gives the same displacements as
/// [`super::ExplicitNewmark`] (to round-off). Per step: one internal-force pass and one solve.
///
/// Generic over the storage of the matrices ([`Operators`]); `CentralDifference` alone is the
/// shear building's.
///
/// # Reference
/// Bathe K.-J. (1996), *Finite Element Procedures*, Prentice Hall, §9.2.1; Chopra A. K. (2012),
/// *Dynamics of Structures*, 4th ed., §5.3.
#[derive(Debug, Clone)]
pub struct CentralDifference<S: Operators = ShearBuilding> {
    pub(crate) core: Core<S>,
    /// Factor of `M + Δt/2 C`.
    factor: S::Factor,
    /// `x_k - x_{k-1}`.
    dx: Vec<f64>,
}

impl CentralDifference {
    /// Build for `spec` at time step `dt` (s); refuses `ω_max Δt > 2`.
    pub fn new(spec: &ShearBuildingSpec, dt: f64) -> Result<Self, StructureError> {
        CentralDifference::on(ShearBuilding::from_spec(spec)?, dt)
    }
}

impl<S: Operators> CentralDifference<S> {
    /// Build on the built structure `b` at time step `dt` (s); refuses `ω_max Δt > 2`.
    pub fn on(b: S, dt: f64) -> Result<Self, StructureError> {
        let core = Core::new(b, dt)?;
        core.b.check_central_limit(dt, "central difference")?;
        let e = core.b.combination(1.0, 0.5 * dt, 0.0);
        let factor = core.factor(&e, "M + dt/2 C")?;
        let n = core.b.dofs();
        Ok(CentralDifference {
            core,
            factor,
            dx: vec![0.0; n],
        })
    }

    /// Start from displacements `x0` (m) and velocities `v0` (m/s) instead of rest (also what
    /// `reset` returns to).
    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)?;
        self.dx.fill(0.0);
        Ok(())
    }
}

impl<S: Operators> RealTimeStructure for CentralDifference<S> {
    common_accessors!();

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
            // Backward-difference velocity (x_k - x_{k-1})/Δt for the explicit part of C v.
            for j in 0..n {
                c.w2[j] = self.dx[j] / dt;
            }
            c.pass(true);
            let mut w = std::mem::take(&mut c.w);
            c.residual_into(ground_acc, interface_force, &mut w);
            S::solve(&self.factor, &mut w);
            let h = 0.5 * dt;
            {
                let (a, v, vb, ws) = (&mut c.a[..n], &mut c.v[..n], &c.w2[..n], &w[..n]);
                for j in 0..n {
                    a[j] = ws[j];
                    v[j] = vb[j] + h * ws[j];
                }
            }
            c.w = w;
            c.finish();
        }
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt2 = c.dt * c.dt;
        let n = c.x.len();
        let (x, a, dx) = (&mut c.x[..n], &c.a[..n], &mut self.dx[..n]);
        for j in 0..n {
            dx[j] += dt2 * a[j];
            x[j] += dx[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
        self.dx.fill(0.0);
    }
}
