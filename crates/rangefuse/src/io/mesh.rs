//! Triangle meshes read from PLY, OFF or OBJ files, chosen by extension: the input of
//! `simulate` and `compare`.

use std::path::Path;

use super::error::LoadError;
use super::ply::{read_ply, PlyData};

/// A triangle mesh as read from a file, in the file's frame (no transform applied).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    /// `#V by 3` vertex positions (f64 whatever the stored type), file units.
    pub vertices: Vec<[f64; 3]>,
    /// `#F by 3` triangles, 0-based (polygons fan-triangulated).
    pub faces: Vec<[u32; 3]>,
    /// Polygons with fewer than 3 vertices that were skipped.
    pub degenerate_faces: usize,
}

impl MeshData {
    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.faces.len()
    }
}

impl From<PlyData> for MeshData {
    fn from(d: PlyData) -> Self {
        MeshData {
            vertices: d.points,
            faces: d.faces,
            degenerate_faces: d.degenerate_faces,
        }
    }
}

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
        "off" => super::off::read_off(path),
        "obj" => super::obj::read_obj(path),
        _ => Err(LoadError::UnsupportedMesh {
            path: path.to_path_buf(),
        }),
    }
}

/// Reads a whole file, mapping failures to [`LoadError::Read`].
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Whitespace-separated tokens of one line (ASCII whitespace; a `#` starts a comment).
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    let end = line.iter().position(|&c| c == b'#').unwrap_or(line.len());
    line[..end]
        .split(|c| c.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// A token shown in an error message: at most 40 characters, lossy UTF-8.
pub(crate) fn shown(t: &[u8]) -> String {
    String::from_utf8_lossy(&t[..t.len().min(40)]).into_owned()
}

/// A finite f64 from a token.
pub(crate) fn finite(t: &[u8]) -> Option<f64> {
    std::str::from_utf8(t)
        .ok()?
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

/// Fan triangulation of a polygon of 0-based indices onto `faces`; polygons of fewer
/// than 3 vertices count as degenerate.
pub(crate) fn push_polygon(poly: &[u32], faces: &mut Vec<[u32; 3]>, degenerate: &mut usize) {
    if poly.len() < 3 {
        *degenerate += 1;
        return;
    }
    for k in 1..poly.len() - 1 {
        faces.push([poly[0], poly[k], poly[k + 1]]);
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
