//! Triangle meshes read from PLY, OFF or OBJ files, chosen by extension: the input of
//! `simulate` and `compare`. The readers know nothing of this dispatcher; they share
//! [`super::mesh_data`] and [`super::mesh_text`] below it.

use std::path::Path;

use super::error::LoadError;
pub use super::mesh_data::MeshData;
use super::obj::read_obj;
use super::off::read_off;
use super::ply::read_ply;

/// The mesh formats [`read_mesh`] knows, by lowercase extension.
pub const MESH_EXTENSIONS: [&str; 3] = ["ply", "off", "obj"];

/// Reads a triangle mesh from a `.ply`, `.off` or `.obj` file (by extension, any case).
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read, [`LoadError::Format`] naming the
/// line (or element) when its content is malformed, [`LoadError::UnsupportedMesh`] for
/// another extension.
pub fn read_mesh(path: &Path) -> Result<MeshData, LoadError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "ply" => Ok(read_ply(path)?.into()),
        "off" => read_off(path),
        "obj" => read_obj(path),
        _ => Err(LoadError::UnsupportedMesh {
            path: path.to_path_buf(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_extension() {
        let d = tempfile::tempdir().unwrap();
        let off = d.path().join("t.OFF");
        std::fs::write(&off, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        let obj = d.path().join("t.obj");
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let ply = d.path().join("t.ply");
        std::fs::write(
            &ply,
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        )
        .unwrap();
        let a = read_mesh(&off).unwrap();
        assert_eq!(a, read_mesh(&obj).unwrap());
        assert_eq!(a, read_mesh(&ply).unwrap());
        assert_eq!(a.faces, vec![[0, 1, 2]]);
        let stl = d.path().join("t.stl");
        std::fs::write(&stl, "solid").unwrap();
        let e = read_mesh(&stl).unwrap_err().to_string();
        assert!(
            e.contains("t.stl") && e.contains(".ply, .off or .obj"),
            "{e}"
        );
        let e = read_mesh(&d.path().join("none.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.obj: cannot read"), "{e}");
    }
}
