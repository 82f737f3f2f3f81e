//! OFF writer (Geomview's Object File Format): `OFF`, or `COFF` with `r g b a`
//! (0 to 255, alpha 255) after each vertex's coordinates when the mesh has colours;
//! then the triangles `3 a b c`, 0-based. Normals and scalars are not kept (`NOFF`
//! normals are read by few programs).

use std::fmt::Write;
use std::path::Path;

use super::error::WriteError;
use super::mesh_output::{push_position, MeshOutput, TextOut};

/// Writes `mesh` as OFF at `path` (complete or not at all).
///
/// # Errors
/// [`WriteError::Invalid`] when the arrays disagree, [`WriteError::Io`] when the file
/// cannot be written.
pub fn write_off(path: &Path, mesh: &MeshOutput<'_>) -> Result<(), WriteError> {
    mesh.validate(path)?;
    let mut out = TextOut::create(path)?;
    let keyword = if mesh.colors.is_some() { "COFF" } else { "OFF" };
    // Writing to a String cannot fail: the results of `write!` are ignored.
    let _ = writeln!(
        out.text(),
        "{keyword}\n# written by rangefuse\n{} {} 0",
        mesh.num_vertices(),
        mesh.faces.len()
    );
    for i in 0..mesh.num_vertices() {
        let t = out.text();
        push_position(t, &mesh.positions, i);
        if let Some(c) = mesh.colors {
            let [r, g, b] = c[i];
            let _ = write!(t, " {r} {g} {b} 255");
        }
        t.push('\n');
        out.spill()?;
    }
    for [a, b, c] in mesh.faces {
        let _ = writeln!(out.text(), "3 {a} {b} {c}");
        out.spill()?;
    }
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::off::read_off;
    use crate::io::ply::Positions;

    #[test]
    fn round_trip_through_the_reader() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.off");
        let p = [
            [0.1f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 1e-7],
            [1.0, 1.0, 3.25],
        ];
        let faces = [[0, 1, 2], [2, 1, 3]];
        write_off(&path, &MeshOutput::new(Positions::F32(&p), &faces)).unwrap();
        let back = read_off(&path).unwrap();
        assert_eq!(back.faces, faces);
        for (a, b) in back.vertices.iter().zip(&p) {
            assert_eq!(a.map(|v| v as f32), *b);
        }
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("OFF\n# written by rangefuse\n4 2 0\n0.1 0 0\n"));
        // Colours make it COFF; f64 positions keep their precision.
        let w = [
            [6.0e5 + 0.123456789, 5.1e6, -1.0],
            [1.0, 2.0, 3.0],
            [0.0; 3],
        ];
        let colors = [[1u8, 2, 3], [4, 5, 6], [7, 8, 9]];
        let mut m = MeshOutput::new(Positions::F64(&w), &[[0, 1, 2]]);
        m.colors = Some(&colors);
        write_off(&path, &m).unwrap();
        let back = read_off(&path).unwrap();
        assert_eq!(back.vertices, w);
        assert_eq!(back.faces, [[0, 1, 2]]);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("COFF\n") && text.contains(" 4 5 6 255\n"),
            "{text}"
        );
    }

    #[test]
    fn an_empty_mesh_reads_back_empty() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("e.off");
        write_off(&path, &MeshOutput::new(Positions::F32(&[]), &[])).unwrap();
        let back = read_off(&path).unwrap();
        assert_eq!((back.vertices.len(), back.faces.len()), (0, 0));
    }
}
