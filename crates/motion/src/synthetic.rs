//! The seeded stochastic ground motion: Clough–Penzien filtered white noise under a
//! Saragoni–Hart envelope.
//!
//! # Model
//! 1. **White noise.** w_k ~ N(0, 1), k = 0 … N−1, from [`NormalStream`] (ChaCha20 + polar
//!    Box–Muller with a portable logarithm), seeded by `seed`.
//! 2. **Kanai–Tajimi filter** (the soil column as a linear oscillator of frequency f_g and damping
//!    ζ_g; its absolute acceleration is the ground motion):
//!    H_KT(s) = (2ζ_g ω_g s + ω_g²) / (s² + 2ζ_g ω_g s + ω_g²), ω_g = 2π f_g.
//! 3. **Clough–Penzien high-pass** (removes the unrealistic, drift-producing low-frequency power
//!    of H_KT, whose spectrum is finite at ω = 0):
//!    H_CP(s) = s² / (s² + 2ζ_f ω_f s + ω_f²), ω_f = 2π f_f.
//!    Both are applied as second-order sections discretised by the bilinear (Tustin) transform,
//!    whose frequency warping is below 0.2 % up to 5 Hz at Δt = 0.005 s. The stationary process
//!    then has the power spectral density S(ω) = S₀ |H_KT(jω)|² |H_CP(jω)|².
//! 4. **Envelope** (non-stationary amplitude). The Saragoni–Hart (gamma-type) window in Boore's
//!    (2003) parametrisation: e(t) = a (t/t_η)^b exp(−c t/t_η), with
//!    b = −ε ln η / (1 + ε(ln ε − 1)), c = b/ε, a = (e/ε)^b, so that e reaches 1 at t = ε t_η and
//!    has decayed to η at t = t_η.
//! 5. **Baseline correction** ([`Baseline::DisplacementPolynomial`], order 4: displacement fit
//!    constrained to the final displacement and velocity), so that the ground returns to rest at
//!    its starting position.
//! 6. **Scaling** to the target peak ground acceleration.
//!
//! # The built-in default
//! [`SyntheticParams::default`] with [`DEFAULT_SEED`]: 40 s at Δt = 0.005 s (8001 samples), f_g =
//! 2.0 Hz, ζ_g = 0.4, f_f = 0.5 Hz, ζ_f = 0.6, ε = 0.2, η = 0.05, t_η = 25 s (peak of the envelope
//! at 5 s, 5 % of it at 25 s), displacement baseline correction of order 4, PGA 2.5 m/s² (about
//! the paper's JMA Kobe N-S × 0.3 = 2.475 m/s²).
//!
//! The stationary spectrum of the generated (discrete) process puts 90 % of its power between
//! 0.5 and 5 Hz (1.6 % below, 8.8 % above), peaks at 1.77 Hz, and keeps 14 % of its peak at the
//! structure's first mode (0.39 Hz) and 3.6 % at the bearing's 5.9 Hz: it excites both. These
//! figures come from `scripts/motion_fixtures.py` (`tests/fixtures/psd.json`), and the tests
//! check the generated record against them. The corner f_f = 0.5 Hz was chosen so that the
//! long-period demand resembles the paper's excitation (within the ±120 mm stroke of its
//! actuator): with the default seed the ground displacement peaks at 7.0 cm (Kobe × 0.3: 6.7 cm),
//! the velocity at 0.35 m/s (0.28 m/s), and the 5 %-damped spectral displacement at the first
//! mode is 0.17 m (0.11 m). The record ends at rest at its starting position.
//!
//! # Reference
//! * Kanai K (1957), *Semi-empirical formula for the seismic characteristics of the ground*,
//!   Bull. Earthquake Res. Inst. Univ. Tokyo 35, 309–325; Tajimi H (1960), *A statistical method
//!   of determining the maximum response of a building structure during an earthquake*, Proc. 2nd
//!   WCEE, Tokyo, vol. 2, 781–797.
//! * Clough RW, Penzien J (1975), *Dynamics of Structures*, McGraw-Hill, §25 (filtered
//!   white-noise ground motion).
//! * Saragoni GR, Hart GC (1974), *Simulation of artificial earthquakes*, Earthquake Eng. Struct.
//!   Dyn. 2(3), 249–267.
//! * Boore DM (2003), *Simulation of ground motion using the stochastic method*, Pure Appl.
//!   Geophys. 160, 635–676 (envelope parametrisation).

use crate::error::{MotionError, Result, positive};
use crate::integrate::{Baseline, correct};
use crate::normal::NormalStream;
use crate::record::GroundMotion;

/// The seed of the built-in default motion (the date of the Kobe earthquake, 1995-01-17).
pub const DEFAULT_SEED: u64 = 19_950_117;

/// The time-amplitude envelope of a synthetic motion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Envelope {
    /// Saragoni–Hart window, Boore (2003) parametrisation (see the module documentation).
    SaragoniHart {
        /// ε: fraction of `t_eta` at which the envelope peaks (0 < ε < 1).
        epsilon: f64,
        /// η: value of the envelope at `t_eta` (0 < η < 1).
        eta: f64,
        /// t_η in s.
        t_eta: f64,
    },
    /// Jennings, Housner & Tsai (1968) trapezoid: (t/t₁)² rise, flat to t₂, then exp(−c (t − t₂)).
    Jennings {
        /// End of the rise t₁ in s.
        t1: f64,
        /// End of the strong phase t₂ in s (≥ t₁).
        t2: f64,
        /// Decay rate c in 1/s.
        c: f64,
    },
    /// Stationary (constant 1).
    None,
}

/// The envelope in words, as the source text of a synthetic record states it (stable: names and
/// parameters of the description's keys, no Rust debug text).
impl std::fmt::Display for Envelope {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Envelope::SaragoniHart {
                epsilon,
                eta,
                t_eta,
            } => write!(
                f,
                "Saragoni-Hart envelope (epsilon = {epsilon}, eta = {eta}, t_eta = {t_eta} s)"
            ),
            Envelope::Jennings { t1, t2, c } => write!(
                f,
                "Jennings envelope (t1 = {t1} s, t2 = {t2} s, c = {c} 1/s)"
            ),
            Envelope::None => f.write_str("no envelope (stationary)"),
        }
    }
}

/// An envelope with the constants of its formula computed once, for evaluation at every sample
/// of a record ([`Envelope::at`] goes through it, so the values are the same bit for bit).
#[derive(Debug, Clone, Copy)]
enum Curve {
    /// e(t) = exp(ln a + b ln x − c x), x = t/t_η, ln a = b (1 − ln ε).
    SaragoniHart {
        ln_a: f64,
        b: f64,
        c: f64,
        t_eta: f64,
    },
    /// As [`Envelope::Jennings`].
    Jennings { t1: f64, t2: f64, c: f64 },
    /// Constant 1.
    None,
}

impl Curve {
    fn at(&self, t: f64) -> f64 {
        match *self {
            Curve::SaragoniHart { ln_a, b, c, t_eta } => {
                if t <= 0.0 {
                    return 0.0;
                }
                let x = t / t_eta;
                // a x^b e^{-c x}, evaluated in log form.
                (ln_a + b * x.ln() - c * x).exp()
            }
            Curve::Jennings { t1, t2, c } => {
                if t <= 0.0 {
                    0.0
                } else if t < t1 {
                    (t / t1) * (t / t1)
                } else if t <= t2 {
                    1.0
                } else {
                    (-c * (t - t2)).exp()
                }
            }
            Curve::None => 1.0,
        }
    }
}

impl Envelope {
    /// The envelope value at time `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        self.curve().at(t)
    }

    /// The envelope with its constants computed (b, c and ln a, a = (e/ε)^b, of the
    /// Saragoni–Hart window: see the module documentation).
    fn curve(&self) -> Curve {
        match *self {
            Envelope::SaragoniHart {
                epsilon,
                eta,
                t_eta,
            } => {
                let b = -epsilon * eta.ln() / (1.0 + epsilon * (epsilon.ln() - 1.0));
                Curve::SaragoniHart {
                    ln_a: b * (1.0 - epsilon.ln()),
                    b,
                    c: b / epsilon,
                    t_eta,
                }
            }
            Envelope::Jennings { t1, t2, c } => Curve::Jennings { t1, t2, c },
            Envelope::None => Curve::None,
        }
    }

    fn validate(&self) -> Result<()> {
        match *self {
            Envelope::SaragoniHart {
                epsilon,
                eta,
                t_eta,
            } => {
                for (what, v) in [("envelope epsilon", epsilon), ("envelope eta", eta)] {
                    if !(v > 0.0 && v < 1.0) {
                        return Err(MotionError::InvalidArgument {
                            what,
                            value: v,
                            expected: "a number between 0 and 1 (exclusive)",
                        });
                    }
                }
                positive("envelope t_eta (s)", t_eta)?;
            }
            Envelope::Jennings { t1, t2, c } => {
                positive("envelope t1 (s)", t1)?;
                positive("envelope decay rate c (1/s)", c)?;
                if !(t2 >= t1 && t2.is_finite()) {
                    return Err(MotionError::InvalidArgument {
                        what: "envelope t2 (s)",
                        value: t2,
                        expected: "a finite time >= t1",
                    });
                }
            }
            Envelope::None => {}
        }
        Ok(())
    }
}

/// Parameters of [`synthetic`]. The default is the built-in default motion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SyntheticParams {
    /// Sampling interval Δt in s.
    pub dt: f64,
    /// Duration in s (the record has round(duration/Δt) + 1 samples).
    pub duration: f64,
    /// Kanai–Tajimi (soil) frequency f_g in Hz.
    pub f_g: f64,
    /// Kanai–Tajimi damping ratio ζ_g.
    pub zeta_g: f64,
    /// Clough–Penzien high-pass corner f_f in Hz.
    pub f_f: f64,
    /// Clough–Penzien damping ratio ζ_f.
    pub zeta_f: f64,
    /// Time-amplitude envelope.
    pub envelope: Envelope,
    /// Baseline correction applied before the scaling.
    pub baseline: Baseline,
    /// Target peak ground acceleration in m/s².
    pub pga: f64,
}

impl Default for SyntheticParams {
    fn default() -> Self {
        SyntheticParams {
            dt: 0.005,
            duration: 40.0,
            f_g: 2.0,
            zeta_g: 0.4,
            f_f: 0.5,
            zeta_f: 0.6,
            envelope: Envelope::SaragoniHart {
                epsilon: 0.2,
                eta: 0.05,
                t_eta: 25.0,
            },
            baseline: Baseline::DisplacementPolynomial { order: 4 },
            pga: 2.5,
        }
    }
}

impl SyntheticParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        positive("synthetic dt (s)", self.dt)?;
        positive("synthetic duration (s)", self.duration)?;
        positive("Kanai-Tajimi frequency f_g (Hz)", self.f_g)?;
        positive("Kanai-Tajimi damping zeta_g", self.zeta_g)?;
        positive("Clough-Penzien frequency f_f (Hz)", self.f_f)?;
        positive("Clough-Penzien damping zeta_f", self.zeta_f)?;
        positive("target PGA (m/s²)", self.pga)?;
        let nyquist = 0.5 / self.dt;
        if self.f_g >= nyquist || self.f_f >= nyquist {
            return Err(MotionError::InvalidArgument {
                what: "filter frequency (Hz)",
                value: self.f_g.max(self.f_f),
                expected: "below the Nyquist frequency 1/(2 dt)",
            });
        }
        if self.duration / self.dt > 1e8 {
            return Err(MotionError::InvalidArgument {
                what: "synthetic duration (s)",
                value: self.duration,
                expected: "at most 1e8 samples",
            });
        }
        self.baseline.validate()?;
        self.envelope.validate()
    }

    /// One-sided-shape power spectral density |H_KT(jω)|²·|H_CP(jω)|² of the stationary process
    /// at frequency `f` Hz (dimensionless; multiply by S₀).
    pub fn psd_shape(&self, f: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f;
        let wg = 2.0 * std::f64::consts::PI * self.f_g;
        let wf = 2.0 * std::f64::consts::PI * self.f_f;
        let (w2, wg2, wf2) = (w * w, wg * wg, wf * wf);
        let kt = (wg2 * wg2 + 4.0 * self.zeta_g * self.zeta_g * wg2 * w2)
            / ((wg2 - w2).powi(2) + 4.0 * self.zeta_g * self.zeta_g * wg2 * w2);
        let cp = w2 * w2 / ((wf2 - w2).powi(2) + 4.0 * self.zeta_f * self.zeta_f * wf2 * w2);
        kt * cp
    }
}

/// A second-order section y/x = (n0 + n1 z⁻¹ + n2 z⁻²)/(1 + d1 z⁻¹ + d2 z⁻²), direct form II
/// transposed.
struct Biquad {
    n: [f64; 3],
    d: [f64; 2],
    s: [f64; 2],
}

impl Biquad {
    /// Tustin discretisation of (b2 s² + b1 s + b0)/(s² + a1 s + a0).
    fn tustin(b2: f64, b1: f64, b0: f64, a1: f64, a0: f64, dt: f64) -> Biquad {
        let k = 2.0 / dt;
        let k2 = k * k;
        let d0 = k2 + a1 * k + a0;
        Biquad {
            n: [
                (b2 * k2 + b1 * k + b0) / d0,
                (2.0 * b0 - 2.0 * b2 * k2) / d0,
                (b2 * k2 - b1 * k + b0) / d0,
            ],
            d: [(2.0 * a0 - 2.0 * k2) / d0, (k2 - a1 * k + a0) / d0],
            s: [0.0; 2],
        }
    }

    fn step(&mut self, x: f64) -> f64 {
        let y = self.n[0] * x + self.s[0];
        self.s[0] = self.n[1] * x - self.d[0] * y + self.s[1];
        self.s[1] = self.n[2] * x - self.d[1] * y;
        y
    }
}

/// Generates a synthetic ground motion (see the module documentation), fully determined by
/// `params` and `seed`.
///
/// # Panics
/// Never for parameters that pass [`SyntheticParams::validate`]; invalid parameters are
/// reported by [`try_synthetic`]. This function panics on invalid parameters (a programmer
/// error: use [`try_synthetic`] for parameters that come from users).
pub fn synthetic(params: &SyntheticParams, seed: u64) -> GroundMotion {
    match try_synthetic(params, seed) {
        Ok(g) => g,
        Err(e) => panic!("invalid SyntheticParams: {e}"),
    }
}

/// As [`synthetic`], returning an error for invalid parameters.
pub fn try_synthetic(params: &SyntheticParams, seed: u64) -> Result<GroundMotion> {
    params.validate()?;
    let p = params;
    let n = (p.duration / p.dt).round() as usize + 1;
    let wg = 2.0 * std::f64::consts::PI * p.f_g;
    let wf = 2.0 * std::f64::consts::PI * p.f_f;
    let mut kt = Biquad::tustin(
        0.0,
        2.0 * p.zeta_g * wg,
        wg * wg,
        2.0 * p.zeta_g * wg,
        wg * wg,
        p.dt,
    );
    let mut cp = Biquad::tustin(1.0, 0.0, 0.0, 2.0 * p.zeta_f * wf, wf * wf, p.dt);
    let mut noise = NormalStream::new(seed);
    let envelope = p.envelope.curve();
    let mut acc: Vec<f64> = (0..n)
        .map(|k| {
            let x = cp.step(kt.step(noise.next_normal()));
            x * envelope.at(k as f64 * p.dt)
        })
        .collect();
    acc = correct(&acc, p.dt, p.baseline)?;
    let g = GroundMotion::new(
        "synthetic",
        p.dt,
        acc,
        format!(
            "Clough-Penzien filtered white noise (f_g = {} Hz, zeta_g = {}, f_f = {} Hz, zeta_f = {}), {}, seed {seed}, baseline {}, PGA {} m/s²",
            p.f_g, p.zeta_g, p.f_f, p.zeta_f, p.envelope, p.baseline, p.pga
        ),
    )?;
    g.scaled_to_pga(p.pga).map(|mut s| {
        s.source = g.source.clone();
        s
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_source_text_is_words_not_debug_text() {
        let g = synthetic(&SyntheticParams::default(), DEFAULT_SEED);
        assert_eq!(
            g.source,
            "Clough-Penzien filtered white noise (f_g = 2 Hz, zeta_g = 0.4, f_f = 0.5 Hz, zeta_f = 0.6), \
             Saragoni-Hart envelope (epsilon = 0.2, eta = 0.05, t_eta = 25 s), seed 19950117, \
             baseline displacement polynomial of order 4, PGA 2.5 m/s²"
        );
        let jennings = Envelope::Jennings {
            t1: 2.0,
            t2: 10.0,
            c: 0.3,
        };
        assert_eq!(
            jennings.to_string(),
            "Jennings envelope (t1 = 2 s, t2 = 10 s, c = 0.3 1/s)"
        );
        assert_eq!(Envelope::None.to_string(), "no envelope (stationary)");
        assert_eq!(Baseline::None.to_string(), "none");
        assert_eq!(
            Baseline::Polynomial { order: 2 }.to_string(),
            "velocity polynomial of order 2"
        );
    }

    #[test]
    fn saragoni_hart_peak_and_eta() {
        let e = Envelope::SaragoniHart {
            epsilon: 0.2,
            eta: 0.05,
            t_eta: 25.0,
        };
        assert_relative_eq!(e.at(5.0), 1.0, epsilon = 1e-12);
        assert_relative_eq!(e.at(25.0), 0.05, epsilon = 1e-12);
        assert!(e.at(4.9) < 1.0 && e.at(5.1) < 1.0);
        assert_eq!(e.at(0.0), 0.0);
        let j = Envelope::Jennings {
            t1: 2.0,
            t2: 10.0,
            c: 0.3,
        };
        assert_relative_eq!(j.at(1.0), 0.25);
        assert_eq!(j.at(5.0), 1.0);
        assert_relative_eq!(j.at(12.0), (-0.6f64).exp());
    }

    #[test]
    fn tustin_biquad_matches_analogue_response() {
        // |H_d(e^{jΩ})| = |H(j (2/T) tan(Ω/2))| for the bilinear transform.
        let p = SyntheticParams::default();
        let wg = 2.0 * std::f64::consts::PI * p.f_g;
        let bq = Biquad::tustin(
            0.0,
            2.0 * p.zeta_g * wg,
            wg * wg,
            2.0 * p.zeta_g * wg,
            wg * wg,
            p.dt,
        );
        for f in [0.1, 1.0, 2.0, 5.0, 20.0] {
            let om = 2.0 * std::f64::consts::PI * f * p.dt;
            let z1 = num_c(om);
            let num = add(
                add((bq.n[0], 0.0), mul((bq.n[1], 0.0), z1)),
                mul((bq.n[2], 0.0), mul(z1, z1)),
            );
            let den = add(
                add((1.0, 0.0), mul((bq.d[0], 0.0), z1)),
                mul((bq.d[1], 0.0), mul(z1, z1)),
            );
            let hd =
                (num.0 * num.0 + num.1 * num.1).sqrt() / (den.0 * den.0 + den.1 * den.1).sqrt();
            let fw = (om / 2.0).tan() / (std::f64::consts::PI * p.dt);
            let kt_only = {
                let w = 2.0 * std::f64::consts::PI * fw;
                let (w2, wg2) = (w * w, wg * wg);
                ((wg2 * wg2 + 4.0 * p.zeta_g * p.zeta_g * wg2 * w2)
                    / ((wg2 - w2).powi(2) + 4.0 * p.zeta_g * p.zeta_g * wg2 * w2))
                    .sqrt()
            };
            assert_relative_eq!(hd, kt_only, max_relative = 1e-10);
        }

        fn num_c(om: f64) -> (f64, f64) {
            (om.cos(), -om.sin())
        }
        fn add(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
            (a.0 + b.0, a.1 + b.1)
        }
        fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
            (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
        }
    }

    #[test]
    fn invalid_params_are_reported() {
        let bad = SyntheticParams {
            f_g: 500.0,
            ..SyntheticParams::default()
        };
        assert!(try_synthetic(&bad, 1).is_err());
        let bad = SyntheticParams {
            envelope: Envelope::SaragoniHart {
                epsilon: 1.5,
                eta: 0.05,
                t_eta: 25.0,
            },
            ..SyntheticParams::default()
        };
        assert!(try_synthetic(&bad, 1).is_err());
        let bad = SyntheticParams {
            pga: -1.0,
            ..SyntheticParams::default()
        };
        assert!(try_synthetic(&bad, 1).is_err());
    }
}
