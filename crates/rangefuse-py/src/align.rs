//! `rangefuse.align`: the registration refined, as a new `ScanSet`.

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use pyo3::IntoPyObjectExt;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::ReconstructOptions;
use rangefuse::register::{align as refine, AlignParams};
use rangefuse::NoProgress;
use rangefuse_cli::args::AlignOptions;
use rangefuse_cli::options::align_entries;

use crate::errors;
use crate::scan_set::PyScanSet;

/// Returns a copy of `scanset` with its poses refined, as `rangefuse align` does:
/// robust point-to-plane ICP of every overlapping pair on samples away from the scan
/// borders, then a global least-squares solve of all poses from the pairwise
/// alignments (Pulli 1999), `rounds` times; range map `fixed` stays put. Each range
/// map's `transform` holds its refined pose. Range maps without normals get them first.
///
/// Parameters, named as the flags of `rangefuse align` (lengths in sample spacings of
/// the set): `align_rounds` (3), `align_samples` (4000 per range map), `max_motion` (6:
/// a range map that would move farther is held at its input pose),
/// `align_max_distance` (8), `min_overlap` (0.05), `align_min_weight` (0.5, geodesic
/// weight of matched samples), `fixed` (0), `align_seed` (1), `threads`. With
/// `return_report=True` returns `(ScanSet, dict)`, the dict as `rangefuse align
/// --json` prints it (pairs with their overlap and residuals before and after, range
/// maps with their motion or why they were held, warnings). Raises `ParameterError`
/// for out-of-range parameters, `UnsupportedInputError` for fewer than two range maps.
/// The GIL is released.
#[pyfunction]
#[pyo3(signature = (scanset, *, align_rounds = None, align_samples = None, max_motion = None,
    align_max_distance = None, min_overlap = None, align_min_weight = None, fixed = None,
    align_seed = None, threads = None, return_report = false))]
#[allow(clippy::too_many_arguments)]
pub fn align<'py>(
    py: Python<'py>,
    scanset: &PyScanSet,
    align_rounds: Option<usize>,
    align_samples: Option<usize>,
    max_motion: Option<f64>,
    align_max_distance: Option<f64>,
    min_overlap: Option<f64>,
    align_min_weight: Option<f32>,
    fixed: Option<usize>,
    align_seed: Option<u64>,
    threads: Option<usize>,
    return_report: bool,
) -> PyResult<Bound<'py, PyAny>> {
    // The command's own path from its flags to the parameters (and their checks).
    let given = AlignOptions {
        align_rounds,
        align_samples,
        max_motion,
        align_max_distance,
        min_overlap,
        align_min_weight,
        fixed,
        align_seed,
    };
    let mut o = ReconstructOptions::new();
    o.set("align", "on")
        .map_err(|e| errors::option_error(py, &e))?;
    align_entries(&given, &mut o).map_err(|e| errors::option_error(py, &e))?;
    let p: AlignParams = o
        .build()
        .map_err(|e| errors::option_error(py, &e))?
        .align
        .unwrap_or_default();
    let mut set = (**scanset.inner()).clone();
    let result = py.detach(move || {
        let run = move || {
            estimate_all(&mut set, &NormalParams::default(), &NoProgress);
            refine(&mut set, &p, &NoProgress).map(|r| (set, r))
        };
        match threads {
            Some(t) => rangefuse::parallel::with_threads(t, run),
            None => run(),
        }
    });
    let (set, rep) = result.map_err(|e| errors::register_error(py, &e))?;
    let out = PyScanSet::new(set);
    if return_report {
        let names: Vec<String> = out
            .inner()
            .range_maps
            .iter()
            .map(|r| r.name.clone())
            .collect();
        let dict = errors::json_dict(py, &rep.to_json(&names).pretty())?;
        PyTuple::new(py, [out.into_bound_py_any(py)?, dict.into_any()])?.into_bound_py_any(py)
    } else {
        out.into_bound_py_any(py)
    }
}
