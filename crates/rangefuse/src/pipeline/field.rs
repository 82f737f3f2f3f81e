//! The field stage: the MLS operator's signed distance at the corners of the lattice,
//! then the surface extraction over those corners with normals and quality at the
//! vertices.
//!
//! No surface without data (docs/design.md section 6, "Support"): a corner has a value
//! only where the operator's foot point passes [`SupportParams`]' test, and a mesh
//! vertex, interpolated between such corners but never tested itself, is kept only
//! within `max_nearest` (2 h) of a sample ([`SupportParams::near_data`]): the triangles
//! of any other vertex are dropped, so that no triangle is emitted farther from the
//! data than the support allows.

use std::time::Instant;

use crate::extract::{CornerField, Extractor, ExtractorParams, OwnedCells, VertexKey};
use crate::mesh::TriMesh;
use crate::mls::feature_marks::spread_percentiles;
use crate::mls::{
    feature_marks::TwoPlanes, BlockSource, FeatureMarks, FeatureReport, FieldWork, MlsSamples,
    Operator, OperatorKind, OperatorParams, SupportParams,
};
use crate::parallel;
use crate::progress::Progress;
use crate::spatial::brick_grid::BRICK;

/// The lattice and the MLS operator: everything that decides the field's value at a
/// lattice corner besides the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSetup {
    /// World position (scan set frame) of lattice point (0, 0, 0).
    pub origin: [f64; 3],
    /// Cell edge, world units.
    pub voxel: f64,
    /// Where the surface is defined.
    pub support: SupportParams,
    /// Which operator.
    pub operator: OperatorKind,
    /// The operators' parameters (the surfel bounds `far` and `max_travel` set for the
    /// lattice).
    pub operators: OperatorParams,
}

/// The mesh of some cells, from [`FieldSetup::extract`].
pub struct Extracted {
    /// Mesh with per-vertex normals and quality from the field (zero normals where no
    /// sample reaches).
    pub mesh: TriMesh,
    /// `#V` global vertex ids.
    pub keys: Vec<VertexKey>,
    /// `#F by 3`: the cell of each triangle, ascending: the in-core triangle order is
    /// the cells' order, so the tiles' triangles merge into it by cell
    /// (docs/design.md section 7.1, the triangles' order).
    pub face_cells: Vec<[i32; 3]>,
    /// Corners where the surface is undefined.
    pub undefined: usize,
    /// Triangles dropped for a vertex farther from every sample than the support
    /// allows ([`SupportParams::near_data`]).
    pub off_data: usize,
    /// The work of the field's evaluation (not of the vertex normals).
    pub work: FieldWork,
    /// Seconds of the field and of the extraction.
    pub seconds: (f64, f64),
    /// Extended Marching Cubes: feature vertices, the last ones of `mesh` (0 with
    /// Marching Cubes).
    pub features: usize,
    /// Extended Marching Cubes: feature vertices on corners.
    pub feature_corners: usize,
    /// Extended Marching Cubes: edges flipped onto feature lines.
    pub flips: usize,
    /// What the feature marking did, with `operator auto` or `extractor auto`.
    pub feature_marks: Option<FeatureReport>,
}

impl FieldSetup {
    /// Evaluates the field at `corners` (`#K by 3` lattice points, those of `cells`)
    /// over `samples`, and extracts the zero set over `cells` with Marching Cubes, with
    /// normals and quality at the vertices.
    pub fn extract(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        progress: &dyn Progress,
    ) -> Extracted {
        self.extract_with(
            samples,
            cells,
            corners,
            Extractor::MarchingCubes,
            &ExtractorParams::default(),
            progress,
        )
    }

    /// [`Self::extract`] with the extractor chosen: Extended Marching Cubes' crossings
    /// take their normals (and the mesh its vertex normals) from the operator's field:
    /// the robust gradient for the robust operator, the MLS vector field otherwise.
    pub fn extract_with(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        extractor: Extractor,
        extractors: &ExtractorParams,
        progress: &dyn Progress,
    ) -> Extracted {
        self.extract_part(
            samples, cells, corners, extractor, extractors, None, progress,
        )
    }

    /// [`Self::extract_with`] for a part of the lattice (a tile), with `owned`: `cells`
    /// (and `corners`, theirs) are the part's own cells and those within the
    /// extractor's [`Extractor::halo_cells`] of them, `owned` says which are its own;
    /// the mesh keeps the triangles of its own cells and the vertices they use, which
    /// are those of the whole lattice there, bit for bit ([`Extractor::extract`]).
    #[allow(clippy::too_many_arguments)]
    pub fn extract_part(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        extractor: Extractor,
        extractors: &ExtractorParams,
        owned: Option<&OwnedCells<'_>>,
        progress: &dyn Progress,
    ) -> Extracted {
        let (origin, voxel) = (self.origin, self.voxel);
        let op = Operator::new(self.operator, samples, self.support, &self.operators);
        let t = Instant::now();
        progress.start("field", corners.len() as u64);
        let points: Vec<[f64; 3]> = corners
            .iter()
            .map(|k| lattice_at(origin, voxel, *k))
            .collect();
        let marking = self.marks_features(extractor);
        let features = &self.operators.features;
        let (mut values, mut work, spreads) = if marking {
            let (got, work) = self.by_brick(
                samples,
                &points,
                0.5,
                1.0,
                |src, q| {
                    let (e, spread, planes) = op.evaluate_marking(src, q, features);
                    (e.map(|e| e.distance as f32), (spread, planes))
                },
                &|n| progress.advance(n as u64),
            );
            let (values, spreads) = got.into_iter().unzip();
            (values, work, spreads)
        } else {
            let (values, work) = self.by_brick(
                samples,
                &points,
                0.5,
                1.0,
                |src, q| op.evaluate_with(src, q).map(|e| e.distance as f32),
                &|n| progress.advance(n as u64),
            );
            (values, work, Vec::new())
        };
        progress.finish();
        let (marks, mut report) = if marking {
            let (marks, mut report) = self.mark(corners, &values, &spreads);
            if self.operator == OperatorKind::Auto && !marks.is_empty() {
                // The robust operator at the marked corners (evaluated by the smooth one
                // first: the marks need every corner's spread).
                let which: Vec<usize> = (0..corners.len())
                    .filter(|&i| marks.contains(corners[i]))
                    .collect();
                let at: Vec<[f64; 3]> = which.iter().map(|&i| points[i]).collect();
                progress.start("robust field", at.len() as u64);
                let (robust, w) = self.by_brick(
                    samples,
                    &at,
                    0.5,
                    1.0,
                    |src, q| op.evaluate_robust(src, q).map(|e| e.distance as f32),
                    &|n| progress.advance(n as u64),
                );
                progress.finish();
                work = work + w;
                report.robust_corners = which.len();
                report.seam_step = seam_step(corners, &which, &values, &robust, &marks, voxel);
                for (&i, r) in which.iter().zip(robust) {
                    values[i] = r;
                }
            }
            (marks, Some(report))
        } else {
            (FeatureMarks::default(), None)
        };
        drop(spreads);
        drop(points);
        let mut field = CornerField::new(origin, voxel);
        field.values.reserve(corners.len());
        let mut undefined = 0;
        for (k, v) in corners.iter().zip(values) {
            match v {
                Some(d) if d.is_finite() => {
                    field.values.insert(*k, d);
                }
                _ => undefined += 1,
            }
        }
        let t_field = t.elapsed().as_secs_f64();

        let t = Instant::now();
        // Normals and quality from the field at the vertices: the operator's normal
        // there (the vertices lie on the surface) and the sum of kernel weights; from
        // the same sums, whether each vertex is near enough to the data to be emitted
        // (in the order the extractor asks: its crossings, then the feature vertices).
        let sharp = extractor.sharp();
        let marks = &marks;
        let near = std::sync::Mutex::new(Vec::new());
        let at = |vs: &[[f32; 3]]| {
            let points: Vec<[f64; 3]> = vs.iter().map(|v| v.map(f64::from)).collect();
            let got = self
                .by_brick(
                    samples,
                    &points,
                    1.0,
                    0.0,
                    |src, q| {
                        let marked = marks.near(origin, voxel, q);
                        op.vertex_normal_marked(src, q.map(|x| x as f32), sharp, marked)
                    },
                    &|_| {},
                )
                .0;
            let mut near = near.lock().unwrap_or_else(|e| e.into_inner());
            near.extend(got.iter().map(|g| self.support.near_data(g.2)));
            got.into_iter().map(|(n, q, _)| (n, q)).collect()
        };
        // A tile with the feature marking holds the cells within its marks' halo too
        // (their corners' spreads), which Marching Cubes, whose cells need no halo,
        // does not extract.
        let own_cells: Vec<[i32; 3]>;
        let cells = match owned {
            Some(own) if marking && extractor.halo_cells() == 0 => {
                own_cells = cells.iter().copied().filter(|&c| own(c)).collect();
                &own_cells[..]
            }
            _ => cells,
        };
        let feature_cell = |c: [i32; 3]| marks.cell(c);
        let ex = extractor.extract(&field, cells, extractors, owned, Some(&feature_cell), &at);
        drop(field);
        let near = near.into_inner().unwrap_or_else(|e| e.into_inner());
        let (mut mesh, mut keys, mut features) = (ex.mesh, ex.keys, ex.counts.features);
        let mut face_cells = ex.face_cells;
        let off_data = drop_off_data(&mut mesh, &mut keys, &mut face_cells, &mut features, &near);
        if owned.is_some() {
            // The halo's vertices that no own triangle uses.
            remove_unused(&mut mesh, &mut keys, &mut features);
        }
        if let Some(r) = report.as_mut() {
            let mine = |c: [i32; 3]| owned.is_none_or(|f| f(c));
            r.feature_cells = cells.iter().filter(|&&c| mine(c) && marks.cell(c)).count();
            r.marked_vertices = mesh
                .vertices
                .iter()
                .filter(|v| marks.near(origin, voxel, v.map(f64::from)))
                .count();
            r.origin = origin;
            r.marks = marks.clone();
        }
        Extracted {
            mesh,
            keys,
            face_cells,
            undefined,
            off_data,
            work,
            seconds: (t_field, t.elapsed().as_secs_f64()),
            features,
            feature_corners: ex.counts.corners,
            flips: ex.counts.flips,
            feature_marks: report,
        }
    }

    /// True when the field stage marks features: with `operator auto`, or with
    /// `extractor` `auto` (whose feature vertices go only to marked cells).
    pub fn marks_features(&self, extractor: Extractor) -> bool {
        self.operator == OperatorKind::Auto || extractor == Extractor::Auto
    }

    /// The cells beyond the extractor's halo a part of the lattice (a tile) must hold
    /// so that its marks are the whole lattice's
    /// ([`crate::mls::FeatureParams::halo_cells`]; 0 without the marking).
    pub fn mark_halo_cells(&self, extractor: Extractor) -> i32 {
        if self.marks_features(extractor) {
            self.operators.features.halo_cells()
        } else {
            0
        }
    }

    /// The marks of the corners (`#K` lattice points, their smooth `values` and normal
    /// `spreads`): the seeds above the threshold dilated, with the figures of the
    /// report (the spread's distribution over the corners within one cell of the
    /// surface).
    fn mark(
        &self,
        corners: &[[i32; 3]],
        values: &[Option<f32>],
        spreads: &[(f32, Option<TwoPlanes>)],
    ) -> (FeatureMarks, FeatureReport) {
        let f = self.operators.features;
        let seeds: Vec<[i32; 3]> = corners
            .iter()
            .zip(spreads)
            .filter(|(_, (s, t))| t.is_some_and(|t| f.seed(f64::from(*s), &t)))
            .map(|(k, _)| *k)
            .collect();
        let planes: Vec<TwoPlanes> = spreads.iter().filter_map(|x| x.1).collect();
        let above = planes.len();
        let deciles = |mut v: Vec<f64>| {
            v.sort_unstable_by(f64::total_cmp);
            if v.is_empty() {
                [0.0; 3]
            } else {
                let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
                [at(0.1), at(0.5), at(0.9)]
            }
        };
        let split_percentiles = deciles(
            planes
                .iter()
                .map(|t| {
                    if t.spread > 0.0 {
                        t.within / t.spread
                    } else {
                        1.0
                    }
                })
                .collect(),
        );
        let residual_percentiles = deciles(planes.iter().map(|t| t.residual).collect());
        let marks = FeatureMarks::dilate(&seeds, f.dilation);
        let voxel = self.voxel as f32;
        let mut near: Vec<f64> = values
            .iter()
            .zip(spreads)
            .filter(|(v, _)| v.is_some_and(|d| d.abs() < voxel))
            .map(|(_, &(s, _))| f64::from(s))
            .collect();
        let report = FeatureReport {
            spread: f.spread,
            dilation: f.dilation,
            split: f.split,
            seeds: seeds.len(),
            marked: corners.iter().filter(|&&k| marks.contains(k)).count(),
            near_corners: near.len(),
            spread_percentiles: spread_percentiles(&mut near),
            above,
            split_percentiles,
            residual_percentiles,
            residual: f.residual,
            ..Default::default()
        };
        (marks, report)
    }
}

/// The step between the smooth and the robust field where they meet: over the marked
/// corners `which` (indices into `corners`, their robust values `robust`) within one
/// cell of the surface that have an unmarked lattice point next to them along an axis,
/// `|robust - smooth|` in cells of `voxel`: the median, the largest, and how many.
fn seam_step(
    corners: &[[i32; 3]],
    which: &[usize],
    smooth: &[Option<f32>],
    robust: &[Option<f32>],
    marks: &FeatureMarks,
    voxel: f64,
) -> (f64, f64, usize) {
    let mut steps: Vec<f64> = which
        .iter()
        .zip(robust)
        .filter_map(|(&i, r)| {
            let (s, r) = (smooth[i]?, (*r)?);
            let k = corners[i];
            let edge = (0..6).any(|n| {
                let mut o = k;
                o[n / 2] += if n % 2 == 0 { 1 } else { -1 };
                !marks.contains(o)
            });
            (edge && f64::from(s.abs()) < voxel).then(|| f64::from((r - s).abs()) / voxel)
        })
        .collect();
    if steps.is_empty() {
        return (0.0, 0.0, 0);
    }
    steps.sort_unstable_by(f64::total_cmp);
    (steps[steps.len() / 2], steps[steps.len() - 1], steps.len())
}

/// Drops the triangles with a vertex that `near` (`#V`, one per vertex of `mesh`) says
/// lies farther from every sample than a supported point may
/// ([`SupportParams::near_data`], docs/design.md section 6), then the vertices no
/// triangle uses, from `mesh`, `keys` and the count of feature vertices at the end
/// (`features`); `face_cells` (`#F`, each triangle's cell) keeps the kept triangles'
/// and their order. The decision is the vertex's own, from the samples within its
/// kernel's reach, so a tile with its halo drops what the whole set drops. Returns the
/// triangles dropped; the mesh is untouched when there are none.
fn drop_off_data(
    mesh: &mut TriMesh,
    keys: &mut Vec<VertexKey>,
    face_cells: &mut Vec<[i32; 3]>,
    features: &mut usize,
    near: &[bool],
) -> usize {
    debug_assert_eq!(near.len(), mesh.vertices.len(), "one verdict per vertex");
    let before = mesh.faces.len();
    if near.len() != mesh.vertices.len() || near.iter().all(|&n| n) {
        return 0;
    }
    let keep = |f: &[u32; 3]| f.iter().all(|&i| near[i as usize]);
    if face_cells.len() == mesh.faces.len() {
        let mut kept = mesh.faces.iter().map(keep);
        face_cells.retain(|_| kept.next().unwrap_or(false));
    }
    mesh.faces.retain(keep);
    let dropped = before - mesh.faces.len();
    if dropped == 0 {
        return 0;
    }
    remove_unused(mesh, keys, features);
    dropped
}

/// Removes the vertices no triangle uses from `mesh`, `keys` and the count of feature
/// vertices at the end (`features`).
fn remove_unused(mesh: &mut TriMesh, keys: &mut Vec<VertexKey>, features: &mut usize) {
    let first_feature = mesh.vertices.len() - *features;
    let kept = crate::mesh::remove_unused_vertices(mesh);
    let mut it = kept.iter();
    keys.retain(|_| *it.next().unwrap_or(&true));
    *features = kept[first_feature..].iter().filter(|&&k| k).count();
}

/// Points are evaluated in groups of two lattice steps along each axis (the eight
/// corners of a cell), four groups along each axis making a brick.
const GROUP: f64 = 2.0;

/// A point's place in the order of evaluation: its brick (z, y, x), its group
/// (z, y, x), its index.
type Ordered = ((i32, i32, i32, i32, i32, i32), u32);

/// Groups along each axis of a brick.
const GROUPS_PER_BRICK: i32 = BRICK / GROUP as i32;

/// How far beyond the kernel's reach a point's evaluation may read samples through its
/// group ([`BlockSource::set_group`]), world units, for cells of edge `voxel` and
/// support radii up to `h_max`: the group's half-diagonal for points anywhere in its
/// cube (`sqrt(3) voxel`), the distance of a point from it (as much again) and one
/// support radius for the moves of an iterate. Part of a tile's halo.
pub fn group_reach(voxel: f64, h_max: f64) -> f64 {
    2.0 * 3f64.sqrt() * voxel + h_max
}

impl FieldSetup {
    /// `f` at every point of `points` (world units; `done` told of each brick's count
    /// when it is evaluated), with the sums from a [`BlockSource`]: the points grouped
    /// by cubes of [`GROUP`] cells and those by bricks, each brick's samples gathered
    /// once and each group's selected once. `spread` is how far (in cells, along each
    /// axis) a point may lie from its group's centre: 0.5 for lattice corners, 1 for
    /// any point; `moves` how many support radii its evaluation may move it (1 for
    /// the surfel iterates and the foot points, 0 for a vertex normal) while its
    /// group's candidates still serve it: with less, many more iterates need
    /// candidates of their own (measured on the bunny: half a radius selects 6.7
    /// times as often and is slower). In parallel over the bricks, the results in the order of `points`
    /// and the same for any number of threads: which samples a point's sums run over
    /// depends on its position and the lattice only. Also returns the work counted.
    fn by_brick<T: Send + Sync + Clone + Default>(
        &self,
        samples: &MlsSamples,
        points: &[[f64; 3]],
        spread: f64,
        moves: f64,
        f: impl Fn(&mut BlockSource<'_>, [f64; 3]) -> T + Sync + Send,
        done: &(dyn Fn(usize) + Sync),
    ) -> (Vec<T>, FieldWork) {
        let (origin, voxel) = (self.origin, self.voxel);
        // Group g holds lattice steps 2g and 2g + 1 (and points within half a step).
        let group_of = |p: &[f64; 3]| {
            [0, 1, 2].map(|a| ((p[a] - origin[a]) / (GROUP * voxel) + 0.25).floor() as i32)
        };
        let brick_of = |g: &[i32; 3]| g.map(|v| v.div_euclid(GROUPS_PER_BRICK));
        // Sorted by brick, then group, then position in `points`.
        let mut order: Vec<Ordered> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let g = group_of(p);
                let b = brick_of(&g);
                ((b[2], b[1], b[0], g[2], g[1], g[0]), i as u32)
            })
            .collect();
        parallel::sort_unstable(&mut order);
        let group = |e: &Ordered| [e.0 .5, e.0 .4, e.0 .3];
        let brick = |e: &Ordered| [e.0 .2, e.0 .1, e.0 .0];
        let runs = runs_by(&order, |a, b| brick(a) == brick(b));
        let h_max = samples.h_max as f64;
        let group_extent = 3f64.sqrt() * spread * voxel + moves * h_max;
        // Group centres lie within 3 cells of the brick's along each axis; one more
        // support radius for the iterates that leave their group.
        let extent = 3.0 * 3f64.sqrt() * voxel + group_extent + h_max;
        let centre_of = |g: [i32; 3], steps: f64| {
            [0, 1, 2].map(|a| origin[a] + voxel * (GROUP * g[a] as f64 + steps))
        };
        let results: Vec<(Vec<T>, FieldWork)> = parallel::map_slice(&runs, |r| {
            let b = brick(&order[r.start]);
            let mut src = BlockSource::new(samples);
            src.set_region(centre_of(b.map(|v| v * GROUPS_PER_BRICK), 3.5), extent);
            let part = &order[r.clone()];
            let mut vals = Vec::with_capacity(part.len());
            for g in runs_by(part, |a, b| a.0 == b.0) {
                src.set_group(centre_of(group(&part[g.start]), 0.5), group_extent);
                vals.extend(
                    part[g]
                        .iter()
                        .map(|&(_, i)| f(&mut src, points[i as usize])),
                );
            }
            done(vals.len());
            (vals, src.work())
        });
        let mut out = vec![T::default(); points.len()];
        let mut work = FieldWork::default();
        for (r, (vals, w)) in runs.iter().zip(results) {
            work = work + w;
            for (&(_, i), v) in order[r.clone()].iter().zip(vals) {
                out[i as usize] = v;
            }
        }
        (out, work)
    }
}

/// The runs of consecutive items of `items` that `same` says belong together.
fn runs_by<T>(items: &[T], same: impl Fn(&T, &T) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..=items.len() {
        if i == items.len() || !same(&items[i], &items[start]) {
            runs.push(start..i);
            start = i;
        }
    }
    runs
}

fn lattice_at(origin: [f64; 3], voxel: f64, k: [i32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|a| origin[a] + voxel * k[a] as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing an edge, then a feature vertex's triangle: the vertex
    /// `far` is off the data.
    fn mesh() -> (TriMesh, Vec<VertexKey>) {
        let mesh = TriMesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [2.0, 2.0, 0.0],
            ],
            faces: vec![[0, 1, 2], [1, 3, 2], [3, 1, 4]],
            normals: vec![[0.0, 0.0, 1.0]; 5],
            quality: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            ..Default::default()
        };
        (mesh, vec![10, 11, 12, 13, 99])
    }

    #[test]
    fn triangles_of_vertices_off_the_data_are_dropped_with_their_vertices() {
        let (mut m, mut keys) = mesh();
        let mut features = 1;
        let mut cells = vec![[0, 0, 0], [0, 0, 1], [2, 0, 0]];
        let dropped = drop_off_data(
            &mut m,
            &mut keys,
            &mut cells,
            &mut features,
            &[true, true, true, false, true],
        );
        assert_eq!(dropped, 2);
        assert_eq!(m.faces, vec![[0, 1, 2]]);
        assert_eq!(cells, vec![[0, 0, 0]], "the kept triangle's cell");
        assert_eq!(m.vertices.len(), 3);
        assert_eq!(m.quality, vec![1.0, 2.0, 3.0]);
        assert_eq!(keys, vec![10, 11, 12]);
        assert_eq!(features, 0, "the feature vertex lost its triangle");
        // All near the data: nothing changes.
        let (mut m, mut keys) = mesh();
        let before = m.clone();
        let mut features = 1;
        assert_eq!(
            drop_off_data(
                &mut m,
                &mut keys,
                &mut Vec::new(),
                &mut features,
                &[true; 5]
            ),
            0
        );
        assert_eq!((m, features), (before, 1));
    }
}
