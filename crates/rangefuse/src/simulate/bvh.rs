//! Ray casting against a triangle mesh: a bounding volume hierarchy for the nearest hit
//! along a ray, and the brute-force loop it is tested against.
//!
//! The hierarchy is a binary tree of axis-aligned boxes built with the surface area
//! heuristic evaluated on 16 bins of triangle centroids along the widest axis (Wald,
//! "On fast construction of SAH-based bounding volume hierarchies", IEEE Symposium on
//! Interactive Ray Tracing 2007), leaves of up to [`MAX_LEAF`] triangles. A ray visits
//! the nearer child first and skips every box it enters beyond the nearest hit found so
//! far. Ray-triangle tests are those of Moller and Trumbore ("Fast, minimum storage
//! ray/triangle intersection", JGT 1997), in f32 on coordinates relative to the mesh's
//! centre with a tolerance of [`EDGE_TOLERANCE`] on the barycentric coordinates, so that
//! a ray through the shared edge of two triangles hits one of them rather than slipping
//! between; the distance along the ray of the winning triangle is then recomputed in f64.
//! Both faces of a triangle are hit (an open mesh seen from behind is seen).
//!
//! Why by hand: the `bvh` crate's ray queries return every candidate triangle rather than
//! the nearest hit, and `parry3d` brings a collision library and its own mesh type; the
//! tree is about 250 lines here, and its build is deterministic (its top levels are built
//! in parallel, each half into its own array, joined in a fixed order) so that the same
//! mesh gives the same tree, and the same hits, for any thread count.

use crate::linalg::{cross, cross32, dot, dot32};
use crate::metrics::surface::{faces_center, validate, Surface};
use crate::metrics::MetricsError;
use crate::parallel;
use crate::spatial::bvh_node::{append_subtree as append, BvhNode as Node};

/// Most triangles in one leaf.
pub const MAX_LEAF: usize = 8;

/// Tolerance on the barycentric coordinates of a hit (relative to the triangle), so
/// that rays through shared edges and vertices do not slip between triangles.
pub const EDGE_TOLERANCE: f32 = 1e-6;

/// Number of centroid bins of the surface area heuristic.
const BINS: usize = 16;

/// Below this many triangles a subtree is built on the calling thread.
const PARALLEL_BUILD: usize = 16_384;

/// Past this depth nodes are split at the median, which bounds the depth (and the
/// traversal stack) whatever the input.
const SAH_DEPTH: usize = 40;

/// Traversal stack size: one pending sibling per level at most.
const STACK: usize = 96;

/// The nearest intersection of a ray with the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance along the (unit) ray direction, world units.
    pub t: f64,
    /// Index of the triangle hit, in the mesh's face array.
    pub face: u32,
    /// The triangle's unit normal (`(b - a) x (c - a)`, normalised), world frame.
    pub normal: [f64; 3],
}

/// A triangle ready for the Moller-Trumbore test: corner `a` and the edges `b - a`,
/// `c - a`, relative to the hierarchy's centre.
#[derive(Debug, Clone, Copy)]
struct Tri {
    a: [f32; 3],
    e1: [f32; 3],
    e2: [f32; 3],
}

/// Nearest-hit ray queries over one triangle mesh, built once and cast from many threads
/// (it is `Sync`). Coordinates are world units; rays and hits are in the mesh's frame.
#[derive(Debug, Clone)]
pub struct RayBvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    face_ids: Vec<u32>,
    center: [f64; 3],
}

impl RayBvh {
    /// Builds the hierarchy over the triangles of `surface`. Degenerate triangles (zero
    /// area) are never hit.
    ///
    /// # Errors
    /// [`MetricsError::FaceIndex`] or [`MetricsError::NonFinite`] for a malformed mesh.
    pub fn new<S: Surface + ?Sized>(surface: &S) -> Result<Self, MetricsError> {
        validate(surface)?;
        let faces = surface.faces();
        let center = faces_center(surface);
        let rel = |i: u32| {
            let p = surface.vertex(i as usize);
            [0, 1, 2].map(|k| (p[k] - center[k]) as f32)
        };
        let corners: Vec<[[f32; 3]; 3]> = parallel::map_slice(faces, |f| f.map(rel));
        let prims: Vec<Prim> = parallel::map_slice(&corners, |t| {
            let mut p = Prim {
                lo: t[0],
                hi: t[0],
                c: [0.0; 3],
            };
            for v in &t[1..] {
                for k in 0..3 {
                    p.lo[k] = p.lo[k].min(v[k]);
                    p.hi[k] = p.hi[k].max(v[k]);
                }
            }
            p.c = [0, 1, 2].map(|k| 0.5 * (p.lo[k] + p.hi[k]));
            p
        });
        let mut order: Vec<u32> = (0..faces.len() as u32).collect();
        let nodes = if faces.is_empty() {
            Vec::new()
        } else {
            build(&prims, &mut order, 0, 0)
        };
        let tris = order
            .iter()
            .map(|&i| {
                let [a, b, c] = corners[i as usize];
                Tri {
                    a,
                    e1: [0, 1, 2].map(|k| b[k] - a[k]),
                    e2: [0, 1, 2].map(|k| c[k] - a[k]),
                }
            })
            .collect();
        Ok(RayBvh {
            nodes,
            tris,
            face_ids: order,
            center,
        })
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.tris.len()
    }

    /// The nearest hit of the ray from `origin` along the unit vector `dir` with
    /// `0 < t <= t_max`, or `None`.
    pub fn intersect(&self, origin: [f64; 3], dir: [f64; 3], t_max: f64) -> Option<RayHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let o = [0, 1, 2].map(|k| (origin[k] - self.center[k]) as f32);
        let d = dir.map(|v| v as f32);
        // A zero component would give 0 * inf = NaN in the slab test for a ray in the
        // plane of a box's face; a tiny one gives a finite, huge inverse instead, which
        // keeps such a ray inside the slab (and changes no other result).
        let inv = d.map(|v| 1.0 / if v == 0.0 { 1e-30 } else { v });
        let mut best_t = if t_max.is_finite() {
            t_max as f32
        } else {
            f32::INFINITY
        };
        let mut best: Option<usize> = None;
        let mut stack = [(0u32, 0.0f32); STACK];
        let mut top = 0usize;
        let mut node = 0u32;
        slab(&self.nodes[0], &o, &inv, best_t)?;
        loop {
            let n = &self.nodes[node as usize];
            if n.count > 0 {
                let first = n.first as usize;
                for i in first..first + n.count as usize {
                    if let Some(t) = moller_trumbore(&self.tris[i], &o, &d) {
                        if t < best_t {
                            best_t = t;
                            best = Some(i);
                        }
                    }
                }
            } else {
                let (a, b) = (node + 1, n.first);
                let ta = slab(&self.nodes[a as usize], &o, &inv, best_t);
                let tb = slab(&self.nodes[b as usize], &o, &inv, best_t);
                match (ta, tb) {
                    (Some(x), Some(y)) => {
                        let (near, far) = if x <= y { (a, (b, y)) } else { (b, (a, x)) };
                        stack[top] = far;
                        top += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next pending box that the ray enters before the nearest hit.
            loop {
                if top == 0 {
                    return best.map(|i| self.hit(i, &origin, &dir));
                }
                top -= 1;
                let (cand, t_enter) = stack[top];
                if t_enter <= best_t {
                    node = cand;
                    break;
                }
            }
        }
    }

    /// The hit on triangle `i` (leaf order), its distance recomputed in f64.
    fn hit(&self, i: usize, origin: &[f64; 3], dir: &[f64; 3]) -> RayHit {
        let tri = &self.tris[i];
        let a = [0, 1, 2].map(|k| tri.a[k] as f64 + self.center[k]);
        let e1 = tri.e1.map(f64::from);
        let e2 = tri.e2.map(f64::from);
        let n = cross(e1, e2);
        let len = dot(n, n).sqrt();
        let normal = n.map(|v| v / len);
        // The plane's intersection: exact up to f64 rounding for the triangle as stored.
        let w = [0, 1, 2].map(|k| a[k] - origin[k]);
        let t = dot(normal, w) / dot(normal, *dir);
        RayHit {
            t,
            face: self.face_ids[i],
            normal,
        }
    }
}

/// The nearest hit of a ray over all triangles of `surface` (f64 Moller-Trumbore, no
/// edge tolerance): the reference [`RayBvh::intersect`] is tested against.
///
/// # Errors
/// As [`RayBvh::new`].
pub fn intersect_brute<S: Surface + ?Sized>(
    surface: &S,
    origin: [f64; 3],
    dir: [f64; 3],
) -> Result<Option<(f64, u32)>, MetricsError> {
    validate(surface)?;
    let mut best: Option<(f64, u32)> = None;
    for (fi, f) in surface.faces().iter().enumerate() {
        let [a, b, c] = f.map(|i| surface.vertex(i as usize));
        let e1 = [0, 1, 2].map(|k| b[k] - a[k]);
        let e2 = [0, 1, 2].map(|k| c[k] - a[k]);
        let p = cross(dir, e2);
        let det = dot(e1, p);
        if det == 0.0 {
            continue;
        }
        let s = [0, 1, 2].map(|k| origin[k] - a[k]);
        let u = dot(s, p) / det;
        let q = cross(s, e1);
        let v = dot(dir, q) / det;
        let t = dot(e2, q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, fi as u32));
        }
    }
    Ok(best)
}

/// Entry distance of the ray into the box when it enters before `t_max` (0 when it
/// starts inside), else `None`.
#[inline]
fn slab(n: &Node, o: &[f32; 3], inv: &[f32; 3], t_max: f32) -> Option<f32> {
    let mut t0 = 0.0f32;
    let mut t1 = t_max;
    for k in 0..3 {
        let a = (n.lo[k] - o[k]) * inv[k];
        let b = (n.hi[k] - o[k]) * inv[k];
        let (near, far) = if a <= b { (a, b) } else { (b, a) };
        if near > t0 {
            t0 = near;
        }
        if far < t1 {
            t1 = far;
        }
    }
    (t0 <= t1).then_some(t0)
}

#[inline]
fn moller_trumbore(tri: &Tri, o: &[f32; 3], d: &[f32; 3]) -> Option<f32> {
    let p = cross32(*d, tri.e2);
    let det = dot32(tri.e1, p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = [o[0] - tri.a[0], o[1] - tri.a[1], o[2] - tri.a[2]];
    let u = dot32(s, p) * inv;
    if !(-EDGE_TOLERANCE..=1.0 + EDGE_TOLERANCE).contains(&u) {
        return None;
    }
    let q = cross32(s, tri.e1);
    let v = dot32(*d, q) * inv;
    if v < -EDGE_TOLERANCE || u + v > 1.0 + EDGE_TOLERANCE {
        return None;
    }
    let t = dot32(tri.e2, q) * inv;
    (t > 0.0).then_some(t)
}

/// A triangle's box and centroid (of the box) for the build.
#[derive(Debug, Clone, Copy)]
struct Prim {
    lo: [f32; 3],
    hi: [f32; 3],
    c: [f32; 3],
}

/// The nodes of the subtree over `order` (whose first entry is at `offset` in the full
/// order), with node indices local to the returned array; `order` is permuted so that
/// each leaf's triangles are contiguous.
fn build(prims: &[Prim], order: &mut [u32], offset: usize, depth: usize) -> Vec<Node> {
    let n = order.len();
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut clo = [f32::INFINITY; 3];
    let mut chi = [f32::NEG_INFINITY; 3];
    for &i in order.iter() {
        let p = &prims[i as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(p.lo[k]);
            hi[k] = hi[k].max(p.hi[k]);
            clo[k] = clo[k].min(p.c[k]);
            chi[k] = chi[k].max(p.c[k]);
        }
    }
    let leaf = Node {
        lo,
        hi,
        first: offset as u32,
        count: n as u32,
    };
    if n <= 2 {
        return vec![leaf];
    }
    let axis = (0..3)
        .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
        .unwrap_or(0);
    let extent = chi[axis] - clo[axis];
    let mid = if extent > 0.0 && depth < SAH_DEPTH {
        match sah_split(prims, order, axis, clo[axis], extent, &lo, &hi) {
            Split::Leaf if n <= MAX_LEAF => return vec![leaf],
            Split::At(m) => m,
            _ => median(prims, order, axis),
        }
    } else if n <= MAX_LEAF {
        return vec![leaf];
    } else {
        median(prims, order, axis)
    };
    let (left, right) = order.split_at_mut(mid);
    let (a, b) = if n >= PARALLEL_BUILD {
        parallel::join(
            || build(prims, left, offset, depth + 1),
            || build(prims, right, offset + mid, depth + 1),
        )
    } else {
        (
            build(prims, left, offset, depth + 1),
            build(prims, right, offset + mid, depth + 1),
        )
    };
    let mut nodes = Vec::with_capacity(1 + a.len() + b.len());
    nodes.push(Node {
        lo,
        hi,
        first: (1 + a.len()) as u32,
        count: 0,
    });
    append(&mut nodes, a);
    append(&mut nodes, b);
    nodes
}

enum Split {
    /// Partitioned: the left part is `order[..m]`.
    At(usize),
    /// A leaf is cheaper than any split.
    Leaf,
    /// Every centroid fell in one bin.
    Degenerate,
}

/// Chooses the cheapest of the bin-boundary planes by the surface area heuristic
/// (traversal cost 1, triangle cost 1) and partitions `order` at it.
fn sah_split(
    prims: &[Prim],
    order: &mut [u32],
    axis: usize,
    c0: f32,
    extent: f32,
    lo: &[f32; 3],
    hi: &[f32; 3],
) -> Split {
    let scale = BINS as f32 / extent;
    let bin_of = |p: &Prim| (((p.c[axis] - c0) * scale) as usize).min(BINS - 1);
    let mut count = [0usize; BINS];
    let mut blo = [[f32::INFINITY; 3]; BINS];
    let mut bhi = [[f32::NEG_INFINITY; 3]; BINS];
    for &i in order.iter() {
        let p = &prims[i as usize];
        let b = bin_of(p);
        count[b] += 1;
        for k in 0..3 {
            blo[b][k] = blo[b][k].min(p.lo[k]);
            bhi[b][k] = bhi[b][k].max(p.hi[k]);
        }
    }
    // Sweep from the right: area and count of bins b.. for each b.
    let mut right_area = [0.0f32; BINS];
    let mut right_count = [0usize; BINS];
    let (mut rlo, mut rhi, mut rc) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3], 0);
    for b in (1..BINS).rev() {
        grow(&mut rlo, &mut rhi, &blo[b], &bhi[b]);
        rc += count[b];
        right_area[b] = area(&rlo, &rhi);
        right_count[b] = rc;
    }
    let (mut llo, mut lhi, mut lc) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3], 0);
    let mut best = (f32::INFINITY, 0usize);
    for b in 1..BINS {
        grow(&mut llo, &mut lhi, &blo[b - 1], &bhi[b - 1]);
        lc += count[b - 1];
        if lc == 0 || right_count[b] == 0 {
            continue;
        }
        let cost = area(&llo, &lhi) * lc as f32 + right_area[b] * right_count[b] as f32;
        if cost < best.0 {
            best = (cost, b);
        }
    }
    if best.1 == 0 {
        return Split::Degenerate;
    }
    let n = order.len();
    let total = area(lo, hi);
    if total > 0.0 && 1.0 + best.0 / total >= n as f32 {
        return Split::Leaf;
    }
    // Stable in-place partition by bin, so the result depends only on the input order.
    let mut left: Vec<u32> = Vec::with_capacity(n);
    let mut right: Vec<u32> = Vec::with_capacity(n);
    for &i in order.iter() {
        if bin_of(&prims[i as usize]) < best.1 {
            left.push(i);
        } else {
            right.push(i);
        }
    }
    let m = left.len();
    order[..m].copy_from_slice(&left);
    order[m..].copy_from_slice(&right);
    Split::At(m)
}

/// Splits at the median centroid along `axis` (ties by index).
fn median(prims: &[Prim], order: &mut [u32], axis: usize) -> usize {
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        prims[a as usize].c[axis]
            .total_cmp(&prims[b as usize].c[axis])
            .then(a.cmp(&b))
    });
    mid
}

fn grow(lo: &mut [f32; 3], hi: &mut [f32; 3], blo: &[f32; 3], bhi: &[f32; 3]) {
    for k in 0..3 {
        lo[k] = lo[k].min(blo[k]);
        hi[k] = hi[k].max(bhi[k]);
    }
}

/// Half the surface area of a box (the constant factor does not matter); 0 when empty.
fn area(lo: &[f32; 3], hi: &[f32; 3]) -> f32 {
    let d = [0, 1, 2].map(|k| (hi[k] - lo[k]).max(0.0));
    d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::normalize;
    use crate::metrics::MeshView;
    use crate::random::Stream;

    /// A soup of `n` triangles of mixed sizes (a few large, some degenerate) in the unit
    /// cube.
    fn soup(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let r = Stream::new(seed, &[]);
        let mut v = Vec::new();
        let mut f = Vec::new();
        for i in 0..n {
            let c = [0, 1, 2].map(|k| r.unit((9 * i + k) as u64));
            let size = if i % 40 == 0 { 0.6 } else { 0.05 };
            let base = v.len() as u32;
            for j in 0..3 {
                v.push([0, 1, 2].map(|k| {
                    c[k] + size * (r.unit((9 * i + 3 + j * 2 + k) as u64 + 1000 * n as u64) - 0.5)
                }));
            }
            if i % 31 == 0 {
                f.push([base, base, base + 1]);
            } else {
                f.push([base, base + 1, base + 2]);
            }
        }
        (v, f)
    }

    #[test]
    fn matches_brute_force() {
        for seed in 0..3u64 {
            let (v, f) = soup(3000, seed);
            let view = MeshView::new(&v, &f);
            let bvh = RayBvh::new(&view).unwrap();
            let r = Stream::new(100 + seed, &[]);
            let mut hits = 0;
            for q in 0..400u64 {
                let o = [0, 1, 2].map(|k| -0.5 + 2.0 * r.unit(6 * q + k));
                let target = [0, 1, 2].map(|k| r.unit(6 * q + 3 + k));
                let d = normalize([0, 1, 2].map(|k| target[k] - o[k]));
                let fast = bvh.intersect(o, d, f64::INFINITY);
                let slow = intersect_brute(&view, o, d).unwrap();
                match (fast, slow) {
                    (Some(h), Some((t, face))) => {
                        hits += 1;
                        // The same triangle, or one hit at the same distance (edges).
                        assert!((h.t - t).abs() <= 1e-5 * t.max(1.0), "{q}: {} vs {t}", h.t);
                        if h.face != face {
                            let other = intersect_brute(
                                &MeshView::new(&v, &f[h.face as usize..h.face as usize + 1]),
                                o,
                                d,
                            )
                            .unwrap();
                            assert!(other.is_some_and(|(t2, _)| (t2 - t).abs() < 1e-5), "{q}");
                        }
                    }
                    (None, None) => {}
                    (a, b) => {
                        // Only a ray grazing an edge may disagree, within the tolerance.
                        let t = a.map(|h| h.t).or(b.map(|b| b.0)).unwrap();
                        let p = [0, 1, 2].map(|k| o[k] + t * d[k]);
                        let face = a.map(|h| h.face).or(b.map(|b| b.1)).unwrap();
                        let tri = f[face as usize].map(|i| v[i as usize]);
                        let dist = crate::metrics::point_triangle_distance(&p, &tri);
                        assert!(dist < 1e-5, "{q}: {a:?} vs {b:?}");
                    }
                }
            }
            assert!(hits > 200, "{hits}");
        }
    }

    /// An octahedron refined `levels` times and pushed onto the unit sphere.
    fn sphere(levels: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut v: Vec<[f64; 3]> = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut f: Vec<[u32; 3]> = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        for _ in 0..levels {
            let mut mid = std::collections::HashMap::new();
            let mut nf = Vec::new();
            for t in &f {
                let m: Vec<u32> = (0..3)
                    .map(|k| {
                        let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                        *mid.entry((a, b)).or_insert_with(|| {
                            let p =
                                normalize([0, 1, 2].map(|i| v[a as usize][i] + v[b as usize][i]));
                            v.push(p);
                            (v.len() - 1) as u32
                        })
                    })
                    .collect();
                nf.push([t[0], m[0], m[2]]);
                nf.push([m[0], t[1], m[1]]);
                nf.push([m[2], m[1], t[2]]);
                nf.push([m[0], m[1], m[2]]);
            }
            f = nf;
        }
        (v, f)
    }

    #[test]
    fn closed_sphere_does_not_leak_and_hits_are_on_it() {
        let (v, f) = sphere(5);
        let view = MeshView::new(&v, &f);
        let bvh = RayBvh::new(&view).unwrap();
        let r = Stream::new(3, &[]);
        // Rays from outside toward points inside always hit; rays from the centre too.
        for q in 0..5000u64 {
            let o = r.direction(q).map(|x| 3.0 * x);
            let target = r.direction(q + 10_000).map(|x| 0.5 * x);
            let d = normalize([0, 1, 2].map(|k| target[k] - o[k]));
            let h = bvh.intersect(o, d, f64::INFINITY).expect("leak");
            let p = [0, 1, 2].map(|k| o[k] + h.t * d[k]);
            let tri = f[h.face as usize].map(|i| v[i as usize]);
            assert!(crate::metrics::point_triangle_distance(&p, &tri) < 1e-6);
            // The first hit faces the ray.
            assert!(dot(h.normal, d) < 0.0);
            let inner = bvh.intersect([0.0; 3], r.direction(q + 20_000), f64::INFINITY);
            assert!(inner.is_some_and(|h| (h.t - 1.0).abs() < 0.01));
        }
        // A ray that stops short, and one pointing away, miss.
        assert!(bvh
            .intersect([3.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 1.5)
            .is_none());
        assert!(bvh
            .intersect([3.0, 0.0, 0.0], [1.0, 0.0, 0.0], f64::INFINITY)
            .is_none());
        // Axis-aligned rays (infinite inverse components) hit exactly.
        let h = bvh
            .intersect([0.0, 0.0, 5.0], [0.0, 0.0, -1.0], f64::INFINITY)
            .unwrap();
        assert!((h.t - 4.0).abs() < 1e-12, "{}", h.t);
    }

    #[test]
    fn same_tree_for_any_thread_count_and_empty_mesh() {
        let (v, f) = sphere(6);
        let view = MeshView::new(&v, &f);
        let a = RayBvh::new(&view).unwrap();
        let b = parallel::with_threads(1, || RayBvh::new(&view).unwrap());
        assert_eq!(a.face_ids, b.face_ids);
        assert_eq!(a.nodes.len(), b.nodes.len());
        let empty = RayBvh::new(&MeshView::<[f64; 3]>::new(&[], &[])).unwrap();
        assert!(empty.intersect([0.0; 3], [1.0, 0.0, 0.0], 1.0).is_none());
        assert_eq!(empty.num_faces(), 0);
        assert!(matches!(
            RayBvh::new(&MeshView::new(&v, &[[0, 1, 99_999]])),
            Err(MetricsError::FaceIndex { .. })
        ));
    }
}
