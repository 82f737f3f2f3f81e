//! `rangefuse reconstruct`: one mesh from the range maps.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use rangefuse::io::ply::Positions;
use rangefuse::io::{save_mesh, MeshFormat, MeshOutput};
use rangefuse::mesh::TriMesh;
use rangefuse::pipeline::{
    reconstruct_with_weights, register_step, AlignMode, Extractor, ReconstructReport,
};
use rangefuse::WriteError;

use crate::args::{Cli, ReconstructArgs};
use crate::options::options;
use crate::progress::Bars;
use crate::report::{
    cleanup_lines, color_line, peak_memory_mib, thousands, weight_parameters, Timings,
};

/// Writes `mesh` (in the frame of a scan set whose origin is `origin`) at `path` in
/// `format`: world coordinates (f64 when the origin is not zero, so that georeferenced
/// data keeps its precision where the format can), normals, the `quality` property and
/// the vertex colours when there are some.
/// Also `Mesh.save` and `reconstruct(output=...)` in Python.
pub fn write_mesh(
    mesh: &TriMesh,
    origin: [f64; 3],
    path: &Path,
    format: MeshFormat,
) -> Result<(), WriteError> {
    write_mesh_with(mesh, origin, path, format, &[])
}

/// [`write_mesh`] with more per-vertex scalars (`#V` each, after `quality`), such as
/// `feature` (1 where the feature marking marked the vertex, [`feature_scalar`]).
pub fn write_mesh_with(
    mesh: &TriMesh,
    origin: [f64; 3],
    path: &Path,
    format: MeshFormat,
    scalars: &[(&str, &[f32])],
) -> Result<(), WriteError> {
    let world: Vec<[f64; 3]>;
    let positions = if origin == [0.0; 3] {
        Positions::F32(&mesh.vertices)
    } else {
        world = mesh
            .vertices
            .iter()
            .map(|v| [0, 1, 2].map(|a| v[a] as f64 + origin[a]))
            .collect();
        Positions::F64(&world)
    };
    let mut output = MeshOutput::new(positions, &mesh.faces);
    output.normals = Some(&mesh.normals);
    output.scalars.push(("quality", &mesh.quality));
    output.scalars.extend_from_slice(scalars);
    if !mesh.colors.is_empty() {
        output.colors = Some(&mesh.colors);
    }
    save_mesh(path, &output, format)
}

/// Runs `rangefuse reconstruct`.
pub fn run(a: &ReconstructArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    // The output's format from its extension, before anything else.
    let format = MeshFormat::from_path(&a.output, a.ascii)?;
    let options = options(&a.params, a.align.as_deref(), Some(&a.align_options))?;
    let built = options.build()?;
    let params = &built.params;
    if a.aligned_poses.is_some() && built.align_mode == AlignMode::Off {
        anyhow::bail!("--aligned-poses needs the registration step (--align auto or on)");
    }
    if a.aligned_poses.is_some() && a.memory_limit.is_some() {
        anyhow::bail!("--aligned-poses is not written by the tiled path (--memory-limit), whose plan file records the refined motions instead (its 'motion' lines); write the poses with `rangefuse align ... -o refined.aln`");
    }
    // The outputs are checked before the long work: a folder that is missing or
    // refuses new files fails now, not after the reconstruction.
    for p in [Some(&a.output), a.report.as_ref(), a.aligned_poses.as_ref()]
        .into_iter()
        .flatten()
    {
        rangefuse::io::atomic::check_writable(p)?;
    }
    if let Some(limit) = a.memory_limit {
        return crate::tiles::run_reconstruct(a, options, limit, format, cli, out, err);
    }
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    // The reference is read first, so that a bad one fails before the long work.
    let reference = crate::inputs::read_reference(a, &mut timings)?;
    let mut set = crate::inputs::load_scans(&a.inputs, cli, &bars, &mut timings, err, true)?;
    // A colour the range maps do not have fails now, not after the registration.
    rangefuse::pipeline::reconstruct::color_source(&set, params.color)?;
    let (registration, weights) = register_step(
        &mut set,
        built.align_mode,
        built.measures_noise(),
        &built.align.clone().unwrap_or_default(),
        &params.weight_params,
        &bars,
    )?;
    for (name, s) in &registration.stages {
        timings.push(name, std::time::Duration::from_secs_f64(*s));
    }
    crate::align::print_registration(out, err, cli.quiet, &registration)?;
    if let Some(p) = &a.aligned_poses {
        let (aln, conf) = crate::align::write_poses(&set, p)?;
        crate::align::print_poses_written(out, &aln, &conf)?;
    }
    // `smoothing auto`: h from the pairs' residuals of the check.
    let (params, support) = built.resolved(registration.evidence());
    if let Some(s) = &support {
        writeln!(out, "support: {}", s.reason)?;
    }
    let (mesh, report) = reconstruct_with_weights(&set, &params, weights, &bars)?;
    for (name, s) in &report.stages {
        timings.push(name, std::time::Duration::from_secs_f64(*s));
    }
    let t = Instant::now();
    let feature = feature_scalar(&mesh, &report);
    let scalars: Vec<(&str, &[f32])> = feature.iter().map(|f| ("feature", &f[..])).collect();
    write_mesh_with(&mesh, set.origin, &a.output, format, &scalars)?;
    timings.push("write", t.elapsed());
    writeln!(
        out,
        "{}: {} vertices, {} triangles from {} samples of {} range maps",
        a.output.display(),
        thousands(mesh.num_vertices()),
        thousands(mesh.num_faces()),
        thousands(report.samples),
        set.range_maps.len()
    )?;
    writeln!(
        out,
        "spacing {:.6}, voxel {:.6}, h {:.6}; {} bricks, {} cells, {} corners ({} undefined)",
        report.spacing,
        report.voxel,
        report.h,
        thousands(report.bricks),
        thousands(report.cells),
        thousands(report.corners),
        thousands(report.undefined_corners)
    )?;
    writeln!(out, "{}", weight_parameters(&params))?;
    for line in cleanup_lines(&report.cleanup) {
        writeln!(out, "{line}")?;
    }
    if let Some(c) = &report.color {
        writeln!(out, "{}", color_line(c))?;
    }
    let w = report.field_work;
    let field_seconds = report
        .stages
        .iter()
        .find(|(name, _)| name == "field")
        .map_or(0.0, |s| s.1);
    writeln!(
        out,
        "field work: {} kernel evaluations in {} sums ({:.1} ns each per thread on {} threads), {} selections testing {}, {} tree queries",
        thousands(w.kernel_evaluations as usize),
        thousands(w.sums as usize),
        field_seconds * 1e9 * rangefuse::parallel::current_threads() as f64
            / (w.kernel_evaluations.max(1) as f64),
        rangefuse::parallel::current_threads(),
        thousands(w.selections as usize),
        thousands(w.selection_tests as usize),
        thousands(w.tree_queries as usize)
    )?;
    if params.adaptive.is_some() {
        writeln!(
            out,
            "adaptive support: {} samples widened, largest radius {:.6} ({:.2} h)",
            thousands(report.widened),
            report.h_max,
            report.h_max / report.h.max(f64::MIN_POSITIVE)
        )?;
    }
    if let Some(f) = &report.feature_marks {
        writeln!(
            out,
            "{}",
            crate::report::feature_summary(f, params.operator)
        )?;
    }
    if params.extractor != Extractor::MarchingCubes {
        writeln!(
            out,
            "extended marching cubes: {} feature vertices ({} corners), {} edges flipped",
            thousands(report.features),
            thousands(report.feature_corners),
            thousands(report.flips)
        )?;
    }
    let peak = peak_memory_mib();
    if let Some(path) = &a.report {
        let summary = crate::html_report::write_report(
            path,
            &crate::html_report::ReportInput {
                inputs: &a.inputs,
                output: &a.output,
                set: &set,
                params: &params,
                mesh: &mesh,
                report: &report,
                stages: timings.stages(),
                peak_mib: peak,
                reference: a.reference.as_deref().zip(reference.as_ref()),
                registration: (built.align_mode, &registration),
                support: support.as_ref(),
            },
            &bars,
        )?;
        for (n, d) in &summary.stages {
            timings.push(n, *d);
        }
        writeln!(
            out,
            "{}: report with {} pictures ({} KiB)",
            path.display(),
            summary.pictures,
            summary.bytes / 1024
        )?;
    }
    if !cli.quiet {
        timings.print(err)?;
        if let Some(m) = peak {
            writeln!(err, "peak memory {m:.0} MiB")?;
        }
    }
    Ok(())
}

/// With the feature marking (`operator auto`, `extractor auto`): per vertex of `mesh`,
/// 1 where its nearest lattice point is marked (the robust operator's and Extended
/// Marching Cubes' region), else 0: the PLY property `feature`.
pub fn feature_scalar(mesh: &TriMesh, report: &ReconstructReport) -> Option<Vec<f32>> {
    let f = report.feature_marks.as_ref()?;
    Some(
        f.marked(report.voxel, &mesh.vertices)
            .into_iter()
            .map(|m| if m { 1.0 } else { 0.0 })
            .collect(),
    )
}
