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
///
/// The pose written is the one that reloads to the same placement: the range map's
/// transform after the inverse of its own pose in its file (a reader applies an
/// entry's transform after the file's pose). A scan of a file of several is named
/// `file#k`, `k` its index in the file, so that each scan gets its own entry.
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
        let mut name = name_for(path, &dir);
        if let Some(k) = rm.scan_in_file {
            name.push_str(&format!("#{k}"));
        }
        let Some(inverse) = rm.file_pose.affine_inverse() else {
            bail!(
                "range map {}: its pose in {} is singular",
                rm.name,
                path.display()
            );
        };
        scans.push((name, rm.transform.compose(&inverse)));
    }
    Ok(scans)
}
