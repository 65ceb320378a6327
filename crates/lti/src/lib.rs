//! # dss-lti — exact linear time-invariant systems
//!
//! A small linear-systems toolkit with no domain knowledge: the bottom of the `dss`
//! workspace. Controller design works with continuous-time transfer functions, stability
//! analysis needs their poles, frequency responses and closed loops, and the real-time loop
//! runs their discretised form once per sample. This crate provides exactly that:
//!
//! - [`Poly`]: real polynomials (coefficients in **descending** powers), arithmetic that keeps
//!   exact zero coefficients exact, and [`Poly::roots`] (balanced companion matrix,
//!   LAPACK-style Francis QR, Newton polish).
//! - Systems generic over their [`Timebase`] ([`Continuous`] or [`Discrete`]); mixing the two
//!   is a compile error, two discrete systems with different sample times are a
//!   [`LtiError::TimebaseMismatch`] from the `checked_*` methods:
//!   - [`Tf`]: ratio of polynomials (the paper's printed form, via [`Tf::normalize`]);
//!   - [`Zpk`]: zeros, poles and gain, with **exact** products, quotients and inverses — the
//!     representation that keeps precision for high-order controllers with poles near `s = 0`;
//!   - [`Ss`]: state space (MIMO-capable), balanced realisations, conversions, series /
//!     parallel / feedback connections ([`Ss::series`], [`Ss::parallel`], [`Ss::feedback`]).
//!     [`Ss::minreal`] gives the minimal realisation and the hidden modes' eigenvalues;
//!     [`dlyap`] solves the discrete Lyapunov equation (covariances, Gramians, H2 norms).
//!     It is the workspace's one state-space type: the rig's models and the analyses' loops
//!     are `Ss` values (or wrap one).
//! - Discretisation `sample(ts, Method)` on all three: [`Method::Tustin`],
//!   [`Method::TustinPrewarp`] and [`Method::Zoh`] (augmented matrix exponential); [`pade`]
//!   approximants of a delay.
//! - Runtime filters behind the [`DiscreteFilter`] trait: [`SosFilter`] (cascade of sections in
//!   the δ-operator form, built pole by pole with [`SosFilter::tustin`]) and
//!   [`StateSpaceFilter`]. Their `step` allocates nothing and has a fixed cost, and
//!   `step(x) == free_response() + feedthrough()·x` exactly, so an algebraic loop through a
//!   filter can be solved exactly.
//!
//! ## Operators
//!
//! [`Tf`] and [`Zpk`] implement `+ - * /` and unary `-` on owned values and references (and
//! `* f64`). They call the `checked_*` methods and **panic** only where those return an error:
//! two discrete systems with different sample times, or a division by the zero system. Use the
//! `checked_*` methods (and [`Tf::checked_feedback`]) to handle these as errors.
//!
//! ## Why the runtime filters are built pole by pole
//!
//! At 1 kHz the discrete poles of a controller for slow (a few rad/s) dynamics sit within ~10⁻²
//! of `z = 1`, and a controller with a double integrator has a double pole *at* `z = 1`. The
//! coefficients of the expanded discrete polynomials then lose the information that distinguishes
//! the poles (coefficient sensitivity), and a direct-form realisation is useless (a relative
//! output error of 100 % for the paper's 6th-order controller at 1 ms). [`SosFilter::tustin`]
//! maps each continuous root separately, computes each section's coefficients from the roots'
//! distance to `z = 1`, and runs the sections in the δ (incremental) form; it reproduces a 50-digit
//! reference of those controllers to better than 10⁻¹⁴ relative (see `tests/nlsc_accuracy.rs`).
//! See the [`filter`] module documentation for details.
//!
//! ## Conventions
//!
//! SI units; angular frequencies in rad/s; sample times in s. Polynomial coefficients in
//! public APIs are in descending powers. Errors are typed ([`LtiError`]) and say what was
//! expected.
//!
//! ```
//! use dss_lti::{Continuous, DiscreteFilter, Method, SosFilter, Tf, Zpk};
//!
//! // The reduced NLSC error filter K_r(s) = β(s + a)(s + b)/(a s²), β = 100, a = 75, b = 18.75.
//! let s = Tf::s();
//! let a = Tf::gain(75.0, Continuous)?;
//! let b = Tf::gain(18.75, Continuous)?;
//! let k_r = (&(&s + &a) * &(&s + &b)).scale(100.0 / 75.0) / (&s * &s);
//! assert_eq!(k_r.relative_degree(), 0);
//! assert_eq!(k_r.dc_gain(), f64::INFINITY);
//!
//! // Exact zero-pole-gain form (the double pole at s = 0 is exact), then the 1 kHz filter.
//! let zpk: Zpk = k_r.to_zpk();
//! assert_eq!(zpk.poles().iter().filter(|p| p.norm() == 0.0).count(), 2);
//! let mut f = SosFilter::tustin(&zpk, 1e-3, None)?;
//! // Algebraic loops through the filter can be solved exactly:
//! let x = 0.5;
//! let predicted = f.free_response() + f.feedthrough() * x;
//! assert_eq!(f.step(x), predicted);
//!
//! // The same map as a discrete transfer function (expanded; fine for analysis).
//! let d = k_r.sample(1e-3, Method::Tustin)?;
//! assert_eq!(d.den().degree(), 2);
//! # Ok::<(), dss_lti::LtiError>(())
//! ```

mod balance;
mod conjugate;
mod error;
pub mod filter;
mod interconnect;
pub mod lyap;
mod method;
pub mod minreal;
mod ops;
mod pade;
mod pairing;
mod poly;
mod roots;
mod ss;
mod tf;
mod timebase;
mod zpk;

pub use balance::balance_matrix;
pub use error::LtiError;
pub use filter::{DiscreteFilter, SosFilter, StateSpaceFilter};
pub use lyap::dlyap;
pub use method::{Method, tustin_constant};
pub use minreal::{MINREAL_TOL, Minreal};
pub use num_complex::Complex64;
pub use pade::pade;
pub use poly::{Poly, PolyDisplay};
pub use ss::Ss;
pub use tf::Tf;
pub use timebase::{Continuous, Discrete, Timebase};
pub use zpk::Zpk;
