//! Quadric-error simplification to a number of triangles (`target_faces`), keeping
//! the boundaries exactly and the mesh manifold. The one file that uses the `meshopt`
//! crate (bindings to Arseny Kapoulkine's meshoptimizer, built from its C++ sources).
//!
//! meshoptimizer's `meshopt_simplify` is edge collapse ordered by the quadric error
//! metric of Garland and Heckbert (*Surface simplification using quadric error
//! metrics*, SIGGRAPH 1997): each vertex accumulates the squared distances to the
//! planes of its triangles, and the cheapest collapse goes first. Collapsing across a
//! crease costs the squared distance to both planes, so feature edges survive until
//! the flat parts around them are spent. It collapses a vertex onto one of its
//! neighbours (no new positions), so every vertex kept keeps its MLS position, normal
//! and quality exactly; it refuses collapses that flip a triangle, classifies vertices
//! (manifold, border, seam, locked) and never moves a border vertex along anything
//! but its border. Chosen over a simplifier of our own because it is maintained,
//! tested on large meshes, deterministic (single-threaded, no randomness) and fast
//! (about a second for the bunny's quarter million triangles).
//!
//! What this module adds:
//! - `LockBorder`: every vertex on a boundary edge (an edge of one triangle) stays,
//!   so the boundary edges come out identical (the holes keep their exact outline);
//! - vertices the caller locks (Extended Marching Cubes' feature vertices, on sharp
//!   edges and corners) stay;
//! - the result is made manifold. meshoptimizer does not test the link condition, so a
//!   collapse in a narrow place can fold two triangles with the same three vertices
//!   out of the surface, back to back (a fin whose edges have four triangles): such a
//!   pair is dropped, which leaves the surface around it with two triangles per edge,
//!   and of identical triangles one stays; then the manifold split
//!   ([`super::split_non_manifold`]) cuts any vertex still left with two fans. Both are
//!   counted in the report.

use std::time::Instant;

use meshopt::{SimplifyOptions, VertexDataAdapter};

use super::compact::remove_unused_vertices;
use super::{split_non_manifold, ManifoldSplit, TriMesh};

/// What [`simplify`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Simplification {
    /// Triangles asked for.
    pub target: usize,
    /// Triangles before.
    pub faces_before: usize,
    /// Triangles after.
    pub faces_after: usize,
    /// Vertices before.
    pub vertices_before: usize,
    /// Vertices after.
    pub vertices_after: usize,
    /// Vertices locked in place: those on boundary edges and those the caller locked.
    pub locked: usize,
    /// The largest quadric error of a collapse made (world units: a distance).
    pub error: f64,
    /// Identical triangles dropped after the collapses.
    pub duplicates: usize,
    /// The manifold split after the collapses.
    pub split: ManifoldSplit,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Vertices on a boundary edge (an edge used by one triangle).
pub fn boundary_vertices(mesh: &TriMesh) -> Vec<bool> {
    let mut edges: Vec<(u32, u32)> = mesh
        .faces
        .iter()
        .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let mut on = vec![false; mesh.vertices.len()];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i == 1 {
            on[edges[i].0 as usize] = true;
            on[edges[i].1 as usize] = true;
        }
        i = j;
    }
    on
}

/// Simplifies `mesh` to about `target` triangles (at most `target` from the collapses;
/// fewer only when nothing more can collapse without moving a locked vertex or
/// flipping a triangle, or when the mesh has fewer already, which leaves it as it is).
/// `locked` (`#V`, or empty) marks vertices that must stay besides the boundary's.
/// Returns what it did and, for each vertex before, whether it was kept (the kept ones
/// keep their order and their position, normal and quality).
pub fn simplify(mesh: &mut TriMesh, target: usize, locked: &[bool]) -> (Simplification, Vec<bool>) {
    let t = Instant::now();
    let n = mesh.vertices.len();
    let mut report = Simplification {
        target,
        faces_before: mesh.faces.len(),
        vertices_before: n,
        ..Default::default()
    };
    let mut lock = boundary_vertices(mesh);
    for (l, &k) in lock.iter_mut().zip(locked) {
        *l |= k;
    }
    report.locked = lock.iter().filter(|l| **l).count();
    if mesh.faces.len() > target {
        let indices: Vec<u32> = mesh.faces.iter().flatten().copied().collect();
        let bytes = meshopt::typed_to_bytes(&mesh.vertices);
        // The stride divides the length: the adapter cannot fail.
        let adapter = VertexDataAdapter::new(bytes, std::mem::size_of::<[f32; 3]>(), 0)
            .expect("positions are whole [f32; 3]");
        let mut error = 0.0f32;
        // No error bound (1 = the mesh's extent): the triangle count decides.
        let out = meshopt::simplify_with_locks(
            &indices,
            &adapter,
            &lock[..],
            target * 3,
            1.0,
            SimplifyOptions::LockBorder,
            Some(&mut error),
        );
        report.error = error as f64 * meshopt::simplify_scale(&adapter) as f64;
        mesh.faces = out.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        report.duplicates = drop_duplicate_triangles(mesh);
    }
    let kept = remove_unused_vertices(mesh);
    report.split = split_non_manifold(mesh);
    report.faces_after = mesh.faces.len();
    report.vertices_after = mesh.vertices.len();
    report.seconds = t.elapsed().as_secs_f64();
    (report, kept)
}

/// Drops the triangles that repeat three vertices: a pair with opposite windings (the
/// two sides of a fin, which a collapse that breaks the link condition folds out of
/// the surface; each of its edges then has four triangles) goes whole, which leaves
/// the surface around it with two triangles per edge; of those with the same winding
/// one stays. Returns how many went.
fn drop_duplicate_triangles(mesh: &mut TriMesh) -> usize {
    // The sorted vertices, whether the winding is the sorted one's (an even rotation),
    // and the face.
    let mut keys: Vec<([u32; 3], bool, usize)> = mesh
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let mut k = *f;
            k.sort_unstable();
            let even = [0, 1, 2]
                .iter()
                .any(|&r| [f[r], f[(r + 1) % 3], f[(r + 2) % 3]] == k);
            (k, even, i)
        })
        .collect();
    keys.sort_unstable();
    let mut drop = vec![false; mesh.faces.len()];
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        if j - i > 1 {
            let group = &keys[i..j];
            let even = group.iter().filter(|k| k.1).count();
            let odd = group.len() - even;
            // Opposite windings cancel in pairs; one of the rest stays (the first).
            let stays = match even.cmp(&odd) {
                std::cmp::Ordering::Greater => group.iter().find(|k| k.1).map(|k| k.2),
                std::cmp::Ordering::Less => group.iter().find(|k| !k.1).map(|k| k.2),
                std::cmp::Ordering::Equal => None,
            };
            for k in group {
                drop[k.2] = Some(k.2) != stays;
            }
        }
        i = j;
    }
    let before = mesh.faces.len();
    let mut i = 0;
    mesh.faces.retain(|_| {
        let keep = !drop[i];
        i += 1;
        keep
    });
    before - mesh.faces.len()
}

#[cfg(test)]
mod tests;
