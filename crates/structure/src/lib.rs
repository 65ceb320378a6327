//! # dss-structure — the numerical substructure
//!
//! In a real-time dynamic substructuring (DSS) test, part of a structure is tested for real in the
//! laboratory while the computer simulates the rest, one step per controller sample (1 ms),
//! coupled through a servo-hydraulic actuator. This crate is that simulated half. It knows
//! nothing of rigs or controllers: it offers
//!
//! * **hysteresis laws** behind one trial/commit trait, [`Hysteresis`]: [`Linear`], [`Bilinear`],
//!   the paper's kinematic [`Trilinear`] (identical to OpenSees' `MultiLinear`), the degrading
//!   peak-oriented [`Takeda`] and the smooth [`BoucWen`]; their serde description
//!   [`HysteresisSpec`] is what configuration files contain, and the virtual rig uses the same
//!   laws for hysteretic specimens;
//! * **numerical substructures by their matrices** ([`MatrixSpec`], module [`matrices`]): mass
//!   (full or lumped), damping (matrix, Rayleigh, modal), the linear stiffness, the influence
//!   vector and nonlinear elements between two DOFs or a DOF and the ground, on banded matrices
//!   ([`banded`]); [`NumericalSpec`] is either form, [`StructureSpec`] what both offer;
//! * **shear buildings** ([`ShearBuildingSpec`]): lumped masses linked by storeys (a law in
//!   parallel with a dashpot), an optional base storey, optional Rayleigh damping, the ground
//!   acceleration and one **interface DOF** that receives the force measured on the physical
//!   substructure — with the *interface ground mass* `m_g` whose ground inertia the measured
//!   force does not contain (the paper's `m_p`, eq. 13). [`ShearBuildingSpec::enokida2016`] is the
//!   reference paper's 2-DOF numerical substructure, [`ShearBuildingSpec::emulated`] puts a
//!   [`PhysicalSpec`] back to obtain the emulated (reference) structure;
//! * the **linearisation for design** ([`LinearModel`]: `M`, `C`, `K` on the initial stiffnesses
//!   and the ground-load vector) with its modes ([`Modal`]), used by the DSS design;
//! * **real-time integrators** behind [`RealTimeStructure`] (`complete` at `t_k`, `advance` to
//!   `t_{k+1}`, no allocation, O(n) fixed cost): [`Cr`], [`KrAlpha`], [`CentralDifference`],
//!   [`ExplicitNewmark`], built by [`build_realtime`] from an [`IntegratorSpec`]; a time step
//!   beyond a scheme's stability limit is refused;
//! * **offline simulation** ([`simulate`]) with those schemes or with implicit Newmark and
//!   Newton–Raphson, giving a [`Response`] and its [`EnergyBalance`].
//!
//! Conventions: SI units; displacements relative to the ground; DOF 0 at the bottom; storey `j`
//! links masses `j` and `j+1`; per-storey arrays list the base storey first (if present), then
//! the storeys, then the ground links.
//!
//! ```
//! use dss_structure::{IntegratorSpec, ShearBuildingSpec, build_realtime};
//! let spec = ShearBuildingSpec::enokida2016();
//! let mut ns = build_realtime(&spec, &IntegratorSpec::Cr, 1e-3).unwrap();
//! for k in 0..1000 {
//!     let ground = 0.5 * (k as f64 * 1e-3 * 6.0).sin(); // d̈[k], m/s²
//!     let f_p = 0.0;                                   // force measured on the rig, N
//!     ns.complete(ground, -f_p);
//!     let _x_n = ns.interface().x;                     // target for the actuator
//!     ns.advance();
//! }
//! ```
//!
//! # Reference
//! Enokida R., Stoten D. & Kajiwara K. (2016), *Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744 012039.

// Numerical kernels index several parallel arrays per DOF; index loops read best there.
#![allow(clippy::needless_range_loop)]

pub mod banded;
mod building;
mod error;
pub mod hysteresis;
pub mod integrators;
mod linear_model;
pub mod matrices;
mod model;
mod numerical;
mod simulate;
pub mod tridiagonal;

pub use building::{GroundLinkSpec, PhysicalSpec, RayleighSpec, ShearBuildingSpec, StoreySpec};
pub use error::StructureError;
pub use hysteresis::{
    Bilinear, BoucWen, Hysteresis, HysteresisLaw, HysteresisSpec, Linear, Takeda, Trilinear,
};
pub use integrators::{
    CentralDifference, Cr, ExplicitNewmark, IntegratorSpec, Kinematics, KrAlpha, NewmarkOptions,
    RealTimeStructure, build_realtime,
};
pub use linear_model::{LinearModel, Modal};
pub use matrices::{ElementSpec, MatrixInput, MatrixSpec, MatrixStructure};
pub use model::ShearBuilding;
pub use numerical::{BuiltStructure, NumericalSpec, StructureSpec};
pub use simulate::{
    EnergyBalance, PartialResponse, Response, SimulationMethod, energy_balance, simulate,
    simulate_from, simulate_partial, simulate_partial_from,
};
