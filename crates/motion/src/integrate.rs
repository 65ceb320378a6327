//! Trapezoidal integration and polynomial baseline correction.
//!
//! Ground velocity and displacement follow from the acceleration by the trapezoidal rule from
//! rest: v_0 = 0, v_{k+1} = v_k + Δt (a_k + a_{k+1})/2 (and the same again for d). Small offsets
//! in a recorded (or synthesised) acceleration, from the instrument, digitisation or the
//! windowing of a stochastic process, integrate into a velocity that drifts and does not return
//! to zero at the end.
//!
//! [`Baseline::Polynomial`] removes such drift the usual way (Boore 2001; the "least-squares
//! polynomial fitted to the velocity" variant): the velocity v(t) obtained from the uncorrected
//! acceleration is fitted, in the least-squares sense over all samples, by
//! v̂(t) = Σ_{j=1}^{p} c_j (t/T)^j (no constant term, since the motion starts from rest; T is the
//! duration), **constrained** so that v̂(T) = v(T), and the acceleration is corrected by the
//! derivative of the fit, a_c(t) = a(t) − dv̂/dt. The corrected velocity therefore ends at zero
//! (up to the O(Δt²) difference between the trapezoidal integral of dv̂/dt and v̂ itself).
//! With p = 1 this is the classical removal of a constant acceleration offset.
//!
//! [`Baseline::DisplacementPolynomial`] does the same one integration further: the displacement
//! is fitted by d̂(t) = Σ_{j=2}^{p} c_j (t/T)^j (no constant or linear term: the motion starts at
//! rest at the origin), constrained to the final displacement and the final velocity, and the
//! acceleration is corrected by d²d̂/dt². The corrected motion ends at rest at its starting
//! position, which is what an actuator reproducing the ground displacement needs.
//!
//! # Reference
//! Boore DM (2001), *Effect of baseline corrections on displacements and response spectra for
//! several recordings of the 1999 Chi-Chi, Taiwan, earthquake*, Bull. Seismol. Soc. Am. 91(5),
//! 1199–1211.

use crate::error::{MotionError, Result};

/// Largest polynomial order accepted by [`Baseline::Polynomial`] (monomials on [0, 1] become
/// ill-conditioned beyond that, and higher orders start removing real long-period content).
pub const MAX_BASELINE_ORDER: usize = 6;

/// How to correct the baseline of an acceleration before integrating it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Baseline {
    /// Integrate the acceleration as it is.
    #[default]
    None,
    /// Subtract the derivative of a least-squares polynomial of this order (1 ..= 6) fitted to
    /// the velocity, constrained to the velocity's final value (so the corrected velocity ends
    /// at zero). See the module documentation.
    Polynomial {
        /// Polynomial order p (1 ..= [`MAX_BASELINE_ORDER`]).
        order: usize,
    },
    /// Subtract the second derivative of a least-squares polynomial Σ_{j=2}^{p} c_j (t/T)^j of
    /// order p (3 ..= 6) fitted to the **displacement**, constrained to the displacement's and
    /// the velocity's final values, so that the corrected motion ends at rest *and* back at its
    /// starting position (no residual displacement).
    DisplacementPolynomial {
        /// Polynomial order p (3 ..= [`MAX_BASELINE_ORDER`]).
        order: usize,
    },
}

/// The correction in words (`none`, `velocity polynomial of order 2`, `displacement polynomial of
/// order 4`): the source text of a corrected record.
impl std::fmt::Display for Baseline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Baseline::None => f.write_str("none"),
            Baseline::Polynomial { order } => write!(f, "velocity polynomial of order {order}"),
            Baseline::DisplacementPolynomial { order } => {
                write!(f, "displacement polynomial of order {order}")
            }
        }
    }
}

impl Baseline {
    /// Checks the polynomial order.
    pub fn validate(self) -> Result<()> {
        let (order, lo) = match self {
            Baseline::None => return Ok(()),
            Baseline::Polynomial { order } => (order, 1),
            Baseline::DisplacementPolynomial { order } => (order, 3),
        };
        if order < lo || order > MAX_BASELINE_ORDER {
            return Err(MotionError::InvalidArgument {
                what: "baseline polynomial order",
                value: order as f64,
                expected: if lo == 1 {
                    "an integer from 1 to 6 (velocity fit)"
                } else {
                    "an integer from 3 to 6 (displacement fit)"
                },
            });
        }
        Ok(())
    }
}

/// Trapezoidal integral ∫ y dt of uniformly sampled values.
pub fn trapezoid(y: &[f64], dt: f64) -> f64 {
    if y.len() < 2 {
        return 0.0;
    }
    let inner: f64 = y[1..y.len() - 1].iter().sum();
    dt * (inner + 0.5 * (y[0] + y[y.len() - 1]))
}

/// Running trapezoidal integral from zero: `out[0] = 0`, `out[k+1] = out[k] + dt (y[k] + y[k+1])/2`.
pub fn cumulative_trapezoid(y: &[f64], dt: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(y.len());
    let mut acc = 0.0;
    if !y.is_empty() {
        out.push(0.0);
    }
    for w in y.windows(2) {
        acc += 0.5 * dt * (w[0] + w[1]);
        out.push(acc);
    }
    out
}

/// Returns the acceleration after the baseline correction `baseline`.
pub fn correct(acc: &[f64], dt: f64, baseline: Baseline) -> Result<Vec<f64>> {
    match baseline {
        Baseline::None => Ok(acc.to_vec()),
        Baseline::Polynomial { order } => polynomial(acc, dt, order),
        Baseline::DisplacementPolynomial { order } => displacement_polynomial(acc, dt, order),
    }
}

fn polynomial(acc: &[f64], dt: f64, order: usize) -> Result<Vec<f64>> {
    fit_and_subtract(acc, dt, order, 1)
}

fn displacement_polynomial(acc: &[f64], dt: f64, order: usize) -> Result<Vec<f64>> {
    fit_and_subtract(acc, dt, order, 2)
}

/// Least-squares fit of the `m`-fold integral of `acc` (m = 1: velocity, m = 2: displacement)
/// by Σ_{j=m}^{order} c_j τ^j, τ = t/T, constrained to match the integral's final value (and,
/// for m = 2, the velocity's final value); returns `acc` minus the m-th time derivative of the
/// fit.
fn fit_and_subtract(acc: &[f64], dt: f64, order: usize, m: usize) -> Result<Vec<f64>> {
    if m == 1 {
        Baseline::Polynomial { order }.validate()?;
    } else {
        Baseline::DisplacementPolynomial { order }.validate()?;
    }
    let n = acc.len();
    if n < order + 2 {
        return Err(MotionError::InvalidArgument {
            what: "number of samples for the baseline fit",
            value: n as f64,
            expected: "at least the polynomial order + 2",
        });
    }
    let v = cumulative_trapezoid(acc, dt);
    let target = if m == 1 {
        v.clone()
    } else {
        cumulative_trapezoid(&v, dt)
    };
    let duration = (n - 1) as f64 * dt;
    // Unknowns c_m..c_order, then one Lagrange multiplier per constraint.
    let p = order + 1 - m;
    let nc = m;
    let size = p + nc;
    let mut a = vec![0.0; size * size];
    let mut b = vec![0.0; size];
    let mut pow = vec![0.0; p];
    for (k, &yk) in target.iter().enumerate() {
        let tau = k as f64 / (n - 1) as f64;
        // τ^m: τ, or τ·τ, which is what `powi` computes for 2 (without its call).
        let mut t = if m == 1 { tau } else { tau * tau };
        for pw in pow.iter_mut() {
            *pw = t;
            t *= tau;
        }
        // The normal matrix is symmetric: its upper triangle, mirrored below.
        for i in 0..p {
            b[i] += pow[i] * yk;
            for j in i..p {
                a[i * size + j] += pow[i] * pow[j];
            }
        }
    }
    for i in 0..p {
        for j in 0..i {
            a[i * size + j] = a[j * size + i];
        }
    }
    // Constraint 1: fit(τ = 1) = target(T): Σ c_j = target_end.
    for i in 0..p {
        a[i * size + p] = 1.0;
        a[p * size + i] = 1.0;
    }
    b[p] = target[n - 1];
    if m == 2 {
        // Constraint 2: d fit/dt at T = v(T): Σ j c_j / T = v_end.
        for i in 0..p {
            let j = (i + m) as f64;
            a[i * size + p + 1] = j;
            a[(p + 1) * size + i] = j;
        }
        b[p + 1] = v[n - 1] * duration;
    }
    let c = solve_dense(&mut a, &mut b, size).ok_or(MotionError::InvalidArgument {
        what: "baseline polynomial order",
        value: order as f64,
        expected: "an order small enough for the number of samples",
    })?;
    // m-th derivative in t of Σ c_j τ^j: Σ j!/(j−m)! c_j τ^{j−m} / T^m.
    let scale = duration.powi(m as i32);
    Ok(acc
        .iter()
        .enumerate()
        .map(|(k, &ak)| {
            let tau = k as f64 / (n - 1) as f64;
            let mut d = 0.0;
            let mut t = 1.0;
            for (i, ci) in c[..p].iter().enumerate() {
                let j = i + m;
                let falling = if m == 1 { j } else { j * (j - 1) } as f64;
                d += falling * ci * t;
                t *= tau;
            }
            ak - d / scale
        })
        .collect())
}

/// Solves the dense `m`×`m` system `a x = b` (row-major) by Gaussian elimination with partial
/// pivoting; `None` if it is singular.
pub(crate) fn solve_dense(a: &mut [f64], b: &mut [f64], m: usize) -> Option<Vec<f64>> {
    let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for col in 0..m {
        let piv =
            (col..m).max_by(|&i, &j| a[i * m + col].abs().total_cmp(&a[j * m + col].abs()))?;
        let pivot = a[piv * m + col].abs();
        if pivot.is_nan() || pivot <= 1e-14 * scale {
            return None;
        }
        if piv != col {
            for j in 0..m {
                a.swap(piv * m + j, col * m + j);
            }
            b.swap(piv, col);
        }
        for i in col + 1..m {
            let f = a[i * m + col] / a[col * m + col];
            if f != 0.0 {
                for j in col..m {
                    a[i * m + j] -= f * a[col * m + j];
                }
                b[i] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; m];
    for i in (0..m).rev() {
        let mut s = b[i];
        for j in i + 1..m {
            s -= a[i * m + j] * x[j];
        }
        x[i] = s / a[i * m + i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn trapezoid_of_polynomials() {
        // The trapezoidal rule is exact for straight lines.
        let dt = 0.1;
        let y: Vec<f64> = (0..=10).map(|k| 2.0 + 3.0 * k as f64 * dt).collect();
        assert_relative_eq!(trapezoid(&y, dt), 2.0 + 1.5, epsilon = 1e-12);
        let c = cumulative_trapezoid(&y, dt);
        assert_eq!(c.len(), y.len());
        assert_eq!(c[0], 0.0);
        assert_relative_eq!(c[10], 3.5, epsilon = 1e-12);
        assert!(cumulative_trapezoid(&[], dt).is_empty());
        assert_eq!(trapezoid(&[1.0], dt), 0.0);
    }

    #[test]
    fn constant_offset_removed_by_order_one() {
        // A sine over whole periods plus an offset: order 1 removes exactly the offset.
        let dt = 0.001;
        let n = 4001;
        let w = 2.0 * std::f64::consts::PI;
        let acc: Vec<f64> = (0..n).map(|k| (w * k as f64 * dt).sin() + 0.05).collect();
        let c = correct(&acc, dt, Baseline::Polynomial { order: 1 }).unwrap();
        let v = cumulative_trapezoid(&c, dt);
        assert!(v[n - 1].abs() < 1e-12, "{}", v[n - 1]);
        for k in 0..n {
            assert_relative_eq!(c[k], acc[k] - 0.05, epsilon = 1e-6);
        }
    }

    #[test]
    fn quadratic_drift_removed() {
        // A pure drift v = 0.2 t + 0.1 t² (a = 0.2 + 0.2 t) is removed entirely by order 2.
        let dt = 0.002;
        let n = 5001;
        let tt = (n - 1) as f64 * dt;
        let acc: Vec<f64> = (0..n).map(|k| 0.2 + 0.2 * (k as f64 * dt)).collect();
        let c = correct(&acc, dt, Baseline::Polynomial { order: 2 }).unwrap();
        let v = cumulative_trapezoid(&c, dt);
        let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(vmax < 1e-9 * tt, "{vmax}");
        assert!(correct(&acc, dt, Baseline::Polynomial { order: 0 }).is_err());
        assert!(correct(&acc, dt, Baseline::Polynomial { order: 7 }).is_err());
    }

    #[test]
    fn displacement_fit_brings_motion_back_to_rest_at_the_origin() {
        // A sine with an offset and a linear acceleration drift.
        let dt = 0.005;
        let n = 4001;
        let acc: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                (2.3 * t).sin() + 0.02 + 0.003 * t
            })
            .collect();
        for order in 3..=6 {
            let c = correct(&acc, dt, Baseline::DisplacementPolynomial { order }).unwrap();
            let v = cumulative_trapezoid(&c, dt);
            let d = cumulative_trapezoid(&v, dt);
            let dmax = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(v[n - 1].abs() < 1e-5, "order {order}: v_end {}", v[n - 1]);
            assert!(
                d[n - 1].abs() < 1e-4 * dmax,
                "order {order}: d_end {}",
                d[n - 1]
            );
        }
        // A pure quadratic displacement drift (constant acceleration) is removed entirely.
        let a0 = vec![0.01; n];
        let c = correct(&a0, dt, Baseline::DisplacementPolynomial { order: 3 }).unwrap();
        assert!(c.iter().all(|x| x.abs() < 1e-12), "{:?}", &c[..3]);
        assert!(correct(&acc, dt, Baseline::DisplacementPolynomial { order: 2 }).is_err());
    }

    #[test]
    fn dense_solver() {
        let mut a = vec![2.0, 1.0, 1.0, 3.0];
        let mut b = vec![3.0, 5.0];
        let x = solve_dense(&mut a, &mut b, 2).unwrap();
        assert_relative_eq!(x[0], 0.8, epsilon = 1e-14);
        assert_relative_eq!(x[1], 1.4, epsilon = 1e-14);
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        let mut b = vec![1.0, 2.0];
        assert!(solve_dense(&mut s, &mut b, 2).is_none());
    }
}
