//! The report of a tiled run (`reconstruct --memory-limit --report`), from what that run
//! knows: the plan (options, scales, colour, tiles), what the tiles and the merge did,
//! the timings, and the merged mesh read back from the output for its pictures, its
//! quality histogram and the comparison with a reference.
//!
//! The in-core report's per-range-map sections (the inputs table, Table 1's timings and
//! the weight and misalignment pictures) need every range map's weights at once, which
//! the tiled run streams range map by range map and does not keep; the report says so
//! rather than computing them again over the whole set, which is what the memory limit
//! avoids. Reading the mesh back holds it in memory once (as a merge into a format other
//! than binary PLY does).

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use rangefuse::io::ply::read_ply;
use rangefuse::io::MeshData;
use rangefuse::mesh::TriMesh;
use rangefuse::pipeline::{OutOfCoreReport, ReconstructParams};
use rangefuse::render::{render, RenderParams, Scene, View};

use super::compare_section::compare_section;
use super::histogram::histogram;
use super::html_doc::{escape, Doc, STYLE};
use super::registration_section::{recorded_registration_section, registration_section};
use super::write_report::{close_report, ReportSummary};
use crate::report::{cleanup_lines, color_line, thousands, weight_parameters};

/// What the report of a tiled run is made of.
pub struct TiledReportInput<'a> {
    /// The command line's inputs, for the header.
    pub inputs: &'a [std::path::PathBuf],
    /// The mesh file written (read back for the pictures).
    pub output: &'a Path,
    /// The parameters the plan built.
    pub params: &'a ReconstructParams,
    /// What the tiled run did.
    pub run: &'a OutOfCoreReport,
    /// The memory limit, bytes.
    pub memory_limit: u64,
    /// Per-stage wall times of the command.
    pub stages: &'a [(String, Duration)],
    /// Peak resident memory, MiB.
    pub peak_mib: Option<f64>,
    /// The reference mesh (world frame) and its path, when given.
    pub reference: Option<(&'a Path, &'a MeshData)>,
}

/// The merged mesh in the scan set's frame (positions less `origin`), with normals,
/// quality and colours when the file has them; `None` for a format the project does
/// not read back (STL, GLB).
fn read_back(path: &Path, origin: [f64; 3]) -> Result<Option<TriMesh>> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let local = |v: &[[f64; 3]]| -> Vec<[f32; 3]> {
        v.iter()
            .map(|p| [0, 1, 2].map(|a| (p[a] - origin[a]) as f32))
            .collect()
    };
    let context = || format!("report: reading the mesh {} back", path.display());
    Ok(match ext.as_str() {
        "ply" => {
            let d = read_ply(path).with_context(context)?;
            let quality = d
                .attributes
                .iter()
                .find(|(n, _)| n == "quality")
                .map(|(_, v)| v.clone())
                .unwrap_or_default();
            Some(TriMesh {
                vertices: local(&d.points),
                faces: d.faces,
                normals: d.normals.unwrap_or_default(),
                quality,
                colors: d.colors.unwrap_or_default(),
            })
        }
        "obj" | "off" => {
            let d = rangefuse::io::read_mesh(path).with_context(context)?;
            Some(TriMesh {
                vertices: local(&d.vertices),
                faces: d.faces,
                ..Default::default()
            })
        }
        _ => None,
    })
}

/// Writes the report of the tiled run `input` to `path`.
pub fn write_tiled_report(path: &Path, input: &TiledReportInput<'_>) -> Result<ReportSummary> {
    let mut stages = Vec::new();
    let run = input.run;
    let stored = &run.plan.stored;
    let plan = &stored.plan;
    let t = Instant::now();
    let mesh = read_back(input.output, stored.scan_origin)?;
    let mut doc = Doc {
        html: String::with_capacity(1 << 20),
        pictures: 0,
    };
    let output = escape(&input.output.display().to_string());
    writeln!(
        doc.html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>rangefuse report: {output}</title><style>{STYLE}</style></head><body>"
    )?;
    writeln!(
        doc.html,
        "<h1>rangefuse reconstruction report</h1><p>{output} from {} (rangefuse {}), \
         reconstructed in tiles within a memory limit of {:.0} MiB.</p>",
        escape(
            &input
                .inputs
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        env!("CARGO_PKG_VERSION"),
        input.memory_limit as f64 / (1024.0 * 1024.0)
    )?;

    // The result.
    writeln!(
        doc.html,
        "<h2>Result</h2><p>{} vertices, {} triangles from {} samples of {} range maps; \
         spacing {:.6e}, voxel {:.6e}, support h {:.6e} (world units).</p>",
        thousands(run.merge.mesh_vertices),
        thousands(run.merge.mesh_faces),
        thousands(stored.samples as usize),
        stored.range_maps,
        stored.spacing,
        plan.setup.voxel,
        stored.h
    )?;
    let cleanup = cleanup_lines(&run.cleanup);
    if !cleanup.is_empty() {
        doc.html.push_str("<h3>Clean-up</h3><ul>");
        for line in &cleanup {
            writeln!(doc.html, "<li>{}</li>", escape(line))?;
        }
        doc.html.push_str("</ul>\n");
    }
    if let Some(c) = &run.color {
        writeln!(doc.html, "<p>{}</p>", escape(&color_line(c)))?;
    }
    match &mesh {
        Some(m) if m.num_faces() > 0 => {
            let img = render(
                &Scene {
                    positions: &m.vertices,
                    normals: (m.normals.len() == m.vertices.len()).then_some(&m.normals[..]),
                    faces: &m.faces,
                    values: None,
                    colors: (m.colors.len() == m.vertices.len()).then_some(&m.colors[..]),
                },
                &RenderParams {
                    width: 1000,
                    height: 860,
                    views: View::grid(4, View::Front),
                    ..Default::default()
                },
            )?;
            doc.png(&img, "the reconstructed mesh from four views")?;
        }
        Some(_) => doc.html.push_str("<p>The mesh is empty: no picture.</p>"),
        None => doc.html.push_str(
            "<p>No picture: the output's format (STL or GLB) is not read back; write \
             .ply, .obj or .off for one.</p>",
        ),
    }

    // The tiles.
    doc.html.push_str("<h2>Tiles</h2>\n");
    let m = &run.merge;
    let row = |k: &str, v: String| vec![k.to_string(), v];
    doc.table(
        &["figure", "value"],
        &[
            row(
                "tiles",
                format!(
                    "{} of {}^3 bricks ({:.6e} world units), halo {:.6e}",
                    thousands(plan.tiles.len()),
                    plan.tile_bricks,
                    plan.tile_size(),
                    plan.halo
                ),
            ),
            row(
                "largest tile",
                format!(
                    "about {:.0} MiB estimated (limit {:.0} MiB), {} samples read",
                    plan.estimated_bytes as f64 / (1024.0 * 1024.0),
                    input.memory_limit as f64 / (1024.0 * 1024.0),
                    thousands(run.max_tile_samples)
                ),
            ),
            row(
                "this run",
                format!(
                    "{} tiles reconstructed, {} reused from an earlier run{}",
                    thousands(run.tiles_run),
                    thousands(run.tiles_reused),
                    if run.plan.reused {
                        "; the plan reused"
                    } else {
                        ""
                    }
                ),
            ),
            row(
                "seams",
                format!(
                    "{} vertices welded from several tiles, {} of them differing between tiles",
                    thousands(m.seam_vertices),
                    thousands(m.mismatched)
                ),
            ),
            row(
                "manifold split",
                format!(
                    "{} vertices split into {} copies",
                    thousands(m.split.vertices),
                    thousands(m.split.copies)
                ),
            ),
        ],
    )?;
    doc.html.push_str(
        "<p>Each tile is reconstructed from its own samples and a halo of the kernel's \
         reach, and the tiles are welded by global lattice edge id: the vertices are the \
         in-core ones, bit for bit, in the same order, and so are the triangles (merged by \
         cell into the in-core order): the in-core file, byte for byte.</p>\n",
    );

    // The registration step, run in the plan.
    match &run.plan.registration {
        Some(r) => registration_section(&mut doc, stored.registration.mode, &r.registration)?,
        None if stored.registration.mode != rangefuse::pipeline::AlignMode::Off => {
            recorded_registration_section(&mut doc, &stored.registration)?
        }
        None => doc
            .html
            .push_str("<h2>Registration</h2>\n<p>--align off: the poses as given.</p>\n"),
    }

    // Parameters.
    let p = input.params;
    doc.html.push_str("<h2>Parameters</h2>\n");
    let options: Vec<Vec<String>> = stored
        .options
        .entries()
        .into_iter()
        .map(|(n, v)| vec![n.to_string(), v.to_string()])
        .collect();
    if options.is_empty() {
        doc.html.push_str("<p>Every option at its default.</p>");
    } else {
        doc.table(&["option", "value"], &options)?;
    }
    writeln!(doc.html, "<p>{}</p>", escape(&weight_parameters(p)))?;
    writeln!(
        doc.html,
        "<details><summary>all parameters</summary><pre>{}</pre></details>",
        escape(&format!("{p:#?}"))
    )?;
    doc.html.push_str(
        "<h2>Per-range-map weights</h2><p>Not in the report of a tiled run: the inputs \
         table, the weights' timings and the weight and misalignment pictures need every \
         range map's weights at once, which the tiled run streams one range map at a time \
         and does not keep. Reconstruct without the memory limit for them.</p>\n",
    );

    // Vertex quality.
    doc.html.push_str("<h2>Vertex quality</h2>\n");
    match &mesh {
        Some(m) if !m.quality.is_empty() => {
            let (svg, w, hgt) = histogram(&m.quality, "vertex quality (sum of kernel weights)");
            doc.svg(&svg, w, hgt, "histogram of vertex quality")?;
            let (lo, hi) = rangefuse::color::robust_range(&m.quality);
            writeln!(
                doc.html,
                "<p>2nd to 98th percentile: {lo:.4} to {hi:.4}. Low quality means few \
                 samples support the surface there (borders of the scanned area, holes).</p>"
            )?;
        }
        _ => doc
            .html
            .push_str("<p>The output holds no vertex quality (write .ply for it).</p>"),
    }
    stages.push(("report pictures".to_string(), t.elapsed()));

    if let Some((rpath, reference)) = input.reference {
        let t = Instant::now();
        match &mesh {
            Some(m) => compare_section(&mut doc, m, stored.scan_origin, rpath, reference)?,
            None => doc.html.push_str(
                "<h2>Comparison with the reference</h2><p>Not made: the output's format \
                 is not read back; write .ply, .obj or .off.</p>",
            ),
        }
        stages.push(("report compare".to_string(), t.elapsed()));
    }

    close_report(
        doc,
        path,
        input.stages,
        input.peak_mib,
        "reading the mesh back",
        input.reference.is_some(),
        stages,
    )
}
