//! # dss — dynamically substructured system tests
//!
//! This crate composes the parts of a real-time dynamic substructuring test. A part of a
//! structure is tested for real (the *physical substructure*, driven by an actuator: the
//! *transfer system*) while the computer simulates the rest (the *numerical substructure*); a
//! controller keeps the two interface displacements synchronised despite the actuator's lag and
//! delay. Here live
//!
//! * [`config`]: the test description (TOML, SI units) with clear errors and `--set` overrides;
//! * [`design`]: the automatic design of the DSS controllers (LSC, NLSC) from linear models of any
//!   substructures — the paper's eqs. (9)–(11), (17)–(19) by transfer-function algebra — and the
//!   reduced NLSC form;
//! * [`controller`]: the schemes behind one [`controller::Controller`] interface (HS with its
//!   compensations, LSC, NLSC in block and reduced form), allocation-free and fixed-cost;
//! * [`clock`]: the [`clock::Clock`] seam (a virtual clock here; the real-time one is in `dss-rt`);
//! * [`engine`]: the loop that steps numerical substructure, controller and rig
//!   ([`dss_rig::Rig`]), records every channel and stops a diverging test with a verdict;
//! * [`outcome`]: how a test ended ([`Outcome`]: completed, diverged, tracking lost, rig limit,
//!   sensor fault, aborted), the linear verdict beside it and the exit status of each;
//! * [`simulation`]: a complete virtual test from a description, with the monolithic reference
//!   and the evaluation criteria; [`output`]: CSV, JSON and figures ([`digits`]: the CSV's
//!   optional fixed number of significant digits); [`out_dir`]: an output folder holds the files
//!   of its own run only.
//!
//! It builds on `dss-lti` (transfer functions and runtime filters), `dss-structure` (hysteresis,
//! shear buildings, integrators), `dss-motion` (ground motions), `dss-rig` (the virtual rig) and
//! `dss-plot` (figures), and knows nothing of networks or real-time scheduling.
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), *Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems*, J. Phys.: Conf. Ser. 744, 012039.

// `!(x > 0.0)` is how this crate rejects NaN together with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod clock;
pub mod config;
pub mod controller;
pub mod criteria;
pub mod design;
pub mod digits;
pub mod engine;
pub mod fuzzing;
pub mod npy;
pub mod out_dir;
pub mod outcome;
pub mod output;
pub mod simulation;
pub mod table;

pub use config::{Scheme, TestConfig};
pub use outcome::{LinearVerdict, Outcome, OutcomeKind};
pub use simulation::{Simulation, Summary, simulate};

/// Any error of this crate, for callers that just report it.
#[derive(Debug, thiserror::Error)]
pub enum DssError {
    /// The test description.
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    /// The design.
    #[error("design: {0}")]
    Design(#[from] design::DesignError),
    /// The engine.
    #[error(transparent)]
    Engine(#[from] engine::EngineError),
    /// The ground motion.
    #[error("ground motion: {0}")]
    Motion(#[from] dss_motion::MotionError),
    /// The numerical substructure.
    #[error("numerical substructure: {0}")]
    Structure(#[from] dss_structure::StructureError),
    /// The rig.
    #[error("rig: {0}")]
    Rig(#[from] dss_rig::RigError),
    /// Writing outputs.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Anything else.
    #[error("{0}")]
    Other(String),
}
