//! `rangefuse.load`: paths in, a `ScanSet` out.

use std::path::PathBuf;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::{LoadError, LoadOptions, NoProgress, ScanSet};

use crate::errors;
use crate::scan_set::PyScanSet;

/// Loads range maps from scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) and alignment
/// files (Stanford `.conf`, MeshLab `.aln` and `.mlp`), in any mix, and (by default)
/// gives every range map unit normals. Files holding several scans (E57, PTX, PTS)
/// give one range map per scan, placed by its pose.
///
/// `path_or_paths` is one path (`str` or `os.PathLike`) or a sequence of them.
/// `origin` is the world position subtracted from every stored coordinate (default:
/// chosen from the data, zero unless it lies far from zero). `normals=False` skips
/// normal estimation (range maps keep the normals of their files, if any). `threads`
/// is the number of worker threads (0: one per core; default: the shared pool).
///
/// The GIL is released while reading and estimating. Problems that did not stop the
/// load are emitted as `RangefuseWarning`s and kept in `ScanSet.warnings`.
#[pyfunction]
#[pyo3(signature = (path_or_paths, *, origin = None, normals = true, threads = None))]
pub fn load(
    py: Python<'_>,
    path_or_paths: &Bound<'_, PyAny>,
    origin: Option<[f64; 3]>,
    normals: bool,
    threads: Option<usize>,
) -> PyResult<PyScanSet> {
    let paths = input_paths(path_or_paths)?;
    if origin.is_some_and(|o| o.iter().any(|v| !v.is_finite())) {
        return Err(PyValueError::new_err("origin must be three finite numbers"));
    }
    let opts = LoadOptions { origin };
    let set = py
        .detach(move || {
            let run = || -> Result<ScanSet, LoadError> {
                let mut set = rangefuse::io::load(&paths, &opts, &NoProgress)?;
                if normals {
                    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
                }
                Ok(set)
            };
            match threads {
                Some(n) => rangefuse::parallel::with_threads(n, run),
                None => run(),
            }
        })
        .map_err(|e| errors::load_error(py, &e))?;
    errors::emit_warnings(py, &set.warnings)?;
    Ok(PyScanSet::new(set))
}

/// One path, or each path of a sequence.
pub(crate) fn input_paths(obj: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        return Ok(vec![obj.extract::<PathBuf>()?]);
    }
    let not_paths = || {
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        PyTypeError::new_err(format!(
            "expected a path (str or os.PathLike) or a sequence of paths, got {ty}"
        ))
    };
    let items = obj.try_iter().map_err(|_| not_paths())?;
    items
        .map(|item| {
            let item = item?;
            if item.is_instance_of::<PyString>() || item.hasattr("__fspath__")? {
                item.extract::<PathBuf>()
            } else {
                let ty = item
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "?".into());
                Err(PyTypeError::new_err(format!(
                    "expected each input to be a path (str or os.PathLike), got {ty}"
                )))
            }
        })
        .collect()
}
