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

/// Positions (f32 bits) and faces (rotated to their least index, sorted) of a mesh
/// (PLY, OBJ or OFF, by extension): two meshes are one when these are equal.
pub fn mesh_of(p: &std::path::Path) -> (Vec<[u32; 3]>, Vec<[u32; 3]>) {
    let d = rangefuse::io::read_mesh(p).unwrap();
    let v = d
        .vertices
        .iter()
        .map(|x| x.map(|c| (c as f32).to_bits()))
        .collect();
    let mut f: Vec<[u32; 3]> = d
        .faces
        .iter()
        .map(|t| {
            let k = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    f.sort_unstable();
    (v, f)
}
