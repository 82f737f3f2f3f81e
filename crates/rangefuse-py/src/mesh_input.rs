//! Meshes handed to `simulate` and `compare`: a path to a PLY / OFF / OBJ file, a `Mesh`,
//! or a `(vertices, faces)` pair of arrays (trimesh's `mesh.vertices, mesh.faces`).

use std::path::PathBuf;

use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};
use rangefuse::io::{read_mesh, MeshData};

use crate::errors;
use crate::mesh::PyMesh;

/// A mesh argument, converted; `path` when it named a file (read later, without the
/// GIL).
pub enum MeshInput {
    /// A file to read.
    Path(PathBuf),
    /// Arrays already in memory.
    Data(MeshData),
}

impl MeshInput {
    /// Converts the argument `name` (for messages).
    pub fn extract(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Self> {
        if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
            return Ok(MeshInput::Path(obj.extract::<PathBuf>()?));
        }
        if let Ok(m) = obj.cast::<PyMesh>() {
            return Ok(MeshInput::Data(m.get().to_mesh_data()));
        }
        if obj.is_instance_of::<PyTuple>() || obj.is_instance_of::<PyList>() {
            let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
            if items.len() == 2 {
                return Ok(MeshInput::Data(arrays(py, &items[0], &items[1], name)?));
            }
        }
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        Err(PyTypeError::new_err(format!(
            "{name}: expected a path (str or os.PathLike), a rangefuse.Mesh or a (vertices, faces) pair of arrays, got {ty}"
        )))
    }

    /// The file named, if any.
    pub fn path(&self) -> Option<&PathBuf> {
        match self {
            MeshInput::Path(p) => Some(p),
            MeshInput::Data(_) => None,
        }
    }

    /// The mesh, reading the file when it is one (call without the GIL).
    pub fn into_mesh(self) -> Result<MeshData, rangefuse::LoadError> {
        match self {
            MeshInput::Path(p) => read_mesh(&p),
            MeshInput::Data(d) => Ok(d),
        }
    }
}

/// `(n, 3)` float vertices and `(m, 3)` integer faces as a mesh, indices checked.
fn arrays<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<MeshData> {
    let np = py.import("numpy")?;
    let as_array = |obj: &Bound<'py, PyAny>, dtype: &str| -> PyResult<Bound<'py, PyAny>> {
        np.call_method1("ascontiguousarray", (obj, dtype))
    };
    let v = as_array(vertices, "float64")?;
    let v: PyReadonlyArray2<'_, f64> = v.extract().map_err(|_| {
        errors::parameter_message(
            py,
            format!("{name}: vertices must be an (n, 3) array of numbers"),
        )
    })?;
    let f = as_array(faces, "int64")?;
    let f: PyReadonlyArray2<'_, i64> = f.extract().map_err(|_| {
        errors::parameter_message(
            py,
            format!("{name}: faces must be an (m, 3) array of integers"),
        )
    })?;
    if v.shape()[1] != 3 && v.shape()[0] > 0 {
        return Err(errors::parameter_message(
            py,
            format!(
                "{name}: vertices have shape {:?}, expected (n, 3)",
                v.shape()
            ),
        ));
    }
    if f.shape()[1] != 3 && f.shape()[0] > 0 {
        return Err(errors::parameter_message(
            py,
            format!("{name}: faces have shape {:?}, expected (m, 3)", f.shape()),
        ));
    }
    let vs = v.as_slice()?;
    let fs = f.as_slice()?;
    let n = v.shape()[0];
    let vertices: Vec<[f64; 3]> = vs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(i) = vertices
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(errors::parameter_message(
            py,
            format!("{name}: vertex {i}: coordinate is NaN or infinite"),
        ));
    }
    let mut out = Vec::with_capacity(fs.len() / 3);
    for (k, c) in fs.chunks_exact(3).enumerate() {
        if let Some(&bad) = c.iter().find(|&&i| i < 0 || i as usize >= n) {
            return Err(errors::parameter_message(
                py,
                format!("{name}: face {k}: vertex index {bad} out of range ({n} vertices)"),
            ));
        }
        out.push([c[0] as u32, c[1] as u32, c[2] as u32]);
    }
    Ok(MeshData {
        vertices,
        faces: out,
        degenerate_faces: 0,
    })
}
