//! The clean-up on the real bunny: `min_component 0.01` leaves one piece, and
//! `target_faces 50000` gives 50,000 triangles within 1 %, the boundaries and a
//! manifold mesh kept, at most 1.5 times the full mesh's Chamfer distance to
//! Stanford's reconstruction.

mod common;

use rangefuse::mesh::{clean_up_split, CleanupParams, CleanupReport};
use rangefuse::metrics::{check_mesh, CompareParams, Comparer, MeshView};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, ReconstructParams};
use rangefuse::{load, LoadOptions, NoProgress};

#[test]
fn bunny_clean_up_keeps_one_piece_and_simplifies_to_50000() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let params = ReconstructParams {
        cleanup: CleanupParams {
            min_component: Some(0.01),
            ..Default::default()
        },
        ..Default::default()
    };
    let (full, rep) = reconstruct(&set, &params, &NoProgress).unwrap();
    let (c, _) = rep.cleanup.components.unwrap();
    let view = MeshView::new(&full.vertices, &full.faces).with_origin(set.origin);
    let r_full = check_mesh(&view).unwrap();
    println!(
        "bunny, min_component 0.01: {} pieces before, {} dropped ({} triangles); {} triangles, {} components, {} boundary loops, {} boundary edges",
        c.before, c.removed, c.faces_removed, full.faces.len(), r_full.components, r_full.boundary_loops, r_full.boundary_edges
    );
    assert_eq!(r_full.components, 1);
    assert!(r_full.is_manifold());

    // The simplification the pipeline runs after the split, on the same mesh.
    let mut simple = full.clone();
    let mut report = CleanupReport::default();
    let target = CleanupParams {
        target_faces: Some(50_000),
        ..Default::default()
    };
    clean_up_split(&mut simple, &target, &[], &mut report);
    let s = report.simplify.unwrap();
    let view_s = MeshView::new(&simple.vertices, &simple.faces).with_origin(set.origin);
    let r = check_mesh(&view_s).unwrap();
    println!(
        "bunny, target_faces 50000: {} -> {} triangles in {:.3} s ({} locked, error {:.3e}, {} duplicates, {} split); {} components, {} boundary loops, {} boundary edges, {} non-manifold vertices, {} non-manifold edges",
        s.faces_before, s.faces_after, s.seconds, s.locked, s.error, s.duplicates, s.split.vertices,
        r.components, r.boundary_loops, r.boundary_edges, r.non_manifold_vertices, r.non_manifold_edges
    );
    let off = (simple.faces.len() as f64 - 50_000.0).abs() / 50_000.0;
    assert!(off <= 0.01, "{} triangles", simple.faces.len());
    assert_eq!((r.non_manifold_vertices, r.non_manifold_edges), (0, 0));
    assert_eq!(r.degenerate_faces, 0);
    assert_eq!(r.inconsistently_oriented_edges, 0);
    assert_eq!(r.boundary_loops, r_full.boundary_loops);
    assert_eq!(r.boundary_edges, r_full.boundary_edges);
    assert_eq!(r.components, 1);

    let reference = rangefuse::io::ply::read_ply(&common::zipper()).unwrap();
    // As `rangefuse compare` scores by default: random points on both surfaces.
    let comparer = Comparer::new(&reference, &CompareParams::default()).unwrap();
    let c_full = comparer.compare(&view).unwrap();
    let c_simple = comparer.compare(&view_s).unwrap();
    println!(
        "against bun_zipper.ply (mm): Chamfer full {:.4}, simplified {:.4} (ratio {:.3}); accuracy median {:.4} / {:.4}",
        c_full.chamfer * 1e3,
        c_simple.chamfer * 1e3,
        c_simple.chamfer / c_full.chamfer,
        c_full.accuracy.median * 1e3,
        c_simple.accuracy.median * 1e3
    );
    assert!(
        c_simple.chamfer <= 1.5 * c_full.chamfer,
        "Chamfer {} against {}",
        c_simple.chamfer,
        c_full.chamfer
    );
}
