//! Python bindings of rangefuse: the private extension module `rangefuse._rangefuse`,
//! re-exported by the pure-Python package `rangefuse` (`python/rangefuse/__init__.py`).
//!
//! This crate only converts (paths in, numpy arrays out), releases the GIL around long
//! calls and maps errors; every algorithm lives in the core `rangefuse` crate. Its files
//! mirror the Python names they define:
//! - [`load`] defines `rangefuse.load`;
//! - [`scan_set`] and [`range_map`] define the `ScanSet` and `RangeMap` classes;
//! - [`errors`] defines the exception and warning classes, and maps core errors;
//! - [`weights`] defines `rangefuse.compute_weights`;
//! - [`reconstruct`] defines `rangefuse.reconstruct`, and [`mesh`] the `Mesh` class it
//!   returns;
//! - [`simulate`] defines `rangefuse.simulate` (the virtual range scanner);
//! - [`compare`] defines `rangefuse.compare` (surface distances and topology);
//! - [`align`] defines `rangefuse.align` (registration refinement);
//! - [`render`] defines `rangefuse.render` (pictures, as `rangefuse render`);
//! - [`tiles`] defines `rangefuse.plan_tiles`, `rangefuse.run_tile` and
//!   `rangefuse.merge_tiles` (the tiled path's steps, as `rangefuse.distributed` runs
//!   them) and the plan in steps;
//! - [`cli`] defines the console script's entry point and the command line's option
//!   list (for the parity test);
//! - [`mesh_input`] converts the mesh arguments of both (paths, `Mesh`, arrays);
//! - [`progress`] forwards progress reports to a Python callable or tqdm bars;
//! - [`arrays`] copies Rust arrays into numpy arrays.

#![warn(missing_docs)]

use pyo3::prelude::*;

pub mod align;
pub mod arrays;
pub mod cli;
pub mod compare;
pub mod errors;
pub mod info;
pub mod load;
pub mod mesh;
pub mod mesh_input;
pub mod progress;
pub mod range_map;
pub mod reconstruct;
pub mod render;
pub mod scan_input;
pub mod scan_set;
pub mod simulate;
pub mod tiles;
pub mod weights;

/// The extension module. Classes and exceptions say `__module__ == "rangefuse"`, where
/// users find them.
#[pymodule]
fn _rangefuse(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(load::load, m)?)?;
    m.add_function(wrap_pyfunction!(weights::compute_weights, m)?)?;
    m.add_function(wrap_pyfunction!(reconstruct::reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(scan_set::perturb, m)?)?;
    m.add_function(wrap_pyfunction!(align::align, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(cli::_run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(info::info, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(cli::_cli_options, m)?)?;
    m.add_function(wrap_pyfunction!(cli::_option_names, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::plan_tiles, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::run_tile, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::merge_tiles, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::_tiled_options, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::_plan_start, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::_plan_range_map, m)?)?;
    m.add_function(wrap_pyfunction!(tiles::_plan_finish, m)?)?;
    m.add_class::<mesh::PyMesh>()?;
    m.add_class::<scan_set::PyScanSet>()?;
    m.add_class::<range_map::PyRangeMap>()?;
    errors::register(m)?;
    Ok(())
}
