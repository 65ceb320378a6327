//! The controllers as they run, as linear discrete-time systems.
//!
//! Every runtime filter of `dss` is the Tustin image of a continuous transfer function, mapped pole
//! by pole (`SosFilter::tustin`); here each is realised from the same image
//! (`Zpk::sample(T, Tustin)`) with as many states as it has poles, so the closed loop has the same
//! eigenvalues as the running controller. The control laws and the order of operations within a
//! sample follow `dss::controller`:
//!
//! * HS: `u = x̂ (+ v̂/a_c)`, `x̂ = Σ_j w_j x_n[k−j]` (Lagrange extrapolation over the horizon);
//! * LSC: `u = K_d̈ d̈ + K_e e`;
//! * NLSC, reduced: `u = q₀ x_n + q₁ ẋ_n + q₂ ẍ_n + R(z) x_n + K_r(z) e`;
//! * NLSC, block: `u = K_d̈ d̈ + K_e e + K_σ̈ σ̈`, `σ̈ = ẍ_n − H₁ d̈ + H₀ u`, the algebraic loop through
//!   the two feed-throughs solved exactly (`u = r/(1 − D_σ̈ D₀)`).
//!
//! # Reference
//! Tustin, A. (1947), *A method of analysing the behaviour of linear systems in terms of time
//! series*, J. IEE 94(IIA), 130–142; Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf.
//! Ser. 744, 012039 (eq. 18, Fig. 2).

use dss::controller::HsCompensation;
use dss::design::Design;
use dss_lti::{Continuous, Discrete, Method, Ss, Zpk};
use nalgebra::DVector;

use crate::error::Result;
use crate::loops::{SchemeKind, lagrange_weights};

/// A SISO discrete filter `x' = A x + b u`, `y = cᵀx + d u`.
#[derive(Debug, Clone)]
pub struct Filter {
    ss: Ss<Discrete>,
}

impl Filter {
    /// The Tustin image of `h` at sample time `ts`, realised with one state per pole.
    pub fn tustin(h: &Zpk<Continuous>, ts: f64) -> Result<Self> {
        let zd = h.sample(ts, Method::Tustin)?;
        let ss = if zd.poles().is_empty() {
            Ss::siso_gain(zd.gain(), Discrete::new(ts)?)?
        } else {
            zd.to_ss()?
        };
        Ok(Filter { ss })
    }

    /// The realisation.
    pub fn ss(&self) -> &Ss<Discrete> {
        &self.ss
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.ss.n_states()
    }

    /// `cᵀx` (the output with zero input).
    fn free(&self, x: &[f64]) -> f64 {
        self.ss.c().iter().zip(x).map(|(c, x)| c * x).sum()
    }

    /// Output and next state for input `u`.
    fn step(&self, x: &[f64], u: f64) -> (f64, Vec<f64>) {
        let y = self.free(x) + self.ss.d()[(0, 0)] * u;
        let xv = DVector::from_column_slice(x);
        let next = self.ss.a() * xv + self.ss.b().column(0) * u;
        (y, next.as_slice().to_vec())
    }
}

/// What a controller sees at sample k.
#[derive(Debug, Clone, Copy)]
pub struct Inputs {
    /// `d̈[k]`.
    pub ground: f64,
    /// `x_n[k]`.
    pub x_n: f64,
    /// `ẋ_n[k]`.
    pub v_n: f64,
    /// `ẍ_n[k]`.
    pub a_n: f64,
    /// `x_p[k]`.
    pub x_p: f64,
}

/// A controller with its state layout.
#[derive(Debug, Clone)]
pub enum ControllerDiscrete {
    /// HS, extrapolated over the history of `x_n` (and `v_n`).
    Hs {
        /// Weights on samples `k, k−1, …`.
        weights: Vec<f64>,
        /// `1/a_c` of the inverse-actuator compensation (0: off).
        inv_a: f64,
    },
    /// LSC.
    Lsc {
        /// `K_d̈`.
        k_dd: Filter,
        /// `K_e`.
        k_e: Filter,
    },
    /// NLSC, reduced form.
    NlscReduced {
        /// `[q₀, q₁, q₂]`.
        q: [f64; 3],
        /// The proper remainder of `Ḡ2⁻¹`.
        rem: Option<Filter>,
        /// `K_r`.
        k_r: Filter,
    },
    /// NLSC, block form.
    NlscBlock(Box<BlockFilters>),
}

/// The filters of the block-form NLSC.
#[derive(Debug, Clone)]
pub struct BlockFilters {
    /// `K_d̈`.
    k_dd: Filter,
    /// `K_e`.
    k_e: Filter,
    /// `K_σ̈`.
    k_sd: Filter,
    /// `s²Ḡ1` (ground → parallel-model acceleration).
    h1: Filter,
    /// `s²Ḡ0` (command → parallel-model acceleration), improper by one: its Tustin image has a
    /// pole at z = −1.
    h0: Filter,
}

impl ControllerDiscrete {
    /// The controller of `kind` at sample time `ts`.
    pub fn new(
        kind: SchemeKind,
        design: Option<&Design>,
        hs: &HsCompensation,
        ts: f64,
    ) -> Result<Self> {
        let need = || {
            design.ok_or_else(|| {
                crate::error::AnalysisError::Unsupported(format!(
                    "the {} controller needs a design",
                    kind.name()
                ))
            })
        };
        Ok(match kind {
            SchemeKind::Hs => ControllerDiscrete::Hs {
                weights: vec![1.0],
                inv_a: 0.0,
            },
            SchemeKind::HsCompensated => ControllerDiscrete::Hs {
                weights: if hs.order > 0 {
                    lagrange_weights(hs.order, hs.horizon / ts)
                } else {
                    vec![1.0]
                },
                inv_a: hs.inverse_actuator.map_or(0.0, |a| 1.0 / a),
            },
            SchemeKind::Lsc => {
                let d = need()?;
                ControllerDiscrete::Lsc {
                    k_dd: Filter::tustin(&d.k_dd, ts)?,
                    k_e: Filter::tustin(&d.k_e, ts)?,
                }
            }
            SchemeKind::NlscReduced => {
                let d = need()?;
                let ff = &d.reduced.feedforward;
                ControllerDiscrete::NlscReduced {
                    q: ff.derivative_gains,
                    rem: match &ff.remainder {
                        Some(r) => Some(Filter::tustin(r, ts)?),
                        None => None,
                    },
                    k_r: Filter::tustin(&d.reduced.k_r, ts)?,
                }
            }
            SchemeKind::NlscBlock => {
                let d = need()?;
                ControllerDiscrete::NlscBlock(Box::new(BlockFilters {
                    k_dd: Filter::tustin(&d.k_dd, ts)?,
                    k_e: Filter::tustin(&d.k_e, ts)?,
                    k_sd: Filter::tustin(&d.k_sigma_dd, ts)?,
                    h1: Filter::tustin(&d.h1, ts)?,
                    h0: Filter::tustin(&d.h0, ts)?,
                }))
            }
        })
    }

    /// Size of the state.
    pub fn order(&self) -> usize {
        match self {
            ControllerDiscrete::Hs { weights, .. } => 2 * (weights.len() - 1),
            ControllerDiscrete::Lsc { k_dd, k_e } => k_dd.order() + k_e.order(),
            ControllerDiscrete::NlscReduced { rem, k_r, .. } => {
                rem.as_ref().map_or(0, Filter::order) + k_r.order()
            }
            ControllerDiscrete::NlscBlock(b) => {
                b.k_dd.order() + b.k_e.order() + b.k_sd.order() + b.h1.order() + b.h0.order()
            }
        }
    }

    /// The command `u[k]` and the next state.
    pub fn step(&self, c: &[f64], i: &Inputs) -> (f64, Vec<f64>) {
        let e = i.x_n - i.x_p;
        match self {
            ControllerDiscrete::Hs { weights, inv_a } => {
                let n = weights.len() - 1;
                // c = [x[k−1], …, x[k−n], v[k−1], …, v[k−n]]
                let xs: Vec<f64> = std::iter::once(i.x_n)
                    .chain(c[..n].iter().copied())
                    .collect();
                let vs: Vec<f64> = std::iter::once(i.v_n)
                    .chain(c[n..2 * n].iter().copied())
                    .collect();
                let dot = |h: &[f64]| weights.iter().zip(h).map(|(w, x)| w * x).sum::<f64>();
                let u = dot(&xs) + inv_a * dot(&vs);
                let mut next = Vec::with_capacity(2 * n);
                next.extend_from_slice(&xs[..n]);
                next.extend_from_slice(&vs[..n]);
                (u, next)
            }
            ControllerDiscrete::Lsc { k_dd, k_e } => {
                let (n1, n2) = (k_dd.order(), k_e.order());
                let (y1, s1) = k_dd.step(&c[..n1], i.ground);
                let (y2, s2) = k_e.step(&c[n1..n1 + n2], e);
                (y1 + y2, [s1, s2].concat())
            }
            ControllerDiscrete::NlscReduced { q, rem, k_r } => {
                let nr = rem.as_ref().map_or(0, Filter::order);
                let mut u = q[0] * i.x_n + q[1] * i.v_n + q[2] * i.a_n;
                let mut next = Vec::with_capacity(self.order());
                if let Some(r) = rem {
                    let (y, s) = r.step(&c[..nr], i.x_n);
                    u += y;
                    next.extend(s);
                }
                let (y, s) = k_r.step(&c[nr..nr + k_r.order()], e);
                next.extend(s);
                (u + y, next)
            }
            ControllerDiscrete::NlscBlock(b) => {
                let BlockFilters {
                    k_dd,
                    k_e,
                    k_sd,
                    h1,
                    h0,
                } = b.as_ref();
                let mut off = 0;
                let mut take = |f: &Filter| {
                    let r = off..off + f.order();
                    off += f.order();
                    r
                };
                let (r_dd, r_e, r_sd, r_h1, r_h0) =
                    (take(k_dd), take(k_e), take(k_sd), take(h1), take(h0));
                let (y_dd, s_dd) = k_dd.step(&c[r_dd], i.ground);
                let (y_e, s_e) = k_e.step(&c[r_e], e);
                let (a1, s_h1) = h1.step(&c[r_h1], i.ground);
                let d0 = h0.ss.d()[(0, 0)];
                let ds = k_sd.ss.d()[(0, 0)];
                let sigma_wo_u = i.a_n - a1 + h0.free(&c[r_h0.clone()]);
                let r = y_dd + y_e + k_sd.free(&c[r_sd.clone()]) + ds * sigma_wo_u;
                let u = r / (1.0 - ds * d0);
                let (a0, s_h0) = h0.step(&c[r_h0], u);
                let sigma_dd = i.a_n - a1 + a0;
                let (_, s_sd) = k_sd.step(&c[r_sd], sigma_dd);
                (u, [s_dd, s_e, s_sd, s_h1, s_h0].concat())
            }
        }
    }
}
