//! Tiled reconstruction (docs/design.md section 9): the bricks of the sparse grid are grouped
//! into cubic tiles of `tile_bricks`^3 bricks; each tile is reconstructed from the
//! samples inside its own region grown by a halo, and emits the triangles of the cells
//! it owns; the tiles' meshes are welded by global lattice edge id.
//!
//! Why the seams weld exactly: the value at a lattice corner depends only on the
//! samples within the halo of the corner (the kernel cutoff `3 h` around every point
//! where the operator forms a neighbourhood: the corner, every iterate of the surfel
//! projection, which [`crate::mls::SurfelParams::max_travel`] keeps within a fixed distance of the
//! corner, or the IMLS foot point, at most `3 h` away), and the kernel sums run over the
//! candidates in global sample order ([`crate::mls::candidates`] sorts them), so a tile
//! that holds every sample of that halo computes the same bits as any other tile or as
//! the in-core path ([`super::reconstruct()`]). The active cells are the same too: a
//! cell is active when a sample lies within `dilate` cells, which the halo covers.
//!
//! The tile size is chosen from a memory budget: per-brick sample counts give, for each
//! candidate tile size, the number of samples (with halo) and of cells of the largest
//! tile, and the largest tile size whose estimate fits is taken.
//!
//! Adaptive support runs here: the samples' radii come with them (computed in core
//! by [`prepare`], or block by block in the out-of-core plan), the halo covers the
//! widest kernel and the widest sample's band ([`super::scale::tile_halo`]), and each
//! tile makes the in-core band of active cells ([`TilePlan::wide`]).
//!
//! Extended Marching Cubes runs too: its feature vertices (one per cell, keyed by the
//! cell) and edge flips depend on the cells within [`crate::extract::emc::PART_HALO`]
//! of a cell only, so each tile runs it over its own cells and that many cells around
//! them (the halo grown to match, [`super::scale::Scale`]), keeps its own cells'
//! triangles, and the tiles weld by vertex id into the in-core mesh.

use std::collections::HashMap;
use std::time::Instant;

use super::field::FieldSetup;
use super::reconstruct::prepare;
use super::report::ColorReport;
use super::scale::{band_grid, Scale, WideBand};
use super::{ReconstructError, ReconstructParams};
use crate::extract::{is_feature_key, Extractor, ExtractorParams, OwnedCells, VertexKey};
use crate::mesh::TriMesh;
use crate::mesh::{
    split_non_manifold, trim_by_percentile, trim_by_quality_kept, ManifoldSplit, PercentileTrim,
};
use crate::mls::vertex_colors::{color_at, SampleColors, NO_COLOR};
use crate::mls::vertex_normals::fill_missing_normals;
use crate::mls::MlsSamples;
use crate::parallel;
use crate::progress::Progress;
use crate::scan::ScanSet;
use crate::spatial::brick_grid::{corners_of_cells, BRICK};
use crate::spatial::BrickGrid;
use crate::spatial::LatticeBuildHasher;

/// Why the tiled path refuses `min_component`: its pieces cross tiles, so the merge
/// would have to find them over the whole welded mesh (a union-find over the output
/// vertices and one more face pass, summing each piece's area in f64 in the output's
/// triangle order, which is the in-core order since the merges write it), which it
/// does not do yet. (The percentile `trim` runs in the merge, exactly.)
pub const MIN_COMPONENT_REFUSED: &[crate::options::Piece] = {
    use crate::options::{Piece::*, Setting};
    &[
        Param(Setting::given("min_component")),
        Text(" is not available in the tiled path: its pieces cross tiles and the merge does not gather them over the whole mesh; reconstruct in core (without "),
        Param(Setting::given("memory_limit")),
        Text(") to use it"),
    ]
};

/// Why the tiled path refuses `target_faces`: the simplification orders its edge
/// collapses over the whole mesh and collapses across tile seams, so it needs the whole
/// mesh in memory (meshoptimizer), which the memory limit is there to avoid.
pub const TARGET_FACES_REFUSED: &[crate::options::Piece] = {
    use crate::options::{Piece::*, Setting};
    &[
        Param(Setting::given("target_faces")),
        Text(" is not available in the tiled path: the simplification orders its collapses over the whole mesh and collapses across tile seams, so it needs the whole mesh in memory; reconstruct in core (without "),
        Param(Setting::given("memory_limit")),
        Text(") to use it"),
    ]
};

/// The clean-up the tiled path refuses ([`MIN_COMPONENT_REFUSED`],
/// [`TARGET_FACES_REFUSED`]), if any: the name of the option and why.
pub fn refused_cleanup(
    c: &crate::mesh::CleanupParams,
) -> Option<(&'static str, &'static [crate::options::Piece])> {
    if c.min_component.is_some() {
        Some(("min_component", MIN_COMPONENT_REFUSED))
    } else if c.target_faces.is_some() {
        Some(("target_faces", TARGET_FACES_REFUSED))
    } else {
        None
    }
}

/// Parameters of the tiled path.
#[derive(Debug, Clone)]
pub struct TileParams {
    /// Memory budget of one tile's reconstruction, bytes; in the out-of-core path it
    /// must also hold each range map's weights pass (a range map that does not fit is
    /// an error, [`super::OutOfCoreError::RangeMapTooLarge`]). Default 2 GB.
    pub memory_limit: u64,
    /// Tile edge in bricks; `None` (the default) chooses it from `memory_limit`.
    pub tile_bricks: Option<i32>,
}

impl Default for TileParams {
    fn default() -> Self {
        TileParams {
            memory_limit: 2_000_000_000,
            tile_bricks: None,
        }
    }
}

/// Estimated bytes per sample held by a tile: positions, normals, weights and radii
/// (32 bytes), the k-d tree (about 24) and the selection buffers. Checked against the
/// measured peak resident memory in `bench/results/tiles-2026-12-13.md`.
pub const BYTES_PER_SAMPLE: u64 = 80;
/// Estimated bytes per active cell: the cell list, about two corners each in a thin
/// band (key, value, hash map slot with its slack), the Marching Cubes buffers (about
/// one vertex per cell: key, position, normal, quality) and the triangles.
pub const BYTES_PER_CELL: u64 = 250;

/// One tile of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileSpec {
    /// Tile coordinate: the tile owns bricks `key * tile_bricks .. (key + 1) * tile_bricks`.
    pub key: [i32; 3],
    /// Estimated samples within the tile's region grown by the halo.
    pub samples: u64,
    /// Estimated samples inside the tile's own region.
    pub own_samples: u64,
}

/// How the work is split: the lattice, the operator set-up, the tiles.
#[derive(Debug, Clone)]
pub struct TilePlan {
    /// The field and lattice set-up shared by every tile.
    pub setup: FieldSetup,
    /// Cell dilation around the samples (cells).
    pub dilate: i32,
    /// With radii wider than h (adaptive support), each sample's own dilation: the
    /// in-core band ([`super::scale::Scale::grid`]).
    pub wide: Option<WideBand>,
    /// Tile edge in bricks.
    pub tile_bricks: i32,
    /// Halo around a tile's region, world units.
    pub halo: f64,
    /// Tiles, sorted by key.
    pub tiles: Vec<TileSpec>,
    /// Estimated bytes of the largest tile.
    pub estimated_bytes: u64,
    /// Triangles with a vertex of quality below this are dropped at the merge.
    pub min_quality: Option<f32>,
    /// The percentile trim at the merge (`trim`, percent): the same rule at the
    /// threshold of the welded mesh's own support ([`crate::mesh::trim_by_percentile`]).
    pub trim: Option<f64>,
    /// The surface extraction; Extended Marching Cubes runs over a tile's cells and
    /// [`Extractor::halo_cells`] cells around them.
    pub extractor: Extractor,
    /// The extractors' parameters.
    pub extractors: ExtractorParams,
}

impl TilePlan {
    /// Edge of a tile, world units.
    pub fn tile_size(&self) -> f64 {
        f64::from(self.tile_bricks * BRICK) * self.setup.voxel
    }

    /// The world box `(min, max)` of the cells tile `key` owns.
    pub fn region(&self, key: [i32; 3]) -> ([f64; 3], [f64; 3]) {
        let s = self.tile_size();
        let lo = [0, 1, 2].map(|a| self.setup.origin[a] + s * f64::from(key[a]));
        (lo, lo.map(|v| v + s))
    }

    /// Calls `f` with every tile (key, not necessarily in the plan) whose region grown
    /// by `margin` holds `p`.
    pub fn tiles_near(&self, p: [f32; 3], margin: f64, mut f: impl FnMut([i32; 3])) {
        let s = self.tile_size();
        let range = |a: usize| {
            let x = (f64::from(p[a]) - self.setup.origin[a]) / s;
            let m = margin / s;
            ((x - m).floor() as i32, (x + m).floor() as i32)
        };
        let (r0, r1, r2) = (range(0), range(1), range(2));
        for k in r2.0..=r2.1 {
            for j in r1.0..=r1.1 {
                for i in r0.0..=r0.1 {
                    f([i, j, k]);
                }
            }
        }
    }

    /// Calls `f` with every tile (key, not necessarily in the plan) whose region grown
    /// by the halo holds `p`: the tiles that need the sample at `p`.
    pub fn tiles_holding(&self, p: [f32; 3], mut f: impl FnMut([i32; 3])) {
        self.tiles_near(p, self.halo, |k| {
            if self.in_halo(k, p) {
                f(k);
            }
        });
    }

    /// True when `p` lies in tile `key`'s region grown by the halo.
    pub fn in_halo(&self, key: [i32; 3], p: [f32; 3]) -> bool {
        let (lo, hi) = self.region(key);
        (0..3).all(|a| {
            let x = f64::from(p[a]);
            x >= lo[a] - self.halo && x <= hi[a] + self.halo
        })
    }
}

/// Samples per brick of a lattice, gathered batch by batch.
#[derive(Debug, Clone)]
pub struct BrickCounts {
    probe: BrickGrid,
    counts: HashMap<[i32; 3], u64, LatticeBuildHasher>,
}

impl BrickCounts {
    /// No sample yet, on the lattice `origin + voxel * ijk`.
    pub fn new(origin: [f64; 3], voxel: f64) -> Self {
        BrickCounts {
            probe: BrickGrid::new(origin, voxel),
            counts: HashMap::default(),
        }
    }

    /// Counts `points` (`#P by 3`).
    pub fn add(&mut self, points: &[[f32; 3]]) {
        for p in points {
            let c = self.probe.cell_of(p.map(f64::from));
            *self
                .counts
                .entry(c.map(|v| v.div_euclid(BRICK)))
                .or_insert(0) += 1;
        }
    }

    /// (brick, samples) pairs, sorted by brick.
    pub fn sorted(&self) -> Vec<([i32; 3], u64)> {
        let mut b: Vec<([i32; 3], u64)> = self.counts.iter().map(|(k, v)| (*k, *v)).collect();
        b.sort_unstable();
        b
    }
}

/// Chooses the tiles for samples counted per brick (`bricks`, from [`BrickCounts`]),
/// with the scales of the reconstruction (`scale`: spacing, dilation, halo), its
/// field set-up and its parameters `reconstruct` (the merge's quality trims, the
/// extractor): the largest tile edge whose largest tile fits `params.memory_limit`
/// (or `params.tile_bricks` when set).
pub fn plan_tiles(
    bricks: &[([i32; 3], u64)],
    scale: &Scale,
    setup: FieldSetup,
    params: &TileParams,
    reconstruct: &ReconstructParams,
) -> Result<TilePlan, ReconstructError> {
    let (spacing, dilate, halo) = (scale.spacing, scale.dilate, scale.halo);
    let (min_quality, trim) = (reconstruct.min_quality, reconstruct.cleanup.trim);
    let extra = super::scale::halo_cells(
        reconstruct.operator,
        reconstruct.extractor,
        &reconstruct.operators.features,
    );
    let brick = f64::from(BRICK) * setup.voxel;
    // Cells per sample: what the in-core guard assumes (area / voxel^2 x band width).
    // Cells per sample, as the in-core guard assumes (area / voxel^2 x band width, each
    // sample covering about spacing^2).
    let cells_per_sample = (spacing / setup.voxel).max(1.0).powi(2) * f64::from(2 * dilate + 1);
    let candidates: Vec<i32> = match params.tile_bricks {
        Some(t) => vec![t.max(1)],
        None => vec![64, 48, 32, 24, 16, 12, 8, 6, 4, 3, 2, 1],
    };
    let mut smallest = u64::MAX;
    for t in candidates {
        let plan_for = |t: i32| {
            let mut plan = TilePlan {
                setup: setup.clone(),
                dilate,
                wide: scale.wide_band(),
                tile_bricks: t,
                halo,
                tiles: Vec::new(),
                estimated_bytes: 0,
                min_quality,
                trim,
                extractor: reconstruct.extractor,
                extractors: reconstruct.extractors,
            };
            // The extractor's halo cells, about a surface's worth more per face.
            let side = f64::from(t * BRICK);
            let grown = ((side + f64::from(2 * extra)) / side).powi(2);
            let mut tiles: HashMap<[i32; 3], TileSpec, LatticeBuildHasher> = HashMap::default();
            let hb = (halo / brick).ceil() as i32;
            for &(b, n) in bricks {
                // Owned: the tiles of this brick and of the bricks next to it (the
                // dilation reaches at most one brick).
                let own = b.map(|v| v.div_euclid(t));
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let k = [b[0] + dx, b[1] + dy, b[2] + dz].map(|v| v.div_euclid(t));
                            tiles.entry(k).or_insert(TileSpec {
                                key: k,
                                samples: 0,
                                own_samples: 0,
                            });
                        }
                    }
                }
                tiles.get_mut(&own).expect("inserted").own_samples += n;
                let lo = b.map(|v| (v - hb).div_euclid(t));
                let hi = b.map(|v| (v + hb).div_euclid(t));
                for k in lo[2]..=hi[2] {
                    for j in lo[1]..=hi[1] {
                        for i in lo[0]..=hi[0] {
                            if let Some(s) = tiles.get_mut(&[i, j, k]) {
                                s.samples += n;
                            }
                        }
                    }
                }
            }
            let mut tiles: Vec<TileSpec> = tiles.into_values().collect();
            tiles.sort_unstable_by_key(|s| s.key);
            plan.estimated_bytes = tiles
                .iter()
                .map(|s| {
                    s.samples * BYTES_PER_SAMPLE
                        + (s.own_samples as f64 * cells_per_sample * grown) as u64 * BYTES_PER_CELL
                })
                .max()
                .unwrap_or(0);
            plan.tiles = tiles;
            plan
        };
        let plan = plan_for(t);
        if plan.estimated_bytes <= params.memory_limit || params.tile_bricks.is_some() {
            return Ok(plan);
        }
        smallest = smallest.min(plan.estimated_bytes);
    }
    Err(ReconstructError::MemoryLimit {
        limit: params.memory_limit,
        needed: smallest,
    })
}

/// One tile's part of the mesh: the triangles of the cells it owns, on vertices named
/// by their global lattice edge id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TileMesh {
    /// `#V` global vertex ids, sorted.
    pub keys: Vec<VertexKey>,
    /// The mesh; `faces` index `keys` / `vertices` (its `colors` empty: they are in
    /// [`Self::colors`]).
    pub mesh: TriMesh,
    /// `#V` vertex colours blended from the samples' ([`color_at`]; `None` where no
    /// coloured sample reaches), or empty when the reconstruction has no colour.
    pub colors: Vec<Option<[u8; 3]>>,
    /// `#V` feature marks (the vertex's nearest lattice point marked by the feature
    /// marking, [`crate::mls::FeatureReport::marked`]: the in-core PLY's `feature`
    /// property), or empty without the marking.
    pub marked: Vec<bool>,
    /// `#F by 3`: the cell of each triangle (lattice index), ascending, each cell the
    /// tile's own: the merges interleave the tiles' triangles by cell into the in-core
    /// order ([`merge_tiles`]).
    pub face_cells: Vec<[i32; 3]>,
    /// Corners evaluated and corners where the field is undefined.
    pub corners: usize,
    /// Corners without a value.
    pub undefined_corners: usize,
    /// Active cells owned.
    pub cells: usize,
}

/// The active cells a tile runs the extractor over, their corners, and the box of
/// its own cells (`[lo, hi)` by lattice index) when the cells reach beyond them.
type TileCells = (Vec<[i32; 3]>, Vec<[i32; 3]>, Option<([i32; 3], [i32; 3])>);

/// The active cells tile `key` of `plan` runs the extractor over, from the grid of
/// its samples (`grid`, which it trims): its own (the bricks it owns) and, with
/// Extended Marching Cubes or the feature marking, those within
/// [`super::scale::halo_cells`] of them.
fn tile_cells(plan: &TilePlan, key: [i32; 3], mut grid: BrickGrid) -> TileCells {
    let t = plan.tile_bricks;
    let extra = super::scale::halo_cells(
        plan.setup.operator,
        plan.extractor,
        &plan.setup.operators.features,
    );
    if extra == 0 {
        grid.retain_bricks(|b| b.map(|v| v.div_euclid(t)) == key);
        return (grid.cells(), grid.corners(), None);
    }
    let lo = key.map(|k| k * t * BRICK);
    let hi = lo.map(|v| v + t * BRICK);
    let within =
        |c: &[i32; 3], lo: [i32; 3], hi: [i32; 3]| (0..3).all(|a| c[a] >= lo[a] && c[a] < hi[a]);
    let (glo, ghi) = (lo.map(|v| v - extra), hi.map(|v| v + extra));
    grid.retain_bricks(|b| (0..3).all(|a| (b[a] + 1) * BRICK > glo[a] && b[a] * BRICK < ghi[a]));
    let cells: Vec<[i32; 3]> = grid
        .cells()
        .into_iter()
        .filter(|c| within(c, glo, ghi))
        .collect();
    let corners = corners_of_cells(&cells);
    (cells, corners, Some((lo, hi)))
}

/// Reconstructs tile `key` of `plan` from `samples`, which must hold every sample in
/// the tile's region grown by the halo, in global sample order; with `colors` (one per
/// sample) the vertices' colours too. The halo that holds every sample a vertex's
/// normal needs holds those its colour needs (the same kernel), so a vertex's colour
/// is the in-core one, bit for bit, in whichever tile computes it.
pub fn reconstruct_tile(
    plan: &TilePlan,
    key: [i32; 3],
    samples: &MlsSamples,
    colors: Option<&SampleColors>,
    progress: &dyn Progress,
) -> TileMesh {
    if samples.is_empty() {
        return TileMesh::default();
    }
    let setup = &plan.setup;
    let grid = band_grid(samples, setup.origin, setup.voxel, plan.dilate, plan.wide);
    let (cells, corners, own) = tile_cells(plan, key, grid);
    let owned =
        own.map(|(lo, hi)| move |c: [i32; 3]| (0..3).all(|a| c[a] >= lo[a] && c[a] < hi[a]));
    let ex = setup.extract_part(
        samples,
        &cells,
        &corners,
        plan.extractor,
        &plan.extractors,
        owned.as_ref().map(|f| f as &OwnedCells<'_>),
        progress,
    );
    let owned_cells = match &owned {
        Some(f) => cells.iter().filter(|&&c| f(c)).count(),
        None => cells.len(),
    };
    let colors = match colors {
        Some(c) => {
            assert_eq!(c.colors.len(), samples.len(), "one colour entry per sample");
            parallel::map_slice(&ex.mesh.vertices, |v| color_at(samples, c, *v))
        }
        None => Vec::new(),
    };
    let marked = ex
        .feature_marks
        .as_ref()
        .map(|f| f.marked(setup.voxel, &ex.mesh.vertices))
        .unwrap_or_default();
    TileMesh {
        keys: ex.keys,
        mesh: ex.mesh,
        marked,
        face_cells: ex.face_cells,
        colors,
        corners: corners.len(),
        undefined_corners: ex.undefined,
        cells: owned_cells,
    }
}

/// What welding the tiles found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MergeReport {
    /// Vertices of the welded mesh.
    pub vertices: usize,
    /// Vertices found in more than one tile (on seams).
    pub seam_vertices: usize,
    /// Seam vertices whose position, normal or quality differed between tiles (0 when
    /// the tiles are consistent; the first tile's copy is kept).
    pub mismatched: usize,
    /// Welded vertices that are Extended Marching Cubes' feature vertices (by their
    /// ids, [`is_feature_key`]; before the trim); 0 with Marching Cubes.
    pub features: usize,
    /// Of those, the ones found in more than one tile (a flip across a seam).
    pub seam_features: usize,
    /// Vertices of the final mesh (after the quality trim, which drops the vertices no
    /// kept triangle uses, and the manifold split, which adds copies).
    pub mesh_vertices: usize,
    /// Triangles of the final mesh.
    pub mesh_faces: usize,
    /// The non-manifold vertices split, last of all ([`split_non_manifold`]).
    pub split: ManifoldSplit,
    /// The percentile trim, when the merge ran one.
    pub trim: Option<PercentileTrim>,
    /// Vertices of the final mesh that no coloured sample reaches (grey,
    /// [`NO_COLOR`]); 0 without colour.
    pub uncoloured: usize,
}

/// Welds tile meshes by global vertex id into one mesh, vertices in id order (as
/// [`crate::extract::marching_cubes()`] numbers them), faces in cell order (each
/// tile's faces, in their order, interleaved by [`TileMesh::face_cells`]; the order of
/// the in-core extraction, whose triangles follow the sorted cells, when each cell is
/// one tile's: ties go to the earlier tile). Then fills
/// missing normals, drops triangles below `min_quality` or below the `trim` percentile
/// of the welded mesh's support ([`trim_by_percentile`]; the two are exclusive) and
/// splits the non-manifold vertices, as the in-core path does. When the tiles have
/// colours the mesh has them too (grey where none reached, counted in
/// [`MergeReport::uncoloured`]).
pub fn merge_tiles(
    tiles: &[TileMesh],
    min_quality: Option<f32>,
    trim: Option<f64>,
) -> (TriMesh, MergeReport) {
    let colored = tiles.iter().any(|m| !m.colors.is_empty());
    let color = |m: &TileMesh, v: u32| m.colors.get(v as usize).copied().flatten();
    let mut colors: Vec<Option<[u8; 3]>> = Vec::new();
    let mut all: Vec<(VertexKey, u32, u32)> = Vec::new();
    for (t, m) in tiles.iter().enumerate() {
        all.extend(
            m.keys
                .iter()
                .enumerate()
                .map(|(i, &k)| (k, t as u32, i as u32)),
        );
    }
    all.sort_unstable();
    let mut report = MergeReport::default();
    let mut mesh = TriMesh::default();
    let mut local: Vec<Vec<u32>> = tiles.iter().map(|m| vec![0; m.keys.len()]).collect();
    let mut i = 0;
    while i < all.len() {
        let (k, t0, v0) = all[i];
        let first = &tiles[t0 as usize].mesh;
        let id = mesh.vertices.len() as u32;
        let bits = |t: &TileMesh, v: u32| {
            let (m, i) = (&t.mesh, v as usize);
            (
                m.vertices[i].map(f32::to_bits),
                m.normals[i].map(f32::to_bits),
                m.quality[i].to_bits(),
                color(t, v),
                t.marked.get(i).copied(),
            )
        };
        mesh.vertices.push(first.vertices[v0 as usize]);
        mesh.normals.push(first.normals[v0 as usize]);
        mesh.quality.push(first.quality[v0 as usize]);
        if colored {
            colors.push(color(&tiles[t0 as usize], v0));
        }
        let mut j = i;
        while j < all.len() && all[j].0 == k {
            let (_, t, v) = all[j];
            local[t as usize][v as usize] = id;
            if j > i && bits(&tiles[t as usize], v) != bits(&tiles[t0 as usize], v0) {
                report.mismatched += 1;
            }
            j += 1;
        }
        if j - i > 1 {
            report.seam_vertices += 1;
        }
        if is_feature_key(k) {
            report.features += 1;
            report.seam_features += usize::from(j - i > 1);
        }
        i = j;
    }
    mesh.faces = faces_in_cell_order(tiles)
        .into_iter()
        .map(|(t, f)| {
            let map = &local[t as usize];
            tiles[t as usize].mesh.faces[f as usize].map(|v| map[v as usize])
        })
        .collect();
    report.vertices = mesh.vertices.len();
    fill_missing_normals(&mut mesh);
    // Which vertices no coloured sample reaches, followed through the trim and the
    // split as the colours are.
    let mut grey: Vec<bool> = colors.iter().map(Option::is_none).collect();
    mesh.colors = colors.into_iter().map(|c| c.unwrap_or(NO_COLOR)).collect();
    let kept = match (min_quality, trim) {
        (Some(q), _) => Some(trim_by_quality_kept(&mut mesh, q)),
        (None, Some(p)) => {
            let (r, kept) = trim_by_percentile(&mut mesh, p);
            report.trim = Some(r);
            Some(kept)
        }
        (None, None) => None,
    };
    if let Some(kept) = kept {
        if colored {
            grey = grey
                .into_iter()
                .zip(kept)
                .filter(|k| k.1)
                .map(|k| k.0)
                .collect();
        }
    }
    let before = colored.then(|| mesh.faces.clone());
    report.split = split_non_manifold(&mut mesh);
    if let Some(before) = before {
        // A corner the split moved is on a copy of the vertex it had.
        grey.resize(mesh.vertices.len(), false);
        for (f0, f1) in before.iter().zip(&mesh.faces) {
            for k in 0..3 {
                if f0[k] != f1[k] {
                    grey[f1[k] as usize] = grey[f0[k] as usize];
                }
            }
        }
        report.uncoloured = grey.iter().filter(|&&g| g).count();
    }
    report.mesh_vertices = mesh.vertices.len();
    report.mesh_faces = mesh.faces.len();
    (mesh, report)
}

/// The faces of `tiles` as (tile, face) in cell order: sorted by
/// [`TileMesh::face_cells`], ties in tile order and then in each tile's order (a stable
/// sort, which on the tiles' own, sorted, cells is a k-way merge).
///
/// # Panics
/// When a tile's `face_cells` is not one per face.
fn faces_in_cell_order(tiles: &[TileMesh]) -> Vec<(u32, u32)> {
    let mut order: Vec<([i32; 3], u32, u32)> = Vec::new();
    for (t, m) in tiles.iter().enumerate() {
        assert_eq!(
            m.face_cells.len(),
            m.mesh.faces.len(),
            "one cell per face of tile {t}"
        );
        order.extend(
            m.face_cells
                .iter()
                .enumerate()
                .map(|(f, &c)| (c, t as u32, f as u32)),
        );
    }
    parallel::sort_unstable(&mut order);
    order.into_iter().map(|(_, t, f)| (t, f)).collect()
}

/// What a tiled reconstruction did.
#[derive(Debug, Clone, Default)]
pub struct TiledReport {
    /// Tiles in the plan.
    pub tiles: usize,
    /// Tiles that produced at least one triangle.
    pub tiles_with_faces: usize,
    /// Tile edge in bricks.
    pub tile_bricks: i32,
    /// Halo, world units.
    pub halo: f64,
    /// Estimated bytes of the largest tile.
    pub estimated_bytes: u64,
    /// Most samples a tile held (with halo).
    pub max_tile_samples: usize,
    /// Corners evaluated over all tiles.
    pub corners: usize,
    /// Corners without a value.
    pub undefined_corners: usize,
    /// Active cells.
    pub cells: usize,
    /// The weld.
    pub merge: MergeReport,
    /// Median sample spacing, voxel and h (world units), samples used.
    pub spacing: f64,
    /// Voxel.
    pub voxel: f64,
    /// Support radius.
    pub h: f64,
    /// Samples used.
    pub samples: usize,
    /// Wall time of each stage, seconds.
    pub stages: Vec<(String, f64)>,
    /// The vertex colours' source and figures, when the mesh has colours (those of
    /// the in-core path).
    pub color: Option<ColorReport>,
}

/// Reconstructs `set` tile by tile, with the samples in memory (the tiles bound the
/// memory of the grid, the field and the mesh buffers, not of the samples). The result
/// is the mesh of [`super::reconstruct()`] with the same parameters: the same vertices
/// and faces, in the same order.
pub fn reconstruct_tiled(
    set: &ScanSet,
    params: &ReconstructParams,
    tiles: &TileParams,
    progress: &dyn Progress,
) -> Result<(TriMesh, TiledReport), ReconstructError> {
    if let Some((_, why)) = refused_cleanup(&params.cleanup) {
        return Err(ReconstructError::Unsupported(why));
    }
    let prep = prepare(set, params, progress)?;
    let mut stages = prep.stages.clone();
    let t = Instant::now();
    let mut counts = BrickCounts::new(prep.setup.origin, prep.setup.voxel);
    counts.add(&prep.samples.points);
    let plan = plan_tiles(
        &counts.sorted(),
        &prep.scale,
        prep.setup.clone(),
        tiles,
        params,
    )?;
    // The samples of each tile's halo region, in global order.
    let mut members: HashMap<[i32; 3], Vec<u32>, LatticeBuildHasher> = HashMap::default();
    for s in &plan.tiles {
        members.insert(s.key, Vec::new());
    }
    for (i, p) in prep.samples.points.iter().enumerate() {
        plan.tiles_holding(*p, |k| {
            if let Some(m) = members.get_mut(&k) {
                m.push(i as u32);
            }
        });
    }
    stages.push(("plan".to_string(), t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let mut report = TiledReport {
        tiles: plan.tiles.len(),
        tile_bricks: plan.tile_bricks,
        halo: plan.halo,
        estimated_bytes: plan.estimated_bytes,
        spacing: prep.scale.spacing,
        voxel: plan.setup.voxel,
        h: prep.scale.h,
        samples: prep.samples.len(),
        ..Default::default()
    };
    let mut parts = Vec::with_capacity(plan.tiles.len());
    let colors = prep.colors.as_ref().map(|c| &c.colors);
    for s in &plan.tiles {
        let idx = members.remove(&s.key).unwrap_or_default();
        report.max_tile_samples = report.max_tile_samples.max(idx.len());
        let sub = prep.samples.subset(&idx);
        let sub_colors = colors.map(|c| SampleColors {
            colors: idx.iter().map(|&i| c.colors[i as usize]).collect(),
        });
        let part = reconstruct_tile(&plan, s.key, &sub, sub_colors.as_ref(), progress);
        report.corners += part.corners;
        report.undefined_corners += part.undefined_corners;
        report.cells += part.cells;
        if !part.mesh.faces.is_empty() {
            report.tiles_with_faces += 1;
        }
        parts.push(part);
    }
    stages.push(("tiles".to_string(), t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let (mesh, merge) = merge_tiles(&parts, plan.min_quality, plan.trim);
    report.color = prep.colors.map(|c| ColorReport {
        source: c.source,
        range_maps: c.range_maps,
        samples: c.colors.coloured(),
        uncoloured_vertices: merge.uncoloured,
        intensity_range: c.intensity_range,
    });
    report.merge = merge;
    stages.push(("merge".to_string(), t.elapsed().as_secs_f64()));
    report.stages = stages;
    Ok((mesh, report))
}

#[cfg(test)]
mod tests;
