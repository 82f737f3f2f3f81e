//! How the pose files written by `align` and `perturb` name their scans: the library's
//! [`rangefuse::io::pose_file`] (shared with Python's `ScanSet.save_alignment`).

use std::path::Path;

use anyhow::Result;
use rangefuse::{ScanSet, Transform};

/// Each range map of `set` as (its entry in a pose file written at `output`, its
/// matrix), in order ([`rangefuse::io::pose_file::pose_entries`]).
pub fn named_poses(set: &ScanSet, output: &Path) -> Result<Vec<(String, Transform)>> {
    Ok(rangefuse::io::pose_file::pose_entries(set, output)?)
}
