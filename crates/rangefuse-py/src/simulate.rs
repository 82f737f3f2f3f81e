//! `rangefuse.simulate`: the virtual range scanner, writing a campaign folder.

use std::path::PathBuf;

use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rangefuse::simulate::{
    read_viewpoints, simulate as core_simulate, simulation_json, write_simulation, Layout,
    SimulateError, SimulateParams, ViewSpec,
};

use crate::errors;
use crate::mesh_input::MeshInput;
use crate::progress::{with_progress, PyProgress};

/// Scans `mesh` with the virtual range scanner and writes the campaign into the folder
/// `output` (created when missing): one PLY range map per view (in the scanner's
/// frame, with its `range_grid`), `scans.conf` and `scans.aln` (registered poses: the
/// true ones with the injected misalignment), `true_poses.conf`, `truth.ply` and
/// `simulation.json`. Returns the content of `simulation.json` as a dict, plus
/// `folder`.
///
/// `mesh`: a path (.ply, .off, .obj), a `Mesh`, or a `(vertices, faces)` pair of arrays.
/// Keyword parameters mirror `rangefuse simulate` (unset: the library's defaults; lengths
/// in the mesh's units): `views` (10), `layout` (`"sphere"` or `"turntable"`),
/// `viewpoints` (a file, or rows of 3, 6 or 9 numbers: position [target [up]]),
/// `elevation` (15), `top` (2), `top_elevation` (60), `up` (`"y"`, an axis name or 3
/// numbers), `width` (640), `height` (480), `fov` (40 degrees), `distance` (fit),
/// `noise` (1e-4 of the diagonal), `noise_distance_power` (0), `noise_grazing` (0),
/// `max_angle` (75), `discontinuity` (8), `discontinuity_width` (1), `rotation` (0.02
/// degrees), `translation` (1e-4 of the diagonal), `anchor` (True: the first view keeps its
/// true pose; False: `--no-anchor`),
/// `resolution_spread` (0), `noise_spread` (1: each view's noise times `F^(u - 1/2)`,
/// `u` uniform per view), `outliers` (0), `outlier_range` (0.02 of the diagonal),
/// `scale` (1), `seed` (0), `threads`.
///
/// Raises `ParameterError` for out-of-range parameters, `FormatError` /
/// `ScanNotFoundError` / `UnsupportedInputError` for a mesh or viewpoint file that
/// cannot be read, `SimulationError` when the mesh has no triangle or a view sees
/// nothing, `OSError` when the folder cannot be written. `progress`: True for tqdm bars,
/// or a callable receiving `(stage, done, total)`. The GIL is released.
#[pyfunction]
#[pyo3(signature = (mesh, output, *, views = None, layout = "sphere", viewpoints = None,
    elevation = None, top = None, top_elevation = None, up = None, width = None, height = None,
    fov = None, distance = None, noise = None, noise_distance_power = None, noise_grazing = None,
    max_angle = None, discontinuity = None, discontinuity_width = None, rotation = None,
    translation = None, anchor = true, resolution_spread = None, noise_spread = None, outliers = None,
    outlier_range = None, scale = None, seed = None, threads = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, PyAny>,
    output: PathBuf,
    views: Option<usize>,
    layout: &str,
    viewpoints: Option<&Bound<'py, PyAny>>,
    elevation: Option<f64>,
    top: Option<usize>,
    top_elevation: Option<f64>,
    up: Option<&Bound<'py, PyAny>>,
    width: Option<usize>,
    height: Option<usize>,
    fov: Option<f64>,
    distance: Option<f64>,
    noise: Option<f64>,
    noise_distance_power: Option<f64>,
    noise_grazing: Option<f64>,
    max_angle: Option<f64>,
    discontinuity: Option<f64>,
    discontinuity_width: Option<usize>,
    rotation: Option<f64>,
    translation: Option<f64>,
    anchor: bool,
    resolution_spread: Option<f64>,
    noise_spread: Option<f64>,
    outliers: Option<f64>,
    outlier_range: Option<f64>,
    scale: Option<f64>,
    seed: Option<u64>,
    threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let input = MeshInput::extract(py, mesh, "mesh")?;
    let d = SimulateParams::default();
    let views = views.unwrap_or(d.views);
    let layout = match viewpoints {
        Some(v) => Layout::Given(view_specs(py, v)?),
        None => match layout {
            "sphere" => {
                if elevation.is_some() || top.is_some() || top_elevation.is_some() {
                    return Err(errors::parameter_message(
                        py,
                        "elevation, top and top_elevation need layout='turntable'".into(),
                    ));
                }
                Layout::Sphere
            }
            "turntable" => match Layout::turntable(views) {
                Layout::Turntable {
                    elevation: e,
                    top: t,
                    top_elevation: te,
                } => Layout::Turntable {
                    elevation: elevation.unwrap_or(e),
                    top: top.unwrap_or(t),
                    top_elevation: top_elevation.unwrap_or(te),
                },
                other => other,
            },
            _ => {
                return Err(errors::parameter_message(
                    py,
                    format!("parameter layout = '{layout}': expected 'sphere' or 'turntable'"),
                ))
            }
        },
    };
    let params = SimulateParams {
        views,
        layout,
        up: match up {
            Some(u) => axis(py, u)?,
            None => d.up,
        },
        width: width.unwrap_or(d.width),
        height: height.unwrap_or(d.height),
        fov: fov.unwrap_or(d.fov),
        distance,
        noise,
        noise_distance_power: noise_distance_power.unwrap_or(d.noise_distance_power),
        noise_grazing: noise_grazing.unwrap_or(d.noise_grazing),
        max_angle: max_angle.unwrap_or(d.max_angle),
        discontinuity: discontinuity.unwrap_or(d.discontinuity),
        discontinuity_width: discontinuity_width.unwrap_or(d.discontinuity_width),
        rotation: rotation.unwrap_or(d.rotation),
        translation,
        anchor_first: anchor,
        resolution_spread: resolution_spread.unwrap_or(d.resolution_spread),
        noise_spread: noise_spread.unwrap_or(d.noise_spread),
        outliers: outliers.unwrap_or(d.outliers),
        outlier_range,
        scale: scale.unwrap_or(d.scale),
        seed: seed.unwrap_or(d.seed),
    };
    params
        .validate()
        .map_err(|e| errors::parameter_error(py, &e))?;
    let source = input.path().cloned();
    let folder = output.clone();
    let reporter = PyProgress::from_arg(py, progress)?;
    let result = py.detach(|| {
        with_progress(&reporter, |bar| {
            let run = || -> Result<String, Failure> {
                let mesh = input.into_mesh().map_err(Failure::Load)?;
                let sim = core_simulate(&mesh, &params, bar).map_err(Failure::Simulate)?;
                write_simulation(&output, &sim, &mesh, source.as_deref(), bar)
                    .map_err(|e| Failure::Write(e.to_string()))?;
                Ok(simulation_json(
                    &sim,
                    source.as_deref(),
                    mesh.vertices.len(),
                    mesh.faces.len(),
                )
                .pretty())
            };
            match threads {
                Some(n) => rangefuse::parallel::with_threads(n, run),
                None => run(),
            }
        })
    })?;
    let text = match result {
        Ok(t) => t,
        Err(Failure::Load(e)) => return Err(errors::load_error(py, &e)),
        Err(Failure::Simulate(e)) => return Err(errors::simulate_error(py, &e)),
        Err(Failure::Write(m)) => return Err(PyOSError::new_err(m)),
    };
    let dict = errors::json_dict(py, &text)?;
    dict.set_item("folder", folder.display().to_string())?;
    Ok(dict)
}

enum Failure {
    Load(rangefuse::LoadError),
    Simulate(SimulateError),
    Write(String),
}

/// A viewpoint file, or rows of 3, 6 or 9 numbers.
fn view_specs(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<Vec<ViewSpec>> {
    if v.is_instance_of::<PyString>() || v.hasattr("__fspath__")? {
        let path: PathBuf = v.extract()?;
        let specs = py
            .detach(move || read_viewpoints(&path))
            .map_err(|e| errors::load_error(py, &e))?;
        return Ok(specs);
    }
    let rows: Vec<Vec<f64>> = v.extract().map_err(|_| {
        errors::parameter_message(
            py,
            "viewpoints: expected a file or rows of 3, 6 or 9 numbers (position [target [up]])"
                .into(),
        )
    })?;
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            if ![3, 6, 9].contains(&r.len()) {
                return Err(errors::parameter_message(
                    py,
                    format!(
                        "viewpoints[{i}]: expected 3, 6 or 9 numbers, got {}",
                        r.len()
                    ),
                ));
            }
            let t = |k: usize| [r[k], r[k + 1], r[k + 2]];
            Ok(ViewSpec {
                position: t(0),
                target: (r.len() >= 6).then(|| t(3)),
                up: (r.len() == 9).then(|| t(6)),
            })
        })
        .collect()
}

/// `"x"`, `"-z"`, ... or three numbers.
fn axis(py: Python<'_>, u: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    if let Ok(s) = u.extract::<String>() {
        let (sign, name) = match s.strip_prefix('-') {
            Some(r) => (-1.0, r),
            None => (1.0, s.as_str()),
        };
        let a = match name {
            "x" => [1.0, 0.0, 0.0],
            "y" => [0.0, 1.0, 0.0],
            "z" => [0.0, 0.0, 1.0],
            _ => {
                return Err(errors::parameter_message(
                    py,
                    format!("parameter up = '{s}': expected 'x', 'y', 'z', '-x', '-y', '-z' or three numbers"),
                ))
            }
        };
        return Ok(a.map(|c| sign * c));
    }
    u.extract::<[f64; 3]>().map_err(|_| {
        errors::parameter_message(
            py,
            "parameter up: expected an axis name or three numbers".into(),
        )
    })
}
