//! Zero-pole-gain form, `Zpk<T> = k·∏(x - zᵢ)/∏(x - pⱼ)`.

use std::fmt;

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::balance::balance_state_space;
use crate::conjugate::{RootGroup, canonicalize, flatten, group_conjugates};
use crate::ops::impl_system_ops;
use crate::pairing::{SectionRoots, pair_sections};
use crate::{Continuous, Discrete, LtiError, Method, Poly, Ss, Tf, Timebase};

/// A SISO transfer function in zero-pole-gain form `k·∏(x - zᵢ)/∏(x - pⱼ)` (`x = s` or `z`).
///
/// `k` is the ratio of the leading coefficients, so [`Zpk::to_tf`] gives
/// `num = k·∏(x - zᵢ)`, `den = ∏(x - pⱼ)`. Zeros and poles are validated to be closed under
/// complex conjugation (pairs within a relative 1e-10 are snapped to exact conjugates).
///
/// Products, quotients and inverses are **exact** (root lists are concatenated; no polynomial
/// is expanded), so this is the representation that keeps precision for high-order controllers
/// whose poles sit near `s = 0`. Sums and feedback need the roots of a new numerator
/// (respectively denominator) polynomial; the other roots are kept exactly.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Zpk<T: Timebase = Continuous> {
    zeros: Vec<Complex64>,
    poles: Vec<Complex64>,
    k: f64,
    tb: T,
}

/// Multiplicity-aware removal of exact matches: returns `(common, a - common, b - common)`.
fn split_common(
    a: &[Complex64],
    b: &[Complex64],
) -> (Vec<Complex64>, Vec<Complex64>, Vec<Complex64>) {
    let mut used = vec![false; b.len()];
    let mut common = Vec::new();
    let mut ra = Vec::new();
    for x in a {
        match (0..b.len()).find(|&j| !used[j] && b[j] == *x) {
            Some(j) => {
                used[j] = true;
                common.push(*x);
            }
            None => ra.push(*x),
        }
    }
    let rb = b
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(x, _)| *x)
        .collect();
    (common, ra, rb)
}

/// `a + b`, where a coefficient at either end that cancels to rounding level is an exact zero.
///
/// Two terms of equal relative degree with opposite leading coefficients, or with a common factor
/// `x`, cancel in exact arithmetic; in floating point a residue of the order of the rounding of the
/// two terms would remain and become a spurious root near infinity (or near 0). A coefficient whose
/// magnitude is below `16 ε` of the sum of the two terms' magnitudes at that power is such a residue.
fn cancelled_sum(a: &Poly, b: &Poly) -> Poly {
    let (ca, cb) = (a.coeffs(), b.coeffs());
    let len = ca.len().max(cb.len());
    let mut sum = vec![0.0; len];
    let mut size = vec![0.0; len];
    for (c, off) in [(ca, len - ca.len()), (cb, len - cb.len())] {
        for (i, v) in c.iter().enumerate() {
            sum[off + i] += v;
            size[off + i] += v.abs();
        }
    }
    let rounding = 16.0 * f64::EPSILON;
    for i in [0, len - 1] {
        if sum[i] != 0.0 && sum[i].abs() <= rounding * size[i] {
            sum[i] = 0.0;
        }
    }
    // Leading zeros may now expose further residues.
    let mut start = 0;
    while start + 1 < len && sum[start] == 0.0 {
        start += 1;
        if sum[start].abs() <= rounding * size[start] {
            sum[start] = 0.0;
        }
    }
    Poly::from_vec(sum)
}

/// `∏(x - rᵢ)` for a conjugate-closed root list (internal: already canonical).
fn poly_of(roots: &[Complex64]) -> Poly {
    match group_conjugates(roots, "roots") {
        Ok(g) => Poly::from_groups(&g),
        // Canonical lists always group; fall back to the complex product's real part.
        Err(_) => {
            let mut c = vec![Complex64::new(1.0, 0.0)];
            for r in roots {
                let mut n = vec![Complex64::new(0.0, 0.0); c.len() + 1];
                for (i, ci) in c.iter().enumerate() {
                    n[i] += ci;
                    n[i + 1] -= ci * r;
                }
                c = n;
            }
            Poly::from_vec(c.iter().map(|z| z.re).collect())
        }
    }
}

impl<T: Timebase> Zpk<T> {
    /// `k·∏(x - zeros)/∏(x - poles)`. Errors: non-finite values, root sets that are not closed
    /// under conjugation, invalid sample time.
    pub fn new(
        zeros: Vec<Complex64>,
        poles: Vec<Complex64>,
        k: f64,
        tb: T,
    ) -> Result<Self, LtiError> {
        tb.validate()?;
        LtiError::check_finite("Zpk::new: gain", k)?;
        let zeros = canonicalize(&zeros, "Zpk::new: zeros")?;
        let poles = canonicalize(&poles, "Zpk::new: poles")?;
        Ok(Zpk {
            zeros,
            poles,
            k,
            tb,
        })
    }

    /// From real zeros and poles.
    pub fn from_real(zeros: &[f64], poles: &[f64], k: f64, tb: T) -> Result<Self, LtiError> {
        let c = |v: &[f64]| v.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        Self::new(c(zeros), c(poles), k, tb)
    }

    /// Internal constructor for canonical root lists.
    pub(crate) fn new_unchecked(
        zeros: Vec<Complex64>,
        poles: Vec<Complex64>,
        k: f64,
        tb: T,
    ) -> Self {
        Zpk {
            zeros,
            poles,
            k,
            tb,
        }
    }

    /// The constant `k`.
    pub fn constant(k: f64, tb: T) -> Result<Self, LtiError> {
        Self::new(vec![], vec![], k, tb)
    }

    /// The zeros (conjugate-closed).
    pub fn zeros(&self) -> &[Complex64] {
        &self.zeros
    }

    /// The poles (conjugate-closed).
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// The gain `k` (ratio of leading coefficients).
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The gain `k` (same as [`Zpk::k`]).
    pub fn gain(&self) -> f64 {
        self.k
    }

    /// The timebase.
    pub fn timebase(&self) -> T {
        self.tb
    }

    /// `deg(den) - deg(num)` = number of poles minus number of zeros.
    pub fn relative_degree(&self) -> i64 {
        self.poles.len() as i64 - self.zeros.len() as i64
    }

    /// At most as many zeros as poles.
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }

    /// Fewer zeros than poles.
    pub fn is_strictly_proper(&self) -> bool {
        self.relative_degree() > 0
    }

    /// `Ok` if proper, otherwise [`LtiError::Improper`] naming `what` and the degrees.
    pub fn require_proper(&self, what: &str) -> Result<(), LtiError> {
        LtiError::check_proper(what, self.zeros.len(), self.poles.len())
    }

    /// Value at a complex point, as the product of the factors (interleaved to avoid
    /// overflow). At a pole the result is not finite.
    pub fn eval(&self, x: Complex64) -> Complex64 {
        let mut acc = Complex64::new(self.k, 0.0);
        let n = self.zeros.len().max(self.poles.len());
        for i in 0..n {
            if let Some(z) = self.zeros.get(i) {
                acc *= x - z;
            }
            if let Some(p) = self.poles.get(i) {
                acc /= x - p;
            }
        }
        acc
    }

    /// Frequency response at angular frequencies `w` (rad/s).
    pub fn freq_response(&self, w: &[f64]) -> Vec<Complex64> {
        w.iter()
            .map(|&wi| self.eval(self.tb.frequency_point(wi)))
            .collect()
    }

    /// Value at zero frequency (`s = 0` or `z = 1`). Poles and zeros exactly at that point are
    /// counted: more poles give `±inf` (sign of the limit from the right), more zeros give 0.
    pub fn dc_gain(&self) -> f64 {
        if self.k == 0.0 {
            return 0.0;
        }
        let x0 = Complex64::new(self.tb.dc_point(), 0.0);
        let (zs, zr): (Vec<_>, Vec<_>) = self.zeros.iter().partition(|z| **z == x0);
        let (ps, pr): (Vec<_>, Vec<_>) = self.poles.iter().partition(|p| **p == x0);
        let rest = Zpk::new_unchecked(
            zr.into_iter().copied().collect(),
            pr.into_iter().copied().collect(),
            self.k,
            self.tb,
        );
        let v = rest.eval(x0).re;
        match zs.len().cmp(&ps.len()) {
            std::cmp::Ordering::Equal => v,
            std::cmp::Ordering::Greater => 0.0,
            std::cmp::Ordering::Less => f64::INFINITY * v.signum(),
        }
    }

    /// The expanded polynomial form `k·∏(x - zᵢ) / ∏(x - pⱼ)`.
    pub fn to_tf(&self) -> Tf<T> {
        let num = poly_of(&self.zeros).scale(self.k);
        let den = poly_of(&self.poles);
        Tf::new_unchecked(num, den, self.tb)
    }

    /// From a transfer function: roots of numerator and denominator (see [`Poly::roots`]),
    /// `k` = ratio of leading coefficients. The zero transfer function gives `k = 0` and no
    /// zeros.
    pub fn from_tf(tf: &Tf<T>) -> Self {
        let den = tf.den();
        let num = tf.num();
        let poles = den.roots();
        if num.is_zero() {
            return Zpk::new_unchecked(vec![], poles, 0.0, tf.timebase());
        }
        let zeros = num.roots();
        Zpk::new_unchecked(zeros, poles, num.leading() / den.leading(), tf.timebase())
    }

    /// Cancels pole/zero pairs that agree within the relative tolerance `tol`
    /// (`|z - p| <= tol·max(|z|, |p|)`; identical values always cancel, also with `tol = 0`).
    /// Conjugate pairs cancel together; a complex pair can also cancel two real roots that both
    /// match it. The gain is unchanged.
    pub fn minreal(&self, tol: f64) -> Self {
        // The root lists are conjugate-closed by construction; if grouping ever failed, cancel
        // nothing rather than lose roots.
        let (Ok(zg), Ok(pg)) = (
            group_conjugates(&self.zeros, "zeros"),
            group_conjugates(&self.poles, "poles"),
        ) else {
            return self.clone();
        };
        let close =
            |a: Complex64, b: Complex64| a == b || (a - b).norm() <= tol * a.norm().max(b.norm());
        let mut zkeep = vec![true; zg.len()];
        let mut pkeep = vec![true; pg.len()];
        // Same kind (real–real, pair–pair), nearest first.
        for (i, z) in zg.iter().enumerate() {
            let mut best: Option<(usize, f64)> = None;
            for (j, p) in pg.iter().enumerate() {
                if !pkeep[j] || std::mem::discriminant(z) != std::mem::discriminant(p) {
                    continue;
                }
                let d = (z.root() - p.root()).norm();
                if close(z.root(), p.root()) && best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((j, d));
                }
            }
            if let Some((j, _)) = best {
                zkeep[i] = false;
                pkeep[j] = false;
            }
        }
        // A pair against two real roots that both match it.
        let cross = |pairs: &[RootGroup], pk: &mut [bool], reals: &[RootGroup], rk: &mut [bool]| {
            for (j, p) in pairs.iter().enumerate() {
                if !pk[j] || !matches!(p, RootGroup::Pair(_)) {
                    continue;
                }
                let m: Vec<usize> = reals
                    .iter()
                    .enumerate()
                    .filter(|(i, r)| {
                        rk[*i] && matches!(r, RootGroup::Real(_)) && close(r.root(), p.root())
                    })
                    .map(|(i, _)| i)
                    .take(2)
                    .collect();
                if m.len() == 2 {
                    pk[j] = false;
                    rk[m[0]] = false;
                    rk[m[1]] = false;
                }
            }
        };
        cross(&pg, &mut pkeep, &zg, &mut zkeep);
        cross(&zg, &mut zkeep, &pg, &mut pkeep);
        let keep = |g: &[RootGroup], k: &[bool]| -> Vec<RootGroup> {
            g.iter()
                .zip(k)
                .filter(|(_, k)| **k)
                .map(|(g, _)| *g)
                .collect()
        };
        Zpk::new_unchecked(
            flatten(&keep(&zg, &zkeep)),
            flatten(&keep(&pg, &pkeep)),
            self.k,
            self.tb,
        )
    }

    /// `self · other` (exact: root lists concatenated).
    pub fn checked_mul(&self, other: &Self) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Zpk::mul")?;
        let mut z = self.zeros.clone();
        z.extend_from_slice(&other.zeros);
        let mut p = self.poles.clone();
        p.extend_from_slice(&other.poles);
        Ok(Zpk::new_unchecked(z, p, self.k * other.k, tb))
    }

    /// `self / other` (exact); error if `other` is zero.
    pub fn checked_div(&self, other: &Self) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Zpk::div")?;
        let inv = other.inv()?;
        let mut z = self.zeros.clone();
        z.extend_from_slice(&inv.zeros);
        let mut p = self.poles.clone();
        p.extend_from_slice(&inv.poles);
        Ok(Zpk::new_unchecked(z, p, self.k * inv.k, tb))
    }

    /// `1 / self` (exact); error for `k = 0`.
    pub fn inv(&self) -> Result<Self, LtiError> {
        if self.k == 0.0 {
            return Err(LtiError::ZeroTransferFunction {
                what: "Zpk::inv".into(),
            });
        }
        Ok(Zpk::new_unchecked(
            self.poles.clone(),
            self.zeros.clone(),
            1.0 / self.k,
            self.tb,
        ))
    }

    /// `self + other`. Poles stay exact (common poles, compared exactly, are kept once); the
    /// zeros are the roots of the new numerator polynomial.
    pub fn checked_add(&self, other: &Self) -> Result<Self, LtiError> {
        self.add_signed(other, 1.0, "Zpk::add")
    }

    /// `self - other` (see [`Zpk::checked_add`]).
    pub fn checked_sub(&self, other: &Self) -> Result<Self, LtiError> {
        self.add_signed(other, -1.0, "Zpk::sub")
    }

    fn add_signed(&self, other: &Self, sign: f64, what: &str) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, what)?;
        let (common, ra, rb) = split_common(&self.poles, &other.poles);
        let n1 = &poly_of(&self.zeros).scale(self.k) * &poly_of(&rb);
        let n2 = &poly_of(&other.zeros).scale(other.k * sign) * &poly_of(&ra);
        let num = cancelled_sum(&n1, &n2);
        let mut poles = common;
        poles.extend(ra);
        poles.extend(rb);
        if num.is_zero() {
            return Ok(Zpk::new_unchecked(vec![], poles, 0.0, tb));
        }
        Ok(Zpk::new_unchecked(num.roots(), poles, num.leading(), tb))
    }

    /// `self / (1 - sign·self·other)` (`sign = -1.0`: negative feedback). The zeros of `self`
    /// and the poles of `other` stay exact; the poles are the roots of the closed-loop
    /// characteristic polynomial.
    ///
    /// # Panics
    /// If both are discrete with different sample times; see [`Zpk::checked_feedback`].
    pub fn feedback(&self, other: &Self, sign: f64) -> Self {
        match self.checked_feedback(other, sign) {
            Ok(v) => v,
            Err(e) => {
                panic!("Zpk::feedback: {e} (use checked_feedback to handle this as an error)")
            }
        }
    }

    /// [`Zpk::feedback`] returning an error on a timebase mismatch.
    pub fn checked_feedback(&self, other: &Self, sign: f64) -> Result<Self, LtiError> {
        let tb = self.tb.common(&other.tb, "Zpk::feedback")?;
        let dg = poly_of(&self.poles);
        let dh = poly_of(&other.poles);
        let ng = poly_of(&self.zeros);
        let nh = poly_of(&other.zeros);
        let den = &(&dg * &dh) - &(&(&ng * &nh) * (sign * self.k * other.k));
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator {
                what: "Zpk::feedback (1 - sign·G·H is identically zero)".into(),
            });
        }
        let mut zeros = self.zeros.clone();
        zeros.extend_from_slice(&other.poles);
        Ok(Zpk::new_unchecked(
            zeros,
            den.roots(),
            self.k / den.leading(),
            tb,
        ))
    }

    /// `c · self`.
    pub fn scale(&self, c: f64) -> Self {
        Zpk::new_unchecked(self.zeros.clone(), self.poles.clone(), self.k * c, self.tb)
    }

    pub(crate) fn negated(&self) -> Self {
        self.scale(-1.0)
    }

    /// A state-space realisation as a cascade of real first- and second-order sections (each
    /// complex pole pair its own section, real poles paired, zeros assigned to the nearest
    /// poles), connected in series, followed by a diagonal power-of-two balancing. The state
    /// matrix is block lower-triangular with the poles in its diagonal blocks, which is far
    /// better conditioned than a companion form. Requires a proper system.
    pub fn to_ss(&self) -> Result<Ss<T>, LtiError> {
        self.require_proper("Zpk::to_ss")?;
        let pg = group_conjugates(&self.poles, "poles")?;
        let zg = group_conjugates(&self.zeros, "zeros")?;
        // Ordering: poles closest to instability last (damping ratio in continuous time,
        // distance to the unit circle in discrete time).
        let discrete = self.tb.is_discrete();
        let badness = |p: Complex64| {
            if discrete {
                (1.0 - p.norm()).abs()
            } else {
                let m = p.norm();
                if m == 0.0 { 0.0 } else { p.re.abs() / m }
            }
        };
        let sections = pair_sections(&pg, &zg, badness);
        let n = self.poles.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        let mut d = 1.0;
        let mut off = 0;
        for sec in &sections {
            // Section: H(s) = D + C (sI - A)^-1 B with a numerator of degree <= pole count.
            let (den, np) = match sec.poles {
                SectionRoots::One(i) => (Poly::new(&[1.0, -pg[i].root().re]), 1),
                SectionRoots::TwoReal(i, j) => (
                    Poly::from_real_roots(&[pg[i].root().re, pg[j].root().re]),
                    2,
                ),
                SectionRoots::Pair(i) => (Poly::from_groups(&[pg[i]]), 2),
                SectionRoots::None => continue,
            };
            let num = match sec.zeros {
                SectionRoots::None => Poly::one(),
                SectionRoots::One(i) => Poly::new(&[1.0, -zg[i].root().re]),
                SectionRoots::TwoReal(i, j) => {
                    Poly::from_real_roots(&[zg[i].root().re, zg[j].root().re])
                }
                SectionRoots::Pair(i) => Poly::from_groups(&[zg[i]]),
            };
            // Companion realisation of the section (monic den).
            let dc = den.coeffs();
            let mut nn = vec![0.0; np + 1];
            let nc = num.coeffs();
            nn[np + 1 - nc.len()..].copy_from_slice(nc);
            let sd = nn[0];
            let mut sa = DMatrix::zeros(np, np);
            let mut sc = DMatrix::zeros(1, np);
            for j in 0..np {
                sa[(0, j)] = -dc[j + 1];
                sc[(0, j)] = nn[j + 1] - sd * dc[j + 1];
            }
            if np == 2 {
                sa[(1, 0)] = 1.0;
            }
            // Series connection: new input = previous output y = c x + d u.
            for i in 0..np {
                for j in 0..np {
                    a[(off + i, off + j)] = sa[(i, j)];
                }
            }
            // B of the section is e1: the section is driven by y_prev = c·x + d·u.
            for j in 0..off {
                a[(off, j)] = c[(0, j)];
            }
            b[(off, 0)] = d;
            // Output: y = sc·x_sec + sd·y_prev.
            for j in 0..off {
                c[(0, j)] *= sd;
            }
            for j in 0..np {
                c[(0, off + j)] = sc[(0, j)];
            }
            d *= sd;
            off += np;
        }
        // Overall gain on the output.
        for j in 0..n {
            c[(0, j)] *= self.k;
        }
        d *= self.k;
        balance_state_space(&mut a, &mut b, &mut c);
        Ss::new(a, b, c, DMatrix::from_element(1, 1, d), self.tb)
    }
}

impl Zpk<Continuous> {
    /// Discretises with sample time `ts` (s).
    ///
    /// - [`Method::Tustin`] / [`Method::TustinPrewarp`]: **pole by pole**: each pole and zero
    ///   maps to `(c + r)/(c - r)`, the `n_p - n_z` zeros at infinity become zeros at `z = -1`
    ///   (poles at `z = -1` for an improper system) and the gain is the exact
    ///   `k_d = k·∏(c - zᵢ)/∏(c - pⱼ)`, so that `H_d(z) = H(c·(z - 1)/(z + 1))` identically.
    ///   A pole or zero at `s = c` is an error.
    /// - [`Method::Zoh`]: poles map exactly to `e^{pT}`; zeros and gain come from the
    ///   zero-order-hold state-space model ([`Zpk::to_ss`], [`Ss::sample`], [`Ss::to_zpk`],
    ///   which finds the zeros in the variable `w = z - 1`). Requires a proper system.
    ///
    /// # Reference
    /// A. Tustin (1947), "A method of analysing the behaviour of linear systems in terms of time
    /// series", *Journal of the IEE* 94(IIA), 130–142; G. F. Franklin, J. D. Powell and
    /// M. L. Workman (1998), *Digital Control of Dynamic Systems*, 3rd ed., §6.3.
    pub fn sample(&self, ts: f64, method: Method) -> Result<Zpk<Discrete>, LtiError> {
        let tb = Discrete::new(ts)?;
        match method.tustin_c(ts)? {
            Some(c) => {
                let map = |r: Complex64, kind: &str| -> Result<Complex64, LtiError> {
                    if r == Complex64::new(c, 0.0) {
                        return Err(LtiError::TustinSingular {
                            what: "Zpk::sample".into(),
                            kind: kind.into(),
                            root: r,
                            c,
                        });
                    }
                    Ok((c + r) / (c - r))
                };
                let mut zeros = Vec::with_capacity(self.zeros.len().max(self.poles.len()));
                let mut poles = Vec::with_capacity(zeros.capacity());
                for z in &self.zeros {
                    zeros.push(map(*z, "zero")?);
                }
                for p in &self.poles {
                    poles.push(map(*p, "pole")?);
                }
                let minus_one = Complex64::new(-1.0, 0.0);
                for _ in self.zeros.len()..self.poles.len() {
                    zeros.push(minus_one);
                }
                for _ in self.poles.len()..self.zeros.len() {
                    poles.push(minus_one);
                }
                let kd = tustin_gain(self.k, &self.zeros, &self.poles, c);
                Ok(Zpk::new_unchecked(zeros, poles, kd, tb))
            }
            None => {
                self.require_proper("Zpk::sample (zero-order hold)")?;
                let poles: Vec<Complex64> = self.poles.iter().map(|p| (p * ts).exp()).collect();
                let poles = canonicalize(&poles, "poles")?;
                let d = self.to_ss()?.sample(ts, Method::Zoh)?.to_zpk()?;
                Ok(Zpk::new_unchecked(d.zeros().to_vec(), poles, d.k(), tb))
            }
        }
    }
}

/// `k·∏(c - zᵢ)/∏(c - pⱼ)` with the factors interleaved (no overflow for high orders).
pub(crate) fn tustin_gain(k: f64, zeros: &[Complex64], poles: &[Complex64], c: f64) -> f64 {
    let mut acc = Complex64::new(k, 0.0);
    let n = zeros.len().max(poles.len());
    for i in 0..n {
        if let Some(z) = zeros.get(i) {
            acc *= c - z;
        }
        if let Some(p) = poles.get(i) {
            acc /= c - p;
        }
    }
    acc.re
}

impl Zpk<Discrete> {
    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        self.tb.ts
    }
}

impl<T: Timebase> fmt::Display for Zpk<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.tb.variable();
        let factors = |f: &mut fmt::Formatter<'_>, r: &[Complex64]| -> fmt::Result {
            if r.is_empty() {
                return write!(f, "1");
            }
            for (i, x) in r.iter().enumerate() {
                if i > 0 {
                    write!(f, " ")?;
                }
                write!(f, "({v} - ({x}))")?;
            }
            Ok(())
        };
        write!(f, "{} · ", self.k)?;
        factors(f, &self.zeros)?;
        write!(f, " / ")?;
        factors(f, &self.poles)?;
        if let Some(ts) = self.tb.ts() {
            write!(f, " [ts = {ts} s]")?;
        }
        Ok(())
    }
}

impl_system_ops!(Zpk);

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    /// A lightly damped pair, an integrator and a real zero: `7 (s+3) / (s ((s+0.2)² + 25))`, the
    /// system the Tustin tests discretise.
    pub(crate) fn resonant_integrator() -> Zpk<Continuous> {
        Zpk::new(
            vec![c(-3.0, 0.0)],
            vec![c(-0.2, 5.0), c(-0.2, -5.0), c(0.0, 0.0)],
            7.0,
            Continuous,
        )
        .unwrap()
    }

    fn close(a: Complex64, b: Complex64, tol: f64) -> bool {
        (a - b).norm() <= tol * b.norm().max(1.0)
    }

    #[test]
    fn validation() {
        assert!(Zpk::new(vec![c(1.0, 1.0)], vec![], 1.0, Continuous).is_err());
        assert!(Zpk::new(vec![], vec![c(-1.0, 2.0), c(-1.0, -2.0)], 1.0, Continuous).is_ok());
        assert!(Zpk::new(vec![], vec![], f64::NAN, Continuous).is_err());
        assert!(Zpk::<Discrete>::new(vec![], vec![], 1.0, Discrete { ts: -1.0 }).is_err());
    }

    #[test]
    fn exact_products_and_inverse() {
        let a = Zpk::from_real(&[-1.0], &[-2.0, -3.0], 2.0, Continuous).unwrap();
        let b = Zpk::from_real(&[-4.0], &[0.0], 0.5, Continuous).unwrap();
        let p = &a * &b;
        assert_eq!(p.zeros().len(), 2);
        assert_eq!(p.poles().len(), 3);
        assert_eq!(p.k(), 1.0);
        let q = &p / &b;
        // Exact: b's roots are appended, then cancel exactly with tol = 0.
        let m = q.minreal(0.0);
        assert_eq!(m.zeros(), a.zeros());
        assert_eq!(m.poles(), a.poles());
        assert_eq!(m.k(), a.k());
        assert!(Zpk::constant(0.0, Continuous).unwrap().inv().is_err());
    }

    #[test]
    fn tf_round_trip_and_eval() {
        let z = Zpk::new(
            vec![c(-0.5, 0.0)],
            vec![c(-1.0, 3.0), c(-1.0, -3.0), c(-2.0, 0.0)],
            4.0,
            Continuous,
        )
        .unwrap();
        let t = z.to_tf();
        assert_eq!(t.num().coeffs(), &[4.0, 2.0]);
        let s = c(0.3, 0.7);
        assert!(close(t.eval(s), z.eval(s), 1e-14));
        let back = Zpk::from_tf(&t);
        assert!(close(back.eval(s), z.eval(s), 1e-13));
        assert_eq!(back.k(), 4.0);
    }

    #[test]
    fn dc_gain_counts_roots_at_dc() {
        let i = Zpk::from_real(&[-1.0], &[0.0, -2.0], 3.0, Continuous).unwrap();
        assert_eq!(i.dc_gain(), f64::INFINITY);
        let d = Zpk::from_real(&[0.0], &[-2.0], 3.0, Continuous).unwrap();
        assert_eq!(d.dc_gain(), 0.0);
        let g = Zpk::from_real(&[-1.0], &[-2.0], 3.0, Continuous).unwrap();
        assert_eq!(g.dc_gain(), 1.5);
        let dd = Zpk::from_real(&[], &[1.0, 1.0], -1.0, Discrete { ts: 0.1 }).unwrap();
        assert_eq!(dd.dc_gain(), f64::NEG_INFINITY);
    }

    #[test]
    fn sum_keeps_common_poles_exact() {
        let a = Zpk::from_real(&[], &[-1.0, -2.0], 1.0, Continuous).unwrap();
        let b = Zpk::from_real(&[-3.0], &[-1.0, -2.0], 2.0, Continuous).unwrap();
        let s = &a + &b;
        assert_eq!(s.poles().len(), 2);
        let x = c(0.1, 2.0);
        assert!(close(s.eval(x), a.eval(x) + b.eval(x), 1e-14));
        let d = &a - &a;
        assert_eq!(d.k(), 0.0);
    }

    #[test]
    fn sums_that_cancel_leave_no_spurious_roots() {
        // Equal relative degree, opposite gains that differ by rounding (0.1 + 0.2 vs 0.3): the
        // leading coefficient cancels in exact arithmetic.
        let a = Zpk::new(
            vec![c(-7.3, 0.0)],
            vec![c(-0.3, 45.0), c(-0.3, -45.0)],
            0.1 + 0.2,
            Continuous,
        )
        .unwrap();
        let b = Zpk::new(
            vec![c(-1.1, 0.0)],
            vec![c(-2.0, 0.0), c(-61.0, 0.0)],
            -0.3,
            Continuous,
        )
        .unwrap();
        let s = &a + &b;
        assert!(s.zeros().iter().all(|z| z.norm() < 1e4), "{:?}", s.zeros());
        for x in [c(0.0, 1.0), c(-0.5, 30.0), c(2.0, 300.0)] {
            assert!(close(s.eval(x), a.eval(x) + b.eval(x), 1e-12), "{x}");
        }
    }

    #[test]
    fn feedback_identity() {
        let g = Zpk::from_real(&[-1.0], &[0.0, -5.0], 10.0, Continuous).unwrap();
        let h = Zpk::from_real(&[], &[-20.0], 20.0, Continuous).unwrap();
        let f = g.feedback(&h, -1.0);
        let x = c(0.4, 1.1);
        let expect = g.eval(x) / (1.0 + g.eval(x) * h.eval(x));
        assert!(close(f.eval(x), expect, 1e-13));
    }

    #[test]
    fn tustin_pole_by_pole_is_a_substitution() {
        let z = resonant_integrator();
        let ts = 0.01;
        let d = z.sample(ts, Method::Tustin).unwrap();
        assert_eq!(d.zeros().len(), 3);
        assert!(d.zeros().iter().filter(|x| **x == c(-1.0, 0.0)).count() == 2);
        assert!(d.poles().contains(&c(1.0, 0.0)));
        for w in [0.3, 2.0, 40.0] {
            let zz = Complex64::from_polar(1.0, w * ts);
            let s = (2.0 / ts) * (zz - 1.0) / (zz + 1.0);
            assert!(close(d.eval(zz), z.eval(s), 1e-11), "w = {w}");
        }
        let bad = Zpk::from_real(&[], &[200.0], 1.0, Continuous).unwrap();
        assert!(bad.sample(0.01, Method::Tustin).is_err());
    }

    #[test]
    fn zoh_first_order_pole() {
        let a = 3.0;
        let g = Zpk::from_real(&[], &[-a], a, Continuous).unwrap();
        let ts = 0.05;
        let d = g.sample(ts, Method::Zoh).unwrap();
        let e = (-a * ts).exp();
        assert_eq!(d.poles(), &[c(e, 0.0)]);
        assert!(d.zeros().is_empty());
        assert!((d.k() - (1.0 - e)).abs() < 1e-14);
    }

    #[test]
    fn cascade_realisation_matches() {
        let z = Zpk::new(
            vec![c(-1.0, 2.0), c(-1.0, -2.0), c(-7.0, 0.0)],
            vec![
                c(-0.1, 3.0),
                c(-0.1, -3.0),
                c(-2.0, 0.0),
                c(-4.0, 0.0),
                c(0.0, 0.0),
            ],
            2.5,
            Continuous,
        )
        .unwrap();
        let ss = z.to_ss().unwrap();
        for w in [0.1, 1.0, 3.0, 10.0] {
            let s = c(0.0, w);
            let h = ss.eval(s)[(0, 0)];
            assert!(close(h, z.eval(s), 1e-12), "w = {w}: {h} vs {}", z.eval(s));
        }
    }
}
