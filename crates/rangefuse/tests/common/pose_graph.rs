//! A synthetic pose graph: `n` range maps as patches on a grid, each misplaced by a
//! known small motion, and the virtual point pairs of every two neighbouring patches
//! (right, below and below-right), made directly from world points, no scans. Shared
//! by the integration test `tests/pose_graph.rs` and the example `bench_pose_graph`.

#![allow(dead_code)]

use rangefuse::linalg::rotation_from_vector;
use rangefuse::register::{Motion, PointPairs};

/// The graph and the motions that undo each range map's error (`truth[0]` is the
/// identity: range map 0 is the one to hold).
pub struct Synthetic {
    /// Number of range maps.
    pub n: usize,
    /// The virtual point pairs, one per neighbouring pair of patches.
    pub pairs: Vec<PointPairs>,
    /// `n` motions: `truth[k]` brings range map `k`'s points to where they belong.
    pub truth: Vec<Motion>,
    /// Patches per grid row.
    pub cols: usize,
}

/// A seeded generator (64-bit LCG, the top 53 bits): values in `[-1, 1)`.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// `n` patches of side 1 on a grid of about `sqrt(n)` columns, at spacing 1 in x and
/// y on a gently curved sheet; range map `k > 0` misplaced by a rotation of up to
/// `angle` radians per axis about its patch's centre and a translation of up to
/// `shift` per axis; `per_pair` point pairs per neighbouring pair, with normals up to
/// 60 degrees from the sheet's (so that every pair constrains all 6 directions), and
/// `noise` (uniform, along the normal) added to each `pb`. Seeded.
pub fn grid(n: usize, per_pair: usize, angle: f64, shift: f64, noise: f64, seed: u64) -> Synthetic {
    let cols = ((n as f64).sqrt().ceil() as usize).max(1);
    let mut rnd = Lcg(seed);
    let centre = |k: usize| {
        let (i, j) = ((k / cols) as f64, (k % cols) as f64);
        [j, i, 0.1 * (0.7 * j).sin() * (0.5 * i).cos()]
    };
    let truth: Vec<Motion> = (0..n)
        .map(|k| {
            if k == 0 {
                return Motion::identity();
            }
            let w = [rnd.next(), rnd.next(), rnd.next()].map(|v| v * angle);
            let t = [rnd.next(), rnd.next(), rnd.next()].map(|v| v * shift);
            Motion::about(rotation_from_vector(w), centre(k), t)
        })
        .collect();
    let inv: Vec<Motion> = truth.iter().map(Motion::inverse).collect();
    let mut pairs = Vec::new();
    for a in 0..n {
        let j = a % cols;
        let mut next = Vec::new();
        if j + 1 < cols && a + 1 < n {
            next.push(a + 1);
        }
        if a + cols < n {
            next.push(a + cols);
        }
        if j + 1 < cols && a + cols + 1 < n {
            next.push(a + cols + 1);
        }
        for b in next {
            let (ca, cb) = (centre(a), centre(b));
            let mut p = PointPairs {
                a,
                b,
                weight: 1.0,
                ..Default::default()
            };
            for s in 0..per_pair {
                // A point of the overlap, within 0.25 of the middle of the two centres.
                let x = [0, 1, 2].map(|c| 0.5 * (ca[c] + cb[c]) + 0.25 * rnd.next());
                let (phi, cz) = (
                    s as f64 * 2.399963,
                    1.0 - 0.5 * (s as f64 + 0.5) / per_pair as f64,
                );
                let r = (1.0 - cz * cz).sqrt();
                let normal = [r * phi.cos(), r * phi.sin(), cz];
                let e = noise * rnd.next();
                let xb = [0, 1, 2].map(|c| x[c] + e * normal[c]);
                p.pa.push(inv[a].apply(x));
                p.pb.push(inv[b].apply(xb));
                p.nb.push(inv[b].rotate(normal));
            }
            pairs.push(p);
        }
    }
    Synthetic {
        n,
        pairs,
        truth,
        cols,
    }
}

/// The largest distance, over all pairs' points of range map `k`, between where the
/// motions `g` put them and where `truth` does.
pub fn worst_error(s: &Synthetic, g: &[Motion]) -> f64 {
    let mut worst: f64 = 0.0;
    for p in &s.pairs {
        for (k, pts) in [(p.a, &p.pa), (p.b, &p.pb)] {
            for x in pts {
                let (u, v) = (g[k].apply(*x), s.truth[k].apply(*x));
                let d = (0..3).map(|c| (u[c] - v[c]).powi(2)).sum::<f64>().sqrt();
                worst = worst.max(d);
            }
        }
    }
    worst
}

/// The RMS point-to-plane residual `n . (G_a pa - G_b pb)` over all point pairs at the
/// motions `g`.
pub fn rms_residual(s: &Synthetic, g: &[Motion]) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for p in &s.pairs {
        for ((xa, xb), nb) in p.pa.iter().zip(&p.pb).zip(&p.nb) {
            let (u, v, n) = (g[p.a].apply(*xa), g[p.b].apply(*xb), g[p.b].rotate(*nb));
            let e: f64 = (0..3).map(|c| n[c] * (u[c] - v[c])).sum();
            sum += e * e;
            count += 1;
        }
    }
    (sum / count.max(1) as f64).sqrt()
}
