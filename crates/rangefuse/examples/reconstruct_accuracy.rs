//! Accuracy of `rangefuse reconstruct` on the real bunny against Stanford's own
//! reconstruction (`bun_zipper.ply`, same frame): point-to-surface distances both ways
//! (to the nearest point on the triangles), for several settings side by side.
//!
//! Run: `cargo run --release -p rangefuse --example reconstruct_accuracy [-- --quick]`
//! (`--quick`: only the default setting). Measures against the bundled `data/bunny/reconstruction/bun_zipper.ply`.

use std::path::PathBuf;
use std::time::Instant;

use rangefuse::metrics::{check_mesh, CompareParams, Comparer, MeshView};
use rangefuse::mls::OperatorKind;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, ReconstructParams, WeightUse};
use rangefuse::weights::DensityMode;
use rangefuse::{load, LoadOptions, NoProgress};

fn area_params() -> ReconstructParams {
    let mut p = ReconstructParams::default();
    p.weight_params.density = DensityMode::Area;
    p
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let zipper = root.join("data/bunny/reconstruction/bun_zipper.ply");
    if !zipper.exists() {
        println!("SKIPPED: {} not found", zipper.display());
        return;
    }
    let reference = rangefuse::io::ply::read_ply(&zipper).expect("reference");
    let mut set = load(
        &[root.join("data/bunny/bun.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .expect("demo");
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let comparer = Comparer::new(
        &reference,
        &CompareParams {
            far: Some(1e-3),
            // As the figures in bench/results were measured: from the vertices too.
            vertices: true,
            ..Default::default()
        },
    )
    .expect("comparer");
    let mut settings: Vec<(&str, ReconstructParams)> = vec![(
        "surfel, weights all (default)",
        ReconstructParams::default(),
    )];
    if !quick {
        settings.push((
            "surfel, weights none",
            ReconstructParams {
                weights: WeightUse::None,
                ..Default::default()
            },
        ));
        settings.push((
            "surfel, weights geodesic",
            ReconstructParams {
                weights: WeightUse::Geodesic,
                ..Default::default()
            },
        ));
        let mut area = ReconstructParams::default();
        area.weight_params.density = DensityMode::Area;
        settings.push(("surfel, weights all, area density", area));
        let mut paper = ReconstructParams::default();
        paper.weight_params.density = DensityMode::Paper;
        settings.push(("surfel, weights all, paper density", paper));
        settings.push((
            "surfel, weights sampling (area)",
            ReconstructParams {
                weights: WeightUse::Sampling,
                ..area_params()
            },
        ));
        settings.push((
            "imls, weights all",
            ReconstructParams {
                operator: OperatorKind::Imls,
                ..Default::default()
            },
        ));
        settings.push((
            "imls, weights geodesic",
            ReconstructParams {
                operator: OperatorKind::Imls,
                weights: WeightUse::Geodesic,
                ..Default::default()
            },
        ));
    }
    println!("distances in mm; accuracy = ours -> bun_zipper, completeness = bun_zipper -> ours; far = share farther than 1 mm\n");
    println!("| setting | triangles | time s | acc median | acc p95 | comp median | comp p95 | comp far % | chamfer | dup v | degen f | non-manifold e |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (label, p) in settings {
        let t = Instant::now();
        let (mesh, _) = reconstruct(&set, &p, &NoProgress).expect("reconstruct");
        let secs = t.elapsed().as_secs_f64();
        let view = MeshView::new(&mesh.vertices, &mesh.faces).with_origin(set.origin);
        let c = comparer.compare(&view).expect("compare");
        let r = check_mesh(&view).expect("check");
        let mm = |v: f64| v * 1e3;
        println!(
            "| {label} | {} | {secs:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.4} | {} | {} | {} |",
            mesh.faces.len(),
            mm(c.accuracy.median),
            mm(c.accuracy.p95),
            mm(c.completeness.median),
            mm(c.completeness.p95),
            100.0 * c.completeness.far_fraction,
            mm(c.chamfer),
            r.duplicated_vertices,
            r.degenerate_faces,
            r.non_manifold_edges
        );
    }
}
