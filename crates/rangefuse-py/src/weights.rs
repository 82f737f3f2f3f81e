//! `rangefuse.compute_weights`: per-range-map sample weights as numpy arrays.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rangefuse::weights::{
    attach_misalignment, compute_weights as core_compute, BorderMode, DensityMode, MisalignParams,
    WeightParams,
};

use crate::arrays;
use crate::errors;
use crate::progress::{with_progress, PyProgress};
use crate::scan_set::PyScanSet;

/// Computes the per-sample weights of every range map of `scanset` (paper sections 4.1
/// and 4.2): border, geodesic distance to the border, sampling quality, final weight.
///
/// Keyword parameters mirror `rangefuse weights` (unset: the library's defaults):
/// `k` (16), `epsilon` (2, spacings), `border` (`"auto"`, `"topology"`, `"points"`),
/// `border_threshold` (0.5), `coherence` (True), `depth_jump` (4, spacings), `blend`
/// (8, spacings) or `blend_world` (world units), `floor` (1e-3), `density`
/// (`"area"` default, `"paper"`, `"none"`), `density_h` (2, spacings), `confidence`
/// (True; False ignores the scanner's per-sample confidence, `--no-confidence`), `misalignment` (True: also the global misalignment measure, over all range
/// maps), `misalign_fraction` (0.1), `misalign_seed` (0), `misalign_neighbors` (32),
/// `misalign_iterations` (3), `threads`, `progress` (True: tqdm bars; or a callable
/// receiving `(stage, done, total)`). `output`: a folder to write one weights PLY per
/// range map into, as `rangefuse weights -o` does (world coordinates, the weights as
/// vertex properties, vertex colours of `color`: `"weight"` default, `"geodesic"`,
/// `"sampling"`, `"border"`, `"misalignment"`).
///
/// Returns one dict per range map, in order, with float32 arrays of shape `(n,)`:
/// `border_probability`, `geodesic` (world units, +inf when the range map has no
/// border), `geodesic_weight`, `sampling_quality`, `density_weight`, `weight`; a bool
/// array `is_border`; `misalignment` (world units; absent with `misalignment=False`);
/// floats `spacing` and `blend` (world units); bool
/// `topological_border`; and `timings`, a dict of seconds (`graph`, `geodesic`,
/// `sampling`). Raises `ParameterError` for out-of-range parameters and for a keyword
/// that has no effect with the others (`density_h` without `density='paper'`, the
/// `misalign_*` with `misalignment=False`, `border_threshold` with
/// `border='topology'`), naming both.
#[pyfunction]
#[pyo3(signature = (scanset, *, k = None, epsilon = None, border = "auto", border_threshold = None,
    coherence = true, depth_jump = None, blend = None, blend_world = None, floor = None,
    density = "area", density_h = None, confidence = true, misalignment = true,
    misalign_fraction = None, misalign_seed = None, misalign_neighbors = None,
    misalign_iterations = None, threads = None, progress = None, output = None, color = "weight"))]
#[allow(clippy::too_many_arguments)]
pub fn compute_weights<'py>(
    py: Python<'py>,
    scanset: &PyScanSet,
    k: Option<usize>,
    epsilon: Option<f32>,
    border: &str,
    border_threshold: Option<f32>,
    coherence: bool,
    depth_jump: Option<f32>,
    blend: Option<f32>,
    blend_world: Option<f32>,
    floor: Option<f32>,
    density: &str,
    density_h: Option<f32>,
    confidence: bool,
    misalignment: bool,
    misalign_fraction: Option<f64>,
    misalign_seed: Option<u64>,
    misalign_neighbors: Option<usize>,
    misalign_iterations: Option<usize>,
    threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
    output: Option<std::path::PathBuf>,
    color: &str,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let color_by = rangefuse::weights::ColorBy::parse(color).ok_or_else(|| {
        errors::parameter_message(
            py,
            format!("parameter color = '{color}': expected 'weight', 'geodesic', 'sampling', 'border' or 'misalignment'"),
        )
    })?;
    if output.is_none() && color != "weight" {
        return Err(errors::parameter_message(
            py,
            "parameter color has no effect without output (it colours the PLYs written)".into(),
        ));
    }
    if !misalignment && color_by == rangefuse::weights::ColorBy::Misalignment {
        return Err(errors::parameter_message(
            py,
            "parameter color = 'misalignment' needs misalignment=True".into(),
        ));
    }
    let mp = misalign_params(
        misalign_fraction,
        misalign_seed,
        misalign_neighbors,
        misalign_iterations,
    );
    mp.validate().map_err(|e| errors::parameter_error(py, &e))?;
    let mut p = WeightParams {
        border: BorderMode::parse(border).ok_or_else(|| {
            errors::parameter_message(
                py,
                format!("parameter border = '{border}': expected 'auto', 'topology' or 'points'"),
            )
        })?,
        density: DensityMode::parse(density).ok_or_else(|| {
            errors::parameter_message(
                py,
                format!("parameter density = '{density}': expected 'paper', 'area' or 'none'"),
            )
        })?,
        blend_world,
        use_confidence: confidence,
        ..Default::default()
    };
    p.point_border.coherence = coherence;
    if let Some(v) = k {
        p.k = v;
    }
    if let Some(v) = epsilon {
        p.epsilon = v;
    }
    if let Some(v) = border_threshold {
        p.point_border.threshold = v;
    }
    if let Some(v) = depth_jump {
        p.topology_border.depth_jump = v;
    }
    if let Some(v) = blend {
        p.blend = v;
    }
    if let Some(v) = floor {
        p.geodesic_floor = v;
    }
    if let Some(v) = density_h {
        p.density_h = v;
    }
    let given = [
        ("misalign_fraction", misalign_fraction.is_some()),
        ("misalign_seed", misalign_seed.is_some()),
        ("misalign_neighbors", misalign_neighbors.is_some()),
        ("misalign_iterations", misalign_iterations.is_some()),
        ("density_h", density_h.is_some()),
        ("border_threshold", border_threshold.is_some()),
        ("blend", blend.is_some()),
        ("blend_world", blend_world.is_some()),
    ];
    let given: Vec<&str> = given.iter().filter(|(_, g)| *g).map(|(n, _)| *n).collect();
    rangefuse::options::check_weight_options(&p, misalignment, &given)
        .map_err(|e| errors::option_error(py, &e))?;
    p.validate().map_err(|e| errors::parameter_error(py, &e))?;
    let reporter = PyProgress::from_arg(py, progress)?;
    let set = Arc::clone(scanset.inner());
    if let Some(dir) = &output {
        // Tried before the work, as the command does.
        std::fs::create_dir_all(dir).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "{}: cannot create the output folder: {e}",
                dir.display()
            ))
        })?;
        rangefuse::io::atomic::check_writable(&dir.join("weights.ply"))
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))?;
    }
    let weights = py
        .detach(|| {
            with_progress(&reporter, |bar| {
                let run = || {
                    let mut ws = core_compute(&set, &p, bar);
                    if misalignment {
                        // Validated above: the measure cannot fail here.
                        let _ = attach_misalignment(&set, &mut ws, &mp, bar);
                    }
                    let written = match &output {
                        Some(dir) => {
                            rangefuse::weights::write_weights_folder(dir, &set, &ws, color_by, bar)
                                .map(drop)
                        }
                        None => Ok(()),
                    };
                    written.map(|()| ws)
                };
                match threads {
                    Some(n) => rangefuse::parallel::with_threads(n, run),
                    None => run(),
                }
            })
        })?
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))?;
    weights
        .iter()
        .map(|w| {
            let d = PyDict::new(py);
            d.set_item(
                "border_probability",
                arrays::vector(py, &w.border_probability),
            )?;
            d.set_item("is_border", arrays::vector(py, &w.is_border))?;
            d.set_item("geodesic", arrays::vector(py, &w.geodesic))?;
            d.set_item("geodesic_weight", arrays::vector(py, &w.geodesic_weight))?;
            d.set_item("sampling_quality", arrays::vector(py, &w.sampling_quality))?;
            d.set_item("density_weight", arrays::vector(py, &w.density_weight))?;
            d.set_item("weight", arrays::vector(py, &w.weight))?;
            if misalignment {
                d.set_item("misalignment", arrays::vector(py, &w.misalignment))?;
            }
            d.set_item("spacing", w.spacing)?;
            d.set_item("blend", w.blend)?;
            d.set_item("topological_border", w.topological_border)?;
            let t = PyDict::new(py);
            t.set_item("graph", w.timings.graph)?;
            t.set_item("geodesic", w.timings.geodesic)?;
            t.set_item("sampling", w.timings.sampling)?;
            d.set_item("timings", t)?;
            Ok(d)
        })
        .collect()
}

/// The misalignment measure's parameters from the keywords (unset: the defaults).
pub fn misalign_params(
    fraction: Option<f64>,
    seed: Option<u64>,
    neighbors: Option<usize>,
    iterations: Option<usize>,
) -> MisalignParams {
    let mut p = MisalignParams::default();
    if let Some(v) = fraction {
        p.fraction = v;
    }
    if let Some(v) = seed {
        p.seed = v;
    }
    if let Some(v) = neighbors {
        p.neighbors = v;
    }
    if let Some(v) = iterations {
        p.iterations = v;
    }
    p
}
