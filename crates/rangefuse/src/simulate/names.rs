//! Names of the files written by [`super::write_simulation`], relative to its folder.
//! Shared by the writer and the JSON report that lists them, so neither imports the
//! other.

/// Stanford alignment with the registered poses.
pub const CONF: &str = "scans.conf";
/// MeshLab alignment with the registered poses.
pub const ALN: &str = "scans.aln";
/// Stanford alignment with the true poses.
pub const TRUE_CONF: &str = "true_poses.conf";
/// The ground-truth mesh.
pub const TRUTH: &str = "truth.ply";
/// Parameters and poses.
pub const JSON: &str = "simulation.json";
