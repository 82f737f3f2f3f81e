//! The parameters of an out-of-core run, gathered in one struct because all of them
//! enter the work folder's fingerprint: a change to any of them makes the plan stale.
//! The reconstruction's are user options ([`ReconstructOptions`]), because the plan
//! file records them as such and rebuilds the parameters from them.

use super::OutOfCoreError;
use crate::normals::NormalParams;
use crate::pipeline::scale::refuse_sharp;
use crate::pipeline::tiles::refused_cleanup;
use crate::pipeline::TileParams;
use crate::pipeline::{BuiltParams, ReconstructError, ReconstructOptions, ReconstructParams};

/// Everything that decides the result.
#[derive(Debug, Clone, Default)]
pub struct OutOfCoreParams {
    /// Reconstruction options, by name; the parameters are
    /// built from them ([`Self::reconstruct_params`]), the registration's too
    /// ([`Self::built`]: the plan runs it on its spools, `registration.rs`).
    pub options: ReconstructOptions,
    /// Normal estimation, for range maps without normals.
    pub normals: NormalParams,
    /// Tile size and memory budget.
    pub tiles: TileParams,
}

impl OutOfCoreParams {
    /// The reconstruction parameters of [`Self::options`], through the options builder
    /// (its cross-option rules and validation); refuses the options the out-of-core
    /// path cannot run (the clean-up other than the trim, the sharp extractor), before
    /// any work.
    pub fn reconstruct_params(&self) -> Result<ReconstructParams, OutOfCoreError> {
        Ok(self.built()?.params)
    }

    /// The reconstruction's and the registration's parameters of [`Self::options`]
    /// (the registration's mode and parameters with them), checked as
    /// [`Self::reconstruct_params`] checks them.
    pub fn built(&self) -> Result<BuiltParams, OutOfCoreError> {
        let built = self.options.build()?;
        supported(&built)?;
        refuse_sharp(&built.params)?;
        Ok(built)
    }
}

/// Refuses built parameters the out-of-core path cannot run: the clean-up steps other
/// than the percentile trim ([`refused_cleanup`]). The registration runs (on the
/// plan's spools, pair by pair: `registration.rs`), and so does adaptive support (its
/// measure block by block in the plan: `misalignment.rs`).
pub(super) fn supported(built: &BuiltParams) -> Result<(), ReconstructError> {
    if let Some((_, why)) = refused_cleanup(&built.params.cleanup) {
        return Err(ReconstructError::Unsupported(why));
    }
    Ok(())
}
