//! Multi-stage workflows over the library's stages.

pub mod out_of_core;
pub mod reconstruct;
pub mod tiles;

pub use out_of_core::streamed_merge;
pub use out_of_core::{
    merge, merge_streamed, plan, read_plan, reconstruct_out_of_core, run_tile, OutOfCoreError,
    OutOfCoreParams, OutOfCoreReport, PlanSummary, StoredPlan, TileOutcome, WorkDir,
};
pub use reconstruct::{
    reconstruct, AdaptiveSupport, Extracted, FieldSetup, ReconstructError, ReconstructParams,
    ReconstructReport, VoxelSize, WeightUse,
};
pub use reconstruct::{Extractor, SharpOptions};
pub use tiles::{
    merge_tiles, plan_tiles, reconstruct_tile, reconstruct_tiled, BrickCounts, MergeReport,
    TileMesh, TileParams, TilePlan, TileSpec, TiledReport,
};
