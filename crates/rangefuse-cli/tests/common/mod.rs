//! What every command-line integration test needs: the repository root and a way to
//! run `rangefuse` in process, capturing its exit code and output.

// Each test file is its own crate and uses a part of these.
#![allow(dead_code)]

use std::path::PathBuf;

/// The repository root (canonical when it can be).
pub fn repo() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    p.canonicalize().unwrap_or(p)
}

/// Runs `rangefuse ARGS` through [`rangefuse_cli::run_with`]: exit code, stdout, stderr.
pub fn run(args: &[&str]) -> (i32, String, String) {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut all = vec!["rangefuse"];
    all.extend_from_slice(args);
    let code = rangefuse_cli::run_with(all, &mut out, &mut err);
    (
        code,
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    )
}

/// The topology of the PLY mesh at `path`, checked: no non-manifold vertex or edge
/// (every output mesh is manifold). Returns the check's report.
pub fn assert_manifold(path: &std::path::Path) -> rangefuse::metrics::MeshReport {
    let d = rangefuse::io::ply::read_ply(path).unwrap();
    let r = rangefuse::metrics::check_mesh(&rangefuse::metrics::MeshView::new(&d.points, &d.faces))
        .unwrap();
    assert!(r.is_manifold(), "{}: {r:?}", path.display());
    r
}
