//! Out-of-core reconstruction (docs/design.md section 9): the scans are streamed one range
//! map at a time into tile files in a work folder, each tile is reconstructed on its
//! own (any process, any machine that sees the folder), and the tiles' meshes are
//! welded into one PLY. The result is the in-core mesh of [`super::reconstruct()`]
//! with the same parameters (same vertices in the same order, same faces up to order).
//!
//! Three steps, each restartable:
//! - [`plan`]: streams the input and writes `samples/NNNNNN.bin` (the samples of each
//!   tile and its halo, [`tile_file`]) and, last, `plan.txt` ([`plan_file`]). A rerun
//!   with the same inputs and parameters finds `plan.txt` (same fingerprint,
//!   [`fingerprint`]) and does nothing. The same plan in steps, for a caller that
//!   runs each range map's pass as its own task: [`plan_start`], [`plan_range_map`]
//!   for each range map (any order, any process), [`plan_finish`].
//! - [`run_tile`]: reconstructs one tile into `meshes/NNNNNN.mesh` (written atomically),
//!   or reuses it when present: idempotent.
//! - [`merge`]: welds every tile's mesh by global lattice edge id and writes the PLY,
//!   streamed ([`merge_streamed`]).
//!
//! The layers, lowest first: [`error`], the byte and file formats ([`tile_file`],
//! [`plan_file`]) over the [`work_dir`] layout; then the steps ([`plan`](mod@plan),
//! [`tile`], [`streamed_merge`] and [`merge`](mod@merge)), and [`reconstruct`] over
//! them. No lower module uses a higher one.
//!
//! The registration step (`align auto` or `on`) runs in the plan, between the weights
//! pass and the sample filter, on the spooled range maps a pair at a time
//! ([`registration`]): the in-core poses, byte for byte.
//!
//! Adaptive support's misalignment measure runs in the plan too, after the
//! registration, block by block over the spools within the memory limit
//! ([`misalignment`](mod@misalignment)): the in-core values, bit for bit.
//!
//! Not available here: `min_component` and `target_faces` are refused, one line each
//! ([`crate::pipeline::tiles::refused_cleanup`]); the percentile `trim` runs in the merge.
//! Vertex colours travel in the sample and tile files ([`tile_file::ColorField`]).
//! The triangles come in the in-core order (merged by cell, docs/design.md section
//! 7.1), so the output is the in-core file, byte for byte.

pub mod error;
mod le_bytes;
pub mod merge;
mod misalignment;
pub mod params;
pub mod plan;
pub mod plan_file;
pub mod reconstruct;
pub mod registration;
pub mod streamed_merge;
pub mod tile;
pub mod tile_file;
mod weight_spool;
pub mod work_dir;

pub use error::OutOfCoreError;
pub use merge::merge;
pub use params::OutOfCoreParams;
pub use plan::{
    plan, plan_finish, plan_range_map, plan_start, MapPass, PlanStart, PlanSummary,
    BYTES_PER_MAP_SAMPLE,
};
pub use plan_file::{read_plan, PlanMisalignment, PlanRegistration, StoredPlan};
pub use reconstruct::{reconstruct_out_of_core, OutOfCoreReport};
pub use registration::PlanRegistrationRun;
pub use streamed_merge::merge_streamed;
pub use tile::{run_tile, TileOutcome};
pub use work_dir::{fingerprint, WorkDir};
