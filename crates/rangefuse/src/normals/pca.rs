//! Normals by principal component analysis of the k nearest samples (Hoppe et al.
//! 1992, "Surface reconstruction from unorganized points"): the eigenvector of the
//! smallest eigenvalue of the neighbourhood covariance.

use crate::linalg::symmetric_eigen3;
use crate::parallel;
use crate::spatial::KdTree;

/// `#P by 3` unoriented unit normals of `points` from their `k` nearest samples
/// (including the sample itself), in parallel. Samples whose neighbourhood does not
/// span a plane (fewer than 3 samples, all identical, or collinear: the middle
/// eigenvalue below 1e-8 of the largest) get `[0, 0, 0]`, "no normal": the MLS surface
/// leaves them out rather than trust an arbitrary direction.
pub fn pca_normals(points: &[[f32; 3]], tree: &KdTree, k: usize) -> Vec<[f32; 3]> {
    parallel::map_indexed(points.len(), |i| pca_normal(points, tree, k, i))
}

/// [`pca_normals`] for the samples `which` only (indices into `points`), in order.
pub fn pca_normals_of(
    points: &[[f32; 3]],
    tree: &KdTree,
    k: usize,
    which: &[usize],
) -> Vec<[f32; 3]> {
    parallel::map_slice(which, |&i| pca_normal(points, tree, k, i))
}

fn pca_normal(points: &[[f32; 3]], tree: &KdTree, k: usize, i: usize) -> [f32; 3] {
    {
        let nb = tree.nearest(&points[i], k.max(3));
        let m = nb.len() as f64;
        let mut c = [0.0f64; 3];
        for n in &nb {
            let p = points[n.index as usize];
            for a in 0..3 {
                c[a] += p[a] as f64;
            }
        }
        c = c.map(|v| v / m.max(1.0));
        let mut cov = [[0.0f64; 3]; 3];
        for n in &nb {
            let p = points[n.index as usize];
            let d = [p[0] as f64 - c[0], p[1] as f64 - c[1], p[2] as f64 - c[2]];
            for a in 0..3 {
                for b in 0..3 {
                    cov[a][b] += d[a] * d[b];
                }
            }
        }
        let (vals, vecs) = symmetric_eigen3(cov);
        let spans_plane = vals[2] > 0.0 && vals[1] > 1e-8 * vals[2];
        if nb.len() < 3 || !spans_plane {
            return [0.0; 3];
        }
        let v = vecs[0];
        [v[0] as f32, v[1] as f32, v[2] as f32]
    }
}
