//! The `rangefuse` command that `pip install` puts on the PATH: a console script
//! (`python/rangefuse/_cli.py`) that runs the command line's own entry point
//! ([`rangefuse_cli::run`]) in its process, so that the CLI and the Python package are
//! one install of one build. Also the command line's option list, from clap, for the
//! parity test of the Python functions' parameters.

use std::ffi::OsString;

use clap::CommandFactory;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Runs the command line with `argv` (program name first) and returns its exit code.
/// For the console script only: it installs the command line's signal handlers.
#[pyfunction]
pub fn _run_cli(py: Python<'_>, argv: Vec<OsString>) -> i32 {
    py.detach(move || rangefuse_cli::run(argv))
}

/// The arguments of the command line's `command` (`"reconstruct"`, `"render"`, ...),
/// from its own clap definition, for the test that holds the Python functions to the
/// same names: one dict per argument, in definition order, the global ones
/// (`--threads`, `--quiet`) first, with `name` (the long flag, or a positional's
/// name), `short` (a letter or None), `positional`, `flag` (a switch taking no value)
/// and `global`. Raises `ValueError` for a command that does not exist.
#[pyfunction]
pub fn _cli_options<'py>(py: Python<'py>, command: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let root = rangefuse_cli::Cli::command();
    let sub = root.find_subcommand(command).ok_or_else(|| {
        let names: Vec<&str> = root.get_subcommands().map(|c| c.get_name()).collect();
        PyValueError::new_err(format!(
            "no command '{command}' (there are: {})",
            names.join(", ")
        ))
    })?;
    let globals = root.get_arguments().filter(|a| a.is_global_set());
    let args = globals
        .map(|a| (a, true))
        .chain(sub.get_arguments().map(|a| (a, false)));
    args.map(|(a, global)| {
        let d = PyDict::new(py);
        let name = a
            .get_long()
            .map(str::to_string)
            .unwrap_or_else(|| a.get_id().to_string());
        d.set_item("name", name)?;
        d.set_item("short", a.get_short().map(String::from))?;
        d.set_item("positional", a.is_positional())?;
        d.set_item("flag", !a.get_action().takes_values())?;
        d.set_item("global", global)?;
        Ok(d)
    })
    .collect()
}

/// The names of the reconstruction's options, in the options builder's canonical
/// order (`ReconstructOptions::names`): what `plan_tiles` and
/// `rangefuse.distributed.reconstruct` take as keywords, for the parity test.
#[pyfunction]
pub fn _option_names() -> Vec<&'static str> {
    rangefuse::pipeline::ReconstructOptions::names().collect()
}
