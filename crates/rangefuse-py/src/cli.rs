//! The `rangefuse` command that `pip install` puts on the PATH: a console script
//! (`python/rangefuse/_cli.py`) that runs the command line's own entry point
//! ([`rangefuse_cli::run`]) in its process, so that the CLI and the Python package are
//! one install of one build.

use std::ffi::OsString;

use pyo3::prelude::*;

/// Runs the command line with `argv` (program name first) and returns its exit code.
/// For the console script only: it installs the command line's signal handlers.
#[pyfunction]
pub fn _run_cli(py: Python<'_>, argv: Vec<OsString>) -> i32 {
    py.detach(move || rangefuse_cli::run(argv))
}
