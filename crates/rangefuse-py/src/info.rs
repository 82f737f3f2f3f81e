//! `rangefuse.info`: what a scan set holds, as `rangefuse info` prints it.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rangefuse::pipeline::summary::summarize;
use rangefuse::NoProgress;

use crate::errors;
use crate::scan_set::PyScanSet;

/// What `scanset` holds, as a dict: `"range_maps"` (one dict each: `name`, `path`,
/// `samples`, `dropped_nonfinite`, `grid` (`width`, `height`, `valid_cells`, or None),
/// `normals` (where they come from), `faces`, `confidence`, `colors` (whether every
/// sample has an RGB colour from the file), `attributes`, `bounds`
/// (`min`, `max`, world), `spacing` (median nearest-neighbour distance, or None),
/// `transform` (4 x 4 rows)), and for the union `samples`, `bounds`, `diagonal`,
/// `spacing` (median over the range maps) and `origin`. `spacing=False` skips the
/// spacing (a k-d tree per range map; `--no-spacing`). `threads`: worker threads of the
/// measure (None: the shared pool). The GIL is released while measuring.
#[pyfunction]
#[pyo3(signature = (scanset, *, spacing = true, threads = None))]
pub fn info<'py>(
    py: Python<'py>,
    scanset: &PyScanSet,
    spacing: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let set = std::sync::Arc::clone(scanset.inner());
    let json = py.detach(move || {
        let run = || summarize(&set, spacing, &NoProgress).to_json().pretty();
        match threads {
            Some(n) => rangefuse::parallel::with_threads(n, run),
            None => run(),
        }
    });
    errors::json_dict(py, &json)
}
