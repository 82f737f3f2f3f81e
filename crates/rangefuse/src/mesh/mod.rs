//! Triangle meshes, as produced by surface extraction, and what is done to them after:
//! trimming, the manifold split, connected components, simplification.

mod cleanup;
mod compact;
mod components;
mod manifold_split;
mod simplify;
mod trim;

pub use cleanup::{clean_up_split, CleanupParams, CleanupReport};
pub use compact::{compose_kept, remove_unused_vertices};
pub use components::{
    components, remove_small_components, triangle_area, ComponentFilter, Components,
};
pub use manifold_split::{split_non_manifold, vertex_fans, Corner, ManifoldSplit};
pub use simplify::{boundary_vertices, simplify, Simplification};
pub use trim::{
    support_percentile, trim_by_percentile, trim_by_quality, trim_by_quality_kept, PercentileTrim,
};

/// An indexed triangle mesh. Coordinates are in the scan set's frame (world minus the
/// origin), like the samples they come from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// `#V by 3` vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// `#F by 3` triangles, counter-clockwise seen from outside (the side the normals
    /// point to).
    pub faces: Vec<[u32; 3]>,
    /// `#V by 3` unit normals, or empty.
    pub normals: Vec<[f32; 3]>,
    /// `#V` per-vertex quality (for reconstructions: the sum of kernel weights at the
    /// vertex), or empty.
    pub quality: Vec<f32>,
    /// `#V` RGB vertex colours, or empty. A reconstruction sets them last, after every
    /// step that moves, drops or copies vertices ([`crate::mls::vertex_colors`]); those
    /// steps keep them when present all the same.
    pub colors: Vec<[u8; 3]>,
}

impl TriMesh {
    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.faces.len()
    }
}
