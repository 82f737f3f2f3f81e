//! Connected components of a mesh, and dropping the pieces that are small by area
//! against the largest (`min_component`).
//!
//! Two triangles are in one component when they share a vertex (by index). Applied
//! after the manifold split ([`super::split_non_manifold`]), whose copies separate the
//! sheets that met only at a pinch, the components are the pieces joined across
//! edges; dropping whole components never changes the fans of a vertex that stays,
//! so a manifold mesh stays manifold.

use super::compact::remove_unused_vertices;
use super::TriMesh;

/// The components of a mesh's triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Components {
    /// `#F` component of each triangle, numbered by their first triangle (component 0
    /// holds triangle 0).
    pub labels: Vec<u32>,
    /// Surface area of each component (world units squared), by number.
    pub areas: Vec<f64>,
    /// Triangles of each component, by number.
    pub faces: Vec<usize>,
}

impl Components {
    /// Number of components.
    pub fn len(&self) -> usize {
        self.areas.len()
    }

    /// True for a mesh without triangles.
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }

    /// Area of the largest component (0 for none).
    pub fn largest_area(&self) -> f64 {
        self.areas.iter().copied().fold(0.0, f64::max)
    }
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Area of triangle `f` of `mesh`, in f64.
pub fn triangle_area(mesh: &TriMesh, f: [u32; 3]) -> f64 {
    let p = f.map(|i| mesh.vertices[i as usize].map(|c| c as f64));
    let u = [0, 1, 2].map(|a| p[1][a] - p[0][a]);
    let v = [0, 1, 2].map(|a| p[2][a] - p[0][a]);
    let c = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
}

/// The components of `mesh` (union-find over the vertices of each triangle).
pub fn components(mesh: &TriMesh) -> Components {
    let mut parent: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    for f in &mesh.faces {
        for &v in &f[1..] {
            let (a, b) = (find(&mut parent, f[0]), find(&mut parent, v));
            if a != b {
                // The smaller root wins: the roots do not depend on the order of the
                // unions.
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut number = vec![u32::MAX; mesh.vertices.len()];
    let mut labels = Vec::with_capacity(mesh.faces.len());
    let mut areas: Vec<f64> = Vec::new();
    let mut faces: Vec<usize> = Vec::new();
    for f in &mesh.faces {
        let r = find(&mut parent, f[0]) as usize;
        if number[r] == u32::MAX {
            number[r] = areas.len() as u32;
            areas.push(0.0);
            faces.push(0);
        }
        let c = number[r];
        labels.push(c);
        areas[c as usize] += triangle_area(mesh, *f);
        faces[c as usize] += 1;
    }
    Components {
        labels,
        areas,
        faces,
    }
}

/// What [`remove_small_components`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ComponentFilter {
    /// The fraction asked for.
    pub fraction: f64,
    /// Components before.
    pub before: usize,
    /// Components dropped.
    pub removed: usize,
    /// Triangles dropped.
    pub faces_removed: usize,
    /// Area of the largest component (world units squared).
    pub largest_area: f64,
    /// Area dropped (world units squared).
    pub area_removed: f64,
}

/// Drops every component whose area is below `fraction` times the largest
/// component's area (`0 <= fraction <= 1`; 0 keeps everything, 1 keeps only the
/// largest and any of equal area), then the unused vertices. Returns what it did and,
/// for each vertex before, whether it was kept (the kept ones keep their order).
pub fn remove_small_components(mesh: &mut TriMesh, fraction: f64) -> (ComponentFilter, Vec<bool>) {
    let c = components(mesh);
    let largest = c.largest_area();
    let floor = fraction * largest;
    let drop: Vec<bool> = c.areas.iter().map(|&a| a < floor).collect();
    let before = mesh.faces.len();
    let mut i = 0;
    mesh.faces.retain(|_| {
        let keep = !drop[c.labels[i] as usize];
        i += 1;
        keep
    });
    let kept = remove_unused_vertices(mesh);
    (
        ComponentFilter {
            fraction,
            before: c.len(),
            removed: drop.iter().filter(|d| **d).count(),
            faces_removed: before - mesh.faces.len(),
            largest_area: largest,
            area_removed: c
                .areas
                .iter()
                .zip(&drop)
                .filter(|(_, d)| **d)
                .map(|(a, _)| a)
                .sum(),
        },
        kept,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square of side `s` at height `z` (two triangles), appended to `m`.
    fn square(m: &mut TriMesh, s: f32, z: f32) {
        let b = m.vertices.len() as u32;
        m.vertices
            .extend([[0.0, 0.0, z], [s, 0.0, z], [s, s, z], [0.0, s, z]]);
        m.quality.extend([1.0; 4]);
        m.faces.push([b, b + 1, b + 2]);
        m.faces.push([b, b + 2, b + 3]);
    }

    #[test]
    fn components_are_numbered_by_first_triangle_with_their_areas() {
        let mut m = TriMesh::default();
        square(&mut m, 1.0, 0.0);
        square(&mut m, 2.0, 1.0);
        square(&mut m, 0.5, 2.0);
        // Interleave: a component's triangles need not be contiguous.
        m.faces.swap(1, 4);
        let c = components(&m);
        // Faces: square 0, square 2, square 1, square 1, square 0, square 2.
        assert_eq!(c.labels, vec![0, 1, 2, 2, 0, 1]);
        assert_eq!(c.faces, vec![2, 2, 2]);
        let want = [1.0, 0.25, 4.0];
        for (a, w) in c.areas.iter().zip(want) {
            assert!((a - w).abs() < 1e-9, "{a} {w}");
        }
        assert_eq!(c.largest_area(), 4.0);
        // A shared vertex joins two pieces.
        m.faces.push([0, 4, 8]);
        assert_eq!(components(&m).len(), 1);
    }

    #[test]
    fn small_pieces_by_area_go_the_largest_stays() {
        let make = || {
            let mut m = TriMesh::default();
            square(&mut m, 1.0, 0.0); // area 1
            square(&mut m, 10.0, 1.0); // area 100, the largest
            square(&mut m, 0.5, 2.0); // area 0.25
            m
        };
        // 0.01 of 100 = 1: the square of area 0.25 goes, the one of area 1 stays.
        let mut m = make();
        let (r, kept) = remove_small_components(&mut m, 0.01);
        assert_eq!((r.before, r.removed, r.faces_removed), (3, 1, 2));
        assert_eq!(m.faces.len(), 4);
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(kept, [[true; 8].as_slice(), &[false; 4]].concat());
        assert!((r.area_removed - 0.25).abs() < 1e-9);
        // Just above 1 %: both small ones go.
        let mut m = make();
        let (r, _) = remove_small_components(&mut m, 0.0101);
        assert_eq!(r.removed, 2);
        assert_eq!(components(&m).len(), 1);
        assert_eq!(m.vertices[0], [0.0, 0.0, 1.0]);
        // 0 keeps everything, 1 keeps the largest only.
        let mut m = make();
        assert_eq!(remove_small_components(&mut m, 0.0).0.removed, 0);
        assert_eq!(m, make());
        let (r, _) = remove_small_components(&mut m, 1.0);
        assert_eq!((r.removed, components(&m).len()), (2, 1));
        // Many small triangles do not outweigh one large one: it is area, not count.
        let mut m = TriMesh::default();
        square(&mut m, 10.0, 0.0);
        for i in 0..50 {
            square(&mut m, 0.1, 1.0 + i as f32);
        }
        let (r, _) = remove_small_components(&mut m, 0.01);
        assert_eq!((r.removed, m.faces.len()), (50, 2));
    }
}
