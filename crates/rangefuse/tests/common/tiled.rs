//! Shared checks of the tiled-path tests (`tiles_bunny.rs`, `tiles_emc.rs`,
//! `tiles_adaptive.rs`): the tiled mesh compared with the in-core one whole (vertices
//! and triangles in order), and the streamed out-of-core file compared with the bytes
//! the in-core mesh writes.

#![allow(dead_code)]

use std::collections::HashMap;
use std::path::Path;

use rangefuse::io::ply::{write_mesh, Positions};
use rangefuse::mesh::TriMesh;
use rangefuse::pipeline::{
    reconstruct_out_of_core, OutOfCoreParams, OutOfCoreReport, ReconstructOptions, TileParams,
    WorkDir,
};
use rangefuse::{NoProgress, ScanSet};

/// Undirected edges used by one triangle only, as sorted vertex pairs.
pub fn boundary_edges(m: &TriMesh) -> Vec<[u32; 2]> {
    let mut uses: HashMap<[u32; 2], usize> = HashMap::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *uses.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut out: Vec<[u32; 2]> = uses.into_iter().filter(|e| e.1 == 1).map(|e| e.0).collect();
    out.sort_unstable();
    out
}

/// Asserts that the tiled mesh `b` is the in-core mesh `a`: positions, normals,
/// quality and colours bit for bit and in order, and the triangles, with their
/// windings, in the same order (docs/design.md section 7.1, the triangles' order).
pub fn assert_same_mesh(a: &TriMesh, b: &TriMesh) {
    assert_eq!(a.vertices, b.vertices, "positions bit-identical");
    assert_eq!(a.normals, b.normals);
    assert_eq!(a.quality, b.quality);
    assert_eq!(a.colors, b.colors);
    assert_eq!(a.faces.len(), b.faces.len());
    let first = a.faces.iter().zip(&b.faces).position(|(p, q)| p != q);
    assert!(
        first.is_none(),
        "triangle {first:?} differs: {:?} in core, {:?} tiled",
        first.map(|i| a.faces[i]),
        first.map(|i| b.faces[i])
    );
}

/// Asserts that the tiled mesh `b` of `set` writes the bytes of the in-core mesh `a`
/// (PLY, as `rangefuse reconstruct` writes it): [`assert_same_mesh`], then the two
/// files compared byte for byte.
pub fn assert_same_file(set: &ScanSet, a: &TriMesh, b: &TriMesh) {
    assert_same_mesh(a, b);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tiled.ply");
    let world: Vec<[f64; 3]> = b.vertices.iter().map(|v| set.to_world(*v)).collect();
    let positions = if set.origin == [0.0; 3] {
        Positions::F32(&b.vertices)
    } else {
        Positions::F64(&world)
    };
    let colors = (!b.colors.is_empty()).then_some(&b.colors[..]);
    write_mesh(
        &out,
        positions,
        Some(&b.normals),
        Some(&b.quality),
        colors,
        &b.faces,
    )
    .unwrap();
    assert_streamed_is(set, a, &out);
}

/// Asserts that the file `out` written by the streamed merge holds the bytes that the
/// mesh `b` of `set` writes (world positions, as f64 when the set has an origin;
/// written beside it as `expected.ply`): with `b` the in-core mesh, the bytes of the
/// in-core file.
pub fn assert_streamed_is(set: &ScanSet, b: &TriMesh, out: &Path) {
    let expected = out.with_file_name("expected.ply");
    let world: Vec<[f64; 3]> = b.vertices.iter().map(|v| set.to_world(*v)).collect();
    let positions = if set.origin == [0.0; 3] {
        Positions::F32(&b.vertices)
    } else {
        Positions::F64(&world)
    };
    write_mesh(
        &expected,
        positions,
        Some(&b.normals),
        Some(&b.quality),
        (!b.colors.is_empty()).then_some(&b.colors[..]),
        &b.faces,
    )
    .unwrap();
    assert!(
        std::fs::read(out).unwrap() == std::fs::read(&expected).unwrap(),
        "the streamed merge's file differs from the expected bytes"
    );
}

/// The out-of-core run of the demo bunny with `options` (a 64 MB limit, tiles of
/// `tile_bricks` bricks) writes the bytes of the mesh `b` (the in-core one) and as many
/// vertices and faces; its report.
pub fn out_of_core_writes_the_bytes_of(
    set: &ScanSet,
    options: ReconstructOptions,
    b: &TriMesh,
    tile_bricks: i32,
) -> OutOfCoreReport {
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(&dir.path().join("work"));
    let out = dir.path().join("bunny.ply");
    // The mesh `b` was made with the library's parameters (a fixed h of
    // 1.5 spacings); the options' default is `smoothing auto`, so the same h is given.
    let mut options = options;
    if options.get("smoothing").is_none() {
        options.set("smoothing", "1.5").unwrap();
    }
    let ooc = OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: 64_000_000,
            tile_bricks: Some(tile_bricks),
        },
        ..Default::default()
    };
    let rc = reconstruct_out_of_core(
        &[crate::common::demo_conf()],
        &ooc,
        &work,
        &out,
        Default::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(
        (rc.merge.mesh_vertices, rc.merge.mesh_faces),
        (b.num_vertices(), b.num_faces())
    );
    assert_streamed_is(set, b, &out);
    rc
}
