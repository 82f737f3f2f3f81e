//! Multi-stage workflows over the library's stages.

pub mod reconstruct;
pub mod tiles;

pub use reconstruct::{
    reconstruct, AdaptiveSupport, ReconstructError, ReconstructParams, ReconstructReport,
    VoxelSize, WeightUse, FieldSetup, Extracted,
};
pub use tiles::{
    merge_tiles, plan_tiles, reconstruct_tile, reconstruct_tiled, MergeReport, TileMesh, TileParams,
    TilePlan, TileSpec, TiledReport,
};
