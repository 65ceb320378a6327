//! Closed-loop poles of a delay loop with the delay replaced by its Padé approximant.
//!
//! The loop `L(s) = L₀(s) W(s) e^{−sτ}` is realised in state space — `L₀` as a cascade of first-
//! and second-order sections ([`Zpk::to_ss`]), each delay of `W` and the delay `τ` by its `[n/n]`
//! Padé approximant — and closed with unity negative feedback; the poles are the eigenvalues of
//! the closed-loop state matrix (balanced Hessenberg QR). This never expands the characteristic
//! polynomial, whose coefficients would span dozens of orders of magnitude (a double pole at the
//! origin beside Padé poles at `|s| ≈ 2n/τ`). Every state of every block is kept, so hidden modes
//! (exact pole/zero cancellations in `L₀`) appear among the eigenvalues.
//!
//! # Reference
//! Padé, H. (1892), *Sur la représentation approchée d'une fonction par des fractions
//! rationnelles*, Ann. Sci. Éc. Norm. Sup. 9, 3–93; Golub, G. H., Van Loan, C. F. (2013), *Matrix
//! Computations*, 4th ed., §7.5 (the QR algorithm).

use dss_lti::{Continuous, Ss, Zpk, pade};
use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::error::{AnalysisError, Result};
use crate::loops::DelayLoop;

/// Realisation of a proper transfer function (cascade of sections; a static gain has no state).
pub fn realise(z: &Zpk<Continuous>) -> Result<Ss> {
    if z.poles().is_empty() {
        return Ok(Ss::siso_gain(z.gain(), Continuous)?);
    }
    Ok(z.to_ss()?)
}

/// `Σ wᵢ Gᵢ` (parallel connection of the weighted SISO models, states in order).
pub fn weighted_sum(parts: &[(f64, Ss)]) -> Result<Ss> {
    let mut sum: Option<Ss> = None;
    for (w, s) in parts {
        let term = s.scale_output(*w);
        sum = Some(match sum {
            None => term,
            Some(acc) => acc.parallel(&term)?,
        });
    }
    Ok(match sum {
        Some(s) => s,
        None => Ss::siso_gain(0.0, Continuous)?,
    })
}

/// State matrix of the unity negative feedback loop `u = −y` of the SISO model `sys`:
/// `A − b cᵀ/(1 + d)` ([`Ss::feedback`] with the unit gain).
pub fn closed_loop(sys: &Ss) -> Result<DMatrix<f64>> {
    let den = 1.0 + sys.d()[(0, 0)];
    if den.abs() < 1e-12 {
        return Err(AnalysisError::Numerical(format!(
            "the loop is ill-posed: 1 + L(∞) = {den:e} (the loop's direct feed-through is −1)"
        )));
    }
    let cl = sys.feedback(&Ss::siso_gain(1.0, Continuous)?, -1.0)?;
    Ok(cl.a().clone())
}

/// The `[n/n]` Padé approximant of `e^{−sτ}` as a state-space model (identity for `τ = 0` or
/// `n = 0`). Its roots are computed for `τ = 1` and scaled, so that the polynomial coefficients never
/// span `τ^{−n}`.
pub fn pade_sys(tau: f64, order: usize) -> Result<Ss> {
    if tau == 0.0 || order == 0 {
        return Ok(Ss::siso_gain(1.0, Continuous)?);
    }
    if !(tau.is_finite() && tau > 0.0) {
        return Err(AnalysisError::option(
            "delay",
            format!("must be a non-negative time (s), got {tau}"),
        ));
    }
    let unit = pade(1.0, order)?.to_zpk();
    let sc = |v: &[Complex64]| v.iter().map(|r| r / tau).collect::<Vec<_>>();
    let z = Zpk::new(sc(unit.zeros()), sc(unit.poles()), unit.gain(), Continuous)?;
    realise(&z)
}

/// Eigenvalues of a real matrix (balanced Hessenberg QR), dominant first.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    let n = a.nrows();
    if n == 0 {
        return Ok(vec![]);
    }
    let ss = Ss::new(
        a.clone(),
        DMatrix::zeros(n, 1),
        DMatrix::zeros(1, n),
        DMatrix::zeros(1, 1),
        Continuous,
    )?;
    let mut p = ss.poles()?;
    sort_dominant(&mut p);
    Ok(p)
}

/// Sort poles with the largest real part first (then by |imaginary part|, positive first).
pub fn sort_dominant(p: &mut [Complex64]) {
    p.sort_by(|x, y| {
        y.re.total_cmp(&x.re)
            .then(x.im.abs().total_cmp(&y.im.abs()))
            .then(y.im.total_cmp(&x.im))
    });
}

/// Realisation of the loop `L₀ W_Padé e^{−sτ}_Padé` (open, at delay `tau`).
pub fn loop_sys(lp: &DelayLoop, tau: f64, order: usize) -> Result<Ss> {
    let mut g = realise(&lp.l0)?;
    if let Some(fir) = &lp.fir {
        let parts = fir
            .weights
            .iter()
            .enumerate()
            .map(|(j, w)| Ok((*w, pade_sys(j as f64 * fir.ts, order)?)))
            .collect::<Result<Vec<_>>>()?;
        g = g.series(&weighted_sum(&parts)?)?;
    }
    Ok(g.series(&pade_sys(tau, order)?)?)
}

/// Closed-loop poles of `lp` at delay `tau` with Padé order `order`, dominant first.
pub fn closed_loop_poles(lp: &DelayLoop, tau: f64, order: usize) -> Result<Vec<Complex64>> {
    eigenvalues(&closed_loop(&loop_sys(lp, tau, order)?)?)
}

/// Largest real part of the closed-loop poles (the spectral abscissa), 1/s.
pub fn spectral_abscissa(lp: &DelayLoop, tau: f64, order: usize) -> Result<f64> {
    Ok(closed_loop_poles(lp, tau, order)?
        .first()
        .map_or(f64::NEG_INFINITY, |p| p.re))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_sys_is_an_all_pass_with_the_delay_phase() {
        let tau = 0.006;
        let p = pade_sys(tau, 8).unwrap();
        assert_eq!(p.n_states(), 8);
        for w in [1.0, 50.0, 300.0] {
            let h = p.eval(Complex64::new(0.0, w))[(0, 0)];
            let want = Complex64::from_polar(1.0, -w * tau);
            assert!((h.norm() - 1.0).abs() < 1e-10);
            if w * tau < 2.0 {
                assert!((h - want).norm() < 1e-8, "{w}: {h} vs {want}");
            }
        }
    }
}
