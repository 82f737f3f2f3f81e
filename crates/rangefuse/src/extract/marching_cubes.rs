//! Marching Cubes (Lorensen and Cline 1987) on a sparse lattice: the zero level set of
//! a field given at lattice points, as one welded triangle mesh, watertight wherever
//! the field is defined.
//!
//! Each cell is triangulated from its eight corner signs with the tables of
//! [`super::tables`], whose face cuts depend only on the face's own corners, so two
//! cells sharing a face always agree. Vertices are identified by a global edge id
//! (lower lattice point and axis), which welds them across cells, threads and bricks.

use std::collections::HashMap;

use super::tables::{CORNER_OFFSETS, EDGE_CORNERS, EDGE_TABLE, TRI_TABLE};
use crate::mesh::TriMesh;
use crate::parallel;
use crate::spatial::LatticeBuildHasher;

/// Field values by lattice point. Make one with `CornerValues::default()` or by
/// `collect()`ing `([i32; 3], f32)` pairs.
pub type CornerValues = HashMap<[i32; 3], f32, LatticeBuildHasher>;

/// Corner values of a sparse lattice: lattice point `ijk` is at `origin + voxel * ijk`
/// (world units, in the scan set's frame). Points absent from `values`, or whose value
/// is NaN or infinite, are undefined.
#[derive(Debug, Clone, Default)]
pub struct CornerField {
    /// Position of lattice point `[0, 0, 0]`, world units.
    pub origin: [f64; 3],
    /// Lattice spacing (the edge length of a cell), world units, > 0.
    pub voxel: f64,
    /// Signed field value at each defined lattice point: negative inside, positive (or
    /// zero) outside.
    pub values: CornerValues,
}

impl CornerField {
    /// An empty field on the lattice `origin + voxel * ijk`.
    pub fn new(origin: [f64; 3], voxel: f64) -> Self {
        Self {
            origin,
            voxel,
            values: CornerValues::default(),
        }
    }

    /// The value at `ijk`, or NaN where the field is undefined.
    #[inline]
    pub(super) fn value(&self, ijk: Option<[i32; 3]>) -> f32 {
        match ijk.and_then(|p| self.values.get(&p)) {
            Some(&v) if v.is_finite() => v,
            _ => f32::NAN,
        }
    }

    /// Coordinate `axis` of lattice index `i`, world units.
    #[inline]
    fn coord(&self, axis: usize, i: i32) -> f64 {
        self.origin[axis] + self.voxel * f64::from(i)
    }
}

/// Position of lattice point `ijk`, `origin + voxel * ijk`, world units.
pub fn lattice_point(field: &CornerField, ijk: [i32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| field.coord(k, ijk[k]))
}

/// Extracts the zero level set of `field` over `cells`.
///
/// - `cells`: `#C by 3` lattice indices; cell `ijk` has corners `ijk + {0,1}^3`. Order
///   and repetitions do not matter. A cell with any corner undefined emits nothing, so
///   the mesh has a boundary where the defined region ends.
/// - Returns the mesh in world units (`f32`): vertices on lattice edges where the sign
///   changes, linearly interpolated and shared by all cells around the edge (each edge
///   crossing is one vertex); triangles counter-clockwise seen from the positive side,
///   so their normals point outward when negative is inside. `normals` and `quality`
///   are left empty.
///
/// A value of exactly zero counts as positive (just outside). A crossing that lands on
/// a corner, because the corner is zero or because rounding to `f32` puts it there,
/// becomes the vertex of that lattice point, shared by every edge that meets there, and
/// triangles that collapse (two equal vertices) are dropped. So no vertex position
/// appears twice (as long as neighbouring lattice coordinates differ in `f32`), and no
/// triangle has zero area (unless neighbouring corner values differ by a factor beyond
/// 2^24, where `f32` rounding can line three vertices up along an edge). Where the
/// field only touches zero at a corner, without changing sign across it, the sheets on
/// either side share that one vertex, as the level set itself does; and where the
/// defined region pinches (two cells diagonally across a lattice edge defined, the two
/// between them not), their patches share the crossing on that edge. The
/// reconstruction's last step, [`crate::mesh::split_non_manifold`], gives each fan of
/// such a vertex its own copy (docs/design.md section 7).
///
/// Watertight: every edge between two defined cells is in exactly two triangles, in
/// opposite directions. Cells run in parallel (see [`crate::parallel`]); the output is
/// bit-identical for any thread count and any order of `cells`: cells are sorted,
/// vertices are numbered by sorted edge id, triangles follow the sorted cells.
///
/// ```
/// use rangefuse::extract::{marching_cubes, CornerField};
///
/// let mut field = CornerField::new([0.0; 3], 1.0);
/// for i in 0..2 {
///     for j in 0..2 {
///         for k in 0..2 {
///             field.values.insert([i, j, k], if i + j + k == 0 { -1.0 } else { 1.0 });
///         }
///     }
/// }
/// let mesh = marching_cubes(&field, &[[0, 0, 0]]);
/// assert_eq!((mesh.num_vertices(), mesh.num_faces()), (3, 1));
/// ```
pub fn marching_cubes(field: &CornerField, cells: &[[i32; 3]]) -> TriMesh {
    marching_cubes_keyed(field, cells).0
}

/// [`marching_cubes`], with the global id of each vertex (`#V`, increasing): the
/// lattice edge (or point) it lies on. Meshes of disjoint sets of cells of one lattice
/// weld into the mesh of their union by these ids (the tiled path,
/// [`crate::pipeline::tiles`]).
pub fn marching_cubes_keyed(field: &CornerField, cells: &[[i32; 3]]) -> (TriMesh, Vec<VertexKey>) {
    let (mesh, keys, _) = marching_cubes_cells(field, cells);
    (mesh, keys)
}

/// [`marching_cubes_keyed`], with the cell of each triangle (`#F by 3` lattice
/// indices, ascending: the triangles follow the sorted cells). Meshes of disjoint
/// sets of cells merge into the mesh of their union, triangles in its order, by a
/// merge of their triangles by cell (the tiled path, docs/design.md section 7.1).
pub fn marching_cubes_cells(
    field: &CornerField,
    cells: &[[i32; 3]],
) -> (TriMesh, Vec<VertexKey>, Vec<[i32; 3]>) {
    let mut cells = cells.to_vec();
    parallel::sort_unstable(&mut cells);
    cells.dedup();
    let dense = BrickValues::of(field);
    let runs: Vec<&[[i32; 3]]> = cells.chunks(CELLS_PER_TASK).collect();
    let parts = parallel::map_slice(&runs, |run| Part::extract(field, &dense, run));

    // Every vertex once, numbered in key order. Each part's list is sorted already, and
    // the stable sort merges such runs.
    let mut vertices: Vec<(VertexKey, [f32; 3])> = parts
        .iter()
        .flat_map(|p| p.vertices.iter().copied())
        .collect();
    parallel::sort_by_key(&mut vertices, |v| v.0);
    vertices.dedup_by_key(|v| v.0);
    let faces = parallel::map_slice(&parts, |p| p.faces_in(&vertices)).concat();
    let face_cells = parts.iter().flat_map(|p| p.cells.iter().copied()).collect();
    let keys = vertices.iter().map(|v| v.0).collect();
    let mesh = TriMesh {
        vertices: vertices.into_iter().map(|v| v.1).collect(),
        faces,
        normals: Vec::new(),
        quality: Vec::new(),
        colors: Vec::new(),
    };
    (mesh, keys, face_cells)
}

/// Cells per parallel task; fixed, so that nothing depends on the thread count.
pub(super) const CELLS_PER_TASK: usize = 2048;

/// Global vertex id: a lattice point and a kind, packed so that integer order is
/// (i, j, k, kind). Kinds 0, 1, 2: the crossing on the edge from the point along x, y,
/// z; kind 3: the lattice point itself.
pub type VertexKey = u128;

/// Kind of a vertex that sits exactly on its lattice point.
const AT_POINT: u32 = 3;

pub(super) fn pack(p: [i32; 3], kind: u32) -> VertexKey {
    // Flipping the sign bit maps i32 order onto u32 order.
    let b = p.map(|c| u128::from(c as u32 ^ 0x8000_0000));
    (b[0] << 66) | (b[1] << 34) | (b[2] << 2) | u128::from(kind)
}

#[cfg(test)]
fn unpack(key: VertexKey) -> ([i32; 3], u32) {
    let c = |shift: u32| ((key >> shift) as u32 ^ 0x8000_0000) as i32;
    ([c(66), c(34), c(2)], (key & 3) as u32)
}

/// For each cube edge: its lower corner, its upper corner, its axis.
const EDGE_ENDS: [(usize, usize, usize); 12] = edge_ends();

const fn edge_ends() -> [(usize, usize, usize); 12] {
    let mut out = [(0, 0, 0); 12];
    let mut e = 0;
    while e < 12 {
        let [a, b] = EDGE_CORNERS[e];
        let mut axis = 0;
        while CORNER_OFFSETS[a][axis] == CORNER_OFFSETS[b][axis] {
            axis += 1;
        }
        out[e] = if CORNER_OFFSETS[a][axis] < CORNER_OFFSETS[b][axis] {
            (a, b, axis)
        } else {
            (b, a, axis)
        };
        e += 1;
    }
    out
}

pub(super) fn offset(p: [i32; 3], o: [i32; 3]) -> Option<[i32; 3]> {
    Some([
        p[0].checked_add(o[0])?,
        p[1].checked_add(o[1])?,
        p[2].checked_add(o[2])?,
    ])
}

/// The corner values of a field in dense 8^3 blocks by brick, NaN where undefined:
/// what Marching Cubes reads, four to eight values per cell. A lookup in the field's
/// own table of every corner misses the cache on most calls (on the bunny half of
/// the extraction's time went there); the bricks' table is small enough to stay in
/// cache, and a cell's corners lie next to each other in its block.
struct BrickValues {
    index: HashMap<[i32; 3], u32, LatticeBuildHasher>,
    blocks: Vec<[f32; 512]>,
}

impl BrickValues {
    fn of(field: &CornerField) -> Self {
        let mut index: HashMap<[i32; 3], u32, LatticeBuildHasher> = HashMap::default();
        let mut blocks: Vec<[f32; 512]> = Vec::new();
        for (&p, &v) in &field.values {
            let (b, at) = Self::split(p);
            let n = *index.entry(b).or_insert_with(|| {
                blocks.push([f32::NAN; 512]);
                (blocks.len() - 1) as u32
            });
            blocks[n as usize][at] = if v.is_finite() { v } else { f32::NAN };
        }
        BrickValues { index, blocks }
    }

    #[inline]
    fn split(p: [i32; 3]) -> ([i32; 3], usize) {
        let b = p.map(|v| v.div_euclid(8));
        let l = p.map(|v| v.rem_euclid(8) as usize);
        (b, l[0] + 8 * (l[1] + 8 * l[2]))
    }

    /// The value at `ijk` (NaN where the field is undefined), as [`CornerField::value`].
    #[inline]
    fn value(&self, ijk: Option<[i32; 3]>) -> f32 {
        let Some(p) = ijk else {
            return f32::NAN;
        };
        let (b, at) = Self::split(p);
        match self.index.get(&b) {
            Some(&n) => self.blocks[n as usize][at],
            None => f32::NAN,
        }
    }
}

/// The triangles of a run of sorted cells, on the run's own vertex list.
struct Part {
    /// `#V_part` vertices (key, position), sorted by key, each once.
    vertices: Vec<(VertexKey, [f32; 3])>,
    /// `#F_part by 3` indices into `vertices`.
    faces: Vec<[u32; 3]>,
    /// `#F_part by 3`: the cell of each face.
    cells: Vec<[i32; 3]>,
}

impl Part {
    fn extract(field: &CornerField, dense: &BrickValues, cells: &[[i32; 3]]) -> Self {
        let mut tris = Vec::new();
        let mut vertices = Vec::new();
        let mut face_cells = Vec::new();
        let mut prev: Option<([i32; 3], [f32; 8])> = None;
        for &cell in cells {
            let corner = |c: usize| dense.value(offset(cell, CORNER_OFFSETS[c]));
            let vals = match prev {
                // Sorted cells come in runs along z: the previous cell's top is this
                // one's bottom (corners 4..8 are corners 0..4 moved up by one).
                Some((p, v))
                    if p[0] == cell[0]
                        && p[1] == cell[1]
                        && p[2].checked_add(1) == Some(cell[2]) =>
                {
                    [
                        v[4],
                        v[5],
                        v[6],
                        v[7],
                        corner(4),
                        corner(5),
                        corner(6),
                        corner(7),
                    ]
                }
                _ => std::array::from_fn(|c| corner(c)),
            };
            prev = Some((cell, vals));
            cell_triangles(field, cell, &vals, &mut tris, &mut vertices);
            face_cells.resize(tris.len(), cell);
        }
        vertices.sort_unstable_by_key(|v: &(VertexKey, [f32; 3])| v.0);
        vertices.dedup_by_key(|v| v.0);
        // Every key of `tris` is in `vertices`.
        let local = |k: VertexKey| {
            vertices
                .binary_search_by_key(&k, |v| v.0)
                .unwrap_or_default() as u32
        };
        let faces = tris.iter().map(|t| t.map(local)).collect();
        Self {
            vertices,
            faces,
            cells: face_cells,
        }
    }

    /// The faces renumbered into `all`, the sorted union of every part's vertices.
    fn faces_in(&self, all: &[(VertexKey, [f32; 3])]) -> Vec<[u32; 3]> {
        let global: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| all.binary_search_by_key(&v.0, |w| w.0).unwrap_or_default() as u32)
            .collect();
        self.faces
            .iter()
            .map(|f| f.map(|i| global[i as usize]))
            .collect()
    }
}

/// Appends the triangles of one cell with corner values `vals` (NaN: undefined) to
/// `tris`, and their vertices to `vertices`.
/// The field at the 8 corners of `cell`, in [`CORNER_OFFSETS`] order.
pub(super) fn corner_values(field: &CornerField, cell: [i32; 3]) -> [f32; 8] {
    std::array::from_fn(|c| field.value(offset(cell, CORNER_OFFSETS[c])))
}

/// The Marching Cubes case of a cell's corner values (bit `c` set where corner `c` is
/// inside, value < 0); `None` when a corner is undefined (NaN).
pub(super) fn cube_case(vals: &[f32; 8]) -> Option<usize> {
    if vals.iter().any(|v| v.is_nan()) {
        return None;
    }
    Some((0..8).fold(0, |c, k| c | (usize::from(vals[k] < 0.0) << k)))
}

fn cell_triangles(
    field: &CornerField,
    cell: [i32; 3],
    vals: &[f32; 8],
    tris: &mut Vec<[VertexKey; 3]>,
    vertices: &mut Vec<(VertexKey, [f32; 3])>,
) {
    let Some(case) = cube_case(vals) else {
        return;
    };
    let crossed = EDGE_TABLE[case];
    if crossed == 0 {
        return;
    }
    let mut vertex = [(0, [0.0; 3]); 12];
    for (e, v) in vertex.iter_mut().enumerate() {
        if crossed >> e & 1 == 1 {
            *v = crossing(field, cell, e, vals);
        }
    }
    let mut used = 0u16;
    for t in TRI_TABLE[case].chunks_exact(3) {
        if t[0] < 0 {
            break;
        }
        let t = [t[0] as usize, t[1] as usize, t[2] as usize];
        let k = t.map(|e| vertex[e].0);
        // Two crossings collapsed onto one lattice point: nothing left to draw.
        if k[0] != k[1] && k[1] != k[2] && k[0] != k[2] {
            tris.push(k);
            used |= (1 << t[0]) | (1 << t[1]) | (1 << t[2]);
        }
    }
    for (e, v) in vertex.iter().enumerate() {
        if used >> e & 1 == 1 {
            vertices.push(*v);
        }
    }
}

/// Coordinate along the edge `a..b` where the linear interpolant of `va` (at `a`) and
/// `vb` (at `b`) is zero; `va` and `vb` lie on different sides of zero.
#[inline]
fn zero_crossing(a: f64, b: f64, va: f32, vb: f32) -> f64 {
    let (va, vb) = (f64::from(va), f64::from(vb));
    let t = va / (va - vb);
    // Exactly a at t = 0 and exactly b at t = 1; the clamp keeps rounding from
    // stepping past either end.
    ((1.0 - t) * a + t * b).clamp(a.min(b), a.max(b))
}

/// The vertex (key and position) of the crossing on cube edge `e` of `cell`: the
/// edge's own, or that of the lattice point it coincides with in `f32`. Computed from
/// the edge's lower end to its upper end whichever cell asks, so all cells around an
/// edge get the same bits.
pub(super) fn crossing(
    field: &CornerField,
    cell: [i32; 3],
    e: usize,
    vals: &[f32; 8],
) -> (VertexKey, [f32; 3]) {
    let (lo, hi, axis) = EDGE_ENDS[e];
    let mut p = cell;
    for k in 0..3 {
        // Cannot overflow: the cell's corners all exist.
        p[k] += CORNER_OFFSETS[lo][k];
    }
    let mut x = lattice_point(field, p).map(|c| c as f32);
    let (a, b) = (field.coord(axis, p[axis]), field.coord(axis, p[axis] + 1));
    let c = zero_crossing(a, b, vals[lo], vals[hi]) as f32;
    if c == a as f32 {
        (pack(p, AT_POINT), x)
    } else if c == b as f32 {
        p[axis] += 1;
        x[axis] = c;
        (pack(p, AT_POINT), x)
    } else {
        x[axis] = c;
        (pack(p, axis as u32), x)
    }
}

#[cfg(test)]
mod tests;
