//! The real bunny end to end: one clean mesh, and (with the shared data) its distance to
//! Stanford's own reconstruction.

mod common;

use rangefuse::extract::Extractor;
use rangefuse::metrics::{check_mesh, CompareParams, Comparer, MeshView};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, ReconstructParams, VoxelSize};
use rangefuse::{load, LoadOptions, NoProgress};

#[test]
fn bunny_mesh_is_clean_and_close_to_the_reference() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let (mesh, rep) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    let view = MeshView::new(&mesh.vertices, &mesh.faces).with_origin(set.origin);
    let r = check_mesh(&view).unwrap();
    println!(
        "bunny: {} vertices, {} triangles, voxel {:.6}; duplicated vertices {}, degenerate faces {}, non-manifold edges {}, non-manifold vertices {}, split {:?}, boundary edges {}, boundary loops {}, components {}",
        mesh.vertices.len(),
        mesh.faces.len(),
        rep.voxel,
        r.duplicated_vertices,
        r.degenerate_faces,
        r.non_manifold_edges,
        r.non_manifold_vertices,
        rep.split,
        r.boundary_edges,
        r.boundary_loops,
        r.components
    );
    // The only positions that appear twice are the copies of the split vertices.
    assert_eq!(r.duplicated_vertices, rep.split.copies);
    assert_eq!(r.degenerate_faces, 0);
    assert_eq!(r.non_manifold_edges, 0);
    assert_eq!(r.non_manifold_vertices, 0);
    assert_eq!(r.inconsistently_oriented_edges, 0);
    assert!(mesh.faces.len() > 400_000, "{}", mesh.faces.len());
    assert!(mesh.vertices.iter().flatten().all(|v| v.is_finite()));
    let zipper = common::zipper();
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
    // Within 10 % of the figures measured here (2026-12-18: Chamfer 0.0406, accuracy
    // median 0.0299 and p95 0.1174, completeness p95 0.1084 mm; screened Poisson depth 8
    // on the same samples: Chamfer 0.063 mm).
    assert!(c.chamfer <= 1.1 * 0.0406e-3, "Chamfer {}", c.chamfer);
    assert!(
        c.accuracy.median <= 1.1 * 0.0299e-3,
        "{}",
        c.accuracy.median
    );
    assert!(c.accuracy.p95 <= 1.1 * 0.1174e-3, "{}", c.accuracy.p95);
    assert!(
        c.completeness.p95 <= 1.1 * 0.1084e-3,
        "{}",
        c.completeness.p95
    );
    assert!(c.completeness.far_fraction <= 0.01);
}

/// Issue 21: a voxel several spacings coarse (50 and 100 cells along the longest side,
/// 6.4 and 3.2 spacings) still gives one surface, with holes only where no scan saw it:
/// the support follows the voxel (docs/design.md section 8). Measured: one component and
/// 6 boundary loops at both (with h fixed at 1.5 spacings: 161 components at 50 cells,
/// 2,000 loops at 100); Chamfer 0.042 mm at 100 cells, 0.17 mm at 50 (the default
/// resolution's 0.040 mm).
#[test]
fn bunny_at_coarse_resolutions_is_one_surface() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let reference = rangefuse::io::ply::read_ply(&common::zipper()).unwrap();
    for (cells, max_chamfer) in [(100, 0.05e-3), (50, 0.2e-3)] {
        let params = ReconstructParams {
            voxel: VoxelSize::Resolution(cells),
            ..Default::default()
        };
        let (mesh, rep) = reconstruct(&set, &params, &NoProgress).unwrap();
        let view = MeshView::new(&mesh.vertices, &mesh.faces).with_origin(set.origin);
        let r = check_mesh(&view).unwrap();
        println!(
            "{cells} cells: voxel {:.6}, {} triangles, {} components, {} boundary loops, {} non-manifold edges, {} non-manifold vertices",
            rep.voxel,
            mesh.faces.len(),
            r.components,
            r.boundary_loops,
            r.non_manifold_edges,
            r.non_manifold_vertices
        );
        assert_eq!(r.components, 1, "{cells} cells");
        assert!(
            r.boundary_loops <= 10,
            "{cells} cells: {}",
            r.boundary_loops
        );
        assert!(r.is_manifold(), "{cells} cells: {r:?}");
        assert_eq!(r.inconsistently_oriented_edges, 0);
        assert!(mesh.faces.len() > 10_000, "{}", mesh.faces.len());
        let c = Comparer::new(&reference, &CompareParams::default())
            .unwrap()
            .compare(&view)
            .unwrap();
        println!(
            "{cells} cells against bun_zipper.ply (mm): Chamfer {:.4}, accuracy median {:.4}",
            c.chamfer * 1e3,
            c.accuracy.median * 1e3
        );
        assert!(
            c.chamfer <= max_chamfer,
            "{cells} cells: Chamfer {}",
            c.chamfer
        );
    }
}

/// Coarse lattices leave the defined region pinched at many lattice edges (149
/// non-manifold vertices at 100 cells before the split), and Extended Marching Cubes
/// adds its feature vertices and flips: every mesh is manifold all the same.
#[test]
fn coarse_and_extended_bunnies_are_manifold() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    for (resolution, extractor) in [
        (100, Extractor::MarchingCubes),
        (50, Extractor::MarchingCubes),
        (100, Extractor::Extended),
    ] {
        let params = ReconstructParams {
            voxel: VoxelSize::Resolution(resolution),
            extractor,
            ..Default::default()
        };
        let (mesh, rep) = reconstruct(&set, &params, &NoProgress).unwrap();
        let r = check_mesh(&MeshView::new(&mesh.vertices, &mesh.faces)).unwrap();
        println!(
            "{resolution} cells, {extractor:?}: {} vertices, {} triangles, split {:?}, {} boundary loops, {} components",
            mesh.vertices.len(),
            mesh.faces.len(),
            rep.split,
            r.boundary_loops,
            r.components
        );
        assert!(r.is_manifold(), "{resolution} {extractor:?}: {r:?}");
        assert_eq!(r.duplicated_vertices, rep.split.copies);
        assert_eq!(r.degenerate_faces, 0);
    }
}
