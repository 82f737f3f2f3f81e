//! Shared helpers of the integration tests.

#![allow(dead_code)]

use std::path::PathBuf;

/// The repository root.
pub fn repo_root() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    p.canonicalize().unwrap_or(p)
}

/// `data/<sub>` of the repository: the bundled scans and Stanford's reconstruction
/// (`data/bunny/reconstruction/bun_zipper.ply`, `data/happy/`). Part of every
/// checkout, so no test that measures against them can pass without measuring.
pub fn data(sub: &str) -> PathBuf {
    let p = repo_root().join("data").join(sub);
    assert!(p.exists(), "{} is missing from this checkout", p.display());
    p
}

/// Stanford's reconstruction of the bunny, in the frame of the demo scans.
pub fn zipper() -> PathBuf {
    data("bunny/reconstruction/bun_zipper.ply")
}

/// The bundled demo: `data/bunny/bun.conf`.
pub fn demo_conf() -> PathBuf {
    repo_root().join("data/bunny/bun.conf")
}
