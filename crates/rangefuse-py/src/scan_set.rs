//! The `ScanSet` class: the range maps of one object and the frame they share.

use std::sync::Arc;

use numpy::PyArray2;
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyIterator, PyList};
use rangefuse::ScanSet;

use crate::arrays;
use crate::range_map::PyRangeMap;

/// The range maps of one object, in input order (a sequence of `RangeMap`).
///
/// Coordinates are stored as float32 relative to `origin` (world = stored + origin), so
/// that data far from zero keeps sub-millimetre precision.
#[pyclass(frozen, module = "rangefuse", name = "ScanSet")]
pub struct PyScanSet {
    set: Arc<ScanSet>,
}

impl PyScanSet {
    /// Wraps a loaded scan set.
    pub fn new(set: ScanSet) -> Self {
        PyScanSet { set: Arc::new(set) }
    }

    /// The wrapped scan set.
    pub fn inner(&self) -> &Arc<ScanSet> {
        &self.set
    }

    fn range_map(&self, index: usize) -> PyRangeMap {
        PyRangeMap::new(Arc::clone(&self.set), index)
    }
}

#[pymethods]
impl PyScanSet {
    /// A scan set of range maps given as numpy arrays: `scans` is a sequence of dicts,
    /// one per range map, with the keys
    ///
    /// - `points` (required): float `(n, 3)`, or `(rows, columns, 3)` for an organised
    ///   scan whose raster is kept (the weights use it); non-finite points are dropped
    ///   (in a raster, they are its holes);
    /// - `normals`: the same shape as `points`, unit normals (else estimated);
    /// - `confidence`: one value per point, the scanner's confidence (0 or more);
    /// - `intensity`: one value per point, the scanner's return intensity (any scale;
    ///   `reconstruct(color="intensity")` shows it as grey);
    /// - `colors`: the same shape as `points`, RGB whole numbers 0 to 255 (any numeric
    ///   dtype), blended onto the mesh by `reconstruct`;
    /// - `pose`: `(4, 4)` scan-to-world rigid transform (default identity);
    /// - `viewpoint`: `(3,)` the scanner's position in the scan frame (default its
    ///   zero, as E57 and PTX scans have it), which orients the normals;
    /// - `name` (default `scanK`).
    ///
    /// `origin` and `normals` as for `load`. The range maps have no file, so
    /// `save_alignment` refuses them. Raises `ParameterError` naming the scan and the
    /// key for a bad array, `TransformError` for a pose that is not rigid,
    /// `EmptyScanError` for a scan without a finite point.
    #[staticmethod]
    #[pyo3(signature = (scans, *, origin = None, normals = true))]
    fn from_arrays(
        py: Python<'_>,
        scans: &Bound<'_, PyAny>,
        origin: Option<[f64; 3]>,
        normals: bool,
    ) -> PyResult<PyScanSet> {
        if origin.is_some_and(|o| o.iter().any(|v| !v.is_finite())) {
            return Err(PyValueError::new_err("origin must be three finite numbers"));
        }
        let raw = scans
            .try_iter()?
            .enumerate()
            .map(|(k, item)| crate::scan_input::raw_scan(py, k, &item?))
            .collect::<PyResult<Vec<_>>>()?;
        let opts = rangefuse::LoadOptions { origin };
        let set = py
            .detach(move || {
                let mut set = rangefuse::io::from_raw(raw, &opts)?;
                if normals {
                    rangefuse::normals::estimate_all(
                        &mut set,
                        &rangefuse::normals::NormalParams::default(),
                        &rangefuse::NoProgress,
                    );
                }
                Ok::<_, rangefuse::LoadError>(set)
            })
            .map_err(|e| crate::errors::load_error(py, &e))?;
        crate::errors::emit_warnings(py, &set.warnings)?;
        Ok(PyScanSet::new(set))
    }

    /// The range maps, in input order.
    #[getter]
    fn range_maps(&self) -> Vec<PyRangeMap> {
        (0..self.set.range_maps.len())
            .map(|i| self.range_map(i))
            .collect()
    }

    /// Number of range maps.
    fn __len__(&self) -> usize {
        self.set.range_maps.len()
    }

    /// The range map at `index` (negative counts from the end).
    fn __getitem__(&self, index: isize) -> PyResult<PyRangeMap> {
        let n = self.set.range_maps.len() as isize;
        let i = if index < 0 { index + n } else { index };
        if i < 0 || i >= n {
            return Err(PyIndexError::new_err(format!(
                "range map index {index} out of range ({n} range maps)"
            )));
        }
        Ok(self.range_map(i as usize))
    }

    fn __iter__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyIterator>> {
        PyList::new(slf.py(), slf.get().range_maps())?.try_iter()
    }

    /// World position of the stored frame's zero, `(x, y, z)`: world = stored + origin.
    #[getter]
    fn origin(&self) -> (f64, f64, f64) {
        let o = self.set.origin;
        (o[0], o[1], o[2])
    }

    /// Writes the range maps' poses to `path`, a MeshLab ``.aln`` or a Stanford ``.conf``
    /// (from the extension), complete or not at all: each scan file named relative to
    /// the pose file's folder when below it, ``file#k`` for scan ``k`` of a file of
    /// several, with the matrix that reloads it where it is now (after ``align``, the
    /// refined poses). Raises ``ValueError`` for another extension or a range map not
    /// loaded from a file, ``OSError`` when the file cannot be written.
    fn save_alignment(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let set = Arc::clone(&self.set);
        py.detach(move || rangefuse::io::pose_file::write_poses(&set, &path))
            .map_err(|e| match e {
                rangefuse::io::WriteError::Invalid { .. }
                | rangefuse::io::WriteError::UnsupportedMesh { .. }
                | rangefuse::io::WriteError::AsciiNotPly { .. } => {
                    PyValueError::new_err(e.to_string())
                }
                rangefuse::io::WriteError::Io { .. } => {
                    pyo3::exceptions::PyOSError::new_err(e.to_string())
                }
            })
    }

    /// Total number of samples over all range maps.
    #[getter]
    fn num_samples(&self) -> usize {
        self.set.num_samples()
    }

    /// World-frame bounding box of all samples: float64 `(2, 3)`, rows `[min, max]`.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self
            .set
            .world_bounds()
            .ok_or_else(|| PyValueError::new_err("scan set has no sample"))?;
        arrays::rows(py, &[b.min, b.max])
    }

    /// Problems found while loading that did not stop it, one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.set.warnings.clone()
    }

    fn __repr__(&self) -> String {
        let o = self.set.origin;
        format!(
            "ScanSet({} range maps, {} samples, origin=({:?}, {:?}, {:?}), {} warnings)",
            self.set.range_maps.len(),
            self.set.num_samples(),
            o[0],
            o[1],
            o[2],
            self.set.warnings.len()
        )
    }
}

/// Returns a copy of `scanset` with every range map moved by a small seeded rigid
/// motion: `rotation` degrees about its centroid and `translation` world units, axis
/// and direction drawn from `seed` (the misalignment injection of `rangefuse perturb`).
/// Each range map's `transform` includes the motion; with `keep_first`, the first range
/// map stays where it is (the reference a registration holds fixed). Raises
/// `ParameterError` for a non-finite value or an angle beyond 180 degrees.
#[pyfunction]
#[pyo3(signature = (scanset, *, rotation, translation, seed = 0, keep_first = false))]
pub fn perturb(
    py: Python<'_>,
    scanset: &PyScanSet,
    rotation: f64,
    translation: f64,
    seed: u64,
    keep_first: bool,
) -> PyResult<PyScanSet> {
    let motion = rangefuse::scan::Perturbation {
        rotation_deg: rotation,
        translation,
        seed,
    };
    motion
        .validate()
        .map_err(|m| crate::errors::parameter_message(py, m))?;
    let mut set = (**scanset.inner()).clone();
    rangefuse_cli::perturb::perturb_set(&mut set, &motion, keep_first);
    Ok(PyScanSet::new(set))
}
