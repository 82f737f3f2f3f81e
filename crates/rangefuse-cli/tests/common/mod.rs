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

/// Two bunny scans, as paths (taken as aligned, which they are not: the tiled-path
/// tests compare a mesh with itself, so it does not matter).
pub fn scans() -> Vec<String> {
    ["bun000.ply", "bun045.ply"]
        .iter()
        .map(|f| {
            repo()
                .join("data/bunny")
                .join(f)
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

/// Positions (f32 bits) and faces, in order, of a mesh (PLY, OBJ or OFF, by
/// extension): two meshes are one when these are equal (the tiled path writes the
/// in-core triangles in the in-core order).
pub fn mesh_of(p: &std::path::Path) -> (Vec<[u32; 3]>, Vec<[u32; 3]>) {
    let d = rangefuse::io::read_mesh(p).unwrap();
    let v = d
        .vertices
        .iter()
        .map(|x| x.map(|c| (c as f32).to_bits()))
        .collect();
    (v, d.faces)
}

/// Asserts that the files `a` and `b` hold the same bytes (the tiled path's PLY is the
/// in-core one, byte for byte).
pub fn assert_same_bytes(a: &std::path::Path, b: &std::path::Path) {
    assert!(
        std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
        "{} and {} differ",
        a.display(),
        b.display()
    );
}
