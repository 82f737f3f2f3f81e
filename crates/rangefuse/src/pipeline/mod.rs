//! Multi-stage workflows over the library's stages.

pub mod error;
pub mod field;
pub mod options;
pub mod out_of_core;
pub mod params;
pub mod reconstruct;
pub mod registration;
pub mod report;
pub mod scale;
pub mod summary;
pub mod support_rule;
pub mod tiles;

pub use crate::extract::Extractor;
pub use error::ReconstructError;
pub use field::{Extracted, FieldSetup};
pub use options::{BuiltParams, ReconstructOptions};
pub use out_of_core::streamed_merge;
pub use out_of_core::{
    merge, merge_streamed, plan, read_plan, reconstruct_out_of_core, run_tile, OutOfCoreError,
    OutOfCoreParams, OutOfCoreReport, PlanMisalignment, PlanRegistration, PlanRegistrationRun,
    PlanSummary, StoredPlan, TileOutcome, WorkDir,
};
pub use params::{
    AdaptiveSupport, AlignMode, ColorSource, ReconstructParams, VoxelSize, WeightUse,
};
pub use reconstruct::{reconstruct, reconstruct_with_weights};
pub use registration::{
    check_registration, refine_registration, register, register_maps, register_step, Registration,
};
pub use report::ReconstructReport;
pub use support_rule::{support_from_evidence, NoiseSupport, SmoothingMode};
pub use tiles::{
    merge_tiles, plan_tiles, reconstruct_tile, reconstruct_tiled, BrickCounts, MergeReport,
    TileMesh, TileParams, TilePlan, TileSpec, TiledReport,
};
