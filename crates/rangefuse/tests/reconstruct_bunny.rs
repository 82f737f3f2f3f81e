//! The real bunny end to end: one clean mesh, and (with the shared data) its distance to
//! Stanford's own reconstruction.

mod common;

use rangefuse::metrics::{check_mesh, CompareParams, Comparer, MeshView};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, ReconstructParams};
use rangefuse::{load, LoadOptions, NoProgress};

#[test]
fn bunny_mesh_is_clean_and_close_to_the_reference() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let (mesh, rep) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    let view = MeshView::new(&mesh.vertices, &mesh.faces).with_origin(set.origin);
    let r = check_mesh(&view).unwrap();
    println!(
        "bunny: {} vertices, {} triangles, voxel {:.6}; duplicated vertices {}, degenerate faces {}, non-manifold edges {}, boundary edges {}, components {}",
        mesh.vertices.len(),
        mesh.faces.len(),
        rep.voxel,
        r.duplicated_vertices,
        r.degenerate_faces,
        r.non_manifold_edges,
        r.boundary_edges,
        r.components
    );
    assert_eq!(r.duplicated_vertices, 0);
    assert_eq!(r.degenerate_faces, 0);
    assert_eq!(r.non_manifold_edges, 0);
    assert_eq!(r.inconsistently_oriented_edges, 0);
    assert!(mesh.faces.len() > 400_000, "{}", mesh.faces.len());
    assert!(mesh.vertices.iter().flatten().all(|v| v.is_finite()));
    let Some(zipper) = common::shared_data("stanford-bunny-zipper-reconstruction/bun_zipper.ply")
    else {
        return;
    };
    let reference = rangefuse::io::ply::read_ply(&zipper).unwrap();
    let c = Comparer::new(
        &reference,
        &CompareParams {
            far: Some(1e-3),
            // As the figures in bench/results were measured: from the vertices too.
            vertices: true,
            ..Default::default()
        },
    )
    .unwrap()
    .compare(&view)
    .unwrap();
    println!(
        "against bun_zipper.ply (mm): accuracy median {:.4} p95 {:.4}; completeness median {:.4} p95 {:.4}, {:.2} % farther than 1 mm; Chamfer {:.4}",
        c.accuracy.median * 1e3,
        c.accuracy.p95 * 1e3,
        c.completeness.median * 1e3,
        c.completeness.p95 * 1e3,
        100.0 * c.completeness.far_fraction,
        c.chamfer * 1e3
    );
    // The goals (screened Poisson depth 8 on the same samples: Chamfer 0.063 mm).
    assert!(c.chamfer <= 0.055e-3, "Chamfer {}", c.chamfer);
    assert!(c.accuracy.median <= 0.035e-3 && c.accuracy.p95 <= 0.145e-3);
    assert!(c.completeness.p95 <= 0.14e-3);
    assert!(c.completeness.far_fraction <= 0.01);
}
