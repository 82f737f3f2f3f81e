//! The node of a bounding volume hierarchy kept as a flat array in depth-first order,
//! and the joining of subtrees built apart: shared by the hierarchies over triangles
//! (`metrics::MeshDistance` for point queries, `simulate::RayBvh` for rays), which
//! build and search it each their own way (median split and box distance; surface area
//! heuristic and slab test).

/// One box of a hierarchy. A leaf (`count > 0`) holds the primitives
/// `first..first + count` of the hierarchy's leaf-ordered array; an inner node
/// (`count == 0`) has its first child right after it in the node array and its second
/// child at `first`. Bounds are f32 offsets from the hierarchy's centre (world units):
/// half the memory of f64 bounds, which matters because searches are bound by memory
/// traffic.
#[derive(Debug, Clone, Copy)]
pub struct BvhNode {
    /// Lowest corner of the box, relative to the centre.
    pub lo: [f32; 3],
    /// Highest corner of the box, relative to the centre.
    pub hi: [f32; 3],
    /// A leaf's first primitive; an inner node's second child.
    pub first: u32,
    /// A leaf's number of primitives; 0 for an inner node.
    pub count: u32,
}

impl BvhNode {
    /// The node of the exact box `[lo, hi]` (world units, f64) relative to `center`,
    /// rounded outward to f32, so that the stored box contains the exact one (its
    /// distance stays a lower bound of its primitives').
    pub fn outward(lo: [f64; 3], hi: [f64; 3], center: &[f64; 3], first: u32, count: u32) -> Self {
        let down = |x: f64| {
            let y = x as f32;
            if y as f64 > x {
                y.next_down()
            } else {
                y
            }
        };
        let up = |x: f64| {
            let y = x as f32;
            if (y as f64) < x {
                y.next_up()
            } else {
                y
            }
        };
        BvhNode {
            lo: [0, 1, 2].map(|k| down(lo[k] - center[k])),
            hi: [0, 1, 2].map(|k| up(hi[k] - center[k])),
            first,
            count,
        }
    }

    /// Squared distance from `q` (relative to the centre) to the box (0 inside).
    /// Plain comparisons rather than `f64::max`, whose NaN handling costs several
    /// instructions in the hottest loop (`q` must be finite).
    #[inline]
    pub fn distance_squared(&self, q: &[f64; 3]) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let below = self.lo[k] as f64 - q[k];
            let above = q[k] - self.hi[k] as f64;
            let d = if below > above { below } else { above };
            if d > 0.0 {
                d2 += d * d;
            }
        }
        d2
    }
}

/// Appends `sub`, a subtree built with its own node indices (its root at 0), to
/// `nodes`, shifting its inner nodes' links to their place in `nodes`.
pub fn append_subtree(nodes: &mut Vec<BvhNode>, sub: Vec<BvhNode>) {
    let base = nodes.len() as u32;
    nodes.extend(sub.into_iter().map(|mut n| {
        if n.count == 0 {
            n.first += base;
        }
        n
    }));
}
