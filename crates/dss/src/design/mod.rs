//! Automatic design of the DSS controllers (LSC, NLSC) from linear models of the substructures.
//!
//! The reference is Enokida, Stoten & Kajiwara (2016), sections 2 and 2.3. With the linear models
//!
//! * `Ḡn(s)`: numerical substructure, interface force → interface displacement (from M, C, K),
//! * `Ḡp(s)`: physical substructure, displacement → force (e.g. `m_p s² + c_p s + k_p`, improper),
//! * `Ḡts(s)`: transfer system (actuator), command `u` → physical displacement `x_p`,
//!
//! and the ground-acceleration path `Ḡ1(s)` (ground acceleration `d̈` → interface displacement `x_n`
//! with the physical force held at zero), the paper's eq. (17) reads
//!
//! ```text
//!   x_n = Ḡ1 d̈ − Ḡ0 u + σ,     x_p = Ḡ2 u,     Ḡ0 = Ḡn Ḡp Ḡts,  Ḡ2 = Ḡts,
//!   e = x_n − x_p = Ḡd d̈ − Ḡu u + σ,          Ḡu = Ḡ0 + Ḡ2,   Ḡd = Ḡ1,
//! ```
//!
//! and the controllers are (eqs. 9, 10, 18)
//!
//! ```text
//!   K_d̈ = Ḡ1/Ḡu,   K_e = (1/Ḡu)·β(s+b)/s²,   K_σ̈ = (1/Ḡu)/s²   (K_σ = 1/Ḡu on σ itself),
//! ```
//!
//! with `b = a/4` by default (settling time of the error loop `2/b` = twice the actuator's `4/a`).
//! Everything here is derived by transfer-function algebra in zero–pole–gain form, where products
//! and quotients are exact (root lists are concatenated) and the common factors — the numerical
//! substructure's characteristic polynomial, the double root at `s = 0` of a free–free
//! superstructure — cancel between *identical* floating-point roots. Sums go through polynomials
//! with the least common denominator (see [`algebra::add`]).
//!
//! The reduced NLSC form ([`ReducedNlsc`]) follows from substituting `σ = x_n − x̄_n` and
//! `x̄_n = Ḡ1 d̈ − Ḡ0 u` into `u = K_d̈ d̈ + K_e e + K_σ σ`: the physical and numerical linear
//! models cancel and `u = Ḡ2⁻¹·[x_n + β(s+b)/s²·e]`. See `docs/design.md`.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), *Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744, 012039.
//! Stoten, D. P., Hyde, R. A. (2006), *Adaptive control of dynamically substructured systems: the
//! single-input single-output case*, Proc. IMechE Part I 220(2), 63–79.

pub mod algebra;
pub mod mck;
mod models;
mod print;
mod reduced;
pub mod reduction;

pub use models::{PhysicalModel, TransferModel};
pub use print::{design_json, design_text};
pub use reduced::{Feedforward, ReducedNlsc, poly_divide};
pub use reduction::{InterfaceModel, ReducedModel, ReductionParams};

use dss_lti::{Continuous, LtiError, SosFilter, Zpk};
use dss_structure::LinearModel;
use num_complex::Complex64;
use serde::Serialize;

/// Errors of the design step.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// The linear model is malformed (shapes, non-finite numbers).
    #[error("linear model: {0}")]
    Model(String),
    /// A design parameter is out of range.
    #[error("design parameter {key}: {msg}")]
    Parameter { key: &'static str, msg: String },
    /// The transfer-function algebra failed.
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// The design cannot be realised (e.g. an unstable inverse).
    #[error("{0}")]
    Unrealisable(String),
}

/// The three linear models a design starts from (the *estimates*, which may differ from the true
/// substructures).
#[derive(Debug, Clone)]
pub struct LinearModels {
    /// The numerical substructure's linear model (M, C, K, ground-load vector, interface DOF).
    pub numerical: LinearModel,
    /// The physical substructure's linear model `Ḡp`.
    pub physical: PhysicalModel,
    /// The transfer system's linear model `Ḡts`.
    pub transfer: TransferModel,
}

/// Tuning of the error loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignParams {
    /// `β`, the error-loop gain (1/s). The paper uses 100.
    pub beta: f64,
    /// `b`, the zero of `β(s+b)/s²` (1/s). `None`: the paper's rule `b = a/4`.
    pub b: Option<f64>,
    /// Corner (rad/s) of the low-pass `ω_f/(s+ω_f)` stages added to a controller that would
    /// otherwise be improper (a transfer system of relative degree > 1). `None`: `10·a`.
    pub properness_corner: Option<f64>,
}

impl Default for DesignParams {
    fn default() -> Self {
        Self {
            beta: 100.0,
            b: None,
            properness_corner: None,
        }
    }
}

/// The complete result of a DSS design.
#[derive(Debug, Clone)]
pub struct Design {
    /// Equivalent first-order bandwidth `a` of the transfer system (1/s): `a` itself for `a/(s+a)`,
    /// otherwise the inverse of its mean delay `−Ḡts'(0)/Ḡts(0)`; NaN for a transfer system
    /// without delay (then `b` and the properness corner must be given).
    pub a: f64,
    /// `β` used.
    pub beta: f64,
    /// `b` used.
    pub b: f64,
    /// Number of properness low-pass stages `ω_f/(s+ω_f)` applied to `K_e` (0 for a first-order
    /// transfer system; `r − 1` for relative degree `r`). `K_d̈`, `K_σ̈` and the reduced form's
    /// feed-forward get one fewer (never below 0), `K_r` as many as `K_e`.
    pub properness_stages: usize,
    /// Corner of those stages (rad/s).
    pub properness_corner: f64,
    /// `Ḡn`: interface force → interface displacement of the numerical linear model.
    pub g_n: Zpk<Continuous>,
    /// `Ḡp`: physical displacement → physical force (may be improper).
    pub g_p: Zpk<Continuous>,
    /// `Ḡts`: command → physical displacement.
    pub g_ts: Zpk<Continuous>,
    /// `Ḡ0 = Ḡn Ḡp Ḡts`.
    pub g0: Zpk<Continuous>,
    /// `Ḡ1`: ground acceleration → interface displacement.
    pub g1: Zpk<Continuous>,
    /// `Ḡ2 = Ḡts`.
    pub g2: Zpk<Continuous>,
    /// `Ḡu = Ḡ0 + Ḡ2`.
    pub gu: Zpk<Continuous>,
    /// `Ḡd = Ḡ1`.
    pub gd: Zpk<Continuous>,
    /// `K_d̈ = Ḡ1/Ḡu` on the ground acceleration.
    pub k_dd: Zpk<Continuous>,
    /// `K_e = (1/Ḡu)·β(s+b)/s²` on the error `e = x_n − x_p`.
    pub k_e: Zpk<Continuous>,
    /// `K_σ̈ = (1/Ḡu)/s²` on the nonlinear signal's second derivative (eq. 18).
    pub k_sigma_dd: Zpk<Continuous>,
    /// `K_σ = 1/Ḡu` on the nonlinear signal itself (eq. 9; improper).
    pub k_sigma: Zpk<Continuous>,
    /// `s²·Ḡ1`: ground acceleration → interface acceleration of the linear numerical model.
    pub h1: Zpk<Continuous>,
    /// `s²·Ḡ0`: command → interface acceleration of the linear numerical model (improper by the
    /// transfer system's relative degree minus one... see [`Design::h0`] docs in docs/design.md).
    pub h0: Zpk<Continuous>,
    /// The reduced NLSC realisation.
    pub reduced: ReducedNlsc,
    /// How `Ḡn` and `Ḡ1` were obtained: exactly, or from a reduced-order model (with its size and
    /// measured error), see [`reduction`].
    pub interface_model: InterfaceModel,
}

/// Relative tolerance for cancelling pole/zero pairs during the design algebra.
pub const CANCEL_TOL: f64 = 1e-9;

impl Design {
    /// Design LSC/NLSC from the linear models; a numerical model of more than
    /// [`reduction::DIRECT_MAX_DOFS`] DOFs is reduced with the default [`ReductionParams`].
    pub fn new(models: &LinearModels, params: &DesignParams) -> Result<Self, DesignError> {
        Self::with_reduction(models, params, &ReductionParams::default())
    }

    /// [`Design::new`] with the reduced interface model's frequency range and error given.
    pub fn with_reduction(
        models: &LinearModels,
        params: &DesignParams,
        reduction: &ReductionParams,
    ) -> Result<Self, DesignError> {
        if !(params.beta.is_finite() && params.beta > 0.0) {
            return Err(DesignError::Parameter {
                key: "beta",
                msg: format!("must be a positive number, got {}", params.beta),
            });
        }
        let g_p = models.physical.zpk()?;
        let g_ts = models.transfer.zpk()?;
        if g_ts.relative_degree() < 0 {
            return Err(DesignError::Unrealisable(format!(
                "the transfer system must be proper (relative degree ≥ 0), got relative degree {}",
                g_ts.relative_degree()
            )));
        }
        // Needed only for the defaults of b and the properness corner.
        let a_eq = models.transfer.equivalent_bandwidth(&g_ts);
        let b = match params.b {
            Some(b) if b.is_finite() && b > 0.0 => b,
            Some(b) => {
                return Err(DesignError::Parameter {
                    key: "b",
                    msg: format!("must be a positive number, got {b}"),
                });
            }
            None => a_eq.as_ref().map_err(clone_err)? / 4.0,
        };
        // The corner is needed only when a controller needs a properness stage.
        let corner: Result<f64, String> = match params.properness_corner {
            Some(w) if w.is_finite() && w > 0.0 => Ok(w),
            Some(w) => {
                return Err(DesignError::Parameter {
                    key: "properness_corner",
                    msg: format!("must be a positive number, got {w}"),
                });
            }
            None => a_eq.as_ref().map(|a| 10.0 * a).map_err(|e| e.to_string()),
        };
        let (g_n, g1, interface_model, second) = interface_transfer(
            &models.numerical,
            reduction,
            a_eq.as_ref().copied().map_err(|e| e.to_string()),
        )?;
        let a = a_eq.unwrap_or(f64::NAN);

        let g0 = algebra::mul(&algebra::mul(&g_n, &g_p)?, &g_ts)?;
        let g2 = g_ts.clone();
        let gu = match (&second, &models.physical) {
            // A reduced model: Ḡu = Ḡts (1 + Ḡn Ḡp) from the coupled model's eigenvalues, no
            // polynomial sum of the model's order.
            (
                Some(so),
                PhysicalModel::Sdof {
                    mass,
                    damping,
                    stiffness,
                },
            ) => {
                let (zeros, lead) = so.coupled(*mass, *damping, *stiffness)?;
                let one_plus = algebra::zpk(zeros, g_n.poles().to_vec(), lead)?;
                algebra::mul(&g_ts, &one_plus)?
            }
            _ => algebra::add(&g0, &g2)?,
        };
        let gd = g1.clone();
        let inv_gu = algebra::inv(&gu)?;
        check_minimum_phase(&gu)?;

        let s2 = algebra::zpk(vec![], vec![Complex64::new(0.0, 0.0); 2], 1.0)?; // 1/s²
        let error_loop = algebra::zpk(
            vec![Complex64::new(-b, 0.0)],
            vec![Complex64::new(0.0, 0.0); 2],
            params.beta,
        )?; // β(s+b)/s²

        // Each controller gets the fewest low-pass stages that make it proper: none for a
        // first-order transfer system; r − 1 on K_e and r − 2 on K_d̈, K_σ̈ for relative degree r.
        let proper = |k: Zpk<Continuous>| -> Result<(Zpk<Continuous>, usize), DesignError> {
            let n = properness_stages(&k);
            if n == 0 {
                return Ok((k, 0));
            }
            let w = corner.clone().map_err(|e| {
                DesignError::Unrealisable(format!(
                    "a controller needs a properness stage and its corner cannot be derived ({e}); give `properness_corner`"
                ))
            })?;
            Ok((algebra::mul(&k, &lowpass(w, n)?)?, n))
        };
        let (k_dd, _) = proper(algebra::mul(&g1, &inv_gu)?)?;
        let (k_sigma_dd, _) = proper(algebra::mul(&inv_gu, &s2)?)?;
        let (k_e, stages) = proper(algebra::mul(&inv_gu, &error_loop)?)?;
        let k_sigma = inv_gu.clone();
        let s2_num = algebra::zpk(vec![Complex64::new(0.0, 0.0); 2], vec![], 1.0)?; // s²
        let h1 = algebra::mul(&g1, &s2_num)?;
        let h0 = algebra::mul(&g0, &s2_num)?;
        let corner = corner.unwrap_or(f64::NAN);
        let reduced = ReducedNlsc::new(&g_ts, params.beta, b, corner, stages)?;
        Ok(Self {
            a,
            beta: params.beta,
            b,
            properness_stages: stages,
            properness_corner: corner,
            g_n,
            g_p,
            g_ts,
            g0,
            g1,
            g2,
            gu,
            gd,
            k_dd,
            k_e,
            k_sigma_dd,
            k_sigma,
            h1,
            h0,
            reduced,
            interface_model,
        })
    }

    /// The named transfer functions, in the order `dss design` prints them.
    pub fn named(&self) -> Vec<(&'static str, &Zpk<Continuous>)> {
        vec![
            ("G0", &self.g0),
            ("G1", &self.g1),
            ("G2", &self.g2),
            ("Gu", &self.gu),
            ("Gd", &self.gd),
            ("K_dd", &self.k_dd),
            ("K_e", &self.k_e),
            ("K_sigma_dd", &self.k_sigma_dd),
            ("K_sigma", &self.k_sigma),
            ("K_r", &self.reduced.k_r),
        ]
    }

    /// The runtime filters (Tustin, pole by pole, second-order sections) at sample time `ts`.
    pub fn discretise(&self, ts: f64) -> Result<DiscreteDesign, DesignError> {
        let tustin =
            |z: &Zpk<Continuous>| SosFilter::tustin(z, ts, None).map_err(DesignError::from);
        Ok(DiscreteDesign {
            ts,
            k_dd: tustin(&self.k_dd)?,
            k_e: tustin(&self.k_e)?,
            k_sigma_dd: tustin(&self.k_sigma_dd)?,
            k_r: tustin(&self.reduced.k_r)?,
        })
    }
}

/// `(Ḡn, Ḡ1, how they were obtained, the reduced second-order model if any)`.
type InterfaceTransfer = (
    Zpk<Continuous>,
    Zpk<Continuous>,
    InterfaceModel,
    Option<reduction::SecondOrder>,
);

/// `Ḡn`, `Ḡ1` with shared poles: exactly from `M, C, K` for small models, from a reduced-order
/// model above [`reduction::DIRECT_MAX_DOFS`] DOFs (`default_max` is the reduction's default
/// frequency, rad/s).
fn interface_transfer(
    numerical: &LinearModel,
    reduction: &ReductionParams,
    default_max: Result<f64, String>,
) -> Result<InterfaceTransfer, DesignError> {
    if numerical.m.nrows() > reduction::DIRECT_MAX_DOFS {
        let (g_n, g1, r, second) = reduction::reduce(numerical, reduction, default_max)?;
        return Ok((g_n, g1, InterfaceModel::Reduced(r), Some(second)));
    }
    let lm = numerical;
    let n = lm.m.nrows();
    let iface = lm.interface;
    let e_i = nalgebra::DVector::from_fn(n, |r, _| if r == iface { 1.0 } else { 0.0 });
    let (num_n, den) = mck::mck_transfer(&lm.m, &lm.c, &lm.k, &e_i, iface)?;
    let (num_1, den_1) = mck::mck_transfer(&lm.m, &lm.c, &lm.k, &lm.ground, iface)?;
    // Both share det(M s² + C s + K); use the first computation's roots for both so that the
    // numerical substructure's poles cancel between identical floats.
    let den_roots = algebra::roots(&den);
    let g_n = algebra::zpk_from_parts(&num_n, den[0], &den_roots)?;
    let g1 = if den_1 == den {
        algebra::zpk_from_parts(&num_1, den[0], &den_roots)?
    } else {
        algebra::zpk_from_parts(&num_1, den_1[0], &algebra::roots(&den_1))?
    };
    Ok((g_n, g1, InterfaceModel::Direct { dofs: n }, None))
}

/// The design's runtime filters at one sample time.
#[derive(Debug, Clone)]
pub struct DiscreteDesign {
    /// Sample time (s).
    pub ts: f64,
    /// `K_d̈` discretised.
    pub k_dd: SosFilter,
    /// `K_e` discretised.
    pub k_e: SosFilter,
    /// `K_σ̈` discretised.
    pub k_sigma_dd: SosFilter,
    /// Reduced NLSC error filter `Ḡ2⁻¹·β(s+b)/s²` discretised.
    pub k_r: SosFilter,
}

/// A transfer function in the paper's printed form: descending powers, monic denominator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperForm {
    /// Numerator coefficients, descending powers of s.
    pub num: Vec<f64>,
    /// Denominator coefficients, descending powers of s, `den[0] == 1`.
    pub den: Vec<f64>,
}

impl PaperForm {
    /// Normalise a zero–pole–gain transfer function to the paper's form.
    pub fn of(z: &Zpk<Continuous>) -> Self {
        let num = algebra::poly_from_roots(z.zeros());
        let den = algebra::poly_from_roots(z.poles());
        let k = z.gain();
        Self {
            num: num.iter().map(|c| c * k).collect(),
            den,
        }
    }

    /// Human-readable, e.g. `-(0.01333s³ + 1.001s² + 0.4995s + 32)/(s⁴ + 0.1092s³ + …)`, with
    /// `digits` significant digits (the paper prints 4).
    pub fn pretty(&self, digits: usize) -> String {
        let lead = self.num.first().copied().unwrap_or(0.0);
        let (sign, num): (&str, Vec<f64>) = if lead < 0.0 {
            ("-", self.num.iter().map(|c| -c).collect())
        } else {
            ("", self.num.clone())
        };
        let n = poly_string(&num, digits);
        let d = poly_string(&self.den, digits);
        if self.den.len() == 1 {
            if num.len() > 1 {
                format!("{sign}({n})")
            } else {
                format!("{sign}{n}")
            }
        } else if num.len() > 1 {
            format!("{sign}({n})/({d})")
        } else {
            format!("{sign}{n}/({d})")
        }
    }
}

/// Format a number with `digits` significant digits, trailing zeros removed (`32.00` → `32`).
/// `digits` is taken within 1…17 (0 prints one digit; beyond 17 an `f64` has no more).
pub fn sig(x: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    let rounded = format!("{:.*}", decimals, x);
    // Rounding can carry into a new digit (9.9996 → 10.000); fine for printing.
    let t = if rounded.contains('.') {
        rounded
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        rounded
    };
    if mag >= digits as i32 + 2 || mag <= -5 {
        format!("{:.*e}", digits - 1, x)
    } else {
        t
    }
}

fn superscript(p: usize) -> String {
    const DIG: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    p.to_string()
        .chars()
        .map(|c| DIG[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

fn poly_string(desc: &[f64], digits: usize) -> String {
    let deg = desc.len().saturating_sub(1);
    let mut out = String::new();
    for (i, &c) in desc.iter().enumerate() {
        if c == 0.0 && desc.len() > 1 {
            continue;
        }
        let p = deg - i;
        let mag = c.abs();
        let coef = if (mag - 1.0).abs() < 1e-12 && p > 0 {
            String::new()
        } else {
            sig(mag, digits)
        };
        let term = match p {
            0 => sig(mag, digits),
            1 => format!("{coef}s"),
            _ => format!("{coef}s{}", superscript(p)),
        };
        if out.is_empty() {
            if c < 0.0 {
                out.push('-');
            }
            out.push_str(&term);
        } else {
            out.push_str(if c < 0.0 { " - " } else { " + " });
            out.push_str(&term);
        }
    }
    if out.is_empty() { "0".to_string() } else { out }
}

fn clone_err(e: &DesignError) -> DesignError {
    DesignError::Unrealisable(e.to_string())
}

/// Number of `ω_f/(s+ω_f)` stages that make a transfer function proper.
fn properness_stages(z: &Zpk<Continuous>) -> usize {
    (-z.relative_degree()).max(0) as usize
}

fn lowpass(corner: f64, stages: usize) -> Result<Zpk<Continuous>, DesignError> {
    algebra::zpk(
        vec![],
        vec![Complex64::new(-corner, 0.0); stages],
        corner.powi(stages as i32),
    )
}

/// The controllers contain `1/Ḡu`: its zeros become their poles, so they must be stable.
fn check_minimum_phase(gu: &Zpk<Continuous>) -> Result<(), DesignError> {
    let scale = gu
        .zeros()
        .iter()
        .chain(gu.poles())
        .fold(1.0_f64, |m, z| m.max(z.norm()));
    if let Some(z) = gu.zeros().iter().find(|z| z.re > 1e-9 * scale) {
        return Err(DesignError::Unrealisable(format!(
            "Gu = G0 + G2 has a zero in the right half-plane at s = {:.6}{:+.6}i: the controllers, which invert Gu, would be unstable (check the transfer-system and physical models)",
            z.re, z.im
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
