//! The Python extension `dss._dss`: the dss crates behind a small Python API.
//!
//! The pure-Python package `dss` (beside this crate, in `python/dss/`) wraps these functions
//! into the documented API (`dss.load`, `dss.design`, `dss.simulate`, `dss.campaign`, …): it builds
//! pandas DataFrames and python-control objects, and runs campaigns locally or on Dask. Here
//! live only the calls into the dss crates, each one as the CLI makes it:
//!
//! * `description`: a test description from a TOML file or text with `--set` overrides;
//! * `motion`: ground motions from files (the CLI's `--ground-motion` options) or arrays;
//! * `run`: the virtual test (the GIL released, Ctrl-C stops it), its channels as numpy arrays
//!   that own the engine's buffers (no copy);
//! * `analysis`: the design, stability, root loci, sweeps and identification;
//! * `cell`: campaign cells, through `dss_analysis::cell` as `dss sweep`'s cells;
//! * `benchmark`: the RTHS benchmark, through `dss_analysis::rths` as `dss benchmark rths`;
//! * `errors`: one Python exception class per kind of error, with dss's own message and the
//!   file, line and key where dss knows them.
//!
//! Results that are small (summaries, designs, reports) cross as JSON text that the Python side
//! parses, so that their keys are exactly those of the CLI's JSON files.

use pyo3::prelude::*;

mod analysis;
mod benchmark;
mod cell;
mod description;
mod errors;
mod motion;
mod run;

/// The native part of the `dss` package (import `dss`, not this module).
#[pymodule]
fn _dss(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<description::Description>()?;
    m.add_class::<motion::Motion>()?;
    m.add_function(wrap_pyfunction!(description::json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::design, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analyze_stability, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::rlocus, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::identify, m)?)?;
    m.add_function(wrap_pyfunction!(cell::run_cell, m)?)?;
    m.add_function(wrap_pyfunction!(cell::run_cells, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark::benchmark_rths, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
