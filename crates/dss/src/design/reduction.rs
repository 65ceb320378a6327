//! The numerical substructure's interface model for the design at finite-element size: a
//! reduced-order model through `dss-lti`'s state space, never through high-order polynomials.
//!
//! The direct route ([`super::mck::mck_transfer`]) interpolates `det(M s² + C s + K)`, a
//! polynomial of degree `2n`; beyond a few degrees of freedom its coefficients span hundreds of
//! orders of magnitude and the route degenerates (the 72-DOF OpenSees frame of
//! `examples/fe-frame.toml` gives "singular for every s tried"). Above [`DIRECT_MAX_DOFS`] the
//! design therefore starts from a Ritz reduction of the linear model:
//!
//! * the basis is `m` undamped modes `Φ_m` (`K φ = ω² M φ`, mass-normalised) augmented by Ritz
//!   vectors: the two *static corrections* `K⁻¹ e_i` (interface force) and `K⁻¹ ι_g` (ground
//!   load), and the real and imaginary parts of the full responses `(−ω²M + iωC + K)⁻¹ f` to both
//!   loads at `ω_max` and `ω_max/2`, all made M-orthogonal to the modes and to each other (the
//!   modal truncation augmentation method, with interpolation points). Because those responses
//!   lie in the basis, the Galerkin projection `M_r = VᵀMV`, `C_r = VᵀCV`, `K_r = VᵀKV`
//!   reproduces both interface responses exactly at `ω = 0`, `ω_max/2` and `ω_max`, the truncated
//!   modes' static flexibility included. The frequency points matter when `C` is not
//!   proportional to `K` (OpenSees' Rayleigh damping on the beam-columns only, zero-length springs
//!   undamped): the truncated modes then do not respond quasi-statically inside the band, and
//!   static correction alone stalls (for `examples/fe-frame.toml` at 1.7 % until almost every mode
//!   is kept). The projection of symmetric positive `M, C, K` keeps the reduced model stable. For
//!   a free–free structure (`K` singular) the static vectors use `K + σM`, `σ` a hundredth of the
//!   lowest elastic `ω²`.
//! * The modes are added in the order of their largest contribution to the interface responses
//!   on the grid beyond the static correction (rigid-body modes first).
//! * `ẋ = A x + B f` with `x = [q; q̇]`, `y = V_iᵀ q` is a [`dss_lti::Ss`]; `Ḡn` and `Ḡ1` are its two
//!   SISO transfer functions: one `A`, so identical poles (its eigenvalues), which cancel exactly
//!   in the algebra; the zeros are the eigenvalues of the zero dynamics (see
//!   `zeros_relative_degree_two`), never the roots of a polynomial. `Ḡu = Ḡts (1 + Ḡn Ḡp)` takes
//!   its zeros from the eigenvalues of the reduced model coupled to the physical SDOF model
//!   ([`SecondOrder::coupled`]), so no sum of high-order polynomials is formed either.
//! * `m` is chosen automatically: the smallest number of modes for which both `Ḡn` and `Ḡ1`, as the
//!   zero–pole–gain forms the design then uses, agree with a direct complex solve of
//!   `(−ω²M + iωC + K) x = f` of the full model at every point of a frequency grid up to the stated
//!   frequency within the stated error, `max_ω |Ĝ − G| / max_ω |G|`. The grid has 160 logarithmic
//!   points from a thousandth of the frequency up to it, plus every natural frequency below it.
//!   The result (modes kept, order, errors) is reported in [`ReducedModel`] and by `dss design`.
//!
//! # Reference
//! Craig, R. R., Kurdila, A. J. (2006), *Fundamentals of Structural Dynamics*, 2nd ed., Wiley,
//! §14.5 (mode-displacement method with static correction). Dickens, J. M., Nakagawa, J. M.,
//! Wittbrodt, M. J. (1997), *A critique of mode acceleration and modal truncation augmentation
//! methods for modal response analysis*, Computers & Structures 62(6), 985–998.

use dss_lti::{Continuous, Ss, Zpk};
use dss_structure::LinearModel;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use super::DesignError;

/// Models with at most this many degrees of freedom take the direct (exact) polynomial route;
/// larger ones are reduced.
pub const DIRECT_MAX_DOFS: usize = 8;

/// Points of the logarithmic part of the checking grid.
const GRID_POINTS: usize = 160;

/// What the reduction must achieve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReductionParams {
    /// Highest frequency (Hz) up to which the reduced interface response must match the full
    /// one. `None`: the transfer system's equivalent bandwidth `a/(2π)`.
    pub max_frequency_hz: Option<f64>,
    /// Largest allowed error `max_ω |Ĝ − G| / max_ω |G|` of `Ḡn` and of `Ḡ1` (default 1 %).
    pub tolerance: f64,
}

impl Default for ReductionParams {
    fn default() -> Self {
        Self {
            max_frequency_hz: None,
            tolerance: 0.01,
        }
    }
}

/// How the numerical substructure's interface model was obtained (reported by `dss design`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "route", rename_all = "snake_case")]
pub enum InterfaceModel {
    /// The exact transfer functions of the full `M, C, K` (at most [`DIRECT_MAX_DOFS`] DOFs).
    Direct {
        /// Degrees of freedom of the model.
        dofs: usize,
    },
    /// A reduced-order model (see the module documentation).
    Reduced(ReducedModel),
}

/// The reduced interface model's size and measured accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReducedModel {
    /// Degrees of freedom of the full model.
    pub dofs: usize,
    /// Undamped modes kept.
    pub modes: usize,
    /// Ritz vectors added to the modes (static corrections and the responses at `ω_max`,
    /// `ω_max/2`; at most 10, fewer where already in the span).
    pub ritz_vectors: usize,
    /// States of the reduced model (`2 × (modes + ritz_vectors)`).
    pub states: usize,
    /// Highest natural frequency kept (Hz; 0 without modes).
    pub highest_mode_hz: f64,
    /// The frequency up to which it was checked (Hz).
    pub max_frequency_hz: f64,
    /// The error allowed.
    pub tolerance: f64,
    /// Error of `Ḡn` (interface force → interface displacement) on the grid.
    pub error_g_n: f64,
    /// Error of `Ḡ1` (ground acceleration → interface displacement) on the grid.
    pub error_g1: f64,
    /// Frequencies checked.
    pub points: usize,
}

/// `(Ḡn, Ḡ1, states, Ritz vectors, second-order model)` of one candidate reduction.
type ReducedPair = (Zpk<Continuous>, Zpk<Continuous>, usize, usize, SecondOrder);

/// The reduced model in second-order form, `M_r q̈ + C_r q̇ + K_r q = V_iᵀ f`, `x_i = V_iᵀ q`
/// (collocated: the output vector is the interface force's input vector).
#[derive(Debug, Clone)]
pub struct SecondOrder {
    /// `M_r`.
    pub m: DMatrix<f64>,
    /// `C_r`.
    pub c: DMatrix<f64>,
    /// `K_r`.
    pub k: DMatrix<f64>,
    /// `V_i`, the interface DOF's row of the basis.
    pub out: DVector<f64>,
}

impl SecondOrder {
    /// The zeros and gain of `1 + Ḡn·(m_p s² + c_p s + k_p)`: the poles of the reduced model with
    /// the physical substructure's linear SDOF model attached at the interface (the eigenvalues
    /// of `(M_r + m_p V_i V_iᵀ) s² + (C_r + c_p V_i V_iᵀ) s + (K_r + k_p V_i V_iᵀ)`), and the ratio
    /// `det(M_r + m_p V_i V_iᵀ)/det M_r = 1 + m_p V_iᵀ M_r⁻¹ V_i` of the two characteristic
    /// polynomials' leading coefficients. No polynomial is formed.
    pub fn coupled(&self, mp: f64, cp: f64, kp: f64) -> Result<(Vec<Complex64>, f64), DesignError> {
        let r = self.out.len();
        let vv = &self.out * self.out.transpose();
        let m = &self.m + &vv * mp;
        let c = &self.c + &vv * cp;
        let k = &self.k + &vv * kp;
        let chol = m.clone().cholesky().ok_or_else(|| {
            DesignError::Model("the coupled reduced mass matrix is not positive definite".into())
        })?;
        let m_inv = chol.inverse();
        let mk = -(&m_inv * k);
        let mc = -(&m_inv * c);
        let a = first_order(&mk, &mc);
        let poles = Ss::new(
            a,
            DMatrix::zeros(2 * r, 1),
            DMatrix::zeros(1, 2 * r),
            DMatrix::zeros(1, 1),
            Continuous,
        )?
        .poles()?;
        let mr_inv = self
            .m
            .clone()
            .cholesky()
            .map(|c| c.inverse())
            .ok_or_else(|| {
                DesignError::Model("the reduced mass matrix is not positive definite".into())
            })?;
        let lead = 1.0 + mp * self.out.dot(&(&mr_inv * &self.out));
        Ok((poles, lead))
    }
}

/// `[[0, I], [−M⁻¹K, −M⁻¹C]]`.
fn first_order(mk: &DMatrix<f64>, mc: &DMatrix<f64>) -> DMatrix<f64> {
    let r = mk.nrows();
    DMatrix::from_fn(2 * r, 2 * r, |i, j| match (i < r, j < r) {
        (true, true) => 0.0,
        (true, false) => {
            if j - r == i {
                1.0
            } else {
                0.0
            }
        }
        (false, true) => mk[(i - r, j)],
        (false, false) => mc[(i - r, j - r)],
    })
}

/// The modes in the order they are added: by their largest contribution to the interface
/// responses on the grid beyond what the static correction already holds,
/// `max_ω |φ_i|·max(|φ_i|/peak_n, |φᵀι_g|/peak_1)·|1/(ω_j² − ω² + 2iζ_jω_jω) − 1/ω_j²|`;
/// rigid-body modes first. Modes that barely move the interface come last.
fn ranking(
    lm: &LinearModel,
    modal: &dss_structure::Modal,
    grid: &[f64],
    full: &(Vec<Complex64>, Vec<Complex64>),
) -> Vec<usize> {
    let peak = |h: &[Complex64]| {
        h.iter()
            .fold(0.0_f64, |a, v| a.max(v.norm()))
            .max(f64::MIN_POSITIVE)
    };
    let (pn, p1) = (peak(&full.0), peak(&full.1));
    let n = modal.omega.len();
    let score: Vec<f64> = (0..n)
        .map(|j| {
            let w = modal.omega[j];
            if w <= 0.0 {
                return f64::INFINITY;
            }
            let phi = modal.shapes.column(j);
            let pi = phi[lm.interface];
            let pg = phi.dot(&lm.ground);
            let weight = pi.abs() * (pi.abs() / pn).max(pg.abs() / p1);
            let z = if modal.zeta[j].is_finite() {
                modal.zeta[j]
            } else {
                0.0
            };
            grid.iter()
                .map(|&x| {
                    let d = Complex64::new(w * w - x * x, 2.0 * z * w * x);
                    (d.inv() - 1.0 / (w * w)).norm()
                })
                .fold(0.0_f64, f64::max)
                * weight
        })
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
    order
}

/// `Ḡn`, `Ḡ1` (sharing their poles) of a reduced model of `lm` meeting `p`, with the report and
/// the reduced second-order model.
pub fn reduce(
    lm: &LinearModel,
    p: &ReductionParams,
    default_max_rad_s: Result<f64, String>,
) -> Result<(Zpk<Continuous>, Zpk<Continuous>, ReducedModel, SecondOrder), DesignError> {
    if !(p.tolerance.is_finite() && p.tolerance > 0.0 && p.tolerance < 1.0) {
        return Err(DesignError::Parameter {
            key: "reduction.tolerance",
            msg: format!("must be a number in (0, 1), got {}", p.tolerance),
        });
    }
    let w_max = match p.max_frequency_hz {
        Some(f) if f.is_finite() && f > 0.0 => 2.0 * std::f64::consts::PI * f,
        Some(f) => {
            return Err(DesignError::Parameter {
                key: "reduction.max_frequency_hz",
                msg: format!("must be a positive frequency (Hz), got {f}"),
            });
        }
        None => default_max_rad_s.map_err(|e| {
            DesignError::Unrealisable(format!(
                "the reduced model's frequency range cannot be derived ({e}); give `reduction.max_frequency_hz`"
            ))
        })?,
    };
    let n = lm.dofs();
    let modal = lm
        .modal()
        .map_err(|e| DesignError::Model(format!("modes of the numerical model: {e}")))?;
    let iface = lm.interface;
    let e_i = DVector::from_fn(n, |r, _| if r == iface { 1.0 } else { 0.0 });
    let statics = static_vectors(lm, w_max, &modal.omega, &[e_i.clone(), lm.ground.clone()])?;
    let grid = grid(w_max, &modal.omega);
    let full = full_response(lm, &e_i, &grid)?;
    let order = ranking(lm, &modal, &grid, &full);
    let mut last = None;
    for m in 0..=n {
        let mut kept = order[..m].to_vec();
        kept.sort_unstable();
        let (g_n, g1, states, nstat, second) = reduced_pair(lm, &modal.shapes, &kept, &statics)?;
        let err_n = error(&g_n, &grid, &full.0);
        let err_1 = error(&g1, &grid, &full.1);
        let report = ReducedModel {
            dofs: n,
            modes: m,
            ritz_vectors: nstat,
            states,
            highest_mode_hz: if m == 0 {
                0.0
            } else {
                modal.omega[kept[m - 1]] / (2.0 * std::f64::consts::PI)
            },
            max_frequency_hz: w_max / (2.0 * std::f64::consts::PI),
            tolerance: p.tolerance,
            error_g_n: err_n,
            error_g1: err_1,
            points: grid.len(),
        };
        if err_n <= p.tolerance && err_1 <= p.tolerance {
            return Ok((g_n, g1, report, second));
        }
        last = Some(report);
    }
    let r = last.expect("n ≥ 1");
    Err(DesignError::Unrealisable(format!(
        "no reduced model of the {n}-DOF numerical substructure reaches the error {} up to {} Hz \
         (with all modes: Gn {:.3e}, G1 {:.3e}); the transfer functions lose accuracy at this order",
        r.tolerance, r.max_frequency_hz, r.error_g_n, r.error_g1
    )))
}

/// The static correction vectors `(K + σM)⁻¹ f` (σ = 0 unless `K` is singular).
fn static_vectors(
    lm: &LinearModel,
    w_max: f64,
    omega: &[f64],
    loads: &[DVector<f64>],
) -> Result<Vec<DVector<f64>>, DesignError> {
    let sigma = if omega.first().is_some_and(|&w| w > 0.0) {
        0.0
    } else {
        let w1 = omega.iter().copied().find(|&w| w > 0.0).unwrap_or(1.0);
        0.01 * w1 * w1
    };
    let ks = &lm.k + &lm.m * sigma;
    let lu = ks.lu();
    let solve = |f: &DVector<f64>| {
        lu.solve(f).ok_or_else(|| {
            DesignError::Model("the stiffness matrix is singular (static correction)".into())
        })
    };
    let mut out: Vec<DVector<f64>> = loads.iter().map(solve).collect::<Result<_, _>>()?;
    // The responses at ω_max and ω_max/2 (real and imaginary parts): with a damping matrix not
    // proportional to K (OpenSees' Rayleigh damping on the beam-columns only), the truncated
    // modes' response inside the band is not quasi-static, and the projection then interpolates
    // the full response exactly at those frequencies.
    let n = lm.dofs();
    let rhs =
        DMatrix::<Complex64>::from_fn(n, loads.len(), |r, c| Complex64::new(loads[c][r], 0.0));
    for w in [w_max, 0.5 * w_max] {
        if let Some(x) = direct_solve(lm, w, &rhs) {
            for col in x.column_iter() {
                out.push(col.map(|z| z.re));
                out.push(col.map(|z| z.im));
            }
        }
    }
    Ok(out)
}

/// Log grid from `w_max/1000` to `w_max` plus the natural frequencies in that range (rad/s).
fn grid(w_max: f64, omega: &[f64]) -> Vec<f64> {
    let lo = w_max * 1e-3;
    let mut g: Vec<f64> = (0..GRID_POINTS)
        .map(|k| lo * (w_max / lo).powf(k as f64 / (GRID_POINTS - 1) as f64))
        .collect();
    g.extend(omega.iter().copied().filter(|&w| w >= lo && w <= w_max));
    g.sort_by(f64::total_cmp);
    g
}

/// Interface displacement of the full model per unit interface force and per unit ground
/// acceleration, by a direct complex solve at each frequency.
fn full_response(
    lm: &LinearModel,
    e_i: &DVector<f64>,
    grid: &[f64],
) -> Result<(Vec<Complex64>, Vec<Complex64>), DesignError> {
    let n = lm.dofs();
    let rhs = DMatrix::<Complex64>::from_fn(n, 2, |r, c| {
        Complex64::new(if c == 0 { e_i[r] } else { lm.ground[r] }, 0.0)
    });
    let mut h_n = Vec::with_capacity(grid.len());
    let mut h_1 = Vec::with_capacity(grid.len());
    for &w in grid {
        let x = direct_solve(lm, w, &rhs).ok_or_else(|| {
            DesignError::Model(format!(
                "−ω²M + iωC + K is singular at ω = {w} rad/s (an undamped mode there)"
            ))
        })?;
        h_n.push(x[(lm.interface, 0)]);
        h_1.push(x[(lm.interface, 1)]);
    }
    Ok((h_n, h_1))
}

/// `(−ω²M + iωC + K)⁻¹ rhs`.
pub fn direct_solve(
    lm: &LinearModel,
    w: f64,
    rhs: &DMatrix<Complex64>,
) -> Option<DMatrix<Complex64>> {
    let n = lm.dofs();
    let a = DMatrix::<Complex64>::from_fn(n, n, |r, c| {
        Complex64::new(lm.k[(r, c)] - w * w * lm.m[(r, c)], w * lm.c[(r, c)])
    });
    a.lu().solve(rhs)
}

/// `max_ω |Ĝ(iω) − G(iω)| / max_ω |G(iω)|`.
fn error(g: &Zpk<Continuous>, grid: &[f64], full: &[Complex64]) -> f64 {
    let peak = full.iter().fold(0.0_f64, |a, h| a.max(h.norm()));
    let worst = grid
        .iter()
        .zip(full)
        .map(|(&w, h)| (g.eval(Complex64::new(0.0, w)) - h).norm())
        .fold(
            0.0_f64,
            |a, e| if e.is_nan() { f64::INFINITY } else { a.max(e) },
        );
    if peak > 0.0 { worst / peak } else { worst }
}

/// The reduced model with `m` modes plus the static vectors: `(Ḡn, Ḡ1, states, static vectors)`.
fn reduced_pair(
    lm: &LinearModel,
    shapes: &DMatrix<f64>,
    kept: &[usize],
    statics: &[DVector<f64>],
) -> Result<ReducedPair, DesignError> {
    let m = kept.len();
    let v = basis(&lm.m, shapes, kept, statics);
    let r = v.ncols();
    if r == 0 {
        return Err(DesignError::Model(
            "the interface and ground loads are both zero: nothing to reduce".into(),
        ));
    }
    let mr = v.transpose() * &lm.m * &v;
    let cr = v.transpose() * &lm.c * &v;
    let kr = v.transpose() * &lm.k * &v;
    let mr_inv = mr
        .clone()
        .cholesky()
        .ok_or_else(|| {
            DesignError::Model("the reduced mass matrix is not positive definite".into())
        })?
        .inverse();
    let e_i = DVector::from_fn(lm.dofs(), |q, _| if q == lm.interface { 1.0 } else { 0.0 });
    let f_n = &mr_inv * (v.transpose() * e_i);
    let f_1 = &mr_inv * (v.transpose() * &lm.ground);
    let mk = -(&mr_inv * &kr);
    let mc = -(&mr_inv * &cr);
    let a = first_order(&mk, &mc);
    let c_r: DVector<f64> = v.row(lm.interface).transpose();
    let c = DMatrix::from_fn(1, 2 * r, |_, j| if j < r { c_r[j] } else { 0.0 });
    let d = DMatrix::zeros(1, 1);
    let b_of =
        |f: &DVector<f64>| DMatrix::from_fn(2 * r, 1, |i, _| if i < r { 0.0 } else { f[i - r] });
    // One A for both: the poles are computed once and shared exactly.
    let poles = Ss::new(a.clone(), b_of(&f_n), c.clone(), d.clone(), Continuous)?.poles()?;
    // C A² = [c·(−M⁻¹K), c·(−M⁻¹C)].
    let ca2 = DMatrix::from_fn(1, 2 * r, |_, j| {
        let blk = if j < r { &mk } else { &mc };
        (0..r).map(|q| c_r[q] * blk[(q, j % r)]).sum::<f64>()
    });
    let z_c = orthogonal_complement(&c_r);
    let siso = |f: &DVector<f64>| -> Result<Zpk<Continuous>, DesignError> {
        let zeros = zeros_relative_degree_two(&a, &b_of(f), &ca2, c_r.dot(f), &z_c)?;
        Ok(Zpk::new(zeros, poles.clone(), c_r.dot(f), Continuous)?)
    };
    let g_n = siso(&f_n)?;
    let g1 = siso(&f_1)?;
    let second = SecondOrder {
        m: mr,
        c: cr,
        k: kr,
        out: c_r,
    };
    Ok((g_n, g1, 2 * r, r - m, second))
}

/// The invariant zeros of `(A, B, C, 0)` in the second-order form (`C = [cᵀ, 0]`, so
/// `C B = 0` and `C A B = cᵀ M_r⁻¹ f = k`, relative degree 2): the eigenvalues of
/// `A_z = A − B k⁻¹ C A²` restricted to its invariant subspace `ker C ∩ ker CA =
/// {[q; q̇] : cᵀq = cᵀq̇ = 0}`, spanned by `diag(Z_c, Z_c)` with `Z_c` an orthonormal basis of
/// `c⊥`. This is exact in exact arithmetic and needs no polynomial: `Ss::to_zpk`'s determinant
/// identity loses the numerator's leading coefficients at the orders of FE models.
///
/// # Reference
/// Isidori, A. (1995), *Nonlinear Control Systems*, 3rd ed., Springer, §4.3 (zero dynamics of
/// a linear system of relative degree r); Emami-Naeini, A., Van Dooren, P. (1982), *Computation of
/// zeros of linear multivariable systems*, Automatica 18(4), 415–430.
fn zeros_relative_degree_two(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ca2: &DMatrix<f64>,
    k: f64,
    z_c: &DMatrix<f64>,
) -> Result<Vec<Complex64>, DesignError> {
    let r = z_c.nrows();
    let nz = z_c.ncols();
    let scale = b.amax() * ca2.amax();
    if !(k.abs() > 1e-12 * scale.sqrt().max(f64::MIN_POSITIVE)) || !k.is_finite() {
        return Err(DesignError::Model(
            "the reduced interface transfer function has no 1/s² high-frequency term \
             (relative degree above 2): not supported"
                .into(),
        ));
    }
    if nz == 0 {
        return Ok(vec![]);
    }
    let az = a - b * ca2 / k;
    let zb = DMatrix::from_fn(2 * r, 2 * nz, |i, j| match (i < r, j < nz) {
        (true, true) => z_c[(i, j)],
        (false, false) => z_c[(i - r, j - nz)],
        _ => 0.0,
    });
    let restricted = zb.transpose() * az * &zb;
    let n = restricted.nrows();
    Ok(Ss::new(
        restricted,
        DMatrix::zeros(n, 1),
        DMatrix::zeros(1, n),
        DMatrix::zeros(1, 1),
        Continuous,
    )?
    .poles()?)
}

/// An orthonormal basis (columns) of the complement of `c` (`r × (r − 1)`), from the Householder
/// reflection that maps `c` onto a multiple of the first unit vector.
fn orthogonal_complement(c: &DVector<f64>) -> DMatrix<f64> {
    let r = c.len();
    let norm = c.norm();
    let mut h = DMatrix::identity(r, r);
    if norm > 0.0 {
        let mut v = c.clone();
        v[0] += if c[0] >= 0.0 { norm } else { -norm };
        let vv = v.dot(&v);
        if vv > 0.0 {
            h -= &v * v.transpose() * (2.0 / vv);
        }
    }
    h.columns(1, r - 1).into_owned()
}

/// `[Φ_m, ψ…]`, the static vectors M-orthogonalised (twice) against the modes and each other and
/// dropped where nothing new is left of them.
fn basis(
    mass: &DMatrix<f64>,
    shapes: &DMatrix<f64>,
    kept: &[usize],
    statics: &[DVector<f64>],
) -> DMatrix<f64> {
    let mut cols: Vec<DVector<f64>> = kept
        .iter()
        .map(|&j| shapes.column(j).into_owned())
        .collect();
    if statics.is_empty() && cols.is_empty() {
        return DMatrix::zeros(mass.nrows(), 0);
    }
    for s in statics {
        let norm0 = (s.transpose() * mass * s)[(0, 0)].sqrt();
        let mut v = s.clone();
        for _ in 0..2 {
            for u in &cols {
                let proj = (u.transpose() * mass * &v)[(0, 0)];
                v -= u * proj;
            }
        }
        let norm = (v.transpose() * mass * &v)[(0, 0)].sqrt();
        if norm > 1e-8 * norm0 && norm.is_finite() {
            cols.push(v / norm);
        }
    }
    DMatrix::from_columns(&cols)
}
