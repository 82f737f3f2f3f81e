//! The symmetric k-nearest-neighbour graph of a point set, in CSR arrays.
//!
//! Edge i-j exists when j is among the k nearest of i, or i among the k nearest of j
//! (docs/design.md section 4). Symmetrising removes the asymmetry plain kNN has where the
//! density varies: a sparse sample near a dense patch keeps the dense samples that chose
//! it. Each edge carries its Euclidean length. Rows are sorted by neighbour index, so the
//! graph is the same for any thread count.

use super::kdtree::KdTree;
use crate::parallel;

/// Symmetric kNN graph over `#P` points, as compressed sparse rows.
#[derive(Debug, Clone, PartialEq)]
pub struct KnnGraph {
    /// `#P+1` row offsets: the neighbours of `i` are `neighbors[offsets[i]..offsets[i+1]]`.
    pub offsets: Vec<usize>,
    /// Neighbour indices, sorted ascending within each row; never the row itself.
    pub neighbors: Vec<u32>,
    /// Euclidean edge lengths (world units), parallel to `neighbors`.
    pub lengths: Vec<f32>,
    /// The k the graph was built with.
    pub k: usize,
}

impl KnnGraph {
    /// Builds the graph of `points` (`#P by 3`) with `k` nearest neighbours per point,
    /// using `tree`, which must index exactly `points`.
    pub fn build_with_tree(points: &[[f32; 3]], tree: &KdTree, k: usize) -> Self {
        let n = points.len();
        let (knn, d2) = tree.knn_of_indexed(points, k);
        Self::from_knn(n, k, &knn, &d2)
    }

    /// Builds the graph of `points` (`#P by 3`) with `k` nearest neighbours per point.
    pub fn build(points: &[[f32; 3]], k: usize) -> Self {
        let tree = KdTree::new(points);
        Self::build_with_tree(points, &tree, k)
    }

    /// The k-epsilon neighbourhood graph of Bendels, Schnabel and Klein 2006: the
    /// directed neighbours of a point are its `k` nearest *and* every point within
    /// `eps` (world units), then the graph is symmetrised as above. In dense or
    /// anisotropically sampled regions (scan lines closer than the columns) the ball
    /// adds the close points a plain kNN would miss on one side, which would fake an
    /// angular gap; in sparse regions `k` keeps a minimum degree. `eps <= 0` gives the
    /// plain symmetric kNN graph.
    pub fn build_k_epsilon(points: &[[f32; 3]], tree: &KdTree, k: usize, eps: f32) -> Self {
        let (knn, d2) = tree.knn_of_indexed(points, k);
        Self::k_epsilon_from_knn(points, tree, k, eps, &knn, &d2)
    }

    /// [`KnnGraph::build_k_epsilon`] from already computed directed kNN rows (as
    /// returned by [`KdTree::knn_of_indexed`] for the same `points`, `tree` and `k`).
    pub fn k_epsilon_from_knn(
        points: &[[f32; 3]],
        tree: &KdTree,
        k: usize,
        eps: f32,
        knn: &[u32],
        d2: &[f32],
    ) -> Self {
        let n = points.len();
        if eps <= 0.0 || n == 0 {
            return Self::from_knn(n, k, knn, d2);
        }
        // Directed rows: the kNN row, plus ball members when the k-th neighbour is
        // closer than eps (otherwise the ball holds nothing new).
        let rows: Vec<Vec<(u32, f32)>> = parallel::map_indexed(n, |i| {
            let mut row: Vec<(u32, f32)> = (0..k)
                .filter(|&m| knn[i * k + m] != u32::MAX)
                .map(|m| (knn[i * k + m], d2[i * k + m]))
                .collect();
            let kth = row.last().map(|r| r.1).unwrap_or(0.0);
            if row.len() < k || kth < eps * eps {
                for nb in tree.within(&points[i], eps) {
                    if nb.index as usize != i {
                        row.push((nb.index, nb.dist2));
                    }
                }
                row.sort_unstable_by_key(|r| r.0);
                row.dedup_by_key(|r| r.0);
            }
            row
        });
        let mut offsets = vec![0usize; n + 1];
        for i in 0..n {
            offsets[i + 1] = offsets[i] + rows[i].len();
        }
        let idx: Vec<u32> = rows.iter().flatten().map(|r| r.0).collect();
        let dd: Vec<f32> = rows.iter().flatten().map(|r| r.1).collect();
        Self::from_directed(&offsets, &idx, &dd, k)
    }

    /// Symmetrises directed kNN rows (`#P*k`, `u32::MAX` padding) into the graph.
    pub fn from_knn(n: usize, k: usize, knn: &[u32], d2: &[f32]) -> Self {
        if !knn.contains(&u32::MAX) {
            // Full rows (the usual case): the kNN arrays are already CSR.
            let offsets: Vec<usize> = (0..=n).map(|i| i * k).collect();
            return Self::from_directed(&offsets, knn, d2, k);
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut idx = Vec::with_capacity(n * k);
        let mut dd = Vec::with_capacity(n * k);
        offsets.push(0);
        for i in 0..n {
            for m in 0..k {
                if knn[i * k + m] != u32::MAX {
                    idx.push(knn[i * k + m]);
                    dd.push(d2[i * k + m]);
                }
            }
            offsets.push(idx.len());
        }
        Self::from_directed(&offsets, &idx, &dd, k)
    }

    /// Symmetrises a directed graph in CSR form (`offsets` `#P+1`, neighbour indices and
    /// squared lengths): edge i-j when i lists j or j lists i. Rows must not list
    /// their own vertex nor a neighbour twice.
    ///
    /// Three passes, the first and last parallel over rows: find the edges whose
    /// reverse is missing (a few percent in scan data), bucket them by their target,
    /// then write every output row (its own edges and the missing reverses) sorted by
    /// neighbour index into its own slice.
    pub fn from_directed(offsets: &[usize], idx: &[u32], d2: &[f32], k: usize) -> Self {
        let n = offsets.len() - 1;
        let row = |i: usize| &idx[offsets[i]..offsets[i + 1]];
        let one_way: Vec<Vec<(u32, f32)>> = parallel::map_indexed(n, |i| {
            row(i)
                .iter()
                .enumerate()
                .filter(|&(_, &j)| !row(j as usize).contains(&(i as u32)))
                .map(|(m, &j)| (j, d2[offsets[i] + m].sqrt()))
                .collect()
        });
        // Missing reverses, bucketed by the row that gains them (sources ascending).
        let mut rev_off = vec![0usize; n + 1];
        for list in &one_way {
            for &(j, _) in list {
                rev_off[j as usize + 1] += 1;
            }
        }
        for i in 0..n {
            rev_off[i + 1] += rev_off[i];
        }
        let mut rev = vec![(0u32, 0f32); rev_off[n]];
        let mut cursor = rev_off[..n].to_vec();
        for (i, list) in one_way.iter().enumerate() {
            for &(j, l) in list {
                rev[cursor[j as usize]] = (i as u32, l);
                cursor[j as usize] += 1;
            }
        }
        let mut out_offsets = Vec::with_capacity(n + 1);
        out_offsets.push(0usize);
        for i in 0..n {
            out_offsets.push(out_offsets[i] + row(i).len() + rev_off[i + 1] - rev_off[i]);
        }
        let total = out_offsets[n];
        let mut neighbors = vec![0u32; total];
        let mut lengths = vec![0f32; total];
        parallel::for_each_csr_row(&out_offsets, &mut neighbors, &mut lengths, |i, nb, len| {
            let own = row(i)
                .iter()
                .enumerate()
                .map(|(m, &j)| (j, d2[offsets[i] + m].sqrt()));
            for (m, (j, l)) in own
                .chain(rev[rev_off[i]..rev_off[i + 1]].iter().copied())
                .enumerate()
            {
                nb[m] = j;
                len[m] = l;
            }
            // Insertion sort by neighbour index: rows are short, and this allocates nothing.
            for a in 1..nb.len() {
                let (j, l) = (nb[a], len[a]);
                let mut b = a;
                while b > 0 && nb[b - 1] > j {
                    nb[b] = nb[b - 1];
                    len[b] = len[b - 1];
                    b -= 1;
                }
                nb[b] = j;
                len[b] = l;
            }
        });
        KnnGraph {
            offsets: out_offsets,
            neighbors,
            lengths,
            k,
        }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the graph has no vertex.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.neighbors.len() / 2
    }

    /// Neighbours of vertex `i` with their edge lengths.
    pub fn row(&self, i: usize) -> (&[u32], &[f32]) {
        let (a, b) = (self.offsets[i], self.offsets[i + 1]);
        (&self.neighbors[a..b], &self.lengths[a..b])
    }

    /// True when the edge i-j exists.
    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        self.row(i).0.binary_search(&(j as u32)).is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::brute;

    fn grid_cloud() -> Vec<[f32; 3]> {
        // A plane with two densities, as where two range maps meet.
        let mut pts = Vec::new();
        for y in 0..30 {
            for x in 0..30 {
                pts.push([x as f32 * 0.01, y as f32 * 0.01 + 0.0003 * x as f32, 0.0]);
            }
        }
        for y in 0..20 {
            for x in 0..20 {
                pts.push([0.31 + x as f32 * 0.025, y as f32 * 0.025, 0.001]);
            }
        }
        pts
    }

    #[test]
    fn graph_is_symmetric_and_matches_brute_force_definition() {
        let pts = grid_cloud();
        let k = 6;
        let g = KnnGraph::build(&pts, k);
        assert_eq!(g.len(), pts.len());
        let knn: Vec<Vec<u32>> = (0..pts.len())
            .map(|i| {
                brute::nearest(&pts, &pts[i], k + 1)
                    .into_iter()
                    .filter(|n| n.index as usize != i)
                    .take(k)
                    .map(|n| n.index)
                    .collect()
            })
            .collect();
        for i in 0..pts.len() {
            let (row, lens) = g.row(i);
            assert!(
                row.windows(2).all(|w| w[0] < w[1]),
                "row {i} unsorted or duplicated"
            );
            for (&j, &l) in row.iter().zip(lens) {
                assert!(g.has_edge(j as usize, i), "edge {i}-{j} not symmetric");
                let d = brute::nearest(&[pts[j as usize]], &pts[i], 1)[0]
                    .dist2
                    .sqrt();
                assert!((d - l).abs() < 1e-6);
            }
            // Every directed kNN edge is present, both ways. Ties at the k-th distance
            // may be broken differently, so compare by distance where needed.
            for &j in &knn[i] {
                let dk = brute::nearest(&pts, &pts[i], k + 1)[k].dist2;
                let dj = brute::nearest(&[pts[j as usize]], &pts[i], 1)[0].dist2;
                if dj < dk * (1.0 - 1e-5) {
                    assert!(g.has_edge(i, j as usize), "missing {i}-{j}");
                }
            }
            assert!(row.len() >= k);
        }
        // Where densities meet, symmetrisation adds edges beyond k.
        assert!(g.neighbors.len() > pts.len() * k);
    }

    /// The straightforward serial symmetrisation, the reference for `from_directed`.
    fn reference(offsets: &[usize], idx: &[u32], d2: &[f32], k: usize) -> KnnGraph {
        let n = offsets.len() - 1;
        let row = |i: usize| &idx[offsets[i]..offsets[i + 1]];
        let mut rows: Vec<Vec<(u32, f32)>> = vec![Vec::new(); n];
        for i in 0..n {
            for (m, &j) in row(i).iter().enumerate() {
                let l = d2[offsets[i] + m].sqrt();
                rows[i].push((j, l));
                if !row(j as usize).contains(&(i as u32)) {
                    rows[j as usize].push((i as u32, l));
                }
            }
        }
        let mut g = KnnGraph {
            offsets: vec![0],
            neighbors: Vec::new(),
            lengths: Vec::new(),
            k,
        };
        for mut r in rows {
            r.sort_by_key(|p| p.0);
            g.neighbors.extend(r.iter().map(|p| p.0));
            g.lengths.extend(r.iter().map(|p| p.1));
            g.offsets.push(g.neighbors.len());
        }
        g
    }

    #[test]
    fn parallel_symmetrisation_matches_the_serial_reference() {
        let pts = grid_cloud();
        let tree = KdTree::new(&pts);
        for k in [1, 5, 16] {
            let (knn, d2) = tree.knn_of_indexed(&pts, k);
            let n = pts.len();
            let offsets: Vec<usize> = (0..=n).map(|i| i * k).collect();
            let want = reference(&offsets, &knn, &d2, k);
            assert_eq!(KnnGraph::from_knn(n, k, &knn, &d2), want);
            assert_eq!(
                crate::parallel::with_threads(1, || KnnGraph::from_knn(n, k, &knn, &d2)),
                want
            );
        }
    }

    #[test]
    fn deterministic_for_any_thread_count() {
        let pts = grid_cloud();
        let a = KnnGraph::build(&pts, 16);
        let b = crate::parallel::with_threads(1, || KnnGraph::build(&pts, 16));
        assert_eq!(a, b);
    }

    #[test]
    fn k_epsilon_graph_adds_the_ball_and_stays_symmetric() {
        // Scan lines 1 apart, samples 0.2 apart along the lines: a 4-NN graph links
        // only along the line; the ball of radius 1.05 adds the neighbouring lines.
        let pts: Vec<[f32; 3]> = (0..200)
            .map(|i| [(i % 20) as f32 * 0.2, (i / 20) as f32, 0.0])
            .collect();
        let tree = KdTree::new(&pts);
        let plain = KnnGraph::build_with_tree(&pts, &tree, 4);
        let ke = KnnGraph::build_k_epsilon(&pts, &tree, 4, 1.05);
        let i = 5 * 20 + 10;
        assert!(!plain.row(i).0.contains(&((i + 20) as u32)));
        assert!(ke.has_edge(i, i + 20) && ke.has_edge(i + 20, i));
        for a in 0..pts.len() {
            let (row, lens) = ke.row(a);
            let want: Vec<u32> = brute::within(&pts, &pts[a], 1.05)
                .iter()
                .map(|n| n.index)
                .filter(|&j| j as usize != a)
                .collect();
            for j in want {
                assert!(row.contains(&j));
            }
            for (&j, &l) in row.iter().zip(lens) {
                assert!(ke.has_edge(j as usize, a));
                assert!(l > 0.0);
            }
        }
        assert_eq!(KnnGraph::build_k_epsilon(&pts, &tree, 4, 0.0), plain);
    }

    #[test]
    fn tiny_inputs() {
        let g = KnnGraph::build(&[], 16);
        assert!(g.is_empty());
        let g = KnnGraph::build(&[[0.0, 0.0, 0.0]], 16);
        assert_eq!(g.row(0).0.len(), 0);
        let g = KnnGraph::build(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], 16);
        assert_eq!(g.edge_count(), 3);
    }
}
