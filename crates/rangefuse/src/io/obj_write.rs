//! Wavefront OBJ writer: `v` (with `r g b` in [0, 1] after the coordinates when the
//! mesh has colours, the extension MeshLab, Blender and trimesh read), `vn` when it has
//! normals, and `f` (`f a//a b//b c//c` with normals), 1-based. Scalars are not kept
//! (OBJ has no place for them).

use std::fmt::Write;
use std::path::Path;

use super::error::WriteError;
use super::mesh_output::{push_position, MeshOutput, TextOut};

/// Writes `mesh` as OBJ at `path` (complete or not at all).
///
/// # Errors
/// [`WriteError::Invalid`] when the arrays disagree, [`WriteError::Io`] when the file
/// cannot be written.
pub fn write_obj(path: &Path, mesh: &MeshOutput<'_>) -> Result<(), WriteError> {
    mesh.validate(path)?;
    let mut out = TextOut::create(path)?;
    // Writing to a String cannot fail: the results of `write!` are ignored.
    let _ = writeln!(
        out.text(),
        "# written by rangefuse: {} vertices, {} triangles",
        mesh.num_vertices(),
        mesh.faces.len()
    );
    for i in 0..mesh.num_vertices() {
        let t = out.text();
        t.push_str("v ");
        push_position(t, &mesh.positions, i);
        if let Some(c) = mesh.colors {
            let [r, g, b] = c[i].map(|v| f32::from(v) / 255.0);
            let _ = write!(t, " {r} {g} {b}");
        }
        t.push('\n');
        out.spill()?;
    }
    if let Some(normals) = mesh.normals {
        for n in normals {
            let _ = writeln!(out.text(), "vn {} {} {}", n[0], n[1], n[2]);
            out.spill()?;
        }
    }
    for f in mesh.faces {
        let [a, b, c] = f.map(|i| u64::from(i) + 1);
        let _ = if mesh.normals.is_some() {
            writeln!(out.text(), "f {a}//{a} {b}//{b} {c}//{c}")
        } else {
            writeln!(out.text(), "f {a} {b} {c}")
        };
        out.spill()?;
    }
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::obj::read_obj;
    use crate::io::ply::Positions;

    #[test]
    fn round_trip_through_the_reader() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.obj");
        let p = [
            [0.1f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 1e-7],
            [1.0, 1.0, 3.25],
        ];
        let faces = [[0, 1, 2], [2, 1, 3]];
        let normals = [[0.0f32, 0.0, 1.0]; 4];
        let colors = [[255u8, 0, 0], [0, 255, 0], [0, 0, 255], [10, 20, 30]];
        let mut m = MeshOutput::new(Positions::F32(&p), &faces);
        m.normals = Some(&normals);
        m.colors = Some(&colors);
        write_obj(&path, &m).unwrap();
        let back = read_obj(&path).unwrap();
        assert_eq!(back.faces, faces);
        for (a, b) in back.vertices.iter().zip(&p) {
            assert_eq!(a.map(|v| v as f32), *b);
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\nv 0.1 0 0 1 0 0\n"), "{text}");
        assert!(text.contains("\nvn 0 0 1\n") && text.contains("\nf 3//3 2//2 4//4\n"));
        // Without normals or colours, f64 positions at full precision.
        let w = [
            [6.0e5 + 0.123456789, 5.1e6, -1.0],
            [1.0, 2.0, 3.0],
            [0.0; 3],
        ];
        write_obj(&path, &MeshOutput::new(Positions::F64(&w), &[[0, 1, 2]])).unwrap();
        let back = read_obj(&path).unwrap();
        assert_eq!(back.vertices, w);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.ends_with("\nf 1 2 3\n") && !text.contains("vn"),
            "{text}"
        );
    }

    #[test]
    fn inconsistent_arrays_are_refused_and_leave_nothing() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.obj");
        let p = [[0.0f32; 3]; 3];
        let e = write_obj(&path, &MeshOutput::new(Positions::F32(&p), &[[0, 1, 3]]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.obj") && e.contains("face index 3 out of range"),
            "{e}"
        );
        let mut m = MeshOutput::new(Positions::F32(&p), &[]);
        let n = [[0.0f32; 3]; 2];
        m.normals = Some(&n);
        assert!(write_obj(&path, &m).is_err());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
    }
}
