//! Extended Marching Cubes (Kobbelt, Botsch, Schwanecke, Seidel, "Feature sensitive
//! surface extraction from volume data", SIGGRAPH 2001): Marching Cubes that keeps
//! sharp edges and corners by placing one extra vertex on the feature inside each cell
//! that crosses it.
//!
//! Per cell, on top of the Marching Cubes vertices of [`super::marching_cubes()`]:
//!
//! 1. The surface inside the cell is one or more patches, each bounded by a loop of
//!    edge crossings (the loops the triangle table of [`super::tables`] triangulates).
//!    A cell with one patch whose crossings' normals (the field's normals, given by the
//!    caller) spread by more than the feature angle (the smallest pairwise cosine below
//!    `cos(feature_angle)`) holds a feature (paper section 3.2).
//! 2. The feature point is the least-squares intersection of the tangent planes
//!    `n_j . (x - p_j) = 0` of the crossings `p_j` (eq. 2), solved relative to their mean
//!    `m` with a truncated SVD: with `A` the `k by 3` matrix of normals and `b_j =
//!    n_j . (p_j - m)`, `x = m + V S^+ U^T b`, where singular values below
//!    [`EmcParams::singular_threshold`] times the largest are dropped. An edge (two
//!    normal directions) keeps two singular values and `x` stays at `m` along the edge;
//!    a corner keeps three. The point is clamped into the cell, a little inside its
//!    faces.
//! 3. Corners from a block of cells. A corner's own cell often does not see it: near
//!    a corner the field's normals at the crossings lean towards one face (on the
//!    simulated cube, one corner cell had all three crossings' normals within 25
//!    degrees of one face's), so that cell finds no feature, while the cells next to
//!    it find the corner outside themselves and clamp it onto their faces, half a
//!    cell off, or reject their fan. Kobbelt et al. note that a feature point may fall
//!    into a neighbouring cell; here, every cell whose own planes met in a corner
//!    (three singular values, whether or not its fan was used) proposes the point
//!    where the tangent planes of all the crossings of the 3 by 3 by 3 cells around
//!    it meet, solved by the same truncated SVD, reweighted three times with
//!    `exp(-(r_j / (0.25 voxel))^2)` on each plane's residual `r_j` so that
//!    crossings whose normal belongs to another face drop out. The cell holding that
//!    point takes it when its own block agrees (the block around it meets in a corner
//!    inside it); the point is the apex of the first of that cell and its neighbours
//!    within `CORNER_REACH` (0.1 cells) of it whose fan is sound, where "sound"
//!    compares each fan triangle with the patch's vector area (the normals at a
//!    corner's crossings are the unreliable part); a cell that two corner points
//!    choose takes that of the least cell holding one. A point that lands more than
//!    [`CORNER_FROM`] cells from the cell whose planes proposed it is not taken (a
//!    block fit that far from its block has lost the corner). Those cells are
//!    triangulated again inside their runs (the other cells' triangles copied), in
//!    cell order, so the output stays independent of threads.
//! 4. The patch is replaced by the fan of triangles from the feature point to the edges
//!    of its loop. The loop is the patch's boundary, so the neighbouring cells still
//!    meet it edge for edge: the mesh stays welded and watertight. A point strictly
//!    inside the (convex) cell sees the loop, which lies on the cell's faces, as a
//!    simple closed curve, so the fan does not intersect itself; fans whose triangles
//!    face against their crossings' normals are not used (Marching Cubes' triangles are
//!    kept), and cells with more than one patch keep Marching Cubes' triangles so that
//!    two fans never share a cell.
//! 5. Edge flips restore the feature lines (paper section 3.3): where two fan triangles
//!    `(f, a, b)` and `(g, b, a)` of neighbouring cells share a crossing edge `a b` and
//!    both apexes `f`, `g` are feature points, the edge is flipped to `f g`, so the
//!    mesh has edges along the feature instead of across it. A flip is made only when
//!    `f g` is not an edge yet (the mesh stays manifold) and both new triangles face
//!    the way the two old ones did. Candidate edges are taken in vertex order, each
//!    triangle in at most one flip, so the result does not depend on threads.
//!
//! The output is deterministic and independent of the thread count and the order of
//! the cells: cells are sorted, feature vertices follow the Marching Cubes vertices in
//! cell order.
//!
//! Every decision is local: a cell's triangles (after the flips) depend only on the
//! lattice within [`PART_HALO`] cells of it. So a part of the lattice (a tile) that runs
//! the extractor over its own cells and the cells within [`PART_HALO`] of them, and
//! keeps its own cells' triangles ([`extended_marching_cubes_part`]), makes exactly the
//! triangles, crossings and feature vertices the whole lattice makes there, and the
//! parts weld by vertex id (crossings by lattice edge, feature vertices by cell) into
//! the mesh of the whole (docs/design.md section 9).

use crate::params::{check, ParamError};
use std::collections::HashMap;

use super::cell_patches::case_patches;
use super::feature_flips::flip_feature_edges;
use super::marching_cubes::{
    corner_values, crossing, cube_case, marching_cubes_keyed, offset, pack, CornerField, VertexKey,
    CELLS_PER_TASK,
};
use super::tables::{EDGE_TABLE, TRI_TABLE};
use super::tangent_plane::{tangent_plane_point, weighted_tangent_plane_point};
use crate::linalg::{cross, dot, sub, unit};
use crate::mesh::TriMesh;
use crate::parallel;

/// Parameters of [`extended_marching_cubes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmcParams {
    /// A cell holds a feature when two of its crossings' normals differ by more than
    /// this angle, degrees (0 to 180). Default 30 (Kobbelt et al. use about 0.9 for
    /// the cosine, 26 degrees; 30 keeps the 150 degree dihedrals of mechanical parts).
    pub feature_angle: f64,
    /// Singular values of the tangent-plane system below this fraction of the largest
    /// are dropped. Default 0.1.
    pub singular_threshold: f64,
    /// The feature point is clamped this far (fraction of the cell) inside the cell's
    /// faces. Default 0.02.
    pub margin: f64,
    /// Flip edges to restore feature lines between neighbouring feature cells.
    /// Default true.
    pub flip: bool,
}

impl Default for EmcParams {
    fn default() -> Self {
        EmcParams {
            feature_angle: 30.0,
            singular_threshold: 0.1,
            margin: 0.02,
            flip: true,
        }
    }
}

impl EmcParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "feature_angle",
            self.feature_angle,
            self.feature_angle.is_finite()
                && self.feature_angle > 0.0
                && self.feature_angle < 180.0,
            "must be between 0 and 180 degrees (exclusive)",
        )?;
        check(
            "singular_threshold",
            self.singular_threshold,
            self.singular_threshold.is_finite() && (0.0..1.0).contains(&self.singular_threshold),
            "must be in [0, 1)",
        )?;
        check(
            "feature margin",
            self.margin,
            self.margin.is_finite() && (0.0..0.5).contains(&self.margin),
            "must be in [0, 0.5)",
        )
    }
}

/// What [`extended_marching_cubes`] makes.
#[derive(Debug, Clone, Default)]
pub struct EmcMesh {
    /// The mesh: the Marching Cubes vertices first (in their order), then one feature
    /// vertex per feature cell. `normals` holds the normals given for the Marching
    /// Cubes vertices and zero for the feature vertices; `quality` is empty.
    pub mesh: TriMesh,
    /// `#V` global vertex ids: those of [`marching_cubes_keyed`] for the crossings,
    /// then for the feature vertices the cell's lattice point with a flag bit above
    /// every crossing id (so they sort after them).
    pub keys: Vec<VertexKey>,
    /// Index of the first feature vertex: vertices `feature_start..` are feature
    /// vertices.
    pub feature_start: usize,
    /// Feature vertices with three kept singular values (corners).
    pub corners: usize,
    /// Edges flipped.
    pub flips: usize,
    /// `#F by 3`: the cell of each triangle (ascending: the triangles follow the
    /// sorted cells, and a flip keeps each of its two triangles in its cell's place).
    pub face_cells: Vec<[i32; 3]>,
}

impl EmcMesh {
    /// Number of feature vertices.
    pub fn num_features(&self) -> usize {
        self.mesh.vertices.len() - self.feature_start
    }
}

/// The field's unit normals at a list of positions (`#V by 3` in, `#V by 3` out).
pub type NormalsAt<'a> = dyn Fn(&[[f32; 3]]) -> Vec<[f32; 3]> + Sync + 'a;

/// Points and unit normals of tangent planes.
type Planes = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// Residual scale of the reweighted block fit of corners, in cells.
const BLOCK_RESIDUAL: f64 = 0.25;

/// Refits of the block fit of corners.
const BLOCK_REFITS: usize = 3;

/// A corner point may go to a neighbouring cell this close to it (in cells), clamped
/// into that cell.
const CORNER_REACH: f64 = 0.1;

/// A corner point of a block fit is taken only in a cell at most this many cells
/// (along each axis) from the cell whose own planes met in a corner and proposed it:
/// it keeps the corners' pass local ([`PART_HALO`]). On the bunny (surfel and rimls,
/// voxel 1 mm and the default) block points landed up to 3 cells from their proposing
/// cell, and the bound changed no mesh (byte-identical to the meshes before it).
pub const CORNER_FROM: i32 = 2;

/// The cells around a part's own cells over which [`extended_marching_cubes_part`] must
/// run so that the part's own triangles are those of the whole lattice, from how far
/// each step reads (Chebyshev distance in cells): a cell's own fan reads its corners
/// and whether its crossings are vertices (the cells around its edges: 1); a block fit
/// reads the crossings of the 27 cells around its cell (2); a corner point reaches a
/// cell within [`CORNER_FROM`] of the cell proposing it, is checked by the block fit of
/// the cell holding it and taken by a cell next to that one (each with its own fan
/// read), so a cell's fan depends on the lattice within `CORNER_FROM + 3`; an edge flip
/// joins the fans of two neighbouring cells and counts the fans on the edge's cells
/// (one more). Hence `CORNER_FROM + 4`.
pub const PART_HALO: i32 = CORNER_FROM + 4;

/// Flag bit of the ids of feature vertices (above the 98 bits of crossing ids).
const FEATURE_BIT: VertexKey = 1 << 100;

/// True when `key` is the id of a feature vertex (one per feature cell, after every
/// crossing id).
pub fn is_feature_key(key: VertexKey) -> bool {
    key & FEATURE_BIT != 0
}

/// Marks a crossing of a cell that is not a vertex of the Marching Cubes mesh (every
/// triangle around it collapsed): the cell keeps Marching Cubes' triangles.
const NO_VERTEX: u32 = u32::MAX;

/// Extracts the zero level set of `field` over `cells` (`#C by 3` lattice indices, as
/// for [`super::marching_cubes()`]) with sharp features.
///
/// `normals` gives, for the `#V` vertex positions of the Marching Cubes mesh (world
/// units), the field's unit normals there (`#V by 3`; a zero normal where unknown: its
/// cells keep Marching Cubes' triangles). It is called once, with every crossing.
pub fn extended_marching_cubes(
    field: &CornerField,
    cells: &[[i32; 3]],
    normals: &NormalsAt<'_>,
    params: &EmcParams,
) -> EmcMesh {
    let (mc, keys) = marching_cubes_keyed(field, cells);
    let vertex_normals = normals(&mc.vertices);
    extended_marching_cubes_from(field, cells, mc, keys, vertex_normals, params)
}

/// [`extended_marching_cubes`] from the output of [`marching_cubes_keyed`] over the
/// same `field` and `cells` (`mc`, `keys`) and the field's unit normals at its vertices
/// (`#V by 3`), for callers that compute more than normals at the crossings.
pub fn extended_marching_cubes_from(
    field: &CornerField,
    cells: &[[i32; 3]],
    mc: TriMesh,
    keys: Vec<VertexKey>,
    vertex_normals: Vec<[f32; 3]>,
    params: &EmcParams,
) -> EmcMesh {
    extended_marching_cubes_part(field, cells, mc, keys, vertex_normals, params, None, None)
}

/// Which cells are a part's own (`true`), by lattice index.
pub type OwnedCells<'a> = dyn Fn([i32; 3]) -> bool + Sync + 'a;

/// [`extended_marching_cubes_from`] for a part of the lattice (a tile): `cells` are the
/// part's own cells (`owned`) and every cell within [`PART_HALO`] of them, `mc` and
/// `keys` Marching Cubes over all of them. Only the triangles of owned cells are kept,
/// after the flips: the triangles the whole lattice has there (see the module docs).
/// The vertices stay as they are (those only the halo's triangles used included,
/// unused); `None` keeps every triangle.
///
/// `only`: the cells that may hold a feature vertex (their own or a block corner),
/// the others keeping Marching Cubes' triangles (`extractor auto`, the cells the
/// feature marking marks); `None`: every cell. A local predicate (a function of the
/// lattice near the cell) keeps the decisions local.
#[allow(clippy::too_many_arguments)]
pub fn extended_marching_cubes_part(
    field: &CornerField,
    cells: &[[i32; 3]],
    mc: TriMesh,
    keys: Vec<VertexKey>,
    vertex_normals: Vec<[f32; 3]>,
    params: &EmcParams,
    owned: Option<&OwnedCells<'_>>,
    only: Option<&OwnedCells<'_>>,
) -> EmcMesh {
    let mut cells = cells.to_vec();
    cells.sort_unstable();
    cells.dedup();
    let runs: Vec<&[[i32; 3]]> = cells.chunks(CELLS_PER_TASK).collect();
    let mut ctx = Context {
        field,
        keys: &keys,
        positions: &mc.vertices,
        normals: &vertex_normals,
        cos_feature: params.feature_angle.to_radians().cos(),
        params,
        corners: HashMap::new(),
        only,
    };
    let mut parts = parallel::map_slice(&runs, |run| ctx.run(run));
    // Corners from the tangent planes of a block of cells (see the module docs): the
    // cells holding one are triangulated again inside their runs.
    ctx.corners = ctx.block_corners(&cells, &parts);
    if !ctx.corners.is_empty() {
        let mut redo: Vec<usize> = ctx
            .corners
            .keys()
            .filter_map(|c| cells.binary_search(c).ok())
            .map(|i| i / CELLS_PER_TASK)
            .collect();
        redo.sort_unstable();
        redo.dedup();
        let again = parallel::map_slice(&redo, |&r| ctx.patch(runs[r], &parts[r]));
        for (r, part) in redo.into_iter().zip(again) {
            parts[r] = part;
        }
    }

    let base = mc.vertices.len();
    let mut vertices = mc.vertices;
    let mut all_keys = keys;
    let mut out_normals = vertex_normals;
    out_normals.resize(base, [0.0; 3]);
    let mut faces = Vec::with_capacity(mc.faces.len() + mc.faces.len() / 8);
    let mut face_cells: Vec<[i32; 3]> = Vec::with_capacity(faces.capacity());
    let mut corners = 0;
    for (p, run) in parts.iter().zip(&runs) {
        let first = vertices.len() as u32;
        for f in &p.features {
            vertices.push(f.position);
            all_keys.push(f.key);
            out_normals.push([0.0; 3]);
            corners += usize::from(f.corner);
        }
        faces.extend(p.faces.iter().map(|t| {
            t.map(|r| match r {
                Ref::Crossing(i) => i,
                Ref::Feature(k) => first + k,
            })
        }));
        for (i, &cell) in run.iter().enumerate() {
            let n = p.starts[i + 1].0 - p.starts[i].0;
            face_cells.extend(std::iter::repeat_n(cell, n as usize));
        }
    }
    let mut mesh = TriMesh {
        vertices,
        faces,
        normals: out_normals,
        quality: Vec::new(),
        colors: Vec::new(),
    };
    let flips = if params.flip {
        flip_feature_edges(&mut mesh, base)
    } else {
        0
    };
    if let Some(owned) = owned {
        let mut own = face_cells.iter().map(|&c| owned(c));
        mesh.faces.retain(|_| own.next().unwrap_or(false));
        face_cells.retain(|&c| owned(c));
    }
    EmcMesh {
        mesh,
        keys: all_keys,
        feature_start: base,
        corners,
        flips,
        face_cells,
    }
}

/// A triangle corner: a Marching Cubes vertex (global index) or the `k`-th feature
/// vertex of the run.
#[derive(Debug, Clone, Copy)]
enum Ref {
    Crossing(u32),
    Feature(u32),
}

#[derive(Clone, Copy)]
struct Feature {
    position: [f32; 3],
    key: VertexKey,
    corner: bool,
}

impl RunOut {
    /// Records where the next cell's faces and features start.
    fn mark(&mut self) {
        self.starts
            .push((self.faces.len() as u32, self.features.len() as u32));
    }
}

/// The triangles of a run of sorted cells.
struct RunOut {
    faces: Vec<[Ref; 3]>,
    features: Vec<Feature>,
    /// Cells whose own tangent planes meet in a corner (three singular values),
    /// whether or not their fan was used.
    corner_cells: Vec<[i32; 3]>,
    /// Per cell of the run, where its faces and features start (and one past the end).
    starts: Vec<(u32, u32)>,
}

struct Context<'a> {
    field: &'a CornerField,
    keys: &'a [VertexKey],
    positions: &'a [[f32; 3]],
    normals: &'a [[f32; 3]],
    cos_feature: f64,
    params: &'a EmcParams,
    /// Corner points from [`Context::block_corners`], by cell (empty on the first
    /// pass).
    corners: HashMap<[i32; 3], [f64; 3]>,
    /// The cells that may hold a feature vertex (`None`: all).
    only: Option<&'a OwnedCells<'a>>,
}

impl Context<'_> {
    fn run(&self, cells: &[[i32; 3]]) -> RunOut {
        let mut out = RunOut {
            faces: Vec::new(),
            features: Vec::new(),
            corner_cells: Vec::new(),
            starts: Vec::with_capacity(cells.len() + 1),
        };
        for &cell in cells {
            out.mark();
            self.cell(cell, &mut out);
        }
        out.mark();
        out
    }

    /// The run `cells` again, as `old` made it, but for the cells of
    /// [`Context::corners`], which are triangulated anew.
    fn patch(&self, cells: &[[i32; 3]], old: &RunOut) -> RunOut {
        let mut out = RunOut {
            faces: Vec::with_capacity(old.faces.len() + 8),
            features: Vec::with_capacity(old.features.len() + 1),
            corner_cells: Vec::new(),
            starts: Vec::with_capacity(cells.len() + 1),
        };
        for (i, &cell) in cells.iter().enumerate() {
            out.mark();
            if self.corners.contains_key(&cell) {
                self.cell(cell, &mut out);
                continue;
            }
            let ((f0, k0), (f1, k1)) = (old.starts[i], old.starts[i + 1]);
            let first = out.features.len() as u32;
            out.features
                .extend_from_slice(&old.features[k0 as usize..k1 as usize]);
            out.faces
                .extend(old.faces[f0 as usize..f1 as usize].iter().map(|t| {
                    t.map(|r| match r {
                        Ref::Feature(k) => Ref::Feature(k - k0 + first),
                        c => c,
                    })
                }));
        }
        out.mark();
        out
    }

    /// The Marching Cubes vertex of crossing `key`, or [`NO_VERTEX`] when the crossing
    /// is none (every triangle around it collapsed onto a lattice point).
    fn index(&self, key: VertexKey) -> u32 {
        self.keys
            .binary_search(&key)
            .map_or(NO_VERTEX, |i| i as u32)
    }

    fn cell(&self, cell: [i32; 3], out: &mut RunOut) {
        let field = self.field;
        let vals = corner_values(field, cell);
        let Some(case) = cube_case(&vals) else {
            return;
        };
        let crossed = EDGE_TABLE[case];
        if crossed == 0 {
            return;
        }
        let mut vertex = [0u32; 12];
        for (e, v) in vertex.iter_mut().enumerate() {
            if crossed >> e & 1 == 1 {
                *v = self.index(crossing(field, cell, e, &vals).0);
            }
        }
        let patches = &case_patches()[case];
        let complete = !vertex.contains(&NO_VERTEX);
        if patches.len() == 1 && complete && self.may_hold(cell) {
            let block = self
                .corners
                .get(&cell)
                .and_then(|&x| self.corner_fan(cell, &patches[0].ring, &vertex, x));
            let own = || self.feature(cell, &patches[0].ring, &vertex, &mut out.corner_cells);
            if let Some((x, corner)) = block.or_else(own) {
                let ring = distinct_ring(&patches[0].ring, &vertex);
                let k = out.features.len() as u32;
                out.features.push(Feature {
                    position: x,
                    key: FEATURE_BIT | pack(cell, 0),
                    corner,
                });
                for j in 0..ring.len() {
                    let (a, b) = (ring[j], ring[(j + 1) % ring.len()]);
                    out.faces
                        .push([Ref::Feature(k), Ref::Crossing(a), Ref::Crossing(b)]);
                }
                return;
            }
        }
        // Marching Cubes' own triangles, as `marching_cubes` makes them.
        for t in TRI_TABLE[case].chunks_exact(3) {
            if t[0] < 0 {
                break;
            }
            let k = [t[0], t[1], t[2]].map(|e| vertex[e as usize]);
            if k[0] != k[1] && k[1] != k[2] && k[0] != k[2] && !k.contains(&NO_VERTEX) {
                out.faces.push(k.map(Ref::Crossing));
            }
        }
    }

    /// The feature point of the patch bounded by `ring` (cube edges) in `cell`, and
    /// whether it is a corner; `None` when the patch holds no feature or the fan would
    /// not be sound.
    fn feature(
        &self,
        cell: [i32; 3],
        ring: &[u8],
        vertex: &[u32; 12],
        corner_cells: &mut Vec<[i32; 3]>,
    ) -> Option<([f32; 3], bool)> {
        let ring = distinct_ring(ring, vertex);
        if ring.len() < 3 {
            return None;
        }
        let mut sorted = ring.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        let (p, n) = self.ring_planes(&ring)?;
        let mut min_cos = 1.0f64;
        for i in 0..n.len() {
            for j in i + 1..n.len() {
                min_cos = min_cos.min(dot(n[i], n[j]));
            }
        }
        if min_cos >= self.cos_feature {
            return None;
        }
        let (x, rank) = tangent_plane_point(&p, &n, self.params.singular_threshold)?;
        if rank == 3 {
            corner_cells.push(cell);
        }
        let xf = self.fan_apex(cell, &p, &n, x, false)?;
        Some((xf, rank == 3))
    }

    /// The positions and unit normals of the crossings `ring` (Marching Cubes
    /// vertices); `None` when a normal is zero or not finite.
    fn ring_planes(&self, ring: &[u32]) -> Option<Planes> {
        let p: Vec<[f64; 3]> = ring
            .iter()
            .map(|&i| self.positions[i as usize].map(f64::from))
            .collect();
        let n: Vec<[f64; 3]> = ring
            .iter()
            .map(|&i| unit(self.normals[i as usize].map(f64::from)))
            .collect::<Option<_>>()?;
        Some((p, n))
    }

    /// The corner point `x` of [`Self::block_corners`] as the apex of the fan of the
    /// patch bounded by `ring` in `cell`, when that fan is sound.
    fn corner_fan(
        &self,
        cell: [i32; 3],
        ring: &[u8],
        vertex: &[u32; 12],
        x: [f64; 3],
    ) -> Option<([f32; 3], bool)> {
        let ring = distinct_ring(ring, vertex);
        let mut sorted = ring.clone();
        sorted.sort_unstable();
        if ring.len() < 3 || sorted.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        let (p, n) = self.ring_planes(&ring)?;
        Some((self.fan_apex(cell, &p, &n, x, true)?, true))
    }

    /// `x` clamped into `cell`, a little inside its faces, as the apex of the fan to
    /// the ring `p` (crossings, unit normals `n`): `None` when a fan triangle is
    /// degenerate or faces against its crossings' normals, or with `by_area`, against
    /// the loop's vector area (the sum of every triangulation's normals).
    fn fan_apex(
        &self,
        cell: [i32; 3],
        p: &[[f64; 3]],
        n: &[[f64; 3]],
        x: [f64; 3],
        by_area: bool,
    ) -> Option<[f32; 3]> {
        let ring = p;
        let mut area = [0.0f64; 3];
        for j in 0..p.len() {
            let t = cross(sub(p[j], p[0]), sub(p[(j + 1) % p.len()], p[0]));
            area = [0, 1, 2].map(|a| area[a] + t[a]);
        }
        // Into the cell, a little inside its faces.
        let v = self.field.voxel;
        let lo = super::lattice_point(self.field, cell);
        let m = self.params.margin * v;
        let x = [0, 1, 2].map(|a| x[a].clamp(lo[a] + m, lo[a] + v - m));
        let xf = x.map(|c| c as f32);
        // Each fan triangle must face the way its crossings' normals do.
        for j in 0..ring.len() {
            let k = (j + 1) % ring.len();
            let xd = xf.map(f64::from);
            let t = cross(sub(p[j], xd), sub(p[k], xd));
            let l = dot(t, t).sqrt();
            if l.is_nan() || l <= 1e-12 * v * v {
                return None;
            }
            let want = if by_area {
                area
            } else {
                [0, 1, 2].map(|a| n[j][a] + n[k][a])
            };
            if dot(t, want) <= 0.0 {
                return None;
            }
        }
        Some(xf)
    }

    /// The Marching Cubes vertices (indices) of the crossings of `cell`, when its
    /// corners are defined and the crossings are vertices of the mesh.
    fn crossings_of(&self, cell: [i32; 3], out: &mut Vec<u32>) {
        let field = self.field;
        let vals = corner_values(field, cell);
        let Some(case) = cube_case(&vals) else {
            return;
        };
        let crossed = EDGE_TABLE[case];
        for e in 0..12 {
            if crossed >> e & 1 == 1 {
                if let Ok(i) = self.keys.binary_search(&crossing(field, cell, e, &vals).0) {
                    out.push(i as u32);
                }
            }
        }
    }

    /// The least-squares intersection of the tangent planes of every crossing of the
    /// 3 by 3 by 3 cells around `cell`, and the number of singular values kept.
    fn block_point(&self, cell: [i32; 3]) -> Option<([f64; 3], usize)> {
        let mut ids = Vec::with_capacity(64);
        for d in 0..27 {
            let o = [d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1];
            if let Some(c) = offset(cell, o) {
                self.crossings_of(c, &mut ids);
            }
        }
        ids.sort_unstable();
        ids.dedup();
        let (mut p, mut n) = (Vec::with_capacity(ids.len()), Vec::with_capacity(ids.len()));
        for i in ids {
            if let Some(u) = unit(self.normals[i as usize].map(f64::from)) {
                p.push(self.positions[i as usize].map(f64::from));
                n.push(u);
            }
        }
        // Iteratively reweighted: planes far from the point (crossings whose normal
        // belongs to another face of the corner) lose their weight.
        let t = self.params.singular_threshold;
        let mut w = vec![1.0; p.len()];
        let mut x = weighted_tangent_plane_point(&p, &n, &w, t)?;
        let s = BLOCK_RESIDUAL * self.field.voxel;
        for _ in 0..BLOCK_REFITS {
            for j in 0..p.len() {
                let r = dot(n[j], sub(x.0, p[j])) / s;
                w[j] = (-r * r).exp();
            }
            x = weighted_tangent_plane_point(&p, &n, &w, t)?;
        }
        Some(x)
    }

    /// Whether the fan from `x` over the one patch of `cell` is sound.
    fn corner_fits(&self, cell: [i32; 3], x: [f64; 3]) -> bool {
        let field = self.field;
        let vals = corner_values(field, cell);
        let Some(case) = cube_case(&vals) else {
            return false;
        };
        let crossed = EDGE_TABLE[case];
        let patches = &case_patches()[case];
        if crossed == 0 || patches.len() != 1 {
            return false;
        }
        let mut vertex = [0u32; 12];
        for (e, v) in vertex.iter_mut().enumerate() {
            if crossed >> e & 1 == 1 {
                *v = self.index(crossing(field, cell, e, &vals).0);
            }
        }
        self.may_hold(cell)
            && !vertex.contains(&NO_VERTEX)
            && self
                .corner_fan(cell, &patches[0].ring, &vertex, x)
                .is_some()
    }

    /// True when `cell` may hold a feature vertex ([`extended_marching_cubes_part`]'s
    /// `only`).
    fn may_hold(&self, cell: [i32; 3]) -> bool {
        self.only.is_none_or(|f| f(cell))
    }

    /// The cell of the lattice holding `x`.
    fn cell_of(&self, x: [f64; 3]) -> Option<[i32; 3]> {
        let f = self.field;
        let c = [0, 1, 2].map(|a| ((x[a] - f.origin[a]) / f.voxel).floor());
        c.iter()
            .all(|v| v.abs() < f64::from(i32::MAX))
            .then(|| c.map(|v| v as i32))
    }

    /// Corners whose point lies outside the cells that see them (see the module docs):
    /// from every corner feature of the first pass (`parts`), the tangent planes of
    /// the block of cells around it; where they meet in a corner (three singular
    /// values) inside a cell of `cells` (sorted) within [`CORNER_FROM`] of the
    /// proposing cell, and that cell's own block agrees, the cell taking the point
    /// ([`Self::corner_taker`]) and the point. A cell two points choose takes the one
    /// of the least cell holding a point: each choice reads only the cells next to its
    /// point's cell, so the pass is local.
    fn block_corners(&self, cells: &[[i32; 3]], parts: &[RunOut]) -> HashMap<[i32; 3], [f64; 3]> {
        let near = |c: [i32; 3], c0: [i32; 3]| (0..3).all(|a| (c[a] - c0[a]).abs() <= CORNER_FROM);
        let mut candidates: Vec<[i32; 3]> = parts
            .iter()
            .flat_map(|p| p.corner_cells.iter().copied())
            .filter_map(|c0| match self.block_point(c0) {
                Some((x, 3)) => self.cell_of(x).filter(|&c| near(c, c0)),
                _ => None,
            })
            .filter(|c| cells.binary_search(c).is_ok())
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        let found = parallel::map_slice(&candidates, |&c| match self.block_point(c) {
            Some((x, 3)) if self.cell_of(x) == Some(c) => {
                self.corner_taker(cells, c, x).map(|n| (n, x))
            }
            _ => None,
        });
        // In candidate order: the least cell holding a point wins a cell chosen twice.
        let mut out = HashMap::new();
        for (n, x) in found.into_iter().flatten() {
            out.entry(n).or_insert(x);
        }
        out
    }

    /// The cell that takes the corner point `x` found in cell `c`: the first of `c` and
    /// its neighbours within `CORNER_REACH` of `x` that is in `cells` (sorted) and whose
    /// fan from `x` is sound.
    fn corner_taker(&self, cells: &[[i32; 3]], c: [i32; 3], x: [f64; 3]) -> Option<[i32; 3]> {
        let v = self.field.voxel;
        let mut tries = vec![c];
        for d in 0..27 {
            let o = [d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1];
            if o == [0, 0, 0] {
                continue;
            }
            if let Some(n) = offset(c, o) {
                let lo = super::lattice_point(self.field, n);
                let r = CORNER_REACH * v;
                if (0..3).all(|a| x[a] >= lo[a] - r && x[a] <= lo[a] + v + r) {
                    tries.push(n);
                }
            }
        }
        tries
            .into_iter()
            .find(|&n| cells.binary_search(&n).is_ok() && self.corner_fits(n, x))
    }
}

/// The Marching Cubes vertices around a patch's loop, with consecutive repeats (two
/// crossings that collapsed onto one lattice point) merged.
fn distinct_ring(ring: &[u8], vertex: &[u32; 12]) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::with_capacity(ring.len());
    for &e in ring {
        let v = vertex[e as usize];
        if out.last() != Some(&v) {
            out.push(v);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests;
