//! Splitting non-manifold vertices and edges: every vertex whose triangles form more
//! than one fan is duplicated, one copy per fan, so that each vertex has one fan and
//! each edge at most two triangles.
//!
//! Marching Cubes over a partly defined field makes such pinches where the defined
//! region itself pinches: two cells diagonally across a lattice edge (or a lattice
//! point) are defined and the cells between them are not, so the two cells' patches
//! share the crossing on that edge and nothing else (docs/design.md section 7). The
//! quality trim can leave the same by dropping the triangles between two fans. The
//! geometry is right; only the indexing joins the two sheets, so each sheet gets its
//! own copy of the vertex (the usual "cut the mesh at non-manifold vertices" of, for
//! example, Gueziec et al., *Cutting and stitching*, IEEE TVCG 2001).
//!
//! Fans are formed across manifold edges only (edges of exactly two triangles), so an
//! edge of more than two triangles separates them at both its ends; around a vertex
//! each triangle then has at most two neighbours, so a fan holds at most two of the
//! triangles of such an edge, and after the split every edge has one or two. Where the
//! sheets through a non-manifold edge close up around its ends (two surfaces touching
//! along the edge) they pair up by themselves.
//!
//! The split is decided vertex by vertex from the triangles around each vertex only
//! ([`vertex_fans`]), so the streamed out-of-core merge makes the same decision with
//! the triangles around one vertex at a time. The result does not depend on the order
//! of the faces up to which of two identical triangles gets which copy.

use super::TriMesh;

/// What [`split_non_manifold`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManifoldSplit {
    /// Vertices that had more than one fan.
    pub vertices: usize,
    /// Copies added (one less than the fans of each such vertex), the last `copies`
    /// vertices of the mesh.
    pub copies: usize,
}

/// One triangle corner at a vertex `v`: the triangle is `(v, a, b)` in its stored
/// winding, `id` a number that orders the corners the way the caller's faces are
/// ordered (`3 * face + slot` in a mesh).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Corner {
    /// The vertex after `v` in the triangle.
    pub a: u32,
    /// The vertex before `v` in the triangle.
    pub b: u32,
    /// The corner's id.
    pub id: u64,
}

/// The fans of the corners around one vertex (all the corners of proper triangles at
/// it, any order): for each corner its fan's rank, and the number of fans. Two corners
/// are in one fan when they are joined through edges `(v, w)` that exactly two of the
/// corners use. Fans are ranked by their least corner in `(a, b, id)` order, so
/// rank 0 keeps the vertex and the others take copies in rank order.
pub fn vertex_fans(corners: &[Corner]) -> (Vec<u32>, usize) {
    let k = corners.len();
    if k <= 1 {
        return (vec![0; k], k);
    }
    // (other vertex, corner) of each edge end at v, so that the uses of an edge are
    // adjacent.
    let mut ends: Vec<(u32, u32)> = corners
        .iter()
        .enumerate()
        .flat_map(|(i, c)| [(c.a, i as u32), (c.b, i as u32)])
        .collect();
    ends.sort_unstable();
    let mut parent: Vec<u32> = (0..k as u32).collect();
    let find = |parent: &mut Vec<u32>, mut i: u32| {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    };
    let mut start = 0;
    while start < ends.len() {
        let mut end = start + 1;
        while end < ends.len() && ends[end].0 == ends[start].0 {
            end += 1;
        }
        if end - start == 2 {
            let (x, y) = (
                find(&mut parent, ends[start].1),
                find(&mut parent, ends[start + 1].1),
            );
            let (lo, hi) = (x.min(y), x.max(y));
            parent[hi as usize] = lo;
        }
        start = end;
    }
    // The least corner of each fan, then the fans in the order of those.
    let roots: Vec<u32> = (0..k as u32).map(|i| find(&mut parent, i)).collect();
    let mut least: Vec<Option<Corner>> = vec![None; k];
    for (i, &r) in roots.iter().enumerate() {
        let l = &mut least[r as usize];
        if l.is_none_or(|c| corners[i] < c) {
            *l = Some(corners[i]);
        }
    }
    let mut fans: Vec<(Corner, u32)> = least
        .iter()
        .enumerate()
        .filter_map(|(r, c)| c.map(|c| (c, r as u32)))
        .collect();
    fans.sort_unstable();
    let mut rank_of_root = vec![0u32; k];
    for (rank, &(_, r)) in fans.iter().enumerate() {
        rank_of_root[r as usize] = rank as u32;
    }
    let ranks = roots.iter().map(|&r| rank_of_root[r as usize]).collect();
    (ranks, fans.len())
}

/// Vertices per parallel task of [`split_non_manifold`] (fixed: nothing depends on the
/// thread count).
const RUNS_PER_TASK: usize = 4096;

/// Splits every non-manifold vertex of `mesh` into one vertex per fan ([`vertex_fans`]
/// over the faces with three distinct indices): the fan of least rank keeps the
/// vertex, each other fan gets a copy (position, normal and quality when present)
/// appended after the existing vertices, in the order of the vertex and then of the
/// rank. Afterwards every vertex has one fan and every edge one or two triangles
/// (faces with a repeated index are left as they are). A manifold mesh is unchanged.
pub fn split_non_manifold(mesh: &mut TriMesh) -> ManifoldSplit {
    let mut corners: Vec<(u32, Corner)> = Vec::with_capacity(3 * mesh.faces.len());
    for (f, t) in mesh.faces.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        for k in 0..3 {
            corners.push((
                t[k],
                Corner {
                    a: t[(k + 1) % 3],
                    b: t[(k + 2) % 3],
                    id: 3 * f as u64 + k as u64,
                },
            ));
        }
    }
    crate::parallel::sort_unstable(&mut corners);
    // Each vertex's corners are one run; the fans of every run are found in parallel
    // (fixed chunks of runs), the copies then numbered in vertex order.
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    let mut start = 0;
    while start < corners.len() {
        let mut end = start + 1;
        while end < corners.len() && corners[end].0 == corners[start].0 {
            end += 1;
        }
        runs.push(start..end);
        start = end;
    }
    let chunks: Vec<&[std::ops::Range<usize>]> = runs.chunks(RUNS_PER_TASK).collect();
    let pinched: Vec<Vec<(std::ops::Range<usize>, Vec<u32>, usize)>> =
        crate::parallel::map_slice(&chunks, |chunk| {
            let mut run = Vec::new();
            chunk
                .iter()
                .filter_map(|r| {
                    run.clear();
                    run.extend(corners[r.clone()].iter().map(|c| c.1));
                    let (ranks, fans) = vertex_fans(&run);
                    (fans > 1).then(|| (r.clone(), ranks, fans))
                })
                .collect()
        });
    let mut split = ManifoldSplit::default();
    let mut copies: Vec<u32> = Vec::new();
    for (r, ranks, fans) in pinched.into_iter().flatten() {
        let v = corners[r.start].0;
        split.vertices += 1;
        let first = (mesh.vertices.len() + copies.len()) as u32;
        copies.extend(std::iter::repeat_n(v, fans - 1));
        for ((_, c), &k) in corners[r].iter().zip(&ranks) {
            if k > 0 {
                let (f, slot) = ((c.id / 3) as usize, (c.id % 3) as usize);
                mesh.faces[f][slot] = first + k - 1;
            }
        }
    }
    split.copies = copies.len();
    for &v in &copies {
        let v = v as usize;
        mesh.vertices.push(mesh.vertices[v]);
        if !mesh.normals.is_empty() {
            mesh.normals.push(mesh.normals[v]);
        }
        if !mesh.quality.is_empty() {
            mesh.quality.push(mesh.quality[v]);
        }
        if !mesh.colors.is_empty() {
            mesh.colors.push(mesh.colors[v]);
        }
    }
    split
}

#[cfg(test)]
mod tests;
