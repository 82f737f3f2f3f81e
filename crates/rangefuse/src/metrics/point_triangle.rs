//! Closest point and distance from a point to a triangle (f64), exact up to rounding
//! and robust for degenerate (zero-area) and sliver triangles.
//!
//! The method: when the point's projection on the triangle's plane falls inside the
//! triangle, that projection is the closest point; otherwise the closest point is on the
//! boundary, on one of the edges whose line separates the projection from the triangle
//! (for a convex polygon the nearest boundary point lies on such an edge). The inside
//! test uses the signs of `n . (e x (p - v))`, formed from cross products of edge
//! vectors. This avoids the barycentric Voronoi-region tests of Ericson (*Real-Time
//! Collision Detection*, 2005, section 5.1.5), whose Lagrange-identity form
//! `|ab|^2 |ac|^2 - (ab . ac)^2` cancels catastrophically: for triangles thinner than
//! about 1e-8 of their size it can misplace the closest point by the size of the
//! triangle.
//!
//! Accuracy (`eps` is `f64::EPSILON`). The computed normal of a thin triangle (height `h` over its longest edge
//! `l`) is tilted by up to about `eps l / h`, which moves the plane distance of a
//! projection inside it by up to `eps l^2 / h`; treating the triangle as its three
//! edges instead errs by at most `h`, since every point of it lies within `h` of them.
//! The two balance at `h = sqrt(eps) l`: a triangle with `|ab x ac| <= sqrt(eps) l^2`
//! (zero-area ones included) is handled as its edges (segments, or a point), any other
//! by its plane. The error is thus below about `1.5e-8 l` for slivers, and a few units
//! in the last place of `l` and `|p - a|` for well-shaped triangles. (A wrong sign
//! near an edge's line costs only about `eps |p - a|`: both sides agree there.) Both
//! regimes are tested: against dense sampling of the triangle, and for slivers of
//! every thickness down to 0 against the distance to their edges, with queries on,
//! beside and beyond them, where the barycentric form and an unguarded projection err
//! by up to the size of the triangle.
//!
//! All coordinates are in the same (world) units; distances are in those units.

use crate::linalg::{cross, dot, sub};

/// The closest point of a triangle to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleClosest {
    /// The closest point on the triangle (world units).
    pub point: [f64; 3],
    /// Squared distance from the query to `point` (world units squared).
    pub distance_squared: f64,
}

/// Closest point to `p` on the segment from `a` to `b` (a point when `a == b`).
pub fn closest_point_segment(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    let (p, a, b) = (*p, *a, *b);
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    if len2 <= 0.0 {
        return a;
    }
    let t = (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0);
    [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]]
}

/// Closest point to `p` on the triangle `tri` (three vertices, any orientation, possibly
/// degenerate) and its squared distance. See the module docs for the accuracy.
pub fn closest_point_triangle(p: &[f64; 3], tri: &[[f64; 3]; 3]) -> TriangleClosest {
    let [a, b, c] = *tri;
    let edges = [sub(b, a), sub(c, b), sub(a, c)];
    let n = cross(edges[0], sub(c, a));
    let n2 = dot(n, n);
    let longest2 = edges.iter().map(|&e| dot(e, e)).fold(0.0, f64::max);
    // |n| <= sqrt(eps) l^2, a zero or overflowed normal included: only the edges (see
    // the module docs).
    let flat = n2 <= f64::EPSILON * longest2 * longest2 || !n2.is_finite();
    let mut outside = [true; 3];
    if !flat {
        for k in 0..3 {
            outside[k] = dot(n, cross(edges[k], sub(*p, tri[k]))) < 0.0;
        }
        if !outside.iter().any(|&o| o) {
            // Inside: the projection on the plane.
            let h = dot(n, sub(*p, a));
            let s = h / n2;
            return TriangleClosest {
                point: [p[0] - s * n[0], p[1] - s * n[1], p[2] - s * n[2]],
                distance_squared: h * s,
            };
        }
    }
    let mut best = TriangleClosest {
        point: a,
        distance_squared: f64::INFINITY,
    };
    for k in 0..3 {
        if !outside[k] {
            continue;
        }
        let q = closest_point_segment(p, &tri[k], &tri[(k + 1) % 3]);
        let d = sub(*p, q);
        let d2 = dot(d, d);
        if d2 < best.distance_squared {
            best = TriangleClosest {
                point: q,
                distance_squared: d2,
            };
        }
    }
    best
}

/// Squared distance from `p` to the triangle `tri` (world units squared).
pub fn point_triangle_distance_squared(p: &[f64; 3], tri: &[[f64; 3]; 3]) -> f64 {
    closest_point_triangle(p, tri).distance_squared
}

/// Distance from `p` to the triangle `tri` (world units).
pub fn point_triangle_distance(p: &[f64; 3], tri: &[[f64; 3]; 3]) -> f64 {
    point_triangle_distance_squared(p, tri).sqrt()
}

#[cfg(test)]
mod tests {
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
        fn point(&mut self, scale: f64) -> [f64; 3] {
            [0, 1, 2].map(|_| (self.next() * 2.0 - 1.0) * scale)
        }
    }

    fn lerp(a: &[f64; 3], b: &[f64; 3], t: f64) -> [f64; 3] {
        [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]))
    }

    /// Minimum distance over a barycentric grid of `m` steps per edge, and the largest
    /// distance from any point of the triangle to its nearest grid point (bounded by the
    /// longest edge over `m`).
    fn sampled(p: &[f64; 3], tri: &[[f64; 3]; 3], m: usize) -> (f64, f64) {
        let mut best = f64::INFINITY;
        for i in 0..=m {
            for j in 0..=(m - i) {
                let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                let w = 1.0 - u - v;
                let q = [0, 1, 2].map(|k| u * tri[0][k] + v * tri[1][k] + w * tri[2][k]);
                best = best.min(dot(sub(*p, q), sub(*p, q)).sqrt());
            }
        }
        let longest = (0..3)
            .map(|k| {
                let e = sub(tri[(k + 1) % 3], tri[k]);
                dot(e, e).sqrt()
            })
            .fold(0.0, f64::max);
        (best, longest / m as f64)
    }

    /// Triangles of every shape: random, thin slivers, needles, collinear, with a
    /// repeated vertex, a single point.
    fn triangles(rng: &mut Rng) -> Vec<[[f64; 3]; 3]> {
        let mut out = Vec::new();
        for _ in 0..12 {
            out.push([rng.point(1.0), rng.point(1.0), rng.point(1.0)]);
        }
        for flat in [1e-3, 1e-6, 1e-9, 1e-12, 0.0] {
            let (a, b) = (rng.point(1.0), rng.point(1.0));
            let off = rng.point(flat);
            let c = lerp(&a, &b, rng.next());
            out.push([a, b, [c[0] + off[0], c[1] + off[1], c[2] + off[2]]]);
            // Apex beyond the segment: an obtuse sliver.
            let d = lerp(&a, &b, 1.0 + rng.next());
            out.push([a, [d[0] + off[0], d[1] + off[1], d[2] + off[2]], b]);
        }
        let (a, b) = (rng.point(1.0), rng.point(1.0));
        out.push([a, a, b]);
        out.push([a, b, b]);
        out.push([a, a, a]);
        // A needle: one edge 1e-9 long.
        let e = rng.point(1e-9);
        out.push([a, [a[0] + e[0], a[1] + e[1], a[2] + e[2]], b]);
        out
    }

    #[test]
    fn matches_dense_sampling() {
        let mut rng = Rng(17);
        let m = 300;
        for tri in triangles(&mut rng) {
            for qi in 0..12 {
                // Near points, points near the plane, far points.
                let scale = [0.05, 0.5, 3.0][qi % 3];
                let base = lerp(&tri[0], &tri[1], rng.next() * 1.4 - 0.2);
                let off = rng.point(scale);
                let p = [0, 1, 2].map(|k| base[k] + off[k]);
                let exact = closest_point_triangle(&p, &tri);
                let d = exact.distance_squared.sqrt();
                let (ds, gap) = sampled(&p, &tri, m);
                // No sample of the triangle is nearer than the exact distance (up to the
                // documented 1.5e-8 of the longest edge for slivers) ...
                let slack = 1.5e-8 * gap * m as f64 + 1e-12;
                assert!(d <= ds + slack, "{tri:?} {p:?}: {d} > sampled {ds}");
                // ... and the sampling cannot miss it by more than its spacing.
                assert!(ds - d <= gap + 1e-12, "{tri:?} {p:?}: {d} << sampled {ds}");
                // The point reported is at the distance reported.
                let back = dot(sub(p, exact.point), sub(p, exact.point));
                assert!((back - exact.distance_squared).abs() <= 1e-12 * back.max(1e-12));
            }
        }
    }

    /// Distance to the nearest of the three edges.
    fn edges_distance(p: &[f64; 3], tri: &[[f64; 3]; 3]) -> f64 {
        (0..3)
            .map(|k| {
                let q = closest_point_segment(p, &tri[k], &tri[(k + 1) % 3]);
                dot(sub(*p, q), sub(*p, q)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn slivers_match_their_edges() {
        // A triangle of thickness h (apex within h of the base) is within h of its
        // edges: the exact distance lies in [edges - h, edges].
        let mut rng = Rng(23);
        for h in [1e-4, 1e-6, 1e-8, 1e-9, 1e-10, 1e-12, 1e-14, 0.0] {
            for i in 0..2000 {
                let (a, b) = (rng.point(1.0), rng.point(1.0));
                let (t, u) = (rng.next(), rng.next());
                let off = rng.point(h / 2.0);
                let c = [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]) + off[k]);
                // On the sliver, beside it and beyond its ends, near and far.
                let near = rng.point([0.0, 5e-4, 0.5][i % 3]);
                let u = u * 2.0 - 0.5;
                let p = [0, 1, 2].map(|k| a[k] + u * (b[k] - a[k]) + near[k]);
                let tri = [a, b, c];
                let d = point_triangle_distance(&p, &tri);
                let de = edges_distance(&p, &tri);
                // The documented error: eps l^2 / h through the plane, below
                // sqrt(eps) l through the edges.
                let len = |x: &[f64; 3], y: &[f64; 3]| dot(sub(*x, *y), sub(*x, *y)).sqrt();
                let l = len(&a, &b).max(len(&b, &c)).max(len(&c, &a));
                let n = cross(sub(b, a), sub(c, a));
                let height = dot(n, n).sqrt() / l;
                let tol = 1e-15 + 4.0 * f64::EPSILON * l * l / height.max(f64::EPSILON.sqrt() * l);
                assert!(d <= de + tol, "h {h}: {d} > edges {de}");
                assert!(d >= de - h - tol, "h {h}: {d} << edges {de}");
            }
        }
    }

    #[test]
    fn known_cases() {
        let tri = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        // Above the interior, on either side.
        let c = closest_point_triangle(&[0.5, 0.5, 3.0], &tri);
        assert_eq!(c.point, [0.5, 0.5, 0.0]);
        assert_eq!(c.distance_squared, 9.0);
        assert_eq!(point_triangle_distance(&[0.5, 0.5, -3.0], &tri), 3.0);
        // On the triangle.
        assert_eq!(point_triangle_distance(&[0.25, 1.0, 0.0], &tri), 0.0);
        // Vertex regions.
        assert_eq!(
            closest_point_triangle(&[-1.0, -1.0, 0.0], &tri).point,
            tri[0]
        );
        assert_eq!(
            closest_point_triangle(&[3.0, -1.0, 1.0], &tri).point,
            tri[1]
        );
        assert_eq!(
            closest_point_triangle(&[-1.0, 5.0, 0.0], &tri).point,
            tri[2]
        );
        // Edge regions.
        assert_eq!(
            closest_point_triangle(&[1.0, -1.0, 0.0], &tri).point,
            [1.0, 0.0, 0.0]
        );
        assert_eq!(
            closest_point_triangle(&[2.0, 2.0, 0.0], &tri).point,
            [1.0, 1.0, 0.0]
        );
        // Orientation does not matter.
        let flipped = [tri[0], tri[2], tri[1]];
        assert_eq!(
            point_triangle_distance(&[2.0, 2.0, 0.0], &flipped),
            2f64.sqrt()
        );
        // Degenerate: a segment and a point.
        let seg = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(point_triangle_distance(&[1.5, 0.0, 4.0], &seg), 4.0);
        assert_eq!(point_triangle_distance(&[3.0, 0.0, 0.0], &seg), 1.0);
        let pt = [[1.0, 1.0, 1.0]; 3];
        assert_eq!(point_triangle_distance(&[1.0, 1.0, 3.0], &pt), 2.0);
        assert_eq!(
            closest_point_segment(&[5.0, 5.0, 5.0], &[1.0; 3], &[1.0; 3]),
            [1.0; 3]
        );
    }

    #[test]
    fn far_from_origin() {
        // Georeferenced coordinates: a 1 m triangle 10^6 m away.
        let o = [4.0e6, -3.0e6, 1.0e5];
        let tri = [o, [o[0] + 1.0, o[1], o[2]], [o[0], o[1] + 1.0, o[2]]];
        let p = [o[0] + 0.25, o[1] + 0.25, o[2] + 1e-4];
        assert!((point_triangle_distance(&p, &tri) - 1e-4).abs() < 1e-9);
    }
}
