//! Meshes of analytic shapes, with known surfaces: for tests, benchmarks and trying the
//! virtual scanner without a model at hand.

use std::collections::HashMap;

use crate::io::MeshData;

/// The sphere of `radius` about the origin as an icosahedron whose triangles are split
/// in four `levels` times, vertices pushed onto the sphere: `10 * 4^levels + 2`
/// vertices and `20 * 4^levels` triangles, outward (counter-clockwise seen from
/// outside). Every vertex lies on the sphere; the faces lie inside it by at most about
/// `radius * (1.1 / 2^levels)^2 / 8`.
pub fn icosphere(levels: usize, radius: f64) -> MeshData {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let on_sphere = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|c| c / l)
    };
    for p in v.iter_mut() {
        *p = on_sphere(*p);
    }
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut split = Vec::with_capacity(4 * f.len());
        for tri in &f {
            let m = [0, 1, 2].map(|k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                *mid.entry(key).or_insert_with(|| {
                    let (pa, pb) = (v[a as usize], v[b as usize]);
                    v.push(on_sphere([0, 1, 2].map(|i| pa[i] + pb[i])));
                    (v.len() - 1) as u32
                })
            });
            split.push([tri[0], m[0], m[2]]);
            split.push([m[0], tri[1], m[1]]);
            split.push([m[2], m[1], tri[2]]);
            split.push([m[0], m[1], m[2]]);
        }
        f = split;
    }
    MeshData {
        vertices: v.into_iter().map(|p| p.map(|c| c * radius)).collect(),
        faces: f,
        degenerate_faces: 0,
    }
}

/// The axis-aligned box `[-h, h]` (`h = half_size` per axis) with each side cut into
/// `n x n` squares of two triangles, outward, vertices shared.
pub fn cuboid(half_size: [f64; 3], n: usize) -> MeshData {
    let n = n.max(1);
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    let mut id = |g: [i64; 3], v: &mut Vec<[f64; 3]>| {
        *index.entry(g).or_insert_with(|| {
            v.push([0, 1, 2].map(|k| half_size[k] * (2.0 * g[k] as f64 / n as f64 - 1.0)));
            (v.len() - 1) as u32
        })
    };
    let m = n as i64;
    // For each axis and side, the two in-plane axes ordered so that the winding faces
    // outward.
    for axis in 0..3 {
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, m] {
            for i in 0..m {
                for j in 0..m {
                    let at = |di: i64, dj: i64| {
                        let mut g = [0i64; 3];
                        g[axis] = side;
                        g[a] = i + di;
                        g[b] = j + dj;
                        g
                    };
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(|g| id(g, &mut v));
                    if side == m {
                        f.push([q[0], q[1], q[2]]);
                        f.push([q[0], q[2], q[3]]);
                    } else {
                        f.push([q[0], q[2], q[1]]);
                        f.push([q[0], q[3], q[2]]);
                    }
                }
            }
        }
    }
    MeshData {
        vertices: v,
        faces: f,
        degenerate_faces: 0,
    }
}

/// A closed, bumpy sphere: a latitude-longitude grid of `rings x segments` quads (two
/// triangles each, fans at the poles: `2 * segments * (rings - 1)` triangles) at radius
/// `1 + 0.1 sin(5 theta) cos(7 phi)`; a fixed input of any size for benchmarks.
pub fn bumpy_sphere(rings: usize, segments: usize) -> MeshData {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let r = |th: f64, ph: f64| 1.0 + 0.1 * (5.0 * th).sin() * (7.0 * ph).cos();
    let mut v = vec![[0.0, 0.0, r(0.0, 0.0)]];
    for i in 1..rings {
        let th = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let ph = std::f64::consts::TAU * j as f64 / segments as f64;
            let s = r(th, ph);
            v.push([
                s * th.sin() * ph.cos(),
                s * th.sin() * ph.sin(),
                s * th.cos(),
            ]);
        }
    }
    v.push([0.0, 0.0, -r(std::f64::consts::PI, 0.0)]);
    let ring = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let south = (v.len() - 1) as u32;
    let mut f = Vec::with_capacity(2 * segments * (rings - 1));
    for j in 0..segments {
        f.push([0, ring(1, j), ring(1, j + 1)]);
        f.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            f.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            f.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    MeshData {
        vertices: v,
        faces: f,
        degenerate_faces: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::check_mesh;

    fn outward(m: &MeshData) -> bool {
        m.faces.iter().all(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            let u = [0, 1, 2].map(|k| b[k] - a[k]);
            let w = [0, 1, 2].map(|k| c[k] - a[k]);
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let centre = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2] > 0.0
        })
    }

    #[test]
    fn shapes_are_closed_outward_and_the_right_size() {
        let s = icosphere(3, 2.0);
        assert_eq!((s.vertices.len(), s.faces.len()), (642, 1280));
        assert!(s
            .vertices
            .iter()
            .all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 2.0).abs() < 1e-12));
        let c = cuboid([1.0, 2.0, 3.0], 3);
        assert_eq!((c.vertices.len(), c.faces.len()), (56, 108));
        let b = bumpy_sphere(20, 30);
        assert_eq!(b.faces.len(), 2 * 30 * 19);
        for m in [&s, &c, &b] {
            let r = check_mesh(m).unwrap();
            assert!(r.is_watertight(), "{r:?}");
            assert_eq!((r.euler_characteristic, r.components), (2, 1));
            assert!(outward(m));
        }
    }
}
