//! Writing the report: the sections in reading order
//! (result, inputs, parameters, weights, vertex quality, stages, comparison) and the
//! pictures of the per-range-map weights.

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use rangefuse::io::AtomicFile;
use rangefuse::render::{render, RenderParams, Scene, View};
use rangefuse::weights::{compute_weights, misalignment, scan_set_spacing, Misalignment, Weights};
use rangefuse::{Progress, ScanSet};

use super::compare_section::compare_section;
use super::histogram::histogram;
use super::html_doc::{escape, fmt_len, Doc, CHECK, STYLE};
use super::registration_section::registration_section;
use super::report_input::ReportInput;
use crate::report::thousands;

/// What writing the report cost and produced.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// Number of embedded pictures.
    pub pictures: usize,
    /// Bytes of the HTML file.
    pub bytes: usize,
    /// Wall time of the report's own stages (the misalignment measure when the
    /// reconstruction did not compute it, pictures, comparison).
    pub stages: Vec<(String, Duration)>,
}

pub(crate) fn secs(d: f64) -> String {
    format!("{d:.3}")
}

/// Writes the report to `path` (complete or not at all).
pub fn write_report(
    path: &Path,
    input: &ReportInput<'_>,
    progress: &dyn Progress,
) -> Result<ReportSummary> {
    let mut stages = Vec::new();
    let set = input.set;
    // The reconstruction's own weights and misalignment measure; the measure is
    // computed here only when adaptive support did not need it (and the weights only
    // for a report that does not carry them).
    let t = Instant::now();
    let own;
    let weights: &[Weights] = if input.report.weights.len() == set.range_maps.len() {
        &input.report.weights
    } else {
        own = compute_weights(set, &input.params.weight_params, progress);
        &own
    };
    let measured;
    let misalign: &Misalignment = match &input.report.misalignment {
        Some(m) => m,
        None => {
            let measure = input
                .params
                .adaptive
                .as_ref()
                .map(|a| a.measure.clone())
                .unwrap_or_default();
            measured = misalignment(set, scan_set_spacing(weights), &measure, progress)
                .context("report: misalignment measure")?;
            stages.push(("report misalignment".to_string(), t.elapsed()));
            &measured
        }
    };

    let mut doc = Doc {
        html: String::with_capacity(1 << 22),
        pictures: 0,
    };
    let h = &mut doc.html;
    writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>rangefuse report: {}</title><style>{STYLE}</style></head><body>",
        escape(&input.output.display().to_string())
    )?;
    writeln!(
        h,
        "<h1>rangefuse reconstruction report</h1><p>{} from {} (rangefuse {})</p>",
        escape(&input.output.display().to_string()),
        escape(
            &input
                .inputs
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        env!("CARGO_PKG_VERSION")
    )?;

    // The result first: what a reader came for.
    let t = Instant::now();
    let m = input.mesh;
    let r = input.report;
    writeln!(
        doc.html,
        "<h2>Result</h2><p>{} vertices, {} triangles from {} samples of {} range maps; \
         spacing {}, voxel {}, support h {} (world units).</p>",
        thousands(m.num_vertices()),
        thousands(m.num_faces()),
        thousands(r.samples),
        set.range_maps.len(),
        fmt_len(r.spacing),
        fmt_len(r.voxel),
        fmt_len(r.h)
    )?;
    let cleanup = crate::report::cleanup_lines(&r.cleanup);
    if !cleanup.is_empty() {
        doc.html.push_str("<h3>Clean-up</h3><ul>");
        for line in &cleanup {
            writeln!(doc.html, "<li>{}</li>", escape(line))?;
        }
        doc.html.push_str("</ul>\n");
    }
    if let Some(c) = &r.color {
        writeln!(doc.html, "<p>{}</p>", escape(&crate::report::color_line(c)))?;
    }
    if m.num_faces() > 0 {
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
    } else {
        doc.html.push_str("<p>The mesh is empty: no picture.</p>");
    }
    if let Some(f) = &r.feature_marks {
        feature_section(&mut doc, m, r, f, input.params.operator)?;
    }

    // Inputs.
    doc.html.push_str("<h2>Inputs</h2>\n");
    let rows: Vec<Vec<String>> = set
        .range_maps
        .iter()
        .zip(weights)
        .map(|(rm, w)| {
            let nb = w.is_border.iter().filter(|b| **b).count();
            vec![
                rm.name.clone(),
                thousands(rm.len()),
                rm.grid
                    .as_ref()
                    .map(|g| format!("{} x {}", g.width, g.height))
                    .unwrap_or_else(|| "none".into()),
                rm.normal_source.as_str().to_string(),
                fmt_len(w.spacing),
                format!(
                    "{} ({})",
                    thousands(nb),
                    if w.topological_border {
                        "topology"
                    } else {
                        "points"
                    }
                ),
            ]
        })
        .collect();
    doc.table(
        &[
            "range map",
            "samples",
            "grid",
            "normals",
            "spacing",
            "border samples",
        ],
        &rows,
    )?;
    writeln!(
        doc.html,
        "<p>{} samples in all; scan-set spacing {} (the median of the range maps' median \
         neighbour spacings).</p>",
        thousands(set.num_samples()),
        fmt_len(r.spacing)
    )?;

    // Parameters.
    let p = input.params;
    doc.html.push_str("<h2>Parameters</h2>\n");
    let prow = |k: &str, v: String| vec![k.to_string(), v];
    let params_rows = vec![
        prow("voxel", format!("{:?} = {}", p.voxel, fmt_len(r.voxel))),
        prow(
            "smoothing (h in spacings)",
            match input.support {
                Some(s) => format!("auto: {} = {}; {}", p.smoothing, fmt_len(r.h), s.reason),
                None => format!("{} = {}", p.smoothing, fmt_len(r.h)),
            },
        ),
        prow("operator", format!("{:?}", p.operator)),
        prow("weights", format!("{:?}", p.weights)),
        prow("border", format!("{:?}", p.weight_params.border)),
        prow(
            "graph k / epsilon",
            format!("{} / {}", p.weight_params.k, p.weight_params.epsilon),
        ),
        prow(
            "geodesic blend (spacings)",
            format!("{}", p.weight_params.blend),
        ),
        prow("density", format!("{:?}", p.weight_params.density)),
        prow("weight parameters", crate::report::weight_parameters(p)),
        prow("support fraction", format!("{}", p.support_fraction)),
        prow("min quality", format!("{:?}", p.min_quality)),
        prow("clean-up", {
            let or_off = |v: Option<String>| v.unwrap_or_else(|| "off".into());
            format!(
                "trim {} (percentile), min component {} (of the largest's area), target faces {}",
                or_off(p.cleanup.trim.map(|v| v.to_string())),
                or_off(p.cleanup.min_component.map(|v| v.to_string())),
                or_off(p.cleanup.target_faces.map(|v| v.to_string()))
            )
        }),
        prow(
            "adaptive support",
            match &p.adaptive {
                Some(a) => format!("kappa {}, at most {} h", a.kappa, a.max_factor),
                None => "off".into(),
            },
        ),
    ];
    doc.table(&["parameter", "value"], &params_rows)?;
    writeln!(
        doc.html,
        "<details><summary>all parameters</summary><pre>{}</pre></details>",
        escape(&format!("{p:#?}"))
    )?;

    let (mode, reg) = input.registration;
    registration_section(&mut doc, mode, reg)?;

    // Weights: Table 1 and the pictures.
    doc.html.push_str(
        "<h2>Per-range-map weights</h2><p>Wall time of each stage per range map, the \
         columns of Table 1 of Fiorin et al. (2008): the neighbourhood graph, the border \
         and geodesic distance, the sampling quality (range maps run in parallel, so the \
         sums exceed the wall time).</p>\n",
    );
    let mut sum = [0.0f64; 3];
    let mut trows: Vec<Vec<String>> = Vec::new();
    for (rm, w) in set.range_maps.iter().zip(weights) {
        let t = [w.timings.graph, w.timings.geodesic, w.timings.sampling];
        for k in 0..3 {
            sum[k] += t[k];
        }
        trows.push(vec![
            rm.name.clone(),
            thousands(rm.len()),
            secs(t[0]),
            secs(t[1]),
            secs(t[2]),
            secs(t.iter().sum()),
        ]);
    }
    trows.push(vec![
        "sum".into(),
        thousands(set.num_samples()),
        secs(sum[0]),
        secs(sum[1]),
        secs(sum[2]),
        secs(sum.iter().sum()),
    ]);
    doc.table(
        &[
            "range map",
            "samples",
            "graph s",
            "geodesic s",
            "sampling s",
            "total s",
        ],
        &trows,
    )?;
    writeln!(
        doc.html,
        "<p>Each range map seen from its scanner (the mean of its normals), coloured by \
         its geodesic weight (distance to the scan border, smoothed: dark at the border), \
         its sampling quality (density measure; scales shared by all range maps) and the \
         global misalignment measure ({} samples projected in {:.3} s).</p><div class=\"maps\">",
        thousands(misalign.measured),
        misalign.seconds
    )?;
    weight_pictures(&mut doc, set, weights, &misalign.values)?;
    doc.html.push_str("</div>\n");

    // Vertex quality.
    doc.html.push_str("<h2>Vertex quality</h2>\n");
    if m.quality.is_empty() {
        doc.html.push_str("<p>The mesh has no vertex quality.</p>");
    } else {
        let (svg, w, hgt) = histogram(&m.quality, "vertex quality (sum of kernel weights)");
        doc.svg(&svg, w, hgt, "histogram of vertex quality")?;
        let (lo, hi) = rangefuse::color::robust_range(&m.quality);
        writeln!(
            doc.html,
            "<p>2nd to 98th percentile: {lo:.4} to {hi:.4}. Low quality means few samples \
             support the surface there (borders of the scanned area, holes).</p>"
        )?;
    }
    stages.push(("report pictures".to_string(), t.elapsed()));

    // Reference.
    if let Some((rpath, reference)) = input.reference {
        let t = Instant::now();
        compare_section(&mut doc, input.mesh, set.origin, rpath, reference)?;
        stages.push(("report compare".to_string(), t.elapsed()));
    }

    close_report(
        doc,
        path,
        input.stages,
        input.peak_mib,
        "the misalignment measure without adaptive support",
        input.reference.is_some(),
        stages,
    )
}

/// The report's last section (the run's stages with their total, the peak memory and
/// the threads; what the report's own work, `own_work`, was) and the page written
/// atomically to `path`; `stages` are the report's own, for its summary.
pub(super) fn close_report(
    mut doc: Doc,
    path: &Path,
    run: &[(String, Duration)],
    peak_mib: Option<f64>,
    own_work: &str,
    compared: bool,
    stages: Vec<(String, Duration)>,
) -> Result<ReportSummary> {
    doc.html.push_str("<h2>Timings and memory</h2>\n");
    let mut srows: Vec<Vec<String>> = run
        .iter()
        .map(|(n, d)| vec![n.clone(), secs(d.as_secs_f64())])
        .collect();
    let total: f64 = run.iter().map(|s| s.1.as_secs_f64()).sum();
    srows.push(vec!["total".into(), secs(total)]);
    doc.table(&["stage", "seconds"], &srows)?;
    writeln!(
        doc.html,
        "<p>Peak memory of the reconstruction: {}. {} threads. The report's own work \
         ({own_work}, pictures{}) is not in the table above.</p>",
        peak_mib
            .map(|m| format!("{m:.0} MiB"))
            .unwrap_or_else(|| "unknown".into()),
        rangefuse::parallel::current_threads(),
        if compared { ", comparison" } else { "" }
    )?;
    doc.html.push_str("<p id=\"image-check\"></p>\n");
    doc.html.push_str(CHECK);
    doc.html.push_str("</body></html>\n");

    let mut f = AtomicFile::create(path)?;
    f.write_all(doc.html.as_bytes())?;
    f.commit()?;
    Ok(ReportSummary {
        pictures: doc.pictures,
        bytes: doc.html.len(),
        stages,
    })
}

/// Each range map coloured by its geodesic weight, sampling quality and misalignment
/// (`misalignment[r]`: range map `r`'s values).
fn weight_pictures(
    doc: &mut Doc,
    set: &ScanSet,
    weights: &[Weights],
    misalignment: &[Vec<f32>],
) -> Result<()> {
    let all = |f: &dyn Fn(&Weights) -> &[f32]| -> Vec<f32> {
        weights.iter().flat_map(|w| f(w).iter().copied()).collect()
    };
    let sampling = rangefuse::color::robust_range(&all(&|w| &w.sampling_quality));
    let misalign = rangefuse::color::robust_range(
        &misalignment.iter().flatten().copied().collect::<Vec<f32>>(),
    );
    for ((rm, w), m) in set.range_maps.iter().zip(weights).zip(misalignment) {
        let mut mean = [0.0f64; 3];
        for n in &rm.normals {
            for k in 0..3 {
                mean[k] += n[k] as f64;
            }
        }
        let attrs: [(&str, &[f32], (f32, f32)); 3] = [
            ("geodesic weight", &w.geodesic_weight, (0.0, 1.0)),
            ("sampling quality", &w.sampling_quality, sampling),
            ("misalignment", m, misalign),
        ];
        for (name, values, range) in attrs {
            doc.html.push_str("<figure>");
            if rm.is_empty() || values.len() != rm.len() {
                doc.html.push_str("<p>no samples</p>");
            } else {
                let img = render(
                    &Scene {
                        positions: &rm.points,
                        normals: (rm.normals.len() == rm.len()).then_some(&rm.normals[..]),
                        faces: &[],
                        values: Some(values),
                        colors: None,
                    },
                    &RenderParams {
                        width: 340,
                        height: 280,
                        views: vec![View::Direction(mean)],
                        range: Some(range),
                        title: name.to_string(),
                        ..Default::default()
                    },
                )?;
                doc.png(&img, &format!("{}: {name}", rm.name))?;
            }
            writeln!(
                doc.html,
                "<figcaption>{}: {name}</figcaption></figure>",
                escape(&rm.name)
            )?;
        }
    }
    Ok(())
}

/// The feature marking's section (`operator auto`, `extractor auto`): the summary's
/// figures and the mesh coloured by which region each vertex is in (1: marked, the
/// robust operator's and Extended Marching Cubes' region; 0: surfel and Marching Cubes).
fn feature_section(
    doc: &mut Doc,
    m: &rangefuse::mesh::TriMesh,
    r: &rangefuse::pipeline::ReconstructReport,
    f: &rangefuse::mls::FeatureReport,
    operator: rangefuse::mls::OperatorKind,
) -> anyhow::Result<()> {
    writeln!(
        doc.html,
        "<h3>Features found</h3><p>{}</p>",
        escape(&crate::report::feature_summary(f, operator))
    )?;
    let marked: Vec<f32> = f
        .marked(r.voxel, &m.vertices)
        .into_iter()
        .map(|b| if b { 1.0 } else { 0.0 })
        .collect();
    if m.num_faces() > 0 {
        let img = render(
            &Scene {
                positions: &m.vertices,
                normals: (m.normals.len() == m.vertices.len()).then_some(&m.normals[..]),
                faces: &m.faces,
                values: Some(&marked),
                colors: None,
            },
            &RenderParams {
                width: 1000,
                height: 860,
                views: View::grid(4, View::Front),
                ..Default::default()
            },
        )?;
        writeln!(
            doc.html,
            "<p>The mesh coloured by region: 1 where the vertex's nearest lattice corner is \
             marked ({} of {} vertices: {}), 0 elsewhere (surfel{}).</p>",
            thousands(marked.iter().filter(|&&x| x > 0.5).count()),
            thousands(m.num_vertices()),
            if operator == rangefuse::mls::OperatorKind::Auto {
                "rimls and Extended Marching Cubes' feature vertices"
            } else {
                "Extended Marching Cubes' feature vertices"
            },
            if operator == rangefuse::mls::OperatorKind::Auto {
                " and Marching Cubes"
            } else {
                " field, Marching Cubes"
            }
        )?;
        doc.png(&img, "the mesh coloured by feature region")?;
    }
    Ok(())
}
