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

/// The faces of `m` as triples of vertex ids, each rotated to start at its least id
/// (the winding kept), sorted; and each used vertex's position bits by id.
/// Faces as vertex-id triples, and vertex position bits by id.
type Welded = (Vec<[VertexKey; 3]>, HashMap<VertexKey, [u32; 3]>);

fn welded_view(m: &EmcMesh) -> Welded {
    let mut faces: Vec<[VertexKey; 3]> = m
        .mesh
        .faces
        .iter()
        .map(|f| {
            let k = f.map(|v| m.keys[v as usize]);
            let i = (0..3).min_by_key(|&i| k[i]).unwrap_or(0);
            [k[i], k[(i + 1) % 3], k[(i + 2) % 3]]
        })
        .collect();
    faces.sort_unstable();
    let mut at = HashMap::new();
    for f in &m.mesh.faces {
        for &v in f {
            at.insert(
                m.keys[v as usize],
                m.mesh.vertices[v as usize].map(f32::to_bits),
            );
        }
    }
    (faces, at)
}

/// The lattice cut into cubes of `size` cells (shifted by `shift`), each part run over
/// its own cells and those within `halo` of them and keeping its own cells' triangles:
/// the parts' faces (by vertex id) and vertex positions (by id), with the number of
/// feature vertices in more than one part and the position disagreements.
fn by_parts(
    field: &CornerField,
    cells: &[[i32; 3]],
    normals: &NormalsAt<'_>,
    params: &EmcParams,
    size: i32,
    shift: i32,
    halo: i32,
) -> (Welded, usize, usize) {
    let part = |c: [i32; 3]| c.map(|v| (v - shift).div_euclid(size));
    let mut keys: Vec<[i32; 3]> = cells.iter().map(|&c| part(c)).collect();
    keys.sort_unstable();
    keys.dedup();
    let (mut faces, mut at) = (Vec::new(), HashMap::new());
    let mut seen: HashMap<VertexKey, usize> = HashMap::new();
    let mut disagree = 0;
    for p in keys {
        let lo = p.map(|v| v * size + shift);
        let hi = lo.map(|v| v + size);
        let mine: Vec<[i32; 3]> = cells
            .iter()
            .copied()
            .filter(|c| (0..3).all(|a| c[a] >= lo[a] - halo && c[a] < hi[a] + halo))
            .collect();
        let (mc, k) = marching_cubes_keyed(field, &mine);
        let n = normals(&mc.vertices);
        let owned = |c: [i32; 3]| part(c) == p;
        let m = extended_marching_cubes_part(field, &mine, mc, k, n, params, Some(&owned), None);
        let (f, a) = welded_view(&m);
        faces.extend(f);
        for (key, bits) in a {
            *seen.entry(key).or_default() += 1;
            if *at.entry(key).or_insert(bits) != bits {
                disagree += 1;
            }
        }
    }
    faces.sort_unstable();
    let seam_features = seen
        .iter()
        .filter(|(k, n)| is_feature_key(**k) && **n > 1)
        .count();
    ((faces, at), seam_features, disagree)
}

/// Parts of the lattice (cubes of 6 cells, at every shift, so that seams cut the box's
/// edges and corners everywhere), each run over its own cells and the cells within
/// [`PART_HALO`] of them, weld by vertex id into the mesh of the whole lattice: the same
/// triangles on the same vertices, feature vertices, block corners and edge flips
/// across seams included. Without the halo they do not.
#[test]
fn parts_with_their_halo_weld_into_the_whole_mesh() {
    let shape = rotated_box();
    let (field, cells) = sampled(&shape, 0.1, 11);
    let normals = |v: &[[f32; 3]]| -> Vec<[f32; 3]> {
        v.iter()
            .map(|p| shape.normal(p.map(f64::from)).map(|c| c as f32))
            .collect()
    };
    let params = EmcParams::default();
    let whole = extended_marching_cubes(&field, &cells, &normals, &params);
    assert!(
        whole.corners >= 8 && whole.flips > 30,
        "{} {}",
        whole.corners,
        whole.flips
    );
    let (faces, at) = welded_view(&whole);
    for shift in 0..6 {
        let ((f, a), seam_features, disagree) =
            by_parts(&field, &cells, &normals, &params, 6, shift, PART_HALO);
        println!(
            "shift {shift}: {} faces, {} feature vertices in two parts or more",
            f.len(),
            seam_features
        );
        assert_eq!(disagree, 0, "shift {shift}");
        assert!(seam_features > 0, "shift {shift}");
        assert!(
            f == faces,
            "shift {shift}: the parts' faces are not the whole's"
        );
        assert!(
            a == at,
            "shift {shift}: the parts' vertices are not the whole's"
        );
    }
    let ((f, _), _, _) = by_parts(&field, &cells, &normals, &params, 6, 0, 0);
    assert!(f != faces, "without a halo the seams should differ");
    // How much of the halo this box needs (printed): the shifts whose weld is exact
    // with each narrower halo.
    for halo in 1..PART_HALO {
        let exact = (0..6)
            .filter(|&shift| {
                let ((f, a), _, d) = by_parts(&field, &cells, &normals, &params, 6, shift, halo);
                f == faces && a == at && d == 0
            })
            .count();
        println!("halo {halo}: {exact} of 6 shifts exact");
    }
}
