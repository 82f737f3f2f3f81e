//! Tests of `emc.rs`, in their own file so that the source stays short and reads top to bottom.

use super::*;
use crate::extract::marching_cubes;

#[test]
fn every_case_splits_into_disk_patches_covering_its_crossings() {
    for case in 0..256usize {
        let patches = &case_patches()[case];
        let mut edges: Vec<u8> = patches.iter().flat_map(|p| p.ring.clone()).collect();
        for p in patches {
            assert!(p.ring.len() >= 3, "case {case:#04x}: {patches:?}");
        }
        edges.sort_unstable();
        let before = edges.len();
        edges.dedup();
        assert_eq!(
            edges.len(),
            before,
            "case {case:#04x}: an edge in two loops"
        );
        let crossed: Vec<u8> = (0..12u8)
            .filter(|&e| EDGE_TABLE[case] >> e & 1 == 1)
            .collect();
        assert_eq!(edges, crossed, "case {case:#04x}");
    }
    // One inside corner: one triangle; two opposite corners: two patches.
    assert_eq!(case_patches()[1].len(), 1);
    assert_eq!(case_patches()[1 | 1 << 6].len(), 2);
}

#[test]
fn tangent_planes_meet_at_the_edge_and_the_corner() {
    // Two planes x = 1 and y = 2, points along the edge direction z spread out:
    // the edge point is on the line, at the points' mean z.
    let p = [
        [1.0, 0.5, 0.1],
        [1.0, -0.2, 0.4],
        [0.3, 2.0, 0.2],
        [-0.1, 2.0, 0.7],
    ];
    let n = [
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let (x, rank) = tangent_plane_point(&p, &n, 0.1).unwrap();
    assert_eq!(rank, 2);
    for (a, b) in x.iter().zip([1.0, 2.0, 0.35]) {
        assert!((a - b).abs() < 1e-12, "{x:?}");
    }
    // A third plane z = 3: the corner.
    let mut p3 = p.to_vec();
    let mut n3 = n.to_vec();
    p3.push([0.0, 0.0, 3.0]);
    n3.push([0.0, 0.0, 1.0]);
    let (x, rank) = tangent_plane_point(&p3, &n3, 0.1).unwrap();
    assert_eq!(rank, 3);
    for (a, b) in x.iter().zip([1.0, 2.0, 3.0]) {
        assert!((a - b).abs() < 1e-12, "{x:?}");
    }
    // Nearly parallel planes: the small singular value is dropped and the point
    // stays near the mean instead of flying off.
    let q = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let m = [[1.0, 0.0, 0.0], [(1.0f64 - 1e-6).sqrt(), 1e-3, 0.0]];
    let (x, rank) = tangent_plane_point(&q, &m, 0.1).unwrap();
    assert_eq!(rank, 1);
    assert!(x.iter().all(|c| c.abs() <= 1.0), "{x:?}");
    assert!(tangent_plane_point(&[], &[], 0.1).is_none());
}

/// `max_k(|R p - c|_k - b_k)`: a box with sharp creases, rotated, and its normal
/// (the gradient, that of the nearest face's plane).
struct Boxed {
    r: [[f64; 3]; 3],
    b: [f64; 3],
}

impl Boxed {
    fn local(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| dot(self.r[i], p))
    }
    fn value(&self, p: [f64; 3]) -> f64 {
        let q = self.local(p);
        (0..3)
            .map(|k| q[k].abs() - self.b[k])
            .fold(f64::MIN, f64::max)
    }
    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        let q = self.local(p);
        let k = (0..3)
            .max_by(|&i, &j| (q[i].abs() - self.b[i]).total_cmp(&(q[j].abs() - self.b[j])))
            .unwrap();
        let s = q[k].signum();
        // R^T e_k s.
        [0, 1, 2].map(|i| self.r[k][i] * s)
    }
}

fn rotated_box() -> Boxed {
    let (a, b) = (0.3f64, 0.5f64);
    let rz = [
        [a.cos(), -a.sin(), 0.0],
        [a.sin(), a.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ];
    let rx = [
        [1.0, 0.0, 0.0],
        [0.0, b.cos(), -b.sin()],
        [0.0, b.sin(), b.cos()],
    ];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| rz[i][k] * rx[k][j]).sum();
        }
    }
    Boxed {
        r,
        b: [0.7, 0.5, 0.4],
    }
}

fn sampled(shape: &Boxed, voxel: f64, n: i32) -> (CornerField, Vec<[i32; 3]>) {
    let mut field = CornerField::new([0.0123, -0.0071, 0.0049], voxel);
    let mut cells = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = super::super::lattice_point(&field, [i, j, k]);
                field.values.insert([i, j, k], shape.value(p) as f32);
                if i < n && j < n && k < n {
                    cells.push([i, j, k]);
                }
            }
        }
    }
    (field, cells)
}

#[test]
fn a_rotated_box_keeps_its_edges_and_is_independent_of_threads() {
    let shape = rotated_box();
    let (field, cells) = sampled(&shape, 0.1, 11);
    let normals = |v: &[[f32; 3]]| -> Vec<[f32; 3]> {
        v.iter()
            .map(|p| shape.normal(p.map(f64::from)).map(|c| c as f32))
            .collect()
    };
    let params = EmcParams::default();
    let emc = parallel::with_threads(1, || {
        extended_marching_cubes(&field, &cells, &normals, &params)
    });
    let mc = marching_cubes(&field, &cells);
    // The crossings are Marching Cubes' vertices, in the same order.
    assert_eq!(&emc.mesh.vertices[..emc.feature_start], &mc.vertices[..]);
    let worst = |m: &TriMesh| {
        // Face centroids: where the chamfer of Marching Cubes shows.
        m.faces
            .iter()
            .map(|f| {
                let c = [0, 1, 2].map(|a| {
                    f.iter()
                        .map(|&v| f64::from(m.vertices[v as usize][a]))
                        .sum::<f64>()
                        / 3.0
                });
                shape.value(c).abs()
            })
            .fold(0.0, f64::max)
    };
    let (e_mc, e_emc) = (worst(&mc), worst(&emc.mesh));
    println!(
        "rotated box: {} features ({} corners), {} flips; worst centroid error mc {:.4} emc {:.4} (voxel 0.1)",
        emc.num_features(),
        emc.corners,
        emc.flips,
        e_mc,
        e_emc
    );
    assert!(emc.num_features() > 12 * 5, "{}", emc.num_features());
    assert!(emc.corners >= 8, "{}", emc.corners);
    assert!(emc.flips > 12 * 3, "{}", emc.flips);
    assert!(e_emc < 0.7 * e_mc, "{e_emc} vs {e_mc}");
    // Closed and manifold: every undirected edge in two faces, once each way.
    let mut uses: HashMap<(u32, u32), i32> = HashMap::new();
    for f in &emc.mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            assert_ne!(a, b);
            *uses.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &uses {
        assert_eq!(c, 1, "edge {a}-{b} used {c} times one way");
        assert_eq!(uses.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
    }
    let (v, e, f) = (
        emc.mesh.vertices.len() as i64,
        uses.len() as i64 / 2,
        emc.mesh.faces.len() as i64,
    );
    assert_eq!(v - e + f, 2);
    // Same output on several threads and with shuffled, repeated cells.
    let mut shuffled = cells.clone();
    shuffled.reverse();
    shuffled.extend_from_within(..100);
    for threads in [2, 3] {
        let again = parallel::with_threads(threads, || {
            extended_marching_cubes(&field, &shuffled, &normals, &params)
        });
        assert_eq!(again.mesh, emc.mesh);
        assert_eq!(again.keys, emc.keys);
    }
}
