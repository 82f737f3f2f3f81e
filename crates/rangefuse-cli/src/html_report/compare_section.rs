//! The report's comparison with a reference mesh: the `compare` figures and a picture
//! of each vertex's distance to the reference.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use rangefuse::io::MeshData;
use rangefuse::mesh::TriMesh;
use rangefuse::metrics::{compare_meshes, CompareParams, MeshComparison, MeshDistance, MeshView};
use rangefuse::render::{render, RenderParams, Scene, View};

use super::html_doc::{escape, Doc};
use crate::report::thousands;

/// The `compare` figures and a picture of the distances to the reference, for the mesh
/// `m` in a frame whose zero is at `origin` in the world.
pub(crate) fn compare_section(
    doc: &mut Doc,
    m: &TriMesh,
    origin: [f64; 3],
    rpath: &Path,
    reference: &MeshData,
) -> Result<()> {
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
                colors: None,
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
