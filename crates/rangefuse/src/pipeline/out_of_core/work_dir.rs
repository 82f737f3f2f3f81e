//! The work folder: where each step finds the files of the others (the layout), and
//! the fingerprint that tells whether a plan already there was made from the same
//! inputs and parameters (so that a rerun can reuse it and its finished tiles).

use std::path::{Path, PathBuf};

use super::error::io_err;
use super::{OutOfCoreError, OutOfCoreParams};
use crate::io::scan_list;

/// The work folder's layout.
#[derive(Debug, Clone)]
pub struct WorkDir {
    /// The folder.
    pub root: PathBuf,
}

impl WorkDir {
    /// The folder `root` (created by [`super::plan`] when missing).
    pub fn new(root: &Path) -> Self {
        WorkDir {
            root: root.to_path_buf(),
        }
    }
    /// `plan.txt`.
    pub fn plan(&self) -> PathBuf {
        self.root.join("plan.txt")
    }
    /// The samples of tile `i`.
    pub fn samples(&self, i: usize) -> PathBuf {
        self.root.join("samples").join(format!("{i:06}.bin"))
    }
    /// The mesh of tile `i`.
    pub fn mesh(&self, i: usize) -> PathBuf {
        self.root.join("meshes").join(format!("{i:06}.mesh"))
    }
    /// The spool file `what` of range map `i` (the plan's passes between them).
    pub(super) fn map_spool(&self, i: usize, what: &str) -> PathBuf {
        self.root.join("maps").join(format!("{i:06}.{what}"))
    }
    /// The binary PLY a merge into another format writes first (then removes).
    pub(super) fn merged_ply(&self) -> PathBuf {
        self.root.join("merged.ply")
    }
    /// The merge's scratch folder.
    pub(super) fn merge_scratch(&self) -> PathBuf {
        self.root.join("merge")
    }
    /// The folders a plan fills, each emptied when a plan is made anew.
    pub(super) fn plan_folders(&self) -> [PathBuf; 3] {
        ["samples", "meshes", "maps"].map(|d| self.root.join(d))
    }
}

/// FNV-1a, 64 bits: a stable fingerprint (the standard hasher may change between
/// Rust versions).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Fingerprint of a run: the version of the work folder's formats
/// ([`super::tile_file::FORMAT_VERSION`]), the inputs (name, size, modification time
/// of every scan, and the pose its alignment file gives it) and every parameter (the
/// reconstruction's and the registration's as built from the options). The refined
/// poses follow from these (the registration is deterministic), so a plan of the same
/// fingerprint has the same poses; `plan.txt` records them.
pub fn fingerprint(inputs: &[PathBuf], params: &OutOfCoreParams) -> Result<u64, OutOfCoreError> {
    let list = scan_list(inputs)?;
    // The built parameters rather than the options' text, so that options that
    // build the same parameters (`0.5`, `.5`) are the same run.
    let built = params.built()?;
    let mut text = format!(
        "format {}|{:?}|{:?}|{:?}|{:?}|{:?}",
        super::tile_file::FORMAT_VERSION,
        built.params,
        built.align_mode,
        built.align,
        params.normals,
        params.tiles
    );
    // `smoothing auto` builds the fallback's parameters until the plan measures the
    // noise; the mode tells the runs apart (the fixed runs keep their fingerprints).
    if built.smoothing == crate::pipeline::SmoothingMode::Auto {
        text.push_str("|smoothing auto");
    }
    for i in 0..list.len() {
        let p = list.path(i);
        let m = std::fs::metadata(p).map_err(io_err(p))?;
        let t = m
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let (pose, only) = list.placement(i);
        text.push_str(&format!(
            "|{}:{}:{t}:{:?}:{only:?}",
            p.display(),
            m.len(),
            pose.m
        ));
    }
    Ok(fnv1a(text.as_bytes()))
}
