//! Pose files written for a scan set (`.aln`, `.conf`): what `align` and `perturb`
//! write, and Python's `ScanSet.save_alignment`. Each range map gets the entry that
//! reloads it where it is: its file named relative to the pose file's folder when the
//! file lies below it (so that the pair can be moved together), `file#k` for scan `k`
//! of a file of several, and the range map's transform after the inverse of its own
//! pose in the file (a reader applies an entry's matrix after the file's pose).

use std::path::{Path, PathBuf};

use super::align::{aln_text, conf_text};
use super::atomic::AtomicFile;
use super::error::WriteError;
use crate::scan::{ScanSet, Transform};

/// The kind of pose file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseFormat {
    /// MeshLab `.aln` (a 4x4 matrix per scan).
    Aln,
    /// Stanford `.conf` (translation and quaternion per scan: rigid poses only).
    Conf,
}

impl PoseFormat {
    /// The format of `path` (`.aln` or `.conf`, any case).
    ///
    /// # Errors
    /// [`WriteError::Invalid`] for any other extension.
    pub fn of(path: &Path) -> Result<PoseFormat, WriteError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("aln") => Ok(PoseFormat::Aln),
            Some("conf") => Ok(PoseFormat::Conf),
            _ => Err(WriteError::Invalid {
                path: path.to_path_buf(),
                message: "a pose file must end in .aln or .conf".into(),
            }),
        }
    }

    /// The text of `entries` in this format.
    pub fn text(self, entries: &[(String, Transform)]) -> String {
        match self {
            PoseFormat::Aln => aln_text(entries),
            PoseFormat::Conf => conf_text(entries),
        }
    }
}

/// How a pose file in `out_dir` names the scan file `scan`: relative to `out_dir` when
/// the file lies below it, else absolute.
pub fn name_for(scan: &Path, out_dir: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (s, d) = (abs(scan), abs(out_dir));
    s.strip_prefix(&d)
        .map(Path::to_path_buf)
        .unwrap_or(s)
        .to_string_lossy()
        .into_owned()
}

/// The entries of a pose file written at `output` for `set`: each range map's file as
/// the file names it, and the matrix that reloads it where it is (module docs).
///
/// # Errors
/// [`WriteError::Invalid`] naming `output` when a range map has no file (built from
/// arrays) or its pose in its file is singular.
pub fn pose_entries(set: &ScanSet, output: &Path) -> Result<Vec<(String, Transform)>, WriteError> {
    let dir: PathBuf = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let invalid = |message: String| WriteError::Invalid {
        path: output.to_path_buf(),
        message,
    };
    let mut entries = Vec::with_capacity(set.range_maps.len());
    for rm in &set.range_maps {
        let Some(path) = &rm.path else {
            return Err(invalid(format!(
                "range map {} has no file to name (it was not loaded from one)",
                rm.name
            )));
        };
        let mut name = name_for(path, &dir);
        if let Some(k) = rm.scan_in_file {
            name.push_str(&format!("#{k}"));
        }
        let inverse = rm.file_pose.affine_inverse().ok_or_else(|| {
            invalid(format!(
                "range map {}: its pose in {} is singular",
                rm.name,
                path.display()
            ))
        })?;
        entries.push((name, rm.transform.compose(&inverse)));
    }
    Ok(entries)
}

/// Writes the poses of `set` to `path` (`.aln` or `.conf`, from the extension), whole
/// or not at all.
///
/// # Errors
/// [`WriteError`] for another extension, a range map without a file, or a failed write.
pub fn write_poses(set: &ScanSet, path: &Path) -> Result<(), WriteError> {
    let format = PoseFormat::of(path)?;
    let text = format.text(&pose_entries(set, path)?);
    let mut f = AtomicFile::create(path)?;
    f.write_all(text.as_bytes())?;
    f.commit()
}
