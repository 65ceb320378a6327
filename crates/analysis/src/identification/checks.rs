//! What an identification must satisfy before its result is written: fit bands inside the
//! record's frequency range, and physically possible parameters fitted to coherent data.
//!
//! * **Bands.** `0 ≤ lo < hi < f_N`, with `f_N = 1/(2T)` the Nyquist frequency of the record: a
//!   band that reaches `f_N` holds bins where the sampled spectra carry no information (at `f_N`
//!   itself the FFT bin is real) and where the model's phase wraps.
//! * **Transfer system.** `K`, `a`, `τ` finite; `K > 0`, `τ ≥ 0`; the corner `a/2π` within
//!   [`CORNER_DECADES`] decades of the band — outside, the band sees a pure gain or a pure
//!   integrator and does not determine `a` (a fit that drifts to `a → 0` or `a → ∞` ends there);
//!   a servo-valve stage with a positive frequency and damping.
//! * **Specimen.** `m_p > 0`, `c_p ≥ 0`, `k_p > 0`, so that its natural frequency is real.
//! * **Coherence.** The median coherence over each fit band at least [`MIN_COHERENCE`]: below, the
//!   output is mostly noise (or the columns belong to different tests), and the weighted fit
//!   follows the noise. The paper's white-noise test has `γ² > 0.99` in 0.5–20 Hz.
//!
//! A result that fails any of these is refused with an error that says which value and why,
//! instead of being written into `identified.toml`.

use crate::error::{AnalysisError, Result};
use crate::plant::LinearSpecimen;

use super::fit::TransferParams;

/// The lowest median coherence accepted over a fit band.
pub const MIN_COHERENCE: f64 = 0.5;

/// How many decades outside the transfer band the fitted corner `a/2π` may lie.
pub const CORNER_DECADES: f64 = 2.0;

/// Checks a fit band `(lo, hi)` in Hz against the record's sample time `ts`; `key` names the
/// option in the error.
pub fn check_band(key: &str, band: (f64, f64), ts: f64) -> Result<()> {
    let (lo, hi) = band;
    let nyquist = 0.5 / ts;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(AnalysisError::option(
            key,
            format!("{lo}:{hi} Hz is not a band; expected lo:hi with 0 ≤ lo < hi"),
        ));
    }
    if hi >= nyquist {
        return Err(AnalysisError::option(
            key,
            format!(
                "{lo}:{hi} Hz reaches the record's Nyquist frequency {nyquist} Hz (sample time {ts} s); \
                 the band must end below it (e.g. {lo}:{})",
                (0.8 * nyquist).floor()
            ),
        ));
    }
    Ok(())
}

fn refuse(msg: String) -> AnalysisError {
    AnalysisError::Numerical(format!("identification refused (nothing written): {msg}"))
}

/// Checks the fitted transfer system over `band` (Hz).
pub fn check_transfer(p: &TransferParams, band: (f64, f64)) -> Result<()> {
    let values = [("static gain", p.gain), ("a", p.a), ("τ", p.tau)];
    if let Some((what, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
        return Err(refuse(format!(
            "the transfer-system fit gives {what} = {v}; the record does not determine it"
        )));
    }
    if p.gain <= 0.0 {
        return Err(refuse(format!(
            "the transfer-system fit gives a static gain of {}; a rig that follows its command has a positive gain",
            p.gain
        )));
    }
    if p.tau < 0.0 {
        return Err(refuse(format!(
            "the transfer-system fit gives a negative delay τ = {} ms",
            1e3 * p.tau
        )));
    }
    let corner = p.a / (2.0 * std::f64::consts::PI);
    let span = 10f64.powf(CORNER_DECADES);
    let lo = band.0.max(1e-3);
    if !(corner >= lo / span && corner <= band.1 * span) {
        return Err(refuse(format!(
            "the transfer-system fit gives a = {} 1/s (corner {corner:.3e} Hz), more than {CORNER_DECADES} decades \
             outside the band {}–{} Hz, which therefore does not determine it; widen the band (--band-transfer) or \
             check the record's u and x_p columns",
            p.a, band.0, band.1
        )));
    }
    if let (Some(f), Some(z)) = (p.valve_hz, p.valve_zeta) {
        if !(f.is_finite() && f > 0.0 && z.is_finite() && z > 0.0) {
            return Err(refuse(format!(
                "the servo-valve fit gives f_v = {f} Hz, ζ_v = {z}; expected positive values"
            )));
        }
    }
    Ok(())
}

/// Checks the fitted specimen.
pub fn check_specimen(s: &LinearSpecimen) -> Result<()> {
    let values = [
        ("m_p", s.mass, "kg"),
        ("c_p", s.damping, "N·s/m"),
        ("k_p", s.stiffness, "N/m"),
    ];
    if let Some((what, v, unit)) = values.iter().find(|(_, v, _)| !v.is_finite()) {
        return Err(refuse(format!(
            "the specimen fit gives {what} = {v} {unit}; the record does not determine it"
        )));
    }
    let mut bad = Vec::new();
    if s.mass <= 0.0 {
        bad.push(format!("m_p = {} kg (must be > 0)", s.mass));
    }
    if s.damping < 0.0 {
        bad.push(format!("c_p = {} N·s/m (must be ≥ 0)", s.damping));
    }
    if s.stiffness <= 0.0 {
        bad.push(format!("k_p = {} N/m (must be > 0)", s.stiffness));
    }
    if !bad.is_empty() {
        return Err(refuse(format!(
            "the specimen fit is not a physical mass–spring–damper: {}; its natural frequency would not be real. \
             Check the sign and units of the f_p and x_p columns, and the band (--band-specimen)",
            bad.join(", ")
        )));
    }
    Ok(())
}

/// Checks the median of `coherence` (the values over a fit band); `what` names the pair and
/// `key` the band's option.
///
/// A band with fewer than 3 bins is left to the fits, whose errors say how many they need.
pub fn check_coherence(what: &str, key: &str, band: (f64, f64), coherence: &[f64]) -> Result<f64> {
    if coherence.len() < 3 {
        return Ok(f64::NAN);
    }
    let mut c: Vec<f64> = coherence.to_vec();
    c.sort_by(f64::total_cmp);
    let median = c.get(c.len() / 2).copied().unwrap_or(f64::NAN);
    if !(median >= MIN_COHERENCE) {
        return Err(refuse(format!(
            "the coherence of {what} over {}–{} Hz has a median of {median:.3}, below {MIN_COHERENCE}: \
             the measurement is mostly noise there, or the columns do not belong together. \
             Raise the excitation, choose another band ({key}) or check the record",
            band.0, band.1
        )));
    }
    Ok(median)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> TransferParams {
        TransferParams {
            gain: 1.0,
            a: 75.0,
            tau: 0.006,
            valve_hz: None,
            valve_zeta: None,
        }
    }

    #[test]
    fn bands_beyond_nyquist_or_inverted_are_refused() {
        assert!(check_band("band-transfer", (0.5, 20.0), 1e-3).is_ok());
        let e = check_band("band-transfer", (0.5, 500.0), 1e-3)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("band-transfer") && e.contains("Nyquist frequency 500 Hz"),
            "{e}"
        );
        for b in [(20.0, 0.5), (f64::NAN, 1.0), (-1.0, 5.0)] {
            assert!(check_band("band-specimen", b, 1e-3).is_err(), "{b:?}");
        }
    }

    #[test]
    fn impossible_parameters_are_refused() {
        assert!(check_transfer(&paper(), (0.5, 20.0)).is_ok());
        for p in [
            TransferParams { a: 1e-9, ..paper() },
            TransferParams {
                a: f64::NAN,
                ..paper()
            },
            TransferParams { a: 1e7, ..paper() },
            TransferParams {
                gain: -1.0,
                ..paper()
            },
            TransferParams {
                tau: -1e-3,
                ..paper()
            },
        ] {
            assert!(check_transfer(&p, (0.5, 20.0)).is_err(), "{p:?}");
        }
        let ok = LinearSpecimen {
            mass: 114.3,
            damping: 354.6,
            stiffness: 158.4e3,
        };
        assert!(check_specimen(&ok).is_ok());
        let e = check_specimen(&LinearSpecimen {
            stiffness: -158.4e3,
            ..ok
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("k_p = -158400 N/m") && e.contains("refused"),
            "{e}"
        );
        assert!(
            check_specimen(&LinearSpecimen {
                mass: f64::NAN,
                ..ok
            })
            .is_err()
        );
        assert!(
            check_coherence(
                "u, x_p",
                "--band-transfer",
                (0.5, 20.0),
                &[0.99, 0.98, 0.97]
            )
            .is_ok()
        );
        let e = check_coherence("u, x_p", "--band-transfer", (0.5, 20.0), &[0.1, 0.2, 0.9])
            .unwrap_err()
            .to_string();
        assert!(e.contains("median of 0.200"), "{e}");
    }
}
