//! The result type of every neighbour query, shared by the k-d tree and its brute-force
//! reference so that the two (and their tests) do not import each other.

/// One neighbour found by a query: its index in the indexed point array and its squared
/// Euclidean distance to the query point (world units squared).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    /// Index of the neighbour in the point array the tree was built from.
    pub index: u32,
    /// Squared distance from the query point.
    pub dist2: f32,
}
