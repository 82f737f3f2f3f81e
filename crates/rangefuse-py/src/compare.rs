//! `rangefuse.compare`: a mesh scored against a reference.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use pyo3::IntoPyObjectExt;
use rangefuse::io::MeshFormat;
use rangefuse::metrics::{compare_meshes, fit_rigid, CompareParams, MeshDistance, MetricsError};
use rangefuse::NoProgress;
use rangefuse_cli::compare::{rigid_json, write_distances};

use crate::errors;
use crate::mesh_input::MeshInput;

/// Compares `mesh` with `reference` (both a path to a .ply / .off / .obj file, a `Mesh`,
/// or a `(vertices, faces)` pair of arrays, in the same frame), as `rangefuse compare
/// --json` does: accuracy (mesh to reference) and completeness (reference to mesh)
/// point-to-surface distances on `samples` area-uniform random points (mean, median, p90, p95, p99, max; absolute and relative to the reference's bounding
/// box diagonal), Chamfer and Hausdorff distances, normal consistency, the F-score at
/// `threshold` (world units; default 1 % of the diagonal), and the topology of `mesh`.
///
/// `samples` (200000), `vertices` (False: from the random points only, purely
/// area-uniform; True: from the vertices too), `seed` (24301), `threads`. `rigid`:
/// score the mesh after moving it rigidly onto the reference (robust point-to-plane
/// ICP), the dict's `rigid_fit` saying by how much (`rangefuse compare --rigid`).
/// `distances`: also write the (moved) mesh with the distance of each vertex to the
/// reference, as `--distances` does (format by extension: PLY with the float vertex
/// property `distance` and colours, `ascii=True` for ASCII PLY; OBJ, OFF, GLB with
/// the colours; STL geometry only). Returns a
/// dict; with `return_distances=True`, `(dict, distances)`, the float64 distance of
/// each vertex of `mesh` to `reference` (an error map). Raises
/// `ParameterError` for out-of-range parameters, `FormatError` / `ScanNotFoundError` /
/// `UnsupportedInputError` for a file that cannot be read, `SimulationError` when the
/// reference has no triangle. The GIL is released.
#[pyfunction]
#[pyo3(signature = (mesh, reference, *, samples = None, vertices = false, threshold = None, seed = None,
    rigid = false, distances = None, ascii = false, threads = None, return_distances = false))]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    samples: Option<usize>,
    vertices: bool,
    threshold: Option<f64>,
    seed: Option<u64>,
    rigid: bool,
    distances: Option<PathBuf>,
    ascii: bool,
    threads: Option<usize>,
    return_distances: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let a = MeshInput::extract(py, mesh, "mesh")?;
    let b = MeshInput::extract(py, reference, "reference")?;
    if ascii && distances.is_none() {
        return Err(errors::parameter_message(
            py,
            "parameter ascii needs distances (it is the distance map's PLY encoding)".into(),
        ));
    }
    // The distance map's format and folder, before the work (as the command checks).
    let distance_map = match distances {
        Some(p) => {
            let format =
                MeshFormat::from_path(&p, ascii).map_err(|e| errors::write_error(py, &e))?;
            rangefuse::io::atomic::check_writable(&p).map_err(|e| errors::write_error(py, &e))?;
            Some((p, format))
        }
        None => None,
    };
    if let Some(t) = threshold {
        if !(t.is_finite() && t >= 0.0) {
            return Err(errors::parameter_message(
                py,
                format!("parameter threshold = {t}: must be a finite length >= 0"),
            ));
        }
    }
    if samples.is_some_and(|n| n > 100_000_000) {
        return Err(errors::parameter_message(
            py,
            format!(
                "parameter samples = {}: must be at most 100000000",
                samples.unwrap_or(0)
            ),
        ));
    }
    let d = CompareParams::default();
    let params = CompareParams {
        samples: samples.unwrap_or(d.samples),
        vertices,
        seed: seed.unwrap_or(d.seed),
        far: threshold,
    };
    let names = (
        a.path()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "mesh".into()),
        b.path()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "reference".into()),
    );
    let result = py.detach(move || {
        let run = || -> Result<(String, Option<Vec<f64>>), Failure> {
            let (ma, mb) = rangefuse::parallel::join(|| a.into_mesh(), || b.into_mesh());
            let (ma, mb) = (ma.map_err(Failure::Load)?, mb.map_err(Failure::Load)?);
            if mb.faces.is_empty() {
                return Err(Failure::Empty);
            }
            let fit = if rigid {
                let fit = fit_rigid(&ma, &mb);
                if let Some(why) = &fit.failure {
                    return Err(Failure::Rigid(why.clone()));
                }
                Some(fit)
            } else {
                None
            };
            let ma = match &fit {
                Some(f) => rangefuse::metrics::rigid::moved(&ma, f),
                None => ma,
            };
            let r = compare_meshes(&ma, &mb, &params, &NoProgress).map_err(Failure::Metrics)?;
            if let Some((path, format)) = &distance_map {
                write_distances(path, *format, &ma, &mb).map_err(Failure::Write)?;
            }
            let mut json = r.to_json();
            if let Some(f) = &fit {
                json = json.with("rigid_fit", rigid_json(f));
            }
            let distances = if return_distances {
                let surface = MeshDistance::new(&mb).map_err(Failure::Metrics)?;
                Some(surface.distances(&ma.vertices))
            } else {
                None
            };
            Ok((json.pretty(), distances))
        };
        match threads {
            Some(n) => rangefuse::parallel::with_threads(n, run),
            None => run(),
        }
    });
    match result {
        Ok((text, None)) => errors::json_dict(py, &text)?.into_bound_py_any(py),
        Ok((text, Some(d))) => {
            let dict = errors::json_dict(py, &text)?;
            let d = crate::arrays::vector(py, &d);
            PyTuple::new(py, [dict.into_any(), d.into_any()])?.into_bound_py_any(py)
        }
        Err(Failure::Load(e)) => Err(errors::load_error(py, &e)),
        Err(Failure::Empty) => Err(errors::simulation_message(
            py,
            format!("{}: the reference has no triangles", names.1),
        )),
        Err(Failure::Metrics(e)) => Err(errors::metrics_error(
            py,
            &e,
            &format!("{} vs {}", names.0, names.1),
        )),
        Err(Failure::Rigid(why)) => Err(errors::simulation_message(
            py,
            format!("{}: no rigid fit onto the reference: {why}", names.0),
        )),
        Err(Failure::Write(e)) => {
            let io = e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>().is_some()
                    || c.downcast_ref::<rangefuse::WriteError>().is_some()
            });
            let message = format!("{e:#}");
            Err(if io {
                pyo3::exceptions::PyOSError::new_err(message)
            } else {
                errors::RangefuseError::new_err(message)
            })
        }
    }
}

enum Failure {
    Load(rangefuse::LoadError),
    Empty,
    Metrics(MetricsError),
    Rigid(String),
    Write(anyhow::Error),
}
