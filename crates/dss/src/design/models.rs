//! The physical-substructure and transfer-system models a design starts from.

use dss_lti::{Continuous, Zpk};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::{DesignError, algebra};

/// Linear model `Ḡp(s)` of the physical substructure: its displacement → force (N/m) law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawModel", into = "RawModel")]
pub enum PhysicalModel {
    /// A single degree of freedom, `Ḡp(s) = m_p s² + c_p s + k_p` (improper: the force contains the
    /// inertia of the moving mass).
    Sdof {
        /// `m_p`, moving mass (kg).
        mass: f64,
        /// `c_p`, viscous damping (N·s/m).
        damping: f64,
        /// `k_p`, stiffness (N/m).
        stiffness: f64,
    },
    /// Any rational `Ḡp(s)` (descending coefficients; may be improper).
    Tf {
        /// Numerator, descending powers of s.
        num: Vec<f64>,
        /// Denominator, descending powers of s.
        den: Vec<f64>,
    },
}

impl PhysicalModel {
    /// Zero–pole–gain form.
    pub fn zpk(&self) -> Result<Zpk<Continuous>, DesignError> {
        match *self {
            PhysicalModel::Sdof {
                mass,
                damping,
                stiffness,
            } => {
                for (key, v) in [
                    ("physical.mass", mass),
                    ("physical.damping", damping),
                    ("physical.stiffness", stiffness),
                ] {
                    // A specimen without mass, damping or stiffness is not the one-DOF model
                    // (a zero coefficient drops an order of Ḡp and changes the controllers'
                    // structure): use `num`/`den` for such a model.
                    if !(v.is_finite() && v > 0.0) {
                        return Err(DesignError::Parameter {
                            key,
                            msg: format!(
                                "must be a finite positive number, got {v} (a model without \
                                 it is a transfer function: physical = {{ num = [...], den = [...] }})"
                            ),
                        });
                    }
                }
                algebra::polynomial(&[mass, damping, stiffness])
            }
            PhysicalModel::Tf { ref num, ref den } => rational("physical", num, den),
        }
    }
}

/// Linear model `Ḡts(s)` of the transfer system: actuator command → physical displacement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawModel", into = "RawModel")]
pub enum TransferModel {
    /// The inner-loop-controlled actuator `a/(s+a)`.
    FirstOrder {
        /// `a` (1/s); the paper identified 75 1/s.
        a: f64,
    },
    /// Any proper `Ḡts(s)` (descending coefficients).
    Tf {
        /// Numerator, descending powers of s.
        num: Vec<f64>,
        /// Denominator, descending powers of s.
        den: Vec<f64>,
    },
}

impl TransferModel {
    /// Zero–pole–gain form.
    pub fn zpk(&self) -> Result<Zpk<Continuous>, DesignError> {
        match *self {
            TransferModel::FirstOrder { a } => {
                if !(a.is_finite() && a > 0.0) {
                    return Err(DesignError::Parameter {
                        key: "transfer.a",
                        msg: format!("must be a positive number (1/s), got {a}"),
                    });
                }
                algebra::zpk(vec![], vec![Complex64::new(-a, 0.0)], a)
            }
            TransferModel::Tf { ref num, ref den } => rational("transfer", num, den),
        }
    }

    /// The equivalent first-order bandwidth `a`: for `a/(s+a)` itself, otherwise the inverse of the
    /// mean delay `T = −G'(0)/G(0) = Σ 1/(−p) − Σ 1/(−z)` (exact for a first-order lag).
    pub fn equivalent_bandwidth(&self, g: &Zpk<Continuous>) -> Result<f64, DesignError> {
        if let TransferModel::FirstOrder { a } = *self {
            return Ok(a);
        }
        let mut t = 0.0;
        for p in g.poles() {
            if p.norm() == 0.0 {
                return Err(DesignError::Unrealisable(
                    "the transfer system has a pole at s = 0 (an integrator): give `b` explicitly"
                        .to_string(),
                ));
            }
            t += (-1.0 / p).re;
        }
        for z in g.zeros() {
            if z.norm() == 0.0 {
                return Err(DesignError::Unrealisable(
                    "the transfer system has a zero at s = 0 (no static gain)".to_string(),
                ));
            }
            t -= (-1.0 / z).re;
        }
        if !(t > 0.0) {
            return Err(DesignError::Unrealisable(format!(
                "cannot derive an equivalent bandwidth from the transfer system (mean delay {t} s): give `b` explicitly"
            )));
        }
        Ok(1.0 / t)
    }
}

fn rational(what: &'static str, num: &[f64], den: &[f64]) -> Result<Zpk<Continuous>, DesignError> {
    if num.is_empty() || den.is_empty() || num.iter().chain(den).any(|c| !c.is_finite()) {
        return Err(DesignError::Parameter {
            key: what,
            msg: "num and den must be non-empty lists of finite numbers (descending powers of s)"
                .to_string(),
        });
    }
    let mut d = den.to_vec();
    while d.len() > 1 && d[0] == 0.0 {
        d.remove(0);
    }
    if d[0] == 0.0 {
        return Err(DesignError::Parameter {
            key: what,
            msg: "the denominator is zero".to_string(),
        });
    }
    let poles = algebra::roots(&d);
    Ok(algebra::minreal(&algebra::zpk_from_parts(
        num, d[0], &poles,
    )?))
}

/// The flat table both model kinds are written as: `{ mass, damping, stiffness }`, `{ a }` or
/// `{ num, den }`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stiffness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    num: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    den: Option<Vec<f64>>,
}

impl TryFrom<RawModel> for PhysicalModel {
    type Error = String;
    fn try_from(r: RawModel) -> Result<Self, String> {
        match r {
            RawModel { mass: Some(mass), damping, stiffness, a: None, num: None, den: None } => {
                Ok(PhysicalModel::Sdof {
                    mass,
                    damping: damping.unwrap_or(0.0),
                    stiffness: stiffness.unwrap_or(0.0),
                })
            }
            RawModel { mass: None, damping: None, stiffness: None, a: None, num: Some(num), den } => {
                Ok(PhysicalModel::Tf { num, den: den.unwrap_or_else(|| vec![1.0]) })
            }
            _ => Err("expected either `mass`, `damping`, `stiffness` (a linear SDOF: kg, N·s/m, N/m) \
                      or `num` and `den` (a transfer function, displacement → force, descending powers of s)"
                .to_string()),
        }
    }
}

impl From<PhysicalModel> for RawModel {
    fn from(p: PhysicalModel) -> Self {
        match p {
            PhysicalModel::Sdof {
                mass,
                damping,
                stiffness,
            } => RawModel {
                mass: Some(mass),
                damping: Some(damping),
                stiffness: Some(stiffness),
                ..Default::default()
            },
            PhysicalModel::Tf { num, den } => RawModel {
                num: Some(num),
                den: Some(den),
                ..Default::default()
            },
        }
    }
}

impl TryFrom<RawModel> for TransferModel {
    type Error = String;
    fn try_from(r: RawModel) -> Result<Self, String> {
        match r {
            RawModel {
                a: Some(a),
                mass: None,
                damping: None,
                stiffness: None,
                num: None,
                den: None,
            } => Ok(TransferModel::FirstOrder { a }),
            RawModel {
                a: None,
                mass: None,
                damping: None,
                stiffness: None,
                num: Some(num),
                den: Some(den),
            } => Ok(TransferModel::Tf { num, den }),
            _ => Err(
                "expected either `a` (the first-order actuator a/(s+a), 1/s) or `num` and `den` \
                      (a proper transfer function, command → displacement, descending powers of s)"
                    .to_string(),
            ),
        }
    }
}

impl From<TransferModel> for RawModel {
    fn from(t: TransferModel) -> Self {
        match t {
            TransferModel::FirstOrder { a } => RawModel {
                a: Some(a),
                ..Default::default()
            },
            TransferModel::Tf { num, den } => RawModel {
                num: Some(num),
                den: Some(den),
                ..Default::default()
            },
        }
    }
}
