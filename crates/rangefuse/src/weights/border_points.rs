//! Border detection on points alone: the boundary probability of Bendels, Schnabel and
//! Klein 2006, "Detecting holes in point set surfaces" (Journal of WSCG 14).
//!
//! Each sample's graph neighbours (the k-epsilon graph, [`KnnGraph::build_k_epsilon`])
//! are projected on its tangent plane, the plane of least variance of the neighbourhood
//! (so the test needs no normals and no topology), and three criteria are averaged:
//!
//! - **angle**: the largest angular gap `g` between consecutive projected neighbours,
//!   `p = clamp((g - 2 pi / n) / (pi - 2 pi / n), 0, 1)`, with `n` the number of
//!   neighbours actually used (the paper's k-epsilon degree, not the nominal k);
//! - **half disc**: the distance from the sample to the centroid of its projected
//!   neighbours divided by `4 r / (3 pi)`, the centroid offset of a half disc of radius
//!   `r`, the farthest neighbour's distance; clamped to 1;
//! - **shape**: the normalised covariance eigenvalues `L = (l2, l1, l0) / sum` (largest
//!   first) compared with the ideal configurations of an interior disc (1/2, 1/2, 0), a
//!   border half disc, a line (1, 0, 0) and a noisy blob (1/3, 1/3, 1/3), each class a
//!   Gaussian of width a third of its distance to the centre of the triangle of
//!   configurations; the probability is the posterior of the border classes (half disc
//!   and line). The half-disc point is the exact one of a uniform half disc about its
//!   centroid, (0.78, 0.22, 0), where some implementations use (2/3, 1/3, 0).
//!
//! The paper's text was not at hand; the formulas follow its abstract and two public
//! implementations that agree with each other, and the choices above are ours where
//! they differ. The optional coherence pass ([`coherence`]) keeps border candidates
//! whose largest-gap neighbours are candidates too and which form connected chains of a
//! minimum length, the "boundary coherence" the paper describes.

use std::f64::consts::PI;

use crate::linalg::{dot, symmetric_eigen3};
use crate::parallel;
use crate::spatial::KnnGraph;

/// Parameters of the point-based border detection.
#[derive(Debug, Clone)]
pub struct PointBorderParams {
    /// Weights of the angle, half-disc and shape criteria in the average. Default
    /// equal (1/3 each).
    pub criteria_weights: [f32; 3],
    /// A sample is a border candidate when its probability is at least this. Default 0.5.
    pub threshold: f32,
    /// Run the coherence pass. Default true.
    pub coherence: bool,
    /// Coherence: connected groups of candidates smaller than this are dropped. Default 10.
    pub min_chain: usize,
    /// Coherence: also drop candidates whose two largest-gap neighbours are not both
    /// candidates. Default false (on the real bunny scans it removes true border
    /// samples at ragged scan edges: F1 against the topological border drops from
    /// 0.79 to 0.66).
    pub gap_check: bool,
}

impl Default for PointBorderParams {
    fn default() -> Self {
        PointBorderParams {
            criteria_weights: [1.0 / 3.0; 3],
            threshold: 0.5,
            coherence: true,
            min_chain: 10,
            gap_check: false,
        }
    }
}

/// Per-sample results of the point-based criteria (each `#P`).
#[derive(Debug, Clone, Default)]
pub struct PointCriteria {
    /// Angle criterion in [0, 1].
    pub angle: Vec<f32>,
    /// Half-disc criterion in [0, 1].
    pub half_disc: Vec<f32>,
    /// Shape criterion in [0, 1].
    pub shape: Vec<f32>,
    /// Weighted average of the three: the border probability.
    pub probability: Vec<f32>,
    /// The two neighbours bounding the largest angular gap (`u32::MAX` when none).
    pub gap_neighbors: Vec<[u32; 2]>,
}

/// Ideal normalised eigenvalue configurations (largest first).
const INTERIOR: [f64; 3] = [0.5, 0.5, 0.0];
const HALF_DISC: [f64; 3] = [0.7815, 0.2185, 0.0];
const LINE: [f64; 3] = [1.0, 0.0, 0.0];
const BLOB: [f64; 3] = [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0];

/// Computes the three criteria and their weighted average for every sample of
/// `points` (`#P by 3`) over `graph`, in parallel.
pub fn point_criteria(points: &[[f32; 3]], graph: &KnnGraph, weights: [f32; 3]) -> PointCriteria {
    let per: Vec<([f32; 3], [u32; 2])> =
        parallel::map_indexed(points.len(), |i| sample_criteria(points, graph, i));
    let wsum = (weights[0] + weights[1] + weights[2]).max(1e-12);
    let mut out = PointCriteria::default();
    for (c, gap) in per {
        out.angle.push(c[0]);
        out.half_disc.push(c[1]);
        out.shape.push(c[2]);
        out.probability
            .push((weights[0] * c[0] + weights[1] * c[1] + weights[2] * c[2]) / wsum);
        out.gap_neighbors.push(gap);
    }
    out
}

fn sample_criteria(points: &[[f32; 3]], graph: &KnnGraph, i: usize) -> ([f32; 3], [u32; 2]) {
    let (nb, _) = graph.row(i);
    if nb.len() < 3 {
        return ([1.0; 3], [u32::MAX; 2]);
    }
    let p = points[i].map(f64::from);
    let d: Vec<[f64; 3]> = nb
        .iter()
        .map(|&j| {
            let q = points[j as usize];
            [q[0] as f64 - p[0], q[1] as f64 - p[1], q[2] as f64 - p[2]]
        })
        .collect();
    // Covariance of the neighbourhood (the sample and its neighbours) about its centroid.
    let m = (d.len() + 1) as f64;
    let mut c = [0.0; 3];
    for v in &d {
        for a in 0..3 {
            c[a] += v[a] / m;
        }
    }
    let mut cov = [[0.0; 3]; 3];
    let mut add = |v: [f64; 3]| {
        let w = [v[0] - c[0], v[1] - c[1], v[2] - c[2]];
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] += w[a] * w[b];
            }
        }
    };
    add([0.0; 3]);
    d.iter().for_each(|v| add(*v));
    let (vals, vecs) = symmetric_eigen3(cov);
    // Tangent plane: spanned by the two largest eigenvectors.
    let (u, v) = (vecs[2], vecs[1]);

    // Angle criterion.
    let mut ang: Vec<(f64, u32)> = d
        .iter()
        .zip(nb)
        .filter_map(|(x, &j)| {
            let (a, b) = (dot(*x, u), dot(*x, v));
            (a * a + b * b > 0.0).then(|| (b.atan2(a), j))
        })
        .collect();
    let (angle, gap) = if ang.len() < 2 {
        (1.0, [u32::MAX; 2])
    } else {
        ang.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut best = (
            2.0 * PI - (ang[ang.len() - 1].0 - ang[0].0),
            [ang[ang.len() - 1].1, ang[0].1],
        );
        for w in ang.windows(2) {
            let g = w[1].0 - w[0].0;
            if g > best.0 {
                best = (g, [w[0].1, w[1].1]);
            }
        }
        let k = ang.len() as f64;
        let base = 2.0 * PI / k;
        (((best.0 - base) / (PI - base)).clamp(0.0, 1.0), best.1)
    };

    // Half-disc criterion.
    let mut r: f64 = 0.0;
    let (mut ma, mut mb) = (0.0, 0.0);
    for x in &d {
        let (a, b) = (dot(*x, u), dot(*x, v));
        r = r.max((a * a + b * b).sqrt());
        ma += a / d.len() as f64;
        mb += b / d.len() as f64;
    }
    let half = if r > 0.0 {
        ((ma * ma + mb * mb).sqrt() / (4.0 * r / (3.0 * PI))).min(1.0)
    } else {
        1.0
    };

    // Shape criterion.
    let s = vals[0].max(0.0) + vals[1].max(0.0) + vals[2].max(0.0);
    let shape = if s > 0.0 {
        let l = [
            vals[2].max(0.0) / s,
            vals[1].max(0.0) / s,
            vals[0].max(0.0) / s,
        ];
        shape_posterior(l)
    } else {
        1.0
    };
    ([angle as f32, half as f32, shape as f32], gap)
}

/// Posterior probability of the border classes (half disc, line) for normalised
/// eigenvalues `l` (largest first).
fn shape_posterior(l: [f64; 3]) -> f64 {
    let centre = [0, 1, 2].map(|a| (INTERIOR[a] + LINE[a] + BLOB[a]) / 3.0);
    let d2 = |a: [f64; 3], b: [f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let classes = [INTERIOR, HALF_DISC, LINE, BLOB];
    // Log-likelihoods, shifted by their maximum so the exponentials never all underflow.
    let ll: Vec<f64> = classes
        .iter()
        .map(|x| {
            let sigma2 = d2(*x, centre) / 9.0;
            -d2(l, *x) / sigma2
        })
        .collect();
    let mx = ll.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let g: Vec<f64> = ll.iter().map(|v| (v - mx).exp()).collect();
    (g[1] + g[2]) / g.iter().sum::<f64>()
}

/// The coherence pass: from the candidates (`probability >= threshold`), with
/// `gap_check` repeatedly drop those whose two largest-gap neighbours are not both
/// candidates (a real border continues on both sides of a sample; at most 3 rounds),
/// then drop connected groups of candidates smaller than `min_chain`.
pub fn coherence(
    graph: &KnnGraph,
    criteria: &PointCriteria,
    threshold: f32,
    min_chain: usize,
    gap_check: bool,
) -> Vec<bool> {
    let n = graph.len();
    let mut cand: Vec<bool> = criteria
        .probability
        .iter()
        .map(|&p| p >= threshold)
        .collect();
    for _ in 0..if gap_check { 3 } else { 0 } {
        let next: Vec<bool> = (0..n)
            .map(|i| {
                cand[i]
                    && criteria.gap_neighbors[i]
                        .iter()
                        .all(|&j| j == u32::MAX || cand[j as usize])
            })
            .collect();
        let changed = next != cand;
        cand = next;
        if !changed {
            break;
        }
    }
    // Connected groups of candidates.
    let mut comp = vec![u32::MAX; n];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    for s in 0..n {
        if !cand[s] || comp[s] != u32::MAX {
            continue;
        }
        members.clear();
        comp[s] = s as u32;
        stack.push(s);
        while let Some(i) = stack.pop() {
            members.push(i);
            for &j in graph.row(i).0 {
                let j = j as usize;
                if cand[j] && comp[j] == u32::MAX {
                    comp[j] = s as u32;
                    stack.push(j);
                }
            }
        }
        if members.len() < min_chain {
            for &i in &members {
                cand[i] = false;
            }
        }
    }
    cand
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_posterior_separates_the_ideal_configurations() {
        assert!(shape_posterior(INTERIOR) < 0.01);
        assert!(shape_posterior(HALF_DISC) > 0.99);
        assert!(shape_posterior(LINE) > 0.99);
        assert!(shape_posterior(BLOB) < 0.01);
        // Along the segment interior -> half disc the posterior rises monotonically.
        let along: Vec<f64> = (0..=20)
            .map(|i| {
                let t = i as f64 / 20.0;
                shape_posterior([0, 1, 2].map(|a| INTERIOR[a] + t * (HALF_DISC[a] - INTERIOR[a])))
            })
            .collect();
        assert!(along.windows(2).all(|w| w[1] >= w[0]), "{along:?}");
        assert!(along[10] < 0.5 && along[19] > 0.5);
    }
}
