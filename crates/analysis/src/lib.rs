//! # dss-analysis — before and after a test
//!
//! Before a lab puts a specimen under an actuator it wants to know whether the controller is
//! stable with the rig's delay, how far off the estimates of the specimen may be, and what the
//! rig's parameters are in the first place; after the test it wants the evaluation. This crate
//! holds those analyses, built on the design and the virtual tests of `dss`:
//!
//! * [`stability`]: the closed loop of every scheme (HS, HS with its compensation, LSC, NLSC)
//!   built from the *true* substructures ([`models`]: the simulated numerical substructure and the
//!   virtual rig, linearised) and the controller designed from the *estimated* ones. The pure delay
//!   is handled exactly in the frequency domain ([`delay`]: gain crossovers, critical delays,
//!   stability intervals, margins) and by Padé approximation for the closed-loop poles ([`pade`]);
//!   the sampled loop as it runs — exact zero-order-hold rig with its interpolation and fractional
//!   delay, the explicit integrator, the Tustin controllers — gives the z-domain poles
//!   ([`sampled`]). The loop equations are in [`loops`].
//! * [`rlocus`]: root loci over β of the ideal error loop `1 + β(s+b)/s²` and of the full loops.
//! * [`sweep`]: robustness maps — a grid over estimate multipliers and delays, the linear verdict
//!   and the full nonlinear virtual test for each cell, in parallel.
//! * [`identification`]: the paper's white-noise identification test on the virtual rig and the
//!   identification of the transfer system (`a`, `τ`, optionally a servo-valve stage) and the
//!   specimen (`m_p`, `c_p`, `k_p`) from the record, with uncertainties.
//! * [`reproduce`]: the reference paper's four tests plus HS, side by side with the paper, with the
//!   linear analysis of each case.
//!
//! ```
//! use dss_analysis::stability::{StabilityOptions, analyse};
//! let cfg = dss::TestConfig::from_toml(
//!     dss_analysis::reproduce::ACCURATE, "enokida2016.toml", std::path::Path::new("."), &[])?;
//! let report = analyse(&cfg, &StabilityOptions::default())?;
//! let lsc = report.scheme("lsc").unwrap();
//! assert!(lsc.stable);                          // LSC with accurate estimates
//! let hs = report.scheme("hs").unwrap();
//! assert!(!hs.stable);                          // HS with a = 75 1/s and τ = 6 ms
//! assert!((hs.tau_cr_approx_s.unwrap() - 354.6 / 158.4e3).abs() < 1e-9); // 2ζ_p/ω_p = c_p/k_p
//! # Ok::<(), dss_analysis::AnalysisError>(())
//! ```
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), *Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744, 012039.

// `!(x > 0.0)` is how this crate rejects NaN together with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cell;
pub mod delay;
pub mod error;
pub mod factored;
pub mod identification;
pub mod loops;
pub mod models;
pub mod pade;
pub mod plant;
pub mod reproduce;
pub mod rlocus;
pub mod rths;
pub mod sampled;
mod ser;
pub mod stability;
pub mod sweep;
pub mod test_outputs;
pub mod tune;
pub mod uncertainty;

pub use error::{AnalysisError, Result};
