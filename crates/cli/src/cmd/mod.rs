//! One module per subcommand (`rig` dispatches to `rig_serve` and `rig_identify`).

pub mod analyze;
pub mod benchmark;
pub mod console;
pub mod design;
pub mod identify;
pub mod reproduce;
pub mod rig;
pub mod rig_identify;
pub mod rig_serve;
pub mod run;
pub mod simulate;
pub mod sweep;
pub mod tune;
