//! The Kolay–Ricles explicit α-method (KR-α).

use super::{Core, Operators, RealTimeStructure, common_accessors};
use crate::building::ShearBuildingSpec;
use crate::error::{StructureError, in_range};
use crate::model::ShearBuilding;

/// Scalar parameters of KR-α for a given `ρ∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KrParams {
    pub alpha_m: f64,
    pub alpha_f: f64,
    pub gamma: f64,
    pub beta: f64,
}

impl KrParams {
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 - alpha_m + alpha_f;
        let s = 1.0 - alpha_m + alpha_f;
        KrParams {
            alpha_m,
            alpha_f,
            gamma,
            beta: 0.25 * s * s,
        }
    }
}

/// The KR-α method: explicit, unconditionally stable for linear and softening structures,
/// second-order accurate, with numerical damping of the high frequencies controlled by the
/// spectral radius at infinite frequency `ρ∞ ∈ [0, 1]` (`ρ∞ = 1` is the CR algorithm).
///
/// With `α_m = (2ρ∞-1)/(ρ∞+1)`, `α_f = ρ∞/(ρ∞+1)`, `γ = ½ - α_m + α_f`,
/// `β = ¼(1 - α_m + α_f)²`, `A = M + γΔt C + βΔt² K_0`:
///
/// `v_{k+1} = v_k + Δt α1 a_k`, `x_{k+1} = x_k + Δt v_k + Δt² α2 a_k`,
/// `M [(I - α3) a_{k+1} + α3 a_k] = (1-α_f) g_{k+1} + α_f g_k`, `g = p - C v - r(x)`,
///
/// `α1 = A^-1 M`, `α2 = (½ + γ) α1`, `α3 = A^-1 (α_m M + α_f (γΔt C + βΔt² K_0))`.
/// The restoring force enters as `(1-α_f) r(x_{k+1}) + α_f r(x_k)` (force interpolation, as for a
/// measured force in a hybrid test), so the laws are always evaluated at the true displacements.
/// As for CR, the accuracy is second order from rest, with an O(Δt) persistent error after a
/// start from a state with nonzero acceleration.
///
/// No α-matrix is formed: with `B = α_m M + α_f S`, `S = γΔt C + βΔt² K_0` and `w = M⁻¹ R`,
/// `R = (1-α_f) g_{k+1} + α_f g_k`, `a_{k+1} = (A - B)⁻¹ [A w - B a_k]`, the right-hand side
/// formed as `R - α_m M a_k + S (w - α_f a_k)` (`M w = R`: one product with `S` instead of one
/// with `A` and one with `B`). `A` and `A - B` are factorised once. Per step: one internal-force
/// pass, one mass solve, one product with `S` and two with `M` (scalings for a lumped mass), two
/// solves. The two solves cannot be merged: `A` and `A - B` are different matrices unless
/// `ρ∞ = 1`, and `α1 a` and `α3`'s factor `(A - B)⁻¹` are each the cheapest exact way to apply
/// a dense inverse (a banded solve costs what a banded product does).
///
/// Generic over the storage of the matrices ([`Operators`]); `KrAlpha` alone is the shear
/// building's.
///
/// # Reference
/// Kolay C. & Ricles J. M. (2014), *Development of a family of unconditionally stable explicit
/// direct integration algorithms with controllable numerical energy dissipation*, Earthquake
/// Engng Struct. Dyn. 43(9), 1361–1380.
#[derive(Debug, Clone)]
pub struct KrAlpha<S: Operators = ShearBuilding> {
    pub(crate) core: Core<S>,
    params: KrParams,
    rho_inf: f64,
    /// `S = γΔt C + βΔt² K_0`.
    s_mat: S::Matrix,
    /// Factor of `A`.
    a_factor: S::Factor,
    /// Factor of `A - B`.
    d_factor: S::Factor,
    /// `g_k = p_k - C v_k - r(x_k)` of the previous step.
    g_prev: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
}

impl KrAlpha {
    /// Build for `spec` at time step `dt` (s) with spectral radius `rho_inf ∈ [0, 1]`.
    pub fn new(spec: &ShearBuildingSpec, dt: f64, rho_inf: f64) -> Result<Self, StructureError> {
        in_range("rho_inf", rho_inf, 0.0, 1.0)?;
        KrAlpha::on(ShearBuilding::from_spec(spec)?, dt, rho_inf)
    }
}

impl<S: Operators> KrAlpha<S> {
    /// Build on the built structure `b` at time step `dt` (s) with spectral radius
    /// `rho_inf ∈ [0, 1]`.
    pub fn on(b: S, dt: f64, rho_inf: f64) -> Result<Self, StructureError> {
        in_range("rho_inf", rho_inf, 0.0, 1.0)?;
        let core = Core::new(b, dt)?;
        core.b.check_kr_limit(dt, rho_inf, "KR-alpha")?;
        let p = KrParams::new(rho_inf);
        let (cs, ks) = (p.gamma * dt, p.beta * dt * dt);
        let s_mat = core.b.combination(0.0, cs, ks);
        let a_mat = core.b.combination(1.0, cs, ks);
        let b_mat = core
            .b
            .combination(p.alpha_m, p.alpha_f * cs, p.alpha_f * ks);
        let d_mat = S::combine(&a_mat, 1.0, &b_mat, -1.0);
        let what = "KR-alpha matrices are";
        let not_pd = || StructureError::invalid("", format!("{what} not positive definite"));
        let a_factor = core.b.factor(&a_mat).ok_or_else(not_pd)?;
        let d_factor = core.b.factor(&d_mat).ok_or_else(not_pd)?;
        let n = core.b.dofs();
        Ok(KrAlpha {
            core,
            params: p,
            rho_inf,
            s_mat,
            a_factor,
            d_factor,
            g_prev: vec![0.0; n],
            g: vec![0.0; n],
            y: vec![0.0; n],
        })
    }

    /// The spectral radius at infinite frequency.
    pub fn rho_inf(&self) -> f64 {
        self.rho_inf
    }

    /// Start from displacements `x0` (m) and velocities `v0` (m/s) instead of rest (also what
    /// `reset` returns to).
    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)?;
        self.g_prev.fill(0.0);
        Ok(())
    }
}

impl<S: Operators> RealTimeStructure for KrAlpha<S> {
    common_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        c.pass(false);
        let n = c.a.len();
        if c.first {
            c.residual_into(ground_acc, interface_force, &mut self.g);
            c.a.copy_from_slice(&self.g);
            c.b.mass_solve(&mut c.a);
            c.first = false;
        } else {
            let (af, am) = (self.params.alpha_f, self.params.alpha_m);
            // g = p - r, R = (1-α_f) g + α_f g_k (in w2) and its copy in w, in one pass.
            {
                let (g, gp, gl, r) = (
                    &mut self.g[..n],
                    &self.g_prev[..n],
                    &c.b.ground_load()[..n],
                    &c.r[..n],
                );
                let (rr, w) = (&mut c.w2[..n], &mut c.w[..n]);
                for j in 0..n {
                    let gj = gl[j] * ground_acc - r[j];
                    g[j] = gj;
                    let rj = (1.0 - af) * gj + af * gp[j];
                    rr[j] = rj;
                    w[j] = rj;
                }
                let i = c.b.interface();
                g[i] += interface_force;
                rr[i] += (1.0 - af) * interface_force;
                w[i] = rr[i];
            }
            c.b.mass_solve(&mut c.w);
            // a_{k+1} = (A - B)⁻¹ (R - α_m M a_k + S (w - α_f a_k)), w = M⁻¹ R (in c.w).
            {
                let (y, w, a) = (&mut self.y[..n], &c.w[..n], &c.a[..n]);
                for j in 0..n {
                    y[j] = w[j] - af * a[j];
                }
            }
            S::product(&self.s_mat, &self.y, &mut c.w);
            c.b.mass_product(&c.a, &mut self.y);
            {
                let (a, r, my, sw) = (&mut c.a[..n], &c.w2[..n], &self.y[..n], &c.w[..n]);
                for j in 0..n {
                    a[j] = r[j] - am * my[j] + sw[j];
                }
            }
            S::solve(&self.d_factor, &mut c.a);
        }
        std::mem::swap(&mut self.g, &mut self.g_prev);
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt = c.dt;
        let a2 = 0.5 + self.params.gamma;
        c.b.mass_product(&c.a, &mut c.w);
        S::solve(&self.a_factor, &mut c.w);
        let n = c.x.len();
        let (x, v, w) = (&mut c.x[..n], &mut c.v[..n], &c.w[..n]);
        for j in 0..n {
            x[j] += dt * (v[j] + a2 * dt * w[j]);
            v[j] += dt * w[j];
        }
    }

    fn reset(&mut self) {
        self.core.reset();
        self.g_prev.fill(0.0);
        self.g.fill(0.0);
    }
}
