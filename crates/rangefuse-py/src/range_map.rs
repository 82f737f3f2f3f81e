//! The `RangeMap` class: one scan of a `ScanSet`.

use std::ffi::OsStr;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rangefuse::{Grid, RangeMap, ScanSet};

use crate::arrays;

/// One scan: its samples in the scan set's frame, and what is known of its structure.
///
/// Array attributes are fresh copies on each access. Positions are relative to the
/// owning scan set's `origin`; `world_points()` adds it back.
#[pyclass(frozen, module = "rangefuse", name = "RangeMap")]
pub struct PyRangeMap {
    set: Arc<ScanSet>,
    index: usize,
}

impl PyRangeMap {
    /// The range map `index` of `set`.
    pub fn new(set: Arc<ScanSet>, index: usize) -> Self {
        PyRangeMap { set, index }
    }

    /// The wrapped range map.
    pub fn inner(&self) -> &RangeMap {
        &self.set.range_maps[self.index]
    }

    /// The scan set it belongs to.
    pub fn set(&self) -> &Arc<ScanSet> {
        &self.set
    }

    /// Its position in [`Self::set`].
    pub fn index(&self) -> usize {
        self.index
    }
}

#[pymethods]
impl PyRangeMap {
    /// Name (the file stem).
    #[getter]
    fn name(&self) -> &str {
        &self.inner().name
    }

    /// File it was read from (a `str`, as `os.fsdecode` gives), or None.
    #[getter]
    fn path(&self) -> Option<&OsStr> {
        self.inner().path.as_deref().map(|p| p.as_os_str())
    }

    /// float32 `(n, 3)` sample positions relative to the scan set's origin.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        arrays::rows(py, &self.inner().points)
    }

    /// float64 `(n, 3)` sample positions in world coordinates (origin added).
    fn world_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .inner()
            .points
            .iter()
            .flat_map(|p| self.set.to_world(*p))
            .collect();
        arrays::flat_rows(py, flat, [self.inner().len(), 3])
    }

    /// float32 `(n, 3)` unit normals, or None when the range map has none.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f32>>>> {
        let rm = self.inner();
        rm.has_normals()
            .then(|| arrays::rows(py, &rm.normals))
            .transpose()
    }

    /// Where the normals came from: "none", "file", "grid", "faces", "pca+viewpoint"
    /// or "pca+propagation".
    #[getter]
    fn normal_source(&self) -> &'static str {
        self.inner().normal_source.as_str()
    }

    /// `(height, width)` of the range grid, or None when the file has none.
    #[getter]
    fn grid_shape(&self) -> Option<(usize, usize)> {
        self.inner().grid.as_ref().map(|g| (g.height, g.width))
    }

    /// int64 `(height, width)` range grid: the sample index of each cell, -1 in holes;
    /// None when the file has no grid.
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<i64>>>> {
        let Some(g) = &self.inner().grid else {
            return Ok(None);
        };
        let cells: Vec<i64> = g
            .cells
            .iter()
            .map(|&c| if c == Grid::HOLE { -1 } else { i64::from(c) })
            .collect();
        arrays::flat_rows(py, cells, [g.height, g.width]).map(Some)
    }

    /// uint32 `(f, 3)` triangles of a triangulated range map (`(0, 3)` when none).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        arrays::rows(py, &self.inner().faces)
    }

    /// float64 `(4, 4)` scan-to-world transform that was applied at load time
    /// (`p_world = M @ [p_scan, 1]`).
    #[getter]
    fn transform<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        arrays::rows(py, &self.inner().transform.m)
    }

    /// float32 `(n,)` scanner confidence per sample (the `confidence` attribute, else
    /// `quality`), or None.
    #[getter]
    fn confidence<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f32>>> {
        self.inner().confidence().map(|c| arrays::vector(py, c))
    }

    /// uint8 `(n, 3)` RGB per sample from the file (8 bits a channel), or None.
    #[getter]
    fn colors<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<u8>>>> {
        let rm = self.inner();
        if !rm.has_colors() {
            return Ok(None);
        }
        arrays::rows(py, &rm.colors).map(Some)
    }

    /// Per-sample scalars of the file (`confidence`, `quality`, `intensity`): name to
    /// float32 `(n,)` array.
    #[getter]
    fn attributes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, values) in &self.inner().attributes {
            d.set_item(name, arrays::vector(py, values))?;
        }
        Ok(d)
    }

    /// Samples dropped at load time for NaN or infinite coordinates.
    #[getter]
    fn dropped_nonfinite(&self) -> usize {
        self.inner().dropped_nonfinite
    }

    /// Number of samples.
    fn __len__(&self) -> usize {
        self.inner().len()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let rm = self.inner();
        let grid = match &rm.grid {
            Some(g) => format!("({}, {})", g.height, g.width),
            None => "None".into(),
        };
        Ok(format!(
            "RangeMap(name={}, samples={}, grid_shape={grid}, faces={}, normals='{}')",
            PyString::new(py, &rm.name).repr()?,
            rm.len(),
            rm.faces.len(),
            rm.normal_source.as_str()
        ))
    }
}
