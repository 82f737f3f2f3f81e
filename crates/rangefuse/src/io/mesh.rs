//! Triangle meshes read from PLY, OFF or OBJ files, chosen by extension (the input of
//! `simulate` and `compare`), and written as PLY, OBJ, STL, OFF or GLB in the format
//! [`MeshFormat::from_path`] chose (the outputs of `reconstruct`, `merge`, `compare
//! --distances` and `Mesh.save`). The readers and writers know nothing of these
//! dispatchers; they share [`super::mesh_data`], [`super::mesh_text`] and
//! [`super::mesh_output`] below them.

use std::path::Path;

use super::error::{LoadError, WriteError};
use super::glb::write_glb;
pub use super::mesh_data::MeshData;
pub use super::mesh_format::MeshFormat;
pub use super::mesh_output::MeshOutput;
use super::obj::read_obj;
use super::obj_write::write_obj;
use super::off::read_off;
use super::off_write::write_off;
use super::ply::{read_ply, write_ply, Encoding, PlyOutput};
use super::stl::write_stl;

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

/// Writes `mesh` at `path` in `format` (complete or not at all: through
/// [`super::atomic::AtomicFile`]). Each format keeps what it can hold
/// ([`MeshFormat`] lists it).
///
/// # Errors
/// [`WriteError::Invalid`] when the arrays disagree, [`WriteError::Io`] when the file
/// cannot be written.
pub fn save_mesh(path: &Path, mesh: &MeshOutput<'_>, format: MeshFormat) -> Result<(), WriteError> {
    match format {
        MeshFormat::Ply { ascii } => {
            let mut out = PlyOutput::points(mesh.positions);
            out.normals = mesh.normals;
            out.scalars = mesh.scalars.clone();
            out.colors = mesh.colors;
            out.faces = mesh.faces;
            let enc = if ascii {
                Encoding::Ascii
            } else {
                Encoding::BinaryLittleEndian
            };
            write_ply(path, &out, enc)
        }
        MeshFormat::Obj => write_obj(path, mesh),
        MeshFormat::Stl => write_stl(path, mesh),
        MeshFormat::Off => write_off(path, mesh),
        MeshFormat::Glb => write_glb(path, mesh),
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

    #[test]
    fn save_by_format_reads_back() {
        use super::super::ply::Positions;
        let d = tempfile::tempdir().unwrap();
        let p = [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.5],
            [1.0, 1.0, 0.25],
        ];
        let faces = [[0, 1, 2], [2, 1, 3]];
        let q = [1.0f32, 2.0, 3.0, 4.0];
        let mut m = MeshOutput::new(Positions::F32(&p), &faces);
        m.scalars.push(("quality", &q));
        let want: Vec<[f64; 3]> = p.iter().map(|v| v.map(f64::from)).collect();
        for name in ["a.ply", "b.PLY", "c.obj", "d.off"] {
            let path = d.path().join(name);
            let format = MeshFormat::from_path(&path, name == "b.PLY").unwrap();
            save_mesh(&path, &m, format).unwrap();
            let back = read_mesh(&path).unwrap();
            assert_eq!(
                (back.vertices.as_slice(), back.faces.as_slice()),
                (&want[..], &faces[..])
            );
        }
        let ascii = std::fs::read(d.path().join("b.PLY")).unwrap();
        assert!(ascii.starts_with(b"ply\nformat ascii 1.0\n"));
        let binary = read_ply(&d.path().join("a.ply")).unwrap();
        assert_eq!(binary.attributes, vec![("quality".to_string(), q.to_vec())]);
        for name in ["e.stl", "f.glb"] {
            let path = d.path().join(name);
            save_mesh(&path, &m, MeshFormat::from_path(&path, false).unwrap()).unwrap();
            assert!(std::fs::metadata(&path).unwrap().len() > 84);
        }
    }
}
