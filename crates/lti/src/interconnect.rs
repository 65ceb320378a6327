//! Interconnections of state-space models: static gains, output scaling, series, parallel and
//! feedback connections, with the states of the first operand first (python-control's
//! `series`, `parallel` and `feedback` give the same matrices).
//!
//! # Reference
//! T. Kailath (1980), *Linear Systems*, Prentice-Hall, §2.1 (composite systems); K. J. Åström and
//! R. M. Murray (2021), *Feedback Systems*, 2nd ed., Princeton University Press, §9.1 (block
//! diagram algebra in state space).

use nalgebra::DMatrix;

use crate::{LtiError, Ss, Timebase};

impl<T: Timebase> Ss<T> {
    /// The static gain `y = D u` (no states).
    pub fn static_gain(d: DMatrix<f64>, tb: T) -> Result<Self, LtiError> {
        let (p, m) = d.shape();
        Ss::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
            tb,
        )
    }

    /// The SISO static gain `y = k u`.
    pub fn siso_gain(k: f64, tb: T) -> Result<Self, LtiError> {
        Ss::static_gain(DMatrix::from_element(1, 1, k), tb)
    }

    /// The same model with its outputs multiplied by `k` (`C`, `D` scaled).
    pub fn scale_output(&self, k: f64) -> Self {
        let mut s = self.clone();
        s.c_mut().iter_mut().for_each(|v| *v *= k);
        s.d_mut().iter_mut().for_each(|v| *v *= k);
        s
    }

    /// `next ∘ self`: the outputs of `self` drive `next` (python-control `series(self, next)`).
    /// States `[x_self, x_next]`:
    ///
    /// ```text
    ///   A = [A₁ 0; B₂C₁ A₂],  B = [B₁; B₂D₁],  C = [D₂C₁ C₂],  D = D₂D₁.
    /// ```
    pub fn series(&self, next: &Ss<T>) -> Result<Ss<T>, LtiError> {
        let tb = self.timebase().common(&next.timebase(), "Ss::series")?;
        if next.n_inputs() != self.n_outputs() {
            return Err(LtiError::DimensionMismatch {
                what: "Ss::series: inputs of the second system (outputs of the first)".into(),
                expected: format!("{}", self.n_outputs()),
                got: format!("{}", next.n_inputs()),
            });
        }
        let (n1, n2) = (self.n_states(), next.n_states());
        let n = n1 + n2;
        let (m, p) = (self.n_inputs(), next.n_outputs());
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(self.a());
        a.view_mut((n1, n1), (n2, n2)).copy_from(next.a());
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(next.b() * self.c()));
        let mut b = DMatrix::zeros(n, m);
        b.view_mut((0, 0), (n1, m)).copy_from(self.b());
        b.view_mut((n1, 0), (n2, m))
            .copy_from(&(next.b() * self.d()));
        let mut c = DMatrix::zeros(p, n);
        c.view_mut((0, 0), (p, n1))
            .copy_from(&(next.d() * self.c()));
        c.view_mut((0, n1), (p, n2)).copy_from(next.c());
        Ss::new(a, b, c, next.d() * self.d(), tb)
    }

    /// `self + other`: the same inputs drive both, the outputs add (python-control
    /// `parallel`). States `[x_self, x_other]`.
    pub fn parallel(&self, other: &Ss<T>) -> Result<Ss<T>, LtiError> {
        let tb = self.timebase().common(&other.timebase(), "Ss::parallel")?;
        if other.n_inputs() != self.n_inputs() || other.n_outputs() != self.n_outputs() {
            return Err(LtiError::DimensionMismatch {
                what: "Ss::parallel: inputs x outputs of the second system".into(),
                expected: format!("{}x{}", self.n_inputs(), self.n_outputs()),
                got: format!("{}x{}", other.n_inputs(), other.n_outputs()),
            });
        }
        let (n1, n2) = (self.n_states(), other.n_states());
        let n = n1 + n2;
        let (m, p) = (self.n_inputs(), self.n_outputs());
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(self.a());
        a.view_mut((n1, n1), (n2, n2)).copy_from(other.a());
        let mut b = DMatrix::zeros(n, m);
        b.view_mut((0, 0), (n1, m)).copy_from(self.b());
        b.view_mut((n1, 0), (n2, m)).copy_from(other.b());
        let mut c = DMatrix::zeros(p, n);
        c.view_mut((0, 0), (p, n1)).copy_from(self.c());
        c.view_mut((0, n1), (p, n2)).copy_from(other.c());
        Ss::new(a, b, c, self.d() + other.d(), tb)
    }

    /// The feedback loop `u₁ = r + sign·y₂`, `u₂ = y₁` (`sign = -1.0`: negative feedback), output
    /// `y₁` (python-control `feedback(self, k, sign)`). With `E = (I − sign·D₂D₁)⁻¹`, states
    /// `[x_self, x_k]`:
    ///
    /// ```text
    ///   u₁ = E (r + sign·D₂C₁ x₁ + sign·C₂ x₂),  y₁ = C₁x₁ + D₁u₁,
    ///   ẋ₁ = A₁x₁ + B₁u₁,  ẋ₂ = A₂x₂ + B₂y₁.
    /// ```
    ///
    /// An ill-posed loop (`I − sign·D₂D₁` singular: an algebraic loop without a solution) is an
    /// [`LtiError::Singular`].
    pub fn feedback(&self, k: &Ss<T>, sign: f64) -> Result<Ss<T>, LtiError> {
        let tb = self.timebase().common(&k.timebase(), "Ss::feedback")?;
        if k.n_inputs() != self.n_outputs() || k.n_outputs() != self.n_inputs() {
            return Err(LtiError::DimensionMismatch {
                what: "Ss::feedback: inputs x outputs of the feedback system".into(),
                expected: format!("{}x{}", self.n_outputs(), self.n_inputs()),
                got: format!("{}x{}", k.n_inputs(), k.n_outputs()),
            });
        }
        let (n1, n2) = (self.n_states(), k.n_states());
        let n = n1 + n2;
        let m = self.n_inputs();
        let p = self.n_outputs();
        let f = DMatrix::<f64>::identity(m, m) - k.d() * self.d() * sign;
        // u₁ = G [r; x₁; x₂] with G = E [I, sign·D₂C₁, sign·C₂].
        let mut rhs = DMatrix::zeros(m, m + n);
        rhs.view_mut((0, 0), (m, m))
            .copy_from(&DMatrix::identity(m, m));
        rhs.view_mut((0, m), (m, n1))
            .copy_from(&(k.d() * self.c() * sign));
        rhs.view_mut((0, m + n1), (m, n2))
            .copy_from(&(k.c() * sign));
        let g = f.lu().solve(&rhs).ok_or_else(|| LtiError::Singular {
            what: "Ss::feedback".into(),
            hint: "I - sign*D2*D1 is singular: the loop's algebraic part has no solution \
                   (e.g. unity feedback of a system with feed-through -1)"
                .into(),
        })?;
        // y₁ = [D₁ G_r, C₁ + D₁ G_x₁, D₁ G_x₂].
        let mut y = self.d() * &g;
        {
            let mut yx1 = y.view_mut((0, m), (p, n1));
            yx1 += self.c();
        }
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        // Rows of x₁: A₁x₁ + B₁u₁.
        let bg = self.b() * &g;
        b.view_mut((0, 0), (n1, m)).copy_from(&bg.columns(0, m));
        a.view_mut((0, 0), (n1, n)).copy_from(&bg.columns(m, n));
        {
            let mut a11 = a.view_mut((0, 0), (n1, n1));
            a11 += self.a();
        }
        // Rows of x₂: A₂x₂ + B₂y₁.
        let by = k.b() * &y;
        b.view_mut((n1, 0), (n2, m)).copy_from(&by.columns(0, m));
        a.view_mut((n1, 0), (n2, n)).copy_from(&by.columns(m, n));
        {
            let mut a22 = a.view_mut((n1, n1), (n2, n2));
            a22 += k.a();
        }
        let d = y.columns(0, m).into_owned();
        let c = y.columns(m, n).into_owned();
        Ss::new(a, b, c, d, tb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Continuous, Discrete, Tf};
    use num_complex::Complex64;

    fn tf(num: &[f64], den: &[f64]) -> Ss {
        Tf::continuous(num, den).unwrap().to_ss().unwrap()
    }

    #[test]
    fn series_parallel_feedback_transfer_functions() {
        // G = 1/(s+1), H = 2/(s+3): closed forms of G·H, G + H, G/(1 + G H).
        let g = tf(&[1.0], &[1.0, 1.0]);
        let h = tf(&[2.0], &[1.0, 3.0]);
        let s = Complex64::new(0.3, 2.0);
        let gs = 1.0 / (s + 1.0);
        let hs = 2.0 / (s + 3.0);
        let ser = g.series(&h).unwrap().eval(s)[(0, 0)];
        let par = g.parallel(&h).unwrap().eval(s)[(0, 0)];
        let fb = g.feedback(&h, -1.0).unwrap().eval(s)[(0, 0)];
        let pfb = g.feedback(&h, 1.0).unwrap().eval(s)[(0, 0)];
        assert!((ser - gs * hs).norm() < 1e-15);
        assert!((par - (gs + hs)).norm() < 1e-15);
        assert!((fb - gs / (1.0 + gs * hs)).norm() < 1e-15);
        assert!((pfb - gs / (1.0 - gs * hs)).norm() < 1e-15);
        let k = g.scale_output(4.0).eval(s)[(0, 0)];
        assert!((k - 4.0 * gs).norm() < 1e-15);
    }

    #[test]
    fn feedback_with_feedthrough_and_ill_posed_loop() {
        // G = (s+2)/(s+1) (D = 1), unity negative feedback: G/(1+G) = (s+2)/(2s+3).
        let g = tf(&[1.0, 2.0], &[1.0, 1.0]);
        let one = Ss::siso_gain(1.0, Continuous).unwrap();
        let cl = g.feedback(&one, -1.0).unwrap();
        let s = Complex64::new(0.0, 5.0);
        assert!((cl.eval(s)[(0, 0)] - (s + 2.0) / (2.0 * s + 3.0)).norm() < 1e-15);
        assert_eq!(cl.poles().unwrap()[0], Complex64::new(-1.5, 0.0));
        let minus = Ss::siso_gain(-1.0, Continuous).unwrap();
        assert!(one.feedback(&minus, 1.0).is_ok()); // 1 - (+1)(-1)(1) = 2: well posed
        assert!(matches!(
            one.feedback(&one, 1.0),
            Err(LtiError::Singular { .. })
        ));
    }

    #[test]
    fn dimension_and_timebase_errors() {
        let g = tf(&[1.0], &[1.0, 1.0]);
        let two = Ss::static_gain(DMatrix::from_element(1, 2, 1.0), Continuous).unwrap();
        assert!(two.series(&g).is_ok()); // 2 inputs -> 1 output -> g
        assert!(matches!(
            g.series(&two),
            Err(LtiError::DimensionMismatch { .. })
        ));
        assert!(g.parallel(&two).is_err());
        assert!(g.feedback(&two, -1.0).is_err());
        let d1 = Ss::siso_gain(1.0, Discrete::new(1e-3).unwrap()).unwrap();
        let d2 = Ss::siso_gain(1.0, Discrete::new(2e-3).unwrap()).unwrap();
        assert!(matches!(
            d1.series(&d2),
            Err(LtiError::TimebaseMismatch { .. })
        ));
    }
}
