//! The first-order transfer system x_p = a/(s+a) · w, optionally in cascade with a second-order
//! servo-valve stage.
//!
//! The paper identifies the inner-loop-controlled actuator as a/(s+a) with a = 75 1/s behind a
//! pure delay of 6 ms. Here a/(s+a) acts on the interpolated delayed command w (see
//! [`crate::command`]); the plate follows it kinematically (an ideal displacement source: the
//! specimen does not act back on the motion, its force is only measured). With w a C¹ quadratic
//! spline the plate acceleration ẍ_p = a(ẇ − ẋ_p) is continuous.
//!
//! States: [x_p] alone, or [y, x_p, ẋ_p] with the servo-valve stage
//! ω_v²/(s² + 2ζ_v ω_v s + ω_v²) acting on y = a/(s+a)·w.
//!
//! # Reference
//! R. Enokida, D. Stoten, K. Kajiwara (2016), "Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems", J. Phys.: Conf. Ser. 744, 012039
//! (the identified first-order model and delay).

use crate::RigError;
use crate::linear_plant::{LinearModel, OUTPUTS};
use crate::servo_valve::ServoValve;
use nalgebra::{DMatrix, DVector};

/// The continuous model of a/(s+a) (and the optional servo-valve stage) from w to x_p.
pub(crate) fn model(a: f64, valve: Option<ServoValve>) -> Result<LinearModel, RigError> {
    match valve {
        None => {
            // ẋ = a(w − x); v = a(w − x); ẍ = a(ẇ − v) = a ẇ − a² w + a² x.
            let am = DMatrix::from_element(1, 1, -a);
            let bm = DVector::from_element(1, a);
            let mut c = DMatrix::zeros(OUTPUTS, 1);
            let mut d = DMatrix::zeros(OUTPUTS, 3);
            c[(0, 0)] = 1.0;
            c[(1, 0)] = -a;
            d[(1, 0)] = a;
            c[(2, 0)] = a * a;
            d[(2, 0)] = -a * a;
            d[(2, 1)] = a;
            LinearModel::new("rig.transfer.a", am, &bm, c, d, (0, None, false))
        }
        Some(sv) => {
            let (w2, dw) = (sv.omega * sv.omega, 2.0 * sv.damping * sv.omega);
            // z = [y, x, v]: ẏ = a(w − y); ẋ = v; v̇ = ω²(y − x) − 2ζω v.
            let am = DMatrix::from_row_slice(3, 3, &[-a, 0.0, 0.0, 0.0, 0.0, 1.0, w2, -w2, -dw]);
            let bm = DVector::from_column_slice(&[a, 0.0, 0.0]);
            let mut c = DMatrix::zeros(OUTPUTS, 3);
            c[(0, 1)] = 1.0;
            c[(1, 2)] = 1.0;
            c[(2, 0)] = w2;
            c[(2, 1)] = -w2;
            c[(2, 2)] = -dw;
            let d = DMatrix::zeros(OUTPUTS, 3);
            LinearModel::new(
                "rig.transfer.servo_valve",
                am,
                &bm,
                c,
                d,
                (1, Some(2), false),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    #[test]
    fn frequency_response_is_first_order() {
        let m = model(75.0, None).unwrap();
        for f in [0.0, 1.0, 10.0, 50.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let h = m.frequency_response(w);
            let want = Complex64::new(75.0, 0.0) / Complex64::new(75.0, w);
            assert!((h - want).norm() < 1e-12, "{f}: {h} vs {want}");
        }
    }

    #[test]
    fn cascade_frequency_response() {
        let sv = ServoValve::new(100.0, 0.6);
        let m = model(75.0, Some(sv)).unwrap();
        for f in [0.5, 5.0, 40.0, 150.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let s = Complex64::new(0.0, w);
            let want = 75.0 / (s + 75.0) * sv.omega * sv.omega
                / (s * s + 2.0 * 0.6 * sv.omega * s + sv.omega * sv.omega);
            assert!((m.frequency_response(w) - want).norm() < 1e-12);
        }
    }
}
