//! Cascade of second-order sections in the δ-operator transposed direct form.

use num_complex::Complex64;

use super::DiscreteFilter;
use crate::conjugate::{RootGroup, group_conjugates};
use crate::pairing::{SectionRoots, pair_sections};
use crate::zpk::tustin_gain;
use crate::{Continuous, Discrete, LtiError, Tf, Zpk, tustin_constant};

/// A root of a section as its position `z` (for pairing) and its distance `η = 1 - z` from
/// `z = 1` (for the coefficients), computed without cancellation where possible.
#[derive(Debug, Clone, Copy)]
enum Eta {
    Real(f64),
    Pair(Complex64),
}

#[derive(Debug, Clone, Copy)]
struct DeltaRoot {
    key: RootGroup,
    eta: Eta,
}

/// One section in the δ operator `w = z - 1`:
/// `H(w) = (b0·w² + c1·w + c2) / (w² + a1·w + a2)`.
/// First-order sections are stored multiplied through by `w` (`a2 = c2 = 0`, state `s2 ≡ 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b0: f64,
    c1: f64,
    c2: f64,
    a1: f64,
    a2: f64,
    first_order: bool,
    /// Feedthrough from the filter input to this section's input.
    d_in: f64,
    /// Feedthrough from the filter input to this section's output (`b0·d_in`).
    d_out: f64,
    s1: f64,
    s2: f64,
}

/// A cascade of first- and second-order sections, each realised in the δ-operator transposed
/// direct form (the accurate realisation for poles near `z = 1`; see the [module
/// documentation](crate::filter)).
///
/// With `w = z - 1` (the forward difference), a section
/// `H = (b0·w² + c1·w + c2)/(w² + a1·w + a2)` is run as
///
/// ```text
/// y      = b0·u + s1
/// s1[k+1] = s1[k] + (c1·u - a1·y + s2[k])
/// s2[k+1] = s2[k] + (c2·u - a2·y)
/// ```
///
/// For a pole pair `p, p̄` the denominator coefficients are `a1 = 2·Re(1 - p)`,
/// `a2 = |1 - p|²` (and likewise for zeros), computed from `η = 1 - p` directly. A double pole
/// at `z = 1` has `a1 = a2 = 0` exactly: the section is a pair of exact accumulators.
///
/// `step` costs about ten floating-point operations per section and allocates nothing. The
/// output is computed as `free_response() + feedthrough()·x` (bit for bit).
///
/// # Reference
/// R. H. Middleton and G. C. Goodwin (1990), *Digital Control and Estimation: A Unified
/// Approach*, Prentice-Hall, ch. 2–3 (δ operator); L. B. Jackson (1970), "Roundoff-noise
/// analysis for fixed-point digital filters realized in cascade or parallel form", *IEEE Trans.
/// Audio Electroacoustics* 18(2), 107–122; A. Tustin (1947), *Journal of the IEE* 94(IIA).
#[derive(Debug, Clone, PartialEq)]
pub struct SosFilter {
    sections: Vec<Section>,
    d: f64,
    ts: f64,
}

impl SosFilter {
    /// Builds the cascade from a discrete zero-pole-gain model: each complex pole pair gets its
    /// own section, real poles are paired (nearest first), zeros go to the nearest poles, the
    /// sections whose poles are closest to the unit circle come last (as scipy's
    /// `zpk2sos(pairing='nearest')`, but without padding roots at the origin: missing zeros
    /// are zeros at infinity, i.e. a section numerator with `b0 = 0`). The coefficients use
    /// `η = 1 - p` computed from the given `z`-plane roots. Errors: more zeros than poles
    /// (non-causal).
    ///
    /// For a controller designed in continuous time use [`SosFilter::tustin`], which computes
    /// `η` from the continuous roots without the rounding of `p` near 1.
    pub fn from_zpk(zpk: &Zpk<Discrete>) -> Result<Self, LtiError> {
        zpk.require_proper("SosFilter::from_zpk")?;
        let conv = |roots: &[Complex64], what: &str| -> Result<Vec<DeltaRoot>, LtiError> {
            Ok(group_conjugates(roots, what)?
                .into_iter()
                .map(|g| DeltaRoot {
                    key: g,
                    eta: match g {
                        RootGroup::Real(r) => Eta::Real(1.0 - r),
                        RootGroup::Pair(z) => Eta::Pair(Complex64::new(1.0, 0.0) - z),
                    },
                })
                .collect())
        };
        let poles = conv(zpk.poles(), "SosFilter::from_zpk: poles")?;
        let zeros = conv(zpk.zeros(), "SosFilter::from_zpk: zeros")?;
        Ok(Self::build(&poles, &zeros, zpk.k(), zpk.ts()))
    }

    /// Builds the cascade from a discrete transfer function (through [`Tf::to_zpk`]: the roots
    /// of expanded polynomials, so prefer [`SosFilter::from_zpk`] or [`SosFilter::tustin`]).
    pub fn from_tf(tf: &Tf<Discrete>) -> Result<Self, LtiError> {
        tf.require_proper("SosFilter::from_tf")?;
        Self::from_zpk(&tf.to_zpk())
    }

    /// Discretises a continuous zero-pole-gain model with the Tustin (bilinear) transform
    /// **pole by pole** and builds the cascade: each continuous pole `s` maps to
    /// `z = (c + s)/(c - s)` with `η = 1 - z = -2s/(c - s)` computed directly; the
    /// `n_p - n_z` zeros at infinity become zeros at `z = -1` (`η = 2`); the gain is the exact
    /// `k·∏(c - zᵢ)/∏(c - pⱼ)`. Here `c = 2/ts`, or `c = w/tan(w·ts/2)` with pre-warping at
    /// `prewarp = Some(w)` rad/s.
    ///
    /// Errors: an improper model (the error names the relative degree), an invalid sample time
    /// or pre-warping frequency, a pole or zero at `s = c`.
    ///
    /// # Reference
    /// A. Tustin (1947), "A method of analysing the behaviour of linear systems in terms of
    /// time series", *Journal of the IEE* 94(IIA), 130–142; R. H. Middleton and G. C. Goodwin
    /// (1990), *Digital Control and Estimation: A Unified Approach*, Prentice-Hall.
    pub fn tustin(zpk: &Zpk<Continuous>, ts: f64, prewarp: Option<f64>) -> Result<Self, LtiError> {
        zpk.require_proper("SosFilter::tustin")?;
        let c = tustin_constant(ts, prewarp)?;
        let conv = |roots: &[Complex64], kind: &str| -> Result<Vec<DeltaRoot>, LtiError> {
            let groups = group_conjugates(roots, kind)?;
            let mut out = Vec::with_capacity(groups.len());
            for g in groups {
                let s = g.root();
                let den = c - s;
                if den == Complex64::new(0.0, 0.0) {
                    return Err(LtiError::TustinSingular {
                        what: "SosFilter::tustin".into(),
                        kind: kind.into(),
                        root: s,
                        c,
                    });
                }
                let z = (c + s) / den;
                let eta = -2.0 * s / den;
                out.push(match g {
                    RootGroup::Real(_) => DeltaRoot {
                        key: RootGroup::Real(z.re),
                        eta: Eta::Real(eta.re),
                    },
                    RootGroup::Pair(_) => DeltaRoot {
                        key: RootGroup::Pair(z),
                        eta: Eta::Pair(eta),
                    },
                });
            }
            Ok(out)
        };
        let poles = conv(zpk.poles(), "pole")?;
        let mut zeros = conv(zpk.zeros(), "zero")?;
        for _ in zpk.zeros().len()..zpk.poles().len() {
            zeros.push(DeltaRoot {
                key: RootGroup::Real(-1.0),
                eta: Eta::Real(2.0),
            });
        }
        let kd = tustin_gain(zpk.k(), zpk.zeros(), zpk.poles(), c);
        Ok(Self::build(&poles, &zeros, kd, ts))
    }

    fn build(poles: &[DeltaRoot], zeros: &[DeltaRoot], gain: f64, ts: f64) -> Self {
        let pk: Vec<RootGroup> = poles.iter().map(|r| r.key).collect();
        let zk: Vec<RootGroup> = zeros.iter().map(|r| r.key).collect();
        let badness = |z: Complex64| (1.0 - z.norm()).abs();
        let plan = pair_sections(&pk, &zk, badness);
        let eta_r = |v: &[DeltaRoot], i: usize| match v[i].eta {
            Eta::Real(e) => e,
            Eta::Pair(e) => e.re,
        };
        let quad = |v: &[DeltaRoot], i: usize| match v[i].eta {
            Eta::Pair(e) => (2.0 * e.re, e.norm_sqr()),
            Eta::Real(e) => (2.0 * e, e * e),
        };
        let mut sections = Vec::with_capacity(plan.len());
        let mut d_in = 1.0;
        for (idx, sec) in plan.iter().enumerate() {
            let g = if idx == 0 { gain } else { 1.0 };
            let (first_order, a1, a2) = match sec.poles {
                SectionRoots::One(i) => (true, eta_r(poles, i), 0.0),
                SectionRoots::TwoReal(i, j) => {
                    let (e1, e2) = (eta_r(poles, i), eta_r(poles, j));
                    (false, e1 + e2, e1 * e2)
                }
                SectionRoots::Pair(i) => {
                    let (a1, a2) = quad(poles, i);
                    (false, a1, a2)
                }
                SectionRoots::None => continue,
            };
            // Numerator in w, of the same (padded) order as the denominator.
            let (b0, c1, c2) = if first_order {
                match sec.zeros {
                    SectionRoots::One(i) => (1.0, eta_r(zeros, i), 0.0),
                    _ => (0.0, 1.0, 0.0),
                }
            } else {
                match sec.zeros {
                    SectionRoots::None => (0.0, 0.0, 1.0),
                    SectionRoots::One(i) => (0.0, 1.0, eta_r(zeros, i)),
                    SectionRoots::TwoReal(i, j) => {
                        let (e1, e2) = (eta_r(zeros, i), eta_r(zeros, j));
                        (1.0, e1 + e2, e1 * e2)
                    }
                    SectionRoots::Pair(i) => {
                        let (q1, q2) = quad(zeros, i);
                        (1.0, q1, q2)
                    }
                }
            };
            let (b0, c1, c2) = (g * b0, g * c1, g * c2);
            let d_out = b0 * d_in;
            sections.push(Section {
                b0,
                c1,
                c2,
                a1,
                a2,
                first_order,
                d_in,
                d_out,
                s1: 0.0,
                s2: 0.0,
            });
            d_in = d_out;
        }
        let d = if sections.is_empty() { gain } else { d_in };
        SosFilter { sections, d, ts }
    }

    /// The sections in scipy's `sos` layout `[b0, b1, b2, 1, a1, a2]` (coefficients of `z⁰`,
    /// `z⁻¹`, `z⁻²`), overall gain folded into the first section; a first-order section is
    /// `[b0, b1, 0, 1, a1, 0]`. A pure gain gives one section `[k, 0, 0, 1, 0, 0]`. (These are
    /// converted from the δ-form coefficients the filter actually runs.)
    pub fn sections(&self) -> Vec<[f64; 6]> {
        if self.sections.is_empty() {
            return vec![[self.d, 0.0, 0.0, 1.0, 0.0, 0.0]];
        }
        self.sections
            .iter()
            .map(|s| {
                if s.first_order {
                    // (b0 w + c1)/(w + a1) with w = z - 1.
                    [s.b0, s.c1 - s.b0, 0.0, 1.0, s.a1 - 1.0, 0.0]
                } else {
                    [
                        s.b0,
                        s.c1 - 2.0 * s.b0,
                        s.b0 - s.c1 + s.c2,
                        1.0,
                        s.a1 - 2.0,
                        1.0 - s.a1 + s.a2,
                    ]
                }
            })
            .collect()
    }

    /// The δ-form coefficients `[b0, c1, c2, a1, a2]` of each section
    /// (`H = (b0·w² + c1·w + c2)/(w² + a1·w + a2)`, `w = z - 1`; a first-order section is
    /// `(b0·w + c1)/(w + a1)` and reported as `[b0, c1, 0, a1, 0]`).
    pub fn delta_sections(&self) -> Vec<[f64; 5]> {
        self.sections
            .iter()
            .map(|s| [s.b0, s.c1, s.c2, s.a1, s.a2])
            .collect()
    }

    /// Number of sections.
    pub fn n_sections(&self) -> usize {
        self.sections.len()
    }

    /// Filter order (number of poles).
    pub fn order(&self) -> usize {
        self.sections
            .iter()
            .map(|s| if s.first_order { 1 } else { 2 })
            .sum()
    }

    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// The internal state `[s1, s2]` of every section (for inspection and tests).
    pub fn state(&self) -> Vec<[f64; 2]> {
        self.sections.iter().map(|s| [s.s1, s.s2]).collect()
    }
}

impl DiscreteFilter for SosFilter {
    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        let mut f = 0.0;
        for s in self.sections.iter_mut() {
            let u = f + s.d_in * x;
            let fo = s.b0 * f + s.s1;
            let y = fo + s.d_out * x;
            s.s1 += s.c1 * u - s.a1 * y + s.s2;
            s.s2 += s.c2 * u - s.a2 * y;
            f = fo;
        }
        f + self.d * x
    }

    fn reset(&mut self) {
        for s in self.sections.iter_mut() {
            s.s1 = 0.0;
            s.s2 = 0.0;
        }
    }

    #[inline]
    fn feedthrough(&self) -> f64 {
        self.d
    }

    #[inline]
    fn free_response(&self) -> f64 {
        let mut f = 0.0;
        for s in &self.sections {
            f = s.b0 * f + s.s1;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Method, Poly};

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    /// Reference: a direct-form recursion of the (well-conditioned, low-order) expanded TF.
    fn direct(tf: &Tf<Discrete>, x: &[f64]) -> Vec<f64> {
        let t = tf.normalize();
        let n = t.den().degree();
        let mut b = vec![0.0; n + 1];
        let nc = t.num().coeffs();
        b[n + 1 - nc.len()..].copy_from_slice(nc);
        let a = t.den().coeffs();
        let mut y = vec![0.0; x.len()];
        for k in 0..x.len() {
            let mut acc = 0.0;
            for i in 0..=n {
                if k >= i {
                    acc += b[i] * x[k - i];
                }
                if i > 0 && k >= i {
                    acc -= a[i] * y[k - i];
                }
            }
            y[k] = acc;
        }
        y
    }

    #[test]
    fn matches_low_order_direct_form() {
        let z = Zpk::new(
            vec![c(-0.5, 0.0), c(0.2, 0.3), c(0.2, -0.3)],
            vec![c(0.6, 0.5), c(0.6, -0.5), c(0.3, 0.0), c(-0.4, 0.0)],
            0.7,
            Discrete { ts: 0.1 },
        )
        .unwrap();
        let mut f = SosFilter::from_zpk(&z).unwrap();
        assert_eq!(f.order(), 4);
        assert_eq!(f.n_sections(), 2);
        let x: Vec<f64> = (0..200)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * 0.1)
            .collect();
        let y = f.run(&x);
        let yr = direct(&z.to_tf(), &x);
        for (a, b) in y.iter().zip(&yr) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        // Strictly proper: no feedthrough.
        assert_eq!(f.feedthrough(), 0.0);
        f.reset();
        assert!(f.state().iter().all(|s| s[0] == 0.0 && s[1] == 0.0));
    }

    #[test]
    fn sections_layout_reproduces_response() {
        let z = Zpk::new(
            vec![c(0.9, 0.0)],
            vec![c(0.95, 0.1), c(0.95, -0.1), c(0.5, 0.0)],
            2.0,
            Discrete { ts: 0.01 },
        )
        .unwrap();
        let f = SosFilter::from_zpk(&z).unwrap();
        let secs = f.sections();
        let zz = Complex64::from_polar(1.0, 0.3);
        let mut h = c(1.0, 0.0);
        for s in &secs {
            let zi = 1.0 / zz;
            h *= (s[0] + s[1] * zi + s[2] * zi * zi) / (s[3] + s[4] * zi + s[5] * zi * zi);
        }
        let e = z.eval(zz);
        assert!((h - e).norm() < 1e-12 * e.norm(), "{h} vs {e}");
    }

    #[test]
    fn pure_gain_and_step_identity() {
        let g = Zpk::constant(3.0, Discrete { ts: 1e-3 }).unwrap();
        let mut f = SosFilter::from_zpk(&g).unwrap();
        assert_eq!(f.sections(), vec![[3.0, 0.0, 0.0, 1.0, 0.0, 0.0]]);
        assert_eq!(f.step(2.0), 6.0);
        let h = Zpk::from_real(&[-2.0], &[-1.0, 0.0, 0.0], 5.0, Continuous).unwrap();
        let mut f = SosFilter::tustin(&h, 1e-3, None).unwrap();
        for k in 0..100 {
            let x = (k as f64 * 0.37).sin();
            let pred = f.free_response() + f.feedthrough() * x;
            assert_eq!(f.step(x), pred);
        }
    }

    #[test]
    fn tustin_equals_pole_by_pole_substitution() {
        let h = crate::zpk::tests::resonant_integrator();
        let ts = 0.01;
        let f = SosFilter::tustin(&h, ts, None).unwrap();
        let d = h.sample(ts, Method::Tustin).unwrap();
        let zz = Complex64::from_polar(1.0, 0.7);
        let mut v = c(1.0, 0.0);
        for s in f.sections() {
            let zi = 1.0 / zz;
            v *= (s[0] + s[1] * zi + s[2] * zi * zi) / (s[3] + s[4] * zi + s[5] * zi * zi);
        }
        assert!((v - d.eval(zz)).norm() < 1e-12 * v.norm());
        // The integrator pole is exactly at z = 1: a1 coefficient of its section in the δ form
        // is exactly the other pole's η (0 contribution from the integrator).
        assert!(
            f.delta_sections()
                .iter()
                .any(|s| s[4] == 0.0 && s[3] != 0.0 || s[3] == 0.0)
        );
    }

    #[test]
    fn prewarped_tustin_is_exact_at_the_prewarp_frequency() {
        let h = Zpk::new(
            vec![c(-1.0, 0.0)],
            vec![c(-0.3, 20.0), c(-0.3, -20.0)],
            400.0,
            Continuous,
        )
        .unwrap();
        let ts = 0.02;
        let w = 20.0;
        let f = SosFilter::tustin(&h, ts, Some(w)).unwrap();
        let zz = Complex64::from_polar(1.0, w * ts);
        let zi = 1.0 / zz;
        let mut v = c(1.0, 0.0);
        for s in f.sections() {
            v *= (s[0] + s[1] * zi + s[2] * zi * zi) / (s[3] + s[4] * zi + s[5] * zi * zi);
        }
        let want = h.eval(c(0.0, w));
        assert!((v - want).norm() < 1e-10 * want.norm(), "{v} vs {want}");
        assert!(SosFilter::tustin(&h, ts, Some(1000.0)).is_err());
    }

    #[test]
    fn from_zpk_with_zeros_at_infinity_is_a_delay() {
        // 1/z: one pole at the origin, no zero -> y[k] = x[k-1].
        let d = Zpk::new(vec![], vec![c(0.0, 0.0)], 1.0, Discrete { ts: 0.1 }).unwrap();
        let mut f = SosFilter::from_zpk(&d).unwrap();
        assert_eq!(f.sections(), vec![[0.0, 1.0, 0.0, 1.0, 0.0, 0.0]]);
        assert_eq!(f.feedthrough(), 0.0);
        let y = f.run(&[1.0, 2.0, 3.0]);
        assert_eq!(y, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn errors() {
        let improper = Zpk::from_real(&[-1.0, -2.0], &[-3.0], 1.0, Continuous).unwrap();
        let e = SosFilter::tustin(&improper, 1e-3, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("relative degree -1"), "{e}");
        let at_c = Zpk::from_real(&[], &[2000.0], 1.0, Continuous).unwrap();
        assert!(matches!(
            SosFilter::tustin(&at_c, 1e-3, None),
            Err(LtiError::TustinSingular { .. })
        ));
        assert!(SosFilter::tustin(&Zpk::constant(1.0, Continuous).unwrap(), 0.0, None).is_err());
        let tf = Tf::discrete(&[1.0, 0.0, 0.0], &[1.0, -0.5], 0.1).unwrap();
        assert!(SosFilter::from_tf(&tf).is_err());
        let ok = Tf::new(
            Poly::new(&[1.0]),
            Poly::new(&[1.0, -0.5]),
            Discrete { ts: 0.1 },
        )
        .unwrap();
        assert!(SosFilter::from_tf(&ok).is_ok());
    }
}
