//! State-space models `x' = A x + B u`, `y = C x + D u` (continuous) or
//! `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]` (discrete).

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::balance::balance_state_space;
use crate::roots::eigenvalues;
use crate::{Continuous, Discrete, LtiError, Method, Poly, Tf, Timebase, Zpk};

/// A state-space model with `n` states, `m` inputs and `p` outputs: `A` is n×n, `B` n×m,
/// `C` p×n, `D` p×m. MIMO-capable (for discretisation); conversions to transfer functions are
/// SISO.
#[derive(Debug, Clone, PartialEq)]
pub struct Ss<T: Timebase = Continuous> {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    tb: T,
}

impl<T: Timebase> Ss<T> {
    /// Builds a model, checking dimensions, finiteness and the timebase.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        tb: T,
    ) -> Result<Self, LtiError> {
        tb.validate()?;
        let n = a.nrows();
        let dim = |what: &str, m: &DMatrix<f64>, r: usize, cc: usize| -> Result<(), LtiError> {
            if m.nrows() == r && m.ncols() == cc {
                Ok(())
            } else {
                Err(LtiError::DimensionMismatch {
                    what: format!("Ss::new: {what}"),
                    expected: format!("{r}x{cc}"),
                    got: format!("{}x{}", m.nrows(), m.ncols()),
                })
            }
        };
        dim("A (n x n)", &a, n, n)?;
        let m = d.ncols();
        let p = d.nrows();
        dim("B (n x m)", &b, n, m)?;
        dim("C (p x n)", &c, p, n)?;
        for (name, mat) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if let Some(x) = mat.iter().find(|x| !x.is_finite()) {
                return Err(LtiError::NonFinite {
                    what: format!("Ss::new: entry of {name}"),
                    value: format!("{x}"),
                });
            }
        }
        Ok(Ss { a, b, c, d, tb })
    }

    /// The state matrix `A` (n×n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// The input matrix `B` (n×m).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// The output matrix `C` (p×n).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }

    /// The feedthrough matrix `D` (p×m).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }

    pub(crate) fn c_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.c
    }

    pub(crate) fn d_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.d
    }

    /// The timebase.
    pub fn timebase(&self) -> T {
        self.tb
    }

    /// Number of states `n`.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs `m`.
    pub fn n_inputs(&self) -> usize {
        self.d.ncols()
    }

    /// Number of outputs `p`.
    pub fn n_outputs(&self) -> usize {
        self.d.nrows()
    }

    /// One input and one output.
    pub fn is_siso(&self) -> bool {
        self.n_inputs() == 1 && self.n_outputs() == 1
    }

    /// Transfer matrix `C (xI - A)^{-1} B + D` at a complex point (p×m). At a pole the entries
    /// are not finite.
    pub fn eval(&self, x: Complex64) -> DMatrix<Complex64> {
        let n = self.n_states();
        let dc = self.d.map(|v| Complex64::new(v, 0.0));
        if n == 0 {
            return dc;
        }
        let mut m = self.a.map(|v| Complex64::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += x;
        }
        let bc = self.b.map(|v| Complex64::new(v, 0.0));
        match m.lu().solve(&bc) {
            Some(sol) => self.c.map(|v| Complex64::new(v, 0.0)) * sol + dc,
            None => DMatrix::from_element(
                self.n_outputs(),
                self.n_inputs(),
                Complex64::new(f64::INFINITY, f64::INFINITY),
            ),
        }
    }

    /// Frequency response (one p×m matrix per frequency, rad/s).
    pub fn freq_response(&self, w: &[f64]) -> Vec<DMatrix<Complex64>> {
        w.iter()
            .map(|&wi| self.eval(self.tb.frequency_point(wi)))
            .collect()
    }

    /// Eigenvalues of `A` (balancing, Hessenberg QR; exact conjugate pairs).
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        eigenvalues(&self.a, "Ss::poles")
    }

    /// The same model after a diagonal power-of-two state scaling that balances the rows of
    /// `[A B]` against the columns of `[A; C]` (as MATLAB's `ssbal`). Exact (no rounding); the
    /// transfer matrix is unchanged.
    ///
    /// # Reference
    /// B. N. Parlett and C. Reinsch (1969), "Balancing a matrix for calculation of eigenvalues
    /// and eigenvectors", *Numerische Mathematik* 13, 293–304.
    pub fn balance(&self) -> Self {
        let mut s = self.clone();
        balance_state_space(&mut s.a, &mut s.b, &mut s.c);
        s
    }

    fn require_siso(&self, what: &str) -> Result<(), LtiError> {
        if self.is_siso() {
            Ok(())
        } else {
            Err(LtiError::NotSiso {
                what: what.to_string(),
                inputs: self.n_inputs(),
                outputs: self.n_outputs(),
            })
        }
    }

    /// SISO transfer function. The denominator is the characteristic polynomial of `A` (from its
    /// eigenvalues); the numerator uses the determinant identity
    /// `C (sI - A)^{-1} B = [det(sI - A + γBC) - det(sI - A)] / (γ·det(sI - A))` with the scale
    /// `γ = ‖A‖/‖BC‖` chosen so that the two characteristic polynomials differ at the level of
    /// their own coefficients (scipy's `ss2tf` uses `γ = 1`). In discrete time the
    /// numerator is found through [`Ss::to_zpk`] (in the variable `w = z - 1`) and expanded from
    /// its roots, which is about ten times more accurate at high sampling rates.
    ///
    /// # Reference
    /// T. Kailath (1980), *Linear Systems*, Prentice-Hall, §2.2 (determinant identity).
    pub fn to_tf(&self) -> Result<Tf<T>, LtiError> {
        self.require_siso("Ss::to_tf")?;
        let n = self.n_states();
        let d = self.d[(0, 0)];
        if n == 0 {
            return Ok(Tf::new_unchecked(Poly::constant(d), Poly::one(), self.tb));
        }
        if self.tb.is_discrete() {
            return Ok(self.to_zpk()?.to_tf());
        }
        let (num, poles) = siso_num_den(&self.a, &self.b, &self.c, d, "Ss::to_tf")?;
        Ok(Tf::new_unchecked(num, Poly::from_roots(&poles)?, self.tb))
    }

    /// SISO zero-pole-gain form: poles are the eigenvalues of `A` directly; zeros and gain from
    /// the numerator polynomial of the determinant identity of [`Ss::to_tf`], formed in the
    /// shifted variable `w = x - x₀` with `x₀` the zero-frequency point (`0`, or `1` in discrete
    /// time). In discrete time at high sampling rates poles and zeros cluster near `z = 1`; in
    /// `w` they are small numbers with full relative precision, so the zeros come out accurately
    /// where the roots of the expanded `z` polynomial would not.
    pub fn to_zpk(&self) -> Result<Zpk<T>, LtiError> {
        self.require_siso("Ss::to_zpk")?;
        let x0 = self.tb.dc_point();
        let n = self.n_states();
        if n == 0 {
            return Ok(Zpk::new_unchecked(vec![], vec![], self.d[(0, 0)], self.tb));
        }
        let mut a = self.a.clone();
        for i in 0..n {
            a[(i, i)] -= x0;
        }
        let (num, poles_w) = siso_num_den(&a, &self.b, &self.c, self.d[(0, 0)], "Ss::to_zpk")?;
        let shift = |r: Complex64| r + x0;
        let poles: Vec<Complex64> = poles_w.into_iter().map(shift).collect();
        if num.is_zero() {
            return Ok(Zpk::new_unchecked(vec![], poles, 0.0, self.tb));
        }
        let zeros = num.roots().into_iter().map(shift).collect();
        Ok(Zpk::new_unchecked(zeros, poles, num.leading(), self.tb))
    }
}

/// Numerator polynomial and poles of the SISO model `(a, b, c, d)` (`n ≥ 1`) by the scaled
/// determinant identity (see [`Ss::to_tf`]); the denominator is `∏(x - poles)`, monic.
fn siso_num_den(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
    what: &str,
) -> Result<(Poly, Vec<Complex64>), LtiError> {
    let poles = eigenvalues(a, what)?;
    let den = Poly::from_roots(&poles)?;
    let bc = b * c;
    let nbc = bc.amax();
    let mut num = den.scale(d);
    if nbc > 0.0 {
        let na = a.amax();
        let gamma = if na > 0.0 { na / nbc } else { 1.0 / nbc };
        let shifted = a - &bc * gamma;
        let den2 = Poly::from_roots(&eigenvalues(&shifted, what)?)?;
        // den2 = den·(1 + γ·G): den2 - den has degree < n and equals γ·num.
        let diff = (&den2 - &den).scale(1.0 / gamma);
        num = &num + &diff;
    }
    Ok((num, poles))
}

impl Ss<Continuous> {
    /// Discretises with sample time `ts` (s).
    ///
    /// - [`Method::Zoh`]: `Φ = e^{AT}`, `Γ = ∫₀ᵀ e^{Aτ}dτ·B` from the exponential of the
    ///   augmented matrix `[[A, B], [0, 0]]·T` (nalgebra's scaling-and-squaring Padé
    ///   exponential, Al-Mohy & Higham 2009); `C`, `D` unchanged.
    /// - [`Method::Tustin`] / [`Method::TustinPrewarp`]: with `c` the Tustin constant and
    ///   `M = (I - A/c)^{-1}`: `A_d = M (I + A/c)`, `B_d = (2/c) M B`, `C_d = C M`,
    ///   `D_d = D + C M B / c` (scipy's `cont2discrete(method='bilinear')` with `T = 2/c`).
    ///
    /// # Reference
    /// C. F. Van Loan (1978), "Computing integrals involving the matrix exponential", *IEEE
    /// Trans. Automatic Control* 23(3), 395–404; A. H. Al-Mohy and N. J. Higham (2009), "A new
    /// scaling and squaring algorithm for the matrix exponential", *SIAM J. Matrix Anal. Appl.*
    /// 31(3), 970–989; A. Tustin (1947), *Journal of the IEE* 94(IIA), 130–142.
    pub fn sample(&self, ts: f64, method: Method) -> Result<Ss<Discrete>, LtiError> {
        let tb = Discrete::new(ts)?;
        let n = self.n_states();
        let m = self.n_inputs();
        let c = method.tustin_c(ts)?;
        if n == 0 {
            // A static gain is its own discretisation.
            return Ss::new(
                self.a.clone(),
                self.b.clone(),
                self.c.clone(),
                self.d.clone(),
                tb,
            );
        }
        match c {
            None => {
                let mut aug = DMatrix::zeros(n + m, n + m);
                aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * ts));
                aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * ts));
                let e = aug.exp();
                let phi = e.view((0, 0), (n, n)).into_owned();
                let gam = e.view((0, n), (n, m)).into_owned();
                Ss::new(phi, gam, self.c.clone(), self.d.clone(), tb)
            }
            Some(c) => {
                let ident = DMatrix::<f64>::identity(n, n);
                let ima = &ident - &self.a / c;
                let lu = ima.clone().lu();
                let singular = || LtiError::Singular {
                    what: "Ss::sample (Tustin)".into(),
                    hint: format!(
                        "A has an eigenvalue at s = c = {c} (the Tustin map's singular point)"
                    ),
                };
                let ad = lu.solve(&(&ident + &self.a / c)).ok_or_else(singular)?;
                let mb = lu.solve(&self.b).ok_or_else(singular)?;
                let bd = &mb * (2.0 / c);
                // C M = (Mᵀ Cᵀ)ᵀ
                let cd = ima
                    .transpose()
                    .lu()
                    .solve(&self.c.transpose())
                    .ok_or_else(singular)?
                    .transpose();
                let dd = &self.d + (&self.c * &mb) / c;
                Ss::new(ad, bd, cd, dd, tb)
            }
        }
    }
}

impl Ss<Discrete> {
    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        self.tb.ts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimension_checks() {
        let a = DMatrix::zeros(2, 2);
        let b = DMatrix::zeros(2, 1);
        let c = DMatrix::zeros(1, 2);
        let d = DMatrix::zeros(1, 1);
        assert!(Ss::new(a.clone(), b.clone(), c.clone(), d.clone(), Continuous).is_ok());
        assert!(
            Ss::new(
                a.clone(),
                DMatrix::zeros(3, 1),
                c.clone(),
                d.clone(),
                Continuous
            )
            .is_err()
        );
        assert!(
            Ss::new(
                a.clone(),
                b.clone(),
                DMatrix::zeros(2, 2),
                d.clone(),
                Continuous
            )
            .is_err()
        );
        let mut bad = a.clone();
        bad[(0, 0)] = f64::NAN;
        assert!(Ss::new(bad, b, c, d, Continuous).is_err());
    }

    #[test]
    fn tf_round_trip() {
        let g = Tf::continuous(&[2.0, 3.0, 1.0], &[1.0, 0.4, 9.0, 0.5]).unwrap();
        let ss = g.to_ss().unwrap();
        let back = ss.to_tf().unwrap().normalize();
        let gn = g.normalize();
        for (x, y) in back.den().coeffs().iter().zip(gn.den().coeffs()) {
            assert!((x - y).abs() < 1e-12, "{back} vs {gn}");
        }
        for (x, y) in back.num().coeffs().iter().zip(gn.num().coeffs()) {
            assert!((x - y).abs() < 1e-12, "{back} vs {gn}");
        }
        assert!(
            Tf::continuous(&[1.0, 0.0], &[1.0])
                .unwrap()
                .to_ss()
                .is_err()
        );
    }

    #[test]
    fn static_gain() {
        let g = Tf::gain(3.0, Continuous).unwrap();
        let ss = g.to_ss().unwrap();
        assert_eq!(ss.n_states(), 0);
        assert_eq!(
            ss.eval(Complex64::new(0.0, 1.0))[(0, 0)],
            Complex64::new(3.0, 0.0)
        );
        let d = ss.sample(0.1, Method::Zoh).unwrap();
        assert_eq!(d.to_tf().unwrap().num().coeffs(), &[3.0]);
        let t = ss.sample(0.1, Method::Tustin).unwrap();
        assert_eq!(t.d()[(0, 0)], 3.0);
    }

    #[test]
    fn zoh_of_first_order() {
        let a = 2.0;
        let ts = 0.1;
        let ss = Ss::new(
            DMatrix::from_element(1, 1, -a),
            DMatrix::from_element(1, 1, a),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Continuous,
        )
        .unwrap();
        let d = ss.sample(ts, Method::Zoh).unwrap();
        let e = (-a * ts).exp();
        assert!((d.a()[(0, 0)] - e).abs() < 1e-15);
        assert!((d.b()[(0, 0)] - (1.0 - e)).abs() < 1e-15);
    }

    #[test]
    fn not_siso() {
        let ss = Ss::new(
            DMatrix::zeros(1, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
            DMatrix::zeros(1, 2),
            Continuous,
        )
        .unwrap();
        assert!(matches!(
            ss.to_tf(),
            Err(LtiError::NotSiso { inputs: 2, .. })
        ));
        assert_eq!(ss.eval(Complex64::new(0.0, 1.0)).ncols(), 2);
    }
}
