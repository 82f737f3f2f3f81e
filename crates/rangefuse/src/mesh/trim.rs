//! Trimming a mesh by its per-vertex quality.

use super::TriMesh;

/// Drops the triangles with a vertex of quality below `q`, then the unused vertices.
pub fn trim_by_quality(mesh: &mut TriMesh, q: f32) {
    trim_by_quality_kept(mesh, q);
}

/// [`trim_by_quality`], returning for each vertex before the trim whether it was kept
/// (the kept ones keep their order).
pub fn trim_by_quality_kept(mesh: &mut TriMesh, q: f32) -> Vec<bool> {
    mesh.faces
        .retain(|f| f.iter().all(|&i| mesh.quality[i as usize] >= q));
    let mut used = vec![false; mesh.vertices.len()];
    for f in &mesh.faces {
        for &i in f {
            used[i as usize] = true;
        }
    }
    let mut remap = vec![u32::MAX; mesh.vertices.len()];
    let mut next = 0u32;
    for (i, u) in used.iter().enumerate() {
        if *u {
            remap[i] = next;
            next += 1;
        }
    }
    let keep = |v: &Vec<[f32; 3]>| -> Vec<[f32; 3]> {
        v.iter()
            .zip(&used)
            .filter(|(_, u)| **u)
            .map(|(x, _)| *x)
            .collect()
    };
    mesh.vertices = keep(&mesh.vertices);
    mesh.normals = keep(&mesh.normals);
    mesh.quality = mesh
        .quality
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(x, _)| *x)
        .collect();
    for f in mesh.faces.iter_mut() {
        *f = f.map(|i| remap[i as usize]);
    }
    used
}
