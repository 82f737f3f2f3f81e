//! The parameters of an out-of-core run, gathered in one struct because all of them
//! enter the work folder's fingerprint: a change to any of them makes the plan stale.

use crate::normals::NormalParams;
use crate::pipeline::{ReconstructParams, TileParams};

/// Everything that decides the result.
#[derive(Debug, Clone, Default)]
pub struct OutOfCoreParams {
    /// Reconstruction parameters (`adaptive` must be `None`).
    pub reconstruct: ReconstructParams,
    /// Normal estimation, for range maps without normals.
    pub normals: NormalParams,
    /// Tile size and memory budget.
    pub tiles: TileParams,
}
