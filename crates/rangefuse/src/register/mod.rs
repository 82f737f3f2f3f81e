//! Multi-view registration refinement: the range maps' poses corrected before merging.
//!
//! Weights and adaptive support make a merge of misaligned range maps smooth, but they
//! cannot put a sheet back where it belongs; this module can. Starting from the given
//! poses it finds the overlapping pairs of range maps ([`find_pairs`]), aligns each pair
//! with a robust point-to-plane ICP on samples away from the scan borders
//! ([`icp_pair`]; Chen and Medioni 1992, with Tukey-weighted residuals), and then moves
//! all range maps at once so that the pairwise alignments hold together
//! ([`solve_poses`]: Pulli, "Multiview registration for large data sets", 3DIM 1999:
//! each aligned pair leaves a set of virtual point pairs, and one least-squares problem
//! over all poses, one held fixed, brings every pair together). A few rounds of both
//! steps give [`align`].
//!
//! Safeguards: a pair with too little overlap, too few matches, or whose ICP diverges
//! (residual growing, too few inliers, a motion beyond the limit) is left out and
//! reported; a range map that the refinement would move farther than
//! [`AlignParams::max_motion`] is held at its input pose and reported.

mod align;
mod assess;
mod error;
mod icp;
mod map_source;
mod pair_screen;
mod pairs;
mod params;
mod pose_graph;
mod surface;

pub use align::{
    align, align_maps, align_with_weights, AlignReport, PairReport, PairStatus, ScanReport,
};
pub use assess::{
    assess_alignment, assess_maps, AlignAssessment, PairEvidence, ScanEvidence, REFINE_RATIO,
};
pub use error::RegisterError;
pub use icp::{icp_pair, IcpResult};
pub use map_source::{InMemoryMaps, MapSource, MovableMaps};
pub use pair_screen::{DROP_RESIDUAL_RATIO, MIN_PAIRS_TO_COMPARE, RESIDUAL_FLOOR};
pub use pairs::{find_pairs, pair_residual, residual_summary, Overlap, ResidualSummary};
pub use params::AlignParams;
pub use pose_graph::{solve_poses, solve_poses_dense, PointPairs};
pub use surface::{Motion, ScanSurface};
