//! Surface extraction: the zero level set of a field sampled at the corners of a sparse
//! lattice, as one welded triangle mesh.

pub mod emc;
pub mod extractor;
pub mod marching_cubes;
pub mod tables;

pub use emc::{
    extended_marching_cubes, extended_marching_cubes_from, tangent_plane_point, EmcMesh, EmcParams,
};
pub use extractor::{Extraction, Extractor, FeatureCounts, VertexField};
pub use marching_cubes::{
    lattice_point, marching_cubes, marching_cubes_keyed, CornerField, CornerValues,
    LatticeBuildHasher, LatticeHasher, VertexKey,
};
