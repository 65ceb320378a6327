//! The Kolay–Ricles explicit α-method (KR-α) on a matrix-form substructure.

use super::core::{MCore, matrix_accessors};
use crate::banded::{BandedCholesky, SymBanded};
use crate::error::{StructureError, in_range};
use crate::integrators::RealTimeStructure;
use crate::integrators::kr_alpha::KrParams;
use crate::matrices::spec::MatrixSpec;

/// [`crate::KrAlpha`] on banded matrices: with `A = M + γΔt C + βΔt² K_0` and
/// `B = α_m M + α_f (γΔt C + βΔt² K_0)`, `a_{k+1} = (A - B)⁻¹ [A M⁻¹ R - B a_k]`,
/// `R = (1-α_f) g_{k+1} + α_f g_k`, `g = p - r(x, v)`; `v_{k+1} = v_k + Δt A⁻¹ M a_k`,
/// `x_{k+1} = x_k + Δt v_k + (½ + γ) Δt² A⁻¹ M a_k`. `A` and `A - B` are factorised once
/// (banded Cholesky). With `w = M⁻¹ R` and `S = γΔt C + βΔt² K_0`, the right-hand side is
/// formed as `A w - B a_k = R - α_m M a_k + S (w - α_f a_k)` (`M w = R`: one banded product
/// instead of two). Per step: one internal-force pass, one mass solve, two banded solves, one
/// banded product with `S` and two with `M` (scalings when `M` is lumped), O(n w). Stability as for CR (refused where a stiffening law would make
/// it unstable).
///
/// # Reference
/// Kolay C. & Ricles J. M. (2014), *Development of a family of unconditionally stable explicit
/// direct integration algorithms with controllable numerical energy dissipation*, Earthquake
/// Engng Struct. Dyn. 43(9), 1361–1380.
#[derive(Debug, Clone)]
pub(crate) struct MatrixKrAlpha {
    pub(crate) core: MCore,
    params: KrParams,
    /// `S = γΔt C + βΔt² K_0`.
    s_mat: SymBanded,
    a_factor: BandedCholesky,
    d_factor: BandedCholesky,
    g_prev: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
}

impl MatrixKrAlpha {
    pub fn new(spec: &MatrixSpec, dt: f64, rho_inf: f64) -> Result<Self, StructureError> {
        in_range("rho_inf", rho_inf, 0.0, 1.0)?;
        let core = MCore::new(spec, dt)?;
        core.check_kr_limit(rho_inf, "KR-alpha")?;
        let p = KrParams::new(rho_inf);
        let b = &core.b;
        let ck = b.c_total.combine(p.gamma * dt, &b.k0, p.beta * dt * dt);
        let a_mat = b.mass.combine(1.0, &ck, 1.0);
        let b_mat = b.mass.combine(p.alpha_m, &ck, p.alpha_f);
        let d_mat = a_mat.combine(1.0, &b_mat, -1.0);
        let not_pd = || StructureError::invalid("", "KR-alpha matrices are not positive definite");
        let a_factor = a_mat.cholesky().ok_or_else(not_pd)?;
        let d_factor = d_mat.cholesky().ok_or_else(not_pd)?;
        let n = b.dofs();
        Ok(MatrixKrAlpha {
            core,
            params: p,
            s_mat: ck,
            a_factor,
            d_factor,
            g_prev: vec![0.0; n],
            g: vec![0.0; n],
            y: vec![0.0; n],
        })
    }

    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        self.core.set_initial_state(x0, v0)?;
        self.g_prev.fill(0.0);
        Ok(())
    }
}

impl RealTimeStructure for MatrixKrAlpha {
    matrix_accessors!();

    #[inline]
    fn complete(&mut self, ground_acc: f64, interface_force: f64) {
        let c = &mut self.core;
        c.pass(false);
        c.residual_into(ground_acc, interface_force, &mut self.g);
        if c.first {
            c.a.copy_from_slice(&self.g);
            c.b.mass_solve(&mut c.a);
            c.first = false;
        } else {
            let (af, am) = (self.params.alpha_f, self.params.alpha_m);
            for j in 0..c.w.len() {
                c.w2[j] = (1.0 - af) * self.g[j] + af * self.g_prev[j];
            }
            c.w.copy_from_slice(&c.w2);
            c.b.mass_solve(&mut c.w);
            // a_{k+1} = (A - B)⁻¹ (R - α_m M a_k + S (w - α_f a_k)), w = M⁻¹ R (in c.w).
            for j in 0..c.w.len() {
                self.y[j] = c.w[j] - af * c.a[j];
            }
            self.s_mat.matvec(&self.y, &mut c.w);
            c.b.mass.matvec(&c.a, &mut self.y);
            for j in 0..c.a.len() {
                c.a[j] = c.w2[j] - am * self.y[j] + c.w[j];
            }
            self.d_factor.solve_in_place(&mut c.a);
        }
        std::mem::swap(&mut self.g, &mut self.g_prev);
    }

    #[inline]
    fn advance(&mut self) {
        let c = &mut self.core;
        let dt = c.dt;
        let a2 = 0.5 + self.params.gamma;
        c.b.mass.matvec(&c.a, &mut c.w);
        self.a_factor.solve_in_place(&mut c.w);
        for j in 0..c.x.len() {
            let w = c.w[j];
            c.x[j] += dt * (c.v[j] + a2 * dt * w);
            c.v[j] += dt * w;
        }
    }

    fn reset(&mut self) {
        self.core.reset();
        self.g_prev.fill(0.0);
        self.g.fill(0.0);
    }
}
