//! A general linear transfer system (`model = "linear"`): the actuator as any linear model from
//! the command and the specimen's displacement to the force it applies to the specimen (`output =
//! "force"`, the default), or from the command and the specimen's force to the actuator's
//! displacement (`output = "displacement"`), loaded by the linear specimen (control–structure
//! interaction).
//!
//! The actuator is given in the description either by transfer functions over a common
//! denominator or by its state space, with two inputs, the interpolated delayed command `w` and
//! the specimen's quantity fed back, and one output. The force form feeds back the specimen's
//! displacement `x_p` (the CSI path) and outputs the force `F` on the specimen:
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
//! The displacement form feeds back the specimen's restoring force `f_p` and outputs the
//! actuator's displacement `x = x_p`:
//!
//! ```text
//!   X(s) = N_w(s)/D(s) · w(s) + N_f(s)/D(s) · f_p(s)                (tf form)
//!   ż_a = A z_a + B [w, f_p]ᵀ,   x = C z_a + D [w, f_p]ᵀ              (ss form)
//!   f_p = m_p ẍ_p + c_p ẋ_p + k_p x_p                                (the specimen)
//! ```
//!
//! Its loop is closed in [`crate::linear_displacement`], which also states when it is proper.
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

/// The largest number of actuator states of the force form (the specimen adds two).
pub const MAX_ACTUATOR_STATES: usize = 6;

/// The largest number of actuator states of the displacement form (the specimen adds none: its
/// force is an output of the actuator's states).
pub const MAX_DISPLACEMENT_ACTUATOR_STATES: usize = 8;

/// What the actuator of `model = "linear"` outputs, and so which quantity of the specimen is fed
/// back into its second input (`output` in `[rig.transfer]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearOutput {
    /// The force `F` (N) on the specimen, from the command `w` and the specimen's displacement
    /// `x_p` (the default).
    #[default]
    Force,
    /// The actuator's (= the specimen's) displacement `x` (m), from the command `w` and the
    /// specimen's restoring force `f_p` (N) fed back. With the specimen's mass in the loop it is
    /// proper only when `x/w` is strictly proper and `x/f_p` has a relative degree of at least 2
    /// (`deg N_w ≤ deg D − 1`, `deg N_f ≤ deg D − 2`; in the state space `D = 0` and
    /// `C b_f = 0`) and, at exactly 2, `1 − m_p C A b_f ≠ 0` (`d₀ − m_p n_f0 ≠ 0`): the
    /// derivation is in docs/configuration.md and in the source of the module
    /// `linear_displacement`.
    Displacement,
}

impl LinearOutput {
    fn is_force(&self) -> bool {
        *self == LinearOutput::Force
    }

    /// The transfer-function key of the fed-back path.
    fn feedback_key(self) -> &'static str {
        match self {
            LinearOutput::Force => "num_displacement",
            LinearOutput::Displacement => "num_force",
        }
    }

    /// The second input's and the output's symbols.
    fn signals(self) -> (&'static str, &'static str) {
        match self {
            LinearOutput::Force => ("x_p", "F"),
            LinearOutput::Displacement => ("f_p", "x"),
        }
    }

    /// The `output` value as written in the description.
    fn name(self) -> &'static str {
        match self {
            LinearOutput::Force => "force",
            LinearOutput::Displacement => "displacement",
        }
    }

    fn max_states(self) -> usize {
        match self {
            LinearOutput::Force => MAX_ACTUATOR_STATES,
            LinearOutput::Displacement => MAX_DISPLACEMENT_ACTUATOR_STATES,
        }
    }
}

/// The actuator of `model = "linear"`: exactly one of the transfer-function keys (`den`,
/// `num_command` and the fed-back path's numerator, `num_displacement` for `output = "force"`,
/// `num_force` for `output = "displacement"`) or the state-space keys (`a`, `b`, `c`, `d`).
///
/// ```toml
/// [rig.transfer]
/// model = "linear"
/// den = [1.0, 428.3, 1.0138e5, 3.2992e5]          # D(s), descending powers
/// num_command = [2.1838e13]                        # N_w(s): command w (m) -> force F (N)
/// num_displacement = [-4.2297e6, -1.7976e9, -4.2287e11, -2.1283e13]   # N_x(s): x_p (m) -> F (N)
/// ```
///
/// The displacement form (the actuator's displacement from the command and the specimen's force):
///
/// ```toml
/// [rig.transfer]
/// model = "linear"
/// output = "displacement"
/// den = [1.0, 275.0, 15000.0]      # D(s) = (s + 75)(s + 200)
/// num_command = [75.0, 15000.0]     # N_w(s) = 75 (s + 200): command w (m) -> x (m)
/// num_force = [-3.0e-3]             # N_f(s): f_p (N) -> x (m), degree <= deg D - 2
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSpec {
    /// What the actuator outputs: `"force"` (default) or `"displacement"`.
    #[serde(default, skip_serializing_if = "LinearOutput::is_force")]
    pub output: LinearOutput,
    /// Common denominator `D(s)` of the transfer functions, descending powers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub den: Option<Vec<f64>>,
    /// Numerator `N_w(s)` from the command `w` (m) to the output (the force `F` in N, or the
    /// displacement `x` in m), descending powers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num_command: Option<Vec<f64>>,
    /// Force form: numerator `N_x(s)` from the specimen's displacement `x_p` (m) to the force `F`
    /// (N), descending powers (the control–structure interaction; `[0.0]` for none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num_displacement: Option<Vec<f64>>,
    /// Displacement form: numerator `N_f(s)` from the specimen's force `f_p` (N) to the
    /// displacement `x` (m), descending powers, of degree at most that of `den` minus 2 (the
    /// actuator's compliance; `[0.0]` for an ideal displacement source).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num_force: Option<Vec<f64>>,
    /// State matrix `A` (n×n, rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// Input matrix `B` (n×2, rows; columns `w` and `x_p`, or `w` and `f_p`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<Vec<f64>>>,
    /// Output matrix `C` (1×n: one row).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<Vec<Vec<f64>>>,
    /// Feed-through `D` (1×2: one row, columns as `B`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
}

impl LinearSpec {
    /// Checks the description and returns the actuator's state space (inputs `[w, x_p]` and
    /// output `F`, or inputs `[w, f_p]` and output `x`). Errors name the key under `prefix` and
    /// say what was expected.
    pub fn actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let out = self.output;
        let (wrong, wrong_key) = match out {
            LinearOutput::Force => (&self.num_force, "num_force"),
            LinearOutput::Displacement => (&self.num_displacement, "num_displacement"),
        };
        if wrong.is_some() {
            let other = match out {
                LinearOutput::Force => LinearOutput::Displacement,
                LinearOutput::Displacement => LinearOutput::Force,
            };
            return Err(RigError::invalid(
                format!("{prefix}.{wrong_key}"),
                format!(
                    "belongs to output = \"{}\"; with output = \"{}\" the fed-back path is \
                     `{}`",
                    other.name(),
                    out.name(),
                    out.feedback_key()
                ),
            ));
        }
        let fb = out.feedback_key();
        let tf_given = self.den.is_some()
            || self.num_command.is_some()
            || self.num_displacement.is_some()
            || self.num_force.is_some();
        let ss_given = self.a.is_some() || self.b.is_some() || self.c.is_some();
        let sys = match (tf_given, ss_given) {
            (true, true) => Err(RigError::invalid(
                prefix,
                format!(
                    "give the actuator either as transfer functions (den, num_command, {fb}) or \
                     as a state space (a, b, c, d), not both"
                ),
            )),
            (false, false) => Err(RigError::invalid(
                prefix,
                format!(
                    "model \"linear\" needs the actuator: transfer functions (den, num_command, \
                     {fb}) or a state space (a, b, c, d)"
                ),
            )),
            (true, false) => self.tf_actuator(prefix),
            (false, true) => self.ss_actuator(prefix),
        }?;
        if sys.n_states() > out.max_states() {
            return Err(RigError::invalid(
                prefix,
                format!(
                    "the actuator of output = \"{}\" may have at most {} states, got {}",
                    out.name(),
                    out.max_states(),
                    sys.n_states()
                ),
            ));
        }
        Ok(sys)
    }

    fn tf_actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let out = self.output;
        let fb = out.feedback_key();
        let key = |k: &str| format!("{prefix}.{k}");
        let need = |v: &Option<Vec<f64>>, k: &str| -> Result<Vec<f64>, RigError> {
            let v = v.as_ref().ok_or_else(|| {
                RigError::invalid(
                    key(k),
                    format!("missing (the transfer-function form needs den, num_command and {fb})"),
                )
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
        let nfb = match out {
            LinearOutput::Force => need(&self.num_displacement, fb)?,
            LinearOutput::Displacement => need(&self.num_force, fb)?,
        };
        if den.iter().all(|x| *x == 0.0) {
            return Err(RigError::invalid(
                key("den"),
                "the denominator is zero: expected at least one nonzero coefficient",
            ));
        }
        let n = den.len() - 1;
        // The degree a numerator may have: proper in the force form; in the displacement form the
        // displacement lags the command (strictly proper) and the force path has a relative degree
        // of at least 2 (the specimen's inertia m_p ẍ_p is fed back).
        let (max_w, max_fb, why_w, why_fb) = match out {
            LinearOutput::Force => (n as isize, n as isize, "", ""),
            LinearOutput::Displacement => (
                n as isize - 1,
                n as isize - 2,
                " (output = \"displacement\": the displacement cannot follow the command \
                 without lag, x/w must be strictly proper)",
                " (output = \"displacement\": the specimen's inertia force m_p ẍ_p is fed back, \
                 so the force path x/f_p needs a relative degree of at least 2 for the loop to \
                 stay proper)",
            ),
        };
        for (num, k, max, why) in [
            (&nw, "num_command", max_w, why_w),
            (&nfb, fb, max_fb, why_fb),
        ] {
            let zero = num.iter().all(|x| *x == 0.0);
            let deg = num.len() as isize - 1;
            if !zero && deg > max {
                let expected = if max < 0 {
                    format!(
                        "[0.0] or a denominator of degree >= {}",
                        deg - max + n as isize
                    )
                } else {
                    format!("a degree <= {max}")
                };
                return Err(RigError::invalid(
                    key(k),
                    format!(
                        "the transfer function is improper: numerator degree {deg} over \
                         denominator degree {n}; expected {expected}{why}"
                    ),
                ));
            }
        }
        if out == LinearOutput::Displacement && n == 0 {
            return Err(RigError::invalid(
                key("den"),
                "output = \"displacement\" needs a denominator of degree >= 1 (the displacement \
                 lags the command)",
            ));
        }
        observable_form(&den, &nw, &nfb)
            .map_err(|e| RigError::invalid(prefix, format!("the actuator model: {e}")))
    }

    fn ss_actuator(&self, prefix: &str) -> Result<Ss<Continuous>, RigError> {
        let (input, output) = self.output.signals();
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
                        "must be {rows}×{cols} (n = {n} states from `a`; inputs w and {input}; \
                         one output {output}), got {} rows of lengths [{}]",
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
        let sys = Ss::new(a, b, c, d, Continuous)
            .map_err(|e| RigError::invalid(prefix, format!("the actuator model: {e}")))?;
        if self.output == LinearOutput::Displacement {
            crate::linear_displacement::check_state_space(&sys, prefix)?;
        }
        Ok(sys)
    }
}

/// Leading zeros removed (at least one coefficient kept).
/// Refuses a transfer system that is unstable when loaded by the specimen `[m, c, k]` (both
/// output forms): the first pole in the right half-plane is named.
pub(crate) fn require_stable(
    key: &str,
    poles: &[num_complex::Complex64],
    [m, c, k]: [f64; 3],
) -> Result<(), RigError> {
    match poles.iter().find(|p| p.re > 0.0) {
        None => Ok(()),
        Some(p) => Err(RigError::invalid(
            key,
            format!(
                "the actuator loaded by the specimen (m = {m}, c = {c}, k = {k}) is unstable: it \
                 has the pole {:.6e} {:+.6e}j 1/s in the right half-plane; expected a stable rig",
                p.re, p.im
            ),
        )),
    }
}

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

/// The transfer system with the specimen `m_p`, `c_p`, `k_p`, outputs `[x_p, ẋ_p, ẍ_p, F, 0]`:
/// states `[z_a, x_p, ẋ_p]` for the force form, the actuator's own for the displacement form
/// ([`crate::linear_displacement::model`]).
pub(crate) fn model(
    spec: &LinearSpec,
    mass: f64,
    damping: f64,
    stiffness: f64,
) -> Result<LinearModel, RigError> {
    let key = "rig.transfer";
    let act = spec.actuator(key)?;
    if spec.output == LinearOutput::Displacement {
        // The key of the force path's leading coefficient, for the improper-loop error.
        let lead = if spec.den.is_some() {
            "rig.transfer.num_force"
        } else {
            "rig.transfer.b"
        };
        return crate::linear_displacement::model(&act, mass, damping, stiffness, lead);
    }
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
    require_stable(key, &cl.poles().map_err(lti)?, [m, c, k])?;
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
