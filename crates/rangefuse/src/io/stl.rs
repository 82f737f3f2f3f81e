//! Binary STL writer: an 80-byte header, the triangle count (u32), then per triangle
//! its unit normal (computed from the corners, counter-clockwise outward; zero for a
//! degenerate triangle), its three corners and a zero attribute word, all f32
//! little-endian. STL has no shared vertices and no per-vertex attribute, so vertex
//! normals, colours and scalars are not kept, and positions are rounded to f32 (the
//! format's only type).

use std::path::Path;

use super::atomic::AtomicFile;
use super::error::WriteError;
use super::mesh_output::MeshOutput;

/// Bytes of one facet record.
const FACET_BYTES: usize = 50;

/// The header's text. It must not begin with `solid`, which readers take for ASCII STL.
const HEADER: &[u8] = b"binary STL written by rangefuse";

/// Writes `mesh` as binary STL at `path` (complete or not at all).
///
/// # Errors
/// [`WriteError::Invalid`] when the arrays disagree or there are more than `u32::MAX`
/// triangles, [`WriteError::Io`] when the file cannot be written.
pub fn write_stl(path: &Path, mesh: &MeshOutput<'_>) -> Result<(), WriteError> {
    mesh.validate(path)?;
    let count = u32::try_from(mesh.faces.len()).map_err(|_| WriteError::Invalid {
        path: path.to_path_buf(),
        message: format!(
            "{} triangles: binary STL holds at most 2^32 - 1",
            mesh.faces.len()
        ),
    })?;
    let mut f = AtomicFile::create(path)?;
    let mut header = [0u8; 80];
    header[..HEADER.len()].copy_from_slice(HEADER);
    f.write_all(&header)?;
    f.write_all(&count.to_le_bytes())?;
    let mut buf: Vec<u8> = Vec::with_capacity(FACET_BYTES * 1024);
    for tri in mesh.faces {
        let [a, b, c] = tri.map(|i| mesh.positions.get(i as usize));
        let n = facet_normal(a, b, c);
        for v in [n, a, b, c] {
            for x in v {
                buf.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        buf.extend_from_slice(&[0, 0]);
        if buf.len() >= FACET_BYTES * 1024 {
            f.write_all(&buf)?;
            buf.clear();
        }
    }
    f.write_all(&buf)?;
    f.commit()
}

/// The unit normal of triangle `a b c` (counter-clockwise seen from the side it points
/// to), in f64; zero when the triangle has no area.
fn facet_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ply::Positions;

    /// The facets of a binary STL file: (normal, corners), checking the layout.
    fn read(bytes: &[u8]) -> Vec<([f32; 3], [[f32; 3]; 3])> {
        assert!(bytes.len() >= 84 && !bytes.starts_with(b"solid"));
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
        assert_eq!(bytes.len(), 84 + n * FACET_BYTES);
        let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        (0..n)
            .map(|k| {
                let o = 84 + k * FACET_BYTES;
                let v = |j: usize| [0, 1, 2].map(|a| f(o + 12 * j + 4 * a));
                assert_eq!(&bytes[o + 48..o + 50], &[0, 0]);
                (v(0), [v(1), v(2), v(3)])
            })
            .collect()
    }

    #[test]
    fn facets_with_their_normals() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.STL");
        let p = [
            [0.0f32, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 2.0],
        ];
        // Two faces of a tetrahedron, counter-clockwise from outside, and a degenerate one.
        let faces = [[0, 2, 1], [0, 1, 3], [0, 0, 1]];
        write_stl(&path, &MeshOutput::new(Positions::F32(&p), &faces)).unwrap();
        let facets = read(&std::fs::read(&path).unwrap());
        assert_eq!(facets.len(), 3);
        assert_eq!(facets[0], ([0.0, 0.0, -1.0], [p[0], p[2], p[1]]));
        assert_eq!(facets[1], ([0.0, -1.0, 0.0], [p[0], p[1], p[3]]));
        assert_eq!(facets[2].0, [0.0; 3]);
    }

    #[test]
    fn empty_mesh_and_bad_index() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("e.stl");
        write_stl(&path, &MeshOutput::new(Positions::F64(&[]), &[])).unwrap();
        assert!(read(&std::fs::read(&path).unwrap()).is_empty());
        std::fs::remove_file(&path).unwrap();
        let p = [[0.0f64; 3]; 2];
        assert!(write_stl(&path, &MeshOutput::new(Positions::F64(&p), &[[0, 1, 2]])).is_err());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
    }
}
