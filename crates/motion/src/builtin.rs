//! The built-in ground motions, so that every dss command runs without files.
//!
//! | name | what |
//! |---|---|
//! | `"default"` | [`synthetic()`](crate::synthetic()) with [`SyntheticParams::default`] and [`DEFAULT_SEED`]: 40 s at Δt = 0.005 s of Clough–Penzien filtered white noise under a Saragoni–Hart envelope, baseline-corrected to end at rest at the origin, PGA 2.5 m/s², 90 % of its power in 0.5–5 Hz |
//! | `"pulse"` | [`pulse`] with [`PulseParams::default`]: a Mavroeidis–Papageorgiou near-fault velocity pulse, A = 0.3 m/s, T_p = 1.25 s, 20 s at Δt = 0.005 s |

use crate::error::{MotionError, Result};
use crate::pulse::{PulseParams, pulse};
use crate::reading::Reading;
use crate::record::GroundMotion;
use crate::synthetic::{DEFAULT_SEED, SyntheticParams, try_synthetic};

/// The names [`builtin`] accepts.
pub const BUILTIN_NAMES: [&str; 2] = ["default", "pulse"];

/// A built-in ground motion by name (see the module documentation).
pub fn builtin(name: &str) -> Result<GroundMotion> {
    builtin_seeded(name, None)
}

/// A built-in ground motion, with another seed for the stochastic ones (`"default"`); `None`
/// keeps the documented seed. A seed for a deterministic built-in is an error.
pub fn builtin_seeded(name: &str, seed: Option<u64>) -> Result<GroundMotion> {
    let mut g = builtin_unlabelled(name, seed)?;
    g.reading = Some(Reading::builtin(g.dt));
    Ok(g)
}

fn builtin_unlabelled(name: &str, seed: Option<u64>) -> Result<GroundMotion> {
    match name.trim().to_lowercase().as_str() {
        "default" => {
            let seed = seed.unwrap_or(DEFAULT_SEED);
            let mut g = try_synthetic(&SyntheticParams::default(), seed)?;
            g.name = if seed == DEFAULT_SEED {
                "default".to_string()
            } else {
                format!("default-seed{seed}")
            };
            g.source = format!("built-in \"default\": {}", g.source);
            Ok(g)
        }
        "pulse" => {
            if let Some(s) = seed {
                return Err(MotionError::Spec(format!(
                    "the built-in \"pulse\" is deterministic and takes no seed (got {s})"
                )));
            }
            let mut g = pulse(&PulseParams::default())?;
            g.source = format!("built-in \"pulse\": {}", g.source);
            Ok(g)
        }
        _ => Err(MotionError::UnknownBuiltin {
            given: name.to_string(),
            available: BUILTIN_NAMES.map(|n| format!("\"{n}\"")).join(", "),
        }),
    }
}
