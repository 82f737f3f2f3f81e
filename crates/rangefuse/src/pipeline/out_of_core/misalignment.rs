//! The misalignment measure of adaptive support in the plan (docs/design.md section 9):
//! the in-core measure ([`crate::weights::misalignment`]), computed block by block over
//! the spooled range maps within the memory limit, bit for bit.
//!
//! The measure of a sample is not a function of a fixed neighbourhood: it rests on
//! nearest-neighbour queries (the projection's `n` nearest samples of the set, the
//! spreading's `k` nearest, `iterations` times, and for the few samples left without
//! a value their octree leaf or the nearest valued sample), whose reach depends on
//! the data. So the plan does not guess a halo that would always do; it computes
//! each block (a cube of the scan set's frame) from the samples within the block
//! grown by a margin, and keeps the values that are provably the whole set's: those
//! whose every query stayed inside the loaded box ([`RegionMeasure::exact`]; the
//! queries are ordered by distance and then by the sample's index in the set, and a
//! block's samples keep the set's order, so a query inside the box finds the whole
//! set's answer). The samples of a block whose value is not proved are computed
//! again from a region of balls, one around each, of the reach its queries had (an
//! upper bound of the whole set's) plus a margin that doubles each round, until every
//! value is proved (a ball wider than the set is the whole set, which proves them all).
//! The spools whose bounds meet a region are read once per region, each keeping only
//! its samples inside it.
//!
//! The radii follow from the values and `h` alone (`adaptive_radii`), so the largest
//! radius, which the tiles' halo and the surfel's travel bound need, is known before
//! the tiles are chosen; the values are held in memory until the filter pass turns
//! them into the records' radii (4 bytes a sample, as the density measures).

use std::collections::HashMap;

use super::weight_spool::read_spool;
use super::{OutOfCoreError, WorkDir};
use crate::pipeline::ReconstructError;
use crate::progress::Progress;
use crate::scan::Aabb;
use crate::spatial::LatticeBuildHasher;
use crate::weights::misalignment::{
    any_chosen, measure_samples, MisalignParams, Region, SourceCounts,
};

/// Estimated bytes per sample of a block while its measure is computed: position,
/// normal and index in the set (32), the k-d tree (about 24), the spreading's rows of
/// `spread_k` = 8 neighbours with their distances (64), the values and their states
/// of two sweeps (about 20), and slack for the subset's and the fill's buffers.
pub const MEASURE_BYTES_PER_SAMPLE: u64 = 160;

/// The margin a block's box is grown by, in median spacings, at least: the projection
/// reaches about 3 spacings (32 nearest samples on one sheet), each spreading sweep
/// about 1.6 more, and a sample filled from its octree leaf depends on the whole leaf
/// (`leaf` spacings) and on what its samples depend on; a value that needs more is
/// found out and computed again from a larger box.
const MARGIN_SPACINGS: f64 = 16.0;

/// The measure of every spooled sample.
#[derive(Debug, Clone, Default)]
pub(super) struct SpooledMeasure {
    /// Per spooled range map (in the order given), one value per sample.
    pub(super) values: Vec<Vec<f32>>,
    /// How the samples got their values (the in-core figures).
    pub(super) counts: SourceCounts,
    /// Blocks computed (1 when the whole set fit the memory limit at once).
    pub(super) blocks: usize,
    /// Samples whose value was not proved in their block's box and was computed again
    /// in a larger one (each time counted).
    pub(super) retried: usize,
    /// Most samples a box held.
    pub(super) largest: usize,
}

/// One spooled range map's place in the set: its samples' first index and bounds.
struct SpoolPlace {
    first: u64,
    len: usize,
    bounds: Option<Aabb>,
}

/// Computes the misalignment measure of the spooled range maps `spooled` of `work`
/// (`maps/NNNNNN.raw`, in the order of the set), with `spacing` the set's median
/// spacing, holding at most about `memory_limit` bytes of samples at once.
pub(super) fn measure_spooled(
    work: &WorkDir,
    spooled: &[usize],
    spacing: f64,
    params: &MisalignParams,
    memory_limit: u64,
    progress: &dyn Progress,
) -> Result<SpooledMeasure, OutOfCoreError> {
    let margin = (MARGIN_SPACINGS.max(params.leaf) * spacing).max(f64::MIN_POSITIVE);
    // Pass over the spools: places, bounds, samples per cell of edge `margin`.
    let mut places = Vec::with_capacity(spooled.len());
    let mut cells: HashMap<[i32; 3], u64, LatticeBuildHasher> = HashMap::default();
    let mut first = 0u64;
    let mut finite = true;
    let mut world: Option<Aabb> = None;
    for &m in spooled {
        let s = read_spool(&work.map_spool(m, "raw"))?;
        finite &= s.points.iter().flatten().all(|v| v.is_finite());
        let bounds = Aabb::of_f32(&s.points);
        for p in &s.points {
            *cells.entry(cell_of(p, margin)).or_insert(0) += 1;
        }
        if let Some(b) = &bounds {
            world = Some(world.map_or(*b, |w| w.union(b)));
        }
        places.push(SpoolPlace {
            first,
            len: s.points.len(),
            bounds,
        });
        first += s.points.len() as u64;
    }
    let total = first;
    let any = any_chosen(total, params);
    let mut out = SpooledMeasure {
        values: places.iter().map(|p| vec![f32::NAN; p.len]).collect(),
        ..Default::default()
    };
    let Some(world) = world else {
        return Ok(out);
    };
    let fits = |n: u64| n.saturating_mul(MEASURE_BYTES_PER_SAMPLE) <= memory_limit;
    let needed = |n: u64| ReconstructError::MemoryLimit {
        limit: memory_limit,
        needed: n.saturating_mul(MEASURE_BYTES_PER_SAMPLE),
    };
    // The whole set at once when it fits (or when a position is not finite, which no
    // box holds).
    let t = if fits(total) || !finite {
        None
    } else {
        Some(block_edge(&cells, &fits).ok_or_else(|| needed(smallest_block(&cells)))?)
    };
    let Some(t) = t else {
        if !fits(total) {
            return Err(needed(total).into());
        }
        let block = load(work, spooled, &places, None)?;
        let m = measure_samples(
            &block.points,
            &block.normals,
            Some(&block.ids),
            None,
            any,
            spacing,
            params,
        );
        for (k, &(slot, j)) in block.at.iter().enumerate() {
            out.values[slot][j] = m.values[k];
            out.counts.add(m.source[k]);
        }
        out.blocks = 1;
        out.largest = block.points.len();
        return Ok(out);
    };

    let mut keys: Vec<[i32; 3]> = cells.keys().map(|c| c.map(|v| v.div_euclid(t))).collect();
    keys.sort_unstable();
    keys.dedup();
    progress.start("misalignment", keys.len() as u64);
    let edge = margin * f64::from(t);
    let diagonal = dist(world.min, world.max);
    for key in keys {
        let lo = key.map(|v| f64::from(v) * edge - margin);
        let hi = key.map(|v| f64::from(v + 1) * edge + margin);
        let mut region = Some(Region::cube(lo, hi));
        let own = |p: &[f32; 3]| cell_of(p, margin).map(|v| v.div_euclid(t)) == key;
        // The samples still to value, by index in the set (ascending), once the block's
        // own box has left some unproved.
        let mut pending: Option<Vec<u64>> = None;
        let mut grow = margin;
        loop {
            let block = load(work, spooled, &places, region.as_ref())?;
            if !fits(block.points.len() as u64) {
                return Err(needed(block.points.len() as u64).into());
            }
            out.largest = out.largest.max(block.points.len());
            let m = measure_samples(
                &block.points,
                &block.normals,
                Some(&block.ids),
                region.as_ref(),
                any,
                spacing,
                params,
            );
            out.blocks += 1;
            let mut left = Vec::new();
            let mut balls = Vec::new();
            for k in 0..block.points.len() {
                let (id, p) = (block.ids[k], block.points[k]);
                let wanted = match &pending {
                    None => own(&p),
                    Some(ids) => ids.binary_search(&id).is_ok(),
                };
                if !wanted {
                    continue;
                }
                if m.exact[k] {
                    let (slot, j) = block.at[k];
                    out.values[slot][j] = m.values[k];
                    out.counts.add(m.source[k]);
                } else {
                    left.push(id);
                    // What the sample's own queries reached here bounds the whole
                    // set's; what its neighbours' queries need is within the margin.
                    let r = f64::from(m.reach[k]) + grow;
                    balls.push((p.map(f64::from), r));
                }
            }
            if left.is_empty() {
                break;
            }
            assert!(region.is_some(), "every value is exact over the whole set");
            out.retried += left.len();
            grow *= 2.0;
            let wide = balls.iter().any(|b| !b.1.is_finite() || b.1 > diagonal);
            region = (!wide).then_some(Region {
                boxes: Vec::new(),
                balls,
            });
            pending = Some(left);
        }
        progress.advance(1);
    }
    progress.finish();
    Ok(out)
}

/// Euclidean distance in `f64`.
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The cell of edge `margin` holding `p`.
fn cell_of(p: &[f32; 3], margin: f64) -> [i32; 3] {
    p.map(|v| {
        (f64::from(v) / margin)
            .floor()
            .clamp(f64::from(i32::MIN / 2), f64::from(i32::MAX / 2)) as i32
    })
}

/// Samples a block of `t` cells would hold with its margin (one cell around it), for
/// every block, the largest.
fn largest_block(cells: &HashMap<[i32; 3], u64, LatticeBuildHasher>, t: i32) -> u64 {
    let mut blocks: HashMap<[i32; 3], u64, LatticeBuildHasher> = HashMap::default();
    for (c, &n) in cells {
        let lo = c.map(|v| (v - 1).div_euclid(t));
        let hi = c.map(|v| (v + 1).div_euclid(t));
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    *blocks.entry([i, j, k]).or_insert(0) += n;
                }
            }
        }
    }
    blocks.into_values().max().unwrap_or(0)
}

/// The block edge (in cells) whose largest block fits, the largest such.
fn block_edge(
    cells: &HashMap<[i32; 3], u64, LatticeBuildHasher>,
    fits: &dyn Fn(u64) -> bool,
) -> Option<i32> {
    [256, 128, 64, 32, 16, 8, 4, 2, 1]
        .into_iter()
        .find(|&t| fits(largest_block(cells, t)))
}

/// Samples of the largest block of one cell.
fn smallest_block(cells: &HashMap<[i32; 3], u64, LatticeBuildHasher>) -> u64 {
    largest_block(cells, 1)
}

/// The samples of a box, in the set's order.
struct Loaded {
    points: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    /// Index in the set.
    ids: Vec<u64>,
    /// (spooled range map's slot, index in it).
    at: Vec<(usize, usize)>,
}

/// Reads every spooled sample inside `region` (all of them for `None`), in the set's
/// order, skipping the spools whose bounds miss it.
fn load(
    work: &WorkDir,
    spooled: &[usize],
    places: &[SpoolPlace],
    region: Option<&Region>,
) -> Result<Loaded, OutOfCoreError> {
    let mut b = Loaded {
        points: Vec::new(),
        normals: Vec::new(),
        ids: Vec::new(),
        at: Vec::new(),
    };
    let bounds = region.and_then(Region::bounds);
    for (slot, (&m, place)) in spooled.iter().zip(places).enumerate() {
        if let (Some((lo, hi)), Some(bb)) = (bounds, &place.bounds) {
            if (0..3).any(|a| bb.max[a] < lo[a] || bb.min[a] > hi[a]) {
                continue;
            }
        }
        let s = read_spool(&work.map_spool(m, "raw"))?;
        for (j, (p, n)) in s.points.iter().zip(&s.normals).enumerate() {
            if region.is_none_or(|r| r.contains(*p)) {
                b.points.push(*p);
                b.normals.push(*n);
                b.ids.push(place.first + j as u64);
                b.at.push((slot, j));
            }
        }
    }
    Ok(b)
}
