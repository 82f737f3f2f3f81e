//! What the metrics read from a mesh: vertex positions as f64 and `#F by 3` triangles.
//!
//! The metrics work in f64 whatever the storage, so that distances far below the f32
//! precision of the coordinates (scan noise of 10^-5 of the object's size) come out
//! exact. [`Surface`] is implemented for [`TriMesh`], for [`PlyData`], for [`MeshData`] and for
//! [`MeshView`], a borrowed pair of vertex and face arrays.

use crate::io::ply::PlyData;
use crate::io::MeshData;
use crate::mesh::TriMesh;

/// A 3D position stored as f32 or f64 (world units), read as f64.
pub trait Position: Copy + Send + Sync {
    /// The position in f64.
    fn to_f64(self) -> [f64; 3];
}

impl Position for [f64; 3] {
    #[inline]
    fn to_f64(self) -> [f64; 3] {
        self
    }
}

impl Position for [f32; 3] {
    #[inline]
    fn to_f64(self) -> [f64; 3] {
        self.map(f64::from)
    }
}

/// An indexed triangle surface: `#V` vertex positions and `#F by 3` triangles whose
/// entries index the vertices. Coordinates are in world units, and two surfaces that are
/// compared must be in the same frame.
pub trait Surface: Sync {
    /// `#V`, the number of vertices.
    fn num_vertices(&self) -> usize;
    /// Position of vertex `i` (`i < num_vertices()`), world units.
    fn vertex(&self, i: usize) -> [f64; 3];
    /// `#F by 3` triangles, 0-based vertex indices.
    fn faces(&self) -> &[[u32; 3]];
}

/// The vertices of a [`TriMesh`] are in its scan set's frame (world minus the set's
/// origin). To compare it with a surface in world coordinates when the origin is not
/// zero, use [`MeshView::with_origin`].
impl Surface for TriMesh {
    fn num_vertices(&self) -> usize {
        self.vertices.len()
    }
    fn vertex(&self, i: usize) -> [f64; 3] {
        self.vertices[i].to_f64()
    }
    fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
}

/// A mesh file's vertices and faces, in the file's frame.
impl Surface for MeshData {
    fn num_vertices(&self) -> usize {
        self.vertices.len()
    }
    fn vertex(&self, i: usize) -> [f64; 3] {
        self.vertices[i]
    }
    fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
}

/// A PLY file's vertices and faces, in the file's frame.
impl Surface for PlyData {
    fn num_vertices(&self) -> usize {
        self.points.len()
    }
    fn vertex(&self, i: usize) -> [f64; 3] {
        self.points[i]
    }
    fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
}

/// Borrowed vertex and face arrays viewed as a [`Surface`], with an optional
/// translation added to every vertex.
#[derive(Debug, Clone, Copy)]
pub struct MeshView<'a, P: Position> {
    /// `#V by 3` positions (f32 or f64).
    pub vertices: &'a [P],
    /// `#F by 3` triangles.
    pub faces: &'a [[u32; 3]],
    /// Added to every vertex (world units): the scan set's origin for a mesh stored in
    /// the set's frame. Zero by default.
    pub origin: [f64; 3],
}

impl<'a, P: Position> MeshView<'a, P> {
    /// A view of `vertices` (`#V by 3`) and `faces` (`#F by 3`), untranslated.
    pub fn new(vertices: &'a [P], faces: &'a [[u32; 3]]) -> Self {
        MeshView {
            vertices,
            faces,
            origin: [0.0; 3],
        }
    }

    /// The same view with `origin` (world units) added to every vertex.
    pub fn with_origin(self, origin: [f64; 3]) -> Self {
        MeshView { origin, ..self }
    }
}

impl<P: Position> Surface for MeshView<'_, P> {
    fn num_vertices(&self) -> usize {
        self.vertices.len()
    }
    fn vertex(&self, i: usize) -> [f64; 3] {
        let p = self.vertices[i].to_f64();
        [0, 1, 2].map(|k| p[k] + self.origin[k])
    }
    fn faces(&self) -> &[[u32; 3]] {
        self.faces
    }
}

/// Bounding box `(lo, hi)` of the vertices used by faces (world units); `None` when no
/// face has a vertex. Out-of-range indices are skipped.
pub(crate) fn faces_bounds<S: Surface + ?Sized>(s: &S) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let n = s.num_vertices();
    for f in s.faces() {
        for &i in f {
            if (i as usize) < n {
                let p = s.vertex(i as usize);
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// Centre of [`faces_bounds`]; the origin when there are no faces.
pub(crate) fn faces_center<S: Surface + ?Sized>(s: &S) -> [f64; 3] {
    faces_bounds(s).map_or([0.0; 3], |(lo, hi)| {
        [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
    })
}

/// Diagonal of the bounding box of the vertices used by faces (world units); 0 without
/// faces. Out-of-range indices are skipped.
pub fn faces_diagonal<S: Surface + ?Sized>(s: &S) -> f64 {
    let Some((lo, hi)) = faces_bounds(s) else {
        return 0.0;
    };
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Checks that every face index is in range and every vertex used by a face is finite.
pub(crate) fn validate<S: Surface + ?Sized>(s: &S) -> Result<(), super::MetricsError> {
    let n = s.num_vertices();
    let mut checked = vec![false; n];
    for (f, face) in s.faces().iter().enumerate() {
        for &i in face {
            let iu = i as usize;
            if iu >= n {
                return Err(super::MetricsError::FaceIndex {
                    face: f,
                    index: i,
                    vertices: n,
                });
            }
            if !checked[iu] {
                checked[iu] = true;
                if !s.vertex(iu).iter().all(|c| c.is_finite()) {
                    return Err(super::MetricsError::NonFinite {
                        what: "vertex",
                        index: iu,
                    });
                }
            }
        }
    }
    Ok(())
}
