//! `rangefuse.reconstruct` and the `Mesh` class.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use rangefuse::io::ply::{write_mesh, Positions};
use rangefuse::mesh::TriMesh;
use rangefuse::pipeline::{reconstruct as core_reconstruct, ReconstructError, ReconstructOptions};

use crate::arrays;
use crate::errors;
use crate::progress::{with_progress, PyProgress};
use crate::scan_set::PyScanSet;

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

    /// Writes the mesh as binary PLY with normals and quality (complete or not at all).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let m = Arc::clone(&self.mesh);
        let origin = self.origin;
        py.detach(move || {
            let world: Vec<[f64; 3]>;
            let positions = if origin == [0.0; 3] {
                Positions::F32(&m.vertices)
            } else {
                world = m
                    .vertices
                    .iter()
                    .map(|v| [0, 1, 2].map(|a| v[a] as f64 + origin[a]))
                    .collect();
                Positions::F64(&world)
            };
            write_mesh(
                &path,
                positions,
                Some(&m.normals),
                Some(&m.quality),
                None,
                &m.faces,
            )
        })
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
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

/// Reconstructs one mesh from `scanset` (loaded with normals) through the weighted MLS
/// surface and Marching Cubes.
///
/// `voxel` (world units; default one median sample spacing) or `resolution` (cells
/// along the longest side); `smoothing` (support h in spacings, 1.5); `operator`
/// (`"surfel"` or `"imls"`); `weights` (`"all"`, `"geodesic"`, `"sampling"`,
/// `"none"`); `min_quality` (drop triangles with a vertex below it); `support`
/// (coverage fraction below which the surface is undefined, 0.2); `adaptive` (False:
/// widen the support where range maps disagree, docs/design.md section 5) with `kappa` (6)
/// and `max_support` (2, multiples of h) and the measure's `misalign_fraction`,
/// `misalign_seed`, `misalign_neighbors`, `misalign_iterations`; `threads`.
/// Sharp features: `operator = "rimls"` (robust implicit MLS, Oztireli et al. 2009)
/// with `sigma_r` (0.5, multiples of the support radius), `sigma_n` (0.75) and
/// `rimls_iterations` (4); `extractor` (`"mc"` or `"emc"`, Extended Marching Cubes,
/// Kobbelt et al. 2001) with `feature_angle` (30 degrees). Both in-core only.
/// `progress` (True: tqdm bars; or a callable receiving `(stage, done, total)`).
/// Raises `ParameterError` for out-of-range parameters and for a keyword that has no
/// effect with the others (`kappa` without `adaptive=True`, naming both).
#[pyfunction]
#[pyo3(signature = (scanset, *, voxel = None, resolution = None, smoothing = None, operator = "surfel",
    weights = "all", min_quality = None, support = None, adaptive = false, kappa = None,
    max_support = None, misalign_fraction = None, misalign_seed = None, misalign_neighbors = None,
    misalign_iterations = None, threads = None, extractor = "mc", feature_angle = None,
    sigma_r = None, sigma_n = None, rimls_iterations = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn reconstruct(
    py: Python<'_>,
    scanset: &PyScanSet,
    voxel: Option<f64>,
    resolution: Option<usize>,
    smoothing: Option<f64>,
    operator: &str,
    weights: &str,
    min_quality: Option<f32>,
    support: Option<f64>,
    adaptive: bool,
    kappa: Option<f64>,
    max_support: Option<f64>,
    misalign_fraction: Option<f64>,
    misalign_seed: Option<u64>,
    misalign_neighbors: Option<usize>,
    misalign_iterations: Option<usize>,
    threads: Option<usize>,
    extractor: &str,
    feature_angle: Option<f64>,
    sigma_r: Option<f64>,
    sigma_n: Option<f64>,
    rimls_iterations: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyMesh> {
    let given: [(&str, Option<String>); 19] = [
        ("voxel", voxel.map(|v| v.to_string())),
        ("resolution", resolution.map(|v| v.to_string())),
        ("smoothing", smoothing.map(|v| v.to_string())),
        ("operator", Some(operator.to_string())),
        ("weights", Some(weights.to_string())),
        ("min_quality", min_quality.map(|v| v.to_string())),
        ("support", support.map(|v| v.to_string())),
        ("adaptive", Some(adaptive.to_string())),
        ("kappa", kappa.map(|v| v.to_string())),
        ("max_support", max_support.map(|v| v.to_string())),
        (
            "misalign_fraction",
            misalign_fraction.map(|v| v.to_string()),
        ),
        ("misalign_seed", misalign_seed.map(|v| v.to_string())),
        (
            "misalign_neighbors",
            misalign_neighbors.map(|v| v.to_string()),
        ),
        (
            "misalign_iterations",
            misalign_iterations.map(|v| v.to_string()),
        ),
        ("extractor", Some(extractor.to_string())),
        ("feature_angle", feature_angle.map(|v| v.to_string())),
        ("sigma_r", sigma_r.map(|v| v.to_string())),
        ("sigma_n", sigma_n.map(|v| v.to_string())),
        ("rimls_iterations", rimls_iterations.map(|v| v.to_string())),
    ];
    let mut options = ReconstructOptions::new();
    for (name, value) in given {
        if let Some(v) = value {
            options
                .set(name, &v)
                .map_err(|e| errors::option_error(py, &e))?;
        }
    }
    let p = options
        .build()
        .map_err(|e| errors::option_error(py, &e))?
        .params;
    let reporter = PyProgress::from_arg(py, progress)?;
    let set = Arc::clone(scanset.inner());
    let origin = set.origin;
    let result = py.detach(|| {
        with_progress(&reporter, |bar| {
            let run = || core_reconstruct(&set, &p, bar);
            match threads {
                Some(n) => rangefuse::parallel::with_threads(n, run),
                None => run(),
            }
        })
    })?;
    match result {
        Ok((mesh, _)) => Ok(PyMesh {
            mesh: Arc::new(mesh),
            origin,
        }),
        Err(ReconstructError::Param(e)) => Err(errors::parameter_error(py, &e)),
        // The grid would not fit: a voxel too small for the data, a parameter problem.
        Err(e @ (ReconstructError::TooManyCells { .. } | ReconstructError::MemoryLimit { .. })) => {
            Err(errors::parameter_message(py, e.to_string()))
        }
        Err(e @ (ReconstructError::NoSamples | ReconstructError::Unsupported(_))) => {
            Err(errors::RangefuseError::new_err(e.to_string()))
        }
    }
}
