//! Servo-hydraulic actuator with control-structure interaction (CSI).
//!
//! The actuator is modelled from its parts rather than identified as a/(s+a), so that its
//! response depends on the specimen it drives — a stiff specimen loads the oil column, a heavy one
//! lowers the oil-column resonance, and the piston velocity feeds back into the flow balance
//! ("natural velocity feedback"). Equations (SI), state z = [x_v, ẋ_v, p_L, x_p, ẋ_p]:
//!
//! ```text
//! inner loop     i    = K_p (w − x_p)                       spool command (fraction of full opening)
//! servo-valve    ẍ_v  = ω_v² (sat(i) − x_v) − 2 ζ_v ω_v ẋ_v
//! valve flow     Q    = K_q x_v − K_ce p_L                  (linearised)
//!                Q    = K_q x_v √(1 − sgn(x_v) p_L/p_s) − K_ce p_L   (orifice; sat(i) clamps |i| ≤ 1)
//! oil column     ṗ_L  = (4 β_e / V_t) (Q − A ẋ_p)
//! piston+plate   (m_a + m_p) ẍ_p = A p_L − (c_a + c_p) ẋ_p − f_k(x_p)
//! load cell      f_p  = A p_L − m_a ẍ_p − c_a ẋ_p = m_p ẍ_p + c_p ẋ_p + f_k(x_p)
//! ```
//!
//! w is the interpolated delayed command; m_a, c_a the piston-side moving mass and seal friction
//! (not seen by the load cell). With the linearised flow and a linear specimen the model is linear
//! and integrated exactly (matrix exponentials per sub-step); with the orifice law or a hysteretic
//! specimen it is integrated with the classical fourth-order Runge–Kutta method on each piece,
//! the hysteresis being evaluated as trial states inside the stages and committed once per piece.
//!
//! With the linearised flow and a linear specimen k, the static gain is
//! x_p/w = 1 / (1 + K_ce k / (A K_p K_q)): a stiffer specimen needs a load pressure, the load
//! pressure leaks, and the inner loop holds a steady error. The hydraulic stiffness of the oil
//! column (piston centred) is k_h = 4 β_e A² / V_t.
//!
//! # Reference
//! S. J. Dyke, B. F. Spencer Jr., P. Quast, M. K. Sain (1995), "Role of control-structure
//! interaction in protective system design", J. Eng. Mech. 121(2), 322–338; C. E. Silva,
//! D. Gomez, A. Maghareh, S. J. Dyke, B. F. Spencer Jr. (2020), "Benchmark control problem for
//! real-time hybrid simulation", Mech. Syst. Signal Process. 135, 106381; H. E. Merritt (1967),
//! *Hydraulic Control Systems*, Wiley (valve flow and oil-column equations).

use crate::command::Jet;
use crate::linear_plant::{Kinematics, LinearModel, OUTPUTS, pin};
use crate::servo_valve::ServoValve;
use crate::specimen::Specimen;
use crate::{FlowModel, RigError, ServoHydraulicSpec};
use nalgebra::{DMatrix, DVector, SVector};

/// Parameters of the servo-hydraulic model, in the symbols of the module documentation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Params {
    k_p: f64,
    valve: ServoValve,
    k_q: f64,
    k_ce: f64,
    area: f64,
    /// 4 β_e / V_t (Pa/m³).
    c_h: f64,
    m_t: f64,
    c_t: f64,
    p_s: f64,
    orifice: bool,
}

impl Params {
    pub fn new(spec: &ServoHydraulicSpec, specimen_mass: f64, specimen_damping: f64) -> Self {
        Params {
            k_p: spec.gain,
            valve: ServoValve::from(&spec.valve),
            k_q: spec.flow_gain,
            k_ce: spec.leakage,
            area: spec.piston_area,
            c_h: 4.0 * spec.bulk_modulus / spec.oil_volume,
            m_t: spec.piston_mass + specimen_mass,
            c_t: spec.piston_damping + specimen_damping,
            p_s: spec.supply_pressure,
            orifice: spec.flow == FlowModel::Orifice,
        }
    }

    /// Whether the spool position `valve` or the spool command K_p (w − x) is at or beyond full
    /// opening.
    #[inline]
    pub fn valve_saturated(&self, valve: f64, w: f64, x: f64) -> bool {
        valve.abs() >= 1.0 || (self.k_p * (w - x)).abs() > 1.0
    }
}

/// The linear model (linearised flow, linear specimen of stiffness `k`), states
/// [x_v, ẋ_v, p_L, x_p, ẋ_p].
pub(crate) fn linear_model(p: &Params, k: f64) -> Result<LinearModel, RigError> {
    let w = p.valve.omega;
    let w2 = w * w;
    let dw = 2.0 * p.valve.damping * w;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(5, 5, &[
        0.0, 1.0, 0.0, 0.0, 0.0,
        -w2, -dw, 0.0, -w2 * p.k_p, 0.0,
        p.c_h * p.k_q, 0.0, -p.c_h * p.k_ce, 0.0, -p.c_h * p.area,
        0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, p.area / p.m_t, -k / p.m_t, -p.c_t / p.m_t,
    ]);
    let b = DVector::from_column_slice(&[0.0, w2 * p.k_p, 0.0, 0.0, 0.0]);
    let mut c = DMatrix::zeros(OUTPUTS, 5);
    c[(0, 3)] = 1.0;
    c[(1, 4)] = 1.0;
    for j in 0..5 {
        c[(2, j)] = a[(4, j)];
    }
    c[(3, 2)] = p.area;
    c[(4, 0)] = 1.0;
    let d = DMatrix::zeros(OUTPUTS, 3);
    LinearModel::new("rig.transfer", a, &b, c, d, (3, Some(4), true))
}

/// The servo-hydraulic model integrated with RK4 (orifice law and/or hysteretic specimen).
#[derive(Clone, Debug)]
pub(crate) struct NonlinearCsi {
    p: Params,
    z: SVector<f64, 5>,
}

impl NonlinearCsi {
    pub fn new(p: Params) -> Self {
        NonlinearCsi {
            p,
            z: SVector::zeros(),
        }
    }

    pub fn reset(&mut self) {
        self.z = SVector::zeros();
    }

    #[inline]
    fn derivative(&self, z: &SVector<f64, 5>, w: f64, f_k: f64) -> SVector<f64, 5> {
        let p = &self.p;
        let (xv, xvd, pl, x, v) = (z[0], z[1], z[2], z[3], z[4]);
        let mut i = p.k_p * (w - x);
        let q = if p.orifice {
            i = i.clamp(-1.0, 1.0);
            let drop = (1.0 - xv.signum() * pl / p.p_s).max(0.0);
            p.k_q * xv * drop.sqrt() - p.k_ce * pl
        } else {
            p.k_q * xv - p.k_ce * pl
        };
        let w2 = p.valve.omega * p.valve.omega;
        SVector::<f64, 5>::new(
            xvd,
            w2 * (i - xv) - 2.0 * p.valve.damping * p.valve.omega * xvd,
            p.c_h * (q - p.area * v),
            v,
            (p.area * pl - p.c_t * v - f_k) / p.m_t,
        )
    }

    /// One RK4 step over a piece of length `len` whose input starts with `jet`; the specimen's
    /// restoring force is evaluated as trial states (not committed).
    #[inline]
    pub fn advance(&mut self, len: f64, jet: &Jet, specimen: &mut Specimen) {
        if len <= 0.0 {
            return;
        }
        let w_at = |s: f64| jet[0] + jet[1] * s + 0.5 * jet[2] * s * s;
        let h = len;
        let z = self.z;
        let k1 = self.derivative(&z, w_at(0.0), specimen.trial(z[3]));
        let z2 = z + k1 * (0.5 * h);
        let k2 = self.derivative(&z2, w_at(0.5 * h), specimen.trial(z2[3]));
        let z3 = z + k2 * (0.5 * h);
        let k3 = self.derivative(&z3, w_at(0.5 * h), specimen.trial(z3[3]));
        let z4 = z + k3 * h;
        let k4 = self.derivative(&z4, w_at(h), specimen.trial(z4[3]));
        self.z = z + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }

    /// Holds the piston at the end stops; returns whether it is held there.
    #[inline]
    pub fn clamp(&mut self, stroke: f64) -> bool {
        let x = self.z[3];
        if x.abs() < stroke {
            return false;
        }
        self.z[3] = stroke.copysign(x);
        if self.z[4] * x > 0.0 {
            self.z[4] = 0.0;
        }
        true
    }

    /// Outputs at the end of a piece; `f_k` is the committed restoring force there.
    #[inline]
    pub fn outputs(&self, jet: &Jet, f_k: f64, pinned: bool) -> Kinematics {
        let d = self.derivative(&self.z, jet[0], f_k);
        let mut k = Kinematics {
            x: self.z[3],
            v: self.z[4],
            a: d[4],
            f_actuator: self.p.area * self.z[2],
            valve: self.z[0],
            w: jet[0],
            pinned,
        };
        if pinned {
            pin(&mut k);
        }
        k
    }

    /// Piston displacement x_p (m).
    #[inline]
    pub fn position(&self) -> f64 {
        self.z[3]
    }

    pub fn params(&self) -> &Params {
        &self.p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::CommandPath;
    use crate::linear_plant::LinearPlant;
    use crate::{Interpolation, RigSpec, SpecimenSpec};

    /// RK4 on the linear equations agrees with the exact discretisation.
    #[test]
    fn rk4_matches_exact_discretisation_on_the_linear_model() {
        let spec = ServoHydraulicSpec::enokida2016();
        let sp = SpecimenSpec::enokida2016();
        let mut specimen = Specimen::new(&sp).unwrap();
        let p = Params::new(&spec, sp.mass, sp.damping);
        let model = linear_model(&p, 158.4e3).unwrap();
        let mut cmd = CommandPath::new(Interpolation::Quadratic, 1e-3, 10, 4.37e-3);
        let lengths = cmd.lengths();
        let mut exact = LinearPlant::<5>::new(&model, &cmd, sp.mass, sp.damping);
        let mut rk4 = NonlinearCsi::new(p);
        cmd.reset(0.0);
        let mut max_x: f64 = 0.0;
        let mut max_err: f64 = 0.0;
        for k in 0..800 {
            let u = 0.01 * ((k as f64) * 0.02).sin() + if k > 300 { 0.004 } else { 0.0 };
            cmd.push(u);
            for (idx, piece) in cmd.pieces().iter().enumerate() {
                let taps = cmd.taps(piece.lag);
                let j0 = cmd.jet(piece.lag, piece.theta0);
                exact.advance(idx, &taps);
                rk4.advance(lengths[piece.length as usize], &j0, &mut specimen);
                specimen.commit(rk4.position());
            }
            let xe = exact.x();
            let xr = rk4.position();
            max_x = max_x.max(xe.abs());
            max_err = max_err.max((xe - xr).abs());
        }
        let _ = RigSpec::enokida2016();
        assert!(max_x > 5e-3);
        assert!(max_err < 1e-8 * max_x, "max error {max_err} of {max_x}");
    }
}
