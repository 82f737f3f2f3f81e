//! The triangle mesh the mesh readers (PLY, OFF, OBJ) return, and the fan
//! triangulation they build it with: a plain data type below both the readers and the
//! [`super::mesh::read_mesh`] dispatcher.

use super::ply::PlyData;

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
