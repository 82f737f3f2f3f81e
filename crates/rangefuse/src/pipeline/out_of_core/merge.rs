//! The merge step: once every tile of a plan is done, their meshes are welded into the
//! output PLY. Checks first that no tile is missing and that every tile file verifies
//! (its size, the plan's fingerprint, its checksum), so that an unfinished or damaged
//! work folder gives one error naming the tile to run rather than a mesh with holes.

use std::path::Path;

use super::streamed_merge::merge_streamed;
use super::tile_file::verify_tile;
use super::{OutOfCoreError, StoredPlan, WorkDir};
use crate::pipeline::MergeReport;

/// Welds the tiles of `work` into one mesh and writes it to `output` (binary PLY,
/// world coordinates, normals and quality per vertex), streamed: the mesh need not fit
/// in memory ([`merge_streamed`]; scratch files in `merge/` of the work folder).
/// Every tile must be done.
pub fn merge(
    work: &WorkDir,
    stored: &StoredPlan,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    let mut paths = Vec::with_capacity(stored.plan.tiles.len());
    for i in 0..stored.plan.tiles.len() {
        let path = work.mesh(i);
        if !path.is_file() {
            return Err(OutOfCoreError::TileMissing { index: i, path });
        }
        verify_tile(&path, stored.fingerprint)?;
        paths.push(path);
    }
    merge_streamed(
        &paths,
        &work.merge_scratch(),
        stored.scan_origin,
        stored.plan.min_quality,
        output,
    )
}
