//! Transfer functions as a ratio of polynomials, `Tf<T> = num(x)/den(x)`.

use std::fmt;

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::balance::balance_state_space;
use crate::ops::impl_system_ops;
use crate::{Continuous, Discrete, LtiError, Method, Poly, Ss, Timebase, Zpk};

/// A SISO transfer function `num(x)/den(x)` in `x = s` ([`Continuous`]) or `x = z`
/// ([`Discrete`]), coefficients in descending powers.
///
/// Polynomial arithmetic is exact where floating point allows: a factor `s²` of a denominator
/// stays an exact `s²` (exact zero coefficients survive products and sums), and
/// [`Tf::cancel_origin`] removes common exact factors `x^k`. No automatic cancellation is done
/// otherwise (use [`Tf::minreal`]); sums with identical denominators keep the denominator.
///
/// For high-order systems with poles clustered near `s = 0` (or `z = 1`) prefer [`Zpk`], which
/// keeps roots instead of expanded coefficients.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Tf<T: Timebase = Continuous> {
    num: Poly,
    den: Poly,
    tb: T,
}

impl<T: Timebase> Tf<T> {
    /// `num/den` with timebase `tb`. Leading zeros are trimmed. Errors: zero denominator,
    /// non-finite coefficients, invalid sample time.
    pub fn new(num: Poly, den: Poly, tb: T) -> Result<Self, LtiError> {
        tb.validate()?;
        for c in num.coeffs() {
            LtiError::check_finite("Tf::new: numerator coefficient", *c)?;
        }
        for c in den.coeffs() {
            LtiError::check_finite("Tf::new: denominator coefficient", *c)?;
        }
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator {
                what: "Tf::new".into(),
            });
        }
        Ok(Self::new_unchecked(num, den, tb))
    }

    /// Builds without validation (internal: inputs known finite with nonzero denominator).
    pub(crate) fn new_unchecked(num: Poly, den: Poly, tb: T) -> Self {
        Tf {
            num: num.trim(),
            den: den.trim(),
            tb,
        }
    }

    /// The constant transfer function `k`.
    pub fn gain(k: f64, tb: T) -> Result<Self, LtiError> {
        Self::new(Poly::constant(k), Poly::one(), tb)
    }

    /// The numerator polynomial.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// The denominator polynomial.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// The timebase.
    pub fn timebase(&self) -> T {
        self.tb
    }

    /// Value at a complex point `x` (`s` or `z`). At a pole the result is not finite.
    pub fn eval(&self, x: Complex64) -> Complex64 {
        self.num.eval(x) / self.den.eval(x)
    }

    /// Frequency response at angular frequencies `w` (rad/s): `x = jω` in continuous time,
    /// `x = e^{jωT}` in discrete time.
    pub fn freq_response(&self, w: &[f64]) -> Vec<Complex64> {
        w.iter()
            .map(|&wi| self.eval(self.tb.frequency_point(wi)))
            .collect()
    }

    /// Poles: roots of the denominator (see [`Poly::roots`]).
    pub fn poles(&self) -> Vec<Complex64> {
        self.den.roots()
    }

    /// Zeros: roots of the numerator (see [`Poly::roots`]).
    pub fn zeros(&self) -> Vec<Complex64> {
        self.num.roots()
    }

    /// Value at zero frequency (`s = 0`, or `z = 1`), `±inf` when there are more poles than
    /// zeros there (the sign is that of the limit from the right, `s → 0⁺` / `z → 1⁺`).
    ///
    /// In continuous time the factors `s^k` are detected exactly (exact zero coefficients). In
    /// discrete time a factor `(z - 1)` is recognised when the polynomial's value at `z = 1` is
    /// below its rounding-error bound (`2·n·ε·Σ|cᵢ|`), and is divided out.
    pub fn dc_gain(&self) -> f64 {
        if self.num.is_zero() {
            return 0.0;
        }
        let x0 = self.tb.dc_point();
        if x0 == 0.0 {
            let k = self.num.trailing_zeros().min(self.den.trailing_zeros());
            let n = self.num.shift_down(k);
            let d = self.den.shift_down(k);
            let n0 = n.coeff_of_power(0);
            let d0 = d.coeff_of_power(0);
            if d0 != 0.0 {
                return n0 / d0;
            }
            if n0 == 0.0 {
                return 0.0;
            }
            let m = d.trailing_zeros();
            let dr = d.shift_down(m).coeff_of_power(0);
            return f64::INFINITY * (n0 * dr).signum();
        }
        let near_zero = |p: &Poly| {
            let v = p.eval_real(x0);
            let bound: f64 = p.coeffs().iter().map(|c| c.abs()).sum::<f64>()
                * 2.0
                * p.coeffs().len() as f64
                * f64::EPSILON;
            (v, v.abs() <= bound)
        };
        let root = Poly::new(&[1.0, -x0]);
        let mut n = self.num.clone();
        let mut d = self.den.clone();
        for _ in 0..=d.degree() {
            let (nv, nz) = near_zero(&n);
            let (dv, dz) = near_zero(&d);
            if !dz {
                return if nz { 0.0 } else { nv / dv };
            }
            if !nz {
                // Pole at the DC point: sign of the limit from the right.
                let mut dd = d.clone();
                for _ in 0..=dd.degree() {
                    match dd.div_rem(&root) {
                        Ok((q, _)) => dd = q,
                        Err(_) => break,
                    }
                    let (v, z) = near_zero(&dd);
                    if !z {
                        return f64::INFINITY * (nv * v).signum();
                    }
                }
                return f64::INFINITY * nv.signum();
            }
            match (n.div_rem(&root), d.div_rem(&root)) {
                (Ok((qn, _)), Ok((qd, _))) => {
                    n = qn;
                    d = qd;
                }
                _ => break,
            }
        }
        n.eval_real(x0) / d.eval_real(x0)
    }

    /// `deg(den) - deg(num)`: the number of zeros at infinity (negative if improper).
    pub fn relative_degree(&self) -> i64 {
        self.den.degree() as i64 - self.num.degree() as i64
    }

    /// `deg(num) <= deg(den)`.
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }

    /// `deg(num) < deg(den)`.
    pub fn is_strictly_proper(&self) -> bool {
        self.relative_degree() > 0
    }

    /// `Ok` if proper, otherwise [`LtiError::Improper`] naming `what` and the degrees.
    pub fn require_proper(&self, what: &str) -> Result<(), LtiError> {
        LtiError::check_proper(what, self.num.degree(), self.den.degree())
    }

    /// The printed form: leading zeros trimmed, denominator monic (both polynomials divided by
    /// the denominator's leading coefficient).
    pub fn normalize(&self) -> Self {
        let l = self.den.leading();
        Tf {
            num: self.num.scale(1.0 / l),
            den: self.den.monic(),
            tb: self.tb,
        }
    }

    /// Removes the common factor `x^k` (`s^k` or `z^k`) of numerator and denominator that is
    /// known exactly (exact zero low-order coefficients in both). Exact: no rounding.
    pub fn cancel_origin(&self) -> Self {
        if self.num.is_zero() {
            return Tf {
                num: Poly::zero(),
                den: Poly::one(),
                tb: self.tb,
            };
        }
        let k = self.num.trailing_zeros().min(self.den.trailing_zeros());
        if k == 0 {
            return self.clone();
        }
        Tf {
            num: self.num.shift_down(k),
            den: self.den.shift_down(k),
            tb: self.tb,
        }
    }

    /// Minimal realisation: cancels common pole/zero pairs that agree within the relative
    /// tolerance `tol` (`|z - p| <= tol·max(|z|, |p|)`; identical values always cancel), keeping
    /// the gain (leading-coefficient ratio). Common exact factors `x^k` are removed first,
    /// exactly. If nothing else cancels the (origin-cancelled) polynomials are returned
    /// unchanged; otherwise the result is rebuilt from the remaining roots.
    pub fn minreal(&self, tol: f64) -> Self {
        let t = self.cancel_origin();
        if t.num.is_zero() || t.num.degree() == 0 || t.den.degree() == 0 {
            return t;
        }
        let z = Zpk::from_tf(&t);
        let m = z.minreal(tol);
        if m.zeros().len() == z.zeros().len() {
            return t;
        }
        m.to_tf()
    }

    /// `self / (1 - sign·self·other)`: `sign = -1.0` is negative feedback (as python-control's
    /// `feedback(sys1, sys2, sign=-1)`).
    ///
    /// # Panics
    /// If both are discrete with different sample times; see [`Tf::checked_feedback`].
    pub fn feedback(&self, other: &Self, sign: f64) -> Self {
        match self.checked_feedback(other, sign) {
            Ok(v) => v,
            Err(e) => panic!("Tf::feedback: {e} (use checked_feedback to handle this as an error)"),
        }
    }

    /// [`Tf::feedback`] returning an error on a timebase mismatch.
    pub fn checked_feedback(&self, other: &Self, sign: f64) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Tf::feedback")?;
        let num = &self.num * &other.den;
        let den = &(&self.den * &other.den) - &(&(&self.num * &other.num) * sign);
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator {
                what: "Tf::feedback (1 - sign·G·H is identically zero)".into(),
            });
        }
        Ok(Tf::new_unchecked(num, den, tb))
    }

    /// `self + other`.
    pub fn checked_add(&self, other: &Self) -> Result<Self, LtiError> {
        self.add_signed(other, 1.0, "Tf::add")
    }

    /// `self - other`.
    pub fn checked_sub(&self, other: &Self) -> Result<Self, LtiError> {
        self.add_signed(other, -1.0, "Tf::sub")
    }

    fn add_signed(&self, other: &Self, sign: f64, what: &str) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, what)?;
        if self.den == other.den {
            let num = &self.num + &(&other.num * sign);
            return Ok(Tf::new_unchecked(num, self.den.clone(), tb));
        }
        let num = &(&self.num * &other.den) + &(&(&other.num * &self.den) * sign);
        Ok(Tf::new_unchecked(num, &self.den * &other.den, tb))
    }

    /// `self · other`.
    pub fn checked_mul(&self, other: &Self) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Tf::mul")?;
        Ok(Tf::new_unchecked(
            &self.num * &other.num,
            &self.den * &other.den,
            tb,
        ))
    }

    /// `self / other`; error if `other` is zero.
    pub fn checked_div(&self, other: &Self) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Tf::div")?;
        if other.num.is_zero() {
            return Err(LtiError::ZeroTransferFunction {
                what: "Tf::div".into(),
            });
        }
        Ok(Tf::new_unchecked(
            &self.num * &other.den,
            &self.den * &other.num,
            tb,
        ))
    }

    /// `1 / self`; error for the zero transfer function.
    pub fn inv(&self) -> Result<Self, LtiError> {
        if self.num.is_zero() {
            return Err(LtiError::ZeroTransferFunction {
                what: "Tf::inv".into(),
            });
        }
        Ok(Tf::new_unchecked(
            self.den.clone(),
            self.num.clone(),
            self.tb,
        ))
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Self {
        Tf::new_unchecked(self.num.scale(k), self.den.clone(), self.tb)
    }

    pub(crate) fn negated(&self) -> Self {
        Tf::new_unchecked(-&self.num, self.den.clone(), self.tb)
    }

    /// Zero-pole-gain form: roots of numerator and denominator, `k` = ratio of leading
    /// coefficients.
    pub fn to_zpk(&self) -> Zpk<T> {
        Zpk::from_tf(self)
    }

    /// A state-space realisation: the controllable canonical (companion) form followed by a
    /// diagonal power-of-two state scaling that balances the rows of `[A B]` against the columns
    /// of `[A; C]` (as MATLAB's `ssbal`); the transfer function is unchanged and the balancing
    /// is exact. Requires a proper transfer function. For high orders with clustered poles
    /// prefer [`Zpk::to_ss`] (a cascade of first- and second-order sections).
    pub fn to_ss(&self) -> Result<Ss<T>, LtiError> {
        self.require_proper("Tf::to_ss")?;
        let t = self.normalize();
        let n = t.den.degree();
        let den = t.den.coeffs();
        let mut num = vec![0.0; n + 1];
        let nc = t.num.coeffs();
        num[n + 1 - nc.len()..].copy_from_slice(nc);
        let d0 = num[0];
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for j in 0..n {
            a[(0, j)] = -den[j + 1];
            c[(0, j)] = num[j + 1] - d0 * den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        if n > 0 {
            b[(0, 0)] = 1.0;
        }
        balance_state_space(&mut a, &mut b, &mut c);
        Ss::new(a, b, c, DMatrix::from_element(1, 1, d0), self.tb)
    }
}

impl Tf<Continuous> {
    /// A continuous-time transfer function from descending coefficient slices.
    pub fn continuous(num: &[f64], den: &[f64]) -> Result<Tf<Continuous>, LtiError> {
        Tf::new(Poly::new(num), Poly::new(den), Continuous)
    }

    /// The Laplace variable `s`.
    pub fn s() -> Tf<Continuous> {
        Tf::new_unchecked(Poly::new(&[1.0, 0.0]), Poly::one(), Continuous)
    }

    /// Discretises with sample time `ts` (s).
    ///
    /// - [`Method::Tustin`] / [`Method::TustinPrewarp`]: exact polynomial substitution
    ///   `s = c·(z - 1)/(z + 1)`, i.e. `N(z) = Σ nᵢ·cⁱ·(z-1)ⁱ·(z+1)^(n-i)` with
    ///   `n = max(deg num, deg den)` (computed with `c^(i-n)` to avoid overflow). Improper input
    ///   is allowed (its image has poles at `z = -1`).
    /// - [`Method::Zoh`]: through [`Tf::to_ss`] and [`Ss::sample`]; requires a proper system.
    ///
    /// For filters that run in real time prefer [`SosFilter::tustin`](crate::SosFilter::tustin)
    /// on a [`Zpk`], which never expands the discrete polynomials.
    ///
    /// # Reference
    /// A. Tustin (1947), "A method of analysing the behaviour of linear systems in terms of time
    /// series", *Journal of the IEE* 94(IIA), 130–142; C. F. Van Loan (1978), "Computing
    /// integrals involving the matrix exponential", *IEEE Trans. Automatic Control* 23(3).
    pub fn sample(&self, ts: f64, method: Method) -> Result<Tf<Discrete>, LtiError> {
        let tb = Discrete::new(ts)?;
        match method.tustin_c(ts)? {
            Some(c) => {
                let n = self.num.degree().max(self.den.degree());
                // basis[i] = (z - 1)^i (z + 1)^(n - i), built once for both polynomials.
                let mut pm = vec![Poly::one()];
                let mut pp = vec![Poly::one()];
                for k in 0..n {
                    pm.push(&pm[k] * &Poly::new(&[1.0, -1.0]));
                    pp.push(&pp[k] * &Poly::new(&[1.0, 1.0]));
                }
                let basis: Vec<Poly> = (0..=n).map(|i| &pm[i] * &pp[n - i]).collect();
                let sub = |p: &Poly| -> Poly {
                    let mut acc = vec![0.0; n + 1];
                    for (i, b) in basis.iter().enumerate() {
                        let ci = p.coeff_of_power(i);
                        if ci == 0.0 {
                            continue;
                        }
                        let f = ci * c.powi(i as i32 - n as i32);
                        for (a, bc) in acc.iter_mut().zip(b.coeffs()) {
                            *a += f * bc;
                        }
                    }
                    Poly::from_vec(acc).trim()
                };
                let den = sub(&self.den);
                let num = sub(&self.num);
                // The z^n coefficient of the image of den is den(c)/c^n; zero means a pole at
                // s = c, mapped to z = infinity.
                let lead = den.coeff_of_power(n);
                let scale: f64 = (0..=n)
                    .map(|i| (self.den.coeff_of_power(i) * c.powi(i as i32 - n as i32)).abs())
                    .sum();
                if lead.abs() <= 4.0 * (n as f64 + 1.0) * f64::EPSILON * scale {
                    return Err(LtiError::TustinSingular {
                        what: "Tf::sample".into(),
                        kind: "pole".into(),
                        root: Complex64::new(c, 0.0),
                        c,
                    });
                }
                Ok(Tf::new_unchecked(num, den, tb))
            }
            None => {
                self.require_proper("Tf::sample (zero-order hold)")?;
                self.to_ss()?.sample(ts, Method::Zoh)?.to_tf()
            }
        }
    }
}

impl Tf<Discrete> {
    /// A discrete-time transfer function in `z` from descending coefficient slices.
    pub fn discrete(num: &[f64], den: &[f64], ts: f64) -> Result<Tf<Discrete>, LtiError> {
        Tf::new(Poly::new(num), Poly::new(den), Discrete::new(ts)?)
    }

    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        self.tb.ts
    }
}

impl<T: Timebase> fmt::Display for Tf<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.tb.variable();
        write!(f, "(")?;
        fmt::Display::fmt(&self.num.display_in(v), f)?;
        write!(f, ")/(")?;
        fmt::Display::fmt(&self.den.display_in(v), f)?;
        write!(f, ")")?;
        if let Some(ts) = self.tb.ts() {
            write!(f, " [ts = {ts} s]")?;
        }
        Ok(())
    }
}

impl_system_ops!(Tf);

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Complex64, b: Complex64, tol: f64) -> bool {
        (a - b).norm() <= tol * b.norm().max(1.0)
    }

    #[test]
    fn construction_errors() {
        assert!(matches!(
            Tf::continuous(&[1.0], &[0.0, 0.0]),
            Err(LtiError::ZeroDenominator { .. })
        ));
        assert!(Tf::continuous(&[f64::NAN], &[1.0]).is_err());
        assert!(Tf::discrete(&[1.0], &[1.0], 0.0).is_err());
        let g = Tf::continuous(&[0.0, 1.0], &[0.0, 1.0, 2.0]).unwrap();
        assert_eq!(g.num().coeffs(), &[1.0]);
        assert_eq!(g.den().coeffs(), &[1.0, 2.0]);
    }

    #[test]
    fn degrees_and_properness() {
        let g = Tf::continuous(&[1.0, 2.0], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(g.relative_degree(), 1);
        assert!(g.is_proper() && g.is_strictly_proper());
        let h = g.inv().unwrap();
        assert_eq!(h.relative_degree(), -1);
        let e = h.require_proper("the controller").unwrap_err().to_string();
        assert!(e.contains("the controller") && e.contains("degree 2") && e.contains("-1"));
        assert!(Tf::gain(0.0, Continuous).unwrap().inv().is_err());
    }

    #[test]
    fn dc_gains() {
        let g = Tf::continuous(&[2.0, 4.0], &[1.0, 3.0, 8.0]).unwrap();
        assert_eq!(g.dc_gain(), 0.5);
        // Integrator: +inf from the right for positive numerator.
        let i = Tf::continuous(&[3.0], &[1.0, 0.0]).unwrap();
        assert_eq!(i.dc_gain(), f64::INFINITY);
        assert_eq!((-&i).dc_gain(), f64::NEG_INFINITY);
        // Common factor s cancels exactly.
        let c = Tf::continuous(&[1.0, 0.0], &[2.0, 0.0]).unwrap();
        assert_eq!(c.dc_gain(), 0.5);
        // Differentiator: 0.
        assert_eq!(Tf::s().dc_gain(), 0.0);
        // Discrete accumulator T z/(z - 1): inf; (z - 1)/(z - 0.5): 0.
        let acc = Tf::discrete(&[0.1, 0.0], &[1.0, -1.0], 0.1).unwrap();
        assert_eq!(acc.dc_gain(), f64::INFINITY);
        let hp = Tf::discrete(&[1.0, -1.0], &[1.0, -0.5], 0.1).unwrap();
        assert_eq!(hp.dc_gain(), 0.0);
        let lp = Tf::discrete(&[0.5], &[1.0, -0.5], 0.1).unwrap();
        assert!((lp.dc_gain() - 1.0).abs() < 1e-15);
        // (z-1)^2 expanded with rounding: still recognised as a double pole.
        let z = Tf::discrete(&[1.0], &[1.0, -2.0, 1.0], 1e-3).unwrap();
        assert_eq!(z.dc_gain(), f64::INFINITY);
    }

    #[test]
    fn arithmetic_and_feedback() {
        let g = Tf::continuous(&[1.0], &[1.0, 1.0]).unwrap();
        let h = Tf::continuous(&[2.0], &[1.0, 3.0]).unwrap();
        let s = Complex64::new(0.3, 1.7);
        assert!(close((&g + &h).eval(s), g.eval(s) + h.eval(s), 1e-14));
        assert!(close((&g - &h).eval(s), g.eval(s) - h.eval(s), 1e-14));
        assert!(close((&g * &h).eval(s), g.eval(s) * h.eval(s), 1e-14));
        assert!(close((&g / &h).eval(s), g.eval(s) / h.eval(s), 1e-14));
        assert!(close((-&g).eval(s), -g.eval(s), 1e-14));
        assert!(close((2.0 * &g).eval(s), 2.0 * g.eval(s), 1e-14));
        let fb = g.feedback(&h, -1.0);
        assert!(close(
            fb.eval(s),
            g.eval(s) / (1.0 + g.eval(s) * h.eval(s)),
            1e-14
        ));
        // Same denominator: kept.
        assert_eq!((&g + &g).den(), g.den());
    }

    #[test]
    #[should_panic(expected = "different sample times")]
    fn mismatched_sample_times_panic_in_operators() {
        let a = Tf::discrete(&[1.0], &[1.0, -0.5], 0.1).unwrap();
        let b = Tf::discrete(&[1.0], &[1.0, -0.5], 0.2).unwrap();
        let _ = a + b;
    }

    #[test]
    fn mismatched_sample_times_error_in_checked() {
        let a = Tf::discrete(&[1.0], &[1.0, -0.5], 0.1).unwrap();
        let b = Tf::discrete(&[1.0], &[1.0, -0.5], 0.2).unwrap();
        assert!(matches!(
            a.checked_mul(&b),
            Err(LtiError::TimebaseMismatch { .. })
        ));
        assert!(a.checked_feedback(&b, -1.0).is_err());
    }

    #[test]
    fn exact_s_squared_survives_and_cancels() {
        // Gn = 1/(s^2 (s+1)); Gn * s^2 = s^2/(s^2 (s+1)) -> cancel_origin -> 1/(s+1) exactly.
        let s = Tf::s();
        let gn = Tf::continuous(&[1.0], &[1.0, 1.0, 0.0, 0.0]).unwrap();
        let p = &gn * &(&s * &s);
        assert_eq!(p.den().trailing_zeros(), 2);
        let c = p.cancel_origin();
        assert_eq!(c.num().coeffs(), &[1.0]);
        assert_eq!(c.den().coeffs(), &[1.0, 1.0]);
    }

    #[test]
    fn normalize_and_display() {
        let g = Tf::continuous(&[2.0, 4.0], &[2.0, 0.0, 8.0])
            .unwrap()
            .normalize();
        assert_eq!(g.num().coeffs(), &[1.0, 2.0]);
        assert_eq!(g.den().coeffs(), &[1.0, 0.0, 4.0]);
        assert_eq!(format!("{g}"), "(s + 2)/(s^2 + 4)");
        let d = Tf::discrete(&[1.0], &[1.0, -0.5], 0.01).unwrap();
        assert_eq!(format!("{d}"), "(1)/(z - 0.5) [ts = 0.01 s]");
    }

    #[test]
    fn minreal_cancels_and_keeps_gain() {
        // 3 (s+1)(s+2) / ((s+1)(s+3)(s+4)) -> 3 (s+2)/((s+3)(s+4))
        let num = Poly::from_real_roots(&[-1.0, -2.0]).scale(3.0);
        let den = Poly::from_real_roots(&[-1.0, -3.0, -4.0]);
        let g = Tf::new(num, den, Continuous).unwrap();
        let m = g.minreal(1e-8);
        assert_eq!(m.den().degree(), 2);
        assert_eq!(m.num().degree(), 1);
        let s = Complex64::new(0.2, 0.9);
        assert!(close(m.eval(s), g.eval(s), 1e-12));
        // Nothing to cancel: unchanged.
        let h = Tf::continuous(&[1.0, 5.0], &[1.0, 1.0, 1.0]).unwrap();
        assert_eq!(h.minreal(1e-8), h);
    }

    #[test]
    fn tustin_of_integrator() {
        // 1/s -> (T/2)(z+1)/(z-1)
        let i = Tf::continuous(&[1.0], &[1.0, 0.0]).unwrap();
        let d = i.sample(0.1, Method::Tustin).unwrap().normalize();
        assert_eq!(d.den().coeffs(), &[1.0, -1.0]);
        let n = d.num().coeffs();
        assert!((n[0] - 0.05).abs() < 1e-17 && (n[1] - 0.05).abs() < 1e-17);
        // Pole at s = 2/T cannot be mapped.
        let bad = Tf::continuous(&[1.0], &[1.0, -20.0]).unwrap();
        assert!(matches!(
            bad.sample(0.1, Method::Tustin),
            Err(LtiError::TustinSingular { .. })
        ));
    }
}
