//! The global step: all poses at once from the pairwise alignments.
//!
//! Pulli, "Multiview registration for large data sets" (3DIM 1999), section 3: once a
//! pair is aligned, a set of its overlapping samples and the positions they take after
//! the alignment stand for the pair ("virtual point pairs": a sample `p` attached to
//! range map `a`, and the point `q` attached to `b` where `p` belongs). The poses of
//! all range maps are then found together, with some poses held fixed. Pulli minimises
//! the point-to-point distances `|G_a p - G_b q|`; we minimise their components along
//! the surface normal at `q`, `sum (n . (G_a p - G_b q))^2`, the point-to-plane form
//! of the same problem: the pairwise ICP determines a pair's sliding along its surfaces
//! only weakly (that is the point of point-to-plane matching), and the point-to-point
//! form would hold every pair to its arbitrary sliding; with the normal component
//! only, the sliding of each range map is set by all its pairs together. A small
//! damping keeps directions that no pair constrains at rest. Gauss-Newton on the rotation vectors and
//! translations of the free range maps, linearised about the set's centroid so that
//! rotations and translations are on one scale. Each iteration is a dense symmetric
//! system of 6 unknowns per free range map, solved by Cholesky: about a second for
//! 500 range maps, so a campaign of thousands would want a sparse solver here.

use super::icp::STABLE;
use super::surface::Motion;
use crate::linalg::{cross, dot, rotation_from_vector, solve_truncated, sub};

/// The virtual point pairs of one aligned pair: `G_a pa[k]` should meet `G_b pb[k]`.
#[derive(Debug, Clone, Default)]
pub struct PointPairs {
    /// The range map the `pa` points are attached to.
    pub a: usize,
    /// The range map the `pb` points are attached to.
    pub b: usize,
    /// Points of `a` (stored frame).
    pub pa: Vec<[f64; 3]>,
    /// Where they belong, attached to `b`.
    pub pb: Vec<[f64; 3]>,
    /// Unit surface normals at `pb`, attached to `b`.
    pub nb: Vec<[f64; 3]>,
    /// Weight of each point pair (a pair's points stand for all its matches: the
    /// matches per point kept, so that a large overlap counts more than a sliver).
    pub weight: f64,
}

/// The motions of `n` range maps (the identity for those `held`) that bring the point
/// pairs together along their normals in the least-squares sense, after at most `iterations` Gauss-Newton
/// steps. Every free range map must be linked to a held one through the pairs, or its
/// pose is undetermined: `None` then (and when the system is zero). Directions that
/// the pairs leave undetermined get no motion.
pub fn solve_poses(
    n: usize,
    pairs: &[PointPairs],
    held: &[bool],
    iterations: usize,
) -> Option<Vec<Motion>> {
    let mut col = vec![usize::MAX; n];
    let mut free = 0;
    for k in 0..n {
        if !held[k] {
            col[k] = free;
            free += 1;
        }
    }
    let mut g = vec![Motion::identity(); n];
    if free == 0 {
        return Some(g);
    }
    let mut linked = vec![false; n];
    for p in pairs.iter().filter(|p| !p.pa.is_empty()) {
        linked[p.a] = true;
        linked[p.b] = true;
    }
    if (0..n).any(|k| !held[k] && !linked[k]) {
        return None;
    }
    // The centroid of all points: the centre of the linearised rotations.
    let mut centre = [0.0; 3];
    let mut count = 0.0;
    for p in pairs {
        for x in p.pa.iter().chain(&p.pb) {
            for k in 0..3 {
                centre[k] += x[k];
            }
            count += 1.0;
        }
    }
    if count == 0.0 {
        return None;
    }
    let centre = centre.map(|v| v / count);
    // Rotations scaled by the RMS distance of the points from the centre, so that the
    // unknowns are on one scale for the truncated solve.
    let mut arm2 = 0.0;
    for p in pairs {
        for x in p.pa.iter().chain(&p.pb) {
            arm2 += (0..3).map(|k| (x[k] - centre[k]).powi(2)).sum::<f64>();
        }
    }
    let scale = (arm2 / count).sqrt().max(f64::MIN_POSITIVE);
    let dim = 6 * free;
    for _ in 0..iterations {
        let mut h = vec![0.0f64; dim * dim];
        let mut rhs = vec![0.0f64; dim];
        for p in pairs {
            let (ca, cb) = (col[p.a], col[p.b]);
            for ((xa, xb), nb) in p.pa.iter().zip(&p.pb).zip(&p.nb) {
                let ya = g[p.a].apply(*xa);
                let yb = g[p.b].apply(*xb);
                let n = g[p.b].rotate(*nb);
                let e = dot(n, sub(ya, yb));
                // e(d) = e + J_a d_a + J_b d_b with n . (w x (y - c)) = w . ((y - c) x n).
                let ra = cross(sub(ya, centre), n).map(|v| v / scale);
                let rb = cross(sub(yb, centre), n).map(|v| v / scale);
                let mut blocks: Vec<(usize, [f64; 6])> = Vec::with_capacity(2);
                if ca != usize::MAX {
                    blocks.push((ca, [ra[0], ra[1], ra[2], n[0], n[1], n[2]]));
                }
                if cb != usize::MAX {
                    blocks.push((cb, [-rb[0], -rb[1], -rb[2], -n[0], -n[1], -n[2]]));
                }
                for &(ci, ji) in &blocks {
                    for p6 in 0..6 {
                        let gi = 6 * ci + p6;
                        rhs[gi] -= p.weight * ji[p6] * e;
                        for &(cj, jj) in &blocks {
                            for q6 in 0..6 {
                                h[(gi) * dim + 6 * cj + q6] += p.weight * ji[p6] * jj[q6];
                            }
                        }
                    }
                }
            }
        }
        // Directions no pair constrains (a range map that sees only one face of a box
        // sliding along it) are left where they are: the minimum-norm solution.
        let (mut d, _) = solve_truncated(&h, &rhs, STABLE)?;
        for k in 0..free {
            for j in 0..3 {
                d[6 * k + j] /= scale;
            }
        }
        let mut step: f64 = 0.0;
        for k in 0..n {
            if col[k] == usize::MAX {
                continue;
            }
            let o = 6 * col[k];
            let w = [d[o], d[o + 1], d[o + 2]];
            let t = [d[o + 3], d[o + 4], d[o + 5]];
            step = step.max(w.iter().chain(&t).fold(0.0f64, |m, v| m.max(v.abs())));
            g[k] = Motion::about(rotation_from_vector(w), centre, t).after(&g[k]);
        }
        if step < 1e-12 {
            break;
        }
    }
    Some(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::distance;

    /// Three range maps on a ring, each pair's points related by a known motion: the
    /// solve recovers the motions that undo them, with the first held.
    #[test]
    fn recovers_known_motions_and_holds_the_fixed_pose() {
        let truth = [
            Motion::identity(),
            Motion::about(
                rotation_from_vector([0.01, -0.02, 0.005]),
                [0.1, 0.0, 0.0],
                [0.003, 0.0, -0.002],
            ),
            Motion::about(
                rotation_from_vector([-0.004, 0.01, 0.02]),
                [0.0, 0.2, 0.0],
                [0.0, 0.004, 0.001],
            ),
        ];
        // Points of map k sit at truth[k]^-1 of where they belong; build pairs where both
        // sides are the same world point seen through each map's error.
        let world: Vec<[f64; 3]> = (0..50)
            .map(|i| {
                let t = i as f64 * 0.37;
                [t.cos() * 0.1, t.sin() * 0.1, (i % 7) as f64 * 0.01]
            })
            .collect();
        let inv = |m: &Motion| {
            // r^T (x - t)
            let rt = [0, 1, 2].map(|i| [0, 1, 2].map(|j| m.r[j][i]));
            let mt = Motion { r: rt, t: [0.0; 3] };
            let t = mt.apply(m.t);
            Motion {
                r: rt,
                t: t.map(|v| -v),
            }
        };
        let seen = |k: usize, x: [f64; 3]| inv(&truth[k]).apply(x);
        let mut pairs = Vec::new();
        // Normals in every direction (as on a curved surface), seen by b.
        let normals: Vec<[f64; 3]> = (0..world.len())
            .map(|i| {
                let (t, z) = (
                    i as f64 * 2.4,
                    1.0 - 2.0 * (i as f64 + 0.5) / world.len() as f64,
                );
                let r = (1.0 - z * z).sqrt();
                [r * t.cos(), r * t.sin(), z]
            })
            .collect();
        for (a, b) in [(0, 1), (1, 2), (0, 2)] {
            pairs.push(PointPairs {
                a,
                b,
                pa: world.iter().map(|x| seen(a, *x)).collect(),
                pb: world.iter().map(|x| seen(b, *x)).collect(),
                nb: normals.iter().map(|v| inv(&truth[b]).rotate(*v)).collect(),
                weight: 1.0,
            });
        }
        let g = solve_poses(3, &pairs, &[true, false, false], 30).unwrap();
        assert_eq!(g[0], Motion::identity());
        for k in 1..3 {
            for x in &world {
                let y = g[k].apply(seen(k, *x));
                assert!(distance(y, *x) < 1e-7, "map {k}: {}", distance(y, *x));
            }
        }
        // A free map with no pair: undetermined.
        assert!(solve_poses(4, &pairs, &[true, false, false, false], 3).is_none());
    }
}
