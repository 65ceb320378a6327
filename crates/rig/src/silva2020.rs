//! The RTHS benchmark's servo-hydraulic transfer system with control–structure interaction
//! (`model = "silva2020"`).
//!
//! Silva et al. (2020) describe their identified actuator by blocks (`s` the Laplace variable):
//!
//! ```text
//! servo-valve   G_s(s)   = a1β0 / (s² + β1 s + β2)
//! actuator      G_a(s)   = 1 / (s + a3)
//! specimen      G_e(s)   = 1 / (m_e s² + c_e s + k_e)          (force → displacement)
//! CSI           G_csi(s) = a2 · s                              (velocity feedback)
//! G_0    = G_a G_e / (1 + G_a G_e G_csi)
//! G_plant = gain · G_s G_0 / (1 + G_s G_0)                    (command → displacement)
//! ```
//!
//! Realised here from its parts, so that the specimen (the rig's `[specimen]` table: m_e, c_e,
//! k_e) acts back on the motion, with the state z = [q, q̇, F, x_p, ẋ_p]:
//!
//! ```text
//! inner loop + servo-valve  q̈  = a1β0 (gain·w − x_p) − β1 q̇ − β2 q
//! actuator with CSI         Ḟ  = q − a3 F − a2 ẋ_p
//! specimen                  m_e ẍ_p = F − c_e ẋ_p − k_e x_p
//! ```
//!
//! `F` is the force the actuator applies to the specimen, which is what the load cell measures
//! (f_p = m_e ẍ_p + c_e ẋ_p + k_e x_p = F). The benchmark's `gain` multiplies the closed inner
//! loop's output; it is applied here to the command instead, which gives the same transfer
//! function from command to displacement and keeps the measured force the force of the measured
//! motion. The transfer function from w to x_p is fifth order with no finite zero,
//! `gain·a1β0 / (m_e s⁵ + …)`; the test `silva2020_matches_the_benchmark_closed_form` checks it
//! against python-control's `feedback` of the blocks above (`scripts/rths_benchmark_fixtures.py`).
//!
//! Only a linear specimen is supported (the spring is part of the linear model).
//!
//! # Reference
//! C. E. Silva, D. Gomez, A. Maghareh, S. J. Dyke, B. F. Spencer Jr. (2020), "Benchmark control
//! problem for real-time hybrid simulation", Mech. Syst. Signal Process. 135, 106381; the blocks
//! and nominal values as in the benchmark's `F1_input_file.m`.

use crate::linear_plant::{LinearModel, OUTPUTS};
use serde::{Deserialize, Serialize};

/// The benchmark's servo-hydraulic transfer system (`model = "silva2020"`); the defaults are the
/// benchmark's nominal values.
///
/// ```toml
/// [transfer]
/// model = "silva2020"
/// gain = 1.0261
/// a1_beta0 = 2.1283e13
/// a2 = 4.2297e6
/// a3 = 3.3
/// beta1 = 425.0
/// beta2 = 9.9976e4
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Silva2020Spec {
    /// Static gain of the plant (applied to the command).
    #[serde(default = "Silva2020Spec::nominal_gain")]
    pub gain: f64,
    /// Servo-valve numerator a1β0.
    #[serde(default = "Silva2020Spec::nominal_a1_beta0")]
    pub a1_beta0: f64,
    /// Control–structure interaction coefficient a2 (velocity feedback).
    #[serde(default = "Silva2020Spec::nominal_a2")]
    pub a2: f64,
    /// Actuator pole a3 (1/s).
    #[serde(default = "Silva2020Spec::nominal_a3")]
    pub a3: f64,
    /// Servo-valve denominator β1 (1/s).
    #[serde(default = "Silva2020Spec::nominal_beta1")]
    pub beta1: f64,
    /// Servo-valve denominator β2 (1/s²).
    #[serde(default = "Silva2020Spec::nominal_beta2")]
    pub beta2: f64,
}

impl Default for Silva2020Spec {
    fn default() -> Self {
        Silva2020Spec::nominal()
    }
}

impl Silva2020Spec {
    fn nominal_gain() -> f64 {
        1.0261
    }
    fn nominal_a1_beta0() -> f64 {
        2.1283e13
    }
    fn nominal_a2() -> f64 {
        4.2297e6
    }
    fn nominal_a3() -> f64 {
        3.3
    }
    fn nominal_beta1() -> f64 {
        425.0
    }
    fn nominal_beta2() -> f64 {
        9.9976e4
    }

    /// The benchmark's nominal values (`gain` 1.0261, `a1β0` 2.1283e13, `a2` 4.2297e6, `a3` 3.3,
    /// `β1` 425, `β2` 9.9976e4).
    pub fn nominal() -> Self {
        Silva2020Spec {
            gain: Self::nominal_gain(),
            a1_beta0: Self::nominal_a1_beta0(),
            a2: Self::nominal_a2(),
            a3: Self::nominal_a3(),
            beta1: Self::nominal_beta1(),
            beta2: Self::nominal_beta2(),
        }
    }

    pub(crate) fn validate(&self, prefix: &str) -> Result<(), crate::RigError> {
        dss_check::positive(&format!("{prefix}.gain"), self.gain)?;
        dss_check::positive(&format!("{prefix}.a1_beta0"), self.a1_beta0)?;
        dss_check::non_negative(&format!("{prefix}.a2"), self.a2)?;
        // a3 and β1 may be drawn below zero by a perturbed trial (σ = 1.3 about 3.3): the inner
        // loop can still be stable; the analyses say whether it is.
        dss_check::finite(&format!("{prefix}.a3"), self.a3)?;
        dss_check::finite(&format!("{prefix}.beta1"), self.beta1)?;
        dss_check::positive(&format!("{prefix}.beta2"), self.beta2)?;
        Ok(())
    }
}

/// The linear model with the specimen m_e, c_e, k_e; states [q, q̇, F, x_p, ẋ_p].
pub(crate) fn model(
    p: &Silva2020Spec,
    m_e: f64,
    c_e: f64,
    k_e: f64,
) -> Result<LinearModel, crate::RigError> {
    use nalgebra::{DMatrix, DVector};
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(5, 5, &[
        0.0, 1.0, 0.0, 0.0, 0.0,
        -p.beta2, -p.beta1, 0.0, -p.a1_beta0, 0.0,
        1.0, 0.0, -p.a3, 0.0, -p.a2,
        0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 1.0 / m_e, -k_e / m_e, -c_e / m_e,
    ]);
    let b = DVector::from_column_slice(&[0.0, p.a1_beta0 * p.gain, 0.0, 0.0, 0.0]);
    let mut c = DMatrix::zeros(OUTPUTS, 5);
    c[(0, 3)] = 1.0;
    c[(1, 4)] = 1.0;
    for j in 0..5 {
        c[(2, j)] = a[(4, j)];
    }
    c[(3, 2)] = 1.0;
    c[(4, 0)] = 1.0;
    let d = DMatrix::zeros(OUTPUTS, 3);
    // The actuator force is the load-cell force (no piston mass): no load pressure.
    LinearModel::new("rig.transfer", a, &b, c, d, (3, Some(4), false))
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The realisation equals the block algebra of the module documentation, evaluated directly.
    #[test]
    fn realisation_equals_the_block_algebra() {
        let p = Silva2020Spec::nominal();
        let (m, k) = (29.13_f64, 1190e3_f64);
        let c = 2.0 * 0.0097 * (k * m).sqrt();
        let lm = model(&p, m, c, k).unwrap();
        for f in [0.1, 1.0, 5.0, 20.0, 60.0, 200.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let s = Complex64::new(0.0, w);
            let ge = 1.0 / (m * s * s + c * s + k);
            let ga = 1.0 / (s + p.a3);
            let gs = p.a1_beta0 / (s * s + p.beta1 * s + p.beta2);
            let g0 = ga * ge / (1.0 + ga * ge * p.a2 * s);
            let want = p.gain * gs * g0 / (1.0 + gs * g0);
            let got = lm.frequency_response(w);
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{f} Hz: {got} vs {want}"
            );
        }
    }
}
