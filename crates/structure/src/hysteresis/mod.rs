//! Uniaxial force–deformation laws (one file per law) behind one small trait, [`Hysteresis`].
//!
//! A law maps a deformation `u` (m) to a force (N) with memory. It follows the *trial/commit*
//! protocol of finite-element materials (OpenSees' `UniaxialMaterial`): [`Hysteresis::trial`]
//! evaluates a candidate deformation from the last committed state without changing it (an implicit
//! solver calls it once per Newton iteration), [`Hysteresis::commit`] accepts the last trial and
//! [`Hysteresis::revert`] throws it away. Explicit real-time integrators call
//! [`Hysteresis::step`] (trial + commit) once per sample.
//!
//! | law | file | character |
//! |---|---|---|
//! | [`Linear`] | `linear.rs` | elastic spring |
//! | [`Bilinear`] | `bilinear.rs` | kinematic hardening (elastic + elastic–perfectly-plastic springs in parallel) |
//! | [`Trilinear`] | `trilinear.rs` | the paper's storey: kinematic (Masing) trilinear, = OpenSees `MultiLinear` |
//! | [`Takeda`] | `takeda.rs` | peak-oriented degrading trilinear for RC storeys |
//! | [`BoucWen`] | `bouc_wen.rs` | smooth Bouc–Wen law, ODE integrated implicitly inside `trial` |
//!
//! [`HysteresisSpec`] is the serde description used by configuration files; [`HysteresisLaw`] is
//! the enum of all laws, used by the integrators for static (enum) dispatch on the real-time path.

mod bilinear;
mod bouc_wen;
mod linear;
mod takeda;
mod trilinear;

pub use bilinear::Bilinear;
pub use bouc_wen::{BOUC_WEN_MAX_SUBSTEPS, BoucWen};
pub use linear::Linear;
pub use takeda::Takeda;
pub use trilinear::Trilinear;

use crate::error::{StructureError, in_range, non_negative, positive};
use serde::{Deserialize, Serialize};

/// A uniaxial force–deformation law with trial/commit semantics.
pub trait Hysteresis: Send + Sync + std::fmt::Debug {
    /// Force (N) and tangent stiffness (N/m) at the trial deformation `u` (m), from the last
    /// committed state. Does not change the committed state; a new call replaces the trial.
    fn trial(&mut self, u: f64) -> (f64, f64);
    /// Accept the current trial state.
    fn commit(&mut self);
    /// Discard the trial; the next trial starts again from the committed state.
    fn revert(&mut self);
    /// Back to the virgin state.
    fn reset(&mut self);
    /// Initial (elastic) stiffness, N/m — what the linearisation for design uses.
    fn initial_stiffness(&self) -> f64;
    /// Committed (deformation, force).
    fn committed(&self) -> (f64, f64);
    /// Cheap explicit path: trial + commit, returns the force.
    fn step(&mut self, u: f64) -> f64 {
        let (f, _) = self.trial(u);
        self.commit();
        f
    }
    /// A boxed copy (state included).
    fn boxed_clone(&self) -> Box<dyn Hysteresis>;
}

impl Clone for Box<dyn Hysteresis> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

fn one() -> f64 {
    1.0
}

/// Serde description of a hysteresis law, as written in configuration files:
///
/// ```toml
/// [storeys.hysteresis]
/// model = "trilinear"
/// k0 = 158.4e3
/// d1 = 0.015
/// d2 = 0.030
/// k2_ratio = 0.5
/// k3_ratio = 0.1
/// ```
///
/// Stiffnesses in N/m, deformations in m. Unknown keys are rejected (a misspelt key is an error,
/// not a silently ignored default).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum HysteresisSpec {
    /// Linear elastic spring `f = k u`.
    Linear {
        /// Stiffness (N/m).
        k: f64,
    },
    /// Bilinear with kinematic hardening.
    Bilinear {
        /// Initial stiffness (N/m).
        k0: f64,
        /// Yield deformation (m).
        dy: f64,
        /// Post-yield stiffness over `k0`, in `[0, 1]`.
        k2_ratio: f64,
    },
    /// Trilinear with kinematic (Masing) hardening: stiffness `k0` up to `d1`, `k2_ratio·k0`
    /// up to `d2`, `k3_ratio·k0` beyond.
    Trilinear {
        /// Initial stiffness (N/m).
        k0: f64,
        /// First breakpoint of the envelope (m).
        d1: f64,
        /// Second breakpoint of the envelope (m), `> d1`.
        d2: f64,
        /// Stiffness between `d1` and `d2` over `k0`, in `[0, 1]`.
        k2_ratio: f64,
        /// Stiffness beyond `d2` over `k0`, in `[0, k2_ratio]`.
        k3_ratio: f64,
    },
    /// Peak-oriented degrading trilinear (Takeda family) for RC storeys.
    Takeda {
        /// Initial (uncracked) stiffness (N/m).
        k0: f64,
        /// Cracking deformation (m).
        d1: f64,
        /// Yield deformation (m), `> d1`.
        d2: f64,
        /// Cracked stiffness over `k0`, in `(0, 1]`.
        k2_ratio: f64,
        /// Post-yield stiffness over `k0`, in `[0, k2_ratio]`.
        k3_ratio: f64,
        /// Unloading-stiffness degradation exponent α of `k_u = k_y (d_y/d_max)^α`, in `[0, 1]`
        /// (Takeda et al. used 0.4).
        alpha: f64,
    },
    /// Bouc–Wen smooth hysteresis `f = α k0 u + (1-α) k0 dy z`,
    /// `dz/du = (A - |z|^n (β sgn(du·z) + γ)) / dy`.
    BoucWen {
        /// Elastic stiffness (N/m); the initial stiffness is `k0 (α + (1-α) A)`.
        k0: f64,
        /// Yield deformation (m).
        dy: f64,
        /// Post-yield stiffness ratio α, in `[0, 1)`.
        alpha: f64,
        /// Sharpness exponent n, in `[1, 100]`.
        n: f64,
        /// β (with `-β ≤ γ ≤ β` for a thermodynamically admissible law).
        beta: f64,
        /// γ.
        gamma: f64,
        /// A (default 1).
        #[serde(default = "one")]
        a: f64,
    },
}

impl HysteresisSpec {
    /// The paper's first-storey law: trilinear, `k0 = 158.4 kN/m`, stiffness halved beyond
    /// 15 mm drift and one tenth beyond 30 mm.
    ///
    /// # Reference
    /// Enokida R., Stoten D. & Kajiwara K. (2016), *Application of the nonlinear substructuring
    /// control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744 012039,
    /// §2.2.
    pub fn enokida2016() -> Self {
        HysteresisSpec::Trilinear {
            k0: 158.4e3,
            d1: 0.015,
            d2: 0.030,
            k2_ratio: 0.5,
            k3_ratio: 0.1,
        }
    }

    /// Check the parameters. Errors name the offending field (`d2: must exceed d1 ...`).
    pub fn validate(&self) -> Result<(), StructureError> {
        match *self {
            HysteresisSpec::Linear { k } => non_negative("k", k),
            HysteresisSpec::Bilinear { k0, dy, k2_ratio } => {
                positive("k0", k0)?;
                positive("dy", dy)?;
                in_range("k2_ratio", k2_ratio, 0.0, 1.0)
            }
            HysteresisSpec::Trilinear {
                k0,
                d1,
                d2,
                k2_ratio,
                k3_ratio,
            } => trilinear_common(k0, d1, d2, k2_ratio, k3_ratio, 0.0),
            HysteresisSpec::Takeda {
                k0,
                d1,
                d2,
                k2_ratio,
                k3_ratio,
                alpha,
            } => {
                trilinear_common(k0, d1, d2, k2_ratio, k3_ratio, f64::MIN_POSITIVE)?;
                in_range("alpha", alpha, 0.0, 1.0)
            }
            HysteresisSpec::BoucWen {
                k0,
                dy,
                alpha,
                n,
                beta,
                gamma,
                a,
            } => {
                positive("k0", k0)?;
                positive("dy", dy)?;
                dss_check::at_least_below("alpha", alpha, 0.0, 1.0)?;
                if !(n.is_finite() && (1.0..=100.0).contains(&n)) {
                    return Err(StructureError::invalid(
                        "n",
                        format!(
                            "must lie in [1, 100] (below 1 |z|^n has an unbounded slope at z = 0), \
                             got {n}"
                        ),
                    ));
                }
                positive("a", a)?;
                dss_check::finite("beta", beta)?;
                dss_check::finite("gamma", gamma)?;
                if beta + gamma <= 0.0 {
                    return Err(StructureError::invalid(
                        "gamma",
                        format!(
                            "beta + gamma must be positive for a bounded z, got {}",
                            beta + gamma
                        ),
                    ));
                }
                if gamma.abs() > beta {
                    return Err(StructureError::invalid(
                        "gamma",
                        format!(
                            "|gamma| must not exceed beta (thermodynamic admissibility, \
                             Erlicher & Point 2004), got beta = {beta}, gamma = {gamma}"
                        ),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Initial (elastic) stiffness (N/m), as used by the linearisation for design.
    pub fn initial_stiffness(&self) -> f64 {
        match *self {
            HysteresisSpec::Linear { k } => k,
            HysteresisSpec::Bilinear { k0, .. }
            | HysteresisSpec::Trilinear { k0, .. }
            | HysteresisSpec::Takeda { k0, .. } => k0,
            HysteresisSpec::BoucWen { k0, alpha, a, .. } => k0 * (alpha + (1.0 - alpha) * a),
        }
    }

    /// Build the law (enum form, for static dispatch), after validating the parameters.
    pub fn try_build_law(&self) -> Result<HysteresisLaw, StructureError> {
        self.validate()?;
        Ok(match *self {
            HysteresisSpec::Linear { k } => HysteresisLaw::Linear(Linear::new(k)),
            HysteresisSpec::Bilinear { k0, dy, k2_ratio } => {
                HysteresisLaw::Bilinear(Bilinear::new(k0, dy, k2_ratio))
            }
            HysteresisSpec::Trilinear {
                k0,
                d1,
                d2,
                k2_ratio,
                k3_ratio,
            } => HysteresisLaw::Trilinear(Trilinear::new(k0, d1, d2, k2_ratio, k3_ratio)),
            HysteresisSpec::Takeda {
                k0,
                d1,
                d2,
                k2_ratio,
                k3_ratio,
                alpha,
            } => {
                HysteresisLaw::Takeda(Box::new(Takeda::new(k0, d1, d2, k2_ratio, k3_ratio, alpha)))
            }
            HysteresisSpec::BoucWen {
                k0,
                dy,
                alpha,
                n,
                beta,
                gamma,
                a,
            } => HysteresisLaw::BoucWen(Box::new(BoucWen::new(k0, dy, alpha, n, beta, gamma, a))),
        })
    }

    /// Build the law, after validating the parameters.
    pub fn try_build(&self) -> Result<Box<dyn Hysteresis>, StructureError> {
        Ok(Box::new(self.try_build_law()?))
    }

    /// Build the law as a trait object.
    ///
    /// # Panics
    /// If the spec is invalid: call [`HysteresisSpec::validate`] first (as
    /// [`crate::ShearBuildingSpec::validate`] does), or use [`HysteresisSpec::try_build`].
    pub fn build(&self) -> Box<dyn Hysteresis> {
        valid_or_panic("build", self.try_build())
    }

    /// Build the law in enum form.
    ///
    /// # Panics
    /// If the spec is invalid (see [`HysteresisSpec::build`]).
    pub fn build_law(&self) -> HysteresisLaw {
        valid_or_panic("build_law", self.try_build_law())
    }
}

/// The law `HysteresisSpec::{method}` built, or the panic of a spec that was not validated.
fn valid_or_panic<T>(method: &str, built: Result<T, StructureError>) -> T {
    match built {
        Ok(b) => b,
        Err(e) => panic!("HysteresisSpec::{method} on an invalid spec (validate it first): {e}"),
    }
}

/// The checks the trilinear and Takeda laws share: `k0 > 0`, `d1 > 0`, `d2 > d1`,
/// `k2_ratio` in `[k2_min, 1]` and `k3_ratio` in `[0, k2_ratio]`.
fn trilinear_common(
    k0: f64,
    d1: f64,
    d2: f64,
    k2_ratio: f64,
    k3_ratio: f64,
    k2_min: f64,
) -> Result<(), StructureError> {
    positive("k0", k0)?;
    positive("d1", d1)?;
    if !(d2.is_finite() && d2 > d1) {
        return Err(StructureError::invalid(
            "d2",
            format!("must exceed d1 (d1 = {d1}, d2 = {d2})"),
        ));
    }
    if !(k2_ratio.is_finite() && k2_ratio >= k2_min && k2_ratio <= 1.0) {
        return Err(StructureError::invalid(
            "k2_ratio",
            format!(
                "must lie in [{}, 1], got {k2_ratio}",
                if k2_min > 0.0 { "0 (exclusive)" } else { "0" }
            ),
        ));
    }
    if !(k3_ratio.is_finite() && k3_ratio >= 0.0 && k3_ratio <= k2_ratio) {
        return Err(StructureError::invalid(
            "k3_ratio",
            format!("must lie in [0, k2_ratio = {k2_ratio}], got {k3_ratio}"),
        ));
    }
    Ok(())
}

/// All laws in one enum: static dispatch for the real-time integrators (no virtual call, and the
/// state lives inline in the storey array).
#[derive(Debug, Clone, PartialEq)]
pub enum HysteresisLaw {
    /// See [`Linear`].
    Linear(Linear),
    /// See [`Bilinear`].
    Bilinear(Bilinear),
    /// See [`Trilinear`].
    Trilinear(Trilinear),
    /// See [`Takeda`] (boxed: its state is the largest, and the enum should stay small for the
    /// laws of the real-time path).
    Takeda(Box<Takeda>),
    /// See [`BoucWen`] (boxed, like Takeda).
    BoucWen(Box<BoucWen>),
}

macro_rules! dispatch {
    ($self:ident, $h:ident => $e:expr) => {
        match $self {
            HysteresisLaw::Linear($h) => $e,
            HysteresisLaw::Bilinear($h) => $e,
            HysteresisLaw::Trilinear($h) => $e,
            HysteresisLaw::Takeda($h) => $e,
            HysteresisLaw::BoucWen($h) => $e,
        }
    };
}

impl Hysteresis for HysteresisLaw {
    #[inline]
    fn trial(&mut self, u: f64) -> (f64, f64) {
        dispatch!(self, h => h.trial(u))
    }
    #[inline]
    fn commit(&mut self) {
        dispatch!(self, h => h.commit())
    }
    #[inline]
    fn revert(&mut self) {
        dispatch!(self, h => h.revert())
    }
    fn reset(&mut self) {
        dispatch!(self, h => h.reset())
    }
    fn initial_stiffness(&self) -> f64 {
        dispatch!(self, h => h.initial_stiffness())
    }
    fn committed(&self) -> (f64, f64) {
        dispatch!(self, h => h.committed())
    }
    #[inline]
    fn step(&mut self, u: f64) -> f64 {
        dispatch!(self, h => h.step(u))
    }
    fn boxed_clone(&self) -> Box<dyn Hysteresis> {
        Box::new(self.clone())
    }
}
