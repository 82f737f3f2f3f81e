use super::*;
use crate::mls::{OperatorKind, SupportParams, SurfelParams};

#[test]
fn every_tile_whose_halo_holds_a_point_is_visited() {
    let setup = FieldSetup {
        origin: [-0.3, 0.1, 0.0],
        voxel: 0.01,
        support: SupportParams::for_spacing(0.01, 0.015, 0.2),
        operator: OperatorKind::Surfel,
        operators: crate::mls::OperatorParams {
            surfel: SurfelParams {
                far: 0.02,
                max_travel: 0.02 + 0.045,
                ..Default::default()
            },
            ..Default::default()
        },
    };
    let h = crate::pipeline::scale::tile_halo(
        setup.operator,
        setup.operators.surfel.max_travel,
        0.015,
        1,
        setup.voxel,
    );
    // Kernel 3 h, travel and the candidates' reach around the iterate (0.75 h), one
    // cell of margin.
    assert!(
        (h - (0.045 + 0.065 + 0.75 * 0.015 + 0.01)).abs() < 1e-12,
        "{h}"
    );
    let plan = TilePlan {
        setup,
        dilate: 1,
        wide: None,
        tile_bricks: 2,
        halo: h,
        tiles: Vec::new(),
        estimated_bytes: 0,
        min_quality: None,
        trim: None,
        extractor: Default::default(),
        extractors: Default::default(),
    };
    for i in 0..2000u64 {
        let p = [0, 1, 2].map(|a| (crate::random::Stream::new(3, &[a]).unit(i) - 0.5) as f32);
        let mut seen = Vec::new();
        plan.tiles_near(p, plan.halo, |k| seen.push(k));
        for z in -6..6 {
            for y in -6..6 {
                for x in -6..6 {
                    if plan.in_halo([x, y, z], p) {
                        assert!(seen.contains(&[x, y, z]), "{p:?} {x} {y} {z}");
                    }
                }
            }
        }
    }
}

/// The merge interleaves the tiles' triangles by cell (the in-core order), not tile
/// after tile, and a triangle keeps its winding and its vertices' welded ids.
#[test]
fn merged_triangles_follow_their_cells() {
    let tile = |keys: Vec<VertexKey>, faces: Vec<[u32; 3]>, cells: Vec<[i32; 3]>| TileMesh {
        mesh: TriMesh {
            vertices: keys
                .iter()
                .map(|&k| [k as f32, (k * k) as f32, 0.5])
                .collect(),
            normals: vec![[0.0, 0.0, 1.0]; keys.len()],
            quality: vec![1.0; keys.len()],
            faces,
            colors: Vec::new(),
        },
        keys,
        face_cells: cells,
        ..Default::default()
    };
    // Vertex keys 0..6 shared across the two tiles; cells 0 and 2 in tile 0, 1 and 3
    // in tile 1 (a seam between each).
    let a = tile(
        vec![0, 1, 2, 3],
        vec![[0, 1, 2], [1, 3, 2]],
        vec![[0, 0, 0], [2, -1, 5]],
    );
    let b = tile(
        vec![1, 2, 4, 5],
        vec![[0, 2, 1], [1, 2, 3]],
        vec![[1, 7, 0], [3, 0, 0]],
    );
    let (m, r) = merge_tiles(&[a, b], None, None);
    assert_eq!(r.seam_vertices, 2);
    // By the vertices' keys (their x; the manifold split copies some vertices here).
    let keys: Vec<[u32; 3]> = m
        .faces
        .iter()
        .map(|f| f.map(|v| m.vertices[v as usize][0] as u32))
        .collect();
    assert_eq!(keys, vec![[0, 1, 2], [1, 4, 2], [1, 3, 2], [2, 4, 5]]);
}
