//! A general linear transfer system (`model = "linear"`): the actuator as any linear model from
//! the command and the specimen's displacement to the force it applies to the specimen, loaded by
//! the linear specimen (control–structure interaction).
//!
//! The actuator is given in the description either by transfer functions over a common
//! denominator or by its state space, with two inputs, the interpolated delayed command `w` and
//! the specimen's displacement `x_p` (the motion fed back: the CSI path), and one output, the
//! force `F` on the specimen:
//!
//! ```text
//!   F(s) = N_w(s)/D(s) · w(s) + N_x(s)/D(s) · x_p(s)                (tf form)
//!   ż_a = A z_a + B [w, x_p]ᵀ,   F = C z_a + D [w, x_p]ᵀ              (ss form)
//!   m_p ẍ_p + c_p ẋ_p + k_p x_p = F                                  (the specimen)
//! ```
//!
//! The load cell measures `F`. The transfer functions are realised in observable canonical form
//! (one state per root of `D`, shared by both inputs) and balanced ([`Ss::balance`]); the loop
//! with the specimen is closed with [`Ss::series`] and [`Ss::feedback`], states
//! `[z_a, x_p, ẋ_p]`. The RTHS benchmark's plant (`model = "silva2020"`) is one such model:
//! `N_w = gain·a1β0`, `N_x = −(a1β0 + a2 s (s² + β1 s + β2))`, `D = (s + a3)(s² + β1 s + β2)`.
//!
//! # Reference
//! T. Kailath (1980), *Linear Systems*, Prentice-Hall, §2.1 (observable canonical realisation);
//! S. J. Dyke, B. F. Spencer Jr., P. Quast, M. K. Sain (1995), "Role of control-structure
//! interaction in protective system design", J. Eng. Mech. 121(2), 322–338.

use dss_lti::{Continuous, Ss};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::RigError;
use crate::linear_plant::{LinearModel, OUTPUTS};

/// The largest number of actuator states (the specimen adds two).
pub const MAX_ACTUATOR_STATES: usize = 6;

/// The actuator of `model = "linear"`: exactly one of the transfer-function keys (`den`,
/// `num_command`, `num_displacement`) or the state-space keys (`a`, `b`, `c`, `d`).
///
/// ```toml
/// [rig.transfer]
/// model = "linear"
/// den = [1.0, 428.3, 1.0138e5, 3.2992e5]          # D(s), descending powers
/// num_command = [2.1838e13]                        # N_w(s): command w (m) -> force F (N)
/// num_displacement = [-4.2297e6, -1.7976e9, -4.2287e11, -2.1283e13]   # N_x(s): x_p (m) -> F (N)
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSpec {
    /// Common denominator `D(s)` of the transfer functions, descending powers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub den: Option<Vec<f64>>,
    /// Numerator `N_w(s)` from the command `w` (m) to the force `F` (N), descending powers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num_command: Option<Vec<f64>>,
    /// Numerator `N_x(s)` from the specimen's displacement `x_p` (m) to the force `F` (N),
    /// descending powers (the control–structure interaction; `[0.0]` for none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num_displacement: Option<Vec<f64>>,
    /// State matrix `A` (n×n, rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// Input matrix `B` (n×2, rows; columns `w`, `x_p`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<Vec<f64>>>,
    /// Output matrix `C` (1×n: one row).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<Vec<Vec<f64>>>,
    /// Feed-through `D` (1×2: one row, columns `w`, `x_p`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
}

impl LinearSpec {
    /// Checks the description and returns the actuator's state space (inputs `[w, x_p]`, output
    /// `F`). Errors name the key under `prefix` and say what was expected.
    pub fn actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let tf_given = self.den.is_some() || self.num_command.is_some();
        let ss_given = self.a.is_some() || self.b.is_some() || self.c.is_some();
        let sys = match (tf_given, ss_given) {
            (true, true) => Err(RigError::invalid(
                prefix,
                "give the actuator either as transfer functions (den, num_command, \
                 num_displacement) or as a state space (a, b, c, d), not both",
            )),
            (false, false) => Err(RigError::invalid(
                prefix,
                "model \"linear\" needs the actuator: transfer functions (den, num_command, \
                 num_displacement) or a state space (a, b, c, d)",
            )),
            (true, false) => self.tf_actuator(prefix),
            (false, true) => self.ss_actuator(prefix),
        }?;
        if sys.n_states() > MAX_ACTUATOR_STATES {
            return Err(RigError::invalid(
                prefix,
                format!(
                    "the actuator may have at most {MAX_ACTUATOR_STATES} states, got {}",
                    sys.n_states()
                ),
            ));
        }
        Ok(sys)
    }

    fn tf_actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let key = |k: &str| format!("{prefix}.{k}");
        let need = |v: &Option<Vec<f64>>, k: &str| -> Result<Vec<f64>, RigError> {
            let v = v.as_ref().ok_or_else(|| {
                RigError::invalid(key(k), "missing (the transfer-function form needs den, num_command and num_displacement)")
            })?;
            if v.is_empty() {
                return Err(RigError::invalid(
                    key(k),
                    "must list at least one coefficient (descending powers of s)",
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(RigError::invalid(
                    key(k),
                    format!("coefficients must be finite, got {x}"),
                ));
            }
            Ok(strip(v))
        };
        let den = need(&self.den, "den")?;
        let nw = need(&self.num_command, "num_command")?;
        let nx = need(&self.num_displacement, "num_displacement")?;
        if den.iter().all(|x| *x == 0.0) {
            return Err(RigError::invalid(
                key("den"),
                "the denominator is zero: expected at least one nonzero coefficient",
            ));
        }
        let n = den.len() - 1;
        for (num, k) in [(&nw, "num_command"), (&nx, "num_displacement")] {
            if num.len() - 1 > n {
                return Err(RigError::invalid(
                    key(k),
                    format!(
                        "the transfer function is improper: numerator degree {} over \
                         denominator degree {n}; expected a degree <= {n}",
                        num.len() - 1
                    ),
                ));
            }
        }
        observable_form(&den, &nw, &nx)
            .map_err(|e| RigError::invalid(prefix, format!("the actuator model: {e}")))
    }

    fn ss_actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let key = |k: &str| format!("{prefix}.{k}");
        let mat = |v: &Option<Vec<Vec<f64>>>, k: &str| -> Result<Vec<Vec<f64>>, RigError> {
            let v = v.as_ref().ok_or_else(|| {
                RigError::invalid(
                    key(k),
                    "missing (the state-space form needs a, b and c; d defaults to [[0.0, 0.0]])",
                )
            })?;
            for row in v {
                if let Some(x) = row.iter().find(|x| !x.is_finite()) {
                    return Err(RigError::invalid(
                        key(k),
                        format!("entries must be finite, got {x}"),
                    ));
                }
            }
            Ok(v.clone())
        };
        let a = mat(&self.a, "a")?;
        let b = mat(&self.b, "b")?;
        let c = mat(&self.c, "c")?;
        let d = match &self.d {
            Some(_) => mat(&self.d, "d")?,
            None => vec![vec![0.0, 0.0]],
        };
        let n = a.len();
        if n == 0 {
            return Err(RigError::invalid(
                key("a"),
                "must have at least one row (an n×n matrix, n >= 1)",
            ));
        }
        let shape = |m: &[Vec<f64>], k: &str, rows: usize, cols: usize| {
            if m.len() == rows && m.iter().all(|r| r.len() == cols) {
                Ok(DMatrix::from_fn(rows, cols, |i, j| m[i][j]))
            } else {
                let got: Vec<String> = m.iter().map(|r| r.len().to_string()).collect();
                Err(RigError::invalid(
                    key(k),
                    format!(
                        "must be {rows}×{cols} (n = {n} states from `a`; inputs w and x_p; one \
                         output F), got {} rows of lengths [{}]",
                        m.len(),
                        got.join(", ")
                    ),
                ))
            }
        };
        let a = shape(&a, "a", n, n)?;
        let b = shape(&b, "b", n, 2)?;
        let c = shape(&c, "c", 1, n)?;
        let d = shape(&d, "d", 1, 2)?;
        Ss::new(a, b, c, d, Continuous)
            .map_err(|e| RigError::invalid(prefix, format!("the actuator model: {e}")))
    }
}

/// Leading zeros removed (at least one coefficient kept).
fn strip(v: &[f64]) -> Vec<f64> {
    let first = v.iter().position(|x| *x != 0.0).unwrap_or(v.len() - 1);
    v[first..].to_vec()
}

/// Observable canonical realisation of `[N_w/D, N_x/D]` (one output, two inputs), balanced.
fn observable_form(
    den: &[f64],
    nw: &[f64],
    nx: &[f64],
) -> Result<Ss<Continuous>, dss_lti::LtiError> {
    let n = den.len() - 1;
    let lead = den[0];
    let a_coef: Vec<f64> = den.iter().map(|x| x / lead).collect();
    let pad = |num: &[f64]| -> Vec<f64> {
        let mut p = vec![0.0; n + 1 - num.len()];
        p.extend(num.iter().map(|x| x / lead));
        p
    };
    let (pw, px) = (pad(nw), pad(nx));
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 2);
    for i in 0..n {
        a[(i, 0)] = -a_coef[i + 1];
        if i + 1 < n {
            a[(i, i + 1)] = 1.0;
        }
        // N(s) = b0 D(s) + R(s): D = b0, B = coefficients of R.
        b[(i, 0)] = pw[i + 1] - pw[0] * a_coef[i + 1];
        b[(i, 1)] = px[i + 1] - px[0] * a_coef[i + 1];
    }
    let mut c = DMatrix::zeros(1, n);
    if n > 0 {
        c[(0, 0)] = 1.0;
    }
    let d = DMatrix::from_row_slice(1, 2, &[pw[0], px[0]]);
    Ok(Ss::new(a, b, c, d, Continuous)?.balance())
}

/// The transfer system with the specimen `m_p`, `c_p`, `k_p`: states `[z_a, x_p, ẋ_p]`, outputs
/// `[x_p, ẋ_p, ẍ_p, F, 0]`.
pub(crate) fn model(
    spec: &LinearSpec,
    mass: f64,
    damping: f64,
    stiffness: f64,
) -> Result<LinearModel, RigError> {
    let key = "rig.transfer";
    let act = spec.actuator(key)?;
    let lti =
        |e: dss_lti::LtiError| RigError::invalid(key, format!("the loop with the specimen: {e}"));
    let (m, c, k) = (mass, damping, stiffness);
    // The specimen F -> [x_p, ẋ_p, ẍ_p, F].
    let specimen = Ss::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -c / m]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]),
        DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, -k / m, -c / m, 0.0, 0.0]),
        DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 1.0 / m, 1.0]),
        Continuous,
    )
    .map_err(lti)?;
    let open = act.series(&specimen).map_err(lti)?;
    // x_p fed back into the actuator's second input (positive: the sign is in N_x / B).
    let pick = Ss::static_gain(
        DMatrix::from_row_slice(2, 4, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        Continuous,
    )
    .map_err(lti)?;
    let cl = open.feedback(&pick, 1.0).map_err(lti)?;
    if let Some(p) = cl.poles().map_err(lti)?.into_iter().find(|p| p.re > 0.0) {
        return Err(RigError::invalid(
            key,
            format!(
                "the actuator loaded by the specimen (m = {m}, c = {c}, k = {k}) is unstable: it \
                 has the pole {:.6e} {:+.6e}j 1/s in the right half-plane; expected a stable rig",
                p.re, p.im
            ),
        ));
    }
    let n = cl.n_states();
    let na = act.n_states();
    let mut cm = DMatrix::zeros(OUTPUTS, n);
    cm.rows_mut(0, 4).copy_from(cl.c());
    let mut dm = DMatrix::zeros(OUTPUTS, 3);
    for r in 0..4 {
        dm[(r, 0)] = cl.d()[(r, 0)];
    }
    let b: DVector<f64> = cl.b().column(0).into_owned();
    LinearModel::new(key, cl.a().clone(), &b, cm, dm, (na, Some(na + 1), false))
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    #[test]
    fn observable_form_has_the_transfer_functions() {
        let den = [2.0, 3.0, 4.0, 5.0];
        let nw = [1.0, -1.0];
        let nx = [6.0, 0.5, 0.0, 1.0];
        let ss = observable_form(&den, &nw, &nx).unwrap();
        for w in [0.1, 1.0, 7.0] {
            let s = Complex64::new(0.0, w);
            let d = ((2.0 * s + 3.0) * s + 4.0) * s + 5.0;
            let h = ss.eval(s);
            assert!((h[(0, 0)] - (s - 1.0) / d).norm() < 1e-14);
            assert!((h[(0, 1)] - (((6.0 * s + 0.5) * s) * s + 1.0) / d).norm() < 1e-13);
        }
    }

    #[test]
    fn the_loop_with_the_specimen_is_the_closed_form() {
        // A spring-damper actuator F = kₐ(w − x_p) − cₐ ẋ_p as tf: D = s + 100 (a lag on the
        // force), N_w = 100 kₐ, N_x = −100 kₐ.
        let ka = 1e3;
        let spec = LinearSpec {
            den: Some(vec![1.0, 100.0]),
            num_command: Some(vec![100.0 * ka]),
            num_displacement: Some(vec![-100.0 * ka]),
            ..LinearSpec::default()
        };
        let (m, c, k) = (10.0, 50.0, 1e4);
        let lm = model(&spec, m, c, k).unwrap();
        for w in [0.5, 10.0, 80.0] {
            let s = Complex64::new(0.0, w);
            let g = 100.0 * ka / (s + 100.0);
            let z = m * s * s + c * s + k;
            let want = g / (z + g);
            let got = lm.frequency_response(w);
            assert!(
                (got - want).norm() < 1e-12 * want.norm(),
                "{w}: {got} vs {want}"
            );
        }
    }
}
