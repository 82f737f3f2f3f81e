//! Multi-stage workflows over the library's stages.

pub mod out_of_core;
pub mod reconstruct;
pub mod streamed_merge;
pub mod tiles;

pub use out_of_core::{
    merge, plan, read_plan, reconstruct_out_of_core, run_tile, OutOfCoreError, OutOfCoreParams,
    OutOfCoreReport, PlanSummary, StoredPlan, TileOutcome, WorkDir,
};
pub use reconstruct::{
    reconstruct, AdaptiveSupport, Extracted, FieldSetup, ReconstructError, ReconstructParams,
    ReconstructReport, VoxelSize, WeightUse,
};
pub use reconstruct::{Extractor, SharpOptions};
pub use streamed_merge::merge_streamed;
pub use tiles::{
    merge_tiles, plan_tiles, reconstruct_tile, reconstruct_tiled, BrickCounts, MergeReport,
    TileMesh, TileParams, TilePlan, TileSpec, TiledReport,
};
