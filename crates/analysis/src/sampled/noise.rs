//! The command's response to the sensors' noise: an H2 norm of the sampled loop.
//!
//! The LVDT's reading is `x_p + n_x`, the load cell's `f_p + n_f`, each error white from sample
//! to sample (the rig's Gaussian noise plus its converter's quantisation). The controller reads
//! `x_p` (in `e = x_n − x_p`), the numerical substructure reads `f_p` (and through `x_n` the
//! controller again): the sampled loop with these two inputs and the command `u` as its output is
//! [`SampledLoop::noise`](super::SampledLoop::noise),
//!
//! ```text
//!   ξ[k+1] = Φ_cl ξ[k] + Γ_n n[k],   u[k] = C_u ξ[k] + D_n n[k],   n = [n_x, n_f].
//! ```
//!
//! For independent white noises of variances `σ_x², σ_f²` per sample the stationary variance of
//! `u` is the squared H2 norm of `H(z) diag(σ_x, σ_f)`:
//!
//! ```text
//!   E[u²] = C_u P C_uᵀ + D_n Σ D_nᵀ,   P = Φ P Φᵀ + Γ_n Σ Γ_nᵀ,   Σ = diag(σ_x², σ_f²),
//! ```
//!
//! `P` the state's covariance, the solution of the discrete Lyapunov equation. It is solved on the
//! minimal realisation of the scaled noise loop ([`dss_lti::Ss::minreal`]: the modes the noise
//! reaches and the command sees), by Smith's doubling ([`dss_lti::dlyap`]: `P ← P + A P Aᵀ, A ← A²`, each step doubles
//! the number of terms of `P = Σ_k A^k Q A^kᵀ`; a mode of modulus `ρ` needs about
//! `log₂(40/(1 − ρ))` steps). Modes on the unit circle that the minimal realisation keeps
//! although they cancel in `u` (the block-form NLSC's Tustin differentiator pole at `z = −1`, a
//! double eigenvalue at `z = 1` split by round-off) are told apart from modes the noise really
//! drives by Lyapunov solves with `A/(1 + ε)` at three shifts (decaying modes move linearly with
//! `ε`, a mode on the circle as `1/ε`), or dropped by a looser reduction whose frequency response
//! is the minimal one's to 1 % ([`REDUCTION_TOLS`]). A mode the noise drives and `u` sees that
//! does not decay makes the variance unbounded:
//! [`command_noise`] returns `None`. The variance of a sensor's error ([`sensor_variance`]) is
//! `noise_std² + Δ²/12`, `Δ` its converter's step (the uniform quantisation error's own variance,
//! Widrow & Kollár ch. 4; the rig clips and quantises the noisy reading, so both add where the
//! noise dithers the quantiser, σ ≳ Δ; for a smaller noise it is an upper bound).
//!
//! # Reference
//! Åström, K. J., Wittenmark, B. (1997), *Computer-Controlled Systems*, 3rd ed., §10.4 (the
//! covariance of a discrete system driven by white noise, the discrete Lyapunov equation);
//! Smith, R. A. (1968), "Matrix equation XA + BX = C", *SIAM J. Appl. Math.* 16(1), 198–201 (the
//! doubling iteration); Zhou, K., Doyle, J. C., Glover, K. (1996), *Robust and Optimal Control*,
//! §4.4 (the H2 norm from the Gramian); Widrow, B., Kollár, I. (2008), *Quantization Noise*,
//! Cambridge University Press, ch. 4 (Δ²/12).

use dss_lti::{Discrete, MINREAL_TOL, Ss, dlyap};
use dss_rig::{RigSpec, SensorSpec};
use nalgebra::DMatrix;

use num_complex::Complex64;

use super::margins::FreqResponse;
use super::{CANCELLED_TOL, OpenLoop, SampledLoop, UNIT_CIRCLE_TOL, judged_radius};
use crate::error::{AnalysisError, Result};

/// The variance per sample of a sensor's reading error (m² or N²): `noise_std² + Δ²/12`,
/// `Δ = 2·range/2^bits` (no quantisation term when `bits = 0`).
pub fn sensor_variance(s: &SensorSpec) -> f64 {
    let q = if s.bits > 0 {
        let step = 2.0 * s.range / 2f64.powi(s.bits as i32);
        step * step / 12.0
    } else {
        0.0
    };
    s.noise_std * s.noise_std + q
}

/// The variances `[σ_x², σ_f²]` of the rig's LVDT (m²) and load cell (N²) ([`sensor_variance`]),
/// in the order of [`SampledLoop::noise`]'s inputs.
pub fn rig_noise_variances(rig: &RigSpec) -> [f64; 2] {
    [
        sensor_variance(&rig.sensors.lvdt),
        sensor_variance(&rig.sensors.load_cell),
    ]
}

/// The stationary variance of the single output of `sys` driven by independent white noises on
/// its inputs of variances `var` (one per input, per sample): `C P Cᵀ + D Σ Dᵀ` on the minimal
/// realisation of `sys` scaled by `diag(√var)`. `None`: a mode the noise reaches and the output
/// sees does not decay (the variance grows without bound).
///
/// # Errors
/// `var` has the wrong length or a negative or non-finite entry; `sys` has more than one output;
/// the minimal realisation or the eigenvalue solver fails.
pub fn output_variance(sys: &Ss<Discrete>, var: &[f64]) -> Result<Option<f64>> {
    if var.len() != sys.n_inputs() || var.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(AnalysisError::option(
            "noise variances",
            format!(
                "expected {} finite variances ≥ 0, got {var:?}",
                sys.n_inputs()
            ),
        ));
    }
    if sys.n_outputs() != 1 {
        return Err(AnalysisError::Unsupported(format!(
            "the output variance of a system with {} outputs (expected one)",
            sys.n_outputs()
        )));
    }
    let scale = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        var.len(),
        var.iter().map(|v| v.sqrt()),
    ));
    let b = sys.b() * &scale;
    let d = sys.d() * &scale;
    let feed = (&d * d.transpose())[(0, 0)];
    if b.iter().all(|v| *v == 0.0) || sys.n_states() == 0 {
        return Ok(Some(feed));
    }
    let scaled = Ss::new(sys.a().clone(), b, sys.c().clone(), d, sys.timebase())?;
    let mut reference = None;
    for tol in REDUCTION_TOLS {
        let m = scaled.minreal(tol)?.sys;
        if m.n_states() == 0 {
            return Ok(Some(feed));
        }
        let poles = crate::pade::eigenvalues(m.a())?;
        let radius = judged_radius(&poles);
        let stable = radius < 1.0 - UNIT_CIRCLE_TOL;
        // Up to CANCELLED_TOL outside: a cancelled pair at z = 1 split by round-off beyond the
        // cluster tolerance (1 ± 1e-5 in the block-form NLSC designed for a perturbed plant);
        // the shifted solves decide whether it cancels (a mode the noise drives breaks their
        // line).
        if !stable && radius <= 1.0 + CANCELLED_TOL {
            if let Some(v) = shifted_variance(&m, &poles)? {
                return Ok(Some(v + feed));
            }
        }
        match &reference {
            None => {
                if !stable {
                    reference = Some(Responses::of(&m)?);
                    continue;
                }
            }
            Some(r) => {
                if !stable || r.mismatch(&Responses::of(&m)?) > MATCH_TOL {
                    continue;
                }
            }
        }
        let q = m.b() * m.b().transpose();
        let Some(p) = dlyap(m.a(), &q) else {
            continue;
        };
        let v = (m.c() * p * m.c().transpose())[(0, 0)] + feed;
        return Ok(v.is_finite().then_some(v.max(0.0)));
    }
    Ok(None)
}

/// The smallest shift `ε` of the shifted Lyapunov solves ([`output_variance`]: modes on the unit
/// circle that cancel in the output).
pub const MIN_SHIFT: f64 = 1e-7;

/// The variance (without the feed-through) of a minimal realisation `m` whose modes on the unit
/// circle are cancelled in its transfer function (their residues are of round-off), from the
/// model with `A/(1 + ε)` at `ε = ε₀, ε₀/2, ε₀/4`, `ε₀ = max(8 s, 4·`[`MIN_SHIFT`]`)` with `s`
/// how far the computed eigenvalues lie outside the circle (a round-off split pair): the decaying
/// modes' share moves linearly with `ε` (by `ε/(1 − ρ)`), so the two smaller shifts extrapolate
/// to `ε = 0` and must predict the largest one's to 1 % of the result; a mode on the circle with a
/// residue `r` adds `r²/(2ε)` (a double one `∝ 1/ε³`), which breaks that line. `None`: it breaks,
/// or a shifted model does not decay. This is how the block-form NLSC's Tustin differentiator
/// pole at `z = −1` and the error loop's double integrator left at `z = 1` are told apart from a
/// mode the noise really drives: the engine's command stays stationary (the tests).
fn shifted_variance(m: &Ss<Discrete>, poles: &[Complex64]) -> Result<Option<f64>> {
    let out = poles.iter().map(|z| z.norm() - 1.0).fold(0.0, f64::max);
    let eps0 = (8.0 * out).max(4.0 * MIN_SHIFT);
    let q = m.b() * m.b().transpose();
    let mut v = [0.0; 3];
    for (i, eps) in [eps0, eps0 / 2.0, eps0 / 4.0].iter().enumerate() {
        let a = m.a() / (1.0 + eps);
        let Some(p) = dlyap(&a, &q) else {
            return Ok(None);
        };
        v[i] = (m.c() * p * m.c().transpose())[(0, 0)];
    }
    let v0 = 2.0 * v[2] - v[1];
    let predicted = 3.0 * v[1] - 2.0 * v[2];
    Ok((v.iter().all(|x| x.is_finite() && *x >= 0.0)
        && v0 >= 0.0
        && (v[0] - predicted).abs() <= 0.01 * v0)
        .then_some(v0))
}

/// The rank tolerances of the minimal realisations tried, in order ([`output_variance`]).
///
/// A mode on the unit circle that the noise's transfer function does not have in exact
/// arithmetic (the block-form NLSC's two realisations of the error loop's double integrator,
/// `K_e`'s and `K_σ̈`'s, leave a double eigenvalue at `z = 1` that the loop does not move and
/// whose modes cancel in `u`) is removed only at a looser tolerance than
/// [`dss_lti::MINREAL_TOL`]: at 4096 Hz round-off splits it into `1 ± 7e-8`, and the staircase
/// at `1e-9` keeps it (with a computed modulus above 1). A reduction is used only when it is
/// stable and its frequency response is that of the minimal realisation at [`dss_lti::MINREAL_TOL`]
/// to [`MATCH_TOL`] (not the full model's: its evaluation is spoilt by the cancelled modes' round-off
/// even away from `z = ±1`, by up to a few per cent on the benchmark's NLSC, the same for every
/// reduction); the first such one decides, none: unbounded.
pub const REDUCTION_TOLS: [f64; 6] = [MINREAL_TOL, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4];

/// The largest difference between a reduction's frequency response and the reference's (the
/// minimal realisation at [`dss_lti::MINREAL_TOL`]) for the reduction to be used, relative to the
/// reference's largest magnitude on the grid over every input: 1 %, about 2 % of the variance at
/// most (on the benchmark's NLSC the stable reductions differ by 2e-4 to 1e-3).
pub const MATCH_TOL: f64 = 1e-2;

/// The responses of each input to the output on a logarithmic grid of 32 frequencies from
/// 1 rad/s to 0.9 of the Nyquist frequency (Hessenberg evaluation, [`FreqResponse`]). Not
/// closer to `z = ±1`: there a realisation that keeps cancelled modes on the circle (the error
/// loop's double integrator at `z = 1`, the block-form NLSC's Tustin differentiator pole at
/// `z = −1`) responds with their residues of round-off, growing as `1/|z − p|²`, `1/|z − p|`,
/// which the stable reductions rightly lack.
struct Responses(Vec<Vec<Complex64>>);

impl Responses {
    fn of(sys: &Ss<Discrete>) -> Result<Self> {
        let ts = sys.ts();
        let nyq = std::f64::consts::PI / ts * 0.9;
        let lo = 1.0_f64;
        let grid: Vec<f64> = (0..32)
            .map(|i| lo * (nyq / lo).powf(i as f64 / 31.0))
            .collect();
        let c = sys.c().row(0).transpose();
        (0..sys.n_inputs())
            .map(|j| {
                let b = sys.b().column(j).into_owned();
                let d = sys.d()[(0, j)];
                if sys.n_states() == 0 {
                    return Ok(vec![Complex64::new(d, 0.0); grid.len()]);
                }
                let fr = FreqResponse::new(&OpenLoop::new(sys.a().clone(), &b, &c, ts)?);
                // FreqResponse evaluates −C(zI − A)⁻¹B (the loop gain's sign).
                Ok(grid.iter().map(|w| d - fr.eval(*w)).collect())
            })
            .collect::<Result<Vec<_>>>()
            .map(Responses)
    }

    /// The largest difference of `other` from `self`, relative to the largest magnitude of
    /// `self` over every input and frequency (the inputs are scaled by their noise, so this
    /// weighs each difference by what it adds to the variance).
    fn mismatch(&self, other: &Responses) -> f64 {
        let scale = self
            .0
            .iter()
            .flatten()
            .fold(0.0_f64, |m, h| m.max(h.norm()));
        let worst = self
            .0
            .iter()
            .flatten()
            .zip(other.0.iter().flatten())
            .map(|(x, y)| (x - y).norm())
            .fold(
                0.0_f64,
                |m, e| if e.is_nan() { f64::INFINITY } else { m.max(e) },
            );
        if scale == 0.0 { worst } else { worst / scale }
    }
}

/// The predicted RMS of the command `u` (m) of the sampled loop `l` under the sensors' noise of
/// variances `var = [σ_x², σ_f²]` ([`rig_noise_variances`]); `None`: unbounded.
///
/// # Errors
/// As [`output_variance`].
pub fn command_noise(l: &SampledLoop, var: [f64; 2]) -> Result<Option<f64>> {
    Ok(output_variance(&l.noise, &var)?.map(f64::sqrt))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ss(a: &[f64], n: usize, b: &[f64], c: &[f64], d: &[f64], m: usize) -> Ss<Discrete> {
        Ss::new(
            DMatrix::from_row_slice(n, n, a),
            DMatrix::from_row_slice(n, m, b),
            DMatrix::from_row_slice(1, n, c),
            DMatrix::from_row_slice(1, m, d),
            Discrete::new(1e-3).unwrap(),
        )
        .unwrap()
    }

    #[test]
    fn a_first_order_loop_has_the_closed_form_variance() {
        // u[k] = c ξ[k] + d n[k], ξ[k+1] = a ξ[k] + b n[k]: E[u²] = σ² (c² b²/(1 − a²) + d²).
        for (a, b, c, d) in [
            (0.9, 1.0, 2.0, 0.5),
            (-0.5, 0.3, 1.0, 0.0),
            (0.999, 1e-3, 1e3, 0.0),
        ] {
            let s = ss(&[a], 1, &[b], &[c], &[d], 1);
            let var = 4e-10;
            let got = output_variance(&s, &[var]).unwrap().unwrap();
            let want = var * (c * c * b * b / (1.0 - a * a) + d * d);
            assert!((got - want).abs() <= 1e-10 * want, "{a}: {got} vs {want}");
        }
    }

    #[test]
    fn a_loop_that_does_not_decay_is_unbounded_and_a_hidden_one_is_not() {
        // An integrator the noise drives and the output sees.
        let s = ss(&[1.0], 1, &[1.0], &[1.0], &[0.0], 1);
        assert_eq!(output_variance(&s, &[1.0]).unwrap(), None);
        // The same integrator unseen by the output beside a decaying mode: only that one counts.
        let s = ss(
            &[1.0, 0.0, 0.0, 0.5],
            2,
            &[1.0, 1.0],
            &[0.0, 1.0],
            &[0.0],
            1,
        );
        let got = output_variance(&s, &[1.0]).unwrap().unwrap();
        assert!((got - 1.0 / 0.75).abs() < 1e-12, "{got}");
        // Independent inputs add.
        let s = ss(&[0.5], 1, &[1.0, 2.0], &[1.0], &[0.0, 1.0], 2);
        let got = output_variance(&s, &[1.0, 0.25]).unwrap().unwrap();
        let want = 1.0 / 0.75 + 0.25 * (4.0 / 0.75 + 1.0);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        assert!(output_variance(&s, &[1.0]).is_err());
        assert!(output_variance(&s, &[1.0, -1.0]).is_err());
    }

    #[test]
    fn quantisation_adds_its_own_variance() {
        let s = SensorSpec {
            range: 0.038,
            bits: 18,
            noise_std: 16e-6,
            offset: 0.0,
        };
        let step = 0.076 / 262_144.0;
        assert!((sensor_variance(&s) - (16e-6f64.powi(2) + step * step / 12.0)).abs() < 1e-24);
        let ideal = SensorSpec {
            bits: 0,
            noise_std: 0.0,
            ..s
        };
        assert_eq!(sensor_variance(&ideal), 0.0);
    }
}
