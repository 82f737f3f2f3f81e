//! The global misalignment measure (docs/design.md section 5; paper section 4.3): how far the
//! unweighted MLS operator moves a sample. Where two range maps of the same surface
//! disagree, projecting a sample of either sheet lands between them, so the shift is
//! about half their distance; where they agree (or where only one range map covers the
//! surface) it is about the scanner noise.
//!
//! 1. A random subset of all samples (a fraction, seeded; the draw of sample `i` is a
//!    hash of the seed and `i`, so the subset does not depend on the thread count) is
//!    projected with the surfel operator (c = 1/2, unweighted) over its `n` nearest
//!    samples of the whole scan set, with the Gaussian width set to half the distance
//!    to the `n`-th of them; the shift is the distance from the sample to the tangent
//!    plane at its projection, `|(x - p*) . n*|`.
//! 2. Spread: `k` times, every sample takes the largest value among itself and its
//!    nearest neighbours (Jacobi sweeps: each sweep reads the previous one, so the
//!    result is the same for any order and thread count).
//! 3. Fill: a sample still without a value takes the mean of the valued samples in its
//!    octree leaf (a cube of `leaf` spacings: the leaves of a one-level octree, hashed
//!    by their integer coordinates like the bricks of the sparse grid), or the value of
//!    the nearest valued sample when its leaf has none.
//!
//! The result is a length (world units) per sample. The adaptive support of the MLS
//! surface turns it into per-sample radii ([`adaptive_radii`]).
//!
//! Every neighbour query is ordered by (squared distance, index in the set), ties
//! included, so that the measure is a function of the samples and their order alone
//! (the k-d tree's own order on ties follows its build). [`measure_samples`] computes it
//! over the samples of a [`Region`] of the set and says which values are provably the
//! whole set's: the out-of-core plan computes the measure region by region that way
//! (`pipeline/out_of_core/misalignment.rs`).

use std::collections::HashMap;
use std::time::Instant;

use crate::parallel;
use crate::progress::Progress;
use crate::random::Stream;
use crate::scan::ScanSet;
use crate::spatial::LatticeBuildHasher;
use crate::spatial::{KdTree, Neighbor};

use crate::params::ParamError;

/// Key of the [`crate::random`] stream that picks the measured samples.
const SUBSET_STREAM: u64 = 0x6d69_7361_6c69_676e;

/// Parameters of the misalignment measure.
#[derive(Debug, Clone)]
pub struct MisalignParams {
    /// Fraction of the samples that are projected. Default 0.1.
    pub fraction: f64,
    /// Seed of the random subset. Default 0.
    pub seed: u64,
    /// Neighbourhood size n of the projection. Default 32.
    pub neighbors: usize,
    /// Spreading sweeps k. Default 3.
    pub iterations: usize,
    /// Nearest neighbours each sample takes the maximum over while spreading. Default 8.
    pub spread_k: usize,
    /// Edge of an octree leaf for the fill, in median sample spacings. Default 8.
    pub leaf: f64,
}

impl Default for MisalignParams {
    fn default() -> Self {
        MisalignParams {
            fraction: 0.1,
            seed: 0,
            neighbors: 32,
            iterations: 3,
            spread_k: 8,
            leaf: 8.0,
        }
    }
}

impl MisalignParams {
    /// Checks every parameter before any work is done.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = ParamError::reject;
        if !(self.fraction.is_finite() && self.fraction > 0.0 && self.fraction <= 1.0) {
            return bad(
                "misalign_fraction",
                self.fraction.to_string(),
                "must be in (0, 1]",
            );
        }
        if !(3..=1024).contains(&self.neighbors) {
            return bad(
                "misalign_neighbors",
                self.neighbors.to_string(),
                "must be between 3 and 1024",
            );
        }
        if self.iterations > 1000 {
            return bad(
                "misalign_iterations",
                self.iterations.to_string(),
                "must be at most 1000",
            );
        }
        if !(1..=256).contains(&self.spread_k) {
            return bad(
                "misalign_spread_k",
                self.spread_k.to_string(),
                "must be between 1 and 256",
            );
        }
        if !(self.leaf.is_finite() && self.leaf > 0.0) {
            return bad(
                "misalign_leaf",
                self.leaf.to_string(),
                "must be a finite multiple of the spacing > 0",
            );
        }
        Ok(())
    }
}

/// The measure for every sample of a scan set.
#[derive(Debug, Clone, Default)]
pub struct Misalignment {
    /// Per range map, one value per sample (world units). Range maps without normals
    /// take no part and get zeros.
    pub values: Vec<Vec<f32>>,
    /// Samples projected.
    pub measured: usize,
    /// Samples valued by spreading (besides the measured ones).
    pub spread: usize,
    /// Samples valued from their octree leaf.
    pub from_leaf: usize,
    /// Samples valued from the nearest valued sample.
    pub from_nearest: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

impl Misalignment {
    /// All values of the scan set, range map after range map.
    pub fn flat(&self) -> Vec<f32> {
        self.values.iter().flatten().copied().collect()
    }
}

/// Computes the misalignment measure of `set` (whose range maps need normals), with
/// `spacing` the scan set's median sample spacing (world units).
pub fn misalignment(
    set: &ScanSet,
    spacing: f64,
    params: &MisalignParams,
    progress: &dyn Progress,
) -> Result<Misalignment, ParamError> {
    params.validate()?;
    Ok(measure_misalignment(set, spacing, params, progress))
}

/// [`misalignment`] with `params` already checked (by the caller's own parameters'
/// `validate`, so that a run checks them once).
pub(crate) fn measure_misalignment(
    set: &ScanSet,
    spacing: f64,
    params: &MisalignParams,
    progress: &dyn Progress,
) -> Misalignment {
    let t = Instant::now();
    let mut points = Vec::with_capacity(set.num_samples());
    let mut normals = Vec::with_capacity(set.num_samples());
    for rm in set.range_maps.iter().filter(|r| r.has_normals()) {
        points.extend_from_slice(&rm.points);
        normals.extend_from_slice(&rm.normals);
    }
    let n = points.len();
    let mut out = Misalignment::default();
    let mut value = Vec::new();
    if n > 0 {
        progress.start("misalignment", 4);
        let any = any_chosen(n as u64, params);
        let m = measure_samples(&points, &normals, None, None, any, spacing, params);
        let c = m.counts();
        (out.measured, out.spread, out.from_leaf, out.from_nearest) =
            (c.measured, c.spread, c.from_leaf, c.from_nearest);
        value = m.values;
        progress.advance(4);
        progress.finish();
    }
    let mut at = 0;
    for rm in &set.range_maps {
        if rm.has_normals() {
            out.values.push(value[at..at + rm.len()].to_vec());
            at += rm.len();
        } else {
            out.values.push(vec![0.0; rm.len()]);
        }
    }
    out.seconds = t.elapsed().as_secs_f64();
    out
}

/// True when the subset of the measure (the samples `0..n` of the set whose draw
/// falls below the fraction) is not empty: whether the set has values to spread.
pub fn any_chosen(n: u64, params: &MisalignParams) -> bool {
    let draws = Stream::new(params.seed, &[SUBSET_STREAM]);
    (0..n).any(|i| draws.unit(i) < params.fraction)
}

/// A part of the scan set's frame (world units): a union of boxes (inclusive) and
/// balls, standing for the samples of a set that lie in it. [`measure_samples`] over
/// those samples alone gives a sample the whole set's value when every query its value
/// rests on stays inside one of the shapes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Region {
    /// Boxes, `(least corner, greatest corner)`.
    pub boxes: Vec<([f64; 3], [f64; 3])>,
    /// Balls, `(centre, radius)`.
    pub balls: Vec<([f64; 3], f64)>,
}

/// Relative margin between a query's reach, from an `f32` squared distance, and the
/// distance to the region's faces: covers the rounding of the squared distances (a few
/// `f32` ulps), so that no sample outside the region could be found at that distance.
const REACH_MARGIN: f64 = 1e-5;

impl Region {
    /// The box `lo` to `hi`.
    pub fn cube(lo: [f64; 3], hi: [f64; 3]) -> Self {
        Region {
            boxes: vec![(lo, hi)],
            balls: Vec::new(),
        }
    }

    /// True when `p` lies in the region.
    pub fn contains(&self, p: [f32; 3]) -> bool {
        let q = p.map(f64::from);
        self.boxes
            .iter()
            .any(|(lo, hi)| (0..3).all(|a| q[a] >= lo[a] && q[a] <= hi[a]))
            || self.balls.iter().any(|(c, r)| dist(q, *c) <= *r)
    }

    /// The bounds of the region, `None` when it is empty.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let shapes = self.boxes.iter().copied().chain(
            self.balls
                .iter()
                .map(|(c, r)| (c.map(|v| v - r), c.map(|v| v + r))),
        );
        shapes.reduce(|(a, b), (c, d)| {
            (
                [0, 1, 2].map(|k| a[k].min(c[k])),
                [0, 1, 2].map(|k| b[k].max(d[k])),
            )
        })
    }

    /// True when the ball of squared radius `r2` about `x` lies inside one shape with a
    /// margin: no sample outside the region is within that distance of `x`.
    fn holds_ball(&self, x: [f32; 3], r2: f32) -> bool {
        let r = f64::from(r2).sqrt() * (1.0 + REACH_MARGIN);
        let q = x.map(f64::from);
        self.boxes
            .iter()
            .any(|(lo, hi)| (0..3).all(|a| q[a] - lo[a] > r && hi[a] - q[a] > r))
            || self
                .balls
                .iter()
                .any(|(c, big)| dist(q, *c) + r * (1.0 + REACH_MARGIN) < *big)
    }

    /// True when the box `lo..hi` lies inside one shape with a margin of `pad`.
    fn holds_box(&self, lo: [f64; 3], hi: [f64; 3], pad: f64) -> bool {
        self.boxes
            .iter()
            .any(|(a, b)| (0..3).all(|k| lo[k] - pad > a[k] && hi[k] + pad < b[k]))
            || self.balls.iter().any(|(c, r)| {
                // The box's corner farthest from the centre.
                let far = [0, 1, 2].map(|k| {
                    if (c[k] - lo[k]).abs() > (hi[k] - c[k]).abs() {
                        lo[k]
                    } else {
                        hi[k]
                    }
                });
                dist(far, *c) + pad < *r
            })
    }
}

/// Euclidean distance in `f64`.
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// How a sample got its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum ValueSource {
    /// Projected (a sample of the random subset).
    Measured,
    /// Spread from graph neighbours.
    Spread,
    /// The mean of its octree leaf.
    Leaf,
    /// The value of the nearest valued sample.
    Nearest,
    /// Zero: no sample of the set has a value.
    Zero,
}

/// The measure of the samples of a region ([`measure_samples`]).
#[derive(Debug, Clone, Default)]
pub struct RegionMeasure {
    /// One value per sample (world units).
    pub values: Vec<f32>,
    /// True where the value is the whole set's, bit for bit: every query it rests on
    /// (the projection's and the spreading's nearest samples, the octree leaf, the
    /// nearest valued sample) lies inside the region.
    pub exact: Vec<bool>,
    /// How each sample got its value.
    pub source: Vec<ValueSource>,
    /// The farthest any of the sample's own queries reached (world units): an upper
    /// bound of the whole set's when the samples are a part of it (fewer samples are
    /// as near or farther), which sizes the next region to try for an inexact value.
    pub reach: Vec<f32>,
}

/// How many samples got their value which way ([`Misalignment`]'s figures).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceCounts {
    /// Projected.
    pub measured: usize,
    /// Spread.
    pub spread: usize,
    /// From the octree leaf.
    pub from_leaf: usize,
    /// From the nearest valued sample.
    pub from_nearest: usize,
}

impl SourceCounts {
    /// Counts one sample of source `s`.
    pub fn add(&mut self, s: ValueSource) {
        match s {
            ValueSource::Measured => self.measured += 1,
            ValueSource::Spread => self.spread += 1,
            ValueSource::Leaf => self.from_leaf += 1,
            ValueSource::Nearest => self.from_nearest += 1,
            ValueSource::Zero => {}
        }
    }
}

impl RegionMeasure {
    /// The figures over every sample.
    pub fn counts(&self) -> SourceCounts {
        let mut c = SourceCounts::default();
        self.source.iter().for_each(|&s| c.add(s));
        c
    }
}

/// The measure of `points` with `normals` (`#P by 3` each; the samples of every range
/// map with normals, or those of them that lie in `region`), step by step as the
/// module docs describe. `ids` (`#P`, increasing) are the samples' indices in the
/// whole set, which the random subset is drawn by (`None`: `0..#P`, the whole set);
/// `any` says whether the whole set's subset is not empty ([`any_chosen`]).
///
/// Every neighbour query is ordered by (squared distance, index), so that the result
/// is a function of the samples and their order alone, not of the tree's order on
/// ties; a region whose samples keep the set's order then finds the same neighbours
/// wherever a query stays inside it ([`RegionMeasure::exact`]). With `region` `None`
/// every value is exact (the samples are the whole set).
pub fn measure_samples(
    points: &[[f32; 3]],
    normals: &[[f32; 3]],
    ids: Option<&[u64]>,
    region: Option<&Region>,
    any: bool,
    spacing: f64,
    params: &MisalignParams,
) -> RegionMeasure {
    let n = points.len();
    let holds = |x: [f32; 3], r2: f32| region.is_none_or(|r| r.holds_ball(x, r2));
    let draws = Stream::new(params.seed, &[SUBSET_STREAM]);
    let id = |i: usize| ids.map_or(i as u64, |v| v[i]);
    let mut value = vec![f32::NAN; n];
    let mut source = vec![ValueSource::Zero; n];
    let mut exact = vec![true; n];
    let mut reach = vec![0.0f32; n];
    if !any {
        // No sample of the set is projected: every value is zero (and exact).
        return RegionMeasure {
            values: vec![0.0; n],
            exact,
            source,
            reach: vec![0.0; n],
        };
    }

    let tree = KdTree::new(points);
    // 1. The subset, projected over its n nearest samples of the set.
    let chosen: Vec<u32> = (0..n as u32)
        .filter(|&i| draws.unit(id(i as usize)) < params.fraction)
        .collect();
    let shifts = parallel::map_slice(&chosen, |&i| {
        let x = points[i as usize];
        let nb = nearest_ordered(&tree, &x, params.neighbors, None);
        let full = nb.len() == params.neighbors;
        let ok = region.is_none() || (full && holds(x, nb.last().map_or(0.0, |e| e.dist2)));
        let r = nb.last().map_or(0.0, |e| e.dist2.sqrt());
        (
            mls_shift(x, &nb, points, normals),
            ok,
            if full { r } else { f32::INFINITY },
        )
    });
    for (&i, (s, ok, r)) in chosen.iter().zip(shifts) {
        value[i as usize] = s;
        source[i as usize] = ValueSource::Measured;
        exact[i as usize] = ok;
        reach[i as usize] = r;
    }

    // 2. Spread by maximum over the nearest other samples, Jacobi sweeps.
    if params.iterations > 0 {
        let k = params.spread_k;
        let mut knn = vec![u32::MAX; n * k];
        let mut knn_d2 = vec![f32::INFINITY; n * k];
        parallel::for_each_row_pair(&mut knn, &mut knn_d2, k, |i, row, row_d2| {
            let nb = nearest_ordered(&tree, &points[i], k, Some(i as u32));
            for (m, e) in nb.iter().enumerate() {
                row[m] = e.index;
                row_d2[m] = e.dist2;
            }
        });
        // The rows found within the region are the whole set's.
        let rows_exact: Vec<bool> = (0..n)
            .map(|i| {
                let last = i * k + k - 1;
                let r = if knn[last] == u32::MAX {
                    f32::INFINITY
                } else {
                    knn_d2[last].sqrt()
                };
                reach[i] = reach[i].max(r);
                region.is_none() || (knn[last] != u32::MAX && holds(points[i], knn_d2[last]))
            })
            .collect();
        drop(knn_d2);
        for _ in 0..params.iterations {
            let next = parallel::map_indexed(n, |i| {
                let mut m = value[i];
                let mut e = exact[i] && rows_exact[i];
                for &j in &knn[i * k..(i + 1) * k] {
                    if j != u32::MAX {
                        // NaN (no value yet) never wins: f32::max ignores it.
                        m = m.max(value[j as usize]);
                        e &= exact[j as usize];
                    }
                }
                (m, e)
            });
            for (i, (m, e)) in next.into_iter().enumerate() {
                value[i] = m;
                exact[i] = e;
            }
        }
        for i in 0..n {
            if !value[i].is_nan() && source[i] == ValueSource::Zero {
                source[i] = ValueSource::Spread;
            }
        }
    }

    // 3. Fill from the octree leaf, else from the nearest valued sample.
    if value.iter().any(|v| v.is_nan()) {
        let leaf = params.leaf * spacing.max(0.0);
        let mut state = FillState {
            value: &mut value,
            source: &mut source,
            exact: &mut exact,
            reach: &mut reach,
        };
        fill(points, &tree, &mut state, leaf, region);
    }
    RegionMeasure {
        values: value,
        exact,
        source,
        reach,
    }
}

/// The `k` samples nearest to `q` other than `skip`, nearest first, ordered by
/// (squared distance, index): the tree's own order on ties (which samples make the
/// `k` and in which order) depends on its build, this one only on the samples.
fn nearest_ordered(tree: &KdTree, q: &[f32; 3], k: usize, skip: Option<u32>) -> Vec<Neighbor> {
    if k == 0 {
        return Vec::new();
    }
    let by_order =
        |a: &Neighbor, b: &Neighbor| a.dist2.total_cmp(&b.dist2).then(a.index.cmp(&b.index));
    let mut nb = tree.nearest(q, k + 2);
    nb.sort_by(by_order);
    nb.retain(|e| Some(e.index) != skip);
    if nb.len() > k && nb[k].dist2 == nb[k - 1].dist2 {
        // A tie across the k-th place: every sample at most that far, in order.
        let d2 = nb[k - 1].dist2;
        let r = f64::from(d2).sqrt() * (1.0 + REACH_MARGIN);
        nb = tree.within(q, r as f32);
        nb.retain(|e| e.dist2 <= d2 && Some(e.index) != skip);
    }
    nb.truncate(k);
    nb
}
/// Distance from `x` to the tangent plane of its projection with the unweighted surfel
/// operator over `nb` (its nearest samples, sorted by distance).
fn mls_shift(x: [f32; 3], nb: &[Neighbor], points: &[[f32; 3]], normals: &[[f32; 3]]) -> f32 {
    let Some(last) = nb.last() else {
        return 0.0;
    };
    let h = last.dist2.sqrt() as f64 / 2.0;
    if h.is_nan() || h <= 0.0 {
        return 0.0;
    }
    let c = 0.5;
    let inv_h2 = 1.0 / (h * h);
    let x64 = x.map(f64::from);
    let mut p = x64;
    let mut n = [0.0f64; 3];
    for it in 0..=8 {
        let mut phi = Vec::with_capacity(nb.len());
        let mut m = [0.0f64; 3];
        for e in nb {
            let xi = points[e.index as usize];
            let d2: f64 = (0..3).map(|a| (p[a] - xi[a] as f64).powi(2)).sum();
            let w = (-d2 * inv_h2).exp();
            let ni = normals[e.index as usize];
            for a in 0..3 {
                m[a] += w * ni[a] as f64;
            }
            phi.push(w);
        }
        let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        if l.is_nan() || l <= 1e-12 {
            return 0.0;
        }
        n = m.map(|v| v / l);
        if it == 8 {
            break;
        }
        let (mut num, mut den) = (0.0, 0.0);
        for (e, &w) in nb.iter().zip(&phi) {
            let (xi, ni) = (points[e.index as usize], normals[e.index as usize]);
            let d = [0, 1, 2].map(|a| p[a] - xi[a] as f64);
            let a = (0..3).map(|k| d[k] * ni[k] as f64).sum::<f64>();
            let b = (0..3).map(|k| n[k] * ni[k] as f64).sum::<f64>();
            let dn = (0..3).map(|k| d[k] * n[k]).sum::<f64>();
            num += w * ((1.0 - c) * a * b + c * dn);
            den += w * ((1.0 - c) * b * b + c);
        }
        if den.is_nan() || den <= 0.0 {
            return 0.0;
        }
        let t = -num / den;
        p = [0, 1, 2].map(|a| p[a] + t * n[a]);
        if t.abs() < 1e-4 * h {
            break;
        }
    }
    let s = ((x64[0] - p[0]) * n[0] + (x64[1] - p[1]) * n[1] + (x64[2] - p[2]) * n[2]).abs();
    if s.is_finite() {
        s as f32
    } else {
        0.0
    }
}

/// The per-sample arrays [`fill`] completes.
struct FillState<'a> {
    value: &'a mut [f32],
    source: &'a mut [ValueSource],
    exact: &'a mut [bool],
    reach: &'a mut [f32],
}

/// Gives every sample without a value (NaN) the mean of the valued samples of its leaf
/// (a cube of edge `leaf`), or the value of the nearest valued sample, recording the
/// source; with a `region`, a value is exact when its own sample's state is, its
/// leaf lies inside the region and every sample there is exact (the leaf's mean is
/// the whole set's), or, from the nearest valued sample, when every sample within
/// that distance lies inside the region and is exact.
fn fill(
    points: &[[f32; 3]],
    tree: &KdTree,
    state: &mut FillState,
    leaf: f64,
    region: Option<&Region>,
) {
    let FillState {
        value,
        source,
        exact,
        reach,
    } = state;
    let leaf = if leaf.is_finite() && leaf > 0.0 {
        leaf
    } else {
        f64::INFINITY
    };
    let key = |p: &[f32; 3]| -> [i32; 3] {
        if leaf.is_infinite() {
            return [0; 3];
        }
        p.map(|v| {
            (v as f64 / leaf)
                .floor()
                .clamp(i32::MIN as f64, i32::MAX as f64) as i32
        })
    };
    // Summed in index order, so the means are the same for any thread count; with
    // whether every sample of the leaf (valued or not) is exact.
    let mut leaves: HashMap<[i32; 3], (f64, u32, bool), LatticeBuildHasher> = HashMap::default();
    for (i, p) in points.iter().enumerate() {
        let e = leaves.entry(key(p)).or_insert((0.0, 0, true));
        e.2 &= exact[i];
        if !value[i].is_nan() {
            e.0 += value[i] as f64;
            e.1 += 1;
        }
    }
    // The leaf lies inside the region (the cube of its key, padded against the
    // rounding of `v / leaf`).
    let leaf_inside = |k: [i32; 3]| {
        region.is_none_or(|r| {
            if leaf.is_infinite() {
                return false;
            }
            let lo = k.map(|v| f64::from(v) * leaf);
            let hi = k.map(|v| f64::from(v + 1) * leaf);
            let far = lo.iter().chain(&hi).fold(0.0f64, |m, v| m.max(v.abs()));
            r.holds_box(lo, hi, (leaf + far) * 1e-6)
        })
    };
    let mut valued_idx = Vec::new();
    let mut valued_pts = Vec::new();
    for (i, v) in value.iter().enumerate() {
        if !v.is_nan() {
            valued_idx.push(i);
            valued_pts.push(points[i]);
        }
    }
    let mut orphans = Vec::new();
    for i in 0..points.len() {
        if value[i].is_nan() {
            let k = key(&points[i]);
            let &(sum, count, all_exact) = leaves.get(&k).expect("every sample's leaf");
            exact[i] &= all_exact && leaf_inside(k);
            // The leaf reaches at most its diagonal from the sample.
            reach[i] = reach[i].max((leaf * 3f64.sqrt()) as f32);
            if count > 0 {
                value[i] = (sum / count as f64) as f32;
                source[i] = ValueSource::Leaf;
            } else {
                orphans.push(i);
            }
        }
    }
    if !orphans.is_empty() {
        let valued = KdTree::new(&valued_pts);
        let found = parallel::map_slice(&orphans, |&i| {
            let nb = nearest_ordered(&valued, &points[i], 1, None);
            let ok = match (region, nb.first()) {
                (None, _) => true,
                (Some(_), None) => false,
                (Some(r), Some(e)) => {
                    // Every sample as near as the valued one is known to be unvalued.
                    r.holds_ball(points[i], e.dist2)
                        && tree
                            .within(
                                &points[i],
                                (f64::from(e.dist2).sqrt() * (1.0 + REACH_MARGIN)) as f32,
                            )
                            .iter()
                            .all(|s| exact[s.index as usize])
                }
            };
            let r = nb.first().map_or(f32::INFINITY, |e| e.dist2.sqrt());
            (nb.first().map(|e| valued_idx[e.index as usize]), ok, r)
        });
        for (&i, (j, ok, r)) in orphans.iter().zip(found) {
            value[i] = j.map(|j| value[j]).unwrap_or(0.0);
            source[i] = ValueSource::Nearest;
            exact[i] &= ok;
            reach[i] = reach[i].max(r);
        }
    }
}

/// Per-sample support radii `h_i = clamp(kappa * m_i, h, h_max)` (docs/design.md section 5).
pub fn adaptive_radii(m: &[f32], kappa: f64, h: f64, h_max: f64) -> Vec<f32> {
    m.iter()
        .map(|&v| {
            let r = kappa * v as f64;
            if r.is_nan() {
                h as f32
            } else {
                r.clamp(h, h_max.max(h)) as f32
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use crate::scan::RangeMap;

    fn sheet(x0: f32, x1: f32, z: f32, s: f32) -> RangeMap {
        let mut pts = Vec::new();
        let w = ((x1 - x0) / s).round() as usize + 1;
        for j in 0..40 {
            for i in 0..w {
                pts.push([x0 + i as f32 * s, j as f32 * s, z]);
            }
        }
        let mut rm = RangeMap::from_points("sheet", pts);
        rm.normals = vec![[0.0, 0.0, 1.0]; rm.len()];
        rm
    }

    #[test]
    fn a_single_plane_has_no_shift_and_every_sample_gets_a_value() {
        let set = ScanSet {
            range_maps: vec![sheet(0.0, 1.0, 0.0, 0.01)],
            ..Default::default()
        };
        let m = misalignment(&set, 0.01, &MisalignParams::default(), &NoProgress).unwrap();
        assert_eq!(m.values[0].len(), set.num_samples());
        assert!(m.values[0].iter().all(|v| v.is_finite() && *v < 1e-6));
        assert!(m.measured > 0 && m.measured < set.num_samples() / 5);
    }

    #[test]
    fn deterministic_for_a_seed_and_any_thread_count() {
        let set = ScanSet {
            range_maps: vec![sheet(0.0, 0.6, 0.0, 0.01), sheet(0.4, 1.0, 0.004, 0.012)],
            ..Default::default()
        };
        let p = MisalignParams::default();
        let one = parallel::with_threads(1, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        let two = parallel::with_threads(2, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        let four = parallel::with_threads(4, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        assert_eq!(one.values, two.values);
        assert_eq!(one.values, four.values);
        let other = misalignment(
            &set,
            0.01,
            &MisalignParams {
                seed: 5,
                ..p.clone()
            },
            &NoProgress,
        )
        .unwrap();
        assert_ne!(one.values, other.values);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let set = ScanSet::default();
        for p in [
            MisalignParams {
                fraction: 0.0,
                ..Default::default()
            },
            MisalignParams {
                fraction: f64::NAN,
                ..Default::default()
            },
            MisalignParams {
                neighbors: 1,
                ..Default::default()
            },
            MisalignParams {
                leaf: -1.0,
                ..Default::default()
            },
        ] {
            assert!(misalignment(&set, 0.01, &p, &NoProgress).is_err());
        }
    }

    /// On a lattice (exact distances, ties everywhere) the ordered query is the naive
    /// reference's (distance, index) order, with and without the query point.
    #[test]
    fn ordered_neighbours_are_the_naive_references() {
        let mut pts = Vec::new();
        for k in 0..5 {
            for j in 0..6 {
                for i in 0..7 {
                    pts.push([i as f32 * 0.25, j as f32 * 0.25, k as f32 * 0.5]);
                }
            }
        }
        // Exact duplicates too.
        pts.push(pts[17]);
        pts.push(pts[40]);
        let tree = KdTree::new(&pts);
        for (q, p) in pts.iter().enumerate() {
            for k in [1, 4, 8, 13, 32] {
                let got = nearest_ordered(&tree, p, k, None);
                assert_eq!(got, crate::spatial::brute::nearest(&pts, p, k), "{q} {k}");
                let got = nearest_ordered(&tree, p, k, Some(q as u32));
                let mut want = crate::spatial::brute::nearest(&pts, p, k + 1);
                want.retain(|e| e.index != q as u32);
                want.truncate(k);
                assert_eq!(got, want, "{q} {k} without itself");
            }
        }
    }

    /// Two overlapping sheets a little apart, a third one tilted, and stray samples far
    /// from them: every value a region calls exact is the whole set's, bit for bit,
    /// most are exact with a margin of a few spacings, and a ball around an inexact one
    /// sized by its reach (plus the margin) proves it.
    #[test]
    fn a_region_gives_the_whole_sets_values_where_it_says_so() {
        let s = 0.01f32;
        let mut a = sheet(0.0, 0.6, 0.0, s);
        let b = sheet(0.3, 1.0, 0.004, 0.012);
        let mut c = sheet(0.1, 0.5, 0.1, 0.011);
        for (k, p) in c.points.iter_mut().enumerate() {
            p[2] += 0.3 * p[0] + 0.001 * (k % 3) as f32;
        }
        a.points.push([0.3, 0.2, 0.25]);
        a.normals.push([0.0, 0.0, 1.0]);
        a.points.push([2.0, -1.0, 0.0]);
        a.normals.push([0.0, 1.0, 0.0]);
        let set = ScanSet {
            range_maps: vec![a, b, c],
            ..Default::default()
        };
        let p = MisalignParams {
            fraction: 0.2,
            ..Default::default()
        };
        let whole = misalignment(&set, s as f64, &p, &NoProgress)
            .unwrap()
            .flat();
        let points: Vec<[f32; 3]> = set
            .range_maps
            .iter()
            .flat_map(|r| r.points.clone())
            .collect();
        let normals: Vec<[f32; 3]> = set
            .range_maps
            .iter()
            .flat_map(|r| r.normals.clone())
            .collect();
        let any = any_chosen(points.len() as u64, &p);
        let margin = 16.0 * s as f64;
        let edge = 0.25;
        let (mut exact, mut inexact) = (0, Vec::new());
        let cell = |v: f32| (v as f64 / edge).floor() as i64;
        let mut keys: Vec<[i64; 3]> = points.iter().map(|q| q.map(cell)).collect();
        keys.sort_unstable();
        keys.dedup();
        for key in keys {
            let lo = key.map(|v| v as f64 * edge - margin);
            let hi = key.map(|v| (v + 1) as f64 * edge + margin);
            let region = Region::cube(lo, hi);
            let idx: Vec<usize> = (0..points.len())
                .filter(|&i| region.contains(points[i]))
                .collect();
            let m = measure_samples(
                &idx.iter().map(|&i| points[i]).collect::<Vec<_>>(),
                &idx.iter().map(|&i| normals[i]).collect::<Vec<_>>(),
                Some(&idx.iter().map(|&i| i as u64).collect::<Vec<_>>()),
                Some(&region),
                any,
                s as f64,
                &p,
            );
            for (k, &i) in idx.iter().enumerate() {
                if points[i].map(cell) != key {
                    continue;
                }
                if m.exact[k] {
                    assert_eq!(m.values[k].to_bits(), whole[i].to_bits(), "sample {i}");
                    exact += 1;
                } else {
                    inexact.push((i, m.reach[k]));
                }
            }
        }
        assert_eq!(exact + inexact.len(), points.len());
        assert!(
            inexact.len() < points.len() / 50,
            "{} inexact",
            inexact.len()
        );
        assert!(
            inexact
                .iter()
                .any(|&(i, _)| i == set.range_maps[0].len() - 1),
            "the stray sample"
        );
        for (i, reach) in inexact {
            let mut grow = margin;
            loop {
                let region = Region {
                    boxes: Vec::new(),
                    balls: vec![(points[i].map(f64::from), reach as f64 + grow)],
                };
                let idx: Vec<usize> = (0..points.len())
                    .filter(|&j| region.contains(points[j]))
                    .collect();
                let m = measure_samples(
                    &idx.iter().map(|&j| points[j]).collect::<Vec<_>>(),
                    &idx.iter().map(|&j| normals[j]).collect::<Vec<_>>(),
                    Some(&idx.iter().map(|&j| j as u64).collect::<Vec<_>>()),
                    Some(&region),
                    any,
                    s as f64,
                    &p,
                );
                let k = idx.binary_search(&i).unwrap();
                if m.exact[k] {
                    assert_eq!(m.values[k].to_bits(), whole[i].to_bits(), "sample {i}");
                    break;
                }
                grow *= 2.0;
                assert!(grow < 100.0, "sample {i} never proved");
            }
        }
    }

    #[test]
    fn radii_are_clamped() {
        let r = adaptive_radii(&[0.0, 0.1, 1.0, f32::NAN], 4.0, 0.5, 2.0);
        assert_eq!(r, vec![0.5, 0.5, 2.0, 0.5]);
        let r = adaptive_radii(&[0.3], 4.0, 0.5, 2.0);
        assert!((r[0] - 1.2).abs() < 1e-6);
    }
}
