//! Spatial search: k-d tree, its brute-force reference, the symmetric kNN graph, the
//! sparse-lattice hashing and brick grids they and the later stages share, and the node
//! of the bounding volume hierarchies over triangles.

pub mod brick_grid;
pub mod brute;
pub mod bvh_node;
pub mod kdtree;
pub mod knn_graph;
pub mod lattice_hash;
pub mod neighbor;
pub mod spacing;

pub use brick_grid::BrickGrid;
pub use bvh_node::BvhNode;
pub use kdtree::KdTree;
pub use knn_graph::KnnGraph;
pub use lattice_hash::{LatticeBuildHasher, LatticeHasher};
pub use neighbor::Neighbor;
pub use spacing::median_spacing;
