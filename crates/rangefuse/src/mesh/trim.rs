//! Trimming a mesh by its per-vertex quality (for reconstructions: the sum of kernel
//! weights at the vertex, the surface's support): below an absolute value
//! ([`trim_by_quality`], `min_quality`) or below a percentile of the mesh's own values
//! ([`trim_by_percentile`], `trim`).

use super::compact::remove_unused_vertices;
use super::TriMesh;

/// Drops the triangles with a vertex of quality below `q`, then the unused vertices.
pub fn trim_by_quality(mesh: &mut TriMesh, q: f32) {
    trim_by_quality_kept(mesh, q);
}

/// [`trim_by_quality`], returning for each vertex before the trim whether it was kept
/// (the kept ones keep their order).
pub fn trim_by_quality_kept(mesh: &mut TriMesh, q: f32) -> Vec<bool> {
    mesh.faces
        .retain(|f| f.iter().all(|&i| mesh.quality[i as usize] >= q));
    remove_unused_vertices(mesh)
}

/// The support value below which [`trim_by_percentile`] drops triangles: the
/// `percent`-th percentile of the quality of the vertices that triangles use. With
/// those `n` values sorted ascending, `q_0 <= ... <= q_(n-1)`, it is `q_k` for
/// `k = floor(percent / 100 * (n - 1))` (no interpolation), so that at most `k`
/// vertices (fewer with ties) lie strictly below it; `percent` 0 gives the smallest
/// value, which drops nothing. `None` for a mesh without triangles or quality.
pub fn support_percentile(mesh: &TriMesh, percent: f64) -> Option<f32> {
    if mesh.quality.len() != mesh.vertices.len() {
        return None;
    }
    let mut used = vec![false; mesh.vertices.len()];
    for f in &mesh.faces {
        for &i in f {
            used[i as usize] = true;
        }
    }
    let mut q: Vec<f32> = mesh
        .quality
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(q, _)| *q)
        .collect();
    if q.is_empty() {
        return None;
    }
    q.sort_by(|a, b| a.total_cmp(b));
    let k = ((percent / 100.0) * (q.len() - 1) as f64).floor() as usize;
    Some(q[k.min(q.len() - 1)])
}

/// What [`trim_by_percentile`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PercentileTrim {
    /// The percentile asked for, percent.
    pub percent: f64,
    /// The support value it gave ([`support_percentile`]).
    pub threshold: f32,
    /// Triangles dropped.
    pub faces_removed: usize,
    /// Vertices dropped.
    pub vertices_removed: usize,
}

/// Drops the triangles with a vertex of quality below the `percent`-th percentile of
/// the mesh's vertex qualities ([`support_percentile`]), then the unused vertices:
/// [`trim_by_quality`] at a threshold relative to the mesh's own support, whatever
/// the units and the sampling density of the scans. Returns what it did and, for each
/// vertex before the trim, whether it was kept. A mesh without quality is left as it
/// is.
pub fn trim_by_percentile(mesh: &mut TriMesh, percent: f64) -> (PercentileTrim, Vec<bool>) {
    let (faces, vertices) = (mesh.faces.len(), mesh.vertices.len());
    let Some(t) = support_percentile(mesh, percent) else {
        return (
            PercentileTrim {
                percent,
                ..Default::default()
            },
            vec![true; vertices],
        );
    };
    let kept = trim_by_quality_kept(mesh, t);
    (
        PercentileTrim {
            percent,
            threshold: t,
            faces_removed: faces - mesh.faces.len(),
            vertices_removed: vertices - mesh.vertices.len(),
        },
        kept,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of `n` quads along x (2n triangles), vertex `i` of each row with quality
    /// `i`.
    fn strip(n: usize) -> TriMesh {
        let mut m = TriMesh::default();
        for i in 0..=n {
            for y in 0..2 {
                m.vertices.push([i as f32, y as f32, 0.0]);
                m.quality.push(i as f32);
            }
        }
        for i in 0..n as u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            m.faces.push([a, c, d]);
            m.faces.push([a, d, b]);
        }
        m
    }

    #[test]
    fn the_percentile_is_a_rank_of_the_sorted_values() {
        // 22 vertices of qualities 0, 0, 1, 1, ..., 10, 10.
        let m = strip(10);
        assert_eq!(support_percentile(&m, 0.0), Some(0.0));
        assert_eq!(support_percentile(&m, 100.0), Some(10.0));
        // k = floor(0.5 * 21) = 10: the 11th value, 5.
        assert_eq!(support_percentile(&m, 50.0), Some(5.0));
        // k = floor(0.1 * 21) = 2: value 1.
        assert_eq!(support_percentile(&m, 10.0), Some(1.0));
        assert_eq!(support_percentile(&TriMesh::default(), 10.0), None);
    }

    #[test]
    fn the_percentile_trim_is_the_absolute_trim_at_its_threshold() {
        for p in [0.0, 5.0, 10.0, 30.0, 50.0, 90.0] {
            let mut a = strip(10);
            let (r, kept) = trim_by_percentile(&mut a, p);
            let mut b = strip(10);
            let kept_b = trim_by_quality_kept(&mut b, r.threshold);
            assert_eq!(a, b, "{p}");
            assert_eq!(kept, kept_b);
            assert_eq!(r.faces_removed, 20 - a.faces.len());
            // No kept vertex is below the threshold, and at most k vertices were.
            assert!(a.quality.iter().all(|&q| q >= r.threshold));
            let k = (p / 100.0 * 21.0).floor() as usize;
            assert!(
                strip(10)
                    .quality
                    .iter()
                    .filter(|&&q| q < r.threshold)
                    .count()
                    <= k
            );
        }
        let mut a = strip(10);
        let (r, _) = trim_by_percentile(&mut a, 0.0);
        assert_eq!((r.faces_removed, r.vertices_removed), (0, 0));
        // 10 %: threshold 1, the quad between x = 0 and 1 goes with the vertices at 0.
        let (r, kept) = trim_by_percentile(&mut a, 10.0);
        assert_eq!(
            (r.threshold, r.faces_removed, r.vertices_removed),
            (1.0, 2, 2)
        );
        assert_eq!(&kept[..3], &[false, false, true]);
    }

    #[test]
    fn scaling_the_support_does_not_move_the_cut() {
        let mut a = strip(10);
        let mut b = strip(10);
        for q in b.quality.iter_mut() {
            *q *= 1000.0;
        }
        trim_by_percentile(&mut a, 25.0);
        trim_by_percentile(&mut b, 25.0);
        assert_eq!(a.faces, b.faces);
    }
}
