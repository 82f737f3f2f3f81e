//! Tests of `marching_cubes.rs`, in their own file so that the source stays short and reads top to bottom.

use super::*;
use crate::linalg::{cross, dot, sub};
use std::collections::{BTreeMap, HashMap, HashSet};

/// Seeded uniform numbers in [0, 1) (64-bit LCG, top bits).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

/// Lattice points `lo..=hi` (inclusive).
fn points(lo: [i32; 3], hi: [i32; 3]) -> Vec<[i32; 3]> {
    let mut out = Vec::new();
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            for k in lo[2]..=hi[2] {
                out.push([i, j, k]);
            }
        }
    }
    out
}

/// All cells whose corners lie in `lo..=hi`.
fn cells(lo: [i32; 3], hi: [i32; 3]) -> Vec<[i32; 3]> {
    points(lo, [hi[0] - 1, hi[1] - 1, hi[2] - 1])
}

/// `f` sampled at the lattice points `lo..=hi`.
fn sampled(
    origin: [f64; 3],
    voxel: f64,
    lo: [i32; 3],
    hi: [i32; 3],
    f: impl Fn([f64; 3]) -> f64,
) -> CornerField {
    let mut field = CornerField::new(origin, voxel);
    for p in points(lo, hi) {
        field.values.insert(p, f(lattice_point(&field, p)) as f32);
    }
    field
}

fn random_origin(rng: &mut Rng, voxel: f64) -> [f64; 3] {
    [0, 1, 2].map(|_| (rng.next() - 0.5) * voxel)
}

fn corners(mesh: &TriMesh, f: [u32; 3]) -> [[f64; 3]; 3] {
    f.map(|v| mesh.vertices[v as usize].map(f64::from))
}

/// Uses of each undirected edge `[a < b]`: (times as a -> b, times as b -> a).
fn edge_uses(mesh: &TriMesh) -> HashMap<[u32; 2], (usize, usize)> {
    let mut uses: HashMap<[u32; 2], (usize, usize)> = HashMap::new();
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let e = uses.entry([a.min(b), a.max(b)]).or_default();
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    uses
}

/// Every edge in one or two triangles, in opposite directions when two.
fn assert_oriented_manifold(mesh: &TriMesh) {
    for (e, &(fwd, bwd)) in &edge_uses(mesh) {
        assert!(fwd <= 1 && bwd <= 1, "edge {e:?} used {fwd} + {bwd} times");
    }
}

/// Every edge in exactly two triangles, in opposite directions, and each vertex's
/// triangles forming a single fan (no pinched vertex).
fn assert_closed_manifold(mesh: &TriMesh) {
    for (e, &uses) in &edge_uses(mesh) {
        assert_eq!(uses, (1, 1), "edge {e:?}");
    }
    // Around vertex a, triangle (a, b, c) links b to c: the links must be one cycle.
    let mut link: HashMap<u32, HashMap<u32, u32>> = HashMap::new();
    for f in &mesh.faces {
        for k in 0..3 {
            link.entry(f[k])
                .or_default()
                .insert(f[(k + 1) % 3], f[(k + 2) % 3]);
        }
    }
    assert_eq!(link.len(), mesh.num_vertices(), "unused vertices");
    for (v, next) in &link {
        let start = *next.keys().next().unwrap();
        let (mut x, mut n) = (start, 0);
        loop {
            x = next[&x];
            n += 1;
            if x == start {
                break;
            }
        }
        assert_eq!(n, next.len(), "vertex {v} is pinched");
    }
}

fn assert_no_degeneracy(mesh: &TriMesh) {
    for &f in &mesh.faces {
        assert!(f[0] != f[1] && f[1] != f[2] && f[0] != f[2], "{f:?}");
        let [p, q, r] = corners(mesh, f);
        let n = cross(sub(q, p), sub(r, p));
        assert!(dot(n, n) > 0.0, "zero-area triangle {f:?}");
    }
    let distinct: HashSet<[u32; 3]> = mesh.vertices.iter().map(|v| v.map(f32::to_bits)).collect();
    assert_eq!(
        distinct.len(),
        mesh.num_vertices(),
        "duplicated vertex positions"
    );
}

fn euler_characteristic(mesh: &TriMesh) -> i64 {
    mesh.num_vertices() as i64 - edge_uses(mesh).len() as i64 + mesh.num_faces() as i64
}

/// Faces grouped by connected component (through shared vertices).
fn components(mesh: &TriMesh) -> Vec<Vec<[u32; 3]>> {
    let mut parent: Vec<usize> = (0..mesh.num_vertices()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for f in &mesh.faces {
        for k in 1..3 {
            let (a, b) = (
                root(&mut parent, f[0] as usize),
                root(&mut parent, f[k] as usize),
            );
            parent[a] = b;
        }
    }
    let mut groups: BTreeMap<usize, Vec<[u32; 3]>> = BTreeMap::new();
    for &f in &mesh.faces {
        groups
            .entry(root(&mut parent, f[0] as usize))
            .or_default()
            .push(f);
    }
    groups.into_values().collect()
}

/// Volume enclosed by `faces` (divergence theorem); positive when the triangles are
/// counter-clockwise seen from outside, i.e. face the positive side of a field that
/// is negative inside.
fn signed_volume(mesh: &TriMesh, faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&f| {
            let [p, q, r] = corners(mesh, f);
            dot(p, cross(q, r)) / 6.0
        })
        .sum()
}

/// Lattice edges between two defined points of `field` where the sign changes, and
/// that belong to one of `cells` whose corners are all defined: one vertex each.
fn crossed_edges(field: &CornerField, cells: &[[i32; 3]]) -> usize {
    let mut edges = HashSet::new();
    for &c in cells {
        let vals: Vec<f32> = CORNER_OFFSETS
            .iter()
            .map(|&o| field.value(offset(c, o)))
            .collect();
        if vals.iter().any(|v| v.is_nan()) {
            continue;
        }
        for (lo, hi, axis) in EDGE_ENDS {
            if (vals[lo] < 0.0) != (vals[hi] < 0.0) {
                edges.insert(pack(offset(c, CORNER_OFFSETS[lo]).unwrap(), axis as u32));
            }
        }
    }
    edges.len()
}

/// Every sign configuration of one cell, inside a 3 x 3 x 3 block of cells whose
/// outer corners are positive, gives closed surfaces around the inside corners.
#[test]
fn every_case_is_closed_and_faces_outward() {
    let mut rng = Rng(1);
    for case in 0..256usize {
        let mut field = CornerField::new([0.25, -1.0, 3.0], 0.5);
        for p in points([0; 3], [3; 3]) {
            field.values.insert(p, 0.2 + rng.next() as f32);
        }
        for (c, o) in CORNER_OFFSETS.iter().enumerate() {
            if case >> c & 1 == 1 {
                field
                    .values
                    .insert(o.map(|x| x + 1), -0.2 - rng.next() as f32);
            }
        }
        let all = cells([0; 3], [3; 3]);
        let mesh = marching_cubes(&field, &all);
        let why = format!("case {case:#04x}");
        assert_eq!(mesh.num_vertices(), crossed_edges(&field, &all), "{why}");
        if case == 0 {
            assert_eq!(mesh.num_faces(), 0);
            continue;
        }
        assert_closed_manifold(&mesh);
        assert_no_degeneracy(&mesh);
        // The inside corners are joined along cube edges only (the tables separate
        // them on ambiguous faces): one sphere per such group, each facing out.
        let mut group: Vec<usize> = (0..8).collect();
        for [a, b] in EDGE_CORNERS {
            if case >> a & 1 == 1 && case >> b & 1 == 1 {
                let (ga, gb) = (group[a], group[b]);
                group.iter_mut().filter(|g| **g == ga).for_each(|g| *g = gb);
            }
        }
        let expected: HashSet<usize> = (0..8)
            .filter(|&c| case >> c & 1 == 1)
            .map(|c| group[c])
            .collect();
        let parts = components(&mesh);
        assert_eq!(parts.len(), expected.len(), "{why}");
        assert_eq!(euler_characteristic(&mesh), 2 * parts.len() as i64, "{why}");
        for part in &parts {
            assert!(signed_volume(&mesh, part) > 0.0, "{why}");
        }
    }
}

#[test]
fn sphere_is_a_closed_outward_sphere() {
    let mut rng = Rng(2);
    let h = 0.1;
    let field = sampled(random_origin(&mut rng, h), h, [-14; 3], [14; 3], |p| {
        dot(p, p).sqrt() - 1.0
    });
    let mesh = marching_cubes(&field, &cells([-14; 3], [14; 3]));
    assert_closed_manifold(&mesh);
    assert_no_degeneracy(&mesh);
    assert_eq!(euler_characteristic(&mesh), 2);
    assert_eq!(components(&mesh).len(), 1);
    let worst = mesh
        .vertices
        .iter()
        .map(|v| (dot(v.map(f64::from), v.map(f64::from)).sqrt() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "radial error {worst}");
    for &f in &mesh.faces {
        let [p, q, r] = corners(&mesh, f);
        let centroid = [0, 1, 2].map(|k| (p[k] + q[k] + r[k]) / 3.0);
        assert!(dot(cross(sub(q, p), sub(r, p)), centroid) > 0.0);
    }
    let volume = signed_volume(&mesh, &mesh.faces);
    let exact = 4.0 / 3.0 * std::f64::consts::PI;
    assert!((volume / exact - 1.0).abs() < 0.02, "volume {volume}");
}

fn torus(p: [f64; 3]) -> f64 {
    let ring = (p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0;
    (ring * ring + p[2] * p[2]).sqrt() - 0.4
}

#[test]
fn torus_has_genus_one() {
    let mut rng = Rng(3);
    let h = 0.1;
    let (lo, hi) = ([-16, -16, -6], [16, 16, 6]);
    let field = sampled(random_origin(&mut rng, h), h, lo, hi, torus);
    let mesh = marching_cubes(&field, &cells(lo, hi));
    assert_closed_manifold(&mesh);
    assert_no_degeneracy(&mesh);
    assert_eq!(components(&mesh).len(), 1);
    assert_eq!(euler_characteristic(&mesh), 0);
    assert!(signed_volume(&mesh, &mesh.faces) > 0.0);
}

/// Boundary loops: the directed edges in one triangle only, chained. Each boundary
/// vertex must start exactly one of them (no two holes touching at a vertex).
fn boundary_loops(mesh: &TriMesh) -> usize {
    let uses = edge_uses(mesh);
    let mut next: HashMap<u32, u32> = HashMap::new();
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if uses[&[a.min(b), a.max(b)]] == (usize::from(a < b), usize::from(a > b)) {
                assert!(
                    next.insert(a, b).is_none(),
                    "two boundaries meet at vertex {a}"
                );
            }
        }
    }
    let mut seen = HashSet::new();
    let mut loops = 0;
    for &start in next.keys() {
        if seen.insert(start) {
            loops += 1;
            let mut x = next[&start];
            while x != start {
                assert!(seen.insert(x));
                x = next[&x];
            }
        }
    }
    loops
}

/// Corners removed from a plane field (a disk of them, one NaN, one infinite, all
/// next to the plane) punch three holes: the cells touching them emit nothing, and
/// the rest stays an oriented manifold, a disk with three holes.
#[test]
fn undefined_corners_leave_holes() {
    let h = 0.1;
    let (lo, hi) = ([0, 0, 0], [20, 20, 14]);
    let mut field = sampled([0.0; 3], h, lo, hi, |p| {
        p[2] - 0.3 * p[0] - 0.2 * p[1] - 0.1337
    });
    let removed = |p: [f64; 3]| (p[0] - 1.0).powi(2) + (p[1] - 1.0).powi(2) < 0.3 * 0.3;
    let lattice = CornerField::new(field.origin, field.voxel);
    field
        .values
        .retain(|&ijk, _| !removed(lattice_point(&lattice, ijk)));
    field.values.insert([3, 3, 3], f32::NAN);
    field.values.insert([15, 4, 6], f32::INFINITY);
    let all = cells(lo, hi);
    let mesh = marching_cubes(&field, &all);
    assert!(mesh.num_faces() > 0);
    assert_oriented_manifold(&mesh);
    assert_no_degeneracy(&mesh);
    assert_eq!(mesh.num_vertices(), crossed_edges(&field, &all));
    assert_eq!(boundary_loops(&mesh), 4);
    assert_eq!(euler_characteristic(&mesh), 2 - 4);
    for &f in &mesh.faces {
        // A triangle lies inside one cell (never within a face): that cell must be
        // fully defined.
        let [p, q, r] = corners(&mesh, f);
        let cell = [0, 1, 2].map(|k| ((p[k] + q[k] + r[k]) / 3.0 / h).floor() as i32);
        for o in CORNER_OFFSETS {
            assert!(
                !field.value(offset(cell, o)).is_nan(),
                "triangle in undefined cell {cell:?}"
            );
        }
    }
}

/// Exact zeros on lattice points (an octahedron through them): one vertex per zero
/// point, still a closed sphere without slivers.
#[test]
fn zeros_on_lattice_points_make_no_degenerate_triangles() {
    let (lo, hi) = ([-5; 3], [5; 3]);
    let field = sampled([0.0; 3], 0.5, lo, hi, |p| {
        p[0].abs() + p[1].abs() + p[2].abs() - 1.5
    });
    assert!(field.values.values().filter(|&&v| v == 0.0).count() > 20);
    let mesh = marching_cubes(&field, &cells(lo, hi));
    assert_closed_manifold(&mesh);
    assert_no_degeneracy(&mesh);
    assert_eq!(euler_characteristic(&mesh), 2);
    assert!(signed_volume(&mesh, &mesh.faces) > 0.0);
}

#[test]
fn output_is_independent_of_threads_and_cell_order() {
    let mut rng = Rng(4);
    let h = 0.1;
    let (lo, hi) = ([-16, -16, -6], [16, 16, 6]);
    let field = sampled(random_origin(&mut rng, h), h, lo, hi, |p| {
        torus(p) + 0.02 * (7.0 * p[0]).sin()
    });
    let mut all = cells(lo, hi);
    let reference = parallel::with_threads(1, || marching_cubes(&field, &all));
    assert!(reference.num_faces() > 1000);
    // Shuffled, with repetitions, on several threads.
    for i in (1..all.len()).rev() {
        all.swap(i, rng.below(i + 1));
    }
    all.extend_from_within(..500);
    for threads in [2, 3] {
        let mesh = parallel::with_threads(threads, || marching_cubes(&field, &all));
        assert_eq!(mesh.faces, reference.faces);
        let bits = |m: &TriMesh| -> Vec<[u32; 3]> {
            m.vertices.iter().map(|v| v.map(f32::to_bits)).collect()
        };
        assert_eq!(bits(&mesh), bits(&reference));
    }
}

/// Serial reference: each cell's triangles as positions, straight from the tables,
/// then welded by exact position, dropping triangles with two equal corners.
fn reference_triangles(field: &CornerField, cells: &[[i32; 3]]) -> Vec<[[u32; 3]; 3]> {
    let mut out = Vec::new();
    for &c in cells {
        let corner = |i: usize| {
            let o = CORNER_OFFSETS[i];
            [c[0] + o[0], c[1] + o[1], c[2] + o[2]]
        };
        let vals: Vec<f32> = (0..8)
            .map(|i| field.values.get(&corner(i)).copied().unwrap_or(f32::NAN))
            .collect();
        if vals.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let case: usize = (0..8).filter(|&i| vals[i] < 0.0).map(|i| 1 << i).sum();
        let position = |e: usize| {
            let [mut a, mut b] = EDGE_CORNERS[e];
            if corner(a) > corner(b) {
                std::mem::swap(&mut a, &mut b);
            }
            let (pa, pb) = (
                lattice_point(field, corner(a)),
                lattice_point(field, corner(b)),
            );
            let (va, vb) = (f64::from(vals[a]), f64::from(vals[b]));
            let t = va / (va - vb);
            [0, 1, 2].map(|k| ((1.0 - t) * pa[k] + t * pb[k]) as f32)
        };
        for t in TRI_TABLE[case].chunks(3).take_while(|t| t[0] >= 0) {
            let p = [0, 1, 2].map(|k| position(t[k] as usize).map(f32::to_bits));
            if p[0] != p[1] && p[1] != p[2] && p[0] != p[2] {
                out.push(p);
            }
        }
    }
    out
}

/// A triangle as positions, rotated to start at its least corner (keeps winding).
fn canonical(t: [[u32; 3]; 3]) -> [[u32; 3]; 3] {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap();
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

#[test]
fn matches_the_unwelded_reference_on_random_fields() {
    let mut rng = Rng(5);
    for round in 0..4 {
        let voxel = 0.05 + rng.next();
        let mut field = CornerField::new(random_origin(&mut rng, 10.0), voxel);
        let (lo, hi) = ([-3, 2, -7], [7, 12, 3]);
        for p in points(lo, hi) {
            let r = rng.next();
            let v = match r {
                _ if r < 0.03 => continue, // missing
                _ if r < 0.05 => f32::NAN,
                _ if r < 0.15 => 0.0,
                _ => (2.0 * rng.next() - 1.0) as f32,
            };
            field.values.insert(p, v);
        }
        let all = cells(lo, hi);
        let mesh = marching_cubes(&field, &all);
        assert_no_degeneracy(&mesh);

        let mut expected: Vec<[[u32; 3]; 3]> = reference_triangles(&field, &all)
            .into_iter()
            .map(canonical)
            .collect();
        let mut got: Vec<[[u32; 3]; 3]> = mesh
            .faces
            .iter()
            .map(|f| canonical(f.map(|v| mesh.vertices[v as usize].map(f32::to_bits))))
            .collect();
        expected.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, expected, "round {round}");
        let mut positions: Vec<[u32; 3]> = expected.iter().flatten().copied().collect();
        positions.sort_unstable();
        positions.dedup();
        assert_eq!(positions.len(), mesh.num_vertices(), "round {round}");
    }
}

#[test]
fn keys_round_trip_in_lattice_order() {
    let pts = [
        [i32::MIN, 0, 5],
        [-1, -1, -1],
        [0, 0, 0],
        [0, 0, 1],
        [0, 1, i32::MIN],
        [i32::MAX; 3],
    ];
    for w in pts.windows(2) {
        assert!(pack(w[0], AT_POINT) < pack(w[1], 0));
    }
    for p in pts {
        for kind in 0..4 {
            assert_eq!(unpack(pack(p, kind)), (p, kind));
        }
    }
}

#[test]
fn cells_at_the_end_of_the_index_range_are_undefined() {
    let mut field = CornerField::new([0.0; 3], 1.0);
    field.values.insert([i32::MAX; 3], -1.0);
    let mesh = marching_cubes(&field, &[[i32::MAX; 3], [i32::MAX - 1; 3]]);
    assert_eq!(mesh.num_faces(), 0);
}

/// Throughput on a narrow band of cells around the unit sphere at voxel 0.01 (about
/// 1M cells): `cargo test --release -p rangefuse --lib sphere_timing -- --ignored
/// --nocapture`.
#[test]
#[ignore]
fn sphere_timing() {
    let h = 0.01;
    let origin = [0.0013, -0.0021, 0.0007];
    let mut field = CornerField::new(origin, h);
    let lattice = CornerField::new(origin, h);
    let mut band = Vec::new();
    let n = (1.1 / h) as i32;
    for c in points([-n; 3], [n; 3]) {
        let center = [0, 1, 2].map(|k| origin[k] + h * (f64::from(c[k]) + 0.5));
        if (dot(center, center).sqrt() - 1.0).abs() < 4.0 * h {
            band.push(c);
        }
    }
    for &c in &band {
        for o in CORNER_OFFSETS {
            let p = offset(c, o).unwrap();
            field.values.entry(p).or_insert_with(|| {
                let x = lattice_point(&lattice, p);
                (dot(x, x).sqrt() - 1.0) as f32
            });
        }
    }
    for threads in [1, 0] {
        let t = std::time::Instant::now();
        let mesh = parallel::with_threads(threads, || marching_cubes(&field, &band));
        let s = t.elapsed().as_secs_f64();
        println!(
            "{} threads: {} cells -> {} vertices, {} faces in {:.3} s ({:.1} M cells/s)",
            parallel::with_threads(threads, parallel::current_threads),
            band.len(),
            mesh.num_vertices(),
            mesh.num_faces(),
            s,
            band.len() as f64 / s / 1e6
        );
    }
}
