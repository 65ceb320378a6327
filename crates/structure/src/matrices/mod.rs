//! Numerical substructures given by their matrices ([`MatrixSpec`]): mass (full or lumped),
//! damping (a matrix, Rayleigh or modal ratios), the stiffness of the linear part, the
//! influence vector of the ground motion, the interface DOF, and nonlinear elements (any
//! hysteresis law, with a dashpot) between two DOFs or a DOF and the ground, in parallel with
//! the linear part.
//!
//! The same four real-time schemes as for shear buildings (one implementation each, in
//! [`crate::integrators`]) run on them behind [`crate::RealTimeStructure`], through this form's
//! [`crate::integrators::Operators`] (`operators.rs`): banded matrices ([`crate::banded`]), and
//! for models of at most [`SMALL_MAX_DOFS`] DOFs dense fixed-size arrays with precomputed
//! inverses ([`SmallDense`]), chosen by the size. Every matrix a scheme inverts is factorised
//! once at construction, a step costs O(n w) for half-bandwidth `w` and allocates nothing;
//! implicit Newmark gives the offline reference. [`crate::NumericalSpec`] holds either
//! form, and [`crate::ShearBuildingSpec::to_matrices`] writes a shear building in this form.
//!
//! | scheme | per step | refused |
//! |---|---|---|
//! | CR | force pass, mass solve, `M a`, one banded solve | a step where a stiffening law (Bouc–Wen, `β > γ`) makes it unstable |
//! | KR-α | force pass, mass solve, three banded products, two banded solves | as CR |
//! | central difference | force pass, one banded solve | `ω_max Δt > 2`, `ω_max` of `(M, K_max)` |
//! | explicit Newmark | force pass, one banded solve | `ω_max Δt > 2` |
//!
//! `ω_max` comes from the dense generalised eigenproblem up to 400 DOFs and from 300 power
//! iterations on `M⁻¹ K_max` above (raised by 1 % as a margin: an estimate, not a bound).

mod files;
mod input;
mod model;
mod operators;
mod spec;

pub use input::{MatrixInput, SymSparse};
pub use model::MatrixStructure;
pub use operators::{MatrixFactor, SMALL_MAX_DOFS, SmallDense};
pub use spec::{Assembled, ElementSpec, MODAL_MAX_DOFS, MatrixSpec};
