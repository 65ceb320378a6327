//! The virtual rig's transfer system as a continuous linear plant, from its description.
//!
//! The rig ([`dss_rig::VirtualRig`]) drives its transfer system with the interpolated, delayed
//! command `w(t)` (see the `dss-rig` documentation). For the analyses the plant from `w` to the plate
//! motion is written as
//!
//! ```text
//!   ż = A z + B w,     [x_p, ẋ_p, ẍ_p]ᵀ = C z + D [w, ẇ, ẅ]ᵀ,
//! ```
//!
//! and the load cell reads `f_p = m_p ẍ_p + c_p ẋ_p + k_p x_p`. The matrices are the rig's own
//! ([`TransferSpec::state_space`], what the virtual rig integrates), for three transfer systems:
//!
//! * `first-order`: `x_p = a/(s+a)·w`, state `[x_p]`; `ẋ_p = a(w − x_p)`, `ẍ_p = a(ẇ − ẋ_p)`;
//! * `first-order` with the servo-valve stage `ω_v²/(s² + 2ζ_vω_v s + ω_v²)` after `a/(s+a)`,
//!   state `[y, x_p, ẋ_p]`;
//! * `servo-hydraulic` with control-structure interaction, state `[x_v, ẋ_v, p_L, x_p, ẋ_p]`,
//!   linearised (the orifice law around zero load pressure, where it equals the linearised flow)
//!   and loaded by the specimen's (tangent) stiffness:
//!
//! ```text
//!   ẍ_v = ω_v² (K_p (w − x_p) − x_v) − 2ζ_vω_v ẋ_v,   ṗ_L = (4β_e/V_t)(K_q x_v − K_ce p_L − A ẋ_p),
//!   (m_a + m_p) ẍ_p = A p_L − (c_a + c_p) ẋ_p − k_p x_p.
//! ```
//!
//! # Reference
//! H. E. Merritt (1967), *Hydraulic Control Systems*, Wiley (valve flow and oil-column equations);
//! S. J. Dyke, B. F. Spencer Jr., P. Quast, M. K. Sain (1995), "Role of control-structure
//! interaction in protective system design", J. Eng. Mech. 121(2), 322–338.

use dss_lti::{Continuous, Ss, Zpk};
use dss_rig::TransferSpec;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::Result;

/// The linear specimen `f_p = m_p ẍ_p + c_p ẋ_p + k_p x_p`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LinearSpecimen {
    /// `m_p`, plate mass moving with the load cell (kg).
    pub mass: f64,
    /// `c_p`, viscous damping (N·s/m).
    pub damping: f64,
    /// `k_p`, (tangent) stiffness (N/m).
    pub stiffness: f64,
}

impl LinearSpecimen {
    /// Natural circular frequency `ω_p = √(k_p/m_p)` (rad/s).
    pub fn omega(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }

    /// Damping ratio `ζ_p = c_p / (2√(k_p m_p))`.
    pub fn zeta(&self) -> f64 {
        self.damping / (2.0 * (self.stiffness * self.mass).sqrt())
    }

    /// `Ḡp(s) = m_p s² + c_p s + k_p` (displacement → force, improper).
    pub fn zpk(&self) -> Result<Zpk<Continuous>> {
        Ok(dss::design::algebra::polynomial(&[
            self.mass,
            self.damping,
            self.stiffness,
        ])?)
    }
}

/// The transfer system from the interpolated delayed command `w` to the plate motion: the rig's
/// own model ([`TransferSpec::state_space`]) with the output rows `x_p`, `ẋ_p`, `ẍ_p` and the
/// inputs `[w, ẇ, ẅ]` (the columns of `B` for `ẇ`, `ẅ` are zero), and the specimen.
#[derive(Debug, Clone)]
pub struct RigPlant {
    /// The model: inputs `[w, ẇ, ẅ]`, outputs `[x_p, ẋ_p, ẍ_p]`.
    pub ss: Ss<Continuous>,
    /// The specimen (the load cell's force law).
    pub specimen: LinearSpecimen,
}

impl RigPlant {
    /// The plant of a rig description with the given linear specimen (for a hysteretic specimen,
    /// its initial or tangent stiffness).
    ///
    /// # Errors
    /// The rig's error when the parameters give a non-finite model.
    pub fn new(transfer: &TransferSpec, specimen: LinearSpecimen) -> Result<Self> {
        // The rig's own model (what the virtual rig integrates), rows x_p, ẋ_p, ẍ_p.
        let full = transfer.state_space(specimen.mass, specimen.damping, specimen.stiffness)?;
        let ss = Ss::new(
            full.a().clone(),
            full.b().clone(),
            full.c().rows(0, 3).into_owned(),
            full.d().rows(0, 3).into_owned(),
            Continuous,
        )?;
        Ok(RigPlant { ss, specimen })
    }

    /// State matrix `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        self.ss.a()
    }

    /// Input vector `b` (from `w`).
    pub fn b(&self) -> DVector<f64> {
        self.ss.b().column(0).into_owned()
    }

    /// Rows `x_p`, `ẋ_p`, `ẍ_p` from the state.
    pub fn c(&self) -> &DMatrix<f64> {
        self.ss.c()
    }

    /// Rows `x_p`, `ẋ_p`, `ẍ_p`; columns `w`, `ẇ`, `ẅ`.
    pub fn d(&self) -> &DMatrix<f64> {
        self.ss.d()
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.ss.n_states()
    }

    /// `G_ts(s) = x_p/w` as zero–pole–gain (the delay excluded). The named plants have no finite
    /// zeros: the poles are the eigenvalues of `A`, the gain the leading coefficient of the
    /// numerator (`a`, `a ω_v²`, or `K_q K_p ω_v² (4β_e/V_t) A/(m_a + m_p)`), which is `C Aⁿ⁻¹ B`.
    /// A general linear rig (`model = "linear"`) may have zeros: its relative degree `r` is that
    /// of the first Markov parameter `C Aᵏ B` above round-off (relative to `‖C‖‖A‖ᵏ‖B‖`), and the
    /// numerator of [`Ss::to_tf`] is kept to its degree `n − r`.
    pub fn g_ts(&self) -> Result<Zpk<Continuous>> {
        let n = self.order();
        let a = self.a();
        let r = self.relative_degree();
        if r < n && n > 1 {
            let d = self.d();
            let siso = Ss::new(
                a.clone(),
                self.ss.b().columns(0, 1).into_owned(),
                self.c().rows(0, 1).into_owned(),
                DMatrix::from_element(1, 1, d[(0, 0)]),
                Continuous,
            )?;
            let tf = siso.to_tf()?;
            let c = tf.num().coeffs();
            let keep = (n - r + 1).min(c.len());
            let num = dss_lti::Poly::new(&c[c.len() - keep..]);
            return Ok(dss_lti::Tf::new(num, tf.den().clone(), Continuous)?.to_zpk());
        }
        let poles = if n == 1 {
            vec![Complex64::new(a[(0, 0)], 0.0)]
        } else {
            self.ss.poles()?
        };
        // Markov parameter C A^(n-1) B: the numerator's only coefficient for an all-pole plant.
        let mut v = self.b();
        for _ in 1..n {
            v = a * v;
        }
        let k = (self.c().row(0) * v)[(0, 0)];
        Ok(Zpk::new(vec![], poles, k, Continuous)?)
    }

    /// The relative degree of `x_p/w`: the smallest `k + 1` with `|C Aᵏ B|` above `1e-9
    /// ‖C‖‖A‖ᵏ‖B‖` (`n` when no parameter up to `k = n − 1` is; the direct term counts as 0).
    fn relative_degree(&self) -> usize {
        let n = self.order();
        if self.d()[(0, 0)] != 0.0 {
            return 0;
        }
        let a = self.a();
        let c = self.c().row(0).into_owned();
        let na = a.norm();
        let mut v = self.b();
        let mut bound = c.norm() * v.norm();
        for k in 0..n {
            if (&c * &v)[(0, 0)].abs() > 1e-9 * bound {
                return k + 1;
            }
            v = a * v;
            bound *= na;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dss_rig::{FirstOrderSpec, ServoValveSpec};

    fn paper_specimen() -> LinearSpecimen {
        LinearSpecimen {
            mass: 114.3,
            damping: 354.6,
            stiffness: 158.4e3,
        }
    }

    #[test]
    fn first_order_and_valve_transfer_functions() {
        let p = RigPlant::new(
            &TransferSpec::FirstOrder(FirstOrderSpec {
                a: 75.0,
                servo_valve: None,
            }),
            paper_specimen(),
        )
        .unwrap();
        let g = p.g_ts().unwrap();
        let s = Complex64::new(0.0, 30.0);
        assert!((g.eval(s) - 75.0 / (s + 75.0)).norm() < 1e-14);
        let v = ServoValveSpec {
            frequency: 120.0,
            damping: 0.6,
        };
        let p = RigPlant::new(
            &TransferSpec::FirstOrder(FirstOrderSpec {
                a: 75.0,
                servo_valve: Some(v),
            }),
            paper_specimen(),
        )
        .unwrap();
        let g = p.g_ts().unwrap();
        let w = v.omega();
        for om in [1.0, 40.0, 700.0] {
            let s = Complex64::new(0.0, om);
            let want = 75.0 / (s + 75.0) * w * w / (s * s + 2.0 * 0.6 * w * s + w * w);
            assert!((g.eval(s) - want).norm() < 1e-10 * want.norm(), "{om}");
        }
    }

    #[test]
    fn servo_hydraulic_static_gain_is_the_documented_one() {
        let spec = dss_rig::ServoHydraulicSpec::enokida2016();
        let sp = paper_specimen();
        let p = RigPlant::new(&TransferSpec::ServoHydraulic(spec.clone()), sp).unwrap();
        let g = p.g_ts().unwrap();
        let want = 1.0
            / (1.0 + spec.leakage * sp.stiffness / (spec.piston_area * spec.gain * spec.flow_gain));
        assert!(
            (g.dc_gain() - want).abs() < 1e-9,
            "{} vs {want}",
            g.dc_gain()
        );
        assert_eq!(g.poles().len(), 5);
        assert!(g.poles().iter().all(|p| p.re < 0.0));
    }
}
