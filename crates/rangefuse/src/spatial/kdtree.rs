//! k-d tree over 3D samples: the one place that touches the `kiddo` crate.
//!
//! `kiddo` is a maintained, cache-aware k-d tree for low dimensions; keeping it behind
//! this small API (k nearest, radius) lets it be swapped without touching the callers.
//! Batched queries run in parallel through [`crate::parallel`]; results are identical for
//! any thread count because each query is independent and written to its own slot.

use std::num::NonZero;

use kiddo::{ImmutableKdTree, QueryResultItem, SquaredEuclidean};

use super::neighbor::Neighbor;
use crate::parallel;

/// A result of a `kiddo` query as a [`Neighbor`].
fn neighbor<P>(r: QueryResultItem<P, u32, f32>) -> Neighbor {
    Neighbor {
        index: r.item,
        dist2: r.distance,
    }
}

/// A static k-d tree over `#P by 3` points (f32, world units relative to the scan set's
/// origin).
pub struct KdTree {
    tree: Option<ImmutableKdTree<f32, 3>>,
    len: usize,
}

impl KdTree {
    /// Builds the tree. An empty slice gives a tree whose queries return nothing.
    pub fn new(points: &[[f32; 3]]) -> Self {
        let tree = if points.is_empty() {
            None
        } else {
            // Construction only fails for empty input or more items than u32 holds.
            ImmutableKdTree::new_from_slice(points).ok()
        };
        KdTree {
            tree,
            len: points.len(),
        }
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k` nearest indexed points to `q`, nearest first (ties in any order).
    pub fn nearest(&self, q: &[f32; 3], k: usize) -> Vec<Neighbor> {
        let (Some(tree), Some(k)) = (&self.tree, NonZero::new(k.min(self.len))) else {
            return Vec::new();
        };
        tree.query(q)
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .execute()
            .into_iter()
            .map(neighbor)
            .collect()
    }

    /// The nearest indexed point to `q` (any of them on a tie; the same for the same
    /// tree and query), `None` for an empty tree.
    pub fn nearest_one(&self, q: &[f32; 3]) -> Option<Neighbor> {
        let tree = self.tree.as_ref()?;
        let r = tree
            .query(q)
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute();
        Some(neighbor(r))
    }

    /// The nearest indexed point to `q` if it lies within `radius` (inclusive): the
    /// same point as [`Self::nearest_one`] when that one is within `radius`, but the
    /// search stops at the radius, which for a query far from every point (a sample
    /// outside the overlap of two range maps) visits a few leaves instead of many.
    pub fn nearest_within(&self, q: &[f32; 3], radius: f32) -> Option<Neighbor> {
        let tree = self.tree.as_ref()?;
        let one = NonZero::new(1).expect("1 is not zero");
        tree.query(q)
            .nearest_n::<SquaredEuclidean<f32>>(one)
            .within(radius * radius)
            .execute()
            .into_iter()
            .next()
            .map(neighbor)
    }

    /// All indexed points within `radius` of `q` (inclusive), nearest first.
    pub fn within(&self, q: &[f32; 3], radius: f32) -> Vec<Neighbor> {
        let mut out = self.within_unsorted(q, radius);
        out.sort_by(|a, b| a.dist2.total_cmp(&b.dist2).then(a.index.cmp(&b.index)));
        out
    }

    /// All indexed points within `radius` of `q` (inclusive), in the tree's order (the
    /// same for the same tree and query, whatever the thread).
    pub fn within_unsorted(&self, q: &[f32; 3], radius: f32) -> Vec<Neighbor> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        tree.query(q)
            .within::<SquaredEuclidean<f32>>(radius * radius)
            .unsorted()
            .execute()
            .into_iter()
            .map(neighbor)
            .collect()
    }

    /// For every point `i` of `points` (which must be the indexed points), its `k`
    /// nearest *other* indexed points, as a flat `#P*k` array of indices and one of
    /// squared distances, sorted by (distance, index). Rows with fewer than `k` others
    /// are padded with `u32::MAX` and `f32::INFINITY`. Runs in parallel.
    pub fn knn_of_indexed(&self, points: &[[f32; 3]], k: usize) -> (Vec<u32>, Vec<f32>) {
        let n = points.len();
        let mut idx = vec![u32::MAX; n * k];
        let mut d2 = vec![f32::INFINITY; n * k];
        if k == 0 || n == 0 {
            return (idx, d2);
        }
        parallel::for_each_row_pair(&mut idx, &mut d2, k, |i, row_idx, row_d2| {
            let found = self.nearest(&points[i], k + 1);
            let mut m = 0;
            for nb in found {
                // Exclude the query point itself (but keep exact duplicates of it).
                if nb.index as usize == i || m == k {
                    continue;
                }
                row_idx[m] = nb.index;
                row_d2[m] = nb.dist2;
                m += 1;
            }
            sort_row(&mut row_idx[..m], &mut row_d2[..m]);
        });
        (idx, d2)
    }
}

/// Sorts one neighbour row by (distance, index) so that ties are deterministic.
fn sort_row(idx: &mut [u32], d2: &mut [f32]) {
    let mut pairs: Vec<(f32, u32)> = d2.iter().copied().zip(idx.iter().copied()).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (j, (d, i)) in pairs.into_iter().enumerate() {
        d2[j] = d;
        idx[j] = i;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::brute;

    fn cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32) / (1u64 << 24) as f32
        };
        (0..n).map(|_| [next(), next(), next() * 0.1]).collect()
    }

    #[test]
    fn nearest_matches_brute_force() {
        let pts = cloud(2000, 7);
        let tree = KdTree::new(&pts);
        for q in cloud(50, 99) {
            let fast = tree.nearest(&q, 12);
            let slow = brute::nearest(&pts, &q, 12);
            let fd: Vec<f32> = fast.iter().map(|n| n.dist2).collect();
            let sd: Vec<f32> = slow.iter().map(|n| n.dist2).collect();
            assert_eq!(fd.len(), 12);
            for (a, b) in fd.iter().zip(&sd) {
                assert!((a - b).abs() <= 1e-6 * b.max(1e-6), "{a} vs {b}");
            }
            let one = tree.nearest_one(&q).unwrap();
            assert!((one.dist2 - sd[0]).abs() <= 1e-6 * sd[0].max(1e-6));
        }
        assert!(KdTree::new(&[]).nearest_one(&[0.0; 3]).is_none());
    }

    #[test]
    fn nearest_within_is_the_nearest_when_it_lies_within() {
        let pts = cloud(2000, 11);
        let tree = KdTree::new(&pts);
        let (mut inside, mut outside) = (0, 0);
        for q in cloud(200, 13)
            .into_iter()
            .map(|q| [q[0], q[1], q[2] + 0.05])
        {
            let one = tree.nearest_one(&q).unwrap();
            for r in [0.02f32, 0.05, 0.1] {
                match tree.nearest_within(&q, r) {
                    Some(n) => {
                        inside += 1;
                        assert_eq!(n.index, one.index);
                        assert!(n.dist2 <= r * r);
                    }
                    None => {
                        outside += 1;
                        assert!(one.dist2 > r * r);
                    }
                }
            }
        }
        assert!(inside > 50 && outside > 50, "{inside} {outside}");
        assert!(KdTree::new(&[]).nearest_within(&[0.0; 3], 1.0).is_none());
    }

    #[test]
    fn within_matches_brute_force() {
        let pts = cloud(3000, 3);
        let tree = KdTree::new(&pts);
        for q in cloud(30, 5) {
            let mut fast: Vec<u32> = tree.within(&q, 0.08).iter().map(|n| n.index).collect();
            let mut slow: Vec<u32> = brute::within(&pts, &q, 0.08)
                .iter()
                .map(|n| n.index)
                .collect();
            fast.sort();
            slow.sort();
            assert_eq!(fast, slow);
        }
    }

    #[test]
    fn knn_of_indexed_excludes_self_and_is_thread_count_independent() {
        let pts = cloud(1500, 11);
        let tree = KdTree::new(&pts);
        let (a, da) = tree.knn_of_indexed(&pts, 8);
        let (b, db) = parallel::with_threads(1, || tree.knn_of_indexed(&pts, 8));
        assert_eq!(a, b);
        assert_eq!(da, db);
        for i in 0..pts.len() {
            assert!(!a[i * 8..i * 8 + 8].contains(&(i as u32)));
            let slow = brute::nearest(&pts, &pts[i], 9);
            assert!((slow[8].dist2 - da[i * 8 + 7]).abs() < 1e-6);
        }
    }

    #[test]
    fn empty_and_small_inputs() {
        let tree = KdTree::new(&[]);
        assert!(tree.nearest(&[0.0; 3], 4).is_empty());
        assert!(tree.within(&[0.0; 3], 1.0).is_empty());
        let pts = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let tree = KdTree::new(&pts);
        let (idx, d2) = tree.knn_of_indexed(&pts, 3);
        assert_eq!(idx, vec![1, u32::MAX, u32::MAX, 0, u32::MAX, u32::MAX]);
        assert_eq!(d2[0], 1.0);
    }
}
