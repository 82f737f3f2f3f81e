//! Orientation of normals: toward the scanner, or consistently by propagation.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::linalg::dot32;
use crate::scan::Viewpoint;
use crate::spatial::{KdTree, KnnGraph};

/// Flips every normal that points away from the scanner. A range-map sample was seen by
/// its scanner, so its true normal faces it.
pub fn orient_toward(points: &[[f32; 3]], normals: &mut [[f32; 3]], vp: &Viewpoint) {
    for (p, n) in points.iter().zip(normals.iter_mut()) {
        let t = vp.toward([p[0] as f64, p[1] as f64, p[2] as f64]);
        let d = n[0] as f64 * t[0] + n[1] as f64 * t[1] + n[2] as f64 * t[2];
        if d < 0.0 {
            *n = [-n[0], -n[1], -n[2]];
        }
    }
}

/// Orients normals consistently by propagation along a minimum spanning tree of the
/// graph with edge cost `1 - |n_i . n_j|` (Hoppe et al. 1992, section 3.3): each tree
/// edge carries the orientation across the flattest direction first. In each connected
/// component the seed is the sample with the largest z, whose normal is made to point
/// toward +z.
pub fn orient_by_propagation(points: &[[f32; 3]], normals: &mut [[f32; 3]], graph: &KnnGraph) {
    let n = points.len();
    let mut done = vec![false; n];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| points[b][2].total_cmp(&points[a][2]).then(a.cmp(&b)));
    let mut heap = BinaryHeap::new();
    for &seed in &order {
        if done[seed] {
            continue;
        }
        if normals[seed][2] < 0.0 {
            normals[seed] = normals[seed].map(|v| -v);
        }
        done[seed] = true;
        push_edges(seed, normals, graph, &done, &mut heap);
        while let Some((Reverse(_cost), from, to)) = heap.pop() {
            if done[to] {
                continue;
            }
            if dot32(normals[from], normals[to]) < 0.0 {
                normals[to] = normals[to].map(|v| -v);
            }
            done[to] = true;
            push_edges(to, normals, graph, &done, &mut heap);
        }
    }
}

fn push_edges(
    i: usize,
    normals: &[[f32; 3]],
    graph: &KnnGraph,
    done: &[bool],
    heap: &mut BinaryHeap<(Reverse<u32>, usize, usize)>,
) {
    for &j in graph.row(i).0 {
        let j = j as usize;
        if !done[j] {
            let cost = 1.0 - dot32(normals[i], normals[j]).abs();
            // Costs in [0, 1] map monotonically to integers; ties break by index.
            heap.push((Reverse((cost.max(0.0) * 1e9) as u32), i, j));
        }
    }
}

/// Orients the normals of the samples `which` (filled in by PCA where the grid or the
/// faces gave none) like the majority of their `k` nearest neighbours.
pub fn orient_like_neighbors(
    points: &[[f32; 3]],
    normals: &mut [[f32; 3]],
    tree: &KdTree,
    k: usize,
    which: &[usize],
) {
    let flip: Vec<bool> = crate::parallel::map_slice(which, |&i| {
        let s: f32 = tree
            .nearest(&points[i], k)
            .iter()
            .filter(|nb| nb.index as usize != i)
            .map(|nb| dot32(normals[nb.index as usize], normals[i]))
            .sum();
        s < 0.0
    });
    for (&i, f) in which.iter().zip(flip) {
        if f {
            normals[i] = normals[i].map(|v| -v);
        }
    }
}
