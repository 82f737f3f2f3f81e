//! Exact distance from points to a triangle surface (to the nearest point of its
//! triangles, not to its nearest vertex), through a bounding volume hierarchy.
//!
//! The hierarchy is a binary tree of axis-aligned boxes over the triangles, split at the
//! median centroid along the longest axis of the centroids' box, with up to
//! [`LEAF_SIZE`] triangles per leaf. A query descends nearer child first and skips every
//! box farther than the best triangle found so far; since a box holds its triangles
//! entirely, its distance bounds theirs from below and the search is exact. (A kd-tree
//! over triangle centroids queried for a few nearest centroids is not: the nearest
//! centroid need not belong to the nearest triangle, since a large triangle's centroid
//! may be far from a query that is close to its edge.)
//!
//! Why by hand: the part that decides exactness, the f64 point-triangle distance, is
//! ours in any case ([`super::point_triangle`]); `rstar` (an R*-tree with a
//! `PointDistance` trait) or `bvh` (`nearest_to`) could carry it, but the tree around it
//! (build and search) is about 120 lines here, with a fixed layout built deterministically, and a new
//! crate would need its own wrapper file. `parry3d-f64` answers the whole query but
//! brings a collision-detection library and its own mesh type. Swapping in one of them
//! later touches only this file.
//!
//! Build: O(#F log #F). Query: about O(log #F) for points near the surface; far points
//! visit more boxes. Batched queries run in parallel through [`crate::parallel`], each
//! written to its own slot, so results are identical for any thread count.

use super::point_triangle::closest_point_triangle;
use super::surface::{faces_center, validate, MeshView, Position, Surface};
use super::MetricsError;
use crate::parallel;
use crate::spatial::bvh_node::{append_subtree, BvhNode as Node};

/// Most triangles in one leaf of the hierarchy.
pub const LEAF_SIZE: usize = 4;

/// The nearest point of a surface to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshClosest {
    /// The nearest point on the surface (world units).
    pub point: [f64; 3],
    /// Its distance to the query (world units).
    pub distance: f64,
    /// Index, in the surface's face array, of a triangle holding `point` (ties go to
    /// the first found).
    pub face: u32,
}

/// Point-to-surface distance queries over one triangle surface, built once and queried
/// many times (and from many threads: it is `Sync`).
///
/// Degenerate triangles (repeated vertex, zero area) take part as the segments or
/// points they are. Coordinates are world units, whatever frame the surface is in; the
/// queries must be in the same frame.
#[derive(Debug, Clone)]
pub struct MeshDistance {
    nodes: Vec<Node>,
    /// Centre of the root box: node bounds are relative to it.
    center: [f64; 3],
    /// The triangles' vertices, in leaf order.
    tris: Vec<[[f64; 3]; 3]>,
    /// For each entry of `tris`, its index in the surface's face array.
    face_ids: Vec<u32>,
}

impl MeshDistance {
    /// Builds the hierarchy over the triangles of `surface`.
    ///
    /// # Errors
    /// [`MetricsError::FaceIndex`] when a face indexes a missing vertex,
    /// [`MetricsError::NonFinite`] when a vertex used by a face is NaN or infinite.
    pub fn new<S: Surface + ?Sized>(surface: &S) -> Result<Self, MetricsError> {
        validate(surface)?;
        let faces = surface.faces();
        let tris: Vec<[[f64; 3]; 3]> =
            parallel::map_slice(faces, |f| f.map(|i| surface.vertex(i as usize)));
        let centroids: Vec<[f64; 3]> = parallel::map_slice(&tris, |t| {
            [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0)
        });
        let center = faces_center(surface);
        let mut order: Vec<u32> = (0..faces.len() as u32).collect();
        let nodes = if faces.is_empty() {
            Vec::new()
        } else {
            build(&tris, &centroids, &center, &mut order, 0)
        };
        Ok(MeshDistance {
            nodes,
            center,
            tris: order.iter().map(|&i| tris[i as usize]).collect(),
            face_ids: order,
        })
    }

    /// Builds the hierarchy over `vertices` (`#V by 3`, f32 or f64, world units) and
    /// `faces` (`#F by 3`, 0-based). Same errors as [`MeshDistance::new`].
    pub fn from_arrays<P: Position>(
        vertices: &[P],
        faces: &[[u32; 3]],
    ) -> Result<Self, MetricsError> {
        Self::new(&MeshView::new(vertices, faces))
    }

    /// Number of triangles indexed.
    pub fn num_faces(&self) -> usize {
        self.tris.len()
    }

    /// The nearest point of the surface to `q` (world units), or `None` when the surface
    /// has no face or `q` is not finite.
    pub fn closest(&self, q: &[f64; 3]) -> Option<MeshClosest> {
        if self.nodes.is_empty() || !q.iter().all(|c| c.is_finite()) {
            return None;
        }
        let mut best_d2 = f64::INFINITY;
        let mut best: Option<(usize, [f64; 3])> = None;
        // The depth is at most log2(#F / LEAF_SIZE) + 1 < 32, and each level leaves at
        // most one pending sibling on the stack. (Kept small: it is initialised on
        // every query.)
        let mut stack: [(u32, f64); 34] = [(0, 0.0); 34];
        let mut top = 1;
        let qr = [0, 1, 2].map(|k| q[k] - self.center[k]);
        stack[0] = (0, self.nodes[0].distance_squared(&qr));
        while top > 0 {
            top -= 1;
            let (ni, d2) = stack[top];
            if d2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for t in first..first + node.count as usize {
                    let tri = &self.tris[t];
                    // The distance to the triangle's own box bounds its distance from
                    // below and costs a fraction of the exact test.
                    if box_distance_squared(tri, q) >= best_d2 {
                        continue;
                    }
                    let c = closest_point_triangle(q, tri);
                    if c.distance_squared < best_d2 {
                        best_d2 = c.distance_squared;
                        best = Some((t, c.point));
                    }
                }
                continue;
            }
            let (a, b) = (ni + 1, node.first);
            let da = self.nodes[a as usize].distance_squared(&qr);
            let db = self.nodes[b as usize].distance_squared(&qr);
            // Push the farther child first so that the nearer one is searched first.
            let (near, far) = if da <= db {
                ((a, da), (b, db))
            } else {
                ((b, db), (a, da))
            };
            if far.1 < best_d2 {
                stack[top] = far;
                top += 1;
            }
            if near.1 < best_d2 {
                stack[top] = near;
                top += 1;
            }
        }
        best.map(|(t, point)| MeshClosest {
            point,
            distance: best_d2.sqrt(),
            face: self.face_ids[t],
        })
    }

    /// Distance from `q` to the surface (world units): `f64::INFINITY` when the surface
    /// has no face, NaN when `q` is not finite.
    pub fn distance(&self, q: &[f64; 3]) -> f64 {
        match self.closest(q) {
            Some(c) => c.distance,
            None if !q.iter().all(|c| c.is_finite()) => f64::NAN,
            None => f64::INFINITY,
        }
    }

    /// [`MeshDistance::distance`] of every point of `queries` (`#Q by 3`, f32 or f64,
    /// world units), as a `#Q` array, computed in parallel (in the coherent order of
    /// [`MeshDistance::closest_all`]).
    pub fn distances<P: Position>(&self, queries: &[P]) -> Vec<f64> {
        in_coherent_order(queries, |q| self.distance(q))
    }

    /// [`MeshDistance::closest`] of every point of `queries` (`#Q by 3`), computed in
    /// parallel. The queries are visited in Morton (Z-curve) order of their positions,
    /// so that consecutive queries walk the same part of the hierarchy while it is in
    /// cache (several times faster than random order on large meshes); each result is
    /// that of its query alone, whatever the order.
    pub fn closest_all<P: Position>(&self, queries: &[P]) -> Vec<Option<MeshClosest>> {
        in_coherent_order(queries, |q| self.closest(q))
    }
}

/// Squared distance from `q` to the bounding box of `tri` (0 inside).
#[inline]
fn box_distance_squared(tri: &[[f64; 3]; 3], q: &[f64; 3]) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let (a, b, c) = (tri[0][k], tri[1][k], tri[2][k]);
        let lo = if a < b { a } else { b };
        let lo = if lo < c { lo } else { c };
        let hi = if a > b { a } else { b };
        let hi = if hi > c { hi } else { c };
        let below = lo - q[k];
        let above = q[k] - hi;
        let d = if below > above { below } else { above };
        if d > 0.0 {
            d2 += d * d;
        }
    }
    d2
}

/// `f` of every query, evaluated in parallel in Morton order of the queries and returned
/// in their order.
fn in_coherent_order<P: Position, T: Send + Sync + Copy + Default>(
    queries: &[P],
    f: impl Fn(&[f64; 3]) -> T + Sync + Send,
) -> Vec<T> {
    let pts: Vec<[f64; 3]> = queries.iter().map(|q| q.to_f64()).collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pts.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let scale = [0, 1, 2].map(|k| {
        let e = hi[k] - lo[k];
        if e > 0.0 {
            ((1u64 << 21) - 1) as f64 / e
        } else {
            0.0
        }
    });
    let mut order: Vec<(u64, u32)> = parallel::map_indexed(pts.len(), |i| {
        let p = &pts[i];
        let key = if p.iter().all(|c| c.is_finite()) {
            morton([0, 1, 2].map(|k| ((p[k] - lo[k]) * scale[k]) as u64))
        } else {
            u64::MAX
        };
        (key, i as u32)
    });
    parallel::sort_unstable(&mut order);
    let sorted: Vec<T> = parallel::map_slice(&order, |&(_, i)| f(&pts[i as usize]));
    let mut out = vec![T::default(); pts.len()];
    for (&(_, i), v) in order.iter().zip(sorted) {
        out[i as usize] = v;
    }
    out
}

/// Interleaves the low 21 bits of three coordinates (x lowest).
fn morton(c: [u64; 3]) -> u64 {
    let spread = |v: u64| {
        let mut x = v & 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f00000000ffff;
        x = (x | (x << 16)) & 0x1f0000ff0000ff;
        x = (x | (x << 8)) & 0x100f00f00f00f00f;
        x = (x | (x << 4)) & 0x10c30c30c30c30c3;
        (x | (x << 2)) & 0x1249249249249249
    };
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

/// Distance (world units) from every point of `points` (`#P by 3`) to `surface`: a
/// one-off [`MeshDistance`]. Same errors as [`MeshDistance::new`].
pub fn point_surface_distances<P: Position, S: Surface + ?Sized>(
    points: &[P],
    surface: &S,
) -> Result<Vec<f64>, MetricsError> {
    Ok(MeshDistance::new(surface)?.distances(points))
}

/// Below this many triangles a subtree is built on the calling thread.
const PARALLEL_BUILD: usize = 16_384;

/// The nodes of the subtree over `order[..]` (which sits at `offset` in the full
/// order), with node links local to the returned array, reordering `order` so that each
/// leaf's triangles are contiguous. Large subtrees build their halves in parallel, each
/// into its own array, joined in a fixed order: the tree is the same for any thread
/// count.
fn build(
    tris: &[[[f64; 3]; 3]],
    centroids: &[[f64; 3]],
    center: &[f64; 3],
    order: &mut [u32],
    offset: usize,
) -> Vec<Node> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut clo = [f64::INFINITY; 3];
    let mut chi = [f64::NEG_INFINITY; 3];
    for &i in order.iter() {
        for v in &tris[i as usize] {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let c = &centroids[i as usize];
        for k in 0..3 {
            clo[k] = clo[k].min(c[k]);
            chi[k] = chi[k].max(c[k]);
        }
    }
    if order.len() <= LEAF_SIZE {
        return vec![Node::outward(
            lo,
            hi,
            center,
            offset as u32,
            order.len() as u32,
        )];
    }
    let axis = (0..3)
        .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
        .unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis]
            .total_cmp(&centroids[b as usize][axis])
            .then(a.cmp(&b))
    });
    let n = order.len();
    let (left, right) = order.split_at_mut(mid);
    let (a, b) = if n >= PARALLEL_BUILD {
        parallel::join(
            || build(tris, centroids, center, left, offset),
            || build(tris, centroids, center, right, offset + mid),
        )
    } else {
        (
            build(tris, centroids, center, left, offset),
            build(tris, centroids, center, right, offset + mid),
        )
    };
    let mut nodes = Vec::with_capacity(1 + a.len() + b.len());
    nodes.push(Node::outward(lo, hi, center, (1 + a.len()) as u32, 0));
    append_subtree(&mut nodes, a);
    append_subtree(&mut nodes, b);
    nodes
}

#[cfg(test)]
mod tests {
    use super::super::brute;
    use super::*;

    /// A seeded generator (splitmix64), uniform in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn point(&mut self, lo: f64, hi: f64) -> [f64; 3] {
            [0, 1, 2].map(|_| lo + (hi - lo) * self.next())
        }
    }

    /// A soup of `n` triangles of mixed sizes (some much larger than the rest, some
    /// degenerate) in the unit cube.
    fn soup(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut rng = Rng(seed);
        let mut v = Vec::new();
        let mut f = Vec::new();
        for i in 0..n {
            let c = rng.point(0.0, 1.0);
            let size = if i % 50 == 0 { 0.8 } else { 0.05 };
            let base = v.len() as u32;
            for _ in 0..3 {
                let d = rng.point(-size, size);
                v.push([c[0] + d[0], c[1] + d[1], c[2] + d[2]]);
            }
            match i % 23 {
                0 => f.push([base, base, base + 1]),
                1 => {
                    // Collinear.
                    let (a, b) = (v[base as usize], v[base as usize + 1]);
                    v[base as usize + 2] = [0, 1, 2].map(|k| 0.3 * a[k] + 0.7 * b[k]);
                    f.push([base, base + 1, base + 2]);
                }
                _ => f.push([base, base + 1, base + 2]),
            }
        }
        (v, f)
    }

    /// A closed, bumpy sphere of radius ~0.5 with `m` by `2m` quads (indexed, shared
    /// vertices), the shape of a reconstruction.
    fn bumpy_sphere(m: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut rng = Rng(seed);
        let mut v = vec![[0.0, 0.0, 0.5]];
        for i in 1..m {
            let th = std::f64::consts::PI * i as f64 / m as f64;
            for j in 0..2 * m {
                let ph = std::f64::consts::PI * j as f64 / m as f64;
                let r = 0.5 * (1.0 + 0.1 * (rng.next() - 0.5));
                v.push([
                    r * th.sin() * ph.cos(),
                    r * th.sin() * ph.sin(),
                    r * th.cos(),
                ]);
            }
        }
        v.push([0.0, 0.0, -0.5]);
        let ring = |i: usize, j: usize| (1 + (i - 1) * 2 * m + j % (2 * m)) as u32;
        let south = (v.len() - 1) as u32;
        let mut f = Vec::new();
        for j in 0..2 * m {
            f.push([0, ring(1, j), ring(1, j + 1)]);
            f.push([south, ring(m - 1, j + 1), ring(m - 1, j)]);
        }
        for i in 1..m - 1 {
            for j in 0..2 * m {
                f.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                f.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        (v, f)
    }

    fn check_against_brute(v: &[[f64; 3]], f: &[[u32; 3]], queries: &[[f64; 3]]) {
        let md = MeshDistance::from_arrays(v, f).unwrap();
        let view = MeshView::new(v, f);
        let fast = md.distances(queries);
        for (q, d) in queries.iter().zip(&fast) {
            let slow = brute::distance(&view, q).unwrap();
            assert!(
                (d - slow).abs() <= 1e-12 * slow.max(1e-12),
                "{q:?}: {d} vs {slow}"
            );
            let c = md.closest(q).unwrap();
            assert_eq!(c.distance, *d);
            // The face reported holds the point reported.
            let tri = f[c.face as usize].map(|i| v[i as usize]);
            let on = crate::metrics::point_triangle::point_triangle_distance(&c.point, &tri);
            assert!(on <= 1e-12, "{on}");
        }
    }

    #[test]
    fn matches_brute_force_on_soups() {
        for seed in 0..4 {
            let (v, f) = soup(1500, seed);
            let mut rng = Rng(100 + seed);
            let q: Vec<[f64; 3]> = (0..300).map(|_| rng.point(-0.5, 1.5)).collect();
            check_against_brute(&v, &f, &q);
        }
    }

    #[test]
    fn matches_brute_force_on_a_surface() {
        let (v, f) = bumpy_sphere(40, 9);
        let mut rng = Rng(5);
        // Near the surface (the usual query) and anywhere in a box around it.
        let mut q: Vec<[f64; 3]> = (0..300)
            .map(|_| {
                let p = v[(rng.next() * v.len() as f64) as usize];
                let s = 1.0 + 0.02 * (rng.next() - 0.5);
                p.map(|c| c * s)
            })
            .collect();
        q.extend((0..200).map(|_| rng.point(-1.0, 1.0)));
        check_against_brute(&v, &f, &q);
    }

    #[test]
    fn f32_input_and_thread_count_independence() {
        let (v, f) = bumpy_sphere(24, 3);
        let v32: Vec<[f32; 3]> = v.iter().map(|p| p.map(|c| c as f32)).collect();
        let md = MeshDistance::from_arrays(&v32, &f).unwrap();
        let mut rng = Rng(8);
        let q: Vec<[f32; 3]> = (0..2000)
            .map(|_| rng.point(-0.7, 0.7).map(|c| c as f32))
            .collect();
        let a = md.distances(&q);
        let b = parallel::with_threads(1, || md.distances(&q));
        let c = parallel::with_threads(3, || md.distances(&q));
        assert_eq!(a, b);
        assert_eq!(a, c);
    }

    #[test]
    fn empty_invalid_and_non_finite() {
        let md = MeshDistance::from_arrays::<[f64; 3]>(&[], &[]).unwrap();
        assert_eq!(md.distance(&[0.0; 3]), f64::INFINITY);
        assert!(md.closest(&[0.0; 3]).is_none());
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(
            MeshDistance::from_arrays(&v, &[[0, 1, 3]]).unwrap_err(),
            MetricsError::FaceIndex {
                face: 0,
                index: 3,
                vertices: 3
            }
        );
        let bad = [[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            MeshDistance::from_arrays(&bad, &[[0, 1, 2]]),
            Err(MetricsError::NonFinite { index: 1, .. })
        ));
        let md = MeshDistance::from_arrays(&v, &[[0, 1, 2]]).unwrap();
        assert!(md.distance(&[f64::NAN, 0.0, 0.0]).is_nan());
        assert_eq!(md.distance(&[0.25, 0.25, 2.0]), 2.0);
    }
}
