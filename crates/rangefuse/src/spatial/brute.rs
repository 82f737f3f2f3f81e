//! Naive O(N) neighbour search: the reference that the k-d tree is tested against.

use super::neighbor::Neighbor;

fn dist2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Every point of `points` that `keep` accepts, sorted by (distance to `q`, index).
fn ranked(points: &[[f32; 3]], q: &[f32; 3], keep: impl Fn(&Neighbor) -> bool) -> Vec<Neighbor> {
    let mut all: Vec<Neighbor> = points
        .iter()
        .enumerate()
        .map(|(i, p)| Neighbor {
            index: i as u32,
            dist2: dist2(p, q),
        })
        .filter(keep)
        .collect();
    all.sort_by(|a, b| a.dist2.total_cmp(&b.dist2).then(a.index.cmp(&b.index)));
    all
}

/// The `k` nearest of `points` to `q`, sorted by (distance, index).
pub fn nearest(points: &[[f32; 3]], q: &[f32; 3], k: usize) -> Vec<Neighbor> {
    let mut all = ranked(points, q, |_| true);
    all.truncate(k);
    all
}

/// All of `points` within `radius` of `q` (inclusive), sorted by (distance, index).
pub fn within(points: &[[f32; 3]], q: &[f32; 3], radius: f32) -> Vec<Neighbor> {
    let r2 = radius * radius;
    ranked(points, q, |n| n.dist2 <= r2)
}
