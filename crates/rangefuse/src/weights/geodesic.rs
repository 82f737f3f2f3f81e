//! Geodesic distance to the border of a range map (paper section 4.1): multi-source
//! Dijkstra over the neighbourhood graph, border samples at 0, edge lengths Euclidean;
//! and the geodesic weight that ramps from the border into the interior.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::spatial::KnnGraph;

/// Shortest-path length (world units, `#P`) in `graph` from every sample to the nearest
/// sample flagged in `border`. `f32::INFINITY` where no border sample is reachable:
/// a range map without border (a closed scan), or a component without one.
pub fn geodesic_distance(graph: &KnnGraph, border: &[bool]) -> Vec<f32> {
    let n = graph.len();
    let mut dist = vec![f64::INFINITY; n];
    // Non-negative f64 order equals the order of their bit patterns; ties by index.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    for (i, &b) in border.iter().enumerate() {
        if b {
            dist[i] = 0.0;
            heap.push(Reverse((0f64.to_bits(), i as u32)));
        }
    }
    while let Some(Reverse((bits, i))) = heap.pop() {
        let d = f64::from_bits(bits);
        let i = i as usize;
        if d > dist[i] {
            continue;
        }
        let (nb, len) = graph.row(i);
        for (&j, &l) in nb.iter().zip(len) {
            let nd = d + l as f64;
            if nd < dist[j as usize] {
                dist[j as usize] = nd;
                heap.push(Reverse((nd.to_bits(), j)));
            }
        }
    }
    dist.into_iter().map(|d| d as f32).collect()
}

/// `3 t^2 - 2 t^3`.
pub fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The geodesic weight `max(smoothstep(min(g / blend, 1)), floor)` of each distance
/// (docs/design.md section 4): 0 at the border rising smoothly to 1 at `blend` (world units)
/// and beyond; `floor` keeps thin scans from vanishing. Infinite distances give 1.
pub fn geodesic_weight(distance: &[f32], blend: f32, floor: f32) -> Vec<f32> {
    distance
        .iter()
        .map(|&g| {
            let t = if blend > 0.0 {
                (g / blend).min(1.0)
            } else {
                1.0
            };
            smoothstep(if t.is_nan() { 1.0 } else { t }).max(floor)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dijkstra_on_a_line_and_without_border() {
        let pts: Vec<[f32; 3]> = (0..11).map(|i| [i as f32, 0.0, 0.0]).collect();
        let g = KnnGraph::build(&pts, 2);
        let mut border = vec![false; 11];
        border[0] = true;
        border[10] = true;
        let d = geodesic_distance(&g, &border);
        assert_eq!(
            d,
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.0]
        );
        let none = geodesic_distance(&g, &[false; 11]);
        assert!(none.iter().all(|v| v.is_infinite()));
        assert_eq!(geodesic_weight(&none, 2.0, 1e-3), vec![1.0; 11]);
    }

    #[test]
    fn weight_ramp() {
        let w = geodesic_weight(&[0.0, 0.5, 1.0, 2.0], 1.0, 1e-3);
        assert_eq!(w, vec![1e-3, 0.5, 1.0, 1.0]);
        assert_eq!(smoothstep(0.25), 0.15625);
    }
}
