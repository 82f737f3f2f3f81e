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
//! only, the sliding of each range map is set by all its pairs together.
//!
//! Gauss-Newton on the rotation vectors and translations of the free range maps, each
//! range map turning about its own centre (the centroid of its points in the pairs,
//! carried by its pose) and its rotation scaled by its points' RMS distance from that
//! centre, so that rotations and translations are on one scale. (One centre for the
//! whole set, as before, made a range map's turning about its own position a
//! combination of a rotation and a large translation, as weak as the set is wide
//! against the range map: below the cut-off for a set of more than a few range maps.)
//!
//! Each iteration's normal equations `H d = g` have 6 unknowns per free range map: a
//! 6x6 block per free range map on the diagonal, and a 6x6 block per pair of two free
//! range maps off it; nothing else. They are solved by a sparse Cholesky factorisation
//! ([`crate::linalg::BlockSystem`], faer's supernodal Cholesky after an approximate
//! minimum degree ordering), its symbolic part made once per solve: the cost follows
//! the overlaps' graph, not the cube of the number of range maps (0.19 s for 8
//! iterations on a grid of 1,000 range maps, 0.84 s for 3,000, where the dense
//! truncated eigen-solve took 0.9 s for 100 and 25 s for 300; `docs/design.md`
//! section 5.1, `bench/pose_graph.sh`).
//!
//! Directions that no pair constrains (a range map that sees only one face of a box
//! sliding along it, a cylinder turning about its axis) make `H` singular or nearly so;
//! a sparse factorisation cannot truncate them as the dense eigen-solve did, so they
//! are damped instead: each iteration solves `(H + D) d = g` with `D` block diagonal
//! (Levenberg-Marquardt about the current poses, so the damping changes the path, not
//! the minimum). The rule, per free range map `k`, with `H_kk` its diagonal block (its
//! stiffness with every other range map held), `l_max` the largest eigenvalue of
//! `H_kk` and `STABLE` = 1e-3 the cut-off of the pairwise ICP's truncated solve,
//! in `H_kk`'s eigenbasis:
//!
//! - an eigenvector of eigenvalue `l <= STABLE l_max` (a direction the range map's own
//!   pairs do not constrain) gets `l_max`: it takes at most the fraction
//!   `l / (l + l_max) < STABLE` of its Gauss-Newton step, so stays at rest to first
//!   order (the truncated solve gave it none);
//! - the others get `FLOOR l_max` (1e-9, against round-off only) when the range map is
//!   *anchored*: tied to a held range map through pairs each of which determines all 6
//!   directions of its range map `a` (its own `H_aa` passes the same `STABLE` test).
//!   Then `H` is positive definite on those directions and they are solved fully: the
//!   turning of a whole grid of range maps about the held one, whose stiffness is the
//!   held range map's pairs spread over all the others (a fraction of `l_max` that
//!   falls with the set's size), comes back in a few iterations, where a cut-off
//!   relative to the largest eigenvalue (the dense solve's) dropped it from 9 range
//!   maps on;
//! - a range map that is not anchored (a group of range maps tied to the held ones
//!   only through pairs that leave a direction free, which the group as a whole may
//!   then slide along) gets `STABLE l_max` on those directions: Tikhonov's filter
//!   factor `l / (l + STABLE l_max)`, the smooth form of the truncation at `STABLE`,
//!   so a direction the group leaves free moves by at most `g / (STABLE l_max)`.
//!
//! A free range map whose block is zero (its points carry no weight) gets the identity
//! and stays where it is. `H + D` is positive definite by construction, so the
//! Cholesky factorisation needs no pivoting; a system that is not (a value not finite)
//! gives `None`. The dense solver is kept as the reference ([`solve_poses_dense`]).

use super::icp::STABLE;
use super::surface::Motion;
use crate::linalg::{
    cross, dot, rotation_from_vector, solve_truncated, sub, symmetric_eigen, BlockSystem,
};
use rayon::prelude::*;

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
/// pairs together along their normals in the least-squares sense, after at most
/// `iterations` Gauss-Newton steps, each solved by a sparse Cholesky factorisation of
/// the damped normal equations (module docs). `held`: `n` flags. Every free range map
/// must be linked to a held one through the pairs, or its pose is undetermined: `None`
/// then (and when the system is zero or not finite). Directions that the pairs leave
/// undetermined get no motion to first order in `STABLE` (module docs).
pub fn solve_poses(
    n: usize,
    pairs: &[PointPairs],
    held: &[bool],
    iterations: usize,
) -> Option<Vec<Motion>> {
    let graph = Graph::new(n, pairs, held)?;
    let links: Vec<(usize, usize)> = pairs
        .iter()
        .filter(|p| !p.pa.is_empty())
        .filter_map(|p| {
            let (ca, cb) = (graph.col[p.a], graph.col[p.b]);
            (ca != HELD && cb != HELD && ca != cb).then_some((ca, cb))
        })
        .collect();
    let mut system = BlockSystem::<6>::new(graph.free, &links);
    graph.iterate(pairs, iterations, |blocks| {
        system.clear();
        let mut rhs = vec![0.0; 6 * graph.free];
        // The diagonal blocks first, for the damping.
        let mut diag = vec![[[0.0; 6]; 6]; graph.free];
        let mut stiff = false;
        for b in blocks {
            for (c, m, g) in [(b.ca, &b.aa, &b.ga), (b.cb, &b.bb, &b.gb)] {
                if c != HELD {
                    add_block(&mut diag[c], m);
                    for k in 0..6 {
                        rhs[6 * c + k] += g[k];
                    }
                }
            }
            if b.ca != HELD && b.cb != HELD {
                if b.ca == b.cb {
                    // A range map paired with itself: both cross terms on its diagonal.
                    let mut sym = b.ab;
                    for r in 0..6 {
                        for c in 0..6 {
                            sym[r][c] += b.ab[c][r];
                        }
                    }
                    add_block(&mut diag[b.ca], &sym);
                } else {
                    system.add(b.ca, b.cb, &b.ab);
                }
            }
        }
        let anchored = anchored(&graph, blocks)?;
        for (k, m) in diag.iter_mut().enumerate() {
            let (values, vectors) = symmetric_eigen(&m.concat())?;
            let top = values[5];
            stiff |= top > 0.0;
            // The damping D_k of the module docs, in the block's eigenbasis.
            for (l, v) in values.iter().zip(&vectors) {
                let mu = if top <= 0.0 {
                    1.0
                } else if *l <= STABLE * top {
                    top
                } else if anchored[k] {
                    FLOOR * top
                } else {
                    STABLE * top
                };
                for r in 0..6 {
                    for c in 0..6 {
                        m[r][c] += mu * v[r] * v[c];
                    }
                }
            }
            system.add(k, k, m);
        }
        if !stiff {
            return None;
        }
        system.solve(&rhs)
    })
}

/// The reference for [`solve_poses`]: the same Gauss-Newton iterations with each
/// step's normal equations assembled dense (`(6 f)^2` values for `f` free range maps)
/// and solved by a truncated eigen-decomposition (directions whose eigenvalue is below
/// `STABLE` times the largest are left out: the minimum-norm step), the solver
/// `solve_poses` had before its sparse one. Costs `O((6 f)^3)` per iteration, about
/// 0.1 s for 100 range maps, 3 s for 300 and some minutes for 1,000; its cut-off,
/// relative to the whole system, also leaves out the weak but determined turning of a
/// large set about the held range map (module docs). Kept for tests and benchmarks.
pub fn solve_poses_dense(
    n: usize,
    pairs: &[PointPairs],
    held: &[bool],
    iterations: usize,
) -> Option<Vec<Motion>> {
    let graph = Graph::new(n, pairs, held)?;
    let dim = 6 * graph.free;
    graph.iterate(pairs, iterations, |blocks| {
        let mut h = vec![0.0f64; dim * dim];
        let mut rhs = vec![0.0f64; dim];
        let mut put = |r: usize, c: usize, m: &[[f64; 6]; 6]| {
            for i in 0..6 {
                for j in 0..6 {
                    h[(6 * r + i) * dim + 6 * c + j] += m[i][j];
                }
            }
        };
        for b in blocks {
            if b.ca != HELD {
                put(b.ca, b.ca, &b.aa);
            }
            if b.cb != HELD {
                put(b.cb, b.cb, &b.bb);
            }
            if b.ca != HELD && b.cb != HELD {
                put(b.ca, b.cb, &b.ab);
                let t: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| b.ab[j][i]));
                put(b.cb, b.ca, &t);
            }
            for (c, g) in [(b.ca, &b.ga), (b.cb, &b.gb)] {
                if c != HELD {
                    for k in 0..6 {
                        rhs[6 * c + k] += g[k];
                    }
                }
            }
        }
        // Directions no pair constrains are left where they are: the minimum-norm step.
        solve_truncated(&h, &rhs, STABLE).map(|(d, _)| d)
    })
}

/// The column block of a range map held fixed.
const HELD: usize = usize::MAX;

/// The damping of the directions that are solved (module docs), relative to the
/// range map's stiffest direction: only enough to keep the factorisation away from
/// round-off.
const FLOOR: f64 = 1e-9;

/// For each free column block: whether its range map is tied to a held one through a
/// path of pairs each of which determines all 6 directions of its range map `a` (the
/// pair's own stiffness `H_aa` has no eigenvalue below `STABLE` times its largest, the
/// test the pairwise ICP applies). `None` when a block is not finite.
fn anchored(graph: &Graph, blocks: &[PairBlocks]) -> Option<Vec<bool>> {
    let mut firm: Vec<Vec<usize>> = vec![Vec::new(); graph.n];
    for b in blocks {
        let (values, _) = symmetric_eigen(&b.aa.concat())?;
        if values[5] > 0.0 && values[0] > STABLE * values[5] {
            firm[b.a].push(b.b);
            firm[b.b].push(b.a);
        }
    }
    let mut reached: Vec<bool> = graph.col.iter().map(|&c| c == HELD).collect();
    let mut stack: Vec<usize> = (0..graph.n).filter(|&k| reached[k]).collect();
    while let Some(k) = stack.pop() {
        for &j in &firm[k] {
            if !reached[j] {
                reached[j] = true;
                stack.push(j);
            }
        }
    }
    let mut out = vec![false; graph.free];
    for k in 0..graph.n {
        if graph.col[k] != HELD {
            out[graph.col[k]] = reached[k];
        }
    }
    Some(out)
}

/// `m += a` for 6x6 blocks.
fn add_block(m: &mut [[f64; 6]; 6], a: &[[f64; 6]; 6]) {
    for r in 0..6 {
        for c in 0..6 {
            m[r][c] += a[r][c];
        }
    }
}

/// One pair's share of the normal equations at the current poses: `H_aa`, `H_ab`,
/// `H_bb` and the right-hand sides `g_a`, `g_b` (scaled unknowns: rotation times the
/// arm, then translation), for the pair's free column blocks `ca`, `cb` (`HELD` for a
/// held range map, whose blocks are then not used).
struct PairBlocks {
    a: usize,
    b: usize,
    ca: usize,
    cb: usize,
    aa: [[f64; 6]; 6],
    ab: [[f64; 6]; 6],
    bb: [[f64; 6]; 6],
    ga: [f64; 6],
    gb: [f64; 6],
}

/// The free range maps' numbering and each range map's linearisation centre and scale.
struct Graph {
    n: usize,
    /// Column block of each range map, `HELD` for the held ones.
    col: Vec<usize>,
    free: usize,
    /// Centroid of each range map's points in the pairs (stored frame): the centre of
    /// its linearised rotation, carried along by its pose.
    centre: Vec<[f64; 3]>,
    /// RMS distance of those points from it: the arm that puts the range map's
    /// rotation on the scale of its translation.
    scale: Vec<f64>,
}

impl Graph {
    /// `None` when a free range map has no pair, or there are no points.
    fn new(n: usize, pairs: &[PointPairs], held: &[bool]) -> Option<Self> {
        let mut col = vec![HELD; n];
        let mut free = 0;
        for k in 0..n {
            if !held[k] {
                col[k] = free;
                free += 1;
            }
        }
        // Each range map's points: `pa` for `a`, `pb` for `b`.
        let mut sum = vec![[0.0f64; 3]; n];
        let mut count = vec![0usize; n];
        let mut total = 0;
        for p in pairs {
            for (k, pts) in [(p.a, &p.pa), (p.b, &p.pb)] {
                for x in pts {
                    for c in 0..3 {
                        sum[k][c] += x[c];
                    }
                }
                count[k] += pts.len();
                total += pts.len();
            }
        }
        if free > 0 && (total == 0 || (0..n).any(|k| !held[k] && count[k] == 0)) {
            return None;
        }
        let centre: Vec<[f64; 3]> = (0..n)
            .map(|k| sum[k].map(|v| v / count[k].max(1) as f64))
            .collect();
        let mut arm2 = vec![0.0f64; n];
        for p in pairs {
            for (k, pts) in [(p.a, &p.pa), (p.b, &p.pb)] {
                for x in pts {
                    arm2[k] += (0..3).map(|c| (x[c] - centre[k][c]).powi(2)).sum::<f64>();
                }
            }
        }
        // A range map whose points all coincide still gets a positive arm; one whose
        // points are spread around the centre gets theirs.
        let scale: Vec<f64> = (0..n)
            .map(|k| {
                (arm2[k] / count[k].max(1) as f64)
                    .sqrt()
                    .max(f64::MIN_POSITIVE)
            })
            .collect();
        Some(Self {
            n,
            col,
            free,
            centre,
            scale,
        })
    }

    /// One pair's blocks at the poses `g`, the range maps' centres there `centre`.
    fn pair_blocks(&self, p: &PointPairs, g: &[Motion], centre: &[[f64; 3]]) -> PairBlocks {
        let (ca, cb) = (self.col[p.a], self.col[p.b]);
        let mut out = PairBlocks {
            a: p.a,
            b: p.b,
            ca,
            cb,
            aa: [[0.0; 6]; 6],
            ab: [[0.0; 6]; 6],
            bb: [[0.0; 6]; 6],
            ga: [0.0; 6],
            gb: [0.0; 6],
        };
        let (sa, sb) = (self.scale[p.a], self.scale[p.b]);
        for ((xa, xb), nb) in p.pa.iter().zip(&p.pb).zip(&p.nb) {
            let ya = g[p.a].apply(*xa);
            let yb = g[p.b].apply(*xb);
            let n = g[p.b].rotate(*nb);
            let e = dot(n, sub(ya, yb));
            // e(d) = e + J_a d_a + J_b d_b with n . (w x (y - c)) = w . ((y - c) x n),
            // each range map turning about its own centre `c`.
            let ra = cross(sub(ya, centre[p.a]), n).map(|v| v / sa);
            let rb = cross(sub(yb, centre[p.b]), n).map(|v| v / sb);
            let ja = [ra[0], ra[1], ra[2], n[0], n[1], n[2]];
            let jb = [-rb[0], -rb[1], -rb[2], -n[0], -n[1], -n[2]];
            let w = p.weight;
            for i in 0..6 {
                let (wa, wb) = (w * ja[i], w * jb[i]);
                out.ga[i] -= wa * e;
                out.gb[i] -= wb * e;
                for j in 0..6 {
                    out.aa[i][j] += wa * ja[j];
                    out.ab[i][j] += wa * jb[j];
                    out.bb[i][j] += wb * jb[j];
                }
            }
        }
        out
    }

    /// At most `iterations` Gauss-Newton steps from the identity, each step's scaled
    /// unknowns (6 per free range map) found by `solve` from the pairs' blocks.
    fn iterate(
        &self,
        pairs: &[PointPairs],
        iterations: usize,
        mut solve: impl FnMut(&[PairBlocks]) -> Option<Vec<f64>>,
    ) -> Option<Vec<Motion>> {
        let mut g = vec![Motion::identity(); self.n];
        if self.free == 0 {
            return Some(g);
        }
        for _ in 0..iterations {
            let centre: Vec<[f64; 3]> = (0..self.n).map(|k| g[k].apply(self.centre[k])).collect();
            // Each pair's sum in its own order, then added in the pairs' order: the
            // same bits for any number of threads.
            let blocks: Vec<PairBlocks> = pairs
                .par_iter()
                .filter(|p| !p.pa.is_empty())
                .map(|p| self.pair_blocks(p, &g, &centre))
                .collect();
            let d = solve(&blocks)?;
            let mut step: f64 = 0.0;
            for k in 0..self.n {
                if self.col[k] == HELD {
                    continue;
                }
                let o = 6 * self.col[k];
                let w = [d[o], d[o + 1], d[o + 2]].map(|v| v / self.scale[k]);
                let t = [d[o + 3], d[o + 4], d[o + 5]];
                step = step.max(w.iter().chain(&t).fold(0.0f64, |m, v| m.max(v.abs())));
                g[k] = Motion::about(rotation_from_vector(w), centre[k], t).after(&g[k]);
            }
            if step < 1e-12 {
                break;
            }
        }
        Some(g)
    }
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
