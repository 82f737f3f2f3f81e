//! `rangefuse compare`: a mesh scored against a reference.

use std::io::Write;

use anyhow::{bail, Context, Result};
use rangefuse::io::ply::Positions;
use rangefuse::io::{read_mesh, save_mesh, MeshData, MeshFormat, MeshOutput};
use rangefuse::metrics::{
    compare_meshes, CompareParams, DistanceStats, MeshComparison, MeshDistance,
};

use crate::args::{Cli, CompareArgs};
use crate::progress::Bars;
use crate::report::{thousands, Timings};

/// The library's parameters from the flags.
pub fn params(a: &CompareArgs) -> Result<CompareParams> {
    let d = CompareParams::default();
    if let Some(t) = a.threshold {
        if !(t.is_finite() && t >= 0.0) {
            bail!("parameter threshold = {t}: must be a finite length >= 0");
        }
    }
    if a.samples.is_some_and(|n| n > 100_000_000) {
        bail!(
            "parameter samples = {}: must be at most 100000000",
            a.samples.unwrap_or(0)
        );
    }
    Ok(CompareParams {
        samples: a.samples.unwrap_or(d.samples),
        vertices: a.vertices && !a.no_vertices,
        seed: a.seed.unwrap_or(d.seed),
        far: a.threshold,
    })
}

/// Runs `rangefuse compare`.
pub fn run(a: &CompareArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let params = params(a)?;
    let distances = match &a.distances {
        Some(p) => {
            let format = MeshFormat::from_path(p, a.ascii)?;
            rangefuse::io::atomic::check_writable(p)?;
            Some((p, format))
        }
        None => None,
    };
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let (mesh, reference) = timings.time("read meshes", || {
        rangefuse::parallel::join(|| read_mesh(&a.mesh), || read_mesh(&a.reference))
    });
    let (mesh, reference) = (mesh?, reference?);
    if reference.faces.is_empty() {
        bail!("{}: the reference has no triangles", a.reference.display());
    }
    let fit = if a.rigid {
        let fit = timings.time("rigid fit", || {
            rangefuse::metrics::fit_rigid(&mesh, &reference)
        });
        if let Some(why) = &fit.failure {
            bail!(
                "{}: no rigid fit onto the reference: {why}",
                a.mesh.display()
            );
        }
        Some(fit)
    } else {
        None
    };
    let mesh = match &fit {
        Some(f) => rangefuse::metrics::rigid::moved(&mesh, f),
        None => mesh,
    };
    let r = timings
        .time("compare", || {
            compare_meshes(&mesh, &reference, &params, &bars)
        })
        .with_context(|| format!("{} vs {}", a.mesh.display(), a.reference.display()))?;
    if let Some((path, format)) = distances {
        timings.time("distance map", || {
            write_distances(path, format, &mesh, &reference)
        })?;
    }
    if a.json {
        let mut j = r.to_json();
        if let Some(f) = &fit {
            j = j.with("rigid_fit", rigid_json(f));
        }
        writeln!(out, "{}", j.pretty())?;
    } else {
        if let Some(f) = &fit {
            writeln!(
                out,
                "rigid fit onto the reference: translation {:.6e}, rotation {:.4} deg, largest displacement {:.6e} ({} ICP iterations); scores of the moved mesh:",
                f.translation, f.rotation_deg, f.displacement, f.iterations
            )?;
        }
        print_table(out, a, &r)?;
    }
    if !cli.quiet {
        timings.print(err)?;
    }
    Ok(())
}

/// Writes `mesh` to `path` in `format` with the distance of each vertex to `reference`:
/// as the float vertex property `distance` where the format holds it (PLY) and as
/// vertex colours (viridis from 0 to the 98th percentile of the distances, so that a
/// few outliers do not flatten the map) where it holds colours (PLY, OBJ, OFF, GLB).
/// f64 positions, so that georeferenced meshes keep theirs where the format can.
/// Also `rangefuse.compare(distances=...)` in Python.
pub fn write_distances(
    path: &std::path::Path,
    format: MeshFormat,
    mesh: &MeshData,
    reference: &MeshData,
) -> Result<()> {
    let surface = MeshDistance::new(reference)
        .with_context(|| format!("{}: the reference", path.display()))?;
    let d: Vec<f32> = surface
        .distances(&mesh.vertices)
        .into_iter()
        .map(|x| x as f32)
        .collect();
    let (_, hi) = rangefuse::color::robust_range(&d);
    let colors = rangefuse::color::colorize(&d, 0.0, hi);
    let mut out = MeshOutput::new(Positions::F64(&mesh.vertices), &mesh.faces);
    out.scalars.push(("distance", &d));
    out.colors = Some(&colors);
    save_mesh(path, &out, format)?;
    Ok(())
}

fn print_table(out: &mut dyn Write, a: &CompareArgs, r: &MeshComparison) -> std::io::Result<()> {
    let c = &r.comparison;
    writeln!(
        out,
        "{} vs {} (reference diagonal {:.6}; {} random samples per side{})",
        a.mesh.display(),
        a.reference.display(),
        r.diagonal,
        thousands(r.samples),
        if r.vertices { " plus the vertices" } else { "" }
    )?;
    writeln!(
        out,
        "{:<20} {:>14} {:>12} {:>14} {:>12}",
        "", "accuracy", "relative", "completeness", "relative"
    )?;
    let row = |out: &mut dyn Write, name: &str, f: &dyn Fn(&DistanceStats) -> f64| {
        let (x, y) = (f(&c.accuracy), f(&c.completeness));
        writeln!(
            out,
            "{:<20} {:>14.6e} {:>12.3e} {:>14.6e} {:>12.3e}",
            name,
            x,
            r.relative(x),
            y,
            r.relative(y)
        )
    };
    row(out, "mean", &|s| s.mean)?;
    row(out, "median", &|s| s.median)?;
    row(out, "p95", &|s| s.p95)?;
    row(out, "max", &|s| s.max)?;
    writeln!(
        out,
        "{:<20} {:>14.6e} {:>12.3e}",
        "chamfer",
        c.chamfer,
        r.relative(c.chamfer)
    )?;
    writeln!(
        out,
        "{:<20} {:>14.6e} {:>12.3e}",
        "hausdorff",
        c.hausdorff,
        r.relative(c.hausdorff)
    )?;
    writeln!(
        out,
        "{:<20} {:>14.6}",
        "normal consistency", c.normal_consistency
    )?;
    writeln!(
        out,
        "F-score at {:.6e} ({:.3e} of the diagonal): precision {:.4}, recall {:.4}, F {:.4}",
        c.threshold,
        r.relative(c.threshold),
        c.precision,
        c.recall,
        c.fscore
    )?;
    let t = &r.topology;
    writeln!(
        out,
        "topology of {}: {} vertices, {} faces, {} boundary loops ({} edges), {} non-manifold edges, {} non-manifold vertices, {} components, Euler characteristic {}{}",
        a.mesh.display(),
        thousands(t.vertices),
        thousands(t.faces),
        t.boundary_loops,
        thousands(t.boundary_edges),
        t.non_manifold_edges,
        t.non_manifold_vertices,
        t.components,
        t.euler_characteristic,
        if t.is_watertight() { "; watertight" } else { "" }
    )
}

/// A rigid fit as JSON: the motion (row-major rotation, translation) and its size (the
/// `rigid_fit` of `--json`, and of Python's `compare(rigid=True)`).
pub fn rigid_json(f: &rangefuse::metrics::RigidFit) -> rangefuse::io::json::Json {
    use rangefuse::io::json::Json;
    let rows: Vec<Json> = f
        .motion
        .r
        .iter()
        .map(|r| Json::from(r.iter().map(|&v| Json::from(v)).collect::<Vec<_>>()))
        .collect();
    Json::object()
        .with("rotation", Json::from(rows))
        .with(
            "translation",
            Json::from(
                f.motion
                    .t
                    .iter()
                    .map(|&v| Json::from(v))
                    .collect::<Vec<_>>(),
            ),
        )
        .with("translation_length", f.translation)
        .with("rotation_deg", f.rotation_deg)
        .with("largest_displacement", f.displacement)
        .with("iterations", f.iterations)
}
