//! `rangefuse.reconstruct`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use pyo3::IntoPyObjectExt;
use rangefuse::io::json::Json;
use rangefuse::io::{read_mesh, MeshData, MeshFormat};
use rangefuse::mesh::{CleanupReport, TriMesh};
use rangefuse::mls::{FeatureReport, OperatorKind};
use rangefuse::pipeline::{
    check_registration, reconstruct_with_weights, refine_registration, register_step, AlignMode,
    BuiltParams, NoiseSupport, ReconstructError, ReconstructOptions, ReconstructParams,
    ReconstructReport, Registration,
};
use rangefuse::weights::Weights;
use rangefuse::{ScanSet, WriteError};
use rangefuse_cli::args::AlignOptions;
use rangefuse_cli::html_report::ReportInput;
use rangefuse_cli::options::align_entries;

use crate::errors;
use crate::mesh::PyMesh;
use crate::mesh_input::MeshInput;
use crate::progress::{with_progress, PyProgress};
use crate::scan_set::PyScanSet;

/// Reconstructs one mesh from `scanset` (loaded with normals) through the weighted MLS
/// surface and Marching Cubes.
///
/// `voxel` (world units; default one median sample spacing) or `resolution` (cells
/// along the longest side); `smoothing` (support h in spacings; `"auto"`, the default: from
/// the scanner noise overlapping range maps show once each pair is aligned on its
/// own, docs/design.md section 6, the check run with `align="off"` too; the report's
/// `"support"` says what it measured and chose); `operator`
/// (`"surfel"` or `"imls"`); `weights` (`"all"`, `"geodesic"`, `"sampling"`,
/// `"none"`); `min_quality` (drop triangles with a vertex below it); `support`
/// (coverage fraction below which the surface is undefined, 0.2); `adaptive` (False:
/// widen the support where range maps disagree, docs/design.md section 5) with `kappa` (6)
/// and `max_support` (2, multiples of h) and the measure's `misalign_fraction`,
/// `misalign_seed`, `misalign_neighbors`, `misalign_iterations`; `threads`.
/// Sharp features: `operator = "rimls"` (robust implicit MLS, Oztireli et al. 2009)
/// with `sigma_r` (0.5, multiples of the support radius), `sigma_n` (0.75) and
/// `rimls_iterations` (4); `extractor` (`"mc"` or `"emc"`, Extended Marching Cubes,
/// Kobbelt et al. 2001) with `feature_angle` (30 degrees). `operator="auto"` and
/// `extractor="auto"`: rimls and Extended Marching Cubes' feature vertices only where
/// the samples' normals say there is an edge or a corner (docs/design.md section
/// 6.2), surfel and Marching Cubes elsewhere, with `feature_spread` (0.03),
/// `feature_split` (0.15), `feature_residual` (0.2 support radii) and
/// `feature_dilation` (2 cells); the report dict's `"features"` holds the counts.
/// All run in the tiled path too.
/// `align` (`"auto"`: the registration checked against the range maps' own noise and
/// refined when overlapping range maps disagree clearly beyond it, as the CLI's
/// `--align auto`; `"on"`: always refined; `"off"`); the scanset itself is never
/// moved (a refined copy is merged). The registration's parameters are those of
/// `rangefuse.align` (`align_rounds`, `align_samples`, `max_motion`,
/// `align_max_distance`, `min_overlap`, `align_min_weight`, `fixed`, `align_seed`;
/// not with `align="off"`). `aligned_poses`: also write the poses the merge used
/// (`.aln` or `.conf`; both are written), as `--aligned-poses`.
/// `return_report=True` returns `(Mesh, dict)`, the
/// dict's `"registration"` holding the mode, the check's evidence and decision
/// (`"check"`) and the refinement's report (`"refined"`), as the CLI prints them.
/// `progress` (True: tqdm bars; or a callable receiving `(stage, done, total)`).
/// The weights' parameters, as `compute_weights` takes them (`None`: the default):
/// `border`, `k`, `epsilon`, `border_threshold`, `coherence`, `depth_jump`, `blend` or
/// `blend_world`, `floor`, `density`, `density_h`, and `confidence` (False ignores the
/// scanner's confidence).
/// Clean-up (in order): `trim` (percent: drop triangles with a vertex whose support is
/// below that percentile of the mesh vertices'; not with `min_quality`),
/// `min_component` (drop pieces of less than that fraction of the largest's area),
/// `target_faces` (quadric-error simplification to that many triangles, boundaries
/// kept, manifold); the report's `"cleanup"` says what each did.
/// `color` (`"auto"`: the scanner's RGB when some range map has it; `"rgb"`,
/// `"intensity"` as grey, `"none"`): vertex colours blended from the samples with the
/// weights of the geometry (`Mesh.colors`); the report's `"color"` says from what.
/// Outputs, as the command's flags: `output` writes the mesh too (format by extension,
/// `ascii=True` for ASCII PLY), `report` a self-contained HTML report (the one of
/// `rangefuse reconstruct --report`), compared with the mesh `reference` (a path, a
/// `Mesh` or a `(vertices, faces)` pair, world frame) when given. Every output is
/// checked before the work starts.
/// Raises `ParameterError` for out-of-range parameters and for a keyword that has no
/// effect with the others (`kappa` without `adaptive=True`, naming both).
#[pyfunction]
#[pyo3(signature = (scanset, *, voxel = None, resolution = None, smoothing = None, operator = "surfel",
    weights = "all", min_quality = None, support = None, adaptive = false, kappa = None,
    max_support = None, misalign_fraction = None, misalign_seed = None, misalign_neighbors = None,
    misalign_iterations = None, threads = None, extractor = "mc", feature_angle = None,
    sigma_r = None, sigma_n = None, rimls_iterations = None, feature_spread = None,
    feature_split = None, feature_residual = None, feature_dilation = None, align = "auto", border = None, k = None,
    epsilon = None, border_threshold = None, coherence = None, depth_jump = None, blend = None,
    blend_world = None, floor = None, density = None, density_h = None, confidence = None,
    trim = None, min_component = None, target_faces = None, align_rounds = None,
    align_samples = None, max_motion = None, align_max_distance = None, min_overlap = None,
    align_min_weight = None, fixed = None, align_seed = None, aligned_poses = None,
    output = None, ascii = false, report = None, reference = None, color = "auto",
    return_report = false,
    progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn reconstruct<'py>(
    py: Python<'py>,
    scanset: &PyScanSet,
    voxel: Option<f64>,
    resolution: Option<usize>,
    smoothing: Option<&Bound<'py, PyAny>>,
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
    feature_spread: Option<f64>,
    feature_split: Option<f64>,
    feature_residual: Option<f64>,
    feature_dilation: Option<usize>,
    align: &str,
    border: Option<&str>,
    k: Option<usize>,
    epsilon: Option<f32>,
    border_threshold: Option<f32>,
    coherence: Option<bool>,
    depth_jump: Option<f32>,
    blend: Option<f32>,
    blend_world: Option<f32>,
    floor: Option<f32>,
    density: Option<&str>,
    density_h: Option<f32>,
    confidence: Option<bool>,
    trim: Option<f64>,
    min_component: Option<f64>,
    target_faces: Option<usize>,
    align_rounds: Option<usize>,
    align_samples: Option<usize>,
    max_motion: Option<f64>,
    align_max_distance: Option<f64>,
    min_overlap: Option<f64>,
    align_min_weight: Option<f32>,
    fixed: Option<usize>,
    align_seed: Option<u64>,
    aligned_poses: Option<PathBuf>,
    output: Option<PathBuf>,
    ascii: bool,
    report: Option<PathBuf>,
    reference: Option<&Bound<'py, PyAny>>,
    color: &str,
    return_report: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    // A number, or the word `auto` (the builder checks either).
    let smoothing = match smoothing {
        None => None,
        Some(v) => Some(match v.extract::<f64>() {
            Ok(x) => x.to_string(),
            Err(_) => v.str()?.to_string(),
        }),
    };
    let given: [(&str, Option<String>); 24] = [
        ("voxel", voxel.map(|v| v.to_string())),
        ("resolution", resolution.map(|v| v.to_string())),
        ("smoothing", smoothing),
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
        ("feature_spread", feature_spread.map(|v| v.to_string())),
        ("feature_split", feature_split.map(|v| v.to_string())),
        ("feature_residual", feature_residual.map(|v| v.to_string())),
        ("feature_dilation", feature_dilation.map(|v| v.to_string())),
        ("align", Some(align.to_string())),
    ];
    let more: [(&str, Option<String>); 16] = [
        ("border", border.map(str::to_string)),
        ("k", k.map(|v| v.to_string())),
        ("epsilon", epsilon.map(|v| v.to_string())),
        ("border_threshold", border_threshold.map(|v| v.to_string())),
        ("coherence", coherence.map(|v| v.to_string())),
        ("depth_jump", depth_jump.map(|v| v.to_string())),
        ("blend", blend.map(|v| v.to_string())),
        ("blend_world", blend_world.map(|v| v.to_string())),
        ("floor", floor.map(|v| v.to_string())),
        ("density", density.map(str::to_string)),
        ("density_h", density_h.map(|v| v.to_string())),
        ("confidence", confidence.map(|v| v.to_string())),
        ("trim", trim.map(|v| v.to_string())),
        ("min_component", min_component.map(|v| v.to_string())),
        ("target_faces", target_faces.map(|v| v.to_string())),
        ("color", Some(color.to_string())),
    ];
    let given = given.into_iter().chain(more);
    let mut options = ReconstructOptions::new();
    for (name, value) in given {
        if let Some(v) = value {
            options
                .set(name, &v)
                .map_err(|e| errors::option_error(py, &e))?;
        }
    }
    let registration_options = AlignOptions {
        align_rounds,
        align_samples,
        max_motion,
        align_max_distance,
        min_overlap,
        align_min_weight,
        fixed,
        align_seed,
    };
    align_entries(&registration_options, &mut options).map_err(|e| errors::option_error(py, &e))?;
    let built = options.build().map_err(|e| errors::option_error(py, &e))?;
    let outputs = Outputs::check(
        py,
        output,
        ascii,
        report,
        reference,
        aligned_poses,
        built.align_mode,
    )?;
    let reporter = PyProgress::from_arg(py, progress)?;
    let set = Arc::clone(scanset.inner());
    let origin = set.origin;
    let result = py.detach(|| {
        with_progress(&reporter, |bar| {
            let run = || -> Result<(TriMesh, Json), Failure> {
                let t = Instant::now();
                let reference = outputs.read_reference()?;
                let read = t.elapsed();
                let merged = merge(&set, &built, bar)?;
                let mut stages: Vec<(String, Duration)> = Vec::new();
                if outputs.reference.is_some() {
                    stages.push(("read reference".into(), read));
                }
                outputs.write(&set, &built, merged, reference, stages, bar)
            };
            match threads {
                Some(n) => rangefuse::parallel::with_threads(n, run),
                None => run(),
            }
        })
    })?;
    let (mesh, registration) = match result {
        Ok(r) => r,
        Err(Failure::Register(e)) => return Err(errors::register_error(py, &e)),
        Err(Failure::Reconstruct(e)) => return Err(errors::reconstruct_error(py, &e)),
        Err(Failure::Load(e)) => return Err(errors::load_error(py, &e)),
        Err(Failure::Write(e)) => return Err(errors::write_error(py, &e)),
        Err(Failure::Other(e)) => return Err(other_error(py, &e)),
    };
    let mesh = PyMesh::new(mesh, origin).into_bound_py_any(py)?;
    if !return_report {
        return Ok(mesh);
    }
    let report = errors::json_dict(py, &registration.pretty())?;
    PyTuple::new(py, [mesh, report.into_any()])?.into_bound_py_any(py)
}

/// The files `reconstruct` writes besides returning the mesh, checked before the work:
/// the mesh (`output`), the registration's poses, the HTML report and its reference.
struct Outputs {
    mesh: Option<(PathBuf, MeshFormat)>,
    aligned_poses: Option<PathBuf>,
    report: Option<PathBuf>,
    reference: Option<MeshInput>,
}

impl Outputs {
    /// The outputs asked for, refused (before any work) when they cannot be written or
    /// do not go together, as the command refuses them.
    fn check(
        py: Python<'_>,
        output: Option<PathBuf>,
        ascii: bool,
        report: Option<PathBuf>,
        reference: Option<&Bound<'_, PyAny>>,
        aligned_poses: Option<PathBuf>,
        mode: AlignMode,
    ) -> PyResult<Self> {
        let needs = |what: &str, needs: &str| {
            errors::parameter_message(py, format!("parameter {what} needs {needs}"))
        };
        if ascii && output.is_none() {
            return Err(needs("ascii", "output (it is the PLY output's encoding)"));
        }
        if reference.is_some() && report.is_none() {
            return Err(needs(
                "reference",
                "report (the comparison is a section of it)",
            ));
        }
        if aligned_poses.is_some() && mode == AlignMode::Off {
            return Err(needs(
                "aligned_poses",
                "the registration step (align='auto' or 'on')",
            ));
        }
        let mesh = match output {
            Some(p) => {
                let f =
                    MeshFormat::from_path(&p, ascii).map_err(|e| errors::write_error(py, &e))?;
                Some((p, f))
            }
            None => None,
        };
        let paths = [
            mesh.as_ref().map(|m| &m.0),
            report.as_ref(),
            aligned_poses.as_ref(),
        ];
        for p in paths.into_iter().flatten() {
            rangefuse::io::atomic::check_writable(p).map_err(|e| errors::write_error(py, &e))?;
        }
        let reference = reference
            .map(|r| MeshInput::extract(py, r, "reference"))
            .transpose()?;
        Ok(Outputs {
            mesh,
            aligned_poses,
            report,
            reference,
        })
    }

    /// The reference, read (first, so that a bad one fails before the long work).
    fn read_reference(&self) -> Result<Option<MeshData>, Failure> {
        let Some(r) = &self.reference else {
            return Ok(None);
        };
        let m = match r {
            MeshInput::Path(p) => read_mesh(p).map_err(Failure::Load)?,
            MeshInput::Data(d) => d.clone(),
        };
        if m.faces.is_empty() {
            return Err(Failure::Other(anyhow::anyhow!(
                "{}: the reference has no triangles",
                self.reference_name().display()
            )));
        }
        Ok(Some(m))
    }

    fn reference_name(&self) -> &Path {
        self.reference
            .as_ref()
            .and_then(MeshInput::path)
            .map_or(Path::new("reference"), |p| p.as_path())
    }

    /// Writes what was asked for, in the command's order (poses, mesh, report), and
    /// returns the mesh and the JSON of `return_report`.
    fn write(
        &self,
        input: &ScanSet,
        built: &BuiltParams,
        merged: Merged,
        reference: Option<MeshData>,
        mut stages: Vec<(String, Duration)>,
        bar: &dyn rangefuse::Progress,
    ) -> Result<(TriMesh, Json), Failure> {
        let Merged {
            mesh,
            report,
            registration,
            moved,
            params,
            support,
        } = merged;
        let set = moved.as_ref().unwrap_or(input);
        if let Some(p) = &self.aligned_poses {
            rangefuse_cli::align::write_poses(set, p).map_err(Failure::Other)?;
        }
        for (name, s) in registration.stages.iter().chain(&report.stages) {
            stages.push((name.clone(), Duration::from_secs_f64(*s)));
        }
        if let Some((path, format)) = &self.mesh {
            let t = Instant::now();
            let feature = rangefuse_cli::reconstruct::feature_scalar(&mesh, &report);
            let scalars: Vec<(&str, &[f32])> =
                feature.iter().map(|f| ("feature", &f[..])).collect();
            rangefuse_cli::reconstruct::write_mesh_with(&mesh, set.origin, path, *format, &scalars)
                .map_err(Failure::Write)?;
            stages.push(("write".into(), t.elapsed()));
        }
        if let Some(path) = &self.report {
            let inputs = input_files(input);
            let written = Path::new("(not written: returned to Python)");
            rangefuse_cli::html_report::write_report(
                path,
                &ReportInput {
                    inputs: &inputs,
                    output: self.mesh.as_ref().map_or(written, |m| m.0.as_path()),
                    set,
                    params: &params,
                    mesh: &mesh,
                    report: &report,
                    stages: &stages,
                    peak_mib: rangefuse_cli::report::peak_memory_mib(),
                    reference: reference.as_ref().map(|m| (self.reference_name(), m)),
                    registration: (built.align_mode, &registration),
                    support: support.as_ref(),
                },
                bar,
            )
            .map_err(Failure::Other)?;
        }
        let reg = registration.to_json(built.align_mode);
        let json = Json::object()
            .with("registration", reg)
            .with(
                "support",
                support.as_ref().map_or(Json::Null, NoiseSupport::to_json),
            )
            .with("cleanup", cleanup_json(&report.cleanup))
            .with("color", color_json(report.color.as_ref()))
            .with(
                "features",
                features_json(
                    report.feature_marks.as_ref(),
                    built.params.operator,
                    report.corners,
                ),
            );
        Ok((mesh, json))
    }
}

/// The files the range maps were read from, in order, each once (the report's
/// "from"); the range maps' names when none came from a file.
fn input_files(set: &ScanSet) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = Vec::new();
    for rm in &set.range_maps {
        let p = rm.path.clone().unwrap_or_else(|| PathBuf::from(&rm.name));
        if !files.contains(&p) {
            files.push(p);
        }
    }
    files
}

/// Why [`reconstruct`] failed.
enum Failure {
    Register(rangefuse::register::RegisterError),
    Reconstruct(ReconstructError),
    Load(rangefuse::LoadError),
    Write(WriteError),
    /// The command line's code (poses, report) or a bad reference.
    Other(anyhow::Error),
}

/// What [`merge`] made: the mesh, the reconstruction's and the registration's reports,
/// and the refined copy of the scan set when the poses moved.
struct Merged {
    mesh: TriMesh,
    report: ReconstructReport,
    registration: Registration,
    moved: Option<ScanSet>,
    /// The parameters merged with (`smoothing auto` resolved) and that choice.
    params: ReconstructParams,
    support: Option<NoiseSupport>,
}

/// The registration step (on a copy of `set` when the poses move) and the merge, with
/// h from the check's pairs when `smoothing` is `auto` (the check runs with
/// `align="off"` too then, as the CLI's).
fn merge(
    set: &ScanSet,
    built: &BuiltParams,
    bar: &dyn rangefuse::Progress,
) -> Result<Merged, Failure> {
    let p = &built.params;
    // A colour the range maps do not have fails now, not after the registration.
    rangefuse::pipeline::reconstruct::color_source(set, p.color).map_err(Failure::Reconstruct)?;
    let ap = built.align.clone().unwrap_or_default();
    let measure = built.measures_noise();
    // The weights of `auto`'s check (or, with `on`, of the registration step) are the
    // merge's: a rigid motion does not change them (pipeline/registration.rs).
    let refine =
        |mut reg: Registration, weights: Option<Vec<Weights>>| -> Result<Merged, Failure> {
            let mut moved = set.clone();
            let weights = match weights {
                Some(w) => {
                    refine_registration(&mut moved, &w, &ap, &mut reg, bar)
                        .map_err(Failure::Register)?;
                    w
                }
                None => {
                    let (r, w) = register_step(
                        &mut moved,
                        AlignMode::On,
                        measure,
                        &ap,
                        &p.weight_params,
                        bar,
                    )
                    .map_err(Failure::Register)?;
                    reg.refined = r.refined;
                    reg.noise_check = r.noise_check;
                    reg.stages.extend(r.stages);
                    w.expect("the registration step hands on its weights")
                }
            };
            let (params, support) = built.resolved(reg.evidence());
            let (mesh, report) = reconstruct_with_weights(&moved, &params, Some(weights), bar)
                .map_err(Failure::Reconstruct)?;
            Ok(Merged {
                mesh,
                report,
                registration: reg,
                moved: Some(moved),
                params,
                support,
            })
        };
    let kept = |weights, registration: Registration| -> Result<Merged, Failure> {
        let (params, support) = built.resolved(registration.evidence());
        let (mesh, report) =
            reconstruct_with_weights(set, &params, weights, bar).map_err(Failure::Reconstruct)?;
        Ok(Merged {
            mesh,
            report,
            registration,
            moved: None,
            params,
            support,
        })
    };
    match built.align_mode {
        AlignMode::Off if measure => {
            // The check for its pairs' residuals alone: the poses stay.
            let (a, w, stages) =
                check_registration(set, &ap, &p.weight_params, bar).map_err(Failure::Register)?;
            let reg = Registration {
                noise_check: Some(a),
                stages,
                ..Default::default()
            };
            kept(Some(w), reg)
        }
        AlignMode::Off => kept(None, Registration::default()),
        AlignMode::On => refine(Registration::default(), None),
        AlignMode::Auto => {
            let (a, w, stages) =
                check_registration(set, &ap, &p.weight_params, bar).map_err(Failure::Register)?;
            let needed = a.needed;
            let reg = Registration {
                assessment: Some(a),
                refined: None,
                noise_check: None,
                stages,
            };
            if needed {
                refine(reg, Some(w))
            } else {
                kept(Some(w), reg)
            }
        }
    }
}

/// The Python exception of a failure of the command line's code: an `OSError` when a
/// file could not be written, else a `RangefuseError` with its message.
fn other_error(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    for cause in e.chain() {
        if let Some(w) = cause.downcast_ref::<WriteError>() {
            return errors::write_error(py, w);
        }
        if cause.downcast_ref::<std::io::Error>().is_some() {
            return pyo3::exceptions::PyOSError::new_err(format!("{e:#}"));
        }
    }
    errors::RangefuseError::new_err(format!("{e:#}"))
}

/// Where the vertex colours came from (`null`: the mesh has none).
fn color_json(c: Option<&rangefuse::pipeline::report::ColorReport>) -> Json {
    c.map_or(Json::Null, |c| {
        Json::object()
            .with("source", c.source.name())
            .with("range_maps", c.range_maps)
            .with("samples", c.samples)
            .with("uncoloured_vertices", c.uncoloured_vertices)
            .with(
                "intensity_range",
                c.intensity_range.map_or(Json::Null, |(lo, hi)| {
                    Json::Array(vec![lo.into(), hi.into()])
                }),
            )
    })
}

/// What the clean-up did, step by step (`null`: the step was off).
/// The feature marking's figures (`operator="auto"`, `extractor="auto"`; `None`
/// otherwise), as the CLI's summary prints them.
fn features_json(f: Option<&FeatureReport>, operator: OperatorKind, corners: usize) -> Json {
    let Some(f) = f else { return Json::Null };
    let list = |v: &[f64]| Json::Array(v.iter().map(|&x| Json::from(x)).collect());
    // How many corners each operator evaluated.
    let operators = if operator == OperatorKind::Auto {
        Json::object()
            .with("surfel", corners - f.robust_corners)
            .with("rimls", f.robust_corners)
    } else {
        Json::object().with(operator.name(), corners)
    };
    Json::object()
        .with("spread", f.spread)
        .with("split", f.split)
        .with("residual", f.residual)
        .with("dilation", f.dilation as i64)
        .with("above", f.above)
        .with("seeds", f.seeds)
        .with("marked_corners", f.marked)
        .with("operator_corners", operators)
        .with("feature_cells", f.feature_cells)
        .with("marked_vertices", f.marked_vertices)
        .with("near_corners", f.near_corners)
        .with("spread_percentiles", list(&f.spread_percentiles))
        .with("split_percentiles", list(&f.split_percentiles))
        .with("residual_percentiles", list(&f.residual_percentiles))
        .with(
            "seam_step",
            Json::object()
                .with("median", f.seam_step.0)
                .with("max", f.seam_step.1)
                .with("corners", f.seam_step.2),
        )
}

fn cleanup_json(c: &CleanupReport) -> Json {
    let trim = c.trim.map_or(Json::Null, |t| {
        Json::object()
            .with("percent", t.percent)
            .with("threshold", t.threshold)
            .with("faces_removed", t.faces_removed)
            .with("vertices_removed", t.vertices_removed)
    });
    let components = c.components.map_or(Json::Null, |(f, seconds)| {
        Json::object()
            .with("fraction", f.fraction)
            .with("components", f.before)
            .with("removed", f.removed)
            .with("faces_removed", f.faces_removed)
            .with("largest_area", f.largest_area)
            .with("area_removed", f.area_removed)
            .with("seconds", seconds)
    });
    let simplify = c.simplify.map_or(Json::Null, |s| {
        Json::object()
            .with("target", s.target)
            .with("faces_before", s.faces_before)
            .with("faces_after", s.faces_after)
            .with("vertices_before", s.vertices_before)
            .with("vertices_after", s.vertices_after)
            .with("locked", s.locked)
            .with("error", s.error)
            .with("duplicates", s.duplicates)
            .with("split_vertices", s.split.vertices)
            .with("seconds", s.seconds)
    });
    Json::object()
        .with("trim", trim)
        .with("components", components)
        .with("simplify", simplify)
}
