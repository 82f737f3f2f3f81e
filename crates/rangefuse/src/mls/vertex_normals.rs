//! Normals and quality at the vertices of an extracted mesh, from the MLS field: the
//! vertices lie on the surface, where the operator's normal is the MLS vector field
//! `n(p) = normalize(sum phi_i n_i)` (or, for the robust operator, its normalised
//! gradient); the quality is the sum of the kernel weights there.

use super::{MlsSamples, Rimls};
use crate::mesh::TriMesh;

/// The MLS vector field `normalize(sum phi_i n_i)` at `v` (zero where no sample
/// reaches) and the sum of kernel weights `phi_i` there.
pub fn field_normal(samples: &MlsSamples, v: [f32; 3]) -> ([f32; 3], f32) {
    let nb = super::neighborhood(samples, [v[0] as f64, v[1] as f64, v[2] as f64]);
    let mut n = [0.0f64; 3];
    for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
        let ni = samples.normals[i as usize];
        for a in 0..3 {
            n[a] += phi * ni[a] as f64;
        }
    }
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let normal = if l > 0.0 {
        n.map(|x| (x / l) as f32)
    } else {
        [0.0; 3]
    };
    (normal, nb.sum as f32)
}

/// The robust operator's normalised gradient at `v` (zero where it is undefined) and
/// the sum of kernel weights there.
pub fn robust_normal(op: &Rimls<'_>, samples: &MlsSamples, v: [f32; 3]) -> ([f32; 3], f32) {
    let q = [v[0] as f64, v[1] as f64, v[2] as f64];
    let nb = super::neighborhood(samples, q);
    let sum = nb.sum as f32;
    let normal = match op.fit(q, &nb) {
        Some(f) => {
            let g = f.gradient;
            let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if l > 0.0 {
                g.map(|x| (x / l) as f32)
            } else {
                [0.0; 3]
            }
        }
        None => [0.0; 3],
    };
    (normal, sum)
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
