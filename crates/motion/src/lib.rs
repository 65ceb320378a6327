//! # dss-motion — ground-motion records
//!
//! The excitation of a real-time dynamic substructuring test: the ground acceleration d̈(t) that
//! drives both the numerical substructure and (through the actuator) the physical one. In the
//! reference test (Enokida, Stoten & Kajiwara 2016) it is the JMA Kobe N-S record of the 1995
//! Kobe earthquake, scaled to 30 %, applied to a base-isolated two-storey model at a controller
//! rate of 1 kHz. This crate knows nothing of structures.
//!
//! ## What is here
//! * [`GroundMotion`] — a uniformly sampled record in SI units (m/s², s) with its elementary
//!   operations: [`duration`](GroundMotion::duration), [`peak`](GroundMotion::peak),
//!   [`scaled`](GroundMotion::scaled), [`truncated`](GroundMotion::truncated),
//!   [`padded`](GroundMotion::padded), [`resample`](GroundMotion::resample) (natural cubic spline;
//!   zero-phase Kaiser anti-alias filter when downsampling — [`resample`](mod@resample)),
//!   [`velocity`](GroundMotion::velocity) / [`displacement`](GroundMotion::displacement)
//!   (trapezoidal, optional polynomial baseline correction — [`integrate`]),
//!   [`arias_intensity`](GroundMotion::arias_intensity) and
//!   [`response_spectrum`](GroundMotion::response_spectrum) (exact Nigam–Jennings recurrence —
//!   [`spectrum`]).
//! * Parsers whose errors name the file and the line: PEER NGA `.AT2` ([`read_at2`]), plain
//!   text columns ([`read_text`]) and [`load()`](crate::load()) which picks one. [`AccelUnit`] converts g, m/s²
//!   and cm/s² (gal). A `dt` or unit given as an option that contradicts the file is refused
//!   unless forced, a time column is never read as an acceleration, a file of fewer than
//!   [`MIN_SAMPLES`] samples is refused, and the record keeps the Δt and units it was read with
//!   and where they came from ([`Reading`], [`mod@reading`]).
//! * Built-in motions so that every command runs without files ([`builtin()`]): `"default"`, a
//!   seeded Clough–Penzien/Saragoni–Hart stochastic motion ([`synthetic()`], documented in
//!   [`mod@synthetic`]), and `"pulse"`, a Mavroeidis–Papageorgiou near-fault pulse ([`pulse()`]).
//! * [`GroundMotionSpec`] — the serde form embedded in configuration files
//!   (`{ builtin = "default" }`, `{ file = "kobe.txt", units = "cm/s2", scale = 0.3 }`).
//!
//! ## Conventions
//! Sample k is at t_k = k·Δt, starting at 0. Accelerations are in m/s² once loaded; the unit of
//! a file is only used while reading it. Data in the project's `shared/ground-motions/` folder
//! are read from `$DSS_SHARED_DIR` and never copied into the repository.
//!
//! # Reference
//! Enokida R, Stoten DP, Kajiwara K (2016), *Application of the nonlinear substructuring control
//! method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744, 012039 (the test
//! this toolkit reproduces, and its Kobe ×0.3 excitation).

pub mod at2;
pub mod builtin;
pub mod error;
pub mod fuzzing;
mod header;
pub mod integrate;
pub mod load;
pub mod normal;
pub mod pulse;
pub mod reading;
pub mod record;
pub mod resample;
pub mod spec;
pub mod spectrum;
pub mod synthetic;
pub mod text;
pub mod units;

pub use at2::read_at2;
pub use builtin::{BUILTIN_NAMES, builtin, builtin_seeded};
pub use error::{MotionError, Result};
pub use integrate::Baseline;
pub use load::{Format, LoadOptions, detect_format, load, parse};
pub use pulse::{PulseParams, pulse};
pub use reading::{MIN_SAMPLES, Origin, Reading};
pub use record::GroundMotion;
pub use resample::Interpolation;
pub use spec::{GroundMotionSpec, MotionSource};
pub use spectrum::SpectralOrdinate;
pub use synthetic::{DEFAULT_SEED, Envelope, SyntheticParams, synthetic, try_synthetic};
pub use text::{TextOptions, read_text};
pub use units::{AccelUnit, STANDARD_GRAVITY};
