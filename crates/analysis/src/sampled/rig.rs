//! The virtual rig sampled exactly: command samples in, measurements at the sample instants out.
//!
//! The rig holds `u[k]` over `[t_k, t_{k+1})`, delays it by τ and interpolates it with `p` moving
//! averages of width T (`hold`, `linear`, `quadratic`: `p = 0, 1, 2`), whose own delay `pT/2` is
//! part of τ (`dss-rig`'s command path). The interpolated command `w` is a piecewise polynomial of
//! degree `p` with knots at `t_i + τ′`, `τ′ = τ − pT/2 = L·T + δ`, `0 ≤ δ < T`; on the knot interval
//! `i`, at the position `θ ∈ [0, 1)`, it is (uniform B-splines)
//!
//! ```text
//!   hold:      w = u[i]
//!   linear:    w = (1 − θ) u[i−1] + θ u[i]
//!   quadratic: w = (1 − θ)²/2 u[i−2] + (1/2 + θ − θ²) u[i−1] + θ²/2 u[i].
//! ```
//!
//! Over one sample interval `w` is one polynomial on `[t_k, t_k + δ)` (knot interval `k − L − 1`)
//! and another on `[t_k + δ, t_{k+1})` (knot interval `k − L`), so the linear plant
//! `ż = A z + B w` is integrated *exactly* with the exponential of the augmented matrix
//! `[[A, B, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]]` (the input's value, slope and
//! curvature as generator states):
//!
//! ```text
//!   z[k+1] = Φ z[k] + Σ_m Γ_m u[k−m],     [x_p, ẋ_p, ẍ_p][k] = C z[k] + Σ_{m≥1} D_m u[k−m],
//! ```
//!
//! `m = L … L+3`. The measurement at `t_k` uses the jet of `w` at `t_k` from the left, as the rig
//! does, and `f_p = m_p ẍ_p + c_p ẋ_p + k_p x_p`. For a linear rig this *is* the virtual rig's
//! sampled response (its sub-stepping is exact too); the tests check it sample by sample.
//!
//! # Reference
//! Van Loan, C. F. (1978), *Computing integrals involving the matrix exponential*, IEEE Trans.
//! Autom. Control 23(3), 395–404; de Boor, C. (1978), *A Practical Guide to Splines*, Springer,
//! ch. IX (uniform B-splines); Franklin, G. F., Powell, J. D., Workman, M. L. (1998), *Digital
//! Control of Dynamic Systems*, 3rd ed., §4.3.4 (fractional delays).

use dss_lti::{Discrete, Ss};
use dss_rig::Interpolation;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{AnalysisError, Result};
use crate::plant::{LinearSpecimen, RigPlant};

/// Jet weights (rows: w, ẇ, ẅ; columns: u\[i−2\], u\[i−1\], u\[i\]) at position θ of a knot
/// interval: the virtual rig's own interpolation ([`Interpolation::jet_weights`]), so that the
/// sampled model and the rig cannot drift apart.
pub fn jet_weights(interp: Interpolation, t: f64, theta: f64) -> [[f64; 3]; 3] {
    interp.jet_weights(t, theta)
}

/// The rig's exact sampled model: `z[k+1] = Φ z[k] + Σ_m Γ_m u[k−m]`, measurement
/// `[x_p, ẋ_p, ẍ_p] = C z[k] + Σ_m D_m u[k−m]`, `m = 0 … depth`, as one discrete state space with
/// the inputs `u[k], u[k−1], …, u[k−depth]` (column `m` of `B` is `Γ_m`, of `D` is `D_m`;
/// `D_0 = 0`).
#[derive(Debug, Clone)]
pub struct RigDiscrete {
    /// The model: `A = Φ = e^{AT}`, inputs `u[k−m]`, outputs `x_p`, `ẋ_p`, `ẍ_p`.
    pub ss: Ss<Discrete>,
    /// The specimen of the load cell.
    pub specimen: LinearSpecimen,
    /// The largest lag `m` used.
    pub depth: usize,
}

/// `τ′/T = L + δ/T` with the rig's snapping of round-off (6 ms / 1 ms is 6, not 5.999…).
fn split(tau_eff: f64, t: f64) -> (usize, f64) {
    let r = tau_eff / t;
    let rr = r.round();
    if (r - rr).abs() <= 1e-9 * rr.max(1.0) {
        (rr.max(0.0) as usize, 0.0)
    } else {
        let n = r.floor();
        (n.max(0.0) as usize, ((r - n) * t).clamp(0.0, t))
    }
}

/// `(Φ_h, Ψ_h)`: the state after a piece of length `h` is `Φ_h z + Ψ_h [w, ẇ, ẅ]` at its start.
fn piece(plant: &RigPlant, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = plant.order();
    let mut f = DMatrix::zeros(n + 3, n + 3);
    f.view_mut((0, 0), (n, n)).copy_from(&(plant.a() * h));
    let b = plant.b();
    for i in 0..n {
        f[(i, n)] = b[i] * h;
    }
    f[(n, n + 1)] = h;
    f[(n + 1, n + 2)] = h;
    let e = f.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 3)).into_owned(),
    )
}

impl RigDiscrete {
    /// The sampled model of `plant` with sample time `t`, delay `tau` and interpolation `interp`.
    pub fn new(plant: &RigPlant, t: f64, tau: f64, interp: Interpolation) -> Result<Self> {
        let own = interp.delay(t);
        if !(t > 0.0 && t.is_finite()) {
            return Err(AnalysisError::option(
                "sample_time",
                format!("must be positive, got {t}"),
            ));
        }
        if !(tau.is_finite() && tau >= own - 1e-12 * t) {
            return Err(AnalysisError::option(
                "rig.delay",
                format!(
                    "must be at least the interpolation's own delay {own} s (interpolation \"{}\"), got {tau}",
                    interp.name()
                ),
            ));
        }
        let (l, delta) = split((tau - own).max(0.0), t);
        let n = plant.order();
        let depth = l + 3;
        let mut gamma = vec![DVector::zeros(n); depth + 1];
        let mut d = vec![DVector::zeros(3); depth + 1];
        // Adds `mat · weights · taps(i = k − lag)` to the per-lag vectors.
        fn spread(out: &mut [DVector<f64>], mat: &DMatrix<f64>, w: &[[f64; 3]; 3], lag: usize) {
            // taps: column 0 is u[i−2] = u[k − lag − 2], column 2 is u[i] = u[k − lag].
            for (col, m) in [(0usize, lag + 2), (1, lag + 1), (2, lag)] {
                let wc = DVector::from_column_slice(&[w[0][col], w[1][col], w[2][col]]);
                out[m] += mat * wc;
            }
        }
        let (phi_t, _) = piece(plant, t);
        if delta > 0.0 {
            let (_, psi_a) = piece(plant, delta);
            let (phi_b, psi_b) = piece(plant, t - delta);
            let wa = jet_weights(interp, t, 1.0 - delta / t);
            let wb = jet_weights(interp, t, 0.0);
            spread(&mut gamma, &(&phi_b * &psi_a), &wa, l + 1);
            spread(&mut gamma, &psi_b, &wb, l);
        } else {
            let (_, psi) = piece(plant, t);
            let w0 = jet_weights(interp, t, 0.0);
            spread(&mut gamma, &psi, &w0, l);
        }
        // Measurement at t_k: the jet of w from the left, knot interval k − 1 − L at θ = 1 − δ/T.
        let wm = jet_weights(interp, t, 1.0 - delta / t);
        spread(&mut d, plant.d(), &wm, l + 1);
        let b = DMatrix::from_columns(&gamma);
        let d = DMatrix::from_columns(&d);
        let ss = Ss::new(phi_t, b, plant.c().clone(), d, Discrete::new(t)?)?;
        Ok(RigDiscrete {
            ss,
            specimen: plant.specimen,
            depth,
        })
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.ss.n_states()
    }

    /// `Φ = e^{AT}`.
    pub fn phi(&self) -> &DMatrix<f64> {
        self.ss.a()
    }

    /// The transfer function from the command `u` to `x_p` at `z` (rad/s scaled by `T`):
    /// `C (zI − Φ)⁻¹ Σ_m Γ_m z^{−m} + Σ_m D_m[0] z^{−m}` (non-finite at a pole).
    pub fn transfer(&self, z: Complex64) -> Complex64 {
        let h = self.ss.eval(z);
        let zi = z.inv();
        let mut zm = Complex64::new(1.0, 0.0);
        let mut sum = Complex64::new(0.0, 0.0);
        for m in 0..=self.depth {
            sum += h[(0, m)] * zm;
            zm *= zi;
        }
        sum
    }

    /// Measurement `(x_p, f_p)` at `t_k` from the state and `hist[m−1] = u[k−m]`.
    pub fn measure(&self, z: &DVector<f64>, hist: &[f64]) -> (f64, f64) {
        let mut y = self.ss.c() * z;
        for m in 1..=self.depth {
            y += self.ss.d().column(m) * hist[m - 1];
        }
        let s = &self.specimen;
        (y[0], s.mass * y[2] + s.damping * y[1] + s.stiffness * y[0])
    }

    /// The state at `t_{k+1}` from the state at `t_k`, `u[k]` and `hist[m−1] = u[k−m]`.
    pub fn advance(&self, z: &DVector<f64>, u: f64, hist: &[f64]) -> DVector<f64> {
        let b = self.ss.b();
        let mut next = self.ss.a() * z + b.column(0) * u;
        for m in 1..=self.depth {
            next += b.column(m) * hist[m - 1];
        }
        next
    }
}
