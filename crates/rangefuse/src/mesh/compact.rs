//! Dropping the vertices no triangle uses, keeping the order of the others.

use super::TriMesh;

/// Drops the vertices that no triangle uses (with their normals and quality) and
/// renumbers the faces. Returns for each vertex before the call whether it was kept;
/// the kept ones keep their order.
pub fn remove_unused_vertices(mesh: &mut TriMesh) -> Vec<bool> {
    let n = mesh.vertices.len();
    let mut used = vec![false; n];
    for f in &mesh.faces {
        for &i in f {
            used[i as usize] = true;
        }
    }
    let mut remap = vec![u32::MAX; n];
    let mut next = 0u32;
    for (i, u) in used.iter().enumerate() {
        if *u {
            remap[i] = next;
            next += 1;
        }
    }
    fn keep<T: Copy>(v: &[T], used: &[bool]) -> Vec<T> {
        // An attribute of another length (empty: absent) is left as it is.
        if v.len() != used.len() {
            return v.to_vec();
        }
        v.iter()
            .zip(used)
            .filter(|(_, u)| **u)
            .map(|(x, _)| *x)
            .collect()
    }
    mesh.vertices = keep(&mesh.vertices, &used);
    mesh.normals = keep(&mesh.normals, &used);
    mesh.quality = keep(&mesh.quality, &used);
    mesh.colors = keep(&mesh.colors, &used);
    for f in mesh.faces.iter_mut() {
        *f = f.map(|i| remap[i as usize]);
    }
    used
}

/// Composes two kept masks: `first` over the original vertices, `then` over the
/// vertices `first` kept. The result is over the original vertices.
pub fn compose_kept(first: &[bool], then: &[bool]) -> Vec<bool> {
    let mut it = then.iter();
    first
        .iter()
        .map(|&k| k && *it.next().unwrap_or(&false))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unused_vertices_go_and_the_order_stays() {
        let mut m = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [9.0; 3], [0.0, 1.0, 0.0]],
            faces: vec![[0, 1, 3]],
            normals: vec![[0.0, 0.0, 1.0]; 4],
            quality: vec![1.0, 2.0, 3.0, 4.0],
            colors: Vec::new(),
        };
        let kept = remove_unused_vertices(&mut m);
        assert_eq!(kept, vec![true, true, false, true]);
        assert_eq!(m.faces, vec![[0, 1, 2]]);
        assert_eq!(m.quality, vec![1.0, 2.0, 4.0]);
        assert_eq!(m.vertices[2], [0.0, 1.0, 0.0]);
        assert_eq!(m.normals.len(), 3);
        assert_eq!(
            compose_kept(&kept, &[true, false, true]),
            vec![true, false, false, true]
        );
    }
}
