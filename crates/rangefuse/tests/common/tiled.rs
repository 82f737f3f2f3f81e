//! Shared checks of the tiled-path tests (`tiles_bunny.rs`, `tiles_emc.rs`,
//! `tiles_adaptive.rs`): meshes compared as triangle sets, and the streamed
//! out-of-core file compared with the bytes of the in-memory tiled mesh.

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

/// Faces rotated to start at their least index (keeps the winding), sorted.
pub fn sorted_faces(m: &TriMesh) -> Vec<[u32; 3]> {
    let mut f: Vec<[u32; 3]> = m
        .faces
        .iter()
        .map(|t| {
            let k = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    f.sort_unstable();
    f
}

/// Asserts that the file `out` written by the streamed merge holds the bytes of the
/// in-memory tiled mesh `b` of `set` (world positions, as f64 when the set has an
/// origin), written beside it as `expected.ply`.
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
        None,
        &b.faces,
    )
    .unwrap();
    assert!(
        std::fs::read(out).unwrap() == std::fs::read(&expected).unwrap(),
        "streamed merge differs from the in-memory tiles"
    );
}

/// The out-of-core run of the demo bunny with `options` (a 64 MB limit, tiles of
/// `tile_bricks` bricks) writes the bytes of the in-memory tiled mesh `b` and as many
/// vertices and faces; its report.
pub fn out_of_core_is_the_tiled_mesh(
    set: &ScanSet,
    options: ReconstructOptions,
    b: &TriMesh,
    tile_bricks: i32,
) -> OutOfCoreReport {
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(&dir.path().join("work"));
    let out = dir.path().join("bunny.ply");
    // The in-memory tiles `b` were made with the library's parameters (a fixed h of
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
