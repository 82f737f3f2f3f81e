//! Multi-stage workflows over the library's stages.

pub mod reconstruct;

pub use reconstruct::{
    reconstruct, AdaptiveSupport, ReconstructError, ReconstructParams, ReconstructReport,
    VoxelSize, WeightUse,
};
