//! Extended Marching Cubes through the tiled path on the real bunny: the tiles (each
//! running the extractor over its own cells and a halo of `extract::emc::PART_HALO`
//! cells, keeping its own cells' triangles) weld into the in-core mesh, feature
//! vertices, edge flips and all: the same vertices bit for bit and in order (positions,
//! normals, quality), the same triangles in the same order, so the bytes of the
//! in-core file, in memory and from the streamed out-of-core merge.

mod common;
#[path = "common/tiled.rs"]
mod tiled;

use rangefuse::metrics::{check_mesh, MeshView};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{
    reconstruct, reconstruct_tiled, ReconstructOptions, TileParams, VoxelSize,
};
use rangefuse::{load, LoadOptions, NoProgress, ScanSet};
use tiled::{assert_same_file, out_of_core_writes_the_bytes_of};

/// The tile edge of these tests, in bricks: small, so that many seams cross the
/// bunny.
const TILE_BRICKS: i32 = 4;

fn bunny() -> ScanSet {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    set
}

/// The bunny with `options` (Extended Marching Cubes and an operator) at a voxel of
/// `spacings`: in core, tiled in memory and, when `out_of_core`, out of core; asserts
/// that all three are one mesh and returns the figures printed.
fn tiled_emc_is_in_core_emc(
    set: &ScanSet,
    options: &[(&str, &str)],
    spacings: f64,
    out_of_core: bool,
) {
    let mut opts = ReconstructOptions::new();
    for (k, v) in options {
        opts.set(k, v).unwrap();
    }
    let mut params = opts.build().unwrap().params;
    params.voxel = VoxelSize::Spacings(spacings);
    let (a, ra) = reconstruct(set, &params, &NoProgress).unwrap();
    let tiles = TileParams {
        memory_limit: 64_000_000,
        tile_bricks: Some(TILE_BRICKS),
    };
    let (b, rb) = reconstruct_tiled(set, &params, &tiles, &NoProgress).unwrap();
    let first_feature = a.num_vertices() - ra.split.copies - ra.features;
    let mismatched_vertices = (0..a.num_vertices().min(b.num_vertices()))
        .filter(|&i| {
            a.vertices[i].map(f32::to_bits) != b.vertices[i].map(f32::to_bits)
                || a.normals[i].map(f32::to_bits) != b.normals[i].map(f32::to_bits)
                || a.quality[i].to_bits() != b.quality[i].to_bits()
        })
        .count();
    let out_of_order = a.faces.iter().zip(&b.faces).filter(|(p, q)| p != q).count();
    println!(
        "{options:?} at {spacings} spacings: in core {} vertices ({} feature vertices, {} corners, {} flips), {} faces; tiled {} tiles ({} with faces) of {} bricks, halo {:.5}, {} seam vertices ({} feature vertices, {} of them on seams), {} mismatched; {} vertices differ, {} faces differ in place",
        a.num_vertices(),
        ra.features,
        ra.feature_corners,
        ra.flips,
        a.num_faces(),
        rb.tiles,
        rb.tiles_with_faces,
        rb.tile_bricks,
        rb.halo,
        rb.merge.seam_vertices,
        rb.merge.features,
        rb.merge.seam_features,
        rb.merge.mismatched,
        mismatched_vertices,
        out_of_order
    );
    assert!(a.num_faces() > 50_000, "{}", a.num_faces());
    assert!(ra.features > 100, "{} feature vertices", ra.features);
    assert!(ra.flips > 10, "{} flips", ra.flips);
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert!(rb.merge.seam_vertices > 1000);
    assert!(rb.merge.seam_features > 0, "no feature vertex on a seam");
    assert_eq!(rb.merge.features, ra.features);
    assert_eq!(rb.merge.mismatched, 0);
    assert_eq!(mismatched_vertices, 0);
    assert_eq!(out_of_order, 0);
    assert_eq!(a.num_vertices(), b.num_vertices());
    assert_same_file(set, &a, &b);
    assert_eq!(ra.split, rb.merge.split);
    assert!(first_feature < a.num_vertices());
    for m in [&a, &b] {
        let t = check_mesh(&MeshView::new(&m.vertices, &m.faces)).unwrap();
        assert!(t.is_manifold(), "{t:?}");
    }
    if out_of_core {
        let mut opts = opts.clone();
        opts.set("voxel", &ra.voxel.to_string()).unwrap();
        let rc = out_of_core_writes_the_bytes_of(set, opts, &a, TILE_BRICKS);
        assert_eq!(rc.plan.stored.plan.tiles.len(), rb.tiles);
        assert_eq!(rc.merge.seam_vertices, rb.merge.seam_vertices);
        assert_eq!(rc.merge.features, rb.merge.features);
        assert_eq!(rc.merge.seam_features, rb.merge.seam_features);
        assert_eq!(rc.merge.mismatched, 0);
    }
}

/// Extended Marching Cubes with the default operator (surfel), in memory and out of
/// core.
#[test]
fn tiled_emc_bunny_is_the_in_core_emc_bunny() {
    let set = bunny();
    tiled_emc_is_in_core_emc(&set, &[("extractor", "emc")], 2.0, true);
}

/// Extended Marching Cubes with the robust operator, whose gradient gives the
/// crossings' normals (the pairing the sharp campaigns use), in memory (the plan file
/// carries the extractor as the test above shows, the operator as
/// `tests/tiles_bunny.rs` does).
#[test]
fn tiled_emc_bunny_with_rimls_is_the_in_core_emc_bunny() {
    let set = bunny();
    tiled_emc_is_in_core_emc(
        &set,
        &[("extractor", "emc"), ("operator", "rimls")],
        2.0,
        false,
    );
}
