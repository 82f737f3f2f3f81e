//! Surface extraction: the zero level set of a field sampled at the corners of a sparse
//! lattice, as one welded triangle mesh.

mod cell_patches;
pub mod emc;
pub mod extractor;
mod feature_flips;
pub mod marching_cubes;
pub mod tables;
pub mod tangent_plane;

pub use emc::{
    extended_marching_cubes, extended_marching_cubes_from, extended_marching_cubes_part,
    is_feature_key, EmcMesh, EmcParams, OwnedCells,
};
pub use extractor::{Extraction, Extractor, ExtractorParams, FeatureCounts, VertexField};
pub use marching_cubes::{
    lattice_point, marching_cubes, marching_cubes_cells, marching_cubes_keyed, CornerField,
    CornerValues, VertexKey,
};
pub use tangent_plane::tangent_plane_point;
