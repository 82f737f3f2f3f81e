//! `rangefuse.align`: the registration refined, as a new `ScanSet`.

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use pyo3::IntoPyObjectExt;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::register::{align as refine, AlignParams};
use rangefuse::NoProgress;

use crate::errors;
use crate::scan_set::PyScanSet;

/// Returns a copy of `scanset` with its poses refined, as `rangefuse align` does:
/// robust point-to-plane ICP of every overlapping pair on samples away from the scan
/// borders, then a global least-squares solve of all poses from the pairwise
/// alignments (Pulli 1999), `rounds` times; range map `fixed` stays put. Each range
/// map's `transform` holds its refined pose. Range maps without normals get them first.
///
/// Parameters (lengths in sample spacings of the set): `rounds` (3), `samples` (4000
/// per range map), `max_motion` (6: a range map that would move farther is held at
/// its input pose), `max_distance` (8), `min_overlap` (0.05), `min_weight` (0.5,
/// geodesic weight of matched samples), `fixed` (0), `seed` (1), `threads`. With
/// `return_report=True` returns `(ScanSet, dict)`, the dict as `rangefuse align
/// --json` prints it (pairs with their overlap and residuals before and after, range
/// maps with their motion or why they were held, warnings). Raises `ParameterError`
/// for out-of-range parameters, `UnsupportedInputError` for fewer than two range maps.
/// The GIL is released.
#[pyfunction]
#[pyo3(signature = (scanset, *, rounds = None, samples = None, max_motion = None, max_distance = None,
    min_overlap = None, min_weight = None, fixed = None, seed = None, threads = None, return_report = false))]
#[allow(clippy::too_many_arguments)]
pub fn align<'py>(
    py: Python<'py>,
    scanset: &PyScanSet,
    rounds: Option<usize>,
    samples: Option<usize>,
    max_motion: Option<f64>,
    max_distance: Option<f64>,
    min_overlap: Option<f64>,
    min_weight: Option<f32>,
    fixed: Option<usize>,
    seed: Option<u64>,
    threads: Option<usize>,
    return_report: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let mut p = AlignParams::default();
    if let Some(v) = rounds {
        p.rounds = v;
    }
    if let Some(v) = samples {
        p.samples = v;
    }
    if let Some(v) = max_motion {
        p.max_motion = v;
    }
    if let Some(v) = max_distance {
        p.max_distance = v;
        p.min_distance = p.min_distance.min(v);
    }
    if let Some(v) = min_overlap {
        p.min_overlap = v;
    }
    if let Some(v) = min_weight {
        p.min_weight = v;
    }
    if let Some(v) = fixed {
        p.fixed = v;
    }
    if let Some(v) = seed {
        p.seed = v;
    }
    p.validate().map_err(|e| errors::register_error(py, &e))?;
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
