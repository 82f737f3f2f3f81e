//! The `Mesh` class: the triangle mesh `rangefuse.reconstruct` returns, and its files.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use rangefuse::io::MeshFormat;
use rangefuse::mesh::TriMesh;
use rangefuse::WriteError;

use crate::arrays;
use crate::errors;

/// A triangle mesh: `vertices` float64 `(n, 3)` world coordinates, `faces` uint32
/// `(m, 3)` (counter-clockwise seen from outside), `normals` float32 `(n, 3)`,
/// `quality` float32 `(n,)` (sum of kernel weights at the vertex: a confidence).
/// Arrays are fresh copies on each access.
#[pyclass(frozen, module = "rangefuse", name = "Mesh")]
pub struct PyMesh {
    mesh: Arc<TriMesh>,
    origin: [f64; 3],
}

impl PyMesh {
    /// `mesh` in the frame of `origin` (world = stored + origin).
    pub(crate) fn new(mesh: TriMesh, origin: [f64; 3]) -> Self {
        PyMesh {
            mesh: Arc::new(mesh),
            origin,
        }
    }

    /// The mesh with world coordinates (f64), for `simulate` and `compare`.
    pub(crate) fn to_mesh_data(&self) -> rangefuse::io::MeshData {
        rangefuse::io::MeshData {
            vertices: self
                .mesh
                .vertices
                .iter()
                .map(|v| [0, 1, 2].map(|a| v[a] as f64 + self.origin[a]))
                .collect(),
            faces: self.mesh.faces.clone(),
            degenerate_faces: 0,
        }
    }

    /// Writes the mesh at `path` in `format`, world coordinates (f64 when the origin is
    /// not zero), with normals and quality (call without the GIL).
    pub(crate) fn write(&self, path: &Path, format: MeshFormat) -> Result<(), WriteError> {
        rangefuse_cli::reconstruct::write_mesh(&self.mesh, self.origin, path, format)
    }

    /// The per-vertex quality (sum of kernel weights).
    pub(crate) fn quality_values(&self) -> &[f32] {
        &self.mesh.quality
    }

    /// The vertex colours, when there is one per vertex.
    pub(crate) fn color_values(&self) -> Option<Vec<[u8; 3]>> {
        (self.mesh.colors.len() == self.mesh.vertices.len()).then(|| self.mesh.colors.clone())
    }

    /// The vertex normals, when there is one per vertex.
    pub(crate) fn normal_values(&self) -> Option<Vec<[f32; 3]>> {
        (self.mesh.normals.len() == self.mesh.vertices.len()).then(|| self.mesh.normals.clone())
    }
}

#[pymethods]
impl PyMesh {
    /// float64 `(n, 3)` vertex positions, world coordinates.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .mesh
            .vertices
            .iter()
            .flat_map(|v| [0, 1, 2].map(|a| v[a] as f64 + self.origin[a]))
            .collect();
        arrays::flat_rows(py, flat, [self.mesh.vertices.len(), 3])
    }

    /// uint32 `(m, 3)` triangles.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        arrays::rows(py, &self.mesh.faces)
    }

    /// float32 `(n, 3)` unit vertex normals from the MLS field.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        arrays::rows(py, &self.mesh.normals)
    }

    /// float32 `(n,)` per-vertex quality (sum of kernel weights).
    #[getter]
    fn quality<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        arrays::vector(py, &self.mesh.quality)
    }

    /// uint8 `(n, 3)` RGB vertex colours (blended from the samples' colours with the
    /// weights of the geometry), or None when the mesh has none.
    #[getter]
    fn colors<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<u8>>>> {
        if self.mesh.colors.is_empty() {
            return Ok(None);
        }
        arrays::rows(py, &self.mesh.colors).map(Some)
    }

    /// Writes the mesh at `path` in the format of its extension (any case): `.ply`
    /// (binary with normals and quality; `ascii=True` for ASCII PLY), `.obj` (with
    /// normals), `.stl` (binary), `.off`, `.glb` (glTF binary with normals). Complete
    /// or not at all. Raises `UnsupportedOutputError` for another extension and
    /// `ParameterError` for `ascii=True` with another format than PLY, both before
    /// writing anything; `OSError` when the file cannot be written.
    #[pyo3(signature = (path, *, ascii = false))]
    fn save(&self, py: Python<'_>, path: PathBuf, ascii: bool) -> PyResult<()> {
        let format =
            MeshFormat::from_path(&path, ascii).map_err(|e| errors::write_error(py, &e))?;
        py.detach(|| self.write(&path, format))
            .map_err(|e| errors::write_error(py, &e))
    }

    fn __len__(&self) -> usize {
        self.mesh.faces.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<rangefuse.Mesh: {} vertices, {} triangles>",
            self.mesh.vertices.len(),
            self.mesh.faces.len()
        )
    }
}
