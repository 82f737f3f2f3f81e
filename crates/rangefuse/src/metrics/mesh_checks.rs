//! Consistency checks of a triangle mesh: duplicates, unreferenced vertices, degenerate
//! faces, borders, non-manifold edges and vertices, orientation, components, Euler
//! characteristic.
//!
//! The counts are those of MeshLab's "Compute Topological Measures" and of libigl's
//! `is_edge_manifold` / `is_vertex_manifold`. The topological ones (edges, components,
//! Euler characteristic, manifoldness, orientation) are taken over the faces with three
//! distinct indices, on vertex indices as they are (vertices at the same position are
//! not merged). Edges are gathered by sorting, not hashing, so the report is
//! deterministic and costs O(#F log #F).

use super::surface::Surface;
use super::MetricsError;

/// What [`MeshReport::new`] finds in a mesh. All fields are counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshReport {
    /// `#V`, the number of vertices.
    pub vertices: usize,
    /// `#F`, the number of faces.
    pub faces: usize,
    /// Vertices at exactly the same position as a lower-indexed vertex (so `k` copies
    /// of one position count `k - 1`). Such a mesh looks closed but is cut along them.
    pub duplicated_vertices: usize,
    /// Vertices used by no face.
    pub unreferenced_vertices: usize,
    /// Faces with a repeated index, or whose area computes to exactly zero in f64
    /// (collinear or coincident corners).
    pub degenerate_faces: usize,
    /// Edges used by exactly one face: the mesh's border (0 for a closed mesh).
    pub boundary_edges: usize,
    /// Loops of boundary edges: the holes of the mesh plus its outer borders (1 for a
    /// disk, 2 for an annulus, 0 for a closed mesh). Counted as the cycle rank
    /// `E_b - V_b + C_b` of the graph of the boundary edges (`C_b` its components), which
    /// is the number of loops when each boundary vertex has two boundary edges, and
    /// counts two loops that touch at a vertex as two.
    pub boundary_loops: usize,
    /// Edges shared by more than two faces.
    pub non_manifold_edges: usize,
    /// Vertices whose faces form more than one fan (edge-connected set of faces around
    /// the vertex), such as the shared tip of a bow-tie of two triangles.
    pub non_manifold_vertices: usize,
    /// Edges that two or more faces traverse in the same direction: neighbours with
    /// opposite orientations (a flipped face flags its three edges). An edge shared by
    /// more than two faces is always counted, as two of them must agree in direction.
    pub inconsistently_oriented_edges: usize,
    /// Connected components, two faces being connected when they share a vertex.
    pub components: usize,
    /// `V - E + F` over the faces with distinct indices, their vertices and edges:
    /// 2 for a sphere, 1 for a disk, `2 - 2g` for a closed surface of genus `g`,
    /// summed over components.
    pub euler_characteristic: i64,
}

impl MeshReport {
    /// Checks `mesh`.
    ///
    /// # Errors
    /// [`MetricsError::FaceIndex`] when a face indexes a missing vertex. Non-finite
    /// positions are allowed: they only take part in the duplicate and area tests.
    pub fn new<S: Surface + ?Sized>(mesh: &S) -> Result<Self, MetricsError> {
        let n = mesh.num_vertices();
        let faces = mesh.faces();
        for (f, face) in faces.iter().enumerate() {
            if let Some(&i) = face.iter().find(|&&i| i as usize >= n) {
                return Err(MetricsError::FaceIndex {
                    face: f,
                    index: i,
                    vertices: n,
                });
            }
        }

        let mut referenced = vec![false; n];
        let mut proper = vec![false; faces.len()];
        let mut degenerate_faces = 0;
        for (f, face) in faces.iter().enumerate() {
            for &i in face {
                referenced[i as usize] = true;
            }
            let [a, b, c] = *face;
            proper[f] = a != b && b != c && a != c;
            if !proper[f] || zero_area(&face.map(|i| mesh.vertex(i as usize))) {
                degenerate_faces += 1;
            }
        }

        // Half-edges of the proper faces as (low, high, runs low -> high, face), sorted so
        // that the uses of one edge are adjacent.
        let mut half: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(3 * faces.len());
        for (f, face) in faces.iter().enumerate() {
            if !proper[f] {
                continue;
            }
            for k in 0..3 {
                let (u, v) = (face[k], face[(k + 1) % 3]);
                half.push((u.min(v), u.max(v), u < v, f as u32));
            }
        }
        crate::parallel::sort_unstable(&mut half);

        // Corners (3 f + slot) of the same vertex joined across every shared edge: each
        // class is one fan around its vertex.
        let mut fans = UnionFind::new(3 * faces.len());
        let slot = |f: u32, v: u32| {
            let face = &faces[f as usize];
            3 * f as usize + face.iter().position(|&w| w == v).unwrap_or(0)
        };
        let (mut edges, mut boundary_edges, mut non_manifold_edges, mut inconsistent) =
            (0, 0, 0, 0);
        let mut border: Vec<(u32, u32)> = Vec::new();
        let mut start = 0;
        while start < half.len() {
            let (lo, hi) = (half[start].0, half[start].1);
            let mut end = start + 1;
            while end < half.len() && (half[end].0, half[end].1) == (lo, hi) {
                end += 1;
            }
            let uses = &half[start..end];
            edges += 1;
            match uses.len() {
                1 => {
                    boundary_edges += 1;
                    border.push((lo, hi));
                }
                2 => {}
                _ => non_manifold_edges += 1,
            }
            let forward = uses.iter().filter(|h| h.2).count();
            if forward >= 2 || uses.len() - forward >= 2 {
                inconsistent += 1;
            }
            for pair in uses.windows(2) {
                for v in [lo, hi] {
                    fans.union(slot(pair[0].3, v), slot(pair[1].3, v));
                }
            }
            start = end;
        }

        // A vertex is non-manifold when its corners fall in more than one fan.
        let mut first_fan = vec![usize::MAX; n];
        let mut non_manifold = vec![false; n];
        let mut components = UnionFind::new(n);
        let mut in_topology = vec![false; n];
        let mut proper_faces = 0i64;
        for (f, face) in faces.iter().enumerate() {
            if !proper[f] {
                continue;
            }
            proper_faces += 1;
            components.union(face[0] as usize, face[1] as usize);
            components.union(face[1] as usize, face[2] as usize);
            for (k, &v) in face.iter().enumerate() {
                let v = v as usize;
                in_topology[v] = true;
                let fan = fans.find(3 * f + k);
                if first_fan[v] == usize::MAX {
                    first_fan[v] = fan;
                } else if first_fan[v] != fan {
                    non_manifold[v] = true;
                }
            }
        }
        let topo_vertices = in_topology.iter().filter(|&&b| b).count();
        let component_count = (0..n)
            .filter(|&v| in_topology[v] && components.find(v) == v)
            .count();

        let boundary_loops = cycle_rank(&border);
        Ok(MeshReport {
            vertices: n,
            faces: faces.len(),
            duplicated_vertices: duplicated(mesh),
            unreferenced_vertices: referenced.iter().filter(|&&r| !r).count(),
            degenerate_faces,
            boundary_edges,
            boundary_loops,
            non_manifold_edges,
            non_manifold_vertices: non_manifold.iter().filter(|&&b| b).count(),
            inconsistently_oriented_edges: inconsistent,
            components: component_count,
            euler_characteristic: topo_vertices as i64 - edges as i64 + proper_faces,
        })
    }

    /// True when every edge has exactly two faces: no border and no non-manifold edge.
    pub fn is_closed(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0
    }

    /// True when every edge has one or two faces and every vertex one fan.
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges == 0 && self.non_manifold_vertices == 0
    }

    /// True for a closed, manifold, consistently oriented mesh without degenerate
    /// faces: a watertight surface.
    pub fn is_watertight(&self) -> bool {
        self.is_closed()
            && self.is_manifold()
            && self.inconsistently_oriented_edges == 0
            && self.degenerate_faces == 0
    }
}

/// [`MeshReport::new`] as a free function.
pub fn check_mesh<S: Surface + ?Sized>(mesh: &S) -> Result<MeshReport, MetricsError> {
    MeshReport::new(mesh)
}

/// `E - V + C` of the graph of `edges` (`V` the vertices they use, `C` its connected
/// components): the number of independent cycles.
fn cycle_rank(edges: &[(u32, u32)]) -> usize {
    if edges.is_empty() {
        return 0;
    }
    let mut ids: Vec<u32> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
    ids.sort_unstable();
    ids.dedup();
    let at = |v: u32| ids.binary_search(&v).unwrap_or(0);
    let mut uf = UnionFind::new(ids.len());
    let mut components = ids.len();
    for &(a, b) in edges {
        let (ra, rb) = (uf.find(at(a)), uf.find(at(b)));
        if ra != rb {
            uf.union(ra, rb);
            components -= 1;
        }
    }
    edges.len() + components - ids.len()
}

/// True when the cross product of two edges is exactly zero (or not finite).
fn zero_area(t: &[[f64; 3]; 3]) -> bool {
    let u = [0, 1, 2].map(|k| t[1][k] - t[0][k]);
    let v = [0, 1, 2].map(|k| t[2][k] - t[0][k]);
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let n2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    n2 == 0.0 || n2.is_nan()
}

/// Number of vertices at the same position as a lower-indexed one (`-0.0 == 0.0`).
fn duplicated<S: Surface + ?Sized>(mesh: &S) -> usize {
    let mut keys: Vec<[u64; 3]> = (0..mesh.num_vertices())
        .map(|i| mesh.vertex(i).map(|c| (c + 0.0).to_bits()))
        .collect();
    crate::parallel::sort_unstable(&mut keys);
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}

/// Disjoint sets over `0..n` (union by index, path halving): deterministic roots.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // The smaller index becomes the root.
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::surface::MeshView;
    use super::*;

    fn report(v: &[[f64; 3]], f: &[[u32; 3]]) -> MeshReport {
        MeshReport::new(&MeshView::new(v, f)).unwrap()
    }

    fn tetrahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        // Counter-clockwise seen from outside.
        let f = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        (v, f)
    }

    /// The unit cube, two triangles per side, outward orientation.
    fn cube() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v: Vec<[f64; 3]> = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let f = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (v, f)
    }

    #[test]
    fn tetrahedron_is_a_sphere() {
        let (v, mut f) = tetrahedron();
        let r = report(&v, &f);
        assert_eq!(
            r,
            MeshReport {
                vertices: 4,
                faces: 4,
                duplicated_vertices: 0,
                unreferenced_vertices: 0,
                degenerate_faces: 0,
                boundary_edges: 0,
                boundary_loops: 0,
                non_manifold_edges: 0,
                non_manifold_vertices: 0,
                inconsistently_oriented_edges: 0,
                components: 1,
                euler_characteristic: 2,
            }
        );
        assert!(r.is_watertight());
        // One face flipped: its three edges now run the same way as their neighbours'.
        f[2] = [1, 3, 2];
        let r = report(&v, &f);
        assert_eq!(r.inconsistently_oriented_edges, 3);
        assert!(r.is_closed() && r.is_manifold() && !r.is_watertight());
    }

    #[test]
    fn cube_is_closed_and_open_without_a_side() {
        let (mut v, mut f) = cube();
        let r = report(&v, &f);
        assert!(r.is_watertight());
        assert_eq!((r.euler_characteristic, r.components), (2, 1));
        // Remove the z = 1 side: a disk with a square border.
        f.drain(2..4);
        let r = report(&v, &f);
        assert_eq!(r.faces, 10);
        assert_eq!(r.boundary_edges, 4);
        assert_eq!(r.boundary_loops, 1);
        assert_eq!(r.euler_characteristic, 1);
        assert_eq!(r.components, 1);
        assert_eq!(r.inconsistently_oriented_edges, 0);
        assert!(r.is_manifold() && !r.is_closed());
        // Without the z = 0 side as well: a tube with two loops.
        let tube: Vec<[u32; 3]> = f[2..].to_vec();
        let t = report(&v, &tube);
        assert_eq!(
            (t.boundary_edges, t.boundary_loops, t.euler_characteristic),
            (8, 2, 0)
        );
        // Two triangles touching at one vertex: two loops through it.
        let bow = report(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [-1.0, -1.0, 0.0],
            ],
            &[[0, 1, 2], [0, 3, 4]],
        );
        assert_eq!((bow.boundary_loops, bow.non_manifold_vertices), (2, 1));
        // A loose vertex, a copy of vertex 0 and a second cube far away.
        v.push([9.0, 9.0, 9.0]);
        v.push(v[0]);
        let (cv, cf) = cube();
        let base = v.len() as u32;
        v.extend(cv.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        f.extend(cf.iter().map(|t| t.map(|i| i + base)));
        let r = report(&v, &f);
        assert_eq!(r.unreferenced_vertices, 2);
        assert_eq!(r.duplicated_vertices, 1);
        assert_eq!(r.components, 2);
        assert_eq!(r.euler_characteristic, 3);
    }

    #[test]
    fn bow_tie_and_fin_are_non_manifold() {
        // Two triangles sharing only vertex 0.
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let r = report(&v, &[[0, 2, 1], [0, 3, 4]]);
        assert_eq!(r.non_manifold_vertices, 1);
        assert_eq!(r.non_manifold_edges, 0);
        assert_eq!(r.boundary_edges, 6);
        assert_eq!(r.components, 1);
        assert_eq!(r.euler_characteristic, 1);
        assert!(!r.is_manifold());
        // Three triangles on edge 0-1 (a fin): a non-manifold edge, manifold vertices.
        let v = [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let r = report(&v, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        assert_eq!(r.non_manifold_edges, 1);
        assert_eq!(r.non_manifold_vertices, 0);
        assert_eq!(r.boundary_edges, 6);
        assert_eq!(r.inconsistently_oriented_edges, 1);
    }

    #[test]
    fn degenerate_faces_and_bad_indices() {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        // A repeated index, a collinear triangle, a proper one.
        let r = report(&v, &[[0, 0, 1], [0, 1, 2], [0, 1, 3]]);
        assert_eq!(r.degenerate_faces, 2);
        assert_eq!(r.faces, 3);
        assert_eq!(
            MeshReport::new(&MeshView::new(&v, &[[0, 1, 4]])).unwrap_err(),
            MetricsError::FaceIndex {
                face: 0,
                index: 4,
                vertices: 4
            }
        );
        let empty = report(&[], &[]);
        assert_eq!((empty.components, empty.euler_characteristic), (0, 0));
    }
}
