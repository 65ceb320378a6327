//! The Chen–Ricles (CR) explicit algorithm.

use super::{Core, Operators, RealTimeStructure, common_accessors};
use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::model::ShearBuilding;

/// The CR algorithm: explicit in displacement *and* velocity, unconditionally stable for linear
/// and stiffness-softening structures, second-order accurate, no numerical damping.
///
/// `v_{k+1} = v_k + Δt α a_k`, `x_{k+1} = x_k + Δt v_k + Δt² α a_k`,
/// `M a_{k+1} = p_{k+1} - C v_{k+1} - r(x_{k+1})`,
/// with `α = 4 (4M + 2Δt C + Δt² K_0)^-1 M` built on the initial stiffness. On a linear structure
/// its poles are those of the trapezoidal rule (average-acceleration Newmark): no amplitude
/// decay, period error O((ωΔt)²); on a structure that stiffens beyond `K_0` by a ratio `r` it is
/// stable while `Ω0² (r-1) ≤ 4` (checked at build). Started from rest with loads that start at
/// zero (a real-time test) it is second-order accurate; started from a state with a nonzero
/// acceleration (e.g. [`Cr::set_initial_state`] with a displacement) its first step leaves an
/// O(Δt) velocity error that persists without growing (measured in `tests/integrators.rs`).
///
/// `α` is the dense inverse of a sparse matrix: it is never formed, `advance` applies it with a
/// precomputed factorisation of `M + Δt/2 C + Δt²/4 K_0`. Per step: one internal-force pass, one
/// mass solve (a scaling for a lumped mass), one product `M a` and one solve; O(n) for a shear
/// building, O(n w) for banded matrices of half-bandwidth `w`.
///
/// Generic over the storage of the matrices ([`Operators`]); `Cr` alone is the shear building's.
///
/// # Reference
/// Chen C. & Ricles J. M. (2008), *Development of direct integration algorithms for structural
/// dynamics using discrete control theory*, J. Eng. Mech. ASCE 134(8), 676–683.
#[derive(Debug, Clone)]
pub struct Cr<S: Operators = ShearBuilding> {
    pub(crate) core: Core<S>,
    /// Factor of `M + Δt/2 C + Δt²/4 K_0` (so that `α = (that)^-1 M`).
    factor: S::Factor,
}

impl Cr {
    /// Build for `spec` at time step `dt` (s).
    pub fn new(spec: &ShearBuildingSpec, dt: f64) -> Result<Self, StructureError> {
        Cr::on(ShearBuilding::from_spec(spec)?, dt)
    }
}

impl<S: Operators> Cr<S> {
    /// Build on the built structure `b` at time step `dt` (s).
    pub fn on(b: S, dt: f64) -> Result<Self, StructureError> {
        let core = Core::new(b, dt)?;
        core.b.check_kr_limit(dt, 1.0, "CR")?;
        let a = core.b.combination(1.0, 0.5 * dt, 0.25 * dt * dt);
        let factor = core.factor(&a, "M + dt/2 C + dt^2/4 K0")?;
        Ok(Cr { core, factor })
    }

    /// Start from displacements `x0` (m) and velocities `v0` (m/s) instead of rest (also what
    /// `reset` returns to). The laws are loaded monotonically to `x0` at the first `complete`.
    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)
    }
}

impl<S: Operators> RealTimeStructure for Cr<S> {
    common_accessors!();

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
        // w = α a = (M + Δt/2 C + Δt²/4 K0)^-1 M a.
        c.b.mass_product(&c.a, &mut c.w);
        S::solve(&self.factor, &mut c.w);
        let n = c.x.len();
        let (x, v, w) = (&mut c.x[..n], &mut c.v[..n], &c.w[..n]);
        for j in 0..n {
            x[j] += dt * (v[j] + dt * w[j]);
            v[j] += dt * w[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
    }
}
