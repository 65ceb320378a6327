//! The displacement form of `model = "linear"` (`output = "displacement"`): the actuator's
//! displacement from the command and the specimen's force, loaded by the linear specimen.
//!
//! The actuator `ż = A z + b_w w + b_f f_p`, `x = C z` (from the transfer functions' observable
//! realisation or the description's state space) drives the specimen, whose restoring force
//! `f_p = m_p ẍ + c_p ẋ + k_p x` (what the load cell measures) is fed back into the actuator's
//! second input. Sign convention: `f_p > 0` is the actuator pushing the specimen towards `+x`, so
//! the specimen pushes the piston towards `−x`; a compliant actuator has a negative static gain
//! `x/f_p` (`−1/k_a` for an actuator of stiffness `k_a`).
//!
//! # When the loop is proper
//!
//! The specimen turns the displacement into a force with two derivatives (`m_p s²`), so the
//! force path must take them back. With the Markov parameters of the actuator,
//!
//! ```text
//!   ẋ = C A z + (C b_w) w + (C b_f) f_p + D_f ḟ_p … ,
//! ```
//!
//! the loop is well posed only when the force reaches the acceleration at the earliest:
//! `D = 0` (no direct term from either input: `x/w` strictly proper, and no static compliance
//! `D_f`), `C b_f = 0` (relative degree of `x/f_p` at least 2), and
//! `1 − m_p C A b_f ≠ 0`. Then `ẍ = C A² z + C A b_w w + (C b_w) ẇ + (C A b_f) f_p`, and the
//! specimen's force solves to
//!
//! ```text
//!   f_p = γ [(m_p C A² + c_p C A + k_p C) z + (m_p C A b_w + c_p C b_w) w + m_p (C b_w) ẇ],
//!   γ = 1/(1 − m_p C A b_f).
//! ```
//!
//! In the transfer-function form these read `deg N_w < deg D`, `deg N_f ≤ deg D − 2`, and, when
//! `deg N_f = deg D − 2`, `d₀ − m_p n_f0 ≠ 0` (leading coefficients): the closed loop
//! `x/w = N_w / (D − N_f (m_p s² + c_p s + k_p))` keeps the degree of `D`. Physically, `C A b_f =
//! −1/m_a` for a piston of mass `m_a`, and `γ = m_a/(m_a + m_p)`: the piston and the plate move
//! together. `|C b_f| ≤ 10⁻¹² ‖C‖‖b_f‖` counts as zero (so does `C b_w` against `‖C‖‖b_w‖`).
//!
//! # The closed loop
//!
//! Substituting `f_p` gives `ż = A_cl z + b_cl w + β ẇ` with `A_cl = A + γ b_f k_z`,
//! `β = γ m_p (C b_w) b_f`. The command's rate is removed by the state `z' = z − β w`
//! (`x = C z'`, as `C β = 0`): `ż' = A_cl z' + (A_cl β + b_cl) w`, so the rig's exact
//! discretisation (input `w` alone) applies. The outputs are then `x = C z'`,
//! `ẋ = C A z' + γ (C b_w) w`, `ẍ = C A A_cl z' + (C A b') w + γ (C b_w) ẇ` with
//! `b' = A_cl β + b_cl`, and `F = f_p`. Last,
//! the coordinates are changed (rows of the identity replaced, with pivoting) so that `x` is a
//! state, and `ẋ` too when `x/w` has a relative degree of at least 2: the end stops clamp them.
//! Every other state keeps its meaning (a state space written in physical coordinates with `x`
//! and `ẋ` among its states is used as written).
//!
//! # Reference
//! T. Kailath (1980), *Linear Systems*, Prentice-Hall, §2.1 (realisations, Markov parameters);
//! H. E. Merritt (1967), *Hydraulic Control Systems*, Wiley (the piston, oil column and valve of
//! a displacement-controlled actuator).

use dss_lti::{Continuous, Ss};
use nalgebra::{DMatrix, DVector, RowDVector};

use crate::RigError;
use crate::linear_plant::{LinearModel, OUTPUTS};

/// Relative size below which a Markov parameter counts as zero.
const ZERO: f64 = 1e-12;

/// The structural conditions of the state-space form that do not depend on the specimen:
/// `d = [[0, 0]]`, `C b_f = 0`, `C ≠ 0`.
pub(crate) fn check_state_space(act: &Ss<Continuous>, prefix: &str) -> Result<(), RigError> {
    let d = act.d();
    if d[(0, 0)] != 0.0 {
        return Err(RigError::invalid(
            format!("{prefix}.d"),
            format!(
                "output = \"displacement\": d[0][0] (w -> x) must be 0, got {}: the displacement \
                 cannot follow the command without lag (x/w strictly proper)",
                d[(0, 0)]
            ),
        ));
    }
    if d[(0, 1)] != 0.0 {
        return Err(RigError::invalid(
            format!("{prefix}.d"),
            format!(
                "output = \"displacement\": d[0][1] (f_p -> x) must be 0, got {}: the specimen's \
                 inertia force m_p ẍ is fed back, so the force path x/f_p needs a relative degree \
                 of at least 2 (no direct term, c·b[:,1] = 0) for the loop to stay proper",
                d[(0, 1)]
            ),
        ));
    }
    let c = act.c().row(0).into_owned();
    if c.iter().all(|v| *v == 0.0) {
        return Err(RigError::invalid(
            format!("{prefix}.c"),
            "output = \"displacement\": c is zero; expected the row that gives the displacement \
             x from the state",
        ));
    }
    let bf = act.b().column(1).into_owned();
    let cbf = (&c * &bf)[(0, 0)];
    if cbf.abs() > ZERO * c.norm() * bf.norm() {
        return Err(RigError::invalid(
            format!("{prefix}.b"),
            format!(
                "output = \"displacement\": c·b[:,1] = {cbf:e} must be 0: the force path x/f_p \
                 needs a relative degree of at least 2 (the specimen's inertia force m_p ẍ is fed \
                 back; a force that moved ẋ directly would make the loop improper)"
            ),
        ));
    }
    Ok(())
}

/// The closed loop of a checked displacement-form actuator (inputs `[w, f_p]`, output `x`) with
/// the specimen `m`, `c`, `k`: outputs `[x, ẋ, ẍ, f_p, 0]`. `lead_key` names the key of the
/// force path's leading coefficient (for the improper-loop error).
pub(crate) fn model(
    act: &Ss<Continuous>,
    m: f64,
    c: f64,
    k: f64,
    lead_key: &str,
) -> Result<LinearModel, RigError> {
    let key = "rig.transfer";
    let a = act.a();
    let n = a.nrows();
    let cm: RowDVector<f64> = act.c().row(0).into_owned();
    let bw: DVector<f64> = act.b().column(0).into_owned();
    let bf: DVector<f64> = act.b().column(1).into_owned();
    let ca = &cm * a;
    let cbw_raw = (&cm * &bw)[(0, 0)];
    let cbw = if cbw_raw.abs() <= ZERO * cm.norm() * bw.norm() {
        0.0
    } else {
        cbw_raw
    };
    let cabf = (&ca * &bf)[(0, 0)];
    let den = 1.0 - m * cabf;
    if den.abs() <= 1e-9 * (m * cabf).abs().max(1.0) || !den.is_finite() {
        return Err(RigError::invalid(
            lead_key,
            format!(
                "output = \"displacement\": with the specimen's mass m_p = {m} kg the loop is \
                 improper: 1 − m_p·(c·a·b_f) = {den:e} (the force path's leading coefficient \
                 cancels the mass: d₀ − m_p·n_f0 = 0); expected the actuator's own moving mass in \
                 its force path to differ from −m_p"
            ),
        ));
    }
    let g = 1.0 / den;
    // f_p = kz z + kw w + kwd ẇ.
    let kz = (&ca * a * m + &ca * c + &cm * k) * g;
    let kw = g * (m * (&ca * &bw)[(0, 0)] + c * cbw);
    let kwd = g * m * cbw;
    let a_cl = a + &bf * &kz;
    let b_cl = &bw + &bf * kw;
    let beta = &bf * kwd;
    let b1 = &a_cl * &beta + b_cl;
    let lti =
        |e: dss_lti::LtiError| RigError::invalid(key, format!("the loop with the specimen: {e}"));
    let poles = Ss::new(
        a_cl.clone(),
        DMatrix::from_column_slice(n, 1, b1.as_slice()),
        DMatrix::from_row_slice(1, n, cm.as_slice()),
        DMatrix::zeros(1, 1),
        Continuous,
    )
    .map_err(lti)?
    .poles()
    .map_err(lti)?;
    crate::linear::require_stable(key, &poles, [m, c, k])?;
    // Output rows in z': x, ẋ, ẍ (state part, then the coefficients of w and ẇ).
    let dv = g * cbw;
    let r_a = &ca * &a_cl;
    let da_w = (&ca * &b1)[(0, 0)];
    let mut rows = DMatrix::zeros(4, n);
    rows.set_row(0, &cm);
    rows.set_row(1, &ca);
    rows.set_row(2, &r_a);
    let r_f = &r_a * m + &ca * c + &cm * k;
    rows.set_row(3, &r_f);
    let mut dm = DMatrix::zeros(OUTPUTS, 3);
    dm[(1, 0)] = dv;
    dm[(2, 0)] = da_w;
    dm[(2, 1)] = dv;
    dm[(3, 0)] = m * da_w + c * dv;
    dm[(3, 1)] = m * dv;
    // Coordinates with x (and ẋ when it has no direct term from w) as states.
    let (t, ix, iv) = pivot_coordinates(&cm, &ca, dv == 0.0);
    let tinv = t.clone().try_inverse().ok_or_else(|| {
        RigError::invalid(
            key,
            "the loop with the specimen: the change of coordinates that makes x a state is \
             singular",
        )
    })?;
    let a_new = &t * &a_cl * &tinv;
    let b_new = &t * &b1;
    let rows = rows * &tinv;
    let mut cm_out = DMatrix::zeros(OUTPUTS, n);
    cm_out.rows_mut(0, 4).copy_from(&rows);
    // x and ẋ are states exactly.
    cm_out.row_mut(0).fill(0.0);
    cm_out[(0, ix)] = 1.0;
    if let Some(iv) = iv {
        cm_out.row_mut(1).fill(0.0);
        cm_out[(1, iv)] = 1.0;
    }
    LinearModel::new(key, a_new, &b_new, cm_out, dm, (ix, iv, false))
}

/// The identity with row `ix` replaced by `C` (x) and, when `with_v`, row `iv` by `C A` (ẋ),
/// the columns chosen by pivoting so that the result is invertible.
fn pivot_coordinates(
    cm: &RowDVector<f64>,
    ca: &RowDVector<f64>,
    with_v: bool,
) -> (DMatrix<f64>, usize, Option<usize>) {
    let n = cm.len();
    let argmax = |v: &RowDVector<f64>, skip: Option<usize>| {
        (0..n)
            .filter(|j| Some(*j) != skip)
            .fold(None, |best: Option<usize>, j| match best {
                Some(b) if v[b].abs() >= v[j].abs() => Some(b),
                _ => Some(j),
            })
    };
    let ix = argmax(cm, None).unwrap_or(0);
    let mut t = DMatrix::identity(n, n);
    t.set_row(ix, cm);
    let mut iv = None;
    if with_v && n >= 2 {
        let u = ca - cm * (ca[ix] / cm[ix]);
        if let Some(j) = argmax(&u, Some(ix))
            && u[j].abs() > ZERO * ca.norm()
        {
            t.set_row(j, ca);
            iv = Some(j);
        }
    }
    (t, ix, iv)
}
