//! The feature point of Extended Marching Cubes (Kobbelt et al. 2001, eq. 2): the
//! least-squares intersection of tangent planes by a truncated SVD. A solver of its own,
//! apart from the cell passes of [`super::emc`], because the cell's own pass and the
//! block pass for corners both call it, and it is tested on its own.

use crate::linalg::{dot, sub, symmetric_eigen3};

/// The least-squares intersection of the planes through `p[j]` with normals `n[j]`
/// (unit), by a truncated SVD relative to the mean of the points: singular values below
/// `threshold` times the largest dropped. Returns the point and the number of singular
/// values kept; `None` when the system is empty or not finite.
pub fn tangent_plane_point(
    p: &[[f64; 3]],
    n: &[[f64; 3]],
    threshold: f64,
) -> Option<([f64; 3], usize)> {
    weighted_tangent_plane_point(p, n, &vec![1.0; p.len()], threshold)
}

/// [`tangent_plane_point`] with a weight `w[j] >= 0` on each plane (rows of `A` and
/// `b` times `sqrt(w[j])`, the mean weighted).
pub(super) fn weighted_tangent_plane_point(
    p: &[[f64; 3]],
    n: &[[f64; 3]],
    w: &[f64],
    threshold: f64,
) -> Option<([f64; 3], usize)> {
    if p.is_empty() || p.len() != n.len() || p.len() != w.len() {
        return None;
    }
    let k: f64 = w.iter().sum();
    if k.is_nan() || k <= 0.0 {
        return None;
    }
    let mut m = [0.0f64; 3];
    for (q, wj) in p.iter().zip(w) {
        for a in 0..3 {
            m[a] += wj * q[a] / k;
        }
    }
    // Normal equations: A^T A = V S^2 V^T and A^T b; the pseudo-inverse solution is
    // sum over kept k of v_k (v_k . A^T b) / s_k^2.
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for ((q, v), wj) in p.iter().zip(n).zip(w) {
        let b = dot(*v, sub(*q, m));
        for r in 0..3 {
            atb[r] += wj * v[r] * b;
            for c in 0..3 {
                ata[r][c] += wj * v[r] * v[c];
            }
        }
    }
    let (vals, vecs) = symmetric_eigen3(ata);
    let s_max = vals[2].max(0.0).sqrt();
    if !s_max.is_finite() || s_max <= 0.0 {
        return None;
    }
    let mut x = m;
    let mut rank = 0;
    for i in 0..3 {
        let s = vals[i].max(0.0).sqrt();
        if s < threshold * s_max {
            continue;
        }
        rank += 1;
        let c = dot(vecs[i], atb) / vals[i];
        for a in 0..3 {
            x[a] += c * vecs[i][a];
        }
    }
    x.iter().all(|c| c.is_finite()).then_some((x, rank))
}
