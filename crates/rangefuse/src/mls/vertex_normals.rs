//! Normals and quality at the vertices of an extracted mesh, from the MLS field: the
//! vertices lie on the surface, where the operator's normal is the MLS vector field
//! `n(p) = normalize(sum phi_i n_i)` (or, for the robust operator, its normalised
//! gradient); the quality is the sum of the kernel weights there.

use super::source::KernelSource;
use crate::mesh::TriMesh;

/// The MLS vector field `normalize(sum phi_i n_i)` at `v` (zero where no sample
/// reaches), the sum of kernel weights `phi_i` there and the distance to the nearest
/// sample (world units, +inf where none reaches), the sums from `src`.
pub fn field_normal(src: &mut impl KernelSource, v: [f32; 3]) -> ([f32; 3], f32, f64) {
    let q = v.map(f64::from);
    src.gather(q, 0.0);
    let k = src.sums(q);
    let n = k.normal;
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let normal = if l > 0.0 {
        n.map(|x| (x / l) as f32)
    } else {
        [0.0; 3]
    };
    (normal, k.sum as f32, k.nearest)
}

/// Vertices the field gave no normal to get the area-weighted normal of their faces.
pub fn fill_missing_normals(mesh: &mut TriMesh) {
    if !mesh.normals.contains(&[0.0; 3]) {
        return;
    }
    let fallback = crate::normals::faces::face_normals(&mesh.vertices, &mesh.faces);
    for (n, f) in mesh.normals.iter_mut().zip(fallback) {
        if *n == [0.0; 3] {
            *n = f;
        }
    }
}
