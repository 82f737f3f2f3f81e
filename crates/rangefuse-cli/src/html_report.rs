//! `rangefuse reconstruct --report`: one self-contained HTML file (pictures embedded as
//! base64 PNG and SVG) that shows what went in, what was done and what came out: the
//! range maps, the parameters, the per-range-map weight timings (the columns of Table 1
//! of Fiorin et al. 2008), each range map coloured by its geodesic weight, sampling
//! quality and misalignment (the paper's Figures 1, 4 and 8), the mesh from four views,
//! the histogram of vertex quality, the per-stage timings and peak memory, and, with a
//! reference, the `compare` figures and a picture of the distances.

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use rangefuse::io::{AtomicFile, MeshData};
use rangefuse::mesh::TriMesh;
use rangefuse::metrics::{compare_meshes, CompareParams, MeshComparison, MeshDistance, MeshView};
use rangefuse::pipeline::{ReconstructParams, ReconstructReport};
use rangefuse::render::{encode_png, render, Image, RenderParams, Scene, View};
use rangefuse::weights::{compute_weights, misalignment, scan_set_spacing, Misalignment, Weights};
use rangefuse::{Progress, ScanSet};

use crate::report::thousands;

/// What the report is made of.
pub struct ReportInput<'a> {
    /// The command line's inputs (scan and alignment files), for the header.
    pub inputs: &'a [std::path::PathBuf],
    /// The mesh file written.
    pub output: &'a Path,
    /// The range maps, with normals.
    pub set: &'a ScanSet,
    /// The parameters used.
    pub params: &'a ReconstructParams,
    /// The mesh, in the scan set's frame.
    pub mesh: &'a TriMesh,
    /// What the reconstruction did.
    pub report: &'a ReconstructReport,
    /// Per-stage wall times of the command so far.
    pub stages: &'a [(String, Duration)],
    /// Peak resident memory of the reconstruction, MiB.
    pub peak_mib: Option<f64>,
    /// The reference mesh (world frame) and its path, when given.
    pub reference: Option<(&'a Path, &'a MeshData)>,
}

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

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// `text` with `& < > " '` escaped for HTML.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// Collects the pictures and counts them.
struct Doc {
    html: String,
    pictures: usize,
}

impl Doc {
    fn png(&mut self, img: &Image, alt: &str) -> Result<()> {
        let bytes = encode_png(img)?;
        self.pictures += 1;
        write!(
            self.html,
            "<img src=\"data:image/png;base64,{}\" width=\"{}\" height=\"{}\" alt=\"{}\">",
            base64(&bytes),
            img.width,
            img.height,
            escape(alt)
        )?;
        Ok(())
    }

    fn svg(&mut self, svg: &str, width: usize, height: usize, alt: &str) -> Result<()> {
        self.pictures += 1;
        write!(
            self.html,
            "<img src=\"data:image/svg+xml;base64,{}\" width=\"{width}\" height=\"{height}\" alt=\"{}\">",
            base64(svg.as_bytes()),
            escape(alt)
        )?;
        Ok(())
    }

    fn table(&mut self, head: &[&str], rows: &[Vec<String>]) -> Result<()> {
        self.html.push_str("<table><tr>");
        for h in head {
            write!(self.html, "<th>{}</th>", escape(h))?;
        }
        self.html.push_str("</tr>");
        for r in rows {
            self.html.push_str("<tr>");
            for c in r {
                write!(self.html, "<td>{}</td>", escape(c))?;
            }
            self.html.push_str("</tr>");
        }
        self.html.push_str("</table>\n");
        Ok(())
    }
}

const STYLE: &str =
    "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.8em;border-bottom:1px solid #ddd}\
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}\
td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}th{background:#f3f3f3}\
td:first-child,th:first-child{text-align:left}\
.maps{display:grid;grid-template-columns:repeat(3,auto);gap:6px;justify-content:start}\
.maps figure{margin:0}.maps figcaption{font-size:.85em;color:#555}\
img{border:1px solid #eee}pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.8em}";

/// A small script that records, once the page has loaded, how many pictures decoded
/// (on the root element's `data-images-decoded` / `data-images-total`, and in the
/// footer), so that a browser test, or a reader, sees at once whether every picture
/// is there.
const CHECK: &str = "<script>window.addEventListener('load',function(){\
var im=document.images,ok=0;for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0){ok++;}}\
document.documentElement.setAttribute('data-images-total',im.length);\
document.documentElement.setAttribute('data-images-decoded',ok);\
var f=document.getElementById('image-check');if(f){f.textContent=ok+' of '+im.length+' pictures decoded';}});</script>";

fn secs(d: f64) -> String {
    format!("{d:.3}")
}

fn fmt_len(v: f64) -> String {
    format!("{v:.6}")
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
    if m.num_faces() > 0 {
        let img = render(
            &Scene {
                positions: &m.vertices,
                normals: (m.normals.len() == m.vertices.len()).then_some(&m.normals[..]),
                faces: &m.faces,
                values: None,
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
            format!("{} = {}", p.smoothing, fmt_len(r.h)),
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
        prow("support fraction", format!("{}", p.support_fraction)),
        prow("min quality", format!("{:?}", p.min_quality)),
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
        compare_section(&mut doc, input, rpath, reference)?;
        stages.push(("report compare".to_string(), t.elapsed()));
    }

    // Timings and memory.
    doc.html.push_str("<h2>Timings and memory</h2>\n");
    let mut srows: Vec<Vec<String>> = input
        .stages
        .iter()
        .map(|(n, d)| vec![n.clone(), secs(d.as_secs_f64())])
        .collect();
    let total: f64 = input.stages.iter().map(|s| s.1.as_secs_f64()).sum();
    srows.push(vec!["total".into(), secs(total)]);
    doc.table(&["stage", "seconds"], &srows)?;
    writeln!(
        doc.html,
        "<p>Peak memory of the reconstruction: {}. {} threads. The report's own work \
         (the misalignment measure without adaptive support, pictures{}) is not in the \
         table above.</p>",
        input
            .peak_mib
            .map(|m| format!("{m:.0} MiB"))
            .unwrap_or_else(|| "unknown".into()),
        rangefuse::parallel::current_threads(),
        if input.reference.is_some() {
            ", comparison"
        } else {
            ""
        }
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

/// An SVG histogram of `values` (40 bins over their 0.5th to 99.5th percentile, the
/// rest counted in the end bins), with axes. Returns the SVG, its width and height.
pub fn histogram(values: &[f32], label: &str) -> (String, usize, usize) {
    let (w, h) = (720usize, 280usize);
    let (l, r, t, b) = (64.0, 16.0, 16.0, 48.0);
    let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| {
        v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let (lo, mut hi) = (at(0.005), at(0.995));
    if hi <= lo {
        hi = lo + 1.0;
    }
    const BINS: usize = 40;
    let mut counts = [0usize; BINS];
    for x in &v {
        let k = (((x - lo) / (hi - lo)) * BINS as f32).floor();
        counts[(k.max(0.0) as usize).min(BINS - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let (pw, ph) = (w as f64 - l - r, h as f64 - t - b);
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\"><rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>"
    );
    for (k, c) in counts.iter().enumerate() {
        let bh = ph * *c as f64 / top as f64;
        let x = l + pw * k as f64 / BINS as f64;
        let col = rangefuse::color::viridis((k as f32 + 0.5) / BINS as f32);
        let _ = write!(
            s,
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"rgb({},{},{})\"/>",
            t + ph - bh,
            pw / BINS as f64 - 1.0,
            col[0],
            col[1],
            col[2]
        );
    }
    let _ = write!(
        s,
        "<line x1=\"{l}\" y1=\"{y}\" x2=\"{x2}\" y2=\"{y}\" stroke=\"#333\"/>\
         <line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{y}\" stroke=\"#333\"/>",
        y = t + ph,
        x2 = l + pw
    );
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let x = l + pw * f;
        let val = lo as f64 + (hi - lo) as f64 * f;
        let _ = write!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{val:.3}</text>",
            t + ph + 16.0
        );
        let y = t + ph * (1.0 - f);
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            l - 6.0,
            y + 4.0,
            (top as f64 * f).round() as usize
        );
    }
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text></svg>",
        l + pw / 2.0,
        h as f64 - 10.0,
        escape(label)
    );
    (s, w, h)
}

/// The `compare` figures and a picture of the distances to the reference.
fn compare_section(
    doc: &mut Doc,
    input: &ReportInput<'_>,
    rpath: &Path,
    reference: &MeshData,
) -> Result<()> {
    let m = input.mesh;
    let origin = input.set.origin;
    writeln!(
        doc.html,
        "<h2>Comparison with the reference</h2><p>{} ({} triangles), as <code>rangefuse compare</code> \
         measures it.</p>",
        escape(&rpath.display().to_string()),
        thousands(reference.num_faces())
    )?;
    let view = MeshView::new(&m.vertices, &m.faces).with_origin(origin);
    let c: MeshComparison = compare_meshes(
        &view,
        reference,
        &CompareParams::default(),
        &rangefuse::NoProgress,
    )
    .with_context(|| format!("report: comparing with {}", rpath.display()))?;
    let k = &c.comparison;
    let row = |name: &str, a: f64, b: f64| {
        vec![
            name.to_string(),
            format!("{a:.6e}"),
            format!("{:.3e}", c.relative(a)),
            format!("{b:.6e}"),
            format!("{:.3e}", c.relative(b)),
        ]
    };
    doc.table(
        &[
            "distance",
            "accuracy",
            "relative",
            "completeness",
            "relative",
        ],
        &[
            row("mean", k.accuracy.mean, k.completeness.mean),
            row("median", k.accuracy.median, k.completeness.median),
            row("p95", k.accuracy.p95, k.completeness.p95),
            row("max", k.accuracy.max, k.completeness.max),
        ],
    )?;
    let t = &c.topology;
    doc.table(
        &["figure", "value"],
        &[
            vec![
                "Chamfer".into(),
                format!(
                    "{:.6e} ({:.3e} of the diagonal)",
                    k.chamfer,
                    c.relative(k.chamfer)
                ),
            ],
            vec!["Hausdorff".into(), format!("{:.6e}", k.hausdorff)],
            vec![
                "normal consistency".into(),
                format!("{:.4}", k.normal_consistency),
            ],
            vec![
                "F-score".into(),
                format!(
                    "{:.4} at {:.3e} (precision {:.4}, recall {:.4})",
                    k.fscore, k.threshold, k.precision, k.recall
                ),
            ],
            vec!["reference diagonal".into(), format!("{:.6}", c.diagonal)],
            vec!["samples per side".into(), thousands(c.samples)],
            vec!["boundary loops".into(), thousands(t.boundary_loops)],
            vec!["non-manifold edges".into(), thousands(t.non_manifold_edges)],
            vec!["components".into(), thousands(t.components)],
            vec![
                "Euler characteristic".into(),
                t.euler_characteristic.to_string(),
            ],
        ],
    )?;
    if m.num_faces() > 0 {
        let world: Vec<[f64; 3]> = m
            .vertices
            .iter()
            .map(|v| [0, 1, 2].map(|a| v[a] as f64 + origin[a]))
            .collect();
        let d: Vec<f32> = MeshDistance::new(reference)?
            .distances(&world)
            .into_iter()
            .map(|x| x as f32)
            .collect();
        let mut sorted: Vec<f64> = d
            .iter()
            .map(|x| *x as f64)
            .filter(|x| x.is_finite())
            .collect();
        sorted.sort_by(|a, b| a.total_cmp(b));
        let hi = rangefuse::metrics::percentile(&sorted, 0.98) as f32;
        let img = render(
            &Scene {
                positions: &m.vertices,
                normals: (m.normals.len() == m.vertices.len()).then_some(&m.normals[..]),
                faces: &m.faces,
                values: Some(&d),
            },
            &RenderParams {
                width: 1000,
                height: 860,
                views: View::grid(4, View::Front),
                range: Some((0.0, hi.max(f32::MIN_POSITIVE * 2.0))),
                title: "distance to reference".into(),
                ..Default::default()
            },
        )?;
        doc.html
            .push_str("<p>Distance of each vertex to the reference:</p>");
        doc.png(&img, "distance of each vertex to the reference")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (i, o) in cases {
            assert_eq!(base64(i.as_bytes()), o);
        }
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }

    #[test]
    fn histogram_counts_every_value() {
        let v: Vec<f32> = (0..1000).map(|i| i as f32 / 1000.0).collect();
        let (svg, w, h) = histogram(&v, "q");
        assert_eq!((w, h), (720, 280));
        assert_eq!(svg.matches("<rect").count(), 41);
        assert!(svg.ends_with("</svg>"));
    }
}
