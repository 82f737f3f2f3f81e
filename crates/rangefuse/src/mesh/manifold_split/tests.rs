use super::*;
use crate::metrics::surface::MeshView;
use crate::metrics::MeshReport;

fn mesh(v: &[[f32; 3]], f: &[[u32; 3]]) -> TriMesh {
    TriMesh {
        vertices: v.to_vec(),
        faces: f.to_vec(),
        normals: v.iter().map(|_| [0.0, 0.0, 1.0]).collect(),
        quality: (0..v.len()).map(|i| i as f32).collect(),
        colors: Vec::new(),
    }
}

fn report(m: &TriMesh) -> MeshReport {
    let v: Vec<[f64; 3]> = m.vertices.iter().map(|p| p.map(f64::from)).collect();
    MeshReport::new(&MeshView::new(&v, &m.faces)).unwrap()
}

/// Faces with their vertices' positions, rotated to start at the least position and
/// sorted: the geometry of the mesh whatever its numbering.
fn soup(m: &TriMesh) -> Vec<[[u32; 3]; 3]> {
    let mut s: Vec<[[u32; 3]; 3]> = m
        .faces
        .iter()
        .map(|t| {
            let p = t.map(|i| m.vertices[i as usize].map(f32::to_bits));
            let k = (0..3).min_by_key(|&k| p[k]).unwrap();
            [p[k], p[(k + 1) % 3], p[(k + 2) % 3]]
        })
        .collect();
    s.sort_unstable();
    s
}

#[test]
fn a_bow_tie_splits_at_its_tip() {
    // Two triangles sharing only vertex 0.
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
        [-1.0, -1.0, 0.0],
    ];
    let mut m = mesh(&v, &[[0, 1, 2], [0, 3, 4]]);
    assert_eq!(report(&m).non_manifold_vertices, 1);
    let before = soup(&m);
    let s = split_non_manifold(&mut m);
    assert_eq!(
        s,
        ManifoldSplit {
            vertices: 1,
            copies: 1
        }
    );
    // The fan whose least corner is least keeps vertex 0: (0, 1, 2) before (0, 3, 4).
    assert_eq!(m.faces, vec![[0, 1, 2], [5, 3, 4]]);
    assert_eq!(m.vertices[5], m.vertices[0]);
    assert_eq!((m.normals.len(), m.quality.len()), (6, 6));
    assert_eq!(m.quality[5], 0.0);
    let r = report(&m);
    assert!(r.is_manifold(), "{r:?}");
    assert_eq!((r.components, r.boundary_loops), (2, 2));
    assert_eq!(soup(&m), before);
}

#[test]
fn an_edge_of_four_triangles_splits_into_manifold_sheets() {
    // Four triangles on edge 0-1, joined by nothing else: four separate triangles.
    let v = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    ];
    let mut m = mesh(&v, &[[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 0, 5]]);
    let r = report(&m);
    assert_eq!((r.non_manifold_edges, r.non_manifold_vertices), (1, 0));
    let s = split_non_manifold(&mut m);
    assert_eq!(
        s,
        ManifoldSplit {
            vertices: 2,
            copies: 6
        }
    );
    let r = report(&m);
    assert!(r.is_manifold(), "{r:?}");
    assert_eq!((r.components, r.boundary_edges), (4, 12));

    // Two tetrahedra sharing edge 0-1: each closes up around the edge's ends, so the
    // split pairs the four triangles into two watertight tetrahedra.
    let v = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.5],
        [-1.0, 0.0, 0.0],
        [-1.0, -1.0, 0.5],
    ];
    let tet = |c: u32, d: u32| [[0, 1, c], [1, 0, d], [0, c, d], [1, d, c]];
    let faces: Vec<[u32; 3]> = tet(2, 3).into_iter().chain(tet(4, 5)).collect();
    let mut m = mesh(&v, &faces);
    // (The check joins the fans of a vertex across every edge, so it sees only the
    // edge.)
    let r = report(&m);
    assert_eq!((r.non_manifold_edges, r.non_manifold_vertices), (1, 0));
    let before = soup(&m);
    let s = split_non_manifold(&mut m);
    assert_eq!(
        s,
        ManifoldSplit {
            vertices: 2,
            copies: 2
        }
    );
    let r = report(&m);
    assert!(r.is_watertight(), "{r:?}");
    assert_eq!((r.components, r.euler_characteristic), (2, 4));
    assert_eq!(soup(&m), before);
}

#[test]
fn manifold_meshes_are_unchanged_and_face_order_does_not_matter() {
    // An open strip of a grid: manifold, with a border.
    let n = 5u32;
    let v: Vec<[f32; 3]> = (0..n * n)
        .map(|i| [(i % n) as f32, (i / n) as f32, 0.0])
        .collect();
    let at = |x: u32, y: u32| y * n + x;
    let mut f = Vec::new();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            f.push([at(x, y), at(x + 1, y), at(x + 1, y + 1)]);
            f.push([at(x, y), at(x + 1, y + 1), at(x, y + 1)]);
        }
    }
    let m0 = mesh(&v, &f);
    let mut m = m0.clone();
    assert_eq!(split_non_manifold(&mut m), ManifoldSplit::default());
    assert_eq!(m, m0);

    // Drop the two triangles between the centre's quadrants (x, y < 2 and x, y >= 2
    // keep theirs): the centre vertex pinches into fans, as a quality trim can leave.
    let mut pinched = m0.clone();
    pinched.faces.retain(|t| {
        let c = t.map(|i| (i % n, i / n));
        let xs = c.iter().map(|p| p.0).collect::<Vec<_>>();
        let ys = c.iter().map(|p| p.1).collect::<Vec<_>>();
        let lo = |s: &[u32]| s.iter().all(|&x| x <= 2);
        let hi = |s: &[u32]| s.iter().all(|&x| x >= 2);
        (lo(&xs) && lo(&ys)) || (hi(&xs) && hi(&ys))
    });
    assert_eq!(report(&pinched).non_manifold_vertices, 1);
    let mut a = pinched.clone();
    let sa = split_non_manifold(&mut a);
    assert_eq!(sa.copies, 1);
    assert!(report(&a).is_manifold());
    // The faces in reverse order: the same vertices, the same faces (reversed).
    let mut b = pinched.clone();
    b.faces.reverse();
    let sb = split_non_manifold(&mut b);
    assert_eq!(sa, sb);
    assert_eq!(a.vertices, b.vertices);
    b.faces.reverse();
    assert_eq!(a.faces, b.faces);
}

#[test]
fn vertex_fans_rank_by_least_corner() {
    let c = |a, b, id| Corner { a, b, id };
    // Around v: a fan (1,2),(2,3) and a lone corner (0,5); edge v-2 used twice.
    let (ranks, fans) = vertex_fans(&[c(1, 2, 0), c(0, 5, 1), c(2, 3, 2)]);
    assert_eq!((ranks, fans), (vec![1, 0, 1], 2));
    // Three corners on edge v-2: none joined across it.
    let (ranks, fans) = vertex_fans(&[c(1, 2, 0), c(2, 3, 1), c(2, 4, 2)]);
    assert_eq!((ranks, fans), (vec![0, 1, 2], 3));
    assert_eq!(vertex_fans(&[]), (vec![], 0));
    assert_eq!(vertex_fans(&[c(1, 2, 0)]), (vec![0], 1));
}
