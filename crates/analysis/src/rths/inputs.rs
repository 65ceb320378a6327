//! The benchmark's four inputs: three records at the benchmark's 0.4 scale and a chirp.

use std::path::{Path, PathBuf};

use crate::error::{AnalysisError, Result};

/// The benchmark's `eq_intensity`: every record is run at 0.4 of its recorded amplitude.
pub const SCALE: f64 = 0.4;
/// The chirp's amplitude (m/s²): a unit chirp at the same intensity 0.4.
pub const CHIRP_AMPLITUDE: f64 = 0.4;
/// The chirp's end frequency (Hz), reached at the end of [`CHIRP_DURATION`].
pub const CHIRP_END_HZ: f64 = 10.0;
/// The chirp's duration (s).
pub const CHIRP_DURATION: f64 = 20.0;

/// One input of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Input {
    /// El Centro (dt 0.02 s).
    Elcentro,
    /// Kobe (dt 0.01 s).
    Kobe,
    /// Morgan Hill (dt 0.005 s).
    MorganHill,
    /// A linear chirp 0 → 10 Hz.
    Chirp,
}

impl Input {
    /// All four, in the benchmark's order.
    pub const ALL: [Input; 4] = [
        Input::Elcentro,
        Input::Kobe,
        Input::MorganHill,
        Input::Chirp,
    ];

    /// The name (as on the command line and in the outputs).
    pub fn name(self) -> &'static str {
        match self {
            Input::Elcentro => "elcentro",
            Input::Kobe => "kobe",
            Input::MorganHill => "morgan-hill",
            Input::Chirp => "chirp",
        }
    }

    /// Parses a name.
    ///
    /// # Errors
    /// An unknown name, listing the known ones.
    pub fn parse(s: &str) -> Result<Input> {
        Input::ALL
            .into_iter()
            .find(|i| i.name() == s)
            .ok_or_else(|| {
                AnalysisError::option(
                    "--inputs",
                    format!("unknown input `{s}`: expected elcentro, kobe, morgan-hill or chirp"),
                )
            })
    }

    /// The record's file in the benchmark's folder (`None` for the chirp).
    pub fn file(self, shared: &Path) -> Option<PathBuf> {
        let dir = super::case::folder(shared);
        match self {
            Input::Chirp => None,
            other => Some(dir.join(format!("{}.txt", other.name()))),
        }
    }
}

/// The chirp a_g(t) = A sin(2π (f₁/(2 D)) t²) at t = kT, k < D/T: instantaneous frequency
/// f₁ t/D from 0 to f₁ = 10 Hz over D = 20 s.
pub fn chirp(ts: f64) -> Vec<f64> {
    let n = (CHIRP_DURATION / ts).round() as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 * ts;
            CHIRP_AMPLITUDE
                * (2.0 * std::f64::consts::PI * 0.5 * CHIRP_END_HZ * t * t / CHIRP_DURATION).sin()
        })
        .collect()
}
