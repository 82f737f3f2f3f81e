use std::path::{Path, PathBuf};

use super::merge_streamed;
use crate::extract::VertexKey;
use crate::io::ply::{write_mesh, Positions};
use crate::io::{save_mesh, MeshFormat, MeshOutput};
use crate::mesh::TriMesh;
use crate::metrics::surface::MeshView;
use crate::metrics::MeshReport;
use crate::pipeline::out_of_core::tile_file::encode_tile;
use crate::pipeline::tiles::{merge_tiles, MergeReport, TileMesh};
use crate::random::Stream;

/// Id, position, normal, quality, colour.
type PoolVertex = (VertexKey, [f32; 3], [f32; 3], f32, Option<[u8; 3]>);

/// The feature mark of a pool vertex at `p` (a function of its position, so that the
/// copies the split makes share it).
fn mark_at(p: [f32; 3]) -> bool {
    p[0] < 0.3
}

/// Tiles over a shared id range, so that some vertices are in several tiles
/// (seams); some vertices have no normal and some a low quality; with `colored`,
/// colours, some vertices without.
fn tiles(seed: u64, count: usize, colored: bool, marked: bool) -> Vec<TileMesh> {
    let s = Stream::new(seed, &[]);
    let mut draw = 0u64;
    let mut u = || {
        draw += 1;
        s.unit(draw)
    };
    // Every tile draws its ids from a pool, and a seam vertex has the same
    // position, normal and quality in every tile that has it.
    let pool: Vec<PoolVertex> = (0..400)
        .map(|i| {
            let p = [u() as f32, u() as f32, u() as f32];
            let n = if u() < 0.1 {
                [0.0; 3]
            } else {
                [0.0, (u() - 0.5) as f32, 1.0]
            };
            let q = u() as f32;
            let c = (u() > 0.15).then(|| [(u() * 255.0) as u8, i as u8, 3]);
            ((i as u128) * 7 + (1 << 90), p, n, q, c)
        })
        .collect();
    (0..count)
        .map(|t| {
            let mut ids: Vec<usize> = (0..pool.len())
                .filter(|&i| (i * 31 + t * 17) % 5 < 2 || (i / 80) == t % 5)
                .collect();
            ids.sort_unstable_by_key(|&i| pool[i].0);
            ids.dedup();
            let nv = ids.len() as u32;
            let mut faces = Vec::new();
            let mut face_cells = Vec::new();
            for k in 0..(nv as usize) {
                let a = k as u32;
                faces.push([a, (a + 1) % nv, (a + 7) % nv]);
                // Each tile's own cells, ascending, two or three faces each: the merges
                // interleave the tiles' faces.
                face_cells.push([(k / (2 + t % 2)) as i32 - 3, t as i32, -1]);
            }
            let v = |f: fn(&PoolVertex) -> [f32; 3]| ids.iter().map(|&i| f(&pool[i])).collect();
            TileMesh {
                keys: ids.iter().map(|&i| pool[i].0).collect(),
                mesh: TriMesh {
                    vertices: v(|e| e.1),
                    normals: v(|e| e.2),
                    quality: ids.iter().map(|&i| pool[i].3).collect(),
                    colors: Vec::new(),
                    faces,
                },
                colors: if colored {
                    ids.iter().map(|&i| pool[i].4).collect()
                } else {
                    Vec::new()
                },
                face_cells,
                marked: if marked {
                    ids.iter().map(|&i| mark_at(pool[i].1)).collect()
                } else {
                    Vec::new()
                },
                corners: 0,
                undefined_corners: 0,
                cells: 0,
            }
        })
        .collect()
}

/// The in-memory merge written as `rangefuse reconstruct` writes a mesh (with the
/// vertex property `feature` when the tiles have marks).
fn in_memory(
    parts: &[TileMesh],
    origin: [f64; 3],
    (q, trim): (Option<f32>, Option<f64>),
    path: &Path,
) -> MergeReport {
    let (mesh, report) = merge_tiles(parts, q, trim);
    let world: Vec<[f64; 3]> = mesh
        .vertices
        .iter()
        .map(|v| [0, 1, 2].map(|a| f64::from(v[a]) + origin[a]))
        .collect();
    let positions = if origin == [0.0; 3] {
        Positions::F32(&mesh.vertices)
    } else {
        Positions::F64(&world)
    };
    let colors = (!mesh.colors.is_empty()).then_some(&mesh.colors[..]);
    if parts.iter().any(|t| !t.marked.is_empty()) {
        let marks: Vec<f32> = mesh
            .vertices
            .iter()
            .map(|&p| if mark_at(p) { 1.0 } else { 0.0 })
            .collect();
        let mut out = MeshOutput::new(positions, &mesh.faces);
        out.normals = Some(&mesh.normals);
        out.scalars = vec![("quality", &mesh.quality), ("feature", &marks)];
        out.colors = colors;
        save_mesh(path, &out, MeshFormat::default()).unwrap();
        return report;
    }
    write_mesh(
        path,
        positions,
        Some(&mesh.normals),
        Some(&mesh.quality),
        colors,
        &mesh.faces,
    )
    .unwrap();
    report
}

#[test]
fn streamed_merge_writes_the_bytes_of_the_in_memory_merge() {
    let dir = tempfile::tempdir().unwrap();
    for (seed, count, origin, (q, trim), colored) in [
        (1, 5, [0.0; 3], (None, None), false),
        (2, 7, [1e6, -3.0, 0.5], (Some(0.3), None), true),
        (3, 1, [0.0; 3], (Some(0.5), None), true),
        (4, 3, [2.0, 0.0, 0.0], (Some(2.0), None), false),
        (6, 4, [0.0; 3], (None, None), true),
        // The percentile trim, at the ends of its range and between.
        (7, 5, [0.0; 3], (None, Some(10.0)), true),
        (8, 3, [1.0, 0.0, 0.0], (None, Some(0.0)), false),
        (9, 4, [0.0; 3], (None, Some(99.9)), true),
        (10, 6, [0.0; 3], (None, Some(37.5)), false),
    ] {
        // Feature marks on every other seed.
        let marked = seed % 2 == 0;
        let mut parts = tiles(seed, count, colored, marked);
        // An empty tile, as a plan has where the halo holds no surface.
        parts.insert(count / 2, TileMesh::default());
        let paths: Vec<PathBuf> = parts
            .iter()
            .enumerate()
            .map(|(t, m)| {
                let p = dir.path().join(format!("{seed}-{t}.mesh"));
                std::fs::write(&p, encode_tile(m, 0)).unwrap();
                p
            })
            .collect();
        let (a, b) = (dir.path().join("a.ply"), dir.path().join("b.ply"));
        let ra = in_memory(&parts, origin, (q, trim), &a);
        let scratch = dir.path().join("scratch");
        let rb = merge_streamed(&paths, &scratch, origin, q, trim, colored, marked, &b).unwrap();
        assert_eq!(rb.trim, ra.trim, "seed {seed}");
        assert_eq!(ra.trim.is_some(), trim.is_some());
        if let Some(t) = ra.trim.filter(|t| t.percent > 1.0) {
            assert!(t.faces_removed > 0 && t.vertices_removed > 0, "{t:?}");
        }
        assert!(!scratch.exists());
        assert_eq!(
            (rb.vertices, rb.seam_vertices, rb.mismatched),
            (ra.vertices, ra.seam_vertices, ra.mismatched)
        );
        if count > 1 {
            assert!(ra.seam_vertices > 10, "{ra:?}");
        }
        assert_eq!(
            (rb.mesh_vertices, rb.mesh_faces, rb.split, rb.uncoloured),
            (ra.mesh_vertices, ra.mesh_faces, ra.split, ra.uncoloured)
        );
        if colored && ra.mesh_faces > 0 {
            assert!(ra.uncoloured > 0, "{ra:?}");
        }
        // The random triangles pinch everywhere: many vertices split, some on seams.
        if ra.mesh_faces > 0 {
            assert!(ra.split.copies > 0, "{ra:?}");
        }
        if q == Some(0.3) {
            assert!(
                ra.mesh_vertices - ra.split.copies < ra.vertices && ra.mesh_faces > 0,
                "{ra:?}"
            );
        }
        if q == Some(2.0) {
            assert_eq!(rb.mesh_faces, 0);
        }
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "seed {seed}"
        );
        let read = crate::io::ply::read_ply(&b).unwrap();
        let t = MeshReport::new(&MeshView::new(&read.points, &read.faces)).unwrap();
        assert!(t.is_manifold(), "seed {seed}: {t:?}");
    }
}

#[test]
fn damaged_tiles_are_errors_and_leave_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let parts = tiles(5, 2, true, false);
    let p = dir.path().join("t.mesh");
    let mut b = encode_tile(&parts[0], 0);
    let out = dir.path().join("out.ply");
    let scratch = dir.path().join("scratch");
    b.pop();
    std::fs::write(&p, &b).unwrap();
    let e = merge_streamed(
        std::slice::from_ref(&p),
        &scratch,
        [0.0; 3],
        None,
        None,
        true,
        false,
        &out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
    // Ids out of order.
    let mut m = parts[0].clone();
    m.keys.swap(0, 1);
    std::fs::write(&p, encode_tile(&m, 0)).unwrap();
    let e = merge_streamed(
        std::slice::from_ref(&p),
        &scratch,
        [0.0; 3],
        None,
        None,
        true,
        false,
        &out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("not sorted"), "{e}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
