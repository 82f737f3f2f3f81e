//! `rangefuse.plan_tiles`, `rangefuse.run_tile` and `rangefuse.merge_tiles`: the steps
//! of the tiled path (`rangefuse plan`, `rangefuse tile`, `rangefuse merge`) in the
//! calling process, each returning a dict of what it did (nothing is printed), for
//! `rangefuse.distributed` to run as tasks on the workers. Also the plan in steps
//! (`_plan_start`, `_plan_range_map` per range map, `_plan_finish`), so that each
//! range map's pass is a task of its own, and `_tiled_options`, which checks the
//! options before any task is submitted.
//!
//! The reconstruction's options are keywords by their library names (those of
//! `rangefuse.reconstruct`), handed to the library's options builder as the command
//! line hands its flags: an option the library gains needs nothing here. The GIL is
//! released during the work.

use std::path::{Path, PathBuf};
use std::time::Instant;

use pyo3::conversion::FromPyObjectOwned;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyInt, PyList, PyString};
use pyo3::IntoPyObjectExt;
use rangefuse::io::MeshFormat;
use rangefuse::pipeline::out_of_core::{
    merge, plan, plan_finish, plan_range_map, plan_start, read_plan, run_tile as library_tile,
    MapPass, OutOfCoreError, OutOfCoreParams, PlanStart, PlanSummary, WorkDir,
};
use rangefuse::pipeline::{ReconstructOptions, TileParams};
use rangefuse::progress::NoProgress;

use crate::errors;

/// The tile budget of the command line's `plan` when none is given.
const DEFAULT_MEMORY_LIMIT: &str = "2GB";

/// The tile edge the command line accepts (`--tile-bricks`), bricks.
const TILE_BRICKS: std::ops::RangeInclusive<i32> = 1..=4096;

/// An option's value as the builder's text: `true`/`false` for a bool, the decimal
/// for an int, the shortest round-trip form for a float, a string as it is; `None`
/// for `None` (the option is not set).
fn option_text(py: Python<'_>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
    if value.is_none() {
        return Ok(None);
    }
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(Some(b.is_true().to_string()));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(Some(value.str()?.to_string()));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(Some(s.to_cow()?.into_owned()));
    }
    if let Ok(v) = value.extract::<f64>() {
        return Ok(Some(v.to_string()));
    }
    let ty = value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    Err(errors::parameter_message(
        py,
        format!("parameter {name}: expected a number, a string or a bool, got {ty}"),
    ))
}

/// The reconstruction options of the keywords `options` (those not `None`); a name
/// that is no option is a `TypeError`, as an unknown keyword is in Python.
fn reconstruct_options(
    py: Python<'_>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<ReconstructOptions> {
    let mut o = ReconstructOptions::new();
    let Some(options) = options else {
        return Ok(o);
    };
    for (k, v) in options.iter() {
        let name: String = k.extract()?;
        if !ReconstructOptions::names().any(|n| n == name) {
            // As Python says of a keyword a function does not take.
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "unexpected keyword argument '{name}': not an option of the reconstruction (those of rangefuse.reconstruct)"
            )));
        }
        if let Some(text) = option_text(py, &name, &v)? {
            o.set(&name, &text)
                .map_err(|e| errors::option_error(py, &e))?;
        }
    }
    Ok(o)
}

/// The memory limit in bytes: a whole number of bytes or a size (`"2GB"`, `"512MiB"`).
fn memory_limit(py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    let bad = |why: String| errors::parameter_message(py, format!("memory_limit: {why}"));
    let Some(v) = value.filter(|v| !v.is_none()) else {
        return rangefuse_cli::args::parse_size(DEFAULT_MEMORY_LIMIT).map_err(bad);
    };
    if v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>() {
        return match v.extract::<u64>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(bad(format!("{v} bytes is out of range"))),
        };
    }
    let text: String = v
        .extract()
        .map_err(|_| bad("expected a size such as '2GB' or a number of bytes".into()))?;
    rangefuse_cli::args::parse_size(&text).map_err(bad)
}

/// The out-of-core parameters of the tile keywords and the options.
fn tiled_params(
    py: Python<'_>,
    memory_limit_arg: Option<&Bound<'_, PyAny>>,
    tile_bricks: Option<i32>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<OutOfCoreParams> {
    if let Some(b) = tile_bricks.filter(|b| !TILE_BRICKS.contains(b)) {
        return Err(errors::parameter_message(
            py,
            format!(
                "tile_bricks = {b} is out of range (expected {} to {})",
                TILE_BRICKS.start(),
                TILE_BRICKS.end()
            ),
        ));
    }
    Ok(OutOfCoreParams {
        options: reconstruct_options(py, options)?,
        tiles: TileParams {
            memory_limit: memory_limit(py, memory_limit_arg)?,
            tile_bricks,
        },
        ..Default::default()
    })
}

/// A path as the text of a result's dict.
fn text(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Runs `f` with `threads` worker threads (`None`: the shared pool).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    match threads {
        Some(n) => rangefuse::parallel::with_threads(n, f),
        None => f(),
    }
}

/// `(name, seconds)` pairs as a dict, in their order.
fn stages_dict<'py>(py: Python<'py>, stages: &[(String, f64)]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, s) in stages {
        d.set_item(name, s)?;
    }
    Ok(d)
}

/// What a plan step returns: the plan and what it took.
fn plan_dict<'py>(
    py: Python<'py>,
    work: &WorkDir,
    s: &PlanSummary,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &s.stored.plan;
    let d = PyDict::new(py);
    d.set_item("plan", text(&work.plan()))?;
    d.set_item("work_dir", text(&work.root))?;
    d.set_item("tiles", p.tiles.len())?;
    d.set_item("tile_ids", (0..p.tiles.len()).collect::<Vec<_>>())?;
    d.set_item(
        "tile_samples",
        p.tiles.iter().map(|t| t.samples).collect::<Vec<_>>(),
    )?;
    d.set_item("fingerprint", s.stored.fingerprint)?;
    d.set_item("reused", s.reused)?;
    d.set_item("samples", s.stored.samples)?;
    d.set_item("range_maps", s.stored.range_maps)?;
    d.set_item("spacing", s.stored.spacing)?;
    d.set_item("voxel", p.setup.voxel)?;
    d.set_item("h", s.stored.h)?;
    d.set_item("tile_bricks", p.tile_bricks)?;
    d.set_item("tile_size", p.tile_size())?;
    d.set_item("halo", p.halo)?;
    d.set_item("estimated_bytes", p.estimated_bytes)?;
    d.set_item("warnings", &s.warnings)?;
    d.set_item("stages", stages_dict(py, &s.stages)?)?;
    d.set_item("registration", registration_dict(py, s)?)?;
    let m = match &s.stored.misalignment {
        Some(m) => {
            let md = PyDict::new(py);
            md.set_item("measured", m.measured)?;
            md.set_item("spread", m.spread)?;
            md.set_item("from_leaf", m.from_leaf)?;
            md.set_item("from_nearest", m.from_nearest)?;
            md.set_item("blocks", m.blocks)?;
            md.set_item("retried", m.retried)?;
            md.set_item("largest", m.largest)?;
            md.set_item("h_max", s.stored.h_max)?;
            Some(md)
        }
        None => None,
    };
    d.set_item("misalignment", m)?;
    Ok(d)
}

/// The registration step of a plan: the plan file's record (`mode`, `decision`:
/// `"off"`, `"kept"` or `"refined"`, `motions`: `{index: [r00, ..., r22, tx, ty, tz]}`
/// of the range maps moved, `dropped`: the pairs left out of the pose graph as
/// `[a, b]` indices) and, when the plan ran it now, `run`: what `rangefuse.reconstruct`
/// reports as its `"registration"` (the check, the refinement's pairs and range maps,
/// `dropped` by name with the reason) with `most_held_samples`, `total_samples` and
/// `surface_loads` (the range maps' surfaces held at once, read from the spools).
fn registration_dict<'py>(py: Python<'py>, s: &PlanSummary) -> PyResult<Bound<'py, PyDict>> {
    let r = &s.stored.registration;
    let d = PyDict::new(py);
    d.set_item("mode", r.mode.name())?;
    d.set_item("decision", r.decision())?;
    let motions = PyDict::new(py);
    for (k, m) in r.motions.iter().enumerate() {
        if *m != rangefuse::register::Motion::identity() {
            let v: Vec<f64> = m.r.iter().flatten().chain(&m.t).copied().collect();
            motions.set_item(k, v)?;
        }
    }
    d.set_item("motions", motions)?;
    d.set_item(
        "dropped",
        r.dropped
            .iter()
            .map(|&(a, b)| vec![a, b])
            .collect::<Vec<_>>(),
    )?;
    match &s.registration {
        Some(run) => {
            let j = errors::json_dict(py, &run.registration.to_json(r.mode).pretty())?;
            j.set_item("most_held_samples", run.most_held_samples)?;
            j.set_item("total_samples", run.total_samples)?;
            j.set_item("surface_loads", run.surface_loads)?;
            d.set_item("run", j)?;
        }
        None => d.set_item("run", py.None())?,
    }
    Ok(d)
}

/// Makes the tiled path's plan of `inputs` in `work_dir` (`rangefuse plan`): each
/// range map streamed into the tiles' sample files, then `plan.txt`. A plan already
/// there from the same inputs and parameters is reused (`"reused": True`).
///
/// `inputs`: a path or a sequence of paths (scans, `.conf`, `.aln`, `.mlp`).
/// `memory_limit`: the budget of one tile, which must also hold each range map whole
/// (`"2GB"`, `"512MiB"`, or bytes; default `"2GB"`); `tile_bricks`: the tile edge in
/// bricks of 8 cells instead of the largest that fits; `threads`: worker threads
/// (None: the shared pool). `**options`: the reconstruction's options, by the names
/// `rangefuse.reconstruct` takes (`voxel`, `operator`, `weights`, ...; `None` leaves
/// one unset; `align` runs the registration step in the plan, on the spooled range
/// maps, `adaptive` its misalignment measure); those the tiled path does not run (the
/// clean-up's `min_component` and `target_faces`) raise `ParameterError` before any
/// work.
///
/// Returns a dict: `plan` (the path of plan.txt), `work_dir`, `tiles` (count),
/// `tile_ids` (the indices `run_tile` takes), `tile_samples` (each tile's estimated
/// samples), `fingerprint`, `reused`, `samples`, `range_maps`, `spacing`, `voxel`, `h`,
/// `tile_bricks`, `tile_size`, `halo`, `estimated_bytes` (of the largest tile),
/// `warnings` (also emitted as `RangefuseWarning`), `stages` (seconds per pass) and
/// `registration` (the registration step: its decision, the refined motions, the pairs
/// dropped from the pose graph; [`registration_dict`]) and `misalignment` (with
/// `adaptive`: the measure's figures `measured`, `spread`, `from_leaf`, `from_nearest`,
/// the boxes it was computed in `blocks`, `retried`, `largest`, and the largest radius
/// `h_max`; else None).
#[pyfunction]
#[pyo3(signature = (inputs, work_dir, *, memory_limit = None, tile_bricks = None, threads = None, **options))]
pub fn plan_tiles<'py>(
    py: Python<'py>,
    inputs: &Bound<'py, PyAny>,
    work_dir: PathBuf,
    memory_limit: Option<&Bound<'py, PyAny>>,
    tile_bricks: Option<i32>,
    threads: Option<usize>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = crate::load::input_paths(inputs)?;
    let params = tiled_params(py, memory_limit, tile_bricks, options)?;
    let work = WorkDir::new(&work_dir);
    let summary = py
        .detach(|| with_threads(threads, || plan(&inputs, &params, &work, &NoProgress)))
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    errors::emit_warnings(py, &summary.warnings)?;
    plan_dict(py, &work, &summary)
}

/// Checks the options of a tiled run before any task: the options builder's rules, the
/// tiled path's refusals, the memory limit and tile size, and the output (its format
/// by extension, that it can be written). Returns `{"options": {name: text},
/// "memory_limit": bytes, "tile_bricks": int or None}`, what the plan steps take.
#[pyfunction]
#[pyo3(signature = (*, output = None, ascii = false, memory_limit = None, tile_bricks = None, **options))]
pub fn _tiled_options<'py>(
    py: Python<'py>,
    output: Option<PathBuf>,
    ascii: bool,
    memory_limit: Option<&Bound<'py, PyAny>>,
    tile_bricks: Option<i32>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let params = tiled_params(py, memory_limit, tile_bricks, options)?;
    params
        .reconstruct_params()
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    if let Some(out) = &output {
        MeshFormat::from_path(out, ascii).map_err(|e| errors::write_error(py, &e))?;
        rangefuse::io::atomic::check_writable(out).map_err(|e| errors::write_error(py, &e))?;
    } else if ascii {
        return Err(errors::parameter_message(
            py,
            "parameter ascii needs output (it is the PLY output's encoding)".into(),
        ));
    }
    settings_dict(py, &params)
}

/// The options and tile parameters as the plan steps take them back.
fn settings_dict<'py>(py: Python<'py>, params: &OutOfCoreParams) -> PyResult<Bound<'py, PyDict>> {
    let o = PyDict::new(py);
    for (name, value) in params.options.entries() {
        o.set_item(name, value)?;
    }
    let d = PyDict::new(py);
    d.set_item("options", o)?;
    d.set_item("memory_limit", params.tiles.memory_limit)?;
    d.set_item("tile_bricks", params.tiles.tile_bricks)?;
    Ok(d)
}

/// An item of a step's dict, with one clear error when it is missing or mistyped.
fn item<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    let bad = || {
        pyo3::exceptions::PyValueError::new_err(format!(
            "not a plan step's dict: '{key}' is missing or of the wrong type"
        ))
    };
    d.get_item(key)?
        .ok_or_else(bad)?
        .extract()
        .map_err(|_| bad())
}

/// The inputs, work folder and parameters of a step's dict (made by `_plan_start`).
fn step_setup(
    py: Python<'_>,
    start: &Bound<'_, PyDict>,
) -> PyResult<(Vec<PathBuf>, WorkDir, OutOfCoreParams)> {
    let inputs: Vec<PathBuf> = item(start, "inputs")?;
    let work: PathBuf = item(start, "work_dir")?;
    let options: Bound<'_, PyDict> = item(start, "options")?;
    let limit: u64 = item(start, "memory_limit")?;
    let limit = limit.into_bound_py_any(py)?;
    let tile_bricks: Option<i32> = item(start, "tile_bricks")?;
    let params = tiled_params(py, Some(&limit), tile_bricks, Some(&options))?;
    Ok((inputs, WorkDir::new(&work), params))
}

/// The [`PlanStart`] of a step's dict.
fn plan_start_of(d: &Bound<'_, PyDict>) -> PyResult<PlanStart> {
    let stages: Bound<'_, PyDict> = item(d, "stages")?;
    let stages = stages
        .iter()
        .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<f64>()?)))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PlanStart {
        reused: None,
        fingerprint: item(d, "fingerprint")?,
        scan_origin: item(d, "scan_origin")?,
        set_spacing: item(d, "set_spacing")?,
        range_maps: item(d, "range_maps")?,
        warnings: item(d, "warnings")?,
        stages,
    })
}

/// The first step of the plan in steps: the reuse check, the work folder emptied of
/// a stale plan, the frame origin from every scan's bounds. Takes what
/// `_tiled_options` returns (`settings`) and returns the dict the other steps take:
/// the inputs, the work folder, the settings, and the start's figures (or, under
/// `"reused"`, the dict of `plan_tiles` for a plan already there).
#[pyfunction]
#[pyo3(signature = (inputs, work_dir, settings, *, threads = None))]
pub fn _plan_start<'py>(
    py: Python<'py>,
    inputs: &Bound<'py, PyAny>,
    work_dir: PathBuf,
    settings: &Bound<'py, PyDict>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = crate::load::input_paths(inputs)?;
    let d = settings.copy()?;
    d.set_item("inputs", &inputs)?;
    d.set_item("work_dir", &work_dir)?;
    let (inputs, work, params) = step_setup(py, &d)?;
    let start = py
        .detach(|| with_threads(threads, || plan_start(&inputs, &params, &work, &NoProgress)))
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    match &start.reused {
        Some(s) => d.set_item("reused", plan_dict(py, &work, s)?)?,
        None => d.set_item("reused", py.None())?,
    }
    d.set_item("fingerprint", start.fingerprint)?;
    d.set_item("scan_origin", start.scan_origin)?;
    d.set_item("set_spacing", start.set_spacing)?;
    d.set_item("range_maps", start.range_maps)?;
    d.set_item("warnings", &start.warnings)?;
    d.set_item("stages", stages_dict(py, &start.stages)?)?;
    Ok(d)
}

/// One range map's pass of the plan in steps (read, normals, weights, spooled to the
/// work folder), independent of the others'. `start` is `_plan_start`'s dict. Returns
/// `{"index", "name", "spacing", "density" (bytes: little-endian float32), "spooled", "rgb", "intensity",
/// "warnings", "seconds"}` for `_plan_finish`.
#[pyfunction]
#[pyo3(signature = (start, index, *, threads = None))]
pub fn _plan_range_map<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyDict>,
    index: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let (inputs, work, params) = step_setup(py, start)?;
    let s = plan_start_of(start)?;
    let t = Instant::now();
    let pass = py
        .detach(|| {
            with_threads(threads, || {
                plan_range_map(&inputs, &params, &work, &s, index)
            })
        })
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("index", index)?;
    d.set_item("name", &pass.name)?;
    d.set_item("spacing", pass.spacing)?;
    // Bytes rather than an array: a transport may hand an array back misaligned.
    let density: Vec<u8> = pass.density.iter().flat_map(|v| v.to_le_bytes()).collect();
    d.set_item("density", PyBytes::new(py, &density))?;
    d.set_item("spooled", pass.spooled)?;
    d.set_item("rgb", pass.rgb)?;
    d.set_item("intensity", pass.intensity)?;
    d.set_item("warnings", pass.warnings)?;
    d.set_item("seconds", t.elapsed().as_secs_f64())?;
    Ok(d)
}

/// The last step of the plan in steps, once every range map's pass is done: the
/// filter, the tiles, the binning into tile files and `plan.txt`. `start` is
/// `_plan_start`'s dict, `maps` the dicts of `_plan_range_map` (any order). Returns
/// the dict of `plan_tiles` (warnings returned, not emitted).
#[pyfunction]
#[pyo3(signature = (start, maps, *, threads = None))]
pub fn _plan_finish<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyDict>,
    maps: &Bound<'py, PyList>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let (_, work, params) = step_setup(py, start)?;
    let s = plan_start_of(start)?;
    let mut passes: Vec<(usize, MapPass)> = Vec::with_capacity(maps.len());
    for m in maps.iter() {
        let m = m.cast_into::<PyDict>()?;
        let density: Vec<u8> = item::<Bound<'_, PyBytes>>(&m, "density")?
            .as_bytes()
            .to_vec();
        passes.push((
            item(&m, "index")?,
            MapPass {
                name: item(&m, "name")?,
                spacing: item(&m, "spacing")?,
                density: density
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect(),
                spooled: item(&m, "spooled")?,
                rgb: item(&m, "rgb")?,
                intensity: item(&m, "intensity")?,
                warnings: item(&m, "warnings")?,
            },
        ));
    }
    passes.sort_by_key(|(i, _)| *i);
    let in_order = passes.iter().enumerate().all(|(k, (i, _))| k == *i);
    if !in_order {
        return Err(errors::parameter_message(
            py,
            "maps: each range map's pass must be given once".into(),
        ));
    }
    let passes = passes.into_iter().map(|(_, p)| p).collect();
    let summary = py
        .detach(|| {
            with_threads(threads, || {
                plan_finish(&params, &work, &s, passes, &NoProgress)
            })
        })
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    plan_dict(py, &work, &summary)
}

/// The work folder of a plan argument: the folder itself, or the folder of plan.txt.
fn work_of(plan: &Path) -> WorkDir {
    if plan.is_dir() {
        WorkDir::new(plan)
    } else {
        WorkDir::new(plan.parent().unwrap_or(Path::new(".")))
    }
}

/// Reconstructs tile `index` of the plan `plan` (a work folder's plan.txt, or the folder)
/// into its mesh file (`rangefuse tile`), or reuses the mesh a previous run left when
/// it verifies: idempotent, so a task may run again. `threads`: worker threads (None:
/// the shared pool).
///
/// Returns a dict: `index`, `reused` (True when the mesh was there), `replaced` (why
/// a mesh file found there did not verify and was made anew, else None), `samples`
/// (read; 0 when reused), `vertices` and `triangles` (of the tile's mesh, before the
/// merge welds the seams), `seconds`. Raises `ParameterError` for an index out of
/// range.
#[pyfunction]
#[pyo3(signature = (plan, index, *, threads = None))]
pub fn run_tile<'py>(
    py: Python<'py>,
    plan: PathBuf,
    index: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let work = work_of(&plan);
    let t = Instant::now();
    let o = py
        .detach(|| {
            with_threads(threads, || {
                let stored = read_plan(&work)?;
                library_tile(&work, &stored, index, &NoProgress)
            })
        })
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("index", index)?;
    d.set_item("reused", o.reused)?;
    d.set_item("replaced", o.replaced)?;
    d.set_item("samples", o.samples)?;
    d.set_item("vertices", o.vertices)?;
    d.set_item("triangles", o.faces)?;
    d.set_item("seconds", t.elapsed().as_secs_f64())?;
    Ok(d)
}

/// Welds every tile of the plan `plan` (a work folder's plan.txt, or the folder) into the
/// mesh `output` (`rangefuse merge`): format by extension (`.ply` binary, or ASCII
/// with `ascii=True`; `.obj`, `.stl`, `.off`, `.glb`). Binary PLY is streamed, the
/// mesh never held in memory; the other formats hold it once, at the end. Every tile
/// must be done (else `RangefuseError` naming the first missing).
///
/// Returns a dict: `output`, `vertices` and `triangles` (of the mesh written),
/// `tiles`, `seam_vertices` (welded across tiles), `mismatched` (seam vertices whose
/// copies differed; 0 for a consistent plan), `features` (Extended Marching Cubes'
/// feature vertices welded; 0 with Marching Cubes), `seam_features` (those on a seam),
/// `seconds`.
#[pyfunction]
#[pyo3(signature = (plan, output, *, ascii = false, threads = None))]
pub fn merge_tiles<'py>(
    py: Python<'py>,
    plan: PathBuf,
    output: PathBuf,
    ascii: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let format = MeshFormat::from_path(&output, ascii).map_err(|e| errors::write_error(py, &e))?;
    rangefuse::io::atomic::check_writable(&output).map_err(|e| errors::write_error(py, &e))?;
    let work = work_of(&plan);
    let t = Instant::now();
    let (r, tiles) = py
        .detach(|| {
            with_threads(threads, || {
                let stored = read_plan(&work)?;
                let r = merge(&work, &stored, &output, format)?;
                Ok::<_, OutOfCoreError>((r, stored.plan.tiles.len()))
            })
        })
        .map_err(|e| errors::out_of_core_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("output", text(&output))?;
    d.set_item("vertices", r.mesh_vertices)?;
    d.set_item("triangles", r.mesh_faces)?;
    d.set_item("tiles", tiles)?;
    d.set_item("seam_vertices", r.seam_vertices)?;
    d.set_item("mismatched", r.mismatched)?;
    d.set_item("features", r.features)?;
    d.set_item("seam_features", r.seam_features)?;
    d.set_item("seconds", t.elapsed().as_secs_f64())?;
    Ok(d)
}
