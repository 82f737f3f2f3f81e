//! The edge flips of Extended Marching Cubes (Kobbelt et al. 2001, section 3.3) that
//! turn crossing edges between neighbouring fans into edges along the feature. A
//! post-pass on the welded mesh, separate from the per-cell passes of [`super::emc`].

use std::collections::HashMap;

use crate::linalg::{cross, dot, sub};
use crate::mesh::TriMesh;

/// Flips the crossing edges between fan triangles of neighbouring feature cells (see
/// the module docs); vertices `features..` are the feature vertices. Returns the number
/// of flips.
pub(super) fn flip_feature_edges(mesh: &mut TriMesh, features: usize) -> usize {
    let is_feature = |v: u32| v as usize >= features;
    // The fan triangles (one feature apex, rotated to the front) by their crossing edge.
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (i, f) in mesh.faces.iter().enumerate() {
        let apex: Vec<usize> = (0..3).filter(|&k| is_feature(f[k])).collect();
        if apex.len() == 1 {
            let k = apex[0];
            let (a, b) = (f[(k + 1) % 3], f[(k + 2) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(i);
        }
    }
    let mut candidates: Vec<((u32, u32), [usize; 2])> = by_edge
        .into_iter()
        .filter_map(|(e, fs)| (fs.len() == 2).then(|| (e, [fs[0], fs[1]])))
        .collect();
    candidates.sort_unstable();
    // Feature-to-feature edges made so far (none before: feature vertices only meet
    // crossings).
    let mut linked: std::collections::HashSet<(u32, u32)> = Default::default();
    let mut used = vec![false; mesh.faces.len()];
    let mut flips = 0;
    let pos = |v: u32, m: &TriMesh| m.vertices[v as usize].map(f64::from);
    for ((_, _), [i, j]) in candidates {
        if used[i] || used[j] {
            continue;
        }
        let rotate = |f: [u32; 3]| {
            let k = (0..3).find(|&k| f[k] as usize >= features).unwrap_or(0);
            [f[k], f[(k + 1) % 3], f[(k + 2) % 3]]
        };
        let [f, a, b] = rotate(mesh.faces[i]);
        let [g, b2, a2] = rotate(mesh.faces[j]);
        if (a2, b2) != (a, b) || f == g {
            continue;
        }
        let link = (f.min(g), f.max(g));
        if linked.contains(&link) {
            continue;
        }
        let (pf, pa, pb, pg) = (pos(f, mesh), pos(a, mesh), pos(b, mesh), pos(g, mesh));
        let normal = |p: [f64; 3], q: [f64; 3], r: [f64; 3]| {
            let t = cross(sub(q, p), sub(r, p));
            let l = dot(t, t).sqrt();
            (l > 0.0).then(|| t.map(|c| c / l))
        };
        let (Some(o1), Some(o2)) = (normal(pf, pa, pb), normal(pg, pb, pa)) else {
            continue;
        };
        let (Some(n1), Some(n2)) = (normal(pf, pa, pg), normal(pf, pg, pb)) else {
            continue;
        };
        let old = [0, 1, 2].map(|a| o1[a] + o2[a]);
        // Both new triangles face the way the two old ones did, and they do not fold
        // onto each other.
        if dot(n1, old) <= 0.0 || dot(n2, old) <= 0.0 || dot(n1, n2) < -0.5 {
            continue;
        }
        mesh.faces[i] = [f, a, g];
        mesh.faces[j] = [f, g, b];
        used[i] = true;
        used[j] = true;
        linked.insert(link);
        flips += 1;
    }
    flips
}
