//! How the pose files written by `align` and `perturb` name their scans: relative to the
//! output's folder when the scan lies below it, so that the pair can be moved together.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use rangefuse::{ScanSet, Transform};

/// How the output names a scan file: relative to the output's folder when the file
/// lies below it, else absolute.
pub fn name_for(scan: &Path, out_dir: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (s, d) = (abs(scan), abs(out_dir));
    s.strip_prefix(&d)
        .map(Path::to_path_buf)
        .unwrap_or(s)
        .to_string_lossy()
        .into_owned()
}

/// Each range map of `set` as (its file named for a pose file written at `output`, its
/// pose), in order; an error when a range map has no file.
pub fn named_poses(set: &ScanSet, output: &Path) -> Result<Vec<(String, Transform)>> {
    let dir: PathBuf = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut scans = Vec::with_capacity(set.range_maps.len());
    for rm in &set.range_maps {
        let Some(path) = &rm.path else {
            bail!("range map {} has no file to name in the output", rm.name);
        };
        scans.push((name_for(path, &dir), rm.transform));
    }
    Ok(scans)
}
