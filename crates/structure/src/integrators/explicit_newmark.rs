//! The explicit Newmark method (β = 0, γ = ½).

use super::{Core, Operators, RealTimeStructure, common_accessors};
use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::model::ShearBuilding;

/// Newmark's method with `β = 0`, `γ = ½` in its one-step (predictor–corrector) form:
///
/// `x_{k+1} = x_k + Δt v_k + Δt²/2 a_k` (explicit), `ṽ_{k+1} = v_k + Δt/2 a_k`,
/// `(M + Δt/2 C) a_{k+1} = p_{k+1} - r(x_{k+1}) - C ṽ_{k+1}`, `v_{k+1} = ṽ_{k+1} + Δt/2 a_{k+1}`.
///
/// The form used in many pseudo-dynamic and real-time hybrid tests. Second-order accurate, no
/// numerical damping, stable for **`ω_max Δt ≤ 2`** (damping treated implicitly through
/// `M + Δt/2 C`, with the element dashpots, factorised once), with `ω_max` the highest natural
/// frequency of the linearised model with each law's largest tangent stiffness; a time step
/// beyond the limit is refused at build. Between `advance` and `complete` the velocities hold the
/// predictor `ṽ`. Algebraically equivalent to [`super::CentralDifference`]. Per step: one
/// internal-force pass and one solve.
///
/// Generic over the storage of the matrices ([`Operators`]); `ExplicitNewmark` alone is the
/// shear building's.
///
/// # Reference
/// Newmark N. M. (1959), *A method of computation for structural dynamics*, J. Eng. Mech. Div.
/// ASCE 85(EM3), 67–94; Nakashima M., Kato H. & Takaoka E. (1992), *Development of real-time
/// pseudo dynamic testing*, Earthquake Engng Struct. Dyn. 21(1), 79–92.
#[derive(Debug, Clone)]
pub struct ExplicitNewmark<S: Operators = ShearBuilding> {
    pub(crate) core: Core<S>,
    /// Factor of `M + Δt/2 C`.
    factor: S::Factor,
}

impl ExplicitNewmark {
    /// Build for `spec` at time step `dt` (s); refuses `ω_max Δt > 2`.
    pub fn new(spec: &ShearBuildingSpec, dt: f64) -> Result<Self, StructureError> {
        ExplicitNewmark::on(ShearBuilding::from_spec(spec)?, dt)
    }
}

impl<S: Operators> ExplicitNewmark<S> {
    /// Build on the built structure `b` at time step `dt` (s); refuses `ω_max Δt > 2`.
    pub fn on(b: S, dt: f64) -> Result<Self, StructureError> {
        let core = Core::new(b, dt)?;
        core.b.check_central_limit(dt, "explicit Newmark")?;
        let e = core.b.combination(1.0, 0.5 * dt, 0.0);
        let factor = core.factor(&e, "M + dt/2 C")?;
        Ok(ExplicitNewmark { core, factor })
    }

    /// Start from displacements `x0` (m) and velocities `v0` (m/s) instead of rest (also what
    /// `reset` returns to).
    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)
    }
}

impl<S: Operators> RealTimeStructure for ExplicitNewmark<S> {
    common_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        // r = r_h(x) + C ṽ (element forces at the predicted velocities).
        c.pass(false);
        if c.first {
            c.accelerations(ground_acc, interface_force);
            c.first = false;
        } else {
            let h = 0.5 * c.dt;
            let mut w = std::mem::take(&mut c.w);
            c.residual_into(ground_acc, interface_force, &mut w);
            S::solve(&self.factor, &mut w);
            c.a.copy_from_slice(&w);
            for (vj, wj) in c.v.iter_mut().zip(&w) {
                *vj += h * wj;
            }
            c.w = w;
            c.finish();
        }
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt = c.dt;
        let h = 0.5 * dt;
        let n = c.x.len();
        let (x, v, a) = (&mut c.x[..n], &mut c.v[..n], &c.a[..n]);
        for j in 0..n {
            x[j] += dt * (v[j] + h * a[j]);
            v[j] += h * a[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
    }
}
