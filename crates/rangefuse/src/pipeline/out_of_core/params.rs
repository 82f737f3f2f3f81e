//! The parameters of an out-of-core run, gathered in one struct because all of them
//! enter the work folder's fingerprint: a change to any of them makes the plan stale.
//! The reconstruction's are user options ([`ReconstructOptions`]), because the plan
//! file records them as such and rebuilds the parameters from them.

use super::OutOfCoreError;
use crate::normals::NormalParams;
use crate::options::{Piece, Setting};
use crate::pipeline::scale::refuse_sharp;
use crate::pipeline::tiles::{refused_cleanup, ADAPTIVE_REFUSED};
use crate::pipeline::TileParams;
use crate::pipeline::{BuiltParams, ReconstructError, ReconstructOptions, ReconstructParams};

/// Why the out-of-core path refuses the registration refinement.
pub const ALIGN_REFUSED: &[Piece] = &[
    Piece::Text("the registration refinement ("),
    Piece::Param(Setting::to("align", "on")),
    Piece::Text(") needs every range map in memory and is not available in the out-of-core path; refine the poses first and reconstruct the refined alignment with "),
    Piece::Param(Setting::given("memory_limit")),
];

/// Why the out-of-core path refuses the registration's options given without `align`
/// (the default `align auto` runs there as `off`, so they would have no effect).
pub const ALIGN_OPTIONS_REFUSED: &[Piece] = &[
    Piece::Text("the registration's options ("),
    Piece::Param(Setting::given("align_rounds")),
    Piece::Text(", "),
    Piece::Param(Setting::given("align_samples")),
    Piece::Text(", "),
    Piece::Param(Setting::given("max_motion")),
    Piece::Text(", "),
    Piece::Param(Setting::given("align_max_distance")),
    Piece::Text(", "),
    Piece::Param(Setting::given("min_overlap")),
    Piece::Text(", "),
    Piece::Param(Setting::given("align_min_weight")),
    Piece::Text(", "),
    Piece::Param(Setting::given("fixed")),
    Piece::Text(", "),
    Piece::Param(Setting::given("align_seed")),
    Piece::Text(") have no effect in the out-of-core path, which neither checks nor refines the registration; refine the poses first and reconstruct the refined alignment with "),
    Piece::Param(Setting::given("memory_limit")),
];

/// Everything that decides the result.
#[derive(Debug, Clone, Default)]
pub struct OutOfCoreParams {
    /// Reconstruction options, by name (`adaptive` and `align` are refused); the
    /// parameters are built from them ([`Self::reconstruct_params`]).
    pub options: ReconstructOptions,
    /// Normal estimation, for range maps without normals.
    pub normals: NormalParams,
    /// Tile size and memory budget.
    pub tiles: TileParams,
}

impl OutOfCoreParams {
    /// The reconstruction parameters of [`Self::options`], through the options builder
    /// (its cross-option rules and validation); refuses the options the out-of-core
    /// path cannot run (registration, adaptive support, the clean-up, explicit colour,
    /// the sharp operator and extractor), before any work.
    pub fn reconstruct_params(&self) -> Result<ReconstructParams, OutOfCoreError> {
        let built = self.options.build()?;
        supported(&built)?;
        if self.options.registration_option_given().is_some() {
            return Err(ReconstructError::Unsupported(ALIGN_OPTIONS_REFUSED).into());
        }
        refuse_sharp(&built.params)?;
        Ok(built.params)
    }
}

/// Refuses built parameters the out-of-core path cannot run: the registration
/// refinement and adaptive support, which need every range map at once, and the
/// clean-up steps other than the percentile trim ([`refused_cleanup`]).
pub(super) fn supported(built: &BuiltParams) -> Result<(), ReconstructError> {
    if built.align_requested() {
        return Err(ReconstructError::Unsupported(ALIGN_REFUSED));
    }
    if built.params.adaptive.is_some() {
        return Err(ReconstructError::Unsupported(ADAPTIVE_REFUSED));
    }
    if let Some((_, why)) = refused_cleanup(&built.params.cleanup) {
        return Err(ReconstructError::Unsupported(why));
    }
    Ok(())
}
