use super::*;
use crate::io::MeshData;
use crate::metrics::surface::MeshView;
use crate::metrics::MeshReport;

fn tri_mesh(d: &MeshData) -> TriMesh {
    TriMesh {
        vertices: d.vertices.iter().map(|p| p.map(|c| c as f32)).collect(),
        faces: d.faces.clone(),
        normals: d
            .vertices
            .iter()
            .map(|p| {
                let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                p.map(|c| (c / l) as f32)
            })
            .collect(),
        quality: (0..d.vertices.len()).map(|i| i as f32).collect(),
        colors: Vec::new(),
    }
}

fn report(m: &TriMesh) -> MeshReport {
    let v: Vec<[f64; 3]> = m.vertices.iter().map(|p| p.map(f64::from)).collect();
    MeshReport::new(&MeshView::new(&v, &m.faces)).unwrap()
}

/// The boundary edges as sorted pairs of positions (bits), whatever the numbering.
fn boundary(m: &TriMesh) -> Vec<[[u32; 3]; 2]> {
    let mut e: Vec<([u32; 2], [[u32; 3]; 2])> = Vec::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let (pa, pb) = (
                m.vertices[a as usize].map(f32::to_bits),
                m.vertices[b as usize].map(f32::to_bits),
            );
            e.push((
                [a.min(b), a.max(b)],
                if pa < pb { [pa, pb] } else { [pb, pa] },
            ));
        }
    }
    e.sort();
    let mut out = Vec::new();
    let mut i = 0;
    while i < e.len() {
        let mut j = i + 1;
        while j < e.len() && e[j].0 == e[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(e[i].1);
        }
        i = j;
    }
    out.sort();
    out
}

/// A bumpy sphere with two caps cut away: two boundary loops.
fn open_sphere() -> TriMesh {
    let mut m = tri_mesh(&crate::shapes::bumpy_sphere(120, 160));
    let v = m.vertices.clone();
    m.faces
        .retain(|f| f.iter().all(|&i| v[i as usize][2].abs() < 0.8));
    remove_unused_vertices(&mut m);
    m
}

#[test]
fn the_count_is_met_within_one_percent_boundaries_stay_manifold() {
    let m0 = open_sphere();
    let r0 = report(&m0);
    assert_eq!((r0.boundary_loops, r0.non_manifold_vertices), (2, 0));
    for target in [20_000, 5_000, 1_000] {
        let mut m = m0.clone();
        let (s, kept) = simplify(&mut m, target, &[]);
        let r = report(&m);
        let off = (m.faces.len() as f64 - target as f64).abs() / target as f64;
        assert!(off <= 0.01, "{target}: {} triangles", m.faces.len());
        assert_eq!(
            (s.faces_before, s.faces_after),
            (m0.faces.len(), m.faces.len())
        );
        assert_eq!(boundary(&m), boundary(&m0), "{target}");
        assert_eq!(r.boundary_loops, 2);
        assert_eq!((r.non_manifold_vertices, r.non_manifold_edges), (0, 0));
        assert_eq!(r.degenerate_faces, 0);
        assert_eq!(r.inconsistently_oriented_edges, 0);
        assert_eq!(r.components, 1);
        // The kept vertices are vertices of the input, with their attributes.
        let old: Vec<usize> = (0..kept.len()).filter(|&i| kept[i]).collect();
        assert_eq!(old.len(), m.vertices.len());
        for (new, &o) in old.iter().enumerate() {
            assert_eq!(m.vertices[new], m0.vertices[o]);
            assert_eq!(m.quality[new], m0.quality[o]);
            assert_eq!(m.normals[new], m0.normals[o]);
        }
        assert!(s.error > 0.0 && s.error < 0.05, "{}", s.error);
    }
}

#[test]
fn sharp_edges_stay_sharp_and_locked_vertices_stay() {
    // A box: every triangle of the result must still lie on a side (a collapse across
    // an edge of the box would cut the corner inside).
    let d = crate::shapes::cuboid([1.0, 0.5, 0.25], 24);
    let m0 = tri_mesh(&d);
    let mut m = m0.clone();
    let lock: Vec<bool> = (0..m0.vertices.len()).map(|i| i % 97 == 0).collect();
    let (s, kept) = simplify(&mut m, 200, &lock);
    assert!(
        m.faces.len() <= 200 && m.faces.len() > 12,
        "{}",
        m.faces.len()
    );
    assert!(s.locked >= lock.iter().filter(|l| **l).count());
    for (i, l) in lock.iter().enumerate() {
        assert!(!l || kept[i], "locked vertex {i} went");
    }
    let half = [1.0f64, 0.5, 0.25];
    for f in &m.faces {
        let c = [0, 1, 2].map(|a| {
            f.iter()
                .map(|&i| m.vertices[i as usize][a] as f64)
                .sum::<f64>()
                / 3.0
        });
        let on = (0..3).map(|a| c[a].abs() / half[a]).fold(0.0, f64::max);
        assert!(
            (on - 1.0).abs() < 1e-5,
            "a triangle cuts across the box: {c:?}"
        );
    }
    let r = report(&m);
    assert!(r.is_closed() && r.is_manifold(), "{r:?}");
    // Collapses within the sides cost nothing; the locked vertices force a few small
    // ones (measured 3e-4 of a box of side 2).
    assert!(s.error < 1e-3, "{}", s.error);
}

#[test]
fn a_mesh_at_or_below_the_target_is_left_as_it_is() {
    let m0 = open_sphere();
    let mut m = m0.clone();
    let (s, kept) = simplify(&mut m, m0.faces.len(), &[]);
    assert_eq!(m, m0);
    assert!(kept.iter().all(|k| *k));
    assert_eq!(
        (s.faces_before, s.faces_after, s.error),
        (m0.faces.len(), m0.faces.len(), 0.0)
    );
}

#[test]
fn fins_go_whole_and_of_duplicates_one_stays() {
    let mut m = TriMesh {
        vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
        // A fin (0 1 2 both ways, the second as a rotation of the reverse), a
        // triangle twice in the same winding, and one alone.
        faces: vec![
            [0, 1, 2],
            [1, 3, 2],
            [2, 1, 0],
            [3, 2, 1],
            [0, 3, 1],
            [1, 0, 2],
        ],
        ..Default::default()
    };
    // 0 1 2: windings +, -, - (1 0 2 is odd): one odd stays (the first, [2, 1, 0]);
    // 1 3 2: +, + : one stays.
    assert_eq!(drop_duplicate_triangles(&mut m), 3);
    assert_eq!(m.faces, vec![[1, 3, 2], [2, 1, 0], [0, 3, 1]]);
    let mut fin = TriMesh {
        vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        faces: vec![[0, 1, 2], [0, 2, 1]],
        ..Default::default()
    };
    assert_eq!(drop_duplicate_triangles(&mut fin), 2);
    assert!(fin.faces.is_empty());
}
